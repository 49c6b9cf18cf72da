"""What the checker accepts as a number where protocol.md has a number of either kind (207's value,
a speed) and what the reference model answers 701's finishing reply with, judged over synthetic traces."""
from __future__ import annotations

from pathlib import Path

from arcsmm.conformance.synthetic_trace import SyntheticTrace
from arcsmm.conformance.trace_check import check_trace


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
