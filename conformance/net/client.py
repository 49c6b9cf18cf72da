"""A Python robot-side client over the codec: connect, send one request, read one reply.

Used by ``arcsmm demo``, by certification (arcsmm playing the robot) and by tests. Every
read has a timeout; a reply is one ``\\r``-terminated frame. No protocol state here beyond
the framing buffer and the request/response pairing of one connection.
"""
from __future__ import annotations

import errno
import socket
import time
from dataclasses import dataclass

from ..protocol import catalog as cat
from ..protocol import codec
from ..protocol import messages as m
from ..protocol.codec import Framer, Oversized
from .server import format_address


class ClientError(Exception):
    """The peer could not be reached, went silent, closed, or sent something unreadable."""

    def __init__(self, message: str, cause: str) -> None:
        super().__init__(message)
        self.cause = cause          # connect | timeout | closed | parse | echo


class TargetUnreachable(Exception):
    """The vision system under test accepted no connection at the start (``replay --against`` and
    ``certify`` exit 2 with this one line)."""


@dataclass(frozen=True)
class RoundTrip:
    """One request as sent and the reply frame read for it, parsed."""
    request: bytes
    response: bytes
    parsed: m.Response


READ_CHUNK = 65536
MAX_REPLY_LINE = 1 << 20       # a reader, not the server: no reply layout comes near it


class FrameSocket:
    """A blocking robot-side TCP connection reading ``\\r`` frames within a deadline; the bytes that
    arrived without a terminator stay in ``pending`` (FRM-001 rather than silence). The read loop of
    the Python client and of ``replay --against``. ``OSError`` when it cannot connect."""

    def __init__(self, host: str, port: int, connect_timeout: float, conn: int = 0) -> None:
        self.conn = conn                         # its number in a trace being written (replay)
        self.sock = socket.create_connection((host, port), timeout=connect_timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        local = self.sock.getsockname()
        self.local = format_address(local[0], local[1])   # kept: the trace names it after the close
        self.framer = Framer(max_line=MAX_REPLY_LINE)
        self.frames: list[bytes] = []
        self.closed_by_peer: str | None = None   # "close" | "reset"
        self.error: OSError | None = None        # what ended it, when an error did
        self.oversized = False                   # a line past MAX_REPLY_LINE arrived (and was dropped)

    @property
    def pending(self) -> bytes:
        return self.framer.pending

    def send(self, data: bytes) -> bool:
        try:
            self.sock.sendall(data)
            return True
        except OSError as exc:
            self.error = exc
            self.closed_by_peer = "reset" if exc.errno in (errno.ECONNRESET, errno.EPIPE) else "close"
            return False

    def read_frame(self, timeout: float) -> bytes | None:
        """The next frame, or None on timeout / close (``closed_by_peer`` says which)."""
        deadline = time.monotonic() + timeout
        while not self.frames and self.closed_by_peer is None:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            self.sock.settimeout(left)
            try:
                data = self.sock.recv(READ_CHUNK)
            except socket.timeout:
                continue
            except OSError as exc:
                self.error, self.closed_by_peer = exc, "reset"
                break
            if not data:
                self.closed_by_peer = "close"
                break
            for frame in self.framer.feed(data):
                if isinstance(frame, Oversized):
                    self.oversized = True
                else:
                    self.frames.append(frame)
        return self.frames.pop(0) if self.frames else None

    def close(self) -> None:
        try:
            self.sock.close()
        except OSError:
            pass


class RobotClient:
    """One robot connection to a vision system. ``per_command`` opens a new connection
    for every request (how older robot libraries talk)."""

    def __init__(self, host: str, port: int, timeout: float = 10.0, profile: str = cat.DEFAULT_PROFILE,
                 per_command: bool = False) -> None:
        self.host = host
        self.port = port
        self.timeout = timeout
        self.profile = cat.get_profile(profile)
        self.per_command = per_command
        self._link: FrameSocket | None = None

    # ---------------------------------------------------------------- connection
    def connect(self) -> None:
        if self._link is not None:
            return
        try:
            self._link = FrameSocket(self.host, self.port, self.timeout)
        except OSError as exc:
            raise ClientError(f"cannot connect to {self.host}:{self.port}: {exc.strerror or exc}", "connect") from None

    def close(self) -> None:
        if self._link is not None:
            try:
                self._link.close()
            finally:
                self._link = None

    def __enter__(self) -> "RobotClient":
        if not self.per_command:
            self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ raw I/O
    def send_raw(self, data: bytes) -> None:
        self.connect()
        assert self._link is not None
        if not self._link.send(data):
            error = self._link.error
            self.close()
            raise ClientError(f"send failed: {error}", "closed")

    def read_frame(self, timeout: float | None = None) -> bytes:
        """The next complete response frame (with its ``\\r``)."""
        link = self._link
        if link is None:
            raise ClientError("not connected", "closed")
        wait = self.timeout if timeout is None else timeout
        frame = link.read_frame(wait)
        if link.oversized:
            raise ClientError("reply longer than any layout allows", "parse")
        if frame is not None:
            return frame
        if link.closed_by_peer is not None:
            error = link.error
            self.close()
            raise ClientError(f"connection failed: {error}" if error else "the vision system closed the connection",
                              "closed")
        raise ClientError(f"no complete reply within {wait:g} s", "timeout")

    # ---------------------------------------------------------------- exchanges
    def exchange(self, request: m.Request | bytes, timeout: float | None = None) -> RoundTrip:
        """Send one request and read its reply (with a new connection if per_command)."""
        data = request if isinstance(request, bytes) else codec.format_request(request, self.profile)
        try:
            self.send_raw(data)
            reply = self.read_frame(timeout)
        finally:
            if self.per_command:
                self.close()
        parsed_request = None if isinstance(request, bytes) else request
        try:
            parsed = codec.parse_response(reply, self.profile, parsed_request)
        except codec.FrameError as exc:
            raise ClientError(f"unparseable reply {reply!r}: {exc}", "parse") from None
        return RoundTrip(data, reply, parsed)

    def request(self, request: m.Request, timeout: float | None = None) -> m.Response:
        ex = self.exchange(request, timeout)
        sent = m.command_of(request)
        if m.command_of(ex.parsed) != sent:
            raise ClientError(f"reply {ex.response!r} does not echo command {sent}", "echo")
        return ex.parsed

    def fetch_all(self, request: m.Request, timeout: float | None = None) -> list[m.Response]:
        """Repeat a fetch while all-sent is 0 (bounded like the robot library: 50 / 1,000)."""
        spec = cat.command(m.command_of(request))
        cap = cat.SINGLE_FETCH_CAP if spec.per_reply == "single" else cat.BATCH_FETCH_CAP
        replies: list[m.Response] = []
        for _ in range(cap):
            reply = self.request(request, timeout)
            replies.append(reply)
            if getattr(reply, "all_sent", 1) != 0:
                return replies
        raise ClientError(f"fetch {spec.code} did not finish within {cap} replies", "parse")


def timed_cycles(host: str, port: int, requests: list[bytes], count: int, *, pause_s: float = 0.02,
                 timeout: float = 30.0) -> list[float]:
    """Seconds per cycle of a well-behaved robot (one request outstanding at a time), sorted: the
    yardstick of the fairness tests and the flood benchmark."""
    latencies = []
    with RobotClient(host, port, timeout=timeout) as client:
        for _ in range(count):
            started = time.perf_counter()
            for request in requests:
                client.exchange(request)
            latencies.append(time.perf_counter() - started)
            time.sleep(pause_s)
    return sorted(latencies)
