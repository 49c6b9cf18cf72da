"""The ``check --html`` report: each run's conversation as a sequence chart, failures highlighted.

Takes the JSON report dict of docs/contracts.md (what ``--format json`` prints) and the trace paths
(for the frames and the robot program's events; certify runs carry their ``wire``) and writes one
self-contained HTML file: CSS and JS from ``report/static/`` inlined, no network, readable without
JS. Several runs open with a table of runs. It judges nothing itself: verdicts and findings come
from the report as given; rule titles from the rule catalogue.
"""
from __future__ import annotations

import datetime as _dt
import html
import os
import re
from collections import deque
from dataclasses import dataclass, field
from typing import Any, Iterable, Iterator, Mapping, Sequence

from ..protocol import catalog
from ..protocol.codec import frame_annotation
from ..protocol.framing import show_frame
from ..protocol.status import meaning
from ..trace.format import DIRECTION_TOPIC, TOPIC_CONNECTION, TOPIC_PROGRAM_EVENT
from ..trace.reader import open_trace
from ..trace.records import ConnectionRecord, FrameRecord, ProgramEventRecord
from . import static
from .formats import rule_description, write_text
from .program_text import describe

# A person reads the first rows; a 200,000-frame trace must not become a 100 MB page. Rows past
# the cap are left out unless a finding points at them, and the page says how many were left out.
# Exchanges and program events are capped separately (each kind keeps its first rows).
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
    """One line of the chart: an exchange (request and its response), a connection event or a
    program event."""
    index: int                      # exchange number within the run (1-based); 0 for events
    conn: int | None
    request: FrameView | None = None
    response: FrameView | None = None
    event: str | None = None        # open / close / reset for connection rows
    event_time: int | None = None
    event_sequence: int | None = None
    peer: str = ""
    program: ProgramEventRecord | None = None
    findings: list[Mapping[str, Any]] = field(default_factory=list)

    @property
    def kind(self) -> str:
        if self.program is not None:
            return "program"
        return "event" if self.event is not None else "exchange"

    @property
    def settled(self) -> bool:
        """Nothing more will be added to it (an exchange waits for its response)."""
        return self.kind != "exchange" or self.response is not None

    @property
    def time(self) -> int | None:
        if self.program is not None:
            return self.program.log_time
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
        if kind == "program":
            yield Row(0, record.conn, program=record)
            continue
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
    """Frames, connection events and program events in file order (causal order); other topics
    (findings written back, Foxglove viewing channels) are not drawn."""
    trace = open_trace(path)
    for record in trace.records():
        if isinstance(record, ProgramEventRecord):
            yield "program", record
        elif isinstance(record, FrameRecord):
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


def _command_name(cmd: int | None) -> str:
    if cmd is None:
        return "no command code"
    spec = catalog.COMMANDS.get(cmd)
    return spec.name if spec else "unknown command"


def _utc(ns: int | None) -> str:
    if not ns:
        return ""
    return _dt.datetime.fromtimestamp(ns / 1e9, _dt.timezone.utc).isoformat(timespec="microseconds")


def _duration(ns: int | None) -> str:
    if ns is None:
        return ""
    if ns >= 1_000_000_000:
        return f"{ns / 1e9:.3f} s"
    if ns >= 1_000_000:
        return f"{ns / 1e6:.3f} ms"
    return f"{ns / 1e3:.3f} µs"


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
            f'<b class="rule" title="{_esc(rule_description(f.get("rule")))}">{_esc(f.get("rule"))}</b> {" ".join(detail)}'
            f'<span class="where">{_esc(", ".join(where))}</span></li>')


# Where a finding names the field it is about: FRM-002's "field N ..." (expected) or a codec
# error's "(field N)" (observed). Positions count from 0, the command code.
_NAMED_FIELD = re.compile(r"^field (\d+)\b|\(field (\d+)\)")


def _offending_fields(frame: FrameView, findings: Sequence[Mapping[str, Any]]) -> set[int]:
    """The positions of ``frame``'s fields its findings name."""
    positions = set()
    for f in findings:
        if (f.get("channel"), f.get("sequence")) != (frame.channel, frame.sequence):
            continue
        for text in (f.get("expected"), f.get("observed")):
            for match in _NAMED_FIELD.finditer(text or ""):
                positions.add(int(match.group(1) or match.group(2)))
    return positions


