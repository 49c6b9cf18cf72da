"""The simulated AUBO ARCS runtime: a real Lua 5.3 (lupa.lua53) running a robot program with exactly
the ARCS API a controller offers (docs/spec/arcs-api.md), backed by Python — real TCP to an injected
target, a toy arm with a motion queue, IO, named variables, one clock — writing frames and program
events to an injected trace sink as they happen.

A program starts with the standard Lua library and ``require`` only; ``require('aubo').sched``
gives the scheduler and ``sched.select_robot(1)`` the robot environment (arcs/lua_boot.py). What
the documents leave open is one ``ControllerVariant`` (arcs/variants.py) per run. It judges nothing
(the checker does) and never reaches beyond its target: every socketOpen goes there, whatever
address the program names. Budgets stop runaway programs with BudgetExceeded.
"""
from __future__ import annotations

import codecs
import logging
import math
import re
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Literal, Sequence

from lupa import lua53

from ..protocol.clock import Clock, SimulatedClock, WallClock
from ..protocol.framing import clipped
from .api import LIBRARY_FILE, load_api, library_source
from .bindings import global_entries, sched_entries, stub_entries
from .kinematics import ToyArm, compose, invert
from .lua_boot import BOOT_LUA
from .lua_patterns import PATTERN_C_LIMIT, PATTERNS_LUA
from .lua_sandbox import SANDBOX_LUA, sandbox_names
from .motion import MotionQueue, RobotState
from .sockets import RunTraceSink, SocketOpen, SocketTable
from .variants import HAS_CONNECTED, SLOW_CALL_S, ControllerVariant, resolve

log = logging.getLogger(__name__)

# A Lua string is bytes; Python gets it as UTF-8 text with every byte that is not UTF-8 kept as a
# lone surrogate (surrogateescape), and a str goes back as the same bytes. So "caf\xe9" from a
# program reaches textmsg, a named variable or a socket as the four bytes it is, never as an error
# (lupa's own conversion is strict UTF-8: any other byte was a UnicodeDecodeError in the program).
LUA_TEXT = "arcsmm_lua_text"


def _lua_text_codec(name: str) -> codecs.CodecInfo | None:
    if name != LUA_TEXT:
        return None
    utf8 = codecs.lookup("utf-8")
    return codecs.CodecInfo(name=LUA_TEXT, encode=lambda text, errors="strict": utf8.encode(text, "surrogateescape"),
                            decode=lambda data, errors="strict": utf8.decode(data, "surrogateescape"))


codecs.register(_lua_text_codec)


def shown_text(text: str) -> str:
    r"""A Lua string as a log line or a message shows it: the bytes that are not UTF-8 as ``\xNN``
    (a lone surrogate would break the terminal's and the trace's UTF-8)."""
    return text.encode("utf-8", "surrogateescape").decode("utf-8", "backslashreplace")

DEFAULT_JOINT_SPEED = 1.0  # rad/s when a move gives none
DEFAULT_LINE_SPEED = 0.25  # m/s
SYNC_TICK_S = 0.004        # what sched.sync() lets pass when no move is under way (one cycle)
STANDARD_IO = range(16)    # standard digital inputs 0-15 (AUBO's example); the outputs are the variant's
TOOL_IO = range(4)         # tool-flange IO pins 0-3
ROBOTS = (1,)              # one robot per controller
# inverseKinematics' code for a pose no joints within the limits reach: -AUBO_IK_OUT_OF_RANGE, of the
# failures -23 to -28 the SDK documents (robot_algorithm.h); 0 is solved.
IK_OUT_OF_RANGE = -24
# Under move_failure "code" (a move returns the SDK's int), the motion queue holds this many moves
# not yet finished; another is not queued and returns AUBO_QUEUE_FULL, a warning (positive: the
# headers' "positive = warning, negative = error"), for the program to try again after
# sched.sync(), as AUBO's own Lua wrapper does. AUBO documents the code, not the capacity: this one
# is small so that a path of blended moves meets it.
MOVE_QUEUE_CAPACITY = 4
AUBO_QUEUE_FULL = 2
# Waiting for an in-process peer (peer_is_idle): how often the test is asked, and, where the budgets
# set no wall time, how long one wait may last for a peer that never gets idle (it died).
IDLE_POLL_S = 0.01
RUNAWAY_PEER_WAIT_S = 600.0

_NIL_GLOBAL_RE = re.compile(r"attempt to call a nil value \(global '(?P<name>[A-Za-z_][A-Za-z_0-9]*)'\)")

__all__ = ["ArcsRuntime", "Budgets", "BudgetExceeded", "ProgramError", "RunOutcome", "RobotState", "to_python"]


class BudgetExceeded(RuntimeError):
    """The program ran past its instruction, memory, wall-time, CPU-time or simulated-time budget."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class ProgramError(ValueError):
    """The program does not compile as Lua 5.3."""


MAX_LOG_CHARS = 65_536    # of one log line (textmsg, print, popup); the rest is counted, not kept

# The longest any run may last on its clock, budget or none: a trace's log times are 64-bit
# nanoseconds (until the year 2554), so a program's sleeps and moves stop there, not in an overflow.
SIM_SECONDS_CAP = 100 * 365 * 86400.0


# The name of the events certification's step runner writes (lua_boot.py: cert): no ARCS function is
# called this, so no program's log line can pass for one.
CERT_EVENT = "arcsmm certification"
CERT_STEP_MARK, CERT_END_MARK = "step ", "end "     # and the step's number


@dataclass(frozen=True)
class CertStep:
    """One case step as certification's runner recorded it: whether the call returned, its values,
    g_mm_status before and after, the error's text when it raised."""
    ok: bool
    values: list[Any]
    before: Any
    status: Any
    error: str | None


