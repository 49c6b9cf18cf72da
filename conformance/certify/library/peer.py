"""Robot-side certification: the vision system a library under test talks to, on a loopback port.

It answers every request frame with the reference model of the certification fixture, except
where the case scripts a fault (an error code, an exact reply such as a wrong echo, a short reply,
silence, a late reply, a closed socket, a reply in two halves). It logs what it did with each
request, so the judge knows which local failures arcsmm caused, and it tells the simulated runtime
when it has nothing more to say (so simulated time may jump at once). It judges nothing.

Faults that take time take it on the runtime's clock, never the wall clock: the second half of a
``slow`` reply is held until the runtime's (simulated) clock reaches its time, and the runtime
hands it over then (``release_due``, called after every advance of its clock). What the library
under test sees therefore does not depend on the machine's load.
"""
from __future__ import annotations

import socket
import threading
import time
from dataclasses import dataclass, field
from typing import Any

from ...vision.scene import Scene
from ...protocol.clock import Clock, WallClock
from ...vision.system import VisionSystem

FAULT_KINDS = ("error", "reply", "silence", "late", "close", "short", "slow")
SLOW_DELAY_S = 0.3              # slow: the answer's second half follows after this (well inside the timeout)
# What the library must make of a fault: a reply it takes at face value, or a local failure (3099).
COMM_FAULTS = frozenset({"silence", "late", "close", "short", "echo"})
IDLE_WAIT_S = 1.0            # how long "is the peer idle?" waits for the peer to see a request


@dataclass(frozen=True)
class Fault:
    """``do`` the fault to the ``nth`` request (1-based; 0 = every one) whose command is ``on``
    (``cmd:`` in the case data: YAML 1.1 reads a bare ``on`` as true)."""
    on: int
    do: str
    nth: int = 1
    code: int | None = None         # error: the status sent as "<cmd>,<code>"
    text: str | None = None         # reply: the exact frame sent (\r added)
    then: str = "silence"           # short: after the cut-off bytes, "silence" or "close"
    local: bool | None = None       # reply: a local failure for the library (a wrong echo, garbage)
    delay: float = SLOW_DELAY_S     # slow: seconds of the runtime's clock between the two halves

    @classmethod
    def from_raw(cls, raw: dict[str, Any]) -> "Fault":
        do = str(raw["do"])
        if do not in FAULT_KINDS:
            raise ValueError(f"unknown fault {do!r} (known: {', '.join(FAULT_KINDS)})")
        nth = raw.get("nth", 1)
        return cls(int(raw["cmd"]), do, 0 if nth == "all" else int(nth),
                   None if raw.get("code") is None else int(raw["code"]),
                   None if raw.get("text") is None else str(raw["text"]), str(raw.get("then", "silence")),
                   None if raw.get("local") is None else bool(raw["local"]), float(raw.get("delay", SLOW_DELAY_S)))

    @property
    def comm_failure(self) -> bool:
        """The library must treat the outcome as a local communication failure (3099)."""
        if self.do == "reply":
            return bool(self.local)
        return self.do in COMM_FAULTS


@dataclass
class PeerAction:
    """What the peer did with one request frame."""
    conn: int
    request: bytes                  # without its \r
    cmd: int | None
    fault: Fault | None
    reply: bytes | None             # what was sent for it (None: nothing, or held)


@dataclass
class _Conn:
    index: int
    sock: socket.socket
    held: bytes | None = None       # a late reply, sent before the answer to the next request
    unframed: int = 0               # bytes sent after the last \r
    send_lock: threading.Lock = field(default_factory=threading.Lock)


