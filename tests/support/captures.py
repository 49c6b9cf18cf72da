"""Test helpers that write captures: TCP/IP packets on several link types, pcap and pcapng files.

Written from the file-format specifications, independently of arcsmm's reader, so that the
import tests feed it what tcpdump / Wireshark would write. Test code only; no arcsmm imports.
"""
from __future__ import annotations

import ipaddress
import struct
from dataclasses import dataclass, field

FIN, SYN, RST, PSH, ACK = 0x01, 0x02, 0x04, 0x08, 0x10


def _checksum(data: bytes) -> int:
    if len(data) % 2:
        data += b"\0"
    total = sum(struct.unpack(f"!{len(data) // 2}H", data))
    while total >> 16:
        total = (total & 0xFFFF) + (total >> 16)
    return ~total & 0xFFFF


def tcp_segment(sport: int, dport: int, seq: int, ack: int, flags: int, payload: bytes = b"") -> bytes:
    return struct.pack("!HHIIBBHHH", sport, dport, seq % 2**32, ack % 2**32, 5 << 4, flags, 65535, 0, 0) + payload


def ip_packet(src: str, dst: str, tcp: bytes) -> bytes:
    """IPv4 or IPv6 around a TCP segment (the version follows the addresses)."""
    s, d = ipaddress.ip_address(src), ipaddress.ip_address(dst)
    if s.version == 4:
        header = struct.pack("!BBHHHBBH4s4s", 0x45, 0, 20 + len(tcp), 1, 0x4000, 64, 6, 0, s.packed, d.packed)
        header = header[:10] + struct.pack("!H", _checksum(header)) + header[12:]
        return header + tcp
    return struct.pack("!IHBB16s16s", 6 << 28, len(tcp), 6, 64, s.packed, d.packed) + tcp


def link_frame(link_type: int, packet: bytes, vlan: bool = False) -> bytes:
    version = packet[0] >> 4
    ethertype = 0x0800 if version == 4 else 0x86DD
    if link_type == 1:  # Ethernet, optionally 802.1Q-tagged, padded to the 60-byte minimum
        tag = struct.pack("!HH", 0x8100, 7) if vlan else b""
        frame = b"\x02\0\0\0\0\x01" + b"\x02\0\0\0\0\x02" + tag + struct.pack("!H", ethertype) + packet
        return frame + b"\0" * max(0, 60 - len(frame))
    if link_type == 113:  # Linux cooked (SLL)
        return struct.pack("!HHH8sH", 0, 772, 6, b"\0" * 8, ethertype) + packet
    if link_type == 276:  # Linux cooked v2 (SLL2)
        return struct.pack("!HHIHBB8s", ethertype, 0, 1, 772, 0, 6, b"\0" * 8) + packet
    if link_type == 0:  # BSD null loopback, host (little-endian) byte order
        return struct.pack("<I", 2 if version == 4 else 30) + packet
    if link_type == 101:  # raw IP
        return packet
    raise ValueError(f"no writer for link type {link_type}")


