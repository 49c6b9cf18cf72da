"""`arcsmm run` and `arcsmm demo`: a job or program, executed end to end and summarised."""
from __future__ import annotations

import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest
import yaml

from arcsmm.cli import main
from arcsmm.conformance.report.checking import check_trace
from arcsmm.conformance.trace.reader import open_trace
from arcsmm.conformance.trace.records import FrameRecord, ProgramEventRecord

# Package data, not source paths: this file also runs against the installed wheel.
EXAMPLES = Path(str(resources.files("arcsmm.generator.examples")))
DATA = Path(str(resources.files("arcsmm.conformance.data")))


def request_codes(path: Path) -> list[int | None]:
    return [r.cmd for r in open_trace(path).records() if isinstance(r, FrameRecord) and r.direction == "request"]


def test_run_a_job_records_program_events_and_checks_the_trace(tmp_path, capsys):
    trace = tmp_path / "pick.mcap"
    assert main(["run", str(EXAMPLES / "vision_pick.yaml"), "--scene", "certification", "--trace", str(trace)]) == 0
    out = capsys.readouterr().out
    assert "picks      45" in out and "verdict    PASS" in out
    assert request_codes(trace) == [103, 501, 101, 601, 102, 102, 102]
    loaded = open_trace(trace)
    assert loaded.metadata.source == "simulator" and loaded.metadata.clock == "simulated"
    assert loaded.attachment("program.lua") is not None and loaded.attachment("scene.json") is not None
    kinds = {r.kind for r in loaded.records() if isinstance(r, ProgramEventRecord)}
    assert {"call", "motion", "io", "state"} <= kinds
    assert check_trace(trace).run.verdict == "PASS"


def test_run_stops_a_job_that_loops_forever_after_the_requested_cycles(tmp_path, capsys):
    trace = tmp_path / "viz.mcap"
    assert main(["run", str(EXAMPLES / "viz_path.yaml"), "--cycles", "3", "--trace", str(trace)]) == 0
    out = capsys.readouterr().out
    assert "stopped after 3 cycle(s)" in out
    assert request_codes(trace).count(205) == 3          # demo Viz path: one batch per cycle


def test_run_derives_a_scene_from_the_job_ids(tmp_path):
    job = yaml.safe_load((EXAMPLES / "vision_pick.yaml").read_text())
    job["vision"]["project_id"] = 42
    job["vision"]["recipe_id"] = 9
    path = tmp_path / "job.yaml"
    path.write_text(yaml.safe_dump(job))
    assert main(["run", str(path), "--trace", str(tmp_path / "t.mcap")]) == 0
    assert 102 in request_codes(tmp_path / "t.mcap")


def test_a_halt_the_job_asks_for_is_reported_not_a_crash(tmp_path, capsys):
    scene = yaml.safe_load((DATA / "scene_certification.yaml").read_text())
    scene["errors"] = [{"command": 101, "project": 1, "status": 1023}]
    scene_path = tmp_path / "scene.yaml"
    scene_path.write_text(yaml.safe_dump(scene))
    job = yaml.safe_load((EXAMPLES / "vision_pick.yaml").read_text())
    job["on_error"] = {"policy": "halt"}
    job_path = tmp_path / "job.yaml"
    job_path.write_text(yaml.safe_dump(job))
    code = main(["run", str(job_path), "--scene", str(scene_path), "--trace", str(tmp_path / "t.mcap")])
    out = capsys.readouterr().out
    assert code == 1                      # the job did not do its work: a CI job must not go green
    assert "halted by the job's on_error policy" in out
    verdict = next(line for line in out.splitlines() if line.startswith("verdict"))
    assert verdict.startswith("verdict    FAIL: the job halted: after it logged") and "(the trace: PASS)" in verdict
    assert 102 not in request_codes(tmp_path / "t.mcap")     # no fetch after the failed start


def test_a_program_that_stops_on_a_lua_error_fails_with_the_error_on_the_verdict_line(tmp_path, capsys):
    program = tmp_path / "p.lua"
    program.write_text('local sched = require("aubo").sched\nlocal _ENV = sched.select_robot(1)\n'
                       'local x = nil\nx.y = 1\n')
    assert main(["run", str(program), "-q", "--trace", str(tmp_path / "t.mcap")]) == 1
    verdict = next(line for line in capsys.readouterr().out.splitlines() if line.startswith("verdict"))
    assert verdict == ("verdict    FAIL: the program stopped on a Lua error: p.lua:4: attempt to index a nil "
                       "value (local 'x') (the trace: PASS)")


