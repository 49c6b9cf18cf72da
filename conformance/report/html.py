"""The ``check --html`` report: each run's conversation as a sequence chart, failures highlighted.

Takes the JSON report dict of docs/contracts.md and the trace paths (for the frames; certify runs carry
their ``wire``) and writes one self-contained HTML file: inline CSS and JS, no network, readable
without JS. It judges nothing itself: verdicts and findings come from the report as given.
"""
from __future__ import annotations

import datetime as _dt
import html
import os
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Iterable, Iterator, Mapping, Sequence

from ..protocol import catalog
from ..protocol.codec import frame_annotation
from ..protocol.status import meaning
from ..trace.format import DIRECTION_TOPIC, TOPIC_CONNECTION
from ..trace.reader import open_trace
from ..trace.records import ConnectionRecord, FrameRecord
from . import static
from .formats import write_text

# A person reads the first rows; a 200,000-frame trace must not become a 100 MB page. Rows past
# the cap are left out unless a finding points at them, and the page says how many were left out.
MAX_ROWS_PER_RUN = 10_000

# Worst first (rules.md run order); a row shows the worst verdict among its findings.
_SEVERITY = ("ERROR", "FAIL", "TRUNCATED", "NON_STRICT", "INAPPLICABLE", "PASS")


@dataclass(frozen=True)
class FrameView:
    channel: str
    sequence: int
    log_time: int
    data: bytes
    cmd: int | None
    status: int | None
    partial: bool = False


@dataclass
class Row:
    """One line of the chart: an exchange (request and its response) or a connection event."""
    index: int                      # exchange number within the run (1-based); 0 for events
    conn: int | None
    request: FrameView | None = None
    response: FrameView | None = None
    event: str | None = None        # open / close / reset for connection rows
    event_time: int | None = None
    event_sequence: int | None = None
    peer: str = ""
    findings: list[Mapping[str, Any]] = field(default_factory=list)

    @property
    def time(self) -> int | None:
        if self.event is not None:
            return self.event_time
        first = self.request or self.response
        return first.log_time if first else None

    @property
    def verdict(self) -> str:
        verdicts = {str(f.get("verdict", "FAIL")) for f in self.findings}
        return next((v for v in _SEVERITY if v in verdicts), "PASS")


# --------------------------------------------------------------------------------- rows
def _rows_from_records(records: Iterable[tuple[str, Any]]) -> Iterator[Row]:
    """Pair frames per connection in file order: a response answers the oldest open request."""
    waiting: dict[int, list[Row]] = {}
    index = 0
    for kind, record in records:
        if kind == "event":
            yield Row(0, record["conn"], event=record["event"], event_time=record["log_time"],
                      event_sequence=record["sequence"], peer=record.get("peer", ""))
            continue
        frame: FrameView = record["frame"]
        conn = record["conn"]
        queue = waiting.setdefault(conn, [])
        if record["direction"] == "request":
            index += 1
            row = Row(index, conn, request=frame)
            queue.append(row)
            yield row
        elif queue:
            queue.pop(0).response = frame
        else:  # a response nobody asked for (FRM-003): a row of its own
            index += 1
            yield Row(index, conn, response=frame)


def _trace_records(path: str) -> Iterator[tuple[str, Any]]:
    trace = open_trace(path)
    for record in trace.records():
        if isinstance(record, FrameRecord):
            frame = FrameView(record.channel, record.sequence, record.log_time, record.data, record.cmd,
                              record.status, record.partial)
            yield "frame", {"conn": record.conn, "direction": record.direction, "frame": frame}
        elif isinstance(record, ConnectionRecord):
            yield "event", {"conn": record.conn, "event": record.event, "log_time": record.log_time,
                            "sequence": record.sequence, "peer": record.peer}


