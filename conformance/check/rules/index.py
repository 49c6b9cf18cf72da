"""IDX rules: indexes, counts and batching (protocol.md §2-§4, rules.md IDX-001..011).

Request values the robot sends, reply counts and all-sent promises the vision system keeps
(judged against ``vision.state``'s tables), and the program's store indexes. The count rules
IDX-007/008/010 run before the codec so they take precedence over FRM-006 (precedence 3).
"""
from __future__ import annotations

from ...protocol import catalog as cat
from ...protocol import messages as m
from ...protocol.numbers import is_int_text, parse_int
from ...protocol.framing import show_frame
from ...trace.records import ProgramEventRecord
from ..context import Exchange, RuleContext
from ..findings import NON_STRICT
from ...protocol.library_calls import FETCH_FUNCTIONS, STORE_READERS, Call
from ..observed_vision import Cycle, VisionState, VizState, VmCheck
from ...vision.state import VisionEvent, VizEvent, fetch_event

_RANGE_RULES = ("project", "recipe")
PLAN = cat.PLAN_DATA_LEN


# ------------------------------------------------------------------------------- requests
def on_request(ctx: RuleContext, ex: Exchange) -> None:
    request, rec = ex.request, ex.req
    assert request is not None   # the engine runs the request rules on a parsed request
    if isinstance(request, (m.SetBranch, m.SetIndex)):
        ctx.judged("IDX-005")
        value = request.exit if isinstance(request, m.SetBranch) else request.index
        if value < 1:
            what = "exit" if isinstance(request, m.SetBranch) else "index"
            ctx.report("IDX-005", rec, f"{ex.cmd}'s {what} N >= 1 (it selects N-1)", show_frame(rec.data), exchange=ex)
    problem = _request_range(ctx.profile, request)
    if problem is not None or _judged_by_idx009(request):
        ctx.judged("IDX-009")
    if problem is not None:
        ctx.report("IDX-009", rec, problem, show_frame(rec.data), exchange=ex)


def _judged_by_idx009(request: m.Request) -> bool:
    return hasattr(request, "project") or isinstance(request, (m.StartViz, m.GetVizPath, m.GetVizPlanData))


def _request_range(profile: cat.Profile, r: m.Request) -> str | None:
    project = getattr(r, "project", None)
    if isinstance(project, int) and not 1 <= project <= 99:
        return "project ID 1-99"
    if isinstance(r, m.SwitchRecipe) and not 1 <= r.recipe <= 99:
        return "recipe ID 1-99"
    if isinstance(r, m.StartVision):
        if r.pose_type not in profile.vision_pose_types:
            return f"101 pose type in {sorted(profile.vision_pose_types)} (profile {profile.name})"
        if r.expected < 0:
            return "expectedCount >= 0"
    if isinstance(r, m.StartViz) and r.pose_type not in profile.viz_pose_types:
        return f"201 pose type in {sorted(profile.viz_pose_types)} (profile {profile.name})"
    if isinstance(r, (m.GetVisionPath, m.GetVisionPlanPath, m.GetVizPath)) and r.pose_type not in (1, 2):
        return "wpPoseType 1-2"
    if isinstance(r, m.GetVizPlanData) and r.format not in (1, 2, 3, 4):
        return "210 format 1-4"
    if isinstance(r, m.SetBoxSize) and min(r.length, r.width, r.height) <= 0:
        return "box dimensions > 0"
    return None


# ------------------------------------------------------------------- response shapes (pre-codec)
SHAPED_REPLIES = frozenset({106, 206, 110, 111, 210})   # the replies judged on their raw fields
def on_response_shape(ctx: RuleContext, ex: Exchange) -> None:
    """IDX-007 / IDX-008 / IDX-010 on the raw fields of a success response."""
    if ex.resp_cmd not in SHAPED_REPLIES:
        return
    spec = cat.COMMANDS.get(ex.resp_cmd)
    fields = [f.strip() for f in ex.resp_fields]
    # ex.status: the status field as an integer, None when it is none (read once, in Exchange.answer).
    if spec is None or len(fields) < 2 or ex.status not in spec.success:
        return
    rec = ex.resp
    assert rec is not None   # the response rules run once it arrived (Exchange.answer)
    if ex.resp_cmd in (106, 206):
        ctx.judged("IDX-007")
        entries = fields[2:]
        bad = _bad_do_entries(entries)
        if len(entries) != cat.DO_LIST_LEN or bad:
            why = f"{len(entries)} entries" if len(entries) != cat.DO_LIST_LEN else f"entries {bad[:5]}"
            ctx.report("IDX-007", rec, "exactly 64 DO entries, each -1 or 0-999", f"{why}: {show_frame(rec.data)}",
                       exchange=ex)
    elif ex.resp_cmd == 110 and len(fields) >= 11 and is_int_text(fields[3]):
        ctx.judged("IDX-010")
        n, follow = parse_int(fields[3]), len(fields) - 11
        if n != follow:
            ctx.report("IDX-010", rec, f"custom-data count N = the {follow} elements that follow",
                       f"N={n}: {show_frame(rec.data)}", exchange=ex)
    elif ex.resp_cmd in (111, 210) and len(fields) >= 13 and fields[3] == "1":
        # 111's Vision Move waypoint always carries plan data; 210's as the codec reads it.
        has_plan = ex.resp_cmd == 111 or cat.viz_reply_has_plan(ex.request, len(fields) - 13)
        _vision_move_tail(ctx, ex, fields[13:], has_plan)


