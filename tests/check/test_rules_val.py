"""VAL rules at their edges (docs/spec/rules.md).

- VAL-001: "Every pose value is finite; joint values within ±360°; Euler angles within ±360°."

Expected findings are written here by hand from each rule's sentence, never produced by the
checker: the limit itself passes, one step past it fails, on both sides.
"""
from __future__ import annotations

import functools

import pytest

from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.vision.scene import Scene, parse_scene

from ..support.in_memory import check_conversation
from ..support.rule_cases import ZEROS, START, VIZ_START, verdicts, poses


# ---------------------------------------------------------------------------------------- VAL-001
@pytest.mark.parametrize("angle, expected", [
    (360.0, []), (-360.0, []),                      # the limit
    (360.000001, ["FAIL"]), (-360.000001, ["FAIL"]),  # just past it
    (359.999999, []), (0.0, []),
    (720.0, ["FAIL"]),
])
@pytest.mark.parametrize("which", ["a", "b", "c"])
def test_val_001_euler_angles_of_a_vision_result(angle, expected, which):
    reply = f"102,1100,1,1,0,{poses(1, **{which: angle})}"
    assert verdicts([START, ("102,1", reply)], "VAL-001") == expected


@pytest.mark.parametrize("x, expected", [(1e9, []), (-1e9, []), (360.5, []), (-4000.0, [])])
def test_val_001_positions_are_not_angles(x, expected):
    # x, y, z are millimetres: only finiteness applies to them, not the ±360 of the angles.
    reply = f"102,1100,1,1,0,{x!r},{x!r},{x!r},180.0,0.0,0.0,1,0"
    assert verdicts([START, ("102,1", reply)], "VAL-001") == expected


@pytest.mark.parametrize("joint, expected", [
    (360.0, []), (-360.0, []), (360.000001, ["FAIL"]), (-360.000001, ["FAIL"]), (-361.0, ["FAIL"]),
])
@pytest.mark.parametrize("position", range(6))
def test_val_001_joint_values_of_a_start_request(joint, expected, position):
    # 101 pose type 3: six predefined joint values.
    joints = ",".join(repr(joint) if i == position else "10.0" for i in range(6))
    assert verdicts([(f"101,1,0,3,{joints}", "101,1102")], "VAL-001") == expected


# Which values of each posed request VAL-001 bounds (protocol.md §4 layouts): J a joint and E an
# Euler angle (±360), P a position in mm (finite only). 400 in each place in turn.
@pytest.mark.parametrize("request_, reply, kinds, profile", [
    ("101,1,0,1,{}", "101,1102", "JJJJJJPPPEEE", "2.2"),     # current joints, then the flange pose
    ("101,1,0,1,{}", "101,1102", "JJJJJJ", "1.6"),           # 1.6: six current joints (§7)
    ("101,1,0,2,{}", "101,1102", "PPPEEE", "2.2"),           # the flange pose
    ("101,1,0,3,{}", "101,1102", "JJJJJJ", "2.2"),           # predefined joints
    ("201,1,{}", "201,2103", "JJJJJJPPPEEE", "2.2"),         # current joints, then the flange pose
    ("201,2,{}", "201,2103", "JJJJJJ", "2.2"),               # predefined joints
    ("701,0,{}", f"701,7101,0,{ZEROS},{ZEROS}", "PPPEEEJJJJJJ", "2.2"),   # the flange pose, then joints
], ids=["101-1", "101-1@1.6", "101-2", "101-3", "201-1", "201-2", "701"])
def test_val_001_each_value_of_a_posed_request(request_, reply, kinds, profile):
    for position, kind in enumerate(kinds):
        values = ",".join("400.0" if i == position else "10.0" for i in range(len(kinds)))
        expected = [] if kind == "P" else ["FAIL"]
        assert verdicts([(request_.format(values), reply)], "VAL-001", profile=profile) == expected, position


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e400"])
def test_val_001_a_value_that_is_not_finite_fails(value):
    reply = f"102,1100,1,1,0,100.0,0.0,{value},180.0,0.0,0.0,1,0"
    found = check_conversation([START, ("102,1", reply)])
    # Not finite is a VAL-001 FAIL, or (where the text is no number the protocol allows) the framing
    # rule's: either way the reply does not pass.
    assert [f for f in found if f.rule == "VAL-001" or f.rule.startswith("FRM")], found
    assert all(f.verdict == "FAIL" for f in found if f.rule == "VAL-001")


