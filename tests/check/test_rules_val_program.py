"""The *program* VAL rules at their edges (docs/spec/rules.md; units in protocol.md §2, the library's
behaviour in §8; events in trace-format.md).

Conversations interleave frames with hand-written robot-program events (tests/support/program_cases.py).
Expected findings are written here by hand from each rule's sentence, never produced by the checker.
Rules marked *program* are INAPPLICABLE without the events they compare (never silently passed).
Tolerance edges use 0.9 and 1.1 times the tolerance, clear of float representation at the limit.
"""
from __future__ import annotations

import math

import pytest

from ..support.program_cases import (
    FETCHES, STARTED, arcs_joints, arcs_pose, call, check_program, failed_fetch, fetched, io, motion, outcome, read,
    state,
    verdicts, wire, without_events,
)

JOINTS = [10.0, -20.0, 90.0, 15.0, 90.0, 30.0]          # deg
FLANGE = [500.0, -200.0, 310.0, 180.0, 0.0, 90.0]       # mm, deg (sxyz)
READ_JOINTS = state("getJointPositions", arcs_joints(JOINTS))      # rad
READ_FLANGE = state("getToolPose", arcs_pose(FLANGE))              # m, rad


def shifted(values: list[float], position: int, delta: float) -> list[float]:
    return [v + delta if i == position else v for i, v in enumerate(values)]


# ---------------------------------------------------------------------------------------- VAL-003
# "*program* — with 101 pose type 1 or 2 or 201 pose type 1, the pose sent equals the last `state`
# event of the matching reader (`getJointPositions`, `getToolPose`) before the request (joints
# rad→deg; flange m→mm and RPY rad→deg) within 0.01 mm / 0.001°; with 101 type 3 or 201 type 2, the
# joints sent are the ones the program passed to the start call. Without such an event,
# INAPPLICABLE for that request."
def start_type_2(flange: list[float], g_mm_status: int = 1102) -> list:
    return [(f"101,1,0,2,{wire(flange)}", f"101,{g_mm_status}"), call("mm_start_vision", [1, 0, 2], [], g_mm_status)]


def start_type_1(joints: list[float], flange: list[float]) -> list:
    return [(f"101,1,0,1,{wire(joints)},{wire(flange)}", "101,1102"), call("mm_start_vision", [1, 0, 1], [], 1102)]


def viz_type_1(joints: list[float], flange: list[float]) -> list:
    return [(f"201,1,{wire(joints)},{wire(flange)}", "201,2103"), call("mm_start_viz", [1], [], 2103)]


def test_val_003_the_current_flange_pose_passes():
    assert outcome([READ_FLANGE] + start_type_2(FLANGE), "VAL-003") == ([], "PASS")


@pytest.mark.parametrize("delta, expected", [(0.0, ([], "PASS")), (0.011, (["FAIL"], "FAIL"))])
def test_val_003_a_state_result_recorded_as_the_list_of_return_values(delta, expected):
    # trace-format.md: a call's result is the list of what it returned ([[pose], 0, 2]); a state
    # reader's one return value may be recorded the same way, [[x, y, z, rx, ry, rz]].
    wrapped = state("getToolPose", [arcs_pose(FLANGE)])
    assert outcome([wrapped] + start_type_2(shifted(FLANGE, 0, delta)), "VAL-003") == expected


@pytest.mark.parametrize("delta, expected", [
    (0.009, []), (-0.009, []),                  # within 0.01 mm
    (0.011, ["FAIL"]), (-0.011, ["FAIL"]),      # just beyond it
    (1.0, ["FAIL"]),
])
@pytest.mark.parametrize("axis", range(3))
def test_val_003_the_flange_position_in_mm(axis, delta, expected):
    assert verdicts([READ_FLANGE] + start_type_2(shifted(FLANGE, axis, delta)), "VAL-003") == expected


