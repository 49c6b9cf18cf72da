"""The rule catalogue (check/rules/catalog.py) is docs/spec/rules.md's table, rule for rule: the
same IDs, each with the level, side, *program* mark and sentence the spec gives it. Read from the
spec text, so that a rule changed in the module alone shows here."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from arcsmm.conformance.check.rules.catalog import RULES

SPEC = (Path(__file__).resolve().parents[2] / "docs" / "spec" / "rules.md").read_text(encoding="utf-8")
# | FRM-001 | MUST | both | Every message ends with ... |
ROWS = {rule_id: (level, side, text) for rule_id, level, side, text in
        re.findall(r"^\| ([A-Z]{3}-\d{3}) \| (MUST|SHOULD) \| (\w+) \| (.*) \|\s*$", SPEC, re.M)}


def test_the_spec_table_is_read():
    assert len(ROWS) >= 50 and ROWS["VAL-001"][0] == "MUST"


def test_the_catalogue_holds_exactly_the_spec_rules():
    assert set(RULES) == set(ROWS)


@pytest.mark.parametrize("rule_id", sorted(ROWS))
def test_each_rule_is_the_spec_row(rule_id):
    level, side, text = ROWS[rule_id]
    rule = RULES[rule_id]
    assert (rule.level, rule.side) == (level, side)
    # *program* rules need the robot-program event channel (rules.md: INAPPLICABLE without it).
    assert rule.program == text.startswith("*program*")
    # The sentence itself, as reports show it (the mark is the flag above).
    assert rule.text == text.removeprefix("*program* — ")
