"""The simulated AUBO ARCS runtime: a real Lua 5.3 (lupa.lua53) running a robot program with the
ARCS API of arcs_api.json backed by Python — real TCP to an injected target, a toy arm, IO, one
clock — writing frames and program events to an injected trace sink as they happen.

It judges nothing (the checker does) and never reaches beyond its target: every socketOpen goes
there, whatever address the program names. Budgets stop runaway programs with BudgetExceeded.
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Literal, Sequence

from lupa import lua53

from ..conformance.clock import Clock, SimulatedClock, WallClock
from .arcs_api import load_api, library_source
from .arcs_kinematics import ToyArm, compose, invert
from .arcs_lua_boot import BOOT_LUA
from .arcs_sockets import SocketOpen, SocketTable, TraceSink

log = logging.getLogger(__name__)

DEFAULT_JOINT_SPEED = 1.0  # rad/s when a move gives none
DEFAULT_LINE_SPEED = 0.25  # m/s


class BudgetExceeded(RuntimeError):
    """The program ran past its instruction, memory, wall-time or simulated-time budget."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class ProgramError(ValueError):
    """The program does not compile as Lua 5.3."""


@dataclass(frozen=True)
class Budgets:
    max_instructions: int | None = 200_000_000
    max_memory_bytes: int | None = 256 * 1024 * 1024
    max_wall_seconds: float | None = None
    max_sim_seconds: float | None = None


@dataclass
class RobotState:
    """The simulated robot, in ARCS units (m, rad)."""

    joints: list[float]
    tcp_offset: list[float] = field(default_factory=lambda: [0.0] * 6)
    standard_do: dict[int, bool] = field(default_factory=dict)
    standard_di: dict[int, bool] = field(default_factory=dict)
    tool_do: dict[int, bool] = field(default_factory=dict)
    tool_di: dict[int, bool] = field(default_factory=dict)


@dataclass
class RunOutcome:
    status: Literal["completed", "halted", "stopped", "error"]
    message: str | None
    instructions: int
    sim_seconds: float
    events: list[dict[str, Any]]
    socket_opens: list[SocketOpen]

    @property
    def halted(self) -> bool:
        return self.status == "halted"


@dataclass(frozen=True)
class _Abort:
    kind: Literal["halt", "stop", "budget"]
    budget: str | None
    message: str


class _AbortSignal(Exception):
    """Raised from a Python callback to unwind the Lua stack after halt / stop / budget."""


def parse_target(target: str | tuple[str, int] | None) -> tuple[str, int] | None:
    if target is None or isinstance(target, tuple):
        return target
    host, _, port = target.rpartition(":")
    return host.strip("[]"), int(port)


