"""Generated programs executed in the simulated ARCS runtime against a scripted vision peer:
the request sequence, picks at the received points, paths in order, and the error / empty
policies. The peer here is a few lines of canned answers, not the reference vision system."""
from __future__ import annotations

import copy
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from scipy.spatial.transform import Rotation

from arcsmm.conformance.protocol.clock import SimulatedClock
from arcsmm.commands.generate import generate
from arcsmm.conformance.arcs.runtime import ArcsRuntime
from arcsmm.conformance.arcs.trace import MemoryTrace
from arcsmm.generator.jobspec import load_jobspec, validate_jobspec, as_mapping

from ..support.scripted_peer import ScriptedPeer

EXAMPLES = Path(__file__).resolve().parents[2] / "generator" / "examples"


def point(i: int) -> list[float]:
    return [400.0 + i, -50.0 + i, 100.0, 180.0, 10.0 + i, 0.5 + i]


def points_text(start: int, n: int) -> str:
    return ",".join(",".join(f"{v}" for v in point(i)) + f",{i + 1},0" for i in range(start, start + n))


def joints(i: int) -> list[float]:
    return [float(i), -15.0, 90.0, 15.0, 90.0, 0.0]


@dataclass
class FakeVision:
    """Canned answers: project 1 yields 45 points in batches of 20; the Viz path has 25
    waypoints with the Vision Move at 3. `errors` maps a command to a status to answer."""

    errors: dict[str, int] = field(default_factory=dict)
    empty: bool = False
    batch: int = 0
    viz_batch: int = 0

    custom: int = 0
    plan: int = 0
    calib: int = 0

    def __call__(self, req: str) -> str:
        cmd = req.split(",")[0]
        if cmd in self.errors:
            return f"{cmd},{self.errors[cmd]}"
        if cmd == "110":  # one point per reply, 7 custom values
            i, self.custom = self.custom, (self.custom + 1) % 45
            pose = ",".join(f"{v}" for v in point(i))
            return f"110,1100,{1 if i == 44 else 0},7,{pose},{i + 1},1,2,3,4,5,6,7"
        if cmd == "105":  # 5 joint waypoints, Vision Move 3rd
            wps = ",".join(",".join(f"{v}" for v in joints(i)) + ",0,0" for i in range(5))
            return f"105,1103,1,5,3,{wps}"
        if cmd == "106":
            return "106,1106,1,3,5,6," + ",".join(["-1"] * 60)
        if cmd in ("111", "210"):  # one waypoint per reply; 111 here in tool poses, motion type 2
            i, self.plan = self.plan, (self.plan + 1) % 5
            vm = 1 if i == 2 else 0
            status = "1103" if cmd == "111" else "2100"
            tail = ("," + ",".join(["0"] * 21) + ",2,9,9") if vm else ""
            return f"{cmd},{status},{1 if i == 4 else 0},{vm}," + ",".join(f"{v}" for v in point(i)) + f",2,0,100{tail}"
        if cmd == "701":  # three calibration points, then finished
            self.calib += 1
            state = 1 if self.calib > 3 else 0
            return f"701,7101,{state}," + ",".join(["100.0"] * 3 + ["180.0", "0.0", "0.0"]) + "," + ",".join(
                f"{v}" for v in joints(self.calib))
        if cmd == "102":
            if self.empty:
                return "102,1002"
            b, self.batch = self.batch, (self.batch + 1) % 3
            n = 5 if b == 2 else 20
            return f"102,1100,{1 if b == 2 else 0},{n},0,{points_text(20 * b, n)}"
        if cmd == "205":
            b, self.viz_batch = self.viz_batch, (self.viz_batch + 1) % 2
            start, n = (0, 20) if b == 0 else (20, 5)
            wps = ",".join(",".join(f"{v}" for v in joints(i)) + ",0,0" for i in range(start, start + n))
            return f"205,2100,{b},{n},{3 if b == 0 else 0},{wps}"
        if cmd == "206":
            return "206,2102,2,4," + ",".join(["-1"] * 62)
        if cmd == "207":
            return "207,2109,50"
        return {"101": "101,1102", "103": "103,1107", "501": "501,1108", "601": "601,1001", "201": "201,2103",
                "202": "202,2104", "203": "203,2105", "204": "204,2106", "208": "208,2108"}.get(cmd, f"{cmd},3001")


