"""The Mech-Vision cycle, the Mech-Viz run and the 701 calibration loop as transition tables.

Everything that affects cycle state transitions lives in this file. The reference vision
system (``vision.system``) and the rule checker both drive these tables, so the server and the
checker cannot disagree about what a state allows. Pure: no scene, no model, no I/O.

A table is ``{state: {event: next_state}}``. An event missing from a state's row is a
protocol violation by whoever caused it; the model answers it with an error and the checker
reports it (the row comment names the rule).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from enum import Enum
from typing import Generic, Mapping, TypeVar, overload


class TransitionError(Exception):
    """An event the current state does not allow."""

    def __init__(self, machine: str, state: Enum, event: Enum) -> None:
        super().__init__(f"{machine}: event {event.name} is not allowed in state {state.name}")
        self.state = state
        self.event = event


class _Symbol(Enum):
    """A state or event: compared by identity, so hashed by identity too. (Enum hashes a member by
    its name in Python code; the tables are looked up several times per frame the checker reads.)"""
    __hash__ = object.__hash__


# ------------------------------------------------------------------------- Mech-Vision
class VisionState(_Symbol):
    IDLE = "idle"                  # the project was never started (a fetch answers 1020)
    STARTED = "started"            # 101 succeeded, nothing fetched yet
    FETCHING = "fetching"          # a batch with all-sent 0 was delivered: more remain
    INTERRUPTED = "interrupted"    # an error ended a fetch that promised more: they remain, a repeat resumes
    DELIVERED = "delivered"        # the batch with all-sent 1 was delivered: nothing left (1002)
    FAILED = "failed"              # the last 101 failed: the cycle has nothing to deliver (1002)


class VisionEvent(_Symbol):
    START = "start"                # a 101 for the project succeeded
    START_FAILED = "start_failed"  # a 101 for the project answered an error after it was accepted
    BATCH = "batch"                # a fetch reply with all-sent 0
    LAST_BATCH = "last_batch"      # a fetch reply with all-sent 1
    NO_RESULT = "no_result"        # a fetch answered the no-result code (1020 / 1002)
    FETCH_ERROR = "fetch_error"    # a fetch answered any other error (the fetch ends; nothing is taken)


VISION_TRANSITIONS: Mapping[VisionState, Mapping[VisionEvent, VisionState]] = {
    # A new 101 always opens a new cycle and discards undelivered results (protocol.md §3).
    VisionState.IDLE: {
        VisionEvent.START: VisionState.STARTED,
        VisionEvent.START_FAILED: VisionState.FAILED,
        VisionEvent.NO_RESULT: VisionState.IDLE,
        VisionEvent.FETCH_ERROR: VisionState.IDLE,
    },
    # NO_RESULT in STARTED: the run produced nothing (project 2 of the fixture answers 1002).
    VisionState.STARTED: {
        VisionEvent.START: VisionState.STARTED,
        VisionEvent.START_FAILED: VisionState.FAILED,
        VisionEvent.BATCH: VisionState.FETCHING,
        VisionEvent.LAST_BATCH: VisionState.DELIVERED,
        VisionEvent.NO_RESULT: VisionState.STARTED,
        VisionEvent.FETCH_ERROR: VisionState.STARTED,
    },
    # No NO_RESULT here: all-sent 0 promised more (IDX-003). The robot owes a repeat (SEQ-004).
    VisionState.FETCHING: {
        VisionEvent.START: VisionState.STARTED,
        VisionEvent.START_FAILED: VisionState.FAILED,
        VisionEvent.BATCH: VisionState.FETCHING,
        VisionEvent.LAST_BATCH: VisionState.DELIVERED,
        VisionEvent.FETCH_ERROR: VisionState.INTERRUPTED,
    },
    # The promise of all-sent 0 still holds (no NO_RESULT, IDX-003), but the robot, which stops at an
    # error (IDX-011), owes no repeat: abandoning the fetch now is not SEQ-004.
    VisionState.INTERRUPTED: {
        VisionEvent.START: VisionState.STARTED,
        VisionEvent.START_FAILED: VisionState.FAILED,
        VisionEvent.BATCH: VisionState.FETCHING,
        VisionEvent.LAST_BATCH: VisionState.DELIVERED,
        VisionEvent.FETCH_ERROR: VisionState.INTERRUPTED,
    },
    # No BATCH here: after all-sent 1 a repeat gets the no-result code (IDX-003, SEQ-012).
    VisionState.DELIVERED: {
        VisionEvent.START: VisionState.STARTED,
        VisionEvent.START_FAILED: VisionState.FAILED,
        VisionEvent.NO_RESULT: VisionState.DELIVERED,
        VisionEvent.FETCH_ERROR: VisionState.DELIVERED,
    },
    VisionState.FAILED: {
        VisionEvent.START: VisionState.STARTED,
        VisionEvent.START_FAILED: VisionState.FAILED,
        VisionEvent.NO_RESULT: VisionState.FAILED,
        VisionEvent.FETCH_ERROR: VisionState.FAILED,
    },
}

# A start answered one of these codes was refused before it was accepted (protocol.md §3 decision):
# unknown project, negative expectedCount, pose type out of range; for Mech-Viz, pose type out of
# range or no auto-loaded project. The cycle (the run) stays as it was: no event fires. Every other
# error answering a start is START_FAILED. The robot still made a failed start (STS-005 / STS-006).
VISION_START_REFUSALS = frozenset({1011, 1005, 1026})
VIZ_START_REFUSALS = frozenset({2012, 2014})

# The no-result code a Mech-Vision fetch answers in each state that has nothing to deliver
# (protocol.md §3 decision: never started 1020, started with nothing left 1002).
VISION_NO_RESULT_CODE: Mapping[VisionState, int] = {
    VisionState.IDLE: 1020, VisionState.STARTED: 1002, VisionState.DELIVERED: 1002, VisionState.FAILED: 1002,
}

# Fetch families (catalog.Command.fetch) whose completed fetch makes 106 answerable (SEQ-009).
PATH_FAMILIES = frozenset({"vision_path", "vision_plan"})


def vision_do_list_ready(state: VisionState, family: str | None) -> bool:
    """106 is answerable: the cycle's fetch, of a path family (``family``: that of the cycle's first
    delivered reply), delivered its last batch (SEQ-009)."""
    return state is VisionState.DELIVERED and family in PATH_FAMILIES


# ---------------------------------------------------------------------------- Mech-Viz
class VizState(_Symbol):
    IDLE = "idle"                  # not running: never started, after 202, or after a failed 201
    RUNNING = "running"            # 201 succeeded, nothing fetched yet
    FETCHING = "fetching"          # a batch with all-sent 0 was delivered
    INTERRUPTED = "interrupted"    # an error ended a fetch that promised more (as VisionState.INTERRUPTED)
    PATH_DONE = "path_done"        # the batch with all-sent 1 was delivered; still running until 202


class VizEvent(_Symbol):
    START = "start"                # 201 succeeded (also while running: it restarts the run)
    START_FAILED = "start_failed"  # 201 answered an error after it was accepted
    STOP = "stop"                  # 202 (answers 2104 whatever the state)
    SET_BRANCH = "set_branch"      # 203 succeeded
    SET_INDEX = "set_index"        # 204 succeeded
    BATCH = "batch"
    LAST_BATCH = "last_batch"
    NO_RESULT = "no_result"        # a Viz fetch answered 2022
    FETCH_ERROR = "fetch_error"    # a Viz fetch answered any other error


# Whatever the state: 201 (re)starts the run, a failed 201 or a 202 ends it.
_VIZ_ALWAYS = {VizEvent.START: VizState.RUNNING, VizEvent.START_FAILED: VizState.IDLE, VizEvent.STOP: VizState.IDLE}
VIZ_TRANSITIONS: Mapping[VizState, Mapping[VizEvent, VizState]] = {
    # No SET_BRANCH / SET_INDEX: 203 → 2019, 204 → 2028 while not running (SEQ-006).
    VizState.IDLE: {**_VIZ_ALWAYS, VizEvent.NO_RESULT: VizState.IDLE, VizEvent.FETCH_ERROR: VizState.IDLE},
    VizState.RUNNING: {
        **_VIZ_ALWAYS,
        VizEvent.SET_BRANCH: VizState.RUNNING,
        VizEvent.SET_INDEX: VizState.RUNNING,
        VizEvent.BATCH: VizState.FETCHING,
        VizEvent.LAST_BATCH: VizState.PATH_DONE,
        VizEvent.NO_RESULT: VizState.RUNNING,
        VizEvent.FETCH_ERROR: VizState.RUNNING,
    },
    VizState.FETCHING: {
        **_VIZ_ALWAYS,
        VizEvent.SET_BRANCH: VizState.FETCHING,
        VizEvent.SET_INDEX: VizState.FETCHING,
        VizEvent.BATCH: VizState.FETCHING,
        VizEvent.LAST_BATCH: VizState.PATH_DONE,
        VizEvent.FETCH_ERROR: VizState.INTERRUPTED,
    },
    VizState.INTERRUPTED: {
        **_VIZ_ALWAYS,
        VizEvent.SET_BRANCH: VizState.INTERRUPTED,
        VizEvent.SET_INDEX: VizState.INTERRUPTED,
        VizEvent.BATCH: VizState.FETCHING,
        VizEvent.LAST_BATCH: VizState.PATH_DONE,
        VizEvent.FETCH_ERROR: VizState.INTERRUPTED,
    },
    VizState.PATH_DONE: {
        **_VIZ_ALWAYS,
        VizEvent.SET_BRANCH: VizState.PATH_DONE,
        VizEvent.SET_INDEX: VizState.PATH_DONE,
        VizEvent.NO_RESULT: VizState.PATH_DONE,
        VizEvent.FETCH_ERROR: VizState.PATH_DONE,
    },
}
VIZ_RUNNING_STATES = frozenset({VizState.RUNNING, VizState.FETCHING, VizState.INTERRUPTED, VizState.PATH_DONE})
# A fetch's last reply was a batch with all-sent 0: the robot owes the same fetch again (SEQ-004).
FETCH_OPEN_STATES = frozenset({VisionState.FETCHING, VizState.FETCHING})
# A fetch in progress or able to go on: what a fetch may take items from (IDX-003 judges the promise).
VISION_FETCHABLE_STATES = frozenset({VisionState.STARTED, VisionState.FETCHING, VisionState.INTERRUPTED})
VIZ_FETCHABLE_STATES = frozenset({VizState.RUNNING, VizState.FETCHING, VizState.INTERRUPTED})

# 206 answers the DO list of the last completed Viz fetch until the next 201, also after 202
# (protocol.md §4 decision). These events set / clear that availability.
VIZ_DO_LIST_SET_BY = frozenset({VizEvent.LAST_BATCH})
VIZ_DO_LIST_CLEARED_BY = frozenset({VizEvent.START, VizEvent.START_FAILED})


def viz_do_list_ready_after(event: VizEvent, ready: bool) -> bool:
    """Whether 206 is answerable after ``event`` fired on the Mech-Viz run (``ready``: before it)."""
    if event in VIZ_DO_LIST_SET_BY:
        return True
    if event in VIZ_DO_LIST_CLEARED_BY:
        return False
    return ready


# --------------------------------------------------------------------- 701 calibration
class CalibState(_Symbol):
    IDLE = "idle"                  # no loop in progress
    MOVING = "moving"              # a point was handed out (calibState 0); 701,1 or 701,2 expected
    DONE = "done"                  # calibState 1 was answered


class CalibEvent(_Symbol):
    START = "start"                # 701,0 (restarts the loop from any state)
    REACHED_NEXT = "reached_next"  # a continuation (701,1, or 701,2) answered another point: calibState 0
    REACHED_LAST = "reached_last"  # a continuation answered calibState 1: the loop is finished
    FAILED_TO_REACH = "failed"     # a continuation answered an error (the reference: 701,2 → 7004)


CALIB_TRANSITIONS: Mapping[CalibState, Mapping[CalibEvent, CalibState]] = {
    # No REACHED_* / FAILED_TO_REACH in IDLE or DONE: a continuation outside a loop (SEQ-011).
    CalibState.IDLE: {CalibEvent.START: CalibState.MOVING},
    CalibState.MOVING: {
        CalibEvent.START: CalibState.MOVING,
        CalibEvent.REACHED_NEXT: CalibState.MOVING,
        CalibEvent.REACHED_LAST: CalibState.DONE,
        CalibEvent.FAILED_TO_REACH: CalibState.IDLE,
    },
    CalibState.DONE: {CalibEvent.START: CalibState.MOVING},
}


# ------------------------------------------------------------------------ the machine
S = TypeVar("S", bound=Enum)
E = TypeVar("E", bound=Enum)


@dataclass
class StateMachine(Generic[S, E]):
    """One instance of a table: its current state, and the only way to change it."""
    name: str
    table: Mapping[S, Mapping[E, S]]
    state: S
    history_len: int = 0                      # events fired (for snapshots and debugging)
    last_event: E | None = field(default=None)

    def allows(self, event: E) -> bool:
        return event in self.table[self.state]

    def fire(self, event: E) -> S:
        row = self.table[self.state]
        if event not in row:
            raise TransitionError(self.name, self.state, event)
        return self._enter(row[event], event)

    def force(self, event: E) -> S:
        """What an observer of a peer does (the checker): fire ``event``, and where the table
        forbids it here (the peer broke a rule, already reported) take the transition the table
        gives it from the first state that allows it, so that checking goes on from where the
        peer evidently is. An event no state allows changes nothing."""
        if self.allows(event):
            return self.fire(event)
        for row in self.table.values():
            if event in row:
                return self._enter(row[event], event)
        return self.state

    def _enter(self, state: S, event: E) -> S:
        self.state = state
        self.history_len += 1
        self.last_event = event
        return self.state


def vision_cycle(project: int) -> StateMachine[VisionState, VisionEvent]:
    return StateMachine(f"Mech-Vision project {project}", VISION_TRANSITIONS, VisionState.IDLE)


def viz_run() -> StateMachine[VizState, VizEvent]:
    return StateMachine("Mech-Viz", VIZ_TRANSITIONS, VizState.IDLE)


def calibration_loop() -> StateMachine[CalibState, CalibEvent]:
    return StateMachine("701 calibration", CALIB_TRANSITIONS, CalibState.IDLE)


@overload
def fetch_event(all_sent: int, event_type: type[VisionEvent]) -> VisionEvent: ...
@overload
def fetch_event(all_sent: int, event_type: type[VizEvent]) -> VizEvent: ...
def fetch_event(all_sent: int, event_type: type[VisionEvent] | type[VizEvent]) -> VisionEvent | VizEvent:
    """The event a successful fetch reply fires, from its all-sent flag."""
    return event_type.LAST_BATCH if all_sent == 1 else event_type.BATCH
