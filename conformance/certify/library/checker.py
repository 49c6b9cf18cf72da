"""Robot-side certification: the generic streaming checker over one case's trace, library rules only.

The case's trace (the runtime's wire, connection events and program events) is fed to the checker;
of its findings only the rules that judge the *library* count (not the calling sequence arcsmm's case
script chose), not those a step names as judging the harness, and not a repeated fetch that the case
script itself started. The checker is told which local failures arcsmm injected, so a library that
does not name their cause in ``g_mm_last_error`` is still judged by the status it must report.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Sequence

from ...protocol import catalog as cat
from ..catalog import Case
from ...check.findings import Finding
from ...check.engine import Checker
from ...trace.format import DIRECTION_TOPIC, TOPIC_CONNECTION, TOPIC_PROGRAM_EVENT
from ...trace.records import ConnectionRecord, FrameRecord, ProgramEventRecord
from .steps import Step, at_step

# Checker rules that judge the library itself (not the program's choice of calls).
LIBRARY_RULES = frozenset({"FRM-001", "FRM-002", "FRM-005", "FRM-007", "FRM-008", "FRM-009", "STS-007",
                           "IDX-006", "IDX-011", "VAL-001", "VAL-002", "VAL-003", "SEQ-011", "SEQ-012"})
INJECTED = "injected by arcsmm"     # the `error` a call event gets when arcsmm caused the failure


def checker_findings(case: Case, profile: cat.Profile, records: Sequence[Any], steps: list[Step],
                     index_step: dict[int, int]) -> list[Finding]:
    checker = Checker(profile)
    injected = {id(s.event) for s in steps if s.event is not None and s.injected_failure()}
    out: list[tuple[int, Finding]] = []
    seq: dict[str, int] = {}
    first_request: set[int] = set()
    step_started: set[int] = set()
    for i, r in enumerate(records):
        k = index_step.get(i)
        if r.kind == "frame":
            if r.direction == "request" and k is not None and k not in step_started:
                step_started.add(k)
                first_request.add(i)
            rec: Any = FrameRecord.of(r.conn, r.direction, _next(seq, DIRECTION_TOPIC[r.direction]), r.log_time_ns,
                                      r.data, r.partial)
        elif r.kind == "connection":
            rec = ConnectionRecord(r.conn, r.event, r.peer or "", TOPIC_CONNECTION, _next(seq, TOPIC_CONNECTION),
                                   r.log_time_ns, {})
        else:
            e = r.program_event
            error = e.get("error")
            if id(e) in injected and error is None:
                error = INJECTED
            rec = ProgramEventRecord(e.get("conn"), e.get("kind"), e.get("name"), list(e.get("args") or []),
                                     e.get("result"), e.get("g_mm_status"), error, TOPIC_PROGRAM_EVENT,
                                     _next(seq, TOPIC_PROGRAM_EVENT), r.log_time_ns, {})
        for f in checker.feed(rec):
            out.append((i, f))
    keep: list[Finding] = []
    for i, f in out:
        if f.rule not in LIBRARY_RULES or f.side != "robot":
            continue
        k = index_step.get(i)
        step = steps[k - 1] if k is not None else None
        if step is not None and f.rule in (step.expect.get("harness") or ()):
            continue
        if f.rule == "SEQ-012" and i in first_request:
            continue        # the case script called the fetch again, not the library's loop
        keep.append(dataclasses.replace(f, case=case.id, observed=at_step(step, f.observed)))
    return keep


def _next(seq: dict[str, int], channel: str) -> int:
    seq[channel] = seq.get(channel, 0) + 1
    return seq[channel]


__all__ = ["checker_findings", "LIBRARY_RULES", "INJECTED"]
