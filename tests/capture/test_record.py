"""`arcsmm record`: the proxy relays unchanged and the trace equals, byte for byte, what each side sent.

Between the simulated vision system (ServerThread) and the Python robot client, over loopback; the
CLI runs as a real subprocess for the ready line, SIGTERM (nothing lost) and SIGKILL (<= 1 s lost).
"""
from __future__ import annotations

import os
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from collections import defaultdict
from pathlib import Path

import pytest

from arcsmm.conformance.net.client import ClientError, RobotClient
from arcsmm.conformance.protocol.framing import FrameSplitter
from arcsmm.conformance.capture.proxy import ProxyThread
from arcsmm.conformance.net.server import ServerThread
from arcsmm.conformance.trace.format import TraceMetadata
from arcsmm.conformance.trace.reader import open_trace
from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord
from arcsmm.conformance.trace.writer import TraceWriter
from arcsmm.conformance.protocol.clock import WallClock

from ..support.fairness import FLOOD, cycle_latencies, flood_p99_bound, p99, start_flood, stop

REQUESTS = [
    b"901\r",
    b"101,1,0,0,0,0,0,0,0,0\r",
    b"102,1\r",
    b"103,1,2\r",
    b"999,1\r",          # unknown command: answered 999,3001
    b"abc\r",            # garbage: answered 0,3002
    b"101,1,0,0,0,0,0,0,0,0\r",
    b"102,1\r",
]


def _vision_system():
    """The reference vision system once it exists; a stand-in that answers `<cmd>,1102` until then
    (the proxy is judged on bytes, not on what the answers mean)."""
    try:
        from arcsmm.conformance.scene_files import load_scene
        from arcsmm.conformance.vision.system import VisionSystem
        return VisionSystem(load_scene("certification"), profile="2.2", clock=WallClock())
    except ImportError:
        class Echo:
            def handle_frame(self, frame: bytes) -> bytes:
                first = frame.split(b",", 1)[0].strip(b"\r")
                return (first if first.isdigit() else b"0") + b",1102\r"
        return Echo()


def _metadata(source: str, endpoint: str) -> TraceMetadata:
    return TraceMetadata(source=source, vision_endpoint=endpoint)


def _wait(predicate, timeout: float = 5.0) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError("condition not reached in time")
        time.sleep(0.01)


def _per_conn(path: Path) -> tuple[dict[int, dict[str, bytes]], dict[int, list[str]], list]:
    """(conn -> direction -> concatenated bytes, conn -> connection events, all records)."""
    trace = open_trace(path)
    streams: dict[int, dict[str, bytes]] = defaultdict(lambda: {"request": b"", "response": b""})
    events: dict[int, list[str]] = defaultdict(list)
    records = list(trace.records())
    for record in records:
        if isinstance(record, FrameRecord):
            streams[record.conn][record.direction] += record.data
        elif isinstance(record, ConnectionRecord):
            events[record.conn].append(record.event)
    return streams, events, records


@pytest.fixture
def server(tmp_path: Path):
    """The simulated vision system with its own trace (what the server saw and answered)."""
    writer = TraceWriter(tmp_path / "server.mcap", _metadata("server", "127.0.0.1:50000"))
    thread = ServerThread(_vision_system(), trace=writer)
    thread.start()
    yield thread, tmp_path / "server.mcap", writer
    thread.stop()
    writer.close()


def _proxy(upstream: tuple[str, int], path: Path):
    writer = TraceWriter(path, _metadata("recorder", f"{upstream[0]}:{upstream[1]}"))
    return ProxyThread(upstream, writer), writer


