"""The run/report model shared by check, replay and certify, and its writers (JSON, text, JUnit).

JSON follows docs/contracts.md's ``--format json`` contract key for key; text and JUnit are projections
of the same model. Writers return strings (``write_report`` alone touches a file); no checking here.
"""
from __future__ import annotations

import io
import json
import os
import sys
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping
from xml.etree import ElementTree as ET

from arcsmm import __version__

from ..check.findings import (
    ERROR,
    FAIL,
    INAPPLICABLE,
    NON_STRICT,
    PASS,
    TRUNCATED,
    VERDICTS,
    Finding,
    run_verdict,
)
from ..check.rules.catalog import RULES

REPORT_KEYS = ("tool", "version", "profile", "strict", "command_line", "target", "implementation",
               "catalogue_version", "runs", "summary")
RUN_KEYS = ("name", "description", "verdict", "frames", "truncated", "rules", "rule_results", "findings", "wire")
SUMMARY_KEYS = (PASS, NON_STRICT, FAIL, INAPPLICABLE, TRUNCATED, ERROR)
FORMATS = ("text", "json", "junit")


@dataclass
class Run:
    """One trace (check), one replayed conversation (replay) or one certification case (certify)."""
    name: str
    rule_results: dict[str, str]
    findings: list[Finding] = field(default_factory=list)
    description: str | None = None
    frames: int = 0
    truncated: bool = False
    wire: list[dict[str, Any]] | None = None
    verdict: str | None = None          # computed from rule_results when None
    rules: list[str] | None = None      # the rules the run exercises; all of rule_results when None

    def __post_init__(self) -> None:
        if self.rules is None:
            self.rules = list(self.rule_results)
        if self.verdict is None:
            self.verdict = run_verdict({r: self.rule_results[r] for r in self.rules if r in self.rule_results})

    def without(self, ignored: Iterable[str]) -> "Run":
        """The run with ``--ignore``d rules removed from rules, results and findings."""
        skip = set(ignored)
        return Run(self.name, {r: v for r, v in self.rule_results.items() if r not in skip},
                   [f for f in self.findings if f.rule not in skip], self.description, self.frames,
                   self.truncated, self.wire, None, [r for r in (self.rules or []) if r not in skip])

    def to_dict(self) -> dict[str, Any]:
        values = {
            "name": self.name, "description": self.description, "verdict": self.verdict, "frames": self.frames,
            "truncated": self.truncated, "rules": list(self.rules or []), "rule_results": dict(self.rule_results),
            "findings": [f.to_dict() for f in self.findings], "wire": self.wire,
        }
        return {key: values[key] for key in RUN_KEYS}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Run":
        return cls(data["name"], dict(data["rule_results"]), [Finding.from_dict(f) for f in data["findings"]],
                   data.get("description"), data.get("frames", 0), data.get("truncated", False), data.get("wire"),
                   data.get("verdict"), list(data.get("rules") or data["rule_results"]))


@dataclass
class Report:
    runs: list[Run]
    profile: str | None
    strict: bool = False
    command_line: str | None = None
    target: str | None = None
    implementation: str | None = None
    catalogue_version: str | None = None
    tool: str = "arcsmm"
    version: str = __version__

    def summary(self) -> dict[str, int]:
        counts = {key: 0 for key in SUMMARY_KEYS}
        for run in self.runs:
            counts[run.verdict] = counts.get(run.verdict, 0) + 1
        return counts

    def exit_code(self) -> int:
        """rules.md: 3 if any run is ERROR; else 1 if any FAIL (strict: also NON_STRICT / TRUNCATED); else 0."""
        verdicts = {run.verdict for run in self.runs}
        if ERROR in verdicts:
            return 3
        failing = {FAIL, NON_STRICT, TRUNCATED} if self.strict else {FAIL}
        return 1 if verdicts & failing else 0

    def to_dict(self) -> dict[str, Any]:
        values = {
            "tool": self.tool, "version": self.version, "profile": self.profile, "strict": self.strict,
            "command_line": self.command_line, "target": self.target, "implementation": self.implementation,
            "catalogue_version": self.catalogue_version, "runs": [run.to_dict() for run in self.runs],
            "summary": self.summary(),
        }
        return {key: values[key] for key in REPORT_KEYS}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Report":
        return cls([Run.from_dict(r) for r in data["runs"]], data.get("profile"), bool(data.get("strict")),
                   data.get("command_line"), data.get("target"), data.get("implementation"),
                   data.get("catalogue_version"), data.get("tool", "arcsmm"), data.get("version", __version__))


# ---------------------------------------------------------------------------------- writers
def to_json(report: Report) -> str:
    return json.dumps(report.to_dict(), indent=2) + "\n"


def _finding_line(f: Finding) -> str:
    where = ", ".join(p for p in (
        f"conn {f.conn}" if f.conn is not None else "",
        f"{f.channel} #{f.sequence}" if f.channel and f.sequence is not None else (f.channel or ""),
        f"t={f.log_time}" if f.log_time is not None else "",
        f"case {f.case}" if f.case else "") if p)
    return (f"{f.rule} {f.verdict} [{f.side}] {where}\n"
            f"    expected: {f.expected}\n    observed: {f.observed}")