def run_job(doc_or_path, vision, controller: str = "strict"):
    program = generate(doc_or_path if isinstance(doc_or_path, Path) else validate_jobspec(doc_or_path), "external")
    with ScriptedPeer(vision) as peer:
        runtime = ArcsRuntime(peer.address, trace=MemoryTrace(), clock=SimulatedClock(), controller=controller)
        outcome = runtime.run(program, name="job.lua")
        return outcome, list(peer.requests)


def logs(outcome) -> list[str]:
    return [e["args"][0] for e in outcome.events if e["name"] == "textmsg"]


def to_arcs(p: list[float]) -> list[float]:
    return [p[0] / 1000, p[1] / 1000, p[2] / 1000] + [math.radians(a) for a in p[3:]]


def test_vision_pick_picks_45_points_at_the_received_poses():
    outcome, requests = run_job(EXAMPLES / "vision_pick.yaml", FakeVision())
    assert outcome.status == "completed", outcome.message
    assert [r.split(",")[0] for r in requests] == ["103", "501", "101", "601", "102", "102", "102"]
    events = [e for e in outcome.events if e["kind"] in ("motion", "io")]
    gripper_on = [k for k, e in enumerate(events) if e["name"] == "setStandardDigitalOutput" and e["args"][1] is True]
    assert len(gripper_on) == 45
    for n, k in enumerate(gripper_on):
        before = events[k - 1]
        assert before["name"] == "moveLine"
        assert before["args"][0] == pytest.approx(to_arcs(point(n)), abs=1e-9)
        approach = events[k - 2]["args"][0]
        # 80 mm back along the tool Z axis (static X-Y-Z Euler), same orientation
        tool_z = Rotation.from_euler("xyz", point(n)[3:], degrees=True).as_matrix()[:, 2]
        expected = [p - 0.080 * z for p, z in zip(before["args"][0][:3], tool_z)]
        assert approach[:3] == pytest.approx(expected, abs=1e-9)
        assert approach[3:] == pytest.approx(before["args"][0][3:]) and approach[2] > before["args"][0][2]
    assert logs(outcome)[-1].endswith("done: 1 cycle(s)")


def _pick_doc(**policy) -> dict:
    doc = copy.deepcopy(dict(as_mapping(load_jobspec(EXAMPLES / "vision_pick.yaml"))))
    doc.update(policy)
    return doc


def test_on_error_halt_logs_code_and_meaning_then_halts():
    outcome, requests = run_job(_pick_doc(on_error={"policy": "halt"}), FakeVision(errors={"101": 1011}))
    assert outcome.status == "halted"
    assert sum(r.startswith("101,") for r in requests) == 1
    assert any("101 start Mech-Vision project failed: status 1011 (project ID does not exist)" in m
               for m in logs(outcome))
    assert not any(r.startswith("102") for r in requests)


def test_on_error_retry_repeats_the_cycle_from_its_first_command_then_halts():
    outcome, requests = run_job(_pick_doc(on_error={"policy": "retry", "retries": 2, "delay_s": 0.5}),
                                FakeVision(errors={"101": 1015}))
    assert outcome.status == "halted"
    firsts = [r.split(",")[0] for r in requests]
    assert firsts == ["103", "501", "101"] * 3


def test_on_error_skip_cycle_goes_on_with_the_next_cycle():
    outcome, requests = run_job(_pick_doc(cycles=2, on_error={"policy": "skip_cycle"}),
                                FakeVision(errors={"102": 1003}))
    assert outcome.status == "completed"
    assert sum(r.startswith("101,") for r in requests) == 2


@pytest.mark.parametrize("policy,starts,status", [("end", 1, "completed"), ("skip_cycle", 3, "completed")])
def test_on_empty_is_not_an_error(policy, starts, status):
    outcome, requests = run_job(_pick_doc(cycles=3, on_empty={"policy": policy, "delay_s": 0.1}),
                                FakeVision(empty=True))
    assert outcome.status == status
    assert sum(r.startswith("101,") for r in requests) == starts
    assert not any("halting" in m for m in logs(outcome))


def test_on_empty_retry_with_a_limit_then_ends():
    outcome, requests = run_job(_pick_doc(on_empty={"policy": "retry", "retries": 2, "delay_s": 0.1}),
                                FakeVision(empty=True))
    assert outcome.status == "completed"
    assert sum(r.startswith("101,") for r in requests) == 3


