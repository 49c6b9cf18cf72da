"""The simulated ARCS runtime: budgets, halt, clock, motion and state, IO, logging, loading."""
from __future__ import annotations

import math
import time

import pytest

from arcsmm.conformance.protocol.clock import SimulatedClock, WallClock
from arcsmm.conformance.arcs.api import embedded_library, library_source, load_api
from arcsmm.conformance.arcs.kinematics import ToyArm, compose, invert, matrix_to_rpy, rpy_to_matrix
from arcsmm.conformance.arcs.runtime import ArcsRuntime, BudgetExceeded, Budgets, ProgramError, to_python
from arcsmm.conformance.arcs.trace import MemoryTrace

from ..support.scripted_peer import Reply as ScriptedReply
from ..support.scripted_peer import ScriptedPeer


# What a standalone ARCS script starts with (arcs-api.md §1).
PROLOGUE = "local sched = require('aubo').sched\nlocal _ENV = sched.select_robot(1)\n"


def run(program: str, *, prologue: bool = True, **kw):
    trace = MemoryTrace()
    rt = ArcsRuntime(trace=trace, clock=kw.pop("clock", SimulatedClock()), **kw)
    return rt.run((PROLOGUE if prologue else "") + program), trace, rt


# -- budgets ----------------------------------------------------------------------------------------
@pytest.mark.parametrize("program", [
    "while true do end",
    "while true do pcall(function() while true do end end) end",
    "coroutine.wrap(function() while true do end end)()",
    "local co = coroutine.create(function() while true do end end) coroutine.resume(co) while true do end",
])
def test_runaway_program_exceeds_instruction_budget(program):
    with pytest.raises(BudgetExceeded, match="instruction budget") as info:
        run(program, budgets=Budgets(max_instructions=200_000))
    assert info.value.kind == "instructions"


def test_memory_budget():
    with pytest.raises(BudgetExceeded, match="memory budget") as info:
        run("local t = {} for i = 1, 1e9 do t[i] = string.rep('x', 64) .. i end",
            budgets=Budgets(max_memory_bytes=16 * 1024 * 1024))
    assert info.value.kind == "memory"


def test_simulated_time_budget():
    with pytest.raises(BudgetExceeded) as info:
        run("while true do sched.sleep(1) end", budgets=Budgets(max_sim_seconds=30))
    assert info.value.kind == "sim_time"


def test_cpu_time_budget():
    with pytest.raises(BudgetExceeded, match="CPU-time budget exceeded") as info:
        run("while true do end", budgets=Budgets(max_instructions=None, max_cpu_seconds=0.2))
    assert info.value.kind == "cpu_time"


def test_wall_time_budget():
    with pytest.raises(BudgetExceeded) as info:
        run("while true do end", budgets=Budgets(max_instructions=None, max_wall_seconds=0.2))
    assert info.value.kind == "wall_time"


def test_program_within_budget_completes_and_counts_instructions():
    outcome, _, _ = run("local s = 0 for i = 1, 10000 do s = s + i end", budgets=Budgets(max_instructions=10**6))
    assert outcome.status == "completed" and outcome.instructions > 0


# -- halt, errors, stop --------------------------------------------------------------------------------
def test_halt_is_an_outcome_and_nothing_after_it_runs():
    outcome, trace, _ = run("textmsg('before')\nsched.halt()\ntextmsg('after')")
    assert outcome.status == "halted" and outcome.halted
    assert [(e["kind"], e["args"]) for e in trace.events()] == [("log", ["before"]), ("halt", [])]


def test_halt_cannot_be_swallowed_by_pcall():
    outcome, trace, _ = run("pcall(sched.halt)\nfor i = 1, 10 do textmsg('still here') end")
    assert outcome.status == "halted"
    assert [e["kind"] for e in trace.events()].count("log") <= 1


def test_syntax_error_is_program_error():
    with pytest.raises(ProgramError):
        run("this is not lua")


def test_runtime_error_is_error_outcome():
    outcome, _, _ = run("local x = nil\nx.y = 1", prologue=False)
    assert outcome.status == "error" and "program.lua:2" in outcome.message


def test_stop_when_ends_the_run():
    outcome, trace, _ = run("for i = 1, 100 do textmsg(tostring(i)) end", stop_when=lambda e: e["args"] == ["3"])
    assert outcome.status == "stopped"
    assert [e["args"][0] for e in trace.events("log")] == ["1", "2", "3"]


