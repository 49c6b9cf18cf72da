"""``arcsmm``: one subcommand per user task (docs/contracts.md, "The command line").

This module only parses arguments and maps outcomes to exit statuses; the work lives in
the packages. Every expected failure is one line on stderr and exit 2 (a missing or broken
dependency among them: the line names the package to install); an unexpected one is exit 3
(set ARCSMM_DEBUG=1 for the traceback).
"""
from __future__ import annotations

import argparse
import difflib
import errno
import importlib
import logging
import os
import shlex
import sys
import traceback
from typing import Callable, Iterable, Sequence

from . import __version__
from .commands import arguments
from .errors import EXIT_INTERNAL, EXIT_USAGE, BadInput, UsageError, dependency_error

Handler = Callable[[argparse.Namespace], int]


# --------------------------------------------------------------------------- handlers
def _cmd_serve(args: argparse.Namespace) -> int:
    from .commands.serve import serve_main
    return serve_main(args)


def _cmd_demo(args: argparse.Namespace) -> int:
    from .commands.demo import demo_main
    return demo_main(args)


def _cmd_run(args: argparse.Namespace) -> int:
    from .commands.run import run_main
    return run_main(args)


def _epoch(text: str) -> int:
    from .commands.run import parse_epoch
    return parse_epoch(text)


def _cmd_info(args: argparse.Namespace) -> int:
    from .commands.info import info_main
    from .input_files import expect
    expect(args.trace, ("trace", "other"), "an MCAP trace")
    return info_main(args.trace, args.format)


def _cmd_completion(args: argparse.Namespace) -> int:
    from .commands.completion import completion_script
    sys.stdout.write(completion_script(args.shell, build_parser()))
    return 0


def _cmd_schema(args: argparse.Namespace) -> int:
    from .commands.schema import schema_text
    sys.stdout.write(schema_text(args.which))
    return 0


# ----------------------------------------------------------------------------- parser
# Commands whose arguments are declared by their own module: name -> (module, declaring function,
# handler set here or None when the declaring function sets it, help, description).
_MODULE_COMMANDS: dict[str, tuple[str, str, str | None, str, str]] = {
    "check": ("arcsmm.commands.check", "add_check_arguments", None,
              "check traces against the rule catalogue (spec/rules.md)",
              "Read each trace in file order, pair requests with responses, track the vision system's state "
              "across connections and judge every rule of the catalogue per the trace's profile. Exit 0 when "
              "every run passes, 1 when one fails, 2 for a trace that cannot be read, 3 for an internal error."),
    "replay": ("arcsmm.commands.replay", "add_replay_arguments", None,
               "play a trace's robot side to a vision system (--against) or its vision side to a robot "
               "(--serve) and report where the new conversation differs",
               "--against H:P sends the recorded requests to a live vision system and compares each answer "
               "with the recorded one; --serve H:P answers a robot client under test with the recorded responses "
               "and reports where its requests diverge. Both check the new conversation against the rules."),
    "record": ("arcsmm.commands.record", "add_record_arguments", "record_main",
               "a transparent TCP proxy between robot and vision system that records both directions to MCAP",
               "Listen for the robot, relay every byte unchanged to the vision system and back, and record each "
               "frame and connection event. Prints `listening on <ip>:<port>` when ready; SIGINT/SIGTERM close "
               "the trace and exit 0."),
    "import-pcap": ("arcsmm.commands.import_pcap", "add_import_pcap_arguments", "import_pcap_main",
                    "turn a pcap/pcapng capture into a trace",
                    "Reassemble each TCP stream by sequence number, split it into frames on \\r, assign "
                    "directions by the vision system's port, keep the capture times and attach the original "
                    "capture."),
    "deploy": ("arcsmm.commands.deploy", "add_deploy_arguments", "deploy_main",
               "send a program (or a job's program) to an AUBO controller over its script protocol "
               "(port 30002)",
               "Send PROGRAM.lua, or the program generated from JOB.yaml, to the controller at --robot over AUBO's "
               "script protocol (docs/spec/arcs-api.md section 4): in the script shape of AUBO's guide "
               "(return function(api) ... end; a plain program is wrapped), line ends normalised, compiled as "
               "Lua 5.3 first, followed by \\r\\n\\r\\n. Prints what it sent and where. Exit 0 sent; 2 for a "
               "program that does not compile or a controller that cannot be reached. `arcsmm controller` is "
               "a simulated controller to try it on."),
    "controller": ("arcsmm.commands.controller", "add_controller_arguments", "controller_main",
                   "a simulated ARCS controller on AUBO's script protocol: runs every script it is sent",
                   "Listen on AUBO's script protocol (default 127.0.0.1:30002) and run each script received "
                   "(text then \\r\\n\\r\\n) in the simulated ARCS runtime against the simulated vision system "
                   "(--scene) or --target, recording and checking each as `arcsmm run` does (script N's trace: "
                   "OUT.N.mcap) and printing its summary. One runtime serves every script, one connection after "
                   "another. Prints `listening on <ip>:<port>` when ready; SIGINT / SIGTERM end it after the "
                   "script under way. Exit 0 when every script passed, 1 otherwise."),
    "certify": ("arcsmm.commands.certify", "add_certify_arguments", None,
                "run the certification catalogue against a vision system (--target) or a robot-side mm_* "
                "library (--library); --merge reports into a matrix",
                "Run the catalogued certification cases (spec/certification.md) against one side of the "
                "interface: --target H:P is a vision system set up with the certification fixture (arcsmm plays "
                "the robot), --library FILE.lua a robot-side mm_* library in the simulated ARCS runtime (arcsmm "
                "plays the vision system). A progress line per case on stderr, then a table. Exit 0 when no case "
                "failed (with --strict: none NON_STRICT), 1 when one did, 2 for bad arguments or an unreachable "
                "target, 3 for a harness error. How to build the fixture and publish a certificate: "
                "docs/certification.md."),
}


