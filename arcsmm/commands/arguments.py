"""Argument types every command shares: one parser of H:P, seconds, counts and profiles.

argparse calls them; each raises ``ArgumentTypeError`` with the message the user sees.
"""
from __future__ import annotations

import argparse
from typing import Any, NoReturn


def host_port(text: str) -> tuple[str, int]:
    """``H:P`` or ``[v6]:P`` → (host, port)."""
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit() or not host:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}")
    if host.startswith("[") and host.endswith("]"):
        host = host[1:-1]
    value = int(port)
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"port {value} is out of range 0-65535")
    return host, value


def port(text: str) -> int:
    """A TCP port, 0-65535 (0: the system picks a free one)."""
    if not text.strip().isdigit():
        raise argparse.ArgumentTypeError(f"expected a port number 0-65535, got {text!r}")
    value = int(text)
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"port {value} is out of range 0-65535")
    return value


def with_did_you_mean(message: str) -> str:
    """argparse's "invalid choice: 'X' (choose from ...)" with the closest choice named."""
    import difflib
    import re

    m = re.search(r"invalid choice: '(?P<got>[^']*)' \(choose from (?P<choices>.*)\)", message)
    if not m:
        return message
    choices = re.findall(r"'([^']*)'", m.group("choices")) or [c.strip() for c in m.group("choices").split(",")]
    close = difflib.get_close_matches(m.group("got"), choices, n=1)
    return message + (f"; did you mean {close[0]}?" if close else "")


class OneLineParser(argparse.ArgumentParser):
    """argparse whose usage errors are one line on stderr, exit 2: the reason, a "did you mean"
    for a mistyped choice, and where the usage is (``--help``), never argparse's usage block."""

    def error(self, message: str) -> NoReturn:
        import sys

        message = with_did_you_mean(message)
        if "did you mean" not in message:
            message += f" (`{self.prog} --help` shows the usage)"
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        sys.exit(2)

    def _print_message(self, message: str, file: Any = None) -> None:   # argparse's: a stream with write
        # argparse's own swallows OSError, so `arcsmm --help > /dev/full` said nothing and exited 0;
        # here a failed write (flushed at once) reaches the command line's "cannot write", exit 2.
        import sys

        if message:
            stream = file or sys.stderr
            stream.write(message)
            flush = getattr(stream, "flush", None)
            if flush is not None:
                flush()


# The longest any duration option may be (timeouts, waits, budgets): a fortnight and more. nan,
# inf and 1e300 reached time functions that refuse them (an internal error, exit 3).
MAX_SECONDS = 1_000_000.0


def seconds(text: str, *, zero: bool = False) -> float:
    """A duration in seconds: a finite number above 0 (or 0 too with ``zero``), up to MAX_SECONDS."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not (value >= 0 if zero else value > 0):
        raise argparse.ArgumentTypeError("must be 0 or more" if zero else "must be greater than 0")
    if not value <= MAX_SECONDS:
        raise argparse.ArgumentTypeError(f"must be a finite number of seconds, at most {MAX_SECONDS:.0f}")
    return value


def positive_float(text: str) -> float:
    return seconds(text)


def non_negative_float(text: str) -> float:
    return seconds(text, zero=True)


def profile(text: str) -> str:
    from ..conformance.protocol.catalog import PROFILES
    if text not in PROFILES:
        raise argparse.ArgumentTypeError(f"unknown profile {text!r} (known: {', '.join(PROFILES)})")
    return text


def positive_int(text: str) -> int:
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1, got {text!r}")
    return int(text)


def jobs(text: str) -> int | str:
    """``--jobs``: a whole number >= 1, or ``auto`` (the CPU count, resolved by the command)."""
    if text.strip().lower() == "auto":
        return "auto"
    if not text.isdigit() or int(text) < 1:
        raise argparse.ArgumentTypeError(f"expected a whole number >= 1 or auto, got {text!r}")
    return int(text)
