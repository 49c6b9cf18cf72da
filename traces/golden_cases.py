"""Recipes of the golden traces: clean conversations per job kind and one violation per rule.

Each case scripts a :class:`~arcsmm.conformance.trace.synthetic.SyntheticTrace` (fixed log times;
responses from the reference vision system on the ``certification`` scene unless the script
dictates one). ``scripts/make_golden_traces.py`` writes them; tests rebuild and check them.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Callable

from arcsmm.conformance.trace.synthetic import SyntheticTrace
from arcsmm.conformance.vision.system import VisionSystem

Z6 = "0,0,0,0,0,0"
START1 = f"101,1,0,0,{Z6}"
START3 = f"101,3,0,0,{Z6}"
START_VIZ = f"201,0,{Z6}"
CAL0 = f"701,0,{Z6},{Z6}"
CAL1 = f"701,1,{Z6},{Z6}"


@dataclass(frozen=True)
class GoldenCase:
    name: str
    rule: str | None                 # the rule it violates; None for a clean conversation
    note: str
    build: Callable[[SyntheticTrace], None]
    attach_scene: bool = False
    max_per_reply: int = 20
    model_max_per_reply: int | None = None
    truncate: bool = False           # cut the file before its footer (TRC-003)


CASES: dict[str, GoldenCase] = {}
CUT_INTO_NEXT_RECORD = 20        # bytes kept after the cut mark: a record broken in the middle


def build_case(golden: "GoldenCase", path: str | os.PathLike[str]) -> None:
    """Write the case's trace to ``path``."""
    trace = SyntheticTrace(path, max_per_reply=golden.max_per_reply, attach_scene=golden.attach_scene,
                           model_max_per_reply=golden.model_max_per_reply)
    with trace:
        golden.build(trace)
    if golden.truncate and trace.cut_at is not None:
        os.truncate(path, trace.cut_at + CUT_INTO_NEXT_RECORD)


def _model(t: SyntheticTrace) -> VisionSystem:
    """The trace's vision system: build_case makes every golden trace with a scene (the default)."""
    assert t.model is not None
    return t.model


def case(name: str, rule: str | None, note: str, **options):
    def register(build: Callable[[SyntheticTrace], None]) -> Callable[[SyntheticTrace], None]:
        CASES[name] = GoldenCase(name, rule, note, build, **options)
        return build
    return register


# ------------------------------------------------------------------------------ helpers
def _pick(t: SyntheticTrace, project: int = 1) -> None:
    t.ask(f"101,{project},0,0,{Z6}")
    t.fetch_all(f"102,{project}")


def _deg(values: list[float]) -> str:
    return ",".join(f"{math.degrees(v):.6f}" for v in values)


JOINTS_RAD = [0.1, -0.2, 1.3, 0.4, 1.5, -0.6]
TOOL_POSE = [0.5, 0.1, 0.6, 3.0, 0.1, 1.0]          # m, rad (RPY)


def _tool_pose_wire(pose: list[float]) -> str:
    return ",".join([f"{v * 1000:.6f}" for v in pose[:3]] + [f"{math.degrees(v):.6f}" for v in pose[3:]])


def _point(answer: str, index: int) -> list[float]:
    """The pose of the index-th point (1-based) of a 102 reply."""
    fields = answer.split(",")
    start = 5 + (index - 1) * 8
    return [float(v) for v in fields[start:start + 6]]


def _arcs(pose: list[float]) -> list[float]:
    return [v / 1000.0 for v in pose[:3]] + [math.radians(v) for v in pose[3:]]


# ----------------------------------------------------------------------- clean conversations
@case("clean_vision_pick", None, "vision_pick: 103/501 before 101, 101 then 601, 102 x3 (45 points as 20+20+5), "
      "901; project 2 answers its fetch 1002",
      attach_scene=True)
