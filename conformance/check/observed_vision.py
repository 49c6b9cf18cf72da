"""The vision system's state as the checker observes it on the wire, shared by all connections.

Cycle transitions are driven by ``vision.state``'s tables (the ones the reference vision system
uses); this module only adds the bookkeeping rules need (fetch family, counts, DO-list
availability). It judges nothing and emits no findings; bounded: a few values per project.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from ..protocol import catalog as cat
from ..protocol import messages as m
from ..trace.records import FrameRecord
from ..vision.state import (
    FETCH_OPEN_STATES,
    VIZ_RUNNING_STATES,
    VIZ_START_REFUSALS,
    VISION_START_REFUSALS,
    CalibEvent,
    CalibState,
    StateMachine,
    VisionEvent,
    VisionState,
    VizEvent,
    VizState,
    calibration_loop,
    fetch_event,
    vision_cycle,
    vision_do_list_ready,
    viz_do_list_ready_after,
    viz_run,
)

MAX_TRACKED_PROJECTS = 200     # valid IDs are 1-99; a hostile trace must not grow this without bound


@dataclass
class VmCheck:
    """IDX-004: a Vision Move position to judge once the fetch's total is known."""
    position: int
    before: int                  # waypoints delivered by earlier replies of the fetch
    ref: Any                     # the reply's context.Exchange (not imported: context imports this module)
    model_position: int | None = None   # the reference model's position, where a scene is known (VAL-005)


@dataclass
class Cycle:
    """Bookkeeping of one source's current cycle (a Mech-Vision project or the Mech-Viz run).
    What a cycle starts with is written once, in :meth:`restart`: a new source's bookkeeping is a
    restarted one."""
    machine: StateMachine
    start_failed: bool = False           # the last start failed (STS-005 / STS-006)
    last_fetch: FrameRecord | None = None   # the last fetch request (end-of-trace findings)
    # The cycle's own, set afresh by restart():
    family_cmd: int | None = field(init=False)        # the fetch command the robot chose in this cycle
    delivered_family: str | None = field(init=False)  # the fetch family of the cycle's first batch (as the model's)
    # The cycle's fetch ended (all-sent 1 or an error): the one fact the states lack, since an error
    # or no-result leaves the cycle STARTED as before any fetch (SEQ-002 alone reads it, docs/check.md).
    fetch_over: bool = field(init=False)
    abandon_reported: bool = field(init=False)        # SEQ-004 was reported for the open fetch: one observation
    expected: int = field(init=False)                 # expectedCount of the 101 (IDX-002)
    delivered: int = field(init=False)                # points delivered over the cycle
    fetch_delivered: int = field(init=False)          # items delivered by the current fetch
    vm_checks: list[VmCheck] = field(init=False)
    set_branch: bool = field(init=False)              # Viz: 203 sent in this cycle (SEQ-007: a 204 after it)
    set_index: bool = field(init=False)               # Viz: 204 sent in this cycle (SEQ-007: a 203 after it)

    def __post_init__(self) -> None:
        self.restart()

    @property
    def fetch_open(self) -> bool:
        """The fetch's last reply was a batch with all-sent 0: the robot owes a repeat (SEQ-004)."""
        return self.machine.state in FETCH_OPEN_STATES

    @property
    def path_done(self) -> bool:
        """(Mech-Vision) a path fetch completed in this cycle: 106 is answerable (SEQ-009)."""
        return vision_do_list_ready(self.machine.state, self.delivered_family)

    def restart(self) -> None:
        self.family_cmd = self.delivered_family = None
        self.fetch_over = self.abandon_reported = False
        self.expected = self.delivered = self.fetch_delivered = 0
        self.vm_checks = []
        self.set_branch = self.set_index = False


