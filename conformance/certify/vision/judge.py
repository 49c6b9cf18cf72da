"""Judges one vision-side certification case: the target's replies against the fixture's reference model.

It compares exactly what the certification fixture prescribes (statuses, counts, flags, labels, Vision
Move positions, DO lists, plan/custom counts, values, states — never pose values, which are only
checked finite, except 701's finishing pose: the robot's own, compared within 1e-4 and as a rotation), attributes each defect to the most specific rule, and merges the streaming
checker's generic vision-side findings without repeating an observation. It sends nothing.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterable

from ...protocol import catalog as cat
from ...protocol import codec
from ...protocol import messages as m
from ...protocol import status as st
from ...protocol.framing import show_frame
from .wire import Reply, WireLog
from ...check.findings import FAIL, NON_STRICT, Finding
from ...protocol.numbers import first_int, is_int_text, parse_int
from ...protocol.poses import rotation_angle_deg
from ...check.reference_replay import FLOAT_TOLERANCE
from ...check.rules.catalog import RULES
from ...trace.format import TOPIC_REQUEST, TOPIC_RESPONSE

# Precedence (rules.md "one observation, one finding"): on one frame, a finding of a lower tier
# hides the general ones of the tiers that come after it.
_FRAMING = frozenset({"FRM-001", "FRM-003", "FRM-004"})
_SPECIFIC = frozenset({"STS-001", "STS-002", "IDX-001", "IDX-002", "IDX-003", "IDX-004", "IDX-007", "IDX-008",
                       "IDX-010", "VAL-001", "FRM-002"})
_GENERAL = ("FRM-006", "STS-004", "VAL-005")


@dataclass
class CaseExchange:
    """One request frame of a case, the reference model's answer, and what the target did."""
    step_kind: str
    request: bytes
    request_index: int
    expected: bytes                      # the reference model's response frame
    reply: Reply
    acceptable: tuple[int | None, ...] | None
    conn: int
    fetch_id: int | None = None          # replies of one fetch step share an id
    model_total: int | None = None       # items of the model's current cycle for this fetch source


@dataclass
class _CycleCount:
    expected: int = 0                    # 101's expectedCount (0: all)
    delivered: int = 0
    reported: bool = False


