"""`replay --against`: a trace recorded against the certification scene, played to live vision systems
over loopback — the same scene passes, a different scene fails under the rule of each difference."""
from __future__ import annotations

import json
import time
import socket
from pathlib import Path

import pytest
from mcap.reader import make_reader

from arcsmm.conformance.check.findings import FAIL, PASS, TRUNCATED
from arcsmm.conformance.report.checking import check_trace
from arcsmm.conformance.replay.session import AgainstOptions, replay_against
from arcsmm.conformance.net.client import TargetUnreachable
from arcsmm.conformance.trace.reader import TraceRefused, open_trace
from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord
from arcsmm.conformance.vision.system import VisionSystem
from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.protocol.clock import WallClock

from ..support.replay_traces import (
    LONG_LIVED,
    PER_COMMAND,
    SilentOn,
    first_point_nudged,
    only_recipe_1,
    record,
    requests_of,
    serve,
    thirty_points,
    variant,
)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    return record(tmp_path_factory.mktemp("replay") / "certification.mcap")


def _against(path: Path, scene, out: str | None = None, fast: bool = True, **options):
    thread = serve(VisionSystem(scene, clock=WallClock()))
    try:
        assert thread.address is not None   # serve() started it: it listens
        host, port = thread.address
        return replay_against(path, AgainstOptions(host, port, fast=fast, **options), out)
    finally:
        thread.stop()


def _failing(run) -> set[str]:
    return {rule for rule, result in run.rule_results.items() if result == FAIL}


def test_the_same_scene_passes(recorded):
    result = _against(recorded, load_scene("certification"))
    assert result.run.verdict == PASS, [f.to_dict() for f in result.run.findings]
    assert result.run.findings == []
    assert result.run.rule_results["STS-004"] == PASS and result.run.rule_results["VAL-005"] == PASS


def test_thirty_points_instead_of_45_fail_idx_003_then_sts_004(recorded):
    result = _against(recorded, variant(thirty_points))
    run = result.run
    assert run.verdict == FAIL
    assert _failing(run) == {"IDX-003", "STS-004"}
    by_rule = {f.rule: f for f in run.findings}
    # the second batch ends the fetch (10 points, all-sent 1) where the recording promised more ...
    assert by_rule["IDX-003"].expected.startswith("all-sent 0 (recorded 102,1100,0,20,")
    assert by_rule["IDX-003"].observed.startswith("all-sent 1 (102,1100,1,10,")
    # ... and the third fetch finds nothing left
    assert by_rule["STS-004"].observed == "status 1002 (102,1002)"
    assert all(f.side == "vision" and f.channel == "/mm/vision_to_robot" for f in run.findings)
    assert len(run.findings) == 2   # one observation, one finding: the checker's model agrees, not repeated


def test_a_missing_recipe_fails_sts_004_only(recorded):
    run = _against(recorded, variant(only_recipe_1)).run
    assert _failing(run) == {"STS-004"}
    (finding,) = run.findings
    assert finding.expected.startswith("status 1107") and finding.observed == "status 1012 (103,1012)"
    assert finding.conn == 1 and finding.sequence == 2


def test_a_nudged_point_fails_exactly_and_passes_within_a_tolerance(recorded):
    scene = variant(first_point_nudged)
    exact = _against(recorded, scene).run
    assert _failing(exact) == {"VAL-005"}
    assert exact.findings[0].expected.startswith("point 1 pose")
    assert _against(recorded, scene, tolerance=0.001).run.verdict == FAIL
    loose = _against(recorded, scene, tolerance=0.01).run
    assert loose.verdict == PASS, [f.to_dict() for f in loose.findings]


def test_a_vision_system_that_never_answers_a_fetch_fails_frm_003_and_the_replay_goes_on(recorded):
    thread = serve(SilentOn(VisionSystem(load_scene("certification"), clock=WallClock()), b"105"))
    try:
        host, port = thread.address
        run = replay_against(recorded, AgainstOptions(host, port, fast=True, timeout=0.3)).run
    finally:
        thread.stop()
    assert "FRM-003" in _failing(run)
    frm = [f for f in run.findings if f.rule == "FRM-003"]
    assert len(frm) == 1 and frm[0].channel == "/mm/robot_to_vision"
    assert "105,1103" in frm[0].expected and "no complete response within 0.3 s" in frm[0].observed
    # the rest of the recorded connection went over a new one, as a robot library reconnects
    assert run.frames > 2 * (len(LONG_LIVED) - 2)


def test_a_target_that_answers_nothing_stops_the_replay_after_three_requests(recorded):
    # It accepts and never answers: every request would cost its timeout, for hours on a long trace.
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(64)
        host, port = listener.getsockname()
        started = time.monotonic()
        outcome = replay_against(recorded, AgainstOptions(host, port, fast=True, timeout=0.2))
    run = outcome.run
    assert time.monotonic() - started < 5.0
    assert [f.rule for f in run.findings if f.verdict == FAIL].count("FRM-003") == 3
    total = len(list(requests_of(recorded)))
    (note,) = [n for n in outcome.notes if n.startswith("replay stopped")]
    assert note == (f"replay stopped: {host}:{port} answered none of 3 requests in a row within 0.2 s; "
                    f"{total - 3} later recorded request(s) not sent")