@dataclass
class Conversation:
    """One TCP connection between a robot (client) and a vision system (server on ``port``)."""
    client: str = "192.0.2.10"
    server: str = "192.0.2.20"
    client_port: int = 43122
    port: int = 50000
    client_seq: int = 1000
    server_seq: int = 5_000_000
    packets: list[tuple[bool, bytes]] = field(default_factory=list)  # (from client, TCP segment)

    def _segment(self, from_client: bool, flags: int, payload: bytes = b"", seq: int | None = None) -> bytes:
        if from_client:
            s = self.client_seq if seq is None else seq
            return tcp_segment(self.client_port, self.port, s, self.server_seq, flags, payload)
        s = self.server_seq if seq is None else seq
        return tcp_segment(self.port, self.client_port, s, self.client_seq, flags, payload)

    def handshake(self) -> list[tuple[bool, bytes]]:
        out = [(True, self._segment(True, SYN))]
        self.client_seq += 1
        out.append((False, self._segment(False, SYN | ACK)))
        self.server_seq += 1
        out.append((True, self._segment(True, ACK)))
        return out

    def send(self, from_client: bool, data: bytes, pieces: int = 1) -> list[tuple[bool, bytes]]:
        """``data`` as ``pieces`` consecutive segments."""
        out = []
        size = -(-len(data) // pieces)
        for start in range(0, len(data), size):
            chunk = data[start:start + size]
            out.append((from_client, self._segment(from_client, PSH | ACK, chunk)))
            if from_client:
                self.client_seq += len(chunk)
            else:
                self.server_seq += len(chunk)
        return out

    def raw(self, from_client: bool, flags: int, payload: bytes, seq: int) -> tuple[bool, bytes]:
        """A segment at an explicit sequence number (retransmissions, overlaps)."""
        return from_client, self._segment(from_client, flags, payload, seq)

    def fin(self, from_client: bool) -> list[tuple[bool, bytes]]:
        out = [(from_client, self._segment(from_client, FIN | ACK))]
        if from_client:
            self.client_seq += 1
        else:
            self.server_seq += 1
        return out

    def rst(self, from_client: bool) -> list[tuple[bool, bytes]]:
        return [(from_client, self._segment(from_client, RST | ACK))]

    def packet(self, segment: tuple[bool, bytes], link_type: int = 1, vlan: bool = False) -> bytes:
        from_client, tcp = segment
        src, dst = (self.client, self.server) if from_client else (self.server, self.client)
        return link_frame(link_type, ip_packet(src, dst, tcp), vlan)


# ------------------------------------------------------------------------------ file writers
def pcap_file(packets: list[tuple[int, bytes]], link_type: int = 1, *, big_endian: bool = False,
              nanoseconds: bool = False, snaplen: int = 262144) -> bytes:
    """Classic pcap: ``packets`` are (timestamp in ns, frame bytes)."""
    order = ">" if big_endian else "<"
    magic = 0xA1B23C4D if nanoseconds else 0xA1B2C3D4
    out = [struct.pack(order + "IHHiIII", magic, 2, 4, 0, 0, snaplen, link_type)]
    for ts, frame in packets:
        sec, ns = divmod(ts, 1_000_000_000)
        frac = ns if nanoseconds else ns // 1000
        captured = frame[:snaplen]
        out.append(struct.pack(order + "IIII", sec, frac, len(captured), len(frame)) + captured)
    return b"".join(out)


def _block(order: str, block_type: int, body: bytes) -> bytes:
    body += b"\0" * (-len(body) % 4)
    total = len(body) + 12
    return struct.pack(order + "II", block_type, total) + body + struct.pack(order + "I", total)


def _option(order: str, code: int, value: bytes) -> bytes:
    return struct.pack(order + "HH", code, len(value)) + value + b"\0" * (-len(value) % 4)


def pcapng_file(packets: list[tuple[int, int, bytes]], interfaces: list[tuple[int, int]], *,
                big_endian: bool = False, simple: bool = False) -> bytes:
    """pcapng: ``interfaces`` are (link type, tsresol byte); ``packets`` (interface, ts ns, frame).

    ``simple`` writes Simple Packet Blocks (no timestamp, interface 0) instead of Enhanced ones."""
    order = ">" if big_endian else "<"
    shb_body = struct.pack(order + "IHHq", 0x1A2B3C4D, 1, 0, -1) + _option(order, 4, b"arcsmm tests") \
        + _option(order, 0, b"")
    out = [_block(order, 0x0A0D0D0A, shb_body)]
    for link_type, tsresol in interfaces:
        body = struct.pack(order + "HHI", link_type, 0, 0) + _option(order, 2, b"lo") \
            + _option(order, 9, bytes([tsresol])) + _option(order, 0, b"")
        out.append(_block(order, 0x00000001, body))
    for iface, ts, frame in packets:
        if simple:
            out.append(_block(order, 0x00000003, struct.pack(order + "I", len(frame)) + frame))
            continue
        tsresol = interfaces[iface][1]
        units = 2 ** (tsresol & 0x7F) if tsresol & 0x80 else 10 ** tsresol
        value = ts * units // 1_000_000_000
        body = struct.pack(order + "IIIII", iface, value >> 32, value & 0xFFFFFFFF, len(frame), len(frame)) + frame
        out.append(_block(order, 0x00000006, body))
    # A block the reader must skip: a Name Resolution Block.
    out.append(_block(order, 0x00000004, struct.pack(order + "HH", 0, 0)))
    return b"".join(out)
