"""SEQ rules at their edges (docs/spec/rules.md; the calling sequence in protocol.md §5).

Expected findings are written here by hand from each rule's sentence, never produced by the
checker: the limit itself passes, one step past it fails, on both sides.

rules.md: "State belongs to the vision system, not to a connection. Cycles, batch cursors, whether
Mech-Viz runs, a pending notify and calibration progress are one state shared by every connection
of the trace (robots may open one connection per command)." So each rule also has a case where the
earlier request that matters came on another connection (``on`` / ``seq`` below).
"""
from __future__ import annotations

from typing import Iterable

import pytest

from ..support.in_memory import Step, check_conversation, check_steps, on, rule_results
from ..support.rule_cases import ZEROS, START, VIZ_START, verdicts, poses


# Several connections: tests/support/in_memory.py (on, check_steps), each connection opened just
# before its first step and closed just after its last.
def seq(steps: Iterable[Step], rule: str, profile: str = "2.2", complete: bool = True) -> list[str]:
    """The verdicts of ``rule``'s findings for the steps, in order."""
    return [f.verdict for f in check_steps(steps, profile, complete) if f.rule == rule]


def test_one_connection_of_steps_gives_the_findings_of_the_in_memory_feed():
    conversation = [START, ("102,1", f"102,1100,0,1,0,{poses(1)}"), ("601", "601,0"), ("103,1,2", "103,1107")]
    assert ([(f.rule, f.verdict) for f in check_steps(on(1, *conversation))]
            == [(f.rule, f.verdict) for f in check_conversation(conversation)])


def test_connections_in_sequence_and_interleaved_are_a_clean_trace():
    fetch_ = ("102,1", f"102,1100,1,1,0,{poses(1)}")
    in_sequence = [*on(1, START), *on(2, ("601", "601,0")), *on(3, fetch_)]
    interleaved = [*on(2, ("901", "901,9100,1,1,1")), *on(1, START), *on(2, ("601", "601,0")), *on(1, fetch_)]
    for steps in (in_sequence, interleaved):
        assert [(f.rule, f.verdict) for f in check_steps(steps)] == []


# -------------------------------------------------------------------------------- conversation parts
P6 = "100.0,0.0,300.0,180.0,0.0,0.0"
DO64 = ",".join(["-1"] * 64)
FETCH_REQUEST = {"102": "102,{p}", "105": "105,{p},2", "110": "110,{p}", "111": "111,{p},2",
                 "205": "205,1", "210": "210,1"}
FETCH_REPLY = {                                     # one point / waypoint, protocol.md §4
    "102": "102,1100,{a},1,0," + poses(1),
    "105": "105,1103,{a},1,0," + poses(1),
    "110": "110,1100,{a},0," + P6 + ",1",
    "111": "111,1103,{a},0," + P6 + ",1,0,50",
    "205": "205,2100,{a},1,0," + poses(1),
    "210": "210,2100,{a},0," + P6 + ",1,0,50",
}
NO_RESULT = {"102": "102,1020", "105": "105,1020", "110": "110,1020", "111": "111,1020",
             "205": "205,2022", "210": "210,2022"}   # §3: never started / no run
VISION_FAMILIES = ["102", "105", "110", "111"]
VIZ_FAMILIES = ["205", "210"]


def start(proj: int = 1, status: int = 1102) -> tuple[str, str]:
    """A 101 for ``proj`` (pose type 0), answered with ``status``."""
    return (f"101,{proj},0,0,{ZEROS}", f"101,{status}")


FAILED_START = start(status=1015)                    # 1015: project execution error
FAILED_VIZ_START = (f"201,0,{ZEROS}", "201,2006")   # 2006: invalid start parameter
VIZ_STOP = ("202", "202,2104")


def fetch(cmd: str, all_sent: int = 1, proj: int = 1) -> tuple[str, str]:
    """One reply of a fetch ``cmd`` with one point and that all-sent flag."""
    return (FETCH_REQUEST[cmd].format(p=proj), FETCH_REPLY[cmd].format(a=all_sent))


def unstarted(cmd: str, proj: int = 1) -> tuple[str, str]:
    """A fetch ``cmd`` answered with its "no result" code."""
    return (FETCH_REQUEST[cmd].format(p=proj), NO_RESULT[cmd])


def recipe(proj: int = 1) -> tuple[str, str]:
    return (f"103,{proj},2", "103,1107")


def box(proj: int = 1) -> tuple[str, str]:
    return (f"501,{proj},300.0,200.0,100.0", "501,1108")


def do_list(proj: int = 1) -> tuple[str, str]:
    return (f"106,{proj},1", f"106,1106,{DO64}")    # profile 2.2: 106,proj,blockNum


VIZ_DO_LIST = ("206,1", f"206,2102,{DO64}")          # profile 2.2: 206,blockNum
NOTIFY = ("601", "601,0")
READ_PROPERTY, SET_PROPERTY = ("207,1", "207,2109,5"), ("208,2", "208,2108")
SET_BRANCH, SET_INDEX = ("203,1,1", "203,2105"), ("204,1,2", "204,2106")
STATUS = ("901", "901,9100,1,1,1")


