"""Traces arcsmm writes are read back, message for message, by the TypeScript MCAP reader (@mcap/core).

An independent implementation from the npm registry (tests/node/, pinned by package-lock.json),
installed once with `npm ci` into a cache directory, then used offline. Skips only without node/npm.
"""
from __future__ import annotations

import base64
import fcntl
import hashlib
import json
import os
import shutil
import subprocess
import time
from pathlib import Path

import pytest
from mcap.records import Channel, Message
from mcap.stream_reader import StreamReader

from arcsmm.conformance.trace.format import METADATA_NAME, TraceMetadata
from arcsmm.conformance.trace.reader import open_trace
from arcsmm.conformance.trace.writer import TraceWriter
from arcsmm.conformance.protocol.clock import WallClock

from ..support.network import skip_if_offline

NODE_DIR = Path(__file__).parent / "node"
T0 = 1_700_000_000_000_000_000

pytestmark = [pytest.mark.network,   # the first run's `npm ci`; later runs use the cache offline
              pytest.mark.skipif(shutil.which("node") is None or shutil.which("npm") is None,
                                 reason="node and npm are not installed (Debian packages `nodejs`, `npm`)")]


def _cache_dir() -> Path:
    lock = (NODE_DIR / "package-lock.json").read_bytes()
    base = Path(os.environ.get("ARCSMM_NODE_CACHE") or Path.home() / ".cache" / "arcsmm" / "node")
    return base / hashlib.sha256(lock).hexdigest()[:16]


@pytest.fixture(scope="module")
def ts_reader() -> Path:
    """The reader script in a directory where `npm ci` installed its pinned dependencies."""
    target = _cache_dir()
    target.mkdir(parents=True, exist_ok=True)
    marker = target / ".installed"
    with open(target / ".lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # two test runs at once must not install over each other
        if not marker.exists():
            for name in ("package.json", "package-lock.json"):
                shutil.copyfile(NODE_DIR / name, target / name)
            proc = subprocess.run(["npm", "ci", "--no-audit", "--no-fund", "--prefer-offline"], cwd=target,
                                  capture_output=True, text=True, timeout=600)
            if proc.returncode != 0:
                skip_if_offline(proc.stdout + proc.stderr, "npm ci")
            assert proc.returncode == 0, f"npm ci failed in {target}:\n{proc.stderr[-3000:]}"
            marker.write_text(time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()))
        shutil.copyfile(NODE_DIR / "read_trace.mjs", target / "read_trace.mjs")  # the script may change
    return target / "read_trace.mjs"