def _frame_code(frame: FrameView, marked: set[int]) -> str:
    """The frame as findings show it, each field a finding names in a <mark>."""
    shown = show_frame(frame.data, terminator=True)
    if not marked:
        return f"<code>{_esc(shown)}</code>"
    fields = shown.split(",")
    return "<code>" + ",".join(f'<mark class="offending" title="field {i}">{_esc(text)}</mark>' if i in marked
                               else _esc(text) for i, text in enumerate(fields)) + "</code>"


def _frame_html(frame: FrameView | None, direction: str, findings: Sequence[Mapping[str, Any]] = ()) -> str:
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
            f'{_frame_code(frame, _offending_fields(frame, findings))}</div>')



def _program_html(program: ProgramEventRecord) -> str:
    """The robot lane's cell: the event's kind and its line (full values in the tooltip)."""
    text = describe(program.kind, program.name, program.args, program.result)
    extra = ""
    if program.kind == "call" and program.g_mm_status is not None:
        extra += (f' <span class="status" title="{_esc(meaning(program.g_mm_status))}">'
                  f'g_mm_status {_esc(program.g_mm_status)}</span>')
    if program.error:
        extra += f' <span class="error">{_esc(program.error)} failure</span>'
    return (f'<div class="prog k-{_esc(program.kind)}" title="{_esc(text.full)}"><span class="kind">'
            f'{_esc(program.kind)}</span> <code>{_esc(text.summary)}</code>{extra}</div>')


def _row_id(row: Row, run_number: int) -> str:
    """The row's anchor: x + exchange number, p + /arcs/event sequence, c + /mm/connection sequence."""
    if row.program is not None:
        return f"r{run_number}p{row.program.sequence}"
    if row.event is not None:
        return f"r{run_number}c{row.event_sequence}"
    return f"r{run_number}x{row.index}"


def _row_html(row: Row, start: int | None, run_number: int, program_lane: bool) -> str:
    t = row.time
    since = t - start if t is not None and start is not None else None
    rel = f"+{since / 1e9:.6f} s" if since is not None else ""
    rules = " ".join(sorted({str(f.get("rule")) for f in row.findings}))
    verdict = row.verdict
    findings = "".join(_finding_html(f) for f in row.findings)
    tooltip = "\n".join(_finding_text(f) for f in row.findings)
    conn = f"conn {row.conn}" if row.conn is not None else "no conn"
    meta = (f'<div class="meta"><span class="idx">{row.index or ""}</span>'
            f'<span class="conn">{_esc(conn)}</span>'
            f'<span class="time" title="{_esc(_utc(t))}">{_esc(rel)}</span></div>')
    common = (f'id="{_row_id(row, run_number)}" data-conn="{_esc(row.conn)}" data-verdict="{verdict}" '
              f'data-rules="{_esc(rules)}" data-time="{"" if since is None else since}" title="{_esc(tooltip)}"')
    prog = '<div class="prog"></div>' if program_lane else ""
    tail = f'<ul class="findings">{findings}</ul></div>'
    if row.program is not None:
        p = row.program
        return (f'<div class="row program k-{_esc(p.kind)} v-{verdict}" data-program="{p.sequence}" '
                f'data-kind="{_esc(p.kind)}" data-name="{_esc(p.name)}" {common}>{meta}'
                f'{_program_html(p)}<div class="lanes"></div>{tail}')
    if row.event is not None:
        return (f'<div class="row event v-{verdict}" data-event="{_esc(row.event)}" '
                f'data-connection-sequence="{_esc(row.event_sequence)}" {common}>{meta}{prog}'
                f'<div class="lanes"><div class="eventline">connection {_esc(row.event)}'
                f'{" from " + _esc(row.peer) if row.peer else ""}</div></div>{tail}')
    return (f'<div class="row exchange v-{verdict}" data-exchange="{row.index}" {common}>{meta}{prog}'
            f'<div class="lanes">{_frame_html(row.request, "request", row.findings)}'
            f'{_frame_html(row.response, "response", row.findings)}</div>'
            f'{tail}')