def build_parser(selected: str | None = None) -> argparse.ArgumentParser:
    """The parser; ``selected`` (the command in argv, "" for none) declares only that command's
    arguments among those declared by their own modules (None: all of them)."""
    from .conformance.trace.split import add_split_arguments   # light: parsing only, no mcap
    parser = arguments.OneLineParser(
        prog="arcsmm",
        description="Generate AUBO ARCS robot programs for the Mech-Mind Standard Interface, and record, "
                    "check, replay and certify robot <-> vision conversations.",
        epilog="Exit status: 0 success, 1 failing findings, 2 bad input or usage, 3 internal error.\n"
               "Start with `arcsmm demo`.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"arcsmm {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=arguments.OneLineParser)

    p = sub.add_parser("demo", help="the main job on embedded defaults: generate a sample pick program, run it "
                                    "against the simulated vision system, record and check the trace",
                       description="Generate the ARCS program of the sample vision_pick job, run it in the "
                                   "simulated ARCS runtime (real Lua 5.3) against the simulated vision system "
                                   "(scene `demo`, in-process on a free loopback port), record the trace, check "
                                   "it against the rules, and print the conversation and a summary.")
    p.add_argument("--trace", default="arcsmm-demo.mcap", metavar="OUT.mcap",
                   help="where to write the trace (default: %(default)s)")
    p.add_argument("--program", default="arcsmm-demo.lua", metavar="OUT.lua",
                   help="where to write the generated program (default: %(default)s)")
    p.set_defaults(handler=_cmd_demo)

    p = sub.add_parser("serve", help="the simulated vision system (loopback by default)",
                       description="Serve the reference vision system over TCP. Prints exactly one line on "
                                   "stdout when ready: `listening on <ip>:<port>`; logs go to stderr. "
                                   "SIGINT / SIGTERM close the trace and exit 0.")
    p.add_argument("--scene", default="demo", help="built-in scene (demo, certification) or a YAML/JSON path "
                                                   "(default: %(default)s)")
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default: %(default)s)")
    p.add_argument("--port", type=arguments.port, default=50000, help="port; 0 picks a free one (default: %(default)s)")
    p.add_argument("--profile", type=arguments.profile, default="2.2", help="interface version (default: %(default)s)")
    p.add_argument("--trace", metavar="OUT.mcap", help="record every frame and connection event to this MCAP file")
    add_split_arguments(p, "--trace")
    p.add_argument("--idle-timeout", type=arguments.positive_float, metavar="S",
                   help="close a connection idle for S seconds (default: never, like a real vision system)")
    p.add_argument("-v", "--verbose", action="store_true", help="log every frame")
    p.set_defaults(handler=_cmd_serve)

    # generate / lint own their argument parsers (arcsmm/commands/generate.py); listed here for --help.
    sub.add_parser("generate", add_help=False,
                   help="render an ARCS Lua program from a job spec: generate JOB.yaml [-o OUT.lua] "
                        "[--library-mode embed|external] [--shape plain|script]")
    sub.add_parser("lint", add_help=False,
                   help="compile a program as Lua 5.3 and lint it with luacheck when installed")

    p = sub.add_parser("run", help="execute a job or program in the simulated ARCS runtime against the "
                                   "simulated vision system, record and check the trace",
                       description="Generate the program (for a job spec), start the simulated vision system "
                                   "in-process (or use --target), run the program in a real Lua 5.3 with the "
                                   "ARCS API simulated on one clock, record every frame and program event, check "
                                   "the trace and print a summary. The verdict is the job's: exit 0 only when the "
                                   "program finished and the trace passes; 1 for a halt (the job's own on_error "
                                   "policy included), a Lua error or a failing trace; 2 for bad input; 3 when the "
                                   "program exceeded its budget.")
    p.add_argument("program", metavar="JOB.yaml|PROGRAM.lua")
    p.add_argument("--scene", help="built-in scene (demo, certification) or a path (default: the demo scene "
                                   "under the job's project IDs)")
    p.add_argument("--trace", metavar="OUT.mcap", help="where to write the trace (default: NAME.mcap)")
    add_split_arguments(p)
    p.add_argument("--cycles", type=arguments.positive_int, metavar="N",
                   help="cycles to run when the job loops forever (default: 2)")
    p.add_argument("--target", type=arguments.host_port, metavar="H:P",
                   help="talk to this vision system instead of the simulated one (wall clock)")
    p.add_argument("--realtime", action="store_true", help="use the wall clock against the simulated server")
    p.add_argument("--profile", type=arguments.profile, default="2.2",
                   help="interface version for a .lua program (a job names its own; default: %(default)s)")
    p.add_argument("--library-mode", choices=("embed", "external"), default="embed",
                   help="how the generated program carries the mm_* library (default: %(default)s)")
    p.add_argument("--max-instructions", type=arguments.positive_int, metavar="N", default=200_000_000,
                   help="stop a runaway program after N Lua instructions, exit 3 (default: %(default)s)")
    p.add_argument("--max-wall-seconds", type=arguments.positive_float, metavar="S",
                   help="stop a program still running after S seconds of real time, exit 3: a runaway whose "
                        "instructions are each slow, which the instruction count cannot see (default: 600 on "
                        "the simulated clock, none with --realtime or --target)")
    p.add_argument("--controller", metavar="VARIANT", default="strict",
                   help="how the simulated controller answers what AUBO's documents leave open (what "
                        "socketOpen returns, whether socketHasConnected exists, ...; docs/arcs-runtime.md): "
                        "strict (default: the strictest reading), codes, raising, NAME:axis=value,... for one "
                        "reading changed, or all to run once under each (traces NAME.VARIANT.mcap)")
    p.add_argument("--epoch", type=_epoch, metavar="TIME",
                   help="where the simulated clock starts: nanoseconds since 1970 or an ISO 8601 date "
                        "(default: now, so a viewer shows today's date; ARCSMM_EPOCH sets it too)")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="do not show the program's log (textmsg lines, stamped with the run's clock) and, "
                        "on the wall clock, its mm_* calls while it runs; print the summary only")
    p.set_defaults(handler=_cmd_run)

    for name, (module, declare, handler, help_text, description) in _MODULE_COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=description)
        # Only the command asked for loads its module (and the checker, mcap, YAML ... behind it):
        # `arcsmm serve` must not pay for `certify`'s imports at every start.
        if selected is None or selected == name:
            mod = importlib.import_module(module)
            getattr(mod, declare)(p)
            if handler is not None:
                p.set_defaults(handler=getattr(mod, handler))

    p = sub.add_parser("info", help="connections, frames, commands, status codes and time span of a trace",
                       description="What a trace holds, without judging it: its metadata, connections, frames "
                                   "per direction, commands and status codes seen, time span, and whether the "
                                   "file is complete (a truncated or damaged one is read as far as it goes). "
                                   "`arcsmm check` judges it against the rules.",
                       epilog="Example: arcsmm info cell.mcap --format json | jq .connections")
    p.add_argument("trace", metavar="TRACE.mcap", help="the trace to describe")
    p.add_argument("--format", choices=("text", "json"), default="text",
                   help="text for people (default), json for scripts (path, metadata, connections, frames, "
                        "time_span, problems, ...)")
    p.set_defaults(handler=_cmd_info)

    p = sub.add_parser("schema", help="print a published JSON Schema (job specs, scenes)",
                       description="Print the JSON Schema that job specs or scenes are validated against, for "
                                   "an editor (VS Code's and the YAML language server's schema support) or CI.",
                       epilog="Example: arcsmm schema job > job.schema.json, then in a job spec's first line: "
                              "# yaml-language-server: $schema=job.schema.json")
    p.add_argument("which", metavar="job|scene", choices=("job", "scene"),
                   help="job: a job spec for generate / run; scene: a scene for --scene")
    p.set_defaults(handler=_cmd_schema)

    p = sub.add_parser("completion", help="print a shell completion script (bash, zsh, fish)",
                       description="Print the completion script for SHELL, generated from this command line. "
                                   "bash: `source <(arcsmm completion bash)` (or save it to "
                                   "~/.local/share/bash-completion/completions/arcsmm); zsh: save it as _arcsmm "
                                   "on $fpath; fish: save it as ~/.config/fish/completions/arcsmm.fish.")
    p.add_argument("shell", choices=("bash", "zsh", "fish"))
    p.set_defaults(handler=_cmd_completion)
    return parser