# ---------------------------------------------------------------------------------------- VAL-002
# "The pose sent with 101/201 matches the pose type: six zeros for type 0 (judged only when the field
# count is right; otherwise FRM-005 alone)." A zero is a number equal to 0, however written
# (protocol.md §1: a parser accepts `-0` and a leading `+`).
def type_0_pose(position: int | None = None, value: str = "0.0", zero: str = "0.0") -> str:
    return ",".join(value if i == position else zero for i in range(6))


@pytest.mark.parametrize("zero", ["0.0", "0", "-0.0", "-0", "0.000000", "+0.0", "0.0000000"])
@pytest.mark.parametrize("start", ["101,1,0,0", "201,0"])
def test_val_002_six_zeros_however_written(zero, start):
    reply = "101,1102" if start.startswith("101") else "201,2103"
    assert verdicts([(f"{start},{type_0_pose(zero=zero)}", reply)], "VAL-002") == []


@pytest.mark.parametrize("value", ["0.000001", "-0.000001", "1.0", "180.0", "-90"])
@pytest.mark.parametrize("position", range(6))
@pytest.mark.parametrize("start", ["101,1,0,0", "201,0"])
def test_val_002_a_value_that_is_not_zero_fails(value, position, start):
    # The reference server accepts and ignores such a pose (protocol.md §6): the request is judged.
    reply = "101,1102" if start.startswith("101") else "201,2103"
    assert verdicts([(f"{start},{type_0_pose(position, value)}", reply)], "VAL-002") == ["FAIL"]


@pytest.mark.parametrize("start", ["101,1,0,0", "201,0"])
def test_val_002_a_pose_of_several_values_is_one_finding(start):
    pose = "1.0,2.0,3.0,4.0,5.0,6.0"
    reply = "101,1102" if start.startswith("101") else "201,2103"
    assert verdicts([(f"{start},{pose}", reply)], "VAL-002") == ["FAIL"]


@pytest.mark.parametrize("profile", ["1.6", "1.8", "2.1", "2.2"])
def test_val_002_in_every_profile(profile):
    ok = check_conversation([(f"101,1,0,0,{ZEROS}", "101,1102")], profile=profile)
    bad = check_conversation([(f"101,1,0,0,{type_0_pose(2, '0.5')}", "101,1102")], profile=profile)
    assert [f.verdict for f in ok if f.rule == "VAL-002"] == []
    assert [f.verdict for f in bad if f.rule == "VAL-002"] == ["FAIL"]


@pytest.mark.parametrize("request_, reply", [
    (f"101,1,0,0,{','.join(['0.0'] * 5)}", "101,3002"),            # five zeros
    (f"101,1,0,0,{','.join(['0.0'] * 7)}", "101,3002"),            # seven zeros
    (f"101,1,0,0,{ZEROS},1.0", "101,3002"),                         # six zeros and a seventh value
    ("101,1,0,0,1.0,2.0,3.0,4.0,5.0", "101,3002"),                   # five values, not zeros
    (f"101,1,0,0,{','.join(['1.0'] * 12)}", "101,3002"),           # twelve values
    ("101,1,0,0", "101,3002"),                                       # no pose at all
    (f"201,0,{','.join(['0.0'] * 5)}", "201,3002"),
    ("201,0,1.0,2.0,3.0,4.0,5.0,6.0,7.0", "201,3002"),
])
def test_val_002_a_wrong_field_count_is_frm_005_alone(request_, reply):
    assert verdicts([(request_, reply)], "VAL-002") == []
    assert verdicts([(request_, reply)], "FRM-005") == ["FAIL"]


