"""Golden traces (traces/): each recipe rebuilds to the committed findings, and the set covers the catalogue.

The committed ``NAME.mcap`` / ``NAME.expected.json`` are read through ``importlib.resources`` from
``arcsmm.traces`` (so this also runs against an installed wheel). Findings are compared, never bytes.
Every rule ID of the catalogue must have a golden trace that violates it alone and a run where it
PASSes (docs/check.md, "Golden traces").
"""
from __future__ import annotations

import functools
import importlib.resources
import importlib.util
import json
import re
from pathlib import Path

import pytest

from arcsmm.conformance.check.findings import FAIL, INAPPLICABLE, NON_STRICT, PASS, TRUNCATED
from arcsmm.conformance.report.formats import Run
from arcsmm.conformance.check.rules.catalog import RULES
from arcsmm.conformance.report.checking import check_trace
from arcsmm.traces.golden_cases import CASES, build_case

GOLDEN = importlib.resources.files("arcsmm.traces")
SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "make_golden_traces.py"


def _expected(name: str) -> dict:
    return json.loads(GOLDEN.joinpath(f"{name}.expected.json").read_text(encoding="utf-8"))


@functools.cache
def _committed_run(name: str) -> Run:
    """The committed trace checked as `arcsmm check` does (once per session)."""
    with importlib.resources.as_file(GOLDEN.joinpath(f"{name}.mcap")) as path:
        return check_trace(path, name=f"{name}.mcap").run


def _document(run: Run, name: str) -> dict:
    return {"trace": f"{name}.mcap", "verdict": run.verdict, "truncated": run.truncated, "frames": run.frames,
            "findings": [f.to_dict() for f in run.findings]}


def _violation_verdict(rule_id: str) -> str:
    if rule_id == "TRC-003":
        return TRUNCATED                     # rules.md TRC-003: the run's verdict is TRUNCATED
    return FAIL if RULES[rule_id].level == "MUST" else NON_STRICT


# ------------------------------------------------------------------------ (a) rebuild = committed
@pytest.mark.parametrize("name", list(CASES))
def test_rebuilt_case_reports_the_committed_findings(name: str, tmp_path: Path) -> None:
    path = tmp_path / f"{name}.mcap"
    build_case(CASES[name], path)
    rebuilt = check_trace(path, name=f"{name}.mcap").run
    expected = _expected(name)
    assert _document(rebuilt, name) == expected
    # The committed file (not only its recipe) still reports them.
    assert _document(_committed_run(name), name) == expected


def test_every_committed_trace_has_a_case() -> None:
    committed = {entry.name[:-len(".mcap")] for entry in GOLDEN.iterdir() if entry.name.endswith(".mcap")}
    expected = {entry.name[:-len(".expected.json")] for entry in GOLDEN.iterdir()
                if entry.name.endswith(".expected.json")}
    assert committed == set(CASES) == expected


# --------------------------------------------------------------------- (b) every rule, both ways
@pytest.mark.parametrize("rule_id", list(RULES))
def test_rule_has_a_golden_violation_reporting_that_rule_alone(rule_id: str) -> None:
    cases = [golden for golden in CASES.values() if golden.rule == rule_id]
    assert cases, f"no golden trace violates {rule_id}"
    verdict = _violation_verdict(rule_id)
    for golden in cases:
        run = _committed_run(golden.name)
        assert run.findings, f"{golden.name} reports nothing"
        assert {f.rule for f in run.findings} == {rule_id}, [f.to_dict() for f in run.findings]
        assert {f.verdict for f in run.findings} == {verdict}
        others = {r: v for r, v in run.rule_results.items() if r != rule_id and v not in (PASS, INAPPLICABLE)}
        assert others == {}, f"{golden.name}: other rules did not pass: {others}"
        assert run.rule_results[rule_id] == verdict
        assert run.verdict == verdict
        assert golden.name.startswith(rule_id + "_")


@pytest.mark.parametrize("rule_id", list(RULES))
def test_rule_passes_in_some_golden_trace(rule_id: str) -> None:
    passing = [name for name in CASES if _committed_run(name).rule_results.get(rule_id) == PASS]
    assert passing, f"{rule_id} is PASS in no golden trace"


def test_clean_cases_pass_and_violations_name_their_rule() -> None:
    for name, golden in CASES.items():
        if golden.rule is None:
            assert name.startswith("clean_")
            assert _committed_run(name).verdict == PASS and _committed_run(name).findings == []
        else:
            assert golden.rule in RULES, f"{name}: {golden.rule} is not a catalogue rule"


# ------------------------------------------------------------------------------ (c) README table
def _readme_rows() -> list[list[str]]:
    text = GOLDEN.joinpath("README.md").read_text(encoding="utf-8")
    rows = []
    for line in text.splitlines():
        if line.startswith("| `"):
            cells = [c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))]
            rows.append(cells)
    return rows


def test_readme_lists_every_case_with_its_rule_and_verdict() -> None:
    rows = _readme_rows()
    assert [row[0] for row in rows] == [f"`{name}.mcap`" for name in CASES]
    for (file, rule, verdict, note), golden in zip(rows, CASES.values()):
        assert rule == (golden.rule or "clean"), file
        assert verdict == _expected(golden.name)["verdict"], file
        assert note.replace("\\|", "|").startswith(golden.note), file


@pytest.mark.skipif(not SCRIPT.exists(), reason="the regeneration script is not installed with the wheel")
def test_regeneration_script_writes_the_committed_readme_and_findings(tmp_path: Path) -> None:
    spec = importlib.util.spec_from_file_location("make_golden_traces", SCRIPT)
    assert spec is not None and spec.loader is not None
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.main(["--out", str(tmp_path)]) == 0
    assert (tmp_path / "README.md").read_text(encoding="utf-8") == \
        GOLDEN.joinpath("README.md").read_text(encoding="utf-8")
    for name in CASES:
        assert json.loads((tmp_path / f"{name}.expected.json").read_text(encoding="utf-8")) == _expected(name), name
