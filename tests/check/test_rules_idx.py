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


# ---------------------------------------------------------------------------------------- IDX-002
# "With expectedCount N > 0 in 101, the points delivered over the cycle total at most N."
def start_expecting(n: int, project: int = 1) -> tuple[str, str]:
    return (f"101,{project},{n},0,{ZEROS}", "101,1102")


def batch(n: int, all_sent: int, project: int = 1) -> tuple[str, str]:
    return (f"102,{project}", f"102,1100,{all_sent},{n},0,{poses(n)}")


@pytest.mark.parametrize("expected_count, batches, expected", [
    (3, [3], []),                               # exactly N in one batch (the limit)
    (3, [4], ["FAIL"]),                         # N + 1 in one batch
    (3, [2], []),                               # fewer than N
    (1, [1], []), (1, [2], ["FAIL"]),           # the smallest N
    (3, [2, 1], []),                            # N over two batches
    (3, [2, 2], ["FAIL"]),                      # N + 1 over two batches
    (5, [2, 2, 1], []),                         # N over three batches
    (5, [2, 2, 2], ["FAIL"]),                   # N + 1 over three batches
    (0, [20, 20, 5], []),                       # N = 0: all results, no limit
    (0, [1], []),
])
def test_idx_002_points_delivered_over_the_cycle(expected_count, batches, expected):
    replies = [batch(n, 1 if i == len(batches) - 1 else 0) for i, n in enumerate(batches)]
    assert verdicts([start_expecting(expected_count), *replies], "IDX-002") == expected


def test_idx_002_without_a_101_there_is_no_expected_count():
    # A fetch before any 101 (SEQ-001's): no expectedCount to hold the points to.
    assert verdicts([("102,1", f"102,1100,1,3,0,{poses(3)}")], "IDX-002") == []


@pytest.mark.parametrize("second_count, second_batch, expected", [
    (3, 3, []),                 # a new cycle starts counting again
    (3, 4, ["FAIL"]),           # ... and is held to its own N
    (0, 20, []),                # the new cycle asks for all results
    (2, 3, ["FAIL"]),           # the new cycle's smaller N applies
])
def test_idx_002_a_new_cycle_resets_the_count(second_count, second_batch, expected):
    conversation = [start_expecting(3), batch(3, 1),
                    start_expecting(second_count), batch(second_batch, 1)]
    assert verdicts(conversation, "IDX-002") == expected


@pytest.mark.parametrize("other_batch, own_batch, expected", [
    (5, 1, []),                 # project 2's points do not count towards project 1's N
    (1, 2, ["FAIL"]),           # project 1's own total is still N + 1
])
def test_idx_002_the_count_is_per_project(other_batch, own_batch, expected):
    # Project 1 asks for at most 2; project 2, started between its batches, asks for all.
    conversation = [start_expecting(2, 1), batch(1, 0, 1),
                    start_expecting(0, 2), batch(other_batch, 1, 2),
                    batch(own_batch, 1, 1)]
    assert verdicts(conversation, "IDX-002") == expected


CUSTOM_POINT = "100.0,0.0,300.0,180.0,0.0,0.0,1"          # x,y,z,a,b,c,label of a 110 reply


@pytest.mark.parametrize("replies, expected", [
    (2, []),                    # one point per reply: N replies deliver N points
    (3, ["FAIL"]),              # the (N + 1)-th point
])
def test_idx_002_one_point_per_reply(replies, expected):
    fetch = [("110,1", f"110,1100,{1 if i == replies - 1 else 0},0,{CUSTOM_POINT}") for i in range(replies)]
    conversation = [start_expecting(2), *fetch]
    assert verdicts(conversation, "IDX-002") == expected


