"""Pose conversions: quaternion → wire Euler after the 180° flip about X, canonical form, inverse."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as hs
from scipy.spatial.transform import Rotation

from arcsmm.conformance.protocol import poses

S = math.sqrt(0.5)
finite = hs.floats(-2000, 2000, allow_nan=False, allow_infinity=False)
angle = hs.floats(-360, 360, allow_nan=False, allow_infinity=False)
quat = hs.tuples(*[hs.floats(-1, 1, allow_nan=False)] * 4).filter(lambda q: np.linalg.norm(q) > 0.1)


def test_identity_quaternion_becomes_180_0_0_after_the_flip():
    assert poses.vision_pose_to_wire([10, -20, 30.5, 1, 0, 0, 0]) == (10.0, -20.0, 30.5, 180.0, 0.0, 0.0)


def test_identity_without_flip_is_zero_angles():
    assert poses.vision_pose_to_wire([0, 0, 0, 1, 0, 0, 0], flip=False) == (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


def test_90_degree_yaw_keeps_yaw_in_c_after_the_flip():
    x, y, z, a, b, c = poses.vision_pose_to_wire([1, 2, 3, S, 0, 0, S])
    assert (x, y, z) == (1, 2, 3)
    assert a == pytest.approx(180.0) and b == pytest.approx(0.0, abs=1e-9) and c == pytest.approx(90.0)


def test_flip_is_about_the_pose_own_x_axis_not_the_base_x_axis():
    # A 90° yaw then the body-X flip: the object's X axis (now base Y) is the flip axis,
    # so the result is Rz(90)·Rx(180), not Rx(180)·Rz(90) (which would be a yaw of −90).
    wire = poses.vision_pose_to_wire([0, 0, 0, S, 0, 0, S])
    expected = Rotation.from_euler("z", 90, degrees=True) * Rotation.from_euler("x", 180, degrees=True)
    got = Rotation.from_euler("xyz", wire[3:], degrees=True)
    assert (expected.inv() * got).magnitude() < 1e-9


def test_a_non_unit_quaternion_is_normalised_and_a_zero_one_refused():
    assert poses.vision_pose_to_wire([0, 0, 0, 2, 0, 0, 0]) == (0.0, 0.0, 0.0, 180.0, 0.0, 0.0)
    with pytest.raises(ValueError):
        poses.vision_pose_to_wire([0, 0, 0, 0, 0, 0, 0])


# How far the wire pose may turn from the quaternion's rotation: within LOCK_TOLERANCE_DEG of gimbal
# lock the canonical form snaps the middle angle onto the lock (by design, poses.rotation_to_euler),
# which turns the pose by up to that much. Elsewhere only scipy's as_euler rounding, which is not
# always below 1e-9 degrees: for q = (0, 0, 1e-9, 1) it drops the 2e-9 rad tilt (1.1e-7 degrees; the
# example below). AS_EULER_PRECISION_DEG, sqrt(machine epsilon) radians, bounds that and stays
# below the wire's resolution (numbers.MAX_DECIMALS = 6: 1e-6 degrees), so every turn the wire
# could carry is still caught.
AS_EULER_PRECISION_DEG = math.degrees(math.sqrt(np.finfo(float).eps))
WIRE_POSE_TOLERANCE_DEG = poses.LOCK_TOLERANCE_DEG + AS_EULER_PRECISION_DEG


@settings(max_examples=60, deadline=None)
@given(finite, finite, finite, quat)
@example(0.0, 0.0, 0.0, (1.0, 0.0, 1.0, 5.96e-08))     # a pitch of 90 - 3.4e-6 degrees (snapped onto 90)
@example(0.0, 0.0, 0.0, (0.5, 0.5, 0.5, 0.5))
@example(0.0, 0.0, 0.0, (0.0, 0.0, 1e-09, 1.0))       # as_euler drops a 2e-9 rad tilt (see above)
def test_wire_pose_matches_scipy_rotation_of_flipped_quaternion(x, y, z, q):
    wire = poses.vision_pose_to_wire([x, y, z, *q])
    expected = Rotation.from_quat(np.array(q) / np.linalg.norm(q), scalar_first=True) * Rotation.from_euler(
        "x", 180, degrees=True)
    got = Rotation.from_euler("xyz", wire[3:], degrees=True)
    turned = math.degrees((expected.inv() * got).magnitude())   # rotations compared, not angles
    near_lock = abs(abs(wire[4]) - 90.0) < 1e-9
    assert turned < (WIRE_POSE_TOLERANCE_DEG if near_lock else AS_EULER_PRECISION_DEG)
    assert wire[:3] == (x + 0.0, y + 0.0, z + 0.0)


@settings(max_examples=60, deadline=None)
@given(finite, finite, finite, quat)
def test_inverse_round_trips_to_the_same_rotation(x, y, z, q):
    wire = poses.vision_pose_to_wire([x, y, z, *q])
    back = poses.wire_pose_to_vision(wire)
    assert back[3] >= 0
    qn = np.array(q) / np.linalg.norm(q)
    assert abs(abs(float(np.dot(back[3:], qn))) - 1.0) < 1e-9      # same rotation (q ~ −q)
    assert back[:3] == pytest.approx((x, y, z))


@settings(max_examples=80, deadline=None)
@given(hs.sampled_from(sorted(poses.CONVENTIONS)), angle, angle, angle)
def test_canonical_euler_is_in_range_and_the_same_rotation(conv, a, b, c):
    out = poses.canonical_euler([a, b, c], conv)
    assert all(-180.0 < v <= 180.0 for v in out)
    assert poses.same_rotation(out, [a, b, c], 1e-4, conv)


@pytest.mark.parametrize("b", [90.0, -90.0])
def test_sxyz_gimbal_lock_sets_c_to_zero(b):
    a, bb, c = poses.canonical_euler([30.0, b, 70.0], "sxyz")
    assert bb == b and c == 0.0
    assert poses.same_rotation((a, bb, c), (30.0, b, 70.0), 1e-6)


def test_gimbal_lock_from_a_quaternion_pose():
    # Pitch 90° about Y after the flip: b = 90 exactly, c = 0.
    q = Rotation.from_euler("xyz", [180, 90, 0], degrees=True) * Rotation.from_euler("x", 180, degrees=True).inv()
    w = q.as_quat(scalar_first=True)
    _, _, _, a, b, c = poses.vision_pose_to_wire([0, 0, 0, *w])
    assert (b, c) == (90.0, 0.0)
    assert poses.same_rotation((a, b, c), (180, 90, 0), 1e-6)


@pytest.mark.parametrize("b, lock", [(90.0, 90.0), (-90.0, -90.0), (90.0 - poses.LOCK_TOLERANCE_DEG / 4, 90.0),
                                     (-90.0 + poses.LOCK_TOLERANCE_DEG / 4, -90.0)])
def test_rzyx_gimbal_lock_is_at_b_plus_or_minus_90(b, lock):
    # Z-Y'-X'' (ABB, KUKA) locks where Y' turns X'' onto Z (within LOCK_TOLERANCE_DEG): c is 0 and
    # a carries the whole turn.
    a, bb, c = poses.canonical_euler([30.0, b, 70.0], "rzyx")
    assert (bb, c) == (lock, 0.0)
    # b moved onto the lock by less than the tolerance: the same orientation within it
    assert poses.same_rotation((a, bb, c), (30.0, b, 70.0), poses.LOCK_TOLERANCE_DEG, "rzyx")


@pytest.mark.parametrize("angle, wrapped", [
    (0.0, 0.0), (-0.0, 0.0), (180.0, 180.0), (-180.0, 180.0), (180.5, -179.5), (-180.5, 179.5),
    (190.0, -170.0), (-190.0, 170.0), (370.0, 10.0), (-370.0, -10.0), (540.0, 180.0), (720.0, 0.0),
    (-179.9999999, 180.0), (-179.999999, -179.999999),
])
def test_an_angle_is_wrapped_into_the_half_open_turn(angle, wrapped):
    # (−180, 180], as the wire shows it: an angle that rounds to −180 at 6 decimals is 180.
    out = poses._wrap(angle)
    assert out == pytest.approx(wrapped, abs=1e-9) and math.copysign(1.0, out) == math.copysign(1.0, wrapped)


def test_a_batch_of_vision_poses_is_flipped_as_one_pose_is():
    identity = (1.0, 2.0, 3.0, 1.0, 0.0, 0.0, 0.0)
    assert poses.vision_poses_to_wire([identity]) == [(1.0, 2.0, 3.0, 180.0, 0.0, 0.0)]
    assert poses.vision_poses_to_wire([identity], flip=False) == [(1.0, 2.0, 3.0, 0.0, 0.0, 0.0)]


def test_rzyz_gimbal_lock_is_at_b_zero():
    a, b, c = poses.canonical_euler([20, 0, 30], "rzyz")
    assert (b, c) == (0.0, 0.0) and a == pytest.approx(50.0)


@pytest.mark.parametrize("b", [180.0, 180.0 - poses.LOCK_TOLERANCE_DEG / 4])
def test_rzyz_gimbal_lock_is_at_b_180_too(b):
    # Z-Y'-Z'' locks where b is 0 or 180 (within LOCK_TOLERANCE_DEG): there c is 0 and a carries a - c.
    a, b, c = poses.canonical_euler([20, b, 30], "rzyz")
    assert (b, c) == (180.0, 0.0) and a == pytest.approx(-10.0)


def test_minus_180_is_written_as_180():
    assert poses.canonical_euler([-180.0, 0.0, -179.99999999]) == (180.0, 0.0, 180.0)


def test_same_rotation_compares_rotations_not_triples():
    assert poses.same_rotation((180, 0, 0), (-180, 0, 360), 1e-9)
    assert poses.same_rotation((0, 90, 30), (-30, 90, 0), 1e-6)
    assert not poses.same_rotation((180, 0, 0), (179, 0, 0), 0.5)


def test_brands_map_to_the_protocol_conventions():
    assert poses.get_convention("AUBO").seq == "xyz"
    assert poses.get_convention("kuka").seq == "ZYX"
    assert poses.get_convention("KAWASAKI").seq == "ZYZ"
    with pytest.raises(ValueError):
        poses.get_convention("nope")


def test_checking_a_trace_does_not_import_scipy_until_a_pose_is_converted():
    # scipy costs ~0.9 s at start; `arcsmm check` of a trace without a scene never needs it.
    import subprocess
    import sys
    code = ("import sys; import arcsmm.conformance.report.checking, arcsmm.cli; print('scipy' in sys.modules); "
            "from arcsmm.conformance.protocol.poses import rotation_angle_deg; "
            "rotation_angle_deg((0, 0, 0), (0, 0, 1)); print('scipy' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "True"]


@pytest.mark.parametrize("angles", [(180.0, 180.0, 180.0), (180.0, -180.0, 180.0), (180.0, 180.0, -180.0)])
def test_a_half_turn_with_w_exactly_zero_has_one_quaternion(angles):
    # wire_pose_to_vision: qw >= 0, and where qw is exactly 0 (these half turns, after the flip) the
    # first non-zero of qx, qy, qz is positive, so one rotation gives one quaternion.
    q = poses.wire_pose_to_vision((0.0, 0.0, 0.0, *angles))[3:]
    assert q[0] == 0.0
    assert q[1] == pytest.approx(1.0) and q[1] > 0
