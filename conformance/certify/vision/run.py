"""Vision-side certification: arcsmm plays the robot against ``--target H:P`` set up with the fixture.

Each case runs on fresh connections, feeds every request to a fresh reference model of the fixture
(so the expected answer is known), bounds every read by ``--timeout`` and every fetch by 50 / 1,000
replies, and ends as one report ``Run``. Judging lives in ``certify.vision.judge``; this module only drives.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable

from ...protocol import catalog as cat
from ...protocol import codec
from ...protocol import messages as m
from ..catalog import Case, VisionStep
from .judge import CaseExchange, CaseJudge, merge, readable
from ..cases import Progress, case_run, run_catalogue
from ...net.client import TargetUnreachable
from .wire import CaseConnection, Reply, WireLog
from ...protocol.codec import Framer, Oversized
from ...check.findings import ERROR, Finding, harness_error
from ...report.formats import Run
from ...vision.scene import Scene
from ...scene_files import load_scene
from ...protocol.clock import WallClock
from ...vision.system import VisionSystem
from ...net.server import format_address
from ...check.engine import Checker
from ...trace.records import FrameRecord

DEFAULT_TIMEOUT_S = 10.0
QUIET_MAX_S = 0.3            # a "no unsolicited message" listen never exceeds this
# [decision] When the first SILENT_CASES cases run got nothing back at all (no byte, no close: every
# request unanswered at its timeout), the run ends (exit 2) instead of waiting out every case's
# timeout: 3 x 10 s by default, where 137 timeouts were 23 minutes. docs/certification.md.
SILENT_CASES = 3


class TargetSilent(Exception):
    """The target accepts connections but answered nothing in the first ``SILENT_CASES`` cases."""

    def __init__(self, target: "VisionTarget", requests: int, cases: int) -> None:
        super().__init__(f"target {format_address(target.host, target.port)} accepts connections but answers "
                         f"nothing after {requests} requests (no byte within {target.timeout:g} s to any "
                         f"request of the first {cases} cases); is it the vision system's Standard "
                         "Interface port?")
        self.requests = requests


@dataclass(frozen=True)
class VisionTarget:
    host: str
    port: int
    timeout: float = DEFAULT_TIMEOUT_S


def probe(target: VisionTarget) -> None:
    """Raise TargetUnreachable when nothing accepts a connection at the target."""
    conn = CaseConnection(target.host, target.port, 0, WireLog(), min(target.timeout, 5.0))
    conn.close()


def run_cases(cases: Iterable[Case], target: VisionTarget, profile: str, without: Iterable[str] = (),
              progress: Progress | None = None) -> list[Run]:
    """Every case's run. Raises :class:`TargetSilent` once the first ``SILENT_CASES`` cases run were
    all met with silence (after their progress lines)."""
    scene = load_scene("certification")
    prof = cat.get_profile(profile)
    silence = _Silence()

    def one(case: Case) -> Run:
        run, unanswered = _run_case(case, target, prof, scene)
        silence.note(unanswered)
        return run

    def reported(number: int, total: int, case: Case, run: Run) -> None:
        if progress is not None:
            progress(number, total, case, run)
        if silence.ended:
            raise TargetSilent(target, silence.requests, silence.cases)

    return run_catalogue(cases, one, without, reported)


@dataclass
class _Silence:
    """Whether every case run so far was met with silence, counted from the first one run."""
    cases: int = 0
    requests: int = 0
    heard: bool = False

    def note(self, unanswered: int | None) -> None:
        """``unanswered``: the case's requests when it got nothing back at all, else None."""
        if self.heard:
            return
        if unanswered is None:
            self.heard = True      # the target said something: silence later is a case's FRM-003
            return
        self.cases += 1
        self.requests += unanswered

    @property
    def ended(self) -> bool:
        return not self.heard and self.cases >= SILENT_CASES


def run_case(case: Case, target: VisionTarget, profile: cat.Profile, scene: Scene) -> Run:
    return _run_case(case, target, profile, scene)[0]


