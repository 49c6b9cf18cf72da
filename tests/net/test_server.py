"""The simulated vision system over real loopback sockets (protocol.md §1, §3; certification.md)."""
from __future__ import annotations

import random
import re
import socket
import threading
import time

import pytest

from arcsmm.conformance.protocol import codec
from arcsmm.conformance.protocol import messages as m
from arcsmm.conformance.net.client import RobotClient
from arcsmm.conformance.protocol.clock import WallClock

ZEROS = ",".join(["0.0"] * 6)


def talk(sock: socket.socket, request: bytes, timeout: float = 5.0) -> bytes:
    sock.sendall(request)
    return read_frame(sock, timeout)


def read_frame(sock: socket.socket, timeout: float = 5.0) -> bytes:
    sock.settimeout(timeout)
    data = b""
    while not data.endswith(b"\r"):
        chunk = sock.recv(1)
        if not chunk:
            raise ConnectionError(f"closed after {data!r}")
        data += chunk
    return data


def test_102_batches_45_points_as_20_20_5(serve_scene):
    host, port = serve_scene()
    with RobotClient(host, port, timeout=5) as client:
        assert client.request(m.StartVision(1, 0, 0)) == m.Ack(101, 1102)
        batches = client.fetch_all(m.GetVisionResult(1))
    assert [len(b.points) for b in batches] == [20, 20, 5]
    assert [b.all_sent for b in batches] == [0, 0, 1]
    assert [p.label for b in batches for p in b.points] == list(range(1, 46))


def test_expected_count_30_of_45_gives_20_then_10(serve_scene):
    host, port = serve_scene()
    with RobotClient(host, port, timeout=5) as client:
        client.request(m.StartVision(1, 30, 0))
        batches = client.fetch_all(m.GetVisionResult(1))
        after = client.request(m.GetVisionResult(1))
    assert [(len(b.points), b.all_sent) for b in batches] == [(20, 0), (10, 1)]
    assert after == m.ErrorReply(102, 1002)


def test_201_path_of_25_with_vision_move_at_3(serve_scene):
    host, port = serve_scene()
    with RobotClient(host, port, timeout=5) as client:
        client.request(m.StopViz())
        assert client.request(m.StartViz(0)) == m.Ack(201, 2103)
        batches = client.fetch_all(m.GetVizPath(2))
    assert [(len(b.waypoints), b.all_sent, b.vision_move_pos) for b in batches] == [(20, 0, 3), (5, 1, 0)]


def test_per_command_connections_share_one_vision_state(serve_scene):
    host, port = serve_scene()
    client = RobotClient(host, port, timeout=5, per_command=True)
    assert client.request(m.StartVision(1, 0, 0)) == m.Ack(101, 1102)
    sizes = [len(r.points) for r in client.fetch_all(m.GetVisionResult(1))]
    assert sizes == [20, 20, 5]


def test_pipelined_requests_are_answered_in_order(serve_scene):
    host, port = serve_scene()
    with socket.create_connection((host, port), timeout=5) as sock:
        sock.sendall(b"901\r103,1,2\r101,1,0,0," + ZEROS.encode() + b"\r102,1\r999\r")
        replies = [read_frame(sock) for _ in range(5)]
    assert replies[0] == b"901,9100,1,1,1\r"
    assert replies[1] == b"103,1107\r"
    assert replies[2] == b"101,1102\r"
    assert replies[3].startswith(b"102,1100,0,20,0,")
    assert replies[4] == b"999,3001\r"


def test_oversized_request_is_answered_3002_and_the_connection_closed(serve_scene):
    host, port = serve_scene()
    with socket.create_connection((host, port), timeout=5) as sock:
        sock.sendall(b"102," + b"1" * 5000)
        assert read_frame(sock) == b"102,3002\r"
        sock.settimeout(5)
        assert sock.recv(10) == b""


def test_garbage_is_answered_with_the_documented_echo(serve_scene):
    host, port = serve_scene()
    with socket.create_connection((host, port), timeout=5) as sock:
        assert talk(sock, b"abc\r") == b"0,3002\r"
        assert talk(sock, b"103,abc,1\r") == b"103,3002\r"
        assert talk(sock, b"555\r") == b"555,3001\r"
        assert talk(sock, b"103,1\r") == b"103,3002\r"
        assert talk(sock, b"103,\xe9,1\r") == b"103,3002\r"     # a byte that is no ASCII: the echo stays
        assert talk(sock, b"\r\n\r901\r") == b"901,9100,1,1,1\r"   # empty frames are ignored


