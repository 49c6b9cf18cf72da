"""The architecture as a test (docs/architecture.md): which package may import which, no import
cycle, and a pure core that touches no socket, file, MCAP library or command line.

Read from the source with ``ast`` (every import, at module level or inside a function), so a
violation fails here with the module and line, not later as a slow start or a tangled refactor.
"""
from __future__ import annotations

import ast
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# The source folders and the import package each installs as (pyproject.toml's package-dir).
FOLDERS = {"arcsmm": "arcsmm", "conformance": "arcsmm.conformance", "generator": "arcsmm.generator",
           "traces": "arcsmm.traces"}

# Layer of each group of modules; a group may import its own modules and the groups it lists.
# `arcsmm` (the package root: its version), `arcsmm.errors` (exit statuses and BadInput, a leaf
# module), `arcsmm.input_files` (the one opener of input files, a leaf beside it) and
# `arcsmm.output_files` (the one way an output file is written) are vocabulary every layer may use.
ALLOWED: dict[str, set[str]] = {
    "protocol": set(),
    "vision": {"protocol"},
    "arcs": {"protocol"},
    "trace": {"protocol", "vision"},
    "check": {"protocol", "vision", "trace"},
    "report": {"protocol", "vision", "trace", "check"},
    "scene_files": {"protocol", "vision"},
    "net": {"protocol", "vision"},
    "capture": {"protocol", "net", "trace"},
    "replay": {"protocol", "vision", "trace", "check", "report", "net", "scene_files"},
    "certify": {"protocol", "vision", "trace", "check", "report", "net", "arcs", "scene_files"},
    "generator": {"protocol", "arcs"},
    "commands": {"protocol", "vision", "arcs", "trace", "check", "report", "scene_files", "net", "capture",
                 "replay", "certify", "generator"},
    "cli": {"commands", "protocol", "trace"},
    "traces": {"protocol", "vision", "trace", "check", "report", "scene_files"},
}
SHARED = {"root", "errors", "input_files", "output_files"}
PURE = ("protocol", "vision", "check")
# What the pure core must never import, even inside a function: sockets and event loops, processes,
# files beyond the package's own data, the MCAP stack, and the command line.
FORBIDDEN_IN_PURE = {"socket", "asyncio", "selectors", "ssl", "subprocess", "multiprocessing", "pathlib",
                     "shutil", "tempfile", "mcap", "lz4", "zstandard", "rich", "lupa"}
FILE_CALLS = {"open", "read_text", "read_bytes", "write_text", "write_bytes"}
# Modules whose `open` opens a file (os.open, io.open, gzip.open, ...): `X.open(...)` with one of these
# as X is a file read; a method called open on anything else (a resource, a socket) is not judged here.
OPENING_MODULES = {"os", "io", "gzip", "bz2", "lzma", "codecs", "builtins", "tarfile", "zipfile", "shelve",
                   "dbm", "mmap", "tempfile", "pathlib", "Path"}
# Within a layer, the modules of another it may import when not all of it (docs/architecture.md:
# check reads records and the format of a trace, never its files).
ONLY_MODULES = {("check", "trace"): {"arcsmm.conformance.trace.records", "arcsmm.conformance.trace.format"}}
# What the comment on a function-level import must say: why it is lazy.
REASON_WORDS = ("start-up", "startup", "cycle", "circular", "lazy", "only", "load", "optional", "heavy",
                "slow", "opener", "when", "import time")
# Package data (schemas, built-in scenes, the catalogues) is part of the program, not input: the pure
# core may read it through importlib.resources, and nothing else.
PACKAGE_DATA_READERS = {"resources"}


@dataclass(frozen=True)
class Import:
    importer: str
    target: str
    line: int
    in_function: bool
    commented: bool


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join([FOLDERS[parts[0]], *parts[1:]])


def _sources() -> dict[str, Path]:
    found = {}
    for folder in FOLDERS:
        for path in (ROOT / folder).rglob("*.py"):
            found[_module_name(path)] = path
    return found


SOURCES = _sources()


def group(module: str) -> str:
    parts = module.split(".")
    if parts in (["arcsmm"], ["arcsmm", "conformance"]):
        return "root"
    if parts[1] == "conformance" and len(parts) > 2:
        return parts[2]
    return parts[1]