def test_trace_equals_what_each_side_sent_byte_for_byte(server, tmp_path: Path) -> None:
    thread, server_path, server_writer = server
    proxy, writer = _proxy(thread.address, tmp_path / "rec.mcap")
    host, port = proxy.start()
    sent, received = b"", b""
    with RobotClient(host, port, timeout=5) as client:
        for request in REQUESTS:
            exchange = client.exchange(request)
            sent += exchange.request
            received += exchange.response
        # A request split across two writes, and one sent as two frames in one write (pipelined).
        client.send_raw(b"10")
        time.sleep(0.05)
        client.send_raw(b"3,1,1\r")
        received += client.read_frame()
        client.send_raw(b"901\r901\r")
        received += client.read_frame() + client.read_frame()
        sent += b"103,1,1\r901\r901\r"
    _wait(lambda: proxy.proxy.stats.open_connections == 0)
    proxy.stop()
    writer.close()
    thread.stop()
    server_writer.close()

    streams, events, records = _per_conn(tmp_path / "rec.mcap")
    assert list(streams) == [1]
    assert streams[1]["request"] == sent
    assert streams[1]["response"] == received
    assert events[1] == ["open", "close"]
    # Frame by frame, each one ending in its \r, and exactly the server's own view of the conversation.
    recorded = [(r.direction, r.data) for r in records if isinstance(r, FrameRecord)]
    server_view = [(r.direction, r.data) for r in open_trace(server_path).records() if isinstance(r, FrameRecord)]
    for direction in ("request", "response"):
        assert [d for k, d in recorded if k == direction] == [d for k, d in server_view if k == direction]
    assert all(data.endswith(b"\r") for _, data in recorded)
    # File order is causal: each response follows its request; the pipelined pair arrived together.
    directions = [d for d, _ in recorded]
    assert directions == ["request", "response"] * (len(REQUESTS) + 1) + ["request"] * 2 + ["response"] * 2
    meta = open_trace(tmp_path / "rec.mcap").metadata
    assert meta.source == "recorder"


def test_bytes_the_server_framer_would_drop_are_still_recorded(server, tmp_path: Path) -> None:
    """The recorder splits at \\r only: a \\n after \\r, an empty frame, non-ASCII bytes all stay."""
    thread, _, _ = server
    proxy, writer = _proxy(thread.address, tmp_path / "rec.mcap")
    host, port = proxy.start()
    with RobotClient(host, port, timeout=5) as client:
        client.send_raw(b"901\r\n")
        client.read_frame()
        client.send_raw(b"\r102,\xff\r")
        client.read_frame()
    _wait(lambda: proxy.proxy.stats.open_connections == 0)
    proxy.stop()
    writer.close()
    trace = open_trace(tmp_path / "rec.mcap")
    requests = [r for r in trace.frames() if r.direction == "request"]
    assert [r.data for r in requests] == [b"901\r", b"\n\r", b"102,\xff\r"]
    assert requests[2].text is None and requests[2].raw.get("b64")  # stored as base64, not ASCII


def test_many_connections_concurrently_and_one_per_command(server, tmp_path: Path) -> None:
    thread, _, _ = server
    proxy, writer = _proxy(thread.address, tmp_path / "rec.mcap")
    host, port = proxy.start()
    sent: dict[int, bytes] = {}
    errors: list[BaseException] = []

    def robot(index: int) -> None:
        try:
            data = b""
            with RobotClient(host, port, timeout=5) as client:
                for round_ in range(15):
                    request = f"103,{index + 1},{round_ + 1}\r".encode()
                    client.exchange(request)
                    data += request
            sent[index] = data
        except BaseException as exc:  # noqa: BLE001 - reported by the main thread
            errors.append(exc)

    threads = [threading.Thread(target=robot, args=(i,)) for i in range(6)]
    for t in threads:
        t.start()
    with RobotClient(host, port, timeout=5, per_command=True) as old_style:
        for _ in range(5):
            old_style.exchange(b"901\r")
    for t in threads:
        t.join(20)
    assert not errors
    _wait(lambda: proxy.proxy.stats.open_connections == 0)
    proxy.stop()
    writer.close()
    streams, events, _ = _per_conn(tmp_path / "rec.mcap")
    assert len(streams) == 6 + 5
    assert sorted(s["request"] for s in streams.values() if s["request"] != b"901\r") == sorted(sent.values())
    assert sum(1 for s in streams.values() if s["request"] == b"901\r") == 5
    for conn, stream in streams.items():
        assert stream["response"].count(b"\r") == stream["request"].count(b"\r"), conn
        assert events[conn] == ["open", "close"]


