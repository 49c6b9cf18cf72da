"""The run/report model shared by check, replay and certify, and its writers (JSON, text, JUnit).

JSON follows docs/contracts.md's ``--format json`` contract key for key; text and JUnit are projections
of the same model. Writers return strings (``write_report`` alone touches a file); no checking here.
"""
from __future__ import annotations

import json
import os
import sys
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Iterable, Mapping, Sequence
from xml.etree import ElementTree as ET

from arcsmm import __version__
from arcsmm.output_files import write_output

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
from . import terminal

if TYPE_CHECKING:     # rich loads with the first text written: checking a trace does not need it
    from rich.console import Console
    from rich.text import Text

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
    # The trace's first log time, so text reports show finding times relative to it. Not part of
    # the JSON contract (to_dict leaves it out); a certify run's wire log gives its own.
    start_time: int | None = field(default=None, compare=False)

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
                   self.truncated, self.wire, None, [r for r in (self.rules or []) if r not in skip],
                   self.start_time)

    def origin(self) -> int | None:
        """The time findings are shown relative to: the trace's start, else the first wire frame's."""
        if self.start_time is not None:
            return self.start_time
        return wire_origin(self.wire)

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
            verdict = run.verdict
            assert verdict is not None   # Run.__post_init__ computes it when not given
            counts[verdict] = counts.get(verdict, 0) + 1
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

def group_of(case_id: str) -> str:
    """A certification case's group: ``vision/102/batches`` → ``vision/102``; ``robot/timeout/late-reply``
    → ``robot/timeout`` (the JUnit suites here, the matrix's groups in report/certification.py)."""
    parts = case_id.split("/")
    return "/".join(parts[:2]) if len(parts) > 2 else parts[0]

def to_json(report: Report) -> str:
    return json.dumps(report.to_dict(), indent=2) + "\n"


def wire_origin(wire: Sequence[Mapping[str, Any]] | None) -> int | None:
    """The first log time of a wire log (certify's runs carry one), or None."""
    times = [entry["log_time"] for entry in wire or [] if entry.get("log_time") is not None]
    return min(times) if times else None


def rule_title(rule_id: str) -> str:
    """The catalogue's title of a rule; "" for a rule of a command's own (replay's RPL-001)."""
    rule = RULES.get(rule_id)
    return rule.title if rule is not None else ""


def rule_description(rule_id: object) -> str:
    """A rule's ID, title, level, side and statement from the catalogue, in one line (a report's
    tooltip); "" for an ID the catalogue does not hold."""
    rule = RULES.get(str(rule_id))
    return f"{rule.id} {rule.title} ({rule.level}, {rule.side}): {rule.text}" if rule else ""


def _where(f: Finding, origin: int | None) -> str:
    """Where a finding is: time from the trace's start, connection, channel and sequence, case."""
    when = terminal.offset(f.log_time, origin)
    if when is None and f.log_time is not None:
        when = f"t={f.log_time} ns"           # a run that knows no start: the raw time, said so
    return ", ".join(p for p in (
        when or "",
        f"conn {f.conn}" if f.conn is not None else "",
        f"{f.channel} #{f.sequence}" if f.channel and f.sequence is not None else (f.channel or ""),
        f"case {f.case}" if f.case else "") if p)


def finding_lines(f: Finding, origin: int | None) -> list[tuple[int, Text]]:
    """One finding as (indent, line): its rule, verdict, party, title and place, then expected and
    observed below it."""
    from rich.text import Text

    title = rule_title(f.rule)
    where = _where(f, origin)
    head = Text.assemble(f.rule, " ", terminal.verdict(f.verdict), f" [{f.side}]", f" {title}" if title else "",
                         (f" ({where})", "finding.where") if where else "")
    return [(0, head), (4, Text(f"expected: {f.expected}")), (4, Text(f"observed: {f.observed}"))]


def finding_plain(f: Finding, origin: int | None) -> str:
    """A finding as plain lines (JUnit bodies)."""
    return "\n".join(" " * indent + line.plain for indent, line in finding_lines(f, origin))


def print_finding(console: Console, f: Finding, origin: int | None, indent: int = 2) -> None:
    """A finding on a console, each line wrapped within the width at its own indent."""
    from rich.padding import Padding
    for extra, line in finding_lines(f, origin):
        line.overflow = "fold"          # a long frame folds inside the width instead of running past it
        console.print(Padding(line, (0, 0, 0, indent + extra), expand=False))