@pytest.mark.parametrize("request_, reply", [
    (f"101,1,0,1,{','.join(['12.5'] * 12)}", "101,1102"),         # 1: current joints and flange pose
    ("101,1,0,2,500.0,0.0,600.0,180.0,0.0,180.0", "101,1102"),    # 2: flange pose
    ("101,1,0,3,10.0,20.0,30.0,40.0,50.0,60.0", "101,1102"),      # 3: predefined joints
    (f"101,1,0,3,{ZEROS}", "101,1102"),                            # ... which may be zeros
    (f"101,1,0,2,{ZEROS}", "101,1102"),
    (f"201,1,{','.join(['12.5'] * 12)}", "201,2103"),             # 1: current joints and flange pose
    ("201,2,10.0,20.0,30.0,40.0,50.0,60.0", "201,2103"),          # 2: predefined joints
    (f"201,2,{ZEROS}", "201,2103"),
])
def test_val_002_other_pose_types_need_no_zeros(request_, reply):
    assert verdicts([(request_, reply)], "VAL-002") == []


# ---------------------------------------------------------------------------------------- VAL-005
# "Where the scene is known, every value the scene prescribes that no more specific rule covers agrees
# with the reference model's response: for the certification fixture its counts, labels, positions,
# lists, custom and plan data counts, property values, notify messages and calibration states; for a
# full scene every value, floats within 1e-4 and orientations compared as rotations."
# Precedence 5: VAL-005 last, only what no other rule covers.
#
# A full scene written here by hand, so that what the reference model answers is plain (protocol.md
# §2-§4): project 1's one vision point is sent flipped 180° about its own X axis (a quaternion turning
# 90° about Z becomes sxyz (180, 0, 90)); project 3's path and the Viz path are robot poses, no flip;
# custom ports are concatenated in alphabetical order of port name (a, then b); in profile 2.2 the
# 8th value is the tool ID.
FULL_SCENE_YAML = """
name: val-005-boundaries
max_per_reply: 20
euler: sxyz
projects:
  1:
    output: vision_points
    notify: 42
    results:
      objects:
        - {pose: [100, 200, 300, 0.7071067811865476, 0, 0, 0.7071067811865476], label: 7, tool_id: 2, speed: 50,
           custom: {b: [9], a: [1.5, 2.5]}}
  3:
    output: path_planning
    results:
      do_list: [4, 9]
      path:
        - {joints: [10, 20, 30, 40, 50, 60], tcp: [400, 0, 500, 180, 0, 90], motion_type: 1, tool_id: 1, speed: 50}
        - {joints: [15, 25, 35, 45, 55, 180], tcp: [500, 100, 300, 180, 0, -90], motion_type: 2, tool_id: 1,
           speed: 20, label: 3, vision_move: true,
           plan: [3, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 25, 0, 0, 300, 200, 150],
           custom: {k: [5]}}
viz:
  auto_load: true
  property_config: |
    write,1,4,speed,30
    read,3,4,speed
calibration:
  points:
    - {flange: [500, 0, 600, 180, 0, 180], joints: [0, -15, 95, 20, 90, 0]}
    - {flange: [600, 150, 550, 175, 5, 170], joints: [14, -10, 100, 22, 85, 14]}
"""


@functools.cache
def full_scene() -> Scene:
    return parse_scene(FULL_SCENE_YAML, "test_rules_val.py")


def val_005(conversation, scene: Scene | None = None, rule: str = "VAL-005", max_per_reply: int = 20) -> list[str]:
    found = check_conversation(conversation, scene=scene or full_scene(), max_per_reply=max_per_reply)
    return [f.verdict for f in found if f.rule == rule]


def vision_point(x="100.0", y="200.0", z="300.0", a="180.0", b="0.0", c="90.0") -> str:
    return f"{x},{y},{z},{a},{b},{c}"


