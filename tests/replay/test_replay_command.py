"""`arcsmm replay TRACE --against H:P` as a command: real `arcsmm replay` and `arcsmm serve` processes,
a trace recorded over loopback, the report formats, the new trace, and every refusal in one line."""
from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from arcsmm.conformance.trace.reader import open_trace

from arcsmm.conformance.trace.records import FrameRecord

from ..support.replay_traces import LONG_LIVED, PER_COMMAND, record

REPORT_KEYS = ["tool", "version", "profile", "strict", "command_line", "target", "implementation",
               "catalogue_version", "runs", "summary"]
RUN_KEYS = ["name", "description", "verdict", "frames", "truncated", "rules", "rule_results", "findings", "wire"]
FINDING_KEYS = ["rule", "verdict", "level", "side", "conn", "channel", "sequence", "log_time", "case",
                "expected", "observed"]
REQUESTS = len(LONG_LIVED) + len(PER_COMMAND)


def arcsmm(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "arcsmm", *args], capture_output=True, text=True, timeout=timeout)


class Server:
    """`arcsmm serve --port 0` as a process."""

    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "arcsmm", "serve", "--port", "0", *args],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert self.proc.stdout is not None  # stdout=PIPE above
        line = self.proc.stdout.readline()
        assert line.startswith("listening on 127.0.0.1:"), line
        self.address = line.split()[-1]

    def stop(self) -> None:
        self.proc.terminate()
        self.proc.communicate(timeout=10)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """A conversation with the certification scene (3 connections), with a 0.6 s pause before the
    fourth request."""
    return record(tmp_path_factory.mktemp("replay_cmd") / "field.mcap", pause_before={3: 0.6})


@pytest.fixture(scope="module")
def certification():
    server = Server("--scene", "certification")
    yield server.address
    server.stop()


@pytest.fixture(scope="module")
def demo():
    server = Server("--scene", "demo")
    yield server.address
    server.stop()


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def one_error_line(proc: subprocess.CompletedProcess) -> str:
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("arcsmm: error: "), proc.stderr
    assert "Traceback" not in proc.stderr
    return lines[0]


# ------------------------------------------------------------------------------- replays
def test_the_same_scene_passes_with_a_text_report(recorded, certification):
    proc = arcsmm("replay", str(recorded), "--against", certification, "--fast")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.startswith(f"{recorded}: PASS")
    text = " ".join(proc.stdout.split())          # the text report wraps long descriptions
    assert f"against {certification}: {REQUESTS} request(s) over 3 connection(s), fast, exact" in text
    assert "summary: PASS 1 (1 run)" in text
    assert proc.stderr == ""       # no --trace: nothing written, nothing said


def test_json_report_to_a_file_and_the_new_trace(recorded, certification, tmp_path):
    out, new = tmp_path / "report.json", tmp_path / "new.mcap"
    proc = arcsmm("replay", str(recorded), "--against", certification, "--fast", "--tolerance", "0.01",
                  "--format", "json", "-o", str(out), "--trace", str(new))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == ""
    assert proc.stderr.strip() == f"arcsmm: new conversation written to {new}"
    data = json.loads(out.read_text())
    assert list(data) == REPORT_KEYS
    assert data["tool"] == "arcsmm" and data["profile"] == "2.2" and data["strict"] is False
    assert data["command_line"].startswith(f"arcsmm replay {recorded} --against {certification}")
    assert data["target"] == certification
    assert data["summary"] == {"PASS": 1, "NON_STRICT": 0, "FAIL": 0, "INAPPLICABLE": 0, "TRUNCATED": 0, "ERROR": 0}
    (run,) = data["runs"]
    assert list(run) == RUN_KEYS
    assert run["name"] == str(recorded) and run["verdict"] == "PASS" and run["findings"] == []
    assert "tolerance 0.01" in run["description"] and run["frames"] == 2 * REQUESTS
    for rule in ("STS-004", "VAL-005", "IDX-002", "IDX-003", "FRM-004"):
        assert run["rule_results"][rule] == "PASS" and rule in run["rules"]

    info = arcsmm("info", str(new), "--format", "json")
    assert info.returncode == 0, info.stderr
    summary = json.loads(info.stdout)
    assert summary["metadata"]["source"] == "replay" and summary["metadata"]["vision_endpoint"] == certification
    assert len(summary["connections"]) == 3 and summary["truncated"] is False
    sent = [r.data for r in open_trace(new).records() if isinstance(r, FrameRecord) and r.direction == "request"]
    assert sent == LONG_LIVED + PER_COMMAND


def test_another_scene_fails_naming_the_rules(recorded, demo, tmp_path):
    out = tmp_path / "r.json"
    text = arcsmm("replay", str(recorded), "--against", demo, "--fast")
    assert text.returncode == 1, text.stderr
    assert f"{recorded}: FAIL" in text.stdout and "STS-004 FAIL [vision]" in text.stdout
    proc = arcsmm("replay", str(recorded), "--against", demo, "--fast", "--format", "json", "-o", str(out))
    assert proc.returncode == 1
    (run,) = json.loads(out.read_text())["runs"]
    assert run["verdict"] == "FAIL" and run["rule_results"]["STS-004"] == "FAIL"
    findings = run["findings"]
    assert findings and all(list(f) == FINDING_KEYS and f["side"] == "vision" for f in findings)
    # demo has no recipe 2 for project 1: the 103 of the recording (1107) now fails
    first_sts = next(f for f in findings if f["rule"] == "STS-004")
    assert first_sts["channel"] == "/mm/vision_to_robot" and first_sts["expected"].startswith("status ")


