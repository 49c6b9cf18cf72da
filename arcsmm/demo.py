"""``arcsmm demo``: the main job on embedded defaults.

Starts the simulated vision system in-process on a free loopback port (scene ``demo``),
plays one Mech-Vision and one Mech-Viz cycle with the Python robot client, records the
trace, and prints the conversation. All protocol work is in ``conformance``.
"""
from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass

from .conformance import messages as m
from .conformance import status as st
from .conformance.client import ClientError, RobotClient
from .conformance.server import ServerThread, format_address
from .errors import EXIT_FINDINGS, UsageError
from .serve import build_vision_system, open_trace


@dataclass(frozen=True)
class Step:
    request: bytes
    response: bytes
    note: str


def _describe(response: m.Response) -> str:
    if isinstance(response, m.ErrorReply):
        return f"error {response.status}: {st.meaning(response.status)}"
    if isinstance(response, m.VisionPoints):
        return f"{len(response.points)} vision point(s), all sent = {response.all_sent}"
    if isinstance(response, m.PathBatch):
        return (f"{len(response.waypoints)} waypoint(s), Vision Move at {response.vision_move_pos}, "
                f"all sent = {response.all_sent}")
    if isinstance(response, m.NotifyMessage):
        return f"notify message {response.message}" if response.message else "no notify pending"
    if isinstance(response, m.DoList):
        on = [d for d in response.entries if d >= 0]
        return f"DO list: switch on {on}"
    status = getattr(response, "status", None)
    if status is None:
        from .conformance.catalog import success_code
        status = success_code(m.command_of(response))
    return f"ok ({status}: {st.meaning(status)})" if status else "ok"


def run_conversation(client: RobotClient, scene) -> list[Step]:
    """The demo's two cycles; stops at the first failing reply (and says so)."""
    steps: list[Step] = []

    def send(request: m.Request) -> m.Response:
        ex = client.exchange(request)
        steps.append(Step(ex.request, ex.response, _describe(ex.parsed)))
        return ex.parsed

    def fetch(request: m.Request) -> None:
        for _ in range(50):
            reply = send(request)
            if isinstance(reply, m.ErrorReply) or getattr(reply, "all_sent", 1):
                return

    project = min(p.id for p in scene.projects.values() if not p.path_planning)
    recipes = scene.projects[project].recipes
    if recipes:
        send(m.SwitchRecipe(project, recipes[0]))
    if isinstance(send(m.StartVision(project, 0, 0)), m.Ack):
        send(m.GetNotify())
        fetch(m.GetVisionResult(project))

    viz = scene.viz
    writes = sorted(viz.property_config.writes)
    if writes:
        send(m.SetProperty(writes[0]))
    if isinstance(send(m.StartViz(0)), m.Ack):
        if viz.index_steps:
            step = min(viz.index_steps)
            send(m.SetIndex(step, 1))
        if viz.branch_steps:
            step = min(viz.branch_steps)
            send(m.SetBranch(step, 1))
        fetch(m.GetVizPath(1))
        send(m.GetVizDoList(1 if client.profile.do_list_block else None))
        send(m.StopViz())
    return steps


def render_table(steps: list[Step]) -> str:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="robot <-> vision system", show_lines=False)
    table.add_column("#", justify="right")
    table.add_column("robot -> vision")
    table.add_column("vision -> robot")
    table.add_column("meaning")
    for i, step in enumerate(steps, 1):
        table.add_row(str(i), _clip(step.request), _clip(step.response), step.note)
    console = Console(file=None, width=140, record=True, force_terminal=False)
    with console.capture() as cap:
        console.print(table)
    return cap.get()


def _clip(frame: bytes, width: int = 44) -> str:
    text = frame.decode("ascii", "replace").replace("\r", "\\r")
    return text if len(text) <= width else text[: width - 3] + "..."


def demo_main(args: argparse.Namespace) -> int:
    scene, system = build_vision_system("demo", args.profile)
    trace = None
    thread = ServerThread(system, "127.0.0.1", 0)
    host, port = thread.start()
    endpoint = format_address(host, port)
    try:
        trace = open_trace(args.trace, source="server", profile=args.profile, endpoint=endpoint,
                           max_per_reply=scene.max_per_reply, scene_json=scene.to_json().encode("utf-8"),
                           log_time_ns=time.time_ns())
        thread.attach_trace(trace)
        print(f"simulated vision system (scene demo, profile {args.profile}) on {endpoint}")
        try:
            with RobotClient(host, port, timeout=5.0, profile=args.profile) as client:
                steps = run_conversation(client, scene)
        except ClientError as exc:
            raise UsageError(f"demo conversation failed: {exc}") from None
    finally:
        thread.stop()
        if trace is not None:
            trace.close()
    sys.stdout.write(render_table(steps))
    failed = [s for s in steps if s.note.startswith("error")]
    print(f"{len(steps)} exchanges, {len(failed)} error replies; trace written to {args.trace}")
    print(f"next: arcsmm info {args.trace}")
    return EXIT_FINDINGS if failed else 0
