"""mm_arcs.lua: the exact request bytes of every command-sending function, its status and result."""
from __future__ import annotations

import math

import pytest

from arcsmm.conformance.protocol.numbers import format_float as ff
from ..support.mm_harness import run_mm
from ..support.scripted_peer import ScriptedPeer

ZEROS6 = ",".join(["0.0"] * 6)
JOINTS = [0.1, -0.2, 0.3, 3.0, 0.5, -1.0]  # rad; the toy arm keeps these RPY as they are
DOLIST = ",".join(["1", "3", "5", "6"] + ["-1"] * 60)


def joints_deg() -> str:
    return ",".join(ff(math.degrees(q)) for q in JOINTS)


def flange_mm_deg() -> str:
    pos = [(0.4 + 0.2 * JOINTS[0]) * 1000, (0.0 + 0.2 * JOINTS[1]) * 1000, (0.4 + 0.2 * JOINTS[2]) * 1000]
    return ",".join([ff(v) for v in pos] + [ff(math.degrees(a)) for a in JOINTS[3:]])


# (Lua call, reply, expected request, expected g_mm_status, expected result list)
CASES = [
    ("mm_start_vision(1, 0, 0)", "101,1102", f"101,1,0,0,{ZEROS6}", 1102, []),
    ("mm_start_vision(2, 5, 1)", "101,1102", None, 1102, []),  # filled in below: joints + flange
    ("mm_start_vision(3, 0, 2)", "101,1102", None, 1102, []),
    ("mm_start_vision(1, 0, 3, {10, 20.5, -30, 0, 90, 0})", "101,1102", "101,1,0,3,10.0,20.5,-30.0,0.0,90.0,0.0",
     1102, []),
    ("startVis(1, 0, 0)", "101,1102", f"101,1,0,0,{ZEROS6}", 1102, []),
    ("mm_set_model(1, 2)", "103,1107", "103,1,2", 1107, []),
    ("mm_set_boxsize(1, 300, 200.5, 100)", "501,1108", "501,1,300.0,200.5,100.0", 1108, []),
    ("mm_start_viz(0)", "201,2103", f"201,0,{ZEROS6}", 2103, []),
    ("mm_start_viz(1)", "201,2103", None, 2103, []),
    ("mm_start_viz(2, {1, 2, 3, 4, 5, 6.25})", "201,2103", "201,2,1.0,2.0,3.0,4.0,5.0,6.25", 2103, []),
    ("mm_stop_viz()", "202,2104", "202", 2104, []),
    ("mm_set_branch(1, 2)", "203,2105", "203,1,2", 2105, []),
    ("mm_set_index(3, 4)", "204,2106", "204,3,4", 2106, []),
    ("mm_set_property(6)", "208,2108", "208,6", 2108, []),
    ("mm_get_property(5)", "207,2109,12.5", "207,5", 2109, [12.5]),
    ("mm_get_dolist(1, 3)", f"106,1106,{DOLIST}", "106,1,3", 1106, None),
    ("mm_get_dolist(0, 4)", f"206,2102,{DOLIST}", "206,4", 2102, None),
    ("mm_get_vis_data(7)", "102,1100,1,0,0", "102,7", 1100, [0]),
    ("mm_get_vis_path(7, 2)", "105,1103,1,0,0", "105,7,2", 1103, [0, 0]),
    ("mm_get_viz_data(1)", "205,2100,1,0,0", "205,1", 2100, [0, 0]),
    ("mm_get_dy_data(4)", "110,1100,1,0,1.0,2.0,3.0,4.0,5.0,6.0,2", "110,4", 1100, [1]),
    ("mm_get_plan_data(4, 1)", "111,1103,1,0,1.0,2.0,3.0,4.0,5.0,6.0,1,0,50", "111,4,1", 1103, [1, 0]),
    ("mm_get_plan_data(0, 3)", "210,2100,1,0,1.0,2.0,3.0,4.0,5.0,6.0,1,0,50", "210,3", 2100, [1, 0]),
]