@pytest.mark.parametrize("delta, expected", [
    (0.0009, []), (-0.0009, []),                # within 0.001°
    (0.0011, ["FAIL"]), (-0.0011, ["FAIL"]),    # just beyond it
    (1.0, ["FAIL"]),
])
@pytest.mark.parametrize("axis", range(3, 6))
def test_val_003_the_flange_orientation_in_degrees(axis, delta, expected):
    assert verdicts([READ_FLANGE] + start_type_2(shifted(FLANGE, axis, delta)), "VAL-003") == expected


@pytest.mark.parametrize("sent, expected", [
    ([500.0, -200.0, 310.0, -180.0, 0.0, 90.0], []),     # the same rotation: 180° = -180° about X
    ([500.0, -200.0, 310.0, 0.0, 180.0, -90.0], []),     # the same rotation, another triple
    ([500.0, -200.0, 310.0, 180.0, 0.0, -90.0], ["FAIL"]),
])
def test_val_003_orientations_are_compared_as_rotations(sent, expected):
    # protocol.md §2: "Checkers compare orientations as rotations, never triple by triple."
    assert verdicts([READ_FLANGE] + start_type_2(sent), "VAL-003") == expected


@pytest.mark.parametrize("sent", [
    [0.5, -0.2, 0.31, 180.0, 0.0, 90.0],                          # metres not converted to mm
    [500.0, -200.0, 310.0, math.pi, 0.0, math.pi / 2],           # radians not converted to degrees
])
def test_val_003_the_flange_pose_unconverted_fails(sent):
    assert verdicts([READ_FLANGE] + start_type_2(sent), "VAL-003") == ["FAIL"]


@pytest.mark.parametrize("delta, expected", [
    (0.0, []), (0.0009, []), (-0.0009, []), (0.0011, ["FAIL"]), (-0.0011, ["FAIL"]),
])
@pytest.mark.parametrize("position", range(6))
def test_val_003_the_current_joints_in_degrees(position, delta, expected):
    program = [READ_JOINTS, READ_FLANGE] + start_type_1(shifted(JOINTS, position, delta), FLANGE)
    assert verdicts(program, "VAL-003") == expected


@pytest.mark.parametrize("delta, expected", [(0.009, []), (0.011, ["FAIL"])])
def test_val_003_the_flange_half_of_pose_type_1(delta, expected):
    program = [READ_JOINTS, READ_FLANGE] + start_type_1(JOINTS, shifted(FLANGE, 2, delta))
    assert verdicts(program, "VAL-003") == expected


def test_val_003_the_joints_unconverted_fail():
    program = [READ_JOINTS, READ_FLANGE] + start_type_1(arcs_joints(JOINTS), FLANGE)
    assert verdicts(program, "VAL-003") == ["FAIL"]


def test_val_003_one_finding_for_one_request():
    # joints and flange both off: the one request sent a pose that is not the current one
    program = [READ_JOINTS, READ_FLANGE] + start_type_1(shifted(JOINTS, 0, 1.0), shifted(FLANGE, 0, 1.0))
    assert verdicts(program, "VAL-003") == ["FAIL"]


@pytest.mark.parametrize("joints, flange, expected", [
    (JOINTS, FLANGE, []),
    (shifted(JOINTS, 5, 0.0009), shifted(FLANGE, 0, -0.009), []),
    (shifted(JOINTS, 5, 0.0011), FLANGE, ["FAIL"]),
    (JOINTS, shifted(FLANGE, 4, 0.0011), ["FAIL"]),
    (JOINTS, shifted(FLANGE, 1, 0.011), ["FAIL"]),
])
def test_val_003_a_viz_start_of_pose_type_1(joints, flange, expected):
    program = [READ_JOINTS, READ_FLANGE] + viz_type_1(joints, flange)
    assert verdicts(program, "VAL-003") == expected


@pytest.mark.parametrize("delta, expected", [(0.0009, []), (0.0011, ["FAIL"])])
def test_val_003_pose_type_1_of_profile_1_6_is_six_joints(delta, expected):
    program = [READ_JOINTS, (f"101,1,0,1,{wire(shifted(JOINTS, 2, delta))}", "101,1102"),
               call("mm_start_vision", [1, 0, 1], [], 1102)]
    assert verdicts(program, "VAL-003", profile="1.6") == expected


