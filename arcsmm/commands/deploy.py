"""``arcsmm deploy``: send a program (or a job's generated program) to a controller over AUBO's
script protocol (docs/spec/arcs-api.md §4): TCP port 30002, the script's text, then ``\\r\\n\\r\\n``.

The text goes in the script shape of AUBO's guide (``return function(api) ... end``; a plain program
is wrapped), with its line ends normalised, compiled as Lua 5.3 first. Whatever the controller
answers within ``--wait`` seconds is shown on stderr; what it means is not documented.
"""
from __future__ import annotations

import argparse
import socket
import sys

from arcsmm.errors import EXIT_OK, UsageError

from ..conformance.arcs.script_protocol import SCRIPT_PORT, ScriptError, frame_script, has_script_shape, script_shape
from ..conformance.net.server import format_address
from .arguments import non_negative_float, positive_float

REPLY_BYTES = 64 * 1024   # what is shown of the controller's answer


def robot_address(text: str) -> tuple[str, int]:
    """``HOST``, ``HOST:PORT``, ``[v6]`` or ``[v6]:PORT``; the script protocol's port by default."""
    from .arguments import host_port
    body = text.strip()
    if body.startswith("[") and "]:" in body or body.count(":") == 1:
        host, port = host_port(body)
        if port == 0:
            raise argparse.ArgumentTypeError("port 0 is no controller's port")
        return host, port
    host = body.strip("[]")            # no port, or a bare IPv6 address
    if not host:
        raise argparse.ArgumentTypeError(f"expected HOST[:PORT], got {text!r}")
    return host, SCRIPT_PORT


def add_deploy_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("program", metavar="PROGRAM.lua|JOB.yaml",
                        help="a Lua program, or a job spec whose program is generated first")
    parser.add_argument("--robot", required=True, type=robot_address, metavar="HOST[:PORT]",
                        help=f"the controller (port {SCRIPT_PORT}, AUBO's script protocol, unless given)")
    parser.add_argument("--library-mode", choices=("embed", "external"), default="embed",
                        help="for a job: how its program carries the mm_* library (default: %(default)s)")
    parser.add_argument("--timeout", type=positive_float, default=5.0, metavar="S",
                        help="give up connecting or sending after S seconds (default: %(default)s)")
    parser.add_argument("--wait", type=non_negative_float, default=1.0, metavar="S",
                        help="show what the controller answers within S seconds of the send (default: "
                             "%(default)s)")


def deploy_main(args: argparse.Namespace) -> int:
    from ..conformance.arcs.lua_compile import compile_error
    from ..conformance.protocol.framing import show_frame
    from .run import _load_program

    program, _spec, name = _load_program(args.program, args.library_mode)
    shaped = has_script_shape(program)
    script = script_shape(program)
    # The program as written first, so an error names its own line, not the wrapped script's.
    problem = compile_error(program, f"{name}.lua")
    if problem is not None:
        raise UsageError(f"{args.program}: does not compile as Lua 5.3: {problem}")
    problem = compile_error(script, f"{name}.lua")
    if problem is not None:    # e.g. `...` at the top of a chunk, which a function(api) body has not
        raise UsageError(f"{args.program}: compiles, but not as the body of return function(api) ... end "
                         f"(the script shape, arcs-api.md §4): {problem}")
    try:
        data = frame_script(script)
    except ScriptError as exc:
        raise UsageError(f"{args.program}: {exc}") from None
    host, port = args.robot
    where = format_address(host, port)
    try:
        sock = socket.create_connection((host, port), timeout=args.timeout)
    except socket.timeout:
        raise UsageError(f"--robot {where}: no connection within {args.timeout:g} s") from None
    except OSError as exc:
        raise UsageError(f"--robot {where}: cannot connect: {exc.strerror or exc}") from None
    try:
        with sock:
            sock.sendall(data)
            print(f"sent {args.program} to {where} over AUBO's script protocol: {len(data)} bytes, "
                  f"{'in its own script shape' if shaped else 'wrapped in return function(api) ... end'}",
                  flush=True)
            answer = _read_answer(sock, args.wait)
    except socket.timeout:
        raise UsageError(f"--robot {where}: the script could not be sent within {args.timeout:g} s") from None
    except OSError as exc:
        raise UsageError(f"--robot {where}: cannot send the script: {exc.strerror or exc}") from None
    if answer:
        # Each line as a finding shows a frame: printable ASCII as it is, any other byte as \xNN.
        for line in answer.strip().split(b"\n"):
            shown = show_frame(line.rstrip(b"\r"))
            print(f"arcsmm: {where} answered: {shown}", file=sys.stderr)
    return EXIT_OK


def _read_answer(sock: socket.socket, wait_s: float) -> bytes:
    """What the controller sends within ``wait_s`` (or until it closes)."""
    if wait_s <= 0:
        return b""
    sock.settimeout(wait_s)
    out = bytearray()
    try:
        while len(out) < REPLY_BYTES:
            chunk = sock.recv(4096)
            if not chunk:
                break
            out.extend(chunk)
    except (socket.timeout, OSError):
        pass
    return bytes(out)