def test_past_its_cap_the_proxy_closes_the_connection_silent_longest_and_serves_the_robot(server, tmp_path: Path):
    # One peer holding many silent connections locked every robot out once the descriptors ran
    # out; at max_relays the silent one goes and the robot is relayed.
    thread, _, _ = server
    proxy, writer = _proxy(thread.address, tmp_path / "rec.mcap")
    proxy.proxy.max_relays = 4
    host, port = proxy.start()
    silent = []
    try:
        for _ in range(4):
            silent.append(socket.create_connection((host, port), timeout=5))
            time.sleep(0.05)
        _wait(lambda: proxy.proxy.stats.open_connections == 4)
        with RobotClient(host, port, timeout=5) as client:
            for request in REQUESTS:
                assert client.exchange(request).response
            assert proxy.proxy.stats.open_connections == 4      # one silent relay made room for it
        assert silent[0].recv(1) == b""                          # the first silent one was closed
    finally:
        for s in silent:
            s.close()
        proxy.stop()
        writer.close()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_upstream_refusing_resets_the_robot_and_the_proxy_keeps_serving(tmp_path: Path, caplog) -> None:
    port = _free_port()  # nothing listens there yet: a cell where the proxy starts first
    proxy, writer = _proxy(("127.0.0.1", port), tmp_path / "rec.mcap")
    host, proxy_port = proxy.start()
    with pytest.raises(ClientError):    # the reset may come before the client is done connecting
        with RobotClient(host, proxy_port, timeout=5) as client:
            client.exchange(b"901\r")
    _wait(lambda: proxy.proxy.stats.upstream_failures == 1 and proxy.proxy.stats.open_connections == 0)
    with ServerThread(_vision_system(), port=port):
        with RobotClient(host, proxy_port, timeout=5) as client:
            reply = client.exchange(b"901\r").response
        _wait(lambda: proxy.proxy.stats.open_connections == 0)
    proxy.stop()
    writer.close()
    streams, events, _ = _per_conn(tmp_path / "rec.mcap")
    assert events[1] == ["open", "reset"]
    assert 1 not in streams
    assert events[2] == ["open", "close"]
    assert streams[2] == {"request": b"901\r", "response": reply}
    assert "cannot connect to upstream" in caplog.text


def test_vision_side_closing_mid_reply_records_the_partial_frame(tmp_path: Path) -> None:
    """An upstream that answers half a reply and closes: the partial frame and a close are recorded,
    and the robot sees the same half reply and the close."""
    listener = socket.create_server(("127.0.0.1", 0))
    listener.settimeout(5)

    def half_server() -> None:
        conn, _ = listener.accept()
        with conn:
            conn.recv(100)
            conn.sendall(b"101,11")
    t = threading.Thread(target=half_server)
    t.start()
    proxy, writer = _proxy(listener.getsockname()[:2], tmp_path / "rec.mcap")
    host, port = proxy.start()
    robot = socket.create_connection((host, port), timeout=5)
    robot.sendall(b"101,1,0,0,0,0,0,0,0,0\r")
    got = b""
    while True:
        chunk = robot.recv(100)
        if not chunk:
            break
        got += chunk
    robot.close()
    t.join(5)
    listener.close()
    _wait(lambda: proxy.proxy.stats.open_connections == 0)
    proxy.stop()
    writer.close()
    assert got == b"101,11"
    trace = open_trace(tmp_path / "rec.mcap")
    frames = list(trace.frames())
    assert [(f.direction, f.data, f.partial) for f in frames] == [
        ("request", b"101,1,0,0,0,0,0,0,0,0\r", False), ("response", b"101,11", True)]
    events = [r.event for r in trace.records() if isinstance(r, ConnectionRecord)]
    assert events == ["open", "close"]