def _clean_vision_pick(t: SyntheticTrace) -> None:
    t.ask("103,1,2")
    t.ask("501,1,300.0,200.0,150.0")
    t.ask(START1)
    t.ask("601")
    t.fetch_all("102,1")
    t.ask("901")
    t.ask(f"101,2,0,0,{Z6}")
    t.ask("102,2")             # project 2 yields nothing: 1002, a conforming error reply
    t.close()


@case("clean_vision_custom", None, "vision_custom: 101 (expectedCount 5), 110 x5 one point per reply",
      attach_scene=True)
def _clean_vision_custom(t: SyntheticTrace) -> None:
    t.ask(f"101,1,5,0,{Z6}")
    t.fetch_all("110,1")
    t.close()


@case("clean_vision_path", None, "vision_path: 101, 105 (5 waypoints, Vision Move at 3), 106 DO list",
      attach_scene=True)
def _clean_vision_path(t: SyntheticTrace) -> None:
    t.ask(START3)
    t.fetch_all("105,3,1")
    t.ask("106,3,0")
    t.close()


@case("clean_vision_plan", None, "vision_plan: 101, 111 x5 (the Vision Move waypoint with plan data), 106",
      attach_scene=True)
def _clean_vision_plan(t: SyntheticTrace) -> None:
    t.ask(START3)
    t.fetch_all("111,3,2")
    t.ask("106,3,0")
    t.close()


@case("clean_viz_path", None, "viz_path: 202, 208/207 before 201, 201, 601, 204 then 203, 205 x2, 206, 202",
      attach_scene=True)
def _clean_viz_path(t: SyntheticTrace) -> None:
    t.ask("202")
    t.ask("208,1")
    t.ask("207,2")
    t.ask(START_VIZ)
    t.ask("601")
    t.ask("204,3,2")
    t.ask("203,1,1")
    t.fetch_all("205,1")
    t.ask("206,0")
    t.ask("202")
    t.close()


@case("clean_viz_plan", None, "viz_plan: 201, 210 (format 4) x25, 202", attach_scene=True)
def _clean_viz_plan(t: SyntheticTrace) -> None:
    t.ask(START_VIZ)
    t.fetch_all("210,4")
    t.ask("202")
    t.close()


@case("clean_calibration", None, "calibration: 701,0 then 701,1 from each point reached after calibState 0 "
      "until calibState 1, which carries the last reported pose", attach_scene=True)
def _clean_calibration(t: SyntheticTrace) -> None:
    answer = t.ask(CAL0)
    while answer.split(",")[2] == "0":
        reached = ",".join(answer.split(",")[3:])     # the robot moved there and reports where it is
        answer = t.ask(f"701,1,{reached}")
    t.close()


@case("clean_connection_per_command", None, "every command on a connection of its own (state shared by "
      "the vision system, pairing per connection)", attach_scene=True)
def _clean_connection_per_command(t: SyntheticTrace) -> None:
    for request in [START1, "102,1", "102,1", "102,1", START_VIZ, "205,1", "205,1", "202"]:
        t.open()
        t.ask(request)
        t.close()


@case("clean_program_pick", None, "a robot program's events: state reads, mm_* calls, store reads, the "
      "motion to the point, gripper on")
def _clean_program_pick(t: SyntheticTrace) -> None:
    t.open()
    t.event("call", "mm_init_socket", ["127.0.0.1", 50000, 10], [], 0)
    t.event("state", "getJointPositions", [], JOINTS_RAD)
    t.event("state", "getToolPose", [], TOOL_POSE)
    t.ask(f"101,1,0,1,{_deg(JOINTS_RAD)},{_tool_pose_wire(TOOL_POSE)}")
    t.event("call", "mm_start_vision", [1, 0, 1], [], 1102)
    answers = t.fetch_all("102,1")
    t.event("call", "mm_get_data", ["mm_get_vis_data", 1], [45], 1100)
    point = _point(answers[0], 2)
    t.event("call", "mm_get_pos", [2], [point, 0, 2], 1100)
    t.event("motion", "moveLine", [_arcs(point), 1.2, 0.25, 0, 0])
    t.event("io", "setStandardDigitalOutput", [0, True])
    jps = [10.0, -20.0, 30.0, 0.0, 90.0, 0.0]
    t.ask("101,1,0,3," + ",".join(f"{v:.1f}" for v in jps))
    t.event("call", "mm_start_vision", [1, 0, 3, jps], [], 1102)
    t.fetch_all("102,1")
    t.event("call", "mm_get_vis_data", [1], [45], 1100)
    t.event("call", "mm_get_posjps", ["nonsense", 1], [], 3097)
    t.close()


