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
from typing import Literal, get_args, get_type_hints

DEFAULT_VARIANT = "strict"
ALL = "all"


@dataclass(frozen=True)
class ControllerVariant:
    """One controller's answers to the open points of arcs-api.md §3 (and two more, see docs)."""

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
    # Not in §3 but open all the same: whether sched.select_robot(1) hands out one environment
    # table per robot or a new one on every call (each falling back to the plain globals).
    select_robot: Literal["fresh", "shared"] = "fresh"
    # Not in §3 either: a read with a suffix when only part of a message has arrived stores the
    # part (and the rest arrives in later reads), or stores nothing until the suffix is there.
    partial_read: Literal["deliver", "hold"] = "deliver"

    def describe(self) -> str:
        parts = [f"{f.name}={getattr(self, f.name)}" for f in fields(self) if f.name != "name"]
        return f"{self.name} ({', '.join(parts)})"

    @property
    def open_returns_code(self) -> bool:
        return self.returns == "code" or self.open_failure == "code"


# The strictest reading is the default (arcs-api.md §3: nil returns, nothing visible on failure,
# the stale variable kept, socketHasConnected absent), with the harsher reading of the two extra
# points as well: a fresh environment per select_robot call, partial messages delivered.
PRESETS: dict[str, ControllerVariant] = {
    "strict": ControllerVariant("strict"),
    "codes": ControllerVariant("codes", returns="code", open_failure="code", empty_read="clear",
                               has_connected="tracks_peer", select_robot="shared", partial_read="hold"),
    "raising": ControllerVariant("raising", returns="nil", open_failure="error", empty_read="clear",
                                 has_connected="local_only", select_robot="shared", partial_read="deliver"),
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
        raise UnknownVariant(f"unknown controller variant {name!r}: choose one of "
                             f"{', '.join([*PRESETS, ALL])}")
    if not overrides:
        return [base]
    changes: dict[str, str] = {}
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