def test_host_access_is_removed():
    outcome, _, _ = run("assert(io == nil and os.execute == nil and python == nil and loadfile == nil)")
    assert outcome.status == "completed"


# -- clock -------------------------------------------------------------------------------------------------
def test_sleep_advances_the_simulated_clock_and_event_times_come_from_it():
    clock = SimulatedClock()
    t0 = clock.now_ns()
    outcome, trace, _ = run("textmsg('a')\nsched.sleep(1.5)\ntextmsg('b')", clock=clock)
    times = [r.log_time_ns - t0 for r in trace.records]
    assert times == [0, 1_500_000_000]
    assert outcome.sim_seconds == pytest.approx(1.5)


def test_wall_clock_really_sleeps():
    started = time.monotonic()
    outcome, _, _ = run("sched.sleep(0.1)", clock=WallClock())
    assert time.monotonic() - started >= 0.1 and outcome.status == "completed"


WAIT = "while getQueueSize() > 0 or not isSteady() do sched.sync() end\n"


def test_moves_are_queued_and_take_their_duration():
    # Queued: the call returns at once; the robot is still at the start until time passes.
    outcome, _, rt = run("R = moveJoint({1, 0, 0, math.pi, 0, 0}, 1, 0.5, 0, 0)\n"
                         "moveJoint({1, 0, 0, math.pi, 0, 0}, 1, 1, 0, 3)\n"
                         "N = getQueueSize()\nSTEADY = isSteady()\nQ0 = getJointPositions()\n"
                         "sched.sleep(1)\nQ1 = getJointPositions()\n" + WAIT + "Q2 = getJointPositions()\n"
                         "T = getControlSystemTime()")
    assert rt.lua_eval("R") is None and rt.lua_eval("N") == 2 and rt.lua_eval("STEADY") is False
    assert to_python(rt.lua_eval("Q0"))[0] == 0.0
    assert to_python(rt.lua_eval("Q1"))[0] == pytest.approx(0.5)      # half way through the first move
    assert to_python(rt.lua_eval("Q2"))[0] == pytest.approx(1.0)
    assert outcome.sim_seconds == pytest.approx(2.0 + 3.0)
    assert rt.lua_eval("T") == 5_000_000_000


def test_move_line_sets_tcp_pose_and_consistent_joints():
    program = """
    setTcpOffset({0, 0, 0.1, 0, 0, 0})
    local target = {0.5, -0.1, 0.3, math.pi, 0.2, 1.0}
    assert(moveLine(target, 1.2, 0.25, 0, 0) == nil)
    while getQueueSize() > 0 or not isSteady() do sched.sync() end
    TCP = getTcpPose()
    FLANGE = getToolPose()
    Q = getJointPositions()
    """
    outcome, trace, rt = run(program)
    tcp, flange, q = (to_python(rt.lua_eval(n)) for n in ("TCP", "FLANGE", "Q"))
    assert tcp[:3] == pytest.approx([0.5, -0.1, 0.3])
    target_rot = rpy_to_matrix(math.pi, 0.2, 1.0)
    assert sum(rpy_to_matrix(*tcp[3:]), []) == pytest.approx(sum(target_rot, []), abs=1e-12)
    assert ToyArm().flange_pose(q) == pytest.approx(flange)
    assert compose(flange, [0, 0, 0.1, 0, 0, 0]) == pytest.approx(tcp)
    assert flange[2] == pytest.approx(0.3 + 0.1 * math.cos(0.2))  # flange 0.1 m up the tilted tool axis
    motion = trace.events("motion")
    assert motion[0]["name"] == "moveLine" and motion[0]["args"][0] == [0.5, -0.1, 0.3, math.pi, 0.2, 1.0]
    assert [e["name"] for e in trace.events("state")] == ["getTcpPose", "getToolPose", "getJointPositions"]


REFUSED_MOVES = [   # (call, what the refusal says): arcs-api.md §3.9
    ("moveLine({9, 0, 0.4, math.pi, 0, 0}, 1, 1, 0, 0)", "moveLine: the pose"),
    ("moveCircle({0.5, 0, 0.4, math.pi, 0, 0}, {9, 0, 0.4, math.pi, 0, 0}, 1, 1, 0, 0)", "moveCircle: the pose"),
    ("moveJoint({0, 0, 0, 0, 0, 9}, 1, 1, 0, 0)", "moveJoint: joint target"),
    ("moveJoint({0, 0, 0, 0, 0, 1}, 1, 1, -0.01, 0)", "moveJoint: blend_radius must be 0 or positive"),
    ("moveLine({0.5, 0, 0.4, math.pi, 0, 0}, 1, 1, -1, 0)", "moveLine: blend_radius must be 0 or positive"),
]