# -- the last state event of the matching reader before the request
def test_val_003_the_last_read_counts():
    far = state("getToolPose", arcs_pose(shifted(FLANGE, 0, 5.0)))
    assert verdicts([far, READ_FLANGE] + start_type_2(FLANGE), "VAL-003") == []
    assert verdicts([READ_FLANGE, far] + start_type_2(FLANGE), "VAL-003") == ["FAIL"]


def test_val_003_a_read_after_the_request_does_not_count():
    far = state("getToolPose", arcs_pose(shifted(FLANGE, 0, 5.0)))
    program = [far, (f"101,1,0,2,{wire(FLANGE)}", "101,1102"), READ_FLANGE, call("mm_start_vision", [1, 0, 2], [], 1102)]
    assert verdicts(program, "VAL-003") == ["FAIL"]


def test_val_003_a_read_before_an_earlier_request_is_still_the_last_one():
    program = [READ_FLANGE] + start_type_2(FLANGE) + start_type_2(shifted(FLANGE, 0, 0.011))
    assert verdicts(program, "VAL-003") == ["FAIL"]


@pytest.mark.parametrize("program", [
    pytest.param(start_type_2(FLANGE), id="no state event"),
    pytest.param(start_type_2(FLANGE) + [READ_FLANGE], id="only after the request"),
    pytest.param([READ_JOINTS] + start_type_2(shifted(FLANGE, 0, 5.0)), id="another reader"),
    pytest.param([state("getTcpPose", arcs_pose(shifted(FLANGE, 2, 80.0)))] + start_type_2(FLANGE),
                 id="the TCP, not the flange"),
    pytest.param([READ_JOINTS, READ_FLANGE] + [(f"101,1,0,0,{wire([0.0] * 6)}", "101,1102"),
                                               call("mm_start_vision", [1, 0, 0], [], 1102)], id="pose type 0"),
])
def test_val_003_is_inapplicable_without_a_matching_state_event(program):
    assert outcome(program, "VAL-003") == ([], "INAPPLICABLE")


def test_val_003_is_inapplicable_without_program_events():
    program = [READ_FLANGE] + start_type_2(shifted(FLANGE, 0, 5.0))
    assert outcome(program, "VAL-003") == (["FAIL"], "FAIL")
    assert outcome(without_events(program), "VAL-003") == ([], "INAPPLICABLE")


# -- 101 type 3 / 201 type 2: the joints the program passed to the start call
PREDEFINED = [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]


def start_type_3(sent: list[float], passed: list[float]) -> list:
    return [(f"101,1,0,3,{wire(sent)}", "101,1102"), call("mm_start_vision", [1, 0, 3, passed], [], 1102)]


def viz_type_2(sent: list[float], passed: list[float]) -> list:
    return [(f"201,2,{wire(sent)}", "201,2103"), call("mm_start_viz", [2, passed], [], 2103)]


@pytest.mark.parametrize("start", [start_type_3, viz_type_2])
@pytest.mark.parametrize("sent, passed, expected", [
    (PREDEFINED, PREDEFINED, []),
    ([10.123457, -15.0, 90.0, 15.0, 90.0, 0.0], [10.1234567, -15.0, 90.0, 15.0, 90.0, 0.0], []),  # 6 decimals
    (shifted(PREDEFINED, 0, 0.0011), PREDEFINED, ["FAIL"]),
    (shifted(PREDEFINED, 5, 0.5), PREDEFINED, ["FAIL"]),
    (arcs_joints(PREDEFINED), PREDEFINED, ["FAIL"]),                  # sent in radians
    (list(reversed(PREDEFINED)), PREDEFINED, ["FAIL"]),
])
def test_val_003_predefined_joints_are_the_ones_passed(start, sent, passed, expected):
    assert outcome(start(sent, passed), "VAL-003") == (expected, "FAIL" if expected else "PASS")


