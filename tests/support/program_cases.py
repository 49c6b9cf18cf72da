"""Helpers of the hand-written *program* rule boundary tests (STS-007/008, IDX-006/011, VAL-003/004):
conversations that interleave frames with robot-program events, fed to the checker in memory.

A *program* is a list of steps in file order, each either a ``(request, response)`` pair of frame
texts on connection 1 (``response`` None: unanswered), as in ``tests/support/in_memory.py``, or a
program event: a dict with the keys of trace-format.md's ``arcsmm.ProgramEvent`` (made with
:func:`call`, :func:`state`, :func:`motion`, :func:`io`). The records are the ones ``trace.reader``
reads from such a file: the event channel needs no announcement, ``check_trace`` feeds each
``/arcs/event`` message to the checker in file order like any other record.

Nothing here decides an expected finding: it builds records and reads the checker's verdicts.
"""
from __future__ import annotations

import math
from typing import Any, Iterable, Union

from arcsmm.conformance.check.engine import Checker
from arcsmm.conformance.check.findings import Finding
from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.trace.format import TOPIC_CONNECTION, TOPIC_PROGRAM_EVENT
from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord, ProgramEventRecord, TraceRecord

from .in_memory import STEP_NS, T0

Step = Union[tuple[str, Union[str, None]], dict[str, Any], str]

# A step that closes the connection and opens the next one (connection numbers 1, 2, ...), as the
# library does after a local communication failure (protocol.md §8). Events name the connection open.
RECONNECT = "reconnect"


# ------------------------------------------------------------------------------------ events
def event(kind: str, name: str, args: list[Any] | None = None, result: Any = None,
          g_mm_status: int | None = None, error: str | None = None, conn: int | None = 1) -> dict[str, Any]:
    """One ``arcsmm.ProgramEvent`` message (trace-format.md)."""
    return {"conn": conn, "kind": kind, "name": name, "args": list(args or []), "result": result,
            "g_mm_status": g_mm_status, "error": error}


def call(name: str, args: list[Any], result: Any, g_mm_status: int | None,
         error: str | None = None) -> dict[str, Any]:
    """An mm_* function returned: its arguments, its results, g_mm_status after it."""
    return event("call", name, args, result, g_mm_status, error)


def state(name: str, result: list[float]) -> dict[str, Any]:
    """A robot-state reader returned (ARCS units: m / rad)."""
    return event("state", name, [], result, conn=None)


def motion(name: str, target: list[float]) -> dict[str, Any]:
    """A motion to ``target`` (ARCS units: m / rad), with the usual speed arguments after it."""
    return event("motion", name, [list(target), 1.2, 0.25, 0, 0], conn=None)


def io(value: Any = True, name: str = "setStandardDigitalOutput", port: int = 0) -> dict[str, Any]:
    """An output switched (``value`` True: on, e.g. the gripper)."""
    return event("io", name, [port, value], conn=None)


# ------------------------------------------------------------------------------------ units
def arcs_pose(pose_mm_deg: list[float]) -> list[float]:
    """A Mech-Mind pose (mm, deg) in ARCS units (m, rad), the way a program converts it."""
    return [v / 1000.0 for v in pose_mm_deg[:3]] + [math.radians(v) for v in pose_mm_deg[3:]]


def arcs_joints(joints_deg: list[float]) -> list[float]:
    return [math.radians(v) for v in joints_deg]


def wire(values: Iterable[float]) -> str:
    """Pose values as frame fields."""
    return ",".join(repr(float(v)) for v in values)


# ------------------------------------------------------------------------------------ feed
def records(program: Iterable[Step]) -> list[TraceRecord]:
    """The records of a program: connection 1 opens, the steps in order (each RECONNECT closes the
    connection and opens the next), the last connection closes."""
    out: list[TraceRecord] = []
    now = T0
    conn = 1
    sequences = {"request": 0, "response": 0, "event": 0, "connection": 0}

    def tick() -> int:
        nonlocal now
        now += STEP_NS
        return now

    def frame(direction: str, text: str) -> None:
        sequences[direction] += 1
        out.append(FrameRecord.of(conn, direction, sequences[direction], tick(), (text + "\r").encode("latin-1")))

    def connection(kind: str) -> None:
        sequences["connection"] += 1
        out.append(ConnectionRecord(conn, kind, f"127.0.0.1:{40000 + conn}", TOPIC_CONNECTION,
                                    sequences["connection"], tick(), {}))

    connection("open")
    for step in program:
        if step == RECONNECT:
            connection("close")
            conn += 1
            connection("open")
            continue
        if isinstance(step, dict):
            sequences["event"] += 1
            event_conn = conn if step.get("conn") is not None else None
            out.append(ProgramEventRecord(event_conn, step["kind"], step["name"], list(step.get("args", [])),
                                          step.get("result"), step.get("g_mm_status"), step.get("error"),
                                          TOPIC_PROGRAM_EVENT, sequences["event"], tick(),
                                          dict(step, conn=event_conn)))
            continue
        assert not isinstance(step, str), step   # the one str step is RECONNECT
        request, response = step
        frame("request", request)
        if response is not None:
            frame("response", response)
    connection("close")
    return out


