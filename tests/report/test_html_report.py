"""The `check --html` report: rendered from a JSON report and its traces, checked in headless Chromium.

The browser tests load the page from a file, let its script run, and read the DOM back: every
exchange is there, the failing ones are highlighted with their rule IDs; a real `arcsmm run` of the
vision_pick example shows its picks on the robot lane, a program-side finding sits on the event it
names, and the table of runs sorts when its headers are clicked. Skip only without Chromium.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from html.parser import HTMLParser
from importlib import resources
from pathlib import Path

import pytest

from arcsmm.cli import main
from arcsmm.conformance.check.rules.catalog import RULES
from arcsmm.conformance.report.html import render_html, write_html
from arcsmm.conformance.trace.format import TraceMetadata
from arcsmm.conformance.trace.reader import open_trace
from arcsmm.conformance.trace.records import FrameRecord, ProgramEventRecord
from arcsmm.conformance.trace.writer import TraceWriter

T0 = 1_700_000_000_000_000_000
REQ = "/mm/robot_to_vision"
RSP = "/mm/vision_to_robot"


def _trace(path: Path, conversation: list[tuple[int, bytes, bytes | None]]) -> None:
    """Write (conn, request, response) exchanges with open/close events around each connection."""
    with TraceWriter(path, TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000")) as w:
        t = T0
        opened: set[int] = set()
        for conn, request, response in conversation:
            if conn not in opened:
                w.connection(conn, "open", f"127.0.0.1:{40000 + conn}", t)
                opened.add(conn)
            t += 1_000_000
            w.frame(conn, "request", request, t)
            if response is not None:
                t += 1_000_000
                w.frame(conn, "response", response, t)
        for conn in sorted(opened):
            t += 1_000_000
            w.connection(conn, "close", f"127.0.0.1:{40000 + conn}", t)


def _finding(rule: str, verdict: str, channel: str | None, sequence: int | None, conn: int | None = 1,
             expected: str = "something else", observed: str = "this") -> dict:
    return {"rule": rule, "verdict": verdict, "level": "MUST" if verdict == "FAIL" else "SHOULD",
            "side": "robot", "conn": conn, "channel": channel, "sequence": sequence,
            "log_time": T0, "case": None, "expected": expected, "observed": observed}


@pytest.fixture
def report(tmp_path: Path) -> tuple[dict, list[str], dict]:
    good, bad = tmp_path / "good.mcap", tmp_path / "bad.mcap"
    _trace(good, [(1, b"901\r", b"901,9100,1,1,1\r"),
                  (1, b"101,1,0,0,0,0,0,0,0,0\r", b"101,1102\r"),
                  (1, b"102,1\r", b"102,1100,1,0,0,\r")])
    _trace(bad, [(1, b"102,1\r", b"102,1020\r"),                 # request 1: SEQ-001
                 (2, b"901\r", b"901,9100,1,1,1\r"),
                 (1, b"101,1,0,0,0,0,0,0,0,0\r", b"103,1102\r"),  # response 2: FRM-004
                 (2, b"101, 1,0,0,0,0,0,0,0,0\r", b"101,1102\r"),  # request 4: FRM-008 (SHOULD)
                 (1, b"102,1\r", None)])                          # unanswered: FRM-003 on request 5
    report = {
        "tool": "arcsmm", "version": "0.1.0", "profile": "2.2", "strict": False,
        "command_line": "arcsmm check good.mcap bad.mcap --html r.html",
        "target": None, "implementation": None, "catalogue_version": None,
        "runs": [
            {"name": str(good), "description": None, "verdict": "PASS", "frames": 6, "truncated": False,
             "rules": ["FRM-001", "SEQ-001"], "rule_results": {"FRM-001": "PASS", "SEQ-001": "PASS"},
             "findings": [], "wire": None},
            {"name": "bad.mcap", "description": None, "verdict": "FAIL", "frames": 9, "truncated": False,
             "rules": ["FRM-003", "FRM-004", "FRM-008", "SEQ-001", "TRC-004"],
             "rule_results": {"FRM-003": "FAIL", "FRM-004": "FAIL", "FRM-008": "NON_STRICT",
                              "SEQ-001": "FAIL", "TRC-004": "FAIL"},
             "findings": [
                 _finding("SEQ-001", "FAIL", REQ, 1, expected="a 101 for project 1 first", observed="102,1"),
                 _finding("FRM-004", "FAIL", RSP, 3, expected="echo 101", observed="103"),
                 _finding("FRM-008", "NON_STRICT", REQ, 4, conn=2),
                 _finding("FRM-003", "FAIL", REQ, 5, expected="a response", observed="none before close"),
                 _finding("TRC-004", "FAIL", None, None, conn=None, expected="<b>times</b> in order"),
             ], "wire": None},
            {"name": "CRT-VIS-001", "description": "start and fetch", "verdict": "FAIL", "frames": 4,
             "truncated": False, "rules": ["STS-001"], "rule_results": {"STS-001": "FAIL"},
             "findings": [_finding("STS-001", "FAIL", RSP, 2, expected="1100", observed="1002")],
             "wire": [{"dir": "request", "conn": 1, "text": "101,1,0,0,0,0,0,0,0,0\r", "log_time": T0},
                      {"dir": "response", "conn": 1, "text": "101,1102\r", "log_time": T0 + 10},
                      {"dir": "request", "conn": 1, "text": "102,1\r", "log_time": T0 + 20},
                      {"dir": "response", "conn": 1, "text": "102,1002\r", "log_time": T0 + 30}]},
        ],
        "summary": {"PASS": 1, "NON_STRICT": 0, "FAIL": 2, "INAPPLICABLE": 0, "TRUNCATED": 0, "ERROR": 0},
    }
    # What a reader of the page must find: exchanges per run, and the failing ones with their rules.
    expected = {
        str(good): {"exchanges": 3, "failing": {}},
        "bad.mcap": {"exchanges": 5, "failing": {1: ("FAIL", "SEQ-001"), 3: ("FAIL", "FRM-004"),
                                                 4: ("NON_STRICT", "FRM-008"), 5: ("FAIL", "FRM-003")}},
        "CRT-VIS-001": {"exchanges": 2, "failing": {2: ("FAIL", "STS-001")}},
    }
    return report, [str(good), str(bad)], expected


class _Rows(HTMLParser):
    """Collects the chart rows and a few page markers from (dumped) HTML."""

    def __init__(self) -> None:
        super().__init__()
        self.run: str | None = None
        self.rows: dict[str, list[dict[str, str]]] = {}
        self.body: dict[str, str] = {}
        self.failing_links: list[str] = []
        self.external: list[str] = []

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if tag == "body":
            self.body = a
        if tag == "section" and "data-run" in a:
            self.run = a["data-run"]
            self.rows[self.run] = []
        if "data-exchange" in a and self.run is not None:
            self.rows[self.run].append(a)
        if tag == "a" and "failing-link" in a.get("class", ""):
            self.failing_links.append(a.get("data-target", ""))
        for key in ("src", "href"):
            if a.get(key, "").startswith(("http:", "https:", "//")):
                self.external.append(a[key])
        if tag == "link":
            self.external.append(str(a))


def _check_rows(parsed: _Rows, expected: dict) -> None:
    assert set(parsed.rows) == set(expected)
    for run, want in expected.items():
        rows = parsed.rows[run]
        assert [int(r["data-exchange"]) for r in rows] == list(range(1, want["exchanges"] + 1)), run
        for row in rows:
            index = int(row["data-exchange"])
            if index in want["failing"]:
                verdict, rule = want["failing"][index]
                assert row["data-verdict"] == verdict, (run, index)
                assert row["data-rules"].split() == [rule], (run, index)
                assert f"v-{verdict}" in row["class"]
            else:
                assert row["data-verdict"] == "PASS" and row["data-rules"] == "", (run, index)


def test_page_holds_every_exchange_and_marks_the_failing_ones(report, tmp_path: Path) -> None:
    data, traces, expected = report
    page = render_html(data, traces)
    parsed = _Rows()
    parsed.feed(page)
    _check_rows(parsed, expected)
    assert parsed.external == []  # self-contained: no stylesheet, script or image from anywhere
    assert "<script src" not in page
    # Command names from the catalogue, status meanings from status.py, expected/observed inline.
    assert "start Mech-Vision project" in page and "Mech-Vision project started" in page
    assert "a 101 for project 1 first" in page and "none before close" in page
    assert "&lt;b&gt;times&lt;/b&gt; in order" in page  # report text is escaped, never markup
    assert "Findings not tied to one message" in page
    assert "no response" in page  # the unanswered request


def test_the_page_inlines_its_stylesheet_and_script_from_package_data(report) -> None:
    data, traces, _ = report
    page = render_html(data, traces)
    static = resources.files("arcsmm.conformance.report.static")
    for name, tag in (("report.css", "style"), ("report.js", "script")):
        text = static.joinpath(name).read_text("utf-8")
        assert len(text) > 200 and f"<{tag}>{text}</{tag}>" in page, name


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _browser(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    exe = _chromium()
    assert exe is not None
    profile = tmp_path / "chromium-profile"
    profile.mkdir(exist_ok=True)
    return subprocess.run(
        [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--no-first-run",
         "--disable-component-update", "--disable-sync", "--disable-dev-shm-usage",
         f"--user-data-dir={profile}", *args],
        capture_output=True, text=True, timeout=90)


@pytest.mark.slow
@pytest.mark.skipif(_chromium() is None, reason="Chromium is not installed (Debian package `chromium`)")
def test_report_in_headless_chromium_shows_every_exchange_and_highlights_failures(report, tmp_path: Path) -> None:
    data, traces, expected = report
    page = tmp_path / "report.html"
    write_html(data, traces, str(page))
    proc = _browser(tmp_path, "--dump-dom", page.as_uri())
    assert proc.returncode == 0, proc.stderr[-2000:]
    dom = proc.stdout
    parsed = _Rows()
    parsed.feed(dom)
    # The script ran in the browser: it marked the page and listed the failing exchanges.
    assert parsed.body.get("data-js") == "ready", proc.stderr[-2000:]
    assert parsed.body.get("data-failing") == "5"
    assert sorted(parsed.failing_links) == sorted(
        f"{run}#{i}" for run, want in expected.items() for i in want["failing"])
    assert re.search(r'id="js-summary"[^>]*>10 exchanges, 0 program events, 5 with findings<', dom)
    _check_rows(parsed, expected)

    shot = tmp_path / "report.png"
    proc = _browser(tmp_path, f"--screenshot={shot}", "--window-size=1400,1400", page.as_uri())
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and shot.stat().st_size > 10_000


def test_rows_past_the_cap_are_left_out_unless_a_finding_points_at_them(tmp_path: Path, monkeypatch) -> None:
    from arcsmm.conformance.report import html as html_report
    monkeypatch.setattr(html_report, "MAX_ROWS_PER_RUN", 3)
    path = tmp_path / "long.mcap"
    _trace(path, [(1, b"901\r", b"901,9100,1,1,1\r")] * 8)
    data = {"runs": [{"name": "long.mcap", "verdict": "FAIL", "frames": 16, "rule_results": {},
                      "findings": [_finding("FRM-004", "FAIL", RSP, 7)]}], "summary": {}}
    parsed = _Rows()
    parsed.feed(render_html(data, [str(path)]))
    assert [int(r["data-exchange"]) for r in parsed.rows["long.mcap"]] == [1, 2, 3, 7]
    assert "4 passing exchanges past the first 3 left out" in render_html(data, [str(path)])


# ------------------------------------------------------------------------- the robot lane
EXAMPLES = Path(str(resources.files("arcsmm.generator.examples")))
GOLDEN = resources.files("arcsmm.traces")


class _Page(_Rows):
    """Besides the exchange rows: every chart row of every run in page order (attributes, and the
    text of its robot-lane cell), each run's facts line, rule chips, links, and the table of runs."""

    def __init__(self) -> None:
        super().__init__()
        self.all_rows: dict[str, list[dict[str, str]]] = {}
        self.facts: dict[str, str] = {}
        self.chips: dict[str, dict[str, dict[str, str]]] = {}
        self.links: list[dict[str, str]] = []
        self.table: list[dict[str, str]] = []
        self.sorted_heads: dict[str, str] = {}
        self._depth = 0
        self._row: dict[str, str] | None = None
        self._row_depth = 0
        self._prog_depth = 0
        self._in_facts = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        super().handle_starttag(tag, attrs)
        a = {k: v or "" for k, v in attrs}
        classes = a.get("class", "").split()
        if tag == "section" and "data-run" in a:
            self.all_rows[a["data-run"]] = []
            self.chips[a["data-run"]] = {}
            self.facts[a["data-run"]] = ""
        if tag == "div":
            self._depth += 1
            if "row" in classes and self.run is not None:
                self._row = {**a, "lane": ""}
                self._row_depth = self._depth
                self.all_rows[self.run].append(self._row)
            elif "prog" in classes and self._row is not None:
                self._prog_depth = self._depth
        if tag == "p" and "facts" in classes and self.run is not None:
            self._in_facts = True
        if tag == "span" and "chip" in classes and "data-rule" in a and self.run is not None:
            self.chips[self.run][a["data-rule"]] = a
        if tag == "a":
            self.links.append(a)
        if tag == "tr" and "data-run" in a:
            self.table.append(a)
        if tag == "th" and "data-key" in a:
            self.sorted_heads[a["data-key"]] = a.get("aria-sort", "")

    def handle_endtag(self, tag: str) -> None:
        if tag == "div":
            if self._depth == self._prog_depth:
                self._prog_depth = 0
            if self._depth == self._row_depth:
                self._row, self._row_depth = None, 0
            self._depth -= 1
        if tag == "p":
            self._in_facts = False

    def handle_data(self, data: str) -> None:
        if self._row is not None and self._prog_depth:
            self._row["lane"] += data
        if self._in_facts and self.run is not None:
            self.facts[self.run] += data


