"""mm_arcs.lua: the one float formatter equals the Python wire format; tolerant parsing; units."""
from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.conformance.protocol.numbers import format_float
from arcsmm.conformance.arcs.runtime import ArcsRuntime

from ..support.mm_harness import library_module, run_mm
from ..support.scripted_peer import ScriptedPeer


@pytest.fixture(scope="module")
def mm():
    return library_module()


@settings(max_examples=300, deadline=None)
@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False))
def test_lua_format_float_equals_python_format_float(mm, value):
    assert mm.format_float(value) == format_float(value)


@settings(max_examples=100, deadline=None)
@given(st.integers(min_value=-10**6, max_value=10**6), st.integers(min_value=0, max_value=6))
def test_lua_format_float_on_short_decimals(mm, mantissa, exponent):
    value = mantissa / 10**exponent
    assert mm.format_float(value) == format_float(value)


@pytest.mark.parametrize("value,text", [
    (1e-7, "0.0"), (-1e-7, "0.0"), (-0.0, "0.0"), (0, "0.0"), (180, "180.0"), (95.7806, "95.7806"),
    (-0.5, "-0.5"), (1e-6, "0.000001"), (123456.0000004, "123456.0"), (1e15, "1000000000000000.0"),
    (-2.5e-4, "-0.00025"),
])
def test_format_float_examples(mm, value, text):
    assert mm.format_float(value) == text


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf])
def test_format_float_refuses_non_finite(mm, value):
    assert mm.format_float(value) is None


def test_format_int_writes_bare_integers(mm):
    assert [mm.format_int(v) for v in (3, 3.0, -7, 2.5, -2.5)] == ["3", "3", "-7", "3", "-3"]


@pytest.mark.parametrize("text,value", [(" +1.5 ", 1.5), ("-0", 0.0), ("180", 180.0), (".5", 0.5), ("7.", 7.0)])
def test_parse_float_is_tolerant(mm, text, value):
    assert mm.parse_float(text) == value


@pytest.mark.parametrize("text", ["1e3", "nan", "inf", "0x10", "", "1,5", "--1"])
def test_parse_float_refuses_non_decimal_text(mm, text):
    assert mm.parse_float(text) is None


def test_non_finite_pose_value_is_never_sent():
    with ScriptedPeer(["101,1102"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 3, {0/0, 1, 2, 3, 4, 5})")
    assert peer.requests == []
    assert (run.last_call()["g_mm_status"], run.last_call()["error"]) == (3099, "parse")


JOINT_SETS = [
    [0.0, 0.0, 0.0, math.pi, 0.0, 0.0],
    [1.234567, -0.5, 2.0, -3.1, 1.2, -1.5707],
    [-2.0, 1.0, -1.0, 0.0001, -0.0000001, 3.14159],
]


@pytest.mark.parametrize("joints", JOINT_SETS)
def test_current_position_is_sent_in_degrees_and_mm(joints):
    with ScriptedPeer(["101,1102"]) as peer:
        run = run_mm(peer, "mm_start_vision(1, 0, 1)", initial_joints=joints)
    fields = peer.requests[0].split(",")
    assert len(fields) == 16
    sent = [float(f) for f in fields[4:]]
    state = {e["name"]: e["result"] for e in run.outcome.events if e["kind"] == "state"}
    expect_joints = [math.degrees(q) for q in state["getJointPositions"]]
    flange = state["getToolPose"]
    expect_flange = [v * 1000 for v in flange[:3]] + [math.degrees(a) for a in flange[3:]]
    assert sent[:6] == pytest.approx(expect_joints, abs=1e-6)
    assert sent[6:] == pytest.approx(expect_flange, abs=1e-6)
    assert all("e" not in f.lower() for f in fields)


def test_mm_deg_to_arcs_helper_converts_one_way():
    runtime = ArcsRuntime()
    runtime.run('MM = require("mm_arcs")\nPOSE = MM.mm_deg_to_arcs({412.5, -80.0, 95.0, 180.0, 0.0, 90.0})')
    pose = runtime.lua_eval("POSE")
    assert list(pose.values()) == pytest.approx([0.4125, -0.08, 0.095, math.pi, 0.0, math.pi / 2])