# ------------------------------------------------------------------------------ FRM
@case("FRM-001_control_character", "FRM-001", "a request with a tab inside the frame")
def _frm001(t: SyntheticTrace) -> None:
    t.ask(START1 + "\t", response="101,1102")


@case("FRM-002_decimal_project", "FRM-002", "102's project ID written 1.0 (an integer field with a decimal point)")
def _frm002(t: SyntheticTrace) -> None:
    t.ask(START1)
    t.ask("102,1.0")


@case("FRM-003_unanswered_at_close", "FRM-003", "the vision system closes the connection without answering")
def _frm003(t: SyntheticTrace) -> None:
    t.ask(START1)
    t.request("102,1")
    t.close()


@case("FRM-004_wrong_echo", "FRM-004", "a 101 answered with 102's echo")
def _frm004(t: SyntheticTrace) -> None:
    t.ask(START1, response="102,1102")


@case("FRM-005_short_start", "FRM-005", "a 101 with pose type 0 but three pose values")
def _frm005(t: SyntheticTrace) -> None:
    t.ask("101,1,0,0,0,0,0")


@case("FRM-006_short_batch", "FRM-006", "a 102 batch that says 2 points and carries one")
def _frm006(t: SyntheticTrace) -> None:
    t.ask(START1)
    t.ask("102,1", response="102,1100,1,2,0,800.0,-240.0,120.0,180.0,0.0,-45.0,1,0")


@case("FRM-007_unknown_command", "FRM-007", "command 999 is not in any profile")
def _frm007(t: SyntheticTrace) -> None:
    t.ask("999,1")


@case("FRM-008_spaces", "FRM-008", "a request written with a space after a comma")
def _frm008(t: SyntheticTrace) -> None:
    t.ask("101, 1,0,0,0,0,0,0,0,0")


@case("FRM-009_pipelined", "FRM-009", "a second request on the connection before the first is answered")
def _frm009(t: SyntheticTrace) -> None:
    t.request(START1)
    t.request("901")
    t.response("101,1102")
    t.response("901,9100,1,1,1")


# ------------------------------------------------------------------------------ STS
@case("STS-001_wrong_success_code", "STS-001", "a 101 answered 1100 (a success code, but 102's)")
def _sts001(t: SyntheticTrace) -> None:
    t.ask(START1, response="101,1100")


@case("STS-002_viz_code_on_vision", "STS-002", "a 101 answered 2002, a Mech-Viz code")
def _sts002(t: SyntheticTrace) -> None:
    t.ask(START1, response="101,2002")


@case("STS-003_error_with_extra", "STS-003", "an error response with a field after its code")
def _sts003(t: SyntheticTrace) -> None:
    t.ask("101,7,0,0,0,0,0,0,0,0", response="101,1011,7")


@case("STS-004_status_differs_from_model", "STS-004", "with scene.json: project 1 answered 1011 (the model "
      "says 1102)", attach_scene=True)
def _sts004(t: SyntheticTrace) -> None:
    t.ask(START1, response="101,1011")


@case("STS-005_fetch_after_failed_start", "STS-005", "a 102 for project 7 after its 101 failed (1011)")
def _sts005(t: SyntheticTrace) -> None:
    t.ask("101,7,0,0,0,0,0,0,0,0")
    t.ask("102,7")