def test_val_003_predefined_joints_are_not_the_current_position():
    # type 3 sends predefined joints: the current joints (a state read) are not what it is compared with
    program = [READ_JOINTS, READ_FLANGE] + start_type_3(PREDEFINED, PREDEFINED)
    assert verdicts(program, "VAL-003") == []


@pytest.mark.parametrize("frames, name, args, status", [
    ((f"101,1,0,3,{wire(PREDEFINED)}", "101,1102"), "mm_start_vision", [1, 0, 3], 1102),
    ((f"201,2,{wire(PREDEFINED)}", "201,2103"), "mm_start_viz", [2], 2103),
], ids=["101", "201"])
def test_val_003_a_start_call_that_records_no_joints_is_not_judged(frames, name, args, status):
    # The call event lacks the joints argument: nothing to compare, and no checker error either.
    assert outcome([frames, call(name, args, [], status)], "VAL-003") == ([], "INAPPLICABLE")
    assert outcome([frames, call(name, args, [], status)], "TRC-001") == ([], "PASS")


def test_val_003_predefined_joints_without_the_call_event_are_inapplicable():
    assert outcome(without_events(start_type_3(PREDEFINED, [1.0] * 6)), "VAL-003") == ([], "INAPPLICABLE")


# ---------------------------------------------------------------------------------------- VAL-004
# "*program* — the first motion after an mm_get_pos-family call that returned a point, and that the
# program makes to that point, equals it (mm/deg → m/rad) within 0.001 mm / 0.0001° and keeps its
# orientation; concretely, the move that precedes the gripper switching on equals the point. (A
# motion after a failed fetch is STS-008.)"
POINT = [500.0, -200.0, 310.0, 180.0, 0.0, 90.0]                 # mm, deg
OTHER = [420.0, 150.0, 305.0, 180.0, 0.0, 0.0]
PICKED = STARTED + fetched("102", [POINT, OTHER]) + [read("mm_get_pos", 1, POINT, 1100)]
ABOVE = motion("moveLine", arcs_pose(shifted(POINT, 2, 100.0)))  # 100 mm above the point


def to(pose_mm_deg: list[float], name: str = "moveLine") -> dict:
    return motion(name, arcs_pose(pose_mm_deg))


def test_val_004_the_move_to_the_point_passes():
    assert outcome(PICKED + [to(POINT), io(True)], "VAL-004") == ([], "PASS")


@pytest.mark.parametrize("delta, expected", [
    (0.0009, []), (-0.0009, []),                 # within 0.001 mm
    (0.0011, ["FAIL"]), (-0.0011, ["FAIL"]),     # just beyond it
    (5.0, ["FAIL"]),
])
@pytest.mark.parametrize("axis", range(3))
def test_val_004_the_position_in_metres(axis, delta, expected):
    assert verdicts(PICKED + [to(shifted(POINT, axis, delta)), io(True)], "VAL-004") == expected


@pytest.mark.parametrize("delta, expected", [
    (0.00009, []), (-0.00009, []),               # within 0.0001°
    (0.00011, ["FAIL"]), (-0.00011, ["FAIL"]),   # just beyond it
    (90.0, ["FAIL"]),                            # another orientation: it does not keep it
])
@pytest.mark.parametrize("axis", range(3, 6))
def test_val_004_the_orientation_in_radians(axis, delta, expected):
    assert verdicts(PICKED + [to(shifted(POINT, axis, delta)), io(True)], "VAL-004") == expected


@pytest.mark.parametrize("target, expected", [
    ([0.5, -0.2, 0.31, -math.pi, 0.0, math.pi / 2], []),                    # the same rotation
    ([0.5, -0.2, 0.31, math.pi, 0.0, 0.0], ["FAIL"]),                       # the orientation not kept
    ([500.0, -200.0, 310.0, math.pi, 0.0, math.pi / 2], ["FAIL"]),          # mm not converted to m
    ([0.5, -0.2, 0.31, 180.0, 0.0, 90.0], ["FAIL"]),                        # deg not converted to rad
])
def test_val_004_units_and_orientation(target, expected):
    assert verdicts(PICKED + [motion("moveLine", target), io(True)], "VAL-004") == expected