@dataclass(frozen=True)
class Budgets:
    max_instructions: int | None = 200_000_000
    max_memory_bytes: int | None = 256 * 1024 * 1024
    max_wall_seconds: float | None = None
    # CPU seconds of the thread running the program (time.thread_time): a stop that machine load,
    # other threads or a suspended process cannot bring about, for verdicts (certify --library).
    max_cpu_seconds: float | None = None
    max_sim_seconds: float | None = None


@dataclass
class RunOutcome:
    status: Literal["completed", "halted", "stopped", "error"]
    message: str | None
    instructions: int
    sim_seconds: float
    events: list[dict[str, Any]]
    socket_opens: list[SocketOpen]
    controller: str = "strict"

    @property
    def halted(self) -> bool:
        return self.status == "halted"


@dataclass(frozen=True)
class _Abort:
    kind: Literal["halt", "stop", "budget"]
    budget: str | None
    message: str


class _NotAScript(Exception):
    """An entry-point run whose chunk returned no function."""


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
    vision peer has nothing more to send, so simulated time may jump at once. ``controller`` is
    the reading of the open points (a ControllerVariant or a preset name; default "strict").
    """

    def __init__(
        self,
        target: str | tuple[str, int] | None = None,
        *,
        trace: RunTraceSink | None = None,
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
        controller: ControllerVariant | str | None = None,
        on_clock: Callable[[], None] | None = None,
    ) -> None:
        self.target = parse_target(target)
        self.trace = trace
        self.clock: Clock = clock if clock is not None else (WallClock() if realtime else SimulatedClock())
        self.budgets = budgets
        self.reply_grace_s = reply_grace_s
        self.peer_is_idle = peer_is_idle
        self.on_clock = on_clock
        self.library_source = _read_library(library)
        self.arm = arm
        self.robot = RobotState(list(initial_joints if initial_joints is not None else arm.home))
        self.record_wire = record_wire
        self.stop_when = stop_when
        self.hook_interval = hook_interval
        variants = resolve(controller)
        if len(variants) != 1:
            raise ValueError("an ArcsRuntime runs under one controller variant; run it once per variant")
        self.variant: ControllerVariant = variants[0]
        self._api = load_api()
        self._lua: Any = None
        self._evaluate: Any = None
        self._cert: Any = None            # certification's step runner, from the boot (Python's only)
        self.cert_records: dict[int, CertStep] = {}
        self.cert_load_error: str | None = None
        self._sockets: SocketTable | None = None
        # Names an earlier program of this runtime left open (arcs-api.md §3.8, stale_socket "open").
        self._left_open: set[str] = set()
        self._motion = MotionQueue(self.robot)
        self._variables: dict[str, bytes | str] = {}
        self._pending_error: str | None = None
        self._events: list[dict[str, Any]] = []
        self._held = 0      # bytes the runtime keeps for the program (its events, its named variables)
        self._abort: _Abort | None = None
        self._instructions = 0
        self._wall_start = 0.0
        self._cpu_start = 0.0
        self._sim_start = 0.0
        self._boot_time = self.clock.monotonic()

    # -- running -------------------------------------------------------------------------------
    def run_file(self, path: str | Path) -> RunOutcome:
        path = Path(path)
        return self.run(path.read_text(encoding="utf-8"), name=path.name)

    def run(self, program: str, *, name: str = "program.lua", entry_point: bool = False,
            certification: bool = False) -> RunOutcome:
        """Compile and execute ``program``; raises ProgramError or BudgetExceeded.

        ``certification``: the program is a certification case; its chunk gets the step runner as
        its argument (``local cert = ...``), and what it records is in ``cert_records`` and
        ``cert_load_error`` afterwards.

        ``entry_point``: the program has the script shape of AUBO's guide (``return function(api)
        ... end``, conformance/arcs/script_protocol.py): the chunk returns the program as a function,
        which is then called, as a controller does with a script it received. What a controller
        passes as ``api`` is not documented; the simulated one passes nothing."""
        self._events = []
        self.cert_records = {}
        self.cert_load_error = None
        self._held = 0
        self._abort = None
        self._instructions = 0
        self._variables = {}
        self._pending_error = None
        self._motion = MotionQueue(self.robot)
        self._sockets = SocketTable(self.target, self.trace, self.clock.now_ns,
                                    record_wire=self.record_wire, reply_grace_s=self.reply_grace_s)
        self._wall_start = time.monotonic()
        self._cpu_start = time.thread_time()
        self._sim_start = self.clock.monotonic()
        loader = self._boot()
        chunk, err = _two(loader(program, name))
        if chunk is None:
            raise ProgramError(str(err))
        status: str = "completed"
        message: str | None = None
        try:
            returned = _two(chunk(self._cert) if certification else chunk())[0]
            if entry_point:
                if lua53.lua_type(returned) != "function":
                    raise _NotAScript(f"{name}: a script must return its program as a function "
                                      f"(return function(api) ... end); it returned {lua53.lua_type(returned) or 'nothing'}")
                returned()
        except _NotAScript as exc:
            status, message = "error", str(exc)
        except lua53.LuaMemoryError:
            self._abort = self._abort or self._memory_abort()
        except Exception as exc:  # noqa: BLE001 - a Lua error of any kind ends the run
            if self._abort is None:
                if "not enough memory" in str(exc):
                    self._abort = self._memory_abort()
                else:
                    # error({...}) carries no text: say what it was rather than nothing.
                    text = str(exc) or "the program raised an error whose value is not a string"
                    status, message = "error", self._explain(shown_text(text))
        finally:
            if self.variant.stale_socket == "open":
                self._left_open |= self._sockets.open_names()
            self._sockets.close_all()
            self._finish_motion()
        outcome_events = list(self._events)
        sim_seconds = self.clock.monotonic() - self._sim_start
        if self._abort is not None:
            if self._abort.kind == "budget":
                raise BudgetExceeded(self._abort.budget or "?", self._abort.message)
            status = "halted" if self._abort.kind == "halt" else "stopped"
            message = self._abort.message
        return RunOutcome(status, message, self._instructions, sim_seconds,  # type: ignore[arg-type]
                          outcome_events, list(self._sockets.opens), self.variant.name)

    def _explain(self, message: str) -> str:
        """A Lua error, plus where an ARCS name really lives when the program looked in the wrong place."""
        m = _NIL_GLOBAL_RE.search(message)
        if m is None:
            return message
        name = m.group("name")
        first, _, rest = message.partition("\n")
        if name in self._api.sched:
            hint = f"{name} is sched.{name}: a field of require('aubo').sched, no global"
        elif name == HAS_CONNECTED and self.variant.has_connected == "absent":
            hint = (f"socketHasConnected is absent on this controller ({self.variant.name}: has_connected=absent, "
                    "as on SDK 0.25, arcs-api.md §3.4): test it for nil before calling it")
        elif name in self._api.globals:
            hint = ("ARCS functions live in the robot environment: begin the program with "
                    "local _ENV = require('aubo').sched.select_robot(1)")
        else:
            return message
        return f"{first} ({hint})" + (f"\n{rest}" if rest else "")

    @property
    def _run_sockets(self) -> SocketTable:
        """The running program's socket table: the ARCS socket calls and the clock come only from a
        program that run() is executing, and run() sets the table before it starts one."""
        assert self._sockets is not None, "an ARCS socket call outside run()"
        return self._sockets

    @property
    def socket_opens(self) -> list[SocketOpen]:
        """Every socketOpen of the current (or last) run so far, and where it really went."""
        return list(self._sockets.opens) if self._sockets is not None else []

    def request_stop(self, reason: str = "stopped by request") -> None:
        """End the running program at its next ARCS call or hook tick (outcome "stopped")."""
        if self._abort is None:
            self._abort = _Abort("stop", None, reason)

    def lua_eval(self, expression: str) -> Any:
        """Evaluate a Lua expression in the last run's state (for tests and diagnostics): in the robot
        environment the program selected last, else in the plain globals."""
        return self._evaluate(expression)

    # -- setup -----------------------------------------------------------------------------------
    def _boot(self) -> Any:
        kwargs: dict[str, Any] = dict(encoding=LUA_TEXT, unpack_returned_tuples=True, register_eval=False,
                                      register_builtins=False, attribute_filter=_refuse_attribute)
        if self.budgets.max_memory_bytes is not None:
            kwargs["max_memory"] = self.budgets.max_memory_bytes
        lua = lua53.LuaRuntime(**kwargs)
        self._lua = lua
        py = lua.table_from(self._callbacks())
        globals_ = [e for e in global_entries()
                    if not (e.name == HAS_CONNECTED and self.variant.has_connected == "absent")]
        sched = [e for e in sched_entries() if e.name != "select_robot"]
        select_robot = next(e for e in sched_entries() if e.name == "select_robot")
        cfg = {
            "interval": self.hook_interval,
            "globals": [e.as_lua("g_") for e in globals_],
            "sched": [e.as_lua("s_") for e in sched],
            "select_robot": select_robot.as_lua("s_"),
            "fresh_environment": self.variant.select_robot == "fresh",
            "math": [e.as_lua("") for e in stub_entries(self._api.math, "aubo.math.")],
            "aubo_functions": [e.as_lua("") for e in stub_entries(self._api.aubo_functions, "aubo.")],
            "mm_names": list(self._api.mm_functions),
            "mm_aliases": dict(self._api.mm_aliases),
            "library_module": LIBRARY_FILE.removesuffix(".lua"),
            "library_source": self.library_source,
        }
        # Any: the stubs type a chunk's result as object; BOOT_LUA returns a function.
        boot: Any = lua.execute(BOOT_LUA, name="=arcsmm boot", mode="t")
        build_sandbox = lua.execute(SANDBOX_LUA, name="=arcsmm sandbox", mode="t")
        make_patterns = lua.execute(PATTERNS_LUA, name="=arcsmm patterns", mode="t")
        loader, self._evaluate, self._cert = boot(py, lua.table_from(cfg, recursive=True), build_sandbox,
                                                  lua.table_from(sandbox_names(), recursive=True), make_patterns,
                                                  PATTERN_C_LIMIT)
        return loader

    def _callbacks(self) -> dict[str, Callable[..., Any]]:
        table: dict[str, Callable[..., Any]] = {
            "on_count": self._on_count,
            "emit_call": self._emit_call,
            "take_error": self._take_error,
            "log": self._log,
            "cert_mark": self._cert_mark,
            "cert_record": self._cert_record,
            "cert_load_failed": self._cert_load_failed,
        }
        for prefix, entries in (("g_", global_entries()), ("s_", sched_entries())):
            for entry in entries:
                if entry.binding is not None:
                    table[prefix + entry.name] = getattr(self, prefix + entry.name)
        return table

    # -- budgets, stops, events ------------------------------------------------------------------
    def _on_count(self, instructions: int) -> str | None:
        """The hook's tick (``instructions`` since the last: the hook interval, or 1 once stopping) or
        a charge of C work in instruction equivalents; the stop message once a budget is spent."""
        self._instructions += int(instructions)
        b = self.budgets
        if self._abort is None and b.max_instructions is not None and self._instructions > b.max_instructions:
            self._abort = _Abort("budget", "instructions",
                                 f"instruction budget exceeded: more than {b.max_instructions} Lua instructions")
        self._check_time_budgets()
        return self._abort.message if self._abort is not None else None

    def _check_time_budgets(self) -> None:
        """The wall-time and CPU-time budgets: an abort once either is spent (checked by the hook,
        and while the runtime waits for an in-process peer)."""
        b = self.budgets
        if (self._abort is None and b.max_wall_seconds is not None
                and time.monotonic() - self._wall_start > b.max_wall_seconds):
            self._abort = _Abort("budget", "wall_time",
                                 f"wall-time budget exceeded: more than {b.max_wall_seconds} s")
        if (self._abort is None and b.max_cpu_seconds is not None
                and time.thread_time() - self._cpu_start > b.max_cpu_seconds):
            self._abort = _Abort("budget", "cpu_time",
                                 f"CPU-time budget exceeded: more than {b.max_cpu_seconds} s of the runtime's CPU")

    def _memory_abort(self) -> _Abort:
        return _Abort("budget", "memory",
                      f"memory budget exceeded: more than {self.budgets.max_memory_bytes} bytes of Lua memory")

    def _hold(self, size: int) -> None:
        """``size`` more bytes the runtime keeps on the program's behalf, in Python, where Lua's own
        memory limit does not reach (a 50 MB string set as a named variable or logged twenty times):
        they count against the same memory budget."""
        self._held += size
        limit = self.budgets.max_memory_bytes
        if self._abort is None and limit is not None and self._held > limit:
            self._abort = _Abort("budget", "memory",
                                 f"memory budget exceeded: the runtime holds more than {limit} bytes for the program "
                                 "(its log, its events and its named variables)")

    def _check_wall_budget(self, waiting_since: float) -> None:
        """The run's time budgets; without a wall budget, a wait for the peer longer than RUNAWAY_PEER_WAIT_S."""
        self._check_time_budgets()
        if (self._abort is None and self.budgets.max_wall_seconds is None
                and time.monotonic() - waiting_since > RUNAWAY_PEER_WAIT_S):
            self._abort = _Abort("budget", "wall_time",
                                 f"the in-process vision peer sent nothing for {RUNAWAY_PEER_WAIT_S:g} s of real time")
        self._check_abort()

    def _check_abort(self) -> None:
        if self._abort is not None:
            raise _AbortSignal(self._abort.message)

    def _sim_limit(self) -> float:
        budget = self.budgets.max_sim_seconds
        return SIM_SECONDS_CAP if budget is None else min(budget, SIM_SECONDS_CAP)

    def _check_sim_budget(self) -> None:
        limit = self._sim_limit()
        if self._abort is None and self.clock.monotonic() - self._sim_start > limit:
            budget = self.budgets.max_sim_seconds
            if budget is not None and budget <= SIM_SECONDS_CAP:
                message = f"simulated-time budget exceeded: more than {limit} s"
            else:
                message = f"simulated-time limit reached: no run lasts more than {limit:.0f} s (100 years) on its clock"
            self._abort = _Abort("budget", "sim_time", message)
        self._check_abort()

    def _raise(self, message: str) -> None:
        """Make the current ARCS call a Lua error at the caller's line (see arcs/lua_boot.py)."""
        self._pending_error = message

    def _take_error(self) -> str | None:
        message, self._pending_error = self._pending_error, None
        return message

    def _emit(self, kind: str, name: str, args: list[Any] | None = None, result: Any = None,
              status: Any = None, error: str | None = None) -> None:
        event = {"conn": self._sockets.last_conn if self._sockets else None, "kind": kind, "name": name,
                 "args": args if args is not None else [], "result": result,
                 "g_mm_status": status, "error": error}
        self._events.append(event)
        self._hold(_EVENT_BYTES + held_size(event["args"]) + held_size(result) + len(error or ""))
        if self.trace is not None:
            self.trace.program_event(event, self.clock.now_ns())
        if self.stop_when is not None and self._abort is None and self.stop_when(event):
            self._abort = _Abort("stop", None, f"stop condition met after {kind} {name}")

    def _emit_call(self, name: str, args: Any, res: Any, status: Any, error: Any) -> None:
        values = [to_python(args[i]) for i in range(1, int(args["n"]) + 1)]
        results = [to_python(res[i]) for i in range(2, int(res["n"]) + 1)]
        self._emit("call", name, values, results, to_python(status), error if isinstance(error, str) else None)
        self._check_abort()

    # -- certification's step runner (lua_boot.py: cert; used only by certify --library) -------------
    def _cert_mark(self, k: int, starting: bool) -> None:
        """A step's start or end, as an event no program can write (its name is no ARCS function's)."""
        self._emit("log", CERT_EVENT, [f"{CERT_STEP_MARK if starting else CERT_END_MARK}{int(k)}"])

    def _cert_record(self, k: int, ok: bool, n: int, before: Any, status: Any, values: Any, err: Any) -> None:
        count = max(0, int(n))
        self.cert_records[int(k)] = CertStep(bool(ok), [to_python(values[i]) for i in range(1, count + 1)] if ok else [],
                                             to_python(before), to_python(status), None if err is None else str(err))

    def _cert_load_failed(self, text: str) -> None:
        self.cert_load_error = shown_text(str(text))

    def _log(self, name: str, text: str) -> None:
        self._check_abort()
        # A log line is a line: a 100 MB textmsg would make a trace chunk no reader may accept.
        text = clipped(shown_text(text), MAX_LOG_CHARS) or ""
        log.info("%s: %s", name, text)
        self._emit("log", name, [text])

    # -- sockets (arcs-api.md §2; what a failure looks like is the variant's) --------------------
    def _returns(self, ok: bool) -> int | None:
        return (0 if ok else -1) if self.variant.returns == "code" else None

    def _spend_call_time(self) -> None:
        """A socket or named-variable call takes controller time under call_time "slow"."""
        if self.variant.call_time == "slow":
            self._advance(SLOW_CALL_S)

    def g_socketOpen(self, address: str, port: Any, name: str) -> int | None:
        self._check_abort()
        self._spend_call_time()
        if name in self._left_open:
            # arcs-api.md §3.8: an earlier program left the name open, so nothing connects anew;
            # the connection behind it is one the vision system has long dropped (sends go
            # nowhere, reads stay empty) until the program closes the name.
            log.info("socketOpen(%s:%s) as %r: the name is still open from an earlier program", address, port, name)
            return 0 if self.variant.open_returns_code else None
        ok = self._run_sockets.open(address, int(port), name)
        if ok:
            return 0 if self.variant.open_returns_code else None
        failure = self.variant.open_failure
        if failure == "error":
            self._raise(f"socketOpen: cannot connect to {address}:{int(port)}")
            return None
        if failure == "code":
            return -1
        return 0 if self.variant.returns == "code" else None   # nothing visible

    def g_socketClose(self, name: str) -> None:
        self._check_abort()
        self._spend_call_time()
        self._left_open.discard(name)
        self._run_sockets.close(name)

    def g_socketSendString(self, text: str, name: str) -> int | None:
        self._check_abort()
        self._spend_call_time()
        return self._returns(self._run_sockets.send(_wire_bytes(text), name))

    def _store_read(self, variable: str, data: bytes | None) -> int:
        if data is not None:
            self._variables[variable] = data
        elif self.variant.empty_read == "clear":
            self._variables[variable] = b""
        # The number's meaning is not documented: only the "code" reading says how much was read.
        return len(data or b"") if self.variant.returns == "code" else 0

    def g_socketReadString(self, variable: str, name: str, prefix: str, suffix: str, interpret_escape: bool) -> int:
        self._check_abort()
        self._spend_call_time()
        if interpret_escape:
            prefix, suffix = _unescape(prefix), _unescape(suffix)
        data = self._run_sockets.read(name, _wire_bytes(prefix), _wire_bytes(suffix),
                                      suffix_read=self.variant.suffix_read)
        return self._store_read(variable, data)

    def g_socketReadAllString(self, variable: str, name: str) -> int:
        self._check_abort()
        self._spend_call_time()
        return self._store_read(variable, self._run_sockets.read(name))

    def g_socketHasConnected(self, name: str) -> bool:
        self._check_abort()
        self._spend_call_time()
        if name in self._left_open:
            return self.variant.has_connected == "local_only"
        if not self._run_sockets.is_open(name):
            return False
        return self.variant.has_connected == "local_only" or not self._run_sockets.peer_has_closed(name)

    # -- named variables -------------------------------------------------------------------------
    def g_getString(self, key: str, default_value: str) -> bytes | str:
        self._check_abort()
        self._spend_call_time()
        return self._variables.get(key, default_value)

    def g_setString(self, key: str, value: str) -> None:
        self._check_abort()
        self._spend_call_time()
        old = self._variables.get(key)
        self._hold(len(value) - len(old) if old is not None else len(key) + len(value))
        self._variables[key] = value
        self._check_abort()

    def g_clearNamedVariable(self, key: str) -> None:
        self._check_abort()
        self._spend_call_time()
        old = self._variables.pop(key, None)
        if old is not None:
            self._hold(-len(key) - len(old))

    # -- time --------------------------------------------------------------------------------------
    def _advance(self, seconds: float) -> None:
        """Let ``seconds`` pass on the clock; before a simulated jump, real bytes first: a reply on its
        way must not be overtaken. After it, a peer that times what it sends by this clock
        (``on_clock``) sends what has come due, and that is taken in before the program reads."""
        if self.clock.simulated:
            self._take_in_replies()
        # Never past the run's time limit (a sleep of 1e300 s, math.huge): just past it, where the
        # budget check below stops the program.
        left = self._sim_start + self._sim_limit() - self.clock.monotonic()
        self.clock.sleep(min(max(0.0, seconds), max(0.0, left) + 0.001))
        if self.on_clock is not None:
            self.on_clock()
            if self.clock.simulated:
                self._take_in_replies()
        self._motion.settle(self.clock.monotonic())
        self._check_sim_budget()

    def _take_in_replies(self) -> None:
        sockets = self._run_sockets
        sockets.pump_all()
        if self.peer_is_idle is None:
            if sockets.any_pending():
                sockets.wait_for_reply(time.monotonic)     # a real peer: its grace, in real time
            return
        # An exact test of the peer (in-process): wait until it has nothing more to send, however
        # long this machine takes, so that a stalled thread never makes a reply late on the
        # simulated clock. Only the wall budget bounds it (a peer that died), as a runaway.
        started = time.monotonic()
        while sockets.any_pending() and not self.peer_is_idle():
            sockets.wait_readable(IDLE_POLL_S)
            self._check_wall_budget(started)

    def s_sleep(self, seconds: float) -> None:
        self._check_abort()
        self._advance(float(seconds))

    def s_sync(self) -> None:
        """One interpreter cycle; while a move is under way, up to its end (nothing else happens
        in between that a program could see)."""
        self._check_abort()
        now = self.clock.monotonic()
        end = self._motion.next_end()
        self._advance(end - now if end is not None and end > now else SYNC_TICK_S)

    def s_sync_program_point(self) -> None:
        self.s_sync()

    def s_cancel_point(self) -> None:
        self._check_abort()

    def s_current_thread_id(self) -> int:
        self._check_abort()
        return 0   # the main program thread

    def s_select_robot(self, n: Any, scope: Any = None) -> bool:
        self._check_abort()
        return int(n) in ROBOTS

    def s_halt(self) -> None:
        self._check_abort()
        self._emit("halt", "halt", [])
        self._abort = _Abort("halt", None, "program called sched.halt()")
        raise _AbortSignal("halt")

    def g_getControlSystemTime(self) -> int:
        self._check_abort()
        per_second = 1e9 if self.variant.clock_unit == "ns" else 1e6
        return int(round((self.clock.monotonic() - self._boot_time) * per_second))

    # -- motion and state --------------------------------------------------------------------------
    def _now(self) -> float:
        return self.clock.monotonic()

    def _finish_motion(self) -> None:
        end = self._motion.last_end()
        if end is None:
            return
        if self.clock.simulated and end > self._now():
            self.clock.sleep(end - self._now())
        self._motion.settle(max(end, self._now()))

    def planned_tcp_pose(self) -> list[float]:
        """Where the TCP will be when the queued motions end (ARCS pose, m / rad): right after a
        ``motion`` event, the pose that motion ends at. For the viewing channels of a trace."""
        return self._tcp_of(self._motion.planned_joints)

    def _tcp_of(self, joints: Sequence[float]) -> list[float]:
        return compose(self.arm.flange_pose(joints), self.robot.tcp_offset)

    def _joints_for_tcp(self, pose: Sequence[float], near: Sequence[float]) -> list[float] | None:
        flange = compose(pose, invert(self.robot.tcp_offset))
        return self.arm.joints_for_flange(flange, near)

    def _queue(self, name: str, target: list[float], seconds: float, args: list[Any]) -> int | None:
        # Not past the clock's end (SIM_SECONDS_CAP): an infinite duration, a speed of 1e-320.
        starts = max(self._now(), self._motion.last_end() or 0.0)
        if not starts + seconds - self._sim_start <= SIM_SECONDS_CAP:
            return self._refuse_move(name, f"the move would take {seconds:g} s")
        if self.variant.move_failure == "code" and self._motion.size(self._now()) >= MOVE_QUEUE_CAPACITY:
            return AUBO_QUEUE_FULL       # not queued, nothing made: the program asks again
        self._motion.add(target, seconds, self._now())
        self._emit("motion", name, args, [])
        return self._move_made()

    def _move_made(self) -> int | None:
        return 0 if self.variant.move_failure == "code" else None

    def _refuse_move(self, name: str, reason: str) -> int | None:
        """A move the controller will not make, as the variant shows it (arcs-api.md §3.9): a Lua
        error at the call, -1, or nothing at all; the robot stays where it was going either way.
        Where the program sees no error, the controller's log says why."""
        message = f"{name}: {reason}"
        if self.variant.move_failure == "error":
            self._raise(message)
            return None
        self._log(name, f"{message}: move refused")
        return -1 if self.variant.move_failure == "code" else None

    @staticmethod
    def _bad_blend(blend: float) -> str | None:
        if blend < 0 or not math.isfinite(blend):
            return f"blend_radius must be 0 or positive, got {blend!r}"
        return None

    def g_moveJoint(self, q: Any, a: float, v: float, blend: float, duration: float) -> int | None:
        self._check_abort()
        target = _six(q)
        args = [to_python(x) for x in (q, a, v, blend, duration)]
        if target is None or any(abs(x) > self.arm.joint_limit_rad for x in target):
            return self._refuse_move("moveJoint", f"joint target {to_python(q)} is outside the joint range")
        bad_blend = self._bad_blend(blend)
        if bad_blend is not None:
            return self._refuse_move("moveJoint", bad_blend)
        start = self._motion.planned_joints
        distance = max(abs(t - c) for t, c in zip(target, start))
        return self._queue("moveJoint", target, _duration(distance, v, duration, DEFAULT_JOINT_SPEED), args)

    def _move_cartesian(self, name: str, end: Any, via: Any, v: float, blend: float, duration: float,
                        args: list[Any]) -> int | None:
        self._check_abort()
        target = _six(end)
        start_joints = self._motion.planned_joints
        joints = self._joints_for_tcp(target, start_joints) if target is not None else None
        if joints is None or target is None:
            return self._refuse_move(name, f"the pose {to_python(end)} is out of reach")
        bad_blend = self._bad_blend(blend)
        if bad_blend is not None:
            return self._refuse_move(name, bad_blend)
        start = self._tcp_of(start_joints)
        via_point = _six(via) if via is not None else None
        points = [start] + ([via_point] if via_point else []) + [target]
        distance = sum(math.dist(p[:3], q[:3]) for p, q in zip(points, points[1:]))
        return self._queue(name, joints, _duration(distance, v, duration, DEFAULT_LINE_SPEED), args)

    def g_moveLine(self, pose: Any, a: float, v: float, blend: float, duration: float) -> int | None:
        args = [to_python(x) for x in (pose, a, v, blend, duration)]
        return self._move_cartesian("moveLine", pose, None, v, blend, duration, args)

    def g_moveCircle(self, via: Any, end: Any, a: float, v: float, blend: float, duration: float) -> int | None:
        args = [to_python(x) for x in (via, end, a, v, blend, duration)]
        return self._move_cartesian("moveCircle", end, via, v, blend, duration, args)

    def g_getQueueSize(self) -> int:
        self._check_abort()
        return self._motion.size(self._now())

    def g_isSteady(self) -> bool:
        self._check_abort()
        return self._motion.size(self._now()) == 0

    def g_getExecId(self) -> int:
        self._check_abort()
        # The id of the move under way (moves are numbered from 1 as issued), -1 when steady.
        size = self._motion.size(self._now())
        return self._motion.exec_id - size + 1 if size else -1

    def _state(self, name: str, values: list[float]) -> Any:
        self._check_abort()
        self._emit("state", name, [], list(values))
        return self._lua.table_from(list(values))

    def g_getJointPositions(self) -> Any:
        self._motion.settle(self._now())
        return self._state("getJointPositions", self.robot.joints)

    def g_getTcpPose(self) -> Any:
        self._motion.settle(self._now())
        return self._state("getTcpPose", self._tcp_of(self.robot.joints))

    def g_getToolPose(self) -> Any:
        self._motion.settle(self._now())
        return self._state("getToolPose", self.arm.flange_pose(self.robot.joints))

    def g_setTcpOffset(self, offset: Any) -> None:
        self._check_abort()
        self.robot.tcp_offset = _six(offset) or list(self.robot.tcp_offset)

    def g_getTcpOffset(self) -> Any:
        self._check_abort()
        return self._lua.table_from(list(self.robot.tcp_offset))

    def g_inverseKinematics(self, qnear: Any, pose: Any) -> tuple[Any, int]:
        self._check_abort()
        near, target = _six(qnear), _six(pose)
        joints = self._joints_for_tcp(target, near) if near is not None and target is not None else None
        if joints is None:
            return qnear, IK_OUT_OF_RANGE      # not solved: qnear itself and the SDK's code
        return self._lua.table_from(joints), 0

    def g_forwardKinematics(self, q: Any) -> tuple[Any, int]:
        self._check_abort()
        joints = _six(q)
        return self._lua.table_from(self._tcp_of(joints or self.robot.joints)), 0

    # -- IO ------------------------------------------------------------------------------------------
    def _io_index(self, name: str, index: Any, valid: range) -> int | None:
        i = int(index)
        if i not in valid:
            self._raise(f"{name}: index {i} is outside {valid.start}-{valid.stop - 1}")
            return None
        return i

    def _io_read(self, name: str, index: Any, valid: range, bank: dict[int, bool]) -> bool | None:
        self._check_abort()
        i = self._io_index(name, index, valid)
        return None if i is None else bank.get(i, False)

    def g_setStandardDigitalOutput(self, index: Any, value: bool) -> None:
        self._check_abort()
        i = self._io_index("setStandardDigitalOutput", index, self._standard_outputs())
        if i is not None:
            self.robot.standard_do[i] = bool(value)
            self._emit("io", "setStandardDigitalOutput", [i, bool(value)])

    def g_getStandardDigitalOutput(self, index: Any) -> bool | None:
        return self._io_read("getStandardDigitalOutput", index, self._standard_outputs(), self.robot.standard_do)

    def _standard_outputs(self) -> range:
        return range(int(self.variant.standard_outputs))

    def g_getStandardDigitalOutputNum(self) -> int:
        self._check_abort()
        return len(self._standard_outputs())

    def g_getStandardDigitalInput(self, index: Any) -> bool | None:
        return self._io_read("getStandardDigitalInput", index, STANDARD_IO, self.robot.standard_di)

    def g_setToolIoInput(self, index: Any, is_input: bool) -> None:
        self._check_abort()
        i = self._io_index("setToolIoInput", index, TOOL_IO)
        if i is not None:
            self.robot.tool_io_input[i] = bool(is_input)

    def g_setToolDigitalOutput(self, index: Any, value: bool) -> None:
        self._check_abort()
        i = self._io_index("setToolDigitalOutput", index, TOOL_IO)
        if i is None:
            return
        if self.robot.tool_io_input.get(i, True):
            self._raise(f"setToolDigitalOutput: tool IO pin {i} is not an output (setToolIoInput({i}, false) first)")
            return
        self.robot.tool_do[i] = bool(value)
        self._emit("io", "setToolDigitalOutput", [i, bool(value)])

    def g_getToolDigitalOutput(self, index: Any) -> bool | None:
        return self._io_read("getToolDigitalOutput", index, TOOL_IO, self.robot.tool_do)

    def g_getToolDigitalInput(self, index: Any) -> bool | None:
        return self._io_read("getToolDigitalInput", index, TOOL_IO, self.robot.tool_di)

    # -- logging ---------------------------------------------------------------------------------------
    def g_textmsg(self, msg: str) -> None:
        self._log("textmsg", msg)

    def g_popup(self, level: Any, title: str, msg: str, mode: Any) -> None:
        self._log("popup", f"{title}: {msg}" if title else msg)


