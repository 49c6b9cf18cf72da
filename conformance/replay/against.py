"""``replay --against``: play a script's robot side to a live vision system and compare the answers.

Recorded connections are replayed one after another in file order (overlapping ones too), each
request after its recorded pause unless ``fast``; every answer is compared with the recorded one
(replay/compare.py) and the new conversation goes to a trace sink. It neither checks rules nor
writes reports (replay.py does); every socket read has a timeout.
"""
from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from typing import Callable

from ..net.client import FrameSocket, TargetUnreachable
from ..check.findings import FAIL, Finding
from ..protocol.framing import show_frame
from .compare import compare_response
from .script import RecordedConnection, RecordedExchange, ReplayScript
from ..check.rules.catalog import RULES
from ..net.server import format_address
from ..protocol.framing import FrameSink
from ..trace.format import TOPIC_REQUEST, TOPIC_RESPONSE

# A recorded pause longer than this is shortened to it: a field trace may sit idle for an hour
# between shifts, and no protocol behaviour depends on a pause beyond the 3 s notify lifetime.
MAX_PAUSE_S = 30.0
# Requests in a row the target leaves without any reply (its --timeout each) before the replay stops.
UNANSWERED_IN_A_ROW = 3

log = logging.getLogger("arcsmm.replay")


@dataclass
class AgainstOptions:
    host: str
    port: int
    fast: bool = False
    tolerance: float | None = None
    timeout: float = 10.0
    convention: str = "sxyz"


@dataclass
class AgainstOutcome:
    findings: list[Finding] = field(default_factory=list)
    exchanges: int = 0                    # requests sent
    connections: int = 0                  # connections opened
    notes: list[str] = field(default_factory=list)