def test_1000_bad_frames_from_many_connections_do_not_disturb_a_good_client(serve_scene):
    host, port = serve_scene()
    rng = random.Random(7)
    stop = threading.Event()
    errors: list[str] = []

    def attacker(seed: int) -> None:
        r = random.Random(seed)
        for _ in range(125):
            if stop.is_set():
                return
            try:
                with socket.create_connection((host, port), timeout=5) as s:
                    kind = r.randrange(4)
                    if kind == 0:
                        s.sendall(bytes(r.randrange(256) for _ in range(r.randrange(1, 60))) + b"\r")
                    elif kind == 1:
                        s.sendall(b"9" * 5000)                   # oversized
                    elif kind == 2:
                        s.sendall(b"101,1,0,0,0.0")              # partial, then abrupt close
                    else:
                        s.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
                        s.sendall(b"102,1\r")                    # reset without reading
            except OSError:
                pass

    attackers = [threading.Thread(target=attacker, args=(rng.random(),)) for _ in range(8)]
    for t in attackers:
        t.start()
    try:
        with RobotClient(host, port, timeout=5) as client:
            for _ in range(20):
                if client.request(m.GetSystemStatus()) != m.SystemStatus(9100, 1, 1, 1):
                    errors.append("901 answered wrongly")
                if client.request(m.SwitchRecipe(1, 2)) != m.Ack(103, 1107):
                    errors.append("103 answered wrongly")
    finally:
        for t in attackers:
            t.join(60)
        stop.set()
    assert errors == []
    with RobotClient(host, port, timeout=5) as client:   # the server is still alive afterwards
        assert client.request(m.GetSystemStatus()) == m.SystemStatus(9100, 1, 1, 1)


def test_idle_timeout_closes_a_silent_connection(serve_scene):
    host, port = serve_scene(idle_timeout=0.3)
    with socket.create_connection((host, port), timeout=5) as sock:
        sock.settimeout(5)
        started = time.monotonic()
        assert sock.recv(10) == b""
        assert time.monotonic() - started < 4


