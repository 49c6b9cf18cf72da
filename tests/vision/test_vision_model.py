"""The reference vision system through ``handle_frame`` with real bytes: every command's
success path and its errors, per profile where the profiles differ."""
from __future__ import annotations

import threading

import pytest

from arcsmm.conformance.protocol import codec
from arcsmm.conformance.protocol import messages as m
from arcsmm.conformance.protocol.clock import SimulatedClock
from arcsmm.conformance.vision.scene import scene_from_document
from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.vision.system import VisionSystem, vision_move_position
from arcsmm.conformance.vision.state import CalibState, VisionState, VizState
from arcsmm.conformance.protocol.clock import WallClock

Z6 = ",".join(["0"] * 6)
Z12 = ",".join(["0"] * 12)
PROFILES = ("1.6", "1.8", "2.1", "2.2")
CERT = load_scene("certification")


def ask(vs: VisionSystem, text: str) -> str:
    out = vs.handle_frame(text.encode("ascii") + b"\r")
    assert out.endswith(b"\r") and out.count(b"\r") == 1
    return out[:-1].decode("ascii")


def parsed(vs: VisionSystem, text: str):
    req = codec.parse_request(text, vs.profile)
    return codec.parse_response(vs.handle_frame(text.encode() + b"\r"), vs.profile, req)


def block(vs: VisionSystem) -> str:
    return ",1" if vs.profile.do_list_block else ""


@pytest.fixture(params=PROFILES)
def vs(request) -> VisionSystem:
    return VisionSystem(CERT, profile=request.param, clock=SimulatedClock())


@pytest.fixture
def vs22() -> VisionSystem:
    return VisionSystem(CERT, profile="2.2", clock=SimulatedClock())


def start(vs: VisionSystem, project: int = 1, expected: int = 0) -> str:
    return ask(vs, f"101,{project},{expected},0,{Z6}")


# ------------------------------------------------------------------------------ 101
def test_101_starts_a_known_project(vs):
    assert start(vs) == "101,1102"
    assert vs.state_snapshot()["projects"][1]["state"] is VisionState.STARTED


@pytest.mark.parametrize("project", [0, 4, 99, 100])
def test_101_unknown_project_answers_1011(vs22, project):
    assert start(vs22, project) == "101,1011"


def test_101_negative_expected_count_answers_1005(vs22):
    assert start(vs22, 1, -1) == "101,1005"


def test_101_pose_type_out_of_range_answers_1026(vs):
    assert ask(vs, f"101,1,0,4,{Z6}") == "101,1026"


def test_101_pose_type_3_is_1026_in_1_6_only(vs):
    expected = "101,1026" if vs.profile.name == "1.6" else "101,1102"
    assert ask(vs, f"101,1,0,3,{Z6}") == expected


def test_101_pose_type_1_sends_six_joints_in_1_6_and_twelve_values_later(vs):
    if vs.profile.name == "1.6":
        assert ask(vs, f"101,1,0,1,{Z6}") == "101,1102"
        assert ask(vs, f"101,1,0,1,{Z12}") == "101,3002"
    else:
        assert ask(vs, f"101,1,0,1,{Z12}") == "101,1102"
        assert ask(vs, f"101,1,0,1,{Z6}") == "101,3002"


def test_101_type_0_pose_that_is_not_zeros_is_accepted(vs22):
    assert ask(vs22, "101,1,0,0,1,2,3,4,5,6") == "101,1102"


def test_101_validation_errors_leave_the_cycle_alone(vs22):
    start(vs22)
    ask(vs22, "102,1")
    assert ask(vs22, f"101,1,0,9,{Z6}") == "101,1026"
    assert ask(vs22, "102,1").startswith("102,1100,0,20,0,")     # batch 2, not batch 1 again
    assert vs22.state_snapshot()["projects"][1]["delivered"] == 40


# ------------------------------------------------------------------------------ 102
def test_102_batches_45_points_as_20_20_5(vs):
    start(vs)
    replies = [parsed(vs, "102,1") for _ in range(3)]
    assert [(r.all_sent, len(r.points)) for r in replies] == [(0, 20), (0, 20), (1, 5)]
    labels = [p.label for r in replies for p in r.points]
    assert labels == list(range(1, 46))
    assert ask(vs, "102,1") == "102,1002"


