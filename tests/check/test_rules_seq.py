"""SEQ rules at their edges (docs/spec/rules.md; the calling sequence in protocol.md §5).

Expected findings are written here by hand from each rule's sentence, never produced by the
checker: the limit itself passes, one step past it fails, on both sides.
"""
from __future__ import annotations

import pytest

from ..support.rule_cases import ZEROS, START, VIZ_START, verdicts, poses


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
