"""The robot-side mm_* library's function families (docs/spec/protocol.md §8) and a ``call``
program event resolved to the function that ran (aliases and dispatchers). Pure: no I/O.

One source for the checker (``check/observed_program.py``), certification and the viewing
channels of a trace (``trace/program_views.py``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

SHORT_NAMES = {
    "initSocket": "mm_init_socket", "openSkt": "mm_open_socket", "closeSkt": "mm_close_socket",
    "startVis": "mm_start_vision", "getData": "mm_get_data", "getPosejps": "mm_get_posjps",
    "startViz": "mm_start_viz", "stopViz": "mm_stop_viz", "addFunc": "mm_additional_function",
    "autoCalib": "mm_auto_calib",
}
FETCH_FUNCTIONS = frozenset({"mm_get_vis_data", "mm_get_dy_data", "mm_get_vis_path", "mm_get_plan_data",
                             "mm_get_viz_data"})
STORE_READERS = frozenset({"mm_get_pos", "mm_get_jps", "mm_get_dypos", "mm_get_plan_pos", "mm_get_plan_jps"})
JOINT_READERS = frozenset({"mm_get_jps", "mm_get_plan_jps"})
ADDITIONAL = frozenset({"mm_set_branch", "mm_set_index", "mm_set_model", "mm_set_boxsize", "mm_set_property",
                        "mm_get_property", "mm_get_notify", "mm_get_dolist"})
DISPATCHERS: dict[str, frozenset[str]] = {
    "mm_get_data": FETCH_FUNCTIONS, "mm_get_posjps": STORE_READERS, "mm_additional_function": ADDITIONAL,
}


@dataclass(frozen=True)
class Call:
    """A ``call`` event with the dispatcher resolved: ``name`` is the function that ran."""
    name: str
    args: list[Any]
    result: list[Any]
    g_mm_status: int | None
    error: str | None
    dispatcher: str | None = None
    unknown_option: bool = False
    none_option: bool = False


def resolve(name: str, args: list[Any], result: Any, g_mm_status: int | None, error: str | None) -> Call:
    name = SHORT_NAMES.get(name, name)
    res = result if isinstance(result, list) else ([] if result is None else [result])
    options = DISPATCHERS.get(name)
    if options is None:
        return Call(name, list(args), res, g_mm_status, error)
    option = SHORT_NAMES.get(args[0], args[0]) if args and isinstance(args[0], str) else None
    if option == "none":
        return Call(name, list(args[1:]), res, g_mm_status, error, name, none_option=True)
    if option not in options:
        return Call(name, list(args[1:]), res, g_mm_status, error, name, unknown_option=True)
    return Call(option, list(args[1:]), res, g_mm_status, error, name)
