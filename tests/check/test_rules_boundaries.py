"""VAL-001, IDX-001 and IDX-007 at their edges (docs/spec/rules.md; layouts in protocol.md §4).

Expected findings are written here by hand from each rule's sentence, never produced by the checker:
the limit itself passes, one step past it fails, on both sides.

- VAL-001: "Every pose value is finite; joint values within ±360°; Euler angles within ±360°."
- IDX-001: "A 102/105/205 reply carries 0 < n ≤ the batch limit (20 by default; the trace metadata
  may declare 1–30)."
- IDX-007: "A DO list has exactly 64 entries, each −1 or 0–999."
"""
from __future__ import annotations

import pytest

from ..support.in_memory import check_conversation

ZEROS = ",".join(["0.0"] * 6)
START = (f"101,1,0,0,{ZEROS}", "101,1102")
VIZ_START = (f"201,0,{ZEROS}", "201,2103")


def verdicts(conversation, rule: str, max_per_reply: int = 20) -> list[str]:
    return [f.verdict for f in check_conversation(conversation, max_per_reply=max_per_reply) if f.rule == rule]


def poses(n: int, a: float = 180.0, b: float = 0.0, c: float = 0.0) -> str:
    """n pose entries of a 102 reply: x,y,z,a,b,c,label,8th."""
    return ",".join(f"{100.0 + i},0.0,300.0,{a!r},{b!r},{c!r},1,0" for i in range(n))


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


# ---------------------------------------------------------------------------------------- IDX-001
@pytest.mark.parametrize("n, expected", [
    (1, []), (20, []),                          # 0 < n ≤ 20
    (21, ["FAIL"]),                             # the limit + 1
])
def test_idx_001_the_default_batch_limit(n, expected):
    reply = f"102,1100,1,{n},0,{poses(n)}"
    assert verdicts([START, ("102,1", reply)], "IDX-001") == expected


def test_idx_001_a_reply_of_no_pose_fails():
    assert verdicts([START, ("102,1", "102,1100,1,0,0")], "IDX-001") == ["FAIL"]


@pytest.mark.parametrize("limit, n, expected", [
    (30, 30, []), (30, 31, ["FAIL"]), (1, 1, []), (1, 2, ["FAIL"]), (5, 6, ["FAIL"]),
])
def test_idx_001_a_declared_batch_limit(limit, n, expected):
    reply = f"102,1100,1,{n},0,{poses(n)}"
    assert verdicts([START, ("102,1", reply)], "IDX-001", max_per_reply=limit) == expected


@pytest.mark.parametrize("n, expected", [(20, []), (21, ["FAIL"])])
def test_idx_001_a_planned_path(n, expected):
    waypoints = ",".join(f"{100.0 + i},0.0,300.0,180.0,0.0,0.0,0,0" for i in range(n))
    reply = f"105,1103,1,{n},0,{waypoints}"
    assert verdicts([START, ("105,1,2", reply)], "IDX-001") == expected


# ---------------------------------------------------------------------------------------- IDX-007
def do_list(entries: list[str]) -> str:
    return ",".join(entries)


@pytest.mark.parametrize("entry, expected", [
    ("-1", []), ("0", []), ("999", []),          # the values allowed
    ("-2", ["FAIL"]), ("1000", ["FAIL"]),       # one past them
])
def test_idx_007_each_entry(entry, expected):
    entries = ["-1"] * 64
    entries[37] = entry
    path = ("105,1,2", f"105,1103,1,1,0,{poses(1)}")
    reply = f"106,1106,{do_list(entries)}"
    assert verdicts([START, path, ("106,1,1", reply)], "IDX-007") == expected


@pytest.mark.parametrize("count, expected", [(64, []), (63, ["FAIL"]), (65, ["FAIL"])])
def test_idx_007_exactly_64_entries(count, expected):
    path = ("105,1,2", f"105,1103,1,1,0,{poses(1)}")
    reply = f"106,1106,{do_list(['5'] * count)}"
    assert verdicts([START, path, ("106,1,1", reply)], "IDX-007") == expected


@pytest.mark.parametrize("entry, expected", [("999", []), ("1000", ["FAIL"]), ("-2", ["FAIL"])])
def test_idx_007_the_viz_do_list(entry, expected):
    entries = ["0"] * 64
    entries[0] = entry
    fetch = ("205,1", f"205,2100,1,1,0,{poses(1)}")
    assert verdicts([VIZ_START, fetch, ("206,1", f"206,2102,{do_list(entries)}")], "IDX-007") == expected


# ---------------------------------------------------------------------------------------- IDX-009
# "Project ID 1–99, recipe 1–99, pose type within the profile's range, expectedCount ≥ 0, ..."
@pytest.mark.parametrize("recipe, expected", [(1, []), (99, []), (0, ["FAIL"]), (100, ["FAIL"])])
def test_idx_009_recipe(recipe, expected):
    assert verdicts([(f"103,1,{recipe}", "103,1107")], "IDX-009") == expected