def test_robot_reset_is_recorded_as_reset_with_its_partial_request(server, tmp_path: Path) -> None:
    thread, _, _ = server
    proxy, writer = _proxy(thread.address, tmp_path / "rec.mcap")
    host, port = proxy.start()
    robot = socket.create_connection((host, port), timeout=5)
    robot.sendall(b"901\r")
    assert robot.recv(100).endswith(b"\r")
    robot.sendall(b"102,")
    time.sleep(0.1)
    robot.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
    robot.close()  # RST
    _wait(lambda: proxy.proxy.stats.open_connections == 0)
    proxy.stop()
    writer.close()
    streams, events, records = _per_conn(tmp_path / "rec.mcap")
    assert events[1] == ["open", "reset"]
    assert streams[1]["request"] == b"901\r102,"
    assert [r.partial for r in records if isinstance(r, FrameRecord) and r.direction == "request"] == [False, True]


def test_frame_splitter_loses_no_byte_however_the_stream_is_cut() -> None:
    stream = b"101,1\r\n\r\r102,\xff1\r601\r90"
    for cut in range(len(stream) + 1):
        splitter = FrameSplitter()
        frames = splitter.feed(stream[:cut]) + splitter.feed(stream[cut:])
        assert b"".join(frames) + splitter.pending == stream
        assert all(f.endswith(b"\r") and f.count(b"\r") == 1 for f in frames)


# ------------------------------------------------------------------- the CLI as a process
def _start_cli(tmp_path: Path, upstream: tuple[str, int], *extra: str, preexec_fn=None,
               out: Path | None = None) -> tuple[subprocess.Popen, tuple[str, int]]:
    out = out or tmp_path / "cli.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-m", "arcsmm", "record", "--listen", "127.0.0.1:0",
         "--upstream", f"{upstream[0]}:{upstream[1]}", "-o", str(out), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=preexec_fn)
    assert proc.stdout is not None and proc.stderr is not None  # stdout=PIPE, stderr=PIPE above
    line = proc.stdout.readline()
    assert line.startswith("listening on 127.0.0.1:"), (line, proc.stderr.read() if proc.poll() else "")
    host, _, port = line.strip().removeprefix("listening on ").rpartition(":")
    return proc, (host, int(port))


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGHUP], ids=["TERM", "HUP"])   # HUP: the terminal closed
def test_cli_prints_one_ready_line_and_sigterm_loses_nothing(server, tmp_path: Path, sig) -> None:
    thread, _, _ = server
    proc, (host, port) = _start_cli(tmp_path, thread.address, "--profile", "2.1", "--max-per-reply", "30")
    try:
        sent = b""
        with RobotClient(host, port, timeout=5) as client:
            for request in REQUESTS:
                sent += client.exchange(request).request
        # A connection still open at SIGTERM, in the middle of a request.
        hanging = socket.create_connection((host, port), timeout=5)
        hanging.sendall(b"901\r")
        assert hanging.recv(100).endswith(b"\r")
        hanging.sendall(b"10")
        time.sleep(0.2)
        proc.send_signal(sig)
        stdout, stderr = proc.communicate(timeout=10)
        hanging.close()
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    assert stdout == ""  # exactly one line on stdout, and it was the ready line
    trace = open_trace(tmp_path / "cli.mcap")
    assert not trace.truncated
    assert trace.metadata.interface_version == "2.1"
    assert trace.metadata.max_per_reply == "30"
    assert trace.metadata.source == "recorder"
    assert trace.metadata.vision_endpoint == f"127.0.0.1:{thread.address[1]}"
    streams, events, records = _per_conn(tmp_path / "cli.mcap")
    assert streams[1]["request"] == sent
    assert streams[2]["request"] == b"901\r10"
    assert events[1] == ["open", "close"] and events[2] == ["open", "close"]
    assert [r.partial for r in records if isinstance(r, FrameRecord) and r.conn == 2] == [False, False, True]