JOINT_POINT = [10.0, -20.0, 90.0, 15.0, 90.0, 30.0]             # deg


@pytest.mark.parametrize("delta, expected", [
    (0.0, []), (0.00009, []), (-0.00009, []), (0.00011, ["FAIL"]), (-0.00011, ["FAIL"]),
])
@pytest.mark.parametrize("position", range(6))
def test_val_004_joints_in_radians(position, delta, expected):
    spec = FETCHES["105"]
    program = spec["start"] + fetched("105", [JOINT_POINT]) + [read("mm_get_jps", 1, JOINT_POINT, 1103),
                                                               motion("moveJoint", arcs_joints(
                                                                   shifted(JOINT_POINT, position, delta))),
                                                               io(True)]
    assert verdicts(program, "VAL-004") == expected


@pytest.mark.parametrize("family", FETCHES)
@pytest.mark.parametrize("delta, expected", [(0.0, []), (0.0011, ["FAIL"])])
def test_val_004_the_point_of_every_store_reader(family, delta, expected):
    # joint readers (105 / 205 wpPoseType 1, 210 format 1): a joint move (deg → rad), the offset
    # 0.00011° on joint 2; pose readers (102, 110, 111 wpPoseType 2): a linear move (mm → m), 0.0011 mm in y
    spec = FETCHES[family]
    joints = family in ("105", "205", "210")
    point = JOINT_POINT if joints else POINT
    target = arcs_joints(shifted(point, 1, delta * 0.1)) if joints else arcs_pose(shifted(point, 1, delta))
    program = spec["start"] + fetched(family, [point]) + [read(spec["reader"], 1, point, spec["status"]),
                                                          motion("moveJoint" if joints else "moveLine", target),
                                                          io(True)]
    assert verdicts(program, "VAL-004") == expected


# -- the move that precedes the gripper switching on
def test_val_004_an_approach_before_the_move_to_the_point_passes():
    assert verdicts(PICKED + [ABOVE, to(POINT), io(True)], "VAL-004") == []


def test_val_004_a_move_away_before_the_gripper_switches_on_fails():
    assert verdicts(PICKED + [to(POINT), ABOVE, io(True)], "VAL-004") == ["FAIL"]


def test_val_004_an_approach_then_a_move_just_beside_the_point_fails():
    assert verdicts(PICKED + [ABOVE, to(shifted(POINT, 0, 0.0011)), io(True)], "VAL-004") == ["FAIL"]


@pytest.mark.parametrize("switch, expected", [
    (io(True), ["FAIL"]), (io(1), ["FAIL"]),                       # switching on
    (io(True, name="setToolDigitalOutput"), ["FAIL"]),
    (io(False), []), (io(0), []),                                  # switching off: no grip
])
def test_val_004_only_switching_on_is_the_grip(switch, expected):
    assert verdicts(PICKED + [to(shifted(POINT, 0, 5.0)), switch], "VAL-004") == expected


def test_val_004_an_io_event_without_arguments_switches_nothing_on():
    assert outcome(PICKED + [ABOVE, io_without_arguments()], "VAL-004") == ([], "INAPPLICABLE")


def io_without_arguments() -> dict:
    return {**io(True), "args": []}


@pytest.mark.parametrize("point, target, shown", [
    (POINT, shifted(shifted(POINT, 0, 5.0), 5, 0.5), "x off by +5.000 mm, rz off by +0.500 deg"),
    (POINT, shifted(POINT, 3, 0.0006), "rx off by +0.001 deg"),      # beyond 0.0001°, within 0.001 mm
    (POINT, shifted(POINT, 2, -0.25), "z off by -0.250 mm"),
])
def test_val_004_names_each_value_beyond_its_tolerance(point, target, shown):
    (finding,) = [f for f in check_program_findings(PICKED + [to(target), io(True)]) if f.rule == "VAL-004"]
    assert finding.observed is not None and f"(mm, deg): {shown}; then " in finding.observed


