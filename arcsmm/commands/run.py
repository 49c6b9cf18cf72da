"""``arcsmm run``: execute a job (or a program) in the simulated ARCS runtime.

Generates the program when given a job, starts the simulated vision system in-process
(or uses --target), runs the program on one clock with every frame and program event
recorded into a trace, checks the trace, and prints a summary. The work is in generator/
and conformance/; this module wires them and maps outcomes to exit statuses.
"""
from __future__ import annotations

import argparse
import collections
import datetime
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from ..conformance.protocol.clock import SimulatedClock, WallClock
from ..conformance.protocol.codec import frame_annotation
from ..conformance.check.findings import run_verdict
from ..conformance.net.server import ServerThread, format_address
from ..errors import EXIT_FINDINGS, EXIT_INTERNAL, EXIT_OK, UsageError
from .program_log import ProgramLog

DEFAULT_LOOP_CYCLES = 2
SETUP_CALLS = frozenset({"mm_init_socket", "mm_open_socket"})
START_CALLS = frozenset({"mm_start_vision", "mm_start_viz", "mm_auto_calib"})


@dataclass
class CountingSink:
    """Passes trace records on and counts the bytes the program sent and received, which the
    in-process server compares with its own counts to know when it has nothing more to say.
    ``log`` sees the program events and connections as they happen (the live log)."""
    inner: Any
    log: ProgramLog
    sent: int = 0
    received: int = 0
    statuses: collections.Counter = field(default_factory=collections.Counter)

    def frame(self, conn: int, direction: str, data: bytes, log_time_ns: int, partial: bool = False) -> None:
        if direction == "request":
            self.sent += len(data)
        else:
            self.received += len(data)
            _, status = frame_annotation(data, "response")
            if status is not None and not partial:
                self.statuses[status] += 1
        self.inner.frame(conn, direction, data, log_time_ns, partial)

    def connection(self, conn: int, event: str, peer: str, log_time_ns: int) -> None:
        self.inner.connection(conn, event, peer, log_time_ns)
        self.log.connection(conn, event, peer, log_time_ns)

    def program_event(self, event: dict, log_time_ns: int) -> None:
        self.inner.program_event(event, log_time_ns)
        self.log.event(event, log_time_ns)


@dataclass
class CycleLimit:
    """Stops a job that loops forever once it starts cycle ``limit + 1``: a cycle begins with the
    program's first mm_* command after the connection setup, so that command repeating marks
    the next cycle (the very same program runs; nothing is rewritten for the bench)."""
    limit: int | None
    marker: str | None = None
    started: int = 0

    def __call__(self, event: dict) -> bool:
        if event.get("kind") != "call" or event.get("name") in SETUP_CALLS:
            return False
        if self.marker is None:
            self.marker = event["name"]
        if event["name"] == self.marker:
            self.started += 1
        return self.limit is not None and self.started > self.limit


@dataclass
class Summary:
    program: str
    outcome: str
    message: str | None
    cycles: int
    picks: int
    moves: int
    statuses: dict[int, int] = field(default_factory=dict)
    sim_seconds: float = 0.0
    verdict: str | None = None
    findings: list[str] = field(default_factory=list)
    trace: str = ""
    halted_by_policy: bool = False
    controller: str = "strict"
    halted: bool = False                     # the program stopped itself (sched.halt)
    last_log: list[str] = field(default_factory=list)
    job_verdict: str | None = None           # the verdict line: the job's, not only the trace's

    def render(self) -> str:
        codes = ", ".join(f"{code}×{n}" for code, n in sorted(self.statuses.items())) or "none"
        per_cycle = f" ({self.sim_seconds / self.cycles:.2f} s per cycle)" if self.cycles else ""
        lines = [
            f"program    {self.program}",
            f"controller {self.controller}",
            f"outcome    {self.outcome}" + (f": {self.message}" if self.message else ""),
        ]
        if self.halted and self.last_log:
            # The program logs why it halts; the halt itself only says sched.halt() was called.
            lines += [f"{'last log' if i == 0 else '':<10} {line.strip()}" for i, line in enumerate(self.last_log)]
        verdict = self.job_verdict or self.verdict or "not checked"
        lines += [
            f"cycles     {self.cycles}",
            f"picks      {self.picks}",
            f"moves      {self.moves}",
            f"statuses   {codes}",
            f"sim time   {self.sim_seconds:.2f} s{per_cycle}",
            f"trace      {self.trace}",
            f"verdict    {verdict}",
        ]
        lines += [f"  {line}" for line in self.findings]
        return "\n".join(lines) + "\n"


