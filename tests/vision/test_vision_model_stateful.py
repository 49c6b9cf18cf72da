"""Random request sequences against the reference vision system (hypothesis state machine).

Invariants after every request: the response is one well-formed frame that parses back with
``codec.parse_response``, echoes the command, and carries a success or catalogued error code;
batch sizes stay within max_per_reply (one point for 110/111/210); the points a cycle delivers
never exceed expectedCount nor what the project produced; after all-sent 1 a repeat without a
new start gets no batch.
"""
from __future__ import annotations

from hypothesis import HealthCheck, settings
from hypothesis import strategies as hs
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule

from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.protocol import codec
from arcsmm.conformance.protocol import messages as m
from arcsmm.conformance.protocol import status as st
from arcsmm.conformance.protocol.clock import SimulatedClock
from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.vision.system import VisionSystem

CERT = load_scene("certification")
Z6 = ",".join(["0"] * 6)
Z12 = ",".join(["0"] * 12)
PRODUCED = {1: 45, 2: 0, 3: 5}
VIZ_PRODUCED = 25
# Weighted towards requests that succeed, so that cycles actually run to all-sent 1.
project = hs.sampled_from([1, 1, 1, 1, 2, 3, 3, 3, 4, 0])
expected_count = hs.sampled_from([0, 0, 0, 0, 1, 5, 20, 21, 30, 45, 60, -1])
vision_pose_type = hs.sampled_from([0, 0, 0, 1, 2, 3, 4])


