"""STS rules at their edges (docs/spec/rules.md; codes in protocol.md §6).

Expected findings are written here by hand from each rule's sentence, never produced by the
checker: the limit itself passes, one step past it fails, on both sides.
"""
from __future__ import annotations

import pytest

from ..support.rule_cases import ZEROS, START, VIZ_START, verdicts


# ---------------------------------------------------------------------------------------- STS-002
# "Every other status is an error code the profile defines, from a range its command may use:
# Mech-Vision commands 1001–1099, 6001–6199 (project-defined) or 3001–3096; Mech-Viz commands
# 2001–2099 or 3001–3096; 701 7001–7099 or 3001–3096. 3097–3099 are robot-local and never on the wire."
@pytest.mark.parametrize("status, expected", [
    (1001, []), (1053, []), (6001, []), (6199, []), (3001, []), (3008, []),
    (6200, ["FAIL"]), (3097, ["FAIL"]), (3099, ["FAIL"]), (2001, ["FAIL"]), (7001, ["FAIL"]),
])
def test_sts_002_a_mech_vision_command(status, expected):
    assert verdicts([START, ("102,1", f"102,{status}")], "STS-002") == expected


@pytest.mark.parametrize("status, expected", [
    (2001, []), (2047, []), (3001, []), (3008, []),
    (3097, ["FAIL"]), (3098, ["FAIL"]), (1002, ["FAIL"]), (7001, ["FAIL"]),
])
def test_sts_002_a_mech_viz_command(status, expected):
    assert verdicts([VIZ_START, ("205,1", f"205,{status}")], "STS-002") == expected


@pytest.mark.parametrize("status, expected", [
    (7001, []), (7004, []), (3001, []), (3097, ["FAIL"]), (2001, ["FAIL"]), (1001, ["FAIL"]),
])
def test_sts_002_the_calibration_command(status, expected):
    assert verdicts([(f"701,0,{ZEROS},{ZEROS}", f"701,{status}")], "STS-002") == expected
