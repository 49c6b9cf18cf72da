"""``arcsmm certify``: the thin shell around the certification engines — arguments, progress, reports, exit.

``--target H:P`` runs the vision-side catalogue (``certify_vision``), ``--library FILE.lua`` the
robot-side one (``certify.library.run``, imported only then); ``--list`` prints the catalogue, ``--merge``
turns several certify JSON reports into one cases x implementations table / HTML matrix. Judging lives
in the engines; this module selects cases, shows progress, writes reports and maps outcomes to exit
codes (spec/certification.md, rules.md): 0 no run failed, 1 a run failed, 2 bad arguments or an
unreachable target, 3 a harness error.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from typing import TYPE_CHECKING, Any, Callable, Sequence

from arcsmm.errors import EXIT_USAGE, UsageError

from ..conformance.certify import catalog as cc
from ..conformance.check.findings import INAPPLICABLE, PASS
from ..conformance.report.formats import FORMATS, Report, Run, write_report
from .arguments import host_port, positive_float, profile

if TYPE_CHECKING:     # rich loads only for a progress bar on a terminal
    from rich.progress import Progress, TaskID

DEFAULT_TIMEOUT_S = 10.0


def add_certify_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare ``certify``'s arguments (docs/contracts.md's command line) on a (sub)parser."""
    what = parser.add_argument_group("what to certify (one of)")
    side = what.add_mutually_exclusive_group()
    side.add_argument("--target", type=host_port, metavar="H:P",
                      help="vision side: a vision system set up with the certification fixture "
                           "(docs/certification.md); arcsmm plays the robot")
    side.add_argument("--library", metavar="FILE.lua",
                      help="robot side: an mm_* library, run in the simulated ARCS runtime; arcsmm plays the "
                           "vision system")
    side.add_argument("--merge", nargs="+", metavar="REPORT.json",
                      help="no run: merge certify JSON reports into one cases x implementations table "
                           "(and --html matrix)")
    parser.add_argument("--list", action="store_true",
                        help="print the case catalogue (of the side given, else of both) and exit")
    parser.add_argument("--cases", action="append", default=[], metavar="PREFIX",
                        help="run only cases whose ID starts with PREFIX, e.g. vision/102 (repeatable)")
    parser.add_argument("--profile", type=profile, default="2.2",
                        help="interface version certified; cases are filtered by it (default: %(default)s)")
    parser.add_argument("--without", action="append", default=[], metavar="FEATURE",
                        help="declare an optional feature unsupported; its cases are INAPPLICABLE "
                             f"(repeatable; known: {', '.join(cc.features())})")
    parser.add_argument("--controller", metavar="VARIANT",
                        help="robot side: the simulated controller variants each case runs under (what AUBO's "
                             "documents leave open, docs/arcs-runtime.md): all (default), strict, codes, raising, "
                             "or NAME:axis=value,...; each case's run is named CASE@VARIANT")
    parser.add_argument("--timeout", type=positive_float, default=DEFAULT_TIMEOUT_S, metavar="S",
                        help="bound on every read from the target (default: %(default)s s)")
    parser.add_argument("--name", metavar="NAME", help="the implementation's name in the report (product, "
                                                       "version, build)")
    parser.add_argument("--format", choices=FORMATS, default="text",
                        help="report format (default: %(default)s); --merge: text or json")
    parser.add_argument("-o", "--output", metavar="FILE", help="write the report here (default: stdout)")
    parser.add_argument("--strict", action="store_true", help="SHOULD violations (NON_STRICT) fail too (exit 1)")
    parser.add_argument("--html", metavar="FILE",
                        help="also write an HTML matrix (cases x implementations, each cell linking to the "
                             "case's findings and wire log)")
    parser.add_argument("--no-progress", action="store_true", help="no progress line per case on stderr")
    parser.set_defaults(handler=certify_main)


# ------------------------------------------------------------------------------ helpers


def _features(values: Sequence[str]) -> tuple[str, ...]:
    known = cc.features()
    out: list[str] = []
    for value in values:
        for item in value.split(","):
            item = item.strip()
            if not item:
                continue
            if item not in known:
                raise UsageError(f"--without {item}: not an optional feature (known: {', '.join(known)})")
            out.append(item)
    return tuple(out)


def _side(args: argparse.Namespace) -> cc.Side | None:
    if args.target is not None:
        return "vision"
    if args.library is not None:
        return "robot"
    return None