def test_102_eighth_value_is_speed_up_to_2_0_and_tool_id_from_2_1(vs):
    start(vs)
    r = parsed(vs, "102,1")
    eighth = {p.eighth for p in r.points}
    assert eighth == ({100} if vs.profile.name in ("1.6", "1.8") else {0})


def test_a_speed_is_a_number_on_the_wire_and_a_tool_id_an_integer(vs):
    # A speed is a percentage scaled by the global speed (the vendor's page): 12.5 is a speed.
    obj = {"pose": [800, 0, 120, 1, 0, 0, 0], "tool_id": 2, "speed": 12.5}
    wp = {"joints": [0] * 6, "tcp": [400, 0, 500, 180, 0, 180], "tool_id": 2, "speed": 12.5}
    scene = scene_from_document({"projects": {1: {"output": "vision_points", "results": {"objects": [obj]}},
                                              3: {"output": "path_planning", "results": {"path": [wp]}}},
                                 "viz": {"results": {"path": [wp]}}})
    model = VisionSystem(scene, vs.profile, clock=WallClock())
    speed_eighth = vs.profile.eighth == "speed"
    start(model)
    assert ask(model, "102,1").endswith(",12.5" if speed_eighth else ",2")
    start(model, 3)
    assert ask(model, "111,3,1").endswith(",1,2,12.5")          # moveType, toolId, speed
    ask(model, f"201,0,{Z6}")
    assert ask(model, "205,2").endswith(",12.5" if speed_eighth else ",2")
    ask(model, f"201,0,{Z6}")
    assert parsed(model, "210,2").speed == 12.5


def test_102_poses_are_flipped_quaternions(vs22):
    start(vs22)
    point = parsed(vs22, "102,1").points[0]
    assert point.pose[:3] == (800.0, -240.0, 120.0)
    assert point.pose[3] == 180.0 and point.pose[4] == 0.0 and point.pose[5] == pytest.approx(-45.0, abs=1e-4)


def test_102_expected_count_30_of_45_delivers_20_then_10(vs22):
    start(vs22, 1, 30)
    a, b = parsed(vs22, "102,1"), parsed(vs22, "102,1")
    assert (a.all_sent, len(a.points), b.all_sent, len(b.points)) == (0, 20, 1, 10)
    assert ask(vs22, "102,1") == "102,1002"


@pytest.mark.parametrize("expected,sizes", [(1, [1]), (20, [20]), (21, [20, 1]), (45, [20, 20, 5]), (99, [20, 20, 5])])
def test_102_expected_count_is_the_min_of_n_and_produced(vs22, expected, sizes):
    start(vs22, 1, expected)
    got = []
    while True:
        r = parsed(vs22, "102,1")
        got.append(len(r.points))
        if r.all_sent:
            break
    assert got == sizes


def test_102_never_started_answers_1020_and_empty_run_1002(vs22):
    assert ask(vs22, "102,1") == "102,1020"
    start(vs22, 2)
    assert ask(vs22, "102,2") == "102,1002"


def test_102_on_a_path_planning_project_answers_1016(vs22):
    assert ask(vs22, "102,3") == "102,1016"
    assert ask(vs22, "110,3") == "110,1016"


def test_a_new_101_discards_undelivered_results(vs22):
    start(vs22)
    ask(vs22, "102,1")
    start(vs22)
    r = parsed(vs22, "102,1")
    assert r.all_sent == 0 and r.points[0].label == 1


def test_max_per_reply_30_batches_45_as_30_15():
    vs = VisionSystem(CERT, max_per_reply=30, clock=WallClock())
    start(vs)
    assert ask(vs, "102,1").startswith("102,1100,0,30,0,")
    assert ask(vs, "102,1").startswith("102,1100,1,15,0,")


# ------------------------------------------------------------------------------ 110
def test_110_sends_one_point_per_reply_with_ports_a_then_b(vs22):
    start(vs22)
    replies = [parsed(vs22, "110,1") for _ in range(45)]
    assert [r.all_sent for r in replies] == [0] * 44 + [1]
    assert all(len(r.custom) == 7 for r in replies)
    assert replies[4].custom == (5, 0.5, 1.5, 10, 20, 30, 40)      # a (label, 0.5, 1.5) then b
    assert [r.label for r in replies] == list(range(1, 46))
    assert ask(vs22, "110,1") == "110,1002"