def _imports(module: str, path: Path) -> list[Import]:
    text = path.read_text(encoding="utf-8")
    lines = text.splitlines()
    tree = ast.parse(text)
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    function_lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            for inner in ast.walk(node):
                if isinstance(inner, (ast.Import, ast.ImportFrom)):
                    function_lines.add(inner.lineno)
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            targets = [f"{source}.{a.name}" if f"{source}.{a.name}" in SOURCES else source for a in node.names]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            continue
        if isinstance(node, ast.ImportFrom) and node.module == "__future__":
            continue
        before = lines[node.lineno - 2].strip() if node.lineno > 1 else ""
        comment = (lines[node.lineno - 1].partition("#")[2] + " " + (before[1:] if before.startswith("#") else "")).lower()
        commented = any(word in comment for word in REASON_WORDS)   # a "#" alone says nothing
        for target in targets:
            out.append(Import(module, target, node.lineno, node.lineno in function_lines, commented))
    return out


IMPORTS = [imp for module, path in SOURCES.items() for imp in _imports(module, path)]
OWN = [imp for imp in IMPORTS if imp.target in SOURCES]


def _where(imp: Import) -> str:
    return f"{SOURCES[imp.importer].relative_to(ROOT)}:{imp.line} imports {imp.target}"


def test_every_package_imports_only_the_layers_below_it():
    wrong = []
    for imp in OWN:
        mine, theirs = group(imp.importer), group(imp.target)
        if mine in ("__main__", "root") or theirs == mine or theirs in SHARED:
            continue
        if theirs not in ALLOWED.get(mine, set()):
            wrong.append(f"{_where(imp)} ({mine} -> {theirs})")
        elif (mine, theirs) in ONLY_MODULES and imp.target not in ONLY_MODULES[(mine, theirs)] \
                and not imp.target.endswith(f".{theirs}"):
            wrong.append(f"{_where(imp)} ({mine} may import only {sorted(ONLY_MODULES[(mine, theirs)])} of {theirs})")
    assert not wrong, "imports against the layers of docs/architecture.md:\n" + "\n".join(wrong)


def test_every_module_belongs_to_a_known_layer():
    unknown = sorted({group(m) for m in SOURCES} - set(ALLOWED) - SHARED - {"__main__", "data", "examples"})
    assert not unknown, f"modules outside every layer (add them to docs/architecture.md and ALLOWED): {unknown}"


def test_no_import_cycle_between_modules():
    """Module-level imports form no cycle (a function-level import does not count: it runs later)."""
    graph: dict[str, set[str]] = {m: set() for m in SOURCES}
    for imp in OWN:
        if not imp.in_function and imp.target != imp.importer:
            graph[imp.importer].add(imp.target)
            # `from package import x` runs package/__init__ first; that edge is real too.
    cycle = _find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_no_two_modules_import_each_other_even_lazily():
    """A function-level import hides a cycle from the interpreter, not from the design: two modules
    that need each other share something that belongs in a third (report/formats.py and
    report/certification.py did, through group_of)."""
    edges = {(imp.importer, imp.target) for imp in OWN if imp.target != imp.importer}
    mutual = sorted(f"{a} <-> {b}" for a, b in edges if (b, a) in edges and a < b
                    and not b.startswith(a + ".") and not a.startswith(b + "."))
    assert not mutual, "modules that import each other:\n" + "\n".join(mutual)


def test_no_cycle_between_packages():
    graph: dict[str, set[str]] = {}
    for imp in OWN:
        mine, theirs = group(imp.importer), group(imp.target)
        if mine != theirs and theirs not in SHARED and mine not in ("__main__", "root"):
            graph.setdefault(mine, set()).add(theirs)
            graph.setdefault(theirs, set())
    cycle = _find_cycle(graph)
    assert cycle is None, "packages import each other: " + " -> ".join(cycle or [])


# cli.py and commands/ import lazily by design, said once here and in docs/architecture.md: cli loads
# only the module of the command asked for, and a command's handlers import the engine they drive,
# so `arcsmm COMMAND --help` and a mistyped option answer at once, without numpy, mcap or lupa.
LAZY_BY_DESIGN = ("cli", "commands")


def test_function_level_imports_of_arcsmm_modules_say_why():
    """Elsewhere a lazy import exists for a reason (start-up time, a cycle, an optional dependency),
    and its comment names it: a "#" alone is no reason."""
    silent = [_where(imp) for imp in OWN if imp.in_function and not imp.commented
              and group(imp.importer) not in LAZY_BY_DESIGN]
    assert not silent, ("function-level imports without a comment saying why (start-up time?):\n"
                        + "\n".join(silent))