def _run_case(case: Case, target: VisionTarget, profile: cat.Profile, scene: Scene) -> tuple[Run, int | None]:
    """The case's run, and how many requests it sent when the target sent nothing back at all
    (no byte, no close on any of its connections; None otherwise)."""
    log = WireLog()
    unanswered: int | None = None
    try:
        driver = _CaseDriver(case, target, profile, scene, log)
        driver.run()
        findings = merge(driver.judge.findings, checker_findings(log, profile, driver.checker_skip, case.id))
        if driver.silent_reads and not driver.heard:
            unanswered = driver.silent_reads
    except TargetUnreachable as exc:
        # The target accepted the probe but not this case's connection: it stopped answering.
        findings = [Finding("FRM-003", "FAIL", "MUST", "vision", case=case.id,
                            expected="a connection for the case", observed=str(exc))]
    except Exception as exc:  # noqa: BLE001 - a harness bug is this case's ERROR, not a crash of the run
        findings = [harness_error(exc, "the harness to run the case", case.id)]
    return case_run(case, findings, [e.to_dict() for e in log.entries]), unanswered


@dataclass
class _CaseDriver:
    case: Case
    target: VisionTarget
    profile: cat.Profile
    scene: Scene
    log: WireLog
    checker_skip: set[int] = field(default_factory=set)

    def __post_init__(self) -> None:
        self.model = VisionSystem(self.scene, self.profile, clock=WallClock())
        self.judge = CaseJudge(self.case.id, self.profile, self.log, self.scene.max_per_reply)
        self.conn: CaseConnection | None = None
        self.conn_number = 0
        self.framer = Framer()
        self.fetches = 0
        self.silent_reads = 0      # reads that timed out with nothing at all
        self.heard = False         # any byte or close from the target

    def run(self) -> None:
        try:
            for step in self.case.steps:
                if not self._step(step):
                    break
        finally:
            if self.conn is not None:
                self.conn.close()

    def _connect(self) -> CaseConnection:
        if self.conn is not None:
            self.conn.close()
        self.conn_number += 1
        self.conn = CaseConnection(self.target.host, self.target.port, self.conn_number, self.log,
                                   min(self.target.timeout, 5.0))
        self.framer = Framer()     # a connection owns only its framing buffer
        return self.conn

    def _step(self, step: VisionStep) -> bool:
        conn = self.conn
        if conn is None or step.new_conn or conn.closed_by_peer:
            conn = self._connect()
        if step.kind == "fetch":
            ok = self._fetch(conn, step)
        else:
            ok = self._send(conn, step, step.data, None)
        if ok and step.quiet > 0:
            extra = conn.listen(min(step.quiet, QUIET_MAX_S, self.target.timeout))
            if extra:
                self.heard = True
                self.judge.unsolicited(len(self.log.entries) - 1, extra)
                return False
        return ok

    def _fetch(self, conn: CaseConnection, step: VisionStep) -> bool:
        cmd = codec.split_fields(step.data, tolerant=False)[0]   # our fixture's own request
        spec = cat.COMMANDS.get(int(cmd)) if cmd.isdigit() else None
        cap = cat.SINGLE_FETCH_CAP if spec is not None and spec.per_reply == "single" else cat.BATCH_FETCH_CAP
        self.fetches += 1
        for _ in range(cap):
            replies = self._send_and_collect(conn, step, step.data, self.fetches)
            if replies is None:
                return False
            if not _promises_more(replies[-1], self.profile):
                return True
        return True   # bounded: a target that never says all-sent 1 was judged reply by reply

    def _send(self, conn: CaseConnection, step: VisionStep, data: bytes, fetch_id: int | None) -> bool:
        return self._send_and_collect(conn, step, data, fetch_id) is not None

    def _send_and_collect(self, conn: CaseConnection, step: VisionStep, data: bytes,
                          fetch_id: int | None) -> list[Reply] | None:
        """Send, let the reference model answer each frame, read as many replies. None: stop the case."""
        pieces = self.framer.feed(data)
        frames = [p for p in pieces if isinstance(p, bytes)]
        oversized = next((p for p in pieces if isinstance(p, Oversized)), None)
        start = len(self.log.entries)
        log_frames = frames + ([data[sum(len(f) for f in frames):]] if oversized is not None else [])
        if not log_frames:
            log_frames = [data]
        if not conn.send(data, log_frames):
            self.heard = True
            self.judge.report("FRM-003", start, "the connection open for the request", "send failed: closed by the peer")
            return None
        expected: list[tuple[bytes, bytes, int]] = []
        for offset, frame in enumerate(frames):
            expected.append((frame, self.model.handle_frame(frame), start + offset))
        if oversized is not None:
            index = start + len(frames)
            self.checker_skip.add(index)
            expected.append((log_frames[-1], oversized.reply(), index))
        replies: list[Reply] = []
        for request, answer, index in expected:
            reply = conn.read_frame(self.target.timeout)
            if reply.kind == "silent":
                self.silent_reads += 1
            else:
                self.heard = True
            if oversized is not None and request is log_frames[-1] and reply.index is not None:
                self.checker_skip.add(reply.index)
            ex = CaseExchange(step.kind, request, index, answer, reply, step.status, conn.conn, fetch_id,
                          _model_total(self.model, request, self.profile))
            self.judge.start_sent(request, reply)
            if not self.judge.exchange(ex):
                return None
            if reply.kind == "partial":
                # A reply that did not end in time (or passed MAX_REPLY_BYTES) ends the case: its
                # findings stand, and a target that sends a byte a second costs one timeout a case.
                return None
            replies.append(reply)
        return replies