def reply_102(point: str | None = None, label="7", tool="2", all_sent="1", n="1") -> str:
    return f"102,1100,{all_sent},{n},0,{point or vision_point()},{label},{tool}"


@pytest.mark.parametrize("reply, expected", [
    (reply_102(), []),                                          # the model's answer
    (reply_102(vision_point(x="100")), []),                     # the same number, written otherwise
    (reply_102(vision_point(x="100.00009")), []),               # a float within 1e-4
    (reply_102(vision_point(x="99.99991")), []),
    (reply_102(vision_point(x="100.00011")), ["FAIL"]),         # beyond 1e-4
    (reply_102(vision_point(z="299.9998")), ["FAIL"]),
    (reply_102(vision_point(y="201.0")), ["FAIL"]),
    (reply_102(label="8"), ["FAIL"]),                           # a label
    (reply_102(tool="1"), ["FAIL"]),                            # the 8th value (tool ID in 2.2)
    (reply_102(all_sent="0"), ["FAIL"]),                        # the all-sent flag
])
def test_val_005_a_vision_point_of_a_full_scene(reply, expected):
    assert val_005([START, ("102,1", reply)]) == expected


@pytest.mark.parametrize("a, b, c, expected", [
    ("180.0", "0.0", "90.0", []),
    ("-180.0", "0.0", "90.0", []),          # a = −180 is a = 180: the same rotation
    ("0.0", "180.0", "-90.0", []),          # another triple, the same rotation (Rz(−90)·Ry(180) = Rz(90)·Rx(180))
    ("180.0", "0.0", "-270.0", []),         # c − 360
    ("180.0", "0.0", "90.00005", []),       # within 1e-4 of a degree
    ("180.0", "0.0", "90.01", ["FAIL"]),    # a different rotation
    ("180.0", "0.0", "-90.0", ["FAIL"]),
    ("0.0", "0.0", "90.0", ["FAIL"]),       # not flipped
])
def test_val_005_orientations_are_compared_as_rotations(a, b, c, expected):
    reply = reply_102(vision_point(a=a, b=b, c=c))
    assert val_005([START, ("102,1", reply)]) == expected


@pytest.mark.parametrize("c, val_001", [("450.0", ["FAIL"]), ("-270.0", [])])
def test_val_005_an_angle_past_360_is_val_001s(c, val_001):
    # c = 450 is the model's rotation (c = 90), but beyond VAL-001's ±360: that rule's FAIL alone.
    reply = reply_102(vision_point(c=c))
    assert val_005([START, ("102,1", reply)], rule="VAL-001") == val_001
    assert val_005([START, ("102,1", reply)]) == []


def reply_110(custom_: str = "1.5,2.5,9", n: str = "3", label: str = "7") -> str:
    return f"110,1100,1,{n},{vision_point()},{label},{custom_}"


@pytest.mark.parametrize("reply, expected", [
    (reply_110(), []),                                  # ports a then b
    (reply_110("1.50009,2.5,9"), []),                   # within 1e-4
    (reply_110("1.5002,2.5,9"), ["FAIL"]),              # beyond it
    (reply_110("9,1.5,2.5", n="3"), ["FAIL"]),          # b before a: not alphabetical
    (reply_110("1.5,2.5", n="2"), ["FAIL"]),            # a custom-data count the scene does not give
    (reply_110(label="0"), ["FAIL"]),
])
def test_val_005_custom_data_of_a_full_scene(reply, expected):
    assert val_005([START, ("110,1", reply)]) == expected


START_3 = (f"101,3,0,0,{ZEROS}", "101,1102")
JOINTS = "10.0,20.0,30.0,40.0,50.0,60.0,0,1,15.0,25.0,35.0,45.0,55.0,180.0,3,1"
TCP = "400.0,0.0,500.0,180.0,0.0,90.0,0,1,500.0,100.0,300.0,180.0,0.0,-90.0,3,1"


