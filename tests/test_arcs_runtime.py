"""The simulated ARCS runtime: budgets, halt, clock, motion and state, IO, logging, loading."""
from __future__ import annotations

import math
import time

import pytest

from arcsmm.conformance.clock import SimulatedClock, WallClock
from arcsmm.generator.arcs_api import embedded_library, library_source, load_api
from arcsmm.generator.arcs_kinematics import ToyArm, compose, invert, matrix_to_rpy, rpy_to_matrix
from arcsmm.generator.arcs_runtime import ArcsRuntime, BudgetExceeded, Budgets, ProgramError, to_python
from arcsmm.generator.arcs_trace import MemoryTrace

from .scripted_peer import ScriptedPeer


def run(program: str, **kw):
    trace = MemoryTrace()
    rt = ArcsRuntime(trace=trace, clock=kw.pop("clock", SimulatedClock()), **kw)
    return rt.run(program), trace, rt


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
        run("while true do sleep(1) end", budgets=Budgets(max_sim_seconds=30))
    assert info.value.kind == "sim_time"


def test_wall_time_budget():
    with pytest.raises(BudgetExceeded) as info:
        run("while true do end", budgets=Budgets(max_instructions=None, max_wall_seconds=0.2))
    assert info.value.kind == "wall_time"


def test_program_within_budget_completes_and_counts_instructions():
    outcome, _, _ = run("local s = 0 for i = 1, 10000 do s = s + i end", budgets=Budgets(max_instructions=10**6))
    assert outcome.status == "completed" and outcome.instructions > 0


# -- halt, errors, stop --------------------------------------------------------------------------------
def test_halt_is_an_outcome_and_nothing_after_it_runs():
    outcome, trace, _ = run("textmsg('before')\nhalt()\ntextmsg('after')")
    assert outcome.status == "halted" and outcome.halted
    assert [(e["kind"], e["args"]) for e in trace.events()] == [("log", ["before"]), ("halt", [])]


def test_halt_cannot_be_swallowed_by_pcall():
    outcome, trace, _ = run("pcall(halt)\nfor i = 1, 10 do textmsg('still here') end")
    assert outcome.status == "halted"
    assert [e["kind"] for e in trace.events()].count("log") <= 1


def test_syntax_error_is_program_error():
    with pytest.raises(ProgramError):
        run("this is not lua")


def test_runtime_error_is_error_outcome():
    outcome, _, _ = run("local x = nil\nx.y = 1")
    assert outcome.status == "error" and "program.lua:2" in outcome.message


def test_stop_when_ends_the_run():
    outcome, trace, _ = run("for i = 1, 100 do textmsg(i) end", stop_when=lambda e: e["args"] == ["3"])
    assert outcome.status == "stopped"
    assert [e["args"][0] for e in trace.events("log")] == ["1", "2", "3"]


def test_host_access_is_removed():
    outcome, _, _ = run("assert(io == nil and os.execute == nil and python == nil and loadfile == nil)")
    assert outcome.status == "completed"


# -- clock -------------------------------------------------------------------------------------------------
def test_sleep_advances_the_simulated_clock_and_event_times_come_from_it():
    clock = SimulatedClock()
    t0 = clock.now_ns()
    outcome, trace, _ = run("textmsg('a')\nsleep(1.5)\ntextmsg('b')", clock=clock)
    times = [r.log_time_ns - t0 for r in trace.records]
    assert times == [0, 1_500_000_000]
    assert outcome.sim_seconds == pytest.approx(1.5)


def test_wall_clock_really_sleeps():
    started = time.monotonic()
    outcome, _, _ = run("sleep(0.1)", clock=WallClock())
    assert time.monotonic() - started >= 0.1 and outcome.status == "completed"


def test_motion_duration_advances_the_clock():
    outcome, _, _ = run("moveJoint({1, 0, 0, math.pi, 0, 0}, 1, 0.5, 0, 0)\n"
                        "moveJoint({1, 0, 0, math.pi, 0, 0}, 1, 1, 0, 3)")
    assert outcome.sim_seconds == pytest.approx(2.0 + 3.0)


# -- motion and state ------------------------------------------------------------------------------------
def test_move_line_sets_tcp_pose_and_consistent_joints():
    program = """
    setTcpOffset({0, 0, 0.1, 0, 0, 0})
    local target = {0.5, -0.1, 0.3, math.pi, 0.2, 1.0}
    assert(moveLine(target, 1.2, 0.25, 0, 0) == 0)
    waitForMotionComplete()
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


def test_move_line_out_of_reach_returns_error_and_keeps_state():
    outcome, trace, rt = run("R = moveLine({9, 0, 0.4, math.pi, 0, 0}, 1, 1, 0, 0)\nQ = getJointPositions()")
    assert rt.lua_eval("R") == -1
    assert to_python(rt.lua_eval("Q")) == pytest.approx(list(ToyArm().home))


def test_move_circle_ends_at_end_pose():
    outcome, _, rt = run("moveCircle({0.45, 0.05, 0.4, math.pi, 0, 0}, {0.5, 0, 0.4, math.pi, 0, 0}, 1, 0.1, 0, 0)\n"
                         "P = getTcpPose()")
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
    outcome = rt.run("setStandardDigitalOutput(1, true)\nsetToolDigitalOutput(0, false)\n"
                     "A = getStandardDigitalOutput(1)\nB = getStandardDigitalInput(2)\nC = getStandardDigitalInput(3)")
    assert [(e["name"], e["args"]) for e in trace.events("io")] == [
        ("setStandardDigitalOutput", [1, True]), ("setToolDigitalOutput", [0, False])]
    assert (rt.lua_eval("A"), rt.lua_eval("B"), rt.lua_eval("C")) == (True, True, False)
    assert outcome.status == "completed"


def test_textmsg_and_popup_are_log_events():
    _, trace, _ = run("textmsg('pose', 1, 2.5)\npopup('check gripper')")
    assert [(e["name"], e["args"]) for e in trace.events("log")] == [
        ("textmsg", ["pose 1 2.5"]), ("popup", ["check gripper"])]


# -- loading the library and events ---------------------------------------------------------------------
def test_every_arcs_function_in_arcs_api_json_is_provided():
    api = load_api()
    checks = " and ".join(f"type({name}) == 'function'" for name in api.arcs_functions)
    outcome, _, rt = run(f"OK = {checks}")
    assert rt.lua_eval("OK") is True
    assert "socketReadString" in api.luacheck_read_globals() and "g_mm_status" in api.luacheck_globals()


def test_embedded_library_copy_produces_the_same_call_events():
    with ScriptedPeer(["101,1102"] * 2) as peer:
        events, marks = [], []
        for program in ('require("mm_arcs")\n', embedded_library("MARK = 1\n" + library_source())):
            program += 'initSocket("1.2.3.4", 50000, 0.2)\nopenSkt()\nstartVis(1, 0, 0)\n'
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
