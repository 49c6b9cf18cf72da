"""The *program* IDX rules at their edges (docs/spec/rules.md; batching in protocol.md §3, the
library's behaviour in §8; events in trace-format.md).

Conversations interleave frames with hand-written robot-program events (tests/support/program_cases.py).
Expected findings are written here by hand from each rule's sentence, never produced by the checker.
Rules marked *program* are INAPPLICABLE without the events they compare (never silently passed).
"""
from __future__ import annotations

import pytest

from ..support.program_cases import (
    FETCHES, RECONNECT, STARTED, call, failed_fetch, fetch_call, fetched, outcome, pts, read, replies, verdicts,
    without_events,
)

STORE = pts(3)
FETCHED = STARTED + fetched("102", STORE)         # pose_num 3


# ---------------------------------------------------------------------------------------- IDX-006
# "*program* — mm_get_pos-family indexes are within 1..pose_num of the last fetch, and index i
# yields the i-th point delivered (1-based)."
@pytest.mark.parametrize("index, expected", [
    (0, ["FAIL"]),            # one below the range (a 0-based first index)
    (1, []),                  # the first point
    (3, []),                  # pose_num
    (4, ["FAIL"]),            # pose_num + 1
    (-1, ["FAIL"]),
])
def test_idx_006_the_index_range(index, expected):
    point, status = (STORE[index - 1], 1100) if 1 <= index <= 3 else (None, 3098)
    assert outcome(FETCHED + [read("mm_get_pos", index, point, status)], "IDX-006") == \
        (expected, "FAIL" if expected else "PASS")


@pytest.mark.parametrize("index, returned, expected", [
    (1, 0, []), (2, 1, []), (3, 2, []),     # index i: the i-th point (list position i - 1)
    (2, 0, ["FAIL"]),                       # the point before it
    (2, 2, ["FAIL"]),                       # the point after it (a 0-based reading)
    (1, 1, ["FAIL"]), (3, 0, ["FAIL"]),
])
def test_idx_006_index_i_yields_the_i_th_point(index, returned, expected):
    assert verdicts(FETCHED + [read("mm_get_pos", index, STORE[returned], 1100)], "IDX-006") == expected


# A Lua number with an integral value is an index (`store[2.0]` is `store[2]`; the library reads it
# with math.tointeger); a trace records it as the JSON number 2.0.
# A number that is not whole (2.5) selects nothing.
@pytest.mark.parametrize("index, point, expected", [
    (2.0, STORE[1], []), (3.0, STORE[2], []),
    (4.0, None, ["FAIL"]), (0.0, None, ["FAIL"]), (2.5, None, ["FAIL"]),
])
def test_idx_006_an_index_written_as_a_float(index, point, expected):
    status = 1100 if point is not None else 3098
    assert verdicts(FETCHED + [read("mm_get_pos", index, point, status)], "IDX-006") == expected


def test_idx_006_a_point_read_again_is_the_same_point():
    program = FETCHED + [read("mm_get_pos", 2, STORE[1], 1100), read("mm_get_pos", 2, STORE[1], 1100)]
    assert verdicts(program, "IDX-006") == []


def test_idx_006_a_point_altered_on_the_way_fails():
    altered = list(STORE[0])
    altered[2] += 1.0                        # z one millimetre off what was delivered
    assert verdicts(FETCHED + [read("mm_get_pos", 1, altered, 1100)], "IDX-006") == ["FAIL"]


# -- the points delivered over all the replies of a fetch: 25 points in 20 + 5
MANY = pts(25)
BATCHED = STARTED + fetched("102", MANY)


@pytest.mark.parametrize("index, returned, expected", [
    (20, 19, []),             # the last point of the first reply
    (21, 20, []),             # the first point of the second reply
    (25, 24, []),             # pose_num
    (21, 0, ["FAIL"]),        # counting within the last reply only
    (5, 24, ["FAIL"]),
])
def test_idx_006_over_a_fetch_of_two_replies(index, returned, expected):
    assert verdicts(BATCHED + [read("mm_get_pos", index, MANY[returned], 1100)], "IDX-006") == expected


@pytest.mark.parametrize("index, expected", [(25, []), (26, ["FAIL"])])
def test_idx_006_pose_num_of_a_fetch_of_two_replies(index, expected):
    point, status = (MANY[index - 1], 1100) if index <= 25 else (None, 3098)
    assert verdicts(BATCHED + [read("mm_get_pos", index, point, status)], "IDX-006") == expected


# -- pose_num "of the last fetch"
LATER = pts(2, first=10)
REFETCHED = FETCHED + fetched("102", LATER)       # 3 points, then 2 others: pose_num 2


@pytest.mark.parametrize("index, point, expected", [
    (2, LATER[1], []),                 # the last fetch's point
    (2, STORE[1], ["FAIL"]),           # the earlier fetch's point at that index
    (1, LATER[0], []),
    (3, None, ["FAIL"]),               # within the earlier fetch's pose_num, outside the last one's
])
def test_idx_006_the_last_fetch_counts(index, point, expected):
    status = 1100 if point is not None else 3098
    assert verdicts(REFETCHED + [read("mm_get_pos", index, point, status)], "IDX-006") == expected