def calib(calib_status: int, calib_state: int) -> tuple[str, str]:
    """A 701 with calibStatus, answered 7101 with calibState and the next point."""
    return (f"701,{calib_status},{P6},{ZEROS}", f"701,7101,{calib_state},{P6},{ZEROS}")


# ---------------------------------------------------------------------------------------- SEQ-001
# "A fetch 102/105/110/111 for a project is preceded by a 101 for that project (a failed one is
# STS-005)." (MUST: FAIL)
@pytest.mark.parametrize("cmd", VISION_FAMILIES)
@pytest.mark.parametrize("before, expected", [
    ([start()], []),                            # a 101 for that project
    ([], ["FAIL"]),                             # no 101 at all
    ([start(proj=2)], ["FAIL"]),                # a 101 for another project only
    ([start(proj=2), start()], []),             # both projects started
    ([VIZ_START], ["FAIL"]),                    # a Mech-Viz start is no 101
])
def test_seq_001_each_fetch_family(cmd, before, expected):
    fetching = fetch(cmd) if expected == [] else unstarted(cmd)
    assert verdicts([*before, fetching], "SEQ-001") == expected


def test_seq_001_a_101_after_the_fetch_does_not_precede_it():
    assert verdicts([unstarted("102"), start(), fetch("102")], "SEQ-001") == ["FAIL"]


def test_seq_001_the_fetch_of_an_unstarted_project_beside_a_started_one():
    assert verdicts([start(), fetch("102"), unstarted("105", proj=2)], "SEQ-001") == ["FAIL"]


def test_seq_001_106_is_not_one_of_its_fetches():
    # 106 without a 101 is SEQ-009's (it names 106), not this rule's (102/105/110/111).
    assert verdicts([("106,1,1", "106,1008")], "SEQ-001") == []


@pytest.mark.parametrize("steps, expected", [
    ([*on(1, start()), *on(2, fetch("102"))], []),                  # the 101 came on connection 1
    ([*on(1, start(), fetch("102")), *on(2, fetch("105", proj=3))], ["FAIL"]),
    ([*on(1, start(proj=2)), *on(2, unstarted("110"))], ["FAIL"]),  # another project's 101 elsewhere
    ([*on(1, start()), *on(2, STATUS), *on(3, fetch("111"))], []),  # three connections in sequence
])
def test_seq_001_the_101_on_another_connection(steps, expected):
    assert seq(steps, "SEQ-001") == expected


# Precedence 2: "STS-005 / STS-006 (use after a failed start) over SEQ-001": the fetch after a
# failed 101 is STS-005's finding, not this rule's.
@pytest.mark.parametrize("steps, sts_005", [
    (on(1, FAILED_START, ("102,1", "102,1020")), ["FAIL"]),
    (on(1, start(), fetch("102"), FAILED_START, ("102,1", "102,1020")), ["FAIL"]),  # the latest 101 failed
    ([*on(1, FAILED_START), *on(2, ("105,1,2", "105,1020"))], ["FAIL"]),           # on another connection
    (on(1, FAILED_START, start(), fetch("102")), []),                                # a later 101 succeeded
])
def test_seq_001_a_fetch_after_a_failed_101_is_sts_005(steps, sts_005):
    assert seq(steps, "SEQ-001") == []
    assert seq(steps, "STS-005") == sts_005


# ---------------------------------------------------------------------------------------- SEQ-002
# "103 and 501 for a project are sent before that cycle's 101, never between a 101 and the end of
# its fetch." (MUST: FAIL)
@pytest.mark.parametrize("setting", [recipe, box], ids=["103", "501"])
@pytest.mark.parametrize("where, expected", [
    ("before the 101", []),
    ("right after the 101", ["FAIL"]),                  # between the 101 and its fetch
    ("after a batch with all-sent 0", ["FAIL"]),        # within the fetch
    ("after the batch with all-sent 1", []),            # the fetch has ended: before the next 101
])
def test_seq_002_where_in_the_cycle(setting, where, expected):
    parts = {
        "before the 101": [setting(), start(), fetch("102")],
        "right after the 101": [start(), setting(), fetch("102")],
        "after a batch with all-sent 0": [start(), fetch("102", 0), setting(), fetch("102")],
        "after the batch with all-sent 1": [start(), fetch("102", 0), fetch("102"), setting(), start()],
    }
    assert verdicts(parts[where], "SEQ-002") == expected


@pytest.mark.parametrize("cmd", VISION_FAMILIES)
@pytest.mark.parametrize("all_sent, expected", [(0, ["FAIL"]), (1, [])])
def test_seq_002_within_or_after_each_fetch_family(cmd, all_sent, expected):
    assert verdicts([start(), fetch(cmd, all_sent), recipe()], "SEQ-002") == expected


def test_seq_002_after_a_fetch_ended_by_an_error():
    # A fetch is "the run of replies to one fetch command": an error reply promises nothing more,
    # so the run has ended (the reading the checker follows).
    assert verdicts([start(), ("102,1", "102,1002"), box()], "SEQ-002") == []


