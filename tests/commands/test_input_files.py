"""The one opener of input files (arcsmm/input_files.py), as every command meets it: a FIFO, a
character device that never ends (/dev/zero), a directory, a file too large for its kind and a
name that is not UTF-8 each get one line and exit 2, at once (a FIFO used to hang generate, run,
lint and import-pcap; /dev/zero was read until memory ran out)."""
from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from arcsmm.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "generator" / "examples"
COMMANDS = {
    "generate": lambda f: ["generate", f],
    "lint": lambda f: ["lint", f],
    "run": lambda f: ["run", f, "-q"],
    "run --scene": lambda f: ["run", str(EXAMPLES / "vision_pick.yaml"), "-q", "--scene", f],
    "serve --scene": lambda f: ["serve", "--port", "0", "--scene", f],
    "deploy": lambda f: ["deploy", f, "--robot", "127.0.0.1:9"],
    "check": lambda f: ["check", f],
    "info": lambda f: ["info", f],
    "replay": lambda f: ["replay", f, "--against", "127.0.0.1:9"],
    "import-pcap": lambda f: ["import-pcap", f, "-o", "out.mcap"],
    "certify --library": lambda f: ["certify", "--library", f],
}


@pytest.fixture(scope="module")
def paths(tmp_path_factory):
    d = tmp_path_factory.mktemp("inputs")
    fifo = d / "pipe.yaml"
    os.mkfifo(fifo)
    odd = os.fsencode(str(d)) + b"/caf\xe9.lua"            # a name that is not UTF-8
    with open(odd, "wb") as f:
        f.write(b"local _ENV = require('aubo').sched.select_robot(1)\ntextmsg('x')\n")
    return {"FIFO": str(fifo), "/dev/zero": "/dev/zero", "directory": str(d / "."), "non-UTF-8 name": os.fsdecode(odd)}


@pytest.mark.parametrize("kind", ["FIFO", "/dev/zero", "directory"])
@pytest.mark.parametrize("command", list(COMMANDS))
def test_a_path_that_is_no_regular_file_is_one_line_exit_2_at_once(command, kind, paths, capsys, tmp_path,
                                                                    monkeypatch):
    monkeypatch.chdir(tmp_path)
    started = time.monotonic()
    try:
        code = main(COMMANDS[command](paths[kind]))
    except SystemExit as exc:
        code = exc.code
    err = capsys.readouterr().err
    assert time.monotonic() - started < 2.0
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert "not a regular file" in err or "directory" in err, err


def test_a_name_that_is_not_utf_8_is_shown_escaped(paths, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    odd = paths["non-UTF-8 name"]
    assert main(["lint", odd, "--no-luacheck"]) == 0
    assert "caf\\xe9.lua: luacheck skipped" in capsys.readouterr().err
    assert main(["generate", odd]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "caf\\xe9.lua is a Lua program" in err


def test_a_file_larger_than_its_kind_can_be_is_refused_without_being_read_whole(tmp_path, capsys):
    from arcsmm import input_files
    big = tmp_path / "big.yaml"
    with open(big, "wb") as f:
        f.truncate(input_files.MAX_BYTES["job spec"] + 1)       # sparse: no disk, no memory
    assert main(["generate", str(big)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "more than 16 MiB, more than a job spec can be" in err
