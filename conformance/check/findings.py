"""Findings and verdicts (spec/rules.md "Verdicts, run verdicts, exit status").

A :class:`Finding` is one observation under one rule ID; :func:`run_verdict` folds rule
results into a run's verdict. Pure values: no checking logic, no output formatting.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable, Mapping

from ..protocol.framing import clipped

PASS = "PASS"
NON_STRICT = "NON_STRICT"
FAIL = "FAIL"
INAPPLICABLE = "INAPPLICABLE"
TRUNCATED = "TRUNCATED"
ERROR = "ERROR"

VERDICTS = (PASS, NON_STRICT, FAIL, INAPPLICABLE, TRUNCATED, ERROR)
# A run takes the first that applies (rules.md); INAPPLICABLE only when every rule was.
RUN_ORDER = (ERROR, FAIL, TRUNCATED, NON_STRICT, PASS)

# The keys of a finding in the --format json contract (docs/contracts.md), in its order.
FINDING_KEYS = ("rule", "verdict", "level", "side", "conn", "channel", "sequence", "log_time",
                "case", "expected", "observed")


MAX_FINDING_TEXT = 600   # characters of a finding's expected / observed


@dataclass(frozen=True)
class Finding:
    rule: str
    verdict: str
    level: str
    side: str                      # the party that broke the rule: robot | vision | trace
    conn: int | None = None
    channel: str | None = None
    sequence: int | None = None
    log_time: int | None = None
    case: str | None = None
    expected: str | None = None
    observed: str | None = None
    # Position of the offending record in file order (for --annotate); not part of the report.
    index: int | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        # A report is bounded whatever the wire held: a 64 KB frame is not copied whole into one.
        for name in ("expected", "observed"):
            value = getattr(self, name)
            shown = clipped(value, MAX_FINDING_TEXT) if isinstance(value, str) else value
            if shown is not value:
                object.__setattr__(self, name, shown)

    def to_dict(self) -> dict[str, Any]:
        return {key: getattr(self, key) for key in FINDING_KEYS}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Finding":
        # A JSON finding's values, each as its field holds it; a key missing is None.
        values: dict[str, Any] = {key: data.get(key) for key in FINDING_KEYS}
        return cls(**values)


def run_verdict(rule_results: Mapping[str, str] | Iterable[str]) -> str:
    """ERROR > FAIL > TRUNCATED > NON_STRICT > PASS; INAPPLICABLE only when all were (or none ran)."""
    values = list(rule_results.values()) if isinstance(rule_results, Mapping) else list(rule_results)
    for verdict in RUN_ORDER:
        if verdict in values:
            return verdict
    return INAPPLICABLE


def worse(a: str, b: str) -> str:
    """The more severe of two rule results (for folding several findings into one rule result)."""
    return min(a, b, key=(*RUN_ORDER, INAPPLICABLE).index)


def harness_error(exc: BaseException, expected: str, case: str | None = None) -> Finding:
    """arcsmm itself failed, not the implementation: TRC-001 ("reading the trace") with verdict
    ERROR, so the run says so and the command exits 3 instead of crashing."""
    return Finding("TRC-001", ERROR, "MUST", "trace", case=case, expected=expected,
                   observed=f"internal error: {type(exc).__name__}: {exc}")
