"""The *program* STS rules at their edges (docs/spec/rules.md; codes in protocol.md §6, the library's
behaviour in §8; events in trace-format.md).

Conversations interleave frames with hand-written robot-program events (tests/support/program_cases.py).
Expected findings are written here by hand from each rule's sentence, never produced by the checker.
Rules marked *program* are INAPPLICABLE without the events they compare (never silently passed).
"""
from __future__ import annotations

import pytest

from arcsmm.conformance.report.checking import check_trace

from ..support.program_cases import (
    FETCHES, RECONNECT, STARTED, START_FRAMES, ZEROS, arcs_pose, call, check_program, failed_fetch, fetch_call,
    fetched, io, motion, outcome, pts, read, replies, verdicts, without_events, write_trace,
)

STORE = pts(3)                       # a fetch of three points: pose_num 3
FETCHED = STARTED + fetched("102", STORE)     # ... and its call left g_mm_status = 1100


# ---------------------------------------------------------------------------------------- STS-007
# "*program* — in the `call` event of each mm_* function that sent a command, `g_mm_status` is that
# reply's status (601: left as it was); after a local communication failure it is 3099; an
# mm_get_pos-family call with an index outside 1..pose_num leaves 3098; an unknown dispatcher option
# 3097; other calls leave it unchanged."

# -- that reply's status
@pytest.mark.parametrize("reply, g_mm_status, expected", [
    ("101,1102", 1102, []),                   # the success code
    ("101,1102", 1100, ["FAIL"]),             # another success code
    ("101,1102", 0, ["FAIL"]),
    ("101,1011", 1011, []),                   # an error reply's status
    ("101,1011", 1102, ["FAIL"]),             # the success it did not get
    ("101,1011", 3099, ["FAIL"]),             # no local failure happened
])
def test_sts_007_the_status_of_the_reply(reply, g_mm_status, expected):
    program = [(f"101,1,0,0,{ZEROS}", reply), call("mm_start_vision", [1, 0, 0], [], g_mm_status)]
    assert outcome(program, "STS-007") == (expected, "FAIL" if expected else "PASS")


@pytest.mark.parametrize("name, args", [
    ("mm_start_vision", [1, 0, 0]), ("startVis", [1, 0, 0]),     # full and short name
])
def test_sts_007_through_either_name(name, args):
    program = [START_FRAMES, call(name, args, [], 1102)]
    assert verdicts(program, "STS-007") == []
    program = [START_FRAMES, call(name, args, [], 1100)]
    assert verdicts(program, "STS-007") == ["FAIL"]


@pytest.mark.parametrize("g_mm_status, expected", [(1100, []), (1102, ["FAIL"]), (0, ["FAIL"])])
def test_sts_007_a_call_that_sent_several_commands(g_mm_status, expected):
    # two replies of one point each (all-sent 0, then 1)
    program = STARTED + replies("102", pts(2), per_reply=1) + [call("mm_get_vis_data", [1], [2], g_mm_status)]
    assert verdicts(program, "STS-007") == expected


@pytest.mark.parametrize("g_mm_status, expected", [
    (1015, []),                               # the fetch ended with an error: that reply's status
    (1100, ["FAIL"]),                         # the status of the earlier reply, not of the last
])
def test_sts_007_a_fetch_that_ended_with_an_error_holds_the_error(g_mm_status, expected):
    program = STARTED + replies("102", pts(1), last_all_sent=0) + [("102,1", "102,1015"),
                                                                    call("mm_get_vis_data", [1], [0], g_mm_status)]
    assert verdicts(program, "STS-007") == expected


@pytest.mark.parametrize("g_mm_status, expected", [(1100, []), (1103, ["FAIL"])])
def test_sts_007_a_dispatched_fetch_holds_its_reply(g_mm_status, expected):
    program = STARTED + replies("102", STORE) + [call("mm_get_data", ["mm_get_vis_data", 1], [3], g_mm_status)]
    assert verdicts(program, "STS-007") == expected


