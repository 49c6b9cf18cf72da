"""``arcsmm check``: the thin shell around ``report.checking`` — arguments, parallel runs, output, exit status.

Checks each trace (in worker processes with ``--jobs N``), assembles one report, writes it as
text / JSON / JUnit, optionally annotates a trace copy and renders HTML. Judging lives in the
checker; this module only orchestrates and maps outcomes to exit codes (rules.md).
"""
from __future__ import annotations

import argparse
import importlib.util
import os
import sys
from pathlib import Path
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any, Sequence

from ..conformance.check.findings import ERROR, Finding, harness_error
from ..conformance.report.formats import FORMATS, Report, Run, write_report
from ..conformance.check.rules.catalog import RULES, catalogue_text
from .arguments import jobs as jobs_argument

EXIT_REFUSED = 2


def add_check_arguments(parser: argparse.ArgumentParser) -> None:
    """Declare ``check``'s arguments (docs/contracts.md's command line) on a (sub)parser."""
    from ..conformance.protocol.catalog import PROFILES

    parser.add_argument("traces", nargs="*", metavar="TRACE.mcap", help="traces to check")
    parser.add_argument("--profile", choices=list(PROFILES), help="interface version (default: each trace's "
                        "interface_version metadata)")
    parser.add_argument("--strict", action="store_true", help="SHOULD violations and truncated traces fail "
                        "(exit 1)")
    parser.add_argument("--format", choices=FORMATS, default="text", help="report format (default: %(default)s)")
    parser.add_argument("-o", "--output", metavar="FILE", help="write the report here (default: stdout)")
    parser.add_argument("--ignore", action="append", default=[], metavar="RULE",
                        help="leave out a rule's results and findings (repeatable; comma-separated allowed)")
    parser.add_argument("--jobs", type=jobs_argument, default="auto", metavar="N|auto",
                        help="check up to N traces in parallel processes; auto = the CPU count (default: "
                        "%(default)s; never more workers than traces, no pool for one trace)")
    parser.add_argument("--html", metavar="FILE", help="also write an HTML sequence-chart report")
    parser.add_argument("--annotate", metavar="OUT.mcap", help="write a copy of the (single) trace with the "
                        "findings on /arcsmm/finding (foxglove.Log)")
    parser.add_argument("--series", action="store_true",
                        help="the traces are the parts of one split recording (OUT_0000.mcap, OUT_0001.mcap, "
                             "... in the order given): judge them as one conversation, one run, the state "
                             "carried across the parts (docs/traces.md)")
    from ..conformance.trace.split import parse_size
    parser.add_argument("--max-chunk-size", type=parse_size, metavar="SIZE",
                        help="what one MCAP chunk may inflate to (default 64M); a larger one is damage "
                             "(TRC-001), so a decompression bomb is refused at once")
    parser.add_argument("--list-rules", action="store_true", help="print the rule catalogue and exit")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    parser.set_defaults(handler=check_main)


def worker_count(jobs: int | str, traces: int) -> int:
    """Worker processes for ``traces`` traces: ``auto`` is the CPU count; never more than traces
    (each trace is checked by one process; extra workers only cost their start-up)."""
    wanted = (os.cpu_count() or 1) if jobs == "auto" else int(jobs)
    return max(1, min(wanted, traces))


@dataclass
class _Outcome:
    """What a worker sends back (picklable): a run, or the one-line reason a trace was refused."""
    path: str
    run: dict[str, Any] | None = None
    profile: str | None = None
    findings: list[Finding] | None = None     # with their record index (which to_dict leaves out), for --annotate
    refused: str | None = None
    start_time: int | None = None             # the trace's start (not in the JSON run), for text reports


def _check_one(path: str | tuple[str, ...], profile: str | None, strict: bool, ignore: tuple[str, ...],
               annotate: bool, max_chunk_bytes: int | None = None) -> _Outcome:
    """One trace, or (a tuple of paths) the parts of one split recording."""
    from ..conformance.report.checking import check_series
    from ..conformance.trace.reader import TraceRefused

    from arcsmm.errors import UsageError
    from ..input_files import expect

    parts = path if isinstance(path, tuple) else (path,)
    path = parts[0] if len(parts) == 1 else f"{parts[0]} .. {parts[-1]}"
    try:
        for part in parts:
            expect(part, ("trace", "other"), "an MCAP trace")
        checked = check_series(parts, profile=profile, strict=strict, ignore=ignore, max_chunk_bytes=max_chunk_bytes)
    except (TraceRefused, UsageError) as exc:
        return _Outcome(path, refused=str(exc))
    except Exception as exc:  # noqa: BLE001 - the harness failed: an ERROR run, exit 3
        run = Run(path, {"TRC-001": ERROR}, [harness_error(exc, "the checker to read this trace")])
        return _Outcome(path, run.to_dict())
    return _Outcome(path, checked.run.to_dict(), checked.profile, list(checked.run.findings) if annotate else None,
                    start_time=checked.run.start_time)


