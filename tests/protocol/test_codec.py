"""The codec: tolerant parsing, strict formatting, typed errors, framing."""
from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.protocol import codec
from arcsmm.conformance.protocol import messages as m
from arcsmm.conformance.protocol.numbers import format_float, parse_float

from ..support.strategies import error_replies, profiles, requests, responses


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_every_request_round_trips(data):
    profile = data.draw(profiles)
    request = data.draw(requests(profile))
    wire = codec.format_request(request, profile)
    assert wire.endswith(b"\r") and wire.count(b"\r") == 1
    assert codec.parse_request(wire, profile) == request


@settings(max_examples=300, deadline=None)
@given(st.data())
def test_every_success_response_round_trips(data):
    profile = data.draw(profiles)
    response, request = data.draw(responses(profile))
    wire = codec.format_response(response, profile, request)
    assert codec.parse_response(wire, profile, request) == response


@settings(max_examples=100, deadline=None)
@given(error_replies())
def test_error_replies_round_trip_as_cmd_comma_code(reply):
    wire = codec.format_response(reply)
    assert wire == f"{reply.cmd},{reply.status}\r".encode()
    assert codec.parse_response(wire) == reply


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=200), profiles)
def test_arbitrary_bytes_give_a_value_or_a_frame_error(data, profile):
    for parse in (codec.parse_request, codec.parse_response):
        try:
            parse(data, profile)
        except codec.FrameError as exc:
            assert exc.code in (3001, 3002)
            assert exc.reply().endswith(b"\r")


def _reference_frames(stream: bytes, max_line: int) -> list[bytes | str]:
    """What protocol.md §1 says a stream holds, by the simplest reading: split at \\r, drop one \\n
    right after a \\r and empty frames, stop at the first line longer than ``max_line``."""
    out: list[bytes | str] = []
    pieces = stream.split(b"\r")
    for n, piece in enumerate(pieces):
        last = n == len(pieces) - 1
        if n > 0 and piece.startswith(b"\n"):
            piece = piece[1:]
        if len(piece) > max_line:
            out.append("oversized")
            return out
        if not last and piece:
            out.append(piece + b"\r")
    return out


@settings(max_examples=200, deadline=None)
@given(st.lists(st.binary(max_size=64), max_size=20), st.integers(min_value=4, max_value=40))
def test_framer_never_raises_and_returns_exactly_the_frames_of_the_stream(chunks, max_line):
    """Every chunking of a stream gives the same frames; after an oversized line nothing more."""
    framer = codec.Framer(max_line=max_line)
    got: list[bytes | str] = []
    for chunk in chunks:
        out = framer.feed(chunk)
        if got and got[-1] == "oversized":
            assert out == []                       # a dead connection yields nothing more
        for frame in out:
            if isinstance(frame, codec.Oversized):
                assert frame is out[-1]
                got.append("oversized")
            else:
                assert frame.endswith(b"\r") and frame.count(b"\r") == 1 and len(frame) > 1
                got.append(frame)
    assert got == _reference_frames(b"".join(chunks), max_line)


_ONE_FRAME = st.binary(max_size=12).map(lambda b: b.replace(b"\r", b"") + b"\r")


@settings(max_examples=200, deadline=None)
@given(st.lists(st.one_of(_ONE_FRAME, _ONE_FRAME, st.binary(max_size=6),
                          st.sampled_from([b"\n", b"\n901\r", b"\r", b"\r\n", b"\n\r"])), max_size=20),
       st.integers(min_value=4, max_value=12))
def test_framer_reads_of_one_whole_frame_each_give_the_frames_of_the_stream(chunks, max_line):
    """A live connection's reads are mostly one whole frame each (the framer's shortcut): still the
    same frames as any other cut of the stream, \\n after \\r and oversized lines included."""
    test_framer_never_raises_and_returns_exactly_the_frames_of_the_stream.hypothesis.inner_test(chunks, max_line)


@pytest.mark.parametrize("text,value", [("-0", 0.0), ("180", 180.0), ("180.0", 180.0), ("95.7806", 95.7806),
                                        ("+12.5", 12.5), ("  -3.25 ", -3.25), (".5", 0.5)])
def test_tolerant_float_parsing(text, value):
    assert parse_float(text) == value


