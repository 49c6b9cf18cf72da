"""scripts/mutate.py on a project of two lines: its score, and the guarantee a score rests on, that
every mutated file is put back (also when the run is stopped) and that a run never starts on top
of a file that already differs from the last commit (docs/MUTATION.md)."""
from __future__ import annotations

import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "mutate.py"
MODULE = "LIMIT = 3\n\n\ndef at_most(n):\n    return n <= LIMIT\n"


def _project(tmp_path: Path, test_body: str) -> Path:
    """A git repository holding scripts/mutate.py, one module and one test of it."""
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    (tmp_path / "scripts").mkdir()
    shutil.copy(SCRIPT, tmp_path / "scripts" / "mutate.py")
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "mod.py").write_text(MODULE)
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_mod.py").write_text(f"from pkg.mod import at_most\n\n\n{test_body}")
    for command in (["init", "-q"], ["add", "."], ["-c", "user.name=t", "-c", "user.email=t@t", "commit", "-qm", "x"]):
        subprocess.run(["git", *command], cwd=tmp_path, check=True, capture_output=True)
    return tmp_path


def _mutate(root: Path, *args: str) -> list[str]:
    return [sys.executable, str(root / "scripts" / "mutate.py"), "--paths", "pkg/mod.py", "--tests", "tests", *args]


def test_a_run_kills_what_the_tests_notice_and_puts_every_file_back(tmp_path):
    # at_most(3) is tested, at_most(4) is not: "<=" -> "<" is killed, LIMIT 3 -> 4 survives.
    root = _project(tmp_path, "def test_the_limit():\n    assert at_most(3)\n")
    run = subprocess.run(_mutate(root), cwd=root, capture_output=True, text=True, timeout=120)
    assert "SURVIVED pkg/mod.py:1:9  3 -> 4" in run.stdout
    assert "killed   pkg/mod.py:5:14  <= -> <" in run.stdout
    assert "1 of 2 mutants killed (50%)" in run.stdout and run.returncode == 1
    assert (root / "pkg" / "mod.py").read_text() == MODULE


def test_a_file_that_differs_from_the_last_commit_is_refused(tmp_path):
    root = _project(tmp_path, "def test_the_limit():\n    assert at_most(3)\n")
    (root / "pkg" / "mod.py").write_text(MODULE.replace("3", "4"))      # as a run killed outright leaves it
    run = subprocess.run(_mutate(root), cwd=root, capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and "pkg/mod.py: differs from the last commit" in run.stderr
    assert "mutants" not in run.stdout


def test_a_run_stopped_by_sigterm_puts_the_file_back(tmp_path):
    # The test sleeps, so the run is stopped while a mutant is planted.
    root = _project(tmp_path, "def test_slowly():\n    import time\n    time.sleep(60)\n")
    proc = subprocess.Popen(_mutate(root), cwd=root, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    module = root / "pkg" / "mod.py"
    deadline = time.monotonic() + 30
    while module.read_text() == MODULE and time.monotonic() < deadline:
        time.sleep(0.05)
    assert module.read_text() != MODULE, "no mutant was planted"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and "stopped (SIGTERM)" in err
    assert module.read_text() == MODULE