class ArcsRuntime:
    """Runs ARCS programs. One instance may run several programs; the robot state carries over.

    ``target`` is where every socketOpen connects ("host:port" or a tuple). ``trace`` receives
    frames, connection events and program events. ``clock`` defaults to a SimulatedClock
    (``realtime=True``: a WallClock). ``peer_is_idle`` (optional) tells the runtime that the
    vision peer has nothing more to send, so simulated time may jump at once.
    """

    def __init__(
        self,
        target: str | tuple[str, int] | None = None,
        *,
        trace: TraceSink | None = None,
        clock: Clock | None = None,
        realtime: bool = False,
        budgets: Budgets = Budgets(),
        reply_grace_s: float = 2.0,
        peer_is_idle: Callable[[], bool] | None = None,
        library: str | Path | None = None,
        arm: ToyArm = ToyArm(),
        initial_joints: Sequence[float] | None = None,
        record_wire: bool = True,
        stop_when: Callable[[dict[str, Any]], bool] | None = None,
        hook_interval: int = 1000,
    ) -> None:
        self.target = parse_target(target)
        self.trace = trace
        self.clock: Clock = clock if clock is not None else (WallClock() if realtime else SimulatedClock())
        self.budgets = budgets
        self.reply_grace_s = reply_grace_s
        self.peer_is_idle = peer_is_idle
        self.library_source = _read_library(library)
        self.arm = arm
        self.robot = RobotState(list(initial_joints if initial_joints is not None else arm.home))
        self.record_wire = record_wire
        self.stop_when = stop_when
        self.hook_interval = hook_interval
        self._api = load_api()
        self._lua: Any = None
        self._sockets: SocketTable | None = None
        self._events: list[dict[str, Any]] = []
        self._abort: _Abort | None = None
        self._instructions = 0
        self._wall_start = 0.0
        self._sim_start = 0.0

    # -- running -------------------------------------------------------------------------------
    def run_file(self, path: str | Path) -> RunOutcome:
        path = Path(path)
        return self.run(path.read_text(encoding="utf-8"), name=path.name)

    def run(self, program: str, *, name: str = "program.lua") -> RunOutcome:
        """Compile and execute ``program``; raises ProgramError or BudgetExceeded."""
        self._events = []
        self._abort = None
        self._instructions = 0
        self._sockets = SocketTable(self.target, self.trace, self.clock.now_ns,
                                    record_wire=self.record_wire, reply_grace_s=self.reply_grace_s)
        loader = self._boot()
        chunk, err = _two(loader(program, name))
        if chunk is None:
            raise ProgramError(str(err))
        self._wall_start = time.monotonic()
        self._sim_start = self.clock.monotonic()
        status: str = "completed"
        message: str | None = None
        try:
            chunk()
        except lua53.LuaMemoryError:
            self._abort = self._abort or self._memory_abort()
        except Exception as exc:  # noqa: BLE001 - a Lua error of any kind ends the run
            if self._abort is None:
                if "not enough memory" in str(exc):
                    self._abort = self._memory_abort()
                else:
                    status, message = "error", str(exc)
        finally:
            self._sockets.close_all()
        outcome_events = list(self._events)
        sim_seconds = self.clock.monotonic() - self._sim_start
        if self._abort is not None:
            if self._abort.kind == "budget":
                raise BudgetExceeded(self._abort.budget or "?", self._abort.message)
            status = "halted" if self._abort.kind == "halt" else "stopped"
            message = self._abort.message
        return RunOutcome(status, message, self._instructions, sim_seconds,  # type: ignore[arg-type]
                          outcome_events, list(self._sockets.opens))

    def request_stop(self, reason: str = "stopped by request") -> None:
        """End the running program at its next ARCS call or hook tick (outcome "stopped")."""
        if self._abort is None:
            self._abort = _Abort("stop", None, reason)

    def lua_eval(self, expression: str) -> Any:
        """Evaluate a Lua expression in the last run's state (for tests and diagnostics)."""
        return self._lua.eval(expression)

    # -- setup -----------------------------------------------------------------------------------
    def _boot(self) -> Any:
        kwargs: dict[str, Any] = dict(unpack_returned_tuples=True, register_eval=False,
                                      register_builtins=False)
        if self.budgets.max_memory_bytes is not None:
            kwargs["max_memory"] = self.budgets.max_memory_bytes
        lua = lua53.LuaRuntime(**kwargs)
        self._lua = lua
        py = lua.table_from(self._callbacks())
        boot = lua.execute(BOOT_LUA)
        return boot(py, lua.table_from(list(self._api.mm_functions)),
                    lua.table_from(self._api.mm_aliases), self.library_source, self.hook_interval)

    def _callbacks(self) -> dict[str, Callable[..., Any]]:
        table: dict[str, Callable[..., Any]] = {
            "on_count": self._on_count,
            "emit_call": self._emit_call,
            "socketOpen": self._socket_open,
            "socketClose": self._socket_close,
            "socketSendString": self._socket_send,
            "socketReadString": self._socket_read,
            "moveJoint": self._move_joint,
            "moveLine": self._move_line,
            "moveCircle": self._move_circle,
            "waitForMotionComplete": self._wait_motion,
            "getJointPositions": self._get_joints,
            "getTcpPose": self._get_tcp_pose,
            "getToolPose": self._get_tool_pose,
            "setTcpOffset": self._set_tcp_offset,
            "getTcpOffset": self._get_tcp_offset,
            "setStandardDigitalOutput": self._io_setter("setStandardDigitalOutput", "standard_do"),
            "getStandardDigitalOutput": self._io_getter("standard_do"),
            "getStandardDigitalInput": self._io_getter("standard_di"),
            "setToolDigitalOutput": self._io_setter("setToolDigitalOutput", "tool_do"),
            "getToolDigitalOutput": self._io_getter("tool_do"),
            "getToolDigitalInput": self._io_getter("tool_di"),
            "sleep": self._sleep,
            "textmsg": self._log_callback("textmsg"),
            "popup": self._log_callback("popup"),
            "halt": self._halt,
        }
        missing = set(self._api.arcs_functions) - set(table)
        if missing:  # arcs_api.json promises them; fail loudly rather than run half an API
            raise RuntimeError(f"arcs_api.json lists functions the runtime lacks: {sorted(missing)}")
        return table

    # -- budgets, stops, events ------------------------------------------------------------------
    def _on_count(self) -> str | None:
        self._instructions += self.hook_interval
        b = self.budgets
        if self._abort is None and b.max_instructions is not None and self._instructions > b.max_instructions:
            self._abort = _Abort("budget", "instructions",
                                 f"instruction budget exceeded: more than {b.max_instructions} Lua instructions")
        if (self._abort is None and b.max_wall_seconds is not None
                and time.monotonic() - self._wall_start > b.max_wall_seconds):
            self._abort = _Abort("budget", "wall_time",
                                 f"wall-time budget exceeded: more than {b.max_wall_seconds} s")
        return self._abort.message if self._abort is not None else None

    def _memory_abort(self) -> _Abort:
        return _Abort("budget", "memory",
                      f"memory budget exceeded: more than {self.budgets.max_memory_bytes} bytes of Lua memory")

    def _check_abort(self) -> None:
        if self._abort is not None:
            raise _AbortSignal(self._abort.message)

    def _check_sim_budget(self) -> None:
        limit = self.budgets.max_sim_seconds
        if limit is not None and self._abort is None and self.clock.monotonic() - self._sim_start > limit:
            self._abort = _Abort("budget", "sim_time", f"simulated-time budget exceeded: more than {limit} s")
        self._check_abort()

    def _emit(self, kind: str, name: str, args: list[Any] | None = None, result: Any = None,
              status: Any = None, error: str | None = None) -> None:
        event = {"conn": self._sockets.last_conn if self._sockets else None, "kind": kind, "name": name,
                 "args": args if args is not None else [], "result": result,
                 "g_mm_status": status, "error": error}
        self._events.append(event)
        if self.trace is not None:
            self.trace.program_event(event, self.clock.now_ns())
        if self.stop_when is not None and self._abort is None and self.stop_when(event):
            self._abort = _Abort("stop", None, f"stop condition met after {kind} {name}")

    def _emit_call(self, name: str, args: Any, res: Any, status: Any, error: Any) -> None:
        values = [to_python(args[i]) for i in range(1, int(args["n"]) + 1)]
        results = [to_python(res[i]) for i in range(2, int(res["n"]) + 1)]
        self._emit("call", name, values, results, to_python(status), error if isinstance(error, str) else None)
        self._check_abort()

    # -- sockets -----------------------------------------------------------------------------------
    def _socket_open(self, address: str, port: Any, name: str) -> int:
        self._check_abort()
        return self._sockets.open(address, int(port) if port is not None else 0, name)

    def _socket_close(self, name: str) -> int:
        self._check_abort()
        return self._sockets.close(name)

    def _socket_send(self, text: str, name: str) -> int:
        self._check_abort()
        return self._sockets.send(text, name)

    def _socket_read(self, name: str) -> str | None:
        self._check_abort()
        return self._sockets.read(name)

    # -- time --------------------------------------------------------------------------------------
    def _sleep(self, seconds: Any = 0.0) -> None:
        self._check_abort()
        dt = float(seconds) if isinstance(seconds, (int, float)) and seconds > 0 else 0.0
        if self.clock.simulated:
            # Real bytes first: a reply on its way must not be overtaken by a simulated jump.
            self._sockets.pump_all()
            if self._sockets.any_pending() and not (self.peer_is_idle is not None and self.peer_is_idle()):
                self._sockets.wait_for_reply(time.monotonic)
        self.clock.sleep(dt)
        self._check_sim_budget()

    def _advance_for_motion(self, seconds: float) -> None:
        if seconds > 0:
            self.clock.sleep(seconds)
        self._check_sim_budget()

    # -- motion and state --------------------------------------------------------------------------
    def _tcp_pose(self) -> list[float]:
        return compose(self.arm.flange_pose(self.robot.joints), self.robot.tcp_offset)

    def _joints_for_tcp(self, pose: Sequence[float]) -> list[float] | None:
        flange = compose(pose, invert(self.robot.tcp_offset))
        return self.arm.joints_for_flange(flange, self.robot.joints)

    def _move_joint(self, q: Any = None, a: Any = None, v: Any = None, blend: Any = None,
                    duration: Any = None, *rest: Any) -> int:
        self._check_abort()
        target = _six(q)
        args = [to_python(x) for x in (q, a, v, blend, duration, *rest)]
        rc = 0
        if target is None:
            rc = -1
        else:
            distance = max(abs(t - c) for t, c in zip(target, self.robot.joints))
            seconds = _duration(distance, v, duration, DEFAULT_JOINT_SPEED)
            self.robot.joints = target
        self._emit("motion", "moveJoint", _trim_nones(args), [rc])
        if rc == 0:
            self._advance_for_motion(seconds)
        return rc

    def _move_cartesian(self, name: str, end: Any, via: Any, v: Any, duration: Any, args: list[Any]) -> int:
        self._check_abort()
        target = _six(end)
        joints = self._joints_for_tcp(target) if target is not None else None
        rc = -1 if joints is None else 0
        seconds = 0.0
        if joints is not None and target is not None:
            start = self._tcp_pose()
            points = [start] + ([_six(via)] if via is not None and _six(via) else []) + [target]
            distance = sum(math.dist(p[:3], q[:3]) for p, q in zip(points, points[1:]))
            seconds = _duration(distance, v, duration, DEFAULT_LINE_SPEED)
            self.robot.joints = joints
        self._emit("motion", name, _trim_nones(args), [rc])
        if rc == 0:
            self._advance_for_motion(seconds)
        return rc

    def _move_line(self, pose: Any = None, a: Any = None, v: Any = None, blend: Any = None,
                   duration: Any = None, *rest: Any) -> int:
        args = [to_python(x) for x in (pose, a, v, blend, duration, *rest)]
        return self._move_cartesian("moveLine", pose, None, v, duration, args)

    def _move_circle(self, via: Any = None, end: Any = None, a: Any = None, v: Any = None,
                     blend: Any = None, duration: Any = None, *rest: Any) -> int:
        args = [to_python(x) for x in (via, end, a, v, blend, duration, *rest)]
        return self._move_cartesian("moveCircle", end, via, v, duration, args)

    def _wait_motion(self, *_: Any) -> int:
        self._check_abort()  # moves complete when issued (docs/arcs-runtime.md)
        return 0

    def _state(self, name: str, values: list[float]) -> Any:
        self._check_abort()
        self._emit("state", name, [], list(values))
        return self._lua.table_from(list(values))

    def _get_joints(self, *_: Any) -> Any:
        return self._state("getJointPositions", self.robot.joints)

    def _get_tcp_pose(self, *_: Any) -> Any:
        return self._state("getTcpPose", self._tcp_pose())

    def _get_tool_pose(self, *_: Any) -> Any:
        return self._state("getToolPose", self.arm.flange_pose(self.robot.joints))

    def _set_tcp_offset(self, offset: Any = None, *_: Any) -> int:
        self._check_abort()
        values = _six(offset)
        if values is None:
            return -1
        self.robot.tcp_offset = values
        return 0

    def _get_tcp_offset(self, *_: Any) -> Any:
        self._check_abort()
        return self._lua.table_from(list(self.robot.tcp_offset))

    # -- IO, logging, halt -------------------------------------------------------------------------
    def _io_setter(self, name: str, bank: str) -> Callable[..., int]:
        def setter(index: Any = None, value: Any = None, *_: Any) -> int:
            self._check_abort()
            getattr(self.robot, bank)[int(index or 0)] = bool(value)
            self._emit("io", name, [to_python(index), to_python(value)])
            return 0
        return setter

    def _io_getter(self, bank: str) -> Callable[..., bool]:
        def getter(index: Any = None, *_: Any) -> bool:
            self._check_abort()
            return bool(getattr(self.robot, bank).get(int(index or 0), False))
        return getter

    def _log_callback(self, name: str) -> Callable[[str], None]:
        def logger(text: str = "") -> None:
            self._check_abort()
            log.info("%s: %s", name, text)
            self._emit("log", name, [text])
        return logger

    def _halt(self, *_: Any) -> None:
        self._check_abort()
        self._emit("halt", "halt", [])
        self._abort = _Abort("halt", None, "program called halt()")
        raise _AbortSignal("halt")