def _load_program(path: str, library_mode: str):
    """(program text, JobSpec or None, program name)."""
    from .generate import generate
    from ..input_files import expect, printable, read_input
    from ..generator.jobspec import load_jobspec
    expect(path, ("program", "spec", "other"), "a Lua program or a job spec (YAML or JSON)")
    source = Path(path)
    if source.suffix.lower() == ".lua":
        data = read_input(source, "program", ("program", "other"), "a Lua program")
        try:
            # utf-8-sig: an editor's byte-order mark is no Lua (load refuses it).
            return data.decode("utf-8-sig"), None, source.stem
        except UnicodeDecodeError as exc:
            raise UsageError(f"{printable(path)}: not UTF-8 text (byte {exc.start})") from None
    spec = load_jobspec(path)
    return generate(spec, library_mode), spec, spec.name


def _scene_for(args: argparse.Namespace, spec):
    from ..conformance.scene_files import load_scene
    if args.scene:
        return load_scene(args.scene)
    if spec is not None:
        from .job_scene import scene_for_job
        return scene_for_job(spec)
    return load_scene("demo")


def count_events(spec, events: list[dict]) -> tuple[int, int, int]:
    """(cycles started, picks, moves) from the program events."""
    gripper_do = spec.robot.gripper.do_index if spec is not None and spec.robot is not None and spec.robot.gripper else None
    cycles = picks = moves = 0
    for event in events:
        kind, name = event.get("kind"), event.get("name")
        if kind == "call" and name in START_CALLS:
            cycles += 1
        elif kind == "motion":
            moves += 1
        elif kind == "io" and name == "setStandardDigitalOutput" and len(event.get("args", [])) >= 2:
            index, value = event["args"][0], event["args"][1]
            if value is True and (gripper_do is None or index == gripper_do):
                picks += 1
    return cycles, picks, moves


@dataclass
class RunResult:
    summary: Summary
    exit_code: int


EPOCH_VARIABLE = "ARCSMM_EPOCH"


def parse_epoch(text: str) -> int:
    """An epoch as nanoseconds since 1970 (an integer) or an ISO 8601 date and time (UTC unless it
    says otherwise): ``1700000000000000000``, ``2026-12-24T08:00:00Z``, ``2026-12-24``."""
    value = text.strip()
    if value.isdigit():
        epoch = int(value)
    else:
        try:
            moment = datetime.datetime.fromisoformat(value.replace("Z", "+00:00"))
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected nanoseconds since 1970 or an ISO 8601 date, got {text!r}") from None
        if moment.tzinfo is None:
            moment = moment.replace(tzinfo=datetime.timezone.utc)
        epoch = int(moment.timestamp()) * 1_000_000_000 + moment.microsecond * 1000
    # A trace's log times are 64-bit nanoseconds (readers often take them signed, to 2262), and a
    # run may last 100 years on its clock: it must start before 2150.
    if not 0 <= epoch < LATEST_EPOCH_NS:
        raise argparse.ArgumentTypeError(f"must be from 1970 to before 2150-01-01, got {text!r}")
    return epoch


LATEST_EPOCH_NS = int(datetime.datetime(2150, 1, 1, tzinfo=datetime.timezone.utc).timestamp()) * 1_000_000_000


def simulated_epoch_ns() -> int:
    """Where a simulated run's clock starts: the wall time now (to the millisecond), so a viewer
    shows the day the run was made; ARCSMM_EPOCH (as --epoch takes it) fixes it for a repeatable
    trace."""
    import os
    import time

    fixed = os.environ.get(EPOCH_VARIABLE)
    if fixed:
        try:
            return parse_epoch(fixed)
        except Exception:   # noqa: BLE001 - argparse's error type: a bad variable is bad input
            raise UsageError(f"{EPOCH_VARIABLE}={fixed!r}: expected nanoseconds since 1970 or an ISO 8601 date") from None
    return time.time_ns() // 1_000_000 * 1_000_000


