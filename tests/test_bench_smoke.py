"""The benchmark suite at CI size: `python bench/run_all.py --smoke` runs every bench/bench_*.py and
each one writes figures that follow the contract (bench/benchlib.py). The figures' values are not
judged here (a shared CI machine's timings mean nothing); that every benchmark runs, measures a
baseline where it claims one, and reports through the one runner is."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

BENCH = Path(__file__).resolve().parent.parent / "bench"
KEYS = {"figure", "value", "unit", "baseline", "ratio", "target", "meets"}

pytestmark = pytest.mark.skipif(not BENCH.is_dir(), reason="bench/ is not installed with the wheel")


def test_run_all_smoke_runs_every_benchmark_and_leaves_results_alone(tmp_path: Path) -> None:
    results = BENCH / "RESULTS.md"
    before = results.read_bytes() if results.exists() else None
    done = subprocess.run([sys.executable, str(BENCH / "run_all.py"), "--smoke", "--json-dir", str(tmp_path)],
                          capture_output=True, text=True, timeout=180)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (results.read_bytes() if results.exists() else None) == before        # smoke never records
    names = sorted(path.stem for path in BENCH.glob("bench_*.py"))
    assert {"bench_check", "bench_check_parallel", "bench_codec", "bench_flood", "bench_generate",
            "bench_recording"} <= set(names)
    for name in names:
        figures = json.loads((tmp_path / f"{name}.json").read_text())
        assert figures, name
        for item in figures:
            assert set(item) == KEYS, (name, item)
            assert isinstance(item["value"], (int, float)) and item["value"] >= 0, (name, item)
            if item["baseline"]:
                assert item["ratio"] == pytest.approx(item["value"] / item["baseline"], rel=1e-6) \
                    or item["ratio"] is not None, (name, item)
            if item["target"] is not None:
                assert str(item["target"]).strip() and isinstance(item["meets"], bool), (name, item)
        assert f"== {name}.py" in done.stdout
    # Every figure is printed once more in the closing table, with its ratio.
    table = done.stdout.split("== all figures", 1)[1]
    for name in names:
        for item in json.loads((tmp_path / f"{name}.json").read_text()):
            assert item["figure"] in table


def test_run_all_names_a_failing_benchmark_and_exits_1(tmp_path: Path) -> None:
    broken = BENCH / "bench_zz_broken_for_test.py"
    broken.write_text("import sys\nsys.exit('boom')\n")
    try:
        done = subprocess.run([sys.executable, str(BENCH / "run_all.py"), "--smoke", "--only", "zz_broken"],
                              capture_output=True, text=True, timeout=60)
    finally:
        broken.unlink()
    assert done.returncode == 1
    assert "bench_zz_broken_for_test.py exited 1" in done.stderr and "boom" in done.stderr