# ------------------------------------------------------------------------------ 103 / 501
def test_103_switches_a_configured_recipe(vs22):
    assert ask(vs22, "103,1,2") == "103,1107"
    assert vs22.state_snapshot()["projects"][1]["recipe"] == 2


@pytest.mark.parametrize("text,answer", [("103,1,3", "103,1012"), ("103,2,1", "103,1013"), ("103,3,1", "103,1013"),
                                         ("103,4,1", "103,1011")])
def test_103_errors(vs22, text, answer):
    assert ask(vs22, text) == answer


@pytest.mark.parametrize("text,answer", [("501,1,400,300,200", "501,1108"), ("501,1,400.5,300,0.1", "501,1108"),
                                         ("501,1,0,300,200", "501,1022"), ("501,1,400,-1,200", "501,1022"),
                                         ("501,2,400,300,200", "501,1021"), ("501,3,400,300,200", "501,1021"),
                                         ("501,5,400,300,200", "501,1011"), ("501,1,400,300", "501,3002")])
def test_501_sets_dimensions_only_with_a_read_object_dimensions_step(vs22, text, answer):
    assert ask(vs22, text) == answer


# ------------------------------------------------------------------------------ 105 / 106 / 111
def test_105_path_of_project_3_with_vision_move_at_3(vs22):
    start(vs22, 3)
    r = parsed(vs22, "105,3,1")
    assert (r.all_sent, r.vision_move_pos, len(r.waypoints)) == (1, 3, 5)
    assert r.waypoints[0].pose == CERT.projects[3].runs[0].path[0].joints
    start(vs22, 3)
    assert parsed(vs22, "105,3,2").waypoints[0].pose == CERT.projects[3].runs[0].path[0].tcp


@pytest.mark.parametrize("text,answer", [("105,1,1", "105,1016"), ("105,2,1", "105,1016"), ("111,1,1", "111,1016"),
                                         ("105,3,1", "105,1020"), ("105,3,3", "105,1026"), ("111,3,0", "111,1026"),
                                         ("105,7,1", "105,1011")])
def test_105_111_errors(vs22, text, answer):
    assert ask(vs22, text) == answer


def test_111_one_waypoint_per_reply_with_plan_and_custom_on_the_vision_move(vs22):
    start(vs22, 3)
    replies = [parsed(vs22, "111,3,1") for _ in range(5)]
    assert [r.all_sent for r in replies] == [0, 0, 0, 0, 1]
    assert [r.is_vision_move for r in replies] == [0, 0, 1, 0, 0]
    vm = replies[2]
    assert len(vm.plan) == 21 and len(vm.custom) == 2
    assert all(r.plan is None and r.custom == () for i, r in enumerate(replies) if i != 2)
    assert ask(vs22, "111,3,1") == "111,1002"


def test_106_answers_the_do_list_after_a_completed_path_fetch(vs):
    b = block(vs)
    assert ask(vs, f"106,3{b}") == "106,1008"
    start(vs, 3)
    assert ask(vs, f"106,3{b}") == "106,1008"
    ask(vs, "105,3,1")
    reply = parsed(vs, f"106,3{b}")
    assert reply.entries == (1, 3, 5, 6) + (-1,) * 60
    start(vs, 3)
    assert ask(vs, f"106,3{b}") == "106,1008"                 # a new 101 opens a new cycle


def test_106_needs_a_completed_111_fetch_not_a_partial_one(vs22):
    start(vs22, 3)
    ask(vs22, "111,3,1")
    assert ask(vs22, "106,3,1") == "106,1008"
    for _ in range(4):
        ask(vs22, "111,3,1")
    assert ask(vs22, "106,3,1").startswith("106,1106,1,3,5,6,-1")


def test_106_layout_differs_by_profile(vs):
    if vs.profile.do_list_block:
        assert ask(vs, "106,3") == "106,3002"
    else:
        assert ask(vs, "106,3,1") == "106,3002"


@pytest.mark.parametrize("project", [1, 2])
def test_106_on_a_project_without_path_planning_answers_1008(vs22, project):
    start(vs22, project)
    ask(vs22, f"102,{project}")
    assert ask(vs22, f"106,{project},1") == "106,1008"


