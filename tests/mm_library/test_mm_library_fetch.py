"""mm_arcs.lua: fetch loops, the store, 1-based indexes, dispatchers and status paths."""
from __future__ import annotations

import pytest

from arcsmm.conformance.arcs.runtime import ArcsRuntime, to_python

from ..support.mm_harness import run_mm
from ..support.scripted_peer import ScriptedPeer


def point(i: int) -> list[str]:
    """Vision point i as wire fields: x,y,z,a,b,c,label,toolId."""
    return [f"{i}.5", f"-{i}.25", "100.0", "180.0", "0.0", f"{i % 90}.0", str(i % 7), str(i % 3)]


def batch_reply(cmd: int, code: int, all_sent: int, ids: range, vm: int = 0) -> str:
    fields = [str(cmd), str(code), str(all_sent), str(len(ids)), str(vm)]
    for i in ids:
        fields += point(i)
    return ",".join(fields)


def test_102_batches_45_points_as_20_20_5():
    replies = [batch_reply(102, 1100, 0, range(1, 21)), batch_reply(102, 1100, 0, range(21, 41)),
               batch_reply(102, 1100, 1, range(41, 46))]
    body = """
    N = mm_get_vis_data(1)
    P = {}
    for i = 1, N do
      local pose, tool_id, label = mm_get_pos(i)
      P[i] = {pose, tool_id, label}
    end
    """
    with ScriptedPeer(replies) as peer:
        run = run_mm(peer, body)
    assert run.requests == ["102,1"] * 3
    assert run.value("N") == 45
    got = run.value("P")
    assert len(got) == 45
    for i, (pose, tool_id, label) in enumerate(got, start=1):
        assert pose == [i + 0.5, -(i + 0.25), 100.0, 180.0, 0.0, float(i % 90)]
        assert (tool_id, label) == (i % 3, i % 7)
    fetch = run.calls("mm_get_vis_data")[0]
    assert fetch["result"] == [45] and fetch["g_mm_status"] == 1100
    first = run.calls("mm_get_pos")[0]
    assert first["result"] == [[1.5, -1.25, 100.0, 180.0, 0.0, 1.0], 1, 1]


@pytest.mark.parametrize("index", [0, 4, -1, 1.5])
def test_index_outside_1_to_pose_num_is_nil_and_3098(index):
    with ScriptedPeer([batch_reply(102, 1100, 1, range(1, 4))]) as peer:
        run = run_mm(peer, f"mm_get_vis_data(1)\nR = table.pack(mm_get_pos({index}))")
    event = run.last_call("mm_get_pos")
    assert event["result"] == [None] and event["g_mm_status"] == 3098
    assert run.value("R") == {"n": 1}


def test_point_may_be_read_again_and_copy_is_independent():
    body = """
    mm_get_vis_data(1)
    local a = mm_get_pos(2); a[1] = 999
    B = mm_get_pos(2)
    """
    with ScriptedPeer([batch_reply(102, 1100, 1, range(1, 4))]) as peer:
        run = run_mm(peer, body)
    assert run.value("B")[0] == 2.5
    assert run.last_call("mm_get_pos")["g_mm_status"] == 1100  # reading leaves the status alone


@pytest.mark.parametrize("cmd,code,call", [
    (102, 1020, "mm_get_vis_data(1)"), (102, 1002, "mm_get_vis_data(1)"), (105, 1016, "mm_get_vis_path(1, 1)"),
    (110, 1002, "mm_get_dy_data(1)"), (111, 1020, "mm_get_plan_data(1, 2)"), (205, 2022, "mm_get_viz_data(2)"),
    (210, 2022, "mm_get_plan_data(0, 4)"),
])
def test_error_status_sets_g_mm_status_and_count_0(cmd, code, call):
    with ScriptedPeer([batch_reply(102, 1100, 1, range(1, 3)), f"{cmd},{code}"]) as peer:
        run = run_mm(peer, f"mm_get_vis_data(1)\nmm_get_data('{call.split('(')[0]}', {call.split('(')[1][:-1]})\n"
                           "R = table.pack(mm_get_pos(1))")
    fetch = run.last_call("mm_get_data")
    assert fetch["g_mm_status"] == code and fetch["result"][0] == 0 and fetch["error"] is None
    # The store was emptied: the points of the earlier fetch are gone.
    assert run.last_call("mm_get_pos")["g_mm_status"] == 3098


def test_error_in_a_later_batch_empties_the_store():
    replies = [batch_reply(102, 1100, 0, range(1, 21)), "102,1015"]
    with ScriptedPeer(replies) as peer:
        run = run_mm(peer, "N = mm_get_vis_data(1)\nR = table.pack(mm_get_pos(1))")
    assert run.value("N") == 0
    assert run.last_call("mm_get_pos")["g_mm_status"] == 3098