# -- helpers -----------------------------------------------------------------------------------------
def to_python(value: Any, _depth: int = 0) -> Any:
    """A Lua value as JSON-ready Python: sequences → lists, other tables → dicts with str keys."""
    if lua53.lua_type(value) == "table":
        if _depth > 32:
            return "<table nested too deep>"
        items = list(value.items())
        keys = [k for k, _ in items]
        if all(isinstance(k, int) and not isinstance(k, bool) for k in keys) and sorted(keys) == list(
                range(1, len(keys) + 1)):
            return [to_python(v, _depth + 1) for _, v in sorted(items)]
        return {str(k): to_python(v, _depth + 1) for k, v in items}
    if lua53.lua_type(value) in ("function", "userdata", "thread"):
        return f"<{lua53.lua_type(value)}>"
    return value


def _six(value: Any) -> list[float] | None:
    seq = to_python(value)
    if not isinstance(seq, list) or len(seq) < 6:
        return None
    try:
        out = [float(x) for x in seq[:6]]
    except (TypeError, ValueError):
        return None
    return out if all(math.isfinite(x) for x in out) else None


def _duration(distance: float, speed: Any, duration: Any, default_speed: float) -> float:
    if isinstance(duration, (int, float)) and duration > 0:
        return float(duration)
    v = float(speed) if isinstance(speed, (int, float)) and speed > 0 else default_speed
    return distance / v


def _trim_nones(args: list[Any]) -> list[Any]:
    while args and args[-1] is None:
        args.pop()
    return args


def _two(values: Any) -> tuple[Any, Any]:
    if isinstance(values, tuple):
        return (values + (None, None))[:2]
    return values, None


def _read_library(library: str | Path | None) -> str:
    if library is None:
        return library_source()
    if isinstance(library, Path):
        return library.read_text(encoding="utf-8")
    return library
