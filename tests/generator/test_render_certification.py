"""Every example job, generated and run in the simulated ARCS runtime against the reference vision
system's `certification` scene: it completes, sends the request sequence its kind prescribes, picks
at the points received and moves through every waypoint in order."""
from __future__ import annotations

import math
from pathlib import Path

import pytest

from arcsmm.conformance.protocol.clock import SimulatedClock
from arcsmm.commands.generate import generate
from arcsmm.conformance.arcs.kinematics import ToyArm, compose, rpy_to_matrix
from arcsmm.conformance.arcs.runtime import ArcsRuntime
from arcsmm.conformance.arcs.sockets import REQUEST
from arcsmm.conformance.arcs.trace import MemoryTrace
from arcsmm.generator.jobspec import as_mapping, load_jobspec, validate_jobspec

EXAMPLES = Path(__file__).resolve().parents[2] / "generator" / "examples"

# Request command codes of one cycle, per example (the certification fixture's counts).
SEQUENCES = {
    "vision_pick": ["103", "501", "101", "601"] + ["102"] * 3,
    "vision_custom": ["101"] + ["110"] * 45,
    "vision_path": ["101", "105", "106"] * 2,          # cycles: 2
    "vision_plan": ["101"] + ["111"] * 5,
    "viz_path": ["208", "207", "201", "204", "203", "205", "205", "206", "202"],
    "viz_plan": ["202", "201", "601", "203"] + ["210"] * 25,
    "calibration": None,                               # as many 701s as the scene has points
}


def run_example(serve_scene, stem: str, controller=None):
    doc = dict(as_mapping(load_jobspec(EXAMPLES / f"{stem}.yaml")))
    if doc["cycles"] == 0:
        doc["cycles"] = 1  # a job that loops forever runs one cycle here
    host, port = serve_scene("certification", doc["profile"])
    trace = MemoryTrace()
    outcome = ArcsRuntime((host, port), trace=trace, clock=SimulatedClock(), controller=controller).run(
        generate(validate_jobspec(doc)), name=f"{stem}.lua")
    assert outcome.status == "completed", outcome.message
    return outcome, trace


def calls(outcome, name):
    return [e for e in outcome.events if e["kind"] == "call" and e["name"] == name]


def radians_pose(p):
    return [p[0] / 1000, p[1] / 1000, p[2] / 1000] + [math.radians(a) for a in p[3:]]


def request_codes(trace: MemoryTrace) -> list[str]:
    return [f.decode("ascii").split(",")[0].strip() for f in trace.frames(REQUEST)]


@pytest.mark.parametrize("stem", sorted(SEQUENCES))
def test_example_runs_against_the_certification_scene(serve_scene, stem, controller):
    # Under every controller variant: the program must work on whichever controller it meets.
    outcome, trace = run_example(serve_scene, stem, controller)
    messages = [e["args"][0] for e in outcome.events if e["name"] == "textmsg"]
    assert not any("failed" in m for m in messages), messages
    assert messages[-1].endswith("cycle(s)")
    codes = request_codes(trace)
    if SEQUENCES[stem] is None:
        assert set(codes) == {"701"} and len(codes) > 1
    else:
        assert codes == SEQUENCES[stem]


def test_vision_pick_gripper_closes_at_each_of_the_45_points(serve_scene):
    outcome, _ = run_example(serve_scene, "vision_pick")
    points = [e["result"][0] for e in calls(outcome, "mm_get_pos")]
    assert len(points) == 45
    moves = [e for e in outcome.events if e["kind"] in ("motion", "io")]
    on = [k for k, e in enumerate(moves) if e["name"] == "setStandardDigitalOutput" and e["args"][1] is True]
    assert len(on) == 45
    for point, k in zip(points, on):
        assert moves[k - 1]["name"] == "moveLine"
        assert moves[k - 1]["args"][0] == pytest.approx(radians_pose(point), abs=1e-9)


@pytest.mark.parametrize("controller", ["strict", "codes"])   # codes: a full queue answers AUBO_QUEUE_FULL
@pytest.mark.parametrize("stem,getter,count", [("vision_path", "mm_get_jps", 5), ("viz_path", "mm_get_jps", 25),
                                               ("vision_plan", "mm_get_plan_pos", 5),
                                               ("viz_plan", "mm_get_plan_pos", 25)])
