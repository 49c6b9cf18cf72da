"""STS rules at their edges (docs/spec/rules.md; codes in protocol.md §6).

Expected findings are written here by hand from each rule's sentence, never produced by the
checker: the limit itself passes, one step past it fails, on both sides.
"""
from __future__ import annotations

import pytest

from arcsmm.conformance.vision.scene import parse_scene

from ..support.in_memory import check_conversation, check_steps
from ..support.rule_cases import ZEROS, START, VIZ_START, verdicts, poses

DO_LIST = ",".join(["-1"] * 64)
JOINTS = "0.0,-10.0,90.0,-10.0,90.0,0.0"


def all_verdicts(conversation, rules, profile: str = "2.2", scene=None) -> dict[str, list[str]]:
    """The verdicts of each of ``rules`` for the conversation (one connection), in order."""
    found = check_conversation(conversation, profile=profile, scene=scene)
    return {rule: [f.verdict for f in found if f.rule == rule] for rule in rules}


def across_connections(exchanges, rule: str, scene=None) -> list[str]:
    """The verdicts of ``rule`` for ``(conn, request, response)`` exchanges in file order, on
    several connections (tests/support/in_memory.py check_steps)."""
    return [f.verdict for f in check_steps(exchanges, scene=scene) if f.rule == rule]


# ---------------------------------------------------------------------------------------- STS-001
# "A response whose status lies in a success range (1100–1199, 2100–2199, 7100–7199, 9100) carries
# its command's success code (1102 for 101, 1100 for 102/110, 1103 for 105/111, 1106, 1107, 1108,
# 2100 for 205/210, 2102, 2103, 2104, 2105, 2106, 2108, 2109, 7101, 1101 or 9100 for 901 per
# profile). 601 carries no status."
# Each command's own code (the layouts of protocol.md §4, profile 2.2), and the same command
# answered with another success code of the same range.
WP = f"{JOINTS},0,0"                                    # one 105/205 waypoint: p1..p6, label, 8th
SUCCESS = [
    # request,                   its success response,                          another success code
    (f"101,1,0,0,{ZEROS}",       "101,1102",                                    "101,1100"),
    ("102,1",                    f"102,1100,1,1,0,{poses(1)}",                  "102,1102"),
    ("103,1,2",                  "103,1107",                                    "103,1108"),
    ("105,1,1",                  f"105,1103,1,1,0,{WP}",                        "105,1100"),
    ("106,1,1",                  f"106,1106,{DO_LIST}",                         "106,1103"),
    ("110,1",                    "110,1100,1,0,100.0,0.0,300.0,180.0,0.0,0.0,1", "110,1103"),
    ("111,1,1",                  f"111,1103,1,0,{JOINTS},1,0,100",              "111,1100"),
    ("501,1,100.0,100.0,100.0",  "501,1108",                                    "501,1107"),
    (f"201,0,{ZEROS}",           "201,2103",                                    "201,2104"),
    ("202",                      "202,2104",                                    "202,2103"),
    ("203,1,1",                  "203,2105",                                    "203,2106"),
    ("204,1,1",                  "204,2106",                                    "204,2105"),
    ("205,1",                    f"205,2100,1,1,0,{WP}",                        "205,2102"),
    ("206,1",                    f"206,2102,{DO_LIST}",                         "206,2100"),
    ("207,2",                    "207,2109,50",                                 "207,2108"),
    ("208,1",                    "208,2108",                                    "208,2109"),
    ("210,1",                    f"210,2100,1,0,{JOINTS},1,0,100",              "210,2103"),
    (f"701,0,{ZEROS},{ZEROS}",   f"701,7101,0,{ZEROS},{ZEROS}",                 "701,7100"),
    ("901",                      "901,9100,1,1,1",                              "901,1101"),
]


@pytest.mark.parametrize("request_, success, _other", SUCCESS, ids=[s[0].split(",")[0] for s in SUCCESS])
def test_sts_001_each_command_carries_its_success_code(request_, success, _other):
    assert verdicts([(request_, success)], "STS-001") == []


@pytest.mark.parametrize("request_, _success, other", SUCCESS, ids=[s[0].split(",")[0] for s in SUCCESS])
def test_sts_001_another_success_code_of_the_range_fails(request_, _success, other):
    assert verdicts([(request_, other)], "STS-001") == ["FAIL"]


