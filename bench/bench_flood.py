"""Fair serving under the full-size floods of issue 13, as ratios against the same client unflooded.

    python bench/bench_flood.py [--cycles N] [--no-results] [--smoke] [--json PATH]

`arcsmm serve --scene certification --trace` runs as a process; bench/flood.py's misbehaving clients
run in another; a well-behaved robot (this process) does N cycles of 101 + 102, one request at a
time, and its p50 / p99 cycle times are compared with the same client against the same server with
no flood, measured in the same run. The floods (the issue's figures before fair serving in brackets):

- pipeline: one client pipelines 901 x 262,144 while reading its answers [a second client's 901
  waited 27 s with --trace];
- silent: one client sends 4.3 MB of 901s and never reads [others waited 20 s];
- mixed: four slow-reading pipeliners (20,000 901s each) and eight clients that send 64 KiB and reset,
  50 times each [nobody was answered for ~2.5 min, 466,680 lines of `socket.send() raised exception.`];
- the pipeline and mixed floods again through `arcsmm record` in front of the server [a new robot
  connection was reset after 20.6 s: `cannot connect to upstream`].

After each flood the flood process is killed and one more cycle is timed ("after": the server is
idle at once, nothing of the dead connections is worked through). Figures go to bench/RESULTS.md
(section "bench_flood") unless --no-results.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchlib import arguments, figure, finish, machine
from loopback_load import arcsmm, stop_process

from arcsmm.conformance.net.client import RobotClient, timed_cycles

HERE = Path(__file__).resolve().parent

ZEROS = ",".join(["0.0"] * 6)
CYCLE = [f"101,1,0,0,{ZEROS}\r".encode(), b"102,1\r"]
FLOODS = {
    "pipeline": ["--pipeline", "262144", "--read-rate", "20000000", "--silent", "0", "--resetters", "0"],
    "silent": ["--pipeliners", "0", "--silent", "4300000", "--resetters", "0"],
    "mixed": ["--pipeliners", "4", "--pipeline", "20000", "--read-rate", "50000", "--silent", "0",
              "--resetters", "8", "--reset-rounds", "50", "--reset-bytes", "65536"],
}
THROUGH_RECORD = ("pipeline", "mixed")
# --smoke: the same kinds of flood, small enough for CI (seconds, not minutes).
SMOKE_FLOODS = {
    "pipeline": ["--pipeline", "2000", "--read-rate", "20000000", "--silent", "0", "--resetters", "0"],
    "silent": ["--pipeliners", "0", "--silent", "50000", "--resetters", "0"],
    "mixed": ["--pipeliners", "2", "--pipeline", "500", "--read-rate", "50000", "--silent", "0",
              "--resetters", "2", "--reset-rounds", "3", "--reset-bytes", "4096"],
}


def cycles(host: str, port: int, count: int, pause_s: float = 0.02) -> list[float]:
    return timed_cycles(host, port, CYCLE, count, pause_s=pause_s, timeout=300)


def percentile(values: list[float], q: float) -> float:
    return values[min(len(values) - 1, int(q * (len(values) - 1)))]


def first_answer(host: str, port: int) -> float:
    """Seconds from connecting to the answer of one 901 (a new robot connection mid-flood)."""
    started = time.perf_counter()
    with RobotClient(host, port, timeout=300) as client:
        client.exchange(b"901\r")
    return time.perf_counter() - started


def flood_run(name: str, host: str, port: int, count: int, floods: dict = FLOODS) -> dict:
    flood = subprocess.Popen([sys.executable, str(HERE / "flood.py"), host, str(port), *floods[name],
                              "--seconds", "120"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert flood.stdout is not None   # a PIPE
    assert flood.stdout.readline().strip() == "flooding"
    connect = first_answer(host, port)
    latencies = cycles(host, port, count)
    flood.kill()            # its connections die with what they sent still unanswered
    flood.communicate()
    started = time.perf_counter()
    cycles(host, port, 1)
    after = time.perf_counter() - started
    return {"latencies": latencies, "connect": connect, "after": after}


def main() -> int:
    parser = arguments(__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, help="cycles of the good client per measurement (default 200; "
                        "--smoke 10)")
    parser.add_argument("--no-results", action="store_true", help="do not write bench/RESULTS.md")
    args = parser.parse_args()
    floods = SMOKE_FLOODS if args.smoke else FLOODS
    args.cycles = args.cycles or (10 if args.smoke else 200)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        server, host, port = arcsmm(*["serve", "--port", "0", "--scene", "certification", "--trace",
                                    os.path.join(tmp, "flood.mcap")])
        proxy = None
        try:
            quiet = cycles(host, port, args.cycles)
            rows.append(("serve --trace", "none", quiet, None, None))
            for name in FLOODS:
                result = flood_run(name, host, port, args.cycles, floods)
                rows.append(("serve --trace", name, result["latencies"], result["connect"], result["after"]))
            proxy, phost, pport = arcsmm(*["record", "--listen", "127.0.0.1:0", "--upstream", f"{host}:{port}",
                                         "-o", os.path.join(tmp, "record.mcap")])
            quiet_proxy = cycles(phost, pport, args.cycles)
            rows.append(("record", "none", quiet_proxy, None, None))
            for name in THROUGH_RECORD:
                result = flood_run(name, phost, pport, args.cycles, floods)
                rows.append(("record", name, result["latencies"], result["connect"], result["after"]))
        finally:
            proxy_err = stop_process(proxy) if proxy is not None else ""
            server_err = stop_process(server)
    baseline = {"serve --trace": quiet, "record": quiet_proxy}
    lines = [f"{'through':<14} {'flood':<9} {'p50 ms':>8} {'p99 ms':>8} {'p50 x':>6} {'p99 x':>6} "
             f"{'new conn ms':>11} {'after ms':>9}"]
    for through, name, latencies, connect, after in rows:
        base = baseline[through]
        lines.append(f"{through:<14} {name:<9} {percentile(latencies, 0.5) * 1e3:8.1f} "
                     f"{percentile(latencies, 0.99) * 1e3:8.1f} "
                     f"{percentile(latencies, 0.5) / percentile(base, 0.5):6.1f} "
                     f"{percentile(latencies, 0.99) / percentile(base, 0.99):6.1f} "
                     + (f"{connect * 1e3:11.1f} {after * 1e3:9.1f}" if connect is not None else f"{'-':>11} {'-':>9}"))
    warnings = server_err.count("socket.send() raised exception") + proxy_err.count("socket.send() raised exception")
    resets = server_err.count("does not read what it is sent")
    lines.append(f"stderr: serve {len(server_err.splitlines())} line(s), record {len(proxy_err.splitlines())} "
                 f"line(s); `socket.send() raised exception.` {warnings} time(s); peers reset for not reading: "
                 f"{resets}; `cannot connect to upstream` {proxy_err.count('cannot connect to upstream')} time(s)")
    report = "\n".join(lines)
    figures = [figure(f"cycle p99 under {name} flood, {through}", percentile(latencies, 0.99) * 1e3, "ms",
                      percentile(baseline[through], 0.99) * 1e3)
               for through, name, latencies, _, _ in rows if name != "none"]
    finish(figures, args, report + "\n\nbaseline = the same client with no flood, same server, same run")
    if not (args.no_results or args.smoke or args.json):
        write_results("bench_flood", f"python bench/bench_flood.py --cycles {args.cycles}", report,
                      f"{args.cycles} cycles of 101 + 102 per row (one request outstanding, 20 ms apart); "
                      "`x` = ratio to the same client with no flood in the same run; `new conn` = a new "
                      "connection's first 901 answered, mid-flood; `after` = one cycle once the flood "
                      "process was killed. Floods: pipeline = 901 x 262,144 pipelined, answers read; "
                      "silent = 4.3 MB of 901s, never read; mixed = 4 clients pipelining 20,000 901s each "
                      "and reading 50 KB/s, and 8 that send 64 KiB and reset, 50 times each. Before fair "
                      "serving (issue 13's figures): a second client's 901 waited 27 s (pipeline) and 20 s "
                      "(silent); after a mixed flood nobody was answered for ~2.5 min; through record a new "
                      "robot connection was reset after 20.6 s.")
    return 0


def write_results(section: str, command: str, report: str, legend: str) -> None:
    """Replace (or add) ``## section`` in bench/RESULTS.md with this run's figures."""
    path = HERE / "RESULTS.md"
    text = path.read_text() if path.exists() else "# Benchmark results\n\nWritten by the benchmarks themselves; each section is the last run of one.\n"
    body = (f"## {section}\n\n- machine: {machine()}\n- date: {time.strftime('%Y-%m-%d %H:%M %Z')}\n"
            f"- command: `{command}`\n\n{legend}\n\n```\n{report}\n```\n")
    head, marker, rest = text.partition(f"## {section}\n")
    if marker:
        following = rest.find("\n## ")
        text = head + body + ("\n" + rest[following + 1:] if following >= 0 else "")
    else:
        text = text.rstrip("\n") + "\n\n" + body
    path.write_text(text)


if __name__ == "__main__":
    sys.exit(main())
