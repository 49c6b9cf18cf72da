"""`arcsmm check` as a user runs it: formats, exit codes, options, damaged files, bounded memory.

Everything goes through ``arcsmm.cli.main`` on real MCAP files (golden traces from
``arcsmm.traces`` and traces written here with SyntheticTrace / TraceWriter); one test runs the
installed console command in a subprocess. See docs/check.md.
"""
from __future__ import annotations

import gc
import importlib.resources
import json
import os
import re
import shutil
import struct
import subprocess
import sys
import tracemalloc
from html.parser import HTMLParser
from pathlib import Path
from xml.etree import ElementTree as ET

import jsonschema
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

from arcsmm import cli
from arcsmm.conformance.protocol.codec import frame_annotation
from arcsmm.conformance.trace.synthetic import SyntheticTrace
from arcsmm.conformance.report.checking import MAX_FINDINGS_PER_RULE, check_trace
from arcsmm.conformance.trace.format import TOPIC_FINDING, TraceMetadata
from arcsmm.conformance.trace.reader import open_trace
from arcsmm.conformance.trace.records import ConnectionRecord, FindingRecord, FrameRecord, ProgramEventRecord
from arcsmm.conformance.trace.writer import TraceWriter

GOLDEN = importlib.resources.files("arcsmm.traces")
RULES_MD = Path(__file__).resolve().parents[2] / "docs" / "spec" / "rules.md"
VERDICTS = ["PASS", "NON_STRICT", "FAIL", "INAPPLICABLE", "TRUNCATED", "ERROR"]
START1 = "101,1,0,0,0,0,0,0,0,0"


def spec_rule_ids() -> list[str]:
    """Every rule ID of docs/spec/rules.md's tables, in order (the test's own reading of the spec)."""
    ids = re.findall(r"^\| ([A-Z]{3}-\d{3}) \|", RULES_MD.read_text(encoding="utf-8"), flags=re.M)
    assert len(ids) == len(set(ids)) > 40
    return ids


@pytest.fixture(scope="module")
def golden(tmp_path_factory: pytest.TempPathFactory):
    """Copies of committed golden traces on disk (works from an installed wheel too)."""
    folder = tmp_path_factory.mktemp("golden")

    def get(name: str) -> str:
        target = folder / f"{name}.mcap"
        if not target.exists():
            target.write_bytes(GOLDEN.joinpath(f"{name}.mcap").read_bytes())
        return str(target)

    return get


