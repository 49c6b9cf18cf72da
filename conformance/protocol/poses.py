"""Pose conversions between Mech-Vision's quaternion poses and the wire's Euler angles.

Holds the brand → Euler convention table of protocol.md §2, the 180° flip about the pose's own
X axis that Mech-Vision applies before sending vision points, canonical Euler output and a
rotation comparison for checkers. Pure math on scipy ``Rotation``: no I/O, no scene knowledge.
"""
from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, Sequence

import numpy as np

if TYPE_CHECKING:
    from scipy.spatial.transform import Rotation


@functools.cache
def _rotation_class() -> "type[Rotation]":
    # scipy costs ~0.9 s to import; only a pose conversion or comparison pays it (not every check).
    from scipy.spatial.transform import Rotation
    return Rotation

# ----------------------------------------------------------------------------- conventions


# The axis sequences of CONVENTIONS, as scipy's Rotation spells them.
EulerSeq = Literal["xyz", "ZYX", "ZYZ"]


@dataclass(frozen=True)
class EulerConvention:
    """One Euler convention as scipy spells it (lower case = extrinsic/static, upper = intrinsic)."""
    name: str
    seq: EulerSeq
    lock_middle: tuple[float, ...]   # middle-angle values (deg) where the first and third axes align
    description: str

    @property
    def extrinsic(self) -> bool:
        return self.seq.islower()


CONVENTIONS: dict[str, EulerConvention] = {
    "sxyz": EulerConvention("sxyz", "xyz", (90.0, -90.0), "static X-Y-Z (R = Rz(c)·Ry(b)·Rx(a))"),
    "rzyx": EulerConvention("rzyx", "ZYX", (90.0, -90.0), "rotating Z-Y'-X'' (R = Rz(a)·Ry(b)·Rx(c))"),
    "rzyz": EulerConvention("rzyz", "ZYZ", (0.0, 180.0), "rotating Z-Y'-Z'' (R = Rz(a)·Ry(b)·Rz(c))"),
}
DEFAULT_CONVENTION = "sxyz"

# protocol.md §2: the wire's Euler convention follows the robot brand.
BRAND_CONVENTION: dict[str, str] = {
    "AUBO": "sxyz", "FANUC": "sxyz", "YASKAWA": "sxyz", "DOBOT": "sxyz", "JAKA": "sxyz", "ELITE": "sxyz",
    "ABB": "rzyx", "KUKA": "rzyx",
    "KAWASAKI": "rzyz",
}

# |middle angle − lock value| below this (deg) counts as gimbal lock. scipy's middle angle is
# only accurate to ~sqrt(eps) near the lock, so an exact comparison would miss real locks.
LOCK_TOLERANCE_DEG = 1e-5


@functools.cache
def _flip_x_180() -> Rotation:
    """The flip Mech-Vision applies so that the pose's Z points down the approach direction."""
    return _rotation_class().from_euler("x", 180.0, degrees=True)


def get_convention(name: str | EulerConvention | None = None) -> EulerConvention:
    if isinstance(name, EulerConvention):
        return name
    key = DEFAULT_CONVENTION if name is None else name
    if key.upper() in BRAND_CONVENTION:
        key = BRAND_CONVENTION[key.upper()]
    try:
        return CONVENTIONS[key]
    except KeyError:
        raise ValueError(f"unknown Euler convention {key!r} (known: {', '.join(CONVENTIONS)})") from None


# --------------------------------------------------------------------------------- angles
def _wrap(angle: float) -> float:
    """Angle into (−180, 180]; also as the wire shows it (6 decimals), so −179.9999999 → 180."""
    a = math.fmod(angle, 360.0)
    if a <= -180.0:
        a += 360.0
    elif a > 180.0:
        a -= 360.0
    if round(a, 6) == -180.0:
        a = 180.0
    return a + 0.0


def rotation_to_euler(rot: Rotation, convention: str | EulerConvention | None = None) -> tuple[float, float, float]:
    """A rotation → canonical Euler angles (deg): each in (−180, 180]; at gimbal lock the
    third angle is 0 and the first carries the whole rotation about the aligned axes."""
    conv = get_convention(convention)
    with warnings.catch_warnings():   # scipy warns at gimbal lock; handled below
        warnings.simplefilter("ignore", UserWarning)
        a, b, c = (float(v) for v in rot.as_euler(conv.seq, degrees=True))
    lock = next((v for v in conv.lock_middle if abs(_wrap(b - v)) < LOCK_TOLERANCE_DEG), None)
    if lock is None:
        return _wrap(a), _wrap(b), _wrap(c)
    # Gimbal lock: fix b at its lock value and c = 0, and solve the first angle from the
    # residual rotation, which is then a pure rotation about the first axis.
    mid = _rotation_class().from_euler(conv.seq[1], lock, degrees=True)
    residual = mid.inv() * rot if conv.extrinsic else rot * mid.inv()
    a = math.degrees(float(residual.as_rotvec()["xyz".index(conv.seq[0].lower())]))
    return _wrap(a), _wrap(lock), 0.0


