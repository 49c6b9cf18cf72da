"""Checker throughput and memory, as ratios against merely reading the same trace.

    python bench/bench_check.py [--frames N] [--smoke] [--json PATH]

The traces (bench/realistic.py) are cycles as a cell runs them: 101 + 601 + 102 batches of 20
points, a 105 path, Mech-Viz 205 paths + 206 + 210 waypoints with plan data: N = 1,000,000 frames
by default and N / 10. The floor: the ``mcap`` package's reader plus ``json.loads`` of every
message of the same file, the least any checker must do. A dense trace too (issue 21): 101 and
five 102 replies of 20 poses each, the heaviest common case, against its own floor, and against a
second floor that also splits each frame on commas and converts every field with int()/float()
(bench_codec.py's baseline), the least a checker that reads the values must do: the first floor
converts none of a dense reply's 164 numbers; and the check's own reading with no rule (the trace
reader and the codec's parse of every frame) against the first floor. On the N / 10 trace the check and the
floor are timed interleaved, median of five; the N-frame trace too, each check by a fresh process
that also reports its peak RSS (about 7 minutes for the five). Memory: the largest of those peaks
against the one of a fresh process checking N / 10 frames (flat: the checker holds per-connection
state only). Targets (issue 11): check <= 3x the floor, RSS <= 1.2x.
"""
from __future__ import annotations

import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

from bench_codec import baseline as converted_fields
from benchlib import arguments, figure, finish, interleaved, median_time, peak_rss_mib
from realistic import write_dense_trace, write_trace

from arcsmm.conformance.protocol import catalog as cat, codec
from arcsmm.conformance.report.checking import check_trace
from arcsmm.conformance.trace.reader import open_trace
from arcsmm.conformance.trace.records import FrameRecord
from arcsmm.conformance.trace.format import TOPIC_DIRECTION


def floor(path: Path) -> int:
    with open(path, "rb") as f:
        return sum(1 for _, _, message in make_reader(f).iter_messages() if json.loads(message.data) is not None)


def floor_with_fields(path: Path) -> int:
    """The floor, and every frame's fields converted as bench_codec.py's baseline converts them."""
    with open(path, "rb") as f:
        return sum(len(converted_fields(json.loads(message.data)["text"].encode("latin-1")))
                   for _, channel, message in make_reader(f).iter_messages() if channel.topic in TOPIC_DIRECTION)


def read_and_parsed(path: Path) -> int:
    """The check's own reading and no rule: every record read by trace.reader, every frame parsed
    once by the codec (a response with its request), as the checker reads them."""
    profile, frames = cat.get_profile(None), 0
    pending: dict[int, object] = {}
    for record in open_trace(path).records():
        if isinstance(record, FrameRecord):
            frames += 1
            if record.direction == "request":
                pending[record.conn] = codec.parse_request(record.data, profile, tolerant=True)
            else:
                codec.parse_response(record.data, profile, pending.pop(record.conn), tolerant=True)  # type: ignore[arg-type]
    return frames


def checked(path: Path) -> int:
    return check_trace(path).run.frames


def fresh_check(path: Path) -> tuple[float, float]:
    """Seconds and peak RSS (MiB) of a fresh process that checks ``path``."""
    out = subprocess.run([sys.executable, __file__, "--rss-child", str(path)], capture_output=True, text=True,
                         check=True).stdout
    seconds, rss = out.split()[-2:]
    return float(seconds), float(rss)


def main() -> int:
    parser = arguments(__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, help="frames in the trace (default 1,000,000; --smoke 1,500)")
    parser.add_argument("--rss-child", metavar="TRACE", help=argparse_hidden())
    args = parser.parse_args()
    if args.rss_child:
        started = time.perf_counter()
        check_trace(args.rss_child)
        print(f"{time.perf_counter() - started:.3f} {peak_rss_mib():.1f}")
        return 0
    frames = args.frames or (1_500 if args.smoke else 1_000_000)
    with tempfile.TemporaryDirectory() as tmp:
        big, small, dense = Path(tmp) / "big.mcap", Path(tmp) / "small.mcap", Path(tmp) / "dense.mcap"
        frames = write_trace(big, frames)
        small_frames = write_trace(small, frames // 10)
        dense_frames = write_dense_trace(dense, frames // 10)
        for trace, count in ((small, small_frames), (dense, dense_frames)):
            run = check_trace(trace).run
            assert run.verdict == "PASS" and run.frames == count, (trace.name, run.verdict, run.frames)
        times = interleaved({"floor": lambda: floor(small), "check": lambda: checked(small),
                             "dense floor": lambda: floor(dense), "dense check": lambda: checked(dense),
                             "dense fields floor": lambda: floor_with_fields(dense),
                             "dense read and parse": lambda: read_and_parsed(dense)},
                            repeats=3 if args.smoke else 5)
        # The big trace in turn too (floor, check, floor, check, ...): one run of each moved with the
        # machine's speed, which drifts by a third over a minute here. Each check is a fresh process
        # timing check_trace alone (its imports are not the checker's speed) and reporting its RSS.
        big_floors, big_checks, rss_bigs = [], [], []
        for _ in range(1 if args.smoke else 5):
            big_floors.append(median_time(lambda: floor(big), repeats=1))
            seconds, rss = fresh_check(big)
            big_checks.append(seconds)
            rss_bigs.append(rss)
        big_floor, big_check, rss_big = statistics.median(big_floors), statistics.median(big_checks), max(rss_bigs)
        _, rss_small = fresh_check(small)
        size = big.stat().st_size
    figures = [
        figure(f"check {small_frames:,} frames (median of {3 if args.smoke else 5})", times["check"], "s",
               times["floor"], "<= 3"),
        figure("check per frame", times["check"] / small_frames * 1e6, "µs", times["floor"] / small_frames * 1e6),
        figure(f"check {dense_frames:,} frames, 5 of 6 replies 20 poses (median of {3 if args.smoke else 5})",
               times["dense check"], "s", times["dense floor"], "<= 3"),
        figure("  the same, against the floor with every field converted", times["dense check"], "s",
               times["dense fields floor"]),
        figure("  the check's reading alone, no rule (trace reader + codec)", times["dense read and parse"], "s",
               times["dense floor"]),
        figure(f"check {frames:,} frames (median of {len(big_checks)}, fresh processes)", big_check, "s", big_floor,
               "<= 3"),
        figure(f"peak RSS checking {frames:,} vs {small_frames:,} frames", rss_big, "MiB", rss_small, "<= 1.2"),
    ]
    finish(figures, args, f"traces: {frames:,} frames ({size / 1e6:.1f} MB) and {small_frames:,}, verdict {run.verdict}; "
                          "baseline = mcap read + json.loads of every message (same file, same run)")
    return 0


def argparse_hidden() -> str:
    import argparse
    return argparse.SUPPRESS


if __name__ == "__main__":
    sys.exit(main())
