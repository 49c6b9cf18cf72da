"""Feed a conversation to the checker in memory: no MCAP file, no socket.

A conversation is a list of ``(request, response)`` frame texts (``response`` None: unanswered) on
one connection, in order, as :class:`~arcsmm.conformance.trace.synthetic.SyntheticTrace` would write
them; the records are what ``trace.reader`` would read back from such a file, so the findings are the
same as ``check_trace`` gives for it (tests/check/test_in_memory.py holds the two together).
"""
from __future__ import annotations

from typing import Iterable

from arcsmm.conformance.check.engine import Checker
from arcsmm.conformance.check.findings import Finding
from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.trace.format import TOPIC_CONNECTION
from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord, TraceRecord
from arcsmm.conformance.vision.scene import Scene

T0 = 1_700_000_000_000_000_000
STEP_NS = 1_000_000


def records(conversation: Iterable[tuple[str, str | None]], conn: int = 1) -> list[TraceRecord]:
    """The records of one connection: open, each request and its response, close."""
    out: list[TraceRecord] = []
    now = T0
    sequences = {"request": 0, "response": 0}

    def frame(direction: str, text: str) -> None:
        nonlocal now
        now += STEP_NS
        sequences[direction] += 1
        out.append(FrameRecord.of(conn, direction, sequences[direction], now, (text + "\r").encode("latin-1")))

    out.append(ConnectionRecord(conn, "open", "127.0.0.1:40000", TOPIC_CONNECTION, 1, now, {}))
    for request, response in conversation:
        frame("request", request)
        if response is not None:
            frame("response", response)
    out.append(ConnectionRecord(conn, "close", "127.0.0.1:40000", TOPIC_CONNECTION, 2, now + STEP_NS, {}))
    return out


def check_conversation(conversation: Iterable[tuple[str, str | None]], profile: str = "2.2",
                       scene: Scene | None = None, max_per_reply: int = 20) -> list[Finding]:
    """Every finding the checker gives for the conversation, in order."""
    checker = Checker(cat.get_profile(profile), max_per_reply, scene=scene)
    findings: list[Finding] = []
    for record in records(conversation):
        findings.extend(checker.feed(record))
    findings.extend(checker.finish(complete=True))
    return findings