@case("STS-006_fetch_after_failed_viz_start", "STS-006", "a 205 after a failed 201")
def _sts006(t: SyntheticTrace) -> None:
    t.ask(START_VIZ, response="201,2014")
    t.ask("205,1", response="205,2022")


@case("STS-007_status_not_set", "STS-007", "mm_start_vision returns with g_mm_status 0 after a 1102 reply")
def _sts007(t: SyntheticTrace) -> None:
    t.open()
    t.event("call", "mm_init_socket", ["127.0.0.1", 50000], [], 0)
    t.ask(START1)
    t.event("call", "mm_start_vision", [1, 0, 0], [], 0)


@case("STS-008_read_after_failed_fetch", "STS-008", "mm_get_pos after a fetch that answered 1002")
def _sts008(t: SyntheticTrace) -> None:
    t.open()
    t.ask("101,2,0,0,0,0,0,0,0,0")
    t.event("call", "mm_start_vision", [2, 0, 0], [], 1102)
    t.ask("102,2")
    t.event("call", "mm_get_vis_data", [2], [0], 1002)
    t.event("call", "mm_get_pos", [1], [None], 3098)


# ------------------------------------------------------------------------------ SEQ
@case("SEQ-001_fetch_without_start", "SEQ-001", "a 102 for a project that was never started")
def _seq001(t: SyntheticTrace) -> None:
    t.ask("102,1")


@case("SEQ-002_recipe_during_cycle", "SEQ-002", "a 103 between a 101 and the end of its fetch")
def _seq002(t: SyntheticTrace) -> None:
    t.ask(START1)
    t.ask("103,1,2")
    t.fetch_all("102,1")


@case("SEQ-003_mixed_families", "SEQ-003", "one cycle fetches with 105 and then with 111")
def _seq003(t: SyntheticTrace) -> None:
    t.ask(START3)
    t.fetch_all("105,3,1")
    t.ask("111,3,1", response="111,1002")


@case("SEQ-004_abandoned_fetch", "SEQ-004", "a new 101 after a batch with all-sent 0")
def _seq004(t: SyntheticTrace) -> None:
    t.ask(START1)
    t.ask("102,1")
    t.ask(START1)
    t.fetch_all("102,1")


@case("SEQ-005_property_while_running", "SEQ-005", "a 208 while Mech-Viz runs")
def _seq005(t: SyntheticTrace) -> None:
    t.ask(START_VIZ)
    t.ask("208,1")
    t.ask("202")


@case("SEQ-006_branch_without_start", "SEQ-006", "a 203 while Mech-Viz is not running")
def _seq006(t: SyntheticTrace) -> None:
    t.ask("203,1,1")


@case("SEQ-007_branch_before_index", "SEQ-007", "203 before 204 in one Viz cycle")
def _seq007(t: SyntheticTrace) -> None:
    t.ask(START_VIZ)
    t.ask("203,1,1")
    t.ask("204,3,2")
    t.ask("202")


@case("SEQ-008_viz_fetch_without_start", "SEQ-008", "a 205 with no Mech-Viz run")
def _seq008(t: SyntheticTrace) -> None:
    t.ask("205,1")


@case("SEQ-009_do_list_without_path", "SEQ-009", "a 106 with no completed path fetch since the 101")
def _seq009(t: SyntheticTrace) -> None:
    t.ask(START3)
    t.ask("106,3,0")


@case("SEQ-010_late_notify", "SEQ-010", "601 sent after the fetch, not right after the 101")
def _seq010(t: SyntheticTrace) -> None:
    _pick(t)
    t.ask("601")


@case("SEQ-011_continuation_outside_loop", "SEQ-011", "701,1 with no loop in progress")
def _seq011(t: SyntheticTrace) -> None:
    t.ask(CAL1)


