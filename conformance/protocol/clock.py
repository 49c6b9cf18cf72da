"""Clocks: one object answers "what time is it" for a run.

The simulated ARCS runtime, the in-process vision system (notify lifetime) and the trace's
log times all read the same clock, so a run on a :class:`SimulatedClock` is deterministic
and a 3 s notify lifetime is tested without waiting. No sockets here.
"""
from __future__ import annotations

import threading
import time
from typing import Protocol


class Clock(Protocol):
    simulated: bool

    def now_ns(self) -> int:
        """Nanoseconds since the Unix epoch (trace log_time)."""

    def monotonic(self) -> float:
        """Seconds, only for differences (lifetimes, timeouts)."""

    def sleep(self, seconds: float) -> None:
        """Let time pass: really on a wall clock, by advancing on a simulated one."""


class WallClock:
    simulated = False

    def now_ns(self) -> int:
        return time.time_ns()

    def monotonic(self) -> float:
        return time.monotonic()

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            time.sleep(seconds)


class SimulatedClock:
    """Time that moves only when told to; thread-safe because the server may run in a thread."""

    simulated = True
    DEFAULT_EPOCH_NS = 1_700_000_000_000_000_000

    def __init__(self, start_ns: int = DEFAULT_EPOCH_NS) -> None:
        self._start_ns = start_ns
        self._elapsed_ns = 0
        self._lock = threading.Lock()

    def now_ns(self) -> int:
        with self._lock:
            return self._start_ns + self._elapsed_ns

    def monotonic(self) -> float:
        with self._lock:
            return self._elapsed_ns / 1e9

    def advance(self, seconds: float) -> None:
        if seconds < 0:
            raise ValueError("a clock does not go backwards")
        with self._lock:
            self._elapsed_ns += int(round(seconds * 1e9))

    def sleep(self, seconds: float) -> None:
        if seconds > 0:
            self.advance(seconds)

    def advance_to(self, now_ns: int) -> None:
        """Follow an outside time (a trace's log times while replaying it); never backwards."""
        with self._lock:
            self._elapsed_ns = max(self._elapsed_ns, int(now_ns) - self._start_ns)