def _attach_findings(rows: list[Row], findings: Sequence[Mapping[str, Any]]) -> list[Mapping[str, Any]]:
    """Put each finding on the row holding its message; return the ones no row holds."""
    by_message: dict[tuple[str, Any], Row] = {}
    for row in rows:
        for key in _row_keys(row):
            by_message[key] = row
    unplaced: list[Mapping[str, Any]] = []
    for finding in findings:
        holder = by_message.get((str(finding.get("channel")), finding.get("sequence")))
        if holder is None:
            unplaced.append(finding)
        else:
            holder.findings.append(finding)
    return unplaced


@dataclass
class RunSummary:
    """One line of the table of runs: what the run's section found, for sorting and linking."""
    number: int
    name: str
    verdict: str
    failing: list[tuple[str, str, str]]      # (rule, its result, the anchor of its first finding)
    frames: Any
    span: int | None                        # ns from the earliest to the latest record drawn or passed


@dataclass
class _Cap:
    """Keeps the first MAX_ROWS_PER_RUN exchanges and program events (and any row a finding names)."""
    placed: set[tuple[str, Any]]
    shown: dict[str, int] = field(default_factory=lambda: {"exchange": 0, "program": 0})
    left_out: dict[str, int] = field(default_factory=lambda: {"exchange": 0, "program": 0})

    def keep(self, row: Row, rows: list[Row]) -> None:
        kind = row.kind
        if kind in self.shown:
            self.shown[kind] += 1
        counted = "exchange" if kind == "event" else kind   # connection events follow their exchanges
        if self.shown[counted] > MAX_ROWS_PER_RUN and not _row_keys(row) & self.placed:
            if kind in self.left_out:
                self.left_out[kind] += 1                    # connection events past the cap go quietly
            return
        rows.append(row)


def _row_times(row: Row) -> list[int]:
    return [t for t in (row.time, row.response.log_time if row.response else None) if t is not None]