def check_program(program: Iterable[Step], profile: str = "2.2",
                  max_per_reply: int = 20) -> tuple[list[Finding], dict[str, str]]:
    """Every finding the checker gives for the program, in order, and each rule's result."""
    checker = Checker(cat.get_profile(profile), max_per_reply)
    findings: list[Finding] = []
    for record in records(program):
        findings.extend(checker.feed(record))
    findings.extend(checker.finish(complete=True))
    return findings, checker.rule_results()


def verdicts(program: Iterable[Step], rule: str, max_per_reply: int = 20, profile: str = "2.2") -> list[str]:
    """The verdicts of ``rule``'s findings for the program, in order."""
    findings, _ = check_program(program, profile, max_per_reply)
    return [f.verdict for f in findings if f.rule == rule]


def outcome(program: Iterable[Step], rule: str, max_per_reply: int = 20,
            profile: str = "2.2") -> tuple[list[str], str]:
    """``rule``'s finding verdicts and its result for the run (PASS when judged without a finding,
    INAPPLICABLE when it had nothing to judge)."""
    findings, results = check_program(program, profile, max_per_reply)
    return [f.verdict for f in findings if f.rule == rule], results[rule]


def without_events(program: Iterable[Step]) -> list[Step]:
    """The same conversation with the program channel left out: frames only."""
    return [step for step in program if not isinstance(step, dict)]


# ------------------------------------------------------------------------- starts and fetches
ZEROS = ",".join(["0.0"] * 6)
START_FRAMES = (f"101,1,0,0,{ZEROS}", "101,1102")                      # 101 for project 1, type 0
START_CALL = call("mm_start_vision", [1, 0, 0], [], 1102)
STARTED = [START_FRAMES, START_CALL]                                     # a successful Mech-Vision start
VIZ_STARTED = [(f"201,0,{ZEROS}", "201,2103"), call("mm_start_viz", [0], [], 2103)]


def pts(n: int, first: int = 1) -> list[list[float]]:
    """n distinct points, numbered from ``first``; valid both as a TCP pose (mm, deg) and as joints (deg)."""
    return [[100.0 + 5.0 * i, -50.0 - i, 200.0 + i, 170.0, 5.0, 90.0 - i] for i in range(first, first + n)]


# The fetch functions of protocol.md §8, each with the request it repeats, its arguments, how one
# reply of it reads (``points``: that reply's points, ``all_sent``, ``first``: the label of its first
# point), how many points one reply carries (None: up to the batch limit), the call's result for
# ``count`` points, the store reader of its points and the start it needs.
def _batch(head: str):
    def reply(points: list[list[float]], all_sent: int, first: int) -> str:
        entries = ",".join(f"{wire(p)},{first + k},0" for k, p in enumerate(points))
        return f"{head},{all_sent},{len(points)},0,{entries}"
    return reply


def _single(head: str, tail: str):
    def reply(points: list[list[float]], all_sent: int, first: int) -> str:
        (p,) = points
        return f"{head},{all_sent},{tail.format(pose=wire(p), label=first)}"
    return reply