def _wire_records(wire: Sequence[Mapping[str, Any]]) -> Iterator[tuple[str, Any]]:
    """A certify run's ``wire``: numbered per direction as a trace's channels would number them."""
    sequences = {"request": 0, "response": 0}
    for entry in wire:
        direction = "request" if entry.get("dir") == "request" else "response"
        sequences[direction] += 1
        data = str(entry.get("text", "")).encode("ascii", "backslashreplace")
        cmd, status = frame_annotation(data, direction)
        frame = FrameView(DIRECTION_TOPIC[direction], sequences[direction], int(entry.get("log_time") or 0),
                          data, cmd, status, bool(entry.get("partial", False)))
        yield "frame", {"conn": int(entry.get("conn") or 1), "direction": direction, "frame": frame}


def _match_trace(run: Mapping[str, Any], position: int, runs: int, trace_paths: Sequence[str]) -> str | None:
    """The trace behind a run: same path, else same file name, else the same position."""
    name = str(run.get("name", ""))
    for candidate in trace_paths:
        if os.path.normpath(candidate) == os.path.normpath(name):
            return candidate
    for candidate in trace_paths:
        if os.path.basename(candidate) == os.path.basename(name):
            return candidate
    if len(trace_paths) == runs and position < len(trace_paths):
        return trace_paths[position]
    return None


# ----------------------------------------------------------------------------- rendering
def _esc(value: object) -> str:
    return html.escape("" if value is None else str(value), quote=True)


def _wire_text(data: bytes) -> str:
    """Frame bytes for a person: control characters and non-ASCII bytes shown as escapes."""
    out = []
    for byte in data:
        if byte == 0x0D:
            out.append("\\r")
        elif byte == 0x0A:
            out.append("\\n")
        elif 0x20 <= byte < 0x7F:
            out.append(chr(byte))
        else:
            out.append(f"\\x{byte:02x}")
    return "".join(out)


def _command_name(cmd: int | None) -> str:
    if cmd is None:
        return "no command code"
    spec = catalog.COMMANDS.get(cmd)
    return spec.name if spec else "unknown command"


def _utc(ns: int | None) -> str:
    if not ns:
        return ""
    return _dt.datetime.fromtimestamp(ns / 1e9, _dt.timezone.utc).isoformat(timespec="microseconds")


def _finding_text(f: Mapping[str, Any]) -> str:
    parts = [f"{f.get('rule')} {f.get('verdict')}"]
    if f.get("expected") is not None:
        parts.append(f"expected: {f.get('expected')}")
    if f.get("observed") is not None:
        parts.append(f"observed: {f.get('observed')}")
    return " — ".join(parts)


def _finding_html(f: Mapping[str, Any]) -> str:
    verdict = str(f.get("verdict", "FAIL"))
    detail = []
    if f.get("expected") is not None:
        detail.append(f'<span class="exp"><b>expected</b> {_esc(f.get("expected"))}</span>')
    if f.get("observed") is not None:
        detail.append(f'<span class="obs"><b>observed</b> {_esc(f.get("observed"))}</span>')
    where = []
    for key in ("side", "level", "conn", "channel", "sequence"):
        if f.get(key) is not None:
            where.append(f"{key} {f.get(key)}")
    return (f'<li class="finding v-{_esc(verdict)}" data-rule="{_esc(f.get("rule"))}" '
            f'title="{_esc(_finding_text(f))}"><span class="badge v-{_esc(verdict)}">{_esc(verdict)}</span> '
            f'<b class="rule">{_esc(f.get("rule"))}</b> {" ".join(detail)}'
            f'<span class="where">{_esc(", ".join(where))}</span></li>')


def _frame_html(frame: FrameView | None, direction: str) -> str:
    if frame is None:
        missing = "no request" if direction == "request" else "no response"
        return f'<div class="msg {direction} missing">{missing}</div>'
    label = ""
    if direction == "request":
        label = f"{frame.cmd} {_command_name(frame.cmd)}" if frame.cmd is not None else _command_name(None)
    elif frame.status is not None:
        label = f"{frame.status} {meaning(frame.status)}"
    elif frame.cmd == 601:
        label = "notify message"
    partial = ' <span class="partial">partial</span>' if frame.partial else ""
    return (f'<div class="msg {direction}" data-sequence="{frame.sequence}">'
            f'<span class="label">{_esc(label)}</span>{partial}'
            f'<code>{_esc(_wire_text(frame.data))}</code></div>')


