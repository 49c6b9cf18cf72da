"""What both sides of certification share: the loop over the selected cases and one report Run
per case (spec/certification.md: "each case ends with a run verdict of rules.md").

A side supplies only how to run one case; features declared unsupported (``--without``) make
their cases INAPPLICABLE without running them, and a case's findings fold into per-rule results
over the rules it exercises plus any rule a finding names.
"""
from __future__ import annotations

from typing import Any, Callable, Iterable

from .catalog import Case
from ..check.findings import INAPPLICABLE, PASS, Finding, worse
from ..report.formats import Run

Progress = Callable[[int, int, Case, Run], None]


def run_catalogue(cases: Iterable[Case], run_one: Callable[[Case], Run], without: Iterable[str] = (),
                  progress: Progress | None = None) -> list[Run]:
    unsupported = set(without)
    todo = list(cases)
    runs: list[Run] = []
    for number, case in enumerate(todo, 1):
        if case.feature is not None and case.feature in unsupported:
            run = inapplicable_run(case)
        else:
            run = run_one(case)
        runs.append(run)
        if progress is not None:
            progress(number, len(todo), case, run)
    return runs


def inapplicable_run(case: Case) -> Run:
    return Run(case.id, {r: INAPPLICABLE for r in case.rules}, [],
               f"{case.description} (feature {case.feature} declared unsupported)", rules=list(case.rules),
               verdict=INAPPLICABLE, wire=[])


def case_run(case: Case, findings: list[Finding], wire: list[dict[str, Any]]) -> Run:
    results = {r: PASS for r in case.rules}
    rules = list(case.rules)
    for f in findings:
        if f.rule not in results:
            results[f.rule] = PASS
            rules.append(f.rule)
        results[f.rule] = worse(f.verdict, results[f.rule])
    return Run(case.id, results, findings, case.description, len(wire), False, wire, rules=rules)