@pytest.mark.parametrize("after, expected", [
    ("102,1100,0,1,0", ["FAIL"]),      # the repeat resumed the fetch with more to come: within it
    ("102,1100,1,1,0", []),            # ... or finished it
])
def test_seq_002_after_a_fetch_resumed_past_an_error(after, expected):
    # protocol.md §3: an error answering a fetch that promised more leaves the rest deliverable; a
    # repeat that gets a batch resumes that fetch, so "the end of its fetch" is still to come.
    more = ("102,1", f"102,1100,0,1,0,{poses(1)}")
    resumed = ("102,1", f"{after},{poses(1)}")
    assert verdicts([start(), more, ("102,1", "102,1015"), resumed, box()], "SEQ-002") == expected


@pytest.mark.parametrize("setting", [recipe, box], ids=["103", "501"])
def test_seq_002_for_another_project(setting):
    # Project 2's 103/501 inside project 1's cycle: not "for that project".
    assert verdicts([start(), setting(proj=2), fetch("102")], "SEQ-002") == []
    assert verdicts([start(), setting(proj=1), fetch("102")], "SEQ-002") == ["FAIL"]


@pytest.mark.parametrize("steps, expected", [
    ([*on(1, start()), *on(2, recipe())], ["FAIL"]),                         # the 101 came on connection 1
    ([*on(1, start(), fetch("105", 0)), *on(2, box()), *on(3, fetch("105"))], ["FAIL"]),
    ([*on(1, start(), fetch("110", 0)), *on(2, fetch("110")), *on(3, box())], []),  # its fetch ended elsewhere
    ([*on(1, recipe()), *on(2, start()), *on(3, fetch("102"))], []),
])
def test_seq_002_the_101_on_another_connection(steps, expected):
    assert seq(steps, "SEQ-002") == expected


# ---------------------------------------------------------------------------------------- SEQ-003
# "One cycle uses one fetch family: 102, 105, 110 or 111, not a mix." (MUST: FAIL)
@pytest.mark.parametrize("first", VISION_FAMILIES)
@pytest.mark.parametrize("second", VISION_FAMILIES)
def test_seq_003_two_fetches_in_one_cycle(first, second):
    expected = [] if first == second else ["FAIL"]
    # the same command again finds nothing left (1002); another family is a mix
    later = (FETCH_REQUEST[second].format(p=1), f"{second},1002") if first == second else fetch(second)
    assert verdicts([start(), fetch(first), later], "SEQ-003") == expected


@pytest.mark.parametrize("between, expected", [
    ([], ["FAIL"]),                             # the same cycle
    ([start()], []),                            # a new cycle for that project
    ([start(proj=2)], ["FAIL"]),                # another project's 101 does not end this cycle
    ([VIZ_START], ["FAIL"]),                    # nor does a Mech-Viz start
])
def test_seq_003_a_new_cycle_between(between, expected):
    assert verdicts([start(), fetch("102"), *between, fetch("105")], "SEQ-003") == expected


def test_seq_003_two_projects_each_with_its_own_family():
    conversation = [start(), start(proj=2), fetch("102"), fetch("105", proj=2), fetch("102", proj=2)]
    # project 1 uses 102; project 2 mixes 105 and 102
    assert verdicts(conversation[:4], "SEQ-003") == []
    assert verdicts(conversation, "SEQ-003") == ["FAIL"]


def test_seq_003_106_is_no_fetch_family():
    assert verdicts([start(), fetch("105"), do_list()], "SEQ-003") == []


@pytest.mark.parametrize("steps, expected", [
    ([*on(1, start(), fetch("102")), *on(2, fetch("110"))], ["FAIL"]),       # mixed across connections
    ([*on(1, start()), *on(2, fetch("111")), *on(3, fetch("105"))], ["FAIL"]),
    ([*on(1, start(), fetch("102")), *on(2, start()), *on(3, fetch("110"))], []),  # new cycle elsewhere
    ([*on(1, start(), fetch("105", 0)), *on(2, fetch("105"))], []),
])
def test_seq_003_the_cycle_across_connections(steps, expected):
    assert seq(steps, "SEQ-003") == expected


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


# Mech-Viz's cycle is its run: a new 201, or a 202, abandons a Viz fetch that promised more.
@pytest.mark.parametrize("after, expected", [
    (["fetch"], []),                                        # finished with all-sent 1
    ([VIZ_START], ["NON_STRICT"]),                          # a new 201 abandons it
    ([VIZ_STOP], ["NON_STRICT"]),                           # ... and so does a 202
    ([VIZ_STOP, VIZ_START, "fetch"], ["NON_STRICT"]),       # one observation
])
@pytest.mark.parametrize("family", ["205", "210"])
def test_seq_004_an_open_viz_fetch(family, after, expected):
    steps = [fetch(family) if step == "fetch" else step for step in after]
    assert verdicts([VIZ_START, fetch(family, 0), *steps], "SEQ-004") == expected


