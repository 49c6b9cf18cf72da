"""What a person sees in a terminal: tables as wide as the terminal, verdicts coloured only on a
terminal (never when piped or under NO_COLOR), "did you mean", and shell completion generated from
the real parser. Everything runs the real `arcsmm` command: in a subprocess, on a pseudo-terminal
where colour is asserted."""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from importlib import resources
from pathlib import Path

import pytest

from arcsmm import cli

GOLDEN = resources.files("arcsmm.traces")
COLOUR = re.compile(r"\x1b\[(?:\d+;)*(?:3[0-7]|9[0-7]|38;[25];[\d;]+)m")   # a foreground colour code
ESCAPE = re.compile(r"\x1b\[")


def golden(tmp_path: Path, name: str) -> str:
    target = tmp_path / f"{name}.mcap"
    target.write_bytes(GOLDEN.joinpath(f"{name}.mcap").read_bytes())
    return str(target)


def environment(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("NO_COLOR", "FORCE_COLOR", "COLUMNS", "TERM")}
    env.update(TERM="xterm-256color", **extra)
    return env


def on_pty(args: list[str], env: dict[str, str], cwd: Path | None = None) -> tuple[int, str]:
    """Run ``arcsmm ARGS`` with stdout and stderr on a pseudo-terminal, as a person's shell would."""
    pty = pytest.importorskip("pty")
    main, child = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "arcsmm", *args], stdin=child, stdout=child, stderr=child,
                            env=env, cwd=cwd)
    os.close(child)
    chunks = []
    while True:
        try:
            data = os.read(main, 65536)
        except OSError:          # the child closed its end
            break
        if not data:
            break
        chunks.append(data)
    os.close(main)
    return proc.wait(timeout=60), b"".join(chunks).decode("utf-8", "replace").replace("\r\n", "\n")


def piped(args: list[str], env: dict[str, str], cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "arcsmm", *args], capture_output=True, text=True, env=env,
                          cwd=cwd, timeout=120)


# ------------------------------------------------------------------------------- colour
def test_a_failing_check_is_red_on_a_terminal_and_plain_when_piped_or_under_no_color(tmp_path) -> None:
    trace = golden(tmp_path, "STS-001_wrong_success_code")
    code, out = on_pty(["check", trace], environment(COLUMNS="80"))
    assert code == 1
    assert re.search(r"\x1b\[31mFAIL\x1b\[0m", out), out          # the run's verdict, in red
    assert "\x1b[31mFAIL" in out.split("summary:")[1]               # and in the summary
    code, out = on_pty(["check", trace], environment(COLUMNS="80", NO_COLOR="1"))
    assert code == 1 and "FAIL" in out
    assert not ESCAPE.search(out), repr(out)                        # not one escape code
    proc = piped(["check", trace], environment())
    assert proc.returncode == 1 and "FAIL" in proc.stdout and not ESCAPE.search(proc.stdout)


def test_a_passing_trace_is_green_on_a_terminal(tmp_path) -> None:
    code, out = on_pty(["check", golden(tmp_path, "clean_calibration")], environment())
    assert code == 0 and "\x1b[32mPASS\x1b[0m" in out and not re.search(r"\x1b\[31m", out)


def test_check_text_follows_the_terminal_width(tmp_path) -> None:
    trace = golden(tmp_path, "FRM-003_unanswered_at_close")
    for columns in (80, 132):
        proc = piped(["check", trace], environment(COLUMNS=str(columns)))
        lines = proc.stdout.splitlines()
        table = [line for line in lines if line.startswith(("rule ", "FRM-003 ")) or set(line) == {"─"}]
        assert len(table) == 3, proc.stdout
        assert all(len(line) <= columns for line in lines if not line.startswith(trace)), proc.stdout
        rule_line = next(line for line in lines if set(line) == {"─"})
        assert len(rule_line) <= columns
    wide = piped(["check", trace], environment(COLUMNS="132")).stdout
    assert re.search(r"^FRM-003\s+one response per request, in order\s+MUST\s+vision\s+FAIL\s+1$", wide, re.M)


