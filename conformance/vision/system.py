"""The reference vision system, sans-IO: (state, request) → (state, response) from a scene.

One :class:`VisionSystem` holds all protocol state (Mech-Vision cycles, the Mech-Viz run, a
pending notify, calibration progress, step properties) and is shared by every connection of a
server, so it takes a lock. Cycle transitions come from ``vision.state``; layouts, codes and
batching limits from ``catalog``/``status``; pose conversion from ``poses``. No sockets, no
threads, no sleeping: time is read from the injected clock.
"""
from __future__ import annotations

import threading
from dataclasses import dataclass, field
from typing import Any, Callable

from ..protocol import catalog as cat
from ..protocol import codec
from ..protocol import messages as m
from ..protocol.clock import Clock
from .faults import FaultInjector
from ..protocol.poses import vision_pose_to_wire
from .scene import PathWaypoint, Scene, VisionObject, VisionProject, builtin_scene
from .state import (
    PATH_FAMILIES,
    VISION_NO_RESULT_CODE,
    VIZ_FETCHABLE_STATES,
    VIZ_RUNNING_STATES,
    VIZ_START_REFUSALS,
    VISION_FETCHABLE_STATES,
    VISION_START_REFUSALS,
    CalibEvent,
    CalibState,
    StateMachine,
    VisionEvent,
    VizEvent,
    calibration_loop,
    fetch_event,
    vision_cycle,
    vision_do_list_ready,
    viz_do_list_ready_after,
    viz_run,
)

NOTIFY_LIFETIME_S = 3.0          # protocol.md §4: a message is kept 3 s after the Notify step runs
WAYPOINT_POSE_TYPES = (1, 2)     # 105 / 111 / 205: 1 joints, 2 TCP

# Errors the reference answers where protocol.md §6 names no code [decisions, docs/scenes.md]:
BAD_VISION_WAYPOINT_POSE_TYPE = 1026   # 105/111 wpPoseType not 1/2: "invalid pose type"
BAD_VIZ_WAYPOINT_POSE_TYPE = 2012      # 205 wpPoseType not 1/2, 210 format not 1-4
CALIB_PARAMETER_ERROR = 7001           # 701,1 outside a loop; calibStatus not 0/1/2
CALIB_NO_POINTS = 7002                 # 701,0 with a scene that has no calibration points
PROPERTY_NOT_READABLE = 2041           # 207 on a read ID whose step/key no write line sets


def vision_move_position(vm_index: int | None, cursor: int, counted: str = "remaining") -> int:
    """The Vision Move position a path reply carries (protocol.md §2, §5): 1-based over the
    waypoints from ``cursor`` on (the whole path for the first reply), 0 when the Vision Move
    waypoint (0-based ``vm_index`` in the delivered path) is not among them. ``counted``
    "absolute" (a scene's ``vm_position``): every reply repeats the position in the whole path."""
    if vm_index is None:
        return 0
    if counted == "absolute":
        return vm_index + 1
    if vm_index < cursor:
        return 0
    return vm_index - cursor + 1


@dataclass
class _Cycle:
    """One source's current cycle: a Mech-Vision project or the Mech-Viz run."""
    machine: StateMachine
    runs: int = 0                       # accepted starts so far (the run number of the cycle)
    items: tuple = ()                   # what the cycle delivers (objects or waypoints), after expectedCount
    cursor: int = 0                     # items delivered so far
    family: str | None = None           # fetch family of the first reply in this cycle
    replies: int = 0
    do_list: tuple[int, ...] = ()

    def open(self, items: tuple, do_list: tuple[int, ...]) -> None:
        self.items, self.cursor, self.family, self.replies, self.do_list = items, 0, None, 0, do_list

    def discard(self) -> None:
        self.open((), ())

    def vm_index(self) -> int | None:
        return next((i for i, w in enumerate(self.items) if getattr(w, "vision_move", False)), None)


@dataclass
class _VisionProjectState:
    cycle: _Cycle
    recipe: int | None = None
    dimensions: tuple[float, float, float] | None = None


@dataclass
class _VizState:
    cycle: _Cycle
    do_list_ready: bool = False
    branch_queue: list[tuple[int, int]] = field(default_factory=list)   # (step, port) FIFO, port = exit − 1
    indexes: dict[int, int] = field(default_factory=dict)                # step → index − 1


