"""ObservedVision.cycle_of: which source's cycle a request belongs to (protocol.md §3: one cycle per
Mech-Vision project, one for the Mech-Viz run; 601, 701 and 901 belong to none)."""
from __future__ import annotations

import pytest

from arcsmm.conformance.check.observed_vision import ObservedVision
from arcsmm.conformance.protocol import codec

ZEROS = ",".join(["0.0"] * 6)


@pytest.mark.parametrize("frame", [f"201,0,{ZEROS}", "202", "203,1,1", "204,1,1", "205,1", "206,1", "210,1"])
def test_a_mech_viz_request_belongs_to_the_viz_run(frame):
    vision = ObservedVision()
    assert vision.cycle_of(codec.parse_request(frame, "2.2")) is vision.viz


@pytest.mark.parametrize("frame", [f"101,7,0,0,{ZEROS}", "102,7", "103,7,2", "105,7,1", "106,7,1", "110,7",
                                   "111,7,1", "501,7,10.0,20.0,30.0"])
def test_a_project_request_belongs_to_its_projects_cycle(frame):
    vision = ObservedVision()
    cycle = vision.cycle_of(codec.parse_request(frame, "2.2"))
    assert cycle is vision.project(7) and cycle is not vision.viz and cycle is not vision.project(8)


@pytest.mark.parametrize("frame", ["601", f"701,0,{ZEROS},{ZEROS}", "901"])
def test_a_request_of_no_source_belongs_to_no_cycle(frame):
    assert ObservedVision().cycle_of(codec.parse_request(frame, "2.2")) is None
