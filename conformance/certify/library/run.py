"""Robot-side certification (``certify --library FILE.lua``): arcsmm plays the vision system.

Each case loads the library under test into a fresh simulated ARCS runtime (real Lua 5.3), points
every socket at a fresh :class:`FixturePeer` (the reference model of the certification fixture plus
the case's scripted faults, on a loopback port), calls the case's library functions one by one and
ends as one report ``Run``. Judging lives in ``certify.library.judge``; this module only drives.
Every case is bounded: a receive timeout in simulated seconds, and instruction / wall / simulated
time budgets, so a library that loops or waits forever is a finding, not a stalled run.

A library must work on whichever controller it meets, so every case runs once per controller
variant (conformance/arcs/variants.py: each reading of what AUBO's documents leave open); its run is
named ``CASE@VARIANT``. A case may say it applies only to some readings (``controllers:`` in the
case data, e.g. a refused connect that the controller shows at once); under the others it is
INAPPLICABLE.
"""
from __future__ import annotations

import math
import socket
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Iterable

from arcsmm.errors import BadInput, UsageError

from ...arcs.kinematics import ToyArm
from ...arcs.runtime import ArcsRuntime, BudgetExceeded, Budgets, ProgramError, RunOutcome
from ...arcs.trace import MemoryTrace
from ...arcs.lua_compile import compile_error
from ...arcs.variants import PRESETS, ControllerVariant, resolve
from ...protocol import catalog as cat
from ...protocol.clock import SimulatedClock
from ..catalog import Case, RobotStep
from .judge import judge_case
from .steps import StepResult
from .peer import Fault, FixturePeer
from ..cases import Progress, case_run, inapplicable_run, run_catalogue
from ...check.findings import Finding, harness_error
from ...protocol.numbers import format_float
from ...report.formats import Run
from ...vision.scene import Scene
from ...scene_files import load_scene

DEFAULT_LIBRARY_TIMEOUT_S = 2.0       # the library's receive timeout (simulated seconds)
RUNAWAY_CASE_WALL_S = 300.0           # real seconds after which the harness gives a case up (an ERROR)
GIVEN_ADDRESS = ("192.168.10.20", 50000)   # what the program names; the runtime connects to the peer
# CPU time, not wall time: a verdict must not depend on machine load (a loaded machine stopped a
# correct library at 10 wall seconds, a FAIL). The runaway guard in real time stays, far above
# any case, and its stop is the harness's (an ERROR), not the library's.
CASE_BUDGETS = Budgets(max_instructions=40_000_000, max_memory_bytes=128 * 1024 * 1024,
                       max_cpu_seconds=10.0, max_wall_seconds=RUNAWAY_CASE_WALL_S, max_sim_seconds=600.0)
REPLY_GRACE_S = 1.0                   # wall time a request may wait before simulated time jumps


# ------------------------------------------------------------------------------ loading
class LibraryRefused(BadInput):
    """The library file cannot be read or is not Lua 5.3: bad input, one line (exit 2)."""


def load_library(path: str | Path) -> str:
    """The library's source; :class:`LibraryRefused` (one line) when unreadable or not Lua 5.3."""
    from arcsmm.input_files import read_input   # the one opener: regular files only, bounded

    p = Path(path)
    try:
        source = read_input(p, "library", ("program", "other"), "an mm_* library (a Lua file)").decode("utf-8")
    except UsageError as exc:
        raise LibraryRefused(f"--library {exc}") from None
    except UnicodeDecodeError as exc:
        raise LibraryRefused(f"--library {p}: cannot read the file (not UTF-8 text, byte {exc.start})") from None
    problem = compile_error(source, p.name)       # the same Lua 5.3 compile check as `arcsmm lint`
    if problem is not None:
        raise LibraryRefused(f"--library {p}: does not compile as Lua 5.3: {' '.join(str(problem).split())}")
    return source


# ------------------------------------------------------------------------------ running
CONTROLLER_KEY = "controller"       # the variant a case copy runs under (in Case.setup)


