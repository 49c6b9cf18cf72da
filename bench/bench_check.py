"""Checker throughput and memory, as ratios against merely reading the same trace.

    python bench/bench_check.py [--frames N] [--smoke] [--json PATH]

The trace (bench/realistic.py) is cycles as a cell runs them: 101 + 601 + 102 batches of 20
points, a 105 path, Mech-Viz 205 paths + 206 + 210 waypoints with plan data, 1,000,000 frames by
default. The floor, timed in the same run and interleaved with the check: the ``mcap`` package's
reader plus ``json.loads`` of every message of the same file, the least any checker must do.
Memory: the peak RSS of a fresh process checking N frames against one checking N / 10 (flat:
the checker holds per-connection state only). Targets (issue 11): check <= 3x the floor, RSS
ratio <= 1.2.
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
from pathlib import Path

from mcap.reader import make_reader

from benchlib import arguments, figure, finish, interleaved, peak_rss_mib
from realistic import write_trace

from arcsmm.conformance.report.checking import check_trace


def floor(path: Path) -> int:
    with open(path, "rb") as f:
        return sum(1 for _, _, message in make_reader(f).iter_messages() if json.loads(message.data) is not None)


def checked(path: Path) -> int:
    return check_trace(path).run.frames


def peak_rss_of_check(path: Path) -> float:
    """Peak RSS (MiB) of a fresh process that checks ``path``."""
    out = subprocess.run([sys.executable, __file__, "--rss-child", str(path)], capture_output=True, text=True,
                         check=True).stdout
    return float(out.split()[-1])


def main() -> int:
    parser = arguments(__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, help="frames in the trace (default 1,000,000; --smoke 1,500)")
    parser.add_argument("--rss-child", metavar="TRACE", help=argparse_hidden())
    args = parser.parse_args()
    if args.rss_child:
        check_trace(args.rss_child)
        print(f"{peak_rss_mib():.1f}")
        return 0
    frames = args.frames or (1_500 if args.smoke else 1_000_000)
    with tempfile.TemporaryDirectory() as tmp:
        big, small = Path(tmp) / "big.mcap", Path(tmp) / "small.mcap"
        frames = write_trace(big, frames)
        small_frames = write_trace(small, frames // 10)
        run = check_trace(big).run
        assert run.verdict == "PASS" and run.frames == frames, (run.verdict, run.frames)
        times = interleaved({"floor": lambda: floor(big), "check": lambda: checked(big)}, repeats=3 if args.smoke else 5)
        rss_big, rss_small = peak_rss_of_check(big), peak_rss_of_check(small)
        size = big.stat().st_size
    figures = [
        figure(f"check {frames:,} frames", times["check"], "s", times["floor"], "<= 3"),
        figure("check per frame", times["check"] / frames * 1e6, "µs", times["floor"] / frames * 1e6),
        figure(f"peak RSS checking {frames:,} vs {small_frames:,} frames", rss_big, "MiB", rss_small, "<= 1.2"),
    ]
    finish(figures, args, f"trace: {frames:,} frames, {size / 1e6:.1f} MB, verdict {run.verdict}; "
                          "baseline = mcap read + json.loads of every message (same file, same run)")
    return 0


def argparse_hidden() -> str:
    import argparse
    return argparse.SUPPRESS


if __name__ == "__main__":
    sys.exit(main())