@pytest.mark.parametrize("request_, waypoints, vm, expected", [
    ("105,3,1", JOINTS, "2", []),
    ("105,3,2", TCP, "2", []),
    ("105,3,1", JOINTS.replace("10.0,", "10.00009,", 1), "2", []),           # a joint within 1e-4
    ("105,3,1", JOINTS.replace("10.0,", "10.0002,", 1), "2", ["FAIL"]),      # beyond it
    # Joints are no orientation: 180° and −180° are different joint values.
    ("105,3,1", JOINTS.replace("180.0", "-180.0"), "2", ["FAIL"]),
    # A TCP orientation is: −180 about X is the 180 the model gives.
    ("105,3,2", TCP.replace("180.0", "-180.0"), "2", []),
    ("105,3,2", TCP.replace("-90.0", "270.0"), "2", []),
    ("105,3,2", TCP.replace("-90.0", "90.0"), "2", ["FAIL"]),
    ("105,3,2", TCP.replace(",0,1,500.0", ",0,2,500.0"), "2", ["FAIL"]),    # the first tool ID
    ("105,3,2", TCP.replace(",3,1", ",4,1"), "2", ["FAIL"]),                # the Vision Move's label
    ("105,3,1", JOINTS, "1", ["FAIL"]),         # a Vision Move position within the path (IDX-004 passes it), not the model's
])
def test_val_005_a_planned_path_of_a_full_scene(request_, waypoints, vm, expected):
    assert val_005([START_3, (request_, f"105,1103,1,2,{vm},{waypoints}")]) == expected


PLAN_3 = "3,0,0,0,0,0,0,0,0,0,1,1,0,0,0,25,0,0,300,200,150"


def fetch_111(plan: str = PLAN_3, custom_: str = "1,5") -> list[tuple[str, str]]:
    return [START_3, ("111,3,1", "111,1103,0,0,10.0,20.0,30.0,40.0,50.0,60.0,1,1,50"),
            ("111,3,1", f"111,1103,1,1,15.0,25.0,35.0,45.0,55.0,180.0,2,1,20,{plan},{custom_}")]


@pytest.mark.parametrize("conversation, expected", [
    (fetch_111(), []),
    (fetch_111(PLAN_3.replace(",25,", ",25.00009,")), []),            # a plan value within 1e-4
    (fetch_111(PLAN_3.replace(",25,", ",26,")), ["FAIL"]),            # plan values: every value
    (fetch_111(PLAN_3.replace("3,", "4,", 1)), ["FAIL"]),             # a picked label
    (fetch_111(custom_="1,6"), ["FAIL"]),                             # a custom value
    (fetch_111(custom_="0"), ["FAIL"]),                               # custom data the scene has
])
def test_val_005_plan_and_custom_data_of_a_full_scene(conversation, expected):
    assert val_005(conversation) == expected


def do_list_106(first: str = "4", second: str = "9") -> list[tuple[str, str]]:
    rest = ",".join(["-1"] * 62)
    return [START_3, ("105,3,1", f"105,1103,1,2,2,{JOINTS}"), ("106,3,1", f"106,1106,{first},{second},{rest}")]


@pytest.mark.parametrize("conversation, expected", [
    (do_list_106(), []),
    (do_list_106(second="5"), ["FAIL"]),                      # a list entry the scene does not give
    (do_list_106("9", "4"), ["FAIL"]),                        # the same ports in another order
    ([START, ("601", "601,42")], []),                          # the notify message
    ([START, ("601", "601,43")], ["FAIL"]),
    ([START, ("601", "601,0")], ["FAIL"]),
    ([("207,3", "207,2109,30")], []),                          # a property value
    ([("207,3", "207,2109,30.00009")], []),
    ([("207,3", "207,2109,31")], ["FAIL"]),
])
def test_val_005_lists_notify_and_properties_of_a_full_scene(conversation, expected):
    assert val_005(conversation) == expected


