"""A scripted vision-side TCP peer for fault injection in the library and runtime tests.

It listens on a free loopback port and answers each request frame from a script: a reply,
silence, a delayed reply, a wrong echo, a short or garbled reply, or a close. It implements
no protocol logic; tests say byte for byte what comes back.
"""
from __future__ import annotations

import socket
import threading
import time
from dataclasses import dataclass
from typing import Callable, Iterable, Union


@dataclass(frozen=True)
class Reply:
    """What the peer does with one request: send ``text`` (``\\r`` added unless ``raw``) after
    ``delay_s``; ``text=None`` is silence; ``close`` closes the connection afterwards; ``split_s``
    sends the first half, waits that long, then the rest (a reply that arrives in pieces)."""

    text: str | None = None
    delay_s: float = 0.0
    close: bool = False
    raw: bool = False
    split_s: float = 0.0


SILENCE = Reply(None)
CLOSE = Reply(None, close=True)

Script = Union[Iterable[Union[Reply, str]], Callable[[str], Union[Reply, str]]]


class ScriptedPeer:
    def __init__(self, script: Script = ()) -> None:
        self._fn = script if callable(script) else None
        self._queue: list[Reply | str] = [] if callable(script) else list(script)
        self._lock = threading.Lock()
        self.requests: list[str] = []  # request frames without their \r, in arrival order
        self.request_conns: list[int] = []  # 1-based connection index of each request
        self.connections = 0
        self._server = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self._server.bind(("127.0.0.1", 0))
        self._server.listen(8)
        self._server.settimeout(0.05)
        self.port = self._server.getsockname()[1]
        self.address = f"127.0.0.1:{self.port}"
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._accept_thread = threading.Thread(target=self._accept_loop, daemon=True)
        self._accept_thread.start()

    def __enter__(self) -> "ScriptedPeer":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._stop.set()
        self._accept_thread.join(timeout=2)
        for t in self._threads:
            t.join(timeout=2)
        self._server.close()

    def _next(self, frame: str) -> Reply:
        with self._lock:
            if self._fn is not None:
                action = self._fn(frame)
            elif self._queue:
                action = self._queue.pop(0)
            else:
                action = SILENCE
        return Reply(action) if isinstance(action, str) else action

    def _accept_loop(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self._server.accept()
            except (socket.timeout, OSError):
                continue
            with self._lock:
                self.connections += 1
                index = self.connections
            t = threading.Thread(target=self._handle, args=(conn, index), daemon=True)
            self._threads.append(t)
            t.start()

    def _handle(self, conn: socket.socket, index: int) -> None:
        conn.settimeout(0.05)
        buffer = b""
        try:
            while not self._stop.is_set():
                try:
                    chunk = conn.recv(65536)
                except socket.timeout:
                    continue
                except OSError:
                    return
                if not chunk:
                    return
                buffer += chunk
                while b"\r" in buffer:
                    raw, _, buffer = buffer.partition(b"\r")
                    frame = raw.decode("latin-1").lstrip("\n")
                    with self._lock:
                        self.requests.append(frame)
                        self.request_conns.append(index)
                    action = self._next(frame)
                    if action.delay_s > 0:
                        time.sleep(action.delay_s)
                    if action.text is not None:
                        data = (action.text if action.raw else action.text + "\r").encode("latin-1")
                        try:
                            if action.split_s > 0:
                                conn.sendall(data[: len(data) // 2])
                                time.sleep(action.split_s)
                                data = data[len(data) // 2:]
                            conn.sendall(data)
                        except OSError:
                            return
                    if action.close:
                        return
        finally:
            conn.close()
