"""``arcsmm demo``: the main job on embedded defaults, the whole pipeline.

Generates the sample ``vision_pick`` job's ARCS program, runs it in the simulated ARCS runtime
against the simulated vision system (scene ``demo``), records and checks the trace, and prints
the conversation and the run's summary. All the work is in run.py and the packages.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..conformance.protocol import status as st
from ..conformance.trace.reader import open_trace
from ..conformance.trace.records import FrameRecord
from ..errors import UsageError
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
        rows.append((record.conn, _clip(request), _clip(record.data), meaning))
    return rows


def render_table(rows: list[tuple[int, str, str, str]]) -> str:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="robot <-> vision system (recorded)")
    for name, justify in (("#", "right"), ("conn", "right"), ("robot -> vision", "left"),
                          ("vision -> robot", "left"), ("status", "left")):
        table.add_column(name, justify=justify)
    for i, (conn, request, response, meaning) in enumerate(rows, 1):
        table.add_row(str(i), str(conn), request, response, meaning)
    console = Console(width=150, force_terminal=False)
    with console.capture() as cap:
        console.print(table)
    return cap.get()


def _clip(frame: bytes, width: int = 46) -> str:
    text = frame.decode("ascii", "replace").replace("\r", "\\r")
    return text if len(text) <= width else text[: width - 3] + "..."


def demo_main(args: argparse.Namespace) -> int:
    from ..conformance.scene_files import load_scene
    from .generate import example_spec, generate

    spec = example_spec(DEMO_KIND)
    program = generate(spec)
    try:
        Path(args.program).write_bytes(program.encode("utf-8"))
    except OSError as exc:
        raise UsageError(f"cannot write {args.program}: {exc.strerror or exc}") from None
    print(f"generated {args.program} from the sample {DEMO_KIND} job '{spec.name}' "
          f"(profile {spec.profile}); running it against the simulated vision system (scene demo)")
    result = execute(program, spec, spec.name, spec.profile, scene=load_scene("demo"), trace_path=args.trace)
    sys.stdout.write(render_table(conversation_rows(args.trace)))
    sys.stdout.write(result.summary.render())
    print(f"next: arcsmm info {args.trace}   |   arcsmm run {args.program} --scene certification")
    return result.exit_code