def _run_html(run: Mapping[str, Any], number: int, trace: str | None) -> tuple[str, RunSummary]:
    findings = [f for f in run.get("findings") or [] if isinstance(f, Mapping)]
    rows: list[Row] = []
    source_note = ""
    cap = _Cap({(str(f.get("channel")), f.get("sequence")) for f in findings})
    first_time: int | None = None
    earliest: int | None = None
    latest: int | None = None
    if run.get("wire"):
        records: Iterable[tuple[str, Any]] = _wire_records(run["wire"])
    elif trace is not None:
        records = _trace_records(trace)
        source_note = f"frames and program events from {trace}"
    else:
        records = ()
        source_note = "no trace given for this run: findings only"

    def settle(row: Row) -> None:
        nonlocal first_time, earliest, latest
        times = _row_times(row)
        if times:
            first_time = times[0] if first_time is None else first_time
            earliest = min(times) if earliest is None else min(earliest, *times)
            latest = max(times) if latest is None else max(latest, *times)
        cap.keep(row, rows)

    try:
        # A row's response arrives after the row is made; judge a row for the cap once it is
        # settled (answered, or an event), keeping file order with a small window.
        window: deque[Row] = deque()
        for row in _rows_from_records(records):
            window.append(row)
            while window and window[0].settled:
                settle(window.popleft())
        while window:
            settle(window.popleft())
    except Exception as exc:  # noqa: BLE001 - an unreadable trace still gets its verdict and findings
        source_note = f"cannot read the frames of {trace}: {exc}"
    unplaced = _attach_findings(rows, findings)
    verdict = str(run.get("verdict", ""))
    results = run.get("rule_results") or {}
    def chip(rule: str, v: str) -> str:
        return (f'<span class="chip v-{_esc(v)}" data-rule="{_esc(rule)}" data-result="{_esc(v)}" '
                f'title="{_esc(rule_description(rule))}">{_esc(rule)} <small>{_esc(v)}</small></span>')

    # Fifty chips would push the chart below the fold: one summary line (the rules that did not
    # pass named in it), the whole set one click away.
    tally: dict[str, int] = {}
    for v in results.values():
        tally[str(v)] = tally.get(str(v), 0) + 1
    not_passed = "".join(chip(rule, v) for rule, v in sorted(results.items())
                         if v not in ("PASS", "INAPPLICABLE"))
    counts_line = " · ".join(f"{n} {v}" for v, n in sorted(tally.items(), key=lambda kv: -kv[1]))
    rule_chips = (f'<details class="rules"><summary>{len(results)} rules: {_esc(counts_line)} {not_passed}'
                  f'</summary>{"".join(chip(rule, v) for rule, v in sorted(results.items()))}</details>')
    exchanges = sum(1 for r in rows if r.kind == "exchange")
    programs = sum(1 for r in rows if r.kind == "program")
    with_findings = sum(1 for r in rows if r.verdict not in ("PASS", "INAPPLICABLE"))
    facts = [f"{run.get('frames', '?')} frames", f"{exchanges} exchanges shown"]
    if programs:
        facts.append(f"{programs} program events shown")
    facts.append(f"{with_findings} with findings")
    if unplaced:
        facts.append(f"{len(unplaced)} not tied to one message")
    if run.get("truncated"):
        facts.append("truncated recording")
    if source_note:
        facts.append(source_note)
    if cap.left_out["exchange"]:
        facts.append(f"{cap.left_out['exchange']} passing exchanges past the first {MAX_ROWS_PER_RUN} left out")
    if cap.left_out["program"]:
        facts.append(f"{cap.left_out['program']} program events past the first {MAX_ROWS_PER_RUN} left out")
    description = f'<p class="desc">{_esc(run.get("description"))}</p>' if run.get("description") else ""
    general = ""
    if unplaced:
        general = (f'<div class="general" id="run{number}general"><h3>Findings not tied to one message</h3>'
                   f'<ul class="findings">{"".join(_finding_html(f) for f in unplaced)}</ul></div>')
    program_lane = programs > 0
    body = "".join(_row_html(r, first_time, number, program_lane) for r in rows) or '<p class="empty">no frames</p>'
    lane_title = '<span>Robot program (/arcs/event)</span>' if program_lane else ""
    section = (f'<section class="run v-{_esc(verdict)}{" has-program" if program_lane else ""}" id="run{number}" '
               f'data-run="{_esc(run.get("name"))}" data-verdict="{_esc(verdict)}">'
               f'<header><h2><span class="badge v-{_esc(verdict)}">{_esc(verdict)}</span> {_esc(run.get("name"))}</h2>'
               f'{description}<p class="facts">{_esc(" · ".join(facts))}</p>'
               f'{rule_chips}</header>{general}'
               f'<div class="chart"><div class="lanehead"><span></span>{lane_title}<span class="lanetitles">'
               f'<span>Robot (client)</span><span>Vision system (server)</span></span><span>Findings</span></div>'
               f'{body}</div></section>')
    anchors: dict[str, str] = {}
    for row in rows:
        for f in row.findings:
            anchors.setdefault(str(f.get("rule")), _row_id(row, number))
    for f in unplaced:
        anchors.setdefault(str(f.get("rule")), f"run{number}general")
    failing = [(rule, str(v), anchors.get(rule, f"run{number}")) for rule, v in sorted(results.items())
               if v not in ("PASS", "INAPPLICABLE")]
    span = latest - earliest if earliest is not None and latest is not None else None
    return section, RunSummary(number, str(run.get("name", "")), verdict, failing, run.get("frames"), span)


def _row_keys(row: Row) -> set[tuple[str, Any]]:
    keys = {(f.channel, f.sequence) for f in (row.request, row.response) if f is not None}
    if row.event_sequence is not None:
        keys.add((TOPIC_CONNECTION, row.event_sequence))
    if row.program is not None:
        keys.add((TOPIC_PROGRAM_EVENT, row.program.sequence))
    return keys


