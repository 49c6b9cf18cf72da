"""STS rules: status codes on the wire and in the program (protocol.md §6, rules.md STS-001..008).

Reads the exchange, the observed vision state (failed starts) and the observed program; the
reference replay supplies the expected status for STS-004. Emits findings only through ``ctx``.
"""
from __future__ import annotations

from ...protocol import catalog as cat
from ...protocol import messages as m
from ...protocol import status as st
from ...protocol.framing import show_frame
from ...trace.records import ProgramEventRecord
from ..context import Exchange, RuleContext
from ..observed_program import motion_matches
from ...protocol.library_calls import STORE_READERS, Call

_USE_AFTER_FAILED_START = frozenset({102, 105, 110, 111, 106})
_VIZ_AFTER_FAILED_START = frozenset({203, 204, 205, 206, 210})


# ------------------------------------------------------------------------------- requests
def on_request(ctx: RuleContext, ex: Exchange) -> None:
    cmd, request = ex.cmd, ex.request
    if cmd in _USE_AFTER_FAILED_START:
        project = m.project_of(request)
        cycle = ctx.vision.project(project)
        ctx.judged("STS-005")
        if cycle.start_failed:
            ctx.report("STS-005", ex.req, f"no {cmd} for project {project} until a 101 for it succeeds",
                       f"{show_frame(ex.req.data)} after a failed 101", exchange=ex)
    elif cmd in _VIZ_AFTER_FAILED_START:
        ctx.judged("STS-006")
        if ctx.vision.viz.start_failed:
            ctx.report("STS-006", ex.req, f"no {cmd} until a 201 succeeds",
                       f"{show_frame(ex.req.data)} after a failed 201", exchange=ex)


# ------------------------------------------------------------------------------ responses
def on_response(ctx: RuleContext, ex: Exchange) -> None:
    status = ex.status
    if status is None:
        return                     # 601 carries none; otherwise FRM-002 / FRM-006 said why
    spec = cat.COMMANDS.get(ex.resp_cmd) if ex.resp_cmd is not None else None
    rec = ex.resp
    assert rec is not None         # the response rules run once it arrived (Exchange.answer)
    if st.in_success_range(status):
        expected = spec.success_code(ctx.profile) if spec is not None else None
        if expected is not None:
            ctx.judged("STS-001")
            if status != expected:
                ctx.report("STS-001", rec, f"{ex.resp_cmd},{expected}... (the success code of {ex.resp_cmd} "
                           f"in profile {ctx.profile.name})", show_frame(rec.data), exchange=ex)
    else:
        ctx.judged("STS-002")
        system = spec.system if spec is not None else None
        ranges = st.error_ranges(system)
        if status in st.LOCAL_CODES:
            ctx.report("STS-002", rec, "an error code the vision system sends (3097-3099 are robot-local)",
                       show_frame(rec.data), exchange=ex)
        elif not st.is_defined_error(status, system):
            allowed = ", ".join(f"{r.start}-{r.stop - 1}" for r in ranges)
            ctx.report("STS-002", rec, f"a defined error code of {allowed}", show_frame(rec.data), exchange=ex)
        if isinstance(ex.response, m.ErrorReply):
            ctx.judged("STS-003")
            if ex.response.extra:
                ctx.report("STS-003", rec, f"exactly {ex.resp_cmd},{status}", show_frame(rec.data), exchange=ex)
    if ex.expected_status is not None and not ex.claimed & {"STS-001", "STS-002"}:
        # Precedence 4: STS-001 over STS-004.
        ctx.judged("STS-004")
        if status != ex.expected_status:
            ctx.report("STS-004", rec, f"status {ex.expected_status} (reference model)", show_frame(rec.data),
                       exchange=ex)


# ------------------------------------------------------------------------- program events
def on_event(ctx: RuleContext, rec: ProgramEventRecord, call: Call | None) -> None:
    """``call``: the resolved mm_* call of a ``call`` event, else None."""
    prog = ctx.program
    if rec.kind == "motion":
        _motion_after_failed_fetch(ctx, rec)
        return
    if call is None:
        return
    _g_mm_status(ctx, rec, call)
    if call.name in STORE_READERS and not call.unknown_option and prog.fetched:
        ctx.judged("STS-008")
        if prog.store_failed:
            ctx.report("STS-008", rec, "no mm_get_pos-family call until a fetch succeeds",
                       f"{rec.name}({', '.join(map(repr, rec.args))}) after a failed fetch", side="robot")


def _g_mm_status(ctx: RuleContext, rec: ProgramEventRecord, call: Call) -> None:
    """STS-007: what g_mm_status must hold when the call returns."""
    prog = ctx.program
    unchanged = prog.status
    if call.none_option:
        expected, why = unchanged, "unchanged (option none)"
    elif call.unknown_option:
        expected, why = st.UNKNOWN_OPTION, "3097 (unknown dispatcher option)"
    elif call.error is not None:
        expected, why = st.COMM_FAILURE, f"3099 (local communication failure: {call.error})"
    elif call.name in STORE_READERS:
        index = call.args[0] if call.args else None
        if prog.stored_position(index) is not None:
            expected, why = unchanged, "unchanged (index within 1..pose_num)"
        else:
            expected, why = st.INDEX_OUT_OF_RANGE, f"3098 (index {index!r} outside 1..{len(prog.store)})"
    elif prog.last_status is not None:     # a reply (not 601's) since the last call event
        expected, why = prog.last_status, f"{prog.last_status} (the status of the last reply)"
    else:
        expected, why = unchanged, "unchanged"
    if expected is None:
        return     # "unchanged" before any earlier call event: nothing to compare with
    ctx.judged("STS-007")
    if rec.g_mm_status != expected:
        ctx.report("STS-007", rec, f"g_mm_status {why}", f"{rec.name} left g_mm_status={rec.g_mm_status}",
                   side="robot")


def _motion_after_failed_fetch(ctx: RuleContext, rec: ProgramEventRecord) -> None:
    stale = ctx.program.stale_point
    if stale is None:
        return
    ctx.judged("STS-008")
    if motion_matches(stale, rec.name, list(rec.args)):
        ctx.report("STS-008", rec, "no motion to a point of a failed fetch's store",
                   f"{rec.name} to {list(stale.pose)} after the fetch failed", side="robot")