@pytest.mark.parametrize("outcome, trace, word, code", [
    ("completed", "PASS", "PASS", 0), ("stopped", "PASS", "PASS", 0), ("completed", "NON_STRICT", "NON_STRICT", 0),
    ("completed", "FAIL", "FAIL", 1), ("halted", "PASS", "FAIL", 1), ("error", "PASS", "FAIL", 1),
    ("halted", "FAIL", "FAIL", 1), ("completed", "ERROR", "ERROR", 3), ("error", "ERROR", "ERROR", 3),
])
def test_the_verdict_of_a_run_is_the_jobs(outcome, trace, word, code):
    """docs/contracts.md's table: outcome x trace verdict -> word, exit status."""
    from arcsmm.commands.run import job_verdict
    line, exit_code = job_verdict(outcome, trace, "why")
    assert line.split(":")[0] == word and exit_code == code
    assert ("why" in line) == (outcome in ("halted", "error") and trace != "ERROR")


def test_an_unplanned_halt_in_a_program_exits_1(tmp_path, capsys):
    program = tmp_path / "p.lua"
    program.write_text('local sched = require("aubo").sched\nlocal _ENV = sched.select_robot(1)\n'
                       'textmsg("about to stop")\nsched.halt()\n')
    assert main(["run", str(program), "--trace", str(tmp_path / "t.mcap")]) == 1
    assert "halted" in capsys.readouterr().out


def test_a_runaway_program_is_stopped_with_exit_3(tmp_path, capsys):
    program = tmp_path / "loop.lua"
    program.write_text("local n = 0\nwhile true do n = n + 1 end\n")
    assert main(["run", str(program), "--max-instructions", "200000", "--trace", str(tmp_path / "t.mcap")]) == 3
    assert "instruction" in capsys.readouterr().err


def test_a_runaway_whose_instructions_are_each_slow_is_stopped_by_the_wall_budget(tmp_path, capsys):
    # Each instruction copies 10 MB: a few thousand instructions, far from any instruction budget.
    program = tmp_path / "slow.lua"
    program.write_text('local s = string.rep("x", 10 * 2^20)\nfor i = 1, 1e9 do local _ = s:sub(2) end\n')
    assert main(["run", str(program), "--max-wall-seconds", "0.5", "--trace", str(tmp_path / "t.mcap")]) == 3
    assert "wall-time budget exceeded: more than 0.5 s" in capsys.readouterr().err


def test_a_run_on_the_simulated_clock_has_a_runaway_wall_limit_and_one_on_the_wall_clock_none():
    from arcsmm.commands.run import RUNAWAY_WALL_S, run_budgets
    assert run_budgets(None, None, realtime=False).max_wall_seconds == RUNAWAY_WALL_S
    assert run_budgets(None, None, realtime=True).max_wall_seconds is None
    assert run_budgets(5, 2.0, realtime=True).max_wall_seconds == 2.0 and run_budgets(5, None, False).max_instructions == 5