def _runs_table(summaries: Sequence[RunSummary]) -> str:
    """The corpus view: one row per run, sortable by the page's script (run order without it)."""
    columns = (("trace", "text"), ("verdict", "number"), ("failing rules", "number"), ("frames", "number"),
               ("span", "number"))
    head = "".join(f'<th data-key="{_esc(label)}" data-type="{kind}" aria-sort="none">'
                   f'<button type="button">{_esc(label)}</button></th>' for label, kind in columns)
    body = []
    for s in summaries:
        rank = _SEVERITY.index(s.verdict) if s.verdict in _SEVERITY else len(_SEVERITY)
        rules = " ".join(f'<a class="chip v-{_esc(v)}" href="#{_esc(anchor)}" data-rule="{_esc(rule)}" '
                         f'title="{_esc(rule_description(rule))}">{_esc(rule)}</a>' for rule, v, anchor in s.failing)
        frames = s.frames if isinstance(s.frames, int) else -1
        body.append(
            f'<tr data-run="{_esc(s.name)}" data-verdict="{_esc(s.verdict)}">'
            f'<td data-sort="{_esc(s.name)}"><a href="#run{s.number}">{_esc(s.name)}</a></td>'
            f'<td data-sort="{rank}"><span class="badge v-{_esc(s.verdict)}">{_esc(s.verdict)}</span></td>'
            f'<td data-sort="{len(s.failing)}">{rules}</td>'
            f'<td class="num" data-sort="{frames}">{_esc(s.frames)}</td>'
            f'<td class="num" data-sort="{-1 if s.span is None else s.span}">{_esc(_duration(s.span))}</td></tr>')
    return (f'<table class="runs sortable" id="runs-table"><thead><tr>{head}</tr></thead>'
            f'<tbody>{"".join(body)}</tbody></table>')


def _command_html(command: str) -> str:
    """The command line; a long one (a corpus of traces) folded to its start."""
    if len(command) <= 160:
        return f'<p class="cmd"><code>{_esc(command)}</code></p>'
    return (f'<details class="cmd"><summary><code>{_esc(command[:120])}…</code> ({len(command)} characters)'
            f'</summary><code>{_esc(command)}</code></details>')


def render_html(report: Mapping[str, Any], trace_paths: Sequence[str]) -> str:
    """The whole page as a string."""
    runs = [r for r in report.get("runs") or [] if isinstance(r, Mapping)]
    summary = report.get("summary") or {}
    counts = " ".join(f'<span class="chip v-{_esc(k)}">{_esc(k)} {_esc(v)}</span>' for k, v in summary.items())
    facts = [f"{report.get('tool', 'arcsmm')} {report.get('version', '')}", f"profile {report.get('profile')}"]
    if report.get("strict"):
        facts.append("strict")
    for key in ("target", "implementation"):
        if report.get(key):
            facts.append(f"{key} {report.get(key)}")
    rendered = [_run_html(r, i, _match_trace(r, i - 1, len(runs), trace_paths)) for i, r in enumerate(runs, start=1)]
    sections = "".join(section for section, _ in rendered)
    if len(runs) > 1:
        overview = _runs_table([s for _, s in rendered])
    else:
        overview = '<ul class="nav">' + "".join(
            f'<li><a href="#run{i}" class="v-{_esc(r.get("verdict"))}">{_esc(r.get("verdict"))} '
            f'{_esc(r.get("name"))}</a></li>' for i, r in enumerate(runs, start=1)) + "</ul>"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>arcsmm report: {len(runs)} run(s)</title>
<style>{static.text('report.css')}</style></head>
<body data-js="off">
<header class="top"><h1>arcsmm conformance report</h1>
<p class="facts">{_esc(" · ".join(facts))}</p>{_command_html(str(report.get("command_line") or ""))}
<div class="summary">{counts}</div>
{overview}
<label class="toggle"><input type="checkbox" id="only-failing"> show only rows with findings</label>
<p id="js-summary"></p>
<ol id="failing-nav"></ol></header>
<main>{sections}</main>
<script>{static.text('report.js')}</script>
</body></html>
"""


def write_html(report: Mapping[str, Any], trace_paths: Sequence[str], path: str | os.PathLike[str]) -> None:
    """Write the report page to ``path`` (UTF-8, atomically)."""
    write_text(render_html(report, list(trace_paths)), path)