def test_fetch_reply_cap_50_is_a_communication_failure():
    with ScriptedPeer(lambda req: batch_reply(102, 1100, 0, range(1, 2))) as peer:
        run = run_mm(peer, "N = mm_get_vis_data(1)")
    assert len(run.requests) == 50
    event = run.last_call("mm_get_vis_data")
    assert event["g_mm_status"] == 3099 and event["result"] == [0] and event["error"] == "parse"


def test_fetch_ending_on_the_50th_reply_succeeds():
    replies = [batch_reply(102, 1100, 0, range(i, i + 1)) for i in range(1, 50)]
    replies.append(batch_reply(102, 1100, 1, range(50, 51)))
    with ScriptedPeer(replies) as peer:
        run = run_mm(peer, "N = mm_get_vis_data(1)")
    assert run.value("N") == 50 and run.last_call()["g_mm_status"] == 1100


def test_105_vision_move_index_counts_over_the_whole_path():
    replies = [batch_reply(105, 1103, 0, range(1, 21), vm=0), batch_reply(105, 1103, 1, range(21, 26), vm=3)]
    with ScriptedPeer(replies) as peer:
        run = run_mm(peer, "N, V = mm_get_vis_path(1, 2)")
    assert run.requests == ["105,1,2", "105,1,2"]
    assert (run.value("N"), run.value("V")) == (25, 23)
    with ScriptedPeer([batch_reply(205, 2100, 0, range(1, 21), vm=22), batch_reply(205, 2100, 1, range(21, 26), vm=2)]) as peer:
        run = run_mm(peer, "N, V = getData('mm_get_viz_data', 1)")
    assert (run.value("N"), run.value("V")) == (25, 22)
    assert run.last_call()["name"] == "mm_get_data" and run.last_call()["result"] == [25, 22]


def test_speed_is_the_8th_value_in_profile_2_0():
    body = "mm_get_vis_path(1, 1)\nR = table.pack(mm_get_plan_jps(1))\nT = table.pack(mm_get_jps(1))"
    with ScriptedPeer([batch_reply(105, 1103, 1, range(2, 3))]) as peer:
        run = run_mm(peer, body, profile="2.0")
    r = run.last_call("mm_get_plan_jps")["result"]
    assert r[2] == -1 and r[3] == 2  # tool ID unknown before 2.1; point(2)'s 8th is 2 → speed
    assert run.last_call("mm_get_jps")["result"][1:] == [-1, 2]


def test_110_custom_data_one_point_per_reply():
    replies = ["110,1100,0,3,1.0,2.0,3.0,4.0,5.0,6.0,7,0,0,1", "110,1100,1,2,10.0,20.0,30.0,0.0,0.0,0.0,0,1,1"]
    with ScriptedPeer(replies) as peer:
        run = run_mm(peer, "N = getData('mm_get_dy_data', 2)\nA = {mm_get_dypos(1)}\nB = {getPosejps('mm_get_dypos', 2)}")
    assert run.requests == ["110,2", "110,2"]
    assert run.value("N") == 2
    assert run.value("A") == [[1.0, 2.0, 3.0, 4.0, 5.0, 6.0], 7, [0, 0, 1]]
    assert run.value("B") == [[10.0, 20.0, 30.0, 0.0, 0.0, 0.0], 0, [1, 1]]


PLAN21 = ",".join(["1", "2"] + ["0"] * 8 + ["5", "1", "2", "10.5", "-3.0", "0.0", "0", "1", "300.0", "200.0", "100.0"])


def test_111_vision_move_waypoint_carries_plan_and_custom_data():
    replies = ["111,1103,0,0,1.0,2.0,3.0,4.0,5.0,6.0,1,0,50",
               f"111,1103,0,1,7.0,8.0,9.0,10.0,11.0,12.0,2,1,40,{PLAN21},2,9,8",
               f"111,1103,1,1,7.0,8.0,9.0,10.0,11.0,12.0,2,1,40,{PLAN21}"]  # ends after plan: N = 0
    body = "N, V = mm_get_plan_data(1, 2)\nA = {mm_get_plan_pos(2)}\nB = {mm_get_plan_pos(3)}\nC = {mm_get_plan_pos(1)}"
    with ScriptedPeer(replies) as peer:
        run = run_mm(peer, body)
    assert (run.value("N"), run.value("V")) == (3, 2)
    pose, move_type, tool_id, speed, custom, plan = run.value("A")
    assert pose == [7.0, 8.0, 9.0, 10.0, 11.0, 12.0] and (move_type, tool_id, speed) == (2, 1, 40)
    assert custom == [9, 8] and len(plan) == 21 and plan[:2] == [1, 2] and plan[13] == 10.5
    assert run.value("B")[4] == [] and len(run.value("B")[5]) == 21
    assert run.value("C")[4:] == [[], []]