def test_findings_name_the_rule_title_and_a_time_from_the_trace_start(tmp_path, capsys, monkeypatch) -> None:
    from arcsmm.conformance.check.rules.catalog import RULES
    from arcsmm.conformance.trace.reader import open_trace

    monkeypatch.setenv("COLUMNS", "160")            # the finding on one line

    trace = golden(tmp_path, "FRM-003_unanswered_at_close")
    assert cli.main(["check", trace]) == 1
    out = capsys.readouterr().out
    times = [r.log_time for r in open_trace(trace).records()]
    match = re.search(r"^  FRM-003 FAIL \[vision\] (.+?) \(\+(\d+\.\d{3}) ms, conn 1, /mm/robot_to_vision #(\d+)\)$",
                      out, re.M)
    assert match, out
    assert match.group(1) == RULES["FRM-003"].title
    request = next(r for r in open_trace(trace).records()
                   if getattr(r, "channel", "") == "/mm/robot_to_vision" and r.sequence == int(match.group(3)))
    assert float(match.group(2)) == pytest.approx((request.log_time - min(times)) / 1e6, abs=0.001)
    assert "observed: none before connection 1 was closed" in out     # not "was close"
    assert not re.search(r"t=\d{10,}", out)                            # no raw nanoseconds


def test_demo_is_readable_in_80_columns(tmp_path) -> None:
    proc = piped(["demo"], environment(COLUMNS="80"), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert max(len(line) for line in lines) <= 80, proc.stdout
    head = next(i for i, line in enumerate(lines) if "robot -> vision" in line)
    assert re.match(r"^\s*#\s+robot -> vision\s+vision -> robot\s+status$", lines[head]), lines[head]
    rows = [line for line in lines[head + 2:] if re.match(r"^\s*\d+\s+\S", line)]
    # one line per exchange, numbered in order, each frame visible from its start
    assert [int(r.split()[0]) for r in rows] == list(range(1, len(rows) + 1)) and len(rows) >= 5
    assert rows[0].split()[1] == "103,1,1\\r" and rows[0].split()[2] == "103,1107\\r"
    assert any("101,1,0," in r and "…" in r for r in rows)           # a long frame cut to its column
    assert "verdict    PASS" in proc.stdout and not ESCAPE.search(proc.stdout)


# ------------------------------------------------------------------------ did you mean
def test_an_unknown_option_suggests_the_closest(capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        cli.main(["check", "x.mcap", "--formt", "json"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err == "arcsmm check: error: unrecognized arguments: --formt json; did you mean --format?"
    with pytest.raises(SystemExit):
        cli.main(["run", "job.yaml", "--sene", "demo", "--cylces", "2"])
    assert capsys.readouterr().err.strip().endswith("did you mean --scene, --cycles?")
    with pytest.raises(SystemExit):
        cli.main(["info", "a.mcap", "b.mcap"])            # no option to suggest: where the usage is
    assert capsys.readouterr().err.strip().endswith("unrecognized arguments: b.mcap (`arcsmm info --help` "
                                                    "shows the usage)")


def test_an_unknown_command_suggests_the_closest(capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        cli.main(["chek", "x.mcap"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.strip().endswith("unknown command 'chek' (`arcsmm --help` lists them); "
                                                    "did you mean check?")


def test_a_mistyped_built_in_scene_suggests_the_name(tmp_path) -> None:
    proc = piped(["serve", "--scene", "certificaton", "--port", "0"], environment(), cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert proc.stderr.strip().splitlines() == [
        "certificaton: not a built-in scene (demo, certification) and no such file; did you mean certification?"]
    proc = piped(["serve", "--scene", "missing.yaml", "--port", "0"], environment(), cwd=tmp_path)
    assert proc.returncode == 2 and "scene file not found" in proc.stderr and "did you mean" not in proc.stderr


# ---------------------------------------------------------------------------- completion
def _parser_commands() -> dict[str, list[str]]:
    """Every command and its option strings, read from the real parser (and generate's / lint's own)."""
    import argparse

    from arcsmm.commands.generate import generate_parser, lint_parser

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    own = {"generate": generate_parser(), "lint": lint_parser()}
    return {name: sorted(o for a in (own[name] if name in own else p)._actions for o in a.option_strings)
            for name, p in sub.choices.items()}


def _bash_complete(script: str, *lines: str) -> list[list[str]]:
    """Run bash's completion function for each command line (the word under the cursor last)."""
    calls = []
    for line in lines:
        words = line.split(" ")
        quoted = " ".join("'" + w.replace("'", "'\\''") + "'" for w in words)
        calls.append(f"COMP_WORDS=({quoted}); COMP_CWORD={len(words) - 1}; COMPREPLY=(); _arcsmm; "
                     "printf '%s\\n' \"${COMPREPLY[@]}\"; echo '--end--'")
    proc = subprocess.run(["bash", "--norc", "--noprofile", "-c", script + "\n" + "\n".join(calls)],
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout.split("--end--\n")
    return [[w for w in chunk.splitlines() if w] for chunk in out[:len(lines)]]


@pytest.mark.skipif(shutil.which("bash") is None, reason="bash is not installed")
def test_bash_completion_completes_commands_options_and_choices(capsys) -> None:
    assert cli.main(["completion", "bash"]) == 0
    script = capsys.readouterr().out
    commands = _parser_commands()
    lines = ["arcsmm ", "arcsmm ch", "arcsmm check --for", "arcsmm check --format j", "arcsmm schema ",
             "arcsmm completion ", "arcsmm certify --target h:1 --fo"]
    lines += [f"arcsmm {name} -" for name in commands]
    results = _bash_complete(script, *lines)
    assert set(results[0]) == set(commands) | {"-h", "--help", "--version"}
    assert results[1] == ["check"]
    assert results[2] == ["--format"]
    assert results[3] == ["json", "junit"]
    assert results[4] == ["job", "scene"]
    assert results[5] == ["bash", "zsh", "fish"]
    assert results[6] == ["--format"]
    for name, completed in zip(commands, results[7:]):
        assert sorted(completed) == commands[name], name    # every option of every command, no more


def test_zsh_and_fish_scripts_name_every_command_and_option(capsys) -> None:
    commands = _parser_commands()
    for shell in ("zsh", "fish"):
        assert cli.main(["completion", shell]) == 0
        script = capsys.readouterr().out
        for name, options in commands.items():
            if shell == "zsh":
                assert re.search(rf"^    '{re.escape(name)}:", script, re.M), name
                assert re.search(rf"^        {re.escape(name)}\)$", script, re.M), name
            else:
                assert f"-n '__fish_use_subcommand' -a {name} -d " in script, name
            for option in options:
                if shell == "zsh":
                    assert f"'{option}[" in script or f"'*{option}[" in script, (name, option)
                else:
                    flag = f"-l {option[2:]}" if option.startswith("--") else f"-s {option[1:]}"
                    assert f"__fish_seen_subcommand_from {name}' {flag}" in script or \
                        re.search(rf"__fish_seen_subcommand_from {re.escape(name)}' .*{re.escape(flag)}\b", script), \
                        (name, option)
        binary = shutil.which(shell)
        if binary:          # the shell itself parses the script
            check = [binary, "-n"] if shell == "zsh" else [binary, "--no-execute"]
            proc = subprocess.run(check, input=script, capture_output=True, text=True, timeout=30)
            assert proc.returncode == 0, proc.stderr


def test_completion_of_an_unknown_shell_is_a_usage_error(capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        cli.main(["completion", "tcsh"])
    assert exit_.value.code == 2 and "invalid choice: 'tcsh'" in capsys.readouterr().err


def test_every_rule_has_a_distinct_short_title_that_list_rules_prints(capsys) -> None:
    from arcsmm.conformance.check.rules.catalog import RULES

    titles = [rule.title for rule in RULES.values()]
    assert all(0 < len(t) <= 40 and t == t.strip() for t in titles)
    assert len(set(titles)) == len(titles)
    assert cli.main(["check", "--list-rules"]) == 0
    out = capsys.readouterr().out
    for rule in RULES.values():
        assert re.search(rf"^  {rule.id}  .*  {re.escape(rule.title)}: {re.escape(rule.text)}$", out, re.M), rule.id