def _stopped(proc: subprocess.Popen) -> str:
    """SIGTERM, as an operator stops a recording; the process's stderr once it ended (killed if not)."""
    try:
        proc.send_signal(signal.SIGTERM)
        return proc.communicate(timeout=10)[1]
    finally:
        if proc.poll() is None:
            proc.kill()


def _file_size_limit(limit: int):
    def apply() -> None:
        import resource
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)   # kept across exec: a write past it is EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return apply


def test_cli_a_trace_that_stops_taking_writes_is_an_error_and_what_it_holds_stays_readable(server, tmp_path: Path):
    # A file that may grow no further (here a file-size limit; a full disk fails the same way):
    # the relay goes on, the trace keeps the chunks written before, and record says so, exit 2.
    thread, _, _ = server
    proc, (host, port) = _start_cli(tmp_path, thread.address, preexec_fn=_file_size_limit(16_384))
    try:
        with RobotClient(host, port, timeout=5) as client:
            for _ in range(60):
                for request in REQUESTS:
                    client.exchange(request)
                time.sleep(0.01)
            assert client.exchange(REQUESTS[0]).response      # still relayed after the trace failed
        time.sleep(0.6)
    finally:
        stderr = _stopped(proc)
    assert proc.returncode == 2, stderr
    assert "arcsmm: error: the trace is incomplete:" in stderr and "checks as TRUNCATED" in stderr
    assert "Traceback" not in stderr
    trace = open_trace(tmp_path / "cli.mcap")
    frames = [r for r in trace.records() if isinstance(r, FrameRecord)]
    assert trace.truncated and frames and all(r.data.endswith(b"\r") for r in frames)


def test_cli_a_trace_whose_directory_was_removed_is_reported_lost_not_written(server, tmp_path: Path) -> None:
    import shutil
    thread, _, _ = server
    (tmp_path / "out").mkdir()
    proc, (host, port) = _start_cli(tmp_path, thread.address, out=tmp_path / "out" / "cell.mcap")
    try:
        with RobotClient(host, port, timeout=5) as client:
            client.exchange(REQUESTS[0])
            shutil.rmtree(tmp_path / "out")
            client.exchange(REQUESTS[0])
    finally:
        stderr = _stopped(proc)
    assert proc.returncode == 2, stderr
    assert f"arcsmm: error: the trace is lost: {tmp_path / 'out' / 'cell.mcap'} was removed while recording" in stderr


@pytest.mark.slow
def test_cli_sigkill_loses_at_most_the_last_second(server, tmp_path: Path) -> None:
    thread, _, _ = server
    proc, (host, port) = _start_cli(tmp_path, thread.address)
    try:
        with RobotClient(host, port, timeout=5) as client:
            old = [client.exchange(request) for request in REQUESTS]
            time.sleep(1.1)  # these are now more than a second old
            client.exchange(b"901\r")  # this one may be lost
            proc.send_signal(signal.SIGKILL)
            proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
        assert proc.stdout is not None and proc.stderr is not None  # _start_cli pipes both
        proc.stdout.close()
        proc.stderr.close()
    trace = open_trace(tmp_path / "cli.mcap")
    assert trace.truncated  # no footer: salvaged by streaming
    frames = [(f.direction, f.data) for f in trace.frames()]
    expected = [x for ex in old for x in (("request", ex.request), ("response", ex.response))]
    assert frames[:len(expected)] == expected
    assert len(frames) <= len(expected) + 2


def test_record_module_entry_refuses_bad_arguments_with_exit_2(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "arcsmm", "record", "--listen", "nope",
                           "--upstream", "127.0.0.1:1", "-o", str(tmp_path / "x.mcap")],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2
    assert "HOST:PORT" in proc.stderr
    assert not os.path.exists(tmp_path / "x.mcap")


def _ipv6_loopback() -> bool:
    try:
        with socket.socket(socket.AF_INET6) as s:
            s.bind(("::1", 0))
        return True
    except OSError:
        return False