def _bad_do_entries(entries: list[str]) -> list[str]:
    """IDX-007: each entry is -1 or 0-999; the integer entries that are not (an entry that is no
    integer is FRM-002's)."""
    return [e for e in entries if is_int_text(e) and not (parse_int(e) == -1 or 0 <= parse_int(e) <= 999)]


def _counts_what_follows(values: list[str], at: int) -> bool:
    """values[at] is an integer N, and exactly N values follow it (a custom-data count)."""
    return at < len(values) and is_int_text(values[at]) and parse_int(values[at]) == len(values) - at - 1


def _vision_move_tail(ctx: RuleContext, ex: Exchange, tail: list[str], has_plan: bool) -> None:
    rec = ex.resp
    assert rec is not None   # the response rules run once it arrived (Exchange.answer)
    if not has_plan:
        ctx.judged("IDX-010")
        if tail and not _counts_what_follows(tail, 0):
            ctx.report("IDX-010", rec, f"custom-data count N = the {len(tail) - 1} elements that follow",
                       show_frame(rec.data), exchange=ex)
        return
    ctx.judged("IDX-008")
    consistent = len(tail) == PLAN or _counts_what_follows(tail, PLAN)
    if consistent:
        ctx.judged("IDX-010")
        labels = [v for v in tail[:10] if not is_int_text(v)]
        if labels:
            ctx.report("IDX-008", rec, "plan data whose first 10 values (labels) are integers",
                       f"labels {labels}: {show_frame(rec.data)}", exchange=ex)
        return
    # Which plan length would make N consistent? That tells a short/long plan from a wrong N.
    k = next((k for k in range(len(tail)) if k != PLAN and _counts_what_follows(tail, k)), None)
    if k is not None or len(tail) < PLAN:
        values = k if k is not None else len(tail)
        ctx.report("IDX-008", rec, "exactly 21 plan values", f"{values} plan values: {show_frame(rec.data)}",
                   exchange=ex)
    else:
        ctx.judged("IDX-010")
        ctx.report("IDX-010", rec, f"custom-data count N = the {len(tail) - PLAN - 1} elements that follow",
                   f"N={tail[PLAN]}: {show_frame(rec.data)}", exchange=ex)


# ------------------------------------------------------------------------------ responses
def on_response(ctx: RuleContext, ex: Exchange) -> None:
    cmd, response, request = ex.cmd, ex.response, ex.request
    if cmd not in cat.FETCH_COMMANDS:
        return
    assert request is not None   # the engine runs this on an exchange whose request was parsed
    cycle = ctx.vision.cycle_of(request)
    if cycle is None:
        return
    rec = ex.resp
    assert rec is not None   # the response rules run once it arrived (Exchange.answer)
    _promise(ctx, ex, cycle)
    if isinstance(response, (m.VisionPoints, m.PathBatch)):
        n = m.items_in(response)
        ctx.judged("IDX-001")
        if not 0 < n <= ctx.max_per_reply:
            ctx.report("IDX-001", rec, f"0 < n <= {ctx.max_per_reply} (the batch limit)",
                       f"n={n}: {show_frame(rec.data)}", exchange=ex)
    if isinstance(response, (m.VisionPoints, m.CustomPoint)) and cycle.expected > 0:
        n = m.items_in(response)
        ctx.judged("IDX-002")
        if cycle.delivered <= cycle.expected < cycle.delivered + n:
            ctx.report("IDX-002", rec, f"at most {cycle.expected} points over the cycle (expectedCount)",
                       f"{cycle.delivered + n} points after {show_frame(rec.data)[:40]}...", exchange=ex)
    if isinstance(response, m.PathBatch):
        ctx.judged("IDX-004")
        position = response.vision_move_pos
        if position < 0:
            ctx.report("IDX-004", rec, "Vision Move position 0 or 1-based", f"{position}: {show_frame(rec.data)}",
                       exchange=ex)
        elif position > 0 and len(cycle.vm_checks) < cat.BATCH_FETCH_CAP:
            cycle.vm_checks.append(VmCheck(position, cycle.fetch_delivered, ex))


