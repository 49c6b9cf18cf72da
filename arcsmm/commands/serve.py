"""``arcsmm serve``: the simulated vision system as a long-running process.

Loads a scene, builds the reference vision system, serves it (conformance.server), and
records a trace when asked. Exactly one line on stdout when ready; logs on stderr.
"""
from __future__ import annotations

import argparse
import logging
import sys

from ..conformance.net.server import (
    VisionServer,
    format_address,
    is_loopback,
    listen_error,
    run_until_signalled,
)
from ..errors import EXIT_USAGE, UsageError

log = logging.getLogger("arcsmm.serve")


def build_vision_system(scene_ref: str, profile: str):
    """(scene, VisionSystem on the wall clock) for a built-in scene name or a path; SceneError on bad input."""
    from ..conformance.protocol.clock import WallClock
    from ..conformance.scene_files import load_scene
    from ..conformance.vision.system import VisionSystem
    scene = load_scene(scene_ref)
    return scene, VisionSystem(scene, profile=profile, clock=WallClock())


def open_trace(path: str, *, source: str, profile: str, endpoint: str, max_per_reply: int,
               clock: str = "wall", scene_json: bytes | None = None, log_time_ns: int = 0,
               split_size: int | None = None, split_every_s: float | None = None, auto_flush: bool = False):
    """The trace of serve / run: one file, or OUT_0000.mcap, OUT_0001.mcap, ... with a split size
    or period (conformance/trace/split.py); ``auto_flush`` for a caller without a flush timer."""
    from ..conformance.trace.format import TraceMetadata
    from ..conformance.trace.split import open_recording
    writer = open_recording(path, TraceMetadata(source=source, vision_endpoint=endpoint, interface_version=profile,
                                                max_per_reply=str(max_per_reply), clock=clock),
                            split_size=split_size, split_every_s=split_every_s, auto_flush=auto_flush)
    if scene_json is not None:
        writer.attach("scene.json", "application/json", scene_json, log_time_ns)
    return writer


def serve_main(args: argparse.Namespace) -> int:
    if (getattr(args, "split_size", None) or getattr(args, "split_every", None)) and not args.trace:
        raise UsageError("--split-size / --split-every split the --trace file: give --trace OUT.mcap")
    scene, system = build_vision_system(args.scene, args.profile)
    if not is_loopback(args.host):
        log.warning("binding to %s: the simulated vision system is reachable from other hosts", args.host)
    trace = None
    server = VisionServer(system, args.host, args.port, idle_timeout=args.idle_timeout, verbose=args.verbose)

    def ready(bound: tuple[str, int]) -> None:
        nonlocal trace
        endpoint = format_address(*bound)
        if args.trace:
            import time
            trace = open_trace(args.trace, source="server", profile=args.profile, endpoint=endpoint,
                               max_per_reply=scene.max_per_reply, scene_json=scene.to_json().encode("utf-8"),
                               log_time_ns=time.time_ns(), split_size=getattr(args, "split_size", None),
                               split_every_s=getattr(args, "split_every", None))
            server.trace = trace
            server.start_flusher()
        print(f"listening on {endpoint}", flush=True)
        log.info("scene %s, profile %s", args.scene, args.profile)

    try:
        run_until_signalled(server, ready)
    except OSError as exc:
        raise UsageError(listen_error(args.host, args.port, exc)) from None
    finally:
        if trace is not None:
            trace.close()
    if trace is not None:
        from ..conformance.trace.split import describe_paths, gone_paths, written_paths
        gone = gone_paths(trace, args.trace)
        if gone:
            print(f"arcsmm: error: the trace is lost: {describe_paths(gone)} was removed while serving",
                  file=sys.stderr)
            return EXIT_USAGE
        print(f"arcsmm: trace written to {describe_paths(written_paths(trace, args.trace))}", file=sys.stderr)
    return 0