def for_controllers(cases: Iterable[Case], controllers: str | Iterable[ControllerVariant] | None = None) -> list[Case]:
    """One copy of every case per controller variant (all presets by default), named CASE@VARIANT,
    variant by variant. Cases already given a variant are kept as they are."""
    variants = resolve(controllers or "all") if controllers is None or isinstance(controllers, str) \
        else list(controllers)
    todo = list(cases)
    if todo and all(CONTROLLER_KEY in c.setup for c in todo):
        return todo
    return [replace(case, id=f"{case.id}@{variant.name}",
                    setup={**case.setup, CONTROLLER_KEY: variant})
            for variant in variants for case in todo]


def run_library_cases(cases: Iterable[Case], library_path: str | Path, profile: str, without: Iterable[str] = (),
                      progress: Progress | None = None,
                      controllers: str | Iterable[ControllerVariant] | None = None) -> list[Run]:
    source = load_library(library_path)
    prof = cat.get_profile(profile)
    scene = load_scene("certification")
    todo = for_controllers(cases, controllers)
    return run_catalogue(todo, lambda case: run_library_case(case, source, prof, scene), without, progress)


def applies_to(case: Case, variant: ControllerVariant) -> bool:
    """``controllers: {axis: [reading, ...]}``: the readings a case is written for (default: all)."""
    wanted = case.setup.get("controllers") or {}
    return all(getattr(variant, axis) in (readings if isinstance(readings, list) else [readings])
               for axis, readings in wanted.items())


def run_library_case(case: Case, source: str, profile: cat.Profile, scene: Scene) -> Run:
    """One case; ``scene`` is the certification fixture, loaded once per run by the caller."""
    variant = case.setup.get(CONTROLLER_KEY) or PRESETS["strict"]
    if not applies_to(case, variant):
        run = inapplicable_run(case)
        run.description = f"{case.description} (not a case for controller {variant.name})"
        return run
    trace = _CountingTrace()
    try:
        findings = _CaseDriver(case, source, profile, trace, scene, variant).run()
    except Exception as exc:  # noqa: BLE001 - a harness bug is this case's ERROR, not a crash of the run
        findings = [harness_error(exc, "the harness to run the case", case.id)]
    return case_run(case, findings, _wire(trace))


@dataclass
class _Setup:
    joints: list[float] | None
    connect: bool
    closed_target: bool
    earlier_program: bool           # a program that connected and ended without closing runs first
    timeout: float
    faults: tuple[Fault, ...]

    @classmethod
    def of(cls, case: Case) -> "_Setup":
        robot = dict(case.setup.get("robot") or {})
        joints = robot.get("joints")
        return cls([float(v) for v in joints] if joints is not None else None, bool(robot.get("connect", True)),
                   robot.get("target") == "closed", robot.get("earlier_program") == "connected", float(case.setup.get("timeout", DEFAULT_LIBRARY_TIMEOUT_S)),
                   tuple(Fault.from_raw(f) for f in case.setup.get("faults") or ()))


class _CountingTrace(MemoryTrace):
    """The runtime's view of the wire, counting what the peer's idleness is compared with."""

    def __init__(self) -> None:
        super().__init__()
        self.requests_sent = 0
        self.framed_received = 0

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False) -> None:
        super().frame(conn, direction, data, log_time_ns, partial)
        if direction == "request":
            self.requests_sent += data.count(b"\r")
        elif not partial:
            self.framed_received += len(data)