def _did_you_mean(words: Sequence[str], known: Iterable[str]) -> str:
    """``; did you mean --scene?`` naming the closest known word to each of ``words``, else ""."""
    close = [match for word in words for match in difflib.get_close_matches(word, list(known), n=1)]
    return f"; did you mean {', '.join(close)}?" if close else ""


def _commands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    """The parser's commands, name -> subparser (argparse keeps them on its subparsers action)."""
    return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices


def _parse(parser: argparse.ArgumentParser, argv: list[str], command: str) -> argparse.Namespace:
    """parse_args, with "did you mean" for an unknown command or option (argparse's own error,
    usage line and exit 2 otherwise)."""
    commands = _commands(parser)
    if command and command not in commands:
        parser.error(f"unknown command {command!r} (`arcsmm --help` lists them){_did_you_mean([command], commands)}")
    args, extras = parser.parse_known_args(argv)
    if extras:
        target = commands.get(getattr(args, "command", None) or "", parser)
        options = [o for action in target._actions for o in action.option_strings]
        unknown = [e.split("=", 1)[0] for e in extras if e.startswith("-")]
        target.error(f"unrecognized arguments: {' '.join(extras)}{_did_you_mean(unknown, options)}")
    return args


# Subcommands whose package parses its own arguments: argv after the name goes there whole.
_DELEGATED = {
    "generate": ("arcsmm.commands.generate", "generate_main"),
    "lint": ("arcsmm.commands.generate", "lint_main"),
}


