"""Parallel checking: `arcsmm check --jobs N` on 16 traces against `--jobs 1` on the same traces.

    python bench/bench_check_parallel.py [--frames N] [--smoke] [--json PATH]

Sixteen realistic traces (bench/realistic.py, 20,000 frames each by default: some 250 cycles of
78 frames) are checked by the real command, once with one process and once with N = the machine's
CPU count, interleaved, median of five. (With 5,000-frame traces a check took 0.2 s, and the
command's start-up, serial in both, decided the figure instead of the workers.) The figure is the
scaling efficiency, speed-up / N (issue 11: >= 0.8, i.e. a speed-up of >= 0.8 x N on N cores);
`--jobs auto` (the default) is timed too and must match `--jobs N`.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
from pathlib import Path

from benchlib import arguments, figure, finish, interleaved
from realistic import write_trace

TRACES = 16


# An installed arcsmm has its bytecode compiled (pip does it at install); a machine that sets
# PYTHONDONTWRITEBYTECODE would make every start-up compile some fifty modules again (~0.2 s here),
# a serial cost no user's installation has, so the command runs with bytecode caching allowed.
ENVIRONMENT = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}


def check(paths: list[str], jobs: str) -> None:
    report = Path(paths[0]).with_name(f"report-{jobs}.json")
    done = subprocess.run([sys.executable, "-m", "arcsmm", "check", "--no-progress", "--format", "json",
                           "-o", str(report), "--jobs", jobs, *paths], capture_output=True, text=True,
                          env=ENVIRONMENT)
    if done.returncode != 0:
        raise SystemExit(f"arcsmm check --jobs {jobs} exited {done.returncode}: {done.stderr.strip()}")


def main() -> int:
    parser = arguments(__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, help="frames per trace (default 20,000; --smoke 100)")
    args = parser.parse_args()
    per_trace = args.frames or (100 if args.smoke else 20_000)
    cores = os.cpu_count() or 1
    with tempfile.TemporaryDirectory() as tmp:
        first = Path(tmp) / "trace00.mcap"
        frames = write_trace(first, per_trace)
        paths = [str(first)]
        for i in range(1, TRACES):   # the same content: every trace costs the same
            copy = Path(tmp) / f"trace{i:02d}.mcap"
            copy.write_bytes(first.read_bytes())
            paths.append(str(copy))
        runs = {"1": lambda: check(paths, "1"), str(cores): lambda: check(paths, str(cores))}
        if not args.smoke:       # --smoke: one run of each (start-up dominates at CI size)
            runs["auto"] = lambda: check(paths, "auto")
        times = interleaved(runs, repeats=1 if args.smoke else 5)
    one, many = times["1"], times[str(cores)]
    speedup = one / many
    figures = [
        figure(f"check --jobs {cores} speed-up / {cores} cores", speedup / cores, "", None, ">= 0.8",
               ratio=speedup / cores),
        figure(f"check --jobs {cores}, {TRACES} traces", many, "s", one, ratio=many / one),
    ]
    if "auto" in times:
        figures.append(figure(f"check --jobs auto, {TRACES} traces", times["auto"], "s", one))
    finish(figures, args, f"{TRACES} traces x {frames:,} frames; baseline = the same command with --jobs 1 "
                          f"(same run, interleaved); {cores} CPU(s); speed-up {speedup:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