# ------------------------------------------------------------------------------ Mech-Viz
def test_201_path_of_25_with_vision_move_at_3_then_0(vs):
    assert ask(vs, "202") == "202,2104"
    assert ask(vs, f"201,0,{Z6}") == "201,2103"
    a, b = parsed(vs, "205,1"), parsed(vs, "205,1")
    assert (a.all_sent, len(a.waypoints), a.vision_move_pos) == (0, 20, 3)
    assert (b.all_sent, len(b.waypoints), b.vision_move_pos) == (1, 5, 0)
    assert ask(vs, "205,1") == "205,2022"


def test_201_pose_types_per_profile(vs22):
    assert ask(vs22, f"201,1,{Z12}") == "201,2103"
    assert ask(vs22, f"201,2,{Z6}") == "201,2103"
    assert ask(vs22, f"201,3,{Z6}") == "201,2012"


def test_201_while_running_restarts_the_run(vs22):
    ask(vs22, f"201,0,{Z6}")
    ask(vs22, "205,1")
    assert ask(vs22, f"201,0,{Z6}") == "201,2103"
    assert ask(vs22, "205,1").startswith("205,2100,0,20,3,")
    assert vs22.state_snapshot()["viz"]["run"] == 2


def test_201_without_auto_load_project_answers_2014():
    vs = VisionSystem(scene_from_document({"viz": {"auto_load": False}}), clock=WallClock())
    assert ask(vs, f"201,0,{Z6}") == "201,2014"


def test_viz_fetch_with_no_run_or_after_202_answers_2022(vs22):
    assert ask(vs22, "205,1") == "205,2022"
    assert ask(vs22, "210,1") == "210,2022"
    ask(vs22, f"201,0,{Z6}")
    ask(vs22, "202")
    assert ask(vs22, "205,1") == "205,2022"
    assert vs22.state_snapshot()["viz"]["state"] is VizState.IDLE


def test_205_210_bad_pose_type_or_format_answers_2012(vs22):
    ask(vs22, f"201,0,{Z6}")
    assert ask(vs22, "205,3") == "205,2012"
    assert ask(vs22, "210,5") == "210,2012"


def test_vision_move_position_in_a_later_batch_counts_over_the_remaining_waypoints():
    wp = {"joints": [0] * 6, "tcp": [0, 0, 0, 180, 0, 0]}
    path = [dict(wp) for _ in range(25)]
    path[21] = dict(wp, vision_move=True)
    vs = VisionSystem(scene_from_document({"viz": {"results": {"path": path}}}), clock=WallClock())
    ask(vs, f"201,0,{Z6}")
    a, b = parsed(vs, "205,2"), parsed(vs, "205,2")
    assert (a.vision_move_pos, b.vision_move_pos) == (22, 2)
    assert vision_move_position(None, 0) == 0 and vision_move_position(2, 20) == 0


@pytest.mark.parametrize("fmt,joints,with_plan", [(1, True, False), (2, False, False), (3, True, True), (4, False, True)])
def test_210_formats(vs22, fmt, joints, with_plan):
    ask(vs22, f"201,0,{Z6}")
    replies = [parsed(vs22, f"210,{fmt}") for _ in range(25)]
    assert [r.all_sent for r in replies] == [0] * 24 + [1]
    vm = replies[2]
    assert vm.is_vision_move == 1 and len(vm.custom) == 2
    assert (vm.plan is not None and len(vm.plan) == 21) == with_plan
    path = CERT.viz.runs[0].path
    assert replies[0].pose == (path[0].joints if joints else path[0].tcp)
    assert sum(r.is_vision_move for r in replies) == 1


def test_206_answers_the_last_completed_viz_fetch_until_the_next_201(vs):
    b = block(vs)
    assert ask(vs, f"206{b}") == "206,2011"
    ask(vs, f"201,0,{Z6}")
    ask(vs, "205,1")
    assert ask(vs, f"206{b}") == "206,2011"
    ask(vs, "205,1")
    assert parsed(vs, f"206{b}").entries == (2, 4) + (-1,) * 62
    ask(vs, "202")
    assert ask(vs, f"206{b}").startswith("206,2102,2,4,-1")   # also after 202
    ask(vs, f"201,0,{Z6}")
    assert ask(vs, f"206{b}") == "206,2011"


