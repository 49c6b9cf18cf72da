"""Check one trace file (or a split recording's parts as one): open it, configure a Checker from its
metadata and attachments, stream it.

The glue between ``trace.reader`` and the pure ``check.engine``; returns a report ``Run`` (plus the
findings in file order for ``--annotate``). Raises ``TraceRefused`` for a file it cannot read;
prints nothing.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from typing import Iterable, Sequence

from ..protocol import catalog as cat
from ..check.engine import Checker
from ..check.findings import Finding
from .formats import Run
from ..trace.format import ATTACHMENT_SCENE
from ..trace.reader import Trace, TraceRefused, open_trace
from ..trace.series import series_records
from ..vision.scene import Scene, scene_from_document
from ..trace.records import TraceProblem

MAX_FINDINGS_PER_RULE = 100     # bounded report for a trace where every frame breaks a rule


@dataclass
class CheckedTrace:
    run: Run
    profile: str


def trace_profile(trace: Trace, override: str | None) -> cat.Profile:
    name = override or trace.metadata.interface_version
    try:
        return cat.get_profile(name)
    except ValueError:
        raise TraceRefused(f"{trace.path}: interface_version {name!r} is not a known profile "
                           f"({', '.join(cat.PROFILES)}); pass --profile") from None


def _scene(trace: Trace) -> tuple[Scene | None, str | None]:
    # A damaged scene.json (CRC mismatch) is not returned: its TRC-001 problem is the one finding.
    attachment = trace.attachment(ATTACHMENT_SCENE)
    if attachment is None:
        return None, None
    try:
        return scene_from_document(json.loads(attachment.data), ATTACHMENT_SCENE), None
    except Exception as exc:  # noqa: BLE001 - SceneError, JSON errors: the attachment is unusable
        return None, f"{ATTACHMENT_SCENE} attachment is not a usable scene: {exc}"


def check_trace(path: str | os.PathLike[str], profile: str | None = None, strict: bool = False,
                ignore: Iterable[str] = (), name: str | None = None, use_scene: bool = True) -> CheckedTrace:
    """Check ``path``; ``profile`` overrides the trace's ``interface_version``."""
    return check_series([path], profile, strict, ignore, name, use_scene)


def check_series(paths: Sequence[str | os.PathLike[str]], profile: str | None = None, strict: bool = False,
                 ignore: Iterable[str] = (), name: str | None = None, use_scene: bool = True,
                 max_chunk_bytes: int | None = None) -> CheckedTrace:
    """Check the parts of one split recording, in the order given, as one conversation
    (trace/series.py): the vision system's state, a fetch under way, an unanswered request carry
    across the parts. The profile, batch limit and scene are the first part's; every part's
    problems count; the recording is complete when its last part is. One path: one trace."""
    traces = [open_trace(path, max_chunk_bytes) for path in paths]
    first = traces[0]
    prof = trace_profile(first, profile)
    for trace in traces:
        trace.attachments  # noqa: B018 - reads them all: every CRC is checked (a mismatch is TRC-001), used or not
    scene, scene_problem = _scene(first) if use_scene else (None, None)
    checker = Checker(prof, int(first.metadata.max_per_reply), scene=scene)
    kept: list[Finding] = []
    per_rule: dict[str, int] = {}

    def keep(findings: Iterable[Finding]) -> None:
        for finding in findings:
            count = per_rule[finding.rule] = per_rule.get(finding.rule, 0) + 1
            if count <= MAX_FINDINGS_PER_RULE:
                kept.append(finding)

    start: int | None = None          # the trace's first log time: findings are shown relative to it
    records = traces[0].records() if len(traces) == 1 else series_records(t.records() for t in traces)
    for record in records:
        if start is None or record.log_time < start:
            start = record.log_time
        keep(checker.feed(record))
    problems = [problem for trace in traces for problem in trace.problems]
    if scene_problem is not None:
        problems.append(TraceProblem("TRC-001", scene_problem))
    truncated = traces[-1].truncated
    keep(checker.finish(complete=not truncated, problems=problems))
    for rule_id, count in per_rule.items():
        if count > MAX_FINDINGS_PER_RULE:
            first_found = next(f for f in kept if f.rule == rule_id)
            kept.append(Finding(rule_id, first_found.verdict, first_found.level, first_found.side,
                                expected=first_found.expected,
                                observed=f"{count - MAX_FINDINGS_PER_RULE} more findings of {rule_id} not listed",
                                index=None))
    results = checker.rule_results()
    default_name = os.fspath(paths[0]) if len(paths) == 1 else f"{os.fspath(paths[0])} .. {os.fspath(paths[-1])}"
    run = Run(name or default_name, results, kept, frames=checker.frames, truncated=truncated, start_time=start)
    ignored = list(ignore)
    if ignored:
        run = run.without(ignored)
    return CheckedTrace(run, prof.name)