def main(argv: Sequence[str] | None = None) -> int:
    # A path that is not UTF-8 (or any text the terminal's encoding lacks) is shown escaped, never
    # an encoding error: stdout is strict by default, stderr already escapes.
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            try:
                reconfigure(errors="backslashreplace")
            except (ValueError, OSError):   # a closed or detached stream: leave it
                pass
    # Started with a standard stream closed (`arcsmm info t.mcap >&-`): Python has None there.
    # Such output goes nowhere, as to a closed descriptor; the files a command writes still do.
    if sys.stdout is None:
        sys.stdout = open(os.devnull, "w", encoding="utf-8")
    if sys.stderr is None:
        sys.stderr = open(os.devnull, "w", encoding="utf-8")
    try:
        status = _main(list(sys.argv[1:] if argv is None else argv))
        sys.stdout.flush()   # here, not at exit: a full disk is then an error, not a silent exit 0
        return status
    except ImportError as exc:  # loading the command's module (building the parser, a delegated command)
        return _import_failed(exc)
    except BrokenPipeError:
        return 0
    except OSError as exc:
        print(f"arcsmm: error: {_write_failure(exc)}", file=sys.stderr)
        return EXIT_USAGE


def _main(argv: list[str]) -> int:
    if argv and argv[0] in _DELEGATED:
        module, func = _DELEGATED[argv[0]]
        # The same handler as every other command: bad input exit 2, anything unexpected one line.
        return _guarded(lambda: getattr(importlib.import_module(module), func)(argv[1:]))
    command = next((a for a in argv if not a.startswith("-")), "")    # "": no command given
    parser = build_parser(command)
    args = _parse(parser, argv, command)
    # Reports record how they were made; from argv, so a call from Python records its own words.
    args.command_line = " ".join(["arcsmm", *(shlex.quote(a) for a in argv)])
    if not getattr(args, "handler", None):
        parser.print_help(sys.stderr)
        return EXIT_USAGE
    logging.basicConfig(level=logging.INFO if getattr(args, "verbose", False) else logging.WARNING,
                        stream=sys.stderr, format="arcsmm: %(message)s")
    return _guarded(lambda: args.handler(args))