@pytest.fixture(scope="module")
def pick_corpus(tmp_path_factory) -> dict:
    """`arcsmm run` of the vision_pick example, then `arcsmm check --html` over it and two golden
    traces with program-side findings (STS-008 on /arcs/event #3, VAL-004 on /arcs/event #4)."""
    folder = tmp_path_factory.mktemp("corpus")
    pick = folder / "vision_pick.mcap"
    assert main(["run", str(EXAMPLES / "vision_pick.yaml"), "--trace", str(pick)]) == 0
    traces = [str(pick)]
    for name in ("STS-008_read_after_failed_fetch", "VAL-004_moves_elsewhere"):
        target = folder / f"{name}.mcap"
        target.write_bytes(GOLDEN.joinpath(f"{name}.mcap").read_bytes())
        traces.append(str(target))
    page = folder / "report.html"
    assert main(["check", *traces, "--html", str(page)]) == 1      # two of the three fail
    records = [list(open_trace(t).records()) for t in traces]
    events = [sum(isinstance(r, ProgramEventRecord) for r in rs) for rs in records]
    requests = sum(isinstance(r, FrameRecord) and r.direction == "request" for rs in records for r in rs)
    return {"pick": str(pick), "sts": traces[1], "val": traces[2], "page": page, "pick_events": events[0],
            "events": sum(events), "exchanges": requests}