# -- every store reader and its fetch, and the dispatcher
@pytest.mark.parametrize("family", FETCHES)
@pytest.mark.parametrize("index, returned, expected", [
    (1, 0, []), (2, 1, []),             # 1 and pose_num, each its point
    (0, None, ["FAIL"]), (3, None, ["FAIL"]),
    (1, 1, ["FAIL"]),                   # the wrong point
])
def test_idx_006_every_store_reader(family, index, returned, expected):
    spec = FETCHES[family]
    store = pts(2)
    point, status = (store[returned], spec["status"]) if returned is not None else (None, 3098)
    program = spec["start"] + fetched(family, store) + [read(spec["reader"], index, point, status)]
    assert verdicts(program, "IDX-006") == expected


@pytest.mark.parametrize("dispatcher", ["mm_get_posjps", "getPosejps"])
@pytest.mark.parametrize("index, returned, expected", [
    (3, 2, []), (4, None, ["FAIL"]), (2, 0, ["FAIL"]),
])
def test_idx_006_a_dispatched_read(dispatcher, index, returned, expected):
    point, status = (STORE[returned], 1100) if returned is not None else (None, 3098)
    program = FETCHED + [read("mm_get_pos", index, point, status, dispatcher=dispatcher)]
    assert verdicts(program, "IDX-006") == expected


def test_idx_006_a_read_after_a_failed_fetch_is_sts_008():
    # Precedence ("one observation, one finding", the most specific rule): a read of the store a
    # failed fetch emptied is STS-008's use after a failed fetch, not also an IDX-006 range finding.
    program = FETCHED + failed_fetch() + [read("mm_get_pos", 1, None, 3098)]
    assert verdicts(program, "STS-008") == ["FAIL"]
    assert verdicts(program, "IDX-006") == []


def test_idx_006_an_unknown_option_reads_no_store():
    program = FETCHED + [call("mm_get_posjps", ["mm_get_position", 9], [], 3097)]
    assert outcome(program, "IDX-006") == ([], "INAPPLICABLE")


def test_idx_006_a_read_before_any_fetch_is_outside_an_empty_store():
    # No fetch yet: pose_num is 0, so index 1 is not within 1..pose_num (the library answers 3098).
    assert outcome(STARTED + [read("mm_get_pos", 1, None, 3098)], "IDX-006") == (["FAIL"], "FAIL")


def test_idx_006_is_inapplicable_without_store_reads():
    program = FETCHED + [read("mm_get_pos", 4, None, 3098)]
    assert outcome(without_events(program), "IDX-006") == ([], "INAPPLICABLE")
    assert outcome(FETCHED, "IDX-006") == ([], "INAPPLICABLE")      # events, but no mm_get_pos-family call


# ---------------------------------------------------------------------------------------- IDX-011
# "*program* — an mm_get_*_data call keeps fetching until all-sent 1 or an error; when it ends with
# all-sent 1 it returns the number of points its replies delivered, when it ends with an error it
# returns 0."
@pytest.mark.parametrize("n, returned, expected", [
    (3, 3, []),
    (3, 2, ["FAIL"]), (3, 4, ["FAIL"]),     # off by one either way
    (3, 0, ["FAIL"]),
    (1, 1, []), (1, 0, ["FAIL"]),
    (20, 20, []), (20, 19, ["FAIL"]), (20, 21, ["FAIL"]),
])
def test_idx_011_one_reply(n, returned, expected):
    program = STARTED + replies("102", pts(n)) + [fetch_call("102", returned)]
    assert outcome(program, "IDX-011") == (expected, "FAIL" if expected else "PASS")


@pytest.mark.parametrize("n, returned, expected", [
    (25, 25, []),                           # 20 + 5: every point of both replies
    (25, 24, ["FAIL"]), (25, 26, ["FAIL"]),
    (25, 5, ["FAIL"]),                      # the last reply's count
    (25, 20, ["FAIL"]),                     # the first reply's count
    (41, 41, []), (41, 40, ["FAIL"]),       # 20 + 20 + 1
    (40, 40, []), (40, 20, ["FAIL"]),       # 20 + 20
])
def test_idx_011_over_all_replies(n, returned, expected):
    program = STARTED + replies("102", pts(n)) + [fetch_call("102", returned)]
    assert verdicts(program, "IDX-011") == expected


@pytest.mark.parametrize("limit, n, returned, expected", [
    (1, 3, 3, []), (1, 3, 1, ["FAIL"]),     # a batch limit of 1: three replies of one point
    (30, 31, 31, []), (30, 31, 30, ["FAIL"]),
])
def test_idx_011_with_a_declared_batch_limit(limit, n, returned, expected):
    program = STARTED + replies("102", pts(n), per_reply=limit) + [fetch_call("102", returned)]
    assert verdicts(program, "IDX-011", max_per_reply=limit) == expected


@pytest.mark.parametrize("returned", [20, 0, 21])
def test_idx_011_a_call_that_stops_at_all_sent_0_fails(returned):
    # it ended neither with all-sent 1 nor with an error: whatever it returns
    program = STARTED + replies("102", pts(20), last_all_sent=0) + [fetch_call("102", returned)]
    assert verdicts(program, "IDX-011") == ["FAIL"]