# -- 601: left as it was
@pytest.mark.parametrize("before, message, g_mm_status, expected", [
    (1102, 5, 1102, []),                      # left as the start left it
    (1102, 5, 5, ["FAIL"]),                   # the message is no status
    (1102, 5, 601, ["FAIL"]),
    (1102, 0, 1102, []),                      # no message pending: still left as it was
    (1102, 0, 0, ["FAIL"]),
    (1011, 7, 1011, []),                      # left as it was, an error included
    (1011, 7, 1102, ["FAIL"]),
])
@pytest.mark.parametrize("direct", [True, False])
def test_sts_007_a_notify_leaves_the_status_as_it_was(before, message, g_mm_status, expected, direct):
    start = [(f"101,1,0,0,{ZEROS}", f"101,{before}"), call("mm_start_vision", [1, 0, 0], [], before)]
    notify = call("mm_get_notify", [], [message], g_mm_status) if direct else \
        call("mm_additional_function", ["mm_get_notify"], [message], g_mm_status)
    assert verdicts(start + [("601", f"601,{message}"), notify], "STS-007") == expected


@pytest.mark.parametrize("g_mm_status, expected", [(1100, []), (1102, ["FAIL"]), (0, ["FAIL"])])
def test_sts_007_a_601_after_a_reply_leaves_that_replys_status(g_mm_status, expected):
    # A 601 between the fetch's reply and the call's return is left out: the 102's status holds.
    program = STARTED + replies("102", pts(1)) + [("601", "601,0"), call("mm_get_vis_data", [1], [1], g_mm_status)]
    assert verdicts(program, "STS-007") == expected


# -- 3099 after a local communication failure (each cause of trace-format.md's `error`)
LOCAL_FAILURES = {
    "timeout": [("102,1", None)],                                  # no reply within the timeout
    "echo": [("102,1", "101,1102")],                               # a reply whose echo is not 102
    "parse": [("102,1", "102,1100,1,2,0,100.0")],                  # a reply that cannot be parsed
    "connect": [],                                                 # the socket could not be opened
}


@pytest.mark.parametrize("g_mm_status, expected", [
    (3099, []),
    (1102, ["FAIL"]),          # left as it was
    (1100, ["FAIL"]),          # the status on the wire of the unparseable reply
    (3098, ["FAIL"]), (3097, ["FAIL"]),
])
@pytest.mark.parametrize("cause", LOCAL_FAILURES)
def test_sts_007_a_local_communication_failure_leaves_3099(cause, g_mm_status, expected):
    program = STARTED + LOCAL_FAILURES[cause] + [call("mm_get_vis_data", [1], [0], g_mm_status, error=cause),
                                                 RECONNECT]
    assert verdicts(program, "STS-007") == expected


@pytest.mark.parametrize("g_mm_status, expected", [(3099, []), (0, ["FAIL"])])
def test_sts_007_a_socket_that_cannot_be_opened(g_mm_status, expected):
    program = STARTED + [RECONNECT, call("mm_open_socket", [], [], g_mm_status, error="connect")]
    assert verdicts(program, "STS-007") == expected


# -- 3098 for an index outside 1..pose_num
@pytest.mark.parametrize("index, g_mm_status, expected", [
    (0, 3098, []), (0, 1100, ["FAIL"]),           # one below the range
    (1, 1100, []), (1, 3098, ["FAIL"]),           # its first index
    (3, 1100, []), (3, 3098, ["FAIL"]),           # pose_num
    (4, 3098, []), (4, 1100, ["FAIL"]),           # pose_num + 1
    (-1, 3098, []), (-1, 1100, ["FAIL"]),
])
def test_sts_007_a_store_index_outside_1_to_pose_num_leaves_3098(index, g_mm_status, expected):
    point = STORE[index - 1] if 1 <= index <= 3 else None
    assert verdicts(FETCHED + [read("mm_get_pos", index, point, g_mm_status)], "STS-007") == expected


# A Lua number with an integral value is an index: `store[2.0]` is `store[2]` in Lua 5.3+, and the
# library takes it so (protocol.md §8; mm_arcs.lua reads it with math.tointeger). A trace records
# such an argument as the JSON number 2.0; it lies within 1..pose_num all the same.
@pytest.mark.parametrize("index, g_mm_status, expected", [
    (2.0, 1100, []), (2.0, 3098, ["FAIL"]),
    (4.0, 3098, []), (4.0, 1100, ["FAIL"]), (0.0, 3098, []),
    (2.5, 3098, []), (2.5, 1100, ["FAIL"]),          # not a whole number: outside
])
def test_sts_007_an_index_written_as_a_float(index, g_mm_status, expected):
    point = STORE[int(index) - 1] if float(index).is_integer() and 1 <= index <= 3 else None
    assert verdicts(FETCHED + [read("mm_get_pos", index, point, g_mm_status)], "STS-007") == expected


