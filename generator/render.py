"""The Jinja2 environment that turns a validated JobSpec into ARCS Lua program text.

Delimiters (docs/job-spec.md): `<% ... %>` statements, `<@ ... @>` expressions, `<%# ... #%>`
comments — none of them is valid Lua, so Lua's `{{ }}` tables and `<<` shifts never collide.
Every user string goes through `lua_str`, every number through `lua_num` / `lua_int`. Output is
deterministic (no clock, no randomness). Templates load from package data, never the source tree.
This module validates nothing (jobspec.py does) and runs nothing.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from types import MappingProxyType
from typing import Any

import jinja2

from arcsmm import __version__
from arcsmm.conformance.protocol import catalog, status
from arcsmm.conformance.protocol.numbers import format_float

from .jobspec import PATH_KINDS, PICK_KINDS, VISION_KINDS, VIZ_KINDS, JobSpec

TEMPLATE_PACKAGE = "arcsmm.templates.arcs_lua"
LIBRARY_FILE = "mm_arcs.lua"
LIBRARY_MODULE = "mm_arcs"
LIBRARY_MODES = ("embed", "external")

# "Nothing to deliver" codes that mean an empty bin, not a failure (issue 3: 1002 / 2022).
# 1020 (project never started) is also a no-result code in the catalogue, but after our own
# successful 101 it signals a real fault, so it stays an error.
EMPTY_VISION = 1002
EMPTY_VIZ = 2022


class RenderError(RuntimeError):
    """The package data needed to render is missing or broken (not the user's fault)."""


# ------------------------------------------------------------------------------ filters
def lua_str(value: Any) -> str:
    """A Lua string literal whose bytes are exactly the UTF-8 bytes of `value`.

    Printable ASCII stays readable; quotes and backslashes are escaped; everything else (control
    bytes, DEL, every byte of a non-ASCII character) is a three-digit `\\ddd` decimal escape, so a
    following digit can never merge into it and no newline ever reaches the program text.
    """
    if not isinstance(value, str):
        raise TypeError(f"lua_str expects text, got {type(value).__name__}")
    out = ['"']
    for byte in value.encode("utf-8"):
        if byte == 0x22:
            out.append('\\"')
        elif byte == 0x5C:
            out.append("\\\\")
        elif 0x20 <= byte < 0x7F:
            out.append(chr(byte))
        else:
            out.append(f"\\{byte:03d}")
    out.append('"')
    return "".join(out)


def lua_num(value: Any) -> str:
    """A float literal through THE formatter (at most 6 decimals, never an exponent)."""
    if isinstance(value, bool):
        raise TypeError("lua_num expects a number, got a boolean")
    text = format_float(value)
    # Lua reads "-5.0" as unary minus applied to 5.0; parenthesise so `a -<@ x @>` stays sane.
    return f"({text})" if text.startswith("-") else text


def lua_int(value: Any) -> str:
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"lua_int expects an integer, got {value!r}")
    return f"({value:d})" if value < 0 else f"{value:d}"


def lua_bool(value: Any) -> str:
    if not isinstance(value, bool):
        raise TypeError(f"lua_bool expects a boolean, got {value!r}")
    return "true" if value else "false"


def lua_nums(values: Any) -> str:
    """A Lua table of floats: `{ 1.0, 2.5 }`."""
    return "{ " + ", ".join(lua_num(v) for v in values) + " }"


def lua_ints(values: Any) -> str:
    return "{ " + ", ".join(lua_int(v) for v in values) + " }" if values else "{}"


# -------------------------------------------------------------------------- environment
def _load_template(name: str) -> str:
    try:
        return (resources.files(TEMPLATE_PACKAGE) / name).read_text("utf-8")
    except FileNotFoundError:
        raise jinja2.TemplateNotFound(name) from None