@pytest.mark.parametrize("call, says", REFUSED_MOVES)
def test_a_refused_move_is_a_lua_error_at_its_line_under_move_failure_error(call, says):
    outcome, trace, rt = run(f"textmsg('x')\n{call}", controller="strict:move_failure=error")
    assert outcome.status == "error" and f"program.lua:4: {says}" in outcome.message
    assert rt.robot.joints == pytest.approx(list(ToyArm().home)) and trace.events("motion") == []


@pytest.mark.parametrize("call, says", REFUSED_MOVES)
@pytest.mark.parametrize("controller, returned", [("strict", ()), ("codes", (-1,))])
def test_a_refused_move_is_unseen_or_a_negative_code_and_the_program_goes_on(call, says, controller, returned):
    # AUBO's public Lua bindings set sched.error and return nothing (no value at all); pyaubo-sdk
    # returns an int, negative for an error. Either way the robot does not move and the program
    # is not stopped.
    outcome, trace, rt = run(f"R = table.pack({call})\n" + WAIT + "DONE = true",
                             controller=controller)
    assert outcome.status == "completed", outcome.message
    assert packed(rt, "R") == returned and rt.lua_eval("DONE") is True
    assert rt.robot.joints == pytest.approx(list(ToyArm().home)) and trace.events("motion") == []
    # The controller's log says so, as a pendant would show it.
    assert [e["args"][0] for e in trace.events("log") if e["name"] != "textmsg"][0].startswith(says)


@pytest.mark.parametrize("controller, returned", [("strict", ()), ("codes", (0,)), ("raising", ())])
def test_a_move_made_returns_nothing_or_zero(controller, returned):
    outcome, trace, rt = run("R = table.pack(moveJoint({0, 0, 0, 0, 0, 1}, 1, 1, 0, 0))\n"
                             "L = table.pack(moveLine({0.5, 0, 0.4, math.pi, 0, 0}, 1, 1, 0, 0))",
                             controller=controller)
    assert outcome.status == "completed", outcome.message
    assert (packed(rt, "R"), packed(rt, "L")) == (returned, returned) and len(trace.events("motion")) == 2


def test_under_codes_a_full_motion_queue_is_a_warning_and_the_move_is_not_made():
    # The codes reading returns the SDK's int: AUBO_QUEUE_FULL (2, positive: a warning) once four
    # moves are waiting; after sched.sync() (the move under way ends) there is room again.
    outcome, trace, rt = run("R = {}\nfor i = 1, 5 do R[i] = moveJoint({0, 0, 0, 0, 0, i / 10}, 1, 1, 0, 0) end\n"
                             "sched.sync()\nR[6] = moveJoint({0, 0, 0, 0, 0, 0.5}, 1, 1, 0, 0)", controller="codes")
    assert outcome.status == "completed", outcome.message
    assert to_python(rt.lua_eval("R")) == [0, 0, 0, 0, 2, 0] and len(trace.events("motion")) == 5


def packed(rt, name: str) -> tuple:
    """A table.pack result as the tuple of values it holds, its count included (``n``)."""
    t = rt.lua_eval(name)
    return tuple(t[i] for i in range(1, t.n + 1))


def test_a_function_that_returns_nothing_gives_no_value_not_one_nil():
    # AUBO's instruction wrappers and void functions push no value: select("#") counts 0, and
    # string.format("%s", f()) is an error there, so it must be one here.
    outcome, _, rt = run('N = {select("#", setStandardDigitalOutput(0, true)), select("#", textmsg("x")),\n'
                         '     select("#", setTcpOffset({0, 0, 0, 0, 0, 0})), select("#", sched.sleep(0)),\n'
                         '     select("#", getQueueSize()), select("#", inverseKinematics(getJointPositions(), getTcpPose()))}\n'
                         'OK, WHY = pcall(string.format, "%s", setStandardDigitalOutput(1, true))')
    assert outcome.status == "completed", outcome.message
    assert to_python(rt.lua_eval("N")) == [0, 0, 0, 0, 1, 2]
    assert rt.lua_eval("OK") is False and "no value" in rt.lua_eval("WHY")