def to_text(report: Report, width: int = 110) -> str:
    """A readable report: per run its verdict, a per-rule table of what was not a plain PASS,
    and the findings; then the summary."""
    from rich import box
    from rich.console import Console
    from rich.table import Table

    buffer = io.StringIO()
    console = Console(file=buffer, width=width, no_color=True, highlight=False, emoji=False,
                      force_terminal=False, legacy_windows=False)
    for run in report.runs:
        extra = " (truncated)" if run.truncated else ""
        console.print(f"{run.name}: {run.verdict} — {run.frames} frames{extra}", markup=False)
        if run.description:
            console.print(f"  {run.description}", markup=False)
        counts: dict[str, int] = {}
        for f in run.findings:
            counts[f.rule] = counts.get(f.rule, 0) + 1
        table = Table(box=box.SIMPLE, show_edge=False, pad_edge=False)
        for column in ("rule", "level", "side", "result", "findings"):
            table.add_column(column)
        passed = inapplicable = 0
        for rule_id in run.rules or []:
            result = run.rule_results.get(rule_id, INAPPLICABLE)
            if result == PASS:
                passed += 1
                continue
            if result == INAPPLICABLE:
                inapplicable += 1
                continue
            rule = RULES.get(rule_id)
            if rule is not None:
                level, side = rule.level, rule.side
            else:   # a rule of a command's own (replay's RPL-001): its findings say what it is
                first = next((f for f in run.findings if f.rule == rule_id), None)
                level, side = (first.level, first.side) if first is not None else ("", "")
            table.add_row(rule_id, level, side, result, str(counts.get(rule_id, 0)))
        if table.row_count:
            console.print(table)
        console.print(f"  {passed} rules passed, {inapplicable} inapplicable, "
                      f"{len(run.rules or []) - passed - inapplicable} with findings", markup=False)
        for f in run.findings:
            console.print("  " + _finding_line(f).replace("\n", "\n  "), markup=False, soft_wrap=True)
        console.print("")
    summary = report.summary()
    console.print("summary: " + ", ".join(f"{k} {v}" for k, v in summary.items() if v) +
                  f" ({len(report.runs)} run{'s' if len(report.runs) != 1 else ''})", markup=False)
    return buffer.getvalue()


def to_junit(report: Report) -> str:
    """One testsuite per run, one testcase per rule; failures carry the rule's findings."""
    suites = ET.Element("testsuites", name=report.tool)
    for run in report.runs:
        by_rule: dict[str, list[Finding]] = {}
        for f in run.findings:
            by_rule.setdefault(f.rule, []).append(f)
        suite = ET.SubElement(suites, "testsuite", name=run.name)
        failures = errors = skipped = 0
        for rule_id in run.rules or []:
            result = run.rule_results.get(rule_id, INAPPLICABLE)
            case = ET.SubElement(suite, "testcase", classname=run.name, name=rule_id)
            text = "\n".join(_finding_line(f) for f in by_rule.get(rule_id, []))
            failing = result == FAIL or (report.strict and result in (NON_STRICT, TRUNCATED))
            if result == ERROR:
                errors += 1
                ET.SubElement(case, "error", message=f"{rule_id} {result}").text = text
            elif failing:
                failures += 1
                ET.SubElement(case, "failure", message=f"{rule_id} {result}", type=result).text = text
            elif result == INAPPLICABLE:
                skipped += 1
                ET.SubElement(case, "skipped", message=f"{rule_id} INAPPLICABLE")
            elif text:
                ET.SubElement(case, "system-out").text = f"{result}\n{text}"
        suite.set("tests", str(len(run.rules or [])))
        suite.set("failures", str(failures))
        suite.set("errors", str(errors))
        suite.set("skipped", str(skipped))
    ET.indent(suites)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(suites, encoding="unicode") + "\n"


WRITERS = {"json": to_json, "text": to_text, "junit": to_junit}


def render(report: Report, fmt: str) -> str:
    try:
        return WRITERS[fmt](report)
    except KeyError:
        raise ValueError(f"unknown report format {fmt!r} (known: {', '.join(FORMATS)})") from None


def write_report(report: Report, fmt: str, path: str | os.PathLike[str] | None) -> None:
    """Write the report to ``path`` (atomically) or to stdout when ``path`` is None or ``-``."""
    write_text(render(report, fmt), path)


def write_text(text: str, path: str | os.PathLike[str] | None) -> None:
    """Any report output: to ``path`` atomically (a half-written report is never left behind), or
    to stdout when ``path`` is None or ``-``."""
    if path is None or str(path) == "-":
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    target = os.fspath(path)
    tmp = f"{target}.tmp{os.getpid()}"
    with open(tmp, "w", encoding="utf-8") as out:
        out.write(text)
    os.replace(tmp, target)


__all__ = ["Run", "Report", "to_json", "to_text", "to_junit", "render", "write_report", "write_text", "VERDICTS",
           "FORMATS"]