def check(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = cli.main(["check", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(err: str, *needles: str) -> None:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("arcsmm: error: ") and "Traceback" not in err
    for needle in needles:
        assert needle in lines[0], lines[0]


# ------------------------------------------------------------------------------ the JSON contract
# docs/contracts.md, "--format json report (check, replay and certify share it)", key for key.
_NULLABLE_STR = {"type": ["string", "null"]}
_NULLABLE_INT = {"type": ["integer", "null"]}
FINDING_SCHEMA = {
    "type": "object",
    "required": ["rule", "verdict", "level", "side", "conn", "channel", "sequence", "log_time", "case",
                 "expected", "observed"],
    "additionalProperties": False,
    "properties": {
        "rule": {"type": "string", "pattern": r"^[A-Z]{3}-\d{3}$"},
        "verdict": {"enum": VERDICTS},
        "level": {"enum": ["MUST", "SHOULD"]},
        "side": {"enum": ["robot", "vision", "trace"]},
        "conn": _NULLABLE_INT, "channel": _NULLABLE_STR, "sequence": _NULLABLE_INT, "log_time": _NULLABLE_INT,
        "case": _NULLABLE_STR, "expected": _NULLABLE_STR, "observed": _NULLABLE_STR,
    },
}
RUN_SCHEMA = {
    "type": "object",
    "required": ["name", "description", "verdict", "frames", "truncated", "rules", "rule_results", "findings",
                 "wire"],
    "additionalProperties": False,
    "properties": {
        "name": {"type": "string"}, "description": _NULLABLE_STR, "verdict": {"enum": VERDICTS},
        "frames": {"type": "integer", "minimum": 0}, "truncated": {"type": "boolean"},
        "rules": {"type": "array", "items": {"type": "string"}},
        "rule_results": {"type": "object", "additionalProperties": {"enum": VERDICTS}},
        "findings": {"type": "array", "items": FINDING_SCHEMA},
        "wire": {"type": ["array", "null"]},
    },
}
REPORT_SCHEMA = {
    "type": "object",
    "required": ["tool", "version", "profile", "strict", "command_line", "target", "implementation",
                 "catalogue_version", "runs", "summary"],
    "additionalProperties": False,
    "properties": {
        "tool": {"const": "arcsmm"}, "version": {"type": "string"}, "profile": _NULLABLE_STR,
        "strict": {"type": "boolean"}, "command_line": _NULLABLE_STR, "target": _NULLABLE_STR,
        "implementation": _NULLABLE_STR, "catalogue_version": _NULLABLE_STR,
        "runs": {"type": "array", "items": RUN_SCHEMA},
        "summary": {"type": "object", "required": VERDICTS, "additionalProperties": False,
                    "properties": {v: {"type": "integer", "minimum": 0} for v in VERDICTS}},
    },
}


def validate_report(report: dict) -> None:
    jsonschema.validate(report, REPORT_SCHEMA)
    assert list(report) == REPORT_SCHEMA["required"]          # docs/contracts.md's key order
    ids = spec_rule_ids()
    for run in report["runs"]:
        assert list(run) == RUN_SCHEMA["required"]
        assert set(run["rule_results"]) == set(run["rules"])
        for finding in run["findings"]:
            assert list(finding) == FINDING_SCHEMA["required"]
            assert finding["rule"] in ids
    counts = {v: sum(1 for run in report["runs"] if run["verdict"] == v) for v in VERDICTS}
    assert report["summary"] == counts                          # summary counts runs


def test_json_report_follows_the_contract(capsys, golden, tmp_path: Path) -> None:
    out_file = tmp_path / "r.json"
    code, out, err = check(capsys, golden("SEQ-001_fetch_without_start"), golden("clean_vision_pick"),
                           "--format", "json", "-o", str(out_file))
    assert code == 1 and out == "" and err == ""
    report = json.loads(out_file.read_text(encoding="utf-8"))
    validate_report(report)
    assert report["profile"] == "2.2" and report["strict"] is False
    failing, clean = report["runs"]
    assert failing["name"].endswith("SEQ-001_fetch_without_start.mcap") and failing["verdict"] == "FAIL"
    assert failing["rules"] == spec_rule_ids()                   # every catalogue rule judged per run
    assert [f["rule"] for f in failing["findings"]] == ["SEQ-001"]
    finding = failing["findings"][0]
    assert (finding["side"], finding["channel"], finding["conn"]) == ("robot", "/mm/robot_to_vision", 1)
    assert finding["observed"] == "102,1" and finding["log_time"] > 0
    assert clean["verdict"] == "PASS" and clean["findings"] == [] and clean["frames"] == 20
    assert report["summary"]["FAIL"] == 1 and report["summary"]["PASS"] == 1


def test_text_report_names_runs_rules_and_summary(capsys, golden) -> None:
    code, out, err = check(capsys, golden("FRM-008_spaces"))
    assert code == 0 and err == ""                               # NON_STRICT alone passes
    assert "FRM-008_spaces.mcap: NON_STRICT" in out
    assert re.search(r"^FRM-008\s+no spaces around fields\s+SHOULD\s+both\s+NON_STRICT\s+1$", out, flags=re.M), out
    assert "observed: 101, 1,0,0,0,0,0,0,0,0" in out
    assert out.rstrip().endswith("summary: NON_STRICT 1 (1 run)")


def _child(element: ET.Element, path: str) -> ET.Element:
    """The element at ``path`` under ``element``, which the report must have."""
    found = element.find(path)
    assert found is not None, (element.tag, path)
    return found


def _attr(element: ET.Element, name: str) -> str:
    """An attribute the report must give ``element``."""
    value = element.get(name)
    assert value is not None, (element.tag, name)
    return value


def _text(element: ET.Element) -> str:
    """The text the report must give ``element``."""
    assert element.text is not None, element.tag
    return element.text


def test_junit_has_one_testcase_per_trace_and_rule(capsys, golden, tmp_path: Path) -> None:
    """h2spec's shape: a testcase per (trace, rule) named by the rule's ID and title, with the rule's
    text as its description; a failure says expected / observed; a skip says why."""
    from arcsmm.conformance.check.rules.catalog import RULES

    out_file = tmp_path / "r.xml"
    code, out, _ = check(capsys, golden("STS-001_wrong_success_code"), golden("FRM-008_spaces"),
                         "--format", "junit", "-o", str(out_file))
    assert code == 1 and out == ""
    root = ET.parse(out_file).getroot()
    suites = root.findall("testsuite")
    assert len(suites) == 2 and root.get("tests") == str(2 * len(spec_rule_ids()))
    spec_text = {rule_id: text.removeprefix("*program* — ") for rule_id, text in re.findall(
        r"^\| ([A-Z]{3}-\d{3}) \| (?:MUST|SHOULD) \| \w+ \| (.*) \|$", RULES_MD.read_text(encoding="utf-8"),
        flags=re.M)}
    for suite in suites:
        cases = suite.findall("testcase")
        assert [_attr(c, "name").split(" ", 1)[0] for c in cases] == spec_rule_ids()
        assert all(c.get("classname") == suite.get("name") and _attr(c, "classname").endswith(".mcap") for c in cases)
        for c in cases:
            rule_id, title = _attr(c, "name").split(" ", 1)
            assert title == RULES[rule_id].title and title
            assert _child(c, "properties/property[@name='description']").get("value") == spec_text[rule_id]
        assert suite.get("tests") == str(len(cases))
    sts, frm = suites
    by_id = {_attr(c, "name").split(" ", 1)[0]: c for c in sts.findall("testcase")}
    failed = [rule_id for rule_id, c in by_id.items() if c.find("failure") is not None]
    assert failed == ["STS-001"] and sts.get("failures") == "1"
    failure = _child(by_id["STS-001"], "failure")
    assert failure.get("type") == "FAIL"
    assert re.fullmatch(r"STS-001: expected 101,1102.*; observed 101,1100", _attr(failure, "message"))
    assert "expected: 101,1102" in _text(failure) and "observed: 101,1100" in _text(failure)
    assert re.search(r"\(\+\d+\.\d{3} ms, conn 1, ", _text(failure))          # time from the trace's start
    # NON_STRICT is no failure unless --strict; it keeps its finding as output.
    frm_case = next(c for c in frm.findall("testcase") if _attr(c, "name").startswith("FRM-008 "))
    assert frm.get("failures") == "0" and "NON_STRICT" in _text(_child(frm_case, "system-out"))
    skipped = {rule_id: s for rule_id, c in by_id.items() if (s := c.find("skipped")) is not None}
    assert "STS-007" in skipped and sts.get("skipped") == str(len(skipped))   # no program events
    assert "/arcs/event" in _attr(skipped["STS-007"], "message")              # ... and the reason says so
    assert all(_attr(s, "message").startswith(f"{rule_id} INAPPLICABLE: ") for rule_id, s in skipped.items())
    code, out, _ = check(capsys, golden("FRM-008_spaces"), "--format", "junit", "--strict")
    assert code == 1
    strict_suite = _child(ET.fromstring(out), "testsuite")
    strict_case = next(c for c in strict_suite.findall("testcase") if _attr(c, "name").startswith("FRM-008 "))
    assert _child(strict_case, "failure").get("type") == "NON_STRICT"


# ---------------------------------------------------------------------------------- exit codes
@pytest.mark.parametrize("name, plain, strict", [
    ("clean_viz_path", 0, 0),
    ("SEQ-011_continuation_outside_loop", 1, 1),
    ("SEQ-007_branch_before_index", 0, 1),          # SHOULD: NON_STRICT
    ("TRC-003_truncated", 0, 1),                    # TRUNCATED
])
def test_exit_status_follows_the_run_verdicts(capsys, golden, name: str, plain: int, strict: int) -> None:
    assert check(capsys, golden(name), "--format", "json")[0] == plain
    code, out, _ = check(capsys, golden(name), "--format", "json", "--strict")
    assert code == strict and json.loads(out)["strict"] is True


def test_a_checker_crash_is_an_error_run_with_exit_3(capsys, golden, monkeypatch) -> None:
    from arcsmm.conformance.check.rules import framing as rules_framing

    def broken(*args):
        raise RuntimeError("boom")

    monkeypatch.setattr(rules_framing, "read_frame", broken)
    code, out, err = check(capsys, golden("clean_vision_custom"), "--format", "json")
    assert code == 3 and "Traceback" not in err
    run = json.loads(out)["runs"][0]
    assert run["verdict"] == "ERROR"
    assert run["findings"] and all(f["verdict"] == "ERROR" for f in run["findings"])
    assert "RuntimeError: boom" in run["findings"][0]["observed"]


# ------------------------------------------------------------------------------------ --ignore
def test_ignore_removes_rules_repeatable_and_comma_separated(capsys, golden) -> None:
    code, out, _ = check(capsys, golden("SEQ-001_fetch_without_start"), golden("FRM-008_spaces"),
                         "--format", "json", "--ignore", "seq-001,FRM-008", "--ignore", "TRC-004", "--strict")
    assert code == 0
    report = json.loads(out)
    validate_report(report)
    for run in report["runs"]:
        assert run["verdict"] == "PASS" and run["findings"] == []
        assert not {"SEQ-001", "FRM-008", "TRC-004"} & (set(run["rules"]) | set(run["rule_results"]))
        assert len(run["rules"]) == len(spec_rule_ids()) - 3
    # Ignoring one rule leaves the others' findings.
    code, out, _ = check(capsys, golden("SEQ-001_fetch_without_start"), "--format", "json", "--ignore", "FRM-008")
    assert code == 1 and [f["rule"] for f in json.loads(out)["runs"][0]["findings"]] == ["SEQ-001"]


def test_ignore_of_an_unknown_rule_is_refused(capsys, golden) -> None:
    code, out, err = check(capsys, golden("clean_vision_pick"), "--ignore", "FRM-001,FRM-999")
    assert code == 2 and out == ""
    assert_one_line_error(err, "FRM-999")


# ----------------------------------------------------------------------------------- --profile
def _write_901(path: Path, interface_version: str = "2.2") -> None:
    """One 901 answered as profile 2.2 answers it (9100); profile 1.8 expects 1101."""
    metadata = TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000", clock="simulated",
                             interface_version=interface_version)
    with TraceWriter(path, metadata, annotate=frame_annotation) as w:
        w.connection(1, "open", "127.0.0.1:40001", 1_000)
        w.frame(1, "request", b"901\r", 2_000)
        w.frame(1, "response", b"901,9100,1,1,1\r", 3_000)
        w.connection(1, "close", "127.0.0.1:40001", 4_000)


def test_profile_overrides_the_traces_interface_version(capsys, tmp_path: Path) -> None:
    path = tmp_path / "status.mcap"
    _write_901(path)
    code, out, _ = check(capsys, str(path), "--format", "json")
    assert code == 0 and json.loads(out)["profile"] == "2.2"
    code, out, _ = check(capsys, str(path), "--format", "json", "--profile", "1.8")
    report = json.loads(out)
    assert code == 1 and report["profile"] == "1.8"
    assert [(f["rule"], f["observed"]) for f in report["runs"][0]["findings"]] == [("STS-001", "901,9100,1,1,1")]


def test_unknown_interface_version_is_refused_unless_a_profile_is_given(capsys, tmp_path: Path) -> None:
    path = tmp_path / "future.mcap"
    _write_901(path, interface_version="9.9")
    code, out, err = check(capsys, str(path))
    assert code == 2 and out == ""
    assert_one_line_error(err, "TRC-001", "9.9", "--profile")
    code, out, _ = check(capsys, str(path), "--profile", "2.2", "--format", "json")
    assert code == 0 and json.loads(out)["runs"][0]["verdict"] == "PASS"


def test_unknown_profile_option_is_a_usage_error(capsys, golden) -> None:
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["check", golden("clean_vision_pick"), "--profile", "7.0"])
    assert exit_info.value.code == 2
    assert "Traceback" not in capsys.readouterr().err


# -------------------------------------------------------------------------------------- --jobs
class _RecordingPool:
    """Stands in for ProcessPoolExecutor: records the worker count, runs the work in-process."""
    made: list[int] = []

    def __init__(self, max_workers: int) -> None:
        _RecordingPool.made.append(max_workers)

    def __enter__(self) -> "_RecordingPool":
        return self

    def __exit__(self, *exc: object) -> None:
        return None

    def submit(self, fn, *args):
        from concurrent.futures import Future
        future: Future = Future()
        future.set_result(fn(*args))
        return future


@pytest.mark.parametrize("argv, cpus, traces, workers", [
    ((), 8, 3, [3]),                       # the default is auto: the CPU count, capped by the traces
    (("--jobs", "auto"), 2, 5, [2]),
    (("--jobs", "AUTO"), 2, 5, [2]),
    (("--jobs", "4"), 2, 2, [2]),          # never more workers than traces
    (("--jobs", "auto"), 8, 1, []),        # one trace: no pool at all
    (("--jobs", "1"), 8, 3, []),
])
def test_jobs_auto_is_the_cpu_count_capped_by_the_traces(capsys, golden, monkeypatch, argv, cpus, traces,
                                                         workers) -> None:
    from arcsmm.commands import check as check_command
    monkeypatch.setattr(check_command, "ProcessPoolExecutor", _RecordingPool)
    monkeypatch.setattr(check_command.os, "cpu_count", lambda: cpus)
    _RecordingPool.made = []
    names = ["clean_viz_plan", "SEQ-010_late_notify", "IDX-002_more_than_expected", "clean_vision_pick",
             "TRC-003_truncated"][:traces]
    code, out, _ = check(capsys, *[golden(n) for n in names], "--format", "json", *argv)
    assert _RecordingPool.made == workers
    assert [r["name"] for r in json.loads(out)["runs"]] == [golden(n) for n in names]


@pytest.mark.parametrize("value", ["0", "-1", "many", "2.5", ""])
def test_a_bad_jobs_value_is_one_line_naming_it(capsys, golden, value) -> None:
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["check", golden("clean_viz_plan"), "--jobs", value])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert "--jobs" in err and "or auto" in err and "Traceback" not in err