def _assert_robot_lane(parsed: _Page, corpus: dict) -> None:
    rows = parsed.all_rows[corpus["pick"]]
    program = [r for r in rows if r.get("data-program")]
    # The 7 picks of the example: each a point read, a log line, a move down and the gripper on.
    reads = [r for r in program if r["data-name"] == "mm_get_pos"]
    assert [r["lane"].split("(")[1].split(")")[0] for r in reads] == [str(i) for i in range(1, 8)]
    assert [r["lane"] for r in program if ": picking " in r["lane"]] == [
        f"log pick_parts: picking {i}/7: {'label 2' if i == 7 else 'part #1'}" for i in range(1, 8)]
    assert sum(1 for r in program if r["data-kind"] == "io" and "(0, true)" in r["lane"]) == 7
    assert any(r["data-kind"] == "motion" and r["lane"] == "motion moveLine [0.65, -0.2, 0.39, 3.1416, 0, 0]"
               for r in program)
    # Between the fetch (exchange 5, 102) and the connection's close, in time order beside the frames.
    order = [r.get("data-exchange") or r.get("data-event") or "p" for r in rows]
    fetch, close = order.index("5"), order.index("close")
    assert all(fetch < rows.index(r) < close for r in reads)
    times = [int(r["data-time"]) for r in rows]
    assert times == sorted(times) and times[close] - times[fetch] > 38_000_000_000
    assert f"{corpus['pick_events']} program events shown" in parsed.facts[corpus["pick"]]
    assert "0 with findings" in parsed.facts[corpus["pick"]]
    # Program-side findings sit on the event that caused them (VAL-004: the wrong moveLine, not the
    # gripper switching on after it); the header counts them; links lead there.
    for trace, rule, sequence in ((corpus["sts"], "STS-008", "3"), (corpus["val"], "VAL-004", "3")):
        (row,) = [r for r in parsed.all_rows[trace] if r.get("data-program") == sequence]
        assert row["data-verdict"] == "FAIL" and row["data-rules"] == rule, row
        if rule == "VAL-004":
            assert row["data-kind"] == "motion" and row["data-name"] == "moveLine", row
        assert "1 with findings" in parsed.facts[trace]
        table_link = [a for a in parsed.links if a.get("data-rule") == rule and "chip" in a.get("class", "")]
        assert [a["href"] for a in table_link] == [f"#{row['id']}"]
        assert parsed.chips[trace][rule]["title"].endswith(RULES[rule].text)   # the catalogue's text
        assert parsed.chips[trace][rule]["title"].startswith(f"{rule} {RULES[rule].title} (")   # and title
    assert all(chip.get("title") for chips in parsed.chips.values() for chip in chips.values())


