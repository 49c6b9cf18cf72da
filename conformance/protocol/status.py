"""The status-code table of protocol.md §6: every code, its meaning, its range.

One source of truth: the reference vision system, the checker, the generated programs'
textmsg tables and the docs all read codes and meanings from here. No I/O.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum


class Source(str, Enum):
    VISION = "Mech-Vision"
    VIZ = "Mech-Viz"
    COMM = "communication component"
    CALIB = "calibration"
    SYSTEM = "system status"
    PROJECT = "project-defined"
    LOCAL = "robot-local"


@dataclass(frozen=True)
class StatusCode:
    code: int
    meaning: str
    source: Source
    success: bool
    on_wire: bool          # False for the robot-local codes (3097-3099), which never travel


def _table() -> dict[int, StatusCode]:
    rows: list[StatusCode] = []

    def add(source: Source, success: bool, pairs: dict[int, str], on_wire: bool = True) -> None:
        rows.extend(StatusCode(c, m, source, success, on_wire) for c, m in pairs.items())

    add(Source.VISION, True, {
        1100: "vision result / custom data sent", 1101: "system ready", 1102: "Mech-Vision project started",
        1103: "planned path sent", 1106: "DO list sent", 1107: "recipe switched", 1108: "object dimensions set",
        1104: "solution switched",
    })
    add(Source.VIZ, True, {
        2100: "planned path sent", 2102: "DO list sent", 2103: "Mech-Viz project started",
        2104: "Mech-Viz project stopped", 2105: "branch set", 2106: "index set", 2107: "external TCP set",
        2108: "step property set", 2109: "step property read",
    })
    add(Source.CALIB, True, {7100: "robot at point", 7101: "pose received"})
    add(Source.SYSTEM, True, {9100: "system status"})
    add(Source.VISION, False, {
        1001: "unregistered project in solution", 1002: "no vision result", 1003: "no point cloud in ROI",
        1005: "invalid parameter in start command", 1006: "invalid pose data", 1007: "project is running",
        1008: "DO list not provided", 1010: "pose count differs from label count",
        1011: "project ID does not exist", 1012: "recipe ID does not exist", 1013: "recipe not configured",
        1014: "recipe switch failed", 1015: "project execution error",
        1016: "requested data does not match the Output Step port type",
        1017: "label not mappable to a number", 1018: "invalid pose number", 1019: "execution timeout",
        1020: "project not started", 1021: "failed to set dimensions", 1022: "invalid dimensions",
        1023: "camera connection failed", 1024: "pose count differs from custom-data count",
        1025: "image data in use", 1026: "invalid pose type", 1027: "path planning runtime error",
        1030: "waypoint unreachable", 1033: "singularity", 1035: "invalid pick point", 1036: "collision",
        1037: "no place position", 1044: "no vision point for Vision Move", 1046: "invalid tool",
        1047: "capture wait timeout", 1048: "box mask error", 1049: "box dimension check error",
        1051: "failed to set pose", 1052: "global variable failure", 1053: "solution switch failed",
    })
    add(Source.VIZ, False, {
        2001: "not registered", 2002: "project is running", 2004: "waypoint unreachable",
        2006: "invalid start parameter", 2008: "runtime error", 2011: "DO list not provided",
        2012: "invalid pose type", 2013: "invalid pose data", 2014: "no auto-load project",
        2015: "project not opened", 2016: "failed to set step parameter", 2017: "failed to stop",
        2018: "invalid exit port", 2019: "failed to set branch", 2020: "singularity",
        2022: "not executed / no result", 2024: "invalid branch step ID", 2025: "execution timeout",
        2026: "invalid index step ID", 2027: "invalid index", 2028: "failed to set index",
        2030: "invalid pick point", 2031: "collision", 2032: "no place position",
        2036: "recognition step not called", 2037: "no vision result from vision service",
        2038: "no point cloud in ROI", 2039: "no vision point for Vision Move",
        2041: "failed to read step parameter", 2042: "failed to get Vision Move data",
        2043: "failed to get custom data", 2044: "vision service not registered", 2045: "invalid tool",
        2047: "box dimension check error",
    })
    add(Source.COMM, False, {
        3001: "unknown command", 3002: "invalid field count or format", 3005: "Mech-Vision internal timeout",
        3006: "unknown error", 3008: "configuration ID does not exist",
    })
    add(Source.LOCAL, False, {
        3097: "unknown dispatcher option", 3098: "index out of range",
        3099: "communication failure (no connection, no complete reply in time, wrong echo, unparseable reply)",
    }, on_wire=False)
    add(Source.CALIB, False, {
        7001: "parameter error", 7002: "no calibration flange pose", 7003: "no calibration joints",
        7004: "robot failed to reach the point",
    })
    return {row.code: row for row in sorted(rows, key=lambda r: r.code)}


STATUS_CODES: dict[int, StatusCode] = _table()

# Success ranges (rules.md STS-001) and the error ranges a command family may use (STS-002).
SUCCESS_RANGES: tuple[range, ...] = (range(1100, 1200), range(2100, 2200), range(7100, 7200), range(9100, 9101))
COMM_ERRORS = range(3001, 3097)          # communication errors: any command may answer one
PROJECT_ERRORS = range(6001, 6200)       # defined by a Mech-Vision project, not by this table
VISION_ERROR_RANGES: tuple[range, ...] = (range(1001, 1100), PROJECT_ERRORS, COMM_ERRORS)
VIZ_ERROR_RANGES: tuple[range, ...] = (range(2001, 2100), COMM_ERRORS)
CALIB_ERROR_RANGES: tuple[range, ...] = (range(7001, 7100), COMM_ERRORS)
# [decision] 901 answers in Mech-Vision's ranges, whose success code 1101 is its own, but no
# project's: the system status belongs to no project. 601 and a command the catalogue does not
# know answer communication errors only.
SYSTEM_ERROR_RANGES: tuple[range, ...] = (range(1001, 1100), COMM_ERRORS)
_ERROR_RANGES = {"vision": VISION_ERROR_RANGES, "viz": VIZ_ERROR_RANGES, "calibration": CALIB_ERROR_RANGES,
                 "system": SYSTEM_ERROR_RANGES}
LOCAL_CODES = frozenset(code for code, status in STATUS_CODES.items() if not status.on_wire)

# Local codes set by the robot-side library (protocol.md §6, §8).
COMM_FAILURE = 3099
INDEX_OUT_OF_RANGE = 3098
UNKNOWN_OPTION = 3097


_SUCCESS_CODES = frozenset(code for r in SUCCESS_RANGES for code in r)   # one lookup per response


def in_success_range(code: int) -> bool:
    return code in _SUCCESS_CODES


def error_ranges(system: str | None) -> tuple[range, ...]:
    """The error codes a command of ``system`` (catalog.Command.system; None for a command the
    catalogue does not know) may answer: rules.md STS-002."""
    return _ERROR_RANGES.get(system or "", (COMM_ERRORS,))


def is_defined_error(code: int, system: str | None) -> bool:
    """STS-002: ``code`` is an error code the profile defines (this table's, or a project's), from a
    range a command of ``system`` may answer; never a robot-local code (those never travel)."""
    known = STATUS_CODES.get(code)
    defined = (not known.success and known.on_wire) if known is not None else code in PROJECT_ERRORS
    return defined and any(code in r for r in error_ranges(system))


def meaning(code: int) -> str:
    """Human text for a code; project-defined and unknown codes get a generic text."""
    if code in STATUS_CODES:
        return STATUS_CODES[code].meaning
    if code in PROJECT_ERRORS:
        return "defined by the Mech-Vision project"
    return "unknown status code"
