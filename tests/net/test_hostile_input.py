"""Job specs and scenes that try to hang or crash a command: refused in one line with exit 2, fast.

The cases of the adversarial probe (issue 13): a YAML alias bomb (aliases are fine, their expansion is capped), nesting far deeper than any spec,
integers of thousands of digits, an integer field written `1.0`, a duration that cannot survive the
program's number format; and `generate` / `lint` behind the same handler as every other command.
"""
from __future__ import annotations

import pytest

from arcsmm.cli import main

BASE = """arcsmm: 1
name: job
kind: vision_pick
vision_system: {host: h%s}
vision: {project_id: %s}
robot: {capture_jps_deg: [0, 0, 0, 0, 0, 0], place_jps_deg: [0, 0, 0, 0, 0, 0], gripper: {do: 0}}
"""

# Nine levels of nine aliases: 9**9 strings for whoever walks the result (1.3 KB of text).
ALIAS_BOMB = "arcsmm: 1\nname: job\nkind: vision_pick\na0: &a0 [" + ",".join(['"x"'] * 9) + "]\n" + "".join(
    f"a{i}: &a{i} [" + ",".join([f"*a{i - 1}"] * 9) + "]\n" for i in range(1, 9))


def one_error_line(capsys) -> str:
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in captured.err, captured.err
    return lines[0]


@pytest.fixture
def job(tmp_path):
    def write(text: str, suffix: str = ".yaml"):
        path = tmp_path / f"job{suffix}"
        path.write_text(text, encoding="utf-8")
        return str(path)
    return write


@pytest.mark.timeout(30)
@pytest.mark.parametrize("command", ["generate", "run"])
def test_a_yaml_alias_bomb_is_refused_at_once(job, command, capsys, tmp_path):
    assert len(ALIAS_BOMB) < 2000
    args = [command, job(ALIAS_BOMB)] + (["--trace", str(tmp_path / "t.mcap")] if command == "run" else [])
    assert main(args) == 2
    assert "more than 1000000 values once YAML aliases are expanded" in one_error_line(capsys)


def test_aliases_of_a_modest_document_are_fine(job, capsys):
    # yaml.dump writes aliases for shared values; those documents are ordinary job specs.
    text = (BASE % ("", "1")).replace("place_jps_deg: [0, 0, 0, 0, 0, 0]", "place_jps_deg: *home").replace(
        "capture_jps_deg: [0, 0, 0, 0, 0, 0]", "capture_jps_deg: &home [0, 0, 0, 0, 0, 0]")
    assert "*home" in text
    assert main(["generate", job(text)]) == 0


@pytest.mark.timeout(30)
def test_a_scene_alias_bomb_is_refused_by_serve(job, capsys):
    assert main(["serve", "--scene", job(ALIAS_BOMB.replace("kind: vision_pick\n", ""))]) == 2
    assert "once YAML aliases are expanded" in one_error_line(capsys)


@pytest.mark.parametrize("text, suffix, words", [
    ("[" * 100_000 + "]" * 100_000, ".json", "nested more than 64 levels deep"),
    ("x: " + "[" * 5_000 + "]" * 5_000, ".yaml", "nested more than 64 levels deep"),
    (BASE % ("", "9" * 5_000), ".yaml", "an integer of 5000 digits (at most 30)"),
    (BASE % ("", "1.0"), ".yaml", "vision.project_id: must be an integer, got 1.0"),
    (BASE % (", timeout_s: 1.0e-7", "1"), ".yaml", "vision_system.timeout_s: must be at least 0.001"),
    (BASE % ("", "1") + "on_error: {policy: retry, delay_s: 0.0004}\n", ".yaml",
     "on_error.delay_s: must be 0 or at least 0.001 s"),
], ids=["json-100000-deep", "yaml-5000-deep", "5000-digit-int", "integer-1.0", "timeout-1e-7", "delay-0.4ms"])
@pytest.mark.parametrize("command", ["generate", "run"])
def test_an_input_past_the_bounds_is_bad_input_in_every_command(job, text, suffix, words, command, capsys, tmp_path):
    args = [command, job(text, suffix)] + (["--trace", str(tmp_path / "t.mcap")] if command == "run" else [])
    assert main(args) == 2
    assert words in one_error_line(capsys)


def test_a_deep_scene_is_bad_input_for_serve(job, capsys):
    assert main(["serve", "--scene", job("projects: " + "[" * 5_000 + "]" * 5_000)]) == 2
    assert "nested more than 64 levels deep" in one_error_line(capsys)


@pytest.mark.parametrize("command", ["generate", "lint"])
def test_generate_and_lint_fail_like_every_command_when_something_unexpected_breaks(command, monkeypatch, job,
                                                                                   capsys):
    import arcsmm.commands.generate as api

    def broken(argv):
        raise RuntimeError("something arcsmm did not expect")
    monkeypatch.setattr(api, f"{command}_main", broken)
    assert main([command, job(BASE % ("", "1"))]) == 3
    assert one_error_line(capsys) == "arcsmm: internal error: RuntimeError: something arcsmm did not expect"