class AgainstPlayer:
    """Plays one script. ``sleep`` and ``now_ns`` are injectable so tests need not wait."""

    def __init__(self, script: ReplayScript, options: AgainstOptions, trace: FrameSink,
                 sleep: Callable[[float], None] = time.sleep, now_ns: Callable[[], int] = time.time_ns) -> None:
        self.script = script
        self.options = options
        self.trace = trace
        self.sleep = sleep
        self.now_ns = now_ns
        self.outcome = AgainstOutcome()
        self._next_conn = 1
        self._seq = {TOPIC_REQUEST: 0, TOPIC_RESPONSE: 0}
        self._last_recorded: int | None = None   # log time of the last recorded record passed
        self._unanswered_in_a_row = 0            # requests the target left without a reply, in a row

    # ------------------------------------------------------------------------ public
    def play(self) -> AgainstOutcome:
        """Replay every connection. Raises :class:`TargetUnreachable` if the first connect fails."""
        self._note_overlaps()
        for index, recorded in enumerate(self.script.connections):
            if not recorded.exchanges:
                continue   # a connection that carried nothing: nothing to reproduce
            played = self._play_connection(recorded, first=self.outcome.connections == 0)
            if played is not True:
                left = sum(len(c.exchanges) for c in self.script.connections[index + 1:]) + (played or 0)
                why = ("became unreachable" if played is False else
                       f"answered none of {UNANSWERED_IN_A_ROW} requests in a row within {self.options.timeout:g} s")
                self.outcome.notes.append(f"replay stopped: {self.options.host}:{self.options.port} {why}; "
                                          f"{left} later recorded request(s) not sent")
                break
        return self.outcome

    # ------------------------------------------------------------------- connections
    def _connect(self, first: bool) -> FrameSocket | None:
        try:
            link = FrameSocket(self.options.host, self.options.port, self.options.timeout, self._next_conn)
        except OSError as exc:
            if first:
                raise TargetUnreachable(f"cannot connect to {format_address(self.options.host, self.options.port)}: "
                                        f"{exc.strerror or exc}") from None
            return None
        self._next_conn += 1
        self.outcome.connections += 1
        self.trace.connection(link.conn, "open", link.local, self.now_ns())
        return link

    def _close(self, link: FrameSocket) -> None:
        link.close()
        self.trace.connection(link.conn, link.closed_by_peer or "close", link.local, self.now_ns())

    def _play_connection(self, recorded: RecordedConnection, first: bool) -> bool | int:
        """True when played; False when the target could not be reached again; the number of its
        requests not sent when the target stopped answering (UNANSWERED_IN_A_ROW). Either stops
        the replay: a target that accepts and never answers would otherwise cost every request's
        timeout (a 4,000-request trace at 10 s: 11 hours)."""
        self._pause_until(recorded.first_time)
        link = self._connect(first)
        if link is None:
            return False
        for number, ex in enumerate(recorded.exchanges):
            if self._unanswered_in_a_row >= UNANSWERED_IN_A_ROW:
                if link is not None:
                    self._close(link)
                return len(recorded.exchanges) - number
            if link is None or link.closed_by_peer:
                # The recorded robot kept talking on this connection; this one is gone, so carry
                # on over a new one, as a robot library reconnects after a failure.
                if link is not None:
                    self._close(link)
                link = self._connect(first=False)
                if link is None:
                    return False
            self._pause_until(ex.request_time)
            if not self._exchange(link, ex):
                self._close(link)
                link = None
        if link is not None:
            self._close(link)
        if recorded.end_time is not None:
            self._last_recorded = max(self._last_recorded or 0, recorded.end_time)
        return True

    # ---------------------------------------------------------------------- exchanges
    def _exchange(self, link: FrameSocket, ex: RecordedExchange) -> bool:
        """Send one recorded request and judge the answer; False when the link is unusable."""
        conn = link.conn
        sent = link.send(ex.request)
        req_time = self.now_ns()
        req_seq = self._frame(conn, "request", ex.request, req_time, ex.partial)
        self.outcome.exchanges += 1
        if ex.partial:
            return False   # the recording ends this connection here, mid-frame
        reply = link.read_frame(self.options.timeout) if sent else None
        self._last_recorded = ex.response_time or ex.request_time
        if reply is None and ex.response is not None and not link.closed_by_peer:
            self._unanswered_in_a_row += 1
        elif reply is not None:
            self._unanswered_in_a_row = 0
        if reply is not None:
            reply_time = self.now_ns()
            seq = self._frame(conn, "response", reply, reply_time)
            if ex.response is None:
                self.outcome.notes.append(f"conn {conn}: {show_frame(ex.request)} was answered {show_frame(reply)}; "
                                          "the recording has no answer to it")
                return True
            mismatch = compare_response(ex.request, ex.response, reply, self.script.profile,
                                        self.options.tolerance, self.options.convention)
            if mismatch is not None:
                self._finding(mismatch.rule, conn, TOPIC_RESPONSE, seq, reply_time, mismatch.expected,
                              mismatch.observed)
            return True
        partial = link.pending
        end_time = self.now_ns()
        if partial:
            self._frame(conn, "response", partial, end_time, partial=True)
        if ex.response is None:
            return False   # no answer now either: reproduced as recorded
        why = (f"the vision system {'reset' if link.closed_by_peer == 'reset' else 'closed'} the connection"
               if link.closed_by_peer else f"no complete response within {self.options.timeout:g} s")
        if partial:
            self._finding("FRM-001", conn, TOPIC_RESPONSE, self._seq[TOPIC_RESPONSE], end_time,
                          f"{show_frame(ex.response)} (recorded), ending in \\r",
                          f"{show_frame(partial)} without \\r; {why}")
        else:
            self._finding("FRM-003", conn, TOPIC_REQUEST, req_seq, req_time,
                          f"one response to {show_frame(ex.request)}, recorded {show_frame(ex.response)}",
                          f"none: {why}")
        return False

    # -------------------------------------------------------------------------- helpers
    def _pause_until(self, recorded_time: int) -> None:
        """Wait the recorded pause between the last recorded record passed and ``recorded_time``."""
        last, self._last_recorded = self._last_recorded, max(self._last_recorded or 0, recorded_time)
        if self.options.fast or last is None:
            return
        pause = (recorded_time - last) / 1e9
        if pause > 0:
            self.sleep(min(pause, MAX_PAUSE_S))

    def _frame(self, conn: int, direction: str, data: bytes, log_time: int, partial: bool = False) -> int:
        self.trace.frame(conn, direction, data, log_time, partial)
        topic = TOPIC_REQUEST if direction == "request" else TOPIC_RESPONSE
        self._seq[topic] += 1   # mirrors the writer's per-channel sequence (starts at 1)
        return self._seq[topic]

    def _finding(self, rule_id: str, conn: int, channel: str, sequence: int, log_time: int,
                 expected: str, observed: str) -> None:
        rule = RULES[rule_id]
        log.info("conn %s: %s: expected %s, observed %s", conn, rule_id, expected, observed)
        self.outcome.findings.append(Finding(
            rule=rule_id, verdict=FAIL, level=rule.level, side="vision", conn=conn, channel=channel,
            sequence=sequence, log_time=log_time, expected=expected, observed=observed))

    def _note_overlaps(self) -> None:
        """Say so when the recording had connections open at the same time (replayed in turn)."""
        spans = [(c.first_time, max([c.end_time or 0, *(e.response_time or e.request_time for e in c.exchanges)]),
                  c.conn) for c in self.script.connections if c.exchanges]
        for (s1, e1, c1), (s2, _e2, c2) in zip(spans, spans[1:]):
            if s2 < e1:
                self.outcome.notes.append(f"recorded connections {c1} and {c2} overlap; replayed one after the other")
