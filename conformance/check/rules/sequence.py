"""SEQ rules: the robot's calling sequence (protocol.md §5, rules.md SEQ-001..012).

Judges each request against the vision system's observed state (shared by all connections);
use after a failed start is STS-005 / STS-006, not here (precedence 2). Emits through ``ctx``.
"""
from __future__ import annotations

from ...protocol import catalog as cat
from ...protocol import messages as m
from ...protocol.framing import show_frame
from ..context import Exchange, RuleContext
from ..observed_vision import Cycle, VisionState, VizState


def on_request(ctx: RuleContext, ex: Exchange) -> None:
    cmd, request, rec = ex.cmd, ex.request, ex.req
    vision = ctx.vision
    if cmd in cat.VISION_FETCHES:
        _vision_fetch(ctx, ex, vision.project(m.project_of(request)))
    elif cmd == 106:
        project = m.project_of(request)
        cycle = vision.project(project)
        if not cycle.start_failed:
            ctx.judged("SEQ-009")
            if not cycle.path_done:
                ctx.report("SEQ-009", rec, f"106 after a completed 105 or 111 fetch for project {project} "
                           "since its last 101", show_frame(rec.data), exchange=ex)
    elif cmd in (103, 501):
        project = m.project_of(request)
        cycle = vision.project(project)
        ctx.judged("SEQ-002")
        if cycle.machine.state in (VisionState.STARTED, VisionState.FETCHING) and not cycle.fetch_over:
            ctx.report("SEQ-002", rec, f"{cmd} before project {project}'s 101, not during its cycle's fetch",
                       f"{show_frame(rec.data)} between a 101 and the end of its fetch", exchange=ex)
    elif cmd == 101:
        project = m.project_of(request)
        _abandon(ctx, ex, vision.project(project), f"project {project}")
    elif cmd in (201, 202):
        _abandon(ctx, ex, vision.viz, "Mech-Viz")
    elif cmd in (207, 208):
        ctx.judged("SEQ-005")
        if vision.viz_running:
            ctx.report("SEQ-005", rec, f"{cmd} while Mech-Viz is not running (before 201 or after 202)",
                       f"{show_frame(rec.data)} while Mech-Viz runs", exchange=ex)
    elif cmd in (203, 204):
        if vision.viz.start_failed:
            return
        ctx.judged("SEQ-006")
        if not vision.viz_running:
            ctx.report("SEQ-006", rec, f"{cmd} after a 201 and before the following 202",
                       f"{show_frame(rec.data)} while Mech-Viz is not running", exchange=ex)
        elif cmd == 204 and vision.viz.set_branch:        # both set, the branch first
            ctx.judged("SEQ-007")
            ctx.report("SEQ-007", rec, "204 before 203 in a Viz cycle", f"{show_frame(rec.data)} after a 203",
                       exchange=ex)
        elif cmd == 203 and vision.viz.set_index:         # both set, the index first
            ctx.judged("SEQ-007")
    elif cmd in cat.VIZ_FETCHES:
        _viz_fetch(ctx, ex)
    elif cmd == 206:
        if vision.viz.start_failed:
            return
        ctx.judged("SEQ-009")
        if not vision.viz_do_list:
            ctx.report("SEQ-009", rec, "206 after a completed 205 or 210 fetch since the last 201",
                       show_frame(rec.data), exchange=ex)
    elif cmd == 601:
        ctx.judged("SEQ-010")
        expected = f"601 as the first request on connection {ex.conn} after the cycle's successful 101 or 201"
        if not vision.last_start_ok:
            ctx.report("SEQ-010", rec, expected, f"{show_frame(rec.data)} with no successful start before it",
                       exchange=ex)
        elif ex.conn in vision.since_start:
            ctx.report("SEQ-010", rec, expected,
                       f"{show_frame(rec.data)} after {vision.since_start[ex.conn]} on that connection", exchange=ex)
    elif cmd == 701:
        assert isinstance(request, m.AutoCalibrate)   # the codec builds 701's own class
        ctx.judged("SEQ-011")
        status = request.calib_status
        if status not in (0, 1, 2):
            ctx.report("SEQ-011", rec, "calibStatus 0, 1 or 2", show_frame(rec.data), exchange=ex)
        elif status in (1, 2) and not vision.calib_moving:
            ctx.report("SEQ-011", rec, "701 continuation only after calibState 0 (a loop starts with 701,0)",
                       f"{show_frame(rec.data)} outside a loop in progress", exchange=ex)