# ---------------------------------------------------------------------------------------- IDX-003
# "A batch with all-sent 0 promises more: when the robot repeats that fetch in the same cycle it gets
# a further batch (or an error other than the command's "no result" code). After all-sent 1, a repeat
# without a new start gets the "no result" code, not a batch. A fetch the robot abandons is judged by
# SEQ-004, not here. 110/111/210 carry exactly one point per reply."
# The "no result" code of a started cycle (protocol.md §3 and §6): 1002 for the Mech-Vision fetches
# (102/105/110/111), 2022 for the Mech-Viz ones (205/210). Only IDX-003's verdicts are asserted: a
# repeat after all-sent 1 is also SEQ-012's (the robot's side).
WP6 = "100.0,0.0,300.0,180.0,0.0,0.0"
FAMILIES = {
    # command: (start, request, reply with the all-sent flag s, "no result" code, another error)
    102: (START, "102,1", lambda s: f"102,1100,{s},1,0,{poses(1)}", 1002, 1015),
    105: (START, "105,1,2", lambda s: f"105,1103,{s},1,0,{WP6},0,0", 1002, 1027),
    110: (START, "110,1", lambda s: f"110,1100,{s},0,{CUSTOM_POINT}", 1002, 1015),
    111: (START, "111,1,2", lambda s: f"111,1103,{s},0,{WP6},1,0,100", 1002, 1027),
    205: (VIZ_START, "205,2", lambda s: f"205,2100,{s},1,0,{WP6},0,0", 2022, 2008),
    210: (VIZ_START, "210,2", lambda s: f"210,2100,{s},0,{WP6},1,0,100", 2022, 2008),
}


def idx_003_case(cmd: int, *steps: str) -> list[tuple[str, str]]:
    """The family's start, then each step: "more" / "last" (a batch with all-sent 0 / 1), "none" (the
    "no result" code), "error" (another error), "start" (a new start), "601" (another command)."""
    start, request, reply, none, error = FAMILIES[cmd]
    conversation = [start]
    for step in steps:
        conversation.append({"more": (request, reply(0)), "last": (request, reply(1)),
                             "none": (request, f"{cmd},{none}"), "error": (request, f"{cmd},{error}"),
                             "start": start, "601": ("601", "601,0")}[step])
    return conversation


@pytest.mark.parametrize("steps, expected", [
    (["more", "last"], []),                     # the promise kept: a further batch
    (["more", "more", "last"], []),
    (["more", "error"], []),                    # an error other than "no result"
    (["more", "none"], ["FAIL"]),               # "no result" after a promise of more
    (["more", "more", "none"], ["FAIL"]),
    (["more", "601", "none"], ["FAIL"]),        # another command in between changes nothing
    (["more", "601", "last"], []),
    (["last", "none"], []),                     # after all-sent 1: the "no result" code
    (["last", "last"], ["FAIL"]),               # ... not a batch
    (["last", "more"], ["FAIL"]),
    (["last", "none", "none"], []),
    (["more", "last", "more"], ["FAIL"]),
    (["last", "start", "last"], []),            # a new start: a batch again
    (["last", "start", "more", "last"], []),
    (["more", "start", "none"], []),            # abandoned (SEQ-004's): the new cycle may have nothing
    (["more"], []),                             # abandoned at the trace's end: SEQ-004's, not here
    (["more", "start", "last"], []),
    (["last"], []), (["none"], []),             # a single reply promises nothing
])
@pytest.mark.parametrize("cmd", sorted(FAMILIES))
def test_idx_003_the_promise_of_all_sent(cmd, steps, expected):
    assert verdicts(idx_003_case(cmd, *steps), "IDX-003") == expected


@pytest.mark.parametrize("cmd, between, expected", [
    (102, (f"101,2,0,0,{ZEROS}", "101,1102"), ["FAIL"]),    # another project's start is no new start
    (102, START, []),                                       # project 1's own start is
    (205, VIZ_START, []),
    # A batch after 202: rules.md's Viz cycle runs "from a 201 up to the next 201 or 202", so a 205
    # after 202 is no repeat within the cycle but a fetch outside any (the robot's SEQ-008). The
    # sentence's "without a new start" could also be read to cover it; we follow the cycle definition.
    (205, ("202", "202,2104"), []),
])
def test_idx_003_what_is_a_new_start(cmd, between, expected):
    start, request, reply, _, _ = FAMILIES[cmd]
    conversation = [start, (request, reply(1)), between, (request, reply(1))]
    assert verdicts(conversation, "IDX-003") == expected


