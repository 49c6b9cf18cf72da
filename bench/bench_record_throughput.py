"""Round trips per second through `arcsmm record` against straight to the server, 8 robots on loopback.

    python bench/bench_record_throughput.py [--smoke] [--repeats N] [--seconds S] [--json PATH]

The same load as bench/bench_server.py (8 robots doing 101 + 102 cycles back to back, each on its
own project, every answer compared byte for byte with the reference vision system's) runs against
`arcsmm serve` directly and through `arcsmm record --upstream` in front of that same server, in
turn, S seconds each per repeat; figures are medians over the repeats. The recorded trace must hold
every frame that passed. Target (issue 11): through record >= 0.6x the direct round trips per second.
(bench/bench_recording.py measures the recorder's memory over many connections; this its speed.)
"""
from __future__ import annotations

import os
import statistics
import sys
import tempfile

from bench_server import trace_messages
from benchlib import arguments, figure, finish, machine
from loopback_load import (
    ROBOTS,
    answers_verdict,
    arcsmm,
    expected_answers,
    run_load,
    stop_process,
    write_scene,
)


def main() -> int:
    parser = arguments(__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, help="runs per path (default 5)")
    parser.add_argument("--seconds", type=float, help="seconds per run (default 2, smoke 0.25)")
    args = parser.parse_args()
    repeats = args.repeats or 5
    seconds = args.seconds or (0.25 if args.smoke else 2.0)
    runs: dict[str, list] = {"direct": [], "record": []}
    with tempfile.TemporaryDirectory() as tmp:
        scene = write_scene(os.path.join(tmp, "bench-scene.json"))
        answers = expected_answers(scene)
        trace = os.path.join(tmp, "record.mcap")
        server, host, port = arcsmm("serve", "--port", "0", "--scene", scene)
        proxy = None
        errors = {}
        try:
            proxy, phost, pport = arcsmm("record", "--listen", "127.0.0.1:0", "--upstream", f"{host}:{port}",
                                         "-o", trace)
            paths = {"direct": (host, port, [server.pid]), "record": (phost, pport, [proxy.pid])}
            for name, (h, p, _) in paths.items():
                run_load(h, p, answers, min(seconds, 0.5))                 # warm-up, not counted
            for _ in range(repeats):
                for name, (h, p, pids) in paths.items():
                    runs[name].append(run_load(h, p, answers, seconds, pids=pids))
        finally:
            if proxy is not None:
                errors["record"] = stop_process(proxy)
            errors["serve"] = stop_process(server)
        recorded = trace_messages(trace)
    relayed = sum(load.requests for load in runs["record"])
    wrong = {name: sum(load.wrong for load in loads) for name, loads in runs.items()}
    rate = {name: statistics.median([load.rate for load in loads]) for name, loads in runs.items()}
    p99 = {name: statistics.median([load.percentile(0.99) for load in loads]) * 1e3 for name, loads in runs.items()}
    cpu = {name: statistics.median([load.cpu_us_per_request for load in loads]) for name, loads in runs.items()}
    figures = [figure("record: round trips/s, 8 robots", rate["record"], "req/s", rate["direct"], ">= 0.6")]
    finish(figures, args, f"bench_record_throughput: {ROBOTS} robots, {repeats} x {seconds:g} s per path; "
                          f"{machine()}")
    print("cycle p99 ms (median of runs)  " + "; ".join(f"{name}: {p99[name]:.2f}" for name in runs))
    print(f"CPU us per round trip (median of runs): serve {cpu['direct']:.0f} (direct), "
          f"record {cpu['record']:.0f} (the proxy process alone)")
    print(f"record's trace holds {recorded:,} messages for {relayed:,} relayed round trips (plus the warm-up); "
          f"wrong answers: {wrong}")
    for name, err in errors.items():
        lines = [line for line in err.strip().splitlines() if "trace written" not in line]
        if lines:
            print(f"stderr of {name}: {len(lines)} line(s): {lines[-1][:160]}")
    return answers_verdict(wrong, recorded, 2 * relayed, "relayed")


if __name__ == "__main__":
    sys.exit(main())
