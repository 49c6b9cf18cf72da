"""What ``arcsmm run`` shows while the program runs: its log lines, stamped with the run's clock.

Fed with the program events as the runtime writes them. Every ``textmsg`` / ``popup`` line is
printed at once as ``+SECONDS s  TEXT`` (seconds since the run started, on the run's clock: the
simulated one, or the wall clock with --target / --realtime), unless quiet. On the wall clock a
run may take minutes, so each mm_* call that returns and each connection are shown too: a
silent program still shows where it is. The last lines are kept for the summary of a halted run.
Quiet (``-q``) on the wall clock, a terminal still gets one line, rewritten in place, saying what
the program is waiting on (a retry loop against a target that does not answer can take minutes).
"""
from __future__ import annotations

import collections
from dataclasses import dataclass, field
from typing import IO

# Lines of the program's log the summary of a halted run repeats: the reason is among them.
KEPT_LINES = 3


def stamp(log_time_ns: int, start_ns: int) -> str:
    return f"{(log_time_ns - start_ns) / 1e9:+9.3f} s"


@dataclass
class ProgramLog:
    start_ns: int
    out: IO[str] | None = None          # None: quiet (-q); the lines are still kept
    progress: bool = False              # also mm_* calls and connections (a wall-clock run)
    last: collections.deque = field(default_factory=lambda: collections.deque(maxlen=KEPT_LINES))
    status: IO[str] | None = None       # quiet on the wall clock: one line rewritten here (a terminal)

    def event(self, event: dict, log_time_ns: int) -> None:
        kind = event.get("kind")
        if kind == "log":
            args = event.get("args") or [""]
            line = f"{stamp(log_time_ns, self.start_ns)}  {args[0]}"
            self.last.append(line)
            self._print(line)
        elif kind == "halt":
            self._print(f"{stamp(log_time_ns, self.start_ns)}  [the program halted]")
        elif kind == "call" and (self.progress or self.status is not None):
            status = event.get("g_mm_status")
            error = event.get("error")
            outcome = f"{status}" + (f" ({error})" if error else "") if status is not None else "returned"
            line = f"{stamp(log_time_ns, self.start_ns)}  [{event.get('name')} → {outcome}]"
            if self.progress:
                self._print(line)
            self._status(line)

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> None:
        if self.progress:
            self._print(f"{stamp(log_time_ns, self.start_ns)}  [connection {conn} {event}: {peer}]")

    def _status(self, line: str) -> None:
        if self.status is None:
            return
        self.status.write("\r\x1b[2K" + line[:120])
        self.status.flush()

    def done(self) -> None:
        """Clear the status line (before the summary is printed)."""
        if self.status is not None:
            self.status.write("\r\x1b[2K")
            self.status.flush()

    def _print(self, line: str) -> None:
        if self.out is not None:
            self.out.write(line + "\n")
            self.out.flush()
