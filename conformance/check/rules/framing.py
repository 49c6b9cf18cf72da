"""FRM rules: framing, field syntax, pairing and field counts (protocol.md §1, rules.md FRM-001..009).

Also where frames become typed requests/responses (through the codec), so that each framing
observation is reported once and later rules read a tolerant, parsed view. No state of its own
beyond what the engine passes in.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from collections import deque

from ...protocol import catalog as cat
from ...protocol import codec
from ...protocol import messages as m
from ...protocol.framing import clipped, show_frame
from ...protocol.numbers import are_plain_numbers, first_int, is_float_text, is_int_text
from ...trace.records import FrameRecord
from ..context import Exchange, RuleContext

_WHITESPACE = re.compile(r"\s")    # a cheap test before FRM-008 looks field by field

_INTEGER_WORDS = ("is not an integer", "negative count")

# Rules every frame, request or response gives something to judge.
_FRAME_RULES = ("FRM-001", "FRM-008", "FRM-002")
_COMMAND_RULES = ("FRM-007", "FRM-005")     # a request whose command code is an integer
_ECHO_RULES = ("FRM-003", "FRM-004")         # a response to a request with an integer command


def read_frame(rec: FrameRecord) -> tuple[list[str], int | None, bool]:
    """The frame's fields read tolerantly (its terminator and any other control character removed),
    its command code (None when the first field is not an integer), and whether it is clean: plain
    numbers and one ``\\r``, so that FRM-001, FRM-002 and FRM-008 have nothing to find. Judges nothing
    (:func:`judge_frame` does), so the trace rules may read the same fields first."""
    data: bytes = rec.data
    fields, plain = codec.split_frame(data, tolerant=True)   # read as the codec reads it
    cmd = first_int(fields)
    return fields, cmd, plain and cmd is not None and not rec.partial and data.endswith(b"\r")


def is_empty_frame(rec: FrameRecord, fields: list[str]) -> bool:
    """An extra ``\\r`` (perhaps after a ``\\n``): a terminated frame with nothing in it but
    control characters. It is no message: protocol.md §1 has a reader ignore it, so it is neither
    a request to answer nor a response to pair (FRM-001 reports it)."""
    return not rec.partial and fields == [""]


def judge_frame(ctx: RuleContext, rec: FrameRecord, fields: list[str], cmd: int | None, clean: bool) -> None:
    """FRM-001, FRM-008 and FRM-002's field syntax of a frame :func:`read_frame` read."""
    ctx.judged(*_FRAME_RULES)
    if clean:
        return
    data: bytes = rec.data
    if is_empty_frame(rec, fields):
        ctx.report("FRM-001", rec, "exactly one \\r ending each message",
                   f"{show_frame(data)} (an empty frame: one \\r too many; a reader ignores it)")
        return
    body = data[:-1] if data.endswith(b"\r") and not rec.partial else data
    if rec.partial or not data.endswith(b"\r"):
        # Precedence 6: bytes that arrived without \r are FRM-001 (nothing at all is FRM-003).
        if rec.partial and rec.raw.get("overlong") is True:
            # The explanation first: the frame is 64 KB, and a finding shows its first 600 characters.
            ctx.report("FRM-001", rec, "a message ending with \\r",
                       f"no terminator within the {len(data)} bytes the recorder keeps of a frame (an overlong "
                       f"message; its rest was relayed, not recorded): {show_frame(data)}")
        else:
            ctx.report("FRM-001", rec, "a message ending with \\r", f"{show_frame(data)} (no terminator)")
    elif codec.CONTROL_BYTES.search(body):
        ctx.report("FRM-001", rec, "no control characters inside a message", show_frame(data))
    text = ",".join(fields)
    if _WHITESPACE.search(text) and any(f != f.strip() for f in fields):
        ctx.report("FRM-008", rec, "no spaces around fields", show_frame(data))
    if cmd is not None and are_plain_numbers(text):
        return          # every field a plain decimal number: nothing for FRM-002 to find
    for position, value in enumerate(fields):
        if _exempt(rec.direction, cmd, position):
            continue
        if position == 0 and not is_int_text(value) or not is_float_text(value):
            kind = "an integer command code" if position == 0 else "a decimal number"
            ctx.report("FRM-002", rec, f"field {position} {kind}",
                       f"{clipped(repr(value.strip()), 120)} in {show_frame(data)}")
            _mark_syntax(ctx)
            break


def _exempt(direction: str, cmd: int | None, position: int) -> bool:
    # [decision] 601's extra request fields are ignored by the server (protocol.md §4): not judged.
    # (207's value is a number like every other reply field: judged.)
    return direction == "request" and cmd == 601 and position >= 1


@dataclass
class _FramingState:
    syntax_bad_at: int = -1      # file index of the last frame FRM-002 already reported
    # Requests repeat byte for byte (a cycle sends the same fetch again and again): a request frame
    # parsed once is not parsed again. Bounded: short frames only, emptied when full (flat memory).
    parsed: dict[bytes, m.Request] = field(default_factory=dict)


MAX_PARSED_REQUESTS = 256
MAX_PARSED_REQUEST_BYTES = 512     # every request of the catalogue is far shorter


