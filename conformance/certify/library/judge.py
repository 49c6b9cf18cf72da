"""Robot-side certification: judging one case from what the library did (rules.md rule IDs).

Two sources, one finding per observation: the case's step expectations (requests sent, g_mm_status,
returned values) and the generic streaming checker run over the case's trace (wire + program events),
of which only the rules that judge the *library* count — never the calling sequence arcsmm's case
script chose, never a fault arcsmm injected (the checker is told which local failures it caused).
"""
from __future__ import annotations

import functools
import re
from typing import Any, Sequence

from ...protocol import catalog as cat
from ..catalog import Case, fill_placeholders
from .checker import checker_findings
from ...arcs.api import load_api
from ...arcs.runtime import CERT_END_MARK as END_MARK
from ...arcs.runtime import CERT_EVENT
from ...arcs.runtime import CERT_STEP_MARK as STEP_MARK
from .steps import Step, StepResult, at_step
from .expect import request_problem, returns_problem, show
from .peer import PeerAction
from ...check.findings import FAIL, NON_STRICT, Finding
from ...protocol.library_calls import FETCH_FUNCTIONS, STORE_READERS
from ...check.rules.catalog import RULES

# When the library misread a late reply (FRM-009), what follows in that step is its consequence.
CONSEQUENCES = frozenset({"STS-007", "IDX-011", "IDX-006"})


def judge_case(case: Case, profile: cat.Profile, records: Sequence[Any], results: Sequence[StepResult | None],
               first: int, actions: Sequence[PeerAction], values: dict[str, str], stopped: str | None,
               load_error: str | None, prelude: Sequence[tuple[str, StepResult | None]] = ()) -> list[Finding]:
    steps, index_step = _segment(case, records, results, first, actions)
    out: list[Finding] = []
    if load_error is not None:
        out.append(_finding("STS-007", case, None, "the library loads with require(\"mm_arcs\")",
                            f"loading it raised: {load_error}"))
    for call, res in prelude:
        if res is not None and not res.ok:
            out.append(_finding("STS-007", case, None, f"{call} returns without raising a Lua error",
                                f"case setup {call}: raised: {res.error}"))
    for step in steps:
        out.extend(_judge_step(case, profile, step, values, stopped))
        out.extend(_unrecorded_call(case, step))
    out.extend(checker_findings(case, profile, records, steps, index_step))
    return _one_per_observation(out)


def _unrecorded_call(case: Case, step: Step) -> list[Finding]:
    """STS-007 is judged on the ``call`` event the runtime writes for every outermost mm_* call. A
    library function that returned and left none was defined where the runtime does not see it
    (rawset past the environment that loaded it): its calls cannot be judged, which fails them."""
    name = re.match(r"\s*([A-Za-z_]\w*)", step.call)
    if name is None or name.group(1) not in _library_names() or step.result is None or not step.result.ok:
        return []
    if step.event is not None:
        return []
    return [_finding("STS-007", case, step, f"a call event for {name.group(1)} (the runtime records every mm_* call)",
                     f"{step.call} returned and left none: the library defines it out of the runtime's sight "
                     "(set with rawset past the environment that loaded it?), so its status cannot be judged")]


@functools.lru_cache(maxsize=1)
def _library_names() -> frozenset[str]:
    api = load_api()
    return frozenset(api.mm_functions) | frozenset(api.mm_aliases)


# ------------------------------------------------------------------------------ segmenting
def _segment(case: Case, records: Sequence[Any], results: Sequence[StepResult | None], first: int,
             actions: Sequence[PeerAction]) -> tuple[list[Step], dict[int, int]]:
    """Case steps with their requests, peer actions and call event; record index -> step number."""
    by_conn: dict[int, list[PeerAction]] = {}
    for a in actions:
        by_conn.setdefault(a.conn, []).append(a)
    seen: dict[int, int] = {}
    steps = [Step(n, s.call, dict(s.expect), results[n - 1] if n - 1 < len(results) else None, [], [])
             for n, s in enumerate(case.steps, 1)]
    current: int | None = None
    index_step: dict[int, int] = {}
    for i, r in enumerate(records):
        if r.kind == "event" and r.program_event.get("kind") == "log":
            # Only the step runner's marks cut the trace: the library's own log lines never do.
            text = str((r.program_event.get("args") or [""])[0]) if r.program_event.get("name") == CERT_EVENT else ""
            if text.startswith(STEP_MARK):
                k = int(text[len(STEP_MARK):]) - first
                current = k if k >= 1 else None
                if current is not None:
                    steps[current - 1].started_ns = r.log_time_ns
            elif text.startswith(END_MARK):
                if current is not None:
                    steps[current - 1].ended_ns = r.log_time_ns
                current = None
            continue
        if current is not None:
            index_step[i] = current
        if r.kind == "frame" and r.direction == "request":
            n = seen.get(r.conn, 0)
            seen[r.conn] = n + 1
            peer = by_conn.get(r.conn, [])
            if current is not None:
                steps[current - 1].requests.append(r.data.rstrip(b"\r"))
                steps[current - 1].actions.append(peer[n] if n < len(peer) else None)
        elif r.kind == "event" and r.program_event.get("kind") == "call" and current is not None:
            steps[current - 1].event = r.program_event
    return steps, index_step