def test_210_formats_1_2_have_custom_data_without_plan():
    replies = ["210,2100,1,1,1.0,2.0,3.0,4.0,5.0,6.0,1,-1,100,3,1,2,3"]
    with ScriptedPeer(replies) as peer:
        run = run_mm(peer, "N, V = mm_get_plan_data(0, 2)\nA = {mm_get_plan_pos(1)}")
    assert run.requests == ["210,2"]
    assert (run.value("N"), run.value("V")) == (1, 1)
    assert run.value("A")[1:] == [1, -1, 100, [1, 2, 3], []]


@pytest.mark.parametrize("reply", [
    "102,1100,1,2,0,1.0,2.0,3.0,4.0,5.0,6.0,0,0",  # says 2 points, carries 1
    "102,1100,1,1,0,1.0,2.0,3.0,4.0,5.0,6.0,0,0,9",  # one field too many
    "102,1100,2,0,0",  # all-sent must be 0 or 1
    "102,1100,1,1,0,1.0,2.0,abc,4.0,5.0,6.0,0,0",
    "102,1100,1,1,0,1e3,2.0,3.0,4.0,5.0,6.0,0,0",  # no exponents on the wire
    "102,x",
])
def test_unparseable_fetch_reply_is_3099_parse(reply):
    with ScriptedPeer([reply]) as peer:
        run = run_mm(peer, "N = mm_get_vis_data(1)")
    event = run.last_call()
    assert (event["g_mm_status"], event["error"], event["result"]) == (3099, "parse", [0])


def test_tolerant_parsing_of_spaces_plus_and_minus_zero():
    with ScriptedPeer(["102, 1100, 1, 1, 0, +1.5, -0, 180, 95.7806, .5, -0.0, 3, 1"]) as peer:
        run = run_mm(peer, "mm_get_vis_data(1)\nA = {mm_get_pos(1)}")
    assert run.value("A") == [[1.5, 0.0, 180.0, 95.7806, 0.5, 0.0], 1, 3]


def test_dispatchers_and_none_and_unknown_option():
    body = """
    mm_start_vision(1, 0, 0)
    R1 = table.pack(mm_get_data("none"))
    R2 = table.pack(getPosejps("none", 1))
    R3 = table.pack(addFunc("none"))
    R4 = table.pack(mm_get_data("mm_get_everything", 1))
    R5 = table.pack(mm_get_posjps("mm_get_pose", 1))
    R6 = table.pack(mm_additional_function("mm_set_branchh", 1, 2))
    addFunc("mm_set_branch", 1, 2)
    """
    with ScriptedPeer(["101,1102", "203,2105"]) as peer:
        run = run_mm(peer, body)
    assert run.requests == ["101,1,0,0,0.0,0.0,0.0,0.0,0.0,0.0", "203,1,2"]
    for name in ("R1", "R2", "R3"):
        assert run.value(name) == {"n": 0}
    for name in ("R4", "R5", "R6"):
        assert run.value(name) == {"n": 1}
    calls = run.calls()
    names = [c["name"] for c in calls]
    # Aliases and dispatchers are one event each, under the full dispatcher name, no inner events.
    assert names == ["mm_init_socket", "mm_open_socket", "mm_start_vision", "mm_get_data", "mm_get_posjps",
                     "mm_additional_function", "mm_get_data", "mm_get_posjps", "mm_additional_function",
                     "mm_additional_function"]
    assert [c["g_mm_status"] for c in calls[3:6]] == [1102, 1102, 1102]  # "none" leaves it
    assert [c["g_mm_status"] for c in calls[6:9]] == [3097, 3097, 3097]
    assert calls[-1]["args"] == ["mm_set_branch", 1, 2] and calls[-1]["g_mm_status"] == 2105


def test_every_full_name_and_alias_is_published():
    # The runtime wraps each global for events, so an alias is a function of its own there; what
    # matters is that every name a program may call exists after require("mm_arcs").
    from arcsmm.conformance.arcs.api import load_api

    api = load_api()
    assert len(api.mm_aliases) == 10
    names = list(api.mm_functions) + list(api.mm_aliases)
    runtime = ArcsRuntime()
    runtime.run('require("mm_arcs")\nMISSING = {}\nfor _, n in ipairs({' + ", ".join(f'"{n}"' for n in names)
                + '}) do if type(_G[n]) ~= "function" then MISSING[#MISSING + 1] = n end end')
    assert to_python(runtime.lua_eval("MISSING")) in ([], {})
