"""A split recording's parts read back as one recording (docs/traces.md, "Split recordings").

Each part of ``OUT_0000.mcap``, ``OUT_0001.mcap``, ... is a whole trace: its sequence numbers start
at 1, and a connection still open at the split is opened again at the start of the next part. Read
in order through :func:`series_records`, the parts are the recording they were cut from: the
re-opening of a connection that is still open is left out, and each channel's sequence numbers go on
from where the part before left them. A checker fed these records carries the vision system's state,
a fetch under way or an unanswered request across the cut, as it would in one file.
"""
from __future__ import annotations

import dataclasses
from typing import Iterable, Iterator, TypeVar

from .records import ConnectionRecord, TraceRecord

R = TypeVar("R", bound=TraceRecord)


def series_records(parts: Iterable[Iterable[R]]) -> Iterator[R]:
    """The records of every part, in order, as one recording's (see the module docstring)."""
    open_conns: set[int] = set()
    offset: dict[str, int] = {}          # per channel: the sequence numbers of the earlier parts
    for number, records in enumerate(parts):
        highest: dict[str, int] = {}     # per channel: the part's own last sequence number
        left_out: dict[str, int] = {}    # per channel: records of this part left out so far
        for record in records:
            channel = getattr(record, "channel", None)
            sequence = getattr(record, "sequence", None)
            if channel is not None and isinstance(sequence, int):
                highest[channel] = max(highest.get(channel, 0), sequence)
            if isinstance(record, ConnectionRecord):
                if record.event == "open":
                    if number > 0 and record.conn in open_conns:
                        left_out[record.channel] = left_out.get(record.channel, 0) + 1
                        continue            # the split's re-opening of a connection still open
                    open_conns.add(record.conn)
                else:
                    open_conns.discard(record.conn)
            shift = (offset.get(channel, 0) - left_out.get(channel, 0)) if channel is not None else 0
            if shift and isinstance(sequence, int):
                record = dataclasses.replace(record, sequence=sequence + shift)
            yield record
        for channel, last in highest.items():
            offset[channel] = offset.get(channel, 0) + last - left_out.get(channel, 0)
