"""AUBO's script protocol and the guide's script shape (conformance/arcs/script_protocol.py)."""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.conformance.arcs.lua_compile import compile_error
from arcsmm.conformance.arcs.runtime import ArcsRuntime
from arcsmm.conformance.arcs.script_protocol import (SCRIPT_END, ScriptError, ScriptFramer, frame_script,
                                                     has_script_shape, script_shape)
from arcsmm.conformance.protocol.clock import SimulatedClock

PLAIN = "local _ENV = require('aubo').sched.select_robot(1)\ntextmsg('hello')\n"


@pytest.mark.parametrize("text, shaped", [
    ("return function(api)\n  textmsg('x')\nend\n", True),
    ("-- header\n--[[ long\ncomment ]]\n\nreturn function (api) end", True),
    ("return   function(a, b) end", True),
    (PLAIN, False),
    ("local f = function(api) end\nreturn f", False),
    ("-- return function(api)\nprint(1)", False),
])
def test_the_guides_shape_is_recognised(text, shaped):
    assert has_script_shape(text) is shaped


def test_a_plain_program_is_wrapped_its_header_kept_in_front_and_runs_the_same():
    program = "-- header line\n--\n" + PLAIN
    shaped = script_shape(program)
    assert shaped.startswith("-- header line\n--\nreturn function(api)\n") and shaped.endswith("\nend\n")
    assert has_script_shape(shaped) and script_shape(shaped) == shaped
    assert compile_error(shaped, "s.lua") is None
    outcome = ArcsRuntime(clock=SimulatedClock()).run(shaped, entry_point=True)
    assert outcome.status == "completed" and [e["args"] for e in outcome.events] == [["hello"]]


def test_an_entry_point_run_of_a_chunk_that_returns_no_function_is_an_error_naming_the_shape():
    outcome = ArcsRuntime(clock=SimulatedClock()).run(PLAIN, entry_point=True)
    assert outcome.status == "error" and "return function(api) ... end" in outcome.message


def test_a_crlf_program_with_blank_lines_is_framed_with_lf_line_ends_and_one_terminator():
    crlf = "-- saved on Windows\r\n\r\nlocal x = 1\r\n\r\n\r\ntextmsg(tostring(x))\r\n"
    data = frame_script(crlf)
    assert data.endswith(SCRIPT_END) and data.count(SCRIPT_END) == 1 and b"\r" not in data[:-4]
    assert data[:-4].decode() == "-- saved on Windows\n\nlocal x = 1\n\n\ntextmsg(tostring(x))\n"


@settings(max_examples=200, deadline=None)
@given(st.lists(st.sampled_from(["a", " ", "\r", "\n", "\r\n", "--", "x = 1"]), max_size=30))
def test_framing_never_sends_a_terminator_inside_the_script(parts):
    data = frame_script("".join(parts))
    assert data.find(SCRIPT_END) == len(data) - len(SCRIPT_END)


def test_the_framer_cuts_scripts_across_reads_and_bounds_what_it_holds():
    framer = ScriptFramer(limit=100)
    stream = frame_script("a = 1") + frame_script("b = 2\n")
    got = []
    for i in range(len(stream)):
        got += framer.feed(stream[i:i + 1])
    assert got == [b"a = 1", b"b = 2\n"] and framer.pending == 0
    with pytest.raises(ScriptError, match="longer than 100 bytes"):
        framer.feed(b"x" * 101)
    assert framer.pending == 0