FETCHES: dict[str, dict[str, Any]] = {
    # 102: x,y,z,a,b,c,label,8th per point
    "102": dict(function="mm_get_vis_data", args=[1], request="102,1", reply=_batch("102,1100"), per_reply=None,
                result=lambda n: [n], reader="mm_get_pos", start=STARTED, status=1100),
    # 105 wpPoseType 1: joint waypoints
    "105": dict(function="mm_get_vis_path", args=[1, 1], request="105,1,1", reply=_batch("105,1103"),
                per_reply=None, result=lambda n: [n, 0], reader="mm_get_jps", start=STARTED, status=1103),
    # 110: one point per reply, N = 0 custom data
    "110": dict(function="mm_get_dy_data", args=[1], request="110,1", reply=_single("110,1100", "0,{pose},{label}"),
                per_reply=1, result=lambda n: [n], reader="mm_get_dypos", start=STARTED, status=1100),
    # 111 wpPoseType 2: one TCP waypoint per reply, not a Vision Move one (isVM 0)
    "111": dict(function="mm_get_plan_data", args=[1, 2], request="111,1,2",
                reply=_single("111,1103", "0,{pose},1,0,50"), per_reply=1, result=lambda n: [n, 0],
                reader="mm_get_plan_pos", start=STARTED, status=1103),
    # 205 wpPoseType 1: joint waypoints of Mech-Viz
    "205": dict(function="mm_get_viz_data", args=[1], request="205,1", reply=_batch("205,2100"), per_reply=None,
                result=lambda n: [n, 0], reader="mm_get_jps", start=VIZ_STARTED, status=2100),
    # 210 format 1: one joint waypoint per reply (isVM 0)
    "210": dict(function="mm_get_plan_data", args=[0, 1], request="210,1",
                reply=_single("210,2100", "0,{pose},1,0,50"), per_reply=1, result=lambda n: [n, 0],
                reader="mm_get_plan_jps", start=VIZ_STARTED, status=2100),
}


def replies(family: str, points: list[list[float]], per_reply: int = 20, last_all_sent: int = 1) -> list[Step]:
    """The exchanges of a fetch delivering ``points`` in order, ``per_reply`` at most per reply
    (one for the one-per-reply families); the last reply carries ``last_all_sent``."""
    spec = FETCHES[family]
    size = spec["per_reply"] or per_reply
    chunks = [points[i:i + size] for i in range(0, len(points), size)]
    out: list[Step] = []
    first = 1
    for k, chunk in enumerate(chunks):
        all_sent = last_all_sent if k == len(chunks) - 1 else 0
        out.append((spec["request"], spec["reply"](chunk, all_sent, first)))
        first += len(chunk)
    return out


def fetch_call(family: str, returned: int, g_mm_status: int | None = None,
               error: str | None = None) -> dict[str, Any]:
    """The fetch function's call event returning ``returned`` points (g_mm_status: its success code
    unless given)."""
    spec = FETCHES[family]
    status = spec["status"] if g_mm_status is None else g_mm_status
    return call(spec["function"], list(spec["args"]), spec["result"](returned), status, error)


def fetched(family: str, points: list[list[float]], per_reply: int = 20) -> list[Step]:
    """A successful fetch of ``points``: its exchanges and its call returning their count."""
    return replies(family, points, per_reply) + [fetch_call(family, len(points))]


def failed_fetch(family: str = "102", code: int = 1002) -> list[Step]:
    """A fetch whose first reply is the error ``code``: its call returns 0 with g_mm_status = code."""
    spec = FETCHES[family]
    return [(spec["request"], f"{spec['request'].split(',')[0]},{code}"), fetch_call(family, 0, code)]


def read(reader: str, index: Any, point: list[float] | None, g_mm_status: int,
         dispatcher: str | None = None) -> dict[str, Any]:
    """A store reader's call event: ``point`` (None: nil, as for an index out of range) with the rest
    of what that reader returns (protocol.md §8)."""
    if point is None:
        result: list[Any] = [None]
    elif reader in ("mm_get_pos", "mm_get_jps"):
        result = [list(point), 0, 1]                       # pose, tool_id, label
    elif reader == "mm_get_dypos":
        result = [list(point), 1, []]                      # pose, label, custom_data
    else:
        result = [list(point), 1, 0, 50, [], []]           # pose, move_type, tool_id, speed, custom, plan
    if dispatcher is not None:
        return call(dispatcher, [reader, index], result, g_mm_status)
    return call(reader, [index], result, g_mm_status)


def write_trace(program: Iterable[Step], path: Any, profile: str = "2.2", max_per_reply: int = 20) -> None:
    """The same program as an MCAP file (``SyntheticTrace``, no vision model): to show that the
    in-memory feed gives the findings ``check_trace`` gives for the file."""
    from arcsmm.conformance.trace.synthetic import SyntheticTrace

    with SyntheticTrace(path, profile=profile, max_per_reply=max_per_reply, scene=None) as trace:
        trace.open()
        for step in program:
            if step == RECONNECT:
                trace.close()
                trace.open()
            elif isinstance(step, dict):
                trace.event(step["kind"], step["name"], list(step.get("args", [])), step.get("result"),
                            step.get("g_mm_status"), step.get("error"))
            else:
                assert not isinstance(step, str), step   # the one str step is RECONNECT
                request, response = step
                if response is None:
                    trace.request(request)
                else:
                    trace.ask(request, response)
        trace.close()
