"""What the server and recorder benchmarks share: a scene, a minimal server, a load of 8 robots.

Not a benchmark itself (no ``bench_`` prefix). Each of the 8 robots talks to its own Mech-Vision
project of one scene (the demo's seven boxes, copied into projects 1-8), so their cycles do not
disturb each other's state and every answer is known in advance: the reference vision system
computes it in this process, and every answer the robots read is compared with it byte for byte.

    python bench/loopback_load.py --minimal-server SCENE.json    # the baseline, as a process

The minimal server is what the issue measures against: asyncio streams, one ``readuntil(b"\\r")``
per request, the answer looked up in a dict, ``write`` + ``drain``. No parsing, no model, no trace.
"""
from __future__ import annotations

import argparse
import asyncio
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import yaml

ROBOTS = 8
ZEROS = ",".join(["0.0"] * 6)


def cycle_requests(project: int) -> list[bytes]:
    """One pick cycle of robot ``project``: start its Mech-Vision project, fetch the points."""
    return [f"101,{project},0,0,{ZEROS}\r".encode(), f"102,{project}\r".encode()]


def write_scene(path: str, robots: int = ROBOTS) -> str:
    """The demo scene with its box-locating project copied into projects 1..robots (JSON)."""
    from arcsmm.conformance.data import __file__ as data_init
    demo = yaml.safe_load(Path(data_init).with_name("scene_demo.yaml").read_text(encoding="utf-8"))
    boxes = demo["projects"][1]
    demo["name"] = "bench-8-robots"
    demo["projects"] = {str(i): dict(boxes, name=f"box-locating-{i}") for i in range(1, robots + 1)}
    Path(path).write_text(json.dumps(demo), encoding="utf-8")
    return path


def expected_answers(scene_path: str, robots: int = ROBOTS) -> dict[bytes, bytes]:
    """request frame -> the reference vision system's answer, checked to be a success with points."""
    from arcsmm.conformance.protocol import codec
    from arcsmm.conformance.protocol import messages as m
    from arcsmm.conformance.protocol.clock import WallClock
    from arcsmm.conformance.scene_files import load_scene
    from arcsmm.conformance.vision.system import VisionSystem
    system = VisionSystem(load_scene(scene_path), clock=WallClock())
    answers: dict[bytes, bytes] = {}
    for project in range(1, robots + 1):
        start, fetch = cycle_requests(project)
        answers[start] = system.handle_frame(start)
        answers[fetch] = system.handle_frame(fetch)
        points = codec.parse_response(answers[fetch], system.profile)
        if not isinstance(points, m.VisionPoints) or len(points.points) != 7:
            raise SystemExit(f"the bench scene answers {answers[fetch]!r}, not 7 vision points")
    return answers


# ------------------------------------------------------------------------------ processes
def start_process(args: list[str], env: dict | None = None) -> tuple[subprocess.Popen, str, int]:
    """Start a process that prints ``listening on HOST:PORT`` when ready."""
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    assert proc.stdout is not None and proc.stderr is not None   # both are PIPEs
    line = proc.stdout.readline()
    if not line.startswith("listening on "):
        proc.kill()
        raise SystemExit(f"{' '.join(args[:4])} did not start: {line!r} {proc.stderr.read()}")
    host, port = line.split()[-1].rsplit(":", 1)
    return proc, host, int(port)


def arcsmm(*args: str) -> tuple[subprocess.Popen, str, int]:
    return start_process([sys.executable, "-m", "arcsmm", *args])


def minimal_server(scene_path: str) -> tuple[subprocess.Popen, str, int]:
    return start_process([sys.executable, os.path.abspath(__file__), "--minimal-server", scene_path])


def stop_process(proc: subprocess.Popen) -> str:
    """SIGTERM, wait, and the process's stderr."""
    proc.send_signal(signal.SIGTERM)
    try:
        _, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        _, err = proc.communicate()
    return err


