"""The command catalogue's shape the codec leans on: a command is modelled with its request class
and layout and its response class and layout all four, or catalogued with none of them
(protocol/codec.py asserts the pair it reads once it has seen one of them set)."""
from __future__ import annotations

import dataclasses

import pytest

from arcsmm.conformance.protocol import messages as m
from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.protocol import codec
from arcsmm.conformance.protocol.catalog import COMMANDS


@pytest.mark.parametrize("code", sorted(COMMANDS))
def test_a_command_is_modelled_whole_or_not_at_all(code):
    spec = COMMANDS[code]
    parts = {"request": spec.request, "request_layout": spec.request_layout,
             "response": spec.response, "response_layout": spec.response_layout}
    set_ = {name for name, value in parts.items() if value is not None}
    assert set_ in (set(), set(parts)), f"{code}: only {sorted(set_)} set"
    assert spec.modelled == bool(set_)


@pytest.mark.parametrize("code", sorted(c for c, spec in COMMANDS.items() if spec.modelled and spec.status_field))
def test_a_modelled_command_with_a_status_field_has_a_success_code(code):
    # format_response writes the success code when the typed response holds no status of its own.
    assert COMMANDS[code].success or code == 901


def test_the_fetch_results_are_one_list_and_every_fetch_command_answers_one():
    from typing import get_args
    assert m.FETCH_RESULTS == get_args(m.FetchResult)
    assert {cat.COMMANDS[cmd].response for cmd in cat.FETCH_COMMANDS} == set(m.FETCH_RESULTS)
    assert all("all_sent" in (m.field_names(cls) or ()) for cls in m.FETCH_RESULTS)


def test_the_project_requests_are_one_list():
    # messages.ProjectRequest (the type) and PROJECT_REQUESTS (the isinstance tuple) name the same
    # classes, and each has the project ID the name promises.
    from typing import get_args
    assert m.PROJECT_REQUESTS == get_args(m.ProjectRequest)
    assert all("project" in {f.name for f in dataclasses.fields(cls)} for cls in m.PROJECT_REQUESTS)


# protocol.md §4's command tables and §7's profile table, written out by hand.
_CORE = {101, 102, 103, 105, 106, 110, 111, 501, 201, 202, 203, 204, 205, 206, 207, 208, 210, 601, 701, 901}
_ONE_SHOT_2X = {100, 104, 200, 503, 504, 505, 506, 507}
PROFILE_TABLE = {
    #        8th        101 types       201 types  P after type 1  blockNum  901   commands
    "1.6": ("speed", {0, 1, 2}, {0, 1, 2}, 6, False, 1101, _CORE | {502}),
    "1.8": ("speed", {0, 1, 2, 3}, {0, 1, 2}, 12, False, 1101, _CORE | {502}),
    "2.1": ("tool_id", {0, 1, 2, 3}, {0, 1, 2}, 12, True, 9100, _CORE | _ONE_SHOT_2X),
    "2.2": ("tool_id", {0, 1, 2, 3}, {0, 1, 2}, 12, True, 9100, _CORE | _ONE_SHOT_2X),
}


@pytest.mark.parametrize("name", sorted(PROFILE_TABLE))
def test_each_profile_is_the_row_of_protocol_md_section_7(name):
    eighth, vision_types, viz_types, current_len, block, status, commands = PROFILE_TABLE[name]
    profile = cat.get_profile(name)
    assert (profile.name, profile.eighth, profile.vision_pose_types, profile.viz_pose_types) == \
        (name, eighth, vision_types, viz_types)
    assert (profile.current_position_len, profile.do_list_block, profile.system_status_code) == \
        (current_len, block, status)
    assert profile.commands == commands


def test_the_profiles_are_the_four_of_section_7_and_2_2_is_the_default():
    assert sorted(cat.PROFILES) == sorted(PROFILE_TABLE)
    assert cat.get_profile(None).name == "2.2"


def test_the_bounds_the_protocol_decides():
    # protocol.md §1 (a request line of 4,096 bytes without its \r), §3 (20 points per reply by
    # default, up to 30), §8 (a fetch ends after 50 replies of 102/105/205, 1,000 of 110/111/210).
    assert (cat.MAX_LINE_BYTES, cat.BATCH_FETCH_CAP, cat.SINGLE_FETCH_CAP) == (4096, 50, 1000)
    assert (cat.DEFAULT_MAX_PER_REPLY, cat.MAX_PER_REPLY_LIMIT) == (20, 30)


# protocol.md §4 (104's 1104 and the decision for 100 / 200 / 503-507) and §7 (502's 2107).
@pytest.mark.parametrize("profile, cmd, success", [
    ("2.2", 100, 1100), ("2.2", 104, 1104), ("2.2", 200, 2100), ("1.8", 502, 2107),
    *[("2.2", cmd, None) for cmd in (503, 504, 505, 506, 507)],
])
def test_an_unmodelled_command_is_read_as_a_success_only_with_its_own_code(profile, cmd, success):
    for code in (1100, 1104, 2100, 2107):
        reply = codec.parse_response(f"{cmd},{code},1", profile)
        if code == success:
            assert reply == m.OtherResponse(cmd, (str(code), "1")), (cmd, code)
        else:
            assert reply == m.ErrorReply(cmd, code, ("1",)), (cmd, code)
