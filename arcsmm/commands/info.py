"""``arcsmm info TRACE.mcap``: connections, frames, commands, status codes and time span of a trace."""
from __future__ import annotations

import json
import sys

from ..conformance.trace.info import render_text, summarize, to_json
from ..conformance.trace.reader import TraceRefused, open_trace


def info_main(path: str, fmt: str) -> int:
    """`arcsmm info PATH --format text|json`: print, return 0; refused input → one line, exit 2."""
    if fmt not in ("text", "json"):
        print(f"arcsmm: error: unknown format {fmt!r} (text or json)", file=sys.stderr)
        return 2
    try:
        summary = summarize(open_trace(path))
    except TraceRefused as exc:
        print(f"arcsmm: error: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # e.g. the file vanished between open and the pass
        print(f"arcsmm: error: TRC-001: cannot read {path}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    import shutil
    width = shutil.get_terminal_size((100, 24)).columns if sys.stdout.isatty() else 100
    text = json.dumps(to_json(summary), indent=2) + "\n" if fmt == "json" else render_text(summary, width)
    # A peer or path from the file may hold characters the terminal cannot encode: escape them.
    encoding = sys.stdout.encoding or "utf-8"
    sys.stdout.write(text.encode(encoding, "backslashreplace").decode(encoding))
    return 0
