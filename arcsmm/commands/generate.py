"""The two generator commands as functions the CLI calls: `generate` and `lint`.

`generate(spec)` returns the program text; `generate_main(argv)` / `lint_main(argv)` implement
`arcsmm generate` / `arcsmm lint` with their exit codes (0 ok, 1 lint findings, 2 bad input with
one line on stderr, 3 internal error); `example_spec(kind)` gives the shipped examples. No other
command lives here.
"""
from __future__ import annotations

import argparse
import sys
from importlib import resources
from pathlib import Path
from typing import NoReturn, Sequence, TextIO

from ..output_files import OutputError, refuse_inputs, write_output
from .arguments import OneLineParser, with_did_you_mean
from ..generator.jobspec import KINDS, JobSpec, JobSpecError, load_jobspec, parse_jobspec
from ..generator.lint import LintInputError, compile_lua, lint_file
from ..generator.render import LIBRARY_MODES, RenderError, render_program

EXIT_OK, EXIT_FINDINGS, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3


SHAPES = ("plain", "script")


def generate(spec: JobSpec | str | Path, library_mode: str = "embed", shape: str = "plain") -> str:
    """Render the program for a spec (a path to YAML / JSON, or a validated JobSpec).

    ``shape``: "plain", a chunk (an AUBOScope script node or file), or "script", the shape of AUBO's
    script protocol guide, ``return function(api) ... end`` (docs/spec/arcs-api.md §4).
    Raises JobSpecError for an invalid spec and RenderError when the result does not compile
    (a generator bug: every program is compiled before anyone sees it).
    """
    from ..conformance.arcs.script_protocol import script_shape
    if shape not in SHAPES:
        raise ValueError(f"shape must be one of {', '.join(SHAPES)}, got {shape!r}")
    job = spec if isinstance(spec, JobSpec) else load_jobspec(spec)
    text = render_program(job, library_mode)
    if shape == "script":
        text = script_shape(text)
    error = compile_lua(text, f"{job.name}.lua")
    if error is not None:
        raise RenderError(f"generated program does not compile: {error}")
    return text


def example_text(kind: str) -> str:
    """The shipped example job spec of a kind (package data `arcsmm.generator.examples`)."""
    if kind not in KINDS:
        raise ValueError(f"no example for kind {kind!r}")
    return (resources.files("arcsmm.generator.examples") / f"{kind}.yaml").read_text("utf-8")


def example_spec(kind: str) -> JobSpec:
    """The example of a kind, validated (what `arcsmm demo` generates for vision_pick)."""
    return parse_jobspec(example_text(kind), source=f"examples/{kind}.yaml")


class _Parser(OneLineParser):
    """argparse that reports usage errors as one line and exit code 2, without exiting."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(with_did_you_mean(message))


class _UsageError(Exception):
    pass


def _fail(stderr: TextIO, message: str) -> int:
    # One line, whatever the message holds: a path or field could carry a newline.
    stderr.write("arcsmm: error: " + " ".join(message.split()) + "\n")
    return EXIT_USAGE


def generate_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="arcsmm generate", description="Render an ARCS Lua program from a job spec.")
    p.add_argument("job", help="job spec, YAML or JSON")
    p.add_argument("-o", "--output", help="write the program here (default: stdout)")
    p.add_argument("--library-mode", choices=LIBRARY_MODES, default="embed",
                   help="embed the mm_* library (default) or require(\"mm_arcs\")")
    p.add_argument("--shape", choices=SHAPES, default="plain",
                   help="plain: a chunk, for an AUBOScope script node or file (default); script: return "
                        "function(api) ... end, the shape of AUBO's script protocol guide (arcsmm deploy "
                        "wraps a plain program itself)")
    return p


def generate_main(argv: Sequence[str], stdout: TextIO | None = None, stderr: TextIO | None = None) -> int:
    stdout = stdout or sys.stdout
    stderr = stderr or sys.stderr
    try:
        args = generate_parser().parse_args(list(argv))
    except _UsageError as exc:
        return _fail(stderr, str(exc))
    from arcsmm.errors import UsageError
    from ..input_files import expect
    try:
        expect(args.job, ("spec", "other"), "a job spec (YAML or JSON; `arcsmm schema job` describes it)")
    except UsageError as exc:
        return _fail(stderr, str(exc))
    try:
        text = generate(args.job, args.library_mode, args.shape)
    except JobSpecError as exc:
        # Every problem, one line each, FILE:LINE:COL first: the form editors and CI annotate.
        stderr.write("".join(f"{line}\n" for line in exc.lines()))
        return EXIT_USAGE
    except RenderError as exc:
        stderr.write(f"arcsmm: internal error: {exc}\n")
        return EXIT_INTERNAL
    if args.output:
        try:
            refuse_inputs(args.output, {"job spec": args.job})
            write_output(args.output, text)   # UTF-8 bytes: the same program on every OS
        except OutputError as exc:
            return _fail(stderr, str(exc))
    else:
        stdout.write(text)
        stdout.flush()
    return EXIT_OK


def lint_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="arcsmm lint", description="Compile a Lua program as Lua 5.3, check its ARCS calls against "
                                                "AUBO's API catalogue (names and argument counts), and lint it "
                                                "with luacheck: any global that is neither an ARCS name, nor "
                                                "defined by the program, nor standard Lua is reported with its "
                                                "line. Exit 0 clean, 1 findings, 2 unreadable file.")
    p.add_argument("program", nargs="+", help="Lua file(s)")
    p.add_argument("--no-luacheck", action="store_true", help="compile only")
    return p


def lint_main(argv: Sequence[str], stdout: TextIO | None = None, stderr: TextIO | None = None) -> int:
    stdout = stdout or sys.stdout
    stderr = stderr or sys.stderr
    try:
        args = lint_parser().parse_args(list(argv))
    except _UsageError as exc:
        return _fail(stderr, str(exc))
    worst = EXIT_OK
    warnings = errors = 0
    from arcsmm.errors import UsageError
    from ..input_files import expect, printable
    for path in args.program:
        try:
            expect(path, ("program", "other"), "a Lua program")
            result = lint_file(path, use_luacheck=not args.no_luacheck)
        except (LintInputError, UsageError) as exc:
            return _fail(stderr, str(exc))
        stdout.write(result.report())
        for note in result.notes:
            stderr.write(f"arcsmm: {printable(path)}: {note}\n")
        errors += sum(1 for f in result.findings if f.tool == "lua")
        warnings += sum(1 for f in result.findings if f.tool != "lua")
        if not result.ok:
            worst = EXIT_FINDINGS
    # luacheck's own closing line, counted over every file and every check.
    files = len(args.program)
    stdout.write(f"\nTotal: {warnings} warning{'s' if warnings != 1 else ''} / {errors} error"
                 f"{'s' if errors != 1 else ''} in {files} file{'s' if files != 1 else ''}\n")
    stdout.flush()
    return worst
