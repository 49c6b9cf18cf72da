"""The command catalogue's shape the codec leans on: a command is modelled with its request class
and layout and its response class and layout all four, or catalogued with none of them
(protocol/codec.py asserts the pair it reads once it has seen one of them set)."""
from __future__ import annotations

import dataclasses

import pytest

from arcsmm.conformance.protocol import messages as m
from arcsmm.conformance.protocol import catalog as cat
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