@pytest.mark.skipif(not _ipv6_loopback(), reason="no IPv6 loopback on this machine")
def test_listens_on_ipv6_and_records_the_robot_peer_as_bracketed_address(server, tmp_path: Path) -> None:
    thread, _, _ = server
    writer = TraceWriter(tmp_path / "rec.mcap", _metadata("recorder", "127.0.0.1:50000"))
    proxy = ProxyThread(thread.address, writer, listen=("::1", 0))
    host, port = proxy.start()
    assert host == "::1"
    with RobotClient(host, port, timeout=5) as client:
        reply = client.exchange(b"901\r").response
    _wait(lambda: proxy.proxy.stats.open_connections == 0)
    proxy.stop()
    writer.close()
    streams, _, records = _per_conn(tmp_path / "rec.mcap")
    assert streams[1] == {"request": b"901\r", "response": reply}
    peers = {r.peer for r in records if isinstance(r, ConnectionRecord)}
    assert len(peers) == 1 and peers.pop().startswith("[::1]:")


def test_relaying_adds_no_noticeable_latency(server, tmp_path: Path) -> None:
    """Median round trip through the proxy within 5 ms of the direct one, also for a request that
    arrives in two writes (a proxy that waited for whole frames or batched writes would fail)."""
    thread, _, _ = server
    proxy, writer = _proxy(thread.address, tmp_path / "rec.mcap")
    proxy_address = proxy.start()

    def median_round_trip(address: tuple[str, int]) -> float:
        times = []
        with RobotClient(*address, timeout=5) as client:
            for _ in range(40):
                start = time.perf_counter()
                client.send_raw(b"103,1,")  # split into two writes, as a slow robot library may
                client.send_raw(b"1\r")
                client.read_frame()
                times.append(time.perf_counter() - start)
        return sorted(times)[len(times) // 2]

    direct = median_round_trip(thread.address)
    relayed = median_round_trip(proxy_address)
    _wait(lambda: proxy.proxy.stats.open_connections == 0)
    proxy.stop()
    writer.close()
    assert relayed - direct < 0.005, (direct, relayed)


def test_generated_program_in_the_simulated_arcs_runtime_through_the_proxy(server, tmp_path: Path) -> None:
    """A generated vision_pick program talks through the proxy: the recorder's trace equals, frame for
    frame, both the runtime's own trace (what the robot sent and got) and the server's."""
    from arcsmm.conformance.protocol.clock import SimulatedClock
    from arcsmm.commands.generate import generate
    from arcsmm.conformance.arcs.runtime import ArcsRuntime

    thread, server_path, server_writer = server
    examples = Path(__file__).resolve().parents[2] / "generator" / "examples"
    program = generate(examples / "vision_pick.yaml")
    proxy, writer = _proxy(thread.address, tmp_path / "rec.mcap")
    proxy.start()
    runtime_trace = TraceWriter(tmp_path / "robot.mcap", TraceMetadata(
        source="simulator", vision_endpoint="127.0.0.1:50000", clock="simulated"))
    outcome = ArcsRuntime(proxy.address, trace=runtime_trace, clock=SimulatedClock()).run(program, name="job.lua")
    runtime_trace.close()
    _wait(lambda: proxy.proxy.stats.open_connections == 0)
    proxy.stop()
    writer.close()
    thread.stop()
    server_writer.close()
    assert outcome.status == "completed", outcome.message

    def frames(path: Path) -> list[tuple[str, bytes]]:
        return [(f.direction, f.data) for f in open_trace(path).frames()]

    recorded = frames(tmp_path / "rec.mcap")
    assert len(recorded) >= 8
    assert recorded == frames(tmp_path / "robot.mcap")
    assert recorded == frames(server_path)


def test_a_trace_that_cannot_be_written_does_not_stop_the_relay(server, caplog) -> None:
    class FullDisk:
        def frame(self, *args, **kwargs) -> None:
            raise OSError(28, "No space left on device")

        connection = frame
        flush = frame

    thread, _, _ = server
    proxy = ProxyThread(thread.address, FullDisk())
    host, port = proxy.start()
    with RobotClient(host, port, timeout=5) as client:
        replies = [client.exchange(b"901\r").response for _ in range(3)]
    _wait(lambda: proxy.proxy.stats.open_connections == 0)
    proxy.stop()
    assert all(r.startswith(b"901,") for r in replies)
    assert proxy.proxy.stats.record_errors > 0
    assert caplog.text.count("cannot record to the trace") == 1


# ------------------------------------------------------------------- fairness under a flood
@pytest.mark.slow
def test_a_flood_through_the_proxy_does_not_starve_a_well_behaved_robot(tmp_path: Path) -> None:
    """The issue-13 flood through `arcsmm record` in front of `arcsmm serve` (both processes):
    the proxy relays each connection a bounded turn at a time, so the good robot's cycle stays
    fast, a new robot connection is relayed at once, and nothing is written to lost connections."""
    bound = flood_p99_bound()
    upstream = subprocess.Popen([sys.executable, "-m", "arcsmm", "serve", "--port", "0", "--scene", "certification"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert upstream.stdout is not None  # stdout=PIPE above
        line = upstream.stdout.readline()
        assert line.startswith("listening on "), line
        vision = line.split()[-1].rsplit(":", 1)
        proc, (host, port) = _start_cli(tmp_path, (vision[0], int(vision[1])))
        try:
            flood = start_flood(host, port, *FLOOD)
            try:
                latencies = cycle_latencies(host, port)
                started = time.perf_counter()
                with RobotClient(host, port, timeout=10) as client:   # a new robot connection, mid-flood
                    client.exchange(b"901\r")
                connected = time.perf_counter() - started
            finally:
                stop(flood, signal.SIGTERM)
        finally:
            err = stop(proc, signal.SIGTERM)
    finally:
        stop(upstream, signal.SIGTERM)
    assert p99(latencies) < bound, f"p50 {latencies[25] * 1e3:.1f} ms, p99 {p99(latencies) * 1e3:.1f} ms"
    assert connected < 1.0, connected
    assert proc.returncode == 0, err
    assert "socket.send() raised exception" not in err and "cannot connect to upstream" not in err
    assert not open_trace(tmp_path / "cli.mcap").truncated


@pytest.mark.slow
def test_cli_split_every_writes_complete_parts_of_whole_connections(server, tmp_path: Path) -> None:
    thread, _, _ = server
    proc, (host, port) = _start_cli(tmp_path, thread.address, "--split-every", "1s")
    sent = b""
    try:
        deadline = time.monotonic() + 2.6
        while time.monotonic() < deadline:          # a robot that reconnects every cycle
            with RobotClient(host, port, timeout=5) as client:
                sent += client.exchange(b"901\r").request
            time.sleep(0.05)
        time.sleep(0.1)
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, stderr
    parts = sorted(tmp_path.glob("cli_*.mcap"))
    assert len(parts) >= 2 and not (tmp_path / "cli.mcap").exists()
    assert f"trace written to {parts[0]} ... {parts[-1]} ({len(parts)} files)" in stderr
    requests = b""
    for part in parts:
        trace = open_trace(part)
        assert not trace.truncated and trace.metadata.source == "recorder"
        streams, events, _ = _per_conn(part)
        assert all(e == ["open", "close"] for e in events.values())     # split between connections
        requests += b"".join(streams[conn]["request"] for conn in sorted(streams))
    assert requests == sent


def test_cli_refuses_a_bad_split_size_in_one_line(tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "arcsmm", "record", "--listen", "127.0.0.1:0",
                           "--upstream", "127.0.0.1:1", "-o", str(tmp_path / "x.mcap"), "--split-size", "12"],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2 and "--split-size" in proc.stderr and "Traceback" not in proc.stderr
    assert not list(tmp_path.iterdir())


def test_cli_warns_at_start_when_the_upstream_is_down_and_serves_anyway(tmp_path: Path) -> None:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        dead = s.getsockname()
    proc, (host, port) = _start_cli(tmp_path, dead)
    try:
        with socket.create_connection((host, port), timeout=5):
            pass                              # the proxy accepts; the robot is reset, not hung
        proc.send_signal(signal.SIGTERM)
        _, stderr = proc.communicate(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0
    warning = next(line for line in stderr.splitlines() if "warning" in line)
    assert warning == (f"arcsmm: warning: the upstream 127.0.0.1:{dead[1]} does not answer (Connection refused); "
                       "robots that connect are reset until it does")


def test_the_frame_splitter_holds_at_most_its_limit_whatever_arrives_without_a_terminator() -> None:
    from arcsmm.conformance.protocol.framing import FrameSplitter, Overlong
    splitter = FrameSplitter(1000)
    heads = []
    for _ in range(200):                                   # 200 x 64 KiB of digits, no \r
        heads += splitter.feed(b"9" * 65536)
        assert len(splitter.pending) <= 1000
    assert len(heads) == 1 and isinstance(heads[0], Overlong) and heads[0] == b"9" * 1000
    assert splitter.feed(b"99\r101,1102\r") == [b"101,1102\r"]     # the rest dropped up to its \r
    assert splitter.dropped == 200 * 65536 - 1000 + 3
    assert splitter.feed(b"x" * 999 + b"\r") == [b"x" * 999 + b"\r"]   # within the limit: whole
    (head,) = splitter.feed(b"y" * 1500 + b"\r")                     # a whole frame over it: its head
    assert isinstance(head, Overlong) and len(head) == 1000 and splitter.pending == b""


@pytest.mark.slow
def test_record_stays_flat_under_a_stream_without_terminator_and_the_check_names_it(tmp_path: Path) -> None:
    """200 MB sent without a \\r: every byte is relayed (to an upstream that takes anything), the
    recorder's memory does not grow with it, SIGTERM ends it at once, and the trace holds the frame's
    first 64 KiB marked overlong, which check reports as FRM-001."""
    import threading
    upstream = socket.create_server(("127.0.0.1", 0))
    relayed = [0]

    def swallow() -> None:
        while True:                    # the recorder's look at its upstream at start comes first
            try:
                conn, _ = upstream.accept()
            except OSError:
                return
            with conn:
                while True:
                    data = conn.recv(1 << 20)
                    if not data:
                        break
                    relayed[0] += len(data)
                    if data.endswith(b"901\r"):
                        conn.sendall(b"901,9100,1,1,1\r")

    threading.Thread(target=swallow, daemon=True).start()
    proc, (host, port) = _start_cli(tmp_path, upstream.getsockname())

    def rss_kib() -> int:
        for line in Path(f"/proc/{proc.pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
        return 0

    try:
        sock = socket.create_connection((host, port), timeout=10)
        sock.sendall(b"901\r")
        assert sock.recv(100).endswith(b"\r")
        before = rss_kib()
        chunk = b"9" * (1 << 20)
        for _ in range(200):
            sock.sendall(chunk)
        time.sleep(0.5)
        grown = rss_kib() - before
        started = time.monotonic()
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=30)
        assert time.monotonic() - started < 10
        sock.close()
    finally:
        if proc.poll() is None:
            proc.kill()
        upstream.close()
    assert proc.returncode == 0
    assert grown < 64 * 1024, f"RSS grew by {grown} KiB"
    assert relayed[0] >= 150 * (1 << 20)                 # relayed, not held back
    trace = tmp_path / "cli.mcap"
    assert not open_trace(trace).truncated
    from arcsmm.conformance.report.checking import check_trace
    run = check_trace(trace).run
    overlong = [f for f in run.findings if f.rule == "FRM-001" and "overlong" in (f.observed or "")]
    assert overlong and "65536 bytes the recorder keeps" in (overlong[0].observed or "")
