"""Every rule in the catalogue has hand-written boundary cases (issue 21): test functions named
``test_<family>_<number>_...`` in ``tests/check/test_rules_<family>*.py``, whose tables expect both
a pass and the verdict the rule's level gives a violation (MUST: FAIL, SHOULD: NON_STRICT).

Read from the test sources, not from a run: a rule added to the catalogue without boundary cases
fails here by name."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from arcsmm.conformance.check.rules.catalog import RULES

HERE = Path(__file__).resolve().parent
VIOLATION = {"MUST": "FAIL", "SHOULD": "NON_STRICT"}
# What a passing case looks like in these tables: no finding of the rule, or a PASS finding.
PASS_MARKERS = ("[]", '"PASS"', "'PASS'", "== ()", "not in", "is None")


def _cases_by_rule() -> dict[str, list[str]]:
    """Rule ID → the source (decorators and body) of each test function named after it."""
    found: dict[str, list[str]] = {}
    for path in sorted(HERE.glob("test_rules_*.py")):
        family = path.stem.removeprefix("test_rules_").split("_")[0].upper()
        source = path.read_text(encoding="utf-8")
        for node in ast.walk(ast.parse(source)):
            if not isinstance(node, ast.FunctionDef) or not node.name.startswith("test_"):
                continue
            parts = node.name.split("_")
            if len(parts) < 4 or parts[1].upper() != family or not parts[2].isdigit():
                continue
            start = min([d.lineno for d in node.decorator_list] + [node.lineno])
            text = "\n".join(source.splitlines()[start - 1:node.end_lineno])
            found.setdefault(f"{family}-{parts[2]}", []).append(text)
    return found


CASES = _cases_by_rule()


def test_the_boundary_files_are_read():
    assert len(CASES) >= 40 and "VAL-001" in CASES


@pytest.mark.parametrize("rule_id", sorted(RULES))
def test_each_rule_has_boundary_cases(rule_id):
    sources = CASES.get(rule_id)
    assert sources, f"{rule_id} has no test_{rule_id.lower().replace('-', '_')}_* in tests/check/test_rules_*.py"
    text = "\n".join(sources)
    violation = VIOLATION[RULES[rule_id].level]
    assert violation in text, f"{rule_id}: no case expects {violation}"
    assert any(marker in text for marker in PASS_MARKERS), f"{rule_id}: no case expects a pass"


def test_a_test_name_outside_the_catalogue_is_a_mistake():
    # test_seq_013_... would claim a rule that does not exist: a typo or a retired ID.
    assert set(CASES) <= set(RULES), sorted(set(CASES) - set(RULES))
