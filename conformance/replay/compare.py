"""Compare a new frame with the recorded one: which rule a difference falls under, and how it reads.

Responses (``replay --against``): echo → FRM-004, status → STS-004, all-sent flag → IDX-003, point or
waypoint count → IDX-002, anything else → VAL-005. Requests (``replay --serve``): a divergence.
Values are compared as parsed numbers (formatting is the checker's business), pose positions and
joints within a tolerance, orientations as rotations. Pure: no I/O, no findings objects.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, Sequence

from ..protocol import codec
from ..protocol import messages as m
from ..protocol.framing import show_frame
from ..protocol.poses import rotation_angle_deg

# "Exact" still compares orientations as rotations (protocol.md §2: never triple by triple), so
# (180, 0, 0) equals (-180, 0, 0); 1e-6 deg lies below the wire's 6-decimal resolution.
EXACT_ROTATION_DEG = 1e-6


@dataclass(frozen=True)
class Mismatch:
    """One difference between what was recorded and what came now, under its rule."""
    rule: str
    expected: str          # the recorded side
    observed: str          # the new side


# ------------------------------------------------------------------------- pose kinds
def _waypoint_kind(request: m.Request | None) -> str:
    """How a path reply's poses read: joints or a TCP pose, from the request that asked."""
    if isinstance(request, (m.GetVisionPath, m.GetVizPath, m.GetVisionPlanPath, m.GetVizPlanData)):
        return "joints" if m.waypoints_are_joints(request) else "tcp"
    return "joints"  # unknown: compare plainly, value by value


def _start_pose_kind(request: m.StartVision | m.StartViz) -> str:
    if isinstance(request, m.StartVision):
        return {1: "joints+tcp" if len(request.pose) == 12 else "joints", 2: "tcp", 3: "joints"}.get(
            request.pose_type, "plain")
    return {1: "joints+tcp", 2: "joints"}.get(request.pose_type, "plain")


class _Compare:
    """Field-by-field comparison of two typed messages; the first difference wins."""

    def __init__(self, tolerance: float | None, convention: str) -> None:
        self.tolerance = tolerance
        self.convention = convention

    def numbers(self, a: Sequence[Any], b: Sequence[Any], tol: float | None) -> bool:
        if len(a) != len(b):
            return False
        for x, y in zip(a, b):
            if tol is None:
                if x != y:
                    return False
            elif not (isinstance(x, (int, float)) and isinstance(y, (int, float))) or \
                    not math.isfinite(x - y) or abs(x - y) > tol:
                return False
        return True

    def pose(self, a: Sequence[float], b: Sequence[float], kind: str) -> bool:
        if len(a) != len(b):
            return False
        if kind == "joints+tcp" and len(a) == 12:
            return self.pose(a[:6], b[:6], "joints") and self.pose(a[6:], b[6:], "tcp")
        if kind == "tcp" and len(a) == 6:
            if not self.numbers(a[:3], b[:3], self.tolerance):
                return False
            try:
                angle = rotation_angle_deg(a[3:], b[3:], self.convention)
            except ValueError:          # not finite: the checker's VAL-001 says why
                return list(a[3:]) == list(b[3:])
            return angle <= (EXACT_ROTATION_DEG if self.tolerance is None else self.tolerance)
        return self.numbers(a, b, self.tolerance)

    def value(self, name: str, a: Any, b: Any, kind: str) -> str | None:
        """None when equal, else a description of where they differ."""
        names = m.field_names(a)           # a message or a point (before the tuple tests: a point is one)
        if names is not None and type(a) is type(b):
            for field_name in names:
                where = self.value(field_name, getattr(a, field_name), getattr(b, field_name), kind)
                if where is not None:
                    return where
            return None
        if name in ("pose", "flange", "joints") and isinstance(a, tuple) and isinstance(b, tuple):
            pose_kind = {"flange": "tcp", "joints": "joints"}.get(name, kind)
            return None if self.pose(a, b, pose_kind) else name
        if isinstance(a, tuple) and isinstance(b, tuple) and a and m.field_names(a[0]) is not None:
            if len(a) != len(b):
                return f"{name} count"
            for i, (x, y) in enumerate(zip(a, b), start=1):
                where = self.value(name, x, y, kind)
                if where is not None:
                    return f"{_singular(name)} {i} {where}"
            return None
        return None if a == b else name


def _singular(name: str) -> str:
    return {"points": "point", "waypoints": "waypoint"}.get(name, name)


