"""A SIGKILLed writer loses at most the last second of frames (trace-format.md, "File")."""
from __future__ import annotations

import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from arcsmm.conformance.trace.reader import open_trace

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="SIGKILL is POSIX")

T0 = 1_700_000_000_000_000_000

# The child writes frame i with log_time T0 + i, then prints "i monotonic" so the parent knows
# what had been written when. time.monotonic() is CLOCK_MONOTONIC: one clock for both processes.
CHILD = """
import sys, time
from arcsmm.conformance.trace.format import TraceMetadata
from arcsmm.conformance.trace.writer import TraceWriter
path, interval = sys.argv[1], float(sys.argv[2])
writer = TraceWriter(path, TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000"),
                     flush_interval_s=interval, chunk_size=1 << 30)
i = 0
while True:
    i += 1
    writer.frame(1, "request", b"102,1\\r", %d + i)
    print(i, time.monotonic(), flush=True)
    time.sleep(0.001)
""" % T0


def _run_and_kill(path: Path, run_s: float, flush_interval_s: float) -> tuple[list[tuple[int, float]], float]:
    """Start the writer, SIGKILL it ``run_s`` after its first frame; return its log and the kill time."""
    proc = subprocess.Popen([sys.executable, "-c", CHILD, str(path), str(flush_interval_s)],
                            stdout=subprocess.PIPE, text=True)
    written: list[tuple[int, float]] = []
    first = threading.Event()

    def read_stdout() -> None:  # keep the pipe drained so the child never blocks on print
        assert proc.stdout is not None
        for line in proc.stdout:
            if not line.endswith("\n"):
                break       # cut off by the SIGKILL in the middle of a print: not a line it wrote
            counter, stamp = line.split()
            written.append((int(counter), float(stamp)))
            first.set()

    reader = threading.Thread(target=read_stdout, daemon=True)
    reader.start()
    try:
        assert first.wait(20), "the writer never started"
        time.sleep(run_s)
        killed_at = time.monotonic()
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    reader.join(10)
    assert proc.returncode == -signal.SIGKILL
    return written, killed_at


def _salvaged_counters(path: Path) -> list[int]:
    trace = open_trace(path)
    counters = [frame.log_time - T0 for frame in trace.frames()]
    assert trace.truncated is True
    return counters


@pytest.mark.slow
def test_sigkilled_writer_keeps_every_frame_older_than_one_second(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    written, killed_at = _run_and_kill(path, 2.5, flush_interval_s=0.5)  # the writer's default rule
    must_survive = [counter for counter, stamp in written if stamp <= killed_at - 1.0]
    assert len(must_survive) > 300, "the child wrote too little for the test to mean anything"
    salvaged = _salvaged_counters(path)
    assert salvaged == list(range(1, len(salvaged) + 1))  # a prefix, in file order, no gaps
    assert len(salvaged) >= len(must_survive)


@pytest.mark.slow
def test_without_the_flush_rule_a_sigkill_loses_everything(tmp_path: Path) -> None:
    # Control: shows the test above can fail — one open chunk is never written before the kill.
    path = tmp_path / "killed.mcap"
    written, killed_at = _run_and_kill(path, 1.5, flush_interval_s=1e9)
    assert any(stamp <= killed_at - 1.0 for _, stamp in written)
    assert _salvaged_counters(path) == []