# -- helpers -----------------------------------------------------------------------------------------
def _refuse_attribute(obj: Any, name: Any, is_setting: bool) -> Any:
    """lupa's attribute filter: no attribute or item of a Python object is reachable from Lua. The
    boot hands Lua no Python object to index; this holds should one slip through."""
    raise AttributeError("no Python attribute is reachable from a robot program")


TO_PYTHON_MAX_DEPTH = 32
TO_PYTHON_MAX_VALUES = 100_000   # per conversion: a table shared many times over is a tree of 2^depth


def to_python(value: Any) -> Any:
    """A Lua value as JSON-ready Python: sequences → lists, other tables → dicts with str keys.

    Bounded whatever the program built: tables nested deeper than TO_PYTHON_MAX_DEPTH, and every
    value past the first TO_PYTHON_MAX_VALUES, read as a placeholder text (runs in Python, where
    no instruction budget counts)."""
    left = [TO_PYTHON_MAX_VALUES]

    def convert(v: Any, depth: int) -> Any:
        left[0] -= 1
        kind = lua53.lua_type(v)
        if kind == "table":
            if depth > TO_PYTHON_MAX_DEPTH:
                return "<table nested too deep>"
            if left[0] <= 0:
                return "<table too large>"
            items = []
            for item in v.items():
                items.append(item)
                left[0] -= 1
                if left[0] <= 0:
                    break
            keys = [k for k, _ in items]
            if all(isinstance(k, int) and not isinstance(k, bool) for k in keys) and sorted(keys) == list(
                    range(1, len(keys) + 1)):
                return [convert(x, depth + 1) for _, x in sorted(items)]
            return {str(k): convert(x, depth + 1) for k, x in items}
        if kind in ("function", "userdata", "thread"):
            return f"<{kind}>"
        return v

    return convert(value, 0)


