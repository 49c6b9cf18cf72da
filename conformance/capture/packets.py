"""Decode one captured packet down to its TCP segment: link layer -> IPv4/IPv6 -> TCP.

Link types: Ethernet (with 802.1Q / 802.1ad VLAN tags), Linux cooked SLL and SLL2, raw IP, BSD
loopback (null / loop). Anything else, or not TCP, decodes to ``None``. No reassembly here and
no protocol knowledge; a cut packet yields the payload bytes it still holds.
"""
from __future__ import annotations

import ipaddress
import struct
from dataclasses import dataclass

LINKTYPE_NULL = 0
LINKTYPE_ETHERNET = 1
LINKTYPE_RAW = 101
LINKTYPE_LOOP = 108
LINKTYPE_LINUX_SLL = 113
LINKTYPE_IPV4 = 228
LINKTYPE_IPV6 = 229
LINKTYPE_LINUX_SLL2 = 276
# DLT_RAW as some systems number it in old captures (12 on most BSDs, 14 on OpenBSD).
_RAW_ALIASES = (12, 14)

ETHERTYPE_IPV4 = 0x0800
ETHERTYPE_IPV6 = 0x86DD
_VLAN_TAGS = (0x8100, 0x88A8, 0x9100)

# BSD loopback "address family" values for IPv6 on the systems that write such captures.
_NULL_AF_IPV4 = (2,)
_NULL_AF_IPV6 = (10, 24, 28, 30)

IPPROTO_TCP = 6
_IPV6_EXTENSIONS = (0, 43, 60, 51, 135, 139, 140)  # hop-by-hop, routing, dest opts, AH, mobility, HIP, shim6
_IPV6_FRAGMENT = 44

FIN, SYN, RST, ACK = 0x01, 0x02, 0x04, 0x10

SUPPORTED_LINK_TYPES = (LINKTYPE_NULL, LINKTYPE_ETHERNET, LINKTYPE_RAW, LINKTYPE_LOOP, LINKTYPE_LINUX_SLL,
                        LINKTYPE_IPV4, LINKTYPE_IPV6, LINKTYPE_LINUX_SLL2, *_RAW_ALIASES)


@dataclass(frozen=True, slots=True)
class Segment:
    src: str          # IP address, canonical text
    sport: int
    dst: str
    dport: int
    seq: int
    ack: int
    flags: int
    payload: bytes
    fragment: bool = False  # an IP fragment: not decodable as TCP on its own

    @property
    def syn(self) -> bool:
        return bool(self.flags & SYN)

    @property
    def fin(self) -> bool:
        return bool(self.flags & FIN)

    @property
    def rst(self) -> bool:
        return bool(self.flags & RST)


def decode(link_type: int, frame: bytes) -> Segment | None:
    """The TCP segment in one captured frame, or None when it holds none (ARP, UDP, ...)."""
    found = _network_layer(link_type, frame)
    if found is None:
        return None
    version, packet = found
    return _ipv4(packet) if version == 4 else _ipv6(packet)


def _network_layer(link_type: int, frame: bytes) -> tuple[int, bytes] | None:
    if link_type == LINKTYPE_ETHERNET:
        if len(frame) < 14:
            return None
        ethertype = struct.unpack("!H", frame[12:14])[0]
        pos = 14
        while ethertype in _VLAN_TAGS and len(frame) >= pos + 4:
            ethertype = struct.unpack("!H", frame[pos + 2:pos + 4])[0]
            pos += 4
        return _by_ethertype(ethertype, frame[pos:])
    if link_type == LINKTYPE_LINUX_SLL:
        if len(frame) < 16:
            return None
        return _by_ethertype(struct.unpack("!H", frame[14:16])[0], frame[16:])
    if link_type == LINKTYPE_LINUX_SLL2:
        if len(frame) < 20:
            return None
        return _by_ethertype(struct.unpack("!H", frame[0:2])[0], frame[20:])
    if link_type in (LINKTYPE_NULL, LINKTYPE_LOOP):
        if len(frame) < 4:
            return None
        # NULL stores the family in the capturing host's byte order, LOOP in network order.
        family = struct.unpack("!I" if link_type == LINKTYPE_LOOP else "<I", frame[:4])[0]
        if link_type == LINKTYPE_NULL and family > 0xFFFF:
            family = struct.unpack("!I", frame[:4])[0]
        if family in _NULL_AF_IPV4:
            return 4, frame[4:]
        if family in _NULL_AF_IPV6:
            return 6, frame[4:]
        return None
    if link_type in (LINKTYPE_RAW, LINKTYPE_IPV4, LINKTYPE_IPV6, *_RAW_ALIASES):
        if not frame:
            return None
        version = frame[0] >> 4
        return (version, frame) if version in (4, 6) else None
    return None


def _by_ethertype(ethertype: int, packet: bytes) -> tuple[int, bytes] | None:
    if ethertype == ETHERTYPE_IPV4:
        return 4, packet
    if ethertype == ETHERTYPE_IPV6:
        return 6, packet
    return None


def _ipv4(packet: bytes) -> Segment | None:
    if len(packet) < 20 or packet[0] >> 4 != 4:
        return None
    ihl = (packet[0] & 0x0F) * 4
    total = struct.unpack("!H", packet[2:4])[0]
    flags_frag = struct.unpack("!H", packet[6:8])[0]
    if packet[9] != IPPROTO_TCP or ihl < 20:
        return None
    # The total length drops Ethernet padding; a cut packet keeps what it has.
    body = packet[ihl:total] if total >= ihl else packet[ihl:]
    src = str(ipaddress.IPv4Address(packet[12:16]))
    dst = str(ipaddress.IPv4Address(packet[16:20]))
    if flags_frag & 0x3FFF:  # more-fragments flag or a fragment offset
        return Segment(src, 0, dst, 0, 0, 0, 0, b"", fragment=True)
    return _tcp(src, dst, body)


def _ipv6(packet: bytes) -> Segment | None:
    if len(packet) < 40 or packet[0] >> 4 != 6:
        return None
    payload_length = struct.unpack("!H", packet[4:6])[0]
    next_header = packet[6]
    src = str(ipaddress.IPv6Address(packet[8:24]))
    dst = str(ipaddress.IPv6Address(packet[24:40]))
    body = packet[40:40 + payload_length] if payload_length else packet[40:]
    while next_header in _IPV6_EXTENSIONS:
        if len(body) < 8:
            return None
        length = (body[1] + 2) * 4 if next_header == 51 else (body[1] + 1) * 8  # AH counts 4-byte words
        next_header, body = body[0], body[length:]
    if next_header == _IPV6_FRAGMENT:
        return Segment(src, 0, dst, 0, 0, 0, 0, b"", fragment=True)
    if next_header != IPPROTO_TCP:
        return None
    return _tcp(src, dst, body)


def _tcp(src: str, dst: str, segment: bytes) -> Segment | None:
    if len(segment) < 20:
        return None
    sport, dport, seq, ack, offset_flags = struct.unpack("!HHIIH", segment[:14])
    offset = (offset_flags >> 12) * 4
    if offset < 20:
        return None
    return Segment(src, sport, dst, dport, seq, ack, offset_flags & 0x01FF, segment[offset:])