@dataclass
class FixturePeer:
    profile: str
    faults: tuple[Fault, ...]
    scene: Scene                        # the certification fixture (loaded once per run by the caller)
    clock: Clock = field(default_factory=WallClock)   # the runtime's: when a slow reply's rest is due
    actions: list[PeerAction] = field(default_factory=list)

    def __post_init__(self) -> None:
        # On the runtime's clock, as the library is: a notify's 3 s lifetime (and any other time the
        # model keeps) is then simulated time, not how long this machine took to get there.
        self.model = VisionSystem(self.scene, self.profile, clock=self.clock)
        self._lock = threading.Condition()
        self._counts: dict[int, int] = {}
        self._handled = 0           # request frames fully dealt with
        self._due: list[tuple[float, _Conn, bytes]] = []   # (clock time, connection, bytes) of slow replies
        self._framed_sent = 0       # bytes sent up to and including a \r
        self.connections = 0
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._server.bind(("127.0.0.1", 0))
        self._server.listen(16)
        self._server.settimeout(0.05)
        self.address = ("127.0.0.1", self._server.getsockname()[1])
        self._accept = threading.Thread(target=self._accept_loop, name="arcsmm-cert-peer", daemon=True)
        self._accept.start()

    # ------------------------------------------------------------------ lifecycle
    def close(self) -> None:
        self._stop.set()
        self._accept.join(timeout=2)
        for t in self._threads:
            t.join(timeout=2)
        self._server.close()

    def __enter__(self) -> "FixturePeer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ the runtime's question
    def idle(self, requests_sent: int, framed_received: int) -> bool:
        """True when the peer has dealt with every request the runtime sent and the runtime holds
        every whole frame the peer sent: nothing more comes until the library sends again."""
        deadline = time.monotonic() + IDLE_WAIT_S
        with self._lock:
            while self._handled < requests_sent:
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self._lock.wait(left)
            return self._framed_sent == framed_received

    # ------------------------------------------------------------------ serving
    def _accept_loop(self) -> None:
        while not self._stop.is_set():
            try:
                sock, _ = self._server.accept()
            except (socket.timeout, OSError):
                continue
            with self._lock:
                self.connections += 1
                conn = _Conn(self.connections, sock)
            t = threading.Thread(target=self._serve, args=(conn,), daemon=True)
            self._threads.append(t)
            t.start()

    def _serve(self, conn: _Conn) -> None:
        conn.sock.settimeout(0.05)
        buffer = b""
        try:
            while not self._stop.is_set():
                try:
                    chunk = conn.sock.recv(65536)
                except socket.timeout:
                    continue
                except OSError:
                    return
                if not chunk:
                    return          # the library closed: a held late reply has nowhere to go
                buffer += chunk
                while b"\r" in buffer:
                    raw, _, buffer = buffer.partition(b"\r")
                    frame = raw.lstrip(b"\n")
                    if not frame:       # an empty frame is no request, but it was dealt with
                        with self._lock:
                            self._handled += 1
                            self._lock.notify_all()
                        continue
                    if not self._answer(conn, frame):
                        return
        finally:
            try:
                conn.sock.close()
            except OSError:
                pass

    def _match(self, cmd: int | None) -> Fault | None:
        if cmd is None:
            return None
        count = self._counts[cmd] = self._counts.get(cmd, 0) + 1
        for fault in self.faults:
            if fault.on == cmd and (fault.nth == 0 or fault.nth == count):
                return fault
        return None

    def _answer(self, conn: _Conn, frame: bytes) -> bool:
        """Deal with one request frame; False when the connection is to be closed."""
        head = frame.split(b",", 1)[0].strip()
        cmd = int(head) if head.isdigit() else None
        with self._lock:
            fault = self._match(cmd)
        out = b""
        if conn.held is not None:       # the late reply goes out first
            out, conn.held = conn.held, None
        keep_open = True
        reply: bytes | None
        if fault is None:
            reply = self.model.handle_frame(frame)
        elif fault.do == "error":
            reply = f"{cmd},{fault.code}\r".encode("ascii")
        elif fault.do == "reply":
            reply = (fault.text or "").encode("latin-1") + b"\r"
        elif fault.do == "late":
            conn.held = self.model.handle_frame(frame)
            reply = None
        elif fault.do == "short":
            whole = self.model.handle_frame(frame).rstrip(b"\r")
            reply = whole[: max(1, len(whole) // 2)]
            keep_open = fault.then != "close"
        elif fault.do == "close":
            reply, keep_open = None, False
        elif fault.do == "slow":
            # Half the answer now, the rest once the runtime's clock has moved on by the delay: the
            # library must poll, and join the pieces (a read may deliver a partial message, or
            # hold it until the \r: the variant's).
            reply = self.model.handle_frame(frame)
            first = reply[: len(reply) // 2]
            with self._lock:
                self._due.append((self.clock.monotonic() + fault.delay, conn, reply[len(first):]))
            reply = first
        else:                           # silence
            reply = None
        out += reply or b""
        sent_ok = self._send(conn, out)
        with self._lock:
            self.actions.append(PeerAction(conn.index, frame, cmd, fault, reply))
            self._handled += 1
            self._lock.notify_all()
        if not keep_open:
            try:
                conn.sock.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
        return keep_open and sent_ok

    def _send(self, conn: _Conn, out: bytes) -> bool:
        """Send ``out`` on ``conn`` and count its framed bytes (what ``idle`` compares)."""
        if not out:
            return True
        with conn.send_lock:
            try:
                conn.sock.sendall(out)
            except OSError:
                return False
            with self._lock:
                end = out.rfind(b"\r") + 1
                if end:
                    self._framed_sent += conn.unframed + end
                    conn.unframed = len(out) - end
                else:
                    conn.unframed += len(out)
                self._lock.notify_all()
        return True

    # ------------------------------------------------------------------ the runtime's clock
    def release_due(self) -> None:
        """Send every held piece whose time the runtime's clock has reached (called by the runtime
        after each advance of its clock, in its own thread, before the program reads again)."""
        now = self.clock.monotonic()
        with self._lock:
            due = [d for d in self._due if d[0] <= now]
            self._due = [d for d in self._due if d[0] > now]
        for _, conn, data in sorted(due, key=lambda d: d[0]):
            self._send(conn, data)


__all__ = ["Fault", "FixturePeer", "PeerAction", "FAULT_KINDS"]