@case("SEQ-012_fetch_after_last_batch", "SEQ-012", "another 105 after the batch with all-sent 1")
def _seq012(t: SyntheticTrace) -> None:
    t.ask(START3)
    t.fetch_all("105,3,1")
    t.ask("105,3,1")


# ------------------------------------------------------------------------------ IDX
@case("IDX-001_batch_over_limit", "IDX-001", "batches of 20 where the trace declares max_per_reply 10",
      max_per_reply=10, model_max_per_reply=20)
def _idx001(t: SyntheticTrace) -> None:
    _pick(t)


@case("IDX-002_more_than_expected", "IDX-002", "101 asks for at most 2 points; the batch carries 3")
def _idx002(t: SyntheticTrace) -> None:
    t.ask(f"101,1,2,0,{Z6}")
    point = "800.0,-240.0,120.0,180.0,0.0,-45.0"
    t.ask("102,1", response=f"102,1100,1,3,0,{point},1,0,{point},2,0,{point},3,0")


@case("IDX-003_promise_broken", "IDX-003", "all-sent 0, then the repeat answers 1002 (no result)")
def _idx003(t: SyntheticTrace) -> None:
    t.ask(START1)
    t.ask("102,1")
    t.ask("102,1", response="102,1002")


@case("IDX-004_vision_move_beyond_path", "IDX-004", "a 2-waypoint path whose Vision Move position is 5")
def _idx004(t: SyntheticTrace) -> None:
    t.ask(START3)
    wp = "0.0,-10.0,90.0,-10.0,90.0,0.0,0,0"
    t.ask("105,3,1", response=f"105,1103,1,2,5,{wp},{wp}")


@case("IDX-005_exit_zero", "IDX-005", "203 with exit 0 (exits are 1-based)")
def _idx005(t: SyntheticTrace) -> None:
    t.ask(START_VIZ)
    t.ask("203,1,0")
    t.ask("202")


@case("IDX-006_index_out_of_range", "IDX-006", "mm_get_pos(46) after a fetch of 45 points")
def _idx006(t: SyntheticTrace) -> None:
    t.open()
    _pick(t)
    t.event("call", "mm_get_vis_data", [1], [45], 1100)
    t.event("call", "mm_get_pos", [46], [None], 3098)


@case("IDX-007_short_do_list", "IDX-007", "a DO list of 63 entries")
def _idx007(t: SyntheticTrace) -> None:
    t.ask(START3)
    t.fetch_all("105,3,1")
    t.ask("106,3,0", response="106,1106," + ",".join(["1", "3", "5", "6"] + ["-1"] * 59))


@case("IDX-008_short_plan_data", "IDX-008", "the Vision Move waypoint of a 111 carries 19 plan values")
def _idx008(t: SyntheticTrace) -> None:
    t.ask(START3)
    for _ in range(5):
        t.request("111,3,2")
        answer = _model(t).handle_frame(b"111,3,2\r").decode().rstrip("\r")
        fields = answer.split(",")
        if fields[3] == "1":
            # Drop two plan values. (Dropping one is ambiguous on the wire: 20 plan values + N=2 +
            # 2 elements reads exactly like 21 plan values + N=1 + 1 element.)
            fields = fields[:13] + fields[15:]
        t.response(",".join(fields))


@case("IDX-009_project_out_of_range", "IDX-009", "a 101 for project 100")
def _idx009(t: SyntheticTrace) -> None:
    t.ask("101,100,0,0,0,0,0,0,0,0")


@case("IDX-010_custom_count", "IDX-010", "a 110 reply that says 7 custom elements and carries 6")
def _idx010(t: SyntheticTrace) -> None:
    t.ask(f"101,1,1,0,{Z6}")
    t.ask("110,1", response="110,1100,1,7,800.0,-240.0,120.0,180.0,0.0,-45.0,1,1,2,3,4,5,6")


@case("IDX-011_wrong_count_returned", "IDX-011", "mm_get_vis_data returns 44 after 45 points were delivered")
def _idx011(t: SyntheticTrace) -> None:
    t.open()
    _pick(t)
    t.event("call", "mm_get_vis_data", [1], [44], 1100)


