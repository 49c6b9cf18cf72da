"""One robot-side case as steps: what a call returned, what it sent, what the peer did, and the
marks certification's step runner writes around each call (``log`` events named CERT_EVENT, which
no program's log line can be: arcs/lua_boot.py) so the judge can cut the trace into steps.

Shared by the runner (which writes the marks), the judge (which reads them) and the checker
bridge (which attributes the checker's findings to a step).
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from ...arcs.runtime import CertStep as StepResult   # one step as the runner recorded it
from ...protocol.library_calls import resolve
from .peer import PeerAction



@dataclass
class Step:
    number: int                    # 1-based within the case's steps
    call: str
    expect: dict[str, Any]
    result: StepResult | None
    requests: list[bytes]          # without \r, in send order
    actions: list[PeerAction | None]
    event: dict[str, Any] | None = None
    started_ns: int | None = None   # simulated clock at the call and at its return
    ended_ns: int | None = None

    @property
    def function(self) -> str:
        """The library function that runs (a dispatcher resolved to its option)."""
        match = re.match(r"\s*([A-Za-z_]\w*)\s*\(\s*(?:\"([^\"]*)\"|'([^']*)')?", self.call)
        if not match:
            return ""
        call = resolve(match.group(1), [match.group(2) or match.group(3)] if (match.group(2) or match.group(3))
                       else [], [], None, None)
        return call.name

    def injected_failure(self) -> bool:
        """The outcome the library must report is a local failure arcsmm caused (3099)."""
        if self.expect.get("status") == 3099:
            return True
        last = self.actions[-1] if self.actions else None
        return last is not None and last.fault is not None and last.fault.comm_failure


def at_step(step: Step | None, observed: str | None) -> str:
    if step is None:
        return observed or ""
    prefix = f"step {step.number} {step.call}: "
    text = observed or ""
    return text if text.startswith("step ") else prefix + text
