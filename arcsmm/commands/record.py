"""``arcsmm record``: the recording proxy as a long-running process (arguments, trace, signals).

Opens the trace with the metadata the wire cannot tell (profile, batch limit), prints exactly
one ready line on stdout, serves until SIGINT/SIGTERM and then closes the trace: nothing lost.
"""
from __future__ import annotations

import argparse
import logging
import sys

from arcsmm.errors import EXIT_USAGE, UsageError

from ..conformance.net.server import format_address
from ..conformance.trace.format import MAX_PER_REPLY_RANGE
from .arguments import host_port, profile

log = logging.getLogger("arcsmm.record")


def max_per_reply_type(text: str) -> int:
    low, high = MAX_PER_REPLY_RANGE
    if not text.isdigit() or not low <= int(text) <= high:
        raise argparse.ArgumentTypeError(f"expected an integer {low}-{high}, got {text!r}")
    return int(text)


def add_record_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``arcsmm record`` (docs/contracts.md's command-line contract)."""
    parser.add_argument("--listen", type=host_port, required=True, metavar="H:P",
                        help="address the robot connects to (port 0 picks a free one)")
    parser.add_argument("--upstream", type=host_port, required=True, metavar="H:P",
                        help="the vision system to relay to")
    parser.add_argument("-o", "--output", required=True, metavar="OUT.mcap", help="trace to write")
    parser.add_argument("--profile", type=profile, default="2.2",
                        help="interface version of the cell, for the trace metadata (default: %(default)s)")
    parser.add_argument("--max-per-reply", type=max_per_reply_type, default=20, metavar="N",
                        help="the vision system's batch limit (1-30), for the trace metadata "
                             "(default: %(default)s)")
    from ..conformance.trace.split import add_split_arguments
    add_split_arguments(parser)
    parser.add_argument("-v", "--verbose", action="store_true", help="log every connection")


UPSTREAM_PROBE_S = 1.0   # how long the start-up look at the upstream may take


def _upstream_problem(host: str, port: int) -> str | None:
    """Why the upstream cannot be reached now (one connection, closed at once), or None."""
    import socket
    try:
        with socket.create_connection((host, port), timeout=UPSTREAM_PROBE_S):
            return None
    except socket.timeout:
        return f"no answer within {UPSTREAM_PROBE_S:g} s"
    except OSError as exc:
        return exc.strerror or str(exc)


def record_main(args: argparse.Namespace) -> int:
    """Run the proxy until SIGINT/SIGTERM; exit 0 with the trace closed."""
    from ..conformance.capture.proxy import RecordingProxy
    from ..conformance.net.server import listen_error, run_until_signalled
    from ..conformance.trace.format import TraceMetadata
    from ..conformance.trace.split import describe_paths, gone_paths, open_recording, written_paths

    from ..conformance.net.server import is_loopback

    listen_host, listen_port = args.listen
    upstream_host, upstream_port = args.upstream
    if not is_loopback(listen_host):
        print(f"arcsmm: warning: listening on {format_address(listen_host, listen_port)}, beyond loopback: "
              "any host that reaches this one can connect and be recorded", file=sys.stderr)
    problem = _upstream_problem(upstream_host, upstream_port)
    if problem is not None:
        print(f"arcsmm: warning: the upstream {format_address(upstream_host, upstream_port)} does not answer "
              f"({problem}); robots that connect are reset until it does", file=sys.stderr)
    meta = TraceMetadata(source="recorder", vision_endpoint=format_address(upstream_host, upstream_port),
                         interface_version=args.profile, max_per_reply=str(args.max_per_reply))
    trace = open_recording(args.output, meta, split_size=args.split_size, split_every_s=args.split_every)
    proxy = RecordingProxy(listen_host, listen_port, upstream_host, upstream_port, trace)

    def ready(bound: tuple[str, int]) -> None:
        print(f"listening on {format_address(*bound)}", flush=True)
        log.info("relaying to %s, recording to %s", proxy.upstream, args.output)

    try:
        run_until_signalled(proxy, ready)  # same start/close shape as VisionServer
    except OSError as exc:
        raise UsageError(listen_error(listen_host, listen_port, exc)) from None
    finally:
        try:
            trace.close()
        except OSError as exc:     # the last chunk or the summary: the trace is cut there
            proxy.stats.record_errors += 1
            proxy.stats.first_record_error = proxy.stats.first_record_error or str(exc)
    paths = describe_paths(written_paths(trace, args.output))
    stats = proxy.stats
    gone = gone_paths(trace, args.output)
    if gone:
        print(f"arcsmm: error: the trace is lost: {describe_paths(gone)} was removed while recording "
              f"({stats.connections} connection(s) relayed)", file=sys.stderr)
        return EXIT_USAGE
    if stats.record_errors:
        # Relaying went on; the trace did not: say so, and never with exit 0.
        print(f"arcsmm: error: the trace is incomplete: {stats.record_errors} record(s) could not be written "
              f"({stats.first_record_error}); what was recorded before that is in {paths}, which checks as "
              "TRUNCATED", file=sys.stderr)
        return EXIT_USAGE
    print(f"arcsmm: trace written to {paths} ({stats.connections} connection(s))", file=sys.stderr)
    return 0