# ---------------------------------------------------------------------------------------- SEQ-005
# "207 and 208 are sent while Mech-Viz is not running (before 201, or after 202)." (MUST: FAIL)
@pytest.mark.parametrize("prop", [READ_PROPERTY, SET_PROPERTY], ids=["207", "208"])
@pytest.mark.parametrize("before, expected", [
    ([], []),                                               # before any 201
    ([VIZ_START], ["FAIL"]),                                # right after 201
    ([VIZ_START, SET_INDEX, fetch("205", 0)], ["FAIL"]),    # while the run fetches
    ([VIZ_START, fetch("205")], ["FAIL"]),                  # a finished fetch: still before 202
    ([VIZ_START, VIZ_STOP], []),                            # right after 202
    ([VIZ_START, VIZ_STOP, VIZ_START], ["FAIL"]),           # a new run
    ([VIZ_START, VIZ_START], ["FAIL"]),                     # 201 while running restarts the run (§4)
    ([FAILED_VIZ_START], []),                               # a failed 201 starts no run
    ([start()], []),                                        # a Mech-Vision start is no Viz run
])
def test_seq_005_while_viz_runs_or_not(prop, before, expected):
    assert verdicts([*before, prop], "SEQ-005") == expected


@pytest.mark.parametrize("steps, expected", [
    ([*on(1, VIZ_START), *on(2, READ_PROPERTY)], ["FAIL"]),                  # the 201 came on connection 1
    ([*on(1, VIZ_START), *on(2, VIZ_STOP), *on(3, SET_PROPERTY)], []),       # the 202 on connection 2
    ([*on(1, VIZ_STOP), *on(2, VIZ_START), *on(3, SET_PROPERTY)], ["FAIL"]),
    ([*on(1, SET_PROPERTY), *on(2, VIZ_START)], []),
])
def test_seq_005_the_run_on_another_connection(steps, expected):
    assert seq(steps, "SEQ-005") == expected


# ---------------------------------------------------------------------------------------- SEQ-006
# "203 and 204 are sent only after a 201 and before the following 202 (a failed 201 is STS-006)."
# (MUST: FAIL)
@pytest.mark.parametrize("setting", [SET_BRANCH, SET_INDEX], ids=["203", "204"])
@pytest.mark.parametrize("before, expected", [
    ([VIZ_START], []),                                      # right after 201
    ([VIZ_START, fetch("205")], []),                        # later in the run, still before 202
    ([], ["FAIL"]),                                         # no 201
    ([VIZ_STOP], ["FAIL"]),                                 # a 202 alone
    ([VIZ_START, VIZ_STOP], ["FAIL"]),                      # after the following 202
    ([VIZ_START, VIZ_STOP, VIZ_START], []),                 # after a new 201
    ([start()], ["FAIL"]),                                  # a 101 is no 201
])
def test_seq_006_inside_a_viz_run_or_not(setting, before, expected):
    rejected = {"203": "203,2019", "204": "204,2028"}[setting[0][:3]]   # §6: Viz not running
    request = setting if expected == [] else (setting[0], rejected)
    assert verdicts([*before, request], "SEQ-006") == expected


@pytest.mark.parametrize("steps, expected", [
    ([*on(1, VIZ_START), *on(2, SET_BRANCH)], []),                          # the 201 came on connection 1
    ([*on(1, VIZ_START), *on(2, SET_INDEX), *on(3, SET_BRANCH)], []),
    ([*on(1, VIZ_START), *on(2, VIZ_STOP), *on(3, ("204,1,2", "204,2028"))], ["FAIL"]),  # the 202 elsewhere
])
def test_seq_006_the_run_on_another_connection(steps, expected):
    assert seq(steps, "SEQ-006") == expected


# Precedence 2: "STS-005 / STS-006 (use after a failed start) over ... SEQ-006".
@pytest.mark.parametrize("steps", [
    on(1, FAILED_VIZ_START, ("203,1,1", "203,2019")),
    on(1, VIZ_START, FAILED_VIZ_START, ("204,1,2", "204,2028")),            # the latest 201 failed
    [*on(1, FAILED_VIZ_START), *on(2, ("203,1,1", "203,2019"))],            # on another connection
])
def test_seq_006_a_set_after_a_failed_201_is_sts_006(steps):
    assert seq(steps, "SEQ-006") == []
    assert seq(steps, "STS-006") == ["FAIL"]


def test_seq_006_a_later_201_that_succeeds_ends_sts_006():
    steps = on(1, FAILED_VIZ_START, VIZ_START, SET_INDEX, SET_BRANCH)
    assert seq(steps, "SEQ-006") == [] and seq(steps, "STS-006") == []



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


@pytest.mark.parametrize("order, result", [
    ([INDEX, BRANCH], "PASS"), ([BRANCH, INDEX], "NON_STRICT"),
    ([INDEX], "INAPPLICABLE"), ([BRANCH], "INAPPLICABLE"), ([INDEX, INDEX], "INAPPLICABLE"),
])
def test_seq_007_applies_only_to_a_cycle_that_sets_both(order, result):
    # "When a Viz cycle sets both ...": a cycle that sets one of them has nothing to order.
    assert rule_results([VIZ_START, *order])["SEQ-007"] == result