@dataclass
class CaseJudge:
    """Findings of one case, in wire order. ``limit`` is the batch limit of the fixture (20)."""
    case_id: str
    profile: cat.Profile
    log: WireLog
    limit: int = cat.DEFAULT_MAX_PER_REPLY
    findings: list[Finding] = field(default_factory=list)
    _cycles: dict[Any, _CycleCount] = field(default_factory=dict)
    _fetch_broken: set[int] = field(default_factory=set)
    _fetch_delivered: dict[int, int] = field(default_factory=dict)

    # ---------------------------------------------------------------------------- reporting
    def report(self, rule: str, index: int | None, expected: str, observed: str, conn: int | None = None) -> None:
        spec = RULES[rule]
        entry = self.log.entries[index] if index is not None else None
        verdict = FAIL if spec.level == "MUST" else NON_STRICT
        self.findings.append(Finding(
            rule=rule, verdict=verdict, level=spec.level, side="vision",
            conn=entry.conn if entry else conn,
            channel=(TOPIC_REQUEST if entry.dir == "request" else TOPIC_RESPONSE) if entry else None,
            sequence=index, log_time=entry.log_time if entry else None, case=self.case_id,
            expected=expected, observed=observed))

    # ------------------------------------------------------------------------------ judging
    def unsolicited(self, index: int, data: bytes) -> None:
        self.report("FRM-003", index, "no message without a request", f"unsolicited {show_frame(data)}")

    def exchange(self, ex: CaseExchange) -> bool:
        """Judge one reply; False when the conversation cannot go on (framing is broken)."""
        reply, req_text = ex.reply, show_frame(ex.request)
        if reply.kind in ("silent", "closed"):
            why = "no reply before the timeout" if reply.kind == "silent" else "the connection closed first"
            self.report("FRM-003", ex.request_index, f"one response to {req_text}", why)
            return False
        if reply.kind == "partial":
            self.report("FRM-001", reply.index, "a message ending with \\r",
                        f"{show_frame(reply.data)} (no terminator)")
            return False
        data = reply.data
        body = data[:-1]
        if any(b < 0x20 or b == 0x7F for b in body):
            self.report("FRM-001", reply.index, "no control characters inside a message", show_frame(data))
        if not data.isascii():
            # The target's defect, never ours: reported, then read tolerantly (rules.md precedence 1).
            self.report("FRM-002", reply.index, "ASCII fields: comma-separated decimal numbers",
                        f"a byte that is not ASCII: {show_frame(data)}")
        fields = codec.split_fields(readable(data), tolerant=True)
        want = codec.split_fields(ex.expected, tolerant=True)
        request_cmd = first_int(codec.split_fields(ex.request, tolerant=True))
        echo = first_int(fields)
        if request_cmd is not None and echo is None:
            # Garbage where the echo belongs: field 0 is no integer (FRM-002, as the checker says it);
            # which request it answers cannot be told, so the conversation stops here.
            self.report("FRM-002", reply.index, f"field 0 an integer command code (echoing {first_int(want)})",
                        show_frame(data))
            return False
        if request_cmd is not None and echo != first_int(want):
            self.report("FRM-004", reply.index, f"a response echoing {first_int(want)}", show_frame(data))
            return False
        spec = cat.COMMANDS.get(echo) if echo is not None else None
        if spec is not None and not spec.status_field:
            self._content(ex, fields, want, None)
            return True
        status = first_int(fields[1:2])
        want_status = first_int(want[1:2])
        if status is None:
            self.report("FRM-002", reply.index, "an integer status field", show_frame(data))
            return True
        acceptable = ex.acceptable if ex.acceptable is not None else (want_status,)
        if status not in acceptable:
            self._wrong_status(ex, spec, status, want_status, acceptable, data)
            return True
        if spec is not None and status in spec.success:
            if status == want_status:
                self._content(ex, fields, want, status)
        elif len(fields) > 2:
            self.report("STS-003", reply.index, f"exactly {echo},{status}", show_frame(data))
        return True

    def _wrong_status(self, ex: CaseExchange, spec: cat.Command | None, status: int, want: int | None,
                      acceptable: tuple, data: bytes) -> None:
        index = ex.reply.index
        shown = " or ".join(str(s) for s in acceptable)
        if spec is not None and st.in_success_range(status) and status not in spec.success:
            self.report("STS-001", index, f"{spec.code}'s success code {spec.success_code(self.profile)}"
                        f" (fixture: {shown})", show_frame(data))
            return
        if spec is not None and spec.fetch and want is not None:
            no_result = set(spec.no_result)
            if (want in no_result and status in spec.success) or (want in spec.success and status in no_result):
                promise = ("the no-result code after the last batch" if want in no_result
                           else "a further batch (the last reply promised more)")
                self.report("IDX-003", index, f"{promise}: {shown}", show_frame(data))
                return
        if spec is not None and not st.in_success_range(status) and not st.is_defined_error(status, spec.system):
            self.report("STS-002", index, f"a defined error code of {spec.code}'s range (fixture: {shown})",
                        show_frame(data))
            return
        self.report("STS-004", index, f"status {shown} (the fixture's answer)", show_frame(data))

    # ------------------------------------------------------------------------------ content
    def _content(self, ex: CaseExchange, fields: list[str], want: list[str], status: int | None) -> None:
        data, index = ex.reply.data, ex.reply.index
        request = _parse_request(ex.request, self.profile)
        expected = codec.parse_response(ex.expected, self.profile, request)
        try:
            got = codec.parse_response(readable(data), self.profile, request, tolerant=True)
        except codec.FrameError as exc:
            self._shape(ex, fields, expected, str(exc))
            return
        if _bad_pose(got, request):
            self.report("VAL-001", index, "finite poses, joints and Euler angles within +-360 deg", show_frame(data))
        if isinstance(got, m.DoList) and not _valid_do_list(got.entries):
            self.report("IDX-007", index, "64 DO entries, each -1 or 0-999",
                        f"{len(got.entries)} entries: {show_frame(data)}")
            return
        if isinstance(got, m.PlanWaypoint) and got.plan is not None and not _labels_integers(fields):
            self.report("IDX-008", index, "plan data whose first 10 values (labels) are integers", show_frame(data))
            return
        if getattr(got, "plan", None) is not None and self._short_plan(ex, fields, expected):
            return   # a short plan shifts the custom count into the plan: IDX-008, not a content error
        if ex.fetch_id is not None and ex.fetch_id in self._fetch_broken:
            return   # one observation per fetch: its first divergence was reported
        if self._batching(ex, request, got, expected):
            if ex.fetch_id is not None:
                self._fetch_broken.add(ex.fetch_id)
            return
        want_view, got_view = prescribed(expected), prescribed(got)
        diffs = [k for k in want_view if want_view[k] != got_view.get(k)]
        if diffs:
            detail = "; ".join(f"{k}={got_view.get(k)!r} (fixture {want_view[k]!r})" for k in diffs)
            self.report("VAL-005", index, "the fixture's " + ", ".join(diffs), f"{detail}: {show_frame(data)}")
            if ex.fetch_id is not None:
                self._fetch_broken.add(ex.fetch_id)

    def _short_plan(self, ex: CaseExchange, fields: list[str], expected: m.Response) -> bool:
        """IDX-008 when a Vision Move reply the fixture gives plan data carries another number of
        plan values (located by the custom count the fixture prescribes); True when reported."""
        if not (isinstance(expected, m.PlanWaypoint) and expected.plan is not None):
            return False
        plan_len = _located_plan_length(fields, len(expected.custom))
        if plan_len is None or plan_len == cat.PLAN_DATA_LEN:
            return False
        self.report("IDX-008", ex.reply.index, f"{cat.PLAN_DATA_LEN} plan values",
                    f"{plan_len}: {show_frame(ex.reply.data)}")
        return True

    def _shape(self, ex: CaseExchange, fields: list[str], expected: m.Response, problem: str) -> None:
        index, data = ex.reply.index, ex.reply.data
        if self._short_plan(ex, fields, expected):
            return
        if "n_custom" in problem:
            self.report("IDX-010", index, "a custom-data count equal to the elements that follow",
                        f"{problem}: {show_frame(data)}")
            return
        if "not an integer" in problem or "decimal number" in problem:
            self.report("FRM-002", index, "decimal fields, integers without a decimal point",
                        f"{problem}: {show_frame(data)}")
            return
        self.report("FRM-006", index, "the field count of the success layout", f"{problem}: {show_frame(data)}")

    def _batching(self, ex: CaseExchange, request: m.Request | None, got: m.Response, expected: m.Response) -> bool:
        """IDX-001 / IDX-002 / IDX-003 / IDX-004 on a fetch reply; True when one was reported."""
        index, data = ex.reply.index, ex.reply.data
        items = m.items_in(got)
        if items is None:
            return False
        cmd = m.command_of(got)
        if cat.command(cmd).per_reply == "batch" and not 0 < items <= self.limit:
            self.report("IDX-001", index, f"0 < n <= {self.limit} per reply", f"n={items}: {show_frame(data)}")
            return True
        cycle = self._cycle_of(request)
        before = self._fetch_delivered.get(ex.fetch_id, 0) if ex.fetch_id is not None else 0
        if ex.fetch_id is not None:
            self._fetch_delivered[ex.fetch_id] = before + items
        if cycle is not None:
            cycle.delivered += items
            if cycle.expected > 0 and cycle.delivered > cycle.expected and not cycle.reported:
                cycle.reported = True
                self.report("IDX-002", index, f"at most expectedCount={cycle.expected} points over the cycle",
                            f"{cycle.delivered} delivered: {show_frame(data)}")
                return True
        if getattr(got, "all_sent", None) != getattr(expected, "all_sent", None):
            self.report("IDX-003", index, f"all-sent {getattr(expected, 'all_sent', None)} "
                        f"({m.items_in(expected)} items in this reply per the fixture)", show_frame(data))
            return True
        if isinstance(got, m.PathBatch) and ex.model_total is not None:
            over = ex.model_total - before
            if not 0 <= got.vision_move_pos <= max(over, 0):
                self.report("IDX-004", index, f"a Vision Move position 0..{over}",
                            f"{got.vision_move_pos}: {show_frame(data)}")
                return True
        return False

    def start_sent(self, request: bytes, reply: Reply) -> None:
        """Note a 101 the target accepted: a new cycle with its expectedCount."""
        req = _parse_request(request, self.profile)
        if isinstance(req, m.StartVision) and reply.kind == "frame" and b",1102" in reply.data:
            self._cycles[req.project] = _CycleCount(expected=req.expected)
        elif isinstance(req, m.StartViz) and reply.kind == "frame" and b",2103" in reply.data:
            self._cycles["viz"] = _CycleCount()

    def _cycle_of(self, request: m.Request | None) -> _CycleCount | None:
        if request is None:
            return None
        key = "viz" if m.command_of(request) in cat.VIZ_FETCHES else getattr(request, "project", None)
        return self._cycles.get(key)