@pytest.mark.parametrize("family", FETCHES)
@pytest.mark.parametrize("index, g_mm_status, expected", [
    (2, None, []), (2, 3098, ["FAIL"]), (3, 3098, []), (3, None, ["FAIL"]),
])
def test_sts_007_every_store_reader_with_pose_num_2(family, index, g_mm_status, expected):
    spec = FETCHES[family]
    store = pts(2)
    status = spec["status"] if g_mm_status is None else g_mm_status     # None: unchanged since the fetch
    point = store[index - 1] if index <= 2 else None
    program = spec["start"] + fetched(family, store) + [read(spec["reader"], index, point, status)]
    assert verdicts(program, "STS-007") == expected


@pytest.mark.parametrize("dispatcher", ["mm_get_posjps", "getPosejps"])
@pytest.mark.parametrize("index, g_mm_status, expected", [
    (3, 1100, []), (4, 3098, []), (4, 1100, ["FAIL"]), (3, 3098, ["FAIL"]),
])
def test_sts_007_a_dispatched_store_read(dispatcher, index, g_mm_status, expected):
    point = STORE[index - 1] if index <= 3 else None
    program = FETCHED + [read("mm_get_pos", index, point, g_mm_status, dispatcher=dispatcher)]
    assert verdicts(program, "STS-007") == expected


@pytest.mark.parametrize("g_mm_status, expected", [(3098, []), (1002, ["FAIL"])])
def test_sts_007_after_a_failed_fetch_pose_num_is_0(g_mm_status, expected):
    # The failed fetch emptied the store: index 1 is outside 1..0.
    program = STARTED + failed_fetch("102", 1002) + [read("mm_get_pos", 1, None, g_mm_status)]
    assert verdicts(program, "STS-007") == expected


@pytest.mark.parametrize("g_mm_status, expected", [(3098, []), (1100, ["FAIL"])])
def test_sts_007_an_index_within_range_leaves_a_3098_unchanged(g_mm_status, expected):
    # An in-range read sends nothing: it leaves the 3098 of the read before it (no reset to 1100).
    program = FETCHED + [read("mm_get_pos", 4, None, 3098), read("mm_get_pos", 1, STORE[0], g_mm_status)]
    assert verdicts(program, "STS-007") == expected


# -- 3097 for an unknown dispatcher option
@pytest.mark.parametrize("dispatcher, args", [
    ("mm_get_data", ["mm_get_everything", 1]),
    ("getData", ["mm_get_everything", 1]),
    ("mm_get_posjps", ["mm_get_position", 1]),
    ("mm_additional_function", ["mm_set_colour", 1, 2]),
    ("addFunc", ["mm_set_colour", 1, 2]),
])
@pytest.mark.parametrize("g_mm_status, expected", [(3097, []), (1100, ["FAIL"]), (3098, ["FAIL"])])
def test_sts_007_an_unknown_dispatcher_option_leaves_3097(dispatcher, args, g_mm_status, expected):
    program = FETCHED + [call(dispatcher, args, [], g_mm_status)]
    assert verdicts(program, "STS-007") == expected


@pytest.mark.parametrize("g_mm_status, expected", [(1100, []), (3097, ["FAIL"])])
@pytest.mark.parametrize("dispatcher", ["mm_get_data", "mm_get_posjps", "mm_additional_function"])
def test_sts_007_the_option_none_is_no_unknown_option(dispatcher, g_mm_status, expected):
    # protocol.md §8: option "none" does nothing and returns nothing: an "other call".
    assert verdicts(FETCHED + [call(dispatcher, ["none"], [], g_mm_status)], "STS-007") == expected


# -- other calls leave it unchanged
@pytest.mark.parametrize("name, args", [
    ("mm_init_socket", ["127.0.0.1", 50000, 10]), ("initSocket", ["127.0.0.1", 50000]),
    ("mm_open_socket", []), ("mm_close_socket", []), ("closeSkt", []),
])
@pytest.mark.parametrize("g_mm_status, expected", [(1100, []), (0, ["FAIL"]), (1102, ["FAIL"])])
def test_sts_007_a_call_that_sends_nothing_leaves_it_unchanged(name, args, g_mm_status, expected):
    assert verdicts(FETCHED + [call(name, args, [], g_mm_status)], "STS-007") == expected


