"""The distribution works from an installed wheel, not only from the source tree.

Builds the wheel, installs it into a fresh virtual environment, then runs the main job and a
chosen part of the suite from a folder outside the source tree. The environment is created
without system site packages; its dependencies are the ones this suite runs with: a .pth file
lists the running interpreter's site-packages folders as plain paths (so it works in a venv, a
conda env and the system Python alike, and an editable install of arcsmm there is not activated:
plain path lines do not run those folders' own .pth files). The package itself comes only from
the wheel, which the first test asserts.
"""
from __future__ import annotations

import json
import os
import shutil
import site
import subprocess
import sys
import venv
from pathlib import Path

import pytest

from .support.network import skip_if_offline

pytestmark = pytest.mark.network   # python -m build fetches its build backend into an isolated environment

ROOT = Path(__file__).resolve().parents[1]
# A cross-section that needs package data: scenes and schemas, templates, the Lua library.
SUITE_FROM_WHEEL = ["net/test_server.py", "protocol/test_codec.py", "commands/test_run_command.py",
                    "support/strategies.py", "support/parse_outcome.py", "support/scripted_peer.py",
                    "conftest.py", "__init__.py",
                    "net/__init__.py", "protocol/__init__.py", "commands/__init__.py", "support/__init__.py"]
# Legitimately long: a wheel build, then a part of the suite in a second interpreter (the module's
# fixture runs inside the first test's timeout).
WHEEL_TIMEOUT = 600
# Run in the wheel's environment: the distributions the installed wheel requires, and those not found.
REQUIREMENTS = """
import importlib.metadata as m, json, re
names = [re.match(r"[A-Za-z0-9._-]+", r).group(0) for r in m.requires("arcsmm") if "extra ==" not in r]
def found(name):
    try:
        return bool(m.distribution(name))
    except m.PackageNotFoundError:
        return False
print(json.dumps({"declared": sorted(n.lower() for n in names), "missing": [n for n in names if not found(n)]}))
"""


@pytest.fixture(scope="module")
def wheel_env(tmp_path_factory):
    if shutil.which("git") is None:
        pytest.skip("git is needed to copy the tracked source")
    base = tmp_path_factory.mktemp("wheel")
    src = base / "src"
    # Build from the tracked and untracked-but-not-ignored files only, like a clean clone.
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.split()
    for name in files:
        if (ROOT / name).is_file():
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, src / name)
    dist = base / "dist"
    build = subprocess.run([sys.executable, "-m", "build", "--wheel", "--outdir", str(dist), str(src)],
                           capture_output=True, text=True, timeout=300)
    if build.returncode != 0:
        skip_if_offline(build.stdout + build.stderr, "python -m build (its isolated build environment)")
    assert build.returncode == 0, build.stdout[-2000:] + build.stderr[-2000:]
    wheel = next(dist.glob("arcsmm-*.whl"))
    env_dir = base / "venv"
    venv.EnvBuilder(system_site_packages=False, with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    install = subprocess.run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
                              "--quiet", str(wheel)], capture_output=True, text=True, timeout=300)
    if install.returncode != 0 and "no such option: --python" in install.stderr:
        install = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--quiet",
                                  "--target", str(next((env_dir / "lib").glob("python*")) / "site-packages"),
                                  str(wheel)], capture_output=True, text=True, timeout=300)
    assert install.returncode == 0, install.stderr[-2000:]
    # Only now the dependencies: pip installed into an environment that held nothing else.
    purelib = _run(python, ["-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"], base)
    assert purelib.returncode == 0, purelib.stderr
    (Path(purelib.stdout.strip()) / "_arcsmm_test_dependencies.pth").write_text(
        "".join(f"{folder}\n" for folder in _dependency_folders()), encoding="utf-8")
    work = base / "work"
    work.mkdir()
    return python, env_dir, work


def _dependency_folders() -> list[str]:
    """The site-packages folders this interpreter imports the suite's dependencies from, in its
    own order (a venv's, a conda env's, the system's, the user's), never the source tree itself.
    A venv made inside the clone (as the README's fresh-environment check does) is kept: its
    site-packages is where the dependencies are, and an editable arcsmm there stays inactive
    (plain path lines run no .pth), which the first test asserts."""
    folders = [*site.getsitepackages(), *([site.getusersitepackages()] if site.ENABLE_USER_SITE else [])]
    folders = [f for f in sys.path if f in folders] + [f for f in folders if f not in sys.path]
    return [f for f in dict.fromkeys(folders)
            if os.path.isdir(f) and Path(f).resolve() != ROOT]


def _run(python: Path, args: list[str], cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([str(python), *args], cwd=cwd, capture_output=True, text=True, timeout=timeout, env=env)


@pytest.mark.slow
@pytest.mark.timeout(WHEEL_TIMEOUT)
def test_the_package_imports_from_the_wheel_not_the_source_tree(wheel_env):
    python, env_dir, work = wheel_env
    out = _run(python, ["-c", "import arcsmm.conformance.protocol.codec as c; print(c.__file__)"], work)
    assert out.returncode == 0, out.stderr
    assert str(env_dir) in out.stdout and str(ROOT) not in out.stdout


@pytest.mark.slow
@pytest.mark.timeout(WHEEL_TIMEOUT)
def test_the_wheels_dependencies_are_declared_and_found(wheel_env):
    python, env_dir, work = wheel_env
    out = _run(python, ["-c", REQUIREMENTS], work)
    assert out.returncode == 0, out.stderr
    requirements = json.loads(out.stdout)
    # conformance/trace/reader.py imports both itself (mcap treats them as optional).
    assert {"lz4", "zstandard"} <= set(requirements["declared"]), requirements
    assert requirements["missing"] == [], requirements


@pytest.mark.slow
@pytest.mark.timeout(WHEEL_TIMEOUT)
def test_demo_runs_from_the_wheel(wheel_env):
    python, env_dir, work = wheel_env
    out = _run(python, ["-m", "arcsmm", "demo", "--trace", "demo.mcap"], work)
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    assert (work / "demo.mcap").stat().st_size > 0
    info = _run(python, ["-m", "arcsmm", "info", "demo.mcap", "--format", "json"], work)
    assert info.returncode == 0, info.stderr
    for which in ("job", "scene"):
        schema = _run(python, ["-m", "arcsmm", "schema", which], work)
        assert schema.returncode == 0 and schema.stdout.lstrip().startswith("{"), schema.stderr


@pytest.mark.slow
@pytest.mark.timeout(WHEEL_TIMEOUT)
def test_part_of_the_suite_passes_against_the_wheel(wheel_env):
    python, env_dir, work = wheel_env
    tests = work / "tests"
    tests.mkdir(exist_ok=True)
    for name in SUITE_FROM_WHEEL:
        (tests / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / "tests" / name, tests / name)
    out = _run(python, ["-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "-m", "not slow", "tests"], work,
               timeout=WHEEL_TIMEOUT - 60)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    assert " passed" in out.stdout
