"""Controller variants: one reading of each ARCS behaviour that AUBO's public documents leave open.

docs/spec/arcs-api.md §3 lists what the catalogue and the SDK headers do not say (what socketOpen
returns, whether a read with nothing pending clears the variable, whether socketHasConnected
exists, ...). The simulated runtime offers every reading; a program or the mm_* library must work
under each of them, because any one may be the controller it meets. A ``ControllerVariant`` fixes one
reading per open point; ``PRESETS`` are the named combinations `--controller` takes, chosen so that
every reading of every point occurs in at least one of them (a test checks it).
"""
from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any, Literal, get_args, get_type_hints

DEFAULT_VARIANT = "strict"
ALL = "all"
# The one ARCS function some controllers lack altogether (has_connected="absent", SDK 0.25): a
# call of it there is a call of nil, which stops the program.
HAS_CONNECTED = "socketHasConnected"


@dataclass(frozen=True)
class ControllerVariant:
    """One controller's answers to the open points of arcs-api.md §3 (and one more, see docs)."""

    name: str
    # §3.1: socketOpen / socketSendString return nothing — or 0 on success and -1 on failure.
    returns: Literal["nil", "code"] = "nil"
    # §3.2: socketOpen to an unreachable host: nothing visible (reads stay empty, sends vanish),
    # a return of -1, or a Lua error.
    open_failure: Literal["silent", "code", "error"] = "silent"
    # §3.3: socketReadString with nothing pending keeps the variable's old text, or sets it to "".
    empty_read: Literal["keep", "clear"] = "keep"
    # §3.4 / §3.5: socketHasConnected absent (SDK 0.25); present and false once the peer closed;
    # or present but only reporting whether the socket was opened locally (a close by the peer is
    # then seen only as silence).
    has_connected: Literal["absent", "tracks_peer", "local_only"] = "absent"
    # §3.6: socketReadString with a suffix stores the text before the suffix and drops the suffix,
    # storing nothing until it has arrived (socket.h's own example); or stores the text with its
    # suffix (nothing before it arrives); or stores whatever part has arrived (up to and including
    # the suffix when it is there). With suffix "" every reading takes all that is pending.
    suffix_read: Literal["dropped", "kept", "partial"] = "dropped"
    # §3.7: whether sched.select_robot(1) hands out a new environment table on every call or one
    # per robot (each falling back to the plain globals).
    select_robot: Literal["fresh", "shared"] = "fresh"
    # §3.8: a socket name an earlier program on the same controller left open is still open when
    # the next program starts, so that its socketOpen of that name does not connect anew; or
    # every program starts with no socket open.
    stale_socket: Literal["open", "reusable"] = "open"
    # §3.9: a move the controller refuses (a target out of reach or outside the joint range, a
    # negative blend radius): nothing visible, the move is not made and the program goes on (AUBO's
    # public Lua bindings, whose move wrapper only sets sched.error); a negative return, 0 on
    # success (pyaubo-sdk's int, the headers' "negative = error"); or a Lua error at the call.
    move_failure: Literal["silent", "code", "error"] = "silent"
    # Not in §3: how long an ARCS call takes on the controller's clock. "instant" takes none;
    # "slow" gives every socket and named-variable call SLOW_CALL_S of controller time, so that a
    # library that times out by counting its own sleeps waits longer than it meant to.
    call_time: Literal["instant", "slow"] = "instant"
    # Not in §3: how many standard digital outputs the controller has (getStandardDigitalOutputNum):
    # 8, as io_control.h's own example answers, or 16, as AUBO's example scripts use. An output past
    # the count is not there: setting it is refused as any index outside the outputs is.
    standard_outputs: Literal["8", "16"] = "8"
    # Not in §3: the unit of getControlSystemTime, ns as the SDK documents it, or us as an early
    # public header has it (where a library counting time by it waits 1000 times too long).
    clock_unit: Literal["ns", "us"] = "ns"

    def describe(self) -> str:
        parts = [f"{f.name}={getattr(self, f.name)}" for f in fields(self) if f.name != "name"]
        return f"{self.name} ({', '.join(parts)})"

    @property
    def open_returns_code(self) -> bool:
        return self.returns == "code" or self.open_failure == "code"


SLOW_CALL_S = 0.02   # call_time "slow": controller seconds per socket / named-variable call

# The strictest reading is the default (arcs-api.md §3: nil returns, nothing visible on failure,
# the stale variable kept, socketHasConnected absent, the suffix dropped and nothing stored before
# it, a fresh table per select_robot, a socket name left open, a refused move unseen; and the
# fewer standard outputs).
PRESETS: dict[str, ControllerVariant] = {
    "strict": ControllerVariant("strict"),
    "codes": ControllerVariant("codes", returns="code", open_failure="code", empty_read="clear",
                               has_connected="tracks_peer", suffix_read="kept", select_robot="shared",
                               stale_socket="reusable", move_failure="code", call_time="instant",
                               standard_outputs="16"),
    "raising": ControllerVariant("raising", returns="nil", open_failure="error", empty_read="clear",
                                 has_connected="local_only", suffix_read="partial", select_robot="shared",
                                 stale_socket="reusable", move_failure="error", call_time="slow",
                                 clock_unit="us"),
}

AXES = tuple(f.name for f in fields(ControllerVariant) if f.name != "name")


class UnknownVariant(ValueError):
    """A --controller value that names no preset (the message lists the valid ones)."""


def variant_names() -> list[str]:
    return list(PRESETS)


def resolve(spec: str | ControllerVariant | None) -> list[ControllerVariant]:
    """``None`` → the default; a preset name; ``all`` → every preset; ``NAME:axis=value,...`` → a
    preset with some readings changed (for reproducing one controller exactly)."""
    if isinstance(spec, ControllerVariant):
        return [spec]
    text = (spec or DEFAULT_VARIANT).strip()
    if text == ALL:
        return list(PRESETS.values())
    name, _, overrides = text.partition(":")
    base = PRESETS.get(name)
    if base is None:
        import difflib
        close = difflib.get_close_matches(name, [*PRESETS, ALL], n=1)
        raise UnknownVariant(f"unknown controller variant {name!r}: choose one of "
                             f"{', '.join([*PRESETS, ALL])}" + (f"; did you mean {close[0]}?" if close else ""))
    if not overrides:
        return [base]
    # Any: each value is checked against its axis's Literal below (_readings), a check the type
    # system cannot follow from a string key to a field.
    changes: dict[str, Any] = {}
    for item in overrides.split(","):
        axis, sep, value = item.partition("=")
        axis, value = axis.strip(), value.strip()
        if not sep or axis not in AXES:
            raise UnknownVariant(f"controller variant {text!r}: {item!r} is not AXIS=VALUE with AXIS one of "
                                 f"{', '.join(AXES)}")
        allowed = _readings(axis)
        if value not in allowed:
            raise UnknownVariant(f"controller variant {text!r}: {axis} is one of {', '.join(allowed)}")
        changes[axis] = value
    return [replace(base, name=text, **changes)]


def _readings(axis: str) -> tuple[str, ...]:
    return get_args(get_type_hints(ControllerVariant)[axis])   # the Literal's values


def readings() -> dict[str, tuple[str, ...]]:
    """Every open point and its readings, for docs and the coverage test."""
    return {axis: _readings(axis) for axis in AXES}