def test_inverse_kinematics_feeds_move_joint_as_generated_programs_write_it():
    outcome, _, rt = run("local pose = {0.5, 0.1, 0.3, math.pi, 0, 0.5}\n"
                         "moveJoint(inverseKinematics(getJointPositions(), pose), 1, 1, 0, 0)\n" + WAIT +
                         "P = getTcpPose()\nQ, CODE = inverseKinematics(getJointPositions(), {9, 0, 0, 0, 0, 0})\n"
                         "F, FC = forwardKinematics(getJointPositions())")
    assert outcome.status == "completed", outcome.message
    assert to_python(rt.lua_eval("P"))[:3] == pytest.approx([0.5, 0.1, 0.3])
    # Not solved: qnear itself and -24, AUBO_IK_OUT_OF_RANGE of the SDK's documented -23 to -28.
    assert rt.lua_eval("CODE") == -24 and to_python(rt.lua_eval("Q")) == pytest.approx(rt.robot.joints)
    assert to_python(rt.lua_eval("F")) == pytest.approx(to_python(rt.lua_eval("P"))) and rt.lua_eval("FC") == 0


def test_move_circle_ends_at_end_pose():
    outcome, _, rt = run("moveCircle({0.45, 0.05, 0.4, math.pi, 0, 0}, {0.5, 0, 0.4, math.pi, 0, 0}, 1, 0.1, 0, 0)\n"
                         + WAIT + "P = getTcpPose()")
    assert to_python(rt.lua_eval("P"))[:3] == pytest.approx([0.5, 0.0, 0.4])
    assert outcome.sim_seconds == pytest.approx(2 * math.dist((0.4, 0, 0.4), (0.45, 0.05, 0.4)) / 0.1)


def test_kinematics_round_trip():
    arm = ToyArm()
    q = [0.3, -0.2, 0.1, 2.5, -0.4, 1.1]
    pose = arm.flange_pose(q)
    assert arm.joints_for_flange(pose, q) == pytest.approx(q)
    assert compose(pose, invert(pose)) == pytest.approx([0, 0, 0, 0, 0, 0], abs=1e-12)
    assert matrix_to_rpy(rpy_to_matrix(0.1, math.pi / 2, 0.3))[2] == 0.0  # gimbal lock: c = 0


# -- IO and logging --------------------------------------------------------------------------------------
def test_digital_io_events_and_inputs():
    trace = MemoryTrace()
    rt = ArcsRuntime(trace=trace, clock=SimulatedClock())
    rt.robot.standard_di[2] = True
    outcome = rt.run(PROLOGUE + "setStandardDigitalOutput(1, true)\nsetToolIoInput(0, false)\n"
                     "setToolDigitalOutput(0, false)\n"
                     "A = getStandardDigitalOutput(1)\nB = getStandardDigitalInput(2)\nC = getStandardDigitalInput(3)")
    assert outcome.status == "completed", outcome.message
    assert [(e["name"], e["args"]) for e in trace.events("io")] == [
        ("setStandardDigitalOutput", [1, True]), ("setToolDigitalOutput", [0, False])]
    assert (rt.lua_eval("A"), rt.lua_eval("B"), rt.lua_eval("C")) == (True, True, False)


@pytest.mark.parametrize("program, message", [
    ("setStandardDigitalOutput(8, true)", "setStandardDigitalOutput: index 8 is outside 0-7"),   # strict: 8 outputs
    ("setToolDigitalOutput(0, true)",
     "setToolDigitalOutput: tool IO pin 0 is not an output (setToolIoInput(0, false) first)"),
    ("setStandardDigitalOutput(1, 1)", "setStandardDigitalOutput: argument 2 (value) must be a boolean, got number"),
])
def test_io_misuse_is_an_error_naming_the_call(program, message):
    outcome, _, _ = run(program)
    assert outcome.status == "error" and f"program.lua:3: {message}" in outcome.message


@pytest.mark.parametrize("controller, outputs", [("strict", 8), ("codes", 16)])
def test_the_standard_outputs_are_the_controllers_count(controller, outputs):
    outcome, trace, rt = run(f"N = getStandardDigitalOutputNum()\nsetStandardDigitalOutput({outputs - 1}, true)\n"
                             f"OK, WHY = pcall(setStandardDigitalOutput, {outputs}, true)", controller=controller)
    assert outcome.status == "completed", outcome.message
    assert rt.lua_eval("N") == outputs and [e["args"] for e in trace.events("io")] == [[outputs - 1, True]]
    assert rt.lua_eval("OK") is False and f"index {outputs} is outside 0-{outputs - 1}" in rt.lua_eval("WHY")


