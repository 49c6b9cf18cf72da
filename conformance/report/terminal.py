"""Consoles for the text a person reads: coloured and as wide as the terminal there, plain elsewhere.

rich does the work: it tells a terminal from a pipe or a file, takes the width from the terminal (or
``COLUMNS``), and honours ``NO_COLOR`` (no colour at all; docs/decisions.md "Terminal output") and
``FORCE_COLOR`` / ``TERM=dumb``. Text for a file is plain at a fixed width, so the same report
reads the same wherever it is opened. Writers draw on a console and return the captured string.
"""
from __future__ import annotations

import functools
import io
from typing import TYPE_CHECKING, Callable, TextIO

from ..check.findings import ERROR, FAIL, NON_STRICT, PASS, TRUNCATED

if TYPE_CHECKING:
    from rich.console import Console
    from rich.text import Text
    from rich.theme import Theme

FILE_WIDTH = 100            # text written to a file (``-o FILE``): fixed, not the terminal's

# Colours only, no bold or italics (table headers and titles included): under NO_COLOR rich removes
# the colours, and what is left is plain text without a single escape code.
STYLES = {
    "table.header": "",
    "table.title": "",
    "table.caption": "",
    f"verdict.{PASS}": "green",
    f"verdict.{NON_STRICT}": "yellow",
    f"verdict.{TRUNCATED}": "yellow",
    f"verdict.{FAIL}": "red",
    f"verdict.{ERROR}": "red",
    "finding.where": "cyan",
}


@functools.cache
def theme() -> Theme:
    # rich loads with the first text drawn: importing the report model (checking a trace) does not need it
    from rich.theme import Theme
    return Theme(STYLES)


def for_stream(stream: TextIO) -> Console:
    """A console for ``stream`` as it is: a terminal gets colour and its width, a pipe plain text."""
    from rich.console import Console
    return Console(file=stream, theme=theme(), highlight=False, emoji=False, markup=False)


def plain(width: int = FILE_WIDTH) -> Console:
    """A console that never colours, at a fixed width (files, and strings for tests and callers)."""
    from rich.console import Console
    return Console(file=io.StringIO(), width=width, color_system=None, force_terminal=False, theme=theme(),
                   highlight=False, emoji=False, markup=False, legacy_windows=False)


def rendered(console: Console, draw: Callable[[Console], None]) -> str:
    """What ``draw`` prints on ``console``, as a string (with colour codes when the console has colour),
    without the spaces rich pads table cells to the end of a line with."""
    with console.capture() as capture:
        draw(console)
    return "".join(line.rstrip() + "\n" for line in capture.get().splitlines())


def verdict(value: str) -> Text:
    """A verdict as styled text (PASS green, FAIL / ERROR red, NON_STRICT / TRUNCATED yellow)."""
    from rich.text import Text
    return Text(value, style=f"verdict.{value}" if f"verdict.{value}" in STYLES else "")


def offset(log_time: int | None, origin: int | None) -> str | None:
    """A log time as the offset from the trace's start, ``+6.000 ms``; None without both times."""
    if log_time is None or origin is None:
        return None
    ms = (log_time - origin) / 1e6
    return f"+{ms:.3f} ms" if abs(ms) < 10_000 else f"+{ms / 1e3:.3f} s"


__all__ = ["FILE_WIDTH", "STYLES", "theme", "for_stream", "plain", "rendered", "verdict", "offset"]