def _promise(ctx: RuleContext, ex: Exchange, cycle: Cycle) -> None:
    """IDX-003: all-sent 0 promises more; after all-sent 1 a repeat gets the no-result code."""
    if ex.cmd != cycle.family_cmd:
        return          # a mixed family is the robot's SEQ-003 / SEQ-008
    viz = ex.cmd in cat.VIZ_FETCHES
    events = VizEvent if viz else VisionEvent
    state = cycle.machine.state
    promised = state in ((VizState.FETCHING, VizState.INTERRUPTED, VizState.PATH_DONE) if viz else
                         (VisionState.FETCHING, VisionState.INTERRUPTED, VisionState.DELIVERED))
    if not promised:
        return
    assert ex.cmd is not None and ex.resp is not None   # a fetch (on_response's test), answered
    spec = cat.COMMANDS[ex.cmd]
    response = ex.response
    if isinstance(response, m.ErrorReply):
        if response.status not in spec.no_result:
            ctx.judged("IDX-003")
            return
        event = events.NO_RESULT
    else:
        assert isinstance(response, m.FETCH_RESULTS)   # a fetch's success reply (the codec's class for it)
        event = fetch_event(response.all_sent, events)
    ctx.judged("IDX-003")
    if not cycle.machine.allows(event):
        if event is events.NO_RESULT:
            expected = "a further batch (all-sent 0 promised more)"
        else:
            expected = f"the no-result code {'/'.join(map(str, spec.no_result))} (all-sent 1 was sent)"
        ctx.report("IDX-003", ex.resp, expected, show_frame(ex.resp.data), exchange=ex)


def after_response(ctx: RuleContext, ex: Exchange) -> None:
    """When a path fetch completed: judge its Vision Move positions (IDX-004)."""
    if ex.cmd not in cat.FETCH_COMMANDS:
        return
    assert ex.request is not None   # the engine runs this on an exchange whose request was parsed
    cycle = ctx.vision.cycle_of(ex.request)
    if cycle is None or cycle.fetch_open:
        return
    total = cycle.fetch_delivered
    first = next((c.position for c in cycle.vm_checks if c.before == 0), None)
    for check in cycle.vm_checks:
        limit = total - check.before
        if check.position <= limit:
            continue
        ref = check.ref
        assert ref.resp is not None   # the exchange of a judged reply
        expected = f"Vision Move position 0 or within 1..{limit} (the waypoints it counts over)"
        observed = f"{check.position}: {show_frame(ref.resp.data)}"
        if check.before > 0 and check.position == first and check.position <= total:
            # protocol.md §5: a later reply counts over the remaining waypoints (Mech-Mind's TCP page);
            # repeating the absolute position is the other reading seen (Mech-Mind's Dobot library
            # reads the last reply's field 5, right only if every reply repeats it).
            ctx.report("IDX-004", ref.resp, expected + ": a later reply counts over the waypoints that remain",
                       observed + " (the first reply's position in the whole path, repeated: the absolute "
                       "reading, not the documented remaining one)", verdict=NON_STRICT, index=ref.resp_index,
                       exchange=ref)
            continue
        ctx.report("IDX-004", ref.resp, expected, observed, index=ref.resp_index, exchange=ref)


# ------------------------------------------------------------------------- program events
def on_event(ctx: RuleContext, rec: ProgramEventRecord, call: Call | None) -> None:
    """``call``: the resolved mm_* call of a ``call`` event, else None."""
    if call is None:
        return
    if call.unknown_option or call.none_option:
        return
    if call.name in STORE_READERS:
        _store_read(ctx, rec, call)
    elif call.name in FETCH_FUNCTIONS:
        _fetch_call(ctx, rec, call)


def _store_read(ctx: RuleContext, rec: ProgramEventRecord, call: Call) -> None:
    """IDX-006: indexes within 1..pose_num, and index i yields the i-th point delivered."""
    prog = ctx.program
    if prog.store_failed:
        return                      # STS-008 (use after a failed fetch)
    ctx.judged("IDX-006")
    store = prog.store
    index = prog.stored_position(call.args[0] if call.args else None)
    if index is None:
        ctx.report("IDX-006", rec, f"an index within 1..{len(store)} (pose_num of the last fetch)",
                   f"{rec.name}({', '.join(map(repr, rec.args))})", side="robot")
        return
    pose = store[index - 1]
    got = call.result[0] if call.result else None
    if not isinstance(got, list) or len(got) != 6 or any(
            not isinstance(v, (int, float)) or abs(float(v) - p) > 1e-6 for v, p in zip(got, pose)):
        ctx.report("IDX-006", rec, f"point {index} as delivered: {list(pose)}",
                   f"{rec.name}({index}) returned {got!r}", side="robot")


def _fetch_call(ctx: RuleContext, rec: ProgramEventRecord, call: Call) -> None:
    """IDX-011: fetch until all-sent 1 or an error; return the count delivered, or 0 after an error."""
    prog = ctx.program
    if call.error is not None or prog.fetch_error:
        expected = 0
    elif prog.fetch_last_all_sent == 1:
        expected = len(prog.fetch_points)
    elif prog.fetch_last_all_sent == 0:
        ctx.judged("IDX-011")
        ctx.report("IDX-011", rec, "the fetch repeated until all-sent 1 or an error",
                   f"{rec.name} returned after a batch with all-sent 0", side="robot")
        return
    else:
        return                      # no fetch reply since the last call: nothing to compare
    ctx.judged("IDX-011")
    got = call.result[0] if call.result else None
    if got != expected:
        ctx.report("IDX-011", rec, f"{rec.name} returns {expected}", f"returned {call.result!r}", side="robot")