@dataclass
class Bench:
    """What a run talks to, on one clock: the simulated vision system in-process (simulated clock),
    or ``target`` (wall clock). One bench may serve several runs (``arcsmm controller``)."""
    clock: Any
    host: str
    port: int
    server: ServerThread | None
    scene: Any
    realtime: bool

    @classmethod
    def start(cls, scene, profile: str, target: tuple[str, int] | None = None, realtime: bool = False,
              epoch_ns: int | None = None) -> "Bench":
        """``epoch_ns``: where the simulated clock starts (default: now, or ARCSMM_EPOCH)."""
        from ..conformance.vision.system import VisionSystem
        realtime = bool(target or realtime)
        clock = WallClock() if realtime else SimulatedClock(simulated_epoch_ns() if epoch_ns is None else epoch_ns)
        if target:
            return cls(clock, target[0], target[1], None, None, realtime)
        server = ServerThread(VisionSystem(scene, profile=profile, clock=clock), "127.0.0.1", 0)
        host, port = server.start()
        return cls(clock, host, port, server, scene, realtime)

    @property
    def target(self) -> bool:
        return self.server is None

    def idle_after(self, sink: "CountingSink"):
        """The in-process server's "nothing more to say" test for a run that counts in ``sink``
        (from the server's counts at the run's start: earlier runs of the bench are settled)."""
        if self.server is None:
            return None
        stats = self.server.server.stats
        base_sent, base_received = stats.bytes_received, stats.bytes_sent
        return lambda: self.server.server.quiescent(base_sent + sink.sent, base_received + sink.received)

    def stop(self) -> None:
        if self.server is not None:
            self.server.stop()


# A run on the simulated clock takes seconds of real time; one still running after this long is a
# runaway the instruction count cannot see (each of its instructions a copy of a 100 MB string).
# Never reached by a program that finishes, so no outcome depends on the machine's speed short of
# it. On the wall clock (--realtime, --target) a program's own time is real time: no such limit.
RUNAWAY_WALL_S = 600.0


def run_budgets(max_instructions: int | None, max_wall_seconds: float | None, realtime: bool):
    """The budgets of a run: the given ones, and RUNAWAY_WALL_S on the simulated clock."""
    from ..conformance.arcs.runtime import Budgets
    wall = max_wall_seconds if max_wall_seconds is not None else (None if realtime else RUNAWAY_WALL_S)
    return Budgets(max_wall_seconds=wall, **({"max_instructions": max_instructions} if max_instructions else {}))


