"""Memory of a long recording: `arcsmm serve --trace` over 20,000 short connections in a row.

    python bench/bench_recording.py [--connections N] [--split-every D] [--no-results] [--smoke] [--json PATH]

A robot that reconnects every cycle makes ~86,000 connections a day. Each connection here opens,
sends one 901, reads the answer and closes. The server's resident memory (VmRSS of the process) is
read after 5,000 warm-up connections (the writer's buffers and zstd's reach their size in the first
few thousand) and after every 5,000 more; with it the chunks and the size of the trace.
Before issue 13 every close flushed a chunk whose index stayed in memory for the summary: 12,000
connections took RSS from 74.1 to 82.5 MB (~0.7 KB each). The figures go to bench/RESULTS.md
(section "bench_recording") unless --no-results. Linux only (/proc).
"""
from __future__ import annotations

import glob
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mcap.reader import make_reader

from bench_flood import write_results
from benchlib import arguments, figure, finish

WARM_UP = 5000
STEP = 5000


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise RuntimeError("no VmRSS")


def connections(host: str, port: int, count: int) -> None:
    for _ in range(count):
        with socket.create_connection((host, port), timeout=10) as sock:
            sock.sendall(b"901\r")
            data = b""
            while not data.endswith(b"\r"):
                chunk = sock.recv(64)
                if not chunk:
                    raise ConnectionError("closed")
                data += chunk


def main() -> int:
    global WARM_UP, STEP
    parser = arguments(__doc__.splitlines()[0])
    parser.add_argument("--connections", type=int, help="measured connections (default 20,000; --smoke 400)")
    parser.add_argument("--split-every", metavar="DURATION", help="also pass --split-every to serve")
    parser.add_argument("--no-results", action="store_true", help="do not write bench/RESULTS.md")
    parser.add_argument("--label", help="added to the RESULTS.md section name (e.g. another commit's run)")
    args = parser.parse_args()
    if args.smoke:
        WARM_UP, STEP = 200, 200
    args.connections = args.connections or (400 if args.smoke else 20_000)
    with tempfile.TemporaryDirectory() as tmp:
        trace = os.path.join(tmp, "many.mcap")
        extra = ["--split-every", args.split_every] if args.split_every else []
        proc = subprocess.Popen([sys.executable, "-m", "arcsmm", "serve", "--port", "0", "--trace", trace, *extra],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert proc.stdout is not None   # a PIPE
        line = proc.stdout.readline()
        host, port = line.split()[-1].rsplit(":", 1)
        try:
            connections(host, int(port), WARM_UP)
            time.sleep(1)
            series = [rss_kib(proc.pid)]
            started = time.perf_counter()
            elapsed = 0.0
            done = 0
            while done < args.connections:
                step = min(STEP, args.connections - done)
                connections(host, int(port), step)
                done += step
                elapsed = time.perf_counter() - started
                time.sleep(1)
                series.append(rss_kib(proc.pid))
                started += 1      # the pause is not connection time
        finally:
            proc.send_signal(signal.SIGTERM)
            proc.communicate(timeout=60)
        files = sorted(glob.glob(os.path.join(tmp, "many*.mcap")))
        chunks = 0
        size = 0
        for path in files:
            with open(path, "rb") as f:
                summary = make_reader(f).get_summary()
            # serve closed its traces on SIGTERM, and a closed trace ends in its summary.
            assert summary is not None, f"{path}: no summary"
            chunks += len(summary.chunk_indexes)
            size += os.path.getsize(path)
    before, after = series[0], series[-1]
    growth = after - before
    report = "\n".join([
        f"connections      {args.connections} after {WARM_UP} warm-up, in {elapsed:.1f} s "
        f"({args.connections / elapsed:.0f}/s)" + (f", --split-every {args.split_every}" if args.split_every else ""),
        f"server RSS       {before / 1024:.1f} MB -> {after / 1024:.1f} MB: {growth / 1024:+.2f} MB "
        f"({growth * 1024 / args.connections:+.0f} bytes per connection)",
        f"RSS every {STEP}  " + " ".join(f"{kib / 1024:.1f}" for kib in series) + " MB",
        f"trace            {len(files)} file(s), {size / 1e6:.1f} MB, {chunks} chunk(s) "
        f"for {args.connections + WARM_UP} connections",
    ])
    figures = [figure(f"server RSS after {args.connections:,} more connections", after / 1024, "MiB", before / 1024),
               figure("server RSS growth per connection", growth * 1024 / args.connections, "bytes"),
               figure("connections per second, serve --trace", args.connections / elapsed, "1/s")]
    finish(figures, args, report)
    if not (args.no_results or args.smoke or args.json):
        command = "python bench/bench_recording.py" + (f" --connections {args.connections}"
                                                       if args.connections != 20_000 else "")
        command += f" --split-every {args.split_every}" if args.split_every else ""
        command += f" --label '{args.label}'" if args.label else ""
        label = " (split)" if args.split_every else ""
        label += f" ({args.label})" if args.label else ""
        write_results("bench_recording" + label, command, report,
                      "`arcsmm serve --trace`; each connection opens, sends 901, reads the answer and closes; "
                      f"RSS = VmRSS of the server process, read 1 s after the warm-up and after every {STEP} "
                      "connections.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