# ------------------------------------------------------------------------- prescribed views
def prescribed(response: m.Response) -> dict[str, Any]:
    """What the certification fixture prescribes of a success response (never pose values)."""
    if isinstance(response, m.VisionPoints):
        return {"n": len(response.points), "all_sent": response.all_sent, "reserved": response.reserved,
                "labels": [p.label for p in response.points], "8th": [p.eighth for p in response.points]}
    if isinstance(response, m.PathBatch):
        return {"n": len(response.waypoints), "all_sent": response.all_sent,
                "vision_move_pos": response.vision_move_pos}
    if isinstance(response, m.CustomPoint):
        return {"all_sent": response.all_sent, "label": response.label, "custom count": len(response.custom)}
    if isinstance(response, m.PlanWaypoint):
        return {"all_sent": response.all_sent, "is_vision_move": response.is_vision_move,
                "plan count": 0 if response.plan is None else len(response.plan),
                "custom count": len(response.custom)}
    if isinstance(response, m.DoList):
        return {"entries": list(response.entries)}
    if isinstance(response, m.PropertyValue):
        return {"value": response.value}
    if isinstance(response, m.NotifyMessage):
        return {"message": response.message}
    if isinstance(response, m.CalibrationStep):
        view: dict[str, Any] = {"calib_state": response.calib_state}
        if response.calib_state == 1:
            view["final pose"] = _FinalPose(tuple(response.flange), tuple(response.joints))
        return view
    if isinstance(response, m.SystemStatus):
        return {"status": response.status, "flags": [response.vision_open, response.viz_open, response.cameras_ok]}
    return {}