def test_206_layout_differs_by_profile(vs):
    assert ask(vs, "206,1" if not vs.profile.do_list_block else "206") == "206,3002"


def test_203_sets_a_branch_exit_n_as_port_n_minus_1(vs22):
    assert ask(vs22, "203,1,1") == "203,2019"
    ask(vs22, f"201,0,{Z6}")
    assert ask(vs22, "203,1,2") == "203,2105"
    assert ask(vs22, "203,1,1") == "203,2105"
    assert vs22.state_snapshot()["viz"]["branch_queue"] == ((1, 1), (1, 0))
    assert ask(vs22, "203,2,1") == "203,2024"
    assert ask(vs22, "203,1,3") == "203,2018"
    assert ask(vs22, "203,1,0") == "203,2018"


def test_204_sets_an_index_n_as_n_minus_1(vs22):
    assert ask(vs22, "204,3,1") == "204,2028"
    ask(vs22, f"201,0,{Z6}")
    assert ask(vs22, "204,3,10") == "204,2106"
    assert vs22.state_snapshot()["viz"]["indexes"] == {3: 9}
    assert ask(vs22, "204,1,1") == "204,2026"
    assert ask(vs22, "204,3,11") == "204,2027"
    assert ask(vs22, "204,3,0") == "204,2027"


def test_203_204_work_after_the_path_was_delivered_and_stop_after_202(vs22):
    ask(vs22, f"201,0,{Z6}")
    ask(vs22, "205,1")
    ask(vs22, "205,1")
    assert ask(vs22, "203,1,1") == "203,2105"
    ask(vs22, "202")
    assert ask(vs22, "203,1,1") == "203,2019"
    assert ask(vs22, "204,3,1") == "204,2028"


def test_207_208_property_config(vs22):
    assert ask(vs22, "207,2") == "207,2109,50"
    assert ask(vs22, "208,1") == "208,2108"
    assert ask(vs22, "207,1") == "207,3008"
    assert ask(vs22, "208,2") == "208,3008"
    assert ask(vs22, "207,9") == "207,3008"
    assert ask(vs22, "208,9") == "208,3008"


def test_207_answers_the_value_last_written_for_the_step_and_key():
    text = "write,1,4,speed,30\n# fast\nwrite,2,4,speed,80\nread,3,4,speed\nread,4,5,acc\n"
    vs = VisionSystem(scene_from_document({"viz": {"property_config": text}}), clock=WallClock())
    assert ask(vs, "207,3") == "207,2109,80"       # as the file last writes it
    ask(vs, "208,1")
    assert ask(vs, "207,3") == "207,2109,30"
    assert ask(vs, "207,4") == "207,2041"          # nothing writes step 5 / acc


def test_207_answers_a_number_an_int_without_a_decimal_point_else_a_float():
    text = "write,1,4,speed,80\nwrite,2,4,speed,12.5\nread,3,4,speed\n"
    vs = VisionSystem(scene_from_document({"viz": {"property_config": text}}), clock=WallClock())
    assert ask(vs, "207,3") == "207,2109,12.5" and parsed(vs, "207,3") == m.PropertyValue(12.5)
    ask(vs, "208,1")
    reply = parsed(vs, "207,3")
    assert reply == m.PropertyValue(80) and type(reply.value) is int


# ------------------------------------------------------------------------------ 601 / 701 / 901
def test_601_reads_the_notify_of_project_1_once(vs):
    assert ask(vs, "601") == "601,0"
    start(vs, 1)
    assert ask(vs, "601") == "601,1001"
    assert ask(vs, "601") == "601,0"


def test_601_message_lives_3_seconds():
    clock = SimulatedClock()
    vs = VisionSystem(CERT, clock=clock)
    start(vs)
    clock.advance(2.9)
    assert ask(vs, "601") == "601,1001"
    start(vs)
    clock.advance(3.1)
    assert ask(vs, "601") == "601,0"


def test_601_after_a_run_without_notify_is_0(vs22):
    start(vs22, 1)
    start(vs22, 2)
    assert ask(vs22, "601") == "601,0"


def test_601_ignores_extra_fields_and_never_answers_an_error(vs22):
    start(vs22)
    assert ask(vs22, "601,1,abc") == "601,1001"
    assert ask(vs22, "601,,") == "601,0"


