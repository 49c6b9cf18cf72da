"""`arcsmm deploy` and `arcsmm controller`, the two ends of AUBO's script protocol, as real processes
on loopback; and AUBO's own ScriptClient (pyaubo-sdk) as a client of the simulated controller."""
from __future__ import annotations

import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from arcsmm.cli import main
from arcsmm.commands.generate import example_spec, generate
from arcsmm.commands.job_scene import scene_for_job

EXAMPLES = Path(__file__).resolve().parents[2] / "generator" / "examples"
JOBS = sorted(p.stem for p in EXAMPLES.glob("*.yaml"))


class Controller:
    """`arcsmm controller` in its own process, on a free loopback port."""

    def __init__(self, tmp_path: Path, scene: Path, scripts: int, quiet: bool = True) -> None:
        self.trace = tmp_path / "c.mcap"
        self.proc = subprocess.Popen([sys.executable, "-m", "arcsmm", "controller", "--listen", "127.0.0.1:0",
                                      "--scene", str(scene), "--scripts", str(scripts),
                                      "--trace", str(self.trace), *(["-q"] if quiet else [])],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        assert self.proc.stdout is not None and self.proc.stderr is not None  # stdout=PIPE, stderr=PIPE above
        line = self.proc.stdout.readline()
        assert line.startswith("listening on 127.0.0.1:"), line + self.proc.stderr.read()
        self.port = int(line.rsplit(":", 1)[1])

    def finish(self, timeout: float = 120) -> tuple[int, str, str]:
        out, err = self.proc.communicate(timeout=timeout)
        return self.proc.returncode, out, err


def job_scene(tmp_path: Path, kind: str) -> Path:
    path = tmp_path / f"{kind}.scene.json"
    path.write_text(scene_for_job(example_spec(kind)).to_json(), encoding="utf-8")
    return path


def verdicts(summary: str) -> list[str]:
    return [line.split(None, 1)[1] for line in summary.splitlines() if line.startswith("verdict")]


@pytest.mark.slow
@pytest.mark.parametrize("kind", JOBS)
def test_every_example_job_is_deployed_to_the_simulated_controller_and_passes(kind, tmp_path):
    controller = Controller(tmp_path, job_scene(tmp_path, kind), scripts=1)
    deployed = subprocess.run([sys.executable, "-m", "arcsmm", "deploy", str(EXAMPLES / f"{kind}.yaml"),
                               "--robot", f"127.0.0.1:{controller.port}", "--wait", "0"],
                              capture_output=True, text=True, timeout=60)
    assert deployed.returncode == 0, deployed.stderr
    assert deployed.stdout.startswith(f"sent {EXAMPLES / f'{kind}.yaml'} to 127.0.0.1:{controller.port} over "
                                      "AUBO's script protocol: ")
    code, out, err = controller.finish()
    assert code == 0, out + err
    assert verdicts(out) == ["PASS"] and (tmp_path / "c.1.mcap").exists()


@pytest.mark.slow
def test_scripts_one_after_another_share_the_controller_and_a_crlf_file_arrives_whole(tmp_path, capsys):
    """Two connections, two scripts, one runtime: the second script finds the robot where the first
    left it; the second file was saved with CRLF line ends and blank lines (\\r\\n\\r\\n inside)."""
    first = tmp_path / "first.lua"
    first.write_text("local _ENV = require('aubo').sched.select_robot(1)\n"
                     "moveJoint({0.1, 0, 0, 3.14159, 0, 0}, 1, 1, 0, 0)\n", encoding="utf-8")
    second = tmp_path / "second.lua"
    second.write_bytes(b"local _ENV = require('aubo').sched.select_robot(1)\r\n\r\n"
                       b"local q = getJointPositions()\r\n\r\n\r\n"
                       b"textmsg(string.format('joint 1 at %.3f', q[1]))\r\n")
    controller = Controller(tmp_path, job_scene(tmp_path, "vision_pick"), scripts=2, quiet=False)
    for program in (first, second):
        assert main(["deploy", str(program), "--robot", f"127.0.0.1:{controller.port}", "--wait", "0"]) == 0
    code, out, err = controller.finish()
    assert code == 0, out + err
    assert verdicts(out) == ["PASS", "PASS"]
    assert "  joint 1 at 0.100\n" in out          # the program's log, shown live

@pytest.mark.slow
def test_a_silent_client_gives_up_its_turn_to_one_that_waits(tmp_path):
    """Connections are served one after another; one that sends nothing cannot keep a deploy out:
    TURN_S after it connected, with another client waiting, it is closed."""
    from arcsmm.commands.controller import TURN_S
    program = tmp_path / "hello.lua"
    program.write_text("local _ENV = require('aubo').sched.select_robot(1)\ntextmsg('hello')\n", encoding="utf-8")
    controller = Controller(tmp_path, job_scene(tmp_path, "vision_pick"), scripts=1)
    with socket.create_connection(("127.0.0.1", controller.port), timeout=5) as silent:
        time.sleep(0.5)                              # accepted first
        started = time.monotonic()
        deployed = subprocess.run([sys.executable, "-m", "arcsmm", "deploy", str(program),
                                   "--robot", f"127.0.0.1:{controller.port}", "--wait", "0"],
                                  capture_output=True, text=True, timeout=60)
        assert deployed.returncode == 0, deployed.stderr
        code, out, err = controller.finish(timeout=TURN_S + 30)
        silent.settimeout(5)
        assert silent.recv(10) == b""                # the silent one was closed
    assert code == 0 and verdicts(out) == ["PASS"], out + err
    assert f"no complete script in {TURN_S:g} s while another client waits; connection closed" in err
    assert time.monotonic() - started < TURN_S + 20


def test_deploy_to_a_port_where_nothing_listens_is_one_line_and_exit_2(capsys):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    started = time.monotonic()
    code = main(["deploy", str(EXAMPLES / "vision_pick.yaml"), "--robot", f"127.0.0.1:{port}", "--timeout", "2"])
    err = capsys.readouterr().err
    assert code == 2 and time.monotonic() - started < 10
    assert err.count("\n") == 1 and f"--robot 127.0.0.1:{port}: cannot connect" in err and "Traceback" not in err


@pytest.mark.parametrize("argv, words", [
    (["--robot", "127.0.0.1:99999"], "out of range"),
    (["--robot", "127.0.0.1:0"], "port 0"),
    (["--robot", ""], "HOST[:PORT]"),
])
def test_deploy_refuses_a_bad_robot_address_in_one_line(argv, words, capsys):
    with pytest.raises(SystemExit) as info:
        main(["deploy", str(EXAMPLES / "vision_pick.yaml"), *argv])
    err = capsys.readouterr().err
    assert info.value.code == 2 and words in err and "Traceback" not in err


def test_deploy_refuses_a_program_that_does_not_compile_before_connecting(tmp_path, capsys):
    bad = tmp_path / "bad.lua"
    bad.write_text("this is not lua\n", encoding="utf-8")
    assert main(["deploy", str(bad), "--robot", "127.0.0.1:9"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "does not compile as Lua 5.3" in err


def test_a_compile_error_names_the_line_of_the_program_as_written(tmp_path, capsys):
    # A plain chunk is sent wrapped in return function(api) ... end: one line more above it.
    bad = tmp_path / "line3.lua"
    bad.write_text("local a = 1\nlocal b = 2\nlocal = 3\n", encoding="utf-8")
    assert main(["deploy", str(bad), "--robot", "127.0.0.1:9"]) == 2
    assert "line3.lua:3:" in capsys.readouterr().err


def test_what_the_controller_answers_is_shown_one_printable_line_at_a_time(tmp_path, capsys):
    program = tmp_path / "p.lua"
    program.write_text("textmsg('x')\n", encoding="utf-8")
    listener = socket.create_server(("127.0.0.1", 0))
    port = listener.getsockname()[1]

    def answer() -> None:
        conn, _ = listener.accept()
        with conn:
            conn.recv(65536)
            conn.sendall(b'{"ok": 1}\r\n\x00\xff\x1b[31m\n')
    thread = threading.Thread(target=answer, daemon=True)
    thread.start()
    assert main(["deploy", str(program), "--robot", f"127.0.0.1:{port}", "--wait", "2"]) == 0
    thread.join(5)
    listener.close()
    err = capsys.readouterr().err.splitlines()
    assert err == [f'arcsmm: 127.0.0.1:{port} answered: {{"ok": 1}}',
                   f"arcsmm: 127.0.0.1:{port} answered: \\x00\\xff\\x1b[31m"]


def test_generate_writes_either_shape(tmp_path):
    spec = example_spec("vision_pick")
    plain, shaped = generate(spec), generate(spec, shape="script")
    assert "return function(api)\n" not in plain and "\nreturn function(api)\n" in shaped
    assert shaped.endswith("\nend\n")
    out = tmp_path / "s.lua"
    assert main(["generate", str(EXAMPLES / "vision_pick.yaml"), "--shape", "script", "-o", str(out)]) == 0
    assert out.read_text(encoding="utf-8") == shaped


@pytest.mark.slow
def test_aubos_own_script_client_sends_a_program_the_controller_runs(tmp_path):
    pyaubo = pytest.importorskip("pyaubo_sdk", reason="pyaubo-sdk's wheel is published for CPython 3.11 "
                                                       "on x86-64 Linux only")
    controller = Controller(tmp_path, job_scene(tmp_path, "vision_pick"), scripts=1)
    client = pyaubo.ScriptClient()
    assert client.connect("127.0.0.1", controller.port) == 0
    assert client.login("aubo", "123456") == 0
    assert client.sendString(generate(example_spec("vision_pick"), shape="script")) == 0
    code, out, err = controller.finish()
    client.disconnect()
    assert code == 0, out + err
    assert verdicts(out) == ["PASS"]
