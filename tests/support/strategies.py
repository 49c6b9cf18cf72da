"""Hypothesis strategies for every request and response the catalogue can produce.

Built by walking the catalogue's layouts, so a command added there is covered here
without a new strategy; values are ones the strict formatter writes exactly.
"""
from __future__ import annotations

import dataclasses

from hypothesis import strategies as st

from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.protocol import codec
from arcsmm.conformance.protocol import messages as m
from arcsmm.conformance.protocol.catalog import Count, Field, Items, LayoutContext, Rest, Vector, When

wire_floats = st.integers(-10**11, 10**11).map(lambda n: n / 10**6)   # exactly 6 decimals
wire_ints = st.integers(-1000, 100000)
tokens = st.from_regex(r"[A-Za-z0-9_.-]{1,8}", fullmatch=True)


def value_of(kind: str):
    if kind == "int":
        return wire_ints
    if kind == "float":
        return wire_floats
    if kind == "num":
        return st.one_of(wire_ints, wire_floats)
    return tokens


@st.composite
def layout_values(draw, layout: tuple, ctx: LayoutContext, attrs: dict | None = None) -> dict:
    attrs = {} if attrs is None else attrs
    for el in layout:
        if isinstance(el, Field):
            if el.name in ("pose_type",) and ctx.request is None:
                attrs[el.name] = draw(st.integers(0, 3))
            elif el.name in ("all_sent", "is_vision_move"):
                attrs[el.name] = draw(st.integers(0, 1))
            elif el.name == "reserved":
                attrs[el.name] = 0
            else:
                attrs[el.name] = draw(value_of(el.kind))
        elif isinstance(el, Count):
            continue
        elif isinstance(el, Vector):
            length = el.length(attrs, ctx) if callable(el.length) else el.length
            length = 6 if length is None else length
            attrs[el.name] = tuple(draw(st.lists(value_of(el.kind), min_size=length, max_size=length)))
        elif isinstance(el, Items):
            items = draw(st.lists(layout_values(el.item, ctx, {}), min_size=0, max_size=4))
            attrs[el.name] = tuple(el.factory(**it) for it in items)
        elif isinstance(el, Rest):
            attrs[el.name] = tuple(draw(st.lists(value_of(el.kind), max_size=6)))
        elif isinstance(el, When):
            if el.test(attrs, ctx):
                draw(layout_values(el.body, ctx, attrs))
            else:
                attrs.update(el.otherwise)
    return attrs


@st.composite
def requests(draw, profile: cat.Profile):
    codes = sorted(c for c in profile.commands if cat.COMMANDS[c].modelled)
    spec = cat.COMMANDS[draw(st.sampled_from(codes))]
    # a modelled command has both request type and layout (tests/protocol/test_catalog.py)
    assert spec.request_layout is not None and spec.request is not None
    ctx = LayoutContext(profile)
    attrs = draw(layout_values(spec.request_layout, ctx))
    if spec.code == 101:
        attrs["pose_type"] = draw(st.sampled_from(sorted(profile.vision_pose_types)))
        n = profile.current_position_len if attrs["pose_type"] == 1 else 6
        attrs["pose"] = tuple(draw(st.lists(wire_floats, min_size=n, max_size=n)))
    if spec.code == 201:
        attrs["pose_type"] = draw(st.sampled_from(sorted(profile.viz_pose_types)))
        n = 12 if attrs["pose_type"] == 1 else 6
        attrs["pose"] = tuple(draw(st.lists(wire_floats, min_size=n, max_size=n)))
    if spec.code == 601:
        attrs["ignored"] = ()
    return spec.request(**attrs)


@st.composite
def responses(draw, profile: cat.Profile):
    """A success response of any modelled command, with the request it answers."""
    codes = sorted(c for c in profile.commands if cat.COMMANDS[c].modelled)
    spec = cat.COMMANDS[draw(st.sampled_from(codes))]
    request = draw(requests(profile).filter(lambda r: m.command_of(r) == spec.code)) if spec.code == 210 else None
    status = spec.success_code(profile)
    # a modelled command has both response type and layout (tests/protocol/test_catalog.py)
    assert spec.response_layout is not None and spec.response is not None
    ctx = LayoutContext(profile, request, status)
    attrs = draw(layout_values(spec.response_layout, ctx))
    names = {f.name for f in dataclasses.fields(spec.response)}
    if "cmd" in names:
        attrs["cmd"] = spec.code
    if "status" in names:
        attrs["status"] = status
    return spec.response(**attrs), request


@st.composite
def error_replies(draw):
    cmd = draw(st.sampled_from(sorted(c for c in cat.COMMANDS if c != 601)))
    spec = cat.COMMANDS[cmd]
    code = draw(st.integers(1001, 9999).filter(lambda c: c not in spec.success))
    return m.ErrorReply(cmd, code)


profiles = st.sampled_from(list(cat.PROFILES.values()))


MUTATIONS = ["", "1.5", "-0", "+7", " 3", "x", ".5", "5.", "-", "1e3", "00", "-12.0"]


@st.composite
def mutated_frames(draw):
    """A valid request or response, then fields replaced, dropped or added (so counts, integer
    fields holding decimals, spaces and garbage all meet every path of the codec). Gives the frame,
    the parse function for it, the profile and the extra arguments (the request a response answers)."""
    profile = draw(profiles)
    if draw(st.booleans()):
        request = draw(requests(profile))
        wire, parse, extra = codec.format_request(request, profile), codec.parse_request, ()
    else:
        response, request = draw(responses(profile))
        wire, parse = codec.format_response(response, profile, request), codec.parse_response
        extra = (request,) if draw(st.booleans()) else ()
    fields = wire[:-1].decode().split(",")
    for _ in range(draw(st.integers(0, 3))):
        where = draw(st.integers(1, max(1, len(fields))))
        action = draw(st.sampled_from(["replace", "drop", "insert"]))
        if action == "drop" and len(fields) > 1:
            del fields[min(where, len(fields) - 1)]
        elif action == "insert":
            fields.insert(where, draw(st.sampled_from(MUTATIONS)))
        elif where < len(fields):
            fields[where] = draw(st.sampled_from(MUTATIONS))
    return (",".join(fields) + "\r").encode(), parse, profile, extra
