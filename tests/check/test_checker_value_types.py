"""What the checker accepts as a number where protocol.md has a number of either kind (207's value,
a speed) and what the reference model answers 701's finishing reply with, judged over synthetic traces."""
from __future__ import annotations

from pathlib import Path

from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.trace.synthetic import SyntheticTrace
from arcsmm.conformance.report.checking import check_trace


def _rules(path: Path, build, **options) -> list[str]:
    with SyntheticTrace(path, **options) as t:
        build(t)
        t.close()
    return [f.rule for f in check_trace(path, name=path.name).run.findings]


def test_207_value_is_judged_as_a_number(tmp_path: Path) -> None:
    def reads(value: str):
        def build(t: SyntheticTrace) -> None:
            t.ask("202")
            t.ask("207,2", f"207,2109,{value}")
        return build

    assert _rules(tmp_path / "int.mcap", reads("50")) == []
    assert _rules(tmp_path / "float.mcap", reads("12.5")) == []
    assert _rules(tmp_path / "text.mcap", reads("fast")) == ["FRM-002"]


P6 = "800.0,-240.0,120.0,180.0,0.0,45.0"


def test_a_speed_of_12_5_is_not_flagged(tmp_path: Path) -> None:
    def vision_points(t: SyntheticTrace) -> None:         # 1.8: the 8th value is a speed
        t.ask("101,1,0,0,0,0,0,0,0,0")
        t.ask("102,1", f"102,1100,1,1,0,{P6},1,12.5")

    def viz_plan(t: SyntheticTrace) -> None:              # 2.2: 210's speed after the tool ID
        t.ask("201,0,0,0,0,0,0,0")
        t.ask("210,2", f"210,2100,1,0,{P6},1,0,12.5")
        t.ask("202")

    assert _rules(tmp_path / "speed18.mcap", vision_points, profile="1.8") == []
    assert _rules(tmp_path / "speed22.mcap", viz_plan) == []


def test_a_tool_id_stays_an_integer(tmp_path: Path) -> None:
    def vision_points(t: SyntheticTrace) -> None:         # 2.2: the 8th value is a tool ID
        t.ask("101,1,0,0,0,0,0,0,0,0")
        t.ask("102,1", f"102,1100,1,1,0,{P6},1,0.5")

    assert _rules(tmp_path / "tool.mcap", vision_points) == ["FRM-002"]


def test_701_finishing_reply_is_judged_against_the_last_reported_pose(tmp_path: Path) -> None:
    zeros = ",".join(["0.0"] * 12)
    points = len(load_scene("demo").calibration)

    def loop(final: str | None):
        def build(t: SyntheticTrace) -> None:
            answer = t.ask(f"701,0,{zeros}")
            for i in range(points):
                reached = ",".join(answer.split(",")[3:])     # moved there; reports where it is
                answer = t.ask(f"701,1,{reached}", final if i == points - 1 else None)
            assert answer.split(",")[2] == "1"
        return build

    # The full demo scene compares every value, so the finishing pose is judged (VAL-005).
    assert _rules(tmp_path / "ok.mcap", loop(None), scene="demo", attach_scene=True) == []
    assert _rules(tmp_path / "zeros.mcap", loop(f"701,7101,1,{zeros}"), scene="demo", attach_scene=True) == \
        ["VAL-005"]
