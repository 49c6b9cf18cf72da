"""Certification reports beyond the shared JSON: the per-case table, and the cases x implementations matrix.

``certify`` writes one implementation's runs with ``report/formats.py`` (docs/contracts.md's JSON is the source of
truth); this module renders what a reader of one or several such reports wants to see: the final
table of a run (case, verdict, rules), and — for ``--merge A.json B.json ...`` and ``--html`` — an
Autobahn|Testsuite-style matrix: rows are cases grouped by ID prefix, columns are implementations,
each cell coloured by the case's verdict and linking to that case's findings and wire log.
It judges nothing: verdicts and findings are the reports' own.
"""
from __future__ import annotations

import html
import json
import os
from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping, Sequence

from ..check.findings import ERROR, FAIL, INAPPLICABLE, NON_STRICT, PASS, TRUNCATED, VERDICTS, Finding
from ..protocol.bounded_data import DataLimitError, load_json
from ..protocol.framing import show_frame
from . import static, terminal
from .formats import (SUMMARY_KEYS, Report, group_of, print_finding, rule_description, summary_text, wire_origin,
                      write_text)
from arcsmm import __version__

# Worst first; a group's tally counts cells per verdict.
_SEVERITY = (ERROR, FAIL, TRUNCATED, NON_STRICT, INAPPLICABLE, PASS)
_NOT_PASSED = frozenset((ERROR, FAIL, TRUNCATED, NON_STRICT))   # what the report lists first
MISSING = "—"                        # the case was not run for that implementation


class CertReportError(ValueError):
    """A file given to ``--merge`` that is not a certify JSON report (exit 2)."""


# ------------------------------------------------------------------------------- model
@dataclass
class Column:
    """One implementation: one certify report."""
    label: str
    report: dict[str, Any]
    source: str | None = None                      # the JSON file it came from (--merge)
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)

    @property
    def facts(self) -> list[tuple[str, str]]:
        r = self.report
        out = [("target", r.get("target")), ("arcsmm", r.get("version")), ("profile", r.get("profile")),
               ("strict", "yes" if r.get("strict") else "no"), ("catalogue", r.get("catalogue_version")),
               ("command line", r.get("command_line")), ("report", self.source)]
        return [(k, str(v)) for k, v in out if v not in (None, "")]


@dataclass
class Matrix:
    columns: list[Column]
    cases: list[str]                                # union of case IDs, in first-seen order
    descriptions: dict[str, str]

    def groups(self) -> list[tuple[str, list[str]]]:
        out: dict[str, list[str]] = {}
        for case in self.cases:
            out.setdefault(group_of(case), []).append(case)
        return list(out.items())

    def verdict(self, column: Column, case: str) -> str:
        run = column.runs.get(case)
        return run["verdict"] if run is not None else MISSING

    def warnings(self) -> list[str]:
        """Columns that are not comparable cell by cell (different catalogue or profile)."""
        out = []
        for key, what in (("catalogue_version", "catalogue versions"), ("profile", "profiles"),
                          ("version", "arcsmm versions")):
            values = {str(c.report.get(key)) for c in self.columns}
            if len(values) > 1:
                out.append(f"the reports were made with different {what}: {', '.join(sorted(values))}")
        return out


def column_label(report: Mapping[str, Any], source: str | None = None) -> str:
    for value in (report.get("implementation"), report.get("target")):
        if value:
            return str(value)
    if source:
        return os.path.splitext(os.path.basename(source))[0]
    return "implementation"