@pytest.mark.parametrize("content,needle", [
    ("arcsmm: 1\nname: bad name\nkind: vision_pick\n", "name"),
    ("arcsmm: 1\nname: ok\nkind: teleport\n", "kind"),
    ("[unclosed", "YAML"),
])
def test_run_refuses_a_bad_job_with_one_line_per_problem(tmp_path, capsys, content, needle):
    path = tmp_path / "job.yaml"
    path.write_text(content)
    assert main(["run", str(path), "--trace", str(tmp_path / "t.mcap")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    # Every problem of the spec, each FILE:LINE:COL: field: message (docs/job-spec.md).
    assert err and all(line.startswith(f"{path}:") for line in err)
    assert any(needle.lower() in line.lower() for line in err), err


def test_run_refuses_a_program_that_does_not_compile(tmp_path, capsys):
    program = tmp_path / "broken.lua"
    program.write_text("local x = = 1\n")
    assert main(["run", str(program), "--trace", str(tmp_path / "t.mcap")]) == 2
    assert "broken" in capsys.readouterr().err


@pytest.mark.slow
def test_demo_is_the_whole_pipeline(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "arcsmm", "demo"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "arcsmm-demo.lua").read_text().startswith("-- pick_parts")
    assert check_trace(tmp_path / "arcsmm-demo.mcap").run.verdict == "PASS"
    assert "verdict    PASS" in proc.stdout and "robot -> vision" in proc.stdout


@pytest.mark.slow
def test_a_stalled_in_process_server_does_not_change_the_verdict(tmp_path, capsys, monkeypatch):
    # The server thread not scheduled for 2.5 s after a 102 reached it (a loaded machine, SIGSTOP):
    # the run waits on the server's exact idle test, not a 2 s wall grace after which simulated
    # time jumped past the library's timeout (FRM-003, a FAIL).
    import time
    from arcsmm.conformance.net import server
    original = server._Connection.buffer_updated
    stalled: list[bool] = []

    def buffer_updated(self, nbytes):
        if not stalled and bytes(self._view[:3]) == b"102":
            stalled.append(True)
            time.sleep(2.5)
        return original(self, nbytes)

    monkeypatch.setattr(server._Connection, "buffer_updated", buffer_updated)
    trace = tmp_path / "t.mcap"
    code = main(["run", str(EXAMPLES / "vision_pick.yaml"), "--scene", "certification", "--trace", str(trace)])
    assert stalled and code == 0, capsys.readouterr()
    assert check_trace(trace).run.verdict == "PASS"


def test_an_unreachable_target_is_bad_input_before_the_program_runs(tmp_path, capsys):
    import socket
    with socket.socket() as s:          # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    trace = tmp_path / "t.mcap"
    code = main(["run", str(EXAMPLES / "vision_pick.yaml"), "--target", f"127.0.0.1:{port}", "--trace", str(trace)])
    err = capsys.readouterr().err
    assert code == 2
    assert err.strip().splitlines() == [f"arcsmm: error: --target 127.0.0.1:{port}: the program could not "
                                        f"connect (trace so far: {trace})"]


@pytest.mark.parametrize("kind", sorted(p.stem for p in EXAMPLES.glob("*.yaml")))
def test_every_example_job_passes_under_every_controller_variant_one_trace_each(kind, tmp_path, capsys):
    from arcsmm.conformance.arcs.variants import PRESETS
    job = EXAMPLES / f"{kind}.yaml"
    assert main(["run", str(job), "--controller", "all", "--trace", str(tmp_path / "t.mcap")]) == 0
    out = capsys.readouterr().out
    assert [line.split()[1] for line in out.splitlines() if line.startswith("controller")] == list(PRESETS)
    assert out.count("verdict    PASS") == len(PRESETS)
    assert sorted(p.name for p in tmp_path.glob("*.mcap")) == sorted(f"t.{v}.mcap" for v in PRESETS)


def test_an_unknown_controller_variant_is_one_line_and_exit_2(tmp_path, capsys):
    job = EXAMPLES / "vision_pick.yaml"
    assert main(["run", str(job), "--controller", "stirct", "--trace", str(tmp_path / "t.mcap")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown controller variant 'stirct'" in err and "Traceback" not in err


def test_run_split_every_writes_parts_that_each_check(tmp_path, capsys):
    trace = tmp_path / "viz.mcap"
    # 6 cycles of ~4.6 s simulated time, a part every 10 s of it: 3 parts, each begins with a cycle.
    assert main(["run", str(EXAMPLES / "viz_path.yaml"), "--cycles", "6", "--trace", str(trace),
                 "--split-every", "10s"]) == 0
    out = capsys.readouterr().out
    parts = [tmp_path / f"viz_{i:04d}.mcap" for i in range(3)]
    assert f"trace      {parts[0]} ... {parts[-1]} (3 files)" in out and "verdict    PASS" in out
    assert not trace.exists() and not (tmp_path / "viz_0003.mcap").exists()
    codes = []
    for part in parts:
        assert open_trace(part).attachment("program.lua") is not None
        assert check_trace(part).run.verdict == "PASS"
        codes += request_codes(part)
    assert codes.count(205) == 6


def test_a_split_run_is_judged_as_one_conversation(tmp_path, capsys):
    """vision_pick split every 10 s cuts its 102 fetch from the 101 before it: each part judged alone
    fails (a fetch with no start), the run and `check --series` judge them together and pass."""
    trace = tmp_path / "pick.mcap"
    assert main(["run", str(EXAMPLES / "vision_pick.yaml"), "-q", "--trace", str(trace),
                 "--split-every", "10"]) == 0
    out = capsys.readouterr().out
    parts = sorted(tmp_path.glob("pick_*.mcap"))
    assert len(parts) >= 2 and "verdict    PASS" in out
    assert "FAIL" in {check_trace(part).run.verdict for part in parts}        # alone, a part lacks its start
    assert main(["check", "--series", *map(str, parts)]) == 0
    assert "summary: PASS 1 (1 run)" in capsys.readouterr().out
    assert main(["check", *map(str, parts)]) == 1


def test_quiet_on_the_wall_clock_a_terminal_gets_one_rewritten_status_line():
    """run -q against a target: each mm_* call rewrites one line on the terminal (the retries of a
    job whose vision system does not answer show), and it is cleared before the summary."""
    import io

    from arcsmm.commands.program_log import ProgramLog
    status = io.StringIO()
    log = ProgramLog(0, out=None, progress=False, status=status)
    log.event({"kind": "call", "name": "mm_start_vision", "g_mm_status": 3099, "error": "timeout"}, 10_000_000_000)
    log.event({"kind": "call", "name": "mm_start_vision", "g_mm_status": 3099, "error": "timeout"}, 20_000_000_000)
    log.event({"kind": "log", "args": ["retrying"]}, 20_000_000_000)
    log.done()
    assert status.getvalue() == ("\r\x1b[2K  +10.000 s  [mm_start_vision → 3099 (timeout)]"
                                 "\r\x1b[2K  +20.000 s  [mm_start_vision → 3099 (timeout)]\r\x1b[2K")
    assert list(log.last) == ["  +20.000 s  retrying"]
