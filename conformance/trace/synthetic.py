"""Write small synthetic traces with fixed log times (golden traces, tests, benchmarks).

A :class:`SyntheticTrace` scripts a conversation: requests the robot sends, responses the
reference vision system gives (or that the script dictates, to break a rule), connection and
program events. Log times advance by a fixed step, so the same script gives the same messages.
"""
from __future__ import annotations

import json
import os
from typing import Any

from ..protocol.clock import SimulatedClock
from .format import TraceMetadata
from .writer import TraceWriter
from ..vision.system import VisionSystem
from .format import DIRECTION_TOPIC

START_NS = 1_700_000_000_000_000_000
STEP_NS = 1_000_000                      # 1 ms between records


class SyntheticTrace:
    """``with SyntheticTrace(path) as t: t.ask("101,1,0,0,0,0,0,0,0,0")``."""

    def __init__(self, path: str | os.PathLike[str], profile: str = "2.2", max_per_reply: int = 20,
                 scene: str | None = "certification", attach_scene: bool = False, compress: bool = True,
                 start_ns: int = START_NS, step_ns: int = STEP_NS, model_max_per_reply: int | None = None) -> None:
        metadata = TraceMetadata(source="synthetic", vision_endpoint="127.0.0.1:50000", clock="simulated",
                                 interface_version=profile, max_per_reply=str(max_per_reply))
        self._annotation: tuple[int | None, int | None] | None = None
        self.writer = TraceWriter(path, metadata, compress=compress, flush_interval_s=3600.0,
                                  chunk_size=1024 * 1024)
        self.clock = SimulatedClock(start_ns)
        self.step_ns = step_ns
        self.model = None
        if scene is not None:
            self.model = VisionSystem(scene, profile, clock=self.clock, max_per_reply=model_max_per_reply or max_per_reply)
            if attach_scene:
                # Compact JSON: attachments are stored uncompressed and golden traces are committed.
                compact = json.dumps(json.loads(self.model.scene.to_json()), separators=(",", ":"), sort_keys=True)
                self.writer.attach("scene.json", "application/json", compact.encode(), self.clock.now_ns())
        self.path = os.fspath(path) if isinstance(path, (str, os.PathLike)) else None
        self.cut_at: int | None = None
        self.current: int | None = None
        self.next_conn = 1
        self.closed_file = False

    # --- time and annotations ---------------------------------------------------------------------
    def _now(self) -> int:
        if self._rewind:
            rewind, self._rewind = self._rewind, 0
            return self.clock.now_ns() - rewind
        self.clock.advance(self.step_ns / 1e9)
        return self.clock.now_ns()

    _rewind = 0

    def rewind_next(self, ns: int) -> None:
        """Give the next record a log time ``ns`` before the last one (TRC-004 cases)."""
        self._rewind = ns

    def annotate_next(self, cmd: int | None, status: int | None) -> None:
        """Write the next frame with these cmd / status annotations (TRC-005 cases)."""
        self._annotation = (cmd, status)

    def _take_annotation(self) -> tuple[int | None, int | None] | None:
        value, self._annotation = self._annotation, None
        return value

    def skip_sequence(self, direction: str = "request") -> None:
        """Leave a gap in a frame channel's sequence numbers (TRC-002 cases: lost frames)."""
        writer = self.writer
        channel_id = writer._channel_id(DIRECTION_TOPIC[direction])   # noqa: SLF001 - a deliberate fault
        writer._sequences[channel_id] += 1                              # noqa: SLF001

    # --- connections -----------------------------------------------------------------------------
    def open(self) -> int:
        conn = self.next_conn
        self.next_conn += 1
        self.writer.connection(conn, "open", f"127.0.0.1:{40000 + conn}", self._now())
        self.current = conn
        return conn

    def close(self, conn: int | None = None, event: str = "close") -> None:
        if conn is None:
            if self.current is None:
                raise ValueError("close() without a connection needs one open (the current one)")
            conn = self.current
        self.writer.connection(conn, event, f"127.0.0.1:{40000 + conn}", self._now())
        if conn == self.current:
            self.current = None

    def _conn(self, conn: int | None) -> int:
        if conn is not None:
            return conn
        if self.current is None:
            return self.open()
        return self.current

    # --- frames ----------------------------------------------------------------------------------
    def request(self, text: str | bytes, conn: int | None = None, partial: bool = False) -> None:
        data = _bytes(text, not partial)
        self.writer.frame(self._conn(conn), "request", data, self._now(), partial=partial,
                          annotation=self._take_annotation())

    def response(self, text: str | bytes, conn: int | None = None, partial: bool = False) -> None:
        data = _bytes(text, not partial)
        self.writer.frame(self._conn(conn), "response", data, self._now(), partial=partial,
                          annotation=self._take_annotation())

    def ask(self, request: str, response: str | None = None, conn: int | None = None) -> str:
        """Send a request; the model answers unless ``response`` dictates the answer (the model
        still sees the request, so its state follows the conversation). Returns the answer."""
        self.request(request, conn)
        answer = None
        if self.model is not None:
            answer = self.model.handle_frame(_bytes(request, True)).decode("ascii")
        if response is not None:
            answer = response if response.endswith("\r") else response + "\r"
        if answer is None:
            raise ValueError(f"no model and no response given for {request!r}")
        self.response(answer, conn)
        return answer.rstrip("\r")

    def fetch_all(self, request: str, conn: int | None = None, limit: int = 1000) -> list[str]:
        """Repeat a fetch until all-sent 1 or an error, as the robot library does."""
        answers = []
        for _ in range(limit):
            answer = self.ask(request, conn=conn)
            answers.append(answer)
            fields = answer.split(",")
            if len(fields) < 3 or fields[2] != "0" or fields[1] in ("1002", "1020", "2022"):
                break
        return answers

    # --- program events --------------------------------------------------------------------------
    def event(self, kind: str, name: str, args: list[Any] | None = None, result: Any = None,
              g_mm_status: int | None = None, error: str | None = None, conn: int | None = None) -> None:
        self.writer.program_event({"conn": conn if conn is not None else self.current, "kind": kind, "name": name,
                                   "args": args or [], "result": result, "g_mm_status": g_mm_status,
                                   "error": error}, self._now())

    def mark_cut(self) -> None:
        """Flush, and remember the file size here: a TRC-003 case cuts the file just after it."""
        self.writer.flush()
        if self.path is not None:
            self.cut_at = os.path.getsize(self.path)

    # --- file ------------------------------------------------------------------------------------
    def finish(self) -> None:
        if not self.closed_file:
            self.closed_file = True
            self.writer.close()

    def __enter__(self) -> "SyntheticTrace":
        return self

    def __exit__(self, *exc: object) -> None:
        self.finish()


def _bytes(text: str | bytes, terminate: bool) -> bytes:
    data = text.encode("latin-1") if isinstance(text, str) else bytes(text)
    if terminate and not data.endswith(b"\r"):
        data += b"\r"
    return data