def _expected(call: str, expected: str | None) -> str:
    if expected is not None:
        return expected
    if call.startswith("mm_start_vision(2"):
        return f"101,2,5,1,{joints_deg()},{flange_mm_deg()}"
    if call.startswith("mm_start_vision(3"):
        return f"101,3,0,2,{flange_mm_deg()}"
    if call.startswith("mm_start_viz(1"):
        return f"201,1,{joints_deg()},{flange_mm_deg()}"
    raise AssertionError(call)


@pytest.mark.parametrize("call,reply,expected,status,result", CASES, ids=[c[0] for c in CASES])
def test_request_bytes_status_and_result(call, reply, expected, status, result):
    with ScriptedPeer([reply]) as peer:
        run = run_mm(peer, f"R = table.pack({call})", initial_joints=JOINTS)
    assert run.requests == [_expected(call, expected)]
    sent = run.trace.frames("request")
    assert sent == [(_expected(call, expected) + "\r").encode()]
    event = run.last_call()
    assert event["g_mm_status"] == status
    assert event["error"] is None
    assert event["conn"] == 1
    if result is not None:
        assert event["result"] == result


def test_dolist_returns_64_integers():
    with ScriptedPeer([f"106,1106,{DOLIST}"]) as peer:
        run = run_mm(peer, "R = mm_get_dolist(1, 3)")
    values = run.value("R")
    assert len(values) == 64 and values[:5] == [1, 3, 5, 6, -1]
    assert all(isinstance(v, int) for v in values)


@pytest.mark.parametrize("profile,call,expected", [
    ("2.0", "mm_get_dolist(1, 3)", "106,1"),
    ("1.8", "mm_get_dolist(0, 3)", "206"),
    ("2.1", "mm_get_dolist(0, 3)", "206,3"),
])
def test_dolist_request_depends_on_profile(profile, call, expected):
    reply = ("106,1106," if expected.startswith("106") else "206,2102,") + DOLIST
    with ScriptedPeer([reply]) as peer:
        run = run_mm(peer, call, profile=profile)
    assert run.requests == [expected]


def test_profile_from_global_mm_profile_when_init_has_none():
    with ScriptedPeer([f"106,1106,{DOLIST}"]) as peer:
        # The plain globals: the program's own robot environment may be a table the library never sees.
        run = run_mm(peer, "_G.MM_PROFILE = '1.8'\nmm_get_dolist(1, 3)")
    assert run.requests == ["106,1"]