def _row_html(row: Row, start: int | None, run_number: int) -> str:
    t = row.time
    rel = f"+{(t - start) / 1e9:.6f} s" if t is not None and start is not None else ""
    rules = " ".join(sorted({str(f.get("rule")) for f in row.findings}))
    verdict = row.verdict
    findings = "".join(_finding_html(f) for f in row.findings)
    tooltip = "\n".join(_finding_text(f) for f in row.findings)
    meta = (f'<div class="meta"><span class="idx">{row.index or ""}</span>'
            f'<span class="conn">conn {_esc(row.conn)}</span>'
            f'<span class="time" title="{_esc(_utc(t))}">{_esc(rel)}</span></div>')
    if row.event is not None:
        return (f'<div class="row event v-{verdict}" data-event="{_esc(row.event)}" data-verdict="{verdict}" '
                f'data-rules="{_esc(rules)}" title="{_esc(tooltip)}">{meta}'
                f'<div class="lanes"><div class="eventline">connection {_esc(row.event)}'
                f'{" from " + _esc(row.peer) if row.peer else ""}</div></div>'
                f'<ul class="findings">{findings}</ul></div>')
    return (f'<div class="row exchange v-{verdict}" id="r{run_number}x{row.index}" data-exchange="{row.index}" '
            f'data-conn="{_esc(row.conn)}" data-verdict="{verdict}" data-rules="{_esc(rules)}" '
            f'title="{_esc(tooltip)}">{meta}'
            f'<div class="lanes">{_frame_html(row.request, "request")}{_frame_html(row.response, "response")}</div>'
            f'<ul class="findings">{findings}</ul></div>')


