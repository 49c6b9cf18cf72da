"""Codec throughput, as a ratio against the least work any parser must do.

Baseline: split the frame on commas and convert every field with int()/float() — no
layout, no validation. The codec's parse and format are timed on the same frames in the
same run, so the printed ratios survive a noisy machine. No target: the figures show where a
frame's cost goes (issue 11 judges the whole check, bench_check.py).

    python bench/bench_codec.py [--smoke] [--json PATH]
"""
from __future__ import annotations

import statistics
import sys
import time

from benchlib import arguments, figure, finish

from arcsmm.conformance.protocol import codec
from arcsmm.conformance.protocol import messages as m

POINTS = tuple(m.VisionPoint((412.5 + i, -80.25, 95.0, 180.0, 0.0, 90.0 - i), i + 1, 0) for i in range(20))
FRAMES = {
    "101 request": codec.format_request(m.StartVision(1, 0, 1, tuple(float(i) for i in range(12)))),
    "102 reply (20 points)": codec.format_response(m.VisionPoints(0, POINTS)),
    "error reply": b"102,1002\r",
}


def baseline(frame: bytes) -> list:
    out = []
    for field in frame[:-1].split(b","):
        out.append(float(field) if b"." in field else int(field))
    return out


def timed(fn, arg, repeat: int = 7, number: int = 2000) -> float:
    runs = []
    for _ in range(repeat):
        start = time.perf_counter()
        for _ in range(number):
            fn(arg)
        runs.append((time.perf_counter() - start) / number)
    return statistics.median(runs)


def main() -> int:
    args = arguments(__doc__.splitlines()[0]).parse_args()
    number = 100 if args.smoke else 2000
    figures = []
    for name, frame in FRAMES.items():
        is_request = name.endswith("request")
        parse = codec.parse_request if is_request else codec.parse_response
        parsed = parse(frame)
        fmt = codec.format_request if is_request else codec.format_response
        base = timed(baseline, frame, number=number)
        t_parse = timed(parse, frame, number=number)
        t_format = timed(fmt, parsed, number=number)
        figures.append(figure(f"parse {name}", t_parse * 1e6, "µs", base * 1e6))
        figures.append(figure(f"format {name}", t_format * 1e6, "µs", base * 1e6))
    finish(figures, args, "baseline = split on commas + int()/float() of every field (same frame, same run)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
