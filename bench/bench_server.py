"""`arcsmm serve` (with and without --trace) against a minimal asyncio server, 8 robots on loopback.

    python bench/bench_server.py [--smoke] [--repeats N] [--seconds S] [--json PATH]

Eight robots (threads of this process, blocking sockets, one request outstanding each) do
101 + 102 cycles back to back, each on its own Mech-Vision project of one scene (the demo's seven
boxes in projects 1-8, bench/loopback_load.py), against three servers started side by side:
the minimal asyncio server (streams, ``readuntil(b"\\r")``, the answer looked up in a dict),
``arcsmm serve`` and ``arcsmm serve --trace``. Every answer is compared byte for byte with the
reference vision system's; the trace must hold every frame that was answered. Each repeat runs
the three in turn for S seconds; figures are medians over the repeats (requests per second, and
each run's p99 of a cycle). Targets (issue 11): serve >= 0.5x the minimal server with a cycle
p99 under 2 ms, serve --trace >= 0.4x. Besides, the servers' CPU time per request (from /proc):
on a shared machine the rates swing with the load, the CPU cost per request much less.
"""
from __future__ import annotations

import os
import statistics
import sys
import tempfile

from mcap.reader import make_reader

from benchlib import Figure, arguments, figure, finish, machine
from loopback_load import (
    ROBOTS,
    answers_verdict,
    arcsmm,
    expected_answers,
    minimal_server,
    run_load,
    stop_process,
    write_scene,
)


def trace_messages(path: str) -> int:
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    # A closed arcsmm trace ends in a summary with statistics (TraceWriter's mcap Writer defaults).
    assert summary is not None and summary.statistics is not None, f"{path}: no summary statistics"
    return summary.statistics.message_count


def main() -> int:
    parser = arguments(__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, help="runs per server (default 5)")
    parser.add_argument("--seconds", type=float, help="seconds per run (default 2, smoke 0.25)")
    args = parser.parse_args()
    repeats = args.repeats or 5
    seconds = args.seconds or (0.25 if args.smoke else 2.0)
    runs: dict[str, list] = {"minimal": [], "serve": [], "serve --trace": []}
    with tempfile.TemporaryDirectory() as tmp:
        scene = write_scene(os.path.join(tmp, "bench-scene.json"))
        answers = expected_answers(scene)
        trace = os.path.join(tmp, "serve.mcap")
        servers = {
            "minimal": minimal_server(scene),
            "serve": arcsmm("serve", "--port", "0", "--scene", scene),
            "serve --trace": arcsmm("serve", "--port", "0", "--scene", scene, "--trace", trace),
        }
        errors = {}
        try:
            for name, (_, host, port) in servers.items():
                run_load(host, port, answers, min(seconds, 0.5))          # warm-up, not counted
            for _ in range(repeats):
                for name, (proc, host, port) in servers.items():
                    runs[name].append(run_load(host, port, answers, seconds, pids=[proc.pid]))
        finally:
            for name, (proc, _, _) in servers.items():
                errors[name] = stop_process(proc)
        recorded = trace_messages(trace)
    answered = sum(load.requests for load in runs["serve --trace"])
    wrong = {name: sum(load.wrong for load in loads) for name, loads in runs.items()}
    base_rate = statistics.median([load.rate for load in runs["minimal"]])
    rate = {name: statistics.median([load.rate for load in loads]) for name, loads in runs.items()}
    p99 = {name: statistics.median([load.percentile(0.99) for load in loads]) * 1e3 for name, loads in runs.items()}
    p50 = {name: statistics.median([load.percentile(0.5) for load in loads]) * 1e3 for name, loads in runs.items()}
    figures = [
        figure("serve: requests/s, 8 robots", rate["serve"], "req/s", base_rate, ">= 0.5"),
        # The minimal server's own p99 as the baseline: on a shared machine it shows how much of the
        # tail is the machine's (a robot thread waiting for a core), not the server's. The target is
        # on the value, not the ratio.
        Figure("serve: p99 of a 101+102 cycle", p99["serve"], "ms", p99["minimal"], p99["serve"] / p99["minimal"],
               "< 2 ms", p99["serve"] < 2.0),
        figure("serve --trace: requests/s, 8 robots", rate["serve --trace"], "req/s", base_rate, ">= 0.4"),
    ]
    finish(figures, args, f"bench_server: {ROBOTS} robots, {repeats} x {seconds:g} s per server; {machine()}")
    print("cycle ms (median of runs)  " + "; ".join(f"{name}: p50 {p50[name]:.2f}, p99 {p99[name]:.2f}"
                                                   for name in runs))
    cpu = {name: statistics.median([load.cpu_us_per_request for load in loads]) for name, loads in runs.items()}
    print("server CPU us per request (median of runs; robust on a shared machine)  "
          + "; ".join(f"{name}: {cpu[name]:.0f} ({cpu['minimal'] / cpu[name]:.2f}x)" for name in runs))
    print(f"minimal server: {base_rate:,.0f} req/s; serve --trace recorded {recorded:,} messages for "
          f"{answered:,} answered requests (plus the warm-up); wrong answers: {wrong}")
    for name, err in errors.items():
        if err.strip():
            print(f"stderr of {name}: {len(err.splitlines())} line(s): {err.strip().splitlines()[-1][:160]}")
    return answers_verdict(wrong, recorded, 2 * answered, "answered")


if __name__ == "__main__":
    sys.exit(main())
