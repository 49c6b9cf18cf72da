"""VAL rules: pose values on the wire and in the program (protocol.md §2, rules.md VAL-001..005).

Ranges and zero poses of requests and replies, the sent pose against the program's state reads,
the motion to a fetched point, and (last, precedence 5) the reference model's values.
"""
from __future__ import annotations

import math
from typing import Sequence

from ...protocol import messages as m
from ...trace.records import ProgramEventRecord
from ..context import Exchange, RuleContext
from ..observed_vision import VmCheck
from ..observed_program import START_CALLS, _switches_on, motion_difference, motion_matches
from ...protocol.library_calls import Call
from ...protocol.poses import rotation_angle_deg
from ...protocol.framing import show_frame

ANGLE_LIMIT = 360.0
VAL003_MM = 0.01
VAL003_DEG = 0.001


# The requests that carry a pose (every other one has nothing for VAL-001..003: _request_parts gives
# no part and on_request's pose-type tests do not apply).
_POSED_REQUESTS = (m.StartVision, m.StartViz, m.AutoCalibrate)


# ------------------------------------------------------------------------------ helpers
def _request_parts(r: m.Request | None) -> list[tuple[str, tuple[float, ...]]]:
    # The pose's length is its layout's for the pose type (catalog: 6 or 12 values; 1.6's type 1, six).
    if isinstance(r, m.StartVision):
        if r.pose_type == 1:
            joints, flange = r.pose[:6], r.pose[6:]
            return [("joints", joints)] + ([("tcp", flange)] if flange else [])
        if r.pose_type == 2:
            return [("tcp", r.pose)]
        if r.pose_type == 3:
            return [("joints", r.pose)]
    if isinstance(r, m.StartViz):
        if r.pose_type == 1:
            return [("joints", r.pose[:6]), ("tcp", r.pose[6:])]
        if r.pose_type == 2:
            return [("joints", r.pose)]
    if isinstance(r, m.AutoCalibrate):
        return [("tcp", r.flange), ("joints", r.joints)]
    return []


def _response_parts(request: m.Request, response: m.Response) -> list[tuple[str, tuple[float, ...]]]:
    kind = "joints" if m.waypoints_are_joints(request) else "tcp"
    if isinstance(response, m.VisionPoints):
        return [("tcp", p.pose) for p in response.points]
    if isinstance(response, m.PathBatch):
        return [(kind, w.pose) for w in response.waypoints]
    if isinstance(response, m.CustomPoint):
        return [("tcp", response.pose)]
    if isinstance(response, m.PlanWaypoint):
        return [(kind, response.pose)]
    if isinstance(response, m.CalibrationStep):
        return [("tcp", response.flange), ("joints", response.joints)]
    return []


def _range_problem(parts: Sequence[tuple[str, Sequence[float]]]) -> str | None:
    """VAL-001, as rules.md says it: every pose value is finite; joint values within +-360 degrees;
    Euler angles within +-360 degrees. The first problem found, or None."""
    for kind, values in parts:
        if not all(map(math.isfinite, values)):
            return f"non-finite value in {list(values)}"
        angles = values if kind == "joints" else values[3:]     # a Cartesian pose: x, y, z, then its angles
        if angles and not (-ANGLE_LIMIT <= min(angles) and max(angles) <= ANGLE_LIMIT):
            what = "joint values" if kind == "joints" else "Euler angles"
            return f"{what} {list(angles)} not all within ±360°"
    return None


# ------------------------------------------------------------------------------- requests
def on_request(ctx: RuleContext, ex: Exchange) -> None:
    request, rec = ex.request, ex.req
    if not isinstance(request, _POSED_REQUESTS):
        return          # most requests (every fetch): no pose, asked once instead of four times
    parts = _request_parts(request)
    if parts:
        ctx.judged("VAL-001")
        problem = _range_problem(parts)
        if problem is not None:
            ctx.report("VAL-001", rec, "finite pose values, joints and Euler angles within ±360°",
                       f"{problem}: {show_frame(rec.data)}", exchange=ex)
    if isinstance(request, (m.StartVision, m.StartViz)):
        if request.pose_type == 0:
            ctx.judged("VAL-002")
            if any(v != 0 for v in request.pose) or len(request.pose) != 6:
                ctx.report("VAL-002", rec, "six zeros for pose type 0", show_frame(rec.data), exchange=ex)
        _sent_pose_vs_state(ctx, ex)


def _sent_pose_vs_state(ctx: RuleContext, ex: Exchange) -> None:
    """VAL-003 (current position / flange pose) against the last state reads before the request."""
    request, prog = ex.request, ctx.program
    current = (isinstance(request, m.StartVision) and request.pose_type in (1, 2)) or \
        (isinstance(request, m.StartViz) and request.pose_type == 1)
    if not current:
        return
    for kind, values in _request_parts(request):
        if kind == "joints" and prog.last_joints is not None:
            ctx.judged("VAL-003")
            state = [math.degrees(v) for v in prog.last_joints]
            if any(abs(a - b) > VAL003_DEG for a, b in zip(values, state)):
                ctx.report("VAL-003", ex.req, f"joints {_fmt(state)} (getJointPositions, deg)",
                           show_frame(ex.req.data), exchange=ex)
                return
        elif kind == "tcp" and prog.last_tool_pose is not None:
            ctx.judged("VAL-003")
            tool = prog.last_tool_pose
            state = [v * 1000.0 for v in tool[:3]] + [math.degrees(v) for v in tool[3:]]
            far = any(abs(a - b) > VAL003_MM for a, b in zip(values[:3], state[:3]))
            if far or rotation_angle_deg(values[3:], state[3:], "sxyz") > VAL003_DEG:
                ctx.report("VAL-003", ex.req, f"flange pose {_fmt(state)} (getToolPose, mm/deg)",
                           show_frame(ex.req.data), exchange=ex)
                return