def test_jobs_2_gives_the_same_report_as_jobs_1(capsys, golden) -> None:
    traces = [golden(n) for n in ("clean_viz_plan", "IDX-002_more_than_expected", "SEQ-010_late_notify",
                                  "TRC-003_truncated", "VAL-005_label_differs_from_model")]
    code1, out1, _ = check(capsys, *traces, "--format", "json", "--jobs", "1")
    code2, out2, _ = check(capsys, *traces, "--format", "json", "--jobs", "2")
    one, two = json.loads(out1), json.loads(out2)
    assert code1 == code2 == 1
    assert [r["name"] for r in two["runs"]] == traces          # in argument order, not completion order
    one.pop("command_line"), two.pop("command_line")
    assert one == two
    assert one["summary"] == {"PASS": 1, "NON_STRICT": 1, "FAIL": 2, "INAPPLICABLE": 0, "TRUNCATED": 1, "ERROR": 0}


# ---------------------------------------------------------------------------------- --annotate
def _records(path: str | Path) -> list[tuple]:
    """What a trace says, without sequence numbers (the annotated copy renumbers them)."""
    out: list[tuple] = []
    for r in open_trace(path).records():
        if isinstance(r, FrameRecord):
            out.append(("frame", r.conn, r.direction, r.data, r.log_time, r.partial, r.cmd, r.status))
        elif isinstance(r, ConnectionRecord):
            out.append(("conn", r.conn, r.event, r.peer, r.log_time))
        elif isinstance(r, ProgramEventRecord):
            out.append(("event", r.conn, r.kind, r.name, json.dumps(r.raw, sort_keys=True), r.log_time))
    return out