@dataclass(frozen=True, eq=False)
class _FinalPose:
    """701's finishing pose (the robot's last reported one): equal within FLOAT_TOLERANCE, the
    orientation compared as a rotation (``-180`` and ``180`` are the same angle), never triple by triple."""
    flange: tuple[float, ...]
    joints: tuple[float, ...]

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, _FinalPose):
            return NotImplemented
        if len(self.flange) != len(other.flange) or len(self.joints) != len(other.joints):
            return False
        values = zip(self.flange[:3] + self.joints, other.flange[:3] + other.joints)
        if any(abs(a - b) > FLOAT_TOLERANCE for a, b in values):
            return False
        return rotation_angle_deg(self.flange[3:6], other.flange[3:6], "sxyz") <= FLOAT_TOLERANCE

    # Unhashable (equal within a tolerance): Python's way, which typeshed's object.__hash__ cannot express.
    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return repr([float(v) for v in self.flange + self.joints])


# ------------------------------------------------------------------------------- merging
def merge(own: list[Finding], checker: list[Finding]) -> list[Finding]:
    """Both sources' findings, one per observation: per frame, the same rule once, and a general
    rule only where nothing more specific was said about that frame."""
    by_frame: dict[Any, list[Finding]] = {}
    order: list[Any] = []
    for f in own + checker:
        key = f.sequence if f.sequence is not None else ("case", f.rule)
        if key not in by_frame:
            by_frame[key] = []
            order.append(key)
        if all(g.rule != f.rule for g in by_frame[key]):
            by_frame[key].append(f)
    out: list[Finding] = []
    for key in sorted(order, key=lambda k: (k if isinstance(k, int) else 1 << 30)):
        group = by_frame[key]
        rules = {f.rule for f in group}
        if rules & _FRAMING:
            group = [f for f in group if f.rule in _FRAMING]
        elif rules & _SPECIFIC:
            group = [f for f in group if f.rule not in _GENERAL]
        elif "FRM-006" in rules or "STS-003" in rules:
            group = [f for f in group if f.rule != "VAL-005"]
        out.extend(group)
    return out


