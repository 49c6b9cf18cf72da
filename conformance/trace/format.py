"""The trace format of spec/trace-format.md (version 1) as constants and one validated dataclass.

Topics, schema names, the JSON Schemas registered in every trace, the ``arcsmm.trace``
metadata keys and their allowed values. Writer and reader both read them from here. The only
I/O is reading Foxglove's published schemas, carried verbatim as package data (foxglove/*.json).
"""
from __future__ import annotations

import functools
import importlib.resources
import json
import re
from dataclasses import dataclass, field
from typing import Any, Mapping

from arcsmm.errors import BadInput

from ..protocol import catalog as cat

FORMAT_VERSION = "1"
PROFILE = ""  # MCAP header profile: empty (trace-format.md, "File")
LIBRARY_PREFIX = "arcsmm/"

MESSAGE_ENCODING = "json"
SCHEMA_ENCODING = "jsonschema"

METADATA_NAME = "arcsmm.trace"

TOPIC_REQUEST = "/mm/robot_to_vision"
TOPIC_RESPONSE = "/mm/vision_to_robot"
TOPIC_CONNECTION = "/mm/connection"
TOPIC_PROGRAM_EVENT = "/arcs/event"
TOPIC_FINDING = "/arcsmm/finding"
# Viewing channels (optional; the checker ignores them): Foxglove's Log and 3D panels.
TOPIC_LOG = "/arcs/log"
TOPIC_TCP_POSE = "/arcs/tcp_pose"
TOPIC_TARGETS = "/mm/targets"

SCHEMA_FRAME = "arcsmm.Frame"
SCHEMA_CONNECTION = "arcsmm.Connection"
SCHEMA_PROGRAM_EVENT = "arcsmm.ProgramEvent"
SCHEMA_LOG = "foxglove.Log"
SCHEMA_POSE_IN_FRAME = "foxglove.PoseInFrame"
SCHEMA_POSES_IN_FRAME = "foxglove.PosesInFrame"

# The frame the foxglove poses are given in: the robot's base (positions in metres).
POSE_FRAME = "base"

DIRECTIONS = ("request", "response")
DIRECTION_TOPIC = {"request": TOPIC_REQUEST, "response": TOPIC_RESPONSE}
TOPIC_DIRECTION = {topic: direction for direction, topic in DIRECTION_TOPIC.items()}

CONNECTION_EVENTS = ("open", "close", "reset")
PROGRAM_EVENT_KINDS = ("call", "motion", "state", "io", "log", "halt")
PROGRAM_EVENT_ERRORS = ("connect", "timeout", "echo", "parse")

# foxglove.LogLevel values (Foxglove's published enum).
LOG_LEVELS = {"UNKNOWN": 0, "DEBUG": 1, "INFO": 2, "WARNING": 3, "ERROR": 4, "FATAL": 5}


@dataclass(frozen=True)
class ChannelSpec:
    topic: str
    schema_name: str
    required: bool  # required channels are registered up front by the writer; TRC-001 checks them


CHANNELS: tuple[ChannelSpec, ...] = (
    ChannelSpec(TOPIC_REQUEST, SCHEMA_FRAME, True),
    ChannelSpec(TOPIC_RESPONSE, SCHEMA_FRAME, True),
    ChannelSpec(TOPIC_CONNECTION, SCHEMA_CONNECTION, True),
    ChannelSpec(TOPIC_PROGRAM_EVENT, SCHEMA_PROGRAM_EVENT, False),
    ChannelSpec(TOPIC_FINDING, SCHEMA_LOG, False),
    ChannelSpec(TOPIC_LOG, SCHEMA_LOG, False),
    ChannelSpec(TOPIC_TCP_POSE, SCHEMA_POSE_IN_FRAME, False),
    ChannelSpec(TOPIC_TARGETS, SCHEMA_POSES_IN_FRAME, False),
)
CHANNEL_BY_TOPIC = {spec.topic: spec for spec in CHANNELS}
REQUIRED_TOPICS = tuple(spec.topic for spec in CHANNELS if spec.required)
# Written for Foxglove's panels only: trace-format.md, "the checker ... ignores the others".
VIEW_TOPICS = (TOPIC_LOG, TOPIC_TCP_POSE, TOPIC_TARGETS)

# Attachment names of the spec and the media type each is written with.
ATTACHMENT_SCENE = "scene.json"
ATTACHMENT_PROGRAM = "program.lua"
ATTACHMENT_CAPTURE = "capture.pcap"
ATTACHMENT_MEDIA_TYPES = {
    ATTACHMENT_SCENE: "application/json",
    ATTACHMENT_PROGRAM: "text/x-lua",
    ATTACHMENT_CAPTURE: "application/vnd.tcpdump.pcap",  # IANA-registered pcap type
}