def _expand_directories(paths: Sequence[str]) -> list[str]:
    """A directory stands for the ``*.mcap`` files in it, sorted by name (a split recording's parts
    come in order); a directory with none is bad input."""
    from arcsmm.errors import UsageError

    out: list[str] = []
    for path in paths:
        if os.path.isdir(path):
            found = sorted(str(p) for p in Path(path).glob("*.mcap") if p.is_file())
            if not found:
                raise UsageError(f"{path} is a directory with no *.mcap file in it")
            out.extend(found)
        else:
            out.append(path)
    return out


def _ignored(values: Sequence[str]) -> tuple[str, ...]:
    from arcsmm.errors import UsageError

    rules: list[str] = []
    for value in values:
        for item in value.split(","):
            item = item.strip().upper()
            if not item:
                continue
            if item not in RULES:
                raise UsageError(f"--ignore {item}: not a rule ID (see `arcsmm check --list-rules`)")
            rules.append(item)
    return tuple(rules)


def _progress(total: int, enabled: bool):
    """A rich progress bar on stderr, only where a person watches (a TTY) and there is a wait."""
    if not enabled or total < 2 or not sys.stderr.isatty():
        return None
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    progress = Progress(TextColumn("checking"), BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(),
                        console=Console(stderr=True), transient=True)
    return progress


def check_main(args: argparse.Namespace) -> int:
    from arcsmm.errors import UsageError

    if args.list_rules:
        import shutil
        sys.stdout.write(catalogue_text(shutil.get_terminal_size().columns if sys.stdout.isatty() else None))
        return 0
    if not args.traces:
        raise UsageError("check needs at least one TRACE.mcap (or --list-rules)")
    ignore = _ignored(args.ignore)
    args.traces = _expand_directories(args.traces)
    if args.annotate and (len(args.traces) != 1 or args.series):
        raise UsageError("--annotate takes exactly one trace")
    if args.html and args.series:
        raise UsageError("--html charts one trace at a time: without --series it charts each part")
    from ..output_files import refuse_inputs
    traces = {f"trace {t}": t for t in args.traces}
    for output in (args.output, args.html):        # --annotate may be the trace itself: in place
        refuse_inputs(output, traces)
    items: list[str | tuple[str, ...]] = [tuple(args.traces)] if args.series else list(args.traces)
    jobs = worker_count(args.jobs, len(items))
    work = [(item, args.profile, args.strict, ignore, bool(args.annotate), args.max_chunk_size) for item in items]
    outcomes: list[_Outcome] = []
    progress = _progress(len(work), not getattr(args, "no_progress", False))
    task = progress.add_task("check", total=len(work)) if progress is not None else None
    if progress is not None:
        progress.start()
    try:
        if jobs <= 1:
            for item in work:
                outcomes.append(_check_one(*item))
                if progress is not None:
                    progress.advance(task)
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                futures = [pool.submit(_check_one, *item) for item in work]
                for future in futures:
                    outcomes.append(future.result())
                    if progress is not None:
                        progress.advance(task)
    finally:
        if progress is not None:
            progress.stop()

    refused = [o for o in outcomes if o.refused is not None]
    for outcome in refused:
        print(f"arcsmm: error: {outcome.refused}", file=sys.stderr)
    checked = [o for o in outcomes if o.run is not None]
    runs: list[Run] = []
    for outcome in outcomes:
        if outcome.run is not None:
            run = Run.from_dict(outcome.run)
            run.start_time = outcome.start_time
            runs.append(run)
    profiles = {o.profile for o in checked if o.profile}
    report = Report(runs, args.profile or (profiles.pop() if len(profiles) == 1 else None), args.strict,
                    args.command_line)
    if runs or not refused:
        _writing(args.output, write_report, report, args.format, args.output)
    if args.annotate and checked and checked[0].findings is not None:
        from ..conformance.report.annotate import write_annotated
        _writing(args.annotate, write_annotated, checked[0].path, checked[0].findings, args.annotate)
    if args.html:
        _writing(args.html, _write_html, report, [o.path for o in checked], args.html)
        print(f"arcsmm: wrote {args.html}", file=sys.stderr)
    if refused:
        return EXIT_REFUSED if report.exit_code() != 3 else 3
    return report.exit_code()


def _writing(path: str | None, write: Any, *args: Any) -> None:
    """Run a writer; an output path that cannot be written is bad input (exit 2, one line), not exit 3."""
    from arcsmm.errors import UsageError
    try:
        write(*args)
    except BrokenPipeError:
        raise                    # stdout closed by the reader (`| head`): cli.main's exit 0
    except OSError as exc:
        raise UsageError(f"cannot write {path}: {exc.strerror or exc}") from None


def _write_html(report: Report, traces: list[str], path: str) -> None:
    if importlib.util.find_spec("arcsmm.conformance.report.html") is None:
        from arcsmm.errors import UsageError
        raise UsageError("--html: the HTML report is not available in this build")
    from ..conformance.report.html import write_html
    write_html(report.to_dict(), traces, path)


