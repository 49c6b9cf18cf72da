"""A Python robot-side client over the codec: connect, send one request, read one reply.

Used by ``arcsmm demo``, by certification (arcsmm playing the robot) and by tests. Every
read has a timeout; a reply is one ``\\r``-terminated frame. No protocol state here beyond
the framing buffer and the request/response pairing of one connection.
"""
from __future__ import annotations

import socket
import time
from dataclasses import dataclass

from . import catalog as cat
from . import codec
from . import messages as m
from .codec import Framer, Oversized


class ClientError(Exception):
    """The peer could not be reached, went silent, closed, or sent something unreadable."""

    def __init__(self, message: str, cause: str) -> None:
        super().__init__(message)
        self.cause = cause          # connect | timeout | closed | parse | echo


@dataclass(frozen=True)
class Exchange:
    request: bytes
    response: bytes
    parsed: m.Response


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
        self._sock: socket.socket | None = None
        self._framer = Framer(max_line=1 << 20)
        self._frames: list[bytes] = []

    # ---------------------------------------------------------------- connection
    def connect(self) -> None:
        if self._sock is not None:
            return
        try:
            self._sock = socket.create_connection((self.host, self.port), timeout=self.timeout)
        except OSError as exc:
            raise ClientError(f"cannot connect to {self.host}:{self.port}: {exc.strerror or exc}", "connect") from None
        self._sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._framer = Framer(max_line=1 << 20)
        self._frames = []

    def close(self) -> None:
        if self._sock is not None:
            try:
                self._sock.close()
            finally:
                self._sock = None

    def __enter__(self) -> "RobotClient":
        if not self.per_command:
            self.connect()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ raw I/O
    def send_raw(self, data: bytes) -> None:
        self.connect()
        assert self._sock is not None
        try:
            self._sock.sendall(data)
        except OSError as exc:
            self.close()
            raise ClientError(f"send failed: {exc}", "closed") from None

    def read_frame(self, timeout: float | None = None) -> bytes:
        """The next complete response frame (with its ``\\r``)."""
        if self._frames:
            return self._frames.pop(0)
        if self._sock is None:
            raise ClientError("not connected", "closed")
        deadline = time.monotonic() + (self.timeout if timeout is None else timeout)
        while not self._frames:
            left = deadline - time.monotonic()
            if left <= 0:
                raise ClientError(f"no complete reply within {self.timeout if timeout is None else timeout:g} s",
                                  "timeout")
            self._sock.settimeout(left)
            try:
                data = self._sock.recv(65536)
            except socket.timeout:
                continue
            except OSError as exc:
                self.close()
                raise ClientError(f"connection failed: {exc}", "closed") from None
            if not data:
                self.close()
                raise ClientError("the vision system closed the connection", "closed")
            for frame in self._framer.feed(data):
                if isinstance(frame, Oversized):
                    raise ClientError("reply longer than any layout allows", "parse")
                self._frames.append(frame)
        return self._frames.pop(0)

    # ---------------------------------------------------------------- exchanges
    def exchange(self, request: m.Request | bytes, timeout: float | None = None) -> Exchange:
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
        return Exchange(data, reply, parsed)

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