def _mark_syntax(ctx: RuleContext) -> None:
    # FRM-002 already reported for this frame: the codec's error on the same field is not new.
    ctx.state("framing", _FramingState).syntax_bad_at = ctx.index


def _syntax_reported(ctx: RuleContext) -> bool:
    return ctx.state("framing", _FramingState).syntax_bad_at == ctx.index


def on_request(ctx: RuleContext, ex: Exchange, pending: deque[Exchange]) -> None:
    """FRM-009 (pipelining), FRM-007, FRM-005 / FRM-002 via the codec; sets ``ex.request``."""
    rec = ex.req
    ctx.judged("FRM-009")
    if pending:
        earlier = pending[-1]
        ctx.report("FRM-009", rec, f"no request while {show_frame(earlier.req.data)} is unanswered on "
                   f"connection {ex.conn}", show_frame(rec.data), exchange=ex)
    if ex.cmd is None:
        return   # FRM-002 said it: a first field that is not an integer (the echo is 0)
    ctx.judged(*_COMMAND_RULES)
    parsed = ctx.state("framing", _FramingState).parsed
    ex.request = parsed.get(rec.data)   # the same bytes (a whole frame, not cut) read to the same fields
    if ex.request is not None:
        return
    try:
        ex.request = codec.parse_request(rec.data, ctx.profile, tolerant=True)
    except codec.UnknownCommand:
        ctx.report("FRM-007", rec, f"a command profile {ctx.profile.name} defines", show_frame(rec.data), exchange=ex)
    except codec.FrameError as exc:
        if any(word in str(exc) for word in _INTEGER_WORDS) or "decimal number" in str(exc):
            if not _syntax_reported(ctx):
                ctx.report("FRM-002", rec, "integer fields without decimal point or exponent",
                           f"{exc} in {show_frame(rec.data)}", exchange=ex)
        else:
            layout = cat.COMMANDS[ex.cmd].name
            ctx.report("FRM-005", rec, f"the field count of the {ex.cmd} ({layout}) layout for profile "
                       f"{ctx.profile.name}", f"{exc}: {show_frame(rec.data)}", exchange=ex)
    else:
        if len(rec.data) <= MAX_PARSED_REQUEST_BYTES:
            if len(parsed) >= MAX_PARSED_REQUESTS:
                parsed.clear()
            parsed[rec.data] = ex.request


def unsolicited(ctx: RuleContext, rec: FrameRecord) -> None:
    ctx.judged("FRM-003")
    ctx.report("FRM-003", rec, f"no message without a request on connection {rec.conn}",
               f"unsolicited {show_frame(rec.data)}")


def unanswered(ctx: RuleContext, ex: Exchange, why: str) -> None:
    ctx.judged("FRM-003")
    ctx.report("FRM-003", ex.req, f"one response to {show_frame(ex.req.data)}", f"none before {why}",
               side="vision", index=ex.req_index, exchange=ex)


def on_response(ctx: RuleContext, ex: Exchange) -> bool:
    """FRM-003 (pairing) and FRM-004 (echo). False when the echo is wrong."""
    if ex.cmd is None:
        ctx.judged("FRM-003")
        return ex.resp_cmd is not None   # FRM-004 not judged: the echo of a garbage request is 0
    ctx.judged(*_ECHO_RULES)
    if ex.resp_cmd is not None and ex.resp_cmd != ex.cmd:
        assert ex.resp is not None   # the response rules run once it arrived (Exchange.answer)
        ctx.report("FRM-004", ex.resp, f"a response echoing {ex.cmd}", show_frame(ex.resp.data), exchange=ex)
        return False
    return ex.resp_cmd is not None


def parse_response(ctx: RuleContext, ex: Exchange) -> None:
    """The response as a typed event; FRM-006 for a success response of the wrong shape."""
    rec = ex.resp
    assert rec is not None   # the response rules run once it arrived (Exchange.answer)
    spec = cat.COMMANDS.get(ex.resp_cmd) if ex.resp_cmd is not None else None
    try:
        ex.response = codec.parse_response(rec.data, ctx.profile, ex.request, tolerant=True)
    except codec.FrameError as exc:
        text = str(exc)
        if ex.claimed & {"IDX-007", "IDX-008", "IDX-010"}:
            return   # precedence 3: the count rule already said it; the codec stumbles on the same fields
        if any(word in text for word in _INTEGER_WORDS) or "decimal number" in text or "status:" in text:
            if not _syntax_reported(ctx) and "FRM-002" not in ex.claimed:
                ctx.report("FRM-002", rec, "integer fields without decimal point or exponent",
                           f"{exc} in {show_frame(rec.data)}", exchange=ex)
            return
        if spec is not None and spec.status_field and len(ex.resp_fields) < 2:
            ctx.report("FRM-006", rec, f"{ex.resp_cmd},<status>...", show_frame(rec.data), exchange=ex)
            return
        ctx.judged("FRM-006")
        ctx.report("FRM-006", rec, f"the field count of the {ex.resp_cmd} success layout", f"{exc}: "
                   f"{show_frame(rec.data)}", exchange=ex)
        return
    if isinstance(ex.response, m.ErrorReply) or isinstance(ex.response, m.OtherResponse):
        return
    ctx.judged("FRM-006")