def _attach_findings(rows: list[Row], findings: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """Put each finding on the row holding its message; return the ones no row holds."""
    by_message: dict[tuple[str, int], Row] = {}
    for row in rows:
        for key in _row_keys(row):
            by_message[key] = row
    unplaced = []
    for finding in findings:
        row = by_message.get((str(finding.get("channel")), finding.get("sequence")))  # type: ignore[arg-type]
        if row is None:
            unplaced.append(finding)
        else:
            row.findings.append(finding)
    return unplaced


def _run_html(run: Mapping[str, Any], number: int, trace: str | None) -> str:
    findings = [f for f in run.get("findings") or [] if isinstance(f, Mapping)]
    rows: list[Row] = []
    source_note = ""
    shown = 0
    left_out = 0
    placed_keys = {(str(f.get("channel")), f.get("sequence")) for f in findings}
    if run.get("wire"):
        records: Iterable[tuple[str, Any]] = _wire_records(run["wire"])
    elif trace is not None:
        records = _trace_records(trace)
        source_note = f"frames from {trace}"
    else:
        records = ()
        source_note = "no trace given for this run: findings only"
    try:
        # A row's response arrives after the row is made; judge a row for the cap once it is
        # settled (answered, or an event), keeping file order with a small window.
        window: deque[Row] = deque()
        for row in _rows_from_records(records):
            window.append(row)
            while window and (window[0].event is not None or window[0].response is not None):
                shown, left_out = _keep(window.popleft(), rows, placed_keys, shown, left_out)
        while window:
            shown, left_out = _keep(window.popleft(), rows, placed_keys, shown, left_out)
    except Exception as exc:  # noqa: BLE001 - an unreadable trace still gets its verdict and findings
        source_note = f"cannot read the frames of {trace}: {exc}"
    unplaced = _attach_findings(rows, findings)
    start = next((r.time for r in rows if r.time is not None), None)
    verdict = str(run.get("verdict", ""))
    results = run.get("rule_results") or {}
    rule_chips = "".join(
        f'<span class="chip v-{_esc(v)}" data-rule="{_esc(rule)}" data-result="{_esc(v)}">{_esc(rule)} '
        f'<small>{_esc(v)}</small></span>' for rule, v in sorted(results.items()))
    exchanges = sum(1 for r in rows if r.event is None)
    failing = sum(1 for r in rows if r.event is None and r.verdict not in ("PASS", "INAPPLICABLE"))
    facts = [f"{run.get('frames', '?')} frames", f"{exchanges} exchanges shown", f"{failing} with findings"]
    if run.get("truncated"):
        facts.append("truncated recording")
    if source_note:
        facts.append(source_note)
    if left_out:
        facts.append(f"{left_out} passing exchanges past the first {MAX_ROWS_PER_RUN} left out")
    description = f'<p class="desc">{_esc(run.get("description"))}</p>' if run.get("description") else ""
    general = ""
    if unplaced:
        general = ('<div class="general"><h3>Findings not tied to one message</h3><ul class="findings">'
                   + "".join(_finding_html(f) for f in unplaced) + "</ul></div>")
    body = "".join(_row_html(r, start, number) for r in rows) or '<p class="empty">no frames</p>'
    return (f'<section class="run v-{_esc(verdict)}" id="run{number}" data-run="{_esc(run.get("name"))}" '
            f'data-verdict="{_esc(verdict)}">'
            f'<header><h2><span class="badge v-{_esc(verdict)}">{_esc(verdict)}</span> {_esc(run.get("name"))}</h2>'
            f'{description}<p class="facts">{_esc(" · ".join(facts))}</p>'
            f'<div class="rules">{rule_chips}</div></header>{general}'
            f'<div class="chart"><div class="lanehead"><span></span><span class="lanetitles"><span>Robot (client)</span>'
            f'<span>Vision system (server)</span></span><span>Findings</span></div>{body}</div></section>')


def _keep(row: Row, rows: list[Row], placed: set[tuple[str, Any]], shown: int, left_out: int) -> tuple[int, int]:
    """Append ``row`` unless it is past the cap and no finding points at it; (shown, left_out)."""
    if row.event is None:
        shown += 1
    if shown > MAX_ROWS_PER_RUN and not _row_keys(row) & placed:
        return shown, left_out + (row.event is None)  # connection events past the cap go quietly
    rows.append(row)
    return shown, left_out


def _row_keys(row: Row) -> set[tuple[str, Any]]:
    keys = {(f.channel, f.sequence) for f in (row.request, row.response) if f is not None}
    if row.event_sequence is not None:
        keys.add((TOPIC_CONNECTION, row.event_sequence))
    return keys


def render_html(report: Mapping[str, Any], trace_paths: Sequence[str]) -> str:
    """The whole page as a string."""
    runs = [r for r in report.get("runs") or [] if isinstance(r, Mapping)]
    summary = report.get("summary") or {}
    counts = " ".join(f'<span class="chip v-{_esc(k)}">{_esc(k)} {_esc(v)}</span>' for k, v in summary.items())
    nav = "".join(f'<li><a href="#run{i}" class="v-{_esc(r.get("verdict"))}">{_esc(r.get("verdict"))} '
                  f'{_esc(r.get("name"))}</a></li>' for i, r in enumerate(runs, start=1))
    facts = [f"{report.get('tool', 'arcsmm')} {report.get('version', '')}", f"profile {report.get('profile')}"]
    if report.get("strict"):
        facts.append("strict")
    for key in ("target", "implementation"):
        if report.get(key):
            facts.append(f"{key} {report.get(key)}")
    sections = "".join(_run_html(r, i, _match_trace(r, i - 1, len(runs), trace_paths))
                       for i, r in enumerate(runs, start=1))
    command = _esc(report.get("command_line") or "")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>arcsmm report: {len(runs)} run(s)</title>
<style>{static.text('report.css')}</style></head>
<body data-js="off">
<header class="top"><h1>arcsmm conformance report</h1>
<p class="facts">{_esc(" · ".join(facts))}</p><p class="cmd"><code>{command}</code></p>
<div class="summary">{counts}</div>
<label class="toggle"><input type="checkbox" id="only-failing"> show only exchanges with findings</label>
<p id="js-summary"></p>
<ul class="nav">{nav}</ul><ol id="failing-nav"></ol></header>
<main>{sections}</main>
<script>{static.text('report.js')}</script>
</body></html>
"""


def write_html(report: Mapping[str, Any], trace_paths: Sequence[str], path: str | os.PathLike[str]) -> None:
    """Write the report page to ``path`` (UTF-8, atomically)."""
    write_text(render_html(report, list(trace_paths)), path)