@pytest.mark.parametrize("layer", PURE)
def test_the_pure_core_imports_no_io(layer):
    wrong = []
    for imp in IMPORTS:
        if group(imp.importer) != layer:
            continue
        top = imp.target.split(".")[0]
        if top in FORBIDDEN_IN_PURE or imp.target in SOURCES and group(imp.target) in ("commands", "cli"):
            wrong.append(_where(imp))
    assert not wrong, f"{layer}/ must do no I/O:\n" + "\n".join(wrong)


@pytest.mark.parametrize("layer", PURE)
def test_the_pure_core_opens_no_file(layer):
    wrong = []
    for module, path in SOURCES.items():
        if group(module) != layer:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Call):
                continue
            func = node.func
            # open(...) the builtin; path.read_text() and the like (a method called `open` is not a file)
            name = func.id if isinstance(func, ast.Name) else func.attr if isinstance(func, ast.Attribute) else ""
            if isinstance(func, ast.Attribute) and name == "open":
                receiver = func.value
                opened_by = receiver.id if isinstance(receiver, ast.Name) else (
                    receiver.func.id if isinstance(receiver, ast.Call) and isinstance(receiver.func, ast.Name) else "")
                if opened_by not in OPENING_MODULES:
                    continue      # a method called open on something else (a resource, a socket)
            if name in FILE_CALLS and not _reads_package_data(func):
                wrong.append(f"{path.relative_to(ROOT)}:{node.lineno} calls {name}()")
    assert not wrong, f"{layer}/ must read no file (package data through importlib.resources only):\n" + \
        "\n".join(wrong)


def _reads_package_data(func: ast.AST) -> bool:
    # resources.files(PACKAGE).joinpath(NAME).read_text(...)
    while isinstance(func, (ast.Attribute, ast.Call)):
        func = func.value if isinstance(func, ast.Attribute) else func.func
        if isinstance(func, ast.Name) and func.id in PACKAGE_DATA_READERS:
            return True
    return False


def test_importing_the_checker_loads_no_mcap_socket_loop_or_command_line():
    """What really loads, in a fresh interpreter (catches an import hidden behind another package)."""
    code = ("import sys, arcsmm.conformance.check.engine, arcsmm.conformance.vision.system; "
            "print(' '.join(sorted(m for m in sys.modules)))")
    loaded = set(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                                timeout=60).stdout.split())
    for name in ("mcap", "lz4", "zstandard", "asyncio", "lupa", "rich", "arcsmm.cli", "arcsmm.commands",
                 "arcsmm.conformance.trace.reader", "arcsmm.conformance.net"):
        assert name not in loaded, f"importing the checker loaded {name}"


def _find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    WHITE, GREY, BLACK = 0, 1, 2
    colour = {node: WHITE for node in graph}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        colour[node] = GREY
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if colour.get(nxt, BLACK) == GREY:
                return stack[stack.index(nxt):] + [nxt]
            if colour.get(nxt) == WHITE:
                found = visit(nxt)
                if found:
                    return found
        stack.pop()
        colour[node] = BLACK
        return None

    for node in sorted(graph):
        if colour[node] == WHITE:
            found = visit(node)
            if found:
                return found
    return None


def test_the_cycle_finder_finds_a_cycle():
    """The tests above can fail: a planted cycle is found, a tree is not."""
    assert _find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert _find_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


def test_every_module_is_named_in_its_package_map_and_in_the_architecture_page():
    """The module maps (each subpackage's __init__ docstring, docs/architecture.md) name every module."""
    architecture = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    unnamed = []
    for init in [*(ROOT / "conformance").rglob("__init__.py"), ROOT / "arcsmm" / "commands" / "__init__.py"]:
        folder = init.parent
        if folder.name in ("data", "static", "foxglove"):      # package data, not modules
            continue
        doc = ast.get_docstring(ast.parse(init.read_text(encoding="utf-8"))) or ""
        for path in sorted(folder.glob("*.py")):
            if path.name != "__init__.py" and path.stem not in doc:
                unnamed.append(f"{init.relative_to(ROOT)} does not name {path.stem}")
            if path.name != "__init__.py" and f"`{path.stem}`" not in architecture:
                unnamed.append(f"docs/architecture.md does not name {folder.relative_to(ROOT)}/{path.stem}")
    assert not unnamed, "\n".join(unnamed)
