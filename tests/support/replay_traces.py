"""Traces and servers for the replay tests: a conversation recorded against the certification scene,
scene variants that answer it differently, and a vision system that stays silent on one command."""
from __future__ import annotations

import copy
import json
import time
from pathlib import Path
from typing import Callable, Iterator

from arcsmm.conformance.net.client import RobotClient
from arcsmm.conformance.vision.scene import Scene, scene_from_document
from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.net.server import ServerThread, format_address
from arcsmm.conformance.trace.format import TraceMetadata
from arcsmm.conformance.trace.writer import TraceWriter
from arcsmm.conformance.vision.system import VisionSystem
from arcsmm.conformance.protocol.clock import WallClock

ZEROS = ",".join(["0"] * 6)

# One long-lived connection with a Mech-Vision cycle of each kind and a Mech-Viz cycle, all conforming.
LONG_LIVED = [
    b"901\r", b"103,1,2\r", f"101,1,0,0,{ZEROS}\r".encode(), b"601\r",
    b"102,1\r", b"102,1\r", b"102,1\r",                        # 45 points: 20 + 20 + 5
    f"101,3,0,0,{ZEROS}\r".encode(), b"105,3,1\r", b"106,3,1\r",
    b"202\r", b"207,2\r", f"201,0,{ZEROS}\r".encode(), b"204,3,2\r", b"203,1,1\r",
    b"205,2\r", b"205,2\r", b"206,1\r", b"202\r",
]
# Then the per-command pattern of older robot libraries: one connection per request.
PER_COMMAND = [f"101,2,0,0,{ZEROS}\r".encode(), b"102,2\r"]


def certification_document() -> dict:
    return json.loads(load_scene("certification").to_json())


def variant(change: Callable[[dict], None]) -> Scene:
    """The certification scene with ``change`` applied to its document."""
    doc = copy.deepcopy(certification_document())
    change(doc)
    return scene_from_document(doc, "variant")


def thirty_points(doc: dict) -> None:
    doc["projects"]["1"]["results"]["objects"] = doc["projects"]["1"]["results"]["objects"][:30]


def only_recipe_1(doc: dict) -> None:
    doc["projects"]["1"]["recipes"] = [1]


def first_point_nudged(doc: dict) -> None:
    """Object 1 moved 0.004 mm along x and turned ~0.005 deg about z: within a tolerance of 0.01."""
    obj = doc["projects"]["1"]["results"]["objects"][0]
    x, y, z, qw, qx, qy, qz = obj["pose"]
    half = 0.0025 * 3.141592653589793 / 180.0
    # q * (cos h, 0, 0, sin h): a small extra turn about the object's z axis.
    cw, sz = 1.0 - half * half / 2.0, half
    obj["pose"] = [x + 0.004, y, z, qw * cw - qz * sz, qx * cw + qy * sz, qy * cw - qx * sz, qz * cw + qw * sz]


class SilentOn:
    """The reference vision system, except that it never answers one command (a hung fetch)."""

    def __init__(self, system: VisionSystem, cmd: bytes) -> None:
        self.system = system
        self.prefix = cmd + b","

    def handle_frame(self, frame: bytes) -> bytes:
        if frame.startswith(self.prefix):
            return b""
        return self.system.handle_frame(frame)


def serve(handler) -> ServerThread:
    thread = ServerThread(handler, "127.0.0.1", 0)
    thread.start()
    return thread


def record(path: Path, scene: Scene | str = "certification", long_lived: list[bytes] = LONG_LIVED,
           per_command: list[bytes] = PER_COMMAND, pause_before: dict[int, float] | None = None) -> Path:
    """Record a conversation with the Python robot client against the reference vision system
    (the server writes the trace, with scene.json attached, as `arcsmm serve --trace` does)."""
    scene = load_scene(scene) if isinstance(scene, str) else scene
    thread = serve(VisionSystem(scene, clock=WallClock()))
    assert thread.address is not None   # serve() started it: it listens
    host, port = thread.address
    writer = TraceWriter(path, TraceMetadata(source="server", vision_endpoint=format_address(host, port)))
    writer.attach("scene.json", None, scene.to_json().encode("utf-8"), time.time_ns())
    thread.attach_trace(writer)
    try:
        with RobotClient(host, port, timeout=5) as client:
            for index, request in enumerate(long_lived):
                if pause_before and index in pause_before:
                    time.sleep(pause_before[index])
                client.exchange(request)
        with RobotClient(host, port, timeout=5, per_command=True) as client:
            for request in per_command:
                client.exchange(request)
        _settle(thread)
    finally:
        thread.stop()
        writer.close()
    return path


def _settle(thread: ServerThread) -> None:
    """Wait (bounded) until the server has seen every connection close, so the trace has them."""
    deadline = time.monotonic() + 5
    while thread.server.stats.open_connections and time.monotonic() < deadline:
        time.sleep(0.01)


def requests_of(path: Path) -> Iterator[tuple[int, bytes]]:
    from arcsmm.conformance.trace.reader import open_trace
    from arcsmm.conformance.trace.records import FrameRecord
    for record in open_trace(path).records():
        if isinstance(record, FrameRecord) and record.direction == "request":
            yield record.conn, record.data