# ------------------------------------------------------------------------------ VAL
@case("VAL-001_joint_out_of_range", "VAL-001", "101 with predefined joints of 400°")
def _val001(t: SyntheticTrace) -> None:
    t.ask("101,1,0,3,400.0,0,0,0,0,0")


@case("VAL-002_type0_not_zeros", "VAL-002", "101 pose type 0 with a non-zero pose")
def _val002(t: SyntheticTrace) -> None:
    t.ask("101,1,0,0,1.5,0,0,0,0,0")


@case("VAL-003_joints_differ_from_state", "VAL-003", "101 pose type 1 sends joints that differ from the last "
      "getJointPositions")
def _val003(t: SyntheticTrace) -> None:
    t.open()
    t.event("state", "getJointPositions", [], JOINTS_RAD)
    t.event("state", "getToolPose", [], TOOL_POSE)
    wrong = [v + 0.01 for v in JOINTS_RAD]
    t.ask(f"101,1,0,1,{_deg(wrong)},{_tool_pose_wire(TOOL_POSE)}")


@case("VAL-004_moves_elsewhere", "VAL-004", "the move before the gripper switches on misses the point by 5 mm")
def _val004(t: SyntheticTrace) -> None:
    t.open()
    t.ask(START1)
    answers = t.fetch_all("102,1")
    t.event("call", "mm_get_vis_data", [1], [45], 1100)
    point = _point(answers[0], 1)
    t.event("call", "mm_get_pos", [1], [point, 0, 1], 1100)
    target = _arcs(point)
    target[0] += 0.005
    t.event("motion", "moveLine", [target, 1.2, 0.25, 0, 0])
    t.event("io", "setStandardDigitalOutput", [0, True])


@case("VAL-005_label_differs_from_model", "VAL-005", "with scene.json: the first point's label is 99, the "
      "fixture's is 1", attach_scene=True)
def _val005(t: SyntheticTrace) -> None:
    t.ask(START1)
    for batch in range(3):
        t.request("102,1")
        fields = _model(t).handle_frame(b"102,1\r").decode().rstrip("\r").split(",")
        if batch == 0:
            fields[11] = "99"
        t.response(",".join(fields))


# ------------------------------------------------------------------------------ TRC
@case("TRC-001_malformed_message", "TRC-001", "a frame message without text or b64 (the last on its channel)")
def _trc001(t: SyntheticTrace) -> None:
    _pick(t)
    writer = t.writer
    writer._write("/mm/robot_to_vision", {"conn": 1, "cmd": None, "status": None}, t._now())  # noqa: SLF001


@case("TRC-002_sequence_gap", "TRC-002", "a gap in the request channel's sequence numbers (a lost frame)")
def _trc002(t: SyntheticTrace) -> None:
    t.ask(START1)
    t.skip_sequence("request")
    t.fetch_all("102,1")


@case("TRC-003_truncated", "TRC-003", "a recording cut before its footer: TRUNCATED, findings up to the cut",
      truncate=True)
def _trc003(t: SyntheticTrace) -> None:
    _pick(t)
    t.mark_cut()
    t.ask(START3)


@case("TRC-004_time_goes_back", "TRC-004", "a response logged 5 ms before its request on the same connection")
def _trc004(t: SyntheticTrace) -> None:
    t.ask(START1)
    t.request("102,1")
    t.rewind_next(5_000_000)
    t.response(_model(t).handle_frame(b"102,1\r"))
    t.fetch_all("102,1")


@case("TRC-005_wrong_annotation", "TRC-005", "a response annotated status 1100 whose text says 1102")
def _trc005(t: SyntheticTrace) -> None:
    t.request(START1)
    t.annotate_next(101, 1100)
    t.response(_model(t).handle_frame((START1 + "\r").encode()))