@pytest.mark.parametrize("value,text", [(95.7806, "95.7806"), (180, "180.0"), (-0.0, "0.0"), (-0.5, "-0.5"),
                                        (1e-7, "0.0"), (123456.1234564, "123456.123456"), (1e21, "1" + "0" * 21 + ".0")])
def test_strict_float_formatting(value, text):
    assert format_float(value) == text


@pytest.mark.parametrize("bad", ["nan", "inf", "1e5", "1,5", "", "0x10"])
def test_non_decimal_fields_are_malformed(bad):
    with pytest.raises(codec.MalformedFrame) as err:
        codec.parse_request(f"103,{bad},1\r")
    assert err.value.echo == 103 and err.value.code == 3002


def test_spaces_around_fields_are_tolerated():
    assert codec.parse_request(b"103, 1 ,  2\r") == m.SwitchRecipe(1, 2)


def test_garbage_first_field_is_echoed_as_zero():
    with pytest.raises(codec.MalformedFrame) as err:
        codec.parse_request(b"abc,1\r")
    assert err.value.reply() == b"0,3002\r"


def test_unknown_command_is_3001_with_its_echo():
    with pytest.raises(codec.UnknownCommand) as err:
        codec.parse_request(b"999,1\r")
    assert err.value.reply() == b"999,3001\r"


def test_profile_decides_which_commands_exist():
    assert isinstance(codec.parse_request(b"104\r", "2.2"), m.OtherRequest)
    with pytest.raises(codec.UnknownCommand):
        codec.parse_request(b"104\r", "1.8")
    with pytest.raises(codec.UnknownCommand):
        codec.parse_request(b"502\r", "2.2")


def test_start_vision_pose_length_depends_on_pose_type_and_profile():
    twelve = ",".join(["1.0"] * 12)
    six = ",".join(["1.0"] * 6)
    assert len(codec.parse_request(f"101,1,0,1,{twelve}\r", "2.2").pose) == 12
    assert len(codec.parse_request(f"101,1,0,1,{six}\r", "1.6").pose) == 6
    with pytest.raises(codec.MalformedFrame, match="too many"):
        codec.parse_request(f"101,1,0,1,{twelve}\r", "1.6")
    with pytest.raises(codec.MalformedFrame, match="too few"):
        codec.parse_request("101,1,0,2,1.0,2.0\r", "2.2")


def test_out_of_range_pose_type_still_parses_so_the_server_can_answer_1026():
    request = codec.parse_request("101,1,0,7,1.0,2.0\r")
    assert request.pose_type == 7 and request.pose == (1.0, 2.0)


def test_do_list_request_shape_differs_by_profile():
    assert codec.parse_request(b"106,3\r", "1.8") == m.GetVisionDoList(3, None)
    assert codec.parse_request(b"106,3,2\r", "2.2") == m.GetVisionDoList(3, 2)
    assert codec.format_request(m.GetVizDoList(None), "1.8") == b"206\r"
    with pytest.raises(codec.MalformedFrame):
        codec.parse_request(b"106,3\r", "2.2")


def test_601_ignores_extra_fields():
    assert isinstance(codec.parse_request(b"601,1,2,x\r"), m.GetNotify)


def test_102_batch_layout_matches_the_spec_example():
    reply = m.VisionPoints(0, (m.VisionPoint((412.5, -80.0, 95.0, 180.0, -0.0, 90.0), 2, 0),))
    assert codec.format_response(reply) == b"102,1100,0,1,0,412.5,-80.0,95.0,180.0,0.0,90.0,2,0\r"


def test_210_plan_data_presence_follows_the_request_format():
    custom_only = b"210,2100,1,1,1.0,2.0,3.0,4.0,5.0,6.0,2,0,50,2,7.5,8\r"
    parsed = codec.parse_response(custom_only, request=m.GetVizPlanData(1))
    assert parsed.plan is None and parsed.custom == (7.5, 8)
    with pytest.raises(codec.MalformedFrame):
        codec.parse_response(custom_only, request=m.GetVizPlanData(3))


