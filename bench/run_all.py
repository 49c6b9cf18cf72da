"""Run every benchmark, print every figure with its ratio and target, record them in bench/RESULTS.md.

    python bench/run_all.py [--smoke] [--only NAME] [--json-dir DIR]

Each ``bench/bench_*.py`` runs as its own process (``--json`` into a temporary or given directory;
``--smoke`` is passed through). A full run rewrites bench/RESULTS.md: machine, date, command, the
figures table and each benchmark's own output. A smoke run (CI-sized, what tests/test_bench_smoke.py
runs) never touches RESULTS.md. Exit status 1 when a benchmark failed or wrote no figures.
"""
from __future__ import annotations

import argparse
import json
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchlib import Figure, machine, table

HERE = Path(__file__).resolve().parent


def benchmarks(only: list[str]) -> list[Path]:
    found = sorted(HERE.glob("bench_*.py"))
    if only:
        found = [path for path in found if any(name in path.stem for name in only)]
    return found


def run_one(path: Path, smoke: bool, json_dir: Path) -> tuple[list[Figure], str, str | None]:
    """Figures, the benchmark's printed output, and an error line (None when it ran)."""
    out = json_dir / f"{path.stem}.json"
    command = [sys.executable, str(path), "--json", str(out)] + (["--smoke"] if smoke else [])
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True, cwd=HERE.parent)
    took = time.perf_counter() - started
    output = done.stdout.rstrip("\n")
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["(no output)"])[-1]
        return [], output, f"{path.name} exited {done.returncode} after {took:.0f} s: {last}"
    try:
        figures = [Figure(**item) for item in json.loads(out.read_text())]
    except (OSError, ValueError, TypeError) as exc:
        return [], output, f"{path.name} wrote no usable --json figures: {exc}"
    if not figures:
        return [], output, f"{path.name} wrote an empty figure list"
    return figures, output + f"\n({took:.0f} s)", None


def results_text(runs: list[tuple[Path, list[Figure], str, str | None]], command: str) -> str:
    lines = ["# Benchmark results", "",
             "Written by `python bench/run_all.py` (every `bench/bench_*.py`, each measuring its baseline in",
             "the same run; ratios are what to compare: the machine is shared and noisy).", "",
             f"- machine: {machine()}", f"- date: {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}",
             f"- command: `{command}`", "", "## Figures", "", "```",
             table([f for _, figures, _, _ in runs for f in figures]), "```", ""]
    failed = [error for _, _, _, error in runs if error]
    if failed:
        lines += ["## Failed", ""] + [f"- {error}" for error in failed] + [""]
    for path, _, output, _ in runs:
        lines += [f"## {path.stem}", "", "```", output or "(no output)", "```", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--smoke", action="store_true", help="CI-sized runs; RESULTS.md is left alone")
    parser.add_argument("--only", action="append", default=[], metavar="NAME",
                        help="only the benchmarks whose file name contains NAME (repeatable)")
    parser.add_argument("--json-dir", metavar="DIR", help="keep each benchmark's --json figures here")
    parser.add_argument("--results", metavar="FILE", default=str(HERE / "RESULTS.md"),
                        help="where a full run writes its record (default: bench/RESULTS.md)")
    args = parser.parse_args(argv)
    paths = benchmarks(args.only)
    if not paths:
        print("run_all: no bench/bench_*.py matched", file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory() as tmp:
        json_dir = Path(args.json_dir or tmp)
        json_dir.mkdir(parents=True, exist_ok=True)
        runs = []
        for path in paths:
            print(f"== {path.name}", flush=True)
            figures, output, error = run_one(path, args.smoke, json_dir)
            print(output)
            if error:
                print(f"run_all: {error}", file=sys.stderr)
            runs.append((path, figures, output, error))
    every = [f for _, figures, _, _ in runs for f in figures]
    print("\n== all figures" + (" (smoke: sizes are CI-sized, ratios only indicative)" if args.smoke else ""))
    print(table(every))
    if not args.smoke and not args.only:
        command = "python bench/run_all.py" + "".join(f" {shlex.quote(a)}" for a in (argv or sys.argv[1:]))
        Path(args.results).write_text(results_text(runs, command))
        print(f"\nwrote {args.results}")
    return 1 if any(error for _, _, _, error in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