class _CaseDriver:
    def __init__(self, case: Case, source: str, profile: cat.Profile, trace: _CountingTrace, scene: Scene,
                 variant: ControllerVariant) -> None:
        self.case, self.source, self.profile, self.trace, self.scene = case, source, profile, trace, scene
        self.variant = variant
        self.setup = _Setup.of(case)

    def steps(self) -> list[RobotStep]:
        host, port = GIVEN_ADDRESS
        prelude = [] if not self.setup.connect else [
            RobotStep(f'mm_init_socket("{host}", {port}, {_lua_number(self.setup.timeout)})'),
            RobotStep("mm_open_socket()")]
        return prelude + list(self.case.steps)

    def run(self) -> list[Finding]:
        steps = self.steps()
        first = len(steps) - len(self.case.steps)
        clock = SimulatedClock()   # the runtime's and the peer's: a fault's delay is on it
        with FixturePeer(self.profile.name, self.setup.faults, self.scene, clock) as peer:
            target = _closed_port() if self.setup.closed_target else peer.address
            runtime = ArcsRuntime(target, trace=self.trace, clock=clock, budgets=CASE_BUDGETS,
                                  reply_grace_s=REPLY_GRACE_S,
                                  peer_is_idle=lambda: peer.idle(self.trace.requests_sent, self.trace.framed_received),
                                  on_clock=peer.release_due, library=self.source,
                                  initial_joints=self.setup.joints, controller=self.variant)
            outcome: RunOutcome | None = None
            stopped: str | None = None
            try:
                if self.setup.earlier_program:
                    runtime.run(earlier_program(self.setup.timeout, self.profile.name), name="earlier_program.lua")
                outcome = runtime.run(program(steps, self.profile.name), name="certification_case.lua",
                                      certification=True)
            except BudgetExceeded as exc:
                if exc.kind == "wall_time":   # real time says nothing of the library: the harness gave up
                    raise RuntimeError(f"the case ran for more than {RUNAWAY_CASE_WALL_S:g} s of real time") from exc
                stopped = str(exc)
            except ProgramError as exc:   # the generated program itself: a harness bug
                raise RuntimeError(f"case program does not compile: {exc}") from exc
            if outcome is not None and outcome.status in ("halted", "error"):
                stopped = f"program {outcome.status}: {outcome.message}"
            results: list[StepResult | None] = [runtime.cert_records.get(k) for k in range(1, len(steps) + 1)]
            actions = list(peer.actions)
        load_error = runtime.cert_load_error
        return judge_case(self.case, self.profile, self.trace.records, results[first:], first, actions,
                          _expected_values(self.setup.joints), stopped, load_error,
                          [(steps[i].call, results[i]) for i in range(first)])


def earlier_program(timeout: float, profile: str) -> str:
    """A program that connects with the library and ends without closing (arcs-api.md §3.8)."""
    host, port = GIVEN_ADDRESS
    return (f'MM_PROFILE = "{profile}"\nrequire("mm_arcs")\n'
            f'mm_init_socket("{host}", {port}, {_lua_number(timeout)})\nmm_open_socket()\n')


def program(steps: list[RobotStep], profile: str) -> str:
    """The Lua program of a case: load the library, then each call through the step runner.

    The runner (arcs/lua_boot.py, ``cert``) is the chunk's argument, a local here: the library
    under test cannot reach it, detect it or replace what it records with, and nothing in the
    program's globals tells it that it runs under certification. The program runs in the plain
    globals, where the library publishes its functions and reads MM_PROFILE, as a program would."""
    lines = [
        f'MM_PROFILE = "{profile}"',
        "local cert = ...",
        'cert.loaded(pcall(require, "mm_arcs"))',
    ]
    for k, step in enumerate(steps, 1):
        lines.append(f"cert.step({k}, function() return {step.call} end)")
    return "\n".join(lines) + "\n"


def _expected_values(joints: list[float] | None) -> dict[str, str]:
    """Placeholders of `sends`: the robot's current joints (deg) and flange pose (mm, deg)."""
    arm = ToyArm()
    q = list(joints) if joints is not None else list(arm.home)
    flange = arm.flange_pose(q)
    joints_deg = [math.degrees(v) for v in q]
    flange_mm_deg = [v * 1000.0 for v in flange[:3]] + [math.degrees(v) for v in flange[3:]]
    return {"joints_deg": ",".join(format_float(v) for v in joints_deg),
            "flange": ",".join(format_float(v) for v in flange_mm_deg)}


def _closed_port() -> tuple[str, int]:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return ("127.0.0.1", port)


def _lua_number(value: float) -> str:
    return repr(float(value)) if not float(value).is_integer() else str(int(value))


def _wire(trace: MemoryTrace) -> list[dict[str, Any]]:
    return [{"dir": r.direction, "conn": r.conn, "text": (r.data or b"").decode("latin-1"), "log_time": r.log_time_ns}
            for r in trace.records if r.kind == "frame"]


__all__ = ["load_library", "run_library_cases", "run_library_case", "program", "for_controllers", "applies_to",
           "DEFAULT_LIBRARY_TIMEOUT_S"]
