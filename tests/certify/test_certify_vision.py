"""certify --target: the simulated server passes every case; deliberately broken servers are caught
with the right rule ID. Broken servers wrap VisionSystem.handle_frame with a byte-level mutator."""
from __future__ import annotations

import random
import socket
import threading
import time
from typing import Callable

import pytest

from arcsmm.conformance.certify import catalog as cc
from arcsmm.conformance.certify.vision.run import VisionTarget, run_cases
from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.net.server import ServerThread
from arcsmm.conformance.vision.system import VisionSystem
from arcsmm.conformance.protocol.clock import WallClock

SHORT_TIMEOUT = 0.4
Mutator = Callable[[bytes, bytes], bytes]      # (request, reference reply) -> reply sent


class MutatedVision:
    """The reference vision system with a byte-level mutator on its replies (and requests)."""

    def __init__(self, profile: str, reply: Mutator | None = None,
                 request: Callable[[bytes], bytes] | None = None) -> None:
        self.model = VisionSystem("certification", profile, clock=WallClock())
        self.reply = reply
        self.request = request

    def handle_frame(self, frame: bytes) -> bytes:
        seen = self.request(frame) if self.request else frame
        answer = self.model.handle_frame(seen)
        return self.reply(frame, answer) if self.reply else answer


def certify(handler, profile: str = "2.2", cases: list[str] | None = None, timeout: float = SHORT_TIMEOUT):
    with ServerThread(handler, "127.0.0.1", 0) as server:
        assert server.address is not None   # the with block started it: it listens
        host, port = server.address
        selected = cc.select(cc.cases("vision", profile), cases)
        return run_cases(selected, VisionTarget(host, port, timeout), profile)


def failing_rules(runs) -> set[str]:
    return {f.rule for r in runs for f in r.findings if f.verdict == "FAIL"}


@pytest.mark.parametrize("profile", ["1.8", "2.1", "2.2"])
def test_simulated_server_passes_every_vision_case(profile, capsys):
    started = time.monotonic()
    runs = certify(VisionSystem("certification", profile, clock=WallClock()), profile, timeout=2.0)
    elapsed = time.monotonic() - started
    with capsys.disabled():
        print(f"\n[certify --target, profile {profile}: {len(runs)} cases in {elapsed:.2f} s]")
    not_passing = {r.name: [(f.rule, f.observed) for f in r.findings] for r in runs if r.verdict != "PASS"}
    assert not_passing == {}
    assert len(runs) > 120
    assert elapsed < 10.0


def test_every_case_declares_statuses_the_reference_model_gives():
    """The catalogue's declared statuses and the fixture's model agree (a catalogue self-check)."""
    from arcsmm.conformance.protocol.codec import Framer
    scene = load_scene("certification")    # parsed and validated once: the model never changes it
    for profile in ("1.8", "2.2"):
        for case in cc.cases("vision", profile):
            model = VisionSystem(scene, profile, clock=WallClock())   # a fresh fixture per case, as certify runs it
            framer = Framer()
            for step in case.steps:
                if step.new_conn:
                    framer = Framer()
                for _ in range(1000 if step.kind == "fetch" else 1):
                    for frame in framer.feed(step.data):
                        answer = frame.reply() if not isinstance(frame, bytes) else model.handle_frame(frame)
                        fields = answer.decode().rstrip("\r").split(",")
                        status = None if fields[0] == "601" else int(fields[1])
                        assert step.status is None or status in step.status, (case.id, frame, answer)
                    if step.kind == "fetch" and fields[2] == "1":
                        break


def _replace_status(cmd: bytes, old: bytes, new: bytes) -> Mutator:
    def mutate(request: bytes, reply: bytes) -> bytes:
        if reply.startswith(cmd + b"," + old):
            return reply.replace(cmd + b"," + old, cmd + b"," + new, 1)
        return reply
    return mutate


def _fields(reply: bytes) -> list[bytes]:
    return reply.rstrip(b"\r").split(b",")


def _join(fields: list[bytes]) -> bytes:
    return b",".join(fields) + b"\r"


