"""Test harness: run a Lua snippet that uses the mm_* library in the simulated ARCS runtime
against a ScriptedPeer, on a SimulatedClock with short timeouts, under one controller variant
(``controller=``, default strict). The snippet runs in the robot environment with ``sched`` bound.
No assertions here.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from arcsmm.conformance.protocol.clock import Clock, SimulatedClock
from arcsmm.conformance.arcs.runtime import ArcsRuntime, RunOutcome, to_python
from arcsmm.conformance.arcs.trace import MemoryTrace
from .scripted_peer import ScriptedPeer

# A program as a controller runs it: the robot environment first (arcs-api.md §1), then the library.
PRELUDE = """
local sched = require("aubo").sched
local _ENV = sched.select_robot(1)
local mm = require("mm_arcs")
mm_init_socket("192.168.10.20", 50000, {timeout}{profile_arg})
mm_open_socket()
"""


@dataclass
class Run:
    outcome: RunOutcome
    trace: MemoryTrace
    runtime: ArcsRuntime
    peer: ScriptedPeer

    @property
    def requests(self) -> list[str]:
        return list(self.peer.requests)

    def calls(self, name: str | None = None) -> list[dict[str, Any]]:
        return [e for e in self.outcome.events if e["kind"] == "call" and (name is None or e["name"] == name)]

    def last_call(self, name: str | None = None) -> dict[str, Any]:
        return self.calls(name)[-1]

    def value(self, expression: str) -> Any:
        return to_python(self.runtime.lua_eval(expression))


def run_mm(peer: ScriptedPeer, body: str, *, timeout: float = 0.2, profile: str | None = None,
           reply_grace_s: float = 1.0, prelude: bool = True, clock: Clock | None = None,
           **runtime_kw: Any) -> Run:
    trace = MemoryTrace()
    runtime = ArcsRuntime(peer.address, trace=trace, clock=clock or SimulatedClock(),
                          reply_grace_s=reply_grace_s, **runtime_kw)
    profile_arg = f', "{profile}"' if profile else ""
    source = (PRELUDE.format(timeout=timeout, profile_arg=profile_arg) if prelude else "") + body
    outcome = runtime.run(source)
    return Run(outcome, trace, runtime, peer)


def library_module() -> Any:
    """The table require("mm_arcs") returns, loaded in the strict runtime (its helpers:
    format_float, parse_int, ...), callable from Python after the run."""
    runtime = ArcsRuntime()
    outcome = runtime.run('MM_MODULE = require("mm_arcs")')
    assert outcome.status == "completed", outcome.message
    return runtime.lua_eval("MM_MODULE")