def _serve_minimal(answers: dict[bytes, bytes]) -> None:
    async def handle(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        try:
            while True:
                line = await reader.readuntil(b"\r")
                writer.write(answers.get(line, b"0,3001\r"))
                await writer.drain()
        except (asyncio.IncompleteReadError, ConnectionError):
            pass
        finally:
            writer.close()

    async def main() -> None:
        server = await asyncio.start_server(handle, "127.0.0.1", 0)
        host, port = server.sockets[0].getsockname()[:2]
        print(f"listening on {host}:{port}", flush=True)
        stop = asyncio.Event()
        asyncio.get_running_loop().add_signal_handler(signal.SIGTERM, stop.set)
        await stop.wait()
        server.close()

    asyncio.run(main())


# ----------------------------------------------------------------------------------- load
@dataclass
class Load:
    """What ``robots`` clients doing back-to-back cycles for ``seconds`` achieved."""
    requests: int
    seconds: float
    cycles: list[float]            # seconds per cycle, every client's, sorted
    wrong: int                     # answers that differ from the reference's
    cpu_s: float = float("nan")    # CPU seconds the measured process(es) used meanwhile

    @property
    def cpu_us_per_request(self) -> float:
        """Robust where the rate is not: on a shared machine a process waits for a core, but the
        CPU time it uses per request does not change much."""
        return self.cpu_s / self.requests * 1e6 if self.requests else float("nan")

    @property
    def rate(self) -> float:
        return self.requests / self.seconds

    def percentile(self, q: float) -> float:
        return self.cycles[min(len(self.cycles) - 1, int(q * (len(self.cycles) - 1)))] if self.cycles else float("nan")


def _robot(host: str, port: int, project: int, answers: dict[bytes, bytes], go: threading.Event,
           stop: threading.Event, out: list) -> None:
    requests = cycle_requests(project)
    expected = [answers[r] for r in requests]
    cycles: list[float] = []
    done = wrong = 0
    with socket.create_connection((host, port), timeout=30) as sock:
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        go.wait()
        buffer = b""
        while not stop.is_set():
            started = time.perf_counter()
            for request, answer in zip(requests, expected):
                sock.sendall(request)
                while b"\r" not in buffer:
                    chunk = sock.recv(65536)
                    if not chunk:
                        raise ConnectionError(f"robot {project}: the server closed the connection")
                    buffer += chunk
                frame, _, buffer = buffer.partition(b"\r")
                wrong += frame + b"\r" != answer
                done += 1
            cycles.append(time.perf_counter() - started)
    out.append((done, cycles, wrong))


def cpu_seconds(pids: list[int]) -> float:
    """User + system CPU time of processes so far (Linux /proc; nan elsewhere)."""
    total = 0.0
    try:
        for pid in pids:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return float("nan")
    return total


def run_load(host: str, port: int, answers: dict[bytes, bytes], seconds: float, robots: int = ROBOTS,
             pids: Sequence[int] = ()) -> Load:
    """``robots`` threads, each a robot doing 101 + 102 cycles back to back for ``seconds``
    (one request outstanding per robot, like a real one); ``pids``' CPU time is measured over the
    same span. Connecting is not timed."""
    go, stop = threading.Event(), threading.Event()
    out: list = []
    threads = [threading.Thread(target=_robot, args=(host, port, i, answers, go, stop, out), daemon=True)
               for i in range(1, robots + 1)]
    for thread in threads:
        thread.start()
    time.sleep(0.2)                     # every robot connected
    cpu_before = cpu_seconds(list(pids))
    started = time.perf_counter()
    go.set()
    time.sleep(seconds)
    stop.set()
    for thread in threads:
        thread.join(60)
    elapsed = time.perf_counter() - started
    cpu = cpu_seconds(list(pids)) - cpu_before
    if len(out) != robots:
        raise SystemExit(f"only {len(out)} of {robots} robots finished")
    return Load(sum(o[0] for o in out), elapsed, sorted(c for o in out for c in o[1]), sum(o[2] for o in out), cpu)


def answers_verdict(wrong: dict[str, int], recorded: int, frames: int, what: str) -> int:
    """Exit status of a loopback benchmark: 1 (with the reason on stderr) when an answer differed from
    the reference vision system's or the trace holds fewer messages than the frames that passed."""
    if any(wrong.values()):
        print("FAILED: some answers differ from the reference vision system's", file=sys.stderr)
        return 1
    if recorded < frames:
        print(f"FAILED: the trace holds {recorded} messages, fewer than the {frames} frames {what}",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minimal-server", metavar="SCENE", required=True,
                        help="serve the reference answers of SCENE's 8 robots, minimally")
    options = parser.parse_args()
    _serve_minimal(expected_answers(options.minimal_server))