def _batch_over_limit(request: bytes, reply: bytes) -> bytes:
    f = _fields(reply)
    if f[:2] == [b"102", b"1100"] and f[3] == b"20":
        f[3] = b"21"
        return _join(f + f[-8:])          # one more point (a copy of the last)
    return reply


def _first_batch_says_all_sent(request: bytes, reply: bytes) -> bytes:
    f = _fields(reply)
    if f[:2] == [b"102", b"1100"]:
        f[2] = b"1"
    return _join(f) if f[0] == b"102" else reply


def _wrong_echo(request: bytes, reply: bytes) -> bytes:
    return reply.replace(b"103,", b"104,", 1) if reply.startswith(b"103,") else reply


def _ignore_expected_count(request: bytes) -> bytes:
    f = request.rstrip(b"\r").split(b",")
    if f[0] == b"101" and len(f) > 2:
        f[2] = b"0"
        return b",".join(f) + b"\r"
    return request


def _do_list_of_63(request: bytes, reply: bytes) -> bytes:
    f = _fields(reply)
    return _join(f[:-1]) if f[:2] == [b"106", b"1106"] else reply


def _vision_move_out_of_range(request: bytes, reply: bytes) -> bytes:
    f = _fields(reply)
    if f[:2] == [b"105", b"1103"]:
        f[4] = b"9"
    return _join(f) if f[0] == b"105" else reply


def _plan_data_of_20(request: bytes, reply: bytes) -> bytes:
    f = _fields(reply)
    if f[:2] == [b"111", b"1103"] and f[3] == b"1":
        del f[13]                          # drop the first plan value
        return _join(f)
    return reply


def _calibration_ends_at_zeros(request: bytes, reply: bytes) -> bytes:
    f = _fields(reply)
    if f[:3] == [b"701", b"7101", b"1"]:
        return _join(f[:3] + [b"0.0"] * 12)   # the old reference: drives the robot to the origin
    return reply


def test_finishing_pose_is_compared_as_a_rotation_not_triple_by_triple():
    def minus_180(request: bytes, reply: bytes) -> bytes:
        f = _fields(reply)
        if f[:3] == [b"701", b"7101", b"1"] and f[6] == b"180.0":
            f[6] = b"-180.0"                  # a = 180 written as -180: the same orientation
        return _join(f)
    runs = certify(MutatedVision("2.2", reply=minus_180), "2.2", ["vision/701/loop-last-pose"])
    assert [r.verdict for r in runs] == ["PASS"], [(f.rule, f.observed) for r in runs for f in r.findings]


BROKEN = [
    pytest.param(dict(reply=_replace_status(b"101", b"1102", b"1103")), ["vision/101/start"], "STS-001",
                 id="wrong-success-code"),
    pytest.param(dict(reply=_batch_over_limit), ["vision/102/batches"], "IDX-001", id="batch-over-limit"),
    pytest.param(dict(reply=_first_batch_says_all_sent), ["vision/102/batches"], "IDX-003", id="wrong-all-sent-flag"),
    pytest.param(dict(reply=lambda q, r: r.rstrip(b"\r") if r.startswith(b"901,") else r),
                 ["vision/901/status"], "FRM-001", id="missing-terminator"),
    pytest.param(dict(reply=_wrong_echo), ["vision/103/switch-recipe"], "FRM-004", id="wrong-echo"),
    pytest.param(dict(request=_ignore_expected_count), ["vision/102/expected-count-10"], "IDX-002",
                 id="ignored-expected-count"),
    pytest.param(dict(reply=_do_list_of_63), ["vision/106/do-list"], "IDX-007", id="do-list-of-63"),
    pytest.param(dict(reply=_vision_move_out_of_range), ["vision/105/path-joints"], "IDX-004",
                 id="vision-move-out-of-range"),
    pytest.param(dict(reply=_replace_status(b"101", b"1011", b"1012")), ["vision/errors/unknown-project"], "STS-004",
                 id="wrong-error-for-unknown-project"),
    pytest.param(dict(reply=_plan_data_of_20), ["vision/111/plan-joints"], "IDX-008", id="plan-data-of-20"),
    pytest.param(dict(reply=lambda q, r: b""), ["vision/901/status"], "FRM-003", id="never-answers"),
    pytest.param(dict(reply=lambda q, r: r.replace(b"2109,50", b"2109,60")), ["vision/207/read-property"], "VAL-005",
                 id="wrong-property-value"),
    pytest.param(dict(reply=_calibration_ends_at_zeros), ["vision/701/loop-last-pose"], "VAL-005",
                 id="calibration-ends-at-zeros"),
    pytest.param(dict(reply=lambda q, r: r + b"901,9100,1,1,1\r" if r.startswith(b"901,") else r),
                 ["vision/framing/no-unsolicited"], "FRM-003", id="unsolicited-extra-reply"),
    pytest.param(dict(reply=lambda q, r: r.replace(b",", b",\xe9", 1) if r.startswith(b"901,") else r),
                 ["vision/901/status"], "FRM-002", id="non-ascii-status"),
    pytest.param(dict(reply=lambda q, r: r.replace(b".0,", b".\xb0,", 1) if r.startswith(b"102,1100") else r),
                 ["vision/102/batches"], "FRM-002", id="non-ascii-in-a-batch"),
    pytest.param(dict(reply=lambda q, r: b"\xff\xfe\x80 garbage\r"), ["vision/101/start"], "FRM-002",
                 id="non-ascii-garbage"),
    pytest.param(dict(reply=lambda q, r: b"garbage,1102\r"), ["vision/101/start"], "FRM-002",
                 id="no-integer-echo"),
]


