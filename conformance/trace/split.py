"""A recording split into several complete traces by size or by time (``--split-size``, ``--split-every``).

``OUT.mcap`` is written as ``OUT_0000.mcap``, ``OUT_0001.mcap``, ... Each part is a whole trace on
its own (spec/trace-format.md): its own header, ``arcsmm.trace`` metadata, schemas and channels,
the recording's attachments (``scene.json``, ``program.lua``) again, and its summary and footer, so
any part opens, checks and replays alone. A connection still open when a part ends is opened again
at the start of the next one (an ``open`` event with the same number and peer, at the time of the
split), as a capture that starts inside a connection is; sequence numbers start at 1 in every part.

Where a part ends, once it is due (its file reached ``split_size`` bytes, or its records span
``split_every`` seconds of log time): at the first moment no connection is open (after a close, or
before an open), or before the first request that starts a cycle (101, 201) while every request is
answered, whichever comes first. So a part begins with a new connection or a new cycle, and no request is in one part
and its response in the next. When neither comes within ``SPLIT_FORCE_S`` of log time, after the
first record that leaves every request answered; after ``SPLIT_ANYWAY_S``, after the next record
whatever it is (a request never answered must not stop the splitting). Thread-safe, like
:class:`TraceWriter`.
"""
from __future__ import annotations

import argparse
import logging
import os
import re
import threading
from pathlib import Path
from typing import Any, Callable, Mapping

from typing import TYPE_CHECKING

if TYPE_CHECKING:   # the writer (and mcap) load with the first trace, not with every command's parser
    from .format import TraceMetadata
    from .writer import TraceWriter

log = logging.getLogger("arcsmm.trace")

SPLIT_FORCE_S = 10.0        # a due split waits this long (log time) for a new connection or cycle, ...
SPLIT_ANYWAY_S = 30.0       # ... and this long for every request to be answered, then splits anyway
CYCLE_STARTS = (b"101,", b"201,")   # a request starting a Mech-Vision project or Mech-Viz: a new cycle
RETRY_S = 10.0              # a part that could not be created is tried again after this (log time)

_SIZE = re.compile(r"(?i)^\s*(\d+(?:\.\d+)?)\s*([kmgt]?)(i?b)?\s*$")
_SIZE_UNITS = {"": 1, "k": 1 << 10, "m": 1 << 20, "g": 1 << 30, "t": 1 << 40}
_DURATION_PART = re.compile(r"(\d+(?:\.\d+)?)\s*(ms|s|m|h|d|w)", re.IGNORECASE)
_DURATION_UNITS = {"ms": 0.001, "s": 1.0, "m": 60.0, "h": 3600.0, "d": 86400.0, "w": 604800.0}
MIN_SPLIT_SIZE = 64 << 10   # a part holds at least its header, metadata and attachments


def parse_size(text: str) -> int:
    """``100M`` -> 104857600: an integer or decimal, then K, M, G or T (powers of 1024; ``B``,
    ``KB``, ``KiB`` ... accepted), at least 64 KiB. ``argparse`` type: a bad value is a usage error."""
    match = _SIZE.match(text)
    if not match:
        raise argparse.ArgumentTypeError(f"expected a size like 100M, 1G or 512K, got {text!r}")
    size = int(float(match.group(1)) * _SIZE_UNITS[match.group(2).lower()])
    if size < MIN_SPLIT_SIZE:
        raise argparse.ArgumentTypeError(f"a size here is at least 64K, got {text!r}")
    return size


def parse_duration(text: str) -> float:
    """``1h`` -> 3600.0: a number of seconds, or parts with units ms, s, m, h, d, w (``1h30m``).
    Positive. ``argparse`` type: a bad value is a usage error."""
    stripped = text.strip()
    try:
        seconds = float(stripped)
    except ValueError:
        parts = _DURATION_PART.findall(stripped)
        if not parts or _DURATION_PART.sub("", stripped).strip():
            raise argparse.ArgumentTypeError(f"expected a duration like 1h, 30m, 90s or 1h30m, got {text!r}") from None
        seconds = sum(float(n) * _DURATION_UNITS[unit.lower()] for n, unit in parts)
    if not seconds > 0 or seconds == float("inf"):
        raise argparse.ArgumentTypeError(f"a split period is positive, got {text!r}")
    return seconds


def add_split_arguments(parser: argparse.ArgumentParser, what: str = "the trace") -> None:
    """``--split-size SIZE`` and ``--split-every DURATION`` (serve, record, run)."""
    parser.add_argument("--split-size", type=parse_size, metavar="SIZE",
                        help=f"write {what} as OUT_0000.mcap, OUT_0001.mcap, ... each complete on its own, a new "
                             "one when a file reaches SIZE (100M, 1G; K/M/G are powers of 1024)")
    parser.add_argument("--split-every", type=parse_duration, metavar="DURATION",
                        help=f"split {what} likewise every DURATION of recording (30m, 1h, 1d; a number is "
                             "seconds)")


