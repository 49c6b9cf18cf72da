"""trace/format.py: the arcsmm.trace metadata contract and the registered JSON Schemas."""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import jsonschema
import pytest

from arcsmm.conformance.trace import format as format_module
from arcsmm.conformance.trace.format import (
    CHANNELS,
    LOG_SCHEMA,
    METADATA_KEYS,
    REQUIRED_TOPICS,
    SCHEMAS,
    TraceMetadata,
    TraceMetadataError,
    schema_bytes,
)


def _metadata(**overrides: str) -> TraceMetadata:
    # Any: mypy checks **dict[str, str] against every parameter, extra (a Mapping) too
    values: dict[str, Any] = {"source": "recorder", "vision_endpoint": "127.0.0.1:50000", **overrides}
    return TraceMetadata(**values)


def test_metadata_defaults_match_the_spec_examples() -> None:
    assert _metadata().to_dict() == {
        "format_version": "1", "interface_version": "2.2", "encoding": "ascii", "robot": "aubo-arcs",
        "euler": "sxyz", "max_per_reply": "20", "source": "recorder", "clock": "wall",
        "vision_endpoint": "127.0.0.1:50000",
    }


def test_metadata_keys_are_in_spec_order_and_all_strings() -> None:
    values = _metadata(clock="simulated", source="simulator").to_dict()
    assert tuple(values) == METADATA_KEYS
    assert all(isinstance(value, str) for value in values.values())


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("format_version", "2"),
        ("interface_version", "two"),
        ("encoding", "hex"),
        ("euler", "xyz"),
        ("max_per_reply", "0"),
        ("max_per_reply", "31"),
        ("max_per_reply", "twenty"),
        ("source", "camera"),
        ("clock", "gps"),
        ("vision_endpoint", "127.0.0.1"),
        ("vision_endpoint", "127.0.0.1:70000"),
        ("robot", " "),
    ],
)
def test_invalid_metadata_value_is_rejected_naming_the_key(key: str, value: str) -> None:
    with pytest.raises(TraceMetadataError, match=key):
        _metadata(**{key: value})


def test_non_string_metadata_value_is_rejected() -> None:
    with pytest.raises(TraceMetadataError, match="max_per_reply"):
        _metadata(max_per_reply=20)  # type: ignore[arg-type]


@pytest.mark.parametrize("endpoint", ["127.0.0.1:50000", "[::1]:50000", "vision.local:1"])
def test_vision_endpoint_accepts_host_port_and_bracketed_ipv6(endpoint: str) -> None:
    assert _metadata(vision_endpoint=endpoint).vision_endpoint == endpoint


def test_from_dict_round_trips_and_keeps_unknown_keys() -> None:
    values = {**_metadata(max_per_reply="30").to_dict(), "site": "cell 4"}
    metadata = TraceMetadata.from_dict(values)
    assert metadata.max_per_reply == "30"
    assert metadata.extra == {"site": "cell 4"}
    assert metadata.to_dict() == values


def test_from_dict_names_missing_keys() -> None:
    values = _metadata().to_dict()
    del values["euler"], values["clock"]
    with pytest.raises(TraceMetadataError, match="euler, clock"):
        TraceMetadata.from_dict(values)


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_registered_schemas_are_valid_json_schemas(name: str) -> None:
    schema = json.loads(schema_bytes(name))
    jsonschema.Draft202012Validator.check_schema(schema)
    assert schema["title"] == name


def test_frame_schema_accepts_the_spec_example_and_rejects_text_with_b64() -> None:
    validator = jsonschema.Draft202012Validator(SCHEMAS["arcsmm.Frame"])
    assert validator.is_valid({"conn": 1, "text": "101,1,0,0,0,0,0,0,0,0\r", "cmd": 101, "status": None})
    assert validator.is_valid({"conn": 2, "b64": "/w==", "cmd": None, "status": None, "partial": True})
    assert not validator.is_valid({"conn": 1, "text": "a", "b64": "YQ==", "cmd": None, "status": None})
    assert not validator.is_valid({"conn": 0, "text": "a", "cmd": None, "status": None})


def test_program_event_schema_accepts_the_spec_example() -> None:
    example = {"conn": 1, "kind": "call", "name": "mm_get_pos", "args": [3],
               "result": [[412.5, -80.0, 95.0, 180.0, 0.0, 90.0], 0, 2], "g_mm_status": 1100, "error": None}
    validator = jsonschema.Draft202012Validator(SCHEMAS["arcsmm.ProgramEvent"])
    assert validator.is_valid(example)
    assert not validator.is_valid({**example, "error": "crash"})


def test_log_schema_has_foxgloves_six_fields() -> None:
    assert LOG_SCHEMA["title"] == "foxglove.Log"
    assert set(LOG_SCHEMA["properties"]) == {"timestamp", "level", "message", "name", "file", "line"}
    assert set(LOG_SCHEMA["properties"]["timestamp"]["properties"]) == {"sec", "nsec"}


@pytest.mark.parametrize("name", ["foxglove.Log", "foxglove.PoseInFrame", "foxglove.PosesInFrame"])
def test_foxglove_schemas_are_registered_as_the_published_files(name: str) -> None:
    # Byte for byte the package's copy of Foxglove's file, which names its generator upstream.
    carried = (Path(format_module.__file__).parent / "foxglove" / format_module.FOXGLOVE_SCHEMA_FILES[name]).read_bytes()
    assert schema_bytes(name) == carried
    schema = json.loads(carried)
    assert schema["title"] == name and "Generated by https://github.com/foxglove/" in schema["$comment"]


def test_frames_and_connection_channels_are_the_required_ones() -> None:
    assert REQUIRED_TOPICS == ("/mm/robot_to_vision", "/mm/vision_to_robot", "/mm/connection")
    schema_by_topic = {spec.topic: spec.schema_name for spec in CHANNELS}
    assert schema_by_topic["/arcsmm/finding"] == "foxglove.Log"
    assert schema_by_topic["/arcs/log"] == "foxglove.Log"
    assert schema_by_topic["/arcs/tcp_pose"] == "foxglove.PoseInFrame"
    assert schema_by_topic["/mm/targets"] == "foxglove.PosesInFrame"