def _catalogue(sides: Sequence[cc.Side], profile: str, prefixes: Sequence[str]) -> list[cc.Case]:
    out: list[cc.Case] = []
    for side in sides:
        out.extend(cc.cases(side, profile))
    return cc.select(out, prefixes or None)


# ------------------------------------------------------------------------------ progress
class ProgressLine:
    """One line per case on stderr: a rich redraw on a TTY (cases that did not pass stay printed),
    plain lines otherwise (logs, CI)."""

    def __init__(self, cases: list[cc.Case], enabled: bool, stream=None) -> None:
        self.cases = cases
        self.stream = stream or sys.stderr
        self.enabled = enabled and bool(cases)
        self.tty = self.enabled and hasattr(self.stream, "isatty") and self.stream.isatty()
        self.last = time.monotonic()
        self._progress: Progress | None = None
        self._task: TaskID | None = None
        self.width = len(str(len(cases)))

    def __enter__(self) -> "ProgressLine":
        self.last = time.monotonic()
        if self.tty:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn
            self._progress = Progress(TextColumn("certifying"), BarColumn(), MofNCompleteColumn(),
                                      TimeElapsedColumn(), TextColumn("{task.fields[case]}"),
                                      console=Console(file=self.stream), transient=True)
            self._task = self._progress.add_task("certify", total=len(self.cases), case=self.cases[0].id)
            self._progress.start()
        return self

    def __call__(self, number: int, total: int, case: cc.Case, run: Run) -> None:
        now = time.monotonic()
        elapsed, self.last = now - self.last, now
        line = f"[{number:>{self.width}}/{total}] {run.verdict:<12} {case.id} ({elapsed:.2f} s)"
        if self._progress is not None:
            following = self.cases[number].id if number < len(self.cases) else ""
            if run.verdict not in (PASS, INAPPLICABLE):
                self._progress.console.print(line, markup=False, highlight=False)
            assert self._task is not None   # __enter__ adds the task with the progress bar
            self._progress.update(self._task, advance=1, case=following)
        elif self.enabled:
            self.stream.write(line + "\n")
            self.stream.flush()

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.stop()


# ------------------------------------------------------------------------------- main
def certify_main(args: argparse.Namespace) -> int:
    without = _features(args.without)
    if args.merge:
        if args.list:
            raise UsageError("--merge and --list do not go together")
        return _merge_main(args)
    side = _side(args)
    if args.list:
        return _list_main(args, [side] if side else list(cc.CASE_FILES))
    if side is None:
        raise UsageError("certify needs --target H:P (vision side) or --library FILE.lua (robot side); "
                         "or --list, or --merge REPORT.json ...")
    # bad arguments first, then the library's engine, then the network (probe)
    if side == "vision" and args.controller is not None:
        raise UsageError("--controller is for --library (the robot side runs in the simulated controller)")
    if side == "robot":
        runner, target_text = _library_runner(args)
        if runner is None:
            return EXIT_USAGE
    cases = _catalogue([side], args.profile, args.cases)
    if not cases:
        what = f" matching {', '.join(args.cases)}" if args.cases else ""
        raise UsageError(f"no {side}-side case{what} in profile {args.profile} (see `arcsmm certify --list`)")
    if side == "robot":
        from ..conformance.arcs.variants import UnknownVariant
        from ..conformance.certify.library.run import for_controllers
        try:
            cases = for_controllers(cases, args.controller or "all")
        except UnknownVariant as exc:
            raise UsageError(f"--controller: {exc}") from None
    if side == "vision":
        runner, target_text = _vision_runner(args)
        if runner is None:
            return EXIT_USAGE
    # side is "robot" or "vision" here, and each branch above returned when it got no runner.
    assert runner is not None
    with ProgressLine(cases, not args.no_progress) as progress:
        runs = runner(cases, args.profile, without, progress)
    report = Report(runs, args.profile, args.strict, args.command_line, target_text, args.name,
                    cc.catalogue_version())
    _write_outputs(report, args)
    return report.exit_code()


RunFn = Callable[[list, str, tuple, Any], list]


def _vision_runner(args: argparse.Namespace) -> tuple[RunFn | None, str]:
    from ..conformance.certify.vision.run import (
        TargetSilent,
        TargetUnreachable,
        VisionTarget,
        probe,
        run_cases,
    )
    from ..conformance.net.server import format_address

    host, port = args.target
    target = VisionTarget(host, port, args.timeout)
    text = format_address(host, port)
    try:
        probe(target)
    except TargetUnreachable as exc:
        print(f"arcsmm: error: target unreachable: {exc}", file=sys.stderr)
        return None, text

    def run(cases, profile, without, progress):
        try:
            return run_cases(cases, target, profile, without=without, progress=progress)
        except TargetSilent as exc:   # a target that answers nothing is not certifiable: bad input, exit 2
            raise UsageError(str(exc)) from None
    return run, text