def test_vision_move_waypoint_may_end_after_its_plan_data():
    plan = ",".join(["0"] * 10 + ["1.0"] * 11)
    parsed = codec.parse_response(f"111,1103,1,1,1.0,2.0,3.0,4.0,5.0,6.0,1,0,50,{plan}\r")
    assert len(parsed.plan) == cat.PLAN_DATA_LEN and parsed.custom == ()


def test_count_that_disagrees_with_what_follows_is_malformed():
    with pytest.raises(codec.MalformedFrame):
        codec.parse_response(b"110,1100,1,3,1.0,2.0,3.0,4.0,5.0,6.0,1,9.0\r")


def test_a_non_success_status_parses_as_an_error_reply_with_extras():
    assert codec.parse_response(b"102,1002\r") == m.ErrorReply(102, 1002)
    assert codec.parse_response(b"102,1002,0\r") == m.ErrorReply(102, 1002, ("0",))


def test_901_layout_per_profile():
    assert codec.parse_response(b"901,1101\r", "1.8") == m.SystemStatus(1101)
    assert codec.parse_response(b"901,9100,1,1,0\r", "2.2") == m.SystemStatus(9100, 1, 1, 0)
    assert codec.format_response(m.SystemStatus(1101), "1.8") == b"901,1101\r"


def test_framer_splits_pipelined_frames_and_drops_lf_after_cr():
    framer = codec.Framer()
    assert framer.feed(b"101,1,0,0,0,0,0,0,0,0\r\n102,1\r") == [b"101,1,0,0,0,0,0,0,0,0\r", b"102,1\r"]
    assert framer.feed(b"\n") == []
    assert framer.feed(b"103,1") == [] and framer.pending == b"103,1"
    assert framer.feed(b",2\r\r") == [b"103,1,2\r"]


def test_framer_flags_an_oversized_line_with_its_echo():
    framer = codec.Framer()
    out = framer.feed(b"102," + b"1" * 5000)
    assert out == [codec.Oversized(102)] and out[0].reply() == b"102,3002\r"
    assert framer.feed(b"101\r") == []


@pytest.mark.parametrize("head, echo", [(b"102,", 102), (b"x,", 0), (b"\xb2,", 0), (b" 102 ,", 102),
                                        (b"1" * 25, 0)])
def test_an_oversized_line_echoes_its_command_as_any_refused_frame(head, echo):
    # protocol.md §1: <cmd or 0>,3002, the first field read as every other refusal reads it.
    assert codec.Framer(max_line=64).feed(head + b"1" * 100) == [codec.Oversized(echo)]


@pytest.mark.parametrize("length, refused", [(4096, False), (4097, True)])
def test_a_request_line_of_4096_bytes_is_the_longest_accepted(length, refused):
    # protocol.md §1: at most 4,096 bytes without the \r; longer is answered 0,3002 (no integer echo).
    line = b"9" * length
    for chunks in ([line + b"\r"], [line, b"\r"]):             # one read, and the terminator apart
        framer = codec.Framer()
        out = [frame for chunk in chunks for frame in framer.feed(chunk)]
        assert out == ([codec.Oversized(0)] if refused else [line + b"\r"])


def test_a_line_feed_after_a_terminator_that_ended_the_last_read_is_dropped():
    framer = codec.Framer()
    assert framer.feed(b"101\r") == [b"101\r"]
    assert framer.feed(b"\n102\r") == [b"102\r"]
    assert framer.feed(b"103\r\r") == [b"103\r"]         # and an empty frame after it


def test_frame_annotation():
    assert codec.frame_annotation(b"102,1100,1,0,0\r", "response") == (102, 1100)
    assert codec.frame_annotation(b"601,1001\r", "response") == (601, None)
    assert codec.frame_annotation(b"102,1\r", "request") == (102, None)
    assert codec.frame_annotation(b"abc\r", "response") == (None, None)
    # trace-format.md: a frame that is not ASCII is stored as b64, with no text to parse: null.
    assert codec.frame_annotation(b"102,1100,\xe9\r", "response") == (None, None)


@pytest.mark.parametrize("text,value", [("50", 50), ("12.5", 12.5), ("-3", -3), ("50.0", 50.0)])
def test_207_value_is_a_number_int_without_a_decimal_point_else_float(text, value):
    parsed = codec.parse_response(f"207,2109,{text}\r")
    assert parsed == m.PropertyValue(value) and type(parsed.value) is type(value)
    assert codec.format_response(parsed) == f"207,2109,{text}\r".encode()