@pytest.mark.parametrize("cmd", [102, 105, 110, 111])
@pytest.mark.parametrize("code, after, expected", [
    # protocol.md §3: a Mech-Vision fetch's "no result" codes are 1020 (never started) and 1002
    # (nothing left); either one after all-sent 0 breaks the promise, either one after all-sent 1 keeps it.
    (1020, 0, ["FAIL"]), (1002, 0, ["FAIL"]), (1020, 1, []), (1002, 1, []),
])
def test_idx_003_each_no_result_code_of_a_vision_fetch(cmd, code, after, expected):
    start, request, reply, _, _ = FAMILIES[cmd]
    assert verdicts([start, (request, reply(after)), (request, f"{cmd},{code}")], "IDX-003") == expected


@pytest.mark.parametrize("cmd", sorted(FAMILIES))
def test_idx_003_after_all_sent_1_another_error_is_no_batch(cmd):
    # "gets the "no result" code, not a batch": the rule's point is that no further batch comes. An
    # error a fetch may get at any time (here the family's other error) is read as no breach; a strict
    # reading ("only the no result code") would fail it. The reading is an interpretation (see report).
    assert verdicts(idx_003_case(cmd, "last", "error"), "IDX-003") == []


# "110/111/210 carry exactly one point per reply": their layouts (protocol.md §4) have no point count,
# so a reply of two waypoints, or of none, is a reply of the wrong field count. Precedence 3 gives
# IDX-007/008/010 (not IDX-003) the field over FRM-006, so that one observation is FRM-006's FAIL
# and not IDX-003's as well; one waypoint passes both.
@pytest.mark.parametrize("request_, reply, expected_frm_006", [
    ("111,1,2", f"111,1103,1,0,{WP6},1,0,100", []),                            # one waypoint
    ("111,1,2", f"111,1103,1,0,{WP6},1,0,100,{WP6},2,0,50", ["FAIL"]),         # two
    ("111,1,2", "111,1103,1,0", ["FAIL"]),                                     # none
    ("210,2", f"210,2100,1,0,{WP6},1,0,100", []),
    ("210,2", f"210,2100,1,0,{WP6},1,0,100,{WP6},2,0,50", ["FAIL"]),
    ("210,2", "210,2100,1,0", ["FAIL"]),
    ("110,1", f"110,1100,1,0,{CUSTOM_POINT}", []),
    ("110,1", "110,1100,1,0", ["FAIL"]),
])
def test_idx_003_one_point_per_reply(request_, reply, expected_frm_006):
    start = VIZ_START if request_.startswith("210") else START
    assert verdicts([start, (request_, reply)], "IDX-003") == []
    assert verdicts([start, (request_, reply)], "FRM-006") == expected_frm_006


# ---------------------------------------------------------------------------------------- IDX-005
# "203's exit N and 204's index N are ≥ 1 (they select N−1)."
@pytest.mark.parametrize("n, reply, expected", [
    (1, "2105", []),            # the limit: selects exit 0
    (2, "2105", []), (99, "2105", []),
    (0, "2018", ["FAIL"]),      # one below it
    (-1, "2018", ["FAIL"]),
])
def test_idx_005_the_exit_of_203(n, reply, expected):
    assert verdicts([VIZ_START, (f"203,1,{n}", f"203,{reply}")], "IDX-005") == expected


@pytest.mark.parametrize("n, reply, expected", [
    (1, "2106", []), (2, "2106", []), (99, "2106", []),
    (0, "2027", ["FAIL"]), (-1, "2027", ["FAIL"]),
])
def test_idx_005_the_index_of_204(n, reply, expected):
    assert verdicts([VIZ_START, (f"204,2,{n}", f"204,{reply}")], "IDX-005") == expected


@pytest.mark.parametrize("request_", ["203,1,0", "204,2,0"])
def test_idx_005_judges_the_request_whatever_the_answer(request_):
    # The robot's request breaks the rule even when the vision side answers success.
    cmd = request_[:3]
    assert verdicts([VIZ_START, (request_, f"{cmd},{2105 if cmd == '203' else 2106}")], "IDX-005") == ["FAIL"]