def part_path(path: str | os.PathLike[str], index: int) -> str:
    """``cell.mcap`` -> ``cell_0000.mcap`` (``cell`` -> ``cell_0000.mcap``; 10,000 and more: 5 digits)."""
    base = Path(path)
    if base.suffix.lower() == ".mcap":
        return str(base.with_name(f"{base.stem}_{index:04d}{base.suffix}"))
    return str(base.with_name(f"{base.name}_{index:04d}.mcap"))


def describe_paths(paths: list[str]) -> str:
    """``a_0000.mcap`` or ``a_0000.mcap ... a_0003.mcap (4 files)``."""
    if len(paths) == 1:
        return paths[0]
    return f"{paths[0]} ... {paths[-1]} ({len(paths)} files)"


class SplitTraceWriter:
    """:class:`TraceWriter`'s interface over a series of complete traces (module docstring)."""

    def __init__(self, path: str | os.PathLike[str], metadata: "TraceMetadata", *,
                 split_size: int | None = None, split_every_s: float | None = None,
                 auto_flush: bool = False, flush_interval_s: float | None = None,
                 on_part: Callable[[str], None] | None = None, **options: Any) -> None:
        """``options`` go to every part's :class:`TraceWriter`; ``on_part`` is told each new
        part's path (a command logs it)."""
        from .writer import DEFAULT_FLUSH_INTERVAL_S  # lazy: cli imports this module's arguments; the writer loads mcap
        if not split_size and not split_every_s:
            raise ValueError("a split trace needs a split size or a split period")
        flush_interval_s = DEFAULT_FLUSH_INTERVAL_S if flush_interval_s is None else flush_interval_s
        self.base = os.fspath(path)
        self.metadata = metadata
        self._split_size = split_size
        self._split_every_ns = int(split_every_s * 1e9) if split_every_s else None
        self._options: dict[str, Any] = dict(options, flush_interval_s=flush_interval_s)
        self._on_part = on_part
        self._lock = threading.RLock()
        self._attachments: list[tuple[str, str | None, bytes, int]] = []
        self._open: dict[int, str] = {}            # connection -> peer, while open
        self._unanswered: dict[int, int] = {}      # connection -> complete requests not answered yet
        self._last_log_time: int | None = None
        self._part_start: int | None = None        # log time of the part's first record
        self._part_records = 0
        self._due_since: int | None = None          # log time the split became due
        self._retry_at: int | None = None
        self.paths: list[str] = []
        self._current = self._new_part(0)
        self._stop = threading.Event()
        self._flusher: threading.Thread | None = None
        self._flush_interval_s = flush_interval_s
        if auto_flush:
            self._flusher = threading.Thread(target=self._flush_loop, name="trace-flush", daemon=True)
            self._flusher.start()

    def __enter__(self) -> "SplitTraceWriter":
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    # --- TraceWriter's interface ---------------------------------------------------------------

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False,
              annotation: tuple[int | None, int | None] | None = None) -> int:
        with self._lock:
            self._before(log_time_ns)
            if direction == "request" and not partial and bytes(data[:4]) in CYCLE_STARTS \
                    and self._split_due(int(log_time_ns)) and not any(self._unanswered.values()):
                self._rotate(int(log_time_ns))       # the new part begins with the new cycle
            sequence = self._current.frame(conn, direction, data, log_time_ns, partial, annotation)
            if not partial:
                if direction == "request" and bytes(data).strip(b"\r\n"):
                    self._unanswered[conn] = self._unanswered.get(conn, 0) + 1
                elif direction == "response" and self._unanswered.get(conn):
                    self._unanswered[conn] -= 1
            self._after(log_time_ns)
            return sequence

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> int:
        with self._lock:
            self._before(log_time_ns)
            if event == "open" and not self._open and self._split_due(int(log_time_ns)):
                self._rotate(int(log_time_ns))       # the new part begins with the new connection
            sequence = self._current.connection(conn, event, peer, log_time_ns)
            if event == "open":
                self._open[conn] = str(peer)
            else:
                self._open.pop(conn, None)
                self._unanswered.pop(conn, None)
            self._after(log_time_ns)
            return sequence

    def program_event(self, event: Mapping[str, Any], log_time_ns: int) -> int:
        with self._lock:
            self._before(log_time_ns)
            sequence = self._current.program_event(event, log_time_ns)
            self._after(log_time_ns)
            return sequence

    def finding(self, message: str, log_time_ns: int, **kwargs: Any) -> int:
        with self._lock:
            self._before(log_time_ns)
            sequence = self._current.finding(message, log_time_ns, **kwargs)
            self._after(log_time_ns)
            return sequence

    def view(self, topic: str, message: Mapping[str, Any], log_time_ns: int) -> int:
        with self._lock:
            self._before(log_time_ns)
            sequence = self._current.view(topic, message, log_time_ns)
            self._after(log_time_ns)
            return sequence

    def attach(self, name: str, media_type: str | None, data: bytes, log_time_ns: int) -> None:
        """Attach to the current part, and again at the start of every later one."""
        with self._lock:
            self._current.attach(name, media_type, data, log_time_ns)
            self._attachments.append((name, media_type, bytes(data), int(log_time_ns)))

    def flush(self) -> None:
        with self._lock:
            if not self._current.closed:
                self._current.flush()

    def flush_if_due(self) -> bool:
        with self._lock:
            return self._current.flush_if_due()

    def close(self) -> None:
        self._stop.set()
        if self._flusher is not None and self._flusher is not threading.current_thread():
            self._flusher.join()
        with self._lock:
            self._current.close()

    @property
    def closed(self) -> bool:
        return self._current.closed

    @property
    def path(self) -> str:
        """The part being written."""
        return self.paths[-1]

    # --- splitting -----------------------------------------------------------------------------

    def _before(self, log_time_ns: int) -> None:
        if self._current.closed:
            from .writer import TraceWriterClosed  # lazy: cli imports this module's arguments; the writer loads mcap
            raise TraceWriterClosed("trace writer is closed")
        if self._part_start is None:
            self._part_start = int(log_time_ns)

    def _after(self, log_time_ns: int) -> None:
        now = int(log_time_ns)
        self._last_log_time = now
        self._part_records += 1
        if self._split_due(now) and self._quiet_after(now):
            self._rotate(now)

    def _split_due(self, now: int) -> bool:
        """Whether the part should end at the next good moment (module docstring)."""
        if self._due_since is None:
            if not self._due(now):
                return False
            self._due_since = now
        return self._retry_at is None or now >= self._retry_at

    def _quiet_after(self, now: int) -> bool:
        """Whether the record just written is a good last record for a part that is due."""
        if not self._open:
            return True
        waited = (now - (self._due_since or now)) / 1e9
        if waited >= SPLIT_ANYWAY_S:
            return True
        return waited >= SPLIT_FORCE_S and not any(self._unanswered.values())

    def _due(self, now: int) -> bool:
        if self._part_records <= len(self._open):
            return False   # nothing but the reopened connections yet: a part holds a record of its own
        if self._split_every_ns is not None and self._part_start is not None \
                and now - self._part_start >= self._split_every_ns:
            return True
        return self._split_size is not None and self._current.size >= self._split_size

    def _rotate(self, now: int) -> None:
        """Close the current part and go on in the next, reopening the connections still open."""
        try:
            following = self._new_part(len(self.paths))
        except OSError as exc:
            self.paths.pop()
            self._retry_at = now + int(RETRY_S * 1e9)
            log.error("cannot start trace part %s (%s); recording goes on in %s",
                      part_path(self.base, len(self.paths)), exc.strerror or exc, self.paths[-1])
            return
        previous, self._current = self._current, following
        previous.close()
        self._due_since = self._retry_at = None
        self._part_start = now
        self._part_records = 0
        for conn, peer in sorted(self._open.items()):
            self._current.connection(conn, "open", peer, now)
            self._part_records += 1
        self._unanswered = {conn: 0 for conn in self._open}

    def _new_part(self, index: int) -> "TraceWriter":
        from .writer import TraceWriter  # lazy: cli imports this module's arguments; the writer loads mcap
        path = part_path(self.base, index)
        self.paths.append(path)
        writer = TraceWriter(path, self.metadata, **self._options)
        try:
            for name, media_type, data, log_time in self._attachments:
                writer.attach(name, media_type, data, log_time)
        except BaseException:
            writer.close()
            raise
        if self._on_part is not None:
            self._on_part(path)
        return writer

    def _flush_loop(self) -> None:
        while not self._stop.wait(self._flush_interval_s):
            self.flush()