def execute(program: str, spec, name: str, profile: str, *, scene=None, trace_path: str,
            target: tuple[str, int] | None = None, realtime: bool = False,
            cycles: int | None = None, source_label: str | None = None,
            max_instructions: int | None = None, max_wall_seconds: float | None = None, controller=None,
            split_size: int | None = None, split_every_s: float | None = None,
            live: IO[str] | None = None, bench: Bench | None = None, runtime=None,
            epoch_ns: int | None = None) -> RunResult:
    """Run ``program`` against ``scene`` (in-process) or ``target``; record, check, summarise.
    With ``split_size`` / ``split_every_s`` the trace is a series of parts, each checked.
    ``live`` receives the program's log as it runs (and, on the wall clock, its progress).
    ``bench`` and ``runtime`` (both or neither): run on these, kept by the caller across runs (the
    robot's state and what earlier programs left open carry over); else made and ended here.
    A program in the script shape of AUBO's guide (``return function(api) ... end``) is run as a
    controller runs a received script: its returned function is called."""
    from ..conformance.report.checking import check_series
    from ..conformance.trace.program_views import ViewChannels
    from ..conformance.trace.split import describe_paths, written_paths
    from ..conformance.arcs.runtime import ArcsRuntime, BudgetExceeded, ProgramError
    from ..conformance.arcs.script_protocol import has_script_shape
    from .serve import open_trace

    if spec is None:
        limit = cycles                                        # a hand-written program: only if asked
    elif spec.cycles == 0:
        limit = cycles or DEFAULT_LOOP_CYCLES                 # the job loops forever
    else:
        limit = None                                          # the job counts its own cycles
    own_bench = bench is None
    if bench is None:
        bench = Bench.start(scene, profile, target, realtime, epoch_ns)
    clock, realtime, host, port, scene = bench.clock, bench.realtime, bench.host, bench.port, bench.scene
    target = (host, port) if bench.target else None
    endpoint = format_address(host, port)
    try:
        trace = open_trace(trace_path, source="simulator", profile=profile, endpoint=endpoint,
                           max_per_reply=scene.max_per_reply if scene else 20,
                           clock="wall" if realtime else "simulated",
                           scene_json=scene.to_json().encode("utf-8") if scene else None,
                           log_time_ns=clock.now_ns(), split_size=split_size, split_every_s=split_every_s,
                           auto_flush=realtime)   # on the wall clock, a quiet program's last records too
        trace.attach("program.lua", "text/x-lua", program.encode("utf-8"), clock.now_ns())
        # The viewing channels (Foxglove's log and 3D panels) beside the events; a motion's pose
        # is where the runtime's queue will take the TCP (``runtime`` is bound below).
        views = ViewChannels(trace, lambda: runtime.planned_tcp_pose(), program=f"{name}.lua")
        # -q on the wall clock: a terminal still sees where the program is, on one rewritten line.
        status = sys.stderr if live is None and realtime and sys.stderr.isatty() else None
        sink = CountingSink(views, ProgramLog(clock.now_ns(), out=live, progress=realtime, status=status))
        idle = bench.idle_after(sink)
        cycle_limit = CycleLimit(limit)

        def stop_when(event: dict) -> bool:
            # Against a real target, stop at the first event after socketOpen failed with no open
            # ever succeeding: on a controller that shows nothing, every command would otherwise
            # wait out its receive timeout in wall time before the user hears the target is down.
            if target and not any(o.ok for o in runtime.socket_opens) and runtime.socket_opens:
                return True
            return cycle_limit(event)

        if runtime is None:
            runtime = ArcsRuntime((host, port), trace=sink, clock=clock, realtime=realtime,
                                  peer_is_idle=idle, stop_when=stop_when, controller=controller,
                                  budgets=run_budgets(max_instructions, max_wall_seconds, realtime))
        else:   # the caller's runtime, on this bench: this run's trace and hooks
            runtime.trace, runtime.peer_is_idle, runtime.stop_when = sink, idle, stop_when
        try:
            outcome = runtime.run(program, name=f"{name}.lua", entry_point=has_script_shape(program))
        except ProgramError as exc:
            raise UsageError(f"{source_label or name}: {exc}") from None
        except BudgetExceeded as exc:
            trace.close()
            written = describe_paths(written_paths(trace, trace_path))
            print(f"arcsmm: error: {name}: stopped: {exc} (trace so far: {written})", file=sys.stderr)
            return RunResult(Summary(name, "budget exceeded", str(exc), 0, 0, 0, trace=written,
                                     controller=runtime.variant.name), EXIT_INTERNAL)
        finally:
            sink.log.done()
            trace.close()
    finally:
        if own_bench:
            bench.stop()

    paths = written_paths(trace, trace_path)
    if target and outcome.socket_opens and not any(o.ok for o in outcome.socket_opens):
        # Never reached: bad input (exit 2), not a halt of the job's own error policy. Not probed
        # beforehand: a probe would be the first connection `replay --serve` or a real system sees.
        raise UsageError(f"--target {endpoint}: the program could not connect (trace so far: "
                         f"{describe_paths(paths)})")
    started, picks, moves = count_events(spec, outcome.events)
    done = min(started, limit) if limit is not None else started
    # A split recording is one conversation: its parts are judged together (trace/series.py).
    runs = [check_series(paths, profile).run]
    verdict = run_verdict([r.verdict for r in runs if r.verdict is not None])   # each has one (Run.__post_init__)
    failing = [f for r in runs for f in r.findings if f.verdict in ("FAIL", "ERROR")]
    if outcome.status == "stopped" and limit is not None:
        text = f"stopped after {done} cycle(s) (the job loops forever; --cycles {limit})"
    elif outcome.status == "halted" and spec is not None:
        text = "halted by the job's on_error policy"   # generated programs halt only so: reported
    else:
        text = outcome.status
    summary = Summary(
        program=f"{name} ({'job ' + spec.kind if spec else 'Lua program'}, profile {profile})",
        outcome=text, message=outcome.message if outcome.status in ("halted", "error") else None,
        cycles=done, picks=picks, moves=moves, statuses=dict(sink.statuses), sim_seconds=outcome.sim_seconds,
        verdict=verdict, trace=describe_paths(paths), controller=outcome.controller,
        halted=outcome.status == "halted", last_log=list(sink.log.last),
        findings=[f"{f.rule} {f.verdict}: expected {f.expected}; observed {f.observed}" for f in failing[:10]],
    )
    summary.job_verdict, code = job_verdict(outcome.status, verdict, _cause(outcome, sink.log.last))
    return RunResult(summary, code)