@pytest.mark.parametrize("broken, cases, rule", BROKEN)
def test_broken_server_is_caught_with_the_right_rule(broken, cases, rule):
    started = time.monotonic()
    runs = certify(MutatedVision("2.2", **broken), "2.2", cases)
    assert runs and all(r.verdict == "FAIL" for r in runs)
    assert rule in failing_rules(runs), [(f.rule, f.observed) for r in runs for f in r.findings]
    assert time.monotonic() - started < 5.0       # a broken server never hangs the run


def test_each_defect_is_reported_once_under_its_most_specific_rule():
    runs = certify(MutatedVision("2.2", reply=_first_batch_says_all_sent), "2.2", ["vision/102/batches"])
    (run,) = runs
    assert [f.rule for f in run.findings] == ["IDX-003"]
    assert run.rule_results["IDX-003"] == "FAIL" and run.rule_results["IDX-001"] == "PASS"


def test_without_feature_makes_its_cases_inapplicable():
    with ServerThread(VisionSystem("certification", "2.2", clock=WallClock()), "127.0.0.1", 0) as server:
        host, port = server.address
        runs = run_cases(cc.select(cc.cases("vision", "2.2"), ["vision/701", "vision/901"]),
                         VisionTarget(host, port, 1.0), "2.2", without=["701"])
    verdicts = {r.name: r.verdict for r in runs}
    assert verdicts["vision/701/loop-last-pose"] == "INAPPLICABLE"
    assert verdicts["vision/901/status"] == "PASS"


def test_our_deliberately_bad_requests_never_count_against_the_target():
    runs = certify(VisionSystem("certification", "2.2", clock=WallClock()), "2.2", ["vision/errors", "vision/101/fields"])
    assert runs and all(r.verdict == "PASS" for r in runs)
    assert all(f.side == "vision" for r in runs for f in r.findings)


# --------------------------------------------------------------- garbled and silent targets
def _garble(seed: int) -> Mutator:
    """Now and then (seeded) a reply damaged the way a broken target damages it: a stray or replaced
    byte (often not ASCII), random bytes, shuffled fields, a field replaced by junk."""
    rng = random.Random(seed)
    junk = [b"", b"-", b"1e5", b"nan", b"\xc3\xa9", b"99999999999999999999", b"1.5", b" 1 ", b"\x80"]

    def mutate(request: bytes, reply: bytes) -> bytes:
        if not reply or rng.random() < 0.5:
            return reply
        data, kind = bytearray(reply), rng.randrange(6)
        if kind == 0:
            data.insert(rng.randrange(len(data)), rng.randrange(256))
        elif kind == 1:
            data[rng.randrange(len(data))] = rng.randrange(256)
        elif kind == 2:
            return bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40))) + b"\r"
        elif kind == 3:
            at = rng.randrange(len(data))
            data[at:at] = bytes(rng.randrange(0x80, 256) for _ in range(3))
        else:
            fields = _fields(reply)
            if kind == 4:
                rng.shuffle(fields)
            else:
                fields[rng.randrange(len(fields))] = rng.choice(junk)
            return _join(fields)
        return bytes(data)
    return mutate


