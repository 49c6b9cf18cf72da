"""``arcsmm controller``: a simulated ARCS controller on AUBO's script protocol (docs/spec/arcs-api.md §4).

It listens where a controller's port 30002 would be, takes scripts as the protocol frames them (the
text, then ``\\r\\n\\r\\n``), and runs each in the simulated ARCS runtime against the vision system
(the simulated one, or ``--target``), recording and checking each as ``arcsmm run`` does and
printing its summary. One runtime serves every script, one connection after another, so what one
program leaves behind (the robot's pose, a socket name left open) is there for the next, as on a
controller. ``arcsmm deploy`` and AUBO's own ``ScriptClient`` are its clients.
"""
from __future__ import annotations

import argparse
import logging
import select
import signal
import socket
import sys
import threading
import time
from pathlib import Path

from arcsmm.errors import EXIT_FINDINGS, EXIT_OK, UsageError

from ..conformance.arcs.script_protocol import SCRIPT_PORT, ScriptError, ScriptFramer
from ..conformance.net.server import format_address, stop_signals
from .arguments import host_port, positive_int, profile

log = logging.getLogger("arcsmm.controller")
ACCEPT_POLL_S = 0.2      # how often a waiting controller looks for SIGTERM / SIGINT
# Connections are served one after another. One that has sent no complete script for this long
# gives up its turn when another client is waiting, so a client that connects and stays silent
# (or sends a byte a second) cannot keep every other upload out.
TURN_S = 5.0


def add_controller_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--listen", type=host_port, default=("127.0.0.1", SCRIPT_PORT), metavar="H:P",
                        help=f"where to take scripts (default: 127.0.0.1:{SCRIPT_PORT}; port 0 picks a free one)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--target", type=host_port, metavar="H:P",
                       help="the vision system the programs talk to (wall clock; default: the simulated one)")
    where.add_argument("--scene", default="demo",
                       help="the simulated vision system's scene: demo, certification or a path (default: %(default)s)")
    parser.add_argument("--profile", type=profile, default="2.2",
                        help="interface version of the simulated vision system (default: %(default)s)")
    parser.add_argument("--controller", metavar="VARIANT", default="strict",
                        help="how the simulated controller answers what AUBO's documents leave open "
                             "(docs/arcs-runtime.md): strict (default), codes, raising, NAME:axis=value,...")
    parser.add_argument("--trace", metavar="OUT.mcap", default="arcsmm-controller.mcap",
                        help="script N's trace is OUT.N.mcap (default: %(default)s)")
    parser.add_argument("--cycles", type=positive_int, default=2, metavar="N",
                        help="stop a program when it starts cycle N + 1, as `run` does for a job that loops "
                             "forever (default: %(default)s)")
    parser.add_argument("--scripts", type=positive_int, metavar="N",
                        help="exit after N scripts (default: serve until SIGINT / SIGTERM)")
    parser.add_argument("-q", "--quiet", action="store_true", help="print each program's summary only")


def controller_main(args: argparse.Namespace) -> int:
    from ..conformance.arcs.runtime import ArcsRuntime
    from ..conformance.scene_files import load_scene
    from .run import Bench, controller_variants, execute, run_budgets

    variants = controller_variants(args.controller)
    if len(variants) != 1:
        raise UsageError("--controller: a controller is one variant (all is for run and certify)")
    scene = None if args.target else load_scene(args.scene)
    listen_host, listen_port = args.listen
    try:
        listener = socket.create_server((listen_host, listen_port),
                                        family=socket.AF_INET6 if ":" in listen_host else socket.AF_INET)
    except OSError as exc:
        raise UsageError(f"--listen {format_address(listen_host, listen_port)}: {exc.strerror or exc}") from None
    stop = threading.Event()
    for sig in stop_signals():
        signal.signal(sig, lambda *_: stop.set())
    bench = Bench.start(scene, args.profile, args.target)
    runtime = ArcsRuntime((bench.host, bench.port), clock=bench.clock, realtime=bench.realtime,
                          controller=variants[0], budgets=run_budgets(None, None, bench.realtime))
    worst, count = EXIT_OK, 0
    try:
        listener.settimeout(ACCEPT_POLL_S)
        print(f"listening on {format_address(*listener.getsockname()[:2])}", flush=True)
        while not stop.is_set() and (args.scripts is None or count < args.scripts):
            try:
                conn, peer = listener.accept()
            except socket.timeout:
                continue
            log.info("script client %s connected", format_address(*peer[:2]))
            with conn:
                for script in _scripts(conn, stop, lambda: _waiting(listener)):
                    count += 1
                    name = f"script{count}"
                    try:
                        result = execute(script, None, name, args.profile, trace_path=_trace_path(args.trace, count),
                                         cycles=args.cycles, bench=bench, runtime=runtime,
                                         live=None if args.quiet else sys.stdout)
                    except UsageError as exc:      # a script that does not compile: the next may
                        print(f"arcsmm: {name}: {exc}", file=sys.stderr, flush=True)
                        worst = max(worst, EXIT_FINDINGS)
                    else:
                        sys.stdout.write(result.summary.render())
                        sys.stdout.flush()
                        worst = max(worst, result.exit_code)
                    if args.scripts is not None and count >= args.scripts:
                        break
    finally:
        listener.close()
        bench.stop()
    return worst


def _waiting(listener: socket.socket) -> bool:
    """Whether another client has connected and waits to be accepted."""
    return bool(select.select([listener], [], [], 0)[0])


def _scripts(conn: socket.socket, stop: threading.Event, others_waiting=lambda: False):
    """The scripts of one connection, as they complete (text; bytes that are not UTF-8 are
    refused with one line and the connection is dropped). A connection that has completed no
    script for TURN_S while ``others_waiting()`` is closed with one line."""
    framer = ScriptFramer()
    conn.settimeout(ACCEPT_POLL_S)
    turn_started = time.monotonic()
    while not stop.is_set():
        if time.monotonic() - turn_started > TURN_S and others_waiting():
            print(f"arcsmm: controller: no complete script in {TURN_S:g} s while another client waits; "
                  "connection closed", file=sys.stderr, flush=True)
            return
        try:
            data = conn.recv(65536)
        except socket.timeout:
            continue
        except OSError:
            return
        if not data:
            if framer.pending:
                log.warning("the client closed with %d bytes of a script not ended by \\r\\n\\r\\n", framer.pending)
            return
        try:
            scripts = framer.feed(data)
        except ScriptError as exc:
            print(f"arcsmm: controller: {exc}; connection dropped", file=sys.stderr, flush=True)
            return
        for raw in scripts:
            try:
                text = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                print(f"arcsmm: controller: a script that is not UTF-8 text (byte {exc.start}); connection dropped",
                      file=sys.stderr, flush=True)
                return
            yield text
            turn_started = time.monotonic()     # the script has run: the connection's turn starts anew


def _trace_path(given: str, n: int) -> str:
    path = Path(given)
    return str(path.with_name(f"{path.stem}.{n}{path.suffix or '.mcap'}"))
