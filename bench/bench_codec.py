"""Codec throughput, as a ratio against the least work any parser must do.

Baseline: split the frame on commas and convert every field with int()/float() — no
layout, no validation. The codec's parse and format are timed on the same frames in the
same run, so the printed ratios survive a noisy machine. Run: python bench/bench_codec.py
"""
from __future__ import annotations

import statistics
import time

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


def main() -> None:
    print(f"{'frame':<24} {'baseline µs':>12} {'parse µs':>10} {'ratio':>7} {'format µs':>10} {'ratio':>7}")
    for name, frame in FRAMES.items():
        is_request = name.endswith("request")
        parse = codec.parse_request if is_request else codec.parse_response
        parsed = parse(frame)
        fmt = codec.format_request if is_request else codec.format_response
        base = timed(baseline, frame)
        t_parse = timed(parse, frame)
        t_format = timed(fmt, parsed)
        print(f"{name:<24} {base * 1e6:12.2f} {t_parse * 1e6:10.2f} {t_parse / base:7.1f} "
              f"{t_format * 1e6:10.2f} {t_format / base:7.1f}")


if __name__ == "__main__":
    main()
