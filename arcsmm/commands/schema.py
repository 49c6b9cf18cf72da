"""The published JSON Schemas (``arcsmm schema job|scene``), read from package data."""
from __future__ import annotations

from importlib import resources

_LOCATIONS = {
    "job": ("arcsmm.generator", "job_schema.json"),
    "scene": ("arcsmm.conformance.data", "scene_schema.json"),
}


def schema_text(which: str) -> str:
    package, name = _LOCATIONS[which]
    text = resources.files(package).joinpath(name).read_text(encoding="utf-8")
    return text if text.endswith("\n") else text + "\n"
