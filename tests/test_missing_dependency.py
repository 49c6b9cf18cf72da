"""A dependency that is missing or broken at start-up is one line naming what to install, exit 2.

Each case runs the command in a fresh interpreter with an import hook in front of the real ones
(a dependency that "is not installed" or whose import fails), so the command loads its modules
exactly as it does for a user. The rest checks that the module -> distribution table, the imports
of the packages and pyproject.toml's dependencies agree (docs/decisions.md, Packaging).
"""
from __future__ import annotations

import ast
import importlib.resources
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from arcsmm.errors import DEPENDENCY_DISTRIBUTIONS, dependency_error

ROOT = Path(__file__).resolve().parents[1]
SOURCE_FOLDERS = ("arcsmm", "conformance", "generator")

# The child: `missing` raises what the import system raises for a module that is not installed;
# `broken` finds the module but its code fails as it loads (like a C extension without its
# shared library), inside the module's own namespace as a real failing import would.
CHILD = '''
import importlib.abc, importlib.machinery, sys
MODE, NAME, ARGV = sys.argv[1], sys.argv[2], sys.argv[3:]

class Broken(importlib.abc.Loader):
    def create_module(self, spec):
        return None
    def exec_module(self, module):
        exec(compile("raise ImportError('libbroken.so.1: cannot open shared object file')",
                     module.__name__ + "/__init__.py", "exec"), module.__dict__)

class Hook(importlib.abc.MetaPathFinder):
    def find_spec(self, fullname, path=None, target=None):
        if fullname != NAME and not fullname.startswith(NAME + "."):
            return None
        if MODE == "missing":
            raise ModuleNotFoundError(f"No module named {fullname!r}", name=fullname)
        return importlib.machinery.ModuleSpec(fullname, Broken())

sys.meta_path.insert(0, Hook())
from arcsmm.cli import main
sys.exit(main(ARGV))
'''


def run_without(tmp_path: Path, mode: str, module: str, *argv: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", CHILD, mode, module, *argv], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)


@pytest.fixture
def trace(tmp_path: Path) -> str:
    target = tmp_path / "trace.mcap"
    target.write_bytes(importlib.resources.files("arcsmm.traces").joinpath("FRM-001_control_character.mcap")
                       .read_bytes())
    return str(target)


@pytest.fixture
def job(tmp_path: Path) -> str:
    target = tmp_path / "job.yaml"
    target.write_text(importlib.resources.files("arcsmm.generator.examples").joinpath("vision_pick.yaml")
                      .read_text(encoding="utf-8"), encoding="utf-8")
    return str(target)


def assert_one_line(proc: subprocess.CompletedProcess, line: str) -> None:
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    assert proc.stderr.splitlines() == [line], proc.stderr
    assert proc.returncode == 2, proc.stderr


# Where each kind of command loads its modules: check while the parser is built, info and demo in
# their handlers, generate in the package that parses its own arguments.
@pytest.mark.parametrize(("command", "module", "line"), [
    ("check", "lz4", "arcsmm: missing dependency: the Python package 'lz4' is not installed (pip install lz4)"),
    ("info", "zstandard", "arcsmm: missing dependency: the Python package 'zstandard' is not installed "
                          "(pip install zstandard)"),
    ("demo", "yaml", "arcsmm: missing dependency: the Python package 'PyYAML' (module yaml) is not installed "
                     "(pip install PyYAML)"),
    ("generate", "jinja2", "arcsmm: missing dependency: the Python package 'jinja2' is not installed "
                           "(pip install jinja2)"),
], ids=["check-lz4", "info-zstandard", "demo-yaml", "generate-jinja2"])
def test_a_missing_dependency_is_one_line_naming_the_package_exit_2(tmp_path, trace, job, command, module,
                                                                    line) -> None:
    args = {"check": [trace], "info": [trace], "demo": [], "generate": [job, "-o", "out.lua"]}[command]
    assert_one_line(run_without(tmp_path, "missing", module, command, *args), line)


def test_a_dependency_that_fails_to_import_is_one_line_naming_the_package_exit_2(tmp_path, trace) -> None:
    proc = run_without(tmp_path, "broken", "rich", "info", trace)
    assert_one_line(proc, "arcsmm: broken dependency: the Python package 'rich' is installed but does not import "
                          "(ImportError: libbroken.so.1: cannot open shared object file) "
                          "(pip install --upgrade --force-reinstall rich)")


def test_a_missing_module_of_arcsmm_itself_is_an_internal_error(tmp_path, trace) -> None:
    proc = run_without(tmp_path, "missing", "arcsmm.conformance.trace.reader", "check", trace)
    assert proc.returncode == 3, proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.splitlines()) == 1, proc.stderr
    assert proc.stderr.startswith("arcsmm: internal error: ModuleNotFoundError: "), proc.stderr


def test_a_dependency_too_old_for_what_is_imported_is_broken() -> None:
    old = ImportError("cannot import name 'lua53' from 'lupa' (/x/lupa/__init__.py)", name="lupa")
    assert dependency_error(old) == ("broken dependency: the Python package 'lupa' is installed but does not import "
                                     "(ImportError: cannot import name 'lua53' from 'lupa' (/x/lupa/__init__.py)) "
                                     "(pip install --upgrade --force-reinstall lupa)")
    submodule = ModuleNotFoundError("No module named 'lupa.lua53'", name="lupa.lua53")
    message = dependency_error(submodule)
    assert message is not None and message.startswith("broken dependency: the Python package 'lupa' ")
    assert dependency_error(ModuleNotFoundError("No module named 'somethingelse'", name="somethingelse")) is None


# ------------------------------------------------------------------ the table, the imports, pyproject
def _distribution_name(requirement: str) -> str:
    name = re.match(r"[A-Za-z0-9._-]+", requirement)
    assert name is not None, requirement   # a requirement starts with its distribution's name
    return name.group(0).lower().replace("_", "-")


def _third_party_imports() -> dict[str, str]:
    """Top-level module -> first file importing it, for every absolute import of the packages."""
    found: dict[str, str] = {}
    for folder in SOURCE_FOLDERS:
        for path in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
                names = ([alias.name for alias in node.names] if isinstance(node, ast.Import) else
                         [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module else [])
                for name in names:
                    top = name.partition(".")[0]
                    if top not in sys.stdlib_module_names and top != "arcsmm":
                        found.setdefault(top, str(path.relative_to(ROOT)))
    return found


def test_every_imported_dependency_is_in_the_table_and_declared() -> None:
    declared = {_distribution_name(r) for r in
                tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["dependencies"]}
    imports = _third_party_imports()
    assert {m: f for m, f in imports.items() if m not in DEPENDENCY_DISTRIBUTIONS} == {}, \
        "imported but not in arcsmm.errors.DEPENDENCY_DISTRIBUTIONS"
    table = {_distribution_name(d) for d in DEPENDENCY_DISTRIBUTIONS.values()}
    assert table == declared, "DEPENDENCY_DISTRIBUTIONS and pyproject.toml's dependencies differ"
    assert set(DEPENDENCY_DISTRIBUTIONS) == set(imports), "a module in the table that nothing imports"