def test_popup_takes_a_number_for_its_level_and_mode():
    # trace.h: popup(level: number, title: string, msg: string, mode: number), level a TraceLevel.
    outcome, _, _ = run("popup('warning', 'gripper', 'check gripper', 0)")
    assert outcome.status == "error" and "popup: argument 1 (level) must be an integer, got string" in outcome.message
    outcome, _, _ = run("popup(2, 'gripper', 'check gripper', 'blocking')")
    assert outcome.status == "error" and "popup: argument 4 (mode) must be an integer, got string" in outcome.message


def test_textmsg_and_popup_are_log_events():
    _, trace, _ = run("textmsg('pose 1 2.5')\npopup(0, 'gripper', 'check gripper', 0)\nprint('a', 1)")
    assert [(e["name"], e["args"]) for e in trace.events("log")] == [
        ("textmsg", ["pose 1 2.5"]), ("popup", ["gripper: check gripper"]), ("print", ["a\t1"])]


# -- loading the library and events ---------------------------------------------------------------------
# -- exactly the documented API ---------------------------------------------------------------------------
def test_a_program_starts_with_the_standard_library_and_require_only():
    outcome, _, rt = run("OK = socketOpen == nil and sleep == nil and halt == nil and sync == nil and "
                         "textmsg == nil and waitForMotionComplete == nil and type(require) == 'function'",
                         prologue=False)
    assert outcome.status == "completed" and rt.lua_eval("OK") is True
    outcome, _, _ = run("socketOpen('h', 1, 's')", prologue=False)
    assert outcome.status == "error" and "attempt to call a nil value (global 'socketOpen')" in outcome.message


def test_the_robot_environment_has_every_catalogue_global_and_nothing_else():
    api = load_api()
    names = sorted(set(api.globals) - {"socketHasConnected"})
    program = ("MISSING = {}\nfor _, n in ipairs({" + ", ".join(f'"{n}"' for n in names) + "}) do\n"
               "  if type(_ENV[n]) ~= 'function' then MISSING[#MISSING + 1] = n end\nend\n"
               "EXTRA = sleep == nil and halt == nil and sync == nil and waitForMotionComplete == nil\n"
               "SCHED = type(sched.sleep) == 'function' and type(sched.halt) == 'function' and "
               "type(sched.sync) == 'function' and sched.waitForMotionComplete == nil")
    outcome, _, rt = run(program)
    assert outcome.status == "completed", outcome.message
    assert to_python(rt.lua_eval("MISSING")) in ([], {})
    assert rt.lua_eval("EXTRA") is True and rt.lua_eval("SCHED") is True


def test_a_catalogue_function_that_is_not_simulated_says_so_at_its_line():
    outcome, _, _ = run("setSpeedFraction(0.5)")
    assert outcome.status == "error"
    assert "program.lua:3: setSpeedFraction is an ARCS function that arcsmm's simulated runtime does not simulate" \
        in outcome.message


@pytest.mark.parametrize("program, message", [
    ('socketReadString("mm_socket")',
     "socketReadString takes 5 arguments (variable, socket_name, prefix, suffix, interpret_escape), got 1"),
    ('socketOpen("h", "50000", "s")', "socketOpen: argument 2 (port) must be an integer, got string"),
    ("moveJoint({0, 0, 0}, 1, 1, 0, 0)", "moveJoint: argument 1 (q) must be a table of 6 numbers, got table"),
    ("moveLine({0.4, 0, 0.4, 3.14, 0, 0}, 1, 1)", "moveLine takes 5 arguments"),
    ("sched.sleep()", "sched.sleep takes 1 argument (time), got 0"),
    ("textmsg(5)", "textmsg: argument 1 (msg) must be a string, got number"),
    ("sched.select_robot(2)", "sched.select_robot: no robot 2 on this controller"),
])
def test_a_wrong_call_is_a_lua_error_naming_the_function_and_argument(program, message):
    outcome, _, _ = run(program)
    assert outcome.status == "error" and f"program.lua:3: {message}" in outcome.message, outcome.message


