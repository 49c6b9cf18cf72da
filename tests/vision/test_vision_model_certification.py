"""The answer matrix of spec/certification.md against the built-in certification scene.

Each row is an independent little conversation on a fresh vision system (cases must not
depend on each other's order): (request, expected answer) steps, where an expected answer
ending in ``*`` is a prefix and a callable checks the parsed response. Every row runs in
every profile; ``{B}`` is the DO-list block field (``,1`` in ≥ 2.1, nothing before).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Union

import pytest

from arcsmm.conformance.protocol import codec
from arcsmm.conformance.protocol import messages as m
from arcsmm.conformance.protocol.clock import SimulatedClock
from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.vision.system import VisionSystem

Z6 = ",".join(["0"] * 6)
Z12 = ",".join(["0"] * 12)
PROFILES = ("1.6", "1.8", "2.1", "2.2")
CERT = load_scene("certification")

Expect = Union[str, Callable[[m.Response, str], bool]]


@dataclass(frozen=True)
class Row:
    id: str
    steps: tuple[tuple[str, Expect], ...]


def S(*steps: tuple[str, Expect]) -> tuple:
    return steps


def start(p: int, expected: int = 0) -> tuple[str, Expect]:
    return (f"101,{p},{expected},0,{Z6}", "101,1102" if p in (1, 2, 3) else "101,1011")


def points(n: int, all_sent: int, first_label: int) -> Expect:
    def check(r: m.Response, profile: str) -> bool:
        eighth = 100 if profile in ("1.6", "1.8") else 0
        return (isinstance(r, m.VisionPoints) and r.all_sent == all_sent and len(r.points) == n
                and [p.label for p in r.points] == list(range(first_label, first_label + n))
                and all(p.eighth == eighth for p in r.points))
    return check


def custom_point(label: int, all_sent: int) -> Expect:
    return lambda r, p: isinstance(r, m.CustomPoint) and (r.label, r.all_sent, len(r.custom)) == (label, all_sent, 7)


def plan_wp(all_sent: int, vm: int, n_plan: int | None, n_custom: int) -> Expect:
    return lambda r, p: (isinstance(r, m.PlanWaypoint) and (r.all_sent, r.is_vision_move) == (all_sent, vm)
                         and (len(r.plan) if r.plan is not None else None) == n_plan and len(r.custom) == n_custom)


def do_list(*entries: int) -> Expect:
    return lambda r, p: isinstance(r, m.DoList) and r.entries == entries + (-1,) * (64 - len(entries))


VIZ_START = (f"201,0,{Z6}", "201,2103")
STOP = ("202", "202,2104")
CAL0 = (f"701,0,{Z12}", "701,7101,0,*")
CAL1 = (f"701,1,{Z12}", "701,7101,0,*")
# calibState 1 carries the pose the finishing 701,1 reports: zeros here, because these requests send zeros.
FINAL_AT_REPORTED = "701,7101,1," + ",".join(["0.0"] * 12)

ROWS = [
    # --- Mech-Vision project 1
    Row("p1/102-batches-20-20-5", S(start(1), ("102,1", points(20, 0, 1)), ("102,1", points(20, 0, 21)),
                                   ("102,1", points(5, 1, 41)), ("102,1", "102,1002"))),
    Row("p1/102-batch-header", S(start(1), ("102,1", "102,1100,0,20,0,*"), ("102,1", "102,1100,0,20,0,*"),
                                 ("102,1", "102,1100,1,5,0,*"))),
    Row("p1/110-45-replies", S(start(1), *[("110,1", custom_point(i, int(i == 45))) for i in range(1, 46)],
                               ("110,1", "110,1002"))),
    Row("p1/103-recipes", S(("103,1,1", "103,1107"), ("103,1,2", "103,1107"), ("103,1,3", "103,1012"))),
    Row("p1/501", S(("501,1,400,300,200", "501,1108"), ("501,1,0,300,200", "501,1022"))),
    Row("p1/expected-30", S(start(1, 30), ("102,1", points(20, 0, 1)), ("102,1", points(10, 1, 21)),
                            ("102,1", "102,1002"))),
    Row("p1/new-101-discards", S(start(1), ("102,1", points(20, 0, 1)), start(1), ("102,1", points(20, 0, 1)))),
    Row("p1/notify-1001", S(start(1), ("601", "601,1001"), ("601", "601,0"))),
    # --- project 2
    Row("p2/no-result", S(start(2), ("102,2", "102,1002"), ("110,2", "110,1002"), ("601", "601,0"))),
    # --- project 3
    Row("p3/105", S(start(3), ("105,3,1", "105,1103,1,5,3,*"), ("105,3,1", "105,1002"))),
    Row("p3/105-tcp", S(start(3), ("105,3,2", "105,1103,1,5,3,*"))),
    Row("p3/111", S(start(3), ("111,3,1", plan_wp(0, 0, None, 0)), ("111,3,1", plan_wp(0, 0, None, 0)),
                    ("111,3,1", plan_wp(0, 1, 21, 2)), ("111,3,1", plan_wp(0, 0, None, 0)),
                    ("111,3,2", plan_wp(1, 0, None, 0)), ("111,3,1", "111,1002"))),
    Row("p3/106-after-105", S(start(3), ("105,3,1", "105,1103,*"), ("106,3{B}", do_list(1, 3, 5, 6)))),
    Row("p3/106-after-111", S(start(3), *[("111,3,1", "111,1103,*")] * 5, ("106,3{B}", do_list(1, 3, 5, 6)))),
    Row("p3/notify-none", S(start(3), ("601", "601,0"))),
    # --- projects 4-99
    Row("p4-99/do-not-exist", S(start(4), (f"101,99,0,0,{Z6}", "101,1011"), ("102,50", "102,1011"),
                                ("103,4,1", "103,1011"), ("105,99,1", "105,1011"), ("106,4{B}", "106,1011"),
                                ("110,4", "110,1011"), ("111,4,1", "111,1011"), ("501,4,1,1,1", "501,1011"))),
    # --- implied answers
    Row("implied/102-110-on-p3-1016", S(start(3), ("102,3", "102,1016"), ("110,3", "110,1016"))),
    Row("implied/105-111-on-p1-p2-1016", S(start(1), start(2), ("105,1,1", "105,1016"), ("111,1,1", "111,1016"),
                                           ("105,2,1", "105,1016"), ("111,2,2", "111,1016"))),
    Row("implied/103-on-p2-p3-1013", S(("103,2,1", "103,1013"), ("103,3,1", "103,1013"))),
    Row("implied/106-on-p1-p2-1008", S(start(1), ("102,1", "102,1100,*"), ("106,1{B}", "106,1008"),
                                       start(2), ("106,2{B}", "106,1008"))),
    Row("implied/106-before-completed-path-1008", S(("106,3{B}", "106,1008"), start(3), ("106,3{B}", "106,1008"),
                                                    ("111,3,1", "111,1103,*"), ("106,3{B}", "106,1008"))),
    Row("implied/501-on-p2-p3-1021", S(("501,2,400,300,200", "501,1021"), ("501,3,400,300,200", "501,1021"))),
    Row("implied/fetch-never-started-1020", S(("102,1", "102,1020"), ("105,3,1", "105,1020"),
                                              ("110,1", "110,1020"), ("111,3,1", "111,1020"))),
    # --- Mech-Viz
    Row("viz/205-25-vm-3-then-0", S(STOP, VIZ_START, ("205,1", "205,2100,0,20,3,*"), ("205,1", "205,2100,1,5,0,*"),
                                    ("205,1", "205,2022"))),
    Row("viz/210-format-3-plan", S(STOP, VIZ_START, ("210,3", plan_wp(0, 0, None, 0)), ("210,3", plan_wp(0, 0, None, 0)),
                                   ("210,4", plan_wp(0, 1, 21, 2)))),
    Row("viz/210-format-1-no-plan", S(STOP, VIZ_START, ("210,1", "210,2100,*"), ("210,2", "210,2100,*"),
                                      ("210,1", plan_wp(0, 1, None, 2)))),
    Row("viz/210-25-replies", S(STOP, VIZ_START, *[("210,2", plan_wp(0, int(i == 2), None, 2 if i == 2 else 0))
                                                   for i in range(24)], ("210,2", plan_wp(1, 0, None, 0)),
                                ("210,2", "210,2022"))),
    Row("viz/206-do-list", S(STOP, VIZ_START, ("205,1", "205,2100,*"), ("205,1", "205,2100,*"),
                             ("206{B}", do_list(2, 4)), STOP, ("206{B}", do_list(2, 4)), VIZ_START,
                             ("206{B}", "206,2011"))),
    Row("viz/branch-step-1-exits-1-2", S(STOP, VIZ_START, ("203,1,1", "203,2105"), ("203,1,2", "203,2105"),
                                         ("203,1,3", "203,2018"), ("203,2,1", "203,2024"))),
    Row("viz/index-step-3-indexes-1-10", S(STOP, VIZ_START, ("204,3,1", "204,2106"), ("204,3,10", "204,2106"),
                                           ("204,3,11", "204,2027"), ("204,1,1", "204,2026"))),
    Row("viz/203-204-while-idle", S(STOP, ("203,1,1", "203,2019"), ("204,3,1", "204,2028"))),
    Row("viz/201-while-running-restarts", S(STOP, VIZ_START, ("205,1", "205,2100,0,20,3,*"), VIZ_START,
                                            ("205,1", "205,2100,0,20,3,*"))),
    Row("viz/202-while-idle-2104", S(STOP, STOP)),
    Row("viz/fetch-without-run-2022", S(STOP, ("205,1", "205,2022"), ("210,1", "210,2022"))),
    Row("viz/notify-none", S(STOP, VIZ_START, ("601", "601,0"))),
    # --- property_config
    Row("property/read-2-answers-50", S(("207,2", "207,2109,50"), ("208,1", "208,2108"), ("207,2", "207,2109,50"))),
    Row("property/wrong-kind-3008", S(("207,1", "207,3008"), ("208,2", "208,3008"), ("207,3", "207,3008"),
                                      ("208,3", "208,3008"))),
    # --- calibration
    Row("calib/3-points-then-1", S(CAL0, CAL1, CAL1, (f"701,1,{Z12}", FINAL_AT_REPORTED))),
    Row("calib/2-is-7004-0-restarts", S(CAL0, CAL1, (f"701,2,{Z12}", "701,7004"), CAL0, CAL1, CAL1,
                                        (f"701,1,{Z12}", FINAL_AT_REPORTED))),
    # --- system status
    Row("system/901", S(("901", lambda r, p: isinstance(r, m.SystemStatus) and (
        (r.status, r.vision_open, r.viz_open, r.cameras_ok) == ((1101, None, None, None) if p in ("1.6", "1.8")
                                                                  else (9100, 1, 1, 1)))),)),
]


@pytest.mark.parametrize("profile", PROFILES)
@pytest.mark.parametrize("row", ROWS, ids=[r.id for r in ROWS])
def test_certification_answer_matrix(row: Row, profile: str):
    vs = VisionSystem(CERT, profile=profile, clock=SimulatedClock())
    blockfield = ",1" if vs.profile.do_list_block else ""
    for i, (text, expect) in enumerate(row.steps):
        text = text.replace("{B}", blockfield)
        raw = vs.handle_frame(text.encode() + b"\r")
        answer = raw[:-1].decode()
        where = f"{row.id} step {i + 1}: {text!r} -> {answer[:80]!r}"
        if callable(expect):
            response = codec.parse_response(raw, profile, codec.parse_request(text, profile))
            assert expect(response, profile), where
        elif expect.endswith("*"):
            assert answer.startswith(expect[:-1]), where
        else:
            assert answer == expect, where


def test_certification_scene_is_the_fixture():
    assert CERT.max_per_reply == 20
    p1, p2, p3 = (CERT.projects[i] for i in (1, 2, 3))
    assert set(CERT.projects) == {1, 2, 3}
    assert p1.recipes == (1, 2) and p1.read_object_dimensions and not p1.path_planning and p1.notify == 1001
    objs = p1.runs[0].objects
    assert len(objs) == 45 and [o.label for o in objs] == list(range(1, 46))
    assert all(len(o.ports["a"]) == 3 and len(o.ports["b"]) == 4 and (o.tool_id, o.speed) == (0, 100) for o in objs)
    assert p2.recipes == () and p2.runs[0].objects == () and p2.notify is None
    path3 = p3.runs[0].path
    assert p3.recipes == () and p3.path_planning and len(path3) == 5 and p3.notify is None
    assert [w.vision_move for w in path3] == [False, False, True, False, False]
    assert len(path3[2].plan) == 21 and len(path3[2].custom) == 2 and p3.runs[0].do_list == (1, 3, 5, 6)
    viz = CERT.viz
    vpath = viz.runs[0].path
    assert viz.auto_load and len(vpath) == 25 and [i for i, w in enumerate(vpath) if w.vision_move] == [2]
    assert len(vpath[2].plan) == 21 and len(vpath[2].custom) == 2 and viz.runs[0].do_list == (2, 4)
    assert dict(viz.branch_steps) == {1: 2} and dict(viz.index_steps) == {3: 10} and viz.notify is None
    assert dict(viz.property_config.writes) == {1: ((3, "speed", 50),)}
    assert dict(viz.property_config.reads) == {2: (3, "speed")}
    assert len(CERT.calibration) == 3 and CERT.errors == ()
    assert (CERT.system_status.vision_open, CERT.system_status.viz_open, CERT.system_status.cameras_ok) == (True,) * 3