def _run_text(console: Console, run: Run) -> None:
    from rich import box
    from rich.table import Table
    from rich.text import Text

    extra = " (truncated)" if run.truncated else ""
    # soft_wrap: a long trace path is not broken across lines (the terminal wraps it, if at all)
    console.print(Text.assemble(f"{run.name}: ", terminal.verdict(run.verdict or ""), f" — {run.frames} frames{extra}"),
                  soft_wrap=True)
    if run.description:
        console.print(Text(f"  {run.description}"))
    counts: dict[str, int] = {}
    for f in run.findings:
        counts[f.rule] = counts.get(f.rule, 0) + 1
    table = Table(box=box.SIMPLE, show_edge=False, pad_edge=False)
    table.add_column("rule", no_wrap=True)
    table.add_column("title", ratio=1)
    for column in ("level", "side", "result", "findings"):
        table.add_column(column, no_wrap=True)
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
        level: str
        side: str
        if rule is not None:
            level, side = rule.level, rule.side
        else:   # a rule of a command's own (replay's RPL-001): its findings say what it is
            first = next((f for f in run.findings if f.rule == rule_id), None)
            level, side = (first.level, first.side) if first is not None else ("", "")
        table.add_row(Text(rule_id), Text(rule_title(rule_id)), Text(level), Text(side), terminal.verdict(result),
                      Text(str(counts.get(rule_id, 0))))
    if table.row_count:
        console.print(table)
    console.print(Text(f"  {passed} rules passed, {inapplicable} inapplicable, "
                       f"{len(run.rules or []) - passed - inapplicable} with findings"))
    origin = run.origin()
    for f in run.findings:
        print_finding(console, f, origin)
    console.print("")


def summary_text(summary: Mapping[str, int], runs: int, what: str = "run") -> Text:
    """``summary: FAIL 1, PASS 2 (3 runs)``, each verdict coloured."""
    from rich.text import Text

    text = Text("summary: ")
    for i, (verdict, count) in enumerate((k, v) for k, v in summary.items() if v):
        text.append_text(Text.assemble(", " if i else "", terminal.verdict(verdict), f" {count}"))
    return text.append(f" ({runs} {what}{'s' if runs != 1 else ''})")


def to_text(report: Report, console: Console | None = None) -> str:
    """A readable report: per run its verdict, a per-rule table of what was not a plain PASS,
    and the findings; then the summary. ``console`` decides colour and width (default: plain,
    terminal.FILE_WIDTH columns)."""
    def draw(out: Console) -> None:
        for run in report.runs:
            _run_text(out, run)
        out.print(summary_text(report.summary(), len(report.runs)))
    return terminal.rendered(console or terminal.plain(), draw)


# ------------------------------------------------------------------------------------ JUnit
# Shaped like h2spec's: a testcase is one check with its description (a certification case, or one
# rule on one trace); a failure says what was expected and what was observed; a skip says why.
def _inapplicable_reason(rule_id: str) -> str:
    rule = RULES.get(rule_id)
    if rule is not None and rule.program:
        return (f"{rule_id} INAPPLICABLE: it needs the robot program's events (/arcs/event), and the trace "
                "has none it compares")
    return f"{rule_id} INAPPLICABLE: nothing in the trace is what this rule judges"


def _findings_body(findings: list[Finding], origin: int | None) -> str:
    return "\n".join(finding_plain(f, origin) for f in findings)


def _failure_message(findings: list[Finding], fallback: str) -> str:
    """The first finding as one line: what was expected, what was observed."""
    if not findings:
        return fallback
    f = findings[0]
    more = f" (and {len(findings) - 1} more)" if len(findings) > 1 else ""
    return f"{f.rule}: expected {f.expected}; observed {f.observed}{more}"


def _judge_case(case: ET.Element, result: str, strict: bool, findings: list[Finding], origin: int | None,
                skip_reason: str, label: str) -> str:
    """Add the outcome element for ``result`` to ``case``; which tally it counts in ("" for none)."""
    body = _findings_body(findings, origin)
    if result == ERROR:
        ET.SubElement(case, "error", message=_failure_message(findings, f"{label} ERROR"), type=result).text = body
        return "errors"
    if result == FAIL or (strict and result in (NON_STRICT, TRUNCATED)):
        ET.SubElement(case, "failure", message=_failure_message(findings, f"{label} {result}"), type=result).text = body
        return "failures"
    if result == INAPPLICABLE:
        ET.SubElement(case, "skipped", message=skip_reason)
        return "skipped"
    if body:       # NON_STRICT / TRUNCATED without --strict: passes, and keeps what was seen
        ET.SubElement(case, "system-out").text = f"{result}\n{body}"
    return ""


