"""The one place numbers become wire text and wire text becomes numbers.

Formatting is strict (protocol.md §1 decision): integers bare; floats with at most six
decimals, trailing zeros trimmed but one decimal kept, ``-0`` written ``0.0``, never an
exponent, ``nan`` or ``inf``. Parsing is tolerant: spaces around a field, a leading ``+``,
``-0``, ``180`` for a float. Locale never enters either direction. No I/O here.
"""
from __future__ import annotations

import math
import re

# No number the protocol can mean has more than MAX_DIGITS digits on either side of its point (a
# status has 4, a pose field at most a dozen): a longer field is no number (FRM-002), and is never
# handed to int(), which refuses more than 4300 digits with an exception.
MAX_DIGITS = 20
MAX_NUMBER_CHARS = 2 * MAX_DIGITS + 2      # sign, digits, point, digits
_INT_RE = re.compile(r"[+-]?[0-9]{1,%d}" % MAX_DIGITS)
_FLOAT_TEXT = r"[+-]?(?:[0-9]{1,%d}(?:\.[0-9]{0,%d})?|\.[0-9]{1,%d})" % (MAX_DIGITS, MAX_DIGITS, MAX_DIGITS)
_FLOAT_RE = re.compile(_FLOAT_TEXT)
# Fields joined by commas, each a plain decimal number with no space around it: the frames a
# well-behaved peer sends. One match here stands for one is_float_text per field (the checker
# skips its framing rules' per-field work for such a frame; any other frame is read field by field).
_PLAIN_NUMBERS_RE = re.compile(f"{_FLOAT_TEXT}(?:,{_FLOAT_TEXT})*")
# The same for a whole frame as it arrives, bytes with its one \r: the checker's test that a frame
# breaks none of FRM-001 / FRM-002 / FRM-008 before it decodes it. Written with possessive
# quantifiers (numbers each followed by ",", then the last followed by \r): the same language as
# _FLOAT_TEXT joined by commas (no part of a number can be given back to make a match), read about
# twice as fast (tests/protocol/test_numbers.py holds the two equal).
_NUMBER_POSSESSIVE = rb"[+-]?+(?:[0-9]{1,%d}+(?:\.[0-9]{0,%d}+)?+|\.[0-9]{1,%d}+)" % (MAX_DIGITS, MAX_DIGITS, MAX_DIGITS)
_PLAIN_FRAME_RE = re.compile(rb"(?:%s,)*+%s\r" % (_NUMBER_POSSESSIVE, _NUMBER_POSSESSIVE))

MAX_DECIMALS = 6


class NumberFormatError(ValueError):
    """A value cannot be written, or a field cannot be read, as a wire number."""


def format_float(value: float) -> str:
    """Write a float the way the reference server does: ``95.7806``, ``180.0``, ``-0.5``."""
    value = float(value)
    if not math.isfinite(value):
        raise NumberFormatError(f"not a finite number: {value!r}")
    text = f"{value:.{MAX_DECIMALS}f}"
    whole, _, frac = text.partition(".")
    frac = frac.rstrip("0") or "0"
    if whole == "-0" and frac == "0":  # -0.0 and values that round to it
        whole = "0"
    return f"{whole}.{frac}"


def format_int(value: object) -> str:
    """Write an integer field (command, id, count, flag, status): bare decimal digits. Takes any
    value and refuses (NumberFormatError) one that is not an integer or an integral float."""
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            raise NumberFormatError(f"not an integer: {value!r}")
    return str(int(value))


def is_int_text(field: str) -> bool:
    if field.isdigit() and field.isascii() and len(field) <= MAX_DIGITS:   # the common case, without a regex
        return True
    return _INT_RE.fullmatch(field.strip()) is not None


def is_float_text(field: str) -> bool:
    return _FLOAT_RE.fullmatch(field.strip()) is not None


def are_plain_numbers(text: str) -> bool:
    """True when every comma-separated field of ``text`` is a decimal number without spaces
    (each one passes :func:`is_float_text` and ``float(field)`` reads it as :func:`parse_float` does)."""
    return _PLAIN_NUMBERS_RE.fullmatch(text) is not None


def is_plain_frame(data: bytes) -> bool:
    """True when ``data`` is plain numbers (as :func:`are_plain_numbers`) followed by one ``\\r`` and
    nothing else: no control character, no space, no other byte."""
    return _PLAIN_FRAME_RE.fullmatch(data) is not None


def _not_a_number(field: str, what: str) -> str:
    if len(field) > MAX_NUMBER_CHARS:
        return (f"a field of {len(field)} characters ({field[:12]!r}...) is longer than any number the protocol "
                f"can mean ({MAX_DIGITS} digits)")
    return f"{field!r} is not {what}"


def parse_int(field: str) -> int:
    """Read an integer field; a decimal point or exponent is not an integer (FRM-002)."""
    if field.isdigit() and field.isascii() and len(field) <= MAX_DIGITS:   # the common case, without a regex
        return int(field)
    text = field.strip()
    if _INT_RE.fullmatch(text) is None:
        raise NumberFormatError(_not_a_number(field, "an integer"))
    return int(text)


def first_int(fields: list[str]) -> int | None:
    """The first field as an integer, None when there is none or it is not one (a command code or
    a status read tolerantly)."""
    return parse_int(fields[0]) if fields and is_int_text(fields[0]) else None


def parse_number(field: str) -> int | float:
    """Read a field that is a number of either kind (207's value, plan and custom data, a speed):
    an integer when the text has no decimal point, else a float."""
    return parse_int(field) if is_int_text(field) else parse_float(field)


def format_number(value: int | float) -> str:
    """Write a number of either kind: an int bare, a float as :func:`format_float` does."""
    if isinstance(value, int) and not isinstance(value, bool):
        return format_int(value)
    return format_float(value)


def parse_float(field: str) -> float:
    """Read a pose or dimension field: plain decimal text, no exponent, finite."""
    text = field.strip()
    if _FLOAT_RE.fullmatch(text) is None:
        raise NumberFormatError(_not_a_number(field, "a decimal number"))
    # Finite by construction: the pattern allows at most MAX_DIGITS digits before the point.
    return float(text) + 0.0  # folds -0.0 to 0.0
