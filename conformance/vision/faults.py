"""Error injection: decides whether a request that would succeed answers a scene's error instead.

Reads the scene's ``errors`` rules (``scene.ErrorRule``) and counts matches per rule; the
reference vision system asks it at the moment a request would succeed. Pure: no protocol
state of its own beyond the per-rule counters, no I/O.
"""
from __future__ import annotations

from typing import Sequence

from .scene import ErrorRule


class FaultInjector:
    """Every rule that matches a request counts it; the first rule (in scene order) whose
    count falls in its nth / times window answers."""

    def __init__(self, rules: Sequence[ErrorRule]) -> None:
        self._rules = tuple(rules)
        self._matches = [0] * len(self._rules)

    def check(self, command: int, project: int | None = None, run: int | None = None) -> int | None:
        """The status to answer instead of success, or None."""
        fired: int | None = None
        for i, rule in enumerate(self._rules):
            if rule.command != command:
                continue
            if rule.project is not None and rule.project != project:
                continue
            if rule.run is not None and rule.run != run:
                continue
            self._matches[i] += 1
            if fired is None and rule.fires_on(self._matches[i]):
                fired = rule.status
        return fired

    def counts(self) -> tuple[int, ...]:
        """How many requests each rule has matched so far (for snapshots)."""
        return tuple(self._matches)
