"""The project's own Python passes mypy (the configuration and the files it checks are in
pyproject.toml [tool.mypy]; .mypy-paths/ maps the folders to their import names)."""
from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "pyproject.toml"
LINKS = ROOT / ".mypy-paths" / "arcsmm"
# The incremental cache, ignored by git: a re-run reads again only what changed (a cold run is ~10 s).
CACHE = ROOT / ".mypy_cache"


def _mypy(*args: str, cwd: Path = ROOT) -> subprocess.CompletedProcess[str]:
    if importlib.util.find_spec("mypy") is None:
        pytest.fail("mypy is not installed: it is in the test extras (pip install -e '.[test]')")
    # The running interpreter's mypy, so that it reads this environment's packages and stubs.
    return subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(CONFIG), "--cache-dir", str(CACHE),
                           "--no-error-summary", "--hide-error-context", *args],
                          cwd=cwd, capture_output=True, text=True, timeout=300)


def test_mypy_finds_nothing():
    proc = _mypy()
    assert proc.returncode == 0, proc.stdout[-6000:] + proc.stderr[-2000:]


def test_mypy_would_see_an_unchecked_optional(tmp_path):
    # A guard that the check above looks at something, and reads the package's own modules through
    # the links: Exchange.resp is Optional, so reading it unchecked is an error (and a module not
    # found would be import-not-found instead).
    planted = tmp_path / "planted.py"
    planted.write_text("from arcsmm.conformance.check.context import Exchange\n\n\n"
                       "def data(ex: Exchange) -> bytes:\n    return ex.resp.data\n", encoding="utf-8")
    proc = _mypy(str(planted), cwd=tmp_path)
    assert proc.returncode == 1 and "[union-attr]" in proc.stdout, proc.stdout + proc.stderr


def test_the_links_are_the_package_dir_mapping():
    package_dir = tomllib.loads(CONFIG.read_text(encoding="utf-8"))["tool"]["setuptools"]["package-dir"]
    wanted = {name.removeprefix("arcsmm."): folder for name, folder in package_dir.items() if name != "arcsmm"}
    links = {path.name: path for path in LINKS.iterdir()}
    assert set(links) == set(wanted), "one link in .mypy-paths/arcsmm/ per package-dir entry under arcsmm"
    for name, path in links.items():
        assert path.is_symlink() and os.readlink(path) == f"../../{wanted[name]}", path
        assert path.resolve() == (ROOT / wanted[name]).resolve(), path