def test_sts_007_a_calibration_loop_holds_its_last_reply():
    p6 = ",".join(["10.0"] * 6)
    loop = [(f"701,0,{p6},{p6}", f"701,7101,0,{p6},{p6}"), (f"701,1,{p6},{p6}", f"701,7101,1,{p6},{p6}")]
    assert verdicts(loop + [call("mm_auto_calib", [1, 2], [], 7101)], "STS-007") == []
    assert verdicts(loop + [call("mm_auto_calib", [1, 2], [], 0)], "STS-007") == ["FAIL"]


def test_sts_007_each_wrong_call_is_one_finding():
    program = FETCHED + [read("mm_get_pos", 4, None, 1100), call("mm_close_socket", [], [], 0),
                         read("mm_get_pos", 1, STORE[0], 0)]     # unchanged from the wrong 0: passes
    assert verdicts(program, "STS-007") == ["FAIL", "FAIL"]


def test_sts_007_is_inapplicable_without_program_events():
    program = FETCHED + [read("mm_get_pos", 4, None, 1100)]
    assert outcome(program, "STS-007") == (["FAIL"], "FAIL")
    assert outcome(without_events(program), "STS-007") == ([], "INAPPLICABLE")


# ---------------------------------------------------------------------------------------- STS-008
# "*program* — after a failed fetch and until the next successful fetch from that source, the program
# makes no mm_get_pos-family call on that store and no motion to a pose obtained from it."
FAILURES = {
    "error reply": failed_fetch("102", 1002),
    "error after a batch": replies("102", pts(1), last_all_sent=0) + [("102,1", "102,1015"),
                                                                       fetch_call("102", 0, 1015)],
    "local failure": [("102,1", None), fetch_call("102", 0, 3099, error="timeout"), RECONNECT],
}


def test_sts_008_a_read_before_any_fetch_is_not_after_a_failed_one():
    # "after a failed fetch": with no fetch at all there is none (IDX-006 judges the empty store).
    assert outcome(STARTED + [read("mm_get_pos", 1, None, 3098)], "STS-008") == ([], "INAPPLICABLE")


def test_sts_008_a_read_after_a_successful_fetch_passes():
    assert outcome(FETCHED + [read("mm_get_pos", 1, STORE[0], 1100)], "STS-008") == ([], "PASS")


@pytest.mark.parametrize("failure", FAILURES)
def test_sts_008_a_read_after_a_failed_fetch_fails(failure):
    program = FETCHED + FAILURES[failure] + [read("mm_get_pos", 1, None, 3098)]
    assert outcome(program, "STS-008") == (["FAIL"], "FAIL")


@pytest.mark.parametrize("failure", FAILURES)
def test_sts_008_until_the_next_successful_fetch(failure):
    # before the next successful fetch: a read fails; after it: reads pass again.
    program = FETCHED + FAILURES[failure] + [read("mm_get_pos", 1, None, 3098)] + fetched("102", STORE) + \
        [read("mm_get_pos", 1, STORE[0], 1100), read("mm_get_pos", 3, STORE[2], 1100)]
    assert verdicts(program, "STS-008") == ["FAIL"]
    program = FETCHED + FAILURES[failure] + fetched("102", STORE) + [read("mm_get_pos", 1, STORE[0], 1100)]
    assert outcome(program, "STS-008") == ([], "PASS")


def test_sts_008_a_second_failed_fetch_is_no_success():
    program = FETCHED + failed_fetch() + failed_fetch() + [read("mm_get_pos", 1, None, 3098)]
    assert verdicts(program, "STS-008") == ["FAIL"]


def test_sts_008_each_read_in_the_window_fails():
    program = FETCHED + failed_fetch() + [read("mm_get_pos", 1, None, 3098), read("mm_get_pos", 2, None, 3098)]
    assert verdicts(program, "STS-008") == ["FAIL", "FAIL"]