# ----------------------------------------------------------- certification answer matrix
# Each row: the requests of one scenario and the reply each must get (a regex), as
# certification.md's "Answers the fixture implies" states them.
MATRIX = [
    ("never started", [("102,1", r"102,1020"), ("110,1", r"110,1020")]),
    ("102 on a path-planning project", [(f"101,3,0,0,{ZEROS}", r"101,1102"), ("102,3", r"102,1016")]),
    ("110 on a path-planning project", [(f"101,3,0,0,{ZEROS}", r"101,1102"), ("110,3", r"110,1016")]),
    ("105 on project 1", [(f"101,1,0,0,{ZEROS}", r"101,1102"), ("105,1,1", r"105,1016")]),
    ("111 on project 2", [(f"101,2,0,0,{ZEROS}", r"101,1102"), ("111,2,2", r"111,1016")]),
    ("project 2 yields nothing", [(f"101,2,0,0,{ZEROS}", r"101,1102"), ("102,2", r"102,1002")]),
    ("unknown project", [(f"101,4,0,0,{ZEROS}", r"101,1011")]),
    ("103 on projects 2 and 3", [("103,2,1", r"103,1013"), ("103,3,1", r"103,1013")]),
    ("unknown recipe", [("103,1,3", r"103,1012")]),
    ("106 on project 1 / before a path fetch", [("106,1,1", r"106,1008"), ("106,2,1", r"106,1008"),
                                                (f"101,3,0,0,{ZEROS}", r"101,1102"), ("106,3,1", r"106,1008")]),
    ("106 after a completed 105", [(f"101,3,0,0,{ZEROS}", r"101,1102"), ("105,3,1", r"105,1103,1,5,3,.*"),
                                   ("106,3,1", r"106,1106,1,3,5,6" + ",-1" * 60)]),
    ("501 on projects 2 and 3", [("501,2,100,100,100", r"501,1021"), ("501,3,1,1,1", r"501,1021")]),
    ("501 with a zero dimension", [("501,1,100,0,100", r"501,1022")]),
    ("501 on project 1", [("501,1,300.5,200,100", r"501,1108")]),
    ("second 205 batch carries Vision Move 0", [("202", r"202,2104"), (f"201,0,{ZEROS}", r"201,2103"),
                                                ("205,1", r"205,2100,0,20,3,.*"), ("205,1", r"205,2100,1,5,0,.*"),
                                                ("205,1", r"205,2022")]),
    ("201 while Viz runs restarts", [("202", r"202,2104"), (f"201,0,{ZEROS}", r"201,2103"),
                                     (f"201,0,{ZEROS}", r"201,2103"), ("205,1", r"205,2100,0,20,3,.*")]),
    ("202 while idle", [("202", r"202,2104"), ("202", r"202,2104")]),
    ("Viz commands while idle", [("202", r"202,2104"), ("203,1,1", r"203,2019"), ("204,3,1", r"204,2028"),
                                 ("205,1", r"205,2022"), ("210,1", r"210,2022")]),
    ("branch and index validation", [("202", r"202,2104"), (f"201,0,{ZEROS}", r"201,2103"),
                                     ("203,9,1", r"203,2024"), ("203,1,3", r"203,2018"), ("203,1,2", r"203,2105"),
                                     ("204,9,1", r"204,2026"), ("204,3,11", r"204,2027"), ("204,3,10", r"204,2106")]),
    ("206 after a completed 205", [("202", r"202,2104"), (f"201,0,{ZEROS}", r"201,2103"),
                                   ("205,1", r"205,2100,0,.*"), ("205,1", r"205,2100,1,.*"),
                                   ("206,1", r"206,2102,2,4" + ",-1" * 62)]),
    ("property config", [("202", r"202,2104"), ("207,2", r"207,2109,50"), ("207,1", r"207,3008"),
                         ("208,2", r"208,3008"), ("208,1", r"208,2108"), ("207,9", r"207,3008")]),
    ("notify after project 1", [(f"101,1,0,0,{ZEROS}", r"101,1102"), ("601", r"601,1001"), ("601", r"601,0")]),
    ("no notify after project 2", [(f"101,2,0,0,{ZEROS}", r"101,1102"), ("601", r"601,0")]),
    ("calibration loop", [(f"701,0,{ZEROS},{ZEROS}", r"701,7101,0,.*"), (f"701,1,{ZEROS},{ZEROS}", r"701,7101,0,.*"),
                          (f"701,1,{ZEROS},{ZEROS}", r"701,7101,0,.*"),
                          (f"701,1,{ZEROS},{ZEROS}", r"701,7101,1" + ",0.0" * 12)]),
    ("calibration failure and restart", [(f"701,0,{ZEROS},{ZEROS}", r"701,7101,0,.*"),
                                         (f"701,2,{ZEROS},{ZEROS}", r"701,7004"),
                                         (f"701,0,{ZEROS},{ZEROS}", r"701,7101,0,.*")]),
    ("system status", [("901", r"901,9100,1,1,1")]),
]


@pytest.mark.parametrize("per_request", [False, True], ids=["one-connection", "connection-per-request"])
def test_certification_scene_answers_the_matrix(serve_scene, per_request):
    host, port = serve_scene("certification")
    sock = None
    for scenario, rows in MATRIX:
        for request, expected in rows:
            if sock is None:
                sock = socket.create_connection((host, port), timeout=5)
            reply = talk(sock, request.encode() + b"\r").decode()
            assert re.fullmatch(expected + "\r", reply), f"{scenario}: {request} -> {reply!r}, expected {expected}"
            codec.parse_response(reply)                # and it is well-formed
            if per_request:
                sock.close()
                sock = None
    if sock is not None:
        sock.close()


def test_profile_18_speaks_the_older_layouts(serve_scene):
    host, port = serve_scene("certification", profile="1.8")
    with socket.create_connection((host, port), timeout=5) as sock:
        assert talk(sock, b"901\r") == b"901,1101\r"
        assert talk(sock, b"104\r") == b"104,3001\r"
        assert talk(sock, f"101,1,0,0,{ZEROS}\r".encode()) == b"101,1102\r"
        first = codec.parse_response(talk(sock, b"102,1\r"), "1.8")
        assert {p.eighth for p in first.points} == {100}          # speed, not tool ID


def test_a_handler_bug_answers_3006_and_keeps_the_connection():
    from arcsmm.conformance.net.server import ServerThread

    class Broken:
        def handle_frame(self, frame: bytes) -> bytes:
            if frame.startswith(b"102"):
                raise RuntimeError("model bug")
            return b"901,9100,1,1,1\r"

    with ServerThread(Broken(), "127.0.0.1", 0) as thread:
        host, port = thread.address
        with socket.create_connection((host, port), timeout=5) as sock:
            assert talk(sock, b"102,1\r") == b"102,3006\r"
            assert talk(sock, b"901\r") == b"901,9100,1,1,1\r"