_NULLABLE_INT = {"type": ["integer", "null"]}

FRAME_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": SCHEMA_FRAME,
    "description": "One application-level frame of the Mech-Mind Standard Interface (ASCII)",
    "type": "object",
    "properties": {
        "conn": {"type": "integer", "minimum": 1, "description": "connection number, 1-based"},
        "text": {"type": "string", "description": "the frame's exact bytes as ASCII, including its \\r"},
        "b64": {"type": "string", "contentEncoding": "base64", "description": "the frame's bytes when not ASCII"},
        "partial": {"type": "boolean", "description": "cut off by a connection close, no terminator"},
        "overlong": {"type": "boolean", "description": "with partial: the first bytes of a frame longer than a "
                                                       "recorder keeps (the rest was relayed, not recorded)"},
        "cmd": {**_NULLABLE_INT, "description": "command code parsed from the frame"},
        "status": {**_NULLABLE_INT, "description": "status code of a response; null for 601"},
    },
    "required": ["conn", "cmd", "status"],
    "oneOf": [{"required": ["text"]}, {"required": ["b64"]}],
}

CONNECTION_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": SCHEMA_CONNECTION,
    "description": "A robot-vision TCP connection opened, closed or reset",
    "type": "object",
    "properties": {
        "conn": {"type": "integer", "minimum": 1},
        "event": {"type": "string", "enum": list(CONNECTION_EVENTS)},
        "peer": {"type": "string", "description": "host:port of the robot side"},
    },
    "required": ["conn", "event", "peer"],
}

PROGRAM_EVENT_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "title": SCHEMA_PROGRAM_EVENT,
    "description": "What the robot program did: an mm_* call, a motion, a state read, IO, a log line, a halt",
    "type": "object",
    "properties": {
        "conn": {**_NULLABLE_INT, "minimum": 1},
        "kind": {"type": "string", "enum": list(PROGRAM_EVENT_KINDS)},
        "name": {"type": "string"},
        "args": {"type": "array"},
        "result": {},
        "g_mm_status": _NULLABLE_INT,
        "error": {"type": ["string", "null"], "enum": [*PROGRAM_EVENT_ERRORS, None]},
    },
    "required": ["conn", "kind", "name"],
}

# Foxglove's published schemas, verbatim (foxglove/README.md names their upstream commits).
FOXGLOVE_SCHEMA_FILES = {
    SCHEMA_LOG: "Log.json",
    SCHEMA_POSE_IN_FRAME: "PoseInFrame.json",
    SCHEMA_POSES_IN_FRAME: "PosesInFrame.json",
}


@functools.cache
def foxglove_schema_text(name: str) -> bytes:
    """The published schema file's exact bytes: what goes into the trace's Schema record."""
    return (importlib.resources.files(__package__) / "foxglove" / FOXGLOVE_SCHEMA_FILES[name]).read_bytes()


LOG_SCHEMA: dict[str, Any] = json.loads(foxglove_schema_text(SCHEMA_LOG))
POSE_IN_FRAME_SCHEMA: dict[str, Any] = json.loads(foxglove_schema_text(SCHEMA_POSE_IN_FRAME))
POSES_IN_FRAME_SCHEMA: dict[str, Any] = json.loads(foxglove_schema_text(SCHEMA_POSES_IN_FRAME))

SCHEMAS: dict[str, dict[str, Any]] = {
    SCHEMA_FRAME: FRAME_SCHEMA,
    SCHEMA_CONNECTION: CONNECTION_SCHEMA,
    SCHEMA_PROGRAM_EVENT: PROGRAM_EVENT_SCHEMA,
    SCHEMA_LOG: LOG_SCHEMA,
    SCHEMA_POSE_IN_FRAME: POSE_IN_FRAME_SCHEMA,
    SCHEMA_POSES_IN_FRAME: POSES_IN_FRAME_SCHEMA,
}


def schema_bytes(name: str) -> bytes:
    """The schema as registered in a trace: ours compact with key order fixed, so files are
    reproducible; Foxglove's as published, byte for byte ("unchanged", trace-format.md)."""
    if name in FOXGLOVE_SCHEMA_FILES:
        return foxglove_schema_text(name)
    return json.dumps(SCHEMAS[name], separators=(",", ":"), sort_keys=True).encode("utf-8")


# --- arcsmm.trace metadata -------------------------------------------------------------------