def test_annotate_writes_findings_as_foxglove_log_at_the_offending_frames(capsys, golden, tmp_path: Path) -> None:
    source = golden("TRC-005_wrong_annotation")           # its wrong annotation must survive the copy
    out_mcap = tmp_path / "annotated.mcap"
    code, out, _ = check(capsys, source, "--format", "json", "--annotate", str(out_mcap))
    assert code == 1
    findings = json.loads(out)["runs"][0]["findings"]
    assert [f["rule"] for f in findings] == ["TRC-005"]

    # Any MCAP reader: a foxglove.Log on /arcsmm/finding at the frame's log time.
    with open(out_mcap, "rb") as f:
        logs = [(schema.name if schema else None, channel.message_encoding, message.log_time, json.loads(message.data))
                for schema, channel, message in make_reader(f).iter_messages(topics=[TOPIC_FINDING])]
    assert len(logs) == len(findings) == 1
    schema_name, encoding, log_time, body = logs[0]
    assert (schema_name, encoding) == ("foxglove.Log", "json")
    assert log_time == findings[0]["log_time"]
    assert body["timestamp"] == {"sec": log_time // 10**9, "nsec": log_time % 10**9}
    assert body["level"] == 4 and body["name"] == "arcsmm/TRC-005" and body["message"].startswith("TRC-005 FAIL")

    # The project's reader: the finding right after its frame, the original records intact.
    copied = list(open_trace(out_mcap).records())
    index = next(i for i, r in enumerate(copied) if isinstance(r, FindingRecord))
    offending = copied[index - 1]
    assert isinstance(offending, FrameRecord) and offending.log_time == findings[0]["log_time"]
    assert (offending.cmd, offending.status) == (101, 1100)    # the wrong annotation, unchanged
    assert _records(out_mcap) == _records(source)
    assert open_trace(out_mcap).metadata == open_trace(source).metadata

    # Checking the copy reports the same; annotating it again does not pile findings up.
    code, again, _ = check(capsys, str(out_mcap), "--format", "json", "--annotate", str(tmp_path / "twice.mcap"))
    assert code == 1 and json.loads(again)["runs"][0]["findings"] == findings
    twice = [r for r in open_trace(tmp_path / "twice.mcap").records() if isinstance(r, FindingRecord)]
    assert len(twice) == 1


def test_annotate_keeps_program_events_and_attachments(capsys, golden, tmp_path: Path) -> None:
    source = golden("VAL-004_moves_elsewhere")
    out_mcap = tmp_path / "annotated.mcap"
    code, out, _ = check(capsys, source, "--annotate", str(out_mcap), "--format", "json")
    assert code == 1
    finding = json.loads(out)["runs"][0]["findings"][0]
    assert _records(out_mcap) == _records(source)
    logs = [r for r in open_trace(out_mcap).records() if isinstance(r, FindingRecord)]
    assert [(r.name, r.log_time) for r in logs] == [("arcsmm/VAL-004", finding["log_time"])]
    scene_source = golden("STS-004_status_differs_from_model")
    code, _, _ = check(capsys, scene_source, "--annotate", str(tmp_path / "scene.mcap"))
    assert code == 1
    assert [a.data for a in open_trace(tmp_path / "scene.mcap").attachments] == \
        [a.data for a in open_trace(scene_source).attachments]


def test_annotate_in_place_keeps_the_trace(capsys, golden, tmp_path: Path) -> None:
    trace = tmp_path / "inplace.mcap"
    shutil.copyfile(golden("SEQ-001_fetch_without_start"), trace)
    before = _records(trace)
    code, _, _ = check(capsys, str(trace), "--annotate", str(trace))
    assert code == 1
    assert _records(trace) == before
    assert [r.name for r in open_trace(trace).records() if isinstance(r, FindingRecord)] == ["arcsmm/SEQ-001"]
    assert [p.name for p in tmp_path.iterdir()] == ["inplace.mcap"]      # no temporary file left


@pytest.mark.parametrize("option", ["-o", "--html", "--annotate"])
def test_an_output_that_cannot_be_written_is_refused_in_one_line(capsys, golden, tmp_path: Path,
                                                                 option: str) -> None:
    target = tmp_path / "no" / "such" / "dir" / "out"
    code, _, err = check(capsys, golden("clean_vision_pick"), option, str(target))
    assert code == 2
    assert_one_line_error(err, "cannot write", str(target))


def test_annotate_takes_exactly_one_trace(capsys, golden, tmp_path: Path) -> None:
    code, out, err = check(capsys, golden("clean_vision_pick"), golden("clean_viz_plan"),
                           "--annotate", str(tmp_path / "x.mcap"))
    assert code == 2 and out == "" and not (tmp_path / "x.mcap").exists()
    assert_one_line_error(err, "--annotate")


# -------------------------------------------------------------------------------------- --html
class _Text(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.text: list[str] = []

    def handle_data(self, data: str) -> None:
        self.text.append(data)


def test_html_page_names_the_failing_rule(capsys, golden, tmp_path: Path) -> None:
    page = tmp_path / "report.html"
    code, _, _ = check(capsys, golden("IDX-005_exit_zero"), golden("clean_calibration"), "--html", str(page))
    assert code == 1
    parser = _Text()
    parser.feed(page.read_text(encoding="utf-8"))
    text = " ".join(parser.text)
    assert "IDX-005" in text and "FAIL" in text and "203,1,0" in text
    assert "IDX-005_exit_zero.mcap" in text and "clean_calibration.mcap" in text


# --------------------------------------------------------------------------- --list-rules, info
def test_list_rules_lists_every_rule_of_the_spec(capsys) -> None:
    code, out, _ = check(capsys, "--list-rules")
    assert code == 0
    listed = re.findall(r"^\s+([A-Z]{3}-\d{3})\s+(MUST|SHOULD)\s", out, flags=re.M)
    assert [rule_id for rule_id, _ in listed] == spec_rule_ids()
    levels = dict(re.findall(r"^\| ([A-Z]{3}-\d{3}) \| (MUST|SHOULD) \|", RULES_MD.read_text(encoding="utf-8"),
                             flags=re.M))
    assert dict(listed) == levels


def test_catalogue_is_the_spec_table(capsys) -> None:
    """check/rules/catalog.py (what check, reports and --list-rules use) says what rules.md says, rule for rule."""
    from arcsmm.conformance.check.rules.catalog import RULES

    rows = re.findall(r"^\| ([A-Z]{3}-\d{3}) \| (MUST|SHOULD) \| (\w+) \| (.*) \|$",
                      RULES_MD.read_text(encoding="utf-8"), flags=re.M)
    assert [row[0] for row in rows] == list(RULES) == spec_rule_ids()
    for rule_id, level, side, text in rows:
        program = text.startswith("*program* — ")
        text = text.removeprefix("*program* — ")
        rule = RULES[rule_id]
        assert (rule.level, rule.side, rule.program, rule.text) == (level, side, program, text), rule_id
    code, out, _ = check(capsys, "--list-rules")
    assert code == 0
    for rule_id, _, _, text in rows:
        line = next(line for line in out.splitlines() if line.strip().startswith(rule_id + " "))
        assert line.endswith(text.removeprefix("*program* — ")) and ("[program]" in line) == text.startswith("*")


def test_check_without_traces_is_a_usage_error(capsys) -> None:
    code, out, err = check(capsys)
    assert code == 2 and out == ""
    assert_one_line_error(err, "TRACE.mcap")


def test_info_json_has_connections_and_frame_counts(capsys, golden) -> None:
    code = cli.main(["info", golden("clean_connection_per_command"), "--format", "json"])
    out, _ = capsys.readouterr()
    assert code == 0
    info = json.loads(out)
    assert [c["conn"] for c in info["connections"]] == list(range(1, 9))
    assert all(c["end"] == "close" for c in info["connections"])
    assert info["frames"]["request"]["total"] == info["frames"]["response"]["total"] == 8
    assert info["frames"]["request"]["by_command"] == {"101": 1, "102": 3, "201": 1, "205": 2, "202": 1}
    assert info["truncated"] is False and info["metadata"]["interface_version"] == "2.2"


# ------------------------------------------------------------------------------- damaged files
def _records_offsets(data: bytes) -> list[tuple[int, int, int]]:
    """(opcode, offset, length) of every top-level MCAP record."""
    out, pos = [], 8
    while pos + 9 <= len(data) - 8:
        opcode, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        out.append((opcode, pos, length))
        pos += 9 + length
    return out


def _chunked_trace(path: Path) -> None:
    """A clean pick, one chunk per step; the last chunk holds only 901's response (and the close)."""
    with SyntheticTrace(path) as t:
        t.ask(START1)
        t.writer.flush()
        t.fetch_all("102,1")
        t.writer.flush()
        t.request("901")
        t.writer.flush()
        assert t.model is not None   # SyntheticTrace(path): the certification scene's model
        t.response(t.model.handle_frame(b"901\r"))
        t.close()


CHUNK = 0x06


def test_trace_cut_mid_chunk_is_truncated_with_findings_up_to_the_cut(capsys, tmp_path: Path) -> None:
    whole = tmp_path / "whole.mcap"
    _chunked_trace(whole)
    code, out, _ = check(capsys, str(whole), "--format", "json")
    run = json.loads(out)["runs"][0]
    assert code == 0 and run["verdict"] == "PASS" and run["frames"] == 10

    data = whole.read_bytes()
    chunks = [(pos, length) for opcode, pos, length in _records_offsets(data) if opcode == CHUNK]
    assert len(chunks) >= 4
    pos, length = chunks[-1]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:pos + 9 + length // 2])
    code, out, err = check(capsys, str(cut), "--format", "json")
    assert code == 0 and err == ""
    run = json.loads(out)["runs"][0]
    assert run["verdict"] == "TRUNCATED" and run["truncated"] is True
    assert run["frames"] == 9                                   # 901's response was in the lost chunk
    assert run["rule_results"]["TRC-003"] == "TRUNCATED"
    # 901 unanswered at the cut is no FRM-003: end-of-recording conditions are not judged.
    assert run["rule_results"]["FRM-003"] != "FAIL"
    assert [f["rule"] for f in run["findings"]] == ["TRC-003"]
    assert check(capsys, str(cut), "--strict")[0] == 1


def _cut_last_chunk(whole: Path, cut: Path) -> None:
    data = whole.read_bytes()
    pos, length = [(p, n) for opcode, p, n in _records_offsets(data) if opcode == CHUNK][-1]
    cut.write_bytes(data[:pos + 9 + length // 2])


@pytest.mark.parametrize("rule_id, script", [
    ("SEQ-011", lambda t: t.ask("701,0," + ",".join(["0"] * 12))),          # calibState 0: loop unfinished
    ("SEQ-004", lambda t: (t.ask(START1), t.ask("102,1"))),                 # all-sent 0: fetch unfinished
    ("FRM-003", lambda t: (t.ask(START1), t.request("102,1"))),             # the last request unanswered
], ids=["701-loop", "fetch", "unanswered"])
def test_end_of_recording_conditions_are_judged_only_in_a_complete_trace(capsys, tmp_path: Path, rule_id: str,
                                                                          script) -> None:
    whole = tmp_path / "whole.mcap"
    with SyntheticTrace(whole) as t:
        script(t)
        t.writer.flush()
        t.open()                     # a last chunk to cut away, on a connection of its own
        t.ask("901")
    code, out, _ = check(capsys, str(whole), "--format", "json")
    findings = json.loads(out)["runs"][0]["findings"]
    assert [f["rule"] for f in findings] == [rule_id]
    assert "ended" in findings[0]["observed"]
    _cut_last_chunk(whole, tmp_path / "cut.mcap")
    code, out, _ = check(capsys, str(tmp_path / "cut.mcap"), "--format", "json")
    run = json.loads(out)["runs"][0]
    assert code == 0 and run["verdict"] == "TRUNCATED"
    assert [f["rule"] for f in run["findings"]] == ["TRC-003"]


def test_trace_cut_after_a_violation_fails_and_is_truncated(capsys, tmp_path: Path) -> None:
    whole = tmp_path / "whole.mcap"
    with SyntheticTrace(whole) as t:
        t.ask("102,1")                                          # SEQ-001
        t.writer.flush()
        t.ask(START1)
        t.writer.flush()
        t.fetch_all("102,1")
    data = whole.read_bytes()
    pos, length = [(p, n) for opcode, p, n in _records_offsets(data) if opcode == CHUNK][-1]
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[:pos + length])
    code, out, _ = check(capsys, str(cut), "--format", "json")
    run = json.loads(out)["runs"][0]
    assert code == 1 and run["verdict"] == "FAIL" and run["truncated"] is True
    assert sorted(f["rule"] for f in run["findings"]) == ["SEQ-001", "TRC-003"]


def test_trace_without_footer_is_truncated(capsys, golden, tmp_path: Path) -> None:
    data = Path(golden("clean_vision_path")).read_bytes()
    footer_and_magic = 1 + 8 + 20 + 8
    assert data[-footer_and_magic] == 0x02                     # the Footer opcode
    cut = tmp_path / "nofooter.mcap"
    cut.write_bytes(data[:-footer_and_magic])
    code, out, err = check(capsys, str(cut), "--format", "json")
    assert code == 0 and err == ""
    run = json.loads(out)["runs"][0]
    assert run["verdict"] == "TRUNCATED" and run["truncated"] is True
    assert run["frames"] == check_trace(golden("clean_vision_path")).run.frames == 6   # nothing lost
    assert [f["rule"] for f in run["findings"]] == ["TRC-003"]


@pytest.mark.parametrize("content", [b"", b"hello, this is not MCAP\n" * 4, b"\x89MCAP0\r\n" + b"\x01" * 64],
                         ids=["empty", "text", "magic-then-garbage"])
def test_a_file_that_is_not_mcap_is_refused_in_one_line(capsys, tmp_path: Path, content: bytes) -> None:
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    code, out, err = check(capsys, str(path), "--format", "json")
    assert code == 2 and out == ""
    assert_one_line_error(err, "TRC-001", "bad.mcap")


def test_an_mcap_without_trace_metadata_is_refused_in_one_line(capsys, tmp_path: Path) -> None:
    path = tmp_path / "foreign.mcap"
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start()
        schema = writer.register_schema("x", "jsonschema", b"{}")
        channel = writer.register_channel("/foo", "json", schema)
        writer.add_message(channel, log_time=1, data=b"{}", publish_time=1)
        writer.finish()
    code, out, err = check(capsys, str(path))
    assert code == 2 and out == ""
    assert_one_line_error(err, "TRC-001", "arcsmm.trace")


def test_missing_channels_are_a_trc001_fail(capsys, tmp_path: Path) -> None:
    path = tmp_path / "bare.mcap"
    metadata = TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000", clock="simulated")
    with open(path, "wb") as f:
        writer = Writer(f)
        writer.start()
        writer.add_metadata("arcsmm.trace", metadata.to_dict())
        writer.finish()
    code, out, err = check(capsys, str(path), "--format", "json")
    assert code == 1 and err == ""
    run = json.loads(out)["runs"][0]
    assert run["verdict"] == "FAIL" and {f["rule"] for f in run["findings"]} == {"TRC-001"}
    assert sorted(f["channel"] for f in run["findings"]) == ["/mm/connection", "/mm/robot_to_vision",
                                                              "/mm/vision_to_robot"]


@pytest.mark.parametrize("what, words", [("missing", "not found"), ("directory", "a directory with no *.mcap file")])
def test_a_path_that_is_no_trace_is_refused_without_a_rule_id(capsys, tmp_path: Path, what: str, words: str) -> None:
    path = tmp_path / "nothing.mcap" if what == "missing" else tmp_path
    code, out, err = check(capsys, str(path))
    assert code == 2 and out == ""
    assert_one_line_error(err, words, str(path))
    assert "TRC-001" not in err           # no file of the trace's was read: no rule is concerned


def test_a_directory_is_checked_as_its_traces_in_name_order(capsys, tmp_path: Path) -> None:
    import shutil
    golden = sorted(Path(str(p)) for p in GOLDEN.iterdir() if p.name.endswith(".mcap")
                    and p.name.startswith(("FRM-001", "SEQ-001")))[:2]
    assert len(golden) == 2
    for n, source in enumerate(reversed(golden)):
        shutil.copy(source, tmp_path / f"{n}_{source.name}")
    (tmp_path / "notes.txt").write_text("not a trace", encoding="utf-8")
    code, out, err = check(capsys, str(tmp_path), "--format", "json")
    names = [Path(r["name"]).name for r in json.loads(out)["runs"]]
    assert names == sorted(names) and len(names) == 2 and err == ""


@pytest.mark.parametrize("annotate", [False, True], ids=["check", "annotate"])
def test_a_fifo_is_refused_in_one_line_without_blocking(tmp_path: Path, annotate: bool) -> None:
    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    extra = ["--annotate", str(tmp_path / "copy.mcap")] if annotate else []
    # A child with a timeout: opening the FIFO used to block until something wrote to it.
    proc = subprocess.run([sys.executable, "-m", "arcsmm", "check", str(fifo), *extra],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2 and proc.stdout == ""
    assert_one_line_error(proc.stderr, f"{fifo} is a FIFO (named pipe), not a regular file: give an MCAP trace")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pipe.mcap"]


def test_a_device_is_refused_naming_what_it_is(capsys) -> None:
    code, out, err = check(capsys, os.devnull)
    assert code == 2 and out == ""
    assert_one_line_error(err, f"{os.devnull} is a character device, not a regular file: give an MCAP trace")


def _flip_in_file(source: str, target: Path, needle: bytes, at: int = 2) -> Path:
    """A copy of ``source`` with one bit flipped inside ``needle`` (an attachment's data): its CRC no
    longer matches."""
    data = bytearray(Path(source).read_bytes())
    assert data.count(needle) == 1
    data[data.index(needle) + at] ^= 0x01
    target.write_bytes(bytes(data))
    return target


def test_a_damaged_scene_json_is_a_trc001_finding_and_is_not_used(capsys, golden, tmp_path: Path) -> None:
    # The flipped byte is in the scene's description: the damaged document still validates, so only
    # the CRC can tell that the reference model must not use it.
    path = _flip_in_file(golden("STS-004_status_differs_from_model"), tmp_path / "damaged.mcap",
                         b"The certification fixture")
    copy = tmp_path / "annotated.mcap"
    code, out, err = check(capsys, str(path), "--format", "json", "--annotate", str(copy))
    assert code == 1 and err == ""
    (run,) = json.loads(out)["runs"]
    assert [(f["rule"], f["verdict"], f["side"], f["observed"]) for f in run["findings"]] == [
        ("TRC-001", "FAIL", "trace", "attachment scene.json: its data does not match its CRC (damaged); it is not used")]
    assert run["rule_results"]["STS-004"] == "INAPPLICABLE" and run["rule_results"]["VAL-005"] == "INAPPLICABLE"
    # the annotated copy does not pass the damaged scene off as sound under a fresh CRC
    assert [a.name for a in open_trace(copy).attachments] == []
    code, out, _ = check(capsys, str(copy), "--format", "json")
    assert json.loads(out)["runs"][0]["rule_results"]["STS-004"] == "INAPPLICABLE"


def test_a_damaged_program_lua_is_a_trc001_finding_naming_it(capsys, tmp_path: Path) -> None:
    whole = tmp_path / "program.mcap"
    metadata = TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000", clock="simulated")
    with TraceWriter(whole, metadata, annotate=frame_annotation) as w:
        w.attach("program.lua", None, b"local aubo = require('aubo')\nmm_get_status()\n", 500)
        w.connection(1, "open", "127.0.0.1:40001", 1_000)
        w.frame(1, "request", b"901\r", 2_000)
        w.frame(1, "response", b"901,9100,1,1,1\r", 3_000)
        w.connection(1, "close", "127.0.0.1:40001", 4_000)
    code, _, _ = check(capsys, str(whole))
    assert code == 0
    path = _flip_in_file(str(whole), tmp_path / "damaged.mcap", b"mm_get_status")
    code, out, err = check(capsys, str(path), "--format", "json")
    assert code == 1 and err == ""
    (run,) = json.loads(out)["runs"]
    assert run["verdict"] == "FAIL"
    assert [(f["rule"], f["observed"]) for f in run["findings"]] == [
        ("TRC-001", "attachment program.lua: its data does not match its CRC (damaged); it is not used")]


def test_one_refused_trace_does_not_hide_the_others(capsys, golden, tmp_path: Path) -> None:
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not a trace")
    for jobs in ("1", "2"):
        code, out, err = check(capsys, golden("FRM-004_wrong_echo"), str(bad), golden("clean_vision_plan"),
                               "--format", "json", "--jobs", jobs)
        assert code == 2
        assert_one_line_error(err, "bad.mcap")
        report = json.loads(out)
        validate_report(report)
        assert [r["verdict"] for r in report["runs"]] == ["FAIL", "PASS"]


# ----------------------------------------------------------------------------- bounded memory
def _write_repeating_trace(path: Path, cycles: int) -> None:
    """One connection repeating a start-vision / get-vision-data exchange: 4 frames a cycle."""
    metadata = TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000", clock="simulated")
    exchanges = [(b"101,1,0,0,0,0,0,0,0,0\r", b"101,1102\r"),
                 (b"102,1\r", b"102,1100,1,1,0,800.0,-240.0,120.0,180.0,0.0,-45.0,1,0\r")]
    with TraceWriter(path, metadata, annotate=frame_annotation) as w:
        t = 1_700_000_000_000_000_000
        w.connection(1, "open", "127.0.0.1:40001", t)
        for _ in range(cycles):
            for request, response in exchanges:
                w.frame(1, "request", request, t := t + 1000)
                w.frame(1, "response", response, t := t + 1000)
        w.connection(1, "close", "127.0.0.1:40001", t + 1000)


@pytest.mark.timeout(300)  # tracemalloc slows the checker about threefold: ~20 s here, ~80 s on a busy machine
def test_long_trace_is_checked_with_flat_memory(tmp_path: Path) -> None:
    """Peak memory must not grow with the trace (no whole-trace lists): checking 4x the frames
    (8,000 -> 32,000) may cost at most 512 KiB more at its peak, so anything kept per frame from
    about 20 bytes up (a record, a parsed exchange, a copy of the payload, a timestamp in a list)
    fails. Both traces fill at least one whole chunk, the unit the reader holds; the peaks are taken
    in one tracemalloc session after a warm-up, each from the memory in use before its check."""
    sizes = (2_000, 8_000)
    for cycles in (100, *sizes):
        _write_repeating_trace(tmp_path / f"{cycles}.mcap", cycles)
    peaks = {}
    tracemalloc.start()
    try:
        check_trace(tmp_path / "100.mcap")   # first-use allocations (free lists, caches) before measuring
        for cycles in sizes:
            gc.collect()
            tracemalloc.reset_peak()
            before, _ = tracemalloc.get_traced_memory()
            checked = check_trace(tmp_path / f"{cycles}.mcap")
            peaks[cycles] = tracemalloc.get_traced_memory()[1] - before
            assert checked.run.frames == cycles * 4 and checked.run.verdict == "PASS"
    finally:
        tracemalloc.stop()
    small, large = (peaks[c] for c in sizes)
    # ~0.8 MiB at both sizes measured; keeping every record read would cost tens of MiB here.
    assert large - small < 512 * 2**10 and large < 4 * 2**20, \
        f"peak {small / 2**20:.2f} MiB at {sizes[0] * 4} frames, {large / 2**20:.2f} MiB at {sizes[1] * 4}"


def test_findings_per_rule_are_capped(tmp_path: Path) -> None:
    """A trace where every request breaks a rule keeps a bounded report (the rest is counted)."""
    path = tmp_path / "many.mcap"
    with SyntheticTrace(path) as t:
        for _ in range(MAX_FINDINGS_PER_RULE + 30):
            t.ask("102,5", response="102,1002")                # SEQ-001 each time
    run = check_trace(path).run
    seq = [f for f in run.findings if f.rule == "SEQ-001"]
    assert len(seq) == MAX_FINDINGS_PER_RULE + 1
    assert seq[-1].observed == "30 more findings of SEQ-001 not listed"
    assert run.rule_results["SEQ-001"] == "FAIL" and {f.rule for f in run.findings} == {"SEQ-001"}


# ---------------------------------------------------------------------------- the console script
def test_installed_console_command_checks_a_trace(golden, tmp_path: Path) -> None:
    exe = shutil.which("arcsmm", path=os.pathsep.join([str(Path(sys.executable).parent),
                                                       os.environ.get("PATH", "")]))
    assert exe is not None, "the arcsmm console script is not installed"
    trace = golden("IDX-009_project_out_of_range")
    out_file = tmp_path / "report.json"
    proc = subprocess.run([exe, "check", trace, "--format", "json", "-o", str(out_file)],
                          capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert proc.returncode == 1, proc.stderr
    assert proc.stdout == "" and proc.stderr == ""
    report = json.loads(out_file.read_text(encoding="utf-8"))
    validate_report(report)
    assert report["command_line"] == f"arcsmm check {trace} --format json -o {out_file}"
    assert [f["rule"] for f in report["runs"][0]["findings"]] == ["IDX-009"]


def test_list_rules_follows_the_terminal_width() -> None:
    from arcsmm.conformance.check.rules.catalog import RULES, catalogue_text
    for width in (60, 100):
        text = catalogue_text(width)
        assert max(len(line) for line in text.splitlines()) <= width
        assert all(f"  {rule_id}  " in text for rule_id in RULES)
    assert any(len(line) > 100 for line in catalogue_text().splitlines())   # a pipe gets whole lines
