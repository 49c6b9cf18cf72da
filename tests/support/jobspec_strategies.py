"""Hypothesis strategies for valid job specs (plain dicts, as a user would write them).

Values stay inside the published schema's bounds and obey the cross-field rules, so every
example must validate; the tests then check what generation does with it. No assertions here.
"""
from __future__ import annotations

from hypothesis import strategies as st

# Finite floats with at most 6 decimals, as format_float writes them exactly.
def durations(hi: float) -> st.SearchStrategy[float]:
    """0, or 1 ms .. hi: what a duration may be (a shorter one does not survive the number format)."""
    return st.just(0) | decimals(0.001, hi)


def decimals(lo: float, hi: float, *, exclude_lo: bool = False) -> st.SearchStrategy[float]:
    lo_i, hi_i = int(round(lo * 10**6)), int(round(hi * 10**6))
    return st.integers(lo_i + (1 if exclude_lo else 0), hi_i).map(lambda n: n / 10**6)


joints = st.lists(decimals(-360, 360), min_size=6, max_size=6)
# Any Unicode text but lone surrogates (not encodable, refused by the loader).
free_text = st.text(st.characters(blacklist_categories=["Cs"]), max_size=40)
names = st.from_regex(r"job_[A-Za-z0-9_]{0,20}", fullmatch=True)


@st.composite
def robot_section(draw, kind: str) -> dict:
    robot: dict = {"capture_jps_deg": draw(joints)}
    pick = kind in ("vision_pick", "vision_custom")
    if pick or draw(st.booleans()):
        robot["place_jps_deg"] = draw(joints)
    if pick or draw(st.booleans()):
        robot["gripper"] = {"do": draw(st.integers(0, 15))}
        if draw(st.booleans()):
            robot["gripper"]["settle_s"] = draw(durations(60))
    if draw(st.booleans()):
        robot["approach_mm"] = draw(decimals(0, 2000))
    if draw(st.booleans()):
        robot["tcp_offset_mm_deg"] = draw(st.lists(decimals(-10000, 10000), min_size=6, max_size=6))
    if draw(st.booleans()):
        robot["speed"] = {"joint_deg_s": draw(decimals(0.001, 360)),
                          "linear_mm_s": draw(decimals(0.001, 5000))}
    if draw(st.booleans()):
        robot["blend_mm"] = draw(st.just(0) | decimals(1, 500))   # 0 or the controller's 1 mm minimum
    return robot


@st.composite
def job_specs(draw, text: st.SearchStrategy[str] = free_text) -> dict:
    kind = draw(st.sampled_from(["vision_pick", "vision_custom", "vision_path", "vision_plan",
                                 "viz_path", "viz_plan", "calibration"]))
    profile = draw(st.sampled_from(["1.6", "1.8", "2.1", "2.2"]))
    spec: dict = {"arcsmm": 1, "name": draw(names), "kind": kind, "profile": profile,
                  "cycles": draw(st.integers(0, 5)),
                  "vision_system": {"host": draw(text.filter(bool)), "port": draw(st.integers(1, 65535)),
                                    "timeout_s": draw(decimals(0.001, 3600))}}
    if draw(st.booleans()):
        spec["description"] = draw(text)
    if draw(st.booleans()):
        spec["log_prefix"] = draw(text)
    if draw(st.booleans()):
        labels = draw(st.lists(st.integers(-5, 100), unique=True, max_size=4))
        spec["label_names"] = [{"label": lab, "name": draw(text)} for lab in labels]
    if kind.startswith("vision"):
        poses = ["none", "current_position", "current_flange_pose"] + (["predefined_jps"] if profile != "1.6" else [])
        vision: dict = {"project_id": draw(st.integers(1, 99)), "send_pose": draw(st.sampled_from(poses)),
                        "expected_points": draw(st.integers(0, 50)), "notify": draw(st.booleans())}
        if vision["send_pose"] == "predefined_jps":
            vision["predefined_jps_deg"] = draw(joints)
        if draw(st.booleans()):
            vision["recipe_id"] = draw(st.integers(1, 99))
        if draw(st.booleans()):
            vision["box_size_mm"] = draw(st.lists(decimals(0, 100000, exclude_lo=True), min_size=3, max_size=3))
        if kind in ("vision_path", "vision_plan"):
            vision["path_pose"] = draw(st.sampled_from(["joints", "tool_pose"]))
            if draw(st.booleans()):
                vision["do_list"] = {"block_num": draw(st.integers(1, 64))}
        spec["vision"] = vision
    elif kind.startswith("viz"):
        viz: dict = {"send_pose": draw(st.sampled_from(["none", "current_position", "predefined_jps"])),
                     "stop_before": draw(st.booleans()), "stop_after": draw(st.booleans()),
                     "notify": draw(st.booleans())}
        if viz["send_pose"] == "predefined_jps":
            viz["predefined_jps_deg"] = draw(joints)
        ids = draw(st.lists(st.integers(1, 20), unique=True, max_size=4))
        cut = draw(st.integers(0, len(ids)))
        viz["set_properties"], viz["read_properties"] = ids[:cut], ids[cut:]
        if draw(st.booleans()):
            viz["index"] = {"step_id": draw(st.integers(1, 10)), "index": draw(st.integers(1, 10))}
        if draw(st.booleans()):
            viz["branch"] = {"step_id": draw(st.integers(1, 10)), "exit": draw(st.integers(1, 5))}
        if kind == "viz_path":
            viz["path_pose"] = draw(st.sampled_from(["joints", "tool_pose"]))
        else:
            viz["plan_format"] = draw(st.integers(1, 4))
        if draw(st.booleans()):
            viz["do_list"] = {"block_num": draw(st.integers(1, 64))}
        spec["viz"] = viz
    else:
        spec["calibration"] = {"move_type": draw(st.sampled_from(["linear", "joint"])),
                               "wait_s": draw(durations(60))}
    if kind != "calibration" or draw(st.booleans()):
        spec["robot"] = draw(robot_section(kind))
    spec["on_error"] = {"policy": draw(st.sampled_from(["halt", "retry", "skip_cycle"])),
                        "retries": draw(st.integers(0, 5)), "delay_s": draw(durations(10))}
    empty = draw(st.sampled_from(["end", "retry", "skip_cycle"]))
    spec["on_empty"] = {"policy": empty, "delay_s": draw(durations(10))}
    if empty == "retry" and draw(st.booleans()):
        spec["on_empty"]["retries"] = draw(st.integers(1, 5))
    return spec