def open_recording(path: str | os.PathLike[str], metadata: "TraceMetadata", *, split_size: int | None = None,
                   split_every_s: float | None = None, **options: Any) -> "TraceWriter | SplitTraceWriter":
    """The trace of a command: one file, or a split series when a size or a period is given. A file
    that cannot be created is bad input (:class:`TraceUnwritable`: one line, exit 2)."""
    if not split_size and not split_every_s:
        from .writer import create_trace  # lazy: cli imports this module's arguments; the writer loads mcap
        return create_trace(path, metadata, **options)
    from .writer import TraceUnwritable  # lazy: cli imports this module's arguments; the writer loads mcap
    try:
        return SplitTraceWriter(path, metadata, split_size=split_size, split_every_s=split_every_s, **options)
    except OSError as exc:
        raise TraceUnwritable(f"cannot write trace {part_path(path, 0)}: {exc.strerror or exc}") from None


def written_paths(trace: Any, path: str) -> list[str]:
    """The files a recording wrote: the split series, or ``path`` itself."""
    return list(getattr(trace, "paths", None) or [path])


def gone_paths(trace: Any, path: str) -> list[str]:
    """The files a recording wrote that are no longer there (their directory removed while it
    ran): what was written into them went with them, and the command must not say "written"."""
    return [p for p in written_paths(trace, path) if not os.path.exists(p)]