# ------------------------------------------------------------------------------ step expectations
def _judge_step(case: Case, profile: cat.Profile, step: Step, values: dict[str, str],
                stopped: str | None) -> list[Finding]:
    expect, fn = step.expect, step.function
    fetch = fn in FETCH_FUNCTIONS
    default_rule = "IDX-011" if fetch else "IDX-006" if fn in STORE_READERS else "STS-007"
    rule = expect.get("rule")
    res = step.result
    if res is None:
        why = stopped or "the program ended before this call"
        return [_finding("IDX-011" if fetch else "STS-007", case, step, f"{step.call} returns", why)]
    if not res.ok:
        return [_finding(rule or "STS-007", case, step, f"{step.call} returns without raising a Lua error",
                         f"raised: {res.error}")]
    out: list[Finding] = []
    if "sends" in expect:
        out.extend(_sends(case, profile, step, [fill_placeholders(s, values) for s in expect["sends"]], rule, fetch))
    if "requests" in expect and len(step.requests) != int(expect["requests"]):
        many = len(step.requests) > int(expect["requests"])
        out.append(_finding(rule or ("SEQ-012" if fetch and many else "IDX-011" if fetch else "STS-007"), case, step,
                            f"{expect['requests']} requests", f"{len(step.requests)} requests"))
    if "waits" in expect and step.started_ns is not None and step.ended_ns is not None:
        lo, hi = (float(v) for v in expect["waits"])
        took = (step.ended_ns - step.started_ns) / 1e9
        if not lo <= took <= hi:
            out.append(_finding(rule or "STS-007", case, step, f"the call returns after {lo:g}-{hi:g} s "
                                "(the receive timeout)", f"it returned after {took:.3f} s (simulated)"))
    if "status" in expect:
        want = res.before if expect["status"] == "unchanged" else int(expect["status"])
        if res.status != want:
            how = "unchanged" if expect["status"] == "unchanged" else "set"
            out.append(_finding("STS-007", case, step, f"g_mm_status {want!r} ({how})",
                                f"g_mm_status {res.status!r}" + _unread_reply(case, step, res)))
    if "returns" in expect:
        problem = returns_problem(expect["returns"], res.values, profile)
        if problem is not None:
            out.append(_finding(rule or default_rule, case, step, f"returns {show(expect['returns'])}",
                                f"returned {show(res.values)} ({problem})"))
    return out


def _unread_reply(case: Case, step: Step, res: StepResult) -> str:
    """Why a library reported a local failure for a reply that did arrive: said when the peer sent
    the whole reply to the step's last request and injected nothing, naming the controller reading
    the library most likely tripped over (arcs-api.md §3.6)."""
    last = step.actions[-1] if step.actions else None
    if res.status != 3099 or last is None or last.fault is not None or last.reply is None \
            or not last.reply.endswith(b"\r"):
        return ""
    cause = (step.event or {}).get("error")
    text = (f" ({cause})" if cause else "") + f", though the reply {last.reply.decode('latin-1')!r} arrived whole"
    variant = case.setup.get("controller")
    if getattr(variant, "suffix_read", None) == "dropped":
        text += (": this controller drops the suffix from the text socketReadString stores (arcs-api.md "
                 "§3.6, socket.h's example), so a library that waits for the \\r in what it read never "
                 "sees one; read with suffix \"\" and cut each reply at \\r")
    return text


def _sends(case: Case, profile: cat.Profile, step: Step, expected: list[str], rule: str | None,
           fetch: bool) -> list[Finding]:
    got = [r.decode("latin-1") for r in step.requests]
    if len(got) != len(expected):
        many = len(got) > len(expected)
        default = ("SEQ-012" if many else "IDX-011") if fetch else "STS-007"
        why = ""
        if not got and (case.setup.get("robot") or {}).get("earlier_program"):
            why = (" (nothing reached the vision system: an earlier program left the socket name open, and "
                   "socketOpen of a name still open does not connect anew, arcs-api.md §3.8; close it first)")
        return [_finding(rule or default, case, step, f"requests {expected}", f"requests {got}{why}")]
    for want, have in zip(expected, got):
        problem = request_problem(want, have, profile)
        if problem is not None:
            return [_finding(rule or problem[0], case, step, f"request {want}", f"{have} ({problem[1]})")]
    return []


# ------------------------------------------------------------------------------ findings and runs
def _finding(rule: str, case: Case, step: Step | None, expected: str, observed: str) -> Finding:
    meta = RULES[rule]
    verdict = FAIL if meta.level == "MUST" else NON_STRICT
    conn = None
    if step is not None and step.event is not None:
        conn = step.event.get("conn")
    return Finding(rule, verdict, meta.level, "robot", conn, case=case.id, expected=expected,
                   observed=at_step(step, observed))


def _step_of(f: Finding) -> str:
    match = re.match(r"step (\d+) ", f.observed or "")
    return match.group(1) if match else ""


def _one_per_observation(findings: list[Finding]) -> list[Finding]:
    """One finding per rule and step; after a misread late reply (FRM-009) its consequences in the
    same step are not reported again."""
    misread = {_step_of(f) for f in findings if f.rule == "FRM-009"}
    seen: set[tuple[str, str]] = set()
    out: list[Finding] = []
    for f in findings:
        key = (f.rule, _step_of(f))
        if key in seen or (f.rule in CONSEQUENCES and key[1] in misread and key[1] != ""):
            continue
        seen.add(key)
        out.append(f)
    return out


__all__ = ["StepResult", "judge_case"]