@pytest.mark.parametrize("seed", [1, 2])
def test_garbled_replies_are_findings_of_the_target_never_a_harness_error(seed):
    runs = certify(MutatedVision("2.2", reply=_garble(seed)), "2.2", timeout=0.2)
    assert len(runs) > 120
    errors = [(r.name, f.observed) for r in runs for f in r.findings if f.verdict == "ERROR"]
    assert errors == []
    non_ascii = [r for r in runs if any(e["dir"] == "response" and not e["text"].isascii() for e in r.wire)]
    assert non_ascii and all(r.verdict == "FAIL" for r in non_ascii)
    assert all("FRM-002" in failing_rules([r]) or failing_rules([r]) & {"FRM-001", "FRM-004", "FRM-003"}
               for r in non_ascii)


class SilentTarget:
    """A TCP server on 127.0.0.1 that accepts every connection and never sends a byte (the kernel
    buffers the few bytes a case sends). Bounded: the accept loop polls a stop flag."""

    def __init__(self) -> None:
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.address = self.sock.getsockname()[:2]
        self._stop = threading.Event()
        self._conns: list[socket.socket] = []
        self._thread = threading.Thread(target=self._serve, daemon=True)

    def __enter__(self) -> "SilentTarget":
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(5)
        for conn in self._conns:
            conn.close()
        self.sock.close()

    def _serve(self) -> None:
        while not self._stop.is_set():
            try:
                conn, _ = self.sock.accept()
            except socket.timeout:
                continue
            except OSError:
                return
            self._conns.append(conn)


def test_a_target_that_answers_nothing_ends_the_run_after_the_first_cases():
    from arcsmm.conformance.certify.vision.run import DEFAULT_TIMEOUT_S, SILENT_CASES, TargetSilent

    seen = []
    started = time.monotonic()
    with SilentTarget() as target, pytest.raises(TargetSilent) as raised:
        host, port = target.address
        run_cases(cc.cases("vision", "2.2"), VisionTarget(host, port, 0.2), "2.2",
                  progress=lambda number, total, case, run: seen.append(run))
    elapsed = time.monotonic() - started
    assert SILENT_CASES == 3 and raised.value.requests == 3
    assert f"127.0.0.1:{port} accepts connections but answers nothing after 3 requests" in str(raised.value)
    # the cases it ran are reported (progress) as what they were: FRM-003, the target's failure
    assert [(r.verdict, failing_rules([r])) for r in seen] == [("FAIL", {"FRM-003"})] * SILENT_CASES
    assert elapsed < 3.0, elapsed                          # 3 timeouts of 0.2 s, not 137
    assert SILENT_CASES * DEFAULT_TIMEOUT_S + 10 < 60      # by default: within a minute


def test_a_target_that_falls_silent_after_answering_fails_case_by_case():
    from arcsmm.conformance.certify.vision.run import SILENT_CASES

    answered = []

    def first_frame_only(request: bytes, reply: bytes) -> bytes:
        answered.append(request)
        return reply if len(answered) == 1 else b""
    selected = cc.cases("vision", "2.2")[:SILENT_CASES + 2]
    with ServerThread(MutatedVision("2.2", reply=first_frame_only), "127.0.0.1", 0) as server:
        host, port = server.address
        runs = run_cases(selected, VisionTarget(host, port, 0.2), "2.2")
    assert len(runs) == len(selected)                      # no early end: it did answer
    assert all(failing_rules([r]) == {"FRM-003"} for r in runs[1:])