@pytest.mark.parametrize("request_, response, expected", [
    # a success code of another range is still in a success range
    (f"101,1,0,0,{ZEROS}", "101,2103", ["FAIL"]),
    ("205,1", "205,1100", ["FAIL"]),
    ("901", "901,7101", ["FAIL"]),
    (f"701,0,{ZEROS},{ZEROS}", "701,9100", ["FAIL"]),
    (f"101,1,0,0,{ZEROS}", "101,1101", ["FAIL"]),      # 1101 is 901's (profiles <= 1.8), not 101's
])
def test_sts_001_a_success_code_of_another_range(request_, response, expected):
    assert verdicts([(request_, response)], "STS-001") == expected


# The ends of each success range: inside, the command's own code is required (FAIL when it is not);
# one step outside, the status is no success code and STS-002 judges it, not STS-001 (1099, 2099 and
# 7099 lie in error ranges but are no code protocol.md §6 defines: "an error code the profile defines").
@pytest.mark.parametrize("request_, response, sts_001, sts_002", [
    ("102,1", f"102,1100,1,1,0,{poses(1)}", [], []),   # 1100: the low end, 102's own code
    (f"101,1,0,0,{ZEROS}", "101,1100", ["FAIL"], []),  # 1100 for 101
    (f"101,1,0,0,{ZEROS}", "101,1199", ["FAIL"], []),  # 1199: the high end
    (f"101,1,0,0,{ZEROS}", "101,1099", [], ["FAIL"]),  # 1099: in the error range, no code §6 defines
    (f"101,1,0,0,{ZEROS}", "101,1200", [], ["FAIL"]),  # 1200: outside every range
    (f"101,1,0,0,{ZEROS}", "101,1053", [], []),        # 1053: a Mech-Vision error code
    ("205,1", f"205,2100,1,1,0,{WP}", [], []),          # 2100: the low end, 205's own code
    (f"201,0,{ZEROS}", "201,2100", ["FAIL"], []),      # 2100 for 201
    (f"201,0,{ZEROS}", "201,2199", ["FAIL"], []),      # 2199: the high end
    (f"201,0,{ZEROS}", "201,2099", [], ["FAIL"]),      # 2099: likewise
    (f"201,0,{ZEROS}", "201,2047", [], []),            # 2047: a Mech-Viz error code
    (f"201,0,{ZEROS}", "201,2200", [], ["FAIL"]),      # 2200
    (f"701,0,{ZEROS},{ZEROS}", "701,7100", ["FAIL"], []),   # 7100: the low end, not 701's 7101
    (f"701,0,{ZEROS},{ZEROS}", "701,7199", ["FAIL"], []),   # 7199: the high end
    (f"701,0,{ZEROS},{ZEROS}", "701,7099", [], ["FAIL"]),   # 7099: likewise
    (f"701,0,{ZEROS},{ZEROS}", "701,7004", [], []),         # 7004: a calibration error code
    (f"701,0,{ZEROS},{ZEROS}", "701,7200", [], ["FAIL"]),   # 7200
    ("901", "901,9100,1,1,1", [], []),                       # 9100 itself
    (f"101,1,0,0,{ZEROS}", "101,9100", ["FAIL"], []),       # 9100 for 101
    ("901", "901,9099", [], ["FAIL"]),                       # just below 9100: no success code
    ("901", "901,9101", [], ["FAIL"]),                       # just above
])
def test_sts_001_the_ends_of_the_success_ranges(request_, response, sts_001, sts_002):
    assert all_verdicts([(request_, response)], ["STS-001", "STS-002"]) == {"STS-001": sts_001, "STS-002": sts_002}


# 901: 1101 in profiles <= 1.8, 9100 in >= 2.1 (protocol.md §7).
@pytest.mark.parametrize("profile, response, expected", [
    ("1.6", "901,1101", []), ("1.8", "901,1101", []),
    ("1.6", "901,9100,1,1,1", ["FAIL"]), ("1.8", "901,9100,1,1,1", ["FAIL"]),
    ("2.1", "901,9100,1,1,1", []), ("2.2", "901,9100,1,1,1", []),
    ("2.1", "901,1101", ["FAIL"]), ("2.2", "901,1101", ["FAIL"]),
])
def test_sts_001_the_system_status_per_profile(profile, response, expected):
    assert verdicts([("901", response)], "STS-001", profile=profile) == expected


# "601 carries no status": its field after the echo is the notify message, whatever its value.
@pytest.mark.parametrize("response", ["601,0", "601,1001", "601,1100", "601,1102", "601,2100", "601,9100"])
def test_sts_001_a_notify_reply_carries_no_status(response):
    assert verdicts([START, ("601", response)], "STS-001") == []