def test_paths_reach_every_waypoint_in_order(serve_scene, stem, getter, count, controller):
    outcome, _ = run_example(serve_scene, stem, controller)
    got = [e["result"][0] for e in calls(outcome, getter)]
    first = got[:count]
    assert len(first) == count
    motions = [e for e in outcome.events if e["kind"] == "motion"][1:1 + count]   # after the capture move
    if getter == "mm_get_jps":
        assert [m["name"] for m in motions] == ["moveJoint"] * count
        assert [m["args"][0] for m in motions] == [pytest.approx([math.radians(v) for v in q], abs=1e-9)
                                                   for q in first]
        return
    # Plan waypoints: motion type 1 is a joint move through inverseKinematics, 2 a linear move; the
    # TCP ends at the waypoint either way.
    types = [e["result"][1] for e in calls(outcome, getter)][:count]
    assert [m["name"] for m in motions] == ["moveJoint" if t == 1 else "moveLine" for t in types]
    arm = ToyArm()
    offset = radians_pose(load_jobspec(EXAMPLES / f"{stem}.yaml").robot.tcp_offset_mm_deg)
    for motion, point in zip(motions, first):
        pose = motion["args"][0]
        if motion["name"] == "moveJoint":
            pose = compose(arm.flange_pose(pose), offset)
        want = radians_pose(point)
        assert pose[:3] == pytest.approx(want[:3], abs=1e-9)
        assert sum(rpy_to_matrix(*pose[3:]), []) == pytest.approx(sum(rpy_to_matrix(*want[3:]), []), abs=1e-9)


@pytest.mark.parametrize("controller, outputs, entry", [("strict", 8, 12), ("codes", 16, 12), ("codes", 16, 20)])
def test_a_do_list_naming_an_output_the_controller_lacks_is_an_error_not_a_switch(serve_scene, tmp_path, controller,
                                                                                   outputs, entry):
    # strict has 8 standard outputs, codes 16 (getStandardDigitalOutputNum): setting one the
    # controller lacks would stop the program, or leave the cup off without a word.
    text = (Path(__file__).resolve().parents[2] / "conformance" / "data" / "scene_certification.yaml").read_text()
    assert "do_list: [2, 4]" in text
    scene = tmp_path / "scene.yaml"
    scene.write_text(text.replace("do_list: [2, 4]", f"do_list: [2, {entry}]"))
    doc = dict(as_mapping(load_jobspec(EXAMPLES / "viz_path.yaml")))
    doc.update(cycles=1, on_error={"policy": "skip_cycle", "delay_s": 0.1})
    host, port = serve_scene(str(scene), doc["profile"])
    outcome = ArcsRuntime((host, port), clock=SimulatedClock(), controller=controller).run(
        generate(validate_jobspec(doc)), name="v.lua")
    assert outcome.status == "completed", outcome.message
    logs = [e["args"][0] for e in outcome.events if e["kind"] == "log"]
    switched = {e["args"][0] for e in outcome.events if e["kind"] == "io"}
    if entry < outputs:
        assert {2, entry} <= switched
    else:
        assert any(f"names output {entry}, outside this controller's {outputs} standard outputs" in line
                   for line in logs), logs
        assert entry not in switched and 2 not in switched    # the whole list refused, nothing switched


@pytest.mark.parametrize("controller, started", [("strict", False), ("codes", True)])
def test_a_gripper_on_an_output_the_controller_lacks_stops_the_program_before_it_moves(serve_scene, controller,
                                                                                       started):
    doc = dict(as_mapping(load_jobspec(EXAMPLES / "vision_pick.yaml")))
    doc.update(cycles=1)
    doc["robot"] = {**doc["robot"], "gripper": {"do": 12, "settle_s": 0.1}}
    host, port = serve_scene("certification", doc["profile"])
    outcome = ArcsRuntime((host, port), clock=SimulatedClock(), controller=controller).run(
        generate(validate_jobspec(doc)), name="p.lua")
    kinds = [e["kind"] for e in outcome.events]
    if started:
        assert outcome.status == "completed" and "motion" in kinds and "io" in kinds, outcome.message
    else:
        assert outcome.status == "halted" and "motion" not in kinds and "io" not in kinds
        assert any("the gripper's output 12 is not one of this controller's 8 standard outputs: not starting"
                   in e["args"][0] for e in outcome.events if e["kind"] == "log")
