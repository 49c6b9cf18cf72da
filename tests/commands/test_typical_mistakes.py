"""Every command of the README's table, fed a new user's typical mistakes: a file of the wrong
kind, a missing file, a directory, a port out of range, an unknown option value. Each answer is
one line on stderr, exit 2, no traceback, and it says what to do (what the file is and which
command takes it, a "did you mean", the valid range, or where the usage is)."""
from __future__ import annotations

from pathlib import Path

import pytest

from arcsmm.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "generator" / "examples"
HINTS = ("did you mean", "this command needs", "not found", "out of range", "--help", "is a directory",
         "give ", "that is also the", "with --target", "not a scene", "must be a file")


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("mistakes")
    program = d / "program.lua"
    program.write_text("local _ENV = require('aubo').sched.select_robot(1)\ntextmsg('hi')\n", encoding="utf-8")
    trace = d / "trace.mcap"
    assert main(["run", str(program), "-q", "--trace", str(trace)]) == 0
    capture = d / "capture.pcap"
    capture.write_bytes(b"\xd4\xc3\xb2\xa1" + b"\x00" * 20)
    empty_dir = d / "empty"
    empty_dir.mkdir()
    return {"program": str(program), "trace": str(trace), "job": str(EXAMPLES / "vision_pick.yaml"),
            "capture": str(capture), "dir": str(empty_dir), "missing": str(d / "missing.yaml")}


MISTAKES = {
    "demo": [["demo", "--trace"]],
    "generate": [["generate", "{program}"], ["generate", "{trace}"], ["generate", "{missing}"], ["generate", "{dir}"],
                 ["generate", "{job}", "--library-mode", "embedd"], ["generate", "{job}", "--shape", "scirpt"]],
    "lint": [["lint", "{trace}"], ["lint", "{missing}"], ["lint", "{dir}"]],
    "run": [["run", "{trace}"], ["run", "{missing}"], ["run", "{dir}"], ["run", "{job}", "--controller", "stirct"],
            ["run", "{job}", "--scene", "dmeo"], ["run", "{job}", "--target", "127.0.0.1:99999"],
            ["run", "{job}", "--epoch", "9999-12-31T23:59:59"], ["run", "{job}", "--max-wall-seconds", "nan"],
            ["run", "{job}", "--target", "127.0.0.1:1", "--scene", "certification"],
            ["run", "{job}", "--trace", "/dev/null"]],
    "serve": [["serve", "--port", "99999"], ["serve", "--scene", "dmeo"], ["serve", "--profile", "2.3"],
              ["serve", "--scene", "{missing}"], ["serve", "--idle-timeout", "nan"], ["serve", "--scene", "{job}"]],
    "record": [["record", "--listen", "127.0.0.1:99999", "--upstream", "127.0.0.1:50000", "-o", "x.mcap"],
               ["record", "--listen", "127.0.0.1:0", "--upstream", "nowhere", "-o", "x.mcap"]],
    "import-pcap": [["import-pcap", "{program}", "-o", "x.mcap"], ["import-pcap", "{missing}", "-o", "x.mcap"],
                    ["import-pcap", "{dir}", "-o", "x.mcap"], ["import-pcap", "{capture}", "-o", "{capture}"]],
    "check": [["check", "{program}"], ["check", "{missing}"], ["check", "{dir}"], ["check", "{trace}", "--format", "jsn"],
              ["check", "{trace}", "-o", "{trace}"]],
    "replay": [["replay", "{program}", "--against", "127.0.0.1:1"], ["replay", "{missing}", "--against", "127.0.0.1:1"],
               ["replay", "{trace}", "--against", "127.0.0.1:99999"],
               ["replay", "{trace}", "--against", "127.0.0.1:1", "--timeout", "inf"],
               ["replay", "{trace}", "--against", "127.0.0.1:1", "--trace", "{trace}"]],
    "certify": [["certify", "--library", "{trace}"], ["certify", "--library", "{missing}"],
                ["certify", "--target", "127.0.0.1:99999"], ["certify", "--library", "{program}", "--format", "jsn"]],
    "info": [["info", "{program}"], ["info", "{missing}"], ["info", "{dir}"], ["info", "{trace}", "--format", "yml"]],
    "schema": [["schema", "jbo"]],
    "completion": [["completion", "bsh"]],
    "deploy": [["deploy", "{trace}", "--robot", "127.0.0.1"], ["deploy", "{missing}", "--robot", "127.0.0.1"],
               ["deploy", "{job}", "--robot", "127.0.0.1:99999"], ["deploy", "{job}", "--robot", "127.0.0.1:1",
                                                                   "--timeout", "nan"],
               ["deploy", "{job}", "--robot", "127.0.0.1:1", "--wait", "1e300"]],
    "controller": [["controller", "--listen", "127.0.0.1:99999"], ["controller", "--scene", "dmeo", "--scripts", "1"],
                   ["controller", "--controller", "stirct"]],
}


def test_every_command_of_the_readme_has_its_mistakes():
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text(encoding="utf-8")
    listed = {line.split("`arcsmm ", 1)[1].split()[0].rstrip("`") for line in readme.splitlines()
              if line.startswith("| `arcsmm ")}
    assert listed == set(MISTAKES)


@pytest.mark.parametrize("argv", [argv for mistakes in MISTAKES.values() for argv in mistakes],
                         ids=lambda argv: " ".join(argv))
def test_a_typical_mistake_is_one_line_exit_2_and_a_hint(argv, files, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code = main([a.format(**files) for a in argv])
    except SystemExit as exc:           # argparse's own errors exit from inside the parser
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert any(h in err for h in HINTS), err
