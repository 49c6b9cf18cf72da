"""End to end over loopback: the mm_* library in the simulated ARCS runtime against the reference
vision system, recorded by the MCAP TraceWriter and read back."""
from __future__ import annotations

from arcsmm.conformance.protocol.clock import SimulatedClock
from arcsmm.conformance.trace.format import TraceMetadata
from arcsmm.conformance.trace.reader import open_trace
from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord, ProgramEventRecord
from arcsmm.conformance.trace.writer import TraceWriter
from arcsmm.conformance.arcs.runtime import ArcsRuntime

PROGRAM = """
require("mm_arcs")
mm_init_socket("192.168.1.50", 50000, 10)
mm_open_socket()
mm_start_vision(1, 0, 1)
N = mm_get_vis_data(1)
POSES = {}
for i = 1, N do POSES[i] = mm_get_pos(i) end
mm_close_socket()
"""


def test_library_against_reference_server_recorded_to_mcap(serve_scene, tmp_path):
    host, port = serve_scene()
    clock = SimulatedClock()
    path = tmp_path / "run.mcap"
    meta = TraceMetadata(source="simulator", vision_endpoint=f"{host}:{port}", clock="simulated")
    with TraceWriter(path, meta) as writer:
        outcome = ArcsRuntime((host, port), trace=writer, clock=clock).run(PROGRAM)
    assert outcome.status == "completed", outcome.message
    calls = [e for e in outcome.events if e["kind"] == "call"]
    fetch = next(e for e in calls if e["name"] == "mm_get_vis_data")
    assert fetch["g_mm_status"] == 1100 and fetch["result"][0] > 0
    assert next(e for e in calls if e["name"] == "mm_start_vision")["g_mm_status"] == 1102

    records = list(open_trace(str(path)).records())
    frames = [r for r in records if isinstance(r, FrameRecord)]
    assert frames[0].text.startswith("101,1,0,1,") and frames[1].text == "101,1102\r"
    assert all(f.conn == 1 for f in frames)
    assert [r.event for r in records if isinstance(r, ConnectionRecord)] == ["open", "close"]
    events = [r for r in records if isinstance(r, ProgramEventRecord)]
    assert [e.name for e in events if e.kind == "call"].count("mm_get_pos") == fetch["result"][0]
    # Causal order: the state reads that feed the 101 come before its request frame.
    order = [(type(r).__name__, getattr(r, "name", None)) for r in records]
    assert order.index(("ProgramEventRecord", "getToolPose")) < order.index(("FrameRecord", None))