def _calib(vs: VisionSystem, status: int) -> str:
    return ask(vs, f"701,{status},{Z12}")


def test_701_hands_out_3_points_then_calib_state_1(vs):
    replies = [_calib(vs, 0)] + [_calib(vs, 1) for _ in range(3)]
    states = [codec.parse_response(r + "\r", vs.profile).calib_state for r in replies]
    assert states == [0, 0, 0, 1]
    assert replies[1] != replies[0]
    assert vs.state_snapshot()["calibration"]["state"] is CalibState.DONE


def test_701_finishing_reply_carries_the_pose_the_robot_last_reported_not_zeros(vs):
    # The robot moves to each point and reports the pose it reached; a program that moves to the
    # reply's pose before it reads calibState must stay where it is, not be driven to the origin.
    step = parsed(vs, f"701,0,{Z12}")
    for _ in range(3):
        reported = ",".join(codec.format_response(step, vs.profile).decode().rstrip("\r").split(",")[3:])
        step = parsed(vs, f"701,1,{reported}")
    last = CERT.calibration[-1]
    assert step == m.CalibrationStep(1, last.flange, last.joints)
    flange, joints = (412.5, -80.0, 95.0, 180.0, 0.0, 90.0), (10.0, -20.0, 80.0, 0.0, 90.0, 5.0)
    parsed(vs, f"701,0,{Z12}")
    parsed(vs, f"701,1,{Z12}")
    parsed(vs, f"701,1,{Z12}")
    text = ",".join(str(v) for v in flange + joints)
    assert ask(vs, f"701,1,{text}") == "701,7101,1," + text


def test_701_failed_to_reach_answers_7004_and_0_restarts(vs22):
    first = _calib(vs22, 0)
    _calib(vs22, 1)
    assert _calib(vs22, 2) == "701,7004"
    assert _calib(vs22, 0) == first
    assert _calib(vs22, 1) != first


def test_701_continuation_outside_a_loop_answers_7001(vs22):
    assert _calib(vs22, 1) == "701,7001"
    assert _calib(vs22, 5) == "701,7001"


def test_901_per_profile(vs):
    expected = "901,1101" if vs.profile.name in ("1.6", "1.8") else "901,9100,1,1,1"
    assert ask(vs, "901") == expected


def test_901_reports_scene_flags():
    vs = VisionSystem(scene_from_document({"system_status": {"cameras_ok": False}}), profile="2.1", clock=WallClock())
    assert ask(vs, "901") == "901,9100,1,1,0"


# ------------------------------------------------------------------------------ framing / unknown
@pytest.mark.parametrize("text", ["100,1", "104,1,2", "200", "503,1", "507"])
def test_one_shot_2x_commands_answer_3001(text):
    for profile in PROFILES:
        cmd = text.split(",")[0]
        assert ask(VisionSystem(CERT, profile=profile, clock=WallClock()), text) == f"{cmd},3001"


def test_502_answers_3001_in_every_profile(vs):
    assert ask(vs, "502,1,2,3,4,5,6") == "502,3001"


@pytest.mark.parametrize("text,answer", [("abc", "0,3002"), ("102,x", "102,3002"), ("999", "999,3001"),
                                         ("102", "102,3002"), ("102,1,2", "102,3002"), ("1.5,1", "0,3002"),
                                         (" 102 , 1 ", "102,1020")])
def test_malformed_frames(vs22, text, answer):
    assert ask(vs22, text) == answer


def test_handle_takes_typed_requests(vs22):
    assert vs22.handle(m.StartVision(1, 0, 0)) == m.Ack(101, 1102)
    reply = vs22.handle(m.GetVisionResult(1))
    assert isinstance(reply, m.VisionPoints) and len(reply.points) == 20


# ------------------------------------------------------------------------------ error injection
def _with_errors(rules: list[dict]) -> VisionSystem:
    doc = dict(CERT.document)
    doc["errors"] = rules
    return VisionSystem(scene_from_document(doc), clock=WallClock())


