"""A fixed, invertible toy kinematic model for the simulated ARCS runtime (ARCS units: m, rad).

It exists so that joints, flange pose and TCP pose stay mutually consistent in a simulation; it
is not the geometry of any AUBO arm and must not be used to judge reachability of a real cell.
Poses are ``[x, y, z, rx, ry, rz]`` with R = Rz(rz)·Ry(ry)·Rx(rx). Pure: no I/O, no clock.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

Pose = list[float]
Matrix = list[list[float]]

_GIMBAL_EPS = 1e-9


def wrap_angle(a: float) -> float:
    """Angle in (-pi, pi]."""
    a = math.fmod(a + math.pi, 2.0 * math.pi)
    if a <= 0.0:
        a += 2.0 * math.pi
    return a - math.pi


def rpy_to_matrix(rx: float, ry: float, rz: float) -> Matrix:
    ca, sa = math.cos(rx), math.sin(rx)
    cb, sb = math.cos(ry), math.sin(ry)
    cc, sc = math.cos(rz), math.sin(rz)
    return [
        [cc * cb, cc * sb * sa - sc * ca, cc * sb * ca + sc * sa],
        [sc * cb, sc * sb * sa + cc * ca, sc * sb * ca - cc * sa],
        [-sb, cb * sa, cb * ca],
    ]


def matrix_to_rpy(m: Matrix) -> tuple[float, float, float]:
    """Canonical RPY: ry in [-pi/2, pi/2]; at gimbal lock rz = 0 (protocol.md §2 decision)."""
    sb = max(-1.0, min(1.0, -m[2][0]))
    ry = math.asin(sb)
    if abs(abs(sb) - 1.0) < _GIMBAL_EPS:
        return math.atan2(-m[1][2], m[1][1]), ry, 0.0
    return math.atan2(m[2][1], m[2][2]), ry, math.atan2(m[1][0], m[0][0])


def _matmul(a: Matrix, b: Matrix) -> Matrix:
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def _transpose(a: Matrix) -> Matrix:
    return [[a[j][i] for j in range(3)] for i in range(3)]


def compose(a: Sequence[float], b: Sequence[float]) -> Pose:
    """Pose a·b (b expressed in a's frame)."""
    ra, rb = rpy_to_matrix(*a[3:6]), rpy_to_matrix(*b[3:6])
    p = [a[i] + sum(ra[i][k] * b[k] for k in range(3)) for i in range(3)]
    return _clean(p + list(matrix_to_rpy(_matmul(ra, rb))))


def invert(a: Sequence[float]) -> Pose:
    rt = _transpose(rpy_to_matrix(*a[3:6]))
    p = [-sum(rt[i][k] * a[k] for k in range(3)) for i in range(3)]
    return _clean(p + list(matrix_to_rpy(rt)))


def _clean(values: list[float]) -> Pose:
    """Fold -0.0 to 0.0 (adding +0.0 does exactly that) so traces never show "-0.0"."""
    return [v + 0.0 for v in values]


@dataclass(frozen=True)
class ToyArm:
    """Flange position = origin + gain·(q1, q2, q3); flange RPY = (q4, q5, q6) wrapped.

    Exactly invertible, so moveLine can set a TCP pose and a joint vector that agree.
    """

    origin: tuple[float, float, float] = (0.4, 0.0, 0.4)
    gain_m_per_rad: float = 0.2
    joint_limit_rad: float = 2.0 * math.pi
    home: tuple[float, ...] = field(default=(0.0, 0.0, 0.0, math.pi, 0.0, 0.0))

    def flange_pose(self, q: Sequence[float]) -> Pose:
        pos = [self.origin[i] + self.gain_m_per_rad * q[i] for i in range(3)]
        # Through a matrix so the triple is canonical, as a controller reports it.
        return _clean(pos + list(matrix_to_rpy(rpy_to_matrix(q[3], q[4], q[5]))))

    def joints_for_flange(self, pose: Sequence[float], near: Sequence[float]) -> list[float] | None:
        """Joints reaching a flange pose, wrist joints chosen nearest to ``near``; None if out of reach."""
        q = [(pose[i] - self.origin[i]) / self.gain_m_per_rad for i in range(3)]
        rpy = matrix_to_rpy(rpy_to_matrix(*pose[3:6]))
        for i, angle in enumerate(rpy):
            ref = near[3 + i]
            q.append(angle + 2.0 * math.pi * round((ref - angle) / (2.0 * math.pi)))
        if any(abs(v) > self.joint_limit_rad for v in q):
            return None
        return q
