"""Replay one side of a trace to a live peer, record the new conversation, and judge it as one run.

``replay_against`` plays the robot side to a vision system, ``replay_serve`` the vision side to a
robot client; both write the new conversation as a trace (source ``replay``, the original's
``scene.json`` attached), check it with ``report.checking`` and fold in the differences from the
recording. Only the side under test is judged (plus trace rules), as in certification. No argument
parsing or report output here (arcsmm/commands/replay.py).
"""
from __future__ import annotations

import contextlib
import os
import tempfile
import time
from dataclasses import dataclass, field
from typing import Callable, Iterable

from arcsmm.output_files import Unwritable, settle, temporary_for

from ..check.engine import Checker
from ..check.findings import INAPPLICABLE, PASS, TRUNCATED, Finding, worse
from .against import AgainstOptions, AgainstPlayer
from .script import ReplayScript, load_script
from .player import DIVERGENCE_RULE, ServeOptions, ServePlayer, serve_script
from ..report.formats import Run
from ..check.rules.catalog import RULES
from ..net.server import format_address
from ..report.checking import check_trace
from ..trace.format import ATTACHMENT_SCENE, TraceMetadata
from ..trace.writer import TraceUnwritable, TraceWriter

COMPARISON_RULES = ("FRM-001", "FRM-003", "FRM-004", "STS-004", "IDX-002", "IDX-003", "VAL-005")
CONTENT_RULES = frozenset({"STS-004", "VAL-005", "IDX-002", "IDX-003"})


@dataclass
class ReplayResult:
    run: Run
    profile: str
    trace_path: str | None           # where the new conversation was kept (None: not asked for)
    notes: list[str] = field(default_factory=list)


# ----------------------------------------------------------------------------- entry points
def replay_against(trace: str | os.PathLike[str], options: AgainstOptions, out_trace: str | None = None,
                   sleep: Callable[[float], None] = time.sleep) -> ReplayResult:
    """Play ``trace``'s robot side to ``options.host:port``. Raises ``TraceRefused`` for a file that
    is no trace, ``TargetUnreachable`` when the first connection fails, OSError for an unwritable
    ``out_trace``."""
    script = load_script(trace)
    options.convention = script.metadata.euler
    endpoint = format_address(options.host, options.port)
    new = _NewTrace(script, out_trace)
    try:
        writer = new.open(endpoint)
        outcome = AgainstPlayer(script, options, writer, sleep=sleep).play()
        new.close()
        what = (f"replay of {os.fspath(trace)} against {endpoint}: {outcome.exchanges} request(s) over "
                f"{outcome.connections} connection(s), {'fast' if options.fast else 'recorded timing'}, "
                f"{'exact' if options.tolerance is None else f'tolerance {options.tolerance:g}'}")
        run = _judge(new.path, script, outcome.findings, other_side="robot", name=os.fspath(trace),
                     description=what, extra_rules=COMPARISON_RULES if outcome.exchanges else ())
    except BaseException:
        new.discard()
        raise
    return ReplayResult(run, script.profile, new.keep(), _notes(script, outcome.notes))


def replay_serve(trace: str | os.PathLike[str], options: ServeOptions, out_trace: str | None = None,
                 on_ready: Callable[[tuple[str, int]], None] = lambda bound: None) -> ReplayResult:
    """Serve ``trace``'s vision side on ``options.host:port`` until the client is done, the idle
    timeout, or SIGINT/SIGTERM. Raises ``TraceRefused``, ``TraceUnwritable`` (checked before it
    listens), or OSError when it cannot listen."""
    script = load_script(trace)
    options.convention = script.metadata.euler
    player = ServePlayer(script, options, trace=None)
    new = _NewTrace(script, out_trace)   # the file first: no ready line for a replay that cannot record

    def ready(bound: tuple[str, int]) -> None:
        # The trace's vision_endpoint is the real bound address (port 0 picks one), so the trace
        # opens here, before the first connection is accepted.
        player.trace = new.open(format_address(*bound))
        on_ready(bound)

    try:
        outcome = serve_script(player, ready)
        assert player.bound is not None   # serve_script started the player (it sets bound) or raised
        new.close()
        what = (f"replay of {os.fspath(trace)}'s vision side to a client on {format_address(*player.bound)}: "
                f"{outcome.requests} request(s) over {outcome.connections} connection(s), "
                f"ended by {outcome.ended_by or 'stop'}")
        run = _judge(new.path, script, outcome.findings, other_side="vision", name=os.fspath(trace),
                     description=what, extra_rules=(DIVERGENCE_RULE,) if outcome.requests or
                     outcome.findings else ())
    except BaseException:
        new.discard()
        raise
    return ReplayResult(run, script.profile, new.keep(), _notes(script, outcome.notes))


