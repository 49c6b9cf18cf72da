"""VAL rules at their edges (docs/spec/rules.md).

- VAL-001: "Every pose value is finite; joint values within ±360°; Euler angles within ±360°."

Expected findings are written here by hand from each rule's sentence, never produced by the
checker: the limit itself passes, one step past it fails, on both sides.
"""
from __future__ import annotations

import pytest

from ..support.in_memory import check_conversation
from ..support.rule_cases import START, verdicts, poses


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


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e400"])
def test_val_001_a_value_that_is_not_finite_fails(value):
    reply = f"102,1100,1,1,0,100.0,0.0,{value},180.0,0.0,0.0,1,0"
    found = check_conversation([START, ("102,1", reply)])
    # Not finite is a VAL-001 FAIL, or (where the text is no number the protocol allows) the framing
    # rule's: either way the reply does not pass.
    assert [f for f in found if f.rule == "VAL-001" or f.rule.startswith("FRM")], found
    assert all(f.verdict == "FAIL" for f in found if f.rule == "VAL-001")