def test_a_peer_that_does_not_read_is_closed_once_its_backlog_passes_the_limit(caplog):
    """Output to a peer that never reads is bounded: past WRITE_BACKLOG_LIMIT bytes waiting, the
    connection is closed with one log line, and the requests it still sent are not answered."""
    from arcsmm.conformance.net.server import ServerThread
    from arcsmm.conformance.net.tcp_service import WRITE_BACKLOG_LIMIT

    class Verbose:
        def handle_frame(self, frame: bytes) -> bytes:
            return b"901," + b"1" * 4000 + b"\r"          # every answer ~4 KB

    sent = 20_000
    with ServerThread(Verbose(), "127.0.0.1", 0) as thread:
        host, port = thread.address
        with socket.create_connection((host, port), timeout=5) as sock:
            sock.settimeout(10)
            with pytest.raises(OSError):                  # reset by the server while sending
                sock.sendall(b"901\r" * sent)
                deadline = time.monotonic() + 10
                while time.monotonic() < deadline:     # never reads: waits for the reset
                    time.sleep(0.05)
                    if sock.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR):
                        raise ConnectionResetError
        deadline = time.monotonic() + 5
        while thread.server.stats.open_connections and time.monotonic() < deadline:
            time.sleep(0.01)
        answered = thread.server.stats.responses
        with socket.create_connection((host, port), timeout=5) as sock:   # and the server goes on
            assert talk(sock, b"901\r").startswith(b"901,1")
    assert answered < sent / 2, answered
    lines = [r.getMessage() for r in caplog.records if "does not read" in r.getMessage()]
    assert len(lines) == 1 and f"limit {WRITE_BACKLOG_LIMIT}" in lines[0], lines


def test_past_the_connection_cap_the_longest_silent_connection_makes_room():
    """A peer holding many silent connections cannot lock a robot out: at the cap a new connection
    closes the one silent longest (MAX_CONNECTIONS, below the usual 1024 descriptors)."""
    from arcsmm.conformance.net.server import ServerThread

    class Status:
        def handle_frame(self, frame: bytes) -> bytes:
            return b"901,9100,1,1,1\r"

    with ServerThread(Status(), "127.0.0.1", 0) as thread:
        thread.server.max_connections = 8
        host, port = thread.address
        silent = [socket.create_connection((host, port), timeout=5) for _ in range(7)]
        with socket.create_connection((host, port), timeout=5) as talker:    # the 8th: talks
            assert talk(talker, b"901\r").startswith(b"901,9100")
            with socket.create_connection((host, port), timeout=5) as robot:  # the 9th
                assert talk(robot, b"901\r").startswith(b"901,9100")
                silent[0].settimeout(5)
                assert silent[0].recv(10) == b""                 # the first silent one went
                assert talk(talker, b"901\r").startswith(b"901,9100")   # the talker stayed
        for sock in silent:
            sock.close()


def test_a_closed_connection_whose_peer_never_reads_is_dropped_after_the_grace(monkeypatch):
    """A connection the server closes with replies still queued (a peer that half-closed and never
    reads them) waits CLOSE_GRACE_S for the peer, counted against the cap, then is aborted. The
    kernel's loopback buffers swallow any backlog a test could build reliably, so the transport
    here is asyncio's interface with a backlog that never drains."""
    import asyncio

    from arcsmm.conformance.net import server as server_module
    from arcsmm.conformance.net.server import VisionServer

    monkeypatch.setattr(server_module, "CLOSE_GRACE_S", 0.05)

    class Backlogged(asyncio.Transport):
        def __init__(self) -> None:
            super().__init__()
            self.closed = self.aborted = False

        def get_extra_info(self, name, default=None):
            return ("127.0.0.1", 9) if name == "peername" else default

        def get_write_buffer_size(self) -> int:
            return 0 if self.aborted else 150_000

        def close(self) -> None:
            self.closed = True

        def abort(self) -> None:
            self.aborted = True

        def is_closing(self) -> bool:
            return self.closed or self.aborted

    async def scenario():
        server = VisionServer(None, "127.0.0.1", 0)
        conn, transport = server_module._Connection(server), Backlogged()
        conn.connection_made(transport)
        conn.eof_received()
        waiting = (transport.closed, transport.aborted, transport in server.closing)
        await asyncio.sleep(0.2)
        return waiting, (transport.aborted, transport in server.closing)

    waiting, after = asyncio.run(scenario())
    assert waiting == (True, False, True)      # closed, still draining, counted
    assert after == (True, False)              # aborted after the grace, no longer counted


