"""``arcsmm replay``: arguments, output and exit status around ``replay/session.py`` (mirrors commands/check.py).

Expected failures (not a trace, unreachable peer, port in use, unwritable output) are one line
and exit 2; the report goes through report/formats.py (text / JSON / JUnit, ``-o``); exit 0/1/3 as
rules.md. No replay logic here.
"""
from __future__ import annotations

import argparse
import logging
import math
import sys

from arcsmm.errors import UsageError

from ..conformance.report.formats import FORMATS, Report, write_report
from ..conformance.net.server import format_address, is_loopback, listen_error
from .arguments import host_port, positive_float

log = logging.getLogger("arcsmm.replay")

DEFAULT_TIMEOUT_S = 10.0   # like certify: a real vision system may take seconds to answer a fetch


def _tolerance(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number (mm / deg), got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError("must be a finite number >= 0")
    return value


def add_replay_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare ``replay``'s arguments (docs/contracts.md's command line) on a (sub)parser."""
    parser.add_argument("trace", metavar="TRACE.mcap", help="the recorded conversation")
    side = parser.add_mutually_exclusive_group(required=True)
    side.add_argument("--against", type=host_port, metavar="H:P",
                      help="play the recorded robot side to the vision system at H:P and compare its answers")
    side.add_argument("--serve", type=host_port, metavar="H:P",
                      help="listen on H:P and play the recorded vision side to the robot client that connects "
                           "(port 0 picks a free one); prints `listening on <ip>:<port>` when ready")
    parser.add_argument("--fast", action="store_true",
                        help="--against: send each request as soon as the previous answer arrived "
                             "(default: the recorded pauses, each at most 30 s)")
    parser.add_argument("--tolerance", type=_tolerance, metavar="T",
                        help="compare pose positions and joints within T (mm / deg) and orientations as "
                             "rotations within T deg (default: exact values)")
    parser.add_argument("--timeout", type=positive_float, metavar="S",
                        help=f"--against: seconds to wait for each answer (default: {DEFAULT_TIMEOUT_S:g})")
    parser.add_argument("--idle-timeout", type=positive_float, metavar="S",
                        help="--serve: end after S seconds without a connection or a request "
                             "(default: wait for the client or SIGINT/SIGTERM)")
    parser.add_argument("--trace", dest="trace_out", metavar="OUT.mcap",
                        help="write the new conversation to this trace")
    parser.add_argument("--strict", action="store_true", help="SHOULD violations and a truncated recording "
                        "fail (exit 1)")
    parser.add_argument("--format", choices=FORMATS, default="text", help="report format (default: %(default)s)")
    parser.add_argument("-o", "--output", metavar="FILE", help="write the report here (default: stdout)")
    parser.add_argument("-v", "--verbose", action="store_true", help="log divergences as they happen")
    parser.set_defaults(handler=replay_main)


def replay_main(args: argparse.Namespace) -> int:
    """Run one replay; returns the exit status (raises UsageError for bad input: exit 2)."""
    _check_combination(args)   # before the imports below (scipy): a usage error is answered at once
    from ..input_files import expect
    expect(args.trace, ("trace", "other"), "an MCAP trace")
    from ..output_files import refuse_inputs
    refuse_inputs(args.output, {"trace replayed": args.trace, "--trace file": args.trace_out})
    refuse_inputs(args.trace_out, {"trace replayed": args.trace})
    from ..conformance.replay.session import (
        AgainstOptions,
        ServeOptions,
        TraceUnwritable,
        replay_against,
        replay_serve,
    )
    from ..conformance.net.client import TargetUnreachable
    from ..conformance.trace.reader import TraceRefused

    try:
        if args.against is not None:
            host, port = args.against
            target = format_address(host, port)
            options = AgainstOptions(host, port, fast=args.fast, tolerance=args.tolerance, timeout=args.timeout or DEFAULT_TIMEOUT_S)
            result = replay_against(args.trace, options, args.trace_out)
        else:
            host, port = args.serve
            target = format_address(host, port)
            if not is_loopback(host):
                log.warning("binding to %s: the replayed vision system is reachable from other hosts", host)
            bound: list[str] = []

            def ready(address: tuple[str, int]) -> None:
                bound.append(format_address(*address))
                print(f"listening on {bound[0]}", flush=True)

            options_s = ServeOptions(host, port, tolerance=args.tolerance, idle_timeout=args.idle_timeout)
            try:
                result = replay_serve(args.trace, options_s, args.trace_out, on_ready=ready)
            except OSError as exc:
                if bound:
                    raise UsageError(f"cannot write trace {args.trace_out}: {exc.strerror or exc}") from None
                raise UsageError(listen_error(host, port, exc)) from None
            target = bound[0] if bound else target
    except (TraceRefused, TraceUnwritable, TargetUnreachable) as exc:
        raise UsageError(str(exc)) from None
    except OSError as exc:   # the new trace's file (or its directory) cannot be written
        raise UsageError(f"cannot write trace {args.trace_out or '(temporary file)'}: "
                         f"{exc.strerror or exc}") from None
    for note in result.notes:
        print(f"arcsmm: note: {note}", file=sys.stderr)
    if result.trace_path:
        print(f"arcsmm: new conversation written to {result.trace_path}", file=sys.stderr)
    report = Report([result.run], result.profile, args.strict,
                    args.command_line, target=target)
    try:
        write_report(report, args.format, args.output)
    except OSError as exc:
        raise UsageError(f"cannot write report {args.output}: {exc.strerror or exc}") from None
    return report.exit_code()


def _check_combination(args: argparse.Namespace) -> None:
    if args.serve is not None and (args.fast or args.timeout is not None):
        raise UsageError("--fast and --timeout apply to --against only")
    if args.against is not None and args.idle_timeout is not None:
        raise UsageError("--idle-timeout applies to --serve only")


