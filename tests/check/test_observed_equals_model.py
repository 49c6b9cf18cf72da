"""The checker's picture of the vision system (ObservedVision) is the reference model's own state,
frame after frame: the same random conversations drive VisionSystem and the checker, and after
every exchange each Mech-Vision project, the Mech-Viz run and the calibration loop are in the
same state on both sides (issue 21: the two share the transition tables; this holds them to the
same states, not only the same transitions)."""
from __future__ import annotations

import dataclasses
from typing import Any

from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.conformance.check.engine import Checker
from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.protocol.clock import SimulatedClock
from arcsmm.conformance.trace.format import TOPIC_CONNECTION
from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord
from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.vision.scene import ErrorRule
from arcsmm.conformance.vision.state import VisionState, VizState
from arcsmm.conformance.vision.system import VisionSystem

CERT = load_scene("certification")
# The fixture with injected errors: a fetch failing in the middle of a fetch (then resumed), a start
# failing after it was accepted, and an injected code that is a refusal (it means what it means).
FAULTY = dataclasses.replace(CERT, errors=(
    ErrorRule(102, 1023, project=1, nth=2, times=1), ErrorRule(105, 1030, project=3, nth=2, times=2),
    ErrorRule(205, 2047, nth=2, times=1), ErrorRule(210, 2047, nth=3, times=1),
    ErrorRule(101, 1023, project=2, nth=2, times=1), ErrorRule(101, 1026, project=1, nth=3, times=1),
    ErrorRule(201, 2047, nth=3, times=1), ErrorRule(201, 2012, nth=4, times=1),
))
Z6 = ",".join(["0"] * 6)
P6 = "800.0,-240.0,120.0,180.0,0.0,45.0"
# What a robot sends on the certification scene, good and bad orders alike (projects 1-3, every
# fetch family, Mech-Viz, the calibration loop), with starts refused before they are accepted (an
# unknown project, a negative expectedCount, a pose type out of range: vision/state.py
# VISION_START_REFUSALS / VIZ_START_REFUSALS) and fetches answered an error (a family the project
# lacks, a waypoint pose type out of range).
REQUESTS = [
    f"101,1,0,0,{Z6}", f"101,2,0,0,{Z6}", f"101,3,0,0,{Z6}",
    "102,1", "102,2", "102,3", "105,3,1", "105,1,2", "110,2", "111,3,1", "106,3,1", "106,1,1",
    f"201,0,{Z6}", "202", "203,1,1", "204,1,1", "205,1", "206,1", "210,3", "210,1",
    f"701,0,{P6},{Z6}", f"701,1,{P6},{Z6}", f"701,2,{P6},{Z6}", "601", "901",
    f"101,7,0,0,{Z6}", f"101,1,-1,0,{Z6}", f"101,3,0,9,{Z6}", f"201,9,{Z6}", "105,3,7", "205,7",
]


def _states(checker: Checker, model: VisionSystem, pids) -> tuple[dict, dict]:
    snap = model.state_snapshot()
    seen = checker.ctx.vision
    # keyed ("project", pid), "viz", "calibration"
    model_side: dict[tuple[str, int] | str, Any] = {
        ("project", pid): snap["projects"][pid]["state"] if pid in snap["projects"] else VisionState.IDLE
        for pid in pids}
    checker_side: dict[tuple[str, int] | str, Any] = {
        ("project", pid): seen.projects[pid].machine.state if pid in seen.projects else VisionState.IDLE
        for pid in pids}
    model_side["viz"], checker_side["viz"] = snap["viz"]["state"], seen.viz.machine.state
    model_side["calibration"], checker_side["calibration"] = snap["calibration"]["state"], seen.calib.state
    return model_side, checker_side


def _drive(requests, profile, scene=CERT):
    """Feed the requests to the model and its exchanges to the checker; assert equal states after
    each exchange; return the last states."""
    model = VisionSystem(scene, profile, clock=SimulatedClock())
    checker = Checker(cat.get_profile(profile), 20, scene=scene)
    t = 1_700_000_000_000_000_000
    checker.feed(ConnectionRecord(1, "open", "127.0.0.1:40000", TOPIC_CONNECTION, 1, t, {}))
    pids = (1, 2, 3)
    model_side: dict = {}
    for number, text in enumerate(requests, 1):
        request = (text + "\r").encode("ascii")
        response = model.handle_frame(request)
        t += 1_000_000
        checker.feed(FrameRecord.of(1, "request", number, t, request))
        t += 1_000_000
        checker.feed(FrameRecord.of(1, "response", number, t, response))
        model_side, checker_side = _states(checker, model, pids)
        assert checker_side == model_side, (requests[:number], response)
    return model_side


@settings(max_examples=150, deadline=None)
@given(st.lists(st.sampled_from(REQUESTS), min_size=1, max_size=30), st.sampled_from(["2.2", "2.1", "1.8"]),
       st.sampled_from([CERT, FAULTY]))
def test_observed_states_are_the_models_after_every_exchange(requests, profile, scene):
    _drive(requests, profile, scene)


def test_a_fetch_interrupted_by_an_error_resumes_on_both_sides():
    # Project 1 delivers 45 points, 20 a reply; its second 102 is answered 1023 in FAULTY.
    last = _drive([f"101,1,0,0,{Z6}", "102,1", "102,1"], "2.2", FAULTY)
    assert last[("project", 1)] is VisionState.INTERRUPTED
    last = _drive([f"101,1,0,0,{Z6}", "102,1", "102,1", "102,1"], "2.2", FAULTY)
    assert last[("project", 1)] is VisionState.FETCHING


def test_a_refused_start_leaves_the_cycle_on_both_sides():
    last = _drive([f"101,1,0,0,{Z6}", "102,1", f"101,1,0,9,{Z6}", f"201,0,{Z6}", "205,1", f"201,9,{Z6}"], "2.2")
    assert last[("project", 1)] is VisionState.FETCHING
    assert last["viz"] is not VizState.IDLE


def test_the_comparison_sees_states_other_than_idle():
    # A guard that the property compares something: a run that leaves states behind.
    last = _drive([f"101,1,0,0,{Z6}", "102,1", f"201,0,{Z6}", "205,1", "205,1", f"701,0,{P6},{Z6}"], "2.2")
    assert last[("project", 1)] is not VisionState.IDLE
    assert len({str(v) for v in last.values()}) >= 3, last
