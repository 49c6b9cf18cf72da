"""Checker throughput, as ratios against reading the same trace without judging it.

Baselines, measured in the same run on the same file (these machines are noisy, so only the
ratios mean anything): (1) the ``mcap`` package iterating the raw messages — the least work any
reader must do; (2) ``open_trace(...).records()`` — our reader's decoding into typed records.
Then ``check_trace`` — reading plus pairing, state tracking and every rule. The trace is a
synthetic conversation of CYCLES Mech-Vision pick cycles (101, 601, 102 x3 for 45 points) and
Mech-Viz cycles (201, 205 x2, 206, 202) from the reference vision system.
Run: python bench/bench_check.py [CYCLES]
"""
from __future__ import annotations

import statistics
import sys
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

from arcsmm.conformance.trace.synthetic import SyntheticTrace
from arcsmm.conformance.report.checking import check_trace
from arcsmm.conformance.trace.reader import open_trace

Z6 = "0,0,0,0,0,0"


def write_trace(path: Path, cycles: int) -> None:
    with SyntheticTrace(path) as t:
        t.open()
        for _ in range(cycles):
            t.ask(f"101,1,0,0,{Z6}")
            t.ask("601")
            t.fetch_all("102,1")
            t.ask("202")
            t.ask(f"201,0,{Z6}")
            t.fetch_all("205,1")
            t.ask("206,1")
        t.close()


def raw_mcap(path: Path) -> int:
    with open(path, "rb") as f:
        return sum(1 for _ in make_reader(f).iter_messages())


def our_reader(path: Path) -> int:
    return sum(1 for _ in open_trace(path).records())


def checker(path: Path) -> int:
    return check_trace(path).run.frames


def timed(fn, path: Path, repeat: int = 5) -> float:
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn(path)
        runs.append(time.perf_counter() - start)
    return statistics.median(runs)


def main() -> None:
    cycles = int(sys.argv[1]) if len(sys.argv) > 1 else 500
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mcap"
        write_trace(path, cycles)
        messages = raw_mcap(path)
        size = path.stat().st_size
        verdict = check_trace(path).run.verdict
        base = timed(raw_mcap, path)
        reader = timed(our_reader, path)
        check = timed(checker, path)
    print(f"trace: {cycles} cycles, {messages} messages, {size} bytes, "
          f"verdict {verdict}")
    print(f"{'stage':<28} {'s':>8} {'µs/msg':>8} {'x raw mcap':>11}")
    for name, seconds in (("raw mcap iteration", base), ("open_trace records", reader), ("check_trace", check)):
        print(f"{name:<28} {seconds:8.3f} {seconds / messages * 1e6:8.1f} {seconds / base:11.1f}")
    print(f"checking costs {check / reader:.1f}x reading with our reader")


if __name__ == "__main__":
    main()
