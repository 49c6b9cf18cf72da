"""`arcsmm run` for a person watching: the Foxglove channels of its trace, and what it prints live.

One real run of the sample pick job (generated program, real Lua, loopback server, real MCAP)
read back with the ``mcap`` library: the viewing channels carry Foxglove's published schemas and
every message on them is valid against those schemas, in metres with unit quaternions, and agrees
with the program events it was made from. Then the live log, -q, a halting job, and a wall-clock
run against --target, which shows its progress as it goes.
"""
from __future__ import annotations

import json
import math
import textwrap
from importlib import resources
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml
from mcap.reader import make_reader

from arcsmm.cli import main
from arcsmm.conformance.report.checking import check_trace
from arcsmm.conformance.trace.synthetic import SyntheticTrace

EXAMPLES = Path(str(resources.files("arcsmm.generator.examples")))
FOXGLOVE = Path(str(resources.files("arcsmm.conformance.trace"))) / "foxglove"
VIEWS = {"/arcs/log": "foxglove.Log", "/arcs/tcp_pose": "foxglove.PoseInFrame",
         "/mm/targets": "foxglove.PosesInFrame"}
FILES = {"foxglove.Log": "Log.json", "foxglove.PoseInFrame": "PoseInFrame.json",
         "foxglove.PosesInFrame": "PosesInFrame.json"}