@lru_cache(maxsize=1)
def environment() -> jinja2.Environment:
    env = jinja2.Environment(
        loader=jinja2.FunctionLoader(lambda name: (_load_template(name), None, lambda: True)),
        block_start_string="<%",
        block_end_string="%>",
        variable_start_string="<@",
        variable_end_string="@>",
        comment_start_string="<%#",
        comment_end_string="#%>",
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
        newline_sequence="\n",
    )
    env.filters.update(lua_str=lua_str, lua_num=lua_num, lua_int=lua_int, lua_bool=lua_bool,
                       lua_nums=lua_nums, lua_ints=lua_ints)
    return env


@lru_cache(maxsize=1)
def library_text() -> str:
    # Package data does not change under a running process: read once, not once per program.
    try:
        text = (resources.files(TEMPLATE_PACKAGE) / LIBRARY_FILE).read_text("utf-8")
    except FileNotFoundError:
        raise RenderError(f"package data {LIBRARY_FILE} is missing; reinstall arcsmm") from None
    return text if text.endswith("\n") else text + "\n"


# ------------------------------------------------------------------------------ context
@dataclass(frozen=True)
class Features:
    """What a program needs, so it defines no helper it never calls (luacheck: zero warnings)."""

    motion: bool
    linear: bool  # moveLine to Mech-Mind poses (picks, tool-pose paths)
    pick: bool
    path: bool
    gripper: bool
    do_list: bool
    place: bool
    tcp_offset: bool
    labels: bool


def _features(spec: JobSpec) -> Features:
    robot = spec.robot
    section = spec.vision if spec.kind in VISION_KINDS else spec.viz
    do_list = spec.kind in PATH_KINDS and section is not None and section.do_list is not None
    return Features(
        motion=robot is not None and robot.capture_jps_deg is not None,
        linear=spec.kind in PICK_KINDS or (spec.kind in PATH_KINDS and spec.path_pose_type == 2),
        pick=spec.kind in PICK_KINDS,
        path=spec.kind in PATH_KINDS,
        gripper=robot is not None and robot.gripper is not None and spec.kind != "calibration",
        do_list=do_list,
        place=robot is not None and robot.place_jps_deg is not None and spec.kind != "calibration",
        tcp_offset=robot is not None and robot.tcp_offset_mm_deg is not None,
        labels=spec.kind in PICK_KINDS,
    )


@lru_cache(maxsize=1)
def status_meanings() -> tuple[tuple[int, str], ...]:
    """Code → meaning rows for the program's textmsg table, from conformance/protocol/status.py."""
    return tuple(sorted((code, sc.meaning) for code, sc in status.STATUS_CODES.items()))


def success_code(cmd: int, profile: str) -> int:
    code = catalog.success_code(cmd, profile)
    if code is None:
        raise RenderError(f"command {cmd} has no success code in the catalogue")
    return code


@lru_cache(maxsize=None)
def _success_codes(profile: str) -> MappingProxyType:
    # Per profile, not per program: the catalogue does not change under a running process.
    return MappingProxyType({cmd: success_code(cmd, profile) for cmd in (101, 102, 103, 105, 106, 110, 111, 501,
                                                                          201, 202, 203, 204, 205, 206, 207, 208,
                                                                          210, 701)})


def _context(spec: JobSpec, library_mode: str) -> dict[str, Any]:
    ok = _success_codes(spec.profile)
    return {
        "spec": spec,
        "version": __version__,
        "library_mode": library_mode,
        "library_text": library_text() if library_mode == "embed" else "",
        "library_module": LIBRARY_MODULE,
        "features": _features(spec),
        "ok": ok,
        "empty_vision": EMPTY_VISION,
        "empty_viz": EMPTY_VIZ,
        "meanings": status_meanings(),
        "is_vision": spec.kind in VISION_KINDS,
        "is_viz": spec.kind in VIZ_KINDS,
    }


def render_program(spec: JobSpec, library_mode: str = "embed") -> str:
    """The program text for a validated spec. Same spec and mode → same bytes."""
    if library_mode not in LIBRARY_MODES:
        raise ValueError(f"library_mode must be one of {', '.join(LIBRARY_MODES)}, got {library_mode!r}")
    template = environment().get_template(f"{spec.kind}.j2")
    return template.render(**_context(spec, library_mode))