# ---------------------------------------------------------------------------------------- SEQ-008
# "A Viz cycle fetches with 205 or with 210, not both; a Viz fetch is preceded by a 201 (a failed
# one is STS-006)." (MUST: FAIL)
@pytest.mark.parametrize("first", VIZ_FAMILIES)
@pytest.mark.parametrize("second", VIZ_FAMILIES)
def test_seq_008_two_fetches_in_one_viz_cycle(first, second):
    expected = [] if first == second else ["FAIL"]
    later = (FETCH_REQUEST[second], f"{second},2022") if first == second else fetch(second)
    assert verdicts([VIZ_START, fetch(first), later], "SEQ-008") == expected


@pytest.mark.parametrize("between, expected", [
    ([], ["FAIL"]),                             # the same cycle
    ([VIZ_START], []),                          # "from a 201 up to the next 201": a new cycle
    ([start()], ["FAIL"]),                      # a 101 ends no Viz cycle
    ([SET_INDEX, SET_BRANCH], ["FAIL"]),        # other Viz commands in between
    # After 202 the cycle has ended ("from a 201 up to the next 201 or 202"): the 210 belongs to no
    # cycle, so no 201 of its own precedes it (the reading the checker follows).
    ([VIZ_STOP], ["FAIL"]),
])
def test_seq_008_a_new_viz_cycle_between(between, expected):
    assert verdicts([VIZ_START, fetch("205"), *between, fetch("210")], "SEQ-008") == expected


@pytest.mark.parametrize("cmd", VIZ_FAMILIES)
@pytest.mark.parametrize("before, expected", [
    ([VIZ_START], []),                          # preceded by a 201
    ([], ["FAIL"]),                             # no 201
    ([start()], ["FAIL"]),                      # a 101 is no 201
])
def test_seq_008_a_viz_fetch_is_preceded_by_a_201(cmd, before, expected):
    fetching = fetch(cmd) if expected == [] else unstarted(cmd)
    assert verdicts([*before, fetching], "SEQ-008") == expected


@pytest.mark.parametrize("steps, expected", [
    ([*on(1, VIZ_START), *on(2, fetch("205"))], []),                           # the 201 came on connection 1
    ([*on(1, VIZ_START), *on(2, fetch("205")), *on(3, fetch("210"))], ["FAIL"]),   # mixed across connections
    ([*on(1, VIZ_START, fetch("210")), *on(2, VIZ_START), *on(3, fetch("205"))], []),  # a new cycle elsewhere
    ([*on(1, start()), *on(2, unstarted("210"))], ["FAIL"]),
])
def test_seq_008_the_cycle_across_connections(steps, expected):
    assert seq(steps, "SEQ-008") == expected


# Precedence 2: "STS-005 / STS-006 (use after a failed start) over ... SEQ-008".
@pytest.mark.parametrize("steps", [
    on(1, FAILED_VIZ_START, unstarted("205")),
    on(1, VIZ_START, fetch("205"), FAILED_VIZ_START, unstarted("210")),     # the latest 201 failed
    [*on(1, FAILED_VIZ_START), *on(2, unstarted("210"))],                   # on another connection
])
def test_seq_008_a_fetch_after_a_failed_201_is_sts_006(steps):
    assert seq(steps, "SEQ-008") == []
    assert seq(steps, "STS-006") == ["FAIL"]


# ---------------------------------------------------------------------------------------- SEQ-009
# "106 for a project follows a completed 105 or 111 fetch for it since its last 101; 206 follows a
# completed 205 or 210 fetch since the last 201." (MUST: FAIL)
NO_DO_LIST, NO_VIZ_DO_LIST = ("106,1,1", "106,1008"), ("206,1", "206,2011")   # §6: no completed path fetch


@pytest.mark.parametrize("before, expected", [
    ([fetch("105")], []),                                   # a completed 105 fetch
    ([fetch("111")], []),                                   # a completed 111 fetch
    ([fetch("105", 0), fetch("105")], []),                  # completed in two batches
    ([fetch("111", 0), fetch("111")], []),
    ([], ["FAIL"]),                                         # no fetch since the 101
    ([fetch("105", 0)], ["FAIL"]),                          # not completed: all-sent 0
    ([fetch("111", 0)], ["FAIL"]),
    ([("105,1,2", "105,1030")], ["FAIL"]),                  # ended by an error, not completed
    ([fetch("102")], ["FAIL"]),                             # a vision result is no path
    ([fetch("110")], ["FAIL"]),
    ([fetch("105"), start()], ["FAIL"]),                    # not since its last 101
    ([fetch("105"), start(proj=2)], []),                    # another project's 101
    ([start(proj=2), fetch("105", proj=2)], ["FAIL"]),      # a fetch for another project
])
def test_seq_009_106(before, expected):
    asking = do_list() if expected == [] else NO_DO_LIST
    assert verdicts([start(), *before, asking], "SEQ-009") == expected


def test_seq_009_106_without_any_101():
    # Not SEQ-001's (it lists 102/105/110/111): no completed fetch since a 101 that never came.
    assert verdicts([NO_DO_LIST], "SEQ-009") == ["FAIL"]


