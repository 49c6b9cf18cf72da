"""Read capture files: classic pcap (either byte order, µs or ns) and pcapng (SHB/IDB/EPB/SPB/PB).

Yields each packet with its link type and a timestamp in ns since the epoch; a packet cut off by
the end of the file is yielded as ``cut`` (salvage). It does not decode packets, and it raises
:class:`CaptureError` only for a file that is not a capture or ends inside its file header.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Iterator

from arcsmm.errors import BadInput

PCAP_MAGIC_US = 0xA1B2C3D4
PCAP_MAGIC_NS = 0xA1B23C4D
PCAPNG_SHB = 0x0A0D0D0A
PCAPNG_BYTE_ORDER_MAGIC = 0x1A2B3C4D
PCAPNG_IDB = 0x00000001
PCAPNG_PB = 0x00000002   # obsolete Packet Block, still written by old tools
PCAPNG_SPB = 0x00000003
PCAPNG_EPB = 0x00000006

OPT_END = 0
OPT_IF_TSRESOL = 9
OPT_IF_TSOFFSET = 14


class CaptureError(BadInput, ValueError):
    """The input is not a capture this reader understands; ``str()`` is one line."""


@dataclass(frozen=True, slots=True)
class Packet:
    link_type: int
    ts_ns: int
    data: bytes
    original_length: int
    cut: bool = False  # the file ended inside this packet: ``data`` is what was there


@dataclass(frozen=True)
class _Interface:
    link_type: int
    snaplen: int
    units_per_s: int      # timestamp resolution: 10**n or 2**n units per second
    offset_s: int         # if_tsoffset: seconds added to every timestamp


def capture_format(data: bytes) -> str:
    """``pcap`` or ``pcapng``; CaptureError for anything else."""
    if len(data) < 4:
        raise CaptureError("file is too short to be a capture")
    magic_le = struct.unpack("<I", data[:4])[0]
    magic_be = struct.unpack(">I", data[:4])[0]
    if magic_le in (PCAP_MAGIC_US, PCAP_MAGIC_NS) or magic_be in (PCAP_MAGIC_US, PCAP_MAGIC_NS):
        return "pcap"
    if magic_le == PCAPNG_SHB:
        return "pcapng"
    raise CaptureError("not a pcap or pcapng capture (unknown magic number)")


def read_packets(data: bytes) -> Iterator[Packet]:
    """Every packet of a capture held in memory, in file order."""
    if capture_format(data) == "pcap":
        return _read_pcap(data)
    return _read_pcapng(data)


def _ns(ts_units: int, units_per_s: int) -> int:
    """Exact integer conversion: ts in 1/units_per_s seconds -> ns."""
    return ts_units * 1_000_000_000 // units_per_s


# ------------------------------------------------------------------------------ classic pcap
def _read_pcap(data: bytes) -> Iterator[Packet]:
    if len(data) < 24:
        raise CaptureError("capture ends inside its 24-byte pcap file header")
    magic = struct.unpack("<I", data[:4])[0]
    order = "<" if magic in (PCAP_MAGIC_US, PCAP_MAGIC_NS) else ">"
    magic = struct.unpack(order + "I", data[:4])[0]
    units = 1_000_000_000 if magic == PCAP_MAGIC_NS else 1_000_000
    _major, _minor, _zone, _sigfigs, _snaplen, network = struct.unpack(order + "HHiIII", data[4:24])
    link_type = network & 0x0FFFFFFF  # the upper bits may carry FCS information (pcap spec)
    pos = 24
    while pos < len(data):
        if pos + 16 > len(data):
            yield Packet(link_type, 0, b"", 0, cut=True)
            return
        sec, frac, incl, orig = struct.unpack(order + "IIII", data[pos:pos + 16])
        body = data[pos + 16:pos + 16 + incl]
        ts = sec * 1_000_000_000 + _ns(frac, units)
        if len(body) < incl:
            yield Packet(link_type, ts, body, orig, cut=True)
            return
        yield Packet(link_type, ts, body, orig)
        pos += 16 + incl


# ---------------------------------------------------------------------------------- pcapng
def _read_pcapng(data: bytes) -> Iterator[Packet]:
    pos = 0
    order = "<"
    interfaces: list[_Interface] = []
    last_ts = 0
    while pos < len(data):
        if pos + 12 > len(data):
            if pos == 0:
                raise CaptureError("capture ends inside its pcapng section header")
            yield Packet(0, last_ts, b"", 0, cut=True)
            return
        if struct.unpack("<I", data[pos:pos + 4])[0] == PCAPNG_SHB:
            # A new section: its byte-order magic decides how everything up to the next SHB reads.
            bom = data[pos + 8:pos + 12]
            if bom == struct.pack("<I", PCAPNG_BYTE_ORDER_MAGIC):
                order = "<"
            elif bom == struct.pack(">I", PCAPNG_BYTE_ORDER_MAGIC):
                order = ">"
            else:
                raise CaptureError("pcapng section header has no valid byte-order magic")
            interfaces = []
        block_type, total = struct.unpack(order + "II", data[pos:pos + 8])
        if total < 12 or total % 4:
            if pos == 0:
                raise CaptureError(f"pcapng block length {total} is invalid")
            yield Packet(0, last_ts, b"", 0, cut=True)
            return
        end = pos + total
        if end > len(data):
            if pos == 0:
                raise CaptureError("capture ends inside its pcapng section header")
            packet = _cut_block(data, pos, order, block_type, interfaces, last_ts)
            if packet is not None:
                yield packet
            return
        body = data[pos + 8:end - 4]
        if block_type == PCAPNG_IDB:
            interfaces.append(_interface(body, order))
        elif block_type in (PCAPNG_EPB, PCAPNG_PB, PCAPNG_SPB):
            packet = _packet(block_type, body, order, interfaces, last_ts)
            last_ts = packet.ts_ns
            yield packet
        pos = end


def _interface(body: bytes, order: str) -> _Interface:
    if len(body) < 8:
        raise CaptureError(f"pcapng interface description block of {len(body) + 12} bytes is too short (at least 20)")
    link_type, _reserved, snaplen = struct.unpack(order + "HHI", body[:8])
    units, offset = 1_000_000, 0  # default resolution: microseconds
    for code, value in _options(body[8:], order):
        if code == OPT_IF_TSRESOL and value:
            exponent = value[0] & 0x7F
            units = (2 ** exponent) if value[0] & 0x80 else (10 ** exponent)
        elif code == OPT_IF_TSOFFSET and len(value) >= 8:
            offset = struct.unpack(order + "q", value[:8])[0]
    if offset < 0:
        raise CaptureError(f"pcapng interface has a negative if_tsoffset ({offset} s): its packets would be "
                           "timed before 1970")
    if units > 10 ** 18:
        raise CaptureError(f"pcapng interface has an if_tsresol of {units} units a second, finer than any clock")
    return _Interface(link_type, snaplen, units, offset)


def _options(raw: bytes, order: str) -> Iterator[tuple[int, bytes]]:
    pos = 0
    while pos + 4 <= len(raw):
        code, length = struct.unpack(order + "HH", raw[pos:pos + 4])
        if code == OPT_END:
            return
        yield code, raw[pos + 4:pos + 4 + length]
        pos += 4 + length + (-length % 4)


def _interface_at(interfaces: list[_Interface], index: int) -> _Interface:
    if index >= len(interfaces):
        raise CaptureError(f"pcapng packet names interface {index}, which no interface block describes")
    return interfaces[index]


MAX_TIMESTAMP_NS = (1 << 63) - 1    # a trace's log times are unsigned 64-bit; 2262 is far enough


def _timestamp(iface: _Interface, high: int, low: int) -> int:
    ns = iface.offset_s * 1_000_000_000 + _ns((high << 32) | low, iface.units_per_s)
    if not 0 <= ns <= MAX_TIMESTAMP_NS:
        raise CaptureError(f"a packet timed {ns / 1e9:.0f} s after 1970, past the year 2262: its interface's "
                           f"if_tsresol ({iface.units_per_s} units a second) or if_tsoffset must be wrong")
    return ns


def _packet(block_type: int, body: bytes, order: str, interfaces: list[_Interface], last_ts: int,
            cut: bool = False) -> Packet:
    need = 4 if block_type == PCAPNG_SPB else 20
    if len(body) < need:
        raise CaptureError(f"pcapng packet block of {len(body) + 12} bytes is too short (at least {need + 12})")
    if block_type == PCAPNG_SPB:
        # A simple packet block has no interface id (always 0) and no timestamp: it inherits the
        # previous packet's time, the best the file can tell.
        iface = _interface_at(interfaces, 0)
        (orig,) = struct.unpack(order + "I", body[:4])
        length = min(orig, iface.snaplen or orig, len(body) - 4)
        return Packet(iface.link_type, last_ts, body[4:4 + length], orig, cut)
    if block_type == PCAPNG_EPB:
        index, high, low, captured, orig = struct.unpack(order + "IIIII", body[:20])
    else:
        index, _drops, high, low, captured, orig = struct.unpack(order + "HHIIII", body[:20])
    iface = _interface_at(interfaces, index)
    payload = body[20:20 + captured]
    return Packet(iface.link_type, _timestamp(iface, high, low), payload, orig, cut or len(payload) < captured)


def _cut_block(data: bytes, pos: int, order: str, block_type: int, interfaces: list[_Interface],
               last_ts: int) -> Packet | None:
    """The last block, cut by the end of the file: salvage its packet if its header is there."""
    body = data[pos + 8:]
    need = 4 if block_type == PCAPNG_SPB else 20
    if block_type not in (PCAPNG_EPB, PCAPNG_PB, PCAPNG_SPB) or len(body) < need or not interfaces:
        return Packet(0, last_ts, b"", 0, cut=True)
    return _packet(block_type, body, order, interfaces, last_ts, cut=True)