# ------------------------------------------------------------------------------- helpers
def readable(data: bytes) -> str:
    """A reply as text for the tolerant reading: a byte that is not ASCII stays one character (its
    latin-1 one), so a field holding it is simply no number (FRM-002) and the codec never raises
    on the bytes themselves. What the target sent is the target's defect, never a harness error."""
    return data.decode("latin-1")


def _parse_request(data: bytes, profile: cat.Profile) -> m.Request | None:
    try:
        return codec.parse_request(data, profile, tolerant=True)
    except codec.FrameError:
        return None


def _poses(response: m.Response, request: m.Request | None) -> Iterable[tuple[bool, tuple[float, ...]]]:
    """(is_joints, pose) pairs; Euler angles are the last three of a Cartesian pose."""
    joints = m.waypoints_are_joints(request)
    if isinstance(response, m.VisionPoints):
        yield from ((False, p.pose) for p in response.points)
    elif isinstance(response, m.PathBatch):
        yield from ((joints, w.pose) for w in response.waypoints)
    elif isinstance(response, (m.CustomPoint,)):
        yield False, response.pose
    elif isinstance(response, m.PlanWaypoint):
        yield joints, response.pose
    elif isinstance(response, m.CalibrationStep):
        yield False, response.flange
        yield True, response.joints


def _bad_pose(response: m.Response, request: m.Request | None) -> bool:
    for joints, pose in _poses(response, request):
        if not all(math.isfinite(v) for v in pose):
            return True
        angles = pose if joints else pose[3:]
        if any(abs(v) > 360.0 for v in angles):
            return True
    return False


def _valid_do_list(entries: tuple[int, ...]) -> bool:
    return len(entries) == cat.DO_LIST_LEN and all(e == -1 or 0 <= e <= 999 for e in entries)


def _labels_integers(fields: list[str]) -> bool:
    # status, allSent, isVM, P6, moveType, toolId, speed = fields[1..12]; plan starts at 13.
    return all(is_int_text(f) for f in fields[13:13 + 10])


def _located_plan_length(fields: list[str], custom_count: int) -> int | None:
    """How many plan values a 111/210 Vision Move reply carries, found by locating the custom
    count field the fixture prescribes (N followed by N elements at the end)."""
    tail = fields[13:]
    at = len(tail) - custom_count - 1
    if at < 0 or not is_int_text(tail[at]) or parse_int(tail[at]) != custom_count:
        return None
    return at

