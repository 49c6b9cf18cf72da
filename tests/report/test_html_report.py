"""The `check --html` report: rendered from a JSON report and its traces, checked in headless Chromium.

The browser test loads the page from a file, lets its script run, and reads the DOM back: every
exchange is there, the failing ones are highlighted with their rule IDs. Skips only without Chromium.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from html.parser import HTMLParser
from importlib import resources
from pathlib import Path

import pytest

from arcsmm.conformance.report.html import render_html, write_html
from arcsmm.conformance.trace.format import TraceMetadata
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
    assert re.search(r'id="js-summary"[^>]*>10 exchanges, 5 with findings<', dom)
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
