"""Shared fixtures: the simulated vision system on a free loopback port; Hypothesis profiles.

Hypothesis runs derandomized and without an example database by default (profile ``ci``), so every
clone runs exactly the examples CI ran, and a failure found once is not replayed from a local
``.hypothesis/`` folder that CI never had. ``python -m pytest --hypothesis-profile thorough`` runs
random examples, more of them where a test sets no count, and keeps what it finds (a nightly run).
"""
from __future__ import annotations

import pytest
from hypothesis import settings

settings.register_profile("ci", derandomize=True, database=None, print_blob=True)
settings.register_profile("thorough", derandomize=False, max_examples=1000, print_blob=True)
settings.load_profile("ci")

from arcsmm.conformance.scene_files import load_scene
from arcsmm.conformance.net.server import ServerThread
from arcsmm.conformance.vision.system import VisionSystem
from arcsmm.conformance.arcs.variants import PRESETS
from arcsmm.conformance.protocol.clock import WallClock


@pytest.fixture(params=list(PRESETS))
def controller(request):
    """Each controller variant of the simulated ARCS runtime (arcs-api.md §3), one test run each."""
    return PRESETS[request.param]


@pytest.fixture
def serve_scene():
    """Start ``VisionSystem(scene, profile, clock=WallClock())`` on 127.0.0.1:<free port>; returns (host, port)."""
    threads: list[ServerThread] = []

    def start(scene: str = "certification", profile: str = "2.2", **kwargs):
        thread = ServerThread(VisionSystem(load_scene(scene), profile=profile, clock=WallClock()), "127.0.0.1", 0, **kwargs)
        threads.append(thread)
        return thread.start()

    yield start
    for thread in threads:
        thread.stop()
