"""ViewChannels: which program events feed Foxglove's log and 3D panels, and how."""
from __future__ import annotations

import math

from arcsmm.conformance.trace.program_views import ViewChannels


class Recorded:
    """A writer's interface, in memory: ``records`` the events, ``viewed`` the viewing messages with
    how many events preceded each."""

    def __init__(self) -> None:
        self.records: list[tuple[dict, int]] = []
        self.viewed: list[tuple[str, dict, int, int]] = []

    def program_event(self, event: dict, log_time_ns: int) -> None:
        self.records.append((event, log_time_ns))

    def view(self, topic: str, message: dict, log_time_ns: int) -> None:
        self.viewed.append((topic, message, log_time_ns, len(self.records)))

    def views(self, topic: str) -> list[dict]:
        return [message for t, message, _, _ in self.viewed if t == topic]


def _call(name: str, args: list, result: list, status: int = 1100) -> dict:
    return {"conn": 1, "kind": "call", "name": name, "args": args, "result": result, "g_mm_status": status,
            "error": None}


POSE = [650.0, -200.0, 310.0, 180.0, 0.0, 90.0]


def _feed(*events: dict) -> Recorded:
    trace = Recorded()
    channels = ViewChannels(trace, lambda: [0.5, 0.0, 0.4, math.pi, 0.0, 0.0], program="p.lua")
    for time, event in enumerate(events):
        channels.program_event(event, 1_000_000_000 + time)
    return trace


def test_targets_are_the_poses_read_since_the_last_fetch_through_any_name():
    trace = _feed(_call("mm_get_vis_data", [1], [2]), _call("mm_get_pos", [1], [POSE, 0, 1]),
                  _call("getPosejps", ["mm_get_pos", 2], [POSE, 0, 1]),
                  _call("mm_get_dy_data", [1], [1]), _call("mm_get_dypos", [1], [POSE, 1, []]))
    targets = trace.views("/mm/targets")
    assert [len(m["poses"]) for m in targets] == [1, 2, 1]          # a fetch starts a new result
    assert targets[0]["poses"][0]["position"] == {"x": 0.65, "y": -0.2, "z": 0.31}
    assert targets[0]["timestamp"] == {"sec": 1, "nsec": 1}


def test_joint_values_are_never_drawn_as_poses():
    joints = [0.0, -15.0, 90.0, 15.0, 90.0, 0.0]
    trace = _feed(_call("mm_get_vis_path", [1, 1], [1, 0]), _call("mm_get_pos", [1], [joints, 0, 1]),
                  _call("mm_get_plan_data", [0, 3], [1, 1]), _call("mm_get_plan_pos", [1], [joints, 1, 0, 0, [], []]),
                  _call("mm_get_viz_data", [2], [1, 0]), _call("mm_get_jps", [1], [joints, 0, 1]),
                  _call("mm_get_pos", [1], [None]))
    assert trace.views("/mm/targets") == []
    trace = _feed(_call("mm_get_data", ["mm_get_viz_data", 2], [1, 0]), _call("mm_get_pos", [1], [POSE, 0, 1]))
    assert len(trace.views("/mm/targets")) == 1


def test_log_lines_motions_and_halts():
    trace = _feed({"conn": None, "kind": "log", "name": "textmsg", "args": ["hello"]},
                  {"conn": None, "kind": "log", "name": "popup", "args": ["look"]},
                  {"conn": None, "kind": "motion", "name": "moveLine", "args": []},
                  {"conn": None, "kind": "halt", "name": "halt", "args": []})
    assert [(m["message"], m["level"], m["file"]) for m in trace.views("/arcs/log")] == [
        ("hello", 2, "p.lua"), ("look", 3, "p.lua"), ("the program halted (sched.halt)", 4, "p.lua")]
    (pose,) = trace.views("/arcs/tcp_pose")
    assert pose["frame_id"] == "base" and pose["pose"]["position"] == {"x": 0.5, "y": 0.0, "z": 0.4}
    assert [round(pose["pose"]["orientation"][k], 12) for k in "xyzw"] == [1.0, 0.0, 0.0, 0.0]  # pi about X
    # each view right after the event it shows, at its time
    assert [(after, time) for _, _, time, after in trace.viewed] == [(i + 1, trace.records[i][1]) for i in range(4)]