class VisionSystemMachine(RuleBasedStateMachine):
    @initialize(profile=hs.sampled_from(sorted(cat.PROFILES)), limit=hs.integers(1, 30))
    def setup(self, profile: str, limit: int) -> None:
        self.clock = SimulatedClock()
        self.vs = VisionSystem(CERT, profile=profile, clock=self.clock, max_per_reply=limit)
        self.limit = limit
        self.delivered: dict[object, int] = {}      # source → points delivered in its cycle
        self.cap: dict[object, int] = {}            # source → most the cycle may deliver
        self.done: set[object] = set()              # sources whose cycle sent all-sent 1
        self.last_response: m.Response | None = None

    # ------------------------------------------------------------------ sending
    def send(self, text: str) -> m.Response:
        raw = self.vs.handle_frame(text.encode("ascii") + b"\r")
        assert raw.endswith(b"\r") and raw.count(b"\r") == 1, raw
        try:
            request = codec.parse_request(text, self.vs.profile)
        except codec.FrameError:
            request = None
        response = codec.parse_response(raw, self.vs.profile, request)
        first = text.split(",")[0].strip()
        echo = int(first) if first.lstrip("+-").isdigit() else 0
        assert m.command_of(response) == echo, (text, raw)
        if isinstance(response, m.ErrorReply):
            assert response.extra == ()
            assert response.status in st.STATUS_CODES and st.STATUS_CODES[response.status].on_wire
            assert not st.in_success_range(response.status), (text, raw)
        self.last_response = response
        return response

    def fetched(self, source: object, response: m.Response, count: int, all_sent: int, cmd: int) -> None:
        assert source not in self.done, f"{cmd} delivered a batch after all-sent 1"
        per = self.limit if cat.command(cmd).per_reply == "batch" else 1
        assert 0 < count <= per if cat.command(cmd).per_reply == "batch" else count == 1
        self.delivered[source] = self.delivered.get(source, 0) + count
        assert self.delivered[source] <= self.cap[source], (source, self.delivered[source], self.cap[source])
        if all_sent:
            assert self.delivered[source] == self.cap[source]
            self.done.add(source)

    # -------------------------------------------------------------------- rules
    @rule(p=project, expected=expected_count, pose_type=vision_pose_type)
    def start_vision(self, p: int, expected: int, pose_type: int) -> None:
        n = self.vs.profile.current_position_len if pose_type == 1 else 6
        r = self.send(f"101,{p},{expected},{pose_type}," + ",".join(["0"] * n))
        if isinstance(r, m.Ack):
            produced = PRODUCED[p]
            self.cap[p] = min(expected, produced) if expected > 0 else produced
            self.delivered[p] = 0
            self.done.discard(p)

    @rule(p=project, cmd=hs.sampled_from([102, 102, 110, 105, 111]), pose_type=hs.sampled_from([1, 2, 2, 0, 3]))
    def vision_fetch(self, p: int, cmd: int, pose_type: int) -> None:
        if cmd in (102, 110) and p == 3:
            p = 1 if pose_type else 3           # mostly ask a project that has the port
        elif cmd in (105, 111) and p == 1:
            p = 3 if pose_type else 1
        text = f"{cmd},{p}" + (f",{pose_type}" if cmd in (105, 111) else "")
        r = self.send(text)
        if isinstance(r, m.VisionPoints):
            self.fetched(p, r, len(r.points), r.all_sent, cmd)
        elif isinstance(r, m.PathBatch):
            assert 0 <= r.vision_move_pos <= len(r.waypoints) + (self.cap[p] - self.delivered[p])
            self.fetched(p, r, len(r.waypoints), r.all_sent, cmd)
        elif isinstance(r, (m.CustomPoint, m.PlanWaypoint)):
            self.fetched(p, r, 1, r.all_sent, cmd)
        elif p in self.done:
            assert isinstance(r, m.ErrorReply), r   # a fetch that delivers nothing is refused
            if r.status not in (1016, 1026):
                assert r.status == 1002

    @rule(p=project, cmd=hs.sampled_from([102, 110, 105, 111]), pose_type=hs.sampled_from([1, 2]))
    def drain_vision(self, p: int, cmd: int, pose_type: int) -> None:
        """Fetch like a robot library does: repeat until all-sent 1 or an error (at most 50)."""
        for _ in range(50):
            before = len(self.done)
            self.vision_fetch(p, cmd, pose_type)
            if not isinstance(self.last_response, (m.VisionPoints, m.PathBatch, m.CustomPoint, m.PlanWaypoint)) \
                    or len(self.done) > before:
                break

    @rule(cmd=hs.sampled_from([205, 210]), arg=hs.sampled_from([1, 2, 3, 4]))
    def drain_viz(self, cmd: int, arg: int) -> None:
        for _ in range(30):
            self.viz_fetch(cmd, arg)
            if not isinstance(self.last_response, (m.PathBatch, m.PlanWaypoint)) or "viz" in self.done:
                break

    @rule(p=project, b=hs.integers(0, 2))
    def do_list(self, p: int, b: int) -> None:
        r = self.send(f"106,{p}" + (f",{b}" if self.vs.profile.do_list_block else ""))
        if isinstance(r, m.DoList):
            assert len(r.entries) == 64 and p == 3 and p in self.done

    @rule(p=project, recipe=hs.integers(0, 3))
    def recipe(self, p: int, recipe: int) -> None:
        self.send(f"103,{p},{recipe}")

    @rule(p=project, dims=hs.sampled_from(["400,300,200", "0,1,1", "1.5,2.5,-3"]))
    def box(self, p: int, dims: str) -> None:
        self.send(f"501,{p},{dims}")

    @rule(pose_type=hs.sampled_from([0, 0, 1, 2, 3]))
    def start_viz(self, pose_type: int) -> None:
        n = 12 if pose_type == 1 else 6
        r = self.send(f"201,{pose_type}," + ",".join(["0"] * n))
        if isinstance(r, m.Ack):
            self.cap["viz"] = VIZ_PRODUCED
            self.delivered["viz"] = 0
            self.done.discard("viz")

    @rule()
    def stop_viz(self) -> None:
        assert isinstance(self.send("202"), m.Ack)
        self.cap["viz"] = 0                     # no run: any batch would break the cap
        self.delivered["viz"] = 0

    @rule(cmd=hs.sampled_from([205, 205, 210]), arg=hs.sampled_from([1, 2, 3, 4, 0, 5]))
    def viz_fetch(self, cmd: int, arg: int) -> None:
        r = self.send(f"{cmd},{arg}")
        if isinstance(r, m.PathBatch):
            self.fetched("viz", r, len(r.waypoints), r.all_sent, cmd)
        elif isinstance(r, m.PlanWaypoint):
            self.fetched("viz", r, 1, r.all_sent, cmd)
        elif "viz" in self.done:
            assert isinstance(r, m.ErrorReply), r   # a fetch that delivers nothing is refused
            if r.status != 2012:
                assert r.status == 2022

    @rule(cmd=hs.sampled_from([203, 204]), step=hs.integers(0, 4), n=hs.integers(0, 11))
    def branch_or_index(self, cmd: int, step: int, n: int) -> None:
        self.send(f"{cmd},{step},{n}")

    @rule(b=hs.integers(0, 2))
    def viz_do_list(self, b: int) -> None:
        r = self.send("206" + (f",{b}" if self.vs.profile.do_list_block else ""))
        if isinstance(r, m.DoList):
            assert len(r.entries) == 64

    @rule(cmd=hs.sampled_from([207, 208]), config=hs.integers(0, 3))
    def property(self, cmd: int, config: int) -> None:
        self.send(f"{cmd},{config}")

    @rule(seconds=hs.sampled_from([0.5, 2.0, 3.5]))
    def wait(self, seconds: float) -> None:
        self.clock.advance(seconds)

    @rule()
    def notify(self) -> None:
        r = self.send("601")
        assert isinstance(r, m.NotifyMessage) and r.message in (0, 1001)

    @rule(status=hs.integers(0, 3))
    def calibrate(self, status: int) -> None:
        r = self.send(f"701,{status},{Z12}")
        if isinstance(r, m.CalibrationStep):
            assert r.calib_state in (0, 1)

    @rule(text=hs.sampled_from(["901", "100,1", "502", "abc", "102", "999,1", "101,1,0,0", "205,x"]))
    def odd(self, text: str) -> None:
        self.send(text)

    @invariant()
    def snapshot_is_consistent(self) -> None:
        if not hasattr(self, "vs"):
            return
        snap = self.vs.state_snapshot()
        for pid, proj in snap["projects"].items():
            assert proj["remaining"] >= 0
            if pid in self.delivered:
                assert proj["delivered"] == self.delivered[pid]


VisionSystemMachine.TestCase.settings = settings(
    max_examples=75, stateful_step_count=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
test_vision_system_state_machine = VisionSystemMachine.TestCase