def _library_runner(args: argparse.Namespace) -> tuple[RunFn | None, str]:
    from ..input_files import expect
    path = args.library
    try:
        expect(path, ("program", "other"), "an mm_* library (a Lua file)")
    except UsageError as exc:
        raise UsageError(f"--library {exc}") from None
    try:
        from ..conformance.certify.library.run import run_library_cases
    except ImportError as exc:
        print(f"arcsmm: error: robot-side certification (--library) is not available in this build "
              f"({exc})", file=sys.stderr)
        return None, path

    def run(cases, profile, without, progress):
        return run_library_cases(cases, path, profile, without=without, progress=progress)
    return run, path


def _write_outputs(report: Report, args: argparse.Namespace) -> None:
    from ..conformance.report.certification import build_matrix, run_table, write_html
    from ..conformance.report.formats import write_text

    from ..conformance.report.terminal import for_stream

    # -o FILE: the report goes there and nothing else to stdout (a script may read stdout); the
    # human table then goes to stderr, with the progress lines. A machine format on stdout keeps
    # stdout to itself too.
    to_file = bool(args.output) and args.output != "-"
    if args.format == "text" and not to_file:
        sys.stdout.write(run_table(report, console=for_stream(sys.stdout)))
    else:
        if args.format == "text":
            write_text(run_table(report), args.output)
        else:
            write_report(report, args.format, args.output)
        sys.stderr.write(run_table(report, console=for_stream(sys.stderr)))
    sys.stdout.flush()
    if args.html:
        write_html(build_matrix([(report.to_dict(), None)]), args.html)
        print(f"arcsmm: wrote {args.html}", file=sys.stderr)


def _list_main(args: argparse.Namespace, sides: list[cc.Side]) -> int:
    cases = _catalogue(sides, args.profile, args.cases)
    version = cc.catalogue_version()
    if args.format == "json":
        text = json.dumps({"catalogue_version": version, "profile": args.profile,
                           "features": list(cc.features()), "cases": [c.summary() for c in cases]},
                          indent=2) + "\n"
    elif args.format == "text":
        lines = [f"certification catalogue {version}, profile {args.profile}: {len(cases)} cases"]
        width = max((len(c.id) for c in cases), default=0)
        for case in cases:
            extra = f" [feature {case.feature}]" if case.feature else ""
            lines.append(f"{case.id:<{width}}  {case.description}{extra}  ({', '.join(case.rules)})")
        text = "\n".join(lines) + "\n"
    else:
        raise UsageError("--list prints text or json (--format junit is for runs)")
    _emit(text, args.output)
    return 0


def _merge_main(args: argparse.Namespace) -> int:
    from ..conformance.report.certification import (
        CertReportError,
        build_matrix,
        load_reports,
        matrix_json,
        matrix_text,
        write_html,
    )

    if args.target is not None or args.library is not None:
        raise UsageError("--merge takes reports, not --target / --library")
    try:
        reports = load_reports(args.merge)
    except CertReportError as exc:
        raise UsageError(str(exc)) from None
    matrix = build_matrix(reports, args.cases)
    if not matrix.cases:
        raise UsageError("--merge: no case in the reports" + (f" matching {', '.join(args.cases)}" if args.cases else ""))
    if args.format == "junit":
        raise UsageError("--merge writes text or json (and --html); JUnit is per run")
    if args.format == "json":
        text = matrix_json(matrix)
    elif args.output and args.output != "-":
        text = matrix_text(matrix)                                  # a file: the fixed file width
    else:
        from ..conformance.report.terminal import for_stream
        text = matrix_text(matrix, console=for_stream(sys.stdout))  # the terminal's width
    _emit(text, args.output)
    if args.html:
        write_html(matrix, args.html)
        print(f"arcsmm: wrote {args.html}", file=sys.stderr)
    for warning in matrix.warnings():
        print(f"arcsmm: warning: {warning}", file=sys.stderr)
    return 0


def _emit(text: str, output: str | None) -> None:
    from ..conformance.report.formats import write_text
    write_text(text, output)


__all__ = ["add_certify_arguments", "certify_main", "ProgressLine"]
