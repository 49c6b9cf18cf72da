"""The rule catalogue (check/rules/catalog.py) is docs/spec/rules.md's table, rule for rule: the
same IDs, each with the level, side, *program* mark and sentence the spec gives it. Read from the
spec text, so that a rule changed in the module alone shows here."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

import dataclasses

from arcsmm.conformance.check.rules import catalog
from arcsmm.conformance.check.rules.catalog import GROUPS, RULES, catalogue_text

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


def test_a_rule_is_a_value_nothing_changes():
    with pytest.raises(dataclasses.FrozenInstanceError):
        RULES["VAL-001"].level = "SHOULD"


@pytest.mark.parametrize("rule_id", sorted(ROWS))
def test_each_rule_is_in_the_group_its_id_names(rule_id):
    assert RULES[rule_id].group == rule_id[:3] and rule_id[:3] in GROUPS


# --list-rules on a terminal: "  FRM-001  MUST   both    title: text", wrapped to the width under
# the rule's level (11 columns in), at 40 columns for any narrower terminal, between words only.
INDENT = " " * 11


def _paragraphs(text: str) -> dict[str, list[str]]:
    """rule ID -> its lines (the first, then its continuation lines)."""
    out: dict[str, list[str]] = {}
    current: list[str] = []
    for line in text.splitlines():
        if re.match(r"  [A-Z]{3}-\d{3}  ", line):
            current = out.setdefault(line.split()[0], [])
        elif not line.startswith(INDENT):
            current = []
            continue
        current.append(line)
    return out


@pytest.mark.parametrize("width", [10, 39, 40, 41, 72])
def test_list_rules_wraps_between_words_under_the_level(width):
    whole = _paragraphs(catalogue_text())
    wrapped = _paragraphs(catalogue_text(width))
    assert set(wrapped) == set(RULES)
    for rule_id, lines in wrapped.items():
        assert max(map(len, lines)) <= max(40, width), rule_id
        assert all(line.startswith(INDENT) and line[11] != " " for line in lines[1:]), rule_id
        assert " ".join(lines).split() == whole[rule_id][0].split(), rule_id   # no word broken
    longest = max(len(line) for lines in wrapped.values() for line in lines)
    assert longest == max(40, width) or width > 40 and longest <= width


def test_list_rules_never_breaks_a_long_word(monkeypatch):
    long_word = "x" * 60
    rule = dataclasses.replace(RULES["VAL-001"], text=f"see {long_word} here")
    monkeypatch.setattr(catalog, "RULES", {**RULES, "VAL-001": rule})
    assert long_word in catalogue_text(40).split()