def test_recorded_timing_keeps_the_pauses_and_fast_does_not(recorded, certification, tmp_path):
    gaps, texts = [], []
    for extra in ([], ["--fast"]):
        new = tmp_path / f"new{len(gaps)}.mcap"
        proc = arcsmm("replay", str(recorded), "--against", certification, "--trace", str(new), *extra)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        texts.append(" ".join(proc.stdout.split()))
        sent = [r for r in open_trace(new).records() if isinstance(r, FrameRecord)]
        # the recording paused 0.6 s between the third answer and the fourth request
        third_answer, fourth_request = sent[5], sent[6]
        assert (third_answer.direction, fourth_request.data) == ("response", LONG_LIVED[3])
        gaps.append((fourth_request.log_time - third_answer.log_time) / 1e9)
    assert "recorded timing, exact" in texts[0] and "fast, exact" in texts[1]
    recorded_timing, fast = gaps
    assert 0.55 <= recorded_timing < 3 and fast < 0.3, gaps


# ------------------------------------------------------------------------------ refusals
def test_an_unreachable_target_is_one_line_exit_2_and_no_trace(recorded, tmp_path):
    port = free_port()
    new = tmp_path / "new.mcap"
    proc = arcsmm("replay", str(recorded), "--against", f"127.0.0.1:{port}", "--fast", "--trace", str(new))
    assert proc.returncode == 2
    line = one_error_line(proc)
    assert f"cannot connect to 127.0.0.1:{port}" in line
    assert proc.stdout == ""
    assert list(tmp_path.iterdir()) == []          # neither the trace nor a temporary file left behind


def test_serve_on_a_port_in_use_is_one_line_exit_2(recorded):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = arcsmm("replay", str(recorded), "--serve", f"127.0.0.1:{port}")
    assert proc.returncode == 2 and proc.stdout == ""
    assert one_error_line(proc) == f"arcsmm: error: cannot listen on 127.0.0.1:{port}: Address already in use"


def test_serve_with_an_unwritable_trace_never_says_it_is_ready(recorded, tmp_path):
    proc = arcsmm("replay", str(recorded), "--serve", "127.0.0.1:0", "--trace", str(tmp_path / "no" / "t.mcap"))
    assert proc.returncode == 2 and proc.stdout == ""           # no `listening on` line
    assert one_error_line(proc).startswith(f"arcsmm: error: cannot write trace {tmp_path / 'no' / 't.mcap'}")


@pytest.mark.parametrize("content", [b"not an mcap file\n", b""])
def test_an_input_that_is_no_trace_is_refused(tmp_path, content, certification):
    path = tmp_path / "capture.mcap"
    path.write_bytes(content)
    proc = arcsmm("replay", str(path), "--against", certification, "--fast")
    assert proc.returncode == 2
    assert "TRC-001" in one_error_line(proc) and str(path) in proc.stderr


def test_a_missing_input_is_refused(tmp_path, certification):
    proc = arcsmm("replay", str(tmp_path / "nope.mcap"), "--against", certification)
    assert proc.returncode == 2
    assert "nope.mcap" in one_error_line(proc)


def test_a_fifo_input_is_refused_without_blocking(tmp_path):
    fifo = tmp_path / "pipe.mcap"
    os.mkfifo(fifo)
    proc = arcsmm("replay", str(fifo), "--against", f"127.0.0.1:{free_port()}", "--fast", timeout=30)
    assert proc.returncode == 2 and proc.stdout == ""
    assert one_error_line(proc) == f"arcsmm: error: {fifo} is a FIFO (named pipe), not a regular file: give an MCAP trace"


def test_a_damaged_scene_json_is_not_carried_into_the_new_trace(recorded, certification, tmp_path):
    data = bytearray(recorded.read_bytes())
    data[data.index(b"The certification fixture") + 2] ^= 0x01   # still a valid scene: only its CRC tells
    damaged, new = tmp_path / "damaged.mcap", tmp_path / "new.mcap"
    damaged.write_bytes(bytes(data))
    proc = arcsmm("replay", str(damaged), "--against", certification, "--fast", "--format", "json",
                  "--trace", str(new))
    assert proc.returncode == 1, proc.stderr
    assert ("arcsmm: note: attachment scene.json: its data does not match its CRC (damaged); it is not used"
            in proc.stderr.splitlines())
    assert open_trace(new).attachments == ()       # no damaged scene under a fresh CRC
    run = json.loads(proc.stdout)["runs"][0]
    # The damage fails TRC-001, as `check` of the recording does; the answers, judged against the
    # recorded ones, fail nothing.
    assert run["verdict"] == "FAIL" and {f["rule"] for f in run["findings"]} == {"TRC-001"}


@pytest.mark.parametrize("args,needle", [
    (["--against", "127.0.0.1:1", "--serve", "127.0.0.1:0"], "not allowed with"),
    ([], "one of the arguments --against --serve is required"),
    (["--serve", "127.0.0.1:0", "--fast"], "--against only"),
    (["--serve", "127.0.0.1:0", "--timeout", "3"], "--against only"),
    (["--against", "127.0.0.1:1", "--idle-timeout", "3"], "--serve only"),
    (["--against", "127.0.0.1:1", "--tolerance", "-1"], "--tolerance"),
    (["--against", "nowhere"], "--against"),
])
def test_usage_errors_exit_2(recorded, args, needle):
    proc = arcsmm("replay", str(recorded), *args)
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert needle in proc.stderr and "Traceback" not in proc.stderr
    assert proc.stdout == ""


def test_help_names_both_modes_and_the_options():
    proc = arcsmm("replay", "--help")
    assert proc.returncode == 0
    for option in ("--against", "--serve", "--fast", "--tolerance", "--timeout", "--idle-timeout", "--trace",
                   "--strict", "--format", "--output"):
        assert option in proc.stdout