def test_207_value_that_is_not_a_number_is_malformed():
    with pytest.raises(codec.MalformedFrame, match="decimal number"):
        codec.parse_response(b"207,2109,fast\r")


P6 = "1.0,2.0,3.0,4.0,5.0,6.0"


@pytest.mark.parametrize("profile", ["1.6", "1.8"])
def test_a_speed_eighth_value_is_a_number(profile):
    parsed = codec.parse_response(f"102,1100,1,2,0,{P6},1,12.5,{P6},2,100\r", profile)
    assert [p.eighth for p in parsed.points] == [12.5, 100] and type(parsed.points[1].eighth) is int
    assert codec.format_response(parsed, profile) == f"102,1100,1,2,0,{P6},1,12.5,{P6},2,100\r".encode()
    assert codec.parse_response(f"205,2100,1,1,0,{P6},0,12.5\r", profile).waypoints[0].eighth == 12.5


@pytest.mark.parametrize("profile", ["2.1", "2.2"])
def test_a_tool_id_eighth_value_stays_an_integer(profile):
    assert codec.parse_response(f"102,1100,1,1,0,{P6},1,3\r", profile).points[0].eighth == 3
    with pytest.raises(codec.MalformedFrame, match="not an integer"):
        codec.parse_response(f"102,1100,1,1,0,{P6},1,12.5\r", profile)


@pytest.mark.parametrize("profile", list(cat.PROFILES))
def test_111_and_210_speed_is_a_number_and_tool_id_an_integer(profile):
    assert codec.parse_response(f"111,1103,1,0,{P6},2,-1,12.5\r", profile).speed == 12.5
    assert codec.parse_response(f"210,2100,1,0,{P6},2,-1,12.5\r", profile, m.GetVizPlanData(2)).speed == 12.5
    with pytest.raises(codec.MalformedFrame, match="not an integer"):
        codec.parse_response(f"111,1103,1,0,{P6},2,0.5,12\r", profile)


@settings(max_examples=60, deadline=None)
@given(st.data())
def test_speed_values_round_trip(data):
    # The catalogue's own strategy draws ints and 6-decimal floats for every "num" field (speed included).
    from ..support.strategies import value_of
    profile = data.draw(st.sampled_from([cat.PROFILES["1.6"], cat.PROFILES["1.8"]]))
    speed = data.draw(value_of("num"))
    point = m.VisionPoint((1.0, 2.0, 3.0, 4.0, 5.0, 6.0), 1, speed)
    reply = m.VisionPoints(1, (point,))
    assert codec.parse_response(codec.format_response(reply, profile), profile) == reply
    plan = m.PlanWaypoint(111, 1, 0, (1.0,) * 6, 1, 0, speed)
    assert codec.parse_response(codec.format_response(plan, profile), profile) == plan


# ------------------------------------------------------- a run of values read in one pass
def test_a_bad_value_in_a_run_is_named_by_its_position():
    # take_run reads a vector in one pass; a value that does not read is named as field by field.
    frame = "102,1100,1,1,0,1.0,2.0,3.0,x,5.0,6.0,1,0"
    with pytest.raises(codec.MalformedFrame) as caught:
        codec.parse_response(frame, "2.2")
    assert "[3]" in str(caught.value) and caught.value.position == 8


def test_every_message_class_names_its_command_once():
    # command_of asks the class's CMD first: a class holding a cmd field as well would be misread.
    import dataclasses
    classes = [c for c in vars(m).values() if isinstance(c, type) and dataclasses.is_dataclass(c)]
    with_code = [c for c in classes if hasattr(c, "CMD") or "cmd" in {f.name for f in dataclasses.fields(c)}]
    assert len(with_code) > 30
    for cls in with_code:
        has_field = "cmd" in {f.name for f in dataclasses.fields(cls)}
        assert hasattr(cls, "CMD") != has_field, cls
    assert m.command_of(m.GetVizPlanData(3)) == 210 and m.command_of(m.ErrorReply(102, 1003)) == 102


def test_a_response_to_a_command_the_catalogue_lacks_keeps_every_field_after_the_code():
    assert codec.parse_response("999,3001,7") == m.OtherResponse(999, ("3001", "7"))


