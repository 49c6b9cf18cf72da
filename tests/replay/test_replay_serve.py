"""`arcsmm replay TRACE --serve H:P`: the recorded vision side played to a robot client under test.

A generated program is recorded in the simulated ARCS runtime; the replay then serves that
recording on a loopback port and the same (or a changed) program runs against it with
`arcsmm run --target`, or a Python robot client talks to it. Every case is a real `arcsmm replay`
process, real sockets and real MCAP files.
"""
from __future__ import annotations

import json
import os
import signal
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from arcsmm.conformance.net.client import ClientError, RobotClient
from arcsmm.conformance.trace.reader import open_trace
from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord
from arcsmm.conformance.protocol.clock import WallClock

from ..support.fairness import CYCLE, cycle_latencies, flood_p99_bound, p99, start_flood, stop
from ..support.replay_traces import LONG_LIVED, PER_COMMAND, record

EXAMPLES = Path(__file__).resolve().parents[2] / "generator" / "examples"
REQUEST_CHANNEL = "/mm/robot_to_vision"
CONNECTION_CHANNEL = "/mm/connection"

# Two boxes keep the program short on the wall clock (`run --target` runs in real time).
SCENE = """\
name: two-boxes
max_per_reply: 20
projects:
  1:
    recipes: [1]
    read_object_dimensions: true
    output: vision_points
    notify: 2001
    results:
      objects:
        - {pose: [650, -200, 310, 1, 0, 0, 0], label: 1, tool_id: 1}
        - {pose: [650, 0, 310, 0.707107, 0, 0, 0.707107], label: 1, tool_id: 1}
"""


def arcsmm(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "arcsmm", *args], capture_output=True, text=True, timeout=timeout)


def write_job(path: Path, change=None) -> Path:
    """examples/vision_pick.yaml made quick on the wall clock (capture and place at the arm's home,
    fast moves, no settle) and halting on an error."""
    job = yaml.safe_load((EXAMPLES / "vision_pick.yaml").read_text())
    job["robot"]["speed"] = {"joint_deg_s": 360, "joint_deg_s2": 3600, "linear_mm_s": 5000, "linear_mm_s2": 50000}
    job["robot"]["gripper"]["settle_s"] = 0
    job["robot"]["approach_mm"] = 0
    home = [0.0, 0.0, 0.0, 180.0, 0.0, 0.0]
    job["robot"]["capture_jps_deg"], job["robot"]["place_jps_deg"] = home, list(home)  # no YAML alias
    job["on_error"] = {"policy": "halt"}
    if change is not None:
        change(job)
    path.write_text(yaml.safe_dump(job))
    return path


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    """The job, and a trace of it recorded in the simulated runtime against the two-box scene."""
    root = tmp_path_factory.mktemp("replay_serve")
    scene = root / "scene.yaml"
    scene.write_text(SCENE)
    job = write_job(root / "job.yaml")
    recording = root / "recorded.mcap"
    proc = arcsmm("run", str(job), "--scene", str(scene), "--trace", str(recording))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return {"root": root, "job": job, "trace": recording}


def frames(path: Path, direction: str) -> list[bytes]:
    return [r.data for r in open_trace(path).records() if isinstance(r, FrameRecord) and r.direction == direction]