def _fmt(values: Sequence[float]) -> str:
    return "[" + ", ".join(f"{v:.4f}" for v in values) + "]"


# ------------------------------------------------------------------------------ responses
def on_response(ctx: RuleContext, ex: Exchange) -> None:
    request, response, rec = ex.request, ex.response, ex.resp
    # The engine runs this on a parsed request and a parsed response that arrived.
    assert request is not None and response is not None and rec is not None
    parts = _response_parts(request, response)
    if parts:
        ctx.judged("VAL-001")
        problem = _range_problem(parts)
        if problem is not None:
            ctx.report("VAL-001", rec, "finite pose values, joints and Euler angles within ±360°",
                       f"{problem}: {show_frame(rec.data)[:120]}", exchange=ex)
    if ctx.replay is not None and ex.expected is not None:
        if ex.claimed:
            return        # precedence 5: VAL-005 only for what no other rule covers
        ctx.judged("VAL-005")
        check = _pending_vision_move(ctx, ex)
        skip: frozenset[str] = frozenset()
        if check is not None:
            # IDX-004 judges this position when the fetch completes; VAL-005 compares it then, where
            # IDX-004 did not report it (after_response).
            assert isinstance(ex.expected, m.PathBatch)   # _pending_vision_move's own test
            check.model_position = ex.expected.vision_move_pos
            skip = _VISION_MOVE_FIELD
        difference = ctx.replay.difference(ex.expected, response, request, skip)
        if difference is not None:
            _report_difference(ctx, ex, *difference)


_VISION_MOVE_FIELD = frozenset({"vision_move_pos"})


def _pending_vision_move(ctx: RuleContext, ex: Exchange) -> VmCheck | None:
    """The IDX-004 check waiting on this reply's Vision Move position, if there is one."""
    if not isinstance(ex.expected, m.PathBatch) or not isinstance(ex.response, m.PathBatch) or ex.request is None:
        return None
    cycle = ctx.vision.cycle_of(ex.request)
    checks = cycle.vm_checks if cycle is not None else ()
    return checks[-1] if checks and checks[-1].ref is ex else None


def _report_difference(ctx: RuleContext, ex: Exchange, expected: str, observed: str) -> None:
    assert ex.resp is not None          # a difference is found in a response that arrived
    ctx.report("VAL-005", ex.resp, f"{expected} (reference model)", f"{observed} in {show_frame(ex.resp.data)[:120]}",
               index=ex.resp_index, exchange=ex)


def after_response(ctx: RuleContext, ex: Exchange) -> None:
    """When a fetch completed and IDX-004 judged its Vision Move positions: VAL-005 for a position
    IDX-004 did not report that differs from the reference model's (one observation, one finding)."""
    if ctx.replay is None or not isinstance(ex.response, m.PathBatch) or ex.request is None:
        return
    cycle = ctx.vision.cycle_of(ex.request)
    if cycle is None or cycle.fetch_open:
        return
    for check in cycle.vm_checks:
        ref = check.ref
        if check.model_position is None or check.model_position == check.position or "IDX-004" in ref.claimed:
            continue
        if "VAL-005" not in ref.claimed:
            _report_difference(ctx, ref, f"vision_move_pos={check.model_position}", f"{check.position}")


# ------------------------------------------------------------------------- program events
def on_event(ctx: RuleContext, rec: ProgramEventRecord, call: Call | None) -> None:
    """``call``: the resolved mm_* call of a ``call`` event, else None."""
    prog = ctx.program
    if call is not None:
        if call.name in START_CALLS and prog.pending_start is not None:
            cmd, sent = prog.pending_start
            position = 3 if call.name == "mm_start_vision" else 1
            given = call.args[position] if len(call.args) > position else None
            if isinstance(given, list) and len(given) == 6:
                ctx.judged("VAL-003")
                if any(not isinstance(g, (int, float)) or abs(g - s) > VAL003_DEG for g, s in zip(given, sent)):
                    ctx.report("VAL-003", rec, f"the joints passed to {call.name}: {given}",
                               f"{cmd} sent {list(sent)}", side="robot")
    elif rec.kind == "io" and _switches_on(list(rec.args)):
        # VAL-004, concretely: the move that precedes the gripper switching on equals the point.
        if prog.point is None or prog.motion is None:
            return
        name, args, motion_record = prog.motion
        match = motion_matches(prog.point, name, args)
        if match is None:
            return
        ctx.judged("VAL-004")
        if not match:
            # On the motion's own record (the cause), in the point's units with the difference.
            unit = "joints (deg)" if prog.point.joints else "pose (mm, deg)"
            ctx.report("VAL-004", motion_record, f"{name} to the fetched {unit} {list(prog.point.pose)}",
                       f"{motion_difference(prog.point, name, args)}; then {rec.name}({rec.args})", side="robot")