_EVENT_BYTES = 256   # what an event costs the host besides what it carries (a dict, its fields, the list)


def held_size(value: Any) -> int:
    """About how many bytes a value from :func:`to_python` (or an event's field) takes: its strings'
    lengths, 8 for anything else. As bounded as to_python's output is."""
    if isinstance(value, (str, bytes)):
        return len(value)
    if isinstance(value, list):
        return 8 + sum(map(held_size, value))
    if isinstance(value, dict):
        return 8 + sum(len(k) + held_size(v) for k, v in value.items())
    return 8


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


def _wire_bytes(text: str | bytes) -> bytes:
    """A Lua string as the bytes it holds (lupa hands Python UTF-8-decoded text)."""
    return text if isinstance(text, bytes) else text.encode("utf-8", "surrogateescape")


_ESCAPES = {"r": "\r", "n": "\n", "t": "\t", "\\": "\\", "0": "\0"}


def _unescape(text: str) -> str:
    """interpret_escape: ``\\r``, ``\\n``, ``\\t``, ``\\0`` and ``\\\\`` written out in prefix or suffix."""
    out, i = [], 0
    while i < len(text):
        if text[i] == "\\" and i + 1 < len(text) and text[i + 1] in _ESCAPES:
            out.append(_ESCAPES[text[i + 1]])
            i += 2
        else:
            out.append(text[i])
            i += 1
    return "".join(out)


def _read_library(library: str | Path | None) -> str:
    if library is None:
        return library_source()
    if isinstance(library, Path):
        return library.read_text(encoding="utf-8")
    return library