@pytest.mark.parametrize("starts_at", ["wall", "zero"])
@pytest.mark.parametrize("after_s, reply, expected", [
    (2.9, "601,42", []), (2.9, "601,0", ["FAIL"]),       # within the 3 s: the message
    (3.1, "601,0", []), (3.1, "601,42", ["FAIL"]),       # after them: none
])
def test_val_005_a_notify_message_lives_3_s_of_the_trace_s_time(after_s, reply, expected, starts_at):
    # protocol.md §4: a message is kept 3 s after the Notify step runs (here at project 1's start);
    # the reference model's time is the trace's log time, from wherever it starts: a wall-clock
    # epoch, or 0 (a trace recorded on simulated time).
    import dataclasses

    from arcsmm.conformance.check.engine import Checker
    from arcsmm.conformance.protocol import catalog as cat

    from ..support.in_memory import records

    later, start = int(after_s * 1e9), records([])[0].log_time if starts_at == "zero" else 0
    opened, *frames, closed = [dataclasses.replace(r, log_time=r.log_time - start)
                               for r in records([START, ("601", reply)])]
    frames[2:] = [dataclasses.replace(f, log_time=f.log_time + later) for f in frames[2:]]
    closed = dataclasses.replace(closed, log_time=closed.log_time + later)
    checker = Checker(cat.get_profile("2.2"), 20, scene=full_scene())
    found = [f for record in [opened, *frames, closed] for f in checker.feed(record)]
    found += checker.finish(complete=True)
    assert [f.verdict for f in found if f.rule == "VAL-005"] == expected


CALIB_REQUEST = f"701,0,{ZEROS},{ZEROS}"


@pytest.mark.parametrize("reply, expected", [
    ("701,7101,0,500.0,0.0,600.0,180.0,0.0,180.0,0.0,-15.0,95.0,20.0,90.0,0.0", []),
    # (180, 0, 180) is the rotation (0, 180, 0): the same orientation, another triple.
    ("701,7101,0,500.0,0.0,600.0,0.0,180.0,0.0,0.0,-15.0,95.0,20.0,90.0,0.0", []),
    ("701,7101,0,500.0002,0.0,600.0,180.0,0.0,180.0,0.0,-15.0,95.0,20.0,90.0,0.0", ["FAIL"]),
    ("701,7101,0,500.0,0.0,600.0,180.0,0.0,180.0,0.0,-15.0,95.0,20.0,90.0,0.5", ["FAIL"]),
    ("701,7101,1,500.0,0.0,600.0,180.0,0.0,180.0,0.0,-15.0,95.0,20.0,90.0,0.0", ["FAIL"]),   # calibState
])
def test_val_005_calibration_of_a_full_scene(reply, expected):
    assert val_005([(CALIB_REQUEST, reply)]) == expected


# Precedence 5: what a more specific rule covers is that rule's finding, not VAL-005's as well.
# IDX-004 covers the Vision Move position: a position past the path is its FAIL, and a later reply
# that repeats the absolute position (one waypoint per reply here: the model counts the remaining
# one, position 1; the reply repeats 2) is its NON_STRICT, which VAL-005 must not turn into a FAIL.
ABSOLUTE_READING = [START_3, ("105,3,1", "105,1103,0,1,2,10.0,20.0,30.0,40.0,50.0,60.0,0,1"),
                    ("105,3,1", "105,1103,1,1,2,15.0,25.0,35.0,45.0,55.0,180.0,3,1")]
