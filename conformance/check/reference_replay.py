"""The reference vision model replayed along a trace, for STS-004 and VAL-005.

Each parsed request, in file order, goes to one ``VisionSystem`` (state shared by all
connections, time taken from the trace's log times); its response is what the observed one is
compared with. Value comparison lives here (floats within 1e-4, orientations as rotations).
"""
from __future__ import annotations

import math
from typing import Any, Sequence

from ..protocol import catalog as cat
from ..protocol import codec
from ..protocol import messages as m
from ..protocol.clock import SimulatedClock
from ..protocol.poses import rotation_angle_deg
from ..vision.scene import Scene
from ..vision.system import VisionSystem

FLOAT_TOLERANCE = 1e-4


class ReferenceReplay:
    def __init__(self, scene: Scene, profile: cat.Profile, max_per_reply: int) -> None:
        self.scene = scene
        self.clock = SimulatedClock(start_ns=0)   # reads the log time of the record replayed
        self.model = VisionSystem(self.scene, profile, clock=self.clock, max_per_reply=max_per_reply)
        self.profile = profile
        # For the certification fixture only what it prescribes is compared: no pose values.
        self.fixture_only = getattr(self.scene, "name", "") == "certification"

    def on_request(self, ex: Any, log_time_ns: int) -> None:
        """Ask the model; store its answer (and status) on the exchange."""
        self.clock.advance_to(log_time_ns)
        if ex.request is not None:
            expected = self.model.handle(ex.request)
            ex.expected = expected
            ex.expected_status = _status(expected, self.profile)
            return
        ex.expected_status = codec.frame_annotation(self.model.handle_frame(ex.req.data), "response")[1]

    def difference(self, expected: m.Response, observed: m.Response, request: m.Request,
                   skip: frozenset[str] = frozenset()) -> tuple[str, str] | None:
        """The first value where the observed response differs from the model's, or None; the
        fields named in ``skip`` are compared elsewhere."""
        if type(expected) is not type(observed):
            return type(expected).__name__, type(observed).__name__
        joints = m.waypoints_are_joints(request)
        for name, want, got in _values(expected, observed):
            if name in skip:
                continue
            problem = self._compare(name, want, got, joints)
            if problem is not None:
                return problem
        return None

    def _compare(self, name: str, want: Any, got: Any, joints: bool) -> tuple[str, str] | None:
        if name.endswith("pose") or name in ("flange", "joints"):
            if self.fixture_only:
                return None                 # the fixture prescribes no pose values
            return _pose_difference(name, want, got, joints or name == "joints")
        if name in ("custom", "plan") and self.fixture_only:
            want, got = len(want or ()), len(got or ())
            name = f"{name} count"
        if isinstance(want, (tuple, list)) and isinstance(got, (tuple, list)):
            if len(want) != len(got):
                return f"{name} with {len(want)} values", f"{len(got)} values"
            for i, (a, b) in enumerate(zip(want, got)):
                if not _same_number(a, b):
                    return f"{name}[{i}]={a}", f"{b}"
            return None
        if not _same_number(want, got):
            return f"{name}={want}", f"{got}"
        return None


def _status(response: m.Response, profile: cat.Profile) -> int | None:
    cmd = m.command_of(response)
    spec = cat.COMMANDS.get(cmd)
    if spec is not None and not spec.status_field:
        return None
    status = getattr(response, "status", None)
    if status is not None:
        return status
    return spec.success_code(profile) if spec is not None else None


def _values(expected: Any, observed: Any):
    """(name, expected, observed) for every compared attribute, points flattened."""
    for field_name in m.field_names(expected) or ():
        want, got = getattr(expected, field_name), getattr(observed, field_name)
        if field_name in ("points", "waypoints"):
            if len(want) != len(got):
                yield f"{field_name} count", len(want), len(got)
                return
            for i, (a, b) in enumerate(zip(want, got)):
                for name in m.field_names(a) or ():
                    yield f"{field_name}[{i}].{name}", getattr(a, name), getattr(b, name)
        elif field_name != "extra":
            yield field_name, want, got


def _same_number(a: Any, b: Any) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        try:
            return math.isclose(float(a), float(b), abs_tol=FLOAT_TOLERANCE)
        except (TypeError, ValueError):
            return str(a).strip() == str(b).strip()
    if a is None or b is None:
        return a is b
    return abs(float(a) - float(b)) <= FLOAT_TOLERANCE


def _pose_difference(name: str, want: Sequence[float], got: Sequence[float], joints: bool) -> tuple[str, str] | None:
    if len(want) != len(got):
        return f"{name} with {len(want)} values", f"{len(got)} values"
    if joints:
        if any(abs(a - b) > FLOAT_TOLERANCE for a, b in zip(want, got)):
            return f"{name}={list(want)}", f"{list(got)}"
        return None
    far = any(abs(a - b) > FLOAT_TOLERANCE for a, b in zip(want[:3], got[:3]))
    if far or rotation_angle_deg(want[3:6], got[3:6], "sxyz") > FLOAT_TOLERANCE:
        return f"{name}={list(want)}", f"{list(got)}"
    return None


__all__ = ["ReferenceReplay", "codec"]
