"""The certification case catalogue (spec/certification.md "Cases"), loaded from data and expanded.

Cases live in ``data/cert_cases_*.yaml``; this module expands ``matrix`` variants and the generated
field-error variants, fills the per-profile placeholders, filters by profile / ``--cases`` prefix /
``--without`` feature, and hashes the canonical data into ``catalogue_version``. It runs nothing.
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources
from typing import Any, Iterable, Literal

import yaml

from ..protocol import catalog as cat
from ..check.rules.catalog import RULES

DATA_PACKAGE = "arcsmm.conformance.data"
CASE_FILES: dict[Side, str] = {"vision": "cert_cases_vision.yaml", "robot": "cert_cases_robot.yaml"}
# Bumped when the expansion below changes what a data entry means (it is hashed with the data).
GENERATOR_VERSION = 1
FIELD_ERROR_VARIANTS = ("too-few", "too-many", "not-a-number")
_PLAUSIBLE_P6 = "500,0,600,180,0,180"       # a flange pose (mm, deg) a real system accepts
_PLAUSIBLE_JOINTS = "0,-15,95,20,90,0"
_ZEROS6 = "0,0,0,0,0,0"

Side = Literal["vision", "robot"]


class CatalogueError(ValueError):
    """A case file that cannot be used (a bug in the data, not in an implementation)."""


@dataclass(frozen=True)
class VisionStep:
    """One action of a vision-side case: a request (``send``/``fetch``) or raw bytes."""
    kind: Literal["send", "fetch", "raw"]
    data: bytes                                   # exactly what goes on the wire
    status: tuple[int | None, ...] | None        # acceptable statuses (None inside: no status field)
    new_conn: bool = False
    quiet: float = 0.0


@dataclass(frozen=True)
class RobotStep:
    """One library call of a robot-side case and what must come of it."""
    call: str                                     # Lua expression, e.g. ``mm_get_vis_data(1)``
    expect: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Case:
    id: str
    side: Side
    description: str
    rules: tuple[str, ...]
    profiles: tuple[str, ...]
    feature: str | None
    steps: tuple[Any, ...]
    generated: bool = False
    setup: dict[str, Any] = field(default_factory=dict)   # robot side: faults, robot pose, ...

    def summary(self) -> dict[str, Any]:
        """What ``--list --format json`` prints for the case."""
        return {"id": self.id, "side": self.side, "description": self.description, "rules": list(self.rules),
                "profiles": list(self.profiles), "feature": self.feature, "generated": self.generated}


# ------------------------------------------------------------------------------- loading
@lru_cache(maxsize=None)
def _raw(side: Side) -> dict[str, Any]:
    text = resources.files(DATA_PACKAGE).joinpath(CASE_FILES[side]).read_text(encoding="utf-8")
    doc = yaml.safe_load(text)
    if not isinstance(doc, dict) or "cases" not in doc:
        raise CatalogueError(f"{CASE_FILES[side]}: expected a mapping with `cases`")
    return doc


@lru_cache(maxsize=1)
def catalogue_version() -> str:
    """``<version>+sha256:<hex>`` over the canonical JSON of every case file and the generator."""
    docs = {side: _json_keys(_raw(side)) for side in CASE_FILES}
    canonical = json.dumps({"generator": GENERATOR_VERSION, "files": docs}, sort_keys=True,
                           separators=(",", ":"), ensure_ascii=True, default=str)
    digest = hashlib.sha256(canonical.encode("ascii")).hexdigest()
    versions = sorted({str(doc.get("version", "0")) for doc in docs.values()})
    return f"{'/'.join(versions)}+sha256:{digest}"


def _json_keys(value: Any) -> Any:
    """Mapping keys as JSON would write them (YAML gives ints and, for `on:`/`yes:`, booleans), so
    sort_keys never compares a str with a bool; the canonical text is what json.dumps writes anyway."""
    if isinstance(value, dict):
        return {(k if isinstance(k, str) else json.dumps(k) if isinstance(k, (bool, int, float)) or k is None
                 else str(k)): _json_keys(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_json_keys(v) for v in value]
    return value


# ----------------------------------------------------------------------------- expansion
def _placeholders(profile: cat.Profile) -> dict[str, str]:
    current = _PLAUSIBLE_JOINTS if profile.current_position_len == 6 else f"{_PLAUSIBLE_JOINTS},{_PLAUSIBLE_P6}"
    return {"z6": _ZEROS6, "pose6": _PLAUSIBLE_P6, "joints6": _PLAUSIBLE_JOINTS, "current": current,
            "block": ",1" if profile.do_list_block else ""}


def fill_placeholders(text: str, values: dict[str, Any]) -> str:
    """``{name}`` placeholders of case data replaced by ``values``."""
    # Two passes: matrix values may themselves contain profile placeholders ({z6}).
    out = text
    for _ in range(2):
        for key, value in values.items():
            out = out.replace("{" + key + "}", str(value))
    return out


def _statuses(raw: Any) -> tuple[int | None, ...] | None:
    if raw is None:
        return None
    items = raw if isinstance(raw, list) else [raw]
    return tuple(None if (s is None or s == "none") else int(s) for s in items)


_STEP_KINDS: tuple[Literal["send", "fetch", "raw"], ...] = ("send", "fetch", "raw")


def _vision_step(raw: dict, values: dict[str, Any], where: str) -> VisionStep:
    kinds = [k for k in _STEP_KINDS if k in raw]
    if len(kinds) != 1:
        raise CatalogueError(f"{where}: a step needs exactly one of send / fetch / raw")
    kind = kinds[0]
    text = fill_placeholders(str(raw[kind]), values)
    if kind == "raw":
        pad = int(raw.get("pad", 0))
        if pad and len(text) < pad:
            text = text + text[-1] * (pad - len(text))
        data = text.encode("latin-1")
    else:
        data = (text + "\r").encode("ascii")
    status = _statuses(raw.get("status", "missing")) if raw.get("status", "missing") != "missing" else None
    return VisionStep(kind, data, status, bool(raw.get("new_conn", False)), float(raw.get("quiet", 0.0)))


def _rules(raw: Iterable[str], where: str) -> tuple[str, ...]:
    rules = tuple(raw)
    unknown = [r for r in rules if r not in RULES]
    if unknown:
        raise CatalogueError(f"{where}: unknown rule ID(s) {unknown}")
    return rules


def _profiles(raw: Any) -> tuple[str, ...]:
    if raw in (None, "all"):
        return tuple(cat.PROFILES)
    return tuple(str(p) for p in raw)


def _variants(entry: dict) -> list[dict[str, Any]]:
    matrix = entry.get("matrix")
    return [dict(v) for v in matrix] if matrix else [{}]


def _expand_entries(side: Side, profile: cat.Profile) -> list[Case]:
    doc = _raw(side)
    fill = _placeholders(profile)
    out: list[Case] = []
    for entry in doc["cases"]:
        for variant in _variants(entry):
            values = {**variant, **fill}
            case_id = fill_placeholders(entry["id"], variant)
            where = f"{CASE_FILES[side]}: {case_id}"
            profiles = _profiles(entry.get("profiles"))
            steps: tuple[VisionStep, ...] | tuple[RobotStep, ...]
            if side == "vision":
                steps = tuple(_vision_step(s, values, where) for s in entry["steps"])
            else:
                steps = tuple(RobotStep(fill_placeholders(str(s["call"]), values), _fill_expect(s, values))
                              for s in entry["steps"])
            setup = {k: entry[k] for k in ("faults", "robot", "timeout", "controllers") if k in entry}
            out.append(Case(case_id, side, fill_placeholders(entry["description"], values),
                            _rules(entry.get("rules", ()), where), profiles, entry.get("feature"), steps,
                            False, setup))
    if side == "vision":
        out.extend(_field_error_cases(doc.get("requests", {}), fill))
    return out


def _fill_expect(step: dict, values: dict[str, Any]) -> dict[str, Any]:
    expect = {k: v for k, v in step.items() if k != "call"}
    if "sends" in expect:
        expect["sends"] = [fill_placeholders(str(s), values) for s in expect["sends"]]
    return expect


def _field_error_cases(requests: dict, fill: dict[str, str]) -> list[Case]:
    """vision/<cmd>/fields/<variant>: every command x {too few, too many, not a number} → 3002.

    The variant is derived from a valid request, so it follows the catalogue's layouts; a
    variant that cannot exist for a command in a profile (no field to drop) is not generated."""
    out: list[Case] = []
    for cmd in sorted(int(c) for c in requests):
        spec = cat.command(cmd)
        text = fill_placeholders(str(requests[cmd] if cmd in requests else requests[str(cmd)]), fill)
        fields = text.split(",")
        for variant in FIELD_ERROR_VARIANTS:
            if variant == "too-few":
                if len(fields) < 2:
                    continue
                bad = ",".join(fields[:-1])
            elif variant == "too-many":
                bad = text + ",1"
            else:
                if len(fields) < 2:
                    continue
                bad = ",".join(fields[:-1] + ["x"])
            steps: list[VisionStep] = []
            if spec.system == "viz":    # independence: every Mech-Viz case starts with 202
                steps.append(VisionStep("send", b"202\r", (2104,)))
            steps.append(VisionStep("send", (bad + "\r").encode("ascii"), (3002,)))
            what = {"too-few": "one field too few", "too-many": "one field too many",
                    "not-a-number": "a last field that is not a number"}[variant]
            out.append(Case(f"vision/{cmd}/fields/{variant}", "vision",
                            f"{cmd} ({spec.name}) with {what} answers {cmd},3002",
                            ("STS-004", "FRM-004", "STS-003"), tuple(p for p in cat.PROFILES
                                                                      if cat.PROFILES[p].defines(cmd)),
                            spec.feature, tuple(steps), True))
    return out


# ------------------------------------------------------------------------------ selection
def cases(side: Side, profile: str | cat.Profile | None = None) -> list[Case]:
    """Every case of ``side`` that applies to ``profile``, in catalogue order."""
    prof = cat.get_profile(profile)
    return [c for c in _expand_entries(side, prof) if prof.name in c.profiles]


def select(all_cases: Iterable[Case], prefixes: Iterable[str] | None) -> list[Case]:
    """Cases whose ID equals a prefix or starts with it followed by ``/`` (``vision/102``), or
    plainly starts with it (``vision/10``)."""
    wanted = [p.rstrip("/") for p in (prefixes or []) if p]
    if not wanted:
        return list(all_cases)
    return [c for c in all_cases if any(c.id == p or c.id.startswith(p) for p in wanted)]


def features() -> tuple[str, ...]:
    return cat.OPTIONAL_FEATURES