@pytest.mark.parametrize("request_, expected", [
    ("203,0,1", []),            # the step ID is not what the rule bounds
    ("204,0,1", []),
])
def test_idx_005_bounds_only_n(request_, expected):
    cmd = request_[:3]
    assert verdicts([VIZ_START, (request_, f"{cmd},{2024 if cmd == '203' else 2026}")], "IDX-005") == expected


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


@pytest.mark.parametrize("reply", ["106,1106", "206,2102"])
def test_idx_007_a_do_list_with_no_entries_at_all(reply):
    # "exactly 64 entries": none is 64 short of them.
    path = ("105,1,2", f"105,1103,1,1,0,{poses(1)}") if reply.startswith("106") else ("205,1", f"205,2100,1,1,0,{poses(1)}")
    start = START if reply.startswith("106") else VIZ_START
    request = "106,1,1" if reply.startswith("106") else "206,1"
    assert verdicts([start, path, (request, reply)], "IDX-007") == ["FAIL"]


@pytest.mark.parametrize("entry, expected", [("999", []), ("1000", ["FAIL"]), ("-2", ["FAIL"])])
def test_idx_007_the_viz_do_list(entry, expected):
    entries = ["0"] * 64
    entries[0] = entry
    fetch = ("205,1", f"205,2100,1,1,0,{poses(1)}")
    assert verdicts([VIZ_START, fetch, ("206,1", f"206,2102,{do_list(entries)}")], "IDX-007") == expected


# ---------------------------------------------------------------------------------------- IDX-008
# "Plan data has exactly 21 values; the first 10 (labels) are integers." Plan data (protocol.md §4)
# is carried by a Vision Move waypoint (isVM = 1) of 111, and of 210 in formats 3/4:
# `...,p1..p6,moveType,toolId,speed,plan1..plan21,N,e1..eN`. Precedence 3: IDX-008 over FRM-006.
PLAN = ["1", "0", "0", "0", "0", "0", "0", "0", "0", "0",      # labels (10 integers)
        "1", "1", "0", "0.0", "0.0", "25.0", "0", "0", "300.0", "200.0", "150.0"]


def vm_111(tail: list[str]) -> list[tuple[str, str]]:
    return [START, ("111,1,2", f"111,1103,1,1,{WP6},2,0,20,{','.join(tail)}")]


def vm_210(tail: list[str], fmt: int = 4) -> list[tuple[str, str]]:
    return [VIZ_START, (f"210,{fmt}", f"210,2100,1,1,{WP6},2,0,20,{','.join(tail)}")]


# A 22nd value after the plan data is, by the layout, the custom-data count N: 22 values on the wire
# are 21 plan values and N (a wrong N is IDX-010's).
@pytest.mark.parametrize("tail, expected", [
    (PLAN + ["0"], []),                         # 22 values: 21, then N = 0
    (PLAN, []),                                 # 21 values, the waypoint ends after them (N = 0)
    (PLAN + ["2", "7", "8"], []),               # 21 values, then N = 2 and its 2 elements
    (PLAN[:20], ["FAIL"]),                      # 20 values
    (PLAN[:10], ["FAIL"]),
])
@pytest.mark.parametrize("carrier", ["111", "210 format 3", "210 format 4"])
def test_idx_008_exactly_21_values(tail, expected, carrier):
    conversation = {"111": vm_111, "210 format 3": lambda t: vm_210(t, 3),
                    "210 format 4": lambda t: vm_210(t, 4)}[carrier](tail)
    assert verdicts(conversation, "IDX-008") == expected


def test_idx_008_a_vision_move_waypoint_that_ends_at_its_speed_has_no_plan_data():
    # 111 always carries plan data on its Vision Move waypoint: none at all is 0 of 21 values.
    assert verdicts([START, ("111,1,2", f"111,1103,1,1,{WP6},2,0,20")], "IDX-008") == ["FAIL"]


