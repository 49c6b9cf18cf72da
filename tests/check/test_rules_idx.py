"""IDX rules at their edges (docs/spec/rules.md; layouts in protocol.md §4). IDX-004 has its own
file (test_rules_idx_vision_move.py).

- IDX-001: "A 102/105/205 reply carries 0 < n ≤ the batch limit (20 by default; the trace metadata
  may declare 1–30)."
- IDX-007: "A DO list has exactly 64 entries, each −1 or 0–999."

Expected findings are written here by hand from each rule's sentence, never produced by the
checker: the limit itself passes, one step past it fails, on both sides.
"""
from __future__ import annotations

import pytest

from ..support.in_memory import check_conversation
from ..support.rule_cases import ZEROS, START, VIZ_START, verdicts, poses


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
