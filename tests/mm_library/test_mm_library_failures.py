"""mm_arcs.lua: local communication failures (3099 and its cause), closing and reopening."""
from __future__ import annotations

import socket
import time

from arcsmm.conformance.protocol.clock import SimulatedClock, WallClock
from arcsmm.conformance.arcs.runtime import ArcsRuntime
from arcsmm.conformance.arcs.trace import MemoryTrace

from ..support.mm_harness import run_mm
from ..support.scripted_peer import CLOSE, SILENCE, Reply, ScriptedPeer

START = "101,1,0,0,0.0,0.0,0.0,0.0,0.0,0.0"
ONE_POINT = "102,1100,1,1,0,1.0,2.0,3.0,4.0,5.0,6.0,0,0"


def free_port() -> int:
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def test_connect_failure_is_3099_and_next_command_retries(controller):
    trace = MemoryTrace()
    runtime = ArcsRuntime(f"127.0.0.1:{free_port()}", trace=trace, clock=SimulatedClock(), controller=controller)
    outcome = runtime.run('require("mm_arcs")\nmm_init_socket("10.1.2.3", 50000, 0.2)\nmm_open_socket()\n'
                          'mm_start_vision(1, 0, 0)\nmm_start_vision(1, 0, 0)')
    assert outcome.status == "completed", outcome.message
    calls = [(c["name"], c["g_mm_status"], c["error"]) for c in outcome.events if c["kind"] == "call"][1:]
    if controller.open_failure == "silent":
        # Nothing shows at the open: the first command's receive timeout is the failure, and it
        # closes, so the next command opens again first.
        assert calls == [("mm_open_socket", 0, None), ("mm_start_vision", 3099, "timeout"),
                         ("mm_start_vision", 3099, "timeout")]
    else:
        # A -1 or a Lua error at the open: 3099 "connect" at once, and every command tries again.
        assert calls == [("mm_open_socket", 3099, "connect"), ("mm_start_vision", 3099, "connect"),
                         ("mm_start_vision", 3099, "connect")]
    opens = 2 if controller.open_failure == "silent" else 3
    assert [o.given_address for o in outcome.socket_opens] == ["10.1.2.3:50000"] * opens
    assert not any(o.ok for o in outcome.socket_opens)
    assert trace.frames() == []