class ObservedVision:
    """Mech-Vision projects, the Mech-Viz run, the 701 loop and the last request, as seen."""

    def __init__(self) -> None:
        self.projects: dict[int, Cycle] = {}
        self.viz = Cycle(viz_run())
        self.viz_do_list = False          # 206 answerable (protocol.md §4 decision)
        self.calib = calibration_loop()
        # SEQ-010: did the last start succeed, and which connections sent a request since (each
        # one's last command)? Per connection: the 601 is "the first request on that connection".
        self.last_start_ok = False
        self.since_start: dict[int, int | None] = {}
        self.calib_ref: FrameRecord | None = None   # the last 701 request

    # --- lookups -------------------------------------------------------------------------------
    def project(self, pid: int) -> Cycle:
        cycle = self.projects.get(pid)
        if cycle is None:
            cycle = Cycle(vision_cycle(pid))
            if len(self.projects) < MAX_TRACKED_PROJECTS:
                self.projects[pid] = cycle
        return cycle

    def cycle_of(self, request: m.Request) -> Cycle | None:
        cmd = m.command_of(request)
        if cmd in cat.VIZ_FETCHES or cmd in (201, 202, 203, 204, 206):
            return self.viz
        project = getattr(request, "project", None)
        return self.project(project) if isinstance(project, int) else None

    @property
    def viz_running(self) -> bool:
        return self.viz.machine.state in VIZ_RUNNING_STATES

    @property
    def calib_moving(self) -> bool:
        return self.calib.state is CalibState.MOVING

    # --- updates -------------------------------------------------------------------------------
    def note_request(self, request: m.Request | None, cmd: int | None, ref: FrameRecord | None = None) -> None:
        """Request-side bookkeeping (the robot's choices), after the request rules ran."""
        if ref is not None:
            self.since_start[ref.conn] = cmd
        if request is None:
            return
        if cmd == 701:
            self.calib_ref = ref
        cycle = self.cycle_of(request)
        if cycle is None:
            return
        if cmd in cat.FETCH_COMMANDS:
            cycle.last_fetch = ref
            if cycle.family_cmd is None:
                cycle.family_cmd = cmd
        if cmd == 203:
            cycle.set_branch = True
        elif cmd == 204:
            cycle.set_index = True

    def note_response(self, request: m.Request | None, response: m.Response | None) -> None:
        """Fire the tables with what the vision system answered."""
        if request is None or response is None:
            return
        cmd = m.command_of(request)
        error = isinstance(response, m.ErrorReply)
        error_status = response.status if isinstance(response, m.ErrorReply) else None
        if cmd == 101:
            assert isinstance(request, m.StartVision)   # the codec builds 101's own class
            cycle = self.project(request.project)
            self._started(not error)
            if error_status in VISION_START_REFUSALS:
                cycle.start_failed = True      # refused before it was accepted: the cycle stays as it was
            elif error:
                cycle.machine.force(VisionEvent.START_FAILED)
                cycle.restart()
                cycle.start_failed = True
            else:
                cycle.machine.force(VisionEvent.START)
                cycle.restart()
                cycle.start_failed = False
                cycle.expected = request.expected
        elif cmd in cat.VISION_FETCHES:
            self._fetch_reply(self.project(m.project_of(request)), cmd, response, VisionEvent)
        elif cmd == 201:
            self._started(not error)
            if error_status in VIZ_START_REFUSALS:
                self.viz.start_failed = True   # refused before it was accepted: the run stays as it was
            else:
                self._force(self.viz, VizEvent.START_FAILED if error else VizEvent.START)
                self.viz.restart()
                self.viz.start_failed = error
        elif cmd == 202 and not error:
            self._force(self.viz, VizEvent.STOP)
        elif cmd in (203, 204) and not error:
            self._force(self.viz, VizEvent.SET_BRANCH if cmd == 203 else VizEvent.SET_INDEX)
        elif cmd in cat.VIZ_FETCHES:
            self._fetch_reply(self.viz, cmd, response, VizEvent)
        elif cmd == 701:
            assert isinstance(request, m.AutoCalibrate)   # the codec builds 701's own class
            self._calibration(request, response)

    def _force(self, cycle: Cycle, event: VisionEvent | VizEvent) -> None:
        """Fire ``event`` on the cycle's table as the checker does (``StateMachine.force``); on the
        Mech-Viz run, 206's availability follows the same events, as in the reference model."""
        cycle.machine.force(event)
        if cycle is self.viz:
            assert isinstance(event, VizEvent)
            self.viz_do_list = viz_do_list_ready_after(event, self.viz_do_list)

    def _started(self, ok: bool) -> None:
        self.last_start_ok = ok
        if ok:
            self.since_start.clear()

    def note_close(self, conn: int) -> None:
        """A connection ended: it sends nothing more (and the map stays as small as the open set)."""
        self.since_start.pop(conn, None)

    def _fetch_reply(self, cycle: Cycle, cmd: int, response: m.Response,
                     events: type[VisionEvent] | type[VizEvent]) -> None:
        spec = cat.COMMANDS[cmd]
        if isinstance(response, m.ErrorReply):
            self._force(cycle, events.NO_RESULT if response.status in spec.no_result else events.FETCH_ERROR)
            cycle.fetch_over = True
            cycle.fetch_delivered = 0
            cycle.vm_checks = []
            return
        assert isinstance(response, m.FETCH_RESULTS)   # a fetch's success reply (the codec's class for it)
        all_sent = response.all_sent
        self._force(cycle, fetch_event(all_sent, events))
        cycle.abandon_reported = False
        cycle.delivered_family = cycle.delivered_family or spec.fetch
        items = m.items_in(response) or 0
        cycle.delivered += items
        cycle.fetch_delivered += items
        cycle.fetch_over = all_sent == 1     # a batch after an error resumes the fetch (INTERRUPTED)

    def end_fetch(self, request: m.Request) -> None:
        """After a reply was judged: where it ended its fetch, the next fetch counts afresh."""
        if m.command_of(request) not in cat.FETCH_COMMANDS:
            return
        cycle = self.cycle_of(request)
        if cycle is not None and not cycle.fetch_open:
            cycle.fetch_delivered = 0
            cycle.vm_checks = []

    def _calibration(self, request: m.AutoCalibrate, response: m.Response) -> None:
        status = request.calib_status
        if isinstance(response, m.ErrorReply):
            # Any error ends a loop in progress (701,2 answers 7004 and the loop ends).
            if self.calib.state is CalibState.MOVING:
                self.calib.force(CalibEvent.FAILED_TO_REACH)
            return
        if not isinstance(response, m.CalibrationStep):
            return
        if status == 0:
            self.calib.force(CalibEvent.START)
            if response.calib_state == 1:
                self.calib.force(CalibEvent.REACHED_LAST)
        elif status in (1, 2):
            # A continuation answered with a step: the reply's calibState says whether the loop goes
            # on, also after 701,2 (a system that skips the point it could not reach; the reference
            # answers 701,2 with 7004 instead, the error branch above). SEQ-011: "continues with 1 or
            # 2 after each calibState 0".
            self.calib.force(CalibEvent.REACHED_LAST if response.calib_state == 1 else CalibEvent.REACHED_NEXT)


__all__ = ["ObservedVision", "Cycle", "VmCheck", "VisionState", "VizState", "CalibState"]
