"""`arcsmm serve` as a process: the ready line, signals, and the trace it records."""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time

import pytest

from arcsmm.conformance.trace.reader import open_trace

from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord

from ..support.fairness import FLOOD, cycle_latencies, flood_p99_bound, p99, start_flood, stop

ZEROS = ",".join(["0.0"] * 6)


def start_serve(*args: str) -> tuple[subprocess.Popen, str, int]:
    proc = subprocess.Popen([sys.executable, "-m", "arcsmm", "serve", "--port", "0", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stderr is not None  # stdout=PIPE, stderr=PIPE above
    line = proc.stdout.readline()
    assert line.startswith("listening on 127.0.0.1:"), (line, proc.stderr.read() if proc.poll() is not None else "")
    host, port = line.split()[-1].rsplit(":", 1)
    return proc, host, int(port)


def exchange(host: str, port: int, frames: list[bytes]) -> list[bytes]:
    replies = []
    with socket.create_connection((host, port), timeout=5) as sock:
        sock.settimeout(5)
        for frame in frames:
            sock.sendall(frame)
            data = b""
            while not data.endswith(b"\r"):
                data += sock.recv(1)
            replies.append(data)
    return replies


@pytest.mark.slow
def test_serve_prints_one_ready_line_and_exits_0_on_sigterm_with_the_trace_complete(tmp_path):
    path = tmp_path / "serve.mcap"
    proc, host, port = start_serve("--scene", "certification", "--trace", str(path))
    requests = [b"901\r", f"101,1,0,0,{ZEROS}\r".encode(), b"102,1\r", b"102,1\r", b"102,1\r", b"abc\r"]
    replies = exchange(host, port, requests)
    replies += exchange(host, port, [b"103,1,2\r"])          # a second connection
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=10)
    assert proc.returncode == 0, err
    assert out == ""                                           # exactly one line on stdout, read above

    trace = open_trace(path)
    assert not trace.truncated
    assert trace.metadata.source == "server" and trace.metadata.interface_version == "2.2"
    assert trace.attachment("scene.json") is not None
    frames = [r for r in trace.records() if isinstance(r, FrameRecord)]
    sent = requests + [b"103,1,2\r"]
    assert [f.data for f in frames if f.direction == "request"] == sent
    assert [f.data for f in frames if f.direction == "response"] == replies
    assert [f.conn for f in frames] == [1] * 12 + [2] * 2
    events = [(r.conn, r.event) for r in trace.records() if isinstance(r, ConnectionRecord)]
    assert events == [(1, "open"), (1, "close"), (2, "open"), (2, "close")]


@pytest.mark.slow
def test_a_sigkilled_server_loses_at_most_the_last_second(tmp_path):
    path = tmp_path / "killed.mcap"
    proc, host, port = start_serve("--trace", str(path))
    sent_at: list[float] = []
    with socket.create_connection((host, port), timeout=5) as sock:
        sock.settimeout(5)
        deadline = time.monotonic() + 2.5
        while time.monotonic() < deadline:
            sock.sendall(b"901\r")
            data = b""
            while not data.endswith(b"\r"):
                data += sock.recv(64)
            sent_at.append(time.monotonic())
            time.sleep(0.01)
        os.kill(proc.pid, signal.SIGKILL)
        killed = time.monotonic()
    proc.wait(10)
    trace = open_trace(path)
    assert trace.truncated
    answered = [r for r in trace.records() if isinstance(r, FrameRecord) and r.direction == "response"]
    must_have = sum(1 for t in sent_at if t <= killed - 1.0)
    assert must_have > 10
    assert len(answered) >= must_have


def test_serve_refuses_a_bad_scene_in_one_line(tmp_path):
    bad = tmp_path / "scene.yaml"
    bad.write_text("max_per_reply: 99\n")
    proc = subprocess.run([sys.executable, "-m", "arcsmm", "serve", "--port", "0", "--scene", str(bad)],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert len(proc.stderr.strip().splitlines()) == 1 and "Traceback" not in proc.stderr


def test_serve_reports_a_port_in_use(tmp_path):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        proc = subprocess.run([sys.executable, "-m", "arcsmm", "serve", "--port", str(port)],
                              capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2
    assert "cannot listen" in proc.stderr and "Traceback" not in proc.stderr


# ------------------------------------------------------------------- fairness under a flood
@pytest.mark.slow
def test_a_flood_does_not_starve_a_well_behaved_client(tmp_path):
    bound = flood_p99_bound()
    proc, host, port = start_serve("--scene", "certification", "--trace", str(tmp_path / "flood.mcap"))
    try:
        flood = start_flood(host, port, *FLOOD)
        try:
            latencies = cycle_latencies(host, port)
        finally:
            stop(flood, signal.SIGTERM)   # its connections die with unanswered requests
        # Once the flood is gone the server is idle at once: what dead connections sent is dropped.
        started = time.perf_counter()
        cycle_latencies(host, port, cycles=1)
        after = time.perf_counter() - started
    finally:
        err = stop(proc, signal.SIGTERM)
    assert p99(latencies) < bound, f"p50 {latencies[25] * 1e3:.1f} ms, p99 {p99(latencies) * 1e3:.1f} ms"
    assert after < 1.0, after
    assert proc.returncode == 0, err
    # Writing to a lost connection is never attempted, so asyncio never warns once per frame.
    assert "socket.send() raised exception" not in err
    assert len(err.splitlines()) < 100, err[-2000:]


@pytest.mark.slow
def test_serve_split_every_writes_parts_that_each_check(tmp_path):
    proc, host, port = start_serve("--scene", "certification", "--trace", str(tmp_path / "cell.mcap"),
                                   "--split-every", "1s")
    try:
        deadline = time.monotonic() + 2.6
        while time.monotonic() < deadline:          # one connection per cycle
            exchange(host, port, [f"101,1,0,0,{ZEROS}\r".encode(), b"102,1\r"])
            time.sleep(0.05)
        time.sleep(0.1)
    finally:
        err = stop(proc, signal.SIGTERM)
    assert proc.returncode == 0, err
    parts = sorted(tmp_path.glob("cell_*.mcap"))
    assert len(parts) >= 2 and f"trace written to {parts[0]} ... {parts[-1]}" in err
    for part in parts:
        check = subprocess.run([sys.executable, "-m", "arcsmm", "check", str(part)], capture_output=True,
                               text=True, timeout=60)
        assert check.returncode == 0, check.stdout + check.stderr
        assert open_trace(part).attachment("scene.json") is not None


def test_serve_split_without_a_trace_is_a_usage_error():
    proc = subprocess.run([sys.executable, "-m", "arcsmm", "serve", "--port", "0", "--split-every", "1h"],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2 and "--trace" in proc.stderr and "Traceback" not in proc.stderr
