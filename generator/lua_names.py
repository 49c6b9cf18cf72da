"""Lua identifiers a generated program must not take for its own name, and the globals it may use.

The ARCS API and mm_* names come from `templates/arcs_lua/arcs_api.json` (via arcs_api.py, the
library side's reader): the ARCS globals (AuboSdk) and the `sched` fields (Scheduler), which
programs alias as locals (`local sleep = sched.sleep`). It decides nothing about programs'
structure; it only answers "is this name taken" and "which globals exist".
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from ..conformance.arcs.api import load_api

LUA_KEYWORDS = frozenset("""
and break do else elseif end false for function goto if in local nil not or repeat return then
true until while
""".split())

# Lua 5.3 standard globals (luacheck's lua53 std): a program function named `print` would
# shadow the real one inside the program.
LUA53_GLOBALS = frozenset("""
_G _VERSION _ENV assert collectgarbage coroutine debug dofile error getmetatable io ipairs load
loadfile math next os package pairs pcall print rawequal rawget rawlen rawset require select
setmetatable string table tonumber tostring type utf8 xpcall
""".split())

# The locals of the documented prologue (docs/spec/arcs-api.md section 1):
# local aubo = require('aubo'); local sched = sched or aubo.sched; local _ENV = sched.select_robot(1)
PROLOGUE_LOCALS = frozenset(("aubo", "sched", "_ENV"))

# Chunk-level locals the generated programs declare (templates/arcs_lua/_macros.j2 and
# _program.j2), plus the program function's own locals (the program function is named after the
# job, so those would shadow it). A test checks this list against the rendered examples.
PROGRAM_LOCALS = frozenset("""
mm_arcs JOB_NAME JOB_DESCRIPTION LOG_PREFIX VISION_HOST VISION_PORT VISION_TIMEOUT_S PROFILE CYCLES
STATUS_MEANINGS LABEL_NAMES CAPTURE_JPS_DEG PLACE_JPS_DEG PREDEFINED_JPS_DEG TCP_OFFSET_MM_DEG
APPROACH_MM JOINT_SPEED JOINT_ACCEL LINEAR_SPEED LINEAR_ACCEL BLEND GRIPPER_DO GRIPPER_SETTLE_S
PROJECT_ID DO_BLOCK_NUM OUTCOME_OK OUTCOME_ERROR OUTCOME_EMPTY CALIB_MOVE_TYPE CALIB_WAIT_S
num_text code_text log status_ok report_status label_text mm_to_m deg_to_rad to_arcs_pose
to_arcs_joints tool_z_axis offset_along_tool_z move_joints_deg move_pose_linear gripper
set_outputs do_list_outputs waitForMotionComplete run_cycle aubo sched _ENV q_near
move_joints refused queued rotation rotation_cosine wait_at_target sent_joints sent_pose REACHED_M REACHED_RAD
done outcome retries_left empty_retries_left
""".split())


@dataclass(frozen=True)
class ApiNames:
    """The globals a program may read (ARCS), those the mm_* library sets, and the `sched` fields."""

    arcs: frozenset[str]
    mm: frozenset[str]
    sched: frozenset[str]


@lru_cache(maxsize=1)
def api_names() -> ApiNames:
    api = load_api()
    # The embedded library assigns its functions and aliases as globals, so for a program they
    # are settable globals, not read-only ones.
    mm = set(api.mm_functions) | set(api.mm_aliases) | set(api.mm_variables)
    return ApiNames(frozenset(api.globals), frozenset(mm), frozenset(api.sched))


@lru_cache(maxsize=1)
def reserved_names() -> frozenset[str]:
    """Names a job's `name` may not take: it would shadow something the program calls (an ARCS
    global, a `sched` field a program aliases, a prologue local, an mm_* name, a Lua name)."""
    api = api_names()
    return LUA_KEYWORDS | LUA53_GLOBALS | api.arcs | api.sched | api.mm | PROLOGUE_LOCALS | PROGRAM_LOCALS