def _value_of(message: Any, where: str) -> str:
    """The value a difference description points at, for the finding's text."""
    parts = where.split(" ")
    obj: Any = message
    i = 0
    while i < len(parts) and obj is not None:
        part = parts[i]
        if part in ("point", "waypoint") and i + 1 < len(parts) and parts[i + 1].isdigit():
            items = getattr(obj, "points", None) or getattr(obj, "waypoints", None) or ()
            index = int(parts[i + 1]) - 1
            obj = items[index] if 0 <= index < len(items) else None
            i += 2
            continue
        if part == "count":
            return str(len(obj)) if isinstance(obj, tuple) else "?"
        obj = getattr(obj, part, None)
        i += 1
        if i < len(parts) and parts[i] == "count":
            return str(len(obj)) if isinstance(obj, tuple) else "?"
    if isinstance(obj, tuple):
        return "(" + ", ".join(_number(v) for v in obj) + ")"
    return _number(obj)


def _number(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)
    return str(value)


# --------------------------------------------------------------------------- responses
def compare_response(request: bytes, recorded: bytes, new: bytes, profile: str,
                     tolerance: float | None = None, convention: str = "sxyz") -> Mismatch | None:
    """The one finding-worthy difference between a recorded response and a new one, or None."""
    if recorded == new:
        return None
    old_text, new_text = show_frame(recorded), show_frame(new)
    rec_cmd, rec_status = codec.frame_annotation(recorded, "response")
    new_cmd, new_status = codec.frame_annotation(new, "response")
    if rec_cmd != new_cmd:
        return Mismatch("FRM-004", f"echo {rec_cmd} (recorded {old_text})",
                        f"echo {new_cmd} ({new_text})")
    if rec_status != new_status:
        return Mismatch("STS-004", f"status {rec_status} (recorded {old_text})",
                        f"status {new_status} ({new_text})")
    parsed_request = _parse_request(request, profile)
    rec = _parse_response(recorded, profile, parsed_request)
    now = _parse_response(new, profile, parsed_request)
    if rec is None or now is None or type(rec) is not type(now):
        # One side does not parse as its layout: the checker names the framing rule; here the
        # content simply differs.
        return Mismatch("VAL-005", f"recorded {old_text}", new_text)
    rec_all_sent, now_all_sent = getattr(rec, "all_sent", None), getattr(now, "all_sent", None)
    if rec_all_sent != now_all_sent:
        return Mismatch("IDX-003", f"all-sent {rec_all_sent} (recorded {old_text})",
                            f"all-sent {now_all_sent} ({new_text})")
    for items in ("points", "waypoints"):
        a, b = getattr(rec, items, None), getattr(now, items, None)
        if a is not None and b is not None and len(a) != len(b):   # the same type: both or neither
            return Mismatch("IDX-002", f"{len(a)} {items} (recorded {old_text})",
                            f"{len(b)} {items} ({new_text})")
    cmp = _Compare(tolerance, convention)
    where = cmp.value("", rec, now, _waypoint_kind(parsed_request) if hasattr(rec, "waypoints")
                      or isinstance(rec, m.PlanWaypoint) else "tcp")
    if where is None:
        return None  # equal as values (e.g. 180.0 vs 180, or within the tolerance)
    return Mismatch("VAL-005", f"{where} {_value_of(rec, where)} (recorded {old_text})",
                    f"{where} {_value_of(now, where)} ({new_text})")


# ---------------------------------------------------------------------------- requests
def compare_request(recorded: bytes, new: bytes, profile: str, tolerance: float | None = None,
                    convention: str = "sxyz") -> Mismatch | None:
    """Whether a client's request diverges from the recorded one (``rule`` is left empty: the
    caller names it). Pose values of 101/201/701 compare within the tolerance."""
    if recorded == new:
        return None
    old_text, new_text = show_frame(recorded), show_frame(new)
    rec = _parse_request(recorded, profile)
    now = _parse_request(new, profile)
    if rec is None or now is None or type(rec) is not type(now):
        return Mismatch("", old_text, new_text)
    cmp = _Compare(tolerance, convention)
    if isinstance(rec, (m.StartVision, m.StartViz)) and isinstance(now, type(rec)):
        if rec.pose_type != now.pose_type:
            return Mismatch("", f"pose type {rec.pose_type} ({old_text})",
                            f"pose type {now.pose_type} ({new_text})")
        where = cmp.value("", dataclasses.replace(rec, pose=()), dataclasses.replace(now, pose=()), "plain")
        if where is None and not cmp.pose(rec.pose, now.pose, _start_pose_kind(rec)):
            where = "pose"
    else:
        where = cmp.value("", rec, now, "plain")
    if where is None:
        return None
    return Mismatch("", f"{where} {_value_of(rec, where)} ({old_text})",
                    f"{where} {_value_of(now, where)} ({new_text})")


# ------------------------------------------------------------------------------ parsing
def _parse_request(data: bytes, profile: str) -> m.Request | None:
    try:
        return codec.parse_request(data, profile, tolerant=True)
    except codec.FrameError:
        return None


def _parse_response(data: bytes, profile: str, request: m.Request | None) -> m.Response | None:
    try:
        return codec.parse_response(data, profile, request, tolerant=True)
    except codec.FrameError:
        return None
