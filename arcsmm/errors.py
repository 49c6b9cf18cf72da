"""Errors the command line turns into exit statuses (docs/contracts.md: 2 bad input, 3 internal).

A command raises :class:`UsageError` for anything the user can fix; library modules raise their
own typed errors derived from :class:`BadInput`; ``cli.main`` prints either as one line and exits 2.
A leaf module: it imports nothing of arcsmm, so every package may use it.
"""
from __future__ import annotations

EXIT_OK = 0
EXIT_FINDINGS = 1
EXIT_USAGE = 2
EXIT_INTERNAL = 3


class BadInput(Exception):
    """Input the user can fix (a file, a spec, a trace, a capture, an address): one line, exit 2.

    The packages' own errors for such input derive from it, so the command line needs no list of
    them and the packages import nothing of the command line."""


class UsageError(BadInput):
    """Bad input or usage found by a command itself: one line for the user, exit status 2."""


# The third-party modules the packages import, by the PyPI distribution that provides them
# (pyproject.toml's dependencies; tests/test_missing_dependency.py keeps the three in step).
DEPENDENCY_DISTRIBUTIONS: dict[str, str] = {
    "jinja2": "jinja2",
    "jsonschema": "jsonschema",
    "jsonschema_rs": "jsonschema-rs",
    "lupa": "lupa",
    "lz4": "lz4",
    "mcap": "mcap",
    "numpy": "numpy",
    "orjson": "orjson",
    "rich": "rich",
    "scipy": "scipy",
    "yaml": "PyYAML",
    "zstandard": "zstandard",
}


def dependency_error(exc: ImportError) -> str | None:
    """The one line for an import that failed because a dependency is missing or broken; None when
    no dependency is involved (then the failing import is arcsmm's own fault: an internal error)."""
    module = (exc.name or "").partition(".")[0]
    if module not in DEPENDENCY_DISTRIBUTIONS:
        # Failed inside a dependency's own import (its C extension, or one of *its* dependencies):
        # the outermost traceback frame that runs in a dependency's module names the dependency.
        outermost = _outermost_dependency(exc)
        if outermost is None:
            return None
        module = outermost
    elif isinstance(exc, ModuleNotFoundError) and exc.name == module:
        return (f"missing dependency: {_package(module)} is not installed "
                f"(pip install {DEPENDENCY_DISTRIBUTIONS[module]})")
    # Installed but broken, or too old to have what is imported (a submodule, a name).
    first_line = next((line.strip() for line in str(exc).splitlines() if line.strip()), "")
    return (f"broken dependency: {_package(module)} is installed but does not import "
            f"({type(exc).__name__}: {first_line[:200]}) "
            f"(pip install --upgrade --force-reinstall {DEPENDENCY_DISTRIBUTIONS[module]})")


def _outermost_dependency(exc: BaseException) -> str | None:
    tb = exc.__traceback__
    while tb is not None:
        name = str(tb.tb_frame.f_globals.get("__name__", "")).partition(".")[0]
        if name in DEPENDENCY_DISTRIBUTIONS:
            return name
        tb = tb.tb_next
    return None


def _package(module: str) -> str:
    distribution = DEPENDENCY_DISTRIBUTIONS[module]
    suffix = "" if distribution.lower() == module else f" (module {module})"
    return f"the Python package '{distribution}'{suffix}"
