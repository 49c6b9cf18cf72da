"""The simulated robot's motion queue: ARCS queues every move and returns at once.

On a controller, moveJoint / moveLine return before the robot moves (arcs-api.md §2: "queued");
the program waits with getQueueSize() / isSteady() (AUBOScope's waitForMotionComplete). The queue
here gives the same picture on the runtime's clock: each move starts when the one before it ends,
takes its duration, and the robot's joints at any moment are those of the move under way,
interpolated in joint space. A program that reads the pose or switches IO without waiting sees the
robot where it really is, not at the target. It knows nothing of Lua or sockets.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Sequence


@dataclass
class RobotState:
    """The simulated robot, in ARCS units (m, rad). ``joints`` is where it is now."""

    joints: list[float]
    tcp_offset: list[float] = field(default_factory=lambda: [0.0] * 6)
    standard_do: dict[int, bool] = field(default_factory=dict)
    standard_di: dict[int, bool] = field(default_factory=dict)
    tool_do: dict[int, bool] = field(default_factory=dict)
    tool_di: dict[int, bool] = field(default_factory=dict)
    # Tool IO pin direction (setToolIoInput): True input, False output; unset pins are not outputs.
    tool_io_input: dict[int, bool] = field(default_factory=dict)


# Clocks count whole nanoseconds, so "the move has ended" allows for rounding to them.
_EPSILON_S = 1e-6


@dataclass(frozen=True)
class _Move:
    start_joints: tuple[float, ...]
    end_joints: tuple[float, ...]
    starts_at: float
    ends_at: float


class MotionQueue:
    """Moves in order on one clock (seconds of ``clock.monotonic()``)."""

    def __init__(self, robot: RobotState) -> None:
        self.robot = robot
        self._moves: list[_Move] = []
        self.exec_id = 0       # moves issued so far (getExecId)

    @property
    def planned_joints(self) -> list[float]:
        """Where the robot will be when the queue is empty: the start of the next move."""
        return list(self._moves[-1].end_joints) if self._moves else list(self.robot.joints)

    def add(self, target: Sequence[float], seconds: float, now: float) -> None:
        self.settle(now)
        start = max(now, self._moves[-1].ends_at) if self._moves else now
        self._moves.append(_Move(tuple(self.planned_joints), tuple(target), start, start + max(0.0, seconds)))
        self.exec_id += 1
        self.settle(now)

    def settle(self, now: float) -> None:
        """Finish every move that has ended by ``now``; put the robot where the current one is."""
        while self._moves and self._moves[0].ends_at <= now + _EPSILON_S:
            self.robot.joints = list(self._moves.pop(0).end_joints)
        if self._moves and self._moves[0].starts_at < now:
            move = self._moves[0]
            share = (now - move.starts_at) / (move.ends_at - move.starts_at)
            self.robot.joints = [a + (b - a) * share for a, b in zip(move.start_joints, move.end_joints)]

    def size(self, now: float) -> int:
        self.settle(now)
        return len(self._moves)

    def next_end(self) -> float | None:
        return self._moves[0].ends_at if self._moves else None

    def last_end(self) -> float | None:
        return self._moves[-1].ends_at if self._moves else None
