"""Host an asyncio TCP service in-process: its own event loop in a daemon thread.

The simulated server and the recording proxy both have the shape ``async start() -> (host, port)``
and ``async close()``; the demo, ``arcsmm run`` and the tests run them beside synchronous code
(the Lua runtime, a blocking client) through :class:`ServiceThread`.
"""
from __future__ import annotations

import asyncio
import contextlib
import threading
from typing import Any, Callable, Collection


class ServiceThread:
    """Runs ``service`` on a private event loop; ``start()`` returns once it listens."""

    def __init__(self, service: Any, name: str) -> None:
        self.service = service
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self.address: tuple[str, int] | None = None

    def _run(self) -> None:
        asyncio.set_event_loop(self._loop)
        try:
            self.address = self._loop.run_until_complete(self.service.start())
        except BaseException as exc:  # reported to the starting thread
            self._error = exc
            self._ready.set()
            return
        self._ready.set()
        self._loop.run_forever()
        self._loop.run_until_complete(self.service.close())
        self._loop.close()

    def start(self) -> tuple[str, int]:
        self._thread.start()
        self._ready.wait(10)
        if self._error is not None:
            raise self._error
        assert self.address is not None
        return self.address

    def call(self, action: Callable[[], None]) -> None:
        """Run ``action`` on the service's loop and wait until it has run (state the loop owns)."""
        done = threading.Event()

        def run() -> None:
            try:
                action()
            finally:
                done.set()
        self._loop.call_soon_threadsafe(run)
        done.wait(10)

    def stop(self) -> None:
        """Close the service (it records what it must) and end the thread."""
        if self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(10)

    def __enter__(self) -> "ServiceThread":
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()


async def close_listener(server: asyncio.AbstractServer | None, tasks: Collection[asyncio.Task],
                         grace: float = 0.0) -> None:
    """Stop accepting, give the connection tasks ``grace`` seconds to end by themselves (the set
    is read again after it: tasks remove themselves), then cancel the rest and wait for each to
    finish its own cleanup (recording partial frames and the close), whatever it ends with."""
    if server is not None:
        server.close()
    if grace > 0 and tasks:
        await asyncio.wait(list(tasks), timeout=grace)
    pending = list(tasks)
    for task in pending:
        task.cancel()
    for task in pending:
        with contextlib.suppress(asyncio.CancelledError, Exception):
            await task
    if server is not None:
        with contextlib.suppress(Exception):
            await server.wait_closed()