def _guarded(run: Callable[[], int]) -> int:
    """Run a command: its exit status, or one line on stderr and 2 (bad input) / 3 (our fault)."""
    try:
        return run()
    except UsageError as exc:
        print(f"arcsmm: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0
    except ImportError as exc:  # a handler's own lazy imports
        return _import_failed(exc)
    except Exception as exc:  # the last line of defence: one line, exit 3
        lines = getattr(exc, "lines", None) if isinstance(exc, BadInput) else None
        if callable(lines):
            # A job spec or scene with problems (conformance/protocol/schema_errors.py): every one,
            # one line each, FILE:LINE:COL first, the form editors and CI annotate.
            print("\n".join(lines()), file=sys.stderr)
            return EXIT_USAGE
        known = _known_input_error(exc)
        if known is not None:
            print(f"arcsmm: error: {known}", file=sys.stderr)
            return EXIT_USAGE
        if isinstance(exc, OSError) and exc.errno in _WRITE_ERRNOS:
            print(f"arcsmm: error: {_write_failure(exc)}", file=sys.stderr)
            return EXIT_USAGE
        return _internal_error(exc)


# What the machine refuses a write for: the user's to fix (exit 2), not arcsmm's fault. The first
# set can only be a write; a permission or a closed descriptor may be a read too.
_WRITE_ONLY_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EFBIG}
_WRITE_ERRNOS = _WRITE_ONLY_ERRNOS | {errno.EIO, errno.EACCES, errno.EPERM, errno.EBADF}


def _write_failure(exc: OSError) -> str:
    where = f"{exc.filename}" if exc.filename else "an output (standard output or a file)"
    return f"{'cannot write' if exc.errno in _WRITE_ONLY_ERRNOS else 'cannot use'} {where}: {exc.strerror or exc}"


def _import_failed(exc: ImportError) -> int:
    """A missing or broken dependency is the user's to fix: one line naming what to install, exit 2.
    Any other failed import is arcsmm's own fault: exit 3."""
    message = dependency_error(exc)
    if message is not None:
        print(f"arcsmm: {message}", file=sys.stderr)
        return EXIT_USAGE
    return _internal_error(exc)


def _internal_error(exc: BaseException) -> int:
    """arcsmm's own fault: one line, exit 3 (ARCSMM_DEBUG=1 adds the traceback)."""
    print(f"arcsmm: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
    if os.environ.get("ARCSMM_DEBUG"):
        traceback.print_exception(exc)
    return EXIT_INTERNAL


def _known_input_error(exc: Exception) -> str | None:
    """Typed errors from the packages that mean "bad input" (exit 2): every one is a BadInput."""
    if isinstance(exc, BadInput):
        return str(exc)
    if type(exc).__name__ == "ClientError" and getattr(exc, "cause", "") == "connect":
        return str(exc)
    return None


if __name__ == "__main__":
    sys.exit(main())
