"""What a codec parse gives, as one comparable value: the parsed message, or the error's type, text,
echo and position. Tests that hold two ways of parsing equal compare these."""
from __future__ import annotations

from typing import Any, Callable

from arcsmm.conformance.protocol import codec


def parse_outcome(parse: Callable[..., Any], frame: bytes, profile: str, *args: Any) -> Any:
    try:
        return parse(frame, profile, *args)
    except codec.FrameError as exc:
        return (type(exc), str(exc), exc.echo, exc.position)