def test_a_required_file_sees_the_plain_globals_not_the_programs_environment(controller):
    library = "ROBOT = require('aubo').sched.select_robot(1)\nSEEN = socketOpen\nreturn { env = _ENV }"
    trace = MemoryTrace()
    rt = ArcsRuntime(trace=trace, clock=SimulatedClock(), library=library, controller=controller)
    outcome = rt.run(PROLOGUE + "local lib = require('mm_arcs')\nSAME = lib.env == _ENV\nPLAIN = lib.env == _G\n"
                     "SHARED = ROBOT == _ENV")
    assert outcome.status == "completed", outcome.message
    assert rt.lua_eval("SAME") is False and rt.lua_eval("PLAIN") is True and rt.lua_eval("_G.SEEN") is None
    # One environment per robot, or a new one on every call: the variant decides.
    assert rt.lua_eval("SHARED") is (controller.select_robot == "shared")


def test_embedded_library_copy_produces_the_same_call_events():
    with ScriptedPeer(["101,1102"] * 2) as peer:
        events, marks = [], []
        for program in ('require("mm_arcs")\n', embedded_library("MARK = 1\n" + library_source())):
            program = PROLOGUE + program + 'initSocket("1.2.3.4", 50000, 0.2)\nopenSkt()\nstartVis(1, 0, 0)\n'
            trace = MemoryTrace()
            runtime = ArcsRuntime(peer.address, trace=trace, clock=SimulatedClock())
            runtime.run(program)
            events.append([(e["name"], e["g_mm_status"]) for e in trace.events("call")])
            marks.append(to_python(runtime.lua_eval("MARK")))
    assert events[0] == events[1] == [("mm_init_socket", 0), ("mm_open_socket", 0), ("mm_start_vision", 1102)]
    assert marks == [None, 1]  # the embedded copy, not the packaged one, was loaded


def test_call_event_shape_follows_trace_format():
    with ScriptedPeer(["102,1100,1,1,0,412.5,-80.0,95.0,180.0,0.0,90.0,2,0"]) as peer:
        trace = MemoryTrace()
        ArcsRuntime(peer.address, trace=trace, clock=SimulatedClock()).run(
            'require("mm_arcs")\nmm_init_socket("h", 1, 0.2)\nmm_open_socket()\nmm_get_vis_data(1)\nmm_get_pos(1)')
    event = trace.events("call")[-1]
    assert event == {"conn": 1, "kind": "call", "name": "mm_get_pos", "args": [1],
                     "result": [[412.5, -80.0, 95.0, 180.0, 0.0, 90.0], 0, 2], "g_mm_status": 1100, "error": None}
    order = [r.kind if r.kind != "frame" else r.direction for r in trace.records]
    # init call; the connection opens inside mm_open_socket, whose event follows when it returns;
    # then the fetch's request and response, and each call's event when that call returns.
    assert order == ["event", "connection", "event", "request", "response", "event", "event", "connection"]


def test_record_wire_false_leaves_frames_to_the_server():
    with ScriptedPeer(["101,1102"]) as peer:
        trace = MemoryTrace()
        ArcsRuntime(peer.address, trace=trace, clock=SimulatedClock(), record_wire=False).run(
            'require("mm_arcs")\nmm_init_socket("h", 1, 0.2)\nmm_open_socket()\nmm_start_vision(1, 0, 0)')
    assert trace.frames() == [] and trace.events("call")[-1]["g_mm_status"] == 1102


# -- controller variants ---------------------------------------------------------------------------------
def test_every_reading_of_every_open_point_occurs_in_some_preset():
    from arcsmm.conformance.arcs.variants import PRESETS, ControllerVariant, readings
    for axis, values in readings().items():
        assert {getattr(v, axis) for v in PRESETS.values()} == set(values), axis
    # The default is the strictest reading of arcs-api.md §3.
    assert PRESETS["strict"] == ControllerVariant("strict")
    strict = PRESETS["strict"]
    assert (strict.returns, strict.open_failure, strict.empty_read, strict.has_connected, strict.move_failure) == \
        ("nil", "silent", "keep", "absent", "silent")


