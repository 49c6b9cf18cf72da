"""Messages of the viewing channels (trace-format.md): foxglove.Log, PoseInFrame, PosesInFrame.

Foxglove's JSON encoding: a ``time`` is ``{"sec", "nsec"}``, an enum its integer, positions in
metres and orientations as unit quaternions ``{x, y, z, w}``, in the robot's ``base`` frame.
Two pose sources: ARCS poses (m, rad, RPY R = Rz·Ry·Rx) and Mech-Mind poses (mm, deg, in the
trace's Euler convention). Pure functions: no I/O.
"""
from __future__ import annotations

import math
from typing import Any, Sequence

from scipy.spatial.transform import Rotation

from ..protocol.poses import get_convention
from .format import LOG_LEVELS, POSE_FRAME

# ARCS RPY (R = Rz(rz)·Ry(ry)·Rx(rx)) is scipy's extrinsic "xyz" (docs/mm-library.md, "Requests").
ARCS_EULER_SEQ = "xyz"


def foxglove_time(log_time_ns: int) -> dict[str, int]:
    sec, nsec = divmod(int(log_time_ns), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def log_message(message: str, log_time_ns: int, *, level: int | str = "INFO", name: str = "",
                file: str = "", line: int = 0) -> dict[str, Any]:
    """A ``foxglove.Log``; ``level`` a LogLevel name or its value."""
    value = LOG_LEVELS.get(level) if isinstance(level, str) else level
    if value not in LOG_LEVELS.values():
        raise ValueError(f"level must be one of {list(LOG_LEVELS)} or 0-5, got {level!r}")
    return {"timestamp": foxglove_time(log_time_ns), "level": value, "message": str(message),
            "name": str(name), "file": str(file), "line": int(line)}


def _pose(position_m: Sequence[float], rotation: Rotation) -> dict[str, Any]:
    x, y, z, w = (float(v) for v in rotation.as_quat())   # scipy: scalar last, unit norm
    return {"position": {"x": float(position_m[0]), "y": float(position_m[1]), "z": float(position_m[2])},
            "orientation": {"x": x, "y": y, "z": z, "w": w}}


def arcs_pose(pose: Sequence[float]) -> dict[str, Any]:
    """An ARCS pose ``[x, y, z (m), rx, ry, rz (rad)]`` as a ``foxglove.Pose``."""
    return _pose(pose[:3], Rotation.from_euler(ARCS_EULER_SEQ, list(pose[3:6])))


def mech_mind_pose(pose: Sequence[float], euler: str = "sxyz") -> dict[str, Any]:
    """A wire pose ``[x, y, z (mm), a, b, c (deg)]`` in ``euler`` as a ``foxglove.Pose``."""
    seq = get_convention(euler).seq
    return _pose([v / 1000.0 for v in pose[:3]], Rotation.from_euler(seq, list(pose[3:6]), degrees=True))


def is_pose(values: Any) -> bool:
    """Six finite numbers: what a pose reader returned as its pose (else nothing is drawn)."""
    return (isinstance(values, list) and len(values) == 6
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values))


def pose_in_frame(pose: dict[str, Any], log_time_ns: int) -> dict[str, Any]:
    return {"timestamp": foxglove_time(log_time_ns), "frame_id": POSE_FRAME, "pose": pose}


def poses_in_frame(poses: list[dict[str, Any]], log_time_ns: int) -> dict[str, Any]:
    return {"timestamp": foxglove_time(log_time_ns), "frame_id": POSE_FRAME, "poses": list(poses)}