class VisionSystem:
    """The simulated Mech-Vision + Mech-Viz behind one communication component.

    ``handle`` maps a typed request to a typed response; ``handle_frame`` does the same for
    one request frame's bytes. Both are safe to call from several threads.
    """

    def __init__(self, scene: Scene | str, profile: str | cat.Profile = cat.DEFAULT_PROFILE, *,
                 clock: Clock, max_per_reply: int | None = None) -> None:
        # The clock is the caller's: the model never reads the wall clock by itself (a server passes
        # WallClock, the checker and the runtime a SimulatedClock), so the same input gives the same answer.
        self.scene: Scene = builtin_scene(scene) if isinstance(scene, str) else scene
        self.profile: cat.Profile = cat.get_profile(profile)
        self.clock: Clock = clock
        self.max_per_reply = max_per_reply or self.scene.max_per_reply
        if not 1 <= self.max_per_reply <= cat.MAX_PER_REPLY_LIMIT:
            raise ValueError(f"max_per_reply must be 1-{cat.MAX_PER_REPLY_LIMIT}, got {self.max_per_reply}")
        self._lock = threading.Lock()
        # Pure functions of their keys, remembered because a robot repeats itself (bench_server.py:
        # each was a large part of a cycle): request frame -> request; scene pose -> wire pose;
        # what a reply is made of -> the reply object; (reply, request frame) -> the reply's bytes.
        self._parsed: dict[bytes, m.Request] = {}
        self._wire_cache: dict[tuple[float, ...], tuple[float, ...]] = {}
        self.reset()

    def reset(self) -> None:
        """Back to the state of a freshly started vision system (nothing run, nothing pending)."""
        with self._lock:
            self._projects: dict[int, _VisionProjectState] = {}
            self._viz = _VizState(_Cycle(viz_run()))
            self._calib = calibration_loop()
            self._calib_next = 0
            self._notify: tuple[int, float] | None = None
            self._properties = self.scene.viz.property_config.initial_values()
            self._faults = FaultInjector(self.scene.errors)
            self._handlers: dict[type, Callable[[Any], m.Response]] = {
                m.StartVision: self._start_vision, m.GetVisionResult: self._vision_fetch,
                m.GetVisionPath: self._vision_fetch, m.GetCustomData: self._vision_fetch,
                m.GetVisionPlanPath: self._vision_fetch, m.SwitchRecipe: self._switch_recipe,
                m.GetVisionDoList: self._vision_do_list, m.SetBoxSize: self._set_box_size,
                m.StartViz: self._start_viz, m.StopViz: self._stop_viz, m.SetBranch: self._set_branch,
                m.SetIndex: self._set_index, m.GetVizPath: self._viz_fetch, m.GetVizPlanData: self._viz_fetch,
                m.GetVizDoList: self._viz_do_list, m.ReadProperty: self._read_property,
                m.SetProperty: self._set_property, m.GetNotify: self._get_notify,
                m.AutoCalibrate: self._auto_calibrate, m.GetSystemStatus: self._system_status,
            }

    # ------------------------------------------------------------------------ facade
    def handle(self, request: m.Request) -> m.Response:
        cmd = m.command_of(request)
        with self._lock:
            if not self.profile.defines(cmd) or isinstance(request, m.OtherRequest):
                # 2.x one-shot commands, 502 and anything unmodelled: catalogued, not served (§4).
                return m.ErrorReply(cmd, 3001)
            return self._handlers[type(request)](request)

    def handle_frame(self, frame: bytes) -> bytes:
        """One request frame (with or without its ``\\r``) → the response frame's bytes."""
        request = self._parsed.get(frame)
        if request is None:
            try:
                request = codec.parse_request(frame, self.profile)
            except codec.FrameError as exc:
                if exc.echo == 601 and not isinstance(exc, codec.UnknownCommand):
                    # 601 never answers an error; extra fields are ignored (protocol.md §4 decision).
                    request = m.GetNotify()
                else:
                    return exc.reply()
            if len(frame) <= MEMO_FRAME:
                _remember(self._parsed, frame, request)
        return codec.format_response(self.handle(request), self.profile, request)

    def state_snapshot(self) -> dict[str, Any]:
        """A read-only copy of the protocol state, for tests and the checker."""
        with self._lock:
            now = self.clock.monotonic()
            projects = {}
            for pid, ps in sorted(self._projects.items()):
                c = ps.cycle
                projects[pid] = {"state": c.machine.state, "run": c.runs, "delivered": c.cursor,
                                 "remaining": len(c.items) - c.cursor, "family": c.family,
                                 "recipe": ps.recipe, "dimensions": ps.dimensions}
            vc = self._viz.cycle
            return {
                "projects": projects,
                "viz": {"state": vc.machine.state, "run": vc.runs, "delivered": vc.cursor,
                        "remaining": len(vc.items) - vc.cursor, "family": vc.family,
                        "running": vc.machine.state in VIZ_RUNNING_STATES, "do_list_ready": self._viz.do_list_ready,
                        "branch_queue": tuple(self._viz.branch_queue), "indexes": dict(self._viz.indexes)},
                "calibration": {"state": self._calib.state, "next_point": self._calib_next},
                "notify": None if self._notify is None else
                {"message": self._notify[0], "age_s": now - self._notify[1],
                 "live": now - self._notify[1] < NOTIFY_LIFETIME_S},
                "properties": dict(self._properties),
                "fault_matches": self._faults.counts(),
                "max_per_reply": self.max_per_reply,
                "profile": self.profile.name,
            }

    # ------------------------------------------------------------------- helpers
    def _project_state(self, pid: int) -> _VisionProjectState:
        if pid not in self._projects:
            self._projects[pid] = _VisionProjectState(_Cycle(vision_cycle(pid)))
        return self._projects[pid]

    def _ack(self, cmd: int) -> m.Response:
        code = cat.success_code(cmd)
        assert code is not None   # the commands acked (101, 103, 501, 201-204, 208) each have one
        return m.Ack(cmd, code)

    def _eighth(self, item: VisionObject | PathWaypoint) -> int | float:
        return item.tool_id if self.profile.eighth == "tool_id" else item.speed

    def _set_notify(self, message: int | None) -> None:
        # Each accepted start replaces the pending message with its own run's (or none), so a
        # 601 right after a start reads that run's message [decision, docs/scenes.md].
        self._notify = None if message is None else (message, self.clock.monotonic())

    def _fault(self, cmd: int, project: int | None = None, run: int | None = None) -> m.ErrorReply | None:
        code = self._faults.check(cmd, project, run)
        return None if code is None else m.ErrorReply(cmd, code)

    def _batch(self, cycle: _Cycle, cmd: int) -> tuple[int, int, tuple]:
        """Take the next reply's items: (cursor before, all_sent, items)."""
        spec = cat.command(cmd)
        per = self.max_per_reply if spec.per_reply == "batch" else 1
        start = cycle.cursor
        items = cycle.items[start:start + per]
        all_sent = 1 if start + len(items) >= len(cycle.items) else 0
        cycle.cursor += len(items)
        cycle.replies += 1
        cycle.family = cycle.family or spec.fetch
        return start, all_sent, items

    # --------------------------------------------------------------- Mech-Vision
    def _project(self, pid: int) -> VisionProject | None:
        return self.scene.projects.get(pid)

    def _start_vision(self, req: m.StartVision) -> m.Response:
        project = self._project(req.project)
        # Refused before it is accepted (VISION_START_REFUSALS): the cycle stays as it was.
        if project is None:
            return m.ErrorReply(101, 1011)
        if req.expected < 0:
            return m.ErrorReply(101, 1005)
        if req.pose_type not in self.profile.vision_pose_types:
            return m.ErrorReply(101, 1026)
        ps = self._project_state(req.project)
        cycle = ps.cycle
        cycle.runs += 1
        fault = self._fault(101, req.project, cycle.runs)
        if fault:
            if fault.status in VISION_START_REFUSALS:
                return fault                  # a scene's refusal means what the code means
            cycle.discard()                   # the new 101 still discards the old cycle's results
            cycle.machine.fire(VisionEvent.START_FAILED)
            return fault
        result = project.result_for_run(cycle.runs)
        items: tuple = result.path if project.path_planning else result.objects
        if req.expected > 0:                  # expectedCount N: at most N (protocol.md §3)
            items = items[:req.expected]
        cycle.open(items, result.do_list_64())
        cycle.machine.fire(VisionEvent.START)
        self._set_notify(project.notify)
        return self._ack(101)

    def _vision_fetch(self, req: Any) -> m.Response:
        cmd = m.command_of(req)
        project = self._project(req.project)
        if project is None:
            return m.ErrorReply(cmd, 1011)
        cycle = self._project_state(req.project).cycle
        family = cat.command(cmd).fetch
        if (family in PATH_FAMILIES) != project.path_planning:
            return self._fetch_error(cycle, m.ErrorReply(cmd, 1016))   # the Output step offers no such port
        if family in PATH_FAMILIES and req.pose_type not in WAYPOINT_POSE_TYPES:
            return self._fetch_error(cycle, m.ErrorReply(cmd, BAD_VISION_WAYPOINT_POSE_TYPE))
        if cycle.machine.state not in VISION_FETCHABLE_STATES or cycle.cursor >= len(cycle.items):
            code = VISION_NO_RESULT_CODE[cycle.machine.state]
            cycle.machine.fire(VisionEvent.NO_RESULT)
            return m.ErrorReply(cmd, code)
        fault = self._fault(cmd, req.project, cycle.runs)
        if fault:
            return self._fetch_error(cycle, fault)
        vm_index = cycle.vm_index()
        start, all_sent, items = self._batch(cycle, cmd)
        cycle.machine.fire(fetch_event(all_sent, VisionEvent))
        if cmd == 102:
            return m.VisionPoints(all_sent, tuple(
                m.VisionPoint(p, o.label, self._eighth(o)) for p, o in zip(self._wire_poses(items), items)))
        if cmd == 110:
            (obj,) = items
            return m.CustomPoint(all_sent, self._wire_poses(items)[0], obj.label, obj.custom)
        joints = m.waypoints_are_joints(req)
        if cmd == 105:
            return m.PathBatch(105, all_sent, vision_move_position(vm_index, start, self.scene.vm_position),
                               tuple(m.Waypoint(w.pose(joints), w.label, self._eighth(w)) for w in items))
        (wp,) = items
        return self._plan_waypoint(111, all_sent, wp, joints, with_plan=True)

    @staticmethod
    def _fetch_error(cycle: _Cycle, reply: m.ErrorReply) -> m.ErrorReply:
        """A fetch answered an error (not the no-result code): the fetch ends, nothing is taken;
        a fetch that promised more is INTERRUPTED, and a repeat resumes it."""
        cycle.machine.fire(VisionEvent.FETCH_ERROR)
        return reply

    def _wire_poses(self, objects: tuple[VisionObject, ...]) -> list[tuple[float, ...]]:
        # Converted at delivery, as Mech-Vision does before sending (flip 180° about X, then Euler).
        # The conversion (scipy) is pure and the scene's poses are a fixed, finite set, so each is
        # converted once and remembered: it was ~0.5 ms per point, 80 % of a 102's cost.
        cache = self._wire_cache
        wire = []
        for o in objects:
            converted = cache.get(o.pose)
            if converted is None:
                converted = cache[o.pose] = vision_pose_to_wire(o.pose, self.scene.euler)
            wire.append(converted)
        return wire

    @staticmethod
    def _plan_waypoint(cmd: int, all_sent: int, wp: PathWaypoint, joints: bool, with_plan: bool) -> m.PlanWaypoint:
        if not wp.vision_move:
            return m.PlanWaypoint(cmd, all_sent, 0, wp.pose(joints), wp.motion_type, wp.tool_id, wp.speed)
        plan = (wp.plan or (0,) * cat.PLAN_DATA_LEN) if with_plan else None
        return m.PlanWaypoint(cmd, all_sent, 1, wp.pose(joints), wp.motion_type, wp.tool_id, wp.speed,
                              plan, wp.custom)

    def _switch_recipe(self, req: m.SwitchRecipe) -> m.Response:
        project = self._project(req.project)
        if project is None:
            return m.ErrorReply(103, 1011)
        if not project.recipes:
            return m.ErrorReply(103, 1013)
        if req.recipe not in project.recipes:
            return m.ErrorReply(103, 1012)
        ps = self._project_state(req.project)
        fault = self._fault(103, req.project, ps.cycle.runs)
        if fault:
            return fault
        ps.recipe = req.recipe
        return self._ack(103)

    def _set_box_size(self, req: m.SetBoxSize) -> m.Response:
        project = self._project(req.project)
        if project is None:
            return m.ErrorReply(501, 1011)
        if min(req.length, req.width, req.height) <= 0:
            return m.ErrorReply(501, 1022)
        if not project.read_object_dimensions:
            return m.ErrorReply(501, 1021)
        ps = self._project_state(req.project)
        fault = self._fault(501, req.project, ps.cycle.runs)
        if fault:
            return fault
        ps.dimensions = (req.length, req.width, req.height)
        return self._ack(501)

    def _vision_do_list(self, req: m.GetVisionDoList) -> m.Response:
        if self._project(req.project) is None:
            return m.ErrorReply(106, 1011)
        cycle = self._project_state(req.project).cycle
        # Only after a completed path fetch since the last 101 (SEQ-009); blockNum selects
        # nothing here: the scene holds one DO list per run [decision].
        if not vision_do_list_ready(cycle.machine.state, cycle.family):
            return m.ErrorReply(106, 1008)
        fault = self._fault(106, req.project, cycle.runs)
        if fault:
            return fault
        return m.DoList(106, cycle.do_list)

    # ------------------------------------------------------------------ Mech-Viz
    def _viz_fire(self, event: VizEvent) -> None:
        self._viz.cycle.machine.fire(event)
        self._viz.do_list_ready = viz_do_list_ready_after(event, self._viz.do_list_ready)

    def _viz_fetch_error(self, reply: m.ErrorReply) -> m.ErrorReply:
        self._viz_fire(VizEvent.FETCH_ERROR)      # as _fetch_error, for the Mech-Viz run
        return reply

    def _viz_running(self) -> bool:
        return self._viz.cycle.machine.state in VIZ_RUNNING_STATES

    def _start_viz(self, req: m.StartViz) -> m.Response:
        # Refused before it is accepted (VIZ_START_REFUSALS): the run stays as it was.
        if req.pose_type not in self.profile.viz_pose_types:
            return m.ErrorReply(201, 2012)
        viz = self.scene.viz
        if not viz.auto_load:
            return m.ErrorReply(201, 2014)
        cycle = self._viz.cycle
        cycle.runs += 1
        fault = self._fault(201, None, cycle.runs)
        if fault and fault.status in VIZ_START_REFUSALS:
            return fault                      # a scene's refusal means what the code means
        self._viz.branch_queue.clear()
        self._viz.indexes.clear()
        if fault:
            cycle.discard()
            self._viz_fire(VizEvent.START_FAILED)
            return fault
        result = viz.result_for_run(cycle.runs)
        cycle.open(result.path, result.do_list_64())     # 201 while running restarts the run
        self._viz_fire(VizEvent.START)
        self._set_notify(viz.notify)
        return self._ack(201)

    def _stop_viz(self, req: m.StopViz) -> m.Response:
        fault = self._fault(202, None, self._viz.cycle.runs)
        if fault:
            return fault
        self._viz_fire(VizEvent.STOP)                    # also while idle: 2104 (§4 decision)
        return self._ack(202)

    def _set_branch(self, req: m.SetBranch) -> m.Response:
        if not self._viz_running():
            return m.ErrorReply(203, 2019)
        exits = self.scene.viz.branch_steps.get(req.step)
        if exits is None:
            return m.ErrorReply(203, 2024)
        if not 1 <= req.exit <= exits:
            return m.ErrorReply(203, 2018)
        fault = self._fault(203, None, self._viz.cycle.runs)
        if fault:
            return fault
        self._viz.branch_queue.append((req.step, req.exit - 1))   # exit N selects port N − 1
        self._viz_fire(VizEvent.SET_BRANCH)
        return self._ack(203)

    def _set_index(self, req: m.SetIndex) -> m.Response:
        if not self._viz_running():
            return m.ErrorReply(204, 2028)
        largest = self.scene.viz.index_steps.get(req.step)
        if largest is None:
            return m.ErrorReply(204, 2026)
        if not 1 <= req.index <= largest:
            return m.ErrorReply(204, 2027)
        fault = self._fault(204, None, self._viz.cycle.runs)
        if fault:
            return fault
        self._viz.indexes[req.step] = req.index - 1                # index N sets N − 1
        self._viz_fire(VizEvent.SET_INDEX)
        return self._ack(204)

    def _viz_fetch(self, req: m.GetVizPath | m.GetVizPlanData) -> m.Response:
        cmd = m.command_of(req)
        if isinstance(req, m.GetVizPath) and req.pose_type not in WAYPOINT_POSE_TYPES:   # 205
            return self._viz_fetch_error(m.ErrorReply(205, BAD_VIZ_WAYPOINT_POSE_TYPE))
        if isinstance(req, m.GetVizPlanData) and req.format not in m.VIZ_PLAN_FORMATS:   # 210
            return self._viz_fetch_error(m.ErrorReply(210, BAD_VIZ_WAYPOINT_POSE_TYPE))
        cycle = self._viz.cycle
        if cycle.machine.state not in VIZ_FETCHABLE_STATES or cycle.cursor >= len(cycle.items):
            self._viz_fire(VizEvent.NO_RESULT)
            return m.ErrorReply(cmd, 2022)
        fault = self._fault(cmd, None, cycle.runs)
        if fault:
            return self._viz_fetch_error(fault)
        vm_index = cycle.vm_index()
        start, all_sent, items = self._batch(cycle, cmd)
        self._viz_fire(fetch_event(all_sent, VizEvent))
        if isinstance(req, m.GetVizPath):   # 205
            joints = m.waypoints_are_joints(req)
            return m.PathBatch(205, all_sent, vision_move_position(vm_index, start, self.scene.vm_position),
                               tuple(m.Waypoint(w.pose(joints), w.label, self._eighth(w)) for w in items))
        joints, with_plan = m.VIZ_PLAN_FORMATS[req.format]
        (wp,) = items
        return self._plan_waypoint(210, all_sent, wp, joints, with_plan)

    def _viz_do_list(self, req: m.GetVizDoList) -> m.Response:
        if not self._viz.do_list_ready:
            return m.ErrorReply(206, 2011)
        fault = self._fault(206, None, self._viz.cycle.runs)
        if fault:
            return fault
        return m.DoList(206, self._viz.cycle.do_list)

    def _read_property(self, req: m.ReadProperty) -> m.Response:
        target = self.scene.viz.property_config.reads.get(req.config_id)
        if target is None:                               # unknown, or a write ID
            return m.ErrorReply(207, 3008)
        if target not in self._properties:
            return m.ErrorReply(207, PROPERTY_NOT_READABLE)
        fault = self._fault(207, None, self._viz.cycle.runs)
        if fault:
            return fault
        value = self._properties[target]
        assert not isinstance(value, str)   # a scene that reads a key some line writes as text is refused
        return m.PropertyValue(value)

    def _set_property(self, req: m.SetProperty) -> m.Response:
        lines = self.scene.viz.property_config.writes.get(req.config_id)
        if lines is None:                                # unknown, or a read ID
            return m.ErrorReply(208, 3008)
        fault = self._fault(208, None, self._viz.cycle.runs)
        if fault:
            return fault
        for step, key, value in lines:
            self._properties[(step, key)] = value
        return self._ack(208)

    # ------------------------------------------------------------------- shared
    def _get_notify(self, req: m.GetNotify) -> m.Response:
        pending, self._notify = self._notify, None       # reading clears it
        if pending is None or self.clock.monotonic() - pending[1] >= NOTIFY_LIFETIME_S:
            return m.NotifyMessage(0)
        return m.NotifyMessage(pending[0])

    def _auto_calibrate(self, req: m.AutoCalibrate) -> m.Response:
        points = self.scene.calibration
        if req.calib_status == 2:
            if self._calib.allows(CalibEvent.FAILED_TO_REACH):
                self._calib.fire(CalibEvent.FAILED_TO_REACH)
            return m.ErrorReply(701, 7004)
        if req.calib_status == 0:
            if not points:
                return m.ErrorReply(701, CALIB_NO_POINTS)
            fault = self._fault(701)
            if fault:
                return fault
            self._calib.fire(CalibEvent.START)
            self._calib_next = 1
            return m.CalibrationStep(0, points[0].flange, points[0].joints)
        if req.calib_status != 1 or self._calib.state is not CalibState.MOVING:
            return m.ErrorReply(701, CALIB_PARAMETER_ERROR)
        fault = self._fault(701)
        if fault:
            return fault
        if self._calib_next < len(points):
            point = points[self._calib_next]
            self._calib_next += 1
            self._calib.fire(CalibEvent.REACHED_NEXT)
            return m.CalibrationStep(0, point.flange, point.joints)
        self._calib.fire(CalibEvent.REACHED_LAST)
        # Finished: the pose this 701,1 reports (where the robot stands, at the last point), not zeros,
        # so a program that moves to the reply's pose before reading calibState stays put [decision].
        return m.CalibrationStep(1, req.flange, req.joints)

    def _system_status(self, req: m.GetSystemStatus) -> m.Response:
        fault = self._fault(901)
        if fault:
            return fault
        code = self.profile.system_status_code
        if code != 9100:
            return m.SystemStatus(code)                  # ≤ 1.8: 901,1101
        flags = self.scene.system_status
        return m.SystemStatus(code, int(flags.vision_open), int(flags.viz_open), int(flags.cameras_ok))


# Entries per memo, and the longest request frame remembered (a robot's are < 100 bytes): what one
# scene's robots repeat fits, and whatever peers send, the memos stay within a few MiB.
MEMO_LIMIT = 1024
MEMO_FRAME = 512


def _remember(memo: dict, key: Any, value: Any) -> None:
    if len(memo) >= MEMO_LIMIT:
        memo.clear()
    memo[key] = value
