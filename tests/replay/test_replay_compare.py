"""replay/compare.py: which rule a difference between a recorded and a new response falls under."""
from __future__ import annotations

import pytest

from arcsmm.conformance.replay.compare import compare_request, compare_response

P = "2.2"
BATCH_0 = b"102,1100,0,2,0,800.0,-240.0,120.0,180.0,0.0,-45.0,1,0,800.0,-180.0,120.0,180.0,0.0,-37.0,2,0\r"


def test_identical_responses_do_not_differ():
    assert compare_response(b"102,1\r", BATCH_0, BATCH_0, P) is None


def test_a_different_status_is_sts_004_with_recorded_as_expected():
    diff = compare_response(b"102,1\r", BATCH_0, b"102,1002\r", P)
    assert diff.rule == "STS-004"
    assert diff.expected.startswith("status 1100 (recorded 102,1100")
    assert diff.observed == "status 1002 (102,1002)"


def test_a_different_all_sent_flag_is_idx_003():
    new = BATCH_0.replace(b"102,1100,0,", b"102,1100,1,", 1)
    assert compare_response(b"102,1\r", BATCH_0, new, P).rule == "IDX-003"


def test_a_different_point_count_is_idx_002():
    new = b"102,1100,0,1,0,800.0,-240.0,120.0,180.0,0.0,-45.0,1,0\r"
    diff = compare_response(b"102,1\r", BATCH_0, new, P)
    assert diff.rule == "IDX-002"
    assert diff.expected.startswith("2 points") and diff.observed.startswith("1 points")


def test_a_different_label_is_val_005_naming_the_point():
    new = BATCH_0.replace(b",-37.0,2,0\r", b",-37.0,7,0\r")
    diff = compare_response(b"102,1\r", BATCH_0, new, P)
    assert diff.rule == "VAL-005"
    assert diff.expected.startswith("point 2 label 2") and diff.observed.startswith("point 2 label 7")


def test_a_wrong_echo_is_frm_004():
    assert compare_response(b"102,1\r", BATCH_0, b"105,1002\r", P).rule == "FRM-004"


def test_number_formatting_alone_is_no_difference():
    new = BATCH_0.replace(b"800.0,-240.0", b"800,-240.000")
    assert compare_response(b"102,1\r", BATCH_0, new, P) is None


def test_orientations_compare_as_rotations_even_when_exact():
    # (180, 0, -45) and (-180, 0, -45) are one orientation
    new = BATCH_0.replace(b"120.0,180.0,0.0,-45.0", b"120.0,-180.0,0.0,-45.0")
    assert compare_response(b"102,1\r", BATCH_0, new, P) is None


@pytest.mark.parametrize("tolerance, differs", [(None, True), (0.001, True), (0.01, False)])
def test_tolerance_applies_to_positions_and_rotation_angle(tolerance, differs):
    new = BATCH_0.replace(b"800.0,-240.0,120.0,180.0,0.0,-45.0", b"800.004,-240.0,120.0,180.0,0.0,-44.995")
    diff = compare_response(b"102,1\r", BATCH_0, new, P, tolerance)
    assert (diff is not None) == differs
    if differs:
        assert diff.rule == "VAL-005" and diff.expected.startswith("point 1 pose")


def test_joint_waypoints_compare_value_by_value_not_as_rotations():
    recorded = b"105,1103,1,1,0,0.0,-10.0,90.0,180.0,0.0,0.0,0,0\r"
    flipped = b"105,1103,1,1,0,0.0,-10.0,90.0,-180.0,0.0,0.0,0,0\r"   # joint 4 at the other end
    assert compare_response(b"105,3,1\r", recorded, flipped, P).rule == "VAL-005"
    # the same numbers as a TCP pose are the same orientation
    assert compare_response(b"105,3,2\r", recorded, flipped, P) is None


def test_a_tolerance_does_not_loosen_labels_or_lists():
    recorded = b"106,1106," + b",".join([b"1", b"3"] + [b"-1"] * 62) + b"\r"
    new = b"106,1106," + b",".join([b"1", b"4"] + [b"-1"] * 62) + b"\r"
    assert compare_response(b"106,3,1\r", recorded, new, P, tolerance=5.0).rule == "VAL-005"


def test_requests_diverge_on_command_and_on_fields_not_on_pose_noise_within_tolerance():
    assert compare_request(b"102,1\r", b"102,1\r", P) is None
    assert compare_request(b"102,1\r", b"105,1,1\r", P) is not None
    assert "project" in compare_request(b"102,1\r", b"102,2\r", P).expected
    sent = b"101,1,0,2,400.0,0.0,500.0,180.0,0.0,90.0\r"
    noisy = b"101,1,0,2,400.003,0.0,500.0,-180.0,0.0,90.002\r"
    assert compare_request(sent, noisy, P) is not None
    assert compare_request(sent, noisy, P, tolerance=0.01) is None