def build_matrix(reports: Sequence[tuple[Mapping[str, Any], str | None]],
                 prefixes: Sequence[str] | None = None) -> Matrix:
    """``reports``: (report dict, source path or None) per implementation, in column order;
    ``prefixes``: keep only the cases ``--cases`` selects (certify.catalog.select's matching)."""
    wanted = [p.rstrip("/") for p in (prefixes or []) if p]
    columns: list[Column] = []
    cases: dict[str, None] = {}
    descriptions: dict[str, str] = {}
    seen: dict[str, int] = {}
    for report, source in reports:
        label = column_label(report, source)
        seen[label] = seen.get(label, 0) + 1
        if seen[label] > 1:
            label = f"{label} ({seen[label]})"
        column = Column(label, dict(report), source)
        for run in report.get("runs", []):
            if wanted and not any(run["name"] == p or run["name"].startswith(p) for p in wanted):
                continue
            column.runs[run["name"]] = run
            cases.setdefault(run["name"], None)
            if run.get("description") and run["name"] not in descriptions:
                descriptions[run["name"]] = str(run["description"])
        columns.append(column)
    return Matrix(columns, list(cases), descriptions)


def load_reports(paths: Iterable[str]) -> list[tuple[dict[str, Any], str]]:
    """Read certify JSON reports; a file that is not one raises CertReportError (one line)."""
    out = []
    for path in paths:
        try:
            with open(path, encoding="utf-8") as handle:
                data = load_json(handle.read())
        except OSError as exc:
            raise CertReportError(f"--merge {path}: cannot read: {exc.strerror or exc}") from None
        except (json.JSONDecodeError, UnicodeDecodeError, DataLimitError) as exc:
            raise CertReportError(f"--merge {path}: not a JSON report ({exc})") from None
        if not isinstance(data, dict) or not isinstance(data.get("runs"), list):
            raise CertReportError(f"--merge {path}: not an arcsmm JSON report (no runs)")
        if not data.get("catalogue_version"):
            raise CertReportError(f"--merge {path}: not a certify report (no catalogue_version)")
        for i, run in enumerate(data["runs"]):
            problem = _run_problem(run)
            if problem is not None:
                raise CertReportError(f"--merge {path}: runs[{i}]{problem}")
        out.append((data, path))
    return out


def _run_problem(run: Any) -> str | None:
    """What makes ``run`` no run of a JSON report (docs/contracts.md), as ``.field: what``; None if
    nothing does. Only what the matrix reads is required."""
    if not isinstance(run, dict):
        return ": not an object"
    if not isinstance(run.get("name"), str) or not run["name"]:
        return ".name: not a case name"
    if run.get("verdict") not in VERDICTS:
        return f".verdict: {run.get('verdict')!r} is not one of {', '.join(VERDICTS)}"
    results = run.get("rule_results", {})
    if not isinstance(results, dict) or any(v not in VERDICTS for v in results.values()):
        return ".rule_results: not rule IDs with their verdicts"
    findings = run.get("findings", [])
    if not isinstance(findings, list):
        return ".findings: not a list"
    for j, finding in enumerate(findings):
        if not isinstance(finding, dict) or not isinstance(finding.get("rule"), str) \
                or finding.get("verdict") not in VERDICTS:
            return f".findings[{j}]: not a finding (a rule and a verdict)"
    return None


# ------------------------------------------------------------------------------- text
def _plain(*cells: str) -> list:
    """Table cells as plain text (case IDs and labels are never rich markup)."""
    from rich.text import Text
    return [Text(str(c)) for c in cells]


def _rules_cell(run: Mapping[str, Any]) -> str:
    results = run.get("rule_results", {})
    out = []
    for rule in run.get("rules") or list(results):
        result = results.get(rule, INAPPLICABLE)
        out.append(rule if result in (PASS, INAPPLICABLE) or run.get("verdict") == INAPPLICABLE
                   else f"{rule} {result}")
    return ", ".join(out)