# ---------------------------------------------------------------------------------------- STS-002
# "Every other status is an error code the profile defines, from a range its command may use:
# Mech-Vision commands 1001–1099, 6001–6199 (project-defined) or 3001–3096; Mech-Viz commands
# 2001–2099 or 3001–3096; 701 7001–7099 or 3001–3096. 3097–3099 are robot-local and never on the wire."
@pytest.mark.parametrize("status, expected", [
    (1001, []), (1053, []), (6001, []), (6199, []), (3001, []), (3008, []),
    (6200, ["FAIL"]), (3097, ["FAIL"]), (3099, ["FAIL"]), (2001, ["FAIL"]), (7001, ["FAIL"]),
    (1004, ["FAIL"]), (3009, ["FAIL"]), (3096, ["FAIL"]),     # in a range, but no code the profile defines
    (6000, ["FAIL"]),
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


# [decision] (protocol/status.py) 901 answers in Mech-Vision's ranges, as its success code 1101 is
# Mech-Vision's, but with no project's code: the system status belongs to no project.
@pytest.mark.parametrize("status, expected", [
    (1001, []), (1053, []), (3006, []),
    (6001, ["FAIL"]), (2001, ["FAIL"]), (7001, ["FAIL"]), (3097, ["FAIL"]),
])
def test_sts_002_the_system_status_command(status, expected):
    assert verdicts([("901", f"901,{status}")], "STS-002") == expected


# ---------------------------------------------------------------------------------------- STS-003
# "An error response is exactly `<cmd>,<code>`." (SHOULD: NON_STRICT) Precedence 4: STS-003, not
# FRM-006, judges the shape of an error response.
@pytest.mark.parametrize("exchange, expected", [
    (("102,1", "102,1020"), []),                            # zero extra fields
    (("102,1", "102,1020,0"), ["NON_STRICT"]),              # one extra field
    (("102,1", "102,1020,0,0,0"), ["NON_STRICT"]),          # several: still one response, one finding
    (("102,1", "102,1020,"), ["NON_STRICT"]),               # an empty extra field (FRM-002's too)
    (("102,1", "102,3002,1"), ["NON_STRICT"]),              # a communication-component error
    (("102,1", "102,6001,1"), ["NON_STRICT"]),              # a project-defined error
    (("205,1", "205,2022"), []),
    (("205,1", "205,2022,1"), ["NON_STRICT"]),              # a Mech-Viz error
    ((f"701,0,{ZEROS},{ZEROS}", "701,7004"), []),
    ((f"701,0,{ZEROS},{ZEROS}", f"701,7004,0,{ZEROS},{ZEROS}"), ["NON_STRICT"]),   # 701's error
    (("901", "901,3006"), []),
    (("901", "901,3006,1,1,1"), ["NON_STRICT"]),            # 901's error with its success layout's flags
])
def test_sts_003_an_error_response_is_command_and_code(exchange, expected):
    assert verdicts([exchange], "STS-003") == expected


@pytest.mark.parametrize("exchange", [
    ("102,1", "102,1020,0"), ("205,1", "205,2022,1,0,0"), ("901", "901,3006,1,1,1"),
])
def test_sts_003_over_frm_006_for_an_error_response(exchange):
    assert all_verdicts([exchange], ["STS-003", "FRM-006"]) == {"STS-003": ["NON_STRICT"], "FRM-006": []}


@pytest.mark.parametrize("exchange", [
    (f"101,1,0,0,{ZEROS}", "101,1102,0"),                   # a success response with an extra field
    ("601", "601,0,5"),                                     # 601 carries no status: never an error
])
def test_sts_003_judges_no_other_response(exchange):
    assert verdicts([exchange], "STS-003") == []


# ---------------------------------------------------------------------------------------- STS-004
# "Where the scene is known (a `scene.json` attachment, `replay --against`, `certify`), the status
# equals the one the reference model gives for that request." Precedence 4: STS-001 over STS-004.
# The scene, by hand: what the reference model answers follows from it and protocol.md §3/§6.
SCENE = parse_scene("""
name: sts-004
projects:
  1: {output: vision_points, results: {objects: [{pose: [800, 0, 120, 1, 0, 0, 0], label: 1}]}}
  2: {output: vision_points, results: {objects: []}}            # never a result: 1002
  3:                                                            # 102 on it: 1016
    output: path_planning
    results: {path: [{joints: [0, -10, 90, -10, 90, 0], tcp: [400, 0, 500, 180, 0, 180]}]}
  4: {output: vision_points, results: {objects: []}}            # its 101 fails: 1023 (below)
viz:
  auto_load: true
  results: {path: [{joints: [0, -10, 90, -10, 90, 0], tcp: [400, 0, 500, 180, 0, 180]}]}
  branch_steps: {1: 2}                                          # step 1, exits 1..2
errors:
  - {command: 101, project: 4, status: 1023}
""", "sts-004")
START_2 = (f"101,2,0,0,{ZEROS}", "101,1102")
START_3 = (f"101,3,0,0,{ZEROS}", "101,1102")
RESULT_1 = ("102,1", f"102,1100,1,1,0,{poses(1)}")

REFERENCE = [
    # before,          request,               the model's status: right reply, a wrong one
    ([],               "102,1",               "102,1020", "102,1002"),     # never started: 1020
    ([START],          "102,1",               RESULT_1[1], "102,1002"),    # a result: 1100
    ([START_2],        "102,2",               "102,1002", "102,1020"),     # started, no result: 1002
    ([START, RESULT_1], "102,1",              "102,1002", "102,1020"),     # nothing left: 1002
    ([START_3],        "102,3",               "102,1016", "102,1002"),     # a path-planning project
    ([],               f"101,9,0,0,{ZEROS}",  "101,1011", "101,1102"),     # unknown project
    ([],               f"101,4,0,0,{ZEROS}",  "101,1023", "101,1102"),     # the injected error
    ([],               f"101,1,0,0,{ZEROS}",  "101,1102", "101,1023"),
    ([],               "103,1,2",             "103,1013", "103,1107"),     # no recipes configured
    ([],               "205,1",               "205,2022", f"205,2100,1,1,0,{WP}"),   # Viz never started
    ([VIZ_START],      "205,1",               f"205,2100,1,1,0,{WP}", "205,2022"),
    ([],               "203,1,1",             "203,2019", "203,2105"),     # Viz not running
    ([VIZ_START],      "203,1,2",             "203,2105", "203,2018"),     # exit 2 of 2
    ([VIZ_START],      "203,1,3",             "203,2018", "203,2105"),     # exit 3 of 2
    ([],               "901",                 "901,9100,1,1,1", "901,3006"),
]


@pytest.mark.parametrize("before, request_, right, _wrong", REFERENCE)
def test_sts_004_the_reference_models_status_passes(before, request_, right, _wrong):
    assert all_verdicts([*before, (request_, right)], ["STS-004"], scene=SCENE) == {"STS-004": []}


@pytest.mark.parametrize("before, request_, _right, wrong", REFERENCE)
def test_sts_004_another_status_fails(before, request_, _right, wrong):
    assert all_verdicts([*before, (request_, wrong)], ["STS-004"], scene=SCENE) == {"STS-004": ["FAIL"]}


@pytest.mark.parametrize("conversation", [
    [START, ("102,1", "102,1103")],          # the model gives 1100; 1103 is 105's code
    [("102,1", "102,1102")],                 # the model gives 1020; 1102 is 101's code
    [(f"101,9,0,0,{ZEROS}", "101,1100")],    # the model gives 1011; 1100 is no code of 101's
])
def test_sts_004_a_wrong_success_code_is_sts_001_alone(conversation):
    found = all_verdicts(conversation, ["STS-001", "STS-004"], scene=SCENE)
    assert found["STS-004"] == [] and found["STS-001"] == ["FAIL"]


@pytest.mark.parametrize("reply, expected", [("102,3002", []), ("102,1011", ["FAIL"])])
def test_sts_004_a_request_that_does_not_parse_is_answered_as_the_model_answers_its_bytes(reply, expected):
    # protocol.md §1: a malformed field is answered `<cmd>,3002`; the model is asked with the frame.
    assert all_verdicts([START, ("102,1.0", reply)], ["STS-004"], scene=SCENE) == {"STS-004": expected}


def test_sts_004_the_model_state_is_shared_by_connections():
    # 101 on connection 1, 102 on connection 2: the model has a result (1100), not "not started".
    assert across_connections([(1, *START), (2, *RESULT_1)], "STS-004", scene=SCENE) == []
    assert across_connections([(1, *START), (2, "102,1", "102,1020")], "STS-004", scene=SCENE) == ["FAIL"]


def test_sts_004_a_scene_without_viz_has_no_auto_load_project():
    scene = parse_scene("name: no-viz\nprojects: {}\n", "no-viz")
    assert all_verdicts([(f"201,0,{ZEROS}", "201,2014")], ["STS-004"], scene=scene) == {"STS-004": []}
    assert all_verdicts([VIZ_START], ["STS-004"], scene=scene) == {"STS-004": ["FAIL"]}


def test_sts_004_without_a_scene_nothing_fails():
    # "Where the scene is known": without one there is no reference status to compare with; the
    # sentence does not say whether that is no finding or INAPPLICABLE, so either passes here.
    assert verdicts([("102,1", "102,1002")], "STS-004") in ([], ["INAPPLICABLE"])


# ---------------------------------------------------------------------------------------- STS-005
# "After a failed 101, the robot sends no fetch (102/105/110/111/106) for that project until a later
# 101 for it succeeds." Precedence 2: STS-005 over SEQ-001 / SEQ-009. State is the vision system's:
# a 101 on one connection counts for every other (rules.md, above the tables).
FAILED = (f"101,1,0,0,{ZEROS}", "101,1023")
FETCHES = {
    "102": ("102,1", "102,1002"), "105": ("105,1,1", "105,1002"), "110": ("110,1", "110,1002"),
    "111": ("111,1,1", "111,1002"), "106": ("106,1,1", "106,1008"),
}


@pytest.mark.parametrize("fetch", list(FETCHES))
def test_sts_005_each_fetch_after_a_failed_start_fails(fetch):
    assert verdicts([FAILED, FETCHES[fetch]], "STS-005") == ["FAIL"]


@pytest.mark.parametrize("fetch", list(FETCHES))
def test_sts_005_each_fetch_after_a_successful_start_passes(fetch):
    assert verdicts([START, FETCHES[fetch]], "STS-005") == []


@pytest.mark.parametrize("between, expected", [
    ([], ["FAIL"]),
    ([START], []),                                          # a later 101 for it succeeds
    ([FAILED], ["FAIL"]),                                   # a later 101 that fails too
    ([START, FAILED], ["FAIL"]),                            # succeeded, then failed again
    ([START_2], ["FAIL"]),                                  # a 101 for another project succeeds
    ([(f"101,1,0,0,{ZEROS}", "101,1011")], ["FAIL"]),       # any error code is a failed 101
    ([("103,1,2", "103,1107"), ("501,1,100.0,100.0,100.0", "501,1108"), ("601", "601,0")], ["FAIL"]),
])
def test_sts_005_until_a_later_start_for_it_succeeds(between, expected):
    assert verdicts([FAILED, *between, ("102,1", "102,1002")], "STS-005") == expected


def test_sts_005_each_fetch_sent_is_one_finding():
    assert verdicts([FAILED, ("102,1", "102,1002"), ("102,1", "102,1002")], "STS-005") == ["FAIL", "FAIL"]


@pytest.mark.parametrize("after, expected", [
    ([START_2, ("102,2", f"102,1100,1,1,0,{poses(1)}")], []),    # another project, started
    ([("102,2", "102,1020")], []),                            # another project, never started: SEQ-001's
    ([("103,1,2", "103,1107")], []),                          # no fetch
    ([("501,1,100.0,100.0,100.0", "501,1108")], []),
    ([("601", "601,0")], []),
])
def test_sts_005_judges_only_fetches_for_that_project(after, expected):
    assert verdicts([FAILED, *after], "STS-005") == expected


@pytest.mark.parametrize("fetch, other", [("102", "SEQ-001"), ("105", "SEQ-001"), ("110", "SEQ-001"),
                                          ("111", "SEQ-001"), ("106", "SEQ-009")])
def test_sts_005_over_the_sequence_rules(fetch, other):
    assert all_verdicts([FAILED, FETCHES[fetch]], ["STS-005", other]) == {"STS-005": ["FAIL"], other: []}


def test_sts_005_a_do_list_after_a_completed_path_then_a_failed_start():
    # 106 followed a completed 105 of the previous cycle; the failed 101 in between forbids it.
    path = ("105,1,1", f"105,1103,1,1,0,{WP}")
    assert verdicts([START, path, FAILED, FETCHES["106"]], "STS-005") == ["FAIL"]
    assert verdicts([START, path, FETCHES["106"]], "STS-005") == []


@pytest.mark.parametrize("exchanges, expected", [
    ([(1, *FAILED), (2, "102,1", "102,1002")], ["FAIL"]),                    # failed on 1, fetch on 2
    ([(1, *FAILED), (2, *START), (1, "102,1", "102,1100,1,1,0," + poses(1))], []),  # succeeded on 2
    ([(1, *START), (2, *FAILED), (1, "102,1", "102,1002")], ["FAIL"]),       # failed on 2 after 1's success
])
def test_sts_005_across_connections(exchanges, expected):
    assert across_connections(exchanges, "STS-005") == expected


# ---------------------------------------------------------------------------------------- STS-006
# "After a failed 201, the robot sends no 203/204/205/206/210 until a later 201 succeeds."
# Precedence 2: STS-006 over SEQ-006 / SEQ-008 / SEQ-009. State is the vision system's.
VIZ_FAILED = (f"201,0,{ZEROS}", "201,2014")
VIZ_COMMANDS = {
    "203": ("203,1,1", "203,2019"), "204": ("204,1,1", "204,2028"), "205": ("205,1", "205,2022"),
    "206": ("206,1", "206,2011"), "210": ("210,1", "210,2022"),
}


@pytest.mark.parametrize("command", list(VIZ_COMMANDS))
def test_sts_006_each_command_after_a_failed_start_fails(command):
    assert verdicts([VIZ_FAILED, VIZ_COMMANDS[command]], "STS-006") == ["FAIL"]


@pytest.mark.parametrize("command", list(VIZ_COMMANDS))
def test_sts_006_each_command_after_a_successful_start_passes(command):
    assert verdicts([VIZ_START, VIZ_COMMANDS[command]], "STS-006") == []


@pytest.mark.parametrize("between, expected", [
    ([], ["FAIL"]),
    ([VIZ_START], []),                                      # a later 201 succeeds
    ([VIZ_FAILED], ["FAIL"]),                               # a later 201 that fails too
    ([VIZ_START, VIZ_FAILED], ["FAIL"]),                    # succeeded, then failed again
    ([(f"201,0,{ZEROS}", "201,2012")], ["FAIL"]),           # any error code is a failed 201
    ([("202", "202,2104")], ["FAIL"]),                      # a 202 is no successful 201
    ([START], ["FAIL"]),                                    # a Mech-Vision start is not a 201
    ([("207,2", "207,2109,50"), ("208,1", "208,2108"), ("601", "601,0")], ["FAIL"]),
])
def test_sts_006_until_a_later_start_succeeds(between, expected):
    assert verdicts([VIZ_FAILED, *between, ("205,1", "205,2022")], "STS-006") == expected


def test_sts_006_each_command_sent_is_one_finding():
    assert verdicts([VIZ_FAILED, ("205,1", "205,2022"), ("204,1,1", "204,2028")], "STS-006") == ["FAIL", "FAIL"]


@pytest.mark.parametrize("after", [
    [("202", "202,2104")], [("207,2", "207,2109,50")], [("208,1", "208,2108")], [("601", "601,0")],
    [START, ("102,1", f"102,1100,1,1,0,{poses(1)}")],       # Mech-Vision is another source
])
def test_sts_006_judges_only_the_viz_commands_it_names(after):
    assert verdicts([VIZ_FAILED, *after], "STS-006") == []


def test_sts_006_a_failed_101_is_not_a_failed_201():
    assert all_verdicts([FAILED, VIZ_START, ("205,1", f"205,2100,1,1,0,{WP}")],
                        ["STS-005", "STS-006"]) == {"STS-005": [], "STS-006": []}


@pytest.mark.parametrize("command, other", [("203", "SEQ-006"), ("204", "SEQ-006"), ("205", "SEQ-008"),
                                            ("210", "SEQ-008"), ("206", "SEQ-009")])
def test_sts_006_over_the_sequence_rules(command, other):
    assert all_verdicts([VIZ_FAILED, VIZ_COMMANDS[command]], ["STS-006", other]) == {"STS-006": ["FAIL"], other: []}


@pytest.mark.parametrize("exchanges, expected", [
    ([(1, *VIZ_FAILED), (2, "205,1", "205,2022")], ["FAIL"]),
    ([(1, *VIZ_FAILED), (2, *VIZ_START), (1, "205,1", f"205,2100,1,1,0,{WP}")], []),
    ([(1, *VIZ_START), (2, *VIZ_FAILED), (1, "203,1,1", "203,2019")], ["FAIL"]),
])
def test_sts_006_across_connections(exchanges, expected):
    assert across_connections(exchanges, "STS-006") == expected
