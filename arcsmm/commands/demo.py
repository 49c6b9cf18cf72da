"""``arcsmm demo``: the main job on embedded defaults, the whole pipeline.

Generates the sample ``vision_pick`` job's ARCS program, runs it in the simulated ARCS runtime
against the simulated vision system (scene ``demo``), records and checks the trace, and prints
the conversation and the run's summary. All the work is in run.py and the packages.
"""
from __future__ import annotations

import argparse
import sys

from ..conformance.protocol import status as st
from ..conformance.trace.reader import open_trace
from ..conformance.trace.records import FrameRecord
from ..output_files import refuse_inputs, write_output
from .run import execute

DEMO_KIND = "vision_pick"


def conversation_rows(trace_path: str) -> list[tuple[int, str, str, str]]:
    """(conn, request, response, meaning) per exchange, paired per connection in file order."""
    pending: dict[int, list[bytes]] = {}
    rows = []
    for record in open_trace(trace_path).records():
        if not isinstance(record, FrameRecord):
            continue
        if record.direction == "request":
            pending.setdefault(record.conn, []).append(record.data)
            continue
        waiting = pending.get(record.conn)
        request = waiting.pop(0) if waiting else b"?"      # a reply nobody asked for still shows
        if record.status is not None:
            meaning = f"{record.status}: {st.meaning(record.status)}"
        else:
            meaning = "notify" if record.cmd == 601 else ""
        rows.append((record.conn, _shown(request), _shown(record.data), meaning))
    return rows


def render_table(rows: list[tuple[int, str, str, str]], console=None) -> str:
    """The conversation as a table as wide as ``console`` (the terminal's; plain 80 columns by
    default): one line per exchange, each frame cut with an ellipsis to its column, the status's
    meaning wrapped in what is left; a connection column only when the robot used more than one."""
    from rich import box
    from rich.table import Table
    from rich.text import Text

    from ..conformance.report import terminal

    console = console or terminal.plain(80)
    several = len({conn for conn, *_ in rows}) > 1
    number_width = len(str(len(rows)))
    fixed = number_width + (5 if several else 0) + 3 * (4 + several)      # narrow columns and gaps
    # rich shrinks every column alike once no_wrap cells overflow; a cap on the frames keeps the
    # narrow columns whole and leaves the status a quarter of the width.
    frame_width = max(12, (console.width - fixed - max(16, console.width // 4)) // 2)
    table = Table(title="robot <-> vision system (recorded)", box=box.SIMPLE_HEAD, pad_edge=False)
    table.add_column("#", justify="right", no_wrap=True)
    if several:
        table.add_column("conn", justify="right", no_wrap=True)
    table.add_column("robot -> vision", no_wrap=True, overflow="ellipsis", max_width=frame_width)
    table.add_column("vision -> robot", no_wrap=True, overflow="ellipsis", max_width=frame_width)
    table.add_column("status")
    for i, (conn, request, response, meaning) in enumerate(rows, 1):
        cells = [Text(str(i))] + ([Text(str(conn))] if several else [])
        table.add_row(*cells, Text(request), Text(response), Text(meaning))
    return terminal.rendered(console, lambda out: out.print(table))


def _shown(frame: bytes) -> str:
    return frame.decode("ascii", "replace").replace("\r", "\\r")


def summary_text(summary: str):
    """The run's summary with its verdicts coloured (plain where the console has no colour)."""
    from rich.text import Text

    from ..conformance.check.findings import VERDICTS
    from ..conformance.report import terminal

    text = Text(summary)
    for verdict in VERDICTS:
        text.highlight_regex(rf"\b{verdict}\b", terminal.verdict(verdict).style)
    return text


def demo_main(args: argparse.Namespace) -> int:
    from rich.text import Text

    from ..conformance.report import terminal
    from ..conformance.scene_files import load_scene
    from .generate import example_spec, generate

    spec = example_spec(DEMO_KIND)
    program = generate(spec)
    refuse_inputs(args.program, {"--trace file": args.trace})
    write_output(args.program, program)
    console = terminal.for_stream(sys.stdout)      # the terminal's width and colour; plain when piped
    console.print(Text(f"generated {args.program} from the sample {DEMO_KIND} job '{spec.name}' "
                       f"(profile {spec.profile}); running it against the simulated vision system (scene demo)"))
    sys.stdout.flush()
    result = execute(program, spec, spec.name, spec.profile, scene=load_scene("demo"), trace_path=args.trace)
    sys.stdout.write(render_table(conversation_rows(args.trace), console))
    sys.stdout.write(terminal.rendered(console, lambda out: out.print(summary_text(result.summary.render()),
                                                                     end="")))
    console.print(Text(f"next: arcsmm info {args.trace}\n      arcsmm run {args.program} --scene certification"))
    return result.exit_code