def test_viz_path_request_sequence_and_every_waypoint_in_order():
    doc = dict(as_mapping(load_jobspec(EXAMPLES / "viz_path.yaml")))
    doc["cycles"] = 1
    outcome, requests = run_job(doc, FakeVision())
    assert outcome.status == "completed", outcome.message
    assert requests == ["208,1", "207,2"] + [requests[2]] + ["204,3,5", "203,1,2", "205,1", "205,1", "206,2", "202"]
    assert requests[2].startswith("201,1,")
    moves = [e["args"][0] for e in outcome.events if e["name"] == "moveJoint"][1:]  # after the capture move
    assert len(moves) == 25
    for i, q in enumerate(moves):
        assert q == pytest.approx([math.radians(v) for v in joints(i)], abs=1e-9)
    io = [(e["args"][0], e["args"][1]) for e in outcome.events if e["name"] == "setStandardDigitalOutput"]
    assert io == [(2, True), (4, True), (2, False), (4, False)]


def test_vision_custom_reads_custom_data_and_picks_every_point():
    outcome, requests = run_job(EXAMPLES / "vision_custom.yaml", FakeVision())
    assert outcome.status == "completed", outcome.message
    assert requests.count("110,1") == 45 and requests[0].startswith("101,1,0,2,")
    assert sum(1 for e in outcome.events if e["name"] == "mm_get_dypos") == 45
    assert any("45/45: label 45, 7 custom values" in m for m in logs(outcome))


def test_vision_path_follows_joints_in_order_with_do_list_at_the_vision_move():
    doc = dict(as_mapping(load_jobspec(EXAMPLES / "vision_path.yaml")))
    doc["cycles"] = 1
    outcome, requests = run_job(doc, FakeVision())
    assert outcome.status == "completed", outcome.message
    assert [r.split(",")[0] for r in requests] == ["101", "105", "106"]
    assert requests[0] == "101,3,0,3,0.0,-15.0,90.0,15.0,90.0,0.0" and requests[2] == "106,3,4"
    moves = [e for e in outcome.events if e["kind"] in ("motion", "io")][1:]
    joint_moves = [e["args"][0] for e in moves if e["name"] == "moveJoint"]
    assert joint_moves == [pytest.approx([math.radians(v) for v in joints(i)], abs=1e-9) for i in range(5)]
    names = [(e["name"], e["args"][0]) for e in moves]
    # after the 3rd waypoint: gripper DO 2 and the DO list's 1, 3, 5, 6 (block_num 4) switch on
    third = [k for k, n in enumerate(names) if n[0] == "moveJoint"][2]
    assert [a for _, a in names[third + 1:third + 6]] == [2, 1, 3, 5, 6]


# A move the controller refuses (arcs-api.md §3.9) is a Lua error, a negative return, or nothing
# visible, by controller: under each, the program stops before anything happens at the place the
# robot did not reach. (strict: nothing visible, seen at the wait; codes: -1; raising: a Lua error.)
REFUSAL_SEEN = {"strict": "the robot is not at the {target} of its last move",
                "codes": "{move} refused by the controller (code -1)", "raising": "{move}: {why}"}


def _edited(vision: FakeVision, cmd: str, old: str, new: str):
    """The fake's answers, with ``old`` made ``new`` in its first reply to ``cmd``."""
    done: list[bool] = []

    def answer(req: str) -> str:
        reply = vision(req)
        if req.split(",")[0] == cmd and not done and old in reply:
            done.append(True)
            return reply.replace(old, new, 1)
        return reply
    return answer


@pytest.mark.parametrize("controller", list(REFUSAL_SEEN))
def test_a_pick_point_out_of_reach_stops_the_program_before_the_gripper_closes_there(controller):
    far = _edited(FakeVision(), "102", "402.0,-48.0,", "9402.0,-48.0,")     # the 3rd point, 9.4 m out
    outcome, _ = run_job(EXAMPLES / "vision_pick.yaml", far, controller)
    seen = REFUSAL_SEEN[controller].format(target="pose", move="moveLine", why="the pose")
    assert outcome.status == "error" and seen in outcome.message, outcome.message
    gripper_on = [e for e in outcome.events if e["name"] == "setStandardDigitalOutput" and e["args"][1] is True]
    assert len(gripper_on) == 2                                   # the first two points, nothing after