@pytest.mark.parametrize("returned, expected", [(0, []), (1, ["FAIL"]), (3, ["FAIL"])])
@pytest.mark.parametrize("code", [1002, 1020, 1015])
def test_idx_011_an_error_returns_0(code, returned, expected):
    program = STARTED + [("102,1", f"102,{code}"), fetch_call("102", returned, code)]
    assert verdicts(program, "IDX-011") == expected


@pytest.mark.parametrize("returned, expected", [
    (0, []),
    (20, ["FAIL"]),                         # the points delivered before the error
    (21, ["FAIL"]),
])
def test_idx_011_an_error_after_a_batch_returns_0(returned, expected):
    program = STARTED + replies("102", pts(20), last_all_sent=0) + [("102,1", "102,1015"),
                                                                     fetch_call("102", returned, 1015)]
    assert verdicts(program, "IDX-011") == expected


@pytest.mark.parametrize("returned, expected", [(0, []), (20, ["FAIL"])])
@pytest.mark.parametrize("cause, exchange", [
    ("timeout", ("102,1", None)), ("echo", ("102,1", "101,1102")), ("parse", ("102,1", "102,1100,1,2,0,1.0")),
])
def test_idx_011_a_local_failure_returns_0(cause, exchange, returned, expected):
    program = STARTED + replies("102", pts(20), last_all_sent=0) + [
        exchange, fetch_call("102", returned, 3099, error=cause), RECONNECT]
    assert verdicts(program, "IDX-011") == expected


@pytest.mark.parametrize("family", FETCHES)
@pytest.mark.parametrize("n, returned, expected", [
    (3, 3, []), (3, 2, ["FAIL"]), (3, 1, ["FAIL"]), (3, 4, ["FAIL"]),
])
def test_idx_011_every_fetch_function(family, n, returned, expected):
    # 110 / 111 / 210 deliver one point per reply: three replies; the others one reply of three.
    spec = FETCHES[family]
    program = spec["start"] + replies(family, pts(n)) + [fetch_call(family, returned)]
    assert verdicts(program, "IDX-011") == expected


@pytest.mark.parametrize("family", FETCHES)
@pytest.mark.parametrize("returned, expected", [(0, []), (1, ["FAIL"])])
def test_idx_011_every_fetch_function_after_an_error(family, returned, expected):
    spec = FETCHES[family]
    code = 2022 if family in ("205", "210") else 1002
    cmd = spec["request"].split(",")[0]
    program = spec["start"] + replies(family, pts(1), last_all_sent=0) + [
        (spec["request"], f"{cmd},{code}"), fetch_call(family, returned, code)]
    assert verdicts(program, "IDX-011") == expected


@pytest.mark.parametrize("name", ["mm_get_data", "getData"])
@pytest.mark.parametrize("returned, expected", [(25, []), (5, ["FAIL"])])
def test_idx_011_a_dispatched_fetch(name, returned, expected):
    program = STARTED + replies("102", pts(25)) + [call(name, ["mm_get_vis_data", 1], [returned], 1100)]
    assert verdicts(program, "IDX-011") == expected


@pytest.mark.parametrize("returned, expected", [(2, []), (5, ["FAIL"]), (3, ["FAIL"])])
def test_idx_011_a_finished_fetch_then_another_before_the_call(returned, expected):
    # Two whole fetches (each to all-sent 1) and one call event: the call's replies are the second's.
    program = STARTED + replies("102", pts(3)) + replies("102", pts(2)) + [fetch_call("102", returned)]
    assert verdicts(program, "IDX-011") == expected


def test_idx_011_each_fetch_call_counts_its_own_replies():
    program = STARTED + fetched("102", pts(3)) + replies("102", pts(2)) + [fetch_call("102", 5)]
    assert verdicts(program, "IDX-011") == ["FAIL"]     # the second call delivered 2, not 3 + 2
    program = STARTED + fetched("102", pts(3)) + fetched("102", pts(2))
    assert verdicts(program, "IDX-011") == []


@pytest.mark.parametrize("before", [STARTED, []], ids=["after the start's call", "the first event"])
def test_idx_011_a_call_with_no_reply_since_the_last_one_has_nothing_to_compare(before):
    # No fetch reply came since the previous call (or the trace's start): nothing says what it returns.
    assert outcome(before + [fetch_call("102", 3)], "IDX-011") == ([], "INAPPLICABLE")


def test_idx_011_an_error_is_judged_by_the_call_that_got_it_alone():
    # The error's call returned 0; a later call with no reply since compares nothing (it would be
    # wrong to hold it to the earlier call's error).
    program = STARTED + [("102,1", "102,1015"), fetch_call("102", 0, 1015), fetch_call("102", 3)]
    assert outcome(program, "IDX-011") == ([], "PASS")


def test_idx_011_is_inapplicable_without_program_events():
    program = STARTED + replies("102", pts(3)) + [fetch_call("102", 2)]
    assert outcome(without_events(program), "IDX-011") == ([], "INAPPLICABLE")