def test_controller_variants_are_named_presets_all_or_a_preset_with_readings_changed():
    from arcsmm.conformance.arcs.variants import PRESETS, UnknownVariant, resolve
    assert [v.name for v in resolve("all")] == list(PRESETS)
    assert resolve(None) == [PRESETS["strict"]]
    (custom,) = resolve("codes:empty_read=keep,has_connected=absent")
    assert (custom.returns, custom.empty_read, custom.has_connected) == ("code", "keep", "absent")
    for bad, words in (("bogus", "strict, codes, raising, all"), ("strict:colour=red", "AXIS=VALUE"),
                       ("strict:empty_read=maybe", "keep, clear")):
        with pytest.raises(UnknownVariant, match=words):
            resolve(bad)


@pytest.mark.parametrize("variant, first, expect", [
    # nil returns, the suffix dropped, the stale text kept, no socketHasConnected
    ("strict", "101,1102", (None, None, "old", None)),
    # 0 / -1 returns, the suffix kept, cleared, tracks the peer
    ("codes", "101,1102\r", (0, 0, "", True)),
])
def test_socket_readings_of_a_variant(variant, first, expect):
    with ScriptedPeer(["101,1102"]) as peer:
        outcome, _, rt = run('OPEN = socketOpen("h", 1, "s")\nSENT = socketSendString("101\\r", "s")\n'
                             'while getString("v", "") == "" do socketReadString("v", "s", "", "\\r", false) '
                             'sched.sleep(0.01) end\n'
                             'FIRST = getString("v", "")\nsetString("v", "old")\n'
                             'socketReadString("v", "s", "", "\\r", false)\nAFTER = getString("v", "?")\n'
                             'HAS = socketHasConnected and socketHasConnected("s")', controller=variant,
                             target=peer.address)
    assert outcome.status == "completed", outcome.message
    assert rt.lua_eval("FIRST") == first
    opened, sent, after, has = expect
    assert (rt.lua_eval("OPEN"), rt.lua_eval("SENT"), rt.lua_eval("AFTER"), rt.lua_eval("HAS")) == \
        (opened, sent, after, has)


@pytest.mark.parametrize("suffix_read, expected", [
    # socket.h's example: the suffix is dropped, and nothing is stored until it has arrived.
    ("dropped", ["a", "b", "", "partial"]),
    ("kept", ["a\r", "b\r", "", "partial"]),
    ("partial", ["a\r", "b\r", "partial", ""]),
])
def test_a_read_with_a_suffix_takes_one_message_and_leaves_the_rest(suffix_read, expected):
    with ScriptedPeer([ScriptedReply("a\rb\rpartial", raw=True)]) as peer:
        outcome, _, rt = run('socketOpen("h", 1, "s")\nsocketSendString("x\\r", "s")\n'
                             'while getString("v", "") == "" do socketReadString("v", "s", "", "\\r", false) '
                             'sched.sleep(0.01) end\nA = getString("v", "")\n'
                             'socketReadString("v", "s", "", "\\\\r", true)\nB = getString("v", "")\n'
                             'setString("v", "")\n'
                             'socketReadString("v", "s", "", "\\r", false)\nC = getString("v", "")\n'
                             'socketReadAllString("w", "s")\nD = getString("w", "")', target=peer.address,
                             controller=f"strict:suffix_read={suffix_read}")
    assert outcome.status == "completed", outcome.message
    # interpret_escape turns the written-out \r of B's suffix into the character; without a \r the
    # partial message is stored or left for socketReadAllString, as the reading has it.
    assert [rt.lua_eval(n) for n in "ABCD"] == expected


def test_a_socket_name_an_earlier_program_left_open_does_not_connect_anew():
    """arcs-api.md §3.8: under stale_socket "open" (the strict default) the second program's
    socketOpen of the name does nothing and the name leads nowhere until it is closed; under
    "reusable" it connects."""
    first = 'socketOpen("h", 1, "s")\n'          # and the program ends without closing it
    second = ('socketOpen("h", 1, "s")\nsocketSendString("101\\r", "s")\n'
              'for i = 1, 50 do socketReadString("v", "s", "", "", false)\n'
              '  if getString("v", "") ~= "" then break end sched.sleep(0.01) end\n'
              'GOT = getString("v", "")\n')
    closing = 'socketClose("s")\n' + second
    for variant, program, got, opens in (("strict", second, "", 0), ("strict", closing, "101,1102\r", 1),
                                         ("codes", second, "101,1102\r", 1)):
        with ScriptedPeer(["101,1102"]) as peer:
            rt = ArcsRuntime(peer.address, clock=SimulatedClock(), controller=variant)
            assert rt.run(PROLOGUE + first).status == "completed"
            outcome = rt.run(PROLOGUE + program)
        assert outcome.status == "completed", outcome.message
        assert rt.lua_eval("GOT") == got and sum(o.ok for o in outcome.socket_opens) == opens, (variant, program)