def _read_ts(script: Path, trace: Path, mode: str = "both") -> dict:
    proc = subprocess.run(["node", str(script), str(trace), mode], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return json.loads(proc.stdout)


def _read_python(trace: Path) -> list[dict]:
    """Messages in file order, as the Python mcap library streams them (a cut file: up to the cut)."""
    channels: dict[int, str] = {}
    out = []
    with open(trace, "rb") as f:
        try:
            for record in StreamReader(f).records:
                if isinstance(record, Channel):
                    channels[record.id] = record.topic
                elif isinstance(record, Message):
                    out.append({"topic": channels[record.channel_id], "sequence": record.sequence,
                                "logTime": str(record.log_time), "publishTime": str(record.publish_time),
                                "data": base64.b64encode(record.data).decode()})
        except Exception:  # noqa: BLE001 - a cut file ends here
            pass
    return out


def _compare(script: Path, trace: Path) -> dict:
    ts = _read_ts(script, trace)
    py = _read_python(trace)
    assert py, "the Python side read no message"
    assert ts["streamed"]["messages"] == py
    # The indexed reader yields in log-time order (stable for ties), the summary path of the file.
    assert ts["indexed"]["messages"] == sorted(py, key=lambda m: int(m["logTime"]))
    assert ts["indexed"]["messageCount"] == len(py)
    assert ts["streamed"]["error"] is None and ts["streamed"]["done"]
    index = ts["indexed"]
    assert index["header"] == {"profile": "", "library": "arcsmm/0.1.0"}
    meta = open_trace(trace).metadata
    assert {"name": METADATA_NAME, "values": meta.to_dict()} in index["metadata"]
    # The format puts the metadata right after the header, before any chunk or message.
    assert ts["streamed"]["firstRecords"][:2] == ["Header", "Metadata"]
    for channel in index["channels"]:
        assert channel["messageEncoding"] == "json" and channel["schemaEncoding"] == "jsonschema"
    return ts


def test_every_record_kind_the_writer_makes(ts_reader: Path, tmp_path: Path) -> None:
    path = tmp_path / "all.mcap"
    with TraceWriter(path, TraceMetadata(source="synthetic", vision_endpoint="[::1]:50000"),
                     chunk_size=2048) as w:
        t = T0
        w.attach("scene.json", None, b'{"projects": []}', t)
        for conn in range(1, 4):
            w.connection(conn, "open", f"127.0.0.1:{40000 + conn}", t)
            for i in range(60):
                t += 1000
                w.frame(conn, "request", f"103,{conn},{i % 99 + 1}\r".encode(), t)
                w.frame(conn, "response", b"103,1107\r", t)  # same log time: a tie
                w.program_event({"conn": conn, "kind": "call", "name": "mm_switch_recipe", "args": [conn, i],
                                 "result": None, "g_mm_status": 1107, "error": None}, t)
            w.frame(conn, "request", b"102,\xff\xfe\r", t + 1)  # not ASCII: b64
            w.frame(conn, "response", b"102,10", t + 2, partial=True)
            w.flush()
            w.connection(conn, "reset" if conn == 2 else "close", f"127.0.0.1:{40000 + conn}", t + 3)
        w.finding("SEQ-001: a 101 for project 1 first", t + 4, level="ERROR", name="arcsmm check")
        w.attach("capture.pcap", None, bytes(range(256)) * 4, t + 5)
    ts = _compare(ts_reader, path)
    topics = {m["topic"] for m in ts["streamed"]["messages"]}
    assert topics == {"/mm/robot_to_vision", "/mm/vision_to_robot", "/mm/connection", "/arcs/event",
                      "/arcsmm/finding"}
    attachments = {a["name"]: a for a in ts["indexed"]["attachments"]}
    assert base64.b64decode(attachments["capture.pcap"]["data"]) == bytes(range(256)) * 4
    assert attachments["scene.json"]["mediaType"] == "application/json"
    b64_frames = [json.loads(base64.b64decode(m["data"])) for m in ts["streamed"]["messages"]
                  if m["topic"] == "/mm/robot_to_vision"]
    assert base64.b64decode(b64_frames[60]["b64"]) == b"102,\xff\xfe\r"


def test_a_recorded_trace_and_an_imported_capture(ts_reader: Path, tmp_path: Path) -> None:
    from arcsmm.conformance.net.client import RobotClient
    from arcsmm.conformance.capture.pcap_import import import_capture
    from arcsmm.conformance.capture.proxy import ProxyThread
    from arcsmm.conformance.scene_files import load_scene
    from arcsmm.conformance.net.server import ServerThread
    from arcsmm.conformance.vision.system import VisionSystem

    from ..support.captures import Conversation, pcap_file

    recorded = tmp_path / "recorded.mcap"
    with ServerThread(VisionSystem(load_scene("certification"), profile="2.2", clock=WallClock())) as server:
        writer = TraceWriter(recorded, TraceMetadata(source="recorder", vision_endpoint="127.0.0.1:50000"))
        assert server.address is not None   # the with block started it: it listens
        with ProxyThread(server.address, writer) as proxy:
            assert proxy.address is not None   # likewise
            with RobotClient(*proxy.address, timeout=5) as client:
                for request in (b"901\r", b"101,1,0,0,0,0,0,0,0,0\r", b"102,1\r", b"102,1\r"):
                    client.exchange(request)
            deadline = time.monotonic() + 5
            while proxy.proxy.stats.open_connections and time.monotonic() < deadline:
                time.sleep(0.01)
        writer.close()
    _compare(ts_reader, recorded)

    conv = Conversation(client="2001:db8::1", server="2001:db8::2")
    segments = conv.handshake() + conv.send(True, b"901\r") + conv.send(False, b"901,9100,1,1,1\r") \
        + conv.fin(True) + conv.fin(False)
    capture = pcap_file([(T0 + i * 1000, conv.packet(s)) for i, s in enumerate(segments)])
    imported = tmp_path / "imported.mcap"
    import_capture(capture, str(imported))
    ts = _compare(ts_reader, imported)
    assert base64.b64decode(ts["indexed"]["attachments"][0]["data"]) == capture


def test_a_trace_cut_short_streams_up_to_the_cut(ts_reader: Path, tmp_path: Path) -> None:
    """What a SIGKILL leaves (no summary, no footer) still streams in the TypeScript reader."""
    path = tmp_path / "cut.mcap"
    w = TraceWriter(path, TraceMetadata(source="recorder", vision_endpoint="127.0.0.1:50000"))
    for i in range(40):
        w.frame(1, "request", b"901\r", T0 + i)
        if i % 10 == 9:
            w.flush()
    w.flush()  # then the writer is never closed, as after a SIGKILL: no summary, no footer
    ts = _read_ts(ts_reader, path, "stream")
    assert ts["streamed"]["messages"] == _read_python(path)
    assert len(ts["streamed"]["messages"]) == 40
    assert not ts["streamed"]["done"]