def test_a_start_of_pose_type_0_sends_six_zeros_by_default():
    # protocol.md §4 / rules.md VAL-002: the pose sent with 101 / 201 pose type 0 is six zeros.
    assert codec.format_request(m.StartVision(1, 0, 0)) == b"101,1,0,0,0.0,0.0,0.0,0.0,0.0,0.0\r"
    assert codec.format_request(m.StartViz(0)) == b"201,0,0.0,0.0,0.0,0.0,0.0,0.0\r"


def test_a_control_character_is_refused_unless_the_read_is_tolerant():
    # protocol.md §1: no control character inside a message; a recorded frame that breaks FRM-001 is
    # read tolerantly by the checker, never by default.
    with pytest.raises(codec.MalformedFrame, match="control character"):
        codec.parse_request(b"102,\x011\r", "2.2")
    assert codec.parse_request(b"102,\x011\r", "2.2", tolerant=True) == m.GetVisionResult(1)


@pytest.mark.parametrize("frame, echo", [
    (b"102,\x011\r", 102), (b"1x2,\x011\r", 0), (b"\x01,1\r", 0),          # a control character
    (b"102,\xe9\r", 102), (b"\xe9102,1\r", 0), (b"1\xb2,1\r", 0), (b"102\xff\r", 0),   # a byte not ASCII
])
def test_a_refused_frame_echoes_its_command(frame, echo):
    # protocol.md §1: the reply echoes the command code when the first field is one, else 0.
    # (0xB2 is a superscript two in Latin-1: a digit to str.isdigit, never to the interface.)
    with pytest.raises(codec.MalformedFrame) as refused:
        codec.parse_request(frame, "2.2")
    assert refused.value.echo == echo and refused.value.reply() == f"{echo},3002\r".encode()


@pytest.mark.parametrize("frame, position", [
    (b"abc,1\r", 0), (b"999,1\r", 0),                       # the command code, not one / unknown
    (b"102,1,2\r", 2), (b"102\r", 1), (b"102,x\r", 1),      # one field too many, missing, bad
])
def test_a_refused_request_names_the_field_at_fault(frame, position):
    # Fields are numbered from 0, the command code (FrameError.position, shown as "(field N)").
    with pytest.raises(codec.FrameError) as refused:
        codec.parse_request(frame, "2.2")
    assert refused.value.position == position and str(refused.value).endswith(f"(field {position})")


@pytest.mark.parametrize("frame, position", [(b"102\r", 1), (b"102,x\r", 1), (b"102,1100,1,1\r", 4)])   # reserved, missing
def test_a_refused_response_names_the_field_at_fault(frame, position):
    with pytest.raises(codec.MalformedFrame) as refused:
        codec.parse_response(frame, "2.2")
    assert refused.value.position == position


def test_a_response_is_read_strictly_unless_the_read_is_tolerant():
    with pytest.raises(codec.MalformedFrame, match="control character"):
        codec.parse_response(b"103,1107\x01\r", "2.2")
    with pytest.raises(codec.MalformedFrame, match="not ASCII"):
        codec.parse_response(b"103,1107\xe9\r", "2.2")
    assert codec.parse_response(b"103,1107\x01\r", "2.2", tolerant=True) == m.Ack(103, 1107)


def test_a_request_of_a_command_without_a_layout_keeps_every_field_after_the_code():
    # 104 is catalogued, not modelled (profile 2.2): its fields are kept as text, none lost.
    assert codec.parse_request(b"104,1, 2\r", "2.2") == m.OtherRequest(104, ("1", "2"))


def test_a_success_response_of_a_command_without_a_layout_keeps_its_fields():
    # 200 (trigger Mech-Viz and fetch, one-shot) has no modelled layout: its fields are kept as text.
    assert codec.parse_response("200,2100,1,2", "2.2") == m.OtherResponse(200, ("2100", "1", "2"))


def test_the_codes_a_malformed_or_unknown_request_is_answered_with():
    # protocol.md §1: "abc elsewhere -> <cmd>,3002; an unknown code -> <cmd>,3001".
    assert codec.MalformedFrame("x", 0).code == 3002 and codec.UnknownCommand("x", 0).code == 3001