def run_table(report: Report | Mapping[str, Any], width: int | None = None, console=None) -> str:
    """The final table of a certify run: one row per case (case, verdict, rules), then the findings of
    every case that did not pass, then the summary and what identifies the run. ``console`` decides
    colour and width (terminal.for_stream); the default is plain text ``width`` columns wide."""
    from rich import box
    from rich.table import Table
    from rich.text import Text


    data = report.to_dict() if isinstance(report, Report) else dict(report)

    def draw(out) -> None:
        table = Table(box=box.SIMPLE, show_edge=False, pad_edge=False)
        table.add_column("case", no_wrap=True)
        table.add_column("verdict", no_wrap=True)
        table.add_column("rules")
        for run in data["runs"]:
            table.add_row(Text(run["name"]), terminal.verdict(run["verdict"]), Text(_rules_cell(run)))
        out.print(table)
        failing = [r for r in data["runs"] if r["verdict"] not in (PASS, INAPPLICABLE) and r.get("findings")]
        if failing:
            out.print(Text("findings:"))
        for run in failing:
            out.print(Text.assemble(f"{run['name']}: ", terminal.verdict(run["verdict"]),
                                    f" — {run.get('description') or ''}"), soft_wrap=True)
            origin = wire_origin(run.get("wire"))
            for f in run["findings"]:
                print_finding(out, Finding.from_dict(f), origin)
        summary = {k: (data.get("summary") or {}).get(k, 0) for k in SUMMARY_KEYS}
        out.print(summary_text(summary, len(data["runs"]), "case"))
        who = data.get("implementation") or "(unnamed: --name)"
        out.print(Text(f"implementation {who}; target {data.get('target')}; profile {data.get('profile')}"
                       f"{' (strict)' if data.get('strict') else ''}; arcsmm {data.get('version')}; "
                       f"catalogue {data.get('catalogue_version')}"), soft_wrap=True)

    if console is None:
        console = terminal.plain(width or terminal.FILE_WIDTH)
    return terminal.rendered(console, draw)


def matrix_text(matrix: Matrix, width: int = 160, console=None) -> str:
    """Cases x implementations as a table (``--merge`` on stdout); ``console`` as for run_table."""
    from rich import box
    from rich.table import Table
    from rich.text import Text

    def draw(out) -> None:
        table = Table(box=box.SIMPLE, show_edge=False, pad_edge=False)
        table.add_column("case", no_wrap=True)
        for column in matrix.columns:
            table.add_column(Text(column.label), no_wrap=True)
        for group, cases in matrix.groups():
            table.add_row(*_plain(f"[{group}]", *["" for _ in matrix.columns]))
            for case in cases:
                table.add_row(Text(case), *[terminal.verdict(matrix.verdict(c, case)) for c in matrix.columns])
        table.add_row("", *["" for _ in matrix.columns])
        for verdict in SUMMARY_KEYS:
            counts = [sum(1 for case in matrix.cases if matrix.verdict(c, case) == verdict) for c in matrix.columns]
            if any(counts):
                table.add_row(terminal.verdict(verdict), *_plain(*[str(n) for n in counts]))
        missing = [sum(1 for case in matrix.cases if matrix.verdict(c, case) == MISSING) for c in matrix.columns]
        if any(missing):
            table.add_row(*_plain("not run", *[str(n) for n in missing]))
        out.print(table)
        for column in matrix.columns:
            # Wrapped to the console's width (the terminal's on a terminal), not one long line.
            out.print(Text(f"{column.label}: " + "; ".join(f"{k} {v}" for k, v in column.facts)))
        for warning in matrix.warnings():
            out.print(Text(f"warning: {warning}"))

    return terminal.rendered(console or terminal.plain(width), draw)


def matrix_json(matrix: Matrix) -> str:
    """The matrix as data: implementations (what identifies each report) and per case its verdicts."""
    doc = {
        "tool": "arcsmm", "version": __version__, "kind": "certify-matrix",
        "implementations": [{
            "label": c.label, "source": c.source,
            **{k: c.report.get(k) for k in ("implementation", "target", "version", "profile", "strict",
                                            "catalogue_version", "command_line", "summary")},
        } for c in matrix.columns],
        "cases": [{"id": case, "group": group_of(case), "description": matrix.descriptions.get(case),
                   "verdicts": {c.label: (None if matrix.verdict(c, case) == MISSING else matrix.verdict(c, case))
                                for c in matrix.columns}} for case in matrix.cases],
        "warnings": matrix.warnings(),
    }
    return json.dumps(doc, indent=2) + "\n"