# Any fetch success code: a batch answered with another fetch's success code still promises more.
FETCH_SUCCESS_TEXT = frozenset(str(code) for cmd in cat.FETCH_COMMANDS for code in cat.COMMANDS[cmd].success)


def _promises_more(reply: Reply, profile: cat.Profile) -> bool:
    """A success fetch reply with all-sent 0: the robot repeats the request."""
    text = readable(reply.data)     # any bytes the target sent: judged elsewhere, never a crash here
    try:
        parsed = codec.parse_response(text, profile, tolerant=True)
    except codec.FrameError:
        fields = codec.split_fields(text, tolerant=True)
        # An ill-shaped batch still carries its flag in field 3 (judged elsewhere).
        return len(fields) > 2 and fields[2].strip() == "0" and fields[1].strip() in FETCH_SUCCESS_TEXT
    return getattr(parsed, "all_sent", 1) == 0 and not isinstance(parsed, m.ErrorReply)


def _model_total(model: VisionSystem, request: bytes, profile: cat.Profile) -> int | None:
    """Items in the model's current cycle of the request's fetch source (for IDX-004's bound)."""
    fields = codec.split_fields(request, tolerant=True)
    if not fields or not fields[0].strip().isdigit():
        return None
    cmd = int(fields[0])
    if cmd in cat.VIZ_FETCHES:
        source = model.state_snapshot()["viz"]    # a copy of the whole state: only for fetches
    elif cmd in cat.VISION_FETCHES and len(fields) > 1 and fields[1].strip().isdigit():
        source = model.state_snapshot()["projects"].get(int(fields[1]))
    else:
        return None
    return None if source is None else source["delivered"] + source["remaining"]


# --------------------------------------------------------------------------------- checker
def checker_findings(log: WireLog, profile: cat.Profile, skip: set[int], case_id: str) -> list[Finding]:
    """The streaming checker's vision-side findings over the case's wire (generic rules)."""
    checker = Checker(profile)
    out: list[Finding] = []
    for index, entry in enumerate(log.entries):
        if index in skip:
            continue
        out.extend(checker.feed(FrameRecord.of(entry.conn, entry.dir, index, entry.log_time, entry.data,
                                               entry.partial)))
    out.extend(checker.finish(complete=False))
    return [_with_case(f, case_id) for f in out if f.side == "vision" and f.verdict != ERROR]


def _with_case(f: Finding, case_id: str) -> Finding:
    return Finding(f.rule, f.verdict, f.level, f.side, f.conn, f.channel, f.sequence, f.log_time, case_id,
                   f.expected, f.observed)


__all__ = ["VisionTarget", "DEFAULT_TIMEOUT_S", "SILENT_CASES", "probe", "run_cases", "run_case",
           "TargetSilent", "TargetUnreachable"]