@pytest.mark.parametrize("request_", ["210,1.0", "210,5"])
@pytest.mark.parametrize("tail, expected", [
    (PLAN, []), (PLAN + ["2", "7", "8"], []),     # 21 values or more: plan data, then N
    (["3", "1", "2", "3"], []),                   # fewer: custom data only, N and its elements
])
def test_idx_008_a_reply_to_a_210_of_no_known_format_is_read_by_its_shape(request_, tail, expected):
    # Without a format 1-4 to go by (a request that does not parse: FRM-002; format 5: IDX-009) the
    # reply's shape decides whether plan data is there, as the codec reads it: neither rule fails.
    conversation = [VIZ_START, (request_, f"210,2100,1,1,{WP6},2,0,20,{','.join(tail)}")]
    assert verdicts(conversation, "IDX-008") == expected
    assert verdicts(conversation, "IDX-010") == expected
    assert verdicts(conversation, "FRM-006") == []


@pytest.mark.parametrize("fmt", [1, 2])
def test_idx_008_formats_1_and_2_carry_custom_data_however_long(fmt):
    # No plan data in formats 1/2 (protocol.md §4): 22 custom values are N = 22 and its elements.
    conversation = vm_210(["22"] + ["1.5"] * 22, fmt)
    assert verdicts(conversation, "IDX-008") == [] and verdicts(conversation, "IDX-010") == []
    assert verdicts(vm_210(["23"] + ["1.5"] * 22, fmt), "IDX-010") == ["FAIL"]


def test_idx_008_a_22nd_value_is_the_custom_data_count():
    tail = PLAN + ["5"]                         # N = 5, nothing follows
    assert verdicts(vm_111(tail), "IDX-008") == []
    assert verdicts(vm_111(tail), "IDX-010") == ["FAIL"]


@pytest.mark.parametrize("tail, expected", [(PLAN[:20], []), (PLAN[:10], [])])
def test_idx_008_a_short_plan_is_not_frm_006(tail, expected):
    # Precedence 3: the plan data's length is IDX-008's, not a field-count FAIL of FRM-006 as well.
    assert verdicts(vm_111(tail), "FRM-006") == expected
    assert verdicts(vm_210(tail), "FRM-006") == expected


@pytest.mark.parametrize("position, value, expected", [
    (1, "1", []), (10, "4", []),                # integers
    (1, "1.0", ["FAIL"]),                       # a decimal point in the first label
    (10, "1.0", ["FAIL"]),                      # ... in the 10th (the last label)
    (1, "1.5", ["FAIL"]),
    (5, "2.5", ["FAIL"]),
    (11, "1.0", []),                            # the 11th value is no label
    (12, "1.5", []), (21, "150.5", []),
])
@pytest.mark.parametrize("carrier", ["111", "210"])
def test_idx_008_the_first_10_are_integers(position, value, expected, carrier):
    tail = list(PLAN)
    tail[position - 1] = value
    conversation = vm_111(tail + ["0"]) if carrier == "111" else vm_210(tail + ["0"])
    assert verdicts(conversation, "IDX-008") == expected


def test_idx_008_a_waypoint_that_is_no_vision_move_carries_no_plan_data():
    # isVM = 0: nothing after the speed, so no plan data to judge.
    assert verdicts([START, ("111,1,2", f"111,1103,1,0,{WP6},1,0,100")], "IDX-008") == []
    # 210 formats 1/2 carry custom data only: N = 3 and three elements are no short plan.
    assert verdicts([VIZ_START, ("210,2", f"210,2100,1,1,{WP6},2,0,20,3,1,2,3")], "IDX-008") == []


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


# "... wpPoseType 1–2 (210: 1–4), box dimensions > 0." Each request is judged whatever the answer
# (an error code here, so that no fetch has to be set up).
@pytest.mark.parametrize("pose_type, expected", [(1, []), (2, []), (0, ["FAIL"]), (3, ["FAIL"])])
@pytest.mark.parametrize("request_, reply", [("105,1,{}", "105,1002"), ("111,1,{}", "111,1002"),
                                             ("205,{}", "205,2022")])
def test_idx_009_waypoint_pose_type(request_, reply, pose_type, expected):
    start = VIZ_START if request_.startswith("205") else START
    assert verdicts([start, (request_.format(pose_type), reply)], "IDX-009") == expected


