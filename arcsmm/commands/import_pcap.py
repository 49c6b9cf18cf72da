"""``arcsmm import-pcap FILE.pcap -o OUT.mcap``: a TCP capture -> a trace (conformance/capture/pcap_import.py)."""
from __future__ import annotations

import argparse
import sys

from ..conformance.capture.pcap_file import CaptureError
from ..conformance.capture.pcap_import import DEFAULT_PORT, import_capture
from ..errors import UsageError
from .arguments import profile
from .record import max_per_reply_type


def _port(text: str) -> int:
    if not text.isdigit() or not 1 <= int(text) <= 65535:
        raise argparse.ArgumentTypeError(f"expected a TCP port 1-65535, got {text!r}")
    return int(text)


def add_import_pcap_arguments(parser: argparse.ArgumentParser) -> None:
    """The arguments of ``arcsmm import-pcap`` (docs/contracts.md's command-line contract)."""
    parser.add_argument("capture", metavar="FILE.pcap", help="a pcap or pcapng capture")
    parser.add_argument("-o", "--output", required=True, metavar="OUT.mcap", help="trace to write")
    parser.add_argument("--port", type=_port, default=DEFAULT_PORT,
                        help="the vision system's TCP port; the side on it is the vision system "
                             "(default: %(default)s)")
    parser.add_argument("--profile", type=profile, default="2.2",
                        help="interface version, for the trace metadata (default: %(default)s)")
    parser.add_argument("--max-per-reply", type=max_per_reply_type, default=20, metavar="N",
                        help="the vision system's batch limit, for the trace metadata (default: %(default)s)")


def import_pcap_main(args: argparse.Namespace) -> int:
    from ..input_files import read_input
    from ..output_files import refuse_inputs, replacing
    refuse_inputs(args.output, {"capture": args.capture})
    capture = read_input(args.capture, "capture", ("capture", "other"), "a pcap or pcapng capture")
    try:
        # Whole or not at all: a full disk leaves the file that was there, and no part of a trace.
        with replacing(args.output) as path:
            result = import_capture(capture, path, port=args.port, profile=args.profile,
                                    max_per_reply=args.max_per_reply,
                                    warn=lambda text: print(f"arcsmm: warning: {text}", file=sys.stderr))
    except CaptureError as exc:
        raise UsageError(f"{args.capture}: {exc}") from None
    print(f"arcsmm: {result.connections} connection(s), {result.frames} frame(s) from {result.packets} "
          f"packet(s) written to {args.output}", file=sys.stderr)
    return 0