def _suite(parent: ET.Element, name: str, cases: list[tuple[ET.Element, str]]) -> ET.Element:
    suite = ET.SubElement(parent, "testsuite", name=name, tests=str(len(cases)))
    for tally in ("failures", "errors", "skipped"):
        suite.set(tally, str(sum(1 for _, t in cases if t == tally)))
    for case, _ in cases:
        suite.append(case)
    return suite


def _property(case: ET.Element, name: str, value: str) -> None:
    props = case.find("properties")
    if props is None:
        props = ET.SubElement(case, "properties")
    ET.SubElement(props, "property", name=name, value=value)


def _rule_cases(report: Report, run: Run) -> list[tuple[ET.Element, str]]:
    """check / replay: a testcase per (trace, rule), named by the rule's ID and title."""
    by_rule: dict[str, list[Finding]] = {}
    for f in run.findings:
        by_rule.setdefault(f.rule, []).append(f)
    origin = run.origin()
    out = []
    for rule_id in run.rules or []:
        result = run.rule_results.get(rule_id, INAPPLICABLE)
        title = rule_title(rule_id)
        case = ET.Element("testcase", classname=run.name, name=f"{rule_id} {title}".strip())
        rule = RULES.get(rule_id)
        if rule is not None:
            _property(case, "description", rule.text)
        tally = _judge_case(case, result, report.strict, by_rule.get(rule_id, []), origin,
                            _inapplicable_reason(rule_id), rule_id)
        out.append((case, tally))
    return out


def _certify_case(report: Report, run: Run) -> tuple[ET.Element, str]:
    """certify: one testcase per case, named by its ID, its description as the h2spec-style label."""
    case = ET.Element("testcase", classname=group_of(run.name), name=run.name)
    if run.description:
        _property(case, "description", run.description)
    _property(case, "rules", ", ".join(f"{r} {run.rule_results.get(r, INAPPLICABLE)}" for r in run.rules or []))
    failing = [f for f in run.findings if f.verdict != PASS]
    reason = (f"{run.name} INAPPLICABLE: {run.description}" if run.description
              else f"{run.name} INAPPLICABLE")
    return case, _judge_case(case, run.verdict or INAPPLICABLE, report.strict, failing, run.origin(), reason,
                             run.name)


def to_junit(report: Report) -> str:
    """check / replay: a testsuite per trace, a testcase per rule. certify (a report with a
    catalogue version): a testsuite per case group, a testcase per case."""
    suites = ET.Element("testsuites", name=report.tool)
    if report.catalogue_version:
        groups: dict[str, list[tuple[ET.Element, str]]] = {}
        for run in report.runs:
            groups.setdefault(group_of(run.name), []).append(_certify_case(report, run))
        for group, cases in groups.items():
            _suite(suites, group, cases)
    else:
        for run in report.runs:
            _suite(suites, run.name, _rule_cases(report, run))
    for tally in ("tests", "failures", "errors", "skipped"):
        suites.set(tally, str(sum(int(s.get(tally, "0")) for s in suites)))
    ET.indent(suites)
    return '<?xml version="1.0" encoding="utf-8"?>\n' + ET.tostring(suites, encoding="unicode") + "\n"


WRITERS = {"json": to_json, "text": to_text, "junit": to_junit}


def render(report: Report, fmt: str) -> str:
    try:
        return WRITERS[fmt](report)
    except KeyError:
        raise ValueError(f"unknown report format {fmt!r} (known: {', '.join(FORMATS)})") from None


def _to_stdout(path: str | os.PathLike[str] | None) -> bool:
    return path is None or str(path) == "-"


def write_report(report: Report, fmt: str, path: str | os.PathLike[str] | None) -> None:
    """Write the report to ``path`` (atomically) or to stdout when ``path`` is None or ``-``; text
    on stdout takes the terminal's width and colour (plain when piped or under NO_COLOR)."""
    if fmt == "text" and _to_stdout(path):
        write_text(to_text(report, terminal.for_stream(sys.stdout)), path)
        return
    write_text(render(report, fmt), path)


def write_text(text: str, path: str | os.PathLike[str] | None) -> None:
    """Any report output: to ``path`` atomically (a half-written report is never left behind), or
    to stdout when ``path`` is None or ``-``."""
    if _to_stdout(path):
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    assert path is not None   # _to_stdout(None) is True
    write_output(path, text)


__all__ = ["Run", "Report", "to_json", "to_text", "to_junit", "render", "write_report", "write_text", "VERDICTS",
           "FORMATS", "finding_lines", "finding_plain", "print_finding", "rule_title", "summary_text", "wire_origin"]