METADATA_KEYS = (
    "format_version",
    "interface_version",
    "encoding",
    "robot",
    "euler",
    "max_per_reply",
    "source",
    "clock",
    "vision_endpoint",
)
ENCODINGS = ("ascii",)  # the HEX variant is out of scope (protocol.md §1)
SOURCES = ("recorder", "server", "simulator", "replay", "pcap", "synthetic")
CLOCKS = ("wall", "simulated")
MAX_PER_REPLY_RANGE = (1, cat.MAX_PER_REPLY_LIMIT)

_PROFILE_RE = re.compile(r"[0-9]+\.[0-9]+")
# s = static (extrinsic) / r = rotating (intrinsic) axes, then three axes: sxyz, rzyx, rzyz ...
_EULER_RE = re.compile(r"[sr][xyz]{3}")
_ENDPOINT_RE = re.compile(r"(?:\[(?P<v6>[0-9A-Fa-f:.%a-zA-Z]+)\]|(?P<host>[^\s:\[\]]+)):(?P<port>[0-9]{1,5})")


class TraceMetadataError(BadInput, ValueError):
    """An ``arcsmm.trace`` value is missing or not allowed; the message names the key."""


@dataclass(frozen=True, kw_only=True)
class TraceMetadata:
    """The ``arcsmm.trace`` metadata record; every value is a string on the wire."""

    source: str
    vision_endpoint: str
    format_version: str = FORMAT_VERSION
    interface_version: str = "2.2"
    encoding: str = "ascii"
    robot: str = "aubo-arcs"
    euler: str = "sxyz"
    max_per_reply: str = str(cat.DEFAULT_MAX_PER_REPLY)
    clock: str = "wall"
    # Keys a later minor revision may add; kept so a rewrite (check --annotate) loses nothing.
    extra: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for key in METADATA_KEYS:
            value = getattr(self, key)
            if not isinstance(value, str):
                raise TraceMetadataError(f"arcsmm.trace key {key!r} must be a string, got {value!r}")
        _check(self.format_version == FORMAT_VERSION, "format_version", self.format_version,
               f"only format version {FORMAT_VERSION} is known")
        _check(bool(_PROFILE_RE.fullmatch(self.interface_version)), "interface_version",
               self.interface_version, "expected a profile such as 2.2")
        _check(self.encoding in ENCODINGS, "encoding", self.encoding, f"allowed: {', '.join(ENCODINGS)}")
        _check(bool(self.robot.strip()), "robot", self.robot, "must not be empty")
        _check(bool(_EULER_RE.fullmatch(self.euler)), "euler", self.euler, "expected e.g. sxyz or rzyx")
        low, high = MAX_PER_REPLY_RANGE
        _check(self.max_per_reply.isdigit() and low <= int(self.max_per_reply) <= high,
               "max_per_reply", self.max_per_reply, f"expected an integer {low}-{high}")
        _check(self.source in SOURCES, "source", self.source, f"allowed: {', '.join(SOURCES)}")
        _check(self.clock in CLOCKS, "clock", self.clock, f"allowed: {', '.join(CLOCKS)}")
        match = _ENDPOINT_RE.fullmatch(self.vision_endpoint)
        _check(match is not None and 1 <= int(match["port"]) <= 65535, "vision_endpoint",
               self.vision_endpoint, "expected host:port (IPv6 as [addr]:port)")
        for key, value in self.extra.items():
            if key in METADATA_KEYS or not isinstance(key, str) or not isinstance(value, str):
                raise TraceMetadataError(f"arcsmm.trace extra key {key!r} is invalid")

    def to_dict(self) -> dict[str, str]:
        """The metadata record's map, keys in the spec's order."""
        values = {key: getattr(self, key) for key in METADATA_KEYS}
        values.update(self.extra)
        return values

    @classmethod
    def from_dict(cls, values: Mapping[str, str]) -> "TraceMetadata":
        """Read a metadata record's map; a missing key is an error, unknown keys go to ``extra``."""
        missing = [key for key in METADATA_KEYS if key not in values]
        if missing:
            raise TraceMetadataError(f"arcsmm.trace lacks key(s): {', '.join(missing)}")
        known = {key: values[key] for key in METADATA_KEYS}
        extra = {key: value for key, value in values.items() if key not in METADATA_KEYS}
        return cls(**known, extra=extra)


def _check(ok: bool, key: str, value: str, why: str) -> None:
    if not ok:
        raise TraceMetadataError(f"arcsmm.trace key {key!r} has invalid value {value!r}: {why}")