# The verdict of a run is the job's (docs/contracts.md, "run: outcome and trace verdict"): PASS
# only when the program completed (or ran the cycles asked for) and its trace conforms.
FINISHED = frozenset({"completed", "stopped"})


def job_verdict(outcome: str, trace_verdict: str, cause: str | None) -> tuple[str, int]:
    """(the verdict line, the exit status) of one run from the program's outcome and its trace's
    verdict; ``cause`` says why a program that did not finish stopped."""
    trace = f"the trace: {trace_verdict}"
    if trace_verdict == "ERROR":
        return f"ERROR: the trace could not be judged ({trace})", EXIT_INTERNAL
    if outcome not in FINISHED:
        why = {"halted": "the job halted", "error": "the program stopped on a Lua error"}.get(outcome, outcome)
        return f"FAIL: {why}" + (f": {cause}" if cause else "") + f" ({trace})", EXIT_FINDINGS
    if trace_verdict == "FAIL":
        return "FAIL: the trace does not conform", EXIT_FINDINGS
    return trace_verdict, EXIT_OK


def _cause(outcome: Any, last_log: Any) -> str | None:
    """What stopped a program early: a Lua error's first line, or the last line it logged before
    it halted (generated programs log why they halt)."""
    if outcome.status == "error" and outcome.message:
        return outcome.message.splitlines()[0]
    lines = [_STAMP.sub("", str(line)).strip() for line in last_log if str(line).strip()]
    return f"after it logged {lines[-1]!r}" if outcome.status == "halted" and lines else None


_STAMP = re.compile(r"^\s*[+-]\d+\.\d+ s  ")   # ProgramLog's "+2.750 s  TEXT"


def controller_variants(text: str | None):
    """--controller's value as variants; a bad name is bad input (exit 2)."""
    from ..conformance.arcs.variants import UnknownVariant, resolve
    try:
        return resolve(text)
    except UnknownVariant as exc:
        raise UsageError(f"--controller: {exc}") from None


def _trace_path(given: str | None, name: str, variant: str, several: bool) -> str:
    """One trace per variant when there are several: NAME.VARIANT.mcap (or OUT.VARIANT.mcap)."""
    base = given or f"{name}.mcap"
    if not several:
        return base
    path = Path(base)
    return str(path.with_name(f"{path.stem}.{variant.replace(':', '-').replace(',', '-')}{path.suffix or '.mcap'}"))


def run_main(args: argparse.Namespace) -> int:
    if args.target and args.scene:
        raise UsageError("--scene is the simulated vision system's: with --target the programs talk to that one")
    if args.target and getattr(args, "epoch", None) is not None:
        raise UsageError("--epoch sets the simulated clock: with --target the run is on the wall clock")
    program, spec, name = _load_program(args.program, args.library_mode)
    profile = spec.profile if spec is not None else args.profile
    variants = controller_variants(getattr(args, "controller", None))
    several = len(variants) > 1
    worst = EXIT_OK
    for variant in variants:
        scene = None if args.target else _scene_for(args, spec)   # a fresh scene: no state carried over
        result = execute(program, spec, name, profile, scene=scene,
                         trace_path=_trace_path(args.trace, name, variant.name, several),
                         target=args.target, realtime=args.realtime, cycles=args.cycles, source_label=args.program,
                         max_instructions=args.max_instructions,
                         max_wall_seconds=getattr(args, "max_wall_seconds", None), controller=variant,
                         split_size=getattr(args, "split_size", None),
                         split_every_s=getattr(args, "split_every", None),
                         live=None if getattr(args, "quiet", False) else sys.stdout,
                         epoch_ns=getattr(args, "epoch", None))
        if several and variant is not variants[0]:
            sys.stdout.write("\n")
        sys.stdout.write(result.summary.render())
        sys.stdout.flush()
        worst = max(worst, result.exit_code)
    return worst