@pytest.mark.parametrize("fmt, expected", [(1, []), (2, []), (3, []), (4, []), (0, ["FAIL"]), (5, ["FAIL"])])
def test_idx_009_the_format_of_210(fmt, expected):
    assert verdicts([VIZ_START, (f"210,{fmt}", "210,2022")], "IDX-009") == expected


@pytest.mark.parametrize("dimensions, expected", [
    ("100,50,20", []), ("0.001,0.001,0.001", []),
    ("0,50,20", ["FAIL"]), ("100,0,20", ["FAIL"]), ("100,50,0", ["FAIL"]),
    ("-1,50,20", ["FAIL"]), ("100,50,-0.5", ["FAIL"]),
])
def test_idx_009_box_dimensions(dimensions, expected):
    assert verdicts([(f"501,1,{dimensions}", "501,1108")], "IDX-009") == expected


# ---------------------------------------------------------------------------------------- IDX-010
# "A 110/111/210 custom-data count N equals the number of elements that follow (a 111/210 Vision Move
# waypoint that ends after its plan data has N = 0)." Precedence 3: IDX-010 over FRM-006.
def custom(n: int, follow: int) -> str:
    return ",".join([str(n)] + [f"{i + 0.5}" for i in range(follow)])


@pytest.mark.parametrize("n, follow, expected", [
    (0, 0, []), (1, 1, []), (3, 3, []), (7, 7, []),
    (3, 2, ["FAIL"]),                           # N − 1 follow
    (3, 4, ["FAIL"]),                           # N + 1 follow
    (0, 1, ["FAIL"]), (1, 0, ["FAIL"]),
])
def test_idx_010_110(n, follow, expected):
    reply = f"110,1100,1,{n},{CUSTOM_POINT}" + "".join(f",{i + 0.5}" for i in range(follow))
    assert verdicts([START, ("110,1", reply)], "IDX-010") == expected


@pytest.mark.parametrize("n, follow, expected", [
    (0, 0, []), (2, 2, []),
    (2, 1, ["FAIL"]), (2, 3, ["FAIL"]), (0, 1, ["FAIL"]),
])
@pytest.mark.parametrize("carrier", ["111", "210 format 3", "210 format 4"])
def test_idx_010_after_plan_data(n, follow, expected, carrier):
    tail = PLAN + custom(n, follow).split(",")
    conversation = {"111": vm_111, "210 format 3": lambda t: vm_210(t, 3),
                    "210 format 4": lambda t: vm_210(t, 4)}[carrier](tail)
    assert verdicts(conversation, "IDX-010") == expected


@pytest.mark.parametrize("carrier", ["111", "210 format 3", "210 format 4"])
def test_idx_010_a_vision_move_waypoint_that_ends_after_its_plan_data(carrier):
    conversation = {"111": vm_111, "210 format 3": lambda t: vm_210(t, 3),
                    "210 format 4": lambda t: vm_210(t, 4)}[carrier](list(PLAN))
    assert verdicts(conversation, "IDX-010") == []


@pytest.mark.parametrize("fmt", [1, 2])
@pytest.mark.parametrize("n, follow, expected", [
    (0, 0, []), (2, 2, []), (2, 1, ["FAIL"]), (2, 3, ["FAIL"]),
])
def test_idx_010_210_custom_data_only(fmt, n, follow, expected):
    # 210 formats 1/2: the Vision Move waypoint carries `N,e1..eN` and no plan data.
    reply = f"210,2100,1,1,{WP6},2,0,20,{custom(n, follow)}"
    assert verdicts([VIZ_START, (f"210,{fmt}", reply)], "IDX-010") == expected


@pytest.mark.parametrize("n, follow", [(3, 2), (3, 4)])
def test_idx_010_a_wrong_count_is_not_frm_006(n, follow):
    # Precedence 3: the custom data's count is IDX-010's, not a field-count FAIL of FRM-006 as well.
    reply = f"110,1100,1,{n},{CUSTOM_POINT}" + "".join(f",{i + 0.5}" for i in range(follow))
    assert verdicts([START, ("110,1", reply)], "IDX-010") == ["FAIL"]
    assert verdicts([START, ("110,1", reply)], "FRM-006") == []