def test_injected_error_on_the_2nd_run_of_project_1():
    vs = _with_errors([{"command": 101, "project": 1, "run": 2, "status": 1023}])
    assert start(vs) == "101,1102"
    ask(vs, "102,1")
    assert start(vs) == "101,1023"
    assert ask(vs, "102,1") == "102,1002"          # the failed start discarded the old results
    assert vs.state_snapshot()["projects"][1]["state"] is VisionState.FAILED
    assert start(vs) == "101,1102"
    assert start(vs, 2) == "101,1102"               # other projects are not affected


def test_injected_error_every_time():
    vs = _with_errors([{"command": 205, "status": 2004}])
    ask(vs, f"201,0,{Z6}")
    assert ask(vs, "205,1") == "205,2004"
    assert ask(vs, "205,1") == "205,2004"
    assert vs.state_snapshot()["viz"]["delivered"] == 0


def test_injected_error_nth_and_times():
    vs = _with_errors([{"command": 102, "project": 1, "nth": 2, "times": 2, "status": 1015}])
    start(vs)
    answers = [ask(vs, "102,1")[:8] for _ in range(5)]
    assert answers == ["102,1100", "102,1015", "102,1015", "102,1100", "102,1100"]


def test_injected_error_nth_alone_fires_once():
    vs = _with_errors([{"command": 901, "nth": 2, "status": 3006}])
    assert [ask(vs, "901") for _ in range(3)] == ["901,9100,1,1,1", "901,3006", "901,9100,1,1,1"]


def test_injection_does_not_replace_a_protocol_error():
    vs = _with_errors([{"command": 102, "status": 1015}])
    assert ask(vs, "102,1") == "102,1020"
    assert ask(vs, "102,4") == "102,1011"


def test_injected_201_failure_stops_viz():
    vs = _with_errors([{"command": 201, "run": 2, "status": 2008}])
    ask(vs, f"201,0,{Z6}")
    assert ask(vs, f"201,0,{Z6}") == "201,2008"
    assert ask(vs, "205,1") == "205,2022"
    assert ask(vs, "203,1,1") == "203,2019"


# ------------------------------------------------------------------------------ shared state
def test_one_instance_is_safe_across_threads():
    vs = VisionSystem(CERT, clock=WallClock())
    start(vs)
    got: list[m.Response] = []
    lock = threading.Lock()

    def worker():
        for _ in range(10):
            r = parsed(vs, "110,1")
            with lock:
                got.append(r)

    threads = [threading.Thread(target=worker) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    points = [r for r in got if isinstance(r, m.CustomPoint)]
    assert sorted(p.label for p in points) == list(range(1, 46))
    assert sum(p.all_sent for p in points) == 1
    assert sum(isinstance(r, m.ErrorReply) and r.status == 1002 for r in got) == 80 - 45


def test_reset_forgets_everything(vs22):
    start(vs22)
    ask(vs22, f"201,0,{Z6}")
    vs22.reset()
    snap = vs22.state_snapshot()
    assert snap["projects"] == {} and snap["viz"]["state"] is VizState.IDLE and snap["notify"] is None


def test_remembered_replies_are_exact_where_equal_values_are_written_differently():
    # Runs 1 and 2 deliver speeds 80 and 80.0: equal values, equal replies under ==, to the same
    # request frame, yet written "80" and "80.0". Each run keeps its own bytes, cycle after cycle
    # (no memo of replies may take one for the other).
    def run(speed):
        return {"objects": [{"pose": [800, 0, 120, 1, 0, 0, 0], "speed": speed}]}
    scene = scene_from_document({"projects": {1: {"output": "vision_points", "runs": [run(80), run(80.0)]}}})
    model = VisionSystem(scene, "1.8", clock=SimulatedClock())
    answers = []
    for _ in range(3):
        for _ in range(2):
            start(model)
            answers.append(ask(model, "102,1"))
    assert answers[0].endswith(",80") and answers[1].endswith(",80.0")
    assert answers == answers[:2] * 3


def test_remembering_does_not_hide_state_changes():
    # The same request frame, repeated, is answered from the current state every time: once the
    # cycle is delivered, the remembered points are not sent again until the next 101.
    model = VisionSystem(CERT, "2.2", clock=SimulatedClock())
    start(model, expected=1)
    first = ask(model, "102,1")
    assert first.startswith("102,1100,1,1,")
    again = ask(model, "102,1")
    assert again.startswith("102,") and again.split(",")[1] != "1100"
    start(model, expected=1)
    assert ask(model, "102,1") == first