@pytest.mark.parametrize("conversation, other_rule", [
    ([START, ("102,1", "102,1002")], "STS-004"),                       # the model has a point: a status
    ([START, ("102,1", "102,1100,1,0,0")], "IDX-001"),                 # n = 0 where the model has 1
    ([START, ("102,1", reply_102()[:-2])], "FRM-006"),                 # a field missing
    ([START, ("110,1", reply_110("1.5,2.5,9", n="2"))], "IDX-010"),    # N = 2, three elements follow
    ([START_3, ("105,3,1", f"105,1103,1,2,3,{JOINTS}")], "IDX-004"),  # a position past the path
    (ABSOLUTE_READING, "IDX-004"),                                     # the absolute reading: NON_STRICT
    (fetch_111(PLAN_3.rsplit(",", 1)[0]), "IDX-008"),                  # 20 plan values
    (fetch_111(PLAN_3.replace("3,", "3.5,", 1)), "IDX-008"),           # a label that is no integer
    (do_list_106(second="1000"), "IDX-007"),                           # a DO entry out of range
])
def test_val_005_only_what_no_other_rule_covers(conversation, other_rule):
    per_reply = 1 if conversation is ABSOLUTE_READING else 20
    assert val_005(conversation, rule=other_rule, max_per_reply=per_reply) == \
        (["NON_STRICT"] if conversation is ABSOLUTE_READING else ["FAIL"])
    assert val_005(conversation, max_per_reply=per_reply) == []


def test_val_005_needs_a_known_scene():
    # No scene: nothing to compare with, so no FAIL (at most "inapplicable").
    found = check_conversation([START, ("102,1", reply_102(label="8"))])
    assert [f.verdict for f in found if f.rule == "VAL-005"] in ([], ["INAPPLICABLE"])


# The certification fixture (the built-in scene "certification"): only what it prescribes is compared
# — counts, labels, custom and plan data counts — not pose values. Its project 1 has 45 vision points
# labelled 1..45 in order, 20 per reply, with 3 + 4 custom values each.
def fixture_102(labels: list[int], all_sent: int = 0, x: str = "1.0") -> str:
    return (f"102,1100,{all_sent},{len(labels)},0,"
            + ",".join(f"{x},2.0,3.0,10.0,20.0,30.0,{label},0" for label in labels))


@pytest.mark.parametrize("reply, expected", [
    (fixture_102(list(range(1, 21))), []),                            # pose values are free
    (fixture_102(list(range(1, 21)), x="-777.5"), []),
    (fixture_102([1, 2, 3, 4, 6, 5] + list(range(7, 21))), ["FAIL"]),   # labels out of order
    (fixture_102(list(range(1, 20))), ["FAIL"]),                      # 19 where the fixture gives 20
    (fixture_102(list(range(1, 21)), all_sent=1), ["FAIL"]),          # 25 remain
])
def test_val_005_the_certification_fixture_vision_points(reply, expected):
    assert val_005([START, ("102,1", reply)], scene=load_scene("certification")) == expected


@pytest.mark.parametrize("custom_, expected", [
    ("1,0.5,1.5,10,20,30,40", []),              # the fixture's values
    ("9,9,9,9,9,9,9", []),                       # other values: only the count (7) is prescribed
    ("1,0.5,1.5,10,20,30", ["FAIL"]),            # 6 values
])
def test_val_005_the_certification_fixture_compares_custom_data_counts(custom_, expected):
    n = len(custom_.split(","))
    reply = f"110,1100,0,{n},5.0,6.0,7.0,10.0,20.0,30.0,1,{custom_}"
    assert val_005([START, ("110,1", reply)], scene=load_scene("certification")) == expected


@pytest.mark.parametrize("fmt, first, expected", [
    # protocol.md §4: 210 formats 1 and 3 carry joints (all six within ±360), 2 and 4 a TCP pose
    # (x, y, z in mm: only finite).
    (1, 400.0, ["FAIL"]), (3, 400.0, ["FAIL"]), (1, 360.0, []), (3, 360.0, []),
    (2, 400.0, []), (4, 400.0, []),
])
def test_val_001_a_viz_waypoint_per_format(fmt, first, expected):
    plan = ",".join(["1"] * 10 + ["0.5"] * 11) + "," if fmt in (3, 4) else ""
    reply = f"210,2100,1,0,{first!r},0.0,90.0,0.0,90.0,0.0,1,0,50"
    if fmt in (3, 4):
        reply = f"210,2100,1,1,{first!r},0.0,90.0,0.0,90.0,0.0,1,0,50,{plan}0"
    assert verdicts([VIZ_START, (f"210,{fmt}", reply)], "VAL-001") == expected