def test_seq_009_206_without_any_201():
    assert verdicts([NO_VIZ_DO_LIST], "SEQ-009") == ["FAIL"]


@pytest.mark.parametrize("profile, request_", [("1.8", "106,1"), ("2.2", "106,1,1")])
def test_seq_009_106_in_each_profile_layout(profile, request_):
    assert verdicts([start(), fetch("105"), (request_, f"106,1106,{DO64}")], "SEQ-009", profile=profile) == []
    assert verdicts([start(), (request_, "106,1008")], "SEQ-009", profile=profile) == ["FAIL"]


@pytest.mark.parametrize("before, expected", [
    ([fetch("205")], []),                                   # a completed 205 fetch
    ([fetch("210")], []),                                   # a completed 210 fetch
    ([fetch("210", 0), fetch("210")], []),
    ([fetch("205"), VIZ_STOP], []),                         # 202 does not end it: "since the last 201"
    ([], ["FAIL"]),                                         # no fetch since the 201
    ([fetch("205", 0)], ["FAIL"]),                          # not completed: all-sent 0
    ([fetch("210", 0)], ["FAIL"]),
    ([("205,1", "205,2004")], ["FAIL"]),                    # ended by an error
    ([fetch("205"), VIZ_START], ["FAIL"]),                  # not since the last 201
    ([fetch("205"), start()], []),                          # a 101 is no 201
    ([start(), fetch("105")], ["FAIL"]),                    # a Mech-Vision path is no Viz fetch
])
def test_seq_009_206(before, expected):
    asking = VIZ_DO_LIST if expected == [] else NO_VIZ_DO_LIST
    assert verdicts([VIZ_START, *before, asking], "SEQ-009") == expected


@pytest.mark.parametrize("profile, request_", [("1.8", "206"), ("2.2", "206,1")])
def test_seq_009_206_in_each_profile_layout(profile, request_):
    assert verdicts([VIZ_START, fetch("205"), (request_, f"206,2102,{DO64}")], "SEQ-009", profile=profile) == []
    assert verdicts([VIZ_START, (request_, "206,2011")], "SEQ-009", profile=profile) == ["FAIL"]


@pytest.mark.parametrize("steps, expected", [
    ([*on(1, start(), fetch("105")), *on(2, do_list())], []),                  # the fetch came on connection 1
    ([*on(1, start()), *on(2, fetch("111", 0)), *on(3, fetch("111")), *on(4, do_list())], []),
    ([*on(1, start(), fetch("105")), *on(2, start()), *on(3, NO_DO_LIST)], ["FAIL"]),  # a 101 elsewhere
    ([*on(1, VIZ_START), *on(2, fetch("205")), *on(3, VIZ_DO_LIST)], []),
    ([*on(1, VIZ_START, fetch("210", 0)), *on(2, NO_VIZ_DO_LIST)], ["FAIL"]),
])
def test_seq_009_the_fetch_on_another_connection(steps, expected):
    assert seq(steps, "SEQ-009") == expected


# Precedence 2: "STS-005 / STS-006 (use after a failed start) over ... SEQ-009".
@pytest.mark.parametrize("steps, rule", [
    (on(1, FAILED_START, NO_DO_LIST), "STS-005"),
    (on(1, start(), fetch("105"), FAILED_START, NO_DO_LIST), "STS-005"),     # the latest 101 failed
    ([*on(1, FAILED_START), *on(2, NO_DO_LIST)], "STS-005"),
    (on(1, FAILED_VIZ_START, NO_VIZ_DO_LIST), "STS-006"),
    (on(1, VIZ_START, fetch("205"), FAILED_VIZ_START, NO_VIZ_DO_LIST), "STS-006"),
    ([*on(1, FAILED_VIZ_START), *on(2, NO_VIZ_DO_LIST)], "STS-006"),
])
def test_seq_009_a_do_list_after_a_failed_start_is_sts(steps, rule):
    assert seq(steps, "SEQ-009") == []
    assert seq(steps, rule) == ["FAIL"]