# ------------------------------------------------------------------------------- HTML
def _e(value: Any) -> str:
    return html.escape("" if value is None else str(value), quote=True)


def _anchor(col: int, row: int) -> str:
    return f"c{col}-r{row}"


def _verdict_class(verdict: str) -> str:
    return "v-missing" if verdict == MISSING else f"v-{verdict}"


def _wire_html(wire: list[Mapping[str, Any]] | None) -> str:
    if not wire:
        return "<p class=\"tally\">no frames</p>"
    start = wire[0].get("log_time") or 0
    rows = []
    for index, entry in enumerate(wire, 1):
        direction = entry.get("dir")
        arrow = "robot → vision" if direction == "request" else "vision → robot"
        offset = ((entry.get("log_time") or start) - start) / 1e6
        text = show_frame(entry.get("text", ""), terminator=True)
        rows.append(f"<tr class=\"{_e(direction)}\"><td>{index}</td><td>conn {_e(entry.get('conn'))}</td>"
                    f"<td>+{offset:.1f} ms</td><td>{arrow}</td><td class=\"text\">{_e(text)}</td></tr>")
    return "<table class=\"wire\">" + "".join(rows) + "</table>"


def _chip_title(rule: str, result: str) -> str:
    described = rule_description(rule)
    return f"{result}: {described}" if described else result


def _run_html(col: int, row: int, column: Column, case: str, run: Mapping[str, Any]) -> str:
    verdict = run["verdict"]
    results = run.get("rule_results", {})
    chips = " ".join(f"<span class=\"badge {_verdict_class(results.get(r, INAPPLICABLE))}\" "
                     f"title=\"{_e(_chip_title(r, results.get(r, INAPPLICABLE)))}\">{_e(r)}</span>"
                     for r in run.get("rules") or list(results))
    findings = "".join(
        f"<li><b>{_e(f.get('rule'))}</b> <span class=\"badge {_verdict_class(str(f.get('verdict')))}\">"
        f"{_e(f.get('verdict'))}</span> [{_e(f.get('side'))}]"
        f"{' conn ' + _e(f.get('conn')) if f.get('conn') is not None else ''}"
        f"<span class=\"exp\">expected: {_e(f.get('expected'))}</span>"
        f"<span class=\"obs\">observed: {_e(f.get('observed'))}</span></li>"
        for f in run.get("findings") or [])
    open_attr = " open" if verdict in (FAIL, ERROR, NON_STRICT, TRUNCATED) and len(run.get("wire") or []) <= 60 else ""
    return (f"<details class=\"run\" id=\"{_anchor(col, row)}\" data-case=\"{_e(case)}\" "
            f"data-impl=\"{_e(column.label)}\"{open_attr}><summary><span class=\"badge {_verdict_class(verdict)}\">"
            f"{_e(verdict)}</span> <code>{_e(case)}</code> — {_e(column.label)}</summary>"
            f"<p>{_e(run.get('description'))}</p><div class=\"rules\">rules: {chips}</div>"
            + (f"<ul class=\"findings\">{findings}</ul>" if findings else "<p class=\"tally\">no findings</p>")
            + f"<div>wire log ({len(run.get('wire') or [])} frames):</div>{_wire_html(run.get('wire'))}</details>")