def test_current_pose_is_read_from_state_before_the_request_is_sent():
    with ScriptedPeer(["101,1102"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 1)", initial_joints=JOINTS)
    kinds = [(r.kind, (r.program_event or {}).get("name")) for r in run.trace.records
             if r.kind in ("frame", "event") and (r.kind == "event" or r.direction == "request")]
    names = [n for _, n in kinds]
    assert names.index("getJointPositions") < names.index(None) and names.index("getToolPose") < names.index(None)
    state = {e["name"]: e["result"] for e in run.outcome.events if e["kind"] == "state"}
    assert state["getJointPositions"] == pytest.approx(JOINTS)


def test_notify_returns_message_and_leaves_status():
    with ScriptedPeer(["101,1102", "601,1001"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 0)\nR = mm_get_notify()")
    assert run.requests[-1] == "601"
    event = run.last_call("mm_get_notify")
    assert event["result"] == [1001] and event["g_mm_status"] == 1102


def test_auto_calib_loops_until_finished_and_moves_to_each_point():
    point = "500.0,10.0,300.0,180.0,0.0,90.0,10.0,20.0,30.0,40.0,50.0,60.0"
    with ScriptedPeer([f"701,7101,0,{point}", f"701,7101,0,{point}", f"701,7101,1,{point}"]) as peer:
        run = run_mm(peer, "mm_auto_calib(2, 0.5)")
    assert [r.split(",")[:2] for r in run.requests] == [["701", "0"], ["701", "1"], ["701", "1"]]
    assert all(len(r.split(",")) == 14 for r in run.requests)
    moves = [e for e in run.outcome.events if e["kind"] == "motion"]
    assert [m["name"] for m in moves] == ["moveJoint", "moveJoint"]
    assert moves[0]["args"][0] == pytest.approx([math.radians(v) for v in (10, 20, 30, 40, 50, 60)])
    # After the move the robot reports the calibration point's joints back (deg, 6 decimals).
    assert run.requests[1].split(",")[8:14] == ["10.0", "20.0", "30.0", "40.0", "50.0", "60.0"]
    assert run.last_call("mm_auto_calib")["g_mm_status"] == 7101


@pytest.mark.parametrize("call,reply,status", [
    ("mm_start_vision(42, 0, 0)", "101,1011", 1011),
    ("mm_set_model(1, 99)", "103,1012", 1012),
    ("mm_set_boxsize(1, 0, 1, 1)", "501,1022", 1022),
    ("mm_start_viz(7)", "201,2012", 2012),
    ("mm_stop_viz()", "202,2017", 2017),
    ("mm_set_branch(9, 1)", "203,2024", 2024),
    ("mm_set_index(9, 1)", "204,2026", 2026),
    ("mm_set_property(77)", "208,3008", 3008),
    ("mm_get_property(77)", "207,3008", 3008),
    ("mm_get_dolist(1, 1)", "106,1008", 1008),
    ("mm_get_dolist(0, 1)", "206,2011", 2011),
    ("mm_auto_calib(1, 0)", "701,7004", 7004),
])
def test_error_status_is_stored_and_nothing_is_returned(call, reply, status):
    with ScriptedPeer([reply]) as peer:
        run = run_mm(peer, f"R = table.pack({call})")
    event = run.last_call()
    assert (event["g_mm_status"], event["error"]) == (status, None)
    assert event["result"] in ([], [None])


def test_auto_calib_linear_moves_put_the_flange_at_the_point_whatever_the_tcp_offset():
    # 701's pose is the flange: with a 150 mm tool the TCP must go 150 mm further along the tool axis.
    flange = [450.0, 20.0, 380.0, 180.0, 0.0, 90.0]
    point = ",".join(str(v) for v in flange) + ",0.0,0.0,0.0,0.0,0.0,0.0"
    with ScriptedPeer([f"701,7101,0,{point}", f"701,7101,1,{point}"]) as peer:
        run = run_mm(peer, "setTcpOffset({0, 0.02, 0.15, 0, 0, 0.3})\nmm_auto_calib(1, 0.1)")
    assert run.outcome.status == "completed", run.outcome.message
    reported = [float(v) for v in run.requests[1].split(",")[2:8]]
    assert run.requests[1].split(",")[1] == "1"                       # reached
    assert reported[:3] == pytest.approx(flange[:3], abs=1e-3)
    assert [math.cos(math.radians(a - b)) for a, b in zip(reported[3:], flange[3:])] == pytest.approx([1, 1, 1])
    assert run.runtime.robot.tcp_offset == pytest.approx([0, 0.02, 0.15, 0, 0, 0.3])   # the tool is left alone


def test_a_plan_speed_is_a_number_and_a_tool_id_an_integer():
    with ScriptedPeer(["111,1103,1,0,1.0,2.0,3.0,4.0,5.0,6.0,2,3,12.5"]) as peer:
        run = run_mm(peer, "mm_get_plan_data(1, 2)\nP, MOVE, TOOL, SPEED = mm_get_plan_pos(1)")
    assert (run.value("MOVE"), run.value("TOOL"), run.value("SPEED")) == (2, 3, 12.5)
    assert run.runtime.lua_eval("math.type(TOOL)") == "integer"


def test_profile_1_6_sends_the_six_current_joints_only_for_pose_type_1():
    with ScriptedPeer(["101,1102"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 1)", profile="1.6", initial_joints=JOINTS)
    fields = run.requests[0].split(",")
    assert fields[:4] == ["101", "1", "0", "1"] and len(fields) == 4 + 6
    assert [float(v) for v in fields[4:]] == pytest.approx([math.degrees(q) for q in JOINTS], abs=1e-5)


@pytest.mark.parametrize("option", ["none", "None", "NONE"])
def test_the_option_none_in_any_spelling_does_nothing(option):
    with ScriptedPeer([]) as peer:
        run = run_mm(peer, f'mm_get_data("{option}")\nmm_additional_function("{option}", 1)')
    assert run.requests == [] and [c["g_mm_status"] for c in run.calls()[2:]] == [0, 0]