def read_mcap(path: Path) -> tuple[dict, dict[str, list[dict]]]:
    """(topic → (schema name, schema encoding, message encoding, schema bytes), topic → messages)."""
    channels: dict = {}
    messages: dict[str, list[dict]] = {}
    with open(path, "rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages(log_time_order=False):
            assert schema is not None, channel.topic   # every channel is written with its schema
            channels[channel.topic] = (schema.name, schema.encoding, channel.message_encoding, schema.data)
            messages.setdefault(channel.topic, []).append(json.loads(message.data))
    return channels, messages


@pytest.fixture(scope="module")
def pick_run(tmp_path_factory):
    """The sample pick job on the demo scene (7 picks), quiet."""
    trace = tmp_path_factory.mktemp("run") / "pick.mcap"
    assert main(["run", str(EXAMPLES / "vision_pick.yaml"), "-q", "--trace", str(trace)]) == 0
    return trace


def test_the_viewing_channels_carry_foxgloves_published_schemas(pick_run):
    channels, _ = read_mcap(pick_run)
    for topic, name in VIEWS.items():
        schema_name, schema_encoding, message_encoding, data = channels[topic]
        assert (schema_name, schema_encoding, message_encoding) == (name, "jsonschema", "json")
        assert data == (FOXGLOVE / FILES[name]).read_bytes()      # the published file, unchanged


def test_every_message_on_the_viewing_channels_is_valid_against_its_schema(pick_run):
    channels, messages = read_mcap(pick_run)
    for topic in VIEWS:
        schema = json.loads(channels[topic][3])
        validator = jsonschema.validators.validator_for(schema, default=jsonschema.Draft202012Validator)(schema)
        assert messages[topic]
        for message in messages[topic]:
            validator.validate(message)
            # Foxglove's schemas require nothing; its panels need every field, so all are there.
            assert set(message) == set(schema["properties"])
            assert set(message["timestamp"]) == {"sec", "nsec"} and 0 <= message["timestamp"]["nsec"] < 10**9


def _unit(orientation: dict) -> float:
    return math.sqrt(sum(orientation[k] ** 2 for k in "xyzw"))


def _quaternion_matrix(q: dict) -> np.ndarray:
    x, y, z, w = (q[k] for k in "xyzw")
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _rpy_matrix(a: float, b: float, c: float) -> np.ndarray:
    """R = Rz(c)·Ry(b)·Rx(a): ARCS RPY and the wire's sxyz alike (docs/mm-library.md)."""
    ca, sa, cb, sb, cc, sc = math.cos(a), math.sin(a), math.cos(b), math.sin(b), math.cos(c), math.sin(c)
    rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rz = np.array([[cc, -sc, 0], [sc, cc, 0], [0, 0, 1]])
    return rz @ ry @ rx


def test_poses_are_in_the_base_frame_in_metres_with_unit_quaternions(pick_run):
    _, messages = read_mcap(pick_run)
    events = messages["/arcs/event"]
    poses = [m["pose"] for m in messages["/arcs/tcp_pose"]]
    assert {m["frame_id"] for m in messages["/arcs/tcp_pose"] + messages["/mm/targets"]} == {"base"}
    # One TCP pose per motion; a moveLine's ends where it was sent (ARCS units: metres already).
    motions = [e for e in events if e["kind"] == "motion"]
    assert len(poses) == len(motions)
    lines = [(e["args"][0], pose) for e, pose in zip(motions, poses) if e["name"] == "moveLine"]
    assert lines
    for target, pose in lines:
        assert [pose["position"][k] for k in "xyz"] == pytest.approx(target[:3], abs=1e-6)
        assert np.allclose(_quaternion_matrix(pose["orientation"]), _rpy_matrix(*target[3:6]), atol=1e-6)
    assert all(abs(_unit(p["orientation"]) - 1.0) < 1e-9 for p in poses)
    # Targets: each pose the program read (mm, deg) in metres; the last message holds them all.
    read = [e["result"][0] for e in events if e["kind"] == "call" and e["name"] == "mm_get_pos"]
    assert len(read) == 7
    last = messages["/mm/targets"][-1]["poses"]
    assert len(last) == len(read)
    for pose, wire in zip(last, read):
        assert [pose["position"][k] for k in "xyz"] == pytest.approx([v / 1000 for v in wire[:3]])
        assert abs(_unit(pose["orientation"]) - 1.0) < 1e-9
        angles = [math.radians(v) for v in wire[3:6]]
        assert np.allclose(_quaternion_matrix(pose["orientation"]), _rpy_matrix(*angles), atol=1e-9)


def test_the_log_channel_holds_the_programs_lines_as_foxglove_log(pick_run):
    _, messages = read_mcap(pick_run)
    lines = [e["args"][0] for e in messages["/arcs/event"] if e["kind"] == "log"]
    logs = messages["/arcs/log"]
    assert [m["message"] for m in logs] == lines and lines
    assert {m["level"] for m in logs} == {2} and {m["name"] for m in logs} == {"textmsg"}  # INFO


def _with_foreign_views(source: Path, out: Path) -> None:
    """A copy of ``source`` with the viewing channels added as another tool might write them:
    wrong schema names, another encoding, bytes that are not JSON."""
    from mcap.writer import Writer
    with open(source, "rb") as stream, open(out, "wb") as sink:
        reader = make_reader(stream)
        header = reader.get_header()
        writer = Writer(sink)
        writer.start(profile=header.profile, library=header.library)
        for record in reader.iter_metadata():
            writer.add_metadata(record.name, record.metadata)
        bogus = writer.register_schema(name="not.Foxglove", encoding="protobuf", data=b"\x00")
        views = [writer.register_channel(topic, "cbor", bogus) for topic in VIEWS]
        ids: dict[int, int] = {}
        for index, (schema, channel, message) in enumerate(reader.iter_messages(log_time_order=False)):
            if channel.id not in ids:
                assert schema is not None, channel.topic   # a trace's every channel has its schema
                schema_id = writer.register_schema(schema.name, schema.encoding, schema.data)
                ids[channel.id] = writer.register_channel(channel.topic, channel.message_encoding, schema_id)
            writer.add_message(ids[channel.id], message.log_time, message.data, message.publish_time,
                               message.sequence)
            writer.add_message(views[index % 3], message.log_time, b"\xff not json", message.publish_time, index + 1)
        writer.finish()


def test_the_checker_ignores_the_viewing_channels(tmp_path):
    plain, viewed = tmp_path / "plain.mcap", tmp_path / "viewed.mcap"
    with SyntheticTrace(plain) as t:
        t.open()
        t.ask("101,1,0,0,0,0,0,0,0,0")
        t.close()
    _with_foreign_views(plain, viewed)
    assert set(read_mcap_topics(viewed)) - set(read_mcap_topics(plain)) == set(VIEWS)
    expected, observed = check_trace(plain).run, check_trace(viewed).run
    assert observed.verdict == expected.verdict == "PASS"
    assert [(f.rule, f.verdict) for f in observed.findings] == [(f.rule, f.verdict) for f in expected.findings]


def read_mcap_topics(path: Path) -> list[str]:
    with open(path, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None   # both files are written with a summary section
    return [channel.topic for channel in summary.channels.values()]


# --- what the terminal shows -------------------------------------------------------------------

def test_the_programs_log_is_shown_live_with_the_simulated_time_and_hidden_by_q(tmp_path, capsys):
    job = str(EXAMPLES / "vision_pick.yaml")
    assert main(["run", job, "--trace", str(tmp_path / "a.mcap")]) == 0
    out = capsys.readouterr().out
    log, summary = out.split("program    ", 1)
    lines = log.splitlines()
    assert lines[0] == "   +0.000 s  pick_parts: start: Bin picking, Mech-Vision project 1"
    times = [float(line.split()[0]) for line in lines]
    assert times == sorted(times) and times[-1] > 30          # simulated seconds, the pick takes ~41 s
    assert "verdict    PASS" in summary and "HALTED" not in summary
    assert main(["run", job, "-q", "--trace", str(tmp_path / "b.mcap")]) == 0
    assert capsys.readouterr().out.startswith("program    pick_parts")


def test_a_halting_job_says_so_in_its_summary_and_verdict(tmp_path, capsys):
    job = yaml.safe_load((EXAMPLES / "vision_pick.yaml").read_text())
    job["vision"]["project_id"] = 9                 # the demo scene has no project 9: 103 answers 1011
    path = tmp_path / "halt.yaml"
    path.write_text(yaml.safe_dump(job))
    assert main(["run", str(path), "-q", "--scene", "demo", "--trace", str(tmp_path / "h.mcap")]) == 1
    out = capsys.readouterr().out
    assert "halted by the job's on_error policy" in out
    assert ("verdict    FAIL: the job halted: after it logged 'pick_parts: no retries left: halting' "
            "(the trace: PASS)") in out
    last_log = out[out.index("last log"):out.index("cycles")]
    assert "103 switch recipe failed: status 1011 (project ID does not exist)" in last_log
    assert "no retries left: halting" in last_log


def test_a_run_against_a_target_shows_its_progress(tmp_path, capsys):
    from arcsmm.conformance.net.server import ServerThread
    from arcsmm.conformance.protocol.clock import WallClock
    from arcsmm.conformance.scene_files import load_scene
    from arcsmm.conformance.vision.system import VisionSystem
    program = tmp_path / "p.lua"
    program.write_text(textwrap.dedent("""\
        local sched = require("aubo").sched
        local _ENV = sched.select_robot(1)
        require("mm_arcs")
        mm_init_socket("192.168.10.20", 50000, 2)
        mm_open_socket()
        mm_start_vision(1, 0, 0, nil)
        textmsg("vision started")
        mm_close_socket()
        """))
    server = ServerThread(VisionSystem(load_scene("demo"), profile="2.2", clock=WallClock()), "127.0.0.1", 0)
    host, port = server.start()
    try:
        code = main(["run", str(program), "--target", f"{host}:{port}", "--trace", str(tmp_path / "t.mcap")])
    finally:
        server.stop()
    out = capsys.readouterr().out
    assert code == 0
    progress = [line.split(None, 2)[2] for line in out.split("program    ")[0].splitlines()]
    assert progress[:2] == ["[mm_init_socket → 0]", f"[connection 1 open: {host}:{port}]"]
    assert progress[2:] == ["[mm_open_socket → 0]", "[mm_start_vision → 1102]", "vision started",
                            f"[connection 1 close: {host}:{port}]", "[mm_close_socket → 1102]"]


def test_check_annotate_keeps_the_viewing_channels(pick_run, tmp_path, capsys):
    annotated = tmp_path / "annotated.mcap"
    assert main(["check", str(pick_run), "--annotate", str(annotated), "--no-progress"]) in (0, 1)
    capsys.readouterr()
    channels, messages = read_mcap(pick_run)
    channels_after, messages_after = read_mcap(annotated)
    for topic in VIEWS:
        assert channels_after[topic] == channels[topic]          # the same published schema
        assert messages_after[topic] == messages[topic]          # every message, in order