def test_the_robot_lane_shows_the_program_events_and_program_findings(pick_corpus) -> None:
    parsed = _Page()
    parsed.feed(pick_corpus["page"].read_text(encoding="utf-8"))
    _assert_robot_lane(parsed, pick_corpus)
    assert [t["data-run"] for t in parsed.table] == [pick_corpus[k] for k in ("pick", "sts", "val")]
    assert all(v == "none" for v in parsed.sorted_heads.values()) and len(parsed.sorted_heads) == 5


# Appended to a copy of the page: clicks the table's headers as a reader would, after the page's script.
_CLICKS = """<script>
function click(key){document.querySelector('th[data-key="'+key+'"] button').click();}
function order(){return Array.prototype.map.call(document.querySelectorAll('#runs-table tbody tr'),
  function(r){return r.getAttribute('data-run');}).join('|');}
click('frames');document.body.setAttribute('data-frames-up',order());
click('frames');document.body.setAttribute('data-frames-down',order());
click('span');document.body.setAttribute('data-span-up',order());
click('verdict');
</script></body>"""


@pytest.mark.slow
@pytest.mark.skipif(_chromium() is None, reason="Chromium is not installed (Debian package `chromium`)")
def test_vision_pick_report_in_headless_chromium_shows_the_picks_and_the_table_sorts(pick_corpus, tmp_path) -> None:
    page = tmp_path / "clicked.html"
    page.write_text(pick_corpus["page"].read_text(encoding="utf-8").replace("</body>", _CLICKS), encoding="utf-8")
    proc = _browser(tmp_path, "--dump-dom", page.as_uri())
    assert proc.returncode == 0, proc.stderr[-2000:]
    parsed = _Page()
    parsed.feed(proc.stdout)
    assert parsed.body.get("data-js") == "ready", proc.stderr[-2000:]
    _assert_robot_lane(parsed, pick_corpus)
    # The script linked both program findings from the header and counted every row kind.
    sts_row = next(r for r in parsed.all_rows[pick_corpus["sts"]] if r.get("data-program") == "3")
    failing = {a["data-target"]: a["href"] for a in parsed.links if "failing-link" in a.get("class", "")}
    assert failing == {f"{pick_corpus['sts']}#p3": f"#{sts_row['id']}", f"{pick_corpus['val']}#p3": "#r3p3"}
    assert parsed.body.get("data-failing") == "2"
    summary = f"{pick_corpus['exchanges']} exchanges, {pick_corpus['events']} program events, 2 with findings"
    assert re.search(f'id="js-summary"[^>]*>{summary}<', proc.stdout)
    # Sorted by frames (10, 4, 8 in run order), by span, then by verdict (worst first, ties kept).
    pick, sts, val = (pick_corpus[k] for k in ("pick", "sts", "val"))
    assert parsed.body["data-frames-up"] == f"{sts}|{val}|{pick}"
    assert parsed.body["data-frames-down"] == f"{pick}|{val}|{sts}"
    assert parsed.body["data-span-up"] == f"{sts}|{val}|{pick}"
    assert [t["data-run"] for t in parsed.table] == [sts, val, pick]
    assert parsed.sorted_heads["verdict"] == "ascending" and parsed.sorted_heads["frames"] == "none"