def test_every_socket_goes_to_the_target_and_logs_the_given_address():
    with ScriptedPeer(["101,1102"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 0)")
    (opened,) = run.outcome.socket_opens
    assert opened.given_address == "192.168.10.20:50000" and opened.target == peer.address and opened.ok
    opens = [r for r in run.trace.records if r.kind == "connection"]
    assert [(r.conn, r.event) for r in opens] == [(1, "open"), (1, "close")]


def test_timeout_is_3099_closes_and_late_reply_is_never_read_as_next_answer():
    late = Reply(ONE_POINT.replace("1.0,2.0", "666.0,666.0"), delay_s=0.8)
    with ScriptedPeer(["101,1102", late, "102,1100,1,0,0"]) as peer:
        started = time.monotonic()
        run = run_mm(peer, "mm_start_vision(1, 0, 0)\nA = mm_get_vis_data(1)\nB = mm_get_vis_data(1)",
                     timeout=0.2, reply_grace_s=0.3)
        wall = time.monotonic() - started
    first, second = run.calls("mm_get_vis_data")
    assert (first["g_mm_status"], first["error"], first["result"]) == (3099, "timeout", [0])
    assert (second["g_mm_status"], second["error"], second["result"]) == (1100, None, [0])
    assert peer.request_conns == [1, 1, 2]  # reopened on a new connection
    assert second["conn"] == 2
    closes = [r.conn for r in run.trace.records if r.kind == "connection" and r.event == "close"]
    assert closes[0] == 1
    assert wall < 3.0
    assert run.outcome.sim_seconds >= 0.2


def test_silence_with_peer_idle_hook_jumps_at_once():
    with ScriptedPeer([SILENCE]) as peer:
        started = time.monotonic()
        run = run_mm(peer, "mm_start_vision(1, 0, 0)", timeout=2.0, reply_grace_s=30.0, peer_is_idle=lambda: True)
        wall = time.monotonic() - started
    assert run.last_call()["error"] == "timeout"
    assert wall < 2.0
    assert run.outcome.sim_seconds >= 2.0


def test_wrong_echo_is_3099_echo_and_reconnects():
    with ScriptedPeer(["103,1107", "101,1102"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 0)\nmm_start_vision(1, 0, 0)")
    first, second = run.calls("mm_start_vision")
    assert (first["g_mm_status"], first["error"]) == (3099, "echo")
    assert (second["g_mm_status"], second["error"]) == (1102, None)
    assert peer.request_conns == [1, 2]


def test_garbled_reply_is_3099_parse():
    with ScriptedPeer(["\x01garbage", "abc,1102", "101"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 0)\nmm_start_vision(1, 0, 0)\nmm_start_vision(1, 0, 0)")
    assert [(c["g_mm_status"], c["error"]) for c in run.calls("mm_start_vision")] == [(3099, "parse")] * 3


def test_short_reply_then_close_is_3099_and_partial_frame_is_traced(controller):
    with ScriptedPeer([Reply("102,1100,1,1", raw=True, close=True)]) as peer:
        run = run_mm(peer, "N = mm_get_vis_data(1)", controller=controller)
    event = run.last_call()
    # Where socketHasConnected follows the peer the close is seen at once; elsewhere it is silence.
    cause = "connect" if controller.has_connected == "tracks_peer" else "timeout"
    assert (event["g_mm_status"], event["error"], event["result"]) == (3099, cause, [0])
    assert run.trace.frames("response") == [b"102,1100,1,1"]
    assert [r.partial for r in run.trace.records if r.kind == "frame"] == [False, True]


def test_peer_close_without_reply_is_3099():
    with ScriptedPeer([CLOSE]) as peer:
        run = run_mm(peer, "mm_stop_viz()")
    assert run.last_call()["g_mm_status"] == 3099


def test_explicit_close_is_not_undone_until_reopened():
    with ScriptedPeer(["101,1102", "101,1102"]) as peer:
        run = run_mm(peer, "mm_close_socket()\nmm_start_vision(1, 0, 0)\nopenSkt()\nmm_start_vision(1, 0, 0)")
        connections = peer.connections
    first, second = run.calls("mm_start_vision")
    assert (first["g_mm_status"], first["error"]) == (3099, "connect")
    assert (second["g_mm_status"], second["error"]) == (1102, None)
    assert connections == 2 and peer.requests == [START]


def test_unread_bytes_are_discarded_before_each_send():
    # Two frames in one write: the second must not be taken for the answer to the next request.
    # A wall clock and a real sleep make sure the stray frame has arrived before the next send.
    with ScriptedPeer([Reply(f"101,1102\r{ONE_POINT}\r", raw=True), "102,1100,1,0,0"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 0)\nsched.sleep(0.1)\nN = mm_get_vis_data(1)", clock=WallClock(),
                     timeout=2.0)
    assert run.value("N") == 0
    assert run.last_call()["g_mm_status"] == 1100


def test_crlf_terminated_replies_are_read():
    with ScriptedPeer([Reply("101,1102\r\n", raw=True), Reply("102,1100,1,0,0\r\n", raw=True)]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 0)\nN = mm_get_vis_data(1)")
    assert [c["g_mm_status"] for c in run.calls()[2:]] == [1102, 1100]


def test_last_error_is_reset_by_the_next_call():
    with ScriptedPeer(["103,1107", "101,1102"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 0)\nE1 = g_mm_last_error\nmm_start_vision(1, 0, 0)\nE2 = g_mm_last_error")
    assert run.value("E1") == "echo" and run.value("E2") is None


def test_connection_closed_by_the_peer_between_commands_is_reopened(controller):
    # On the wall clock, so the peer's close has really arrived after the sleep; the timeout and
    # the sleep leave room for a loaded machine (a 0.3 s timeout flaked beside other work).
    with ScriptedPeer([Reply("101,1102", close=True), "102,1100,1,0,0", "102,1100,1,0,0"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 0)\nsched.sleep(0.3)\nN = mm_get_vis_data(1)\n"
                     "N = mm_get_vis_data(1)", clock=WallClock(), timeout=3.0, controller=controller)
    statuses = [c["g_mm_status"] for c in run.calls()[2:]]
    if controller.has_connected == "tracks_peer":
        # Seen before the send: reopened first, nothing lost.
        assert statuses == [1102, 1100, 1100]
        assert peer.request_conns == [1, 2, 2]
    else:
        # Unseen: the send goes nowhere and times out; that failure closes, the next command reopens.
        assert statuses == [1102, 3099, 1100]
        assert run.calls()[3]["error"] == "timeout"
        assert peer.request_conns == [1, 2]


def test_a_reply_sent_just_before_the_peer_closes_is_read(controller, monkeypatch):
    # The race the test above once lost on a loaded machine, made certain: the library's read comes
    # up empty, and by the time it asks socketHasConnected the reply and the close have both
    # arrived. What the peer sent before it closed is still the answer.
    # The order is held by events, not by timing: the peer answers (and closes) only once the
    # library has asked socketHasConnected after sending, and that read then misses the reply.
    import threading

    from arcsmm.conformance.arcs.sockets import SocketTable
    real_read, real_closed = SocketTable.read, SocketTable.peer_has_closed
    asked = threading.Event()          # the library asked about the close after its request went out
    if controller.has_connected != "tracks_peer":
        asked.set()                    # it cannot learn of the close: only the missed read to hold
    missed = []

    def peer_has_closed(self, name):
        closed = real_closed(self, name)
        conn = self._by_name.get(name)
        if conn is not None and conn.requests and not closed:
            asked.set()
        return closed

    def read_just_before_the_reply(self, name, *args, **kwargs):
        if not missed and asked.is_set() and self.is_open(name) and self._by_name[name].requests:
            deadline = time.monotonic() + 5.0
            while not real_closed(self, name) and time.monotonic() < deadline:
                time.sleep(0.005)
            missed.append(name)
            return None
        return real_read(self, name, *args, **kwargs)

    def answer_once_asked(request):
        asked.wait(5.0)
        return Reply("101,1102", close=True)

    monkeypatch.setattr(SocketTable, "peer_has_closed", peer_has_closed)
    monkeypatch.setattr(SocketTable, "read", read_just_before_the_reply)
    with ScriptedPeer(answer_once_asked) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 0)", controller=controller, timeout=3.0)
    assert missed and asked.is_set()
    assert (run.last_call()["g_mm_status"], run.last_call()["error"]) == (1102, None)


def test_a_reply_arriving_in_pieces_is_joined_under_every_variant(controller):
    # On the wall clock a read may take half a reply (or, on some controllers, hold it until the \r).
    with ScriptedPeer([Reply("101,1102", split_s=0.1), Reply("102,1100,1,0,0", split_s=0.1)]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 0)\nN = mm_get_vis_data(1)", clock=WallClock(), timeout=2.0,
                     controller=controller)
    assert [(c["g_mm_status"], c["error"]) for c in run.calls()[2:]] == [(1102, None), (1100, None)]


def test_a_library_that_does_not_clear_the_variable_reads_stale_text_where_the_controller_keeps_it():
    # The reason mm_arcs.lua clears "mm_reply" before every read: arcs-api.md §3.3.
    from arcsmm.conformance.arcs.api import library_source
    broken = library_source().replace('local function read_pending()\n  setString(READ_VARIABLE, "")\n',
                                      "local function read_pending()\n")
    assert broken != library_source()
    for controller in ("strict", "codes"):   # an empty read keeps the old text / clears it
        with ScriptedPeer([Reply("101,1102", split_s=0.1)]) as peer:
            run = run_mm(peer, "mm_start_vision(1, 0, 0)", clock=WallClock(), timeout=1.0, controller=controller,
                         library=broken)
        # Kept: the first half is taken again at every empty poll, and the frame is garbage.
        assert (run.last_call()["g_mm_status"] == 1102) is (controller == "codes"), controller