def test_slow_calls_take_controller_time():
    """call_time "slow": socket and named-variable calls take SLOW_CALL_S of the controller's clock."""
    from arcsmm.conformance.arcs.variants import SLOW_CALL_S
    program = 'T0 = getControlSystemTime()\nfor i = 1, 10 do getString("v", "") end\nT1 = getControlSystemTime()'
    for variant, expected in (("strict", 0), ("strict:call_time=slow", round(10 * SLOW_CALL_S * 1e9))):
        _, _, rt = run(program, controller=variant)
        assert rt.lua_eval("T1") - rt.lua_eval("T0") == expected


@pytest.mark.parametrize("program, hint", [
    ("textmsg('hi')", "ARCS functions live in the robot environment: begin the program with local _ENV = "
                      "require('aubo').sched.select_robot(1)"),
    ("local _ENV = require('aubo').sched.select_robot(1)\nsleep(1)", "sleep is sched.sleep"),
    # In the robot environment already: the name is absent on this controller, not misplaced.
    ("local _ENV = require('aubo').sched.select_robot(1)\nsocketHasConnected('x')",
     "socketHasConnected is absent on this controller (strict: has_connected=absent"),
])
def test_a_call_of_an_arcs_name_in_the_wrong_place_says_where_it_is(program, hint):
    outcome, _, _ = run(program, prologue=False)
    assert outcome.status == "error" and hint in outcome.message.splitlines()[0]


# -- the program's own numbers and bytes, at their extremes ------------------------------------------
@pytest.mark.parametrize("program", ["sched.sleep(2e10)", "sched.sleep(math.huge)",
                                     "for i = 1, 100 do sched.sleep(1e8) end"])
def test_no_sleep_takes_the_clock_past_what_a_trace_can_record(program):
    with pytest.raises(BudgetExceeded, match="simulated-time limit reached") as info:
        run(program)
    assert info.value.kind == "sim_time"


@pytest.mark.parametrize("call", ["moveJoint({0.1, 0, 0, 0, 0, 0}, 1, 1, 0, 1e308)",
                                  "moveLine({0.5, 0, 0.4, math.pi, 0, 0}, 1, 1e-320, 0, 0)"])
def test_a_move_that_would_never_end_is_refused(call):
    outcome, trace, _ = run(call, controller="raising")
    assert outcome.status == "error" and "the move would take " in outcome.message
    assert trace.events("motion") == []


def test_an_infinity_is_no_integer_argument():
    outcome, _, _ = run("setStandardDigitalOutput(math.huge, true)")
    assert outcome.status == "error"
    assert "setStandardDigitalOutput: argument 1 (index) must be an integer, got number" in outcome.message


def test_bytes_that_are_not_utf8_pass_through_as_bytes():
    outcome, trace, rt = run("textmsg('caf\\xe9')\nsetString('k', 'caf\\xe9')\nV = getString('k', '')\n"
                             "N, B = #V, V:byte(4)")
    assert outcome.status == "completed", outcome.message
    assert (rt.lua_eval("N"), rt.lua_eval("B")) == (4, 0xE9)
    assert [e["args"][0] for e in trace.events("log")] == ["caf\\xe9"]     # shown, as a finding shows a byte


@pytest.mark.parametrize("raised", ["{code = 1}", "setmetatable({}, {__tostring = function() return 'x' end})"])
def test_an_error_value_that_is_no_string_still_says_what_stopped_the_program(raised):
    outcome, _, _ = run(f"error({raised})")
    assert outcome.status == "error" and outcome.message == "the program raised an error whose value is not a string"


def test_a_log_line_is_clipped_so_every_trace_stays_readable():
    from arcsmm.conformance.arcs.runtime import MAX_LOG_CHARS
    outcome, trace, _ = run(f"textmsg(string.rep('A', {MAX_LOG_CHARS + 5}))\ntextmsg(string.rep('B', {MAX_LOG_CHARS}))")
    assert outcome.status == "completed", outcome.message
    first, second = (e["args"][0] for e in trace.events("log"))
    assert first == "A" * MAX_LOG_CHARS + "... (5 more characters)" and second == "B" * MAX_LOG_CHARS