def test_program_events_past_the_cap_are_left_out_unless_a_finding_points_at_them(tmp_path, monkeypatch) -> None:
    from arcsmm.conformance.report import html as html_report
    monkeypatch.setattr(html_report, "MAX_ROWS_PER_RUN", 3)
    path = tmp_path / "log.mcap"
    with TraceWriter(path, TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000")) as w:
        for i in range(1, 9):
            w.program_event({"conn": None, "kind": "log", "name": "textmsg", "args": [f"line {i}"]}, T0 + i)
    finding = _finding("STS-007", "FAIL", "/arcs/event", 7)
    data = {"runs": [{"name": "log.mcap", "verdict": "FAIL", "frames": 0, "rule_results": {"STS-007": "FAIL"},
                      "findings": [finding]}], "summary": {}}
    parsed = _Page()
    parsed.feed(render_html(data, [str(path)]))
    rows = parsed.all_rows["log.mcap"]
    assert [r["data-program"] for r in rows] == ["1", "2", "3", "7"]
    assert [r["lane"] for r in rows] == ["log line 1", "log line 2", "log line 3", "log line 7"]
    assert rows[3]["data-rules"] == "STS-007"
    assert "4 program events past the first 3 left out" in parsed.facts["log.mcap"]
    assert "1 with findings" in parsed.facts["log.mcap"]


def test_wire_view_writes_frames_as_findings_do_with_the_terminator(tmp_path: Path) -> None:
    # protocol.framing.show_frame: printable ASCII as is, every other byte \xNN, the \r shown
    path = tmp_path / "bytes.mcap"
    _trace(path, [(1, b"901\t\xe9\r", b"901,9100,1,1,1\r")])
    data = {"runs": [{"name": "bytes.mcap", "verdict": "PASS", "frames": 2, "rule_results": {},
                      "findings": []}], "summary": {}}
    page = render_html(data, [str(path)])
    assert "<code>901\\x09\\xe9\\r</code>" in page
    assert "<code>901,9100,1,1,1\\r</code>" in page


def test_the_field_a_finding_names_is_highlighted_in_its_frame(tmp_path: Path) -> None:
    # FRM-002 names field 8 of the 102 reply (the 4th pose value, "x"): that field, and no other
    # field nor the request, is marked in the page.
    path, page = tmp_path / "bad_field.mcap", tmp_path / "bad_field.html"
    _trace(path, [(1, b"101,1,0,0,0,0,0,0,0,0\r", b"101,1102\r"),
                  (2, b"102,1\r", b"102,1100,1,1,0,1.0,2.0,3.0,x,5.0,6.0,1,0\r")])
    assert main(["check", str(path), "--html", str(page), "-o", str(tmp_path / "r.json")]) == 1
    text = page.read_text(encoding="utf-8")
    assert re.findall(r'<mark class="offending" title="field (\d+)">([^<]*)</mark>', text) == [("8", "x")]
    assert "<code>102,1100,1,1,0,1.0,2.0,3.0,<mark" in text


_MEASURE = """<script>
window.addEventListener('load', function () {
  var chart = document.querySelector('.chart, table.matrix');
  document.body.setAttribute('data-overflow', document.documentElement.scrollWidth > window.innerWidth + 1 ? 'yes' : 'no');
  document.body.setAttribute('data-chart-top', chart ? Math.round(chart.getBoundingClientRect().top) : -1);
  var first = document.querySelector('main h2');
  document.body.setAttribute('data-first-heading', first ? first.textContent : '');
});
</script></body>"""


@pytest.mark.slow
@pytest.mark.skipif(_chromium() is None, reason="Chromium is not installed (Debian package `chromium`)")
@pytest.mark.parametrize("width", [1400, 800])
def test_both_reports_fit_the_window_and_point_at_the_cause_at_each_width(tmp_path: Path, width: int) -> None:
    """Screenshots of the check and certify reports at 1400x1000 and 800x1000: nothing runs off
    the right edge, the check's chart starts above the fold (its fifty rule badges fold into one
    line), and the certify report begins with its failures."""
    from arcsmm.cli import main
    golden = resources.files("arcsmm.traces")
    traces = [str(golden.joinpath(n)) for n in ("VAL-004_moves_elsewhere.mcap", "SEQ-001_fetch_without_start.mcap")]
    check_page, cert_page = tmp_path / "check.html", tmp_path / "cert.html"
    assert main(["check", *traces, "--html", str(check_page), "-o", str(tmp_path / "r.json")]) == 1
    library = tmp_path / "waits_for_cr.lua"
    from arcsmm.conformance.arcs.api import library_source
    library.write_text(library_source().replace('  socketReadString(READ_VARIABLE, SOCKET_NAME, "", "", false)',
                                                '  socketReadString(READ_VARIABLE, SOCKET_NAME, "", FRAME_END, false)'),
                       encoding="utf-8")
    assert main(["certify", "--library", str(library), "--cases", "robot/mm_start_vision/pose-type-0",
                 "--controller", "strict", "--html", str(cert_page), "-o", str(tmp_path / "c.json")]) == 1
    for page, kind in ((check_page, "check"), (cert_page, "cert")):
        measured = tmp_path / f"{kind}-measured.html"
        measured.write_text(page.read_text(encoding="utf-8").replace("</body>", _MEASURE), encoding="utf-8")
        proc = _browser(tmp_path, "--dump-dom", f"--window-size={width},1000", measured.as_uri())
        assert proc.returncode == 0, proc.stderr[-2000:]
        body_tag = re.search(r"<body[^>]*>", proc.stdout)
        assert body_tag is not None, proc.stdout[-2000:]
        body = body_tag.group(0)
        assert 'data-overflow="no"' in body, (kind, width, body)
        chart_top = re.search(r'data-chart-top="(-?\d+)"', body)
        assert chart_top is not None, (kind, width, body)
        top = int(chart_top.group(1))
        assert 0 < top < 1000, (kind, width, top)
        if kind == "cert":
            assert 'data-first-heading="Failures (1)"' in body
            assert "this controller drops the suffix" in proc.stdout
        else:
            assert "x off by +5.000 mm" in proc.stdout and "details class=\"rules\"" in proc.stdout
        shot = tmp_path / f"{kind}-{width}.png"
        proc = _browser(tmp_path, f"--screenshot={shot}", f"--window-size={width},1000", page.as_uri())
        assert proc.returncode == 0 and shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
