"""Reads templates/arcs_lua/arcs_api.json: the ARCS functions the simulated runtime provides and
the globals the mm_* library defines — one source for the runtime, luacheck and docs.

It only reads packaged data; it must not describe behaviour (that lives in the runtime and docs).
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

LIBRARY_FILE = "mm_arcs.lua"
API_FILE = "arcs_api.json"
_PACKAGE = "arcsmm.templates.arcs_lua"


@dataclass(frozen=True)
class ArcsApi:
    arcs_functions: tuple[str, ...]
    signatures: dict[str, tuple[str, ...]]
    mm_functions: tuple[str, ...]
    mm_aliases: dict[str, str]
    mm_dispatchers: tuple[str, ...]
    mm_variables: tuple[str, ...]

    def luacheck_read_globals(self) -> list[str]:
        """Globals a program may read: the ARCS API and the library's functions and aliases."""
        return sorted(set(self.arcs_functions) | set(self.mm_functions) | set(self.mm_aliases))

    def luacheck_globals(self) -> list[str]:
        """Globals a program (or the embedded library) may also write."""
        return sorted(self.mm_variables)


@lru_cache(maxsize=1)
def load_api() -> ArcsApi:
    data = json.loads(resources.files(_PACKAGE).joinpath(API_FILE).read_text(encoding="utf-8"))
    funcs = data["arcs_functions"]
    lib = data["mm_library"]
    return ArcsApi(
        arcs_functions=tuple(funcs),
        signatures={name: tuple(spec["params"]) for name, spec in funcs.items()},
        mm_functions=tuple(lib["functions"]),
        mm_aliases=dict(lib["aliases"]),
        mm_dispatchers=tuple(lib["dispatchers"]),
        mm_variables=tuple(lib["variables"]),
    )


def library_source() -> str:
    """The packaged robot-side library, as ``require("mm_arcs")`` loads it."""
    return resources.files(_PACKAGE).joinpath(LIBRARY_FILE).read_text(encoding="utf-8")


def embedded_library(source: str | None = None) -> str:
    """The library as a program embeds it: a package.preload entry, then require.

    The file ends in ``return M``, so it cannot be pasted verbatim in front of a program; as a
    preload function it keeps require semantics and overrides any packaged copy.
    """
    body = library_source() if source is None else source
    return ('package.preload["mm_arcs"] = function(...)\n' + body.rstrip("\n")
            + '\nend\nrequire("mm_arcs")\n')