def _vision_fetch(ctx: RuleContext, ex: Exchange, cycle: Cycle) -> None:
    if cycle.start_failed:
        return                                   # STS-005
    rec, cmd, project = ex.req, ex.cmd, m.project_of(ex.request)
    ctx.judged("SEQ-001")
    if cycle.machine.state is VisionState.IDLE:
        ctx.report("SEQ-001", rec, f"a 101 for project {project} first", show_frame(rec.data), exchange=ex)
        return
    ctx.judged("SEQ-003")
    if cycle.family_cmd is not None and cycle.family_cmd != cmd:
        ctx.report("SEQ-003", rec, f"one fetch family per cycle ({cycle.family_cmd} in this cycle)",
                   show_frame(rec.data), exchange=ex)
        return
    ctx.judged("SEQ-012")
    if cycle.machine.state is VisionState.DELIVERED:
        ctx.report("SEQ-012", rec, f"no fetch after the last batch without a new 101 for project {project}",
                   show_frame(rec.data), exchange=ex)


def _viz_fetch(ctx: RuleContext, ex: Exchange) -> None:
    viz = ctx.vision.viz
    if viz.start_failed:
        return                                   # STS-006
    rec, cmd = ex.req, ex.cmd
    ctx.judged("SEQ-008")
    if not ctx.vision.viz_running:
        ctx.report("SEQ-008", rec, "a Viz fetch after a successful 201 (and before 202)", show_frame(rec.data),
                   exchange=ex)
        return
    if viz.family_cmd is not None and viz.family_cmd != cmd:
        ctx.report("SEQ-008", rec, f"205 or 210 in one Viz cycle, not both ({viz.family_cmd} in this cycle)",
                   show_frame(rec.data), exchange=ex)
        return
    ctx.judged("SEQ-012")
    if viz.machine.state is VizState.PATH_DONE:
        ctx.report("SEQ-012", rec, "no Viz fetch after the last batch without a new 201", show_frame(rec.data),
                   exchange=ex)


def _abandon(ctx: RuleContext, ex: Exchange, cycle: Cycle, what: str) -> None:
    """SEQ-004: a new start (or 202) while a fetch promised more (all-sent 0)."""
    ctx.judged("SEQ-004")
    if cycle.fetch_open and not cycle.abandon_reported:
        ctx.report("SEQ-004", ex.req, f"the same fetch repeated until all-sent 1 for {what}",
                   f"{show_frame(ex.req.data)} before all-sent 1", exchange=ex)
        cycle.abandon_reported = True    # one observation: the abandoned fetch


def on_finish(ctx: RuleContext) -> None:
    """End of a complete trace: an unfinished fetch (SEQ-004) or 701 loop (SEQ-011)."""
    vision = ctx.vision
    cycles = [(f"project {pid}", c) for pid, c in sorted(vision.projects.items())] + [("Mech-Viz", vision.viz)]
    for what, cycle in cycles:
        if cycle.fetch_open and not cycle.abandon_reported:
            ctx.judged("SEQ-004")
            ctx.report("SEQ-004", cycle.last_fetch, f"the fetch for {what} repeated until all-sent 1",
                       "the trace ended after a batch with all-sent 0", side="robot", index=None)
    if vision.calib_moving:
        ctx.report("SEQ-011", vision.calib_ref, "the 701 loop continued until calibState 1",
                   "the trace ended with the loop unfinished", side="robot", index=None)
