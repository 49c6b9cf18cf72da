"""What every bench/bench_*.py shares: its command line, timing, figures, table and JSON.

The contract (bench/run_all.py relies on it): a benchmark runs standalone, measures its baseline
in the same run (these machines are shared and noisy, so only ratios mean anything), prints a
readable table, and accepts ``--smoke`` (CI-sized, seconds) and ``--json PATH`` (a list of
figures, each ``{"figure", "value", "unit", "baseline", "ratio", "target", "meets"}``).
A target is written as the ratio's bound, e.g. ``"<= 3"`` or ``">= 0.8"``; a figure without one
(reported for information) has ``target`` and ``meets`` null.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Callable

REPEATS = 5          # median of at least five runs for every timed figure


@dataclass
class Figure:
    figure: str
    value: float
    unit: str
    baseline: float | None = None
    ratio: float | None = None
    target: str | None = None
    meets: bool | None = None


def figure(name: str, value: float, unit: str, baseline: float | None = None, target: str | None = None,
           ratio: float | None = None) -> Figure:
    """A figure; ``ratio`` defaults to value / baseline, and ``meets`` follows from the target."""
    if ratio is None and baseline:
        ratio = value / baseline
    meets = None
    if target is not None and ratio is not None:
        op, _, bound = target.partition(" ")
        meets = ratio <= float(bound) if op == "<=" else ratio >= float(bound)
    return Figure(name, value, unit, baseline, ratio, target, meets)


def arguments(description: str) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("--smoke", action="store_true", help="CI-sized run (seconds): the figures, not their size")
    parser.add_argument("--json", metavar="PATH", help="write the figures here as a JSON list")
    return parser


def median_time(fn: Callable[[], Any], repeats: int = REPEATS) -> float:
    """Median wall time of ``repeats`` calls of ``fn`` (seconds)."""
    runs = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        runs.append(time.perf_counter() - start)
    return statistics.median(runs)


def interleaved(fns: dict[str, Callable[[], Any]], repeats: int = REPEATS) -> dict[str, float]:
    """Median times of several functions run in turn (A B A B ...), so that a noisy neighbour's
    burst hits the baseline and the measured work alike."""
    runs: dict[str, list[float]] = {name: [] for name in fns}
    for _ in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            runs[name].append(time.perf_counter() - start)
    return {name: statistics.median(values) for name, values in runs.items()}


def _number(value: float | None) -> str:
    if value is None:
        return "-"
    if abs(value) >= 100:
        return f"{value:,.0f}"
    return f"{value:.3g}" if abs(value) < 10 else f"{value:.1f}"


def table(figures: list[Figure]) -> str:
    """The figures as aligned text: value, baseline, ratio, target and whether it is met."""
    rows = [("figure", "value", "unit", "baseline", "ratio", "target", "meets")]
    for f in figures:
        meets = "-" if f.meets is None else ("yes" if f.meets else "NO")
        rows.append((f.figure, _number(f.value), f.unit, _number(f.baseline),
                     "-" if f.ratio is None else f"{f.ratio:.2f}x", f.target or "-", meets))
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = []
    for row in rows:
        cells = [row[0].ljust(widths[0])] + [cell.rjust(w) for cell, w in zip(row[1:], widths[1:])]
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines)


def finish(figures: list[Figure], args: argparse.Namespace, heading: str = "") -> None:
    """Print the table (after ``heading``) and write ``--json``."""
    if heading:
        print(heading)
    print(table(figures))
    if args.json:
        Path(args.json).write_text(json.dumps([asdict(f) for f in figures], indent=1) + "\n")


def machine() -> str:
    cpu = ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return (f"{platform.system()} {platform.release()}, {os.cpu_count()} CPU(s) {cpu}, "
            f"Python {platform.python_version()}")


def peak_rss_mib() -> float:
    """This process's peak resident memory (VmHWM, Linux; ru_maxrss elsewhere)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    import resource
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
