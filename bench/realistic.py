"""A realistic trace for the check benchmarks: pick cycles as a cell runs them, of any length.

One cycle (from the reference vision system on the certification scene): 101 + 601 (notify) +
102 batches of 20, 20 and 5 points; 101 + 105 (a planned path); Mech-Viz 201 + 205 paths + 206
DO list + 202; 201 + 210 waypoints with plan data + 202. The answers of one cycle are computed by
the model once and repeated, so a 1,000,000-frame file is written in seconds, not minutes.
"""
from __future__ import annotations

from pathlib import Path

from arcsmm.conformance.trace.synthetic import SyntheticTrace

Z6 = "0,0,0,0,0,0"


def _cycle(t: SyntheticTrace) -> None:
    t.ask(f"101,1,0,0,{Z6}")
    t.ask("601")
    t.fetch_all("102,1")
    t.ask(f"101,3,0,0,{Z6}")
    t.fetch_all("105,3,1")
    t.ask(f"201,0,{Z6}")
    t.fetch_all("205,1")
    t.ask("206,1")
    t.ask("202")
    t.ask(f"201,0,{Z6}")
    t.fetch_all("210,3")
    t.ask("202")


class _Recorder:
    """Stands in for a SyntheticTrace while the model plays one cycle: keeps the frames."""

    def __init__(self, trace: SyntheticTrace) -> None:
        self.trace = trace
        self.frames: list[tuple[str, str]] = []

    def ask(self, request: str, response: str | None = None, conn: int | None = None) -> str:
        answer = self.trace.model.handle_frame((request + "\r").encode()).decode("ascii")   # type: ignore[union-attr]
        self.frames.append((request, answer.rstrip("\r")))
        return answer.rstrip("\r")

    fetch_all = SyntheticTrace.fetch_all


def _dense_cycle() -> list[tuple[str, str]]:
    """101, then 102 answered with five full batches of 20 poses (the last with all-sent 1): five
    of every six replies carry 20 poses, the checker's heaviest common case."""
    from arcsmm.conformance.protocol import codec
    from arcsmm.conformance.protocol import messages as m
    points = tuple(m.VisionPoint((800.0 + i, -240.5, 120.25, 180.0, 0.0, 45.0 + i), 1, 0) for i in range(20))
    batch = [("102,1", codec.format_response(m.VisionPoints(all_sent, points), "2.2").decode("ascii").rstrip("\r"))
             for all_sent in (0, 0, 0, 0, 1)]
    return [(f"101,1,0,0,{Z6}", "101,1102"), *batch]


def write_dense_trace(path: Path, frames: int) -> int:
    """Like :func:`write_trace`, of dense cycles (:func:`_dense_cycle`)."""
    with SyntheticTrace(path) as t:
        return _write_cycles(t, frames, _dense_cycle())


def write_trace(path: Path, frames: int) -> int:
    """Write about ``frames`` frames (whole cycles, on one connection); returns the frame count."""
    with SyntheticTrace(path) as t:
        rec = _Recorder(t)
        _cycle(rec)  # type: ignore[arg-type]
        return _write_cycles(t, frames, rec.frames)


def _write_cycles(t: SyntheticTrace, frames: int, per_cycle: list[tuple[str, str]]) -> int:
    """About ``frames`` frames of ``per_cycle`` repeated, on one connection; the frame count."""
    cycles = max(1, round(frames / (2 * len(per_cycle))))
    t.open()
    for _ in range(cycles):
        for request, answer in per_cycle:
            t.request(request)
            t.response(answer)
    t.close()
    return cycles * 2 * len(per_cycle)