@pytest.mark.parametrize("controller", list(REFUSAL_SEEN))
def test_a_vision_move_waypoint_out_of_range_stops_the_program_before_the_outputs_switch(controller):
    # 105's 3rd joint waypoint (the Vision Move) with its first joint at 400 deg, outside +-360.
    far = _edited(FakeVision(), "105", "2.0,-15.0,90.0,15.0,90.0,0.0", "400.0,-15.0,90.0,15.0,90.0,0.0")
    doc = dict(as_mapping(load_jobspec(EXAMPLES / "vision_path.yaml")))
    doc["cycles"] = 1
    outcome, _ = run_job(doc, far, controller)
    seen = REFUSAL_SEEN[controller].format(target="joint target", move="moveJoint", why="joint target")
    assert outcome.status == "error" and seen in outcome.message, outcome.message
    assert not any(e["name"] == "setStandardDigitalOutput" for e in outcome.events)


@pytest.mark.parametrize("controller", list(REFUSAL_SEEN))
def test_every_example_runs_to_its_end_under_every_controller(controller):
    for example in ("vision_pick", "vision_path", "vision_plan", "viz_path", "viz_plan", "vision_custom"):
        doc = dict(as_mapping(load_jobspec(EXAMPLES / f"{example}.yaml")))
        doc["cycles"] = 1
        outcome, _ = run_job(doc, FakeVision(), controller)
        assert outcome.status == "completed", (example, outcome.message)


@pytest.mark.parametrize("example", ["vision_plan", "viz_plan"])
def test_plan_kinds_reach_every_tool_pose_waypoint_in_order(example):
    outcome, requests = run_job(EXAMPLES / f"{example}.yaml", FakeVision())
    assert outcome.status == "completed", outcome.message
    fetch = "111,3,2" if example == "vision_plan" else "210,4"
    assert requests.count(fetch) == 5
    lines = [e["args"][0] for e in outcome.events if e["name"] == "moveLine"]
    assert lines == [pytest.approx(to_arcs(point(i)), abs=1e-9) for i in range(5)]


def test_calibration_runs_the_701_loop_to_its_end():
    outcome, requests = run_job(EXAMPLES / "calibration.yaml", FakeVision())
    assert outcome.status == "completed", outcome.message
    assert [r.split(",")[1] for r in requests] == ["0", "1", "1", "1"]
    assert any("calibration finished" in m for m in logs(outcome))


def test_the_reached_test_compares_orientations_as_rotations():
    # The generated program's own rotation test (its text, cut from a generated program), against
    # scipy's angle between the two rotations: at ordinary poses and at the Euler angles' lock.
    program = generate(EXAMPLES / "vision_pick.yaml", "external")
    start = program.index("local function rotation(p)")
    functions = program[start:program.index("-- waitForMotionComplete", start)]
    poses = [(0.0, 0.0, 0.0), (math.pi, 0.2, 1.0), (0.3, math.pi / 2, -0.4), (-3.1, -1.2, 3.0)]
    turns = [(0.0, 0.0, 0.0), (0.001, 0.0, 0.0), (0.0, -0.002, 0.001), (0.5, 0.0, 0.0), (math.pi, 0.0, 0.0)]
    cases = []
    for pose in poses:
        for turn in turns:
            rotation = Rotation.from_euler("xyz", pose) * Rotation.from_euler("xyz", turn)
            with warnings.catch_warnings():     # at the lock scipy picks one of the equal readings
                warnings.simplefilter("ignore", UserWarning)
                other = rotation.as_euler("xyz")
            cases.append(([0, 0, 0, *pose], [0, 0, 0, *other], math.cos(Rotation.from_euler("xyz", turn).magnitude())))
    lua_cases = ",".join("{{%s},{%s}}" % (",".join(repr(float(v)) for v in p), ",".join(repr(float(v)) for v in q)) for p, q, _ in cases)
    runtime = ArcsRuntime(trace=MemoryTrace(), clock=SimulatedClock())
    outcome = runtime.run(functions + "\nOUT = {}\nfor i, c in ipairs({%s}) do OUT[i] = rotation_cosine(c[1], c[2]) end"
                          % lua_cases, name="rotation.lua")
    assert outcome.status == "completed", outcome.message
    got = runtime.lua_eval("OUT")
    assert [got[i + 1] for i in range(len(cases))] == pytest.approx([c for _, _, c in cases], abs=1e-9)