def test_the_new_trace_keeps_the_connection_pattern_and_the_scene(recorded, tmp_path):
    out = tmp_path / "new.mcap"
    result = _against(recorded, load_scene("certification"), out=str(out))
    assert result.trace_path == str(out)
    trace = open_trace(out)
    assert trace.metadata.source == "replay" and not trace.truncated
    assert json.loads(trace.attachment("scene.json").data) == json.loads(open_trace(recorded).attachment(
        "scene.json").data)
    assert list(requests_of(out)) == list(requests_of(recorded))
    opened = [r.conn for r in trace.records() if isinstance(r, ConnectionRecord) and r.event == "open"]
    assert opened == [1, 2, 3]     # one long-lived connection, then one per command, as recorded
    responses = [r.data for r in trace.records() if isinstance(r, FrameRecord) and r.direction == "response"]
    assert len(responses) == len(LONG_LIVED) + len(PER_COMMAND)


def test_recorded_pauses_are_kept_unless_fast(tmp_path):
    path = record(tmp_path / "paused.mcap", pause_before={4: 0.3})
    thread = serve(VisionSystem(load_scene("certification"), clock=WallClock()))
    try:
        host, port = thread.address
        pauses: list[float] = []
        replay_against(path, AgainstOptions(host, port), sleep=pauses.append)
        assert max(pauses) == pytest.approx(0.3, abs=0.1)
        fast: list[float] = []
        replay_against(path, AgainstOptions(host, port, fast=True), sleep=fast.append)
        assert fast == []
    finally:
        thread.stop()


def test_a_truncated_trace_replays_what_was_salvaged_and_says_so(tmp_path):
    # A pause longer than the recorder's flush interval before the last long-lived request: the
    # trace then has (at least) two chunks, and the cut below loses only what came after it.
    recorded = record(tmp_path / "paused.mcap", pause_before={len(LONG_LIVED) - 1: 0.8})
    frames = list(open_trace(recorded).frames())
    last_request = [r for r in frames if r.direction == "request"][-1]
    with open(recorded, "rb") as raw:
        chunks = make_reader(raw).get_summary().chunk_indexes
    holding = max((c for c in chunks if c.message_start_time <= last_request.log_time),
                  key=lambda c: c.chunk_start_offset)
    cut = tmp_path / "cut.mcap"
    # cut inside the chunk that holds the last request (of the last per-command connection): lost
    cut.write_bytes(recorded.read_bytes()[: holding.chunk_start_offset + 30])
    result = _against(cut, load_scene("certification"))
    run = result.run
    assert run.truncated and run.verdict == TRUNCATED
    assert run.findings[0].rule == "TRC-003" and "salvaged" in run.findings[0].observed
    assert any("truncated" in note for note in result.notes)
    # What survives: the exchanges whose answer lies in the chunks before the cut one (flushes are
    # coalesced, so a chunk may hold several connections' exchanges).
    salvaged = sum(1 for r in frames if r.direction == "response" and r.log_time < holding.message_start_time)
    assert 0 < salvaged < len(LONG_LIVED) + len(PER_COMMAND)
    assert run.frames == 2 * salvaged and f"the {salvaged} exchange(s)" in run.findings[0].observed


def test_a_damaged_trace_replays_what_could_be_read_and_fails_trc_001_as_check_does(recorded, tmp_path):
    # One byte flipped inside the first chunk's records: its CRC no longer matches (trace-format.md).
    with open(recorded, "rb") as raw:
        first = min(make_reader(raw).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    data = bytearray(recorded.read_bytes())
    data[first.chunk_start_offset + first.chunk_length - 8] ^= 0x01
    damaged = tmp_path / "damaged.mcap"
    damaged.write_bytes(bytes(data))
    checked = check_trace(damaged).run
    assert checked.rule_results["TRC-001"] == FAIL
    result = _against(damaged, load_scene("certification"))
    assert result.run.rule_results["TRC-001"] == FAIL and result.run.verdict == FAIL
    assert [f.observed for f in result.run.findings if f.rule == "TRC-001"] == \
        [f.observed for f in checked.findings if f.rule == "TRC-001"]


def test_an_unreachable_target_is_refused_before_any_trace_is_written(recorded, tmp_path):
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    out = tmp_path / "never.mcap"
    with pytest.raises(TargetUnreachable, match=f"cannot connect to 127.0.0.1:{port}"):
        replay_against(recorded, AgainstOptions("127.0.0.1", port, fast=True), str(out))
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_a_file_that_is_not_a_trace_is_refused(tmp_path):
    bogus = tmp_path / "notes.mcap"
    bogus.write_text("not an mcap file\n")
    with pytest.raises(TraceRefused, match="TRC-001"):
        replay_against(bogus, AgainstOptions("127.0.0.1", 9, fast=True))