# ---------------------------------------------------------------------------------------- SEQ-010
# "A 601, when a cycle sends one, is the first request on that connection after the cycle's
# successful 101 or 201 (the message lives 3 s). A cycle without 601 is not judged." (SHOULD:
# NON_STRICT) 601 is `601` → `601,message` (protocol.md §4, no status field).
# "That connection" is the 601's own: robots may open one connection per command, so a 601 on a
# new connection right after the start is the first request there; requests on *other*
# connections are not on that connection, and requests before the start are not after it.
@pytest.mark.parametrize("conversation, expected", [
    ([START, NOTIFY], []),                                  # the first request after the 101
    ([VIZ_START, NOTIFY], []),                              # the first request after the 201
    ([START, ("601", "601,7")], []),                        # a pending message read
    ([START, NOTIFY, fetch("102")], []),
    ([START, fetch("102"), NOTIFY], ["NON_STRICT"]),        # the second request after the 101
    ([START, STATUS, NOTIFY], ["NON_STRICT"]),              # any request in between, not only a fetch
    ([VIZ_START, SET_INDEX, NOTIFY], ["NON_STRICT"]),       # the second request after the 201
    ([VIZ_START, fetch("205"), NOTIFY], ["NON_STRICT"]),
    ([START, fetch("102")], []),                            # a cycle without 601: not judged
    ([VIZ_START, fetch("205"), VIZ_STOP], []),
    ([START, fetch("102"), START, NOTIFY], []),             # first after the new cycle's 101
    ([VIZ_START, fetch("205"), VIZ_START, NOTIFY], []),     # first after the new cycle's 201
    ([STATUS, START, NOTIFY], []),                          # a request before the 101 is not after it
    # The cycle's 101 failed: there is no successful start for the 601 to come first after. Read
    # as a violation (the checker's reading; "not judged" would be the other one).
    ([FAILED_START, NOTIFY], ["NON_STRICT"]),
    ([FAILED_START, START, NOTIFY], []),
    ([NOTIFY], ["NON_STRICT"]),                             # no start at all: as after a failed one
])
def test_seq_010_one_connection(conversation, expected):
    assert verdicts(conversation, "SEQ-010") == expected


@pytest.mark.parametrize("steps, expected", [
    ([*on(1, START), *on(2, NOTIFY)], []),                          # one connection per command
    ([*on(1, VIZ_START), *on(2, NOTIFY)], []),
    ([*on(1, START), *on(2, fetch("102"), NOTIFY)], ["NON_STRICT"]),  # second on connection 2
    ([*on(1, VIZ_START), *on(2, SET_INDEX), *on(2, NOTIFY)], ["NON_STRICT"]),
    ([*on(1, START), *on(2, STATUS), *on(1, NOTIFY)], []),          # the request in between was elsewhere
    # "the first request on that connection": the 601's own connection has sent nothing since the start.
    ([*on(1, START, fetch("102")), *on(2, NOTIFY)], []),
    ([*on(2, STATUS), *on(1, START), *on(2, NOTIFY)], []),          # conn 2's request came before the 101
    ([*on(2, STATUS), *on(1, START), *on(2, STATUS, NOTIFY)], ["NON_STRICT"]),  # ... and one after it
    ([*on(1, START, NOTIFY), *on(2, fetch("102"))], []),
])
def test_seq_010_the_start_on_another_connection(steps, expected):
    assert seq(steps, "SEQ-010") == expected


# ---------------------------------------------------------------------------------------- SEQ-011
# "A 701 loop starts with calibStatus 0, continues with 1 or 2 after each calibState 0, and sends
# no continuation after calibState 1; a loop unfinished at the end of a complete trace fails."
# (MUST: FAIL) 701 is `701,calibStatus,flange P6,joints P6` → `701,7101,calibState,...`
# (protocol.md §4: calibStatus 0 start, 1 reached, 2 failed to reach; calibState 0 in progress,
# 1 finished).
# A 701,2 answered 701,7101 with calibState 0 leaves the loop in progress: "continues with 1 or 2
# after each calibState 0" (a further 1 or 2 is due; unfinished if the trace ends there).


@pytest.mark.parametrize("conversation, expected", [
    ([calib(0, 0), calib(1, 1)], []),                       # start, one point, finished
    ([calib(0, 1)], []),                                    # finished at once
    ([calib(0, 0), calib(2, 0), calib(1, 1)], []),          # 2 after calibState 0, answered calibState 0
    ([calib(0, 0), calib(2, 1)], []),                       # ... answered calibState 1: the loop is done
    ([calib(0, 0), calib(1, 0), calib(1, 0), calib(1, 1)], []),
    ([calib(0, 0), STATUS, calib(1, 1)], []),               # another command in between
    ([calib(0, 1), calib(0, 1)], []),                       # a new loop after calibState 1: a start
    ([calib(1, 1)], ["FAIL"]),                              # does not start with 0
    ([calib(2, 1)], ["FAIL"]),
    ([calib(0, 0), calib(3, 0), calib(1, 1)], ["FAIL"]),    # neither 1 nor 2 after calibState 0
    # A 701,0 in a loop in progress: a start, not a continuation; protocol.md §6 "`701,0` restarts
    # the loop" (the reading the checker follows; the sentence names only 1 or 2 as continuations).
    ([calib(0, 0), calib(0, 0), calib(1, 1)], []),
    ([calib(0, 0), ("701,2," + P6 + "," + ZEROS, "701,7004"), calib(0, 1)], []),  # restarted after 7004
    ([calib(0, 1), calib(1, 1)], ["FAIL"]),                 # a continuation after calibState 1
    ([calib(0, 1), calib(2, 1)], ["FAIL"]),
    ([calib(0, 0), calib(1, 1), calib(1, 1)], ["FAIL"]),
    ([calib(0, 0)], ["FAIL"]),                              # unfinished at the end of the trace
    ([calib(0, 0), calib(1, 0)], ["FAIL"]),
    ([calib(0, 0), calib(2, 0)], ["FAIL"]),                 # the last reply: calibState 0, in progress
    ([calib(0, 0), calib(1, 1), calib(0, 0)], ["FAIL"]),    # the second loop unfinished
])
def test_seq_011_one_connection(conversation, expected):
    assert verdicts(conversation, "SEQ-011") == expected