@pytest.mark.parametrize("family", FETCHES)
def test_sts_008_every_store_reader(family):
    spec = FETCHES[family]
    ok = spec["start"] + fetched(family, pts(2))
    assert verdicts(ok + [read(spec["reader"], 1, pts(2)[0], spec["status"])], "STS-008") == []
    code = 2022 if family in ("205", "210") else 1002
    bad = ok + failed_fetch(family, code) + [read(spec["reader"], 1, None, 3098)]
    assert verdicts(bad, "STS-008") == ["FAIL"]


@pytest.mark.parametrize("dispatcher", ["mm_get_posjps", "getPosejps"])
def test_sts_008_a_dispatched_read(dispatcher):
    program = FETCHED + failed_fetch() + [read("mm_get_pos", 1, None, 3098, dispatcher=dispatcher)]
    assert verdicts(program, "STS-008") == ["FAIL"]


def test_sts_008_an_unknown_option_reads_no_store():
    # mm_get_posjps with an unknown option is no mm_get_pos-family call (that is STS-007's 3097).
    program = FETCHED + failed_fetch() + [call("mm_get_posjps", ["mm_get_position", 1], [], 3097)]
    assert verdicts(program, "STS-008") == []


# -- no motion to a pose obtained from it
POINT = STORE[0]
TO_POINT = motion("moveLine", arcs_pose(POINT))
ELSEWHERE = motion("moveLine", [0.3, 0.0, 0.4, 3.141592653589793, 0.0, 0.0])
PICKED = FETCHED + [read("mm_get_pos", 1, POINT, 1100)]


def test_sts_008_a_motion_to_the_point_before_the_fetch_fails_passes():
    assert verdicts(PICKED + [TO_POINT, io(True)] + failed_fetch(), "STS-008") == []


def test_sts_008_a_motion_to_a_point_of_the_store_after_a_failed_fetch_fails():
    assert outcome(PICKED + failed_fetch() + [TO_POINT], "STS-008") == (["FAIL"], "FAIL")


@pytest.mark.parametrize("failure", FAILURES)
def test_sts_008_a_motion_after_each_kind_of_failed_fetch(failure):
    assert verdicts(PICKED + FAILURES[failure] + [TO_POINT], "STS-008") == ["FAIL"]


def test_sts_008_a_motion_elsewhere_after_a_failed_fetch_passes():
    assert verdicts(PICKED + failed_fetch() + [ELSEWHERE], "STS-008") == []


def test_sts_008_a_motion_after_the_next_successful_fetch_passes():
    program = PICKED + failed_fetch() + fetched("102", pts(2, first=5)) + [TO_POINT]
    assert verdicts(program, "STS-008") == []


def test_sts_008_is_inapplicable_without_program_events():
    program = FETCHED + failed_fetch() + [read("mm_get_pos", 1, None, 3098)]
    assert outcome(without_events(program), "STS-008") == ([], "INAPPLICABLE")


# ------------------------------------------------------------------------------- the feed itself
# The in-memory feed of tests/support/program_cases.py gives what check_trace gives for the same
# program written to an MCAP file (the event channel needs no announcement: its messages are fed in
# file order like any other record), so the cases above may skip writing files.
FEED_CASES = {
    "sts-007": FETCHED + [read("mm_get_pos", 4, None, 1100), call("mm_get_data", ["nonsense"], [], 1100)],
    "sts-008": PICKED + [("102,1", None), fetch_call("102", 0, 3099, error="timeout"), RECONNECT, TO_POINT,
                         read("mm_get_pos", 1, None, 3098), io(True)],
    "clean": PICKED + [TO_POINT, io(True), io(False)],
}


@pytest.mark.parametrize("name", FEED_CASES)
def test_sts_007_the_in_memory_feed_gives_the_files_findings(tmp_path, name):
    program = FEED_CASES[name]
    write_trace(program, tmp_path / f"{name}.mcap")
    on_file = check_trace(tmp_path / f"{name}.mcap").run
    findings, results = check_program(program)
    assert findings or name == "clean"
    assert [(f.rule, f.verdict) for f in findings] == [(f.rule, f.verdict) for f in on_file.findings]
    program_rules = ("STS-007", "STS-008", "IDX-006", "IDX-011", "VAL-003", "VAL-004")
    assert {r: results[r] for r in program_rules} == {r: on_file.rule_results[r] for r in program_rules}
