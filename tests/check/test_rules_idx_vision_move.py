"""IDX-004, the Vision Move position of a path fetch, at its edges (docs/spec/rules.md; protocol.md §5).

Expected findings are written here from the rule's text, never produced by the checker: the first
reply counts over the whole path, a later reply over the waypoints that remain; a later reply that
repeats the first reply's position in the whole path is the other reading seen in the field
(NON_STRICT, both readings named); anything else beyond what it counts over is a FAIL."""
from __future__ import annotations

import pytest

from ..support.in_memory import check_conversation

ZEROS = ",".join(["0.0"] * 6)
START = (f"101,3,0,0,{ZEROS}", "101,1102")


def waypoints(n: int) -> str:
    return ",".join(f"{100.0 + i},0.0,300.0,180.0,0.0,0.0,0,0" for i in range(n))


def fetch(first_pos: int, later_pos: int, first_n: int = 20, later_n: int = 5) -> list[tuple[str, str]]:
    """105 in two replies: first_n waypoints (all-sent 0), then later_n (all-sent 1)."""
    return [START, ("105,3,1", f"105,1103,0,{first_n},{first_pos},{waypoints(first_n)}"),
            ("105,3,1", f"105,1103,1,{later_n},{later_pos},{waypoints(later_n)}")]


def idx_004(conversation) -> list[str]:
    return [f.verdict for f in check_conversation(conversation) if f.rule == "IDX-004"]


@pytest.mark.parametrize("first, later, expected", [
    (0, 0, []),                     # no Vision Move waypoint
    (23, 3, []),                    # waypoint 23: the later reply counts 3 of its 5
    (0, 5, []),                     # the last of the remaining 5 (limit)
    (0, 6, ["FAIL"]),               # limit + 1
    (25, 0, []),                    # the first reply counts over all 25 (limit)
    (26, 0, ["FAIL"]),              # limit + 1
    (23, 23, ["NON_STRICT"]),       # the first reply's absolute position repeated
    (23, 24, ["FAIL"]),             # neither reading
    (0, -1, ["FAIL"]),              # not 0 or 1-based
])
def test_idx_004_vision_move_position_edges(first, later, expected):
    assert idx_004(fetch(first, later)) == expected


def test_idx_004_the_repeated_absolute_position_names_both_readings():
    (finding,) = [f for f in check_conversation(fetch(23, 23)) if f.rule == "IDX-004"]
    assert "remain" in finding.expected and "absolute" in finding.observed and "remaining" in finding.observed


@pytest.mark.parametrize("reading, expected", [
    ("remaining", []),
    # The certification scene's project 3: 5 waypoints, the Vision Move 3rd; 2 per reply. Absolute:
    # every reply says 3; the second (3 waypoints remain) passes, the third (1 remains) repeats.
    ("absolute", ["NON_STRICT"]),
])
def test_idx_004_the_simulated_vision_system_serves_either_reading_and_the_checker_tells_them_apart(reading, expected):
    import dataclasses

    from arcsmm.conformance.protocol.clock import SimulatedClock
    from arcsmm.conformance.scene_files import load_scene
    from arcsmm.conformance.vision.system import VisionSystem

    scene = dataclasses.replace(load_scene("certification"), vm_position=reading, max_per_reply=2)
    system = VisionSystem(scene, profile="2.2", clock=SimulatedClock())
    conversation = []
    for request in [START[0]] + ["105,3,1"] * 3:
        conversation.append((request, system.handle_frame((request + "\r").encode()).decode().rstrip("\r")))
    assert [reply.split(",")[4] for _, reply in conversation[1:]] == (["3", "1", "0"] if reading == "remaining"
                                                                      else ["3", "3", "3"])
    found = [f.verdict for f in check_conversation(conversation, max_per_reply=2) if f.rule == "IDX-004"]
    assert found == expected


@pytest.mark.parametrize("later_pos, expected", [(0, []), (1, ["FAIL"])])
def test_idx_004_a_later_reply_of_no_waypoints_counts_over_none(later_pos, expected):
    # Position 1 is "within the path" only where the reply counts over at least one waypoint.
    conversation = [START, ("105,3,1", f"105,1103,0,20,0,{waypoints(20)}"), ("105,3,1", f"105,1103,1,0,{later_pos}")]
    assert idx_004(conversation) == expected


def test_idx_004_a_fetch_repeated_after_all_sent_1_counts_afresh():
    # A fetch that ended (all-sent 1), then a repeat without a new start that is answered with
    # batches: IDX-003 fails its first batch ("a repeat without a new start gets the no-result
    # code"). The repeat is a fetch of its own for IDX-004: its first reply counts over its own 4
    # waypoints, so position 3 there is within it, and the later reply that repeats that 3 over the
    # 2 that remain is the absolute reading (NON_STRICT), not a position beyond every reading.
    repeat = [("105,3,1", f"105,1103,0,2,3,{waypoints(2)}"), ("105,3,1", f"105,1103,1,2,3,{waypoints(2)}")]
    findings = check_conversation(fetch(0, 0) + repeat)
    # Records: the connection's open (0), then request and reply of each exchange: the repeat's
    # replies are records 8 and 10.
    assert [(f.rule, f.verdict, f.index) for f in findings if f.rule in ("IDX-003", "IDX-004")] == [
        ("IDX-003", "FAIL", 8), ("IDX-004", "NON_STRICT", 10)]