class Replay:
    """`arcsmm replay TRACE --serve 127.0.0.1:0` as a process, ready once it printed its address."""

    def __init__(self, trace: Path, *args: str) -> None:
        self.proc = subprocess.Popen([sys.executable, "-m", "arcsmm", "replay", str(trace), "--serve",
                                      "127.0.0.1:0", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                     text=True)
        assert self.proc.stdout is not None  # stdout=PIPE above
        self.ready_line = self.proc.stdout.readline()
        if not self.ready_line.startswith("listening on 127.0.0.1:"):
            self.proc.kill()
            out, err = self.proc.communicate()
            pytest.fail(f"no ready line: {self.ready_line!r} {out!r} {err!r}")
        self.port = int(self.ready_line.split()[-1].rsplit(":", 1)[1])
        self.out = self.err = ""

    def finish(self, timeout: float = 15) -> int:
        try:
            out, err = self.proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.communicate()
            pytest.fail("the replay did not end by itself")
        self.out, self.err = out, err
        return self.proc.returncode

    def client(self, **kwargs) -> RobotClient:
        return RobotClient("127.0.0.1", self.port, timeout=5, **kwargs)


def report(path: Path) -> dict:
    data = json.loads(path.read_text())
    (run,) = data["runs"]
    return run


def divergences(run: dict) -> list[dict]:
    return [f for f in run["findings"] if f["rule"] == "RPL-001"]


# ------------------------------------------------------------------------ generated programs
def test_the_same_program_meets_no_divergence_and_the_new_trace_checks(bench, tmp_path):
    new = tmp_path / "new.mcap"
    replay = Replay(bench["trace"], "--trace", str(new))
    run = arcsmm("run", str(bench["job"]), "--target", f"127.0.0.1:{replay.port}", "--trace",
                 str(tmp_path / "client.mcap"))
    assert run.returncode == 0, run.stdout + run.stderr
    assert "outcome    completed" in run.stdout and "picks      2" in run.stdout
    assert replay.finish() == 0, replay.out + replay.err
    text = " ".join(replay.out.split())          # the text report wraps long descriptions
    assert f"{bench['trace']}: PASS" in text
    assert f"client on 127.0.0.1:{replay.port}: 5 request(s) over 1 connection(s), ended by done" in text
    assert f"new conversation written to {new}" in replay.err

    recorded_requests = frames(bench["trace"], "request")
    assert frames(new, "request") == recorded_requests == frames(tmp_path / "client.mcap", "request")
    assert frames(new, "response") == frames(bench["trace"], "response")
    trace = open_trace(new)
    assert not trace.truncated
    assert trace.metadata.source == "replay" and trace.metadata.vision_endpoint == f"127.0.0.1:{replay.port}"
    assert trace.attachment("scene.json") is not None
    events = [(r.conn, r.event) for r in trace.records() if isinstance(r, ConnectionRecord)]
    assert events == [(1, "open"), (1, "close")]
    check = arcsmm("check", str(new))
    assert check.returncode == 0, check.stdout + check.stderr


def test_a_changed_project_id_is_reported_from_the_first_request_on(bench, tmp_path):
    job = write_job(tmp_path / "p2.yaml", lambda j: j["vision"].update(project_id=2))
    replay = Replay(bench["trace"], "--format", "json", "-o", str(tmp_path / "r.json"))
    run = arcsmm("run", str(job), "--target", f"127.0.0.1:{replay.port}", "--trace", str(tmp_path / "c.mcap"))
    # same commands, other fields: the recorded answers all the same, so the program runs through
    assert run.returncode == 0 and "outcome    completed" in run.stdout, run.stdout + run.stderr
    assert replay.finish() == 1, replay.err
    result = report(tmp_path / "r.json")
    assert result["verdict"] == "FAIL" and result["rule_results"]["RPL-001"] == "FAIL"
    found = divergences(result)
    assert [(f["conn"], f["channel"], f["sequence"]) for f in found] == \
        [(1, REQUEST_CHANNEL, 1), (1, REQUEST_CHANNEL, 2), (1, REQUEST_CHANNEL, 3), (1, REQUEST_CHANNEL, 5)]
    first = found[0]
    assert first["side"] == "robot" and first["verdict"] == "FAIL"
    assert first["expected"] == "project 1 (103,1,1) (recorded)" and first["observed"] == "project 2 (103,2,1)"
    assert found[3]["observed"] == "project 2 (102,2)"          # 601 carries no project: not a divergence


def test_a_changed_command_order_is_answered_3001_and_ends_the_program(bench, tmp_path):
    # Without a recipe the program starts with 501 where the recording has 103.
    job = write_job(tmp_path / "norecipe.yaml", lambda j: j["vision"].pop("recipe_id"))
    new = tmp_path / "new.mcap"
    replay = Replay(bench["trace"], "--trace", str(new), "--format", "json", "-o", str(tmp_path / "r.json"))
    run = arcsmm("run", str(job), "--target", f"127.0.0.1:{replay.port}", "--trace", str(tmp_path / "c.mcap"))
    assert "halted by the job's on_error policy" in run.stdout, run.stdout + run.stderr
    assert "3001" in run.stdout
    assert replay.finish() == 1, replay.err
    first, closed = divergences(report(tmp_path / "r.json"))
    assert (first["conn"], first["channel"], first["sequence"]) == (1, REQUEST_CHANNEL, 1)
    assert first["expected"] == "command 103 (103,1,1) (recorded)"
    assert first["observed"] == "command 501 (501,1,120.0,80.0,40.0); answered 501,3001"
    assert closed["channel"] == CONNECTION_CHANNEL and closed["sequence"] == 2
    assert closed["observed"] == "the client closed the connection after 0 of 5 recorded request(s)"
    assert closed["expected"] == "5 more request(s), the next 103,1,1"
    assert frames(new, "response") == [b"501,3001\r"]


# --------------------------------------------------------------------------- a Python client
def test_an_inserted_request_gets_3001_and_the_client_is_back_in_step(bench, tmp_path):
    recorded = frames(bench["trace"], "request")
    replies = frames(bench["trace"], "response")
    replay = Replay(bench["trace"], "--format", "json", "-o", str(tmp_path / "r.json"))
    with replay.client() as client:
        got = [client.exchange(recorded[0]).response, client.exchange(b"901\r").response]
        got += [client.exchange(request).response for request in recorded[1:]]
    assert got == [replies[0], b"901,3001\r", *replies[1:]]
    assert replay.finish() == 1
    (finding,) = divergences(report(tmp_path / "r.json"))
    assert (finding["conn"], finding["sequence"]) == (1, 2)
    assert finding["expected"] == "command 501 (501,1,120.0,80.0,40.0) (recorded)"
    assert finding["observed"] == "command 901 (901); answered 901,3001"


def test_a_client_repeating_an_unrecorded_command_is_closed_after_100_in_a_row(bench, tmp_path):
    # Each such command is a divergence: a client repeating one must not grow the report for ever.
    replay = Replay(bench["trace"], "--format", "json", "-o", str(tmp_path / "r.json"))
    with replay.client() as client:
        answers = [client.exchange(b"901\r").response for _ in range(100)]
        with pytest.raises(ClientError):
            client.exchange(b"901\r")
            client.exchange(b"901\r")
    assert answers == [b"901,3001\r"] * 100
    assert replay.finish() == 1
    found = divergences(report(tmp_path / "r.json"))
    assert len(found) == 101 and found[-1]["observed"] == "100 other commands in a row; connection closed"


def test_a_request_past_the_recording_closes_the_connection(bench, tmp_path):
    recorded = frames(bench["trace"], "request")
    replay = Replay(bench["trace"], "--format", "json", "-o", str(tmp_path / "r.json"))
    with replay.client() as client:
        for request in recorded:
            client.exchange(request)
        with pytest.raises(ClientError) as raised:
            client.exchange(b"102,1\r")
    assert raised.value.cause == "closed"
    assert replay.finish() == 1
    (finding,) = divergences(report(tmp_path / "r.json"))
    assert (finding["channel"], finding["sequence"]) == (REQUEST_CHANNEL, len(recorded) + 1)
    assert finding["expected"] == f"{len(recorded)} request(s) on this connection, as recorded"
    assert finding["observed"] == "one more: 102,1"


def test_several_recorded_connections_are_served_in_turn(tmp_path):
    # One long-lived connection, then one connection per request (the older libraries' pattern).
    recording = record(tmp_path / "certification.mcap")
    replies = frames(recording, "response")
    new = tmp_path / "new.mcap"
    replay = Replay(recording, "--trace", str(new))
    with replay.client() as client:
        got = [client.exchange(request).response for request in LONG_LIVED]
    with replay.client(per_command=True) as client:
        got += [client.exchange(request).response for request in PER_COMMAND]
    assert got == replies
    assert replay.finish() == 0, replay.out + replay.err
    assert "ended by done" in " ".join(replay.out.split())
    events = [(r.conn, r.event) for r in open_trace(new).records() if isinstance(r, ConnectionRecord)]
    assert events == [(1, "open"), (1, "close"), (2, "open"), (2, "close"), (3, "open"), (3, "close")]


def test_a_pose_off_by_less_than_the_tolerance_diverges_only_when_exact(bench, tmp_path):
    recorded = frames(bench["trace"], "request")
    index = next(i for i, r in enumerate(recorded) if r.startswith(b"101,"))
    fields = recorded[index].rstrip(b"\r").split(b",")
    fields[10] = f"{float(fields[10]) + 0.004:.6f}".encode()      # x of the flange pose, +0.004 mm
    nudged = [*recorded[:index], b",".join(fields) + b"\r", *recorded[index + 1:]]
    for extra, verdict in ((["--tolerance", "0.01"], 0), ([], 1)):
        out = tmp_path / f"r{verdict}.json"
        replay = Replay(bench["trace"], "--format", "json", "-o", str(out), *extra)
        with replay.client() as client:
            for request in nudged:
                client.exchange(request)
        assert replay.finish() == verdict, replay.err
    (finding,) = divergences(report(tmp_path / "r1.json"))
    assert finding["sequence"] == index + 1 and finding["observed"].startswith("pose (")


def test_a_second_connection_nobody_recorded_is_closed_and_the_first_goes_on(bench, tmp_path):
    recorded = frames(bench["trace"], "request")
    replies = frames(bench["trace"], "response")
    replay = Replay(bench["trace"], "--format", "json", "-o", str(tmp_path / "r.json"))
    with replay.client() as first:
        assert first.exchange(recorded[0]).response == replies[0]
        with socket.create_connection(("127.0.0.1", replay.port), timeout=5) as extra:
            assert extra.recv(16) == b""                                    # closed at once
        assert [first.exchange(r).response for r in recorded[1:]] == replies[1:]
    assert replay.finish() == 1
    (finding,) = divergences(report(tmp_path / "r.json"))
    assert (finding["conn"], finding["channel"]) == (2, CONNECTION_CHANNEL)
    assert finding["expected"] == "1 connection(s), as recorded" and finding["observed"] == "connection 2"


@pytest.mark.parametrize("how", ["close", "reset"])
def test_a_client_that_leaves_early_diverges_at_its_close(bench, tmp_path, how):
    recorded = frames(bench["trace"], "request")
    new = tmp_path / "new.mcap"
    replay = Replay(bench["trace"], "--trace", str(new), "--format", "json", "-o", str(tmp_path / "r.json"))
    with socket.create_connection(("127.0.0.1", replay.port), timeout=5) as sock:
        for request in recorded[:2]:
            sock.sendall(request)
            reply = b""
            while not reply.endswith(b"\r"):
                reply += sock.recv(256)
        if how == "reset":
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    assert replay.finish() == 1                     # the only recorded connection ended: done
    (finding,) = divergences(report(tmp_path / "r.json"))
    assert finding["channel"] == CONNECTION_CHANNEL and finding["sequence"] == 2
    verb = {"close": "closed", "reset": "reset"}[how]
    assert finding["observed"] == f"the client {verb} the connection after 2 of 5 recorded request(s)"
    assert finding["expected"].startswith("3 more request(s), the next 101,1,0,1,")
    events = [r.event for r in open_trace(new).records() if isinstance(r, ConnectionRecord)]
    assert events == ["open", how]


# ------------------------------------------------------------------------- ending the replay
def test_idle_timeout_ends_a_replay_whose_client_went_quiet(bench, tmp_path):
    recorded = frames(bench["trace"], "request")
    new = tmp_path / "new.mcap"
    replay = Replay(bench["trace"], "--idle-timeout", "1", "--trace", str(new), "--format", "json",
                    "-o", str(tmp_path / "r.json"))
    started = time.monotonic()
    with replay.client() as client:
        client.exchange(recorded[0])
        code = replay.finish()                     # the client says nothing more
        elapsed = time.monotonic() - started
    assert code == 1 and 1.0 <= elapsed < 5.0, (code, elapsed)
    result = report(tmp_path / "r.json")
    assert "ended by idle" in result["description"]
    (finding,) = divergences(result)
    assert finding["verdict"] == "FAIL" and finding["channel"] == CONNECTION_CHANNEL
    assert finding["observed"] == "the replay ended (idle timeout 1 s) after 1 of 5 recorded request(s)"
    assert frames(new, "request") == recorded[:1] and not open_trace(new).truncated


def test_idle_timeout_without_any_client(bench, tmp_path):
    replay = Replay(bench["trace"], "--idle-timeout", "0.5")
    assert replay.finish() == 1
    assert "0 opened before the replay ended (idle timeout 0.5 s)" in replay.out


def test_sigterm_closes_the_trace_and_reports_what_was_not_reached_as_truncated(bench, tmp_path):
    recorded = frames(bench["trace"], "request")
    new = tmp_path / "new.mcap"
    replay = Replay(bench["trace"], "--trace", str(new), "--format", "json", "-o", str(tmp_path / "r.json"))
    with replay.client() as client:
        for request in recorded[:2]:
            client.exchange(request)
        replay.proc.send_signal(signal.SIGTERM)
        code = replay.finish()
    assert code == 0, replay.err                   # cut short by the operator: TRUNCATED, not FAIL
    assert "Traceback" not in replay.err
    result = report(tmp_path / "r.json")
    assert result["verdict"] == "TRUNCATED" and result["rule_results"]["RPL-001"] == "TRUNCATED"
    (finding,) = divergences(result)
    assert finding["verdict"] == "TRUNCATED"
    assert finding["observed"] == "the replay ended (stopped by a signal) after 2 of 5 recorded request(s)"
    trace = open_trace(new)
    assert not trace.truncated
    assert frames(new, "request") == recorded[:2]
    assert [r.event for r in trace.records() if isinstance(r, ConnectionRecord)] == ["open", "close"]


def test_sigterm_before_any_client_exits_0_or_1_with_strict(bench, tmp_path):
    for extra, expected in (([], 0), (["--strict"], 1)):
        replay = Replay(bench["trace"], *extra)
        os.kill(replay.proc.pid, signal.SIGTERM)
        assert replay.finish() == expected, replay.out + replay.err
        assert "0 opened before the replay ended (stopped by a signal)" in replay.out


# ------------------------------------------------------------------- fairness under a flood
def flood_recording(path: Path, pipelined: int = 20_000, cycles: int = 50) -> Path:
    """Connection 1: ``pipelined`` 901s (what bench/flood.py's pipeliner sends); connection 2: a
    well-behaved robot's ``cycles`` 101 + 102 cycles, answered by the certification scene."""
    from arcsmm.conformance.scene_files import load_scene
    from arcsmm.conformance.trace.format import TraceMetadata
    from arcsmm.conformance.trace.writer import TraceWriter
    from arcsmm.conformance.vision.system import VisionSystem
    system = VisionSystem(load_scene("certification"), profile="2.2", clock=WallClock())
    with TraceWriter(path, TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000")) as writer:
        t = time.time_ns()
        writer.connection(1, "open", "127.0.0.1:40001", t)
        answer = system.handle_frame(b"901\r")
        for _ in range(pipelined):
            writer.frame(1, "request", b"901\r", t)
            writer.frame(1, "response", answer, t)
        writer.connection(1, "close", "127.0.0.1:40001", t)
        writer.connection(2, "open", "127.0.0.1:40002", t)
        for _ in range(cycles):
            for request in CYCLE:
                writer.frame(2, "request", request, t)
                writer.frame(2, "response", system.handle_frame(request), t)
        writer.connection(2, "close", "127.0.0.1:40002", t)
    return path


@pytest.mark.slow
def test_a_pipelining_client_does_not_starve_another_one(tmp_path):
    """The first recorded connection is a client pipelining 20,000 901s and reading slowly; the
    second a well-behaved robot, whose cycles stay fast because each connection gets a bounded turn."""
    bound = flood_p99_bound()
    replay = Replay(flood_recording(tmp_path / "flood.mcap"), "--format", "json", "-o", str(tmp_path / "r.json"))
    try:
        flood = start_flood("127.0.0.1", replay.port, "--pipeline", "20000", "--read-rate", "1000000",
                            "--silent", "0", "--resetters", "0", "--seconds", "5")
        try:
            latencies = cycle_latencies("127.0.0.1", replay.port)
        finally:
            flood_out = stop(flood)
    finally:
        code = replay.finish(timeout=30)
    shown = f"p50 {latencies[25] * 1e3:.1f} ms, p99 {p99(latencies) * 1e3:.1f} ms, max {latencies[-1] * 1e3:.1f} ms"
    assert p99(latencies) < bound, shown
    # The pipeliner's 20,000 frames arrive at once: answered in one go they held up one of the
    # good client's cycles for ~1.9 s (max ~16 ms now).
    assert latencies[-1] < 0.5, shown
    assert "socket.send() raised exception" not in replay.err
    assert code in (0, 1), replay.err      # 1 when the pipeliner did not read every answer within 5 s
    if code == 1:
        assert divergences(report(tmp_path / "r.json"))[0]["conn"] == 1, flood_out