@pytest.mark.parametrize("project, expected", [(1, []), (99, []), (0, ["FAIL"]), (100, ["FAIL"])])
def test_idx_009_project(project, expected):
    assert verdicts([(f"101,{project},0,0,{ZEROS}", "101,1102")], "IDX-009") == expected


@pytest.mark.parametrize("profile, pose_type, expected", [
    # protocol.md §7: 101 pose type 0-3 from 1.8 on, 0-2 in 1.6 (1 = six current joints there).
    ("2.2", 0, []), ("2.2", 1, []), ("2.2", 3, []), ("2.2", 4, ["FAIL"]),
    ("2.1", 1, []), ("2.1", 3, []), ("2.1", 4, ["FAIL"]),
    ("1.8", 1, []), ("1.8", 3, []), ("1.8", 4, ["FAIL"]),
    ("1.6", 1, []), ("1.6", 2, []), ("1.6", 3, ["FAIL"]),
])
def test_idx_009_start_pose_type(profile, pose_type, expected):
    pose = {0: ZEROS, 1: ",".join(["1.0"] * (6 if profile == "1.6" else 12)), 2: ",".join(["1.0"] * 6),
            3: ",".join(["1.0"] * 6), 4: ",".join(["1.0"] * 6)}[pose_type]
    found = check_conversation([(f"101,1,0,{pose_type},{pose}", "101,1102")], profile=profile)
    assert [f.verdict for f in found if f.rule == "IDX-009"] == expected


@pytest.mark.parametrize("expected_count, expected", [(0, []), (-1, ["FAIL"])])
def test_idx_009_expected_count(expected_count, expected):
    assert verdicts([(f"101,1,{expected_count},0,{ZEROS}", "101,1102")], "IDX-009") == expected


# ---------------------------------------------------------------------------------------- STS-002
# "Every other status is an error code the profile defines, from a range its command may use:
# Mech-Vision commands 1001–1099, 6001–6199 (project-defined) or 3001–3096; Mech-Viz commands
# 2001–2099 or 3001–3096; 701 7001–7099 or 3001–3096. 3097–3099 are robot-local and never on the wire."
@pytest.mark.parametrize("status, expected", [
    (1001, []), (1053, []), (6001, []), (6199, []), (3001, []), (3008, []),
    (6200, ["FAIL"]), (3097, ["FAIL"]), (3099, ["FAIL"]), (2001, ["FAIL"]), (7001, ["FAIL"]),
])
def test_sts_002_a_mech_vision_command(status, expected):
    assert verdicts([START, ("102,1", f"102,{status}")], "STS-002") == expected


@pytest.mark.parametrize("status, expected", [
    (2001, []), (2047, []), (3001, []), (3008, []),
    (3097, ["FAIL"]), (3098, ["FAIL"]), (1002, ["FAIL"]), (7001, ["FAIL"]),
])
def test_sts_002_a_mech_viz_command(status, expected):
    assert verdicts([VIZ_START, ("205,1", f"205,{status}")], "STS-002") == expected


@pytest.mark.parametrize("status, expected", [
    (7001, []), (7004, []), (3001, []), (3097, ["FAIL"]), (2001, ["FAIL"]), (1001, ["FAIL"]),
])
def test_sts_002_the_calibration_command(status, expected):
    assert verdicts([(f"701,0,{ZEROS},{ZEROS}", f"701,{status}")], "STS-002") == expected


# ---------------------------------------------------------------------------------------- SEQ-007
# "When a Viz cycle sets both an index and a branch, 204 comes before 203." (SHOULD: NON_STRICT)
INDEX, BRANCH = ("204,1,2", "204,2106"), ("203,1,1", "203,2105")


@pytest.mark.parametrize("order, expected", [
    ([INDEX, BRANCH], []),                      # index first: as the rule says
    ([BRANCH, INDEX], ["NON_STRICT"]),          # branch first
    ([BRANCH], []), ([INDEX], []),              # only one of them: nothing to order
    ([BRANCH, VIZ_START, INDEX], []),           # a new cycle between them
])
def test_seq_007_index_before_branch(order, expected):
    assert verdicts([VIZ_START, *order], "SEQ-007") == expected


# ---------------------------------------------------------------------------------------- SEQ-004
# "After a batch with all-sent 0, the next fetch for that project is the same command, and no new
# 101 for it comes before all-sent 1." One abandoned fetch is one observation.
@pytest.mark.parametrize("after, expected", [
    ([("102,1", f"102,1100,1,1,0,{poses(1)}")], []),                    # finished with all-sent 1
    ([(f"101,1,0,0,{ZEROS}", "101,1102")], ["NON_STRICT"]),             # a new 101 abandons it
    ([(f"101,1,0,0,{ZEROS}", None)], ["NON_STRICT"]),                   # ... even unanswered, at the trace's end
    ([], ["NON_STRICT"]),                                               # the trace ends with more promised
    ([("601", "601,0"), ("102,1", f"102,1100,1,1,0,{poses(1)}")], []),  # other commands in between
])
def test_seq_004_an_open_fetch(after, expected):
    first = ("102,1", f"102,1100,0,1,0,{poses(1)}")
    assert verdicts([START, first, *after], "SEQ-004") == expected