@pytest.mark.parametrize("position", range(6))
def test_val_004_names_the_joint_beyond_its_tolerance(position):
    spec = FETCHES["105"]
    program = spec["start"] + fetched("105", [JOINT_POINT]) + [
        read("mm_get_jps", 1, JOINT_POINT, 1103),
        motion("moveJoint", arcs_joints(shifted(JOINT_POINT, position, 1.0))), io(True)]
    (finding,) = [f for f in check_program_findings(program) if f.rule == "VAL-004"]
    assert finding.observed is not None and f"(deg): j{position + 1} off by +1.000 deg; then " in finding.observed


def check_program_findings(program: list) -> list:
    return check_program(program, "2.2", 20)[0]


def test_val_004_switching_off_is_not_judged():
    assert outcome(PICKED + [to(shifted(POINT, 0, 5.0)), io(False)], "VAL-004") == ([], "INAPPLICABLE")


def test_val_004_the_point_is_the_last_one_returned():
    second = [read("mm_get_pos", 2, OTHER, 1100)]
    program = PICKED + [to(POINT), io(True), io(False)] + second + [to(POINT), io(True)]
    assert verdicts(program, "VAL-004") == ["FAIL"]           # the second grip is at the first point
    program = PICKED + [to(POINT), io(True), io(False)] + second + [to(OTHER), io(True)]
    assert verdicts(program, "VAL-004") == []


def test_val_004_a_dispatched_read():
    program = STARTED + fetched("102", [POINT]) + [read("mm_get_pos", 1, POINT, 1100, dispatcher="mm_get_posjps")]
    assert verdicts(program + [to(shifted(POINT, 1, 0.0011)), io(True)], "VAL-004") == ["FAIL"]
    assert verdicts(program + [to(POINT), io(True)], "VAL-004") == []


def test_val_004_a_motion_after_a_failed_fetch_is_sts_008():
    # the exception the sentence names: the motion to a point of a failed fetch's store is STS-008
    program = PICKED + failed_fetch() + [to(POINT), io(True)]
    assert verdicts(program, "STS-008") == ["FAIL"]
    assert verdicts(program, "VAL-004") == []


def test_val_004_is_inapplicable_without_program_events():
    program = PICKED + [to(shifted(POINT, 0, 5.0)), io(True)]
    assert outcome(program, "VAL-004") == (["FAIL"], "FAIL")
    assert outcome(without_events(program), "VAL-004") == ([], "INAPPLICABLE")
    assert outcome(PICKED, "VAL-004") == ([], "INAPPLICABLE")       # a point read, but no motion, no grip


def test_val_004_a_second_grip_without_a_new_point_is_not_judged():
    # "the first motion after an mm_get_pos-family call that returned a point ... the move that
    # precedes the gripper switching on": once the gripper switched on, that point is done with; a
    # later grip with no new read has no point to be judged against.
    program = PICKED + [to(POINT), io(True), io(False), to(shifted(POINT, 0, 50.0)), io(True)]
    assert verdicts(program, "VAL-004") == []


def test_val_004_a_reader_that_returns_only_the_pose():
    # A library under certification may return the pose alone (the event's result is [pose]).
    spec = FETCHES["102"]
    only_pose = call("mm_get_pos", [1], [list(POINT)], 1100)
    program = spec["start"] + fetched("102", [POINT]) + [only_pose, to(shifted(POINT, 1, 0.0011))]
    assert verdicts(program + [io(True)], "VAL-004") == ["FAIL"]
    program = spec["start"] + fetched("102", [POINT]) + [only_pose, to(POINT)]
    assert verdicts(program + [io(True)], "VAL-004") == []
