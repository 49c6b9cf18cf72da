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
    return _checked(conversation, profile, scene, max_per_reply)[0]


def rule_results(conversation: Iterable[tuple[str, str | None]], profile: str = "2.2") -> dict[str, str]:
    """Every rule's verdict for the conversation (INAPPLICABLE: nothing to judge, PASS: judged, no finding)."""
    return _checked(conversation, profile, None, 20)[1]


def _checked(conversation: Iterable[tuple[str, str | None]], profile: str, scene: Scene | None,
             max_per_reply: int) -> tuple[list[Finding], dict[str, str]]:
    checker = Checker(cat.get_profile(profile), max_per_reply, scene=scene)
    findings: list[Finding] = []
    for record in records(conversation):
        findings.extend(checker.feed(record))
    findings.extend(checker.finish(complete=True))
    return findings, checker.rule_results()


# ----------------------------------------------------------------------------- several connections
# A step is (conn, request, response) (response None: unanswered). A connection opens just before
# its first step and closes just after its last one, so connections used one after another are
# opened and closed in sequence, and connections whose steps interleave are open together. Sequence
# numbers count per channel (trace-format.md), across connections, as a recorder writes them.
Step = tuple[int, str, str | None]


def on(conn: int, *exchanges: tuple[str, str | None]) -> list[Step]:
    """The exchanges as steps of connection ``conn``."""
    return [(conn, request, response) for request, response in exchanges]


def multi_records(steps: Iterable[Step]) -> list[TraceRecord]:
    steps = list(steps)
    last = {conn: i for i, (conn, _, _) in enumerate(steps)}
    out: list[TraceRecord] = []
    now = T0
    sequences = {"request": 0, "response": 0, "connection": 0}
    opened: set[int] = set()

    def tick() -> int:
        nonlocal now
        now += STEP_NS
        return now

    def connection(conn: int, event: str) -> None:
        sequences["connection"] += 1
        out.append(ConnectionRecord(conn, event, f"127.0.0.1:{40000 + conn}", TOPIC_CONNECTION,
                                    sequences["connection"], tick(), {}))

    def frame(conn: int, direction: str, text: str) -> None:
        sequences[direction] += 1
        out.append(FrameRecord.of(conn, direction, sequences[direction], tick(), (text + "\r").encode("latin-1")))

    for i, (conn, request, response) in enumerate(steps):
        if conn not in opened:
            opened.add(conn)
            connection(conn, "open")
        frame(conn, "request", request)
        if response is not None:
            frame(conn, "response", response)
        if last[conn] == i:
            connection(conn, "close")
    return out


def check_steps(steps: Iterable[Step], profile: str = "2.2", complete: bool = True,
                scene: Scene | None = None) -> list[Finding]:
    """Every finding for the steps; ``complete`` False: the trace was cut off after them."""
    checker = Checker(cat.get_profile(profile), cat.DEFAULT_MAX_PER_REPLY, scene=scene)
    findings: list[Finding] = []
    for record in multi_records(steps):
        findings.extend(checker.feed(record))
    findings.extend(checker.finish(complete=complete))
    return findings