def test_memory_stays_flat_over_many_short_connections_with_a_trace(tmp_path):
    """A robot that reconnects every cycle makes ~86,000 connections a day: with a trace, memory
    must not grow per connection (it did by ~0.6 KB: a chunk, and its index, per close)."""
    import gc
    import tracemalloc

    from arcsmm.conformance.scene_files import load_scene
    from arcsmm.conformance.net.server import ServerThread
    from arcsmm.conformance.trace.format import TraceMetadata
    from arcsmm.conformance.trace.writer import TraceWriter
    from arcsmm.conformance.vision.system import VisionSystem

    writer = TraceWriter(tmp_path / "many.mcap", TraceMetadata(source="server", vision_endpoint="127.0.0.1:1"))
    thread = ServerThread(VisionSystem(load_scene("certification"), profile="2.2", clock=WallClock()), "127.0.0.1", 0, trace=writer)
    host, port = thread.start()

    def connections(count: int) -> int:
        for _ in range(count):
            with socket.create_connection((host, port), timeout=5) as sock:
                assert talk(sock, b"901\r").startswith(b"901,")
        deadline = time.monotonic() + 5
        while thread.server.stats.open_connections and time.monotonic() < deadline:
            time.sleep(0.01)
        writer.flush()     # the open chunk's buffer is not what is measured
        gc.collect()
        return tracemalloc.get_traced_memory()[0]

    tracemalloc.start()
    try:
        before = connections(300)
        after = connections(1000)
    finally:
        tracemalloc.stop()
        thread.stop()
        writer.close()
    # < 1 MB over 20,000 connections is 50 bytes each; measured ~5 (chunks: at most a few a second).
    assert (after - before) / 1000 < 50, f"{(after - before) / 1000:.0f} bytes per connection"


def test_a_client_pipelining_big_frames_yields_after_every_turn():
    """A read holds at most one 4 KB frame: the connection must still yield after every turn, not
    only between the turns of one read (the reader's buffer answers the next read at once, and
    holds 16 such frames). Counted: flood frames answered after the other client's request was
    sent and before it was answered."""
    from arcsmm.conformance.net.server import FRAMES_PER_TURN, ServerThread

    handled: list[tuple[float, bool]] = []

    class Slow:
        def handle_frame(self, frame: bytes) -> bytes:
            handled.append((time.monotonic(), frame == b"901\r"))
            time.sleep(0.005)                      # a costly request: the flood is 10 s of work
            return b"901,1\r"

    with ServerThread(Slow(), "127.0.0.1", 0) as thread:
        host, port = thread.address
        flood = socket.create_connection((host, port), timeout=5)
        try:
            sender = threading.Thread(target=_send_quietly, args=(flood, (b"9" * 3990 + b"\r") * 2000))
            sender.start()
            time.sleep(0.3)
            with socket.create_connection((host, port), timeout=5) as sock:
                sent = time.monotonic()
                assert talk(sock, b"901\r") == b"901,1\r"
        finally:
            flood.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, b"\x01\x00\x00\x00\x00\x00\x00\x00")
            flood.close()
            sender.join(10)
    good = next(t for t, mine in handled if mine)
    ahead = sum(1 for t, mine in handled if not mine and sent < t < good)
    assert ahead <= 2 * FRAMES_PER_TURN, ahead


def _send_quietly(sock: socket.socket, data: bytes) -> None:
    try:
        sock.sendall(data)
    except OSError:
        pass


@pytest.mark.parametrize("request_, reply, cap", [
    (m.GetCustomData(1), "110,1100,0,0,1.0,2.0,3.0,180.0,0.0,0.0,1", 1000),
    (m.GetVisionResult(1), "102,1100,0,1,0,1.0,2.0,3.0,180.0,0.0,0.0,1,0", 50),
])
def test_a_fetch_that_never_ends_stops_at_the_library_cap(request_, reply, cap):
    # protocol.md §8: the fetch loop repeats while all-sent = 0, at most 50 replies for 102/105/205
    # and 1,000 for the one-per-reply 110/111/210; reaching the cap is a communication failure.
    from arcsmm.conformance.net.client import ClientError

    from ..support.scripted_peer import ScriptedPeer
    with ScriptedPeer(lambda frame: reply) as peer:
        with RobotClient("127.0.0.1", peer.port, timeout=5) as client:
            with pytest.raises(ClientError, match=f"within {cap} replies"):
                client.fetch_all(request_)
    assert len(peer.requests) == cap
