"""Fairness under a flood (issue 13): bench/flood.py's misbehaving clients beside a well-behaved one
whose 101 + 102 cycles are timed. Shared by the serve, record and replay --serve tests."""
from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

from arcsmm.conformance.net.client import timed_cycles

ZEROS = ",".join(["0.0"] * 6)
BENCH = Path(__file__).resolve().parents[2] / "bench"
CYCLE = [f"101,1,0,0,{ZEROS}\r".encode(), b"102,1\r"]


def cycle_latencies(host: str, port: int, cycles: int = 50, pause_s: float = 0.02) -> list[float]:
    """Seconds per 101 + 102 cycle of a well-behaved client (one request outstanding at a time)."""
    return timed_cycles(host, port, CYCLE, cycles, pause_s=pause_s, timeout=30)


def p99(latencies: list[float]) -> float:
    return latencies[int(0.99 * (len(latencies) - 1))]


def start_flood(host: str, port: int, *args: str) -> subprocess.Popen:
    """bench/flood.py's misbehaving clients, in a process of their own (no GIL shared with the
    client being measured); returns once all of them are connected."""
    proc = subprocess.Popen([sys.executable, str(BENCH / "flood.py"), host, str(port), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert proc.stdout is not None and proc.stderr is not None  # stdout=PIPE, stderr=PIPE above
    assert proc.stdout.readline().strip() == "flooding", proc.stderr.read() if proc.poll() is not None else ""
    return proc


def stop(proc: subprocess.Popen, sig: int | None = None) -> str:
    """End ``proc`` (``sig``, then SIGKILL after 20 s) and return its stderr."""
    if sig is not None:
        proc.send_signal(sig)
    try:
        _, err = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate(timeout=10)
    return err


# A scaled-down issue-13 flood: 20,000 pipelined 901s read slowly, 1 MB sent and never read,
# three clients that send 64 KiB and reset, twenty times each; at most 5 s.
FLOOD = ("--pipeline", "20000", "--silent", "1000000", "--resetters", "3", "--reset-rounds", "20",
         "--seconds", "5")
# Measured on the 2-core machine: p99 ~25-35 ms under this flood (quiet: ~15-20 ms), through
# `record` too; before fair serving the good client got no answer within 30 s. 100 ms leaves 3x.
FLOOD_P99_S = 0.100
# What _probe() takes on that machine when nothing else runs.
REFERENCE_PROBE_S = 0.06


def _probe() -> float:
    started = time.perf_counter()
    total = 0
    for i in range(1_000_000):
        total += i
    return time.perf_counter() - started


def flood_p99_bound() -> float:
    """FLOOD_P99_S, scaled by how much slower this machine runs Python right now than the unloaded
    2-core machine it was measured on (never less): a machine at a quarter of the speed, or pinned to
    one core beside a busy process, is no failure (issue 8), while the old starvation (seconds) still
    is. Call it before the flood starts."""
    return FLOOD_P99_S * max(1.0, min(_probe() for _ in range(3)) / REFERENCE_PROBE_S)