# ------------------------------------------------------------------------------- new trace
class _NewTrace:
    """The new conversation's trace: written next to ``out`` (or in a temp dir) and moved into place
    only once closed, so a refused or failed replay leaves no half-written file behind."""

    def __init__(self, script: ReplayScript, out: str | None) -> None:
        self.script = script
        self.out = out
        self.writer: TraceWriter | None = None
        try:
            if out and os.path.isdir(out):
                raise Unwritable(out, IsADirectoryError(21, "Is a directory"))
            if out:
                self.path = temporary_for(out)        # settled over ``out`` by keep()
            else:
                fd, self.path = tempfile.mkstemp(prefix=".arcsmm-replay-", suffix=".mcap")
                os.close(fd)
        except Unwritable as exc:
            raise TraceUnwritable(f"cannot write trace {out}: {exc.reason}") from None
        except OSError as exc:
            raise TraceUnwritable(f"cannot write trace (temporary file): {exc.strerror or exc}") from None

    def open(self, endpoint: str) -> TraceWriter:
        """Start writing (the writer it returns); ``endpoint`` is the vision_endpoint of the new trace."""
        meta = self.script.metadata
        metadata = TraceMetadata(source="replay", vision_endpoint=endpoint, interface_version=meta.interface_version,
                                 encoding=meta.encoding, robot=meta.robot, euler=meta.euler,
                                 max_per_reply=meta.max_per_reply, clock="wall")
        try:
            self.writer = TraceWriter(self.path, metadata)
            if self.script.scene_json is not None:
                # Lets the checker's reference model judge the new answers (STS-004 / VAL-005) too.
                self.writer.attach(ATTACHMENT_SCENE, None, self.script.scene_json, time.time_ns())
        except OSError as exc:
            raise TraceUnwritable(f"cannot write trace {self.out or self.path}: {exc.strerror or exc}") from None
        return self.writer

    def close(self) -> None:
        assert self.writer is not None
        self.writer.close()

    def keep(self) -> str | None:
        """Move the closed trace to ``out`` (or drop it when none was asked for); its final path."""
        if self.out is None:
            self.discard()
            return None
        try:
            settle(self.path, self.out)          # a device in place, else moved with sane permissions
        except Unwritable as exc:
            self.discard()
            raise TraceUnwritable(f"cannot write trace {self.out}: {exc.reason}") from None
        return self.out

    def discard(self) -> None:
        if self.writer is not None and not self.writer.closed:
            with contextlib.suppress(Exception):
                self.writer.close()
        with contextlib.suppress(OSError):
            os.unlink(self.path)


# ---------------------------------------------------------------------------------- judging
def _judge(path: str, script: ReplayScript, differences: list[Finding], other_side: str, name: str,
           description: str, extra_rules: Iterable[str]) -> Run:
    """The checker's run over the new trace, restricted to the side under test, with the
    differences from the recording folded in (one observation, one finding)."""
    checked = check_trace(path, profile=script.profile, name=name)
    run = checked.run
    # A difference from the recording is the observation of its frame: the checker's finding under
    # the same rule, or its reference model's (STS-004 / VAL-005 / IDX-*) view of the same content,
    # is the same observation again (rules.md: one observation, one finding).
    covered = {(f.conn, f.channel, f.sequence) for f in differences}
    same = {(f.rule, f.conn, f.channel, f.sequence) for f in differences}

    def duplicate(f: Finding) -> bool:
        return (f.rule, f.conn, f.channel, f.sequence) in same or \
            (f.rule in CONTENT_RULES and (f.conn, f.channel, f.sequence) in covered)

    # Findings against the scripted side do not count: it is the recording's, not under test.
    kept = [f for f in run.findings if f.side != other_side and not duplicate(f)]
    results: dict[str, str] = {}
    for rule_id, result in run.rule_results.items():
        side = RULES[rule_id].side if rule_id in RULES else "trace"
        if side == other_side:
            results[rule_id] = INAPPLICABLE
        elif result in (PASS, INAPPLICABLE):
            results[rule_id] = result
        else:   # some of its findings may have been left out above: what is left decides
            results[rule_id] = PASS
            for f in kept:
                if f.rule == rule_id:
                    results[rule_id] = worse(f.verdict, results[rule_id])
    for rule_id in extra_rules:
        results.setdefault(rule_id, INAPPLICABLE)
        if results[rule_id] == INAPPLICABLE:
            results[rule_id] = PASS     # every exchange was compared
    for f in differences:
        results[f.rule] = worse(f.verdict, results.get(f.rule, PASS))
    findings = sorted(differences + kept, key=_position)
    if script.problems:
        # A damaged recording replays as much as could be read, and says so as check does: its
        # TRC-001 findings, from the checker's own rule (a fresh checker fed only the problems).
        damage = [f for f in Checker(script.profile).finish(complete=True, problems=script.problems)
                  if f.rule == "TRC-001"]
        for f in damage:
            results["TRC-001"] = worse(f.verdict, results.get("TRC-001", PASS))
        findings[:0] = damage
    if script.truncated:
        # The recording was cut: only what was salvaged could be replayed (TRC-003 of the input).
        results["TRC-003"] = worse(TRUNCATED, results.get("TRC-003", PASS))
        findings.insert(0, Finding("TRC-003", TRUNCATED, "MUST", "trace", expected="a complete recording",
                                   observed=f"{script.path} is truncated; replayed the {script.exchanges} "
                                            "exchange(s) salvaged before the cut"))
    judged = [r for r in results if (RULES[r].side if r in RULES else "trace") != other_side]
    return Run(name, results, findings, description=description, frames=run.frames, truncated=script.truncated,
               rules=judged)


def _position(f: Finding) -> tuple[int, int]:
    return (f.log_time if f.log_time is not None else 0, f.sequence or 0)


def _notes(script: ReplayScript, notes: list[str]) -> list[str]:
    out = list(notes)
    if script.truncated:
        out.insert(0, f"{script.path} is truncated: replayed what was salvaged ({script.exchanges} exchange(s))")
    out.extend(p.message for p in script.problems)
    return out


__all__ = ["AgainstOptions", "ServeOptions", "ReplayResult", "TraceUnwritable", "replay_against", "replay_serve"]
