"""Misbehaving clients for a vision system (or the recording proxy) on loopback: the floods of issue 13.

    python bench/flood.py HOST PORT [--pipeline N] [--silent BYTES] [--resetters K] [--seconds S]

Runs, each in a thread of this process, until all are done or ``--seconds`` passed:

- ``--pipeliners`` **pipeliners** (default 1): each sends ``901\\r`` x N in one go and reads the
  answers at ``--read-rate`` bytes per second;
- a **silent** client: sends BYTES of ``901\\r`` and never reads an answer;
- K **resetters**: each, ``--reset-rounds`` times, connects, sends ``--reset-bytes`` of ``901\\r``
  and resets the connection (RST) without reading.

Prints ``flooding`` (flushed) once every client has connected, and when it ends one JSON line of
what each client sent and received. A client the server closes or resets stops quietly: that is
one of the outcomes being measured, not an error. Used by bench/bench_flood.py and by the
fairness tests (tests/commands/test_serve_command.py, tests/capture/test_record.py, tests/replay/test_replay_serve.py).
"""
from __future__ import annotations

import argparse
import json
import socket
import struct
import sys
import threading
import time

REQUEST = b"901\r"
ANSWER = len(b"901,9100,1,1,1\r")   # what the reference vision system answers (profile 2.x)


def pipeliner(index: int, host: str, port: int, count: int, read_rate: int, deadline: float, out: dict,
              connected: threading.Barrier) -> None:
    sent = received = 0
    try:
        with socket.create_connection((host, port), timeout=5) as sock:
            connected.wait(10)
            payload = REQUEST * count
            sock.settimeout(0.05)
            view = memoryview(payload)
            block = max(1, read_rate // 100)              # read ~100 times a second
            while time.monotonic() < deadline and (sent < len(payload) or received < count * ANSWER):
                if sent < len(payload):
                    try:
                        sent += sock.send(view[sent:sent + 65536])
                    except socket.timeout:
                        pass
                try:
                    data = sock.recv(block)
                except socket.timeout:
                    continue
                if not data:
                    break
                received += len(data)
                time.sleep(0.01)
    except (OSError, threading.BrokenBarrierError):
        pass
    out[f"pipeliner{index}" if index else "pipeliner"] = {"sent": sent, "received": received}


def silent(host: str, port: int, size: int, deadline: float, out: dict, connected: threading.Barrier) -> None:
    sent = 0
    ended = "deadline"
    try:
        with socket.create_connection((host, port), timeout=5) as sock:
            connected.wait(10)
            payload = memoryview(REQUEST * (size // len(REQUEST)))
            sock.settimeout(0.2)
            while sent < len(payload) and time.monotonic() < deadline:
                try:
                    sent += sock.send(payload[sent:sent + 65536])
                except socket.timeout:
                    continue
            ended = "sent all"
            # Never reads; waits for the server to give up on it (a reset shows in SO_ERROR).
            while time.monotonic() < deadline:
                time.sleep(0.05)
                if sock.getsockopt(socket.SOL_SOCKET, socket.SO_ERROR):
                    ended = "reset by the server"
                    break
    except OSError as exc:
        ended = f"closed by the server ({type(exc).__name__})"
    except threading.BrokenBarrierError:
        ended = "never connected"
    out["silent"] = {"sent": sent, "ended": ended}


def resetter(index: int, host: str, port: int, rounds: int, size: int, deadline: float, out: dict,
             connected: threading.Barrier) -> None:
    done = 0
    payload = REQUEST * (size // len(REQUEST))
    linger = struct.pack("ii", 1, 0)
    first = True
    for _ in range(rounds):
        if time.monotonic() >= deadline:
            break
        try:
            sock = socket.create_connection((host, port), timeout=5)
        except OSError:
            time.sleep(0.01)
            continue
        try:
            if first:
                first = False
                connected.wait(10)
            sock.settimeout(1)
            sock.sendall(payload)
            time.sleep(0.02)                              # let the server start on it
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, linger)
            done += 1
        except (OSError, threading.BrokenBarrierError):
            pass
        finally:
            sock.close()                                  # RST: SO_LINGER 0
    out[f"resetter{index}"] = {"resets": done}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("host")
    parser.add_argument("port", type=int)
    parser.add_argument("--pipeline", type=int, default=20_000, help="901s each pipeliner sends")
    parser.add_argument("--pipeliners", type=int, default=1, help="pipelining clients (0 for none)")
    parser.add_argument("--read-rate", type=int, default=100_000, help="bytes/s the pipeliner reads")
    parser.add_argument("--silent", type=int, default=1_000_000, help="bytes the silent client sends")
    parser.add_argument("--resetters", type=int, default=3)
    parser.add_argument("--reset-rounds", type=int, default=20)
    parser.add_argument("--reset-bytes", type=int, default=65536)
    parser.add_argument("--seconds", type=float, default=5.0, help="every client stops by then")
    args = parser.parse_args(argv)
    deadline = time.monotonic() + args.seconds
    out: dict = {}
    pipeliners = args.pipeliners if args.pipeline else 0
    clients = pipeliners + (1 if args.silent else 0) + args.resetters
    connected = threading.Barrier(clients + 1)
    threads = []
    for i in range(pipeliners):
        threads.append(threading.Thread(target=pipeliner, args=(i, args.host, args.port, args.pipeline,
                                                                args.read_rate, deadline, out, connected)))
    if args.silent:
        threads.append(threading.Thread(target=silent, args=(args.host, args.port, args.silent, deadline, out,
                                                             connected)))
    for i in range(args.resetters):
        threads.append(threading.Thread(target=resetter, args=(i, args.host, args.port, args.reset_rounds,
                                                               args.reset_bytes, deadline, out, connected)))
    for thread in threads:
        thread.daemon = True
        thread.start()
    try:
        connected.wait(10)
    except threading.BrokenBarrierError:
        pass
    print("flooding", flush=True)
    for thread in threads:
        thread.join(max(0.0, deadline - time.monotonic()) + 5)
    print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