def render_html(matrix: Matrix, title: str = "arcsmm certification") -> str:
    out = ["<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">",
           f"<title>{_e(title)}</title><style>{static.text('certification.css')}</style>"
           f"<script>{static.text('certification.js')}</script></head><body>",
           f"<header><h1>{_e(title)}</h1><div class=\"tally\">arcsmm {_e(__version__)} — "
           f"{len(matrix.cases)} cases × {len(matrix.columns)} implementation"
           f"{'s' if len(matrix.columns) != 1 else ''}; click a cell for the case's findings and wire log"
           f"</div><div class=\"impls\">"]
    for column in matrix.columns:
        summary = column.report.get("summary") or {}
        counts = ", ".join(f"{k} {v}" for k, v in summary.items() if v)
        facts = "".join(f"<dt>{_e(k)}</dt><dd>{_e(v)}</dd>" for k, v in column.facts)
        out.append(f"<div class=\"impl\"><b>{_e(column.label)}</b> <span class=\"tally\">{_e(counts)}</span>"
                   f"<dl>{facts}</dl></div>")
    out.append("</div>")
    out.extend(f"<div class=\"warning\">{_e(w)}</div>" for w in matrix.warnings())
    rows = {case: index for index, case in enumerate(matrix.cases)}
    # What needs looking at comes first: every case that did not pass, linked to its details.
    failing = [(col, column, case, matrix.verdict(column, case)) for col, column in enumerate(matrix.columns)
               for case in matrix.cases if matrix.verdict(column, case) in _NOT_PASSED]
    out.append("</header><main>")
    if failing:
        out.append(f"<h2>Failures ({len(failing)})</h2><ul class=\"failures\">")
        out.extend(f"<li><span class=\"badge {_verdict_class(v)}\">{_e(v)}</span> <a href=\"#{_anchor(col, rows[case])}\">"
                   f"<code>{_e(case)}</code></a> — {_e(column.label)}</li>" for col, column, case, v in failing)
        out.append("</ul>")
    out.append("<h2>Matrix</h2><table class=\"matrix\"><thead><tr><th>case</th>")
    out.extend(f"<th class=\"impl-head\" data-impl=\"{_e(c.label)}\">{_e(c.label)}</th>" for c in matrix.columns)
    out.append("</tr></thead><tbody>")
    for group, cases in matrix.groups():
        tallies = []
        for column in matrix.columns:
            passed = sum(1 for case in cases if matrix.verdict(column, case) in (PASS, INAPPLICABLE))
            ran = sum(1 for case in cases if matrix.verdict(column, case) != MISSING)
            worst = next((v for v in _SEVERITY if any(matrix.verdict(column, c) == v for c in cases)), MISSING)
            tallies.append(f"<th class=\"tally {_verdict_class(worst)}\">{passed}/{ran}</th>")
        out.append(f"<tr class=\"group\"><th>{_e(group)}</th>{''.join(tallies)}</tr>")
        for case in cases:
            row = rows[case]
            cells = []
            for col, column in enumerate(matrix.columns):
                verdict = matrix.verdict(column, case)
                attrs = f"class=\"cell {_verdict_class(verdict)}\" data-case=\"{_e(case)}\" data-impl=\"{_e(column.label)}\""
                if verdict == MISSING:
                    cells.append(f"<td {attrs} title=\"not run\">{MISSING}</td>")
                else:
                    cells.append(f"<td {attrs}><a href=\"#{_anchor(col, row)}\">{_e(verdict)}</a></td>")
            out.append(f"<tr><td class=\"case\" title=\"{_e(matrix.descriptions.get(case))}\">{_e(case)}</td>"
                       f"{''.join(cells)}</tr>")
    out.append("</tbody></table>")
    for col, column in enumerate(matrix.columns):
        out.append(f"<h2>{_e(column.label)}: cases</h2>")
        # Failures first here too, then the rest in catalogue order.
        ordered = sorted(matrix.cases, key=lambda case: matrix.verdict(column, case) not in _NOT_PASSED)
        for case in ordered:
            run = column.runs.get(case)
            if run is not None:
                out.append(_run_html(col, rows[case], column, case, run))
    out.append("</main></body></html>\n")
    return "".join(out)


def write_html(matrix: Matrix, path: str | os.PathLike[str], title: str = "arcsmm certification") -> None:
    write_text(render_html(matrix, title), path)


__all__ = ["Matrix", "Column", "CertReportError", "build_matrix", "load_reports", "group_of", "run_table",
           "matrix_text", "matrix_json", "render_html", "write_html", "MISSING"]