def euler_to_rotation(angles: Sequence[float], convention: str | EulerConvention | None = None) -> Rotation:
    conv = get_convention(convention)
    return _rotation_class().from_euler(conv.seq, [float(v) for v in angles], degrees=True)


def canonical_euler(angles: Sequence[float], convention: str | EulerConvention | None = None) -> tuple[float, float, float]:
    """The canonical triple for the rotation that ``angles`` describe."""
    return rotation_to_euler(euler_to_rotation(angles, convention), convention)


# ---------------------------------------------------------------------------------- poses
def _quat_rotation(qw: float, qx: float, qy: float, qz: float) -> Rotation:
    q = np.array([qw, qx, qy, qz], dtype=float)
    norm = float(np.linalg.norm(q))
    if not math.isfinite(norm) or norm < 1e-9:
        raise ValueError(f"quaternion {tuple(q)} has no direction (norm {norm})")
    return _rotation_class().from_quat(q / norm, scalar_first=True)


def vision_pose_to_wire(pose: Sequence[float], convention: str | EulerConvention | None = None,
                        flip: bool = True) -> tuple[float, ...]:
    """Mech-Vision ``[x, y, z, qw, qx, qy, qz]`` (mm) → wire ``(x, y, z, a, b, c)`` (mm, deg).

    The pose is first rotated 180° about its own X axis (``flip``), as Mech-Vision does before
    sending vision points (protocol.md §2); the position is unchanged by that rotation.
    """
    if len(pose) != 7:
        raise ValueError(f"a quaternion pose has 7 values, got {len(pose)}")
    x, y, z, qw, qx, qy, qz = (float(v) for v in pose)
    rot = _quat_rotation(qw, qx, qy, qz)
    if flip:
        rot = rot * _flip_x_180()            # right-multiplied: about the pose's own (body) X axis
    return (x + 0.0, y + 0.0, z + 0.0, *rotation_to_euler(rot, convention))


def vision_poses_to_wire(poses: Sequence[Sequence[float]], convention: str | EulerConvention | None = None,
                         flip: bool = True) -> list[tuple[float, ...]]:
    return [vision_pose_to_wire(p, convention, flip) for p in poses]


def wire_pose_to_vision(pose: Sequence[float], convention: str | EulerConvention | None = None,
                        flip: bool = True) -> tuple[float, ...]:
    """The inverse of :func:`vision_pose_to_wire`: ``(x, y, z, a, b, c)`` → ``[x, y, z, qw, qx, qy, qz]``
    with qw ≥ 0 (a quaternion and its negation are the same rotation)."""
    if len(pose) != 6:
        raise ValueError(f"a wire pose has 6 values, got {len(pose)}")
    x, y, z = (float(v) for v in pose[:3])
    rot = euler_to_rotation(pose[3:], convention)
    if flip:
        rot = rot * _flip_x_180().inv()
    q = rot.as_quat(scalar_first=True)
    if next(v for v in q if v != 0) < 0:    # a unit quaternion has one: qw, else the first of qx, qy, qz
        q = -q
    return (x, y, z, *(float(v) + 0.0 for v in q))


def rotation_angle_deg(euler_a: Sequence[float], euler_b: Sequence[float],
                       convention: str | EulerConvention | None = None) -> float:
    """The angle (deg) of the rotation that takes orientation ``a`` to orientation ``b``."""
    ra = euler_to_rotation(euler_a, convention)
    rb = euler_to_rotation(euler_b, convention)
    return math.degrees(float((ra.inv() * rb).magnitude()))


def same_rotation(euler_a: Sequence[float], euler_b: Sequence[float], tol_deg: float = 1e-3,
                  convention: str | EulerConvention | None = None) -> bool:
    """Whether two Euler triples describe the same orientation within ``tol_deg`` — the way
    checkers compare orientations (protocol.md §2), never triple by triple."""
    return rotation_angle_deg(euler_a, euler_b, convention) <= tol_deg