def test_seq_011_an_unfinished_loop_is_reported_at_its_last_701():
    # The finding points at the loop's last 701 request, not at what the robot sent after it.
    found = check_conversation([calib(0, 0), calib(1, 0), STATUS, ("102,1", "102,1011")])
    (finding,) = [f for f in found if f.rule == "SEQ-011"]
    assert (finding.channel, finding.sequence) == ("/mm/robot_to_vision", 2)


@pytest.mark.parametrize("complete, expected", [(True, ["FAIL"]), (False, [])])
def test_seq_011_unfinished_only_counts_in_a_complete_trace(complete, expected):
    # TRC-003: of a truncated trace, "an unfinished fetch or 701 loop" is not reported.
    assert seq(on(1, calib(0, 0), calib(1, 0)), "SEQ-011", complete=complete) == expected


@pytest.mark.parametrize("steps, expected", [
    ([*on(1, calib(0, 0)), *on(2, calib(1, 1))], []),                   # continued on connection 2
    ([*on(1, calib(0, 0)), *on(2, calib(2, 0)), *on(3, calib(1, 1))], []),
    ([*on(1, calib(0, 0)), *on(2, calib(1, 0)), *on(3, calib(1, 1))], []),
    ([*on(1, calib(0, 1)), *on(2, calib(1, 1))], ["FAIL"]),             # finished on connection 1
    ([*on(1, calib(0, 0)), *on(2, calib(1, 0))], ["FAIL"]),             # unfinished across both
    ([*on(1, calib(0, 0)), *on(2, STATUS)], ["FAIL"]),
])
def test_seq_011_the_loop_across_connections(steps, expected):
    assert seq(steps, "SEQ-011") == expected


# ---------------------------------------------------------------------------------------- SEQ-012
# "A fetch after the last batch (all-sent 1) without a new start is not sent." (SHOULD: NON_STRICT)
NOTHING_LEFT = {"102": "1002", "105": "1002", "110": "1002", "111": "1002", "205": "2022", "210": "2022"}


def repeat(cmd: str, proj: int = 1) -> tuple[str, str]:
    """The fetch again, answered with its "nothing left" code (protocol.md §3)."""
    return (FETCH_REQUEST[cmd].format(p=proj), f"{cmd},{NOTHING_LEFT[cmd]}")


def its_start(cmd: str) -> tuple[str, str]:
    return VIZ_START if cmd in VIZ_FAMILIES else START


@pytest.mark.parametrize("cmd", VISION_FAMILIES + VIZ_FAMILIES)
@pytest.mark.parametrize("case, expected", [
    ("the last batch alone", []),
    ("a repeat after all-sent 0", []),
    ("a repeat after all-sent 1", ["NON_STRICT"]),
    ("a new start between", []),
])
def test_seq_012_each_fetch(cmd, case, expected):
    begin = its_start(cmd)
    conversation = {
        "the last batch alone": [begin, fetch(cmd, 1)],
        "a repeat after all-sent 0": [begin, fetch(cmd, 0), fetch(cmd, 1)],
        "a repeat after all-sent 1": [begin, fetch(cmd, 0), fetch(cmd, 1), repeat(cmd)],
        "a new start between": [begin, fetch(cmd, 1), begin, fetch(cmd, 1)],
    }[case]
    assert verdicts(conversation, "SEQ-012") == expected


@pytest.mark.parametrize("conversation, expected", [
    ([START, fetch("102"), start(proj=2), repeat("102")], ["NON_STRICT"]),    # another project's start
    ([START, fetch("102"), VIZ_START, repeat("102")], ["NON_STRICT"]),        # a 201 starts no Vision cycle
    ([VIZ_START, fetch("205"), START, repeat("205")], ["NON_STRICT"]),        # a 101 starts no Viz cycle
    ([START, start(proj=2), fetch("102"), fetch("102", proj=2)], []),         # each project's own last batch
    ([START, ("102,1", "102,1002"), ("102,1", "102,1002")], []),              # no batch at all: no last batch
])
def test_seq_012_which_start_is_new(conversation, expected):
    assert verdicts(conversation, "SEQ-012") == expected


@pytest.mark.parametrize("steps, expected", [
    ([*on(1, START, fetch("102")), *on(2, repeat("102"))], ["NON_STRICT"]),   # the last batch on connection 1
    ([*on(1, START), *on(2, fetch("105", 0)), *on(3, fetch("105")), *on(4, repeat("105"))], ["NON_STRICT"]),
    ([*on(1, START, fetch("110")), *on(2, START), *on(3, fetch("110"))], []),  # a new start elsewhere
    ([*on(1, VIZ_START), *on(2, fetch("210")), *on(3, repeat("210"))], ["NON_STRICT"]),
    ([*on(1, VIZ_START, fetch("205", 0)), *on(2, fetch("205"))], []),
])
def test_seq_012_the_last_batch_on_another_connection(steps, expected):
    assert seq(steps, "SEQ-012") == expected
