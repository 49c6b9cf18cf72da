"""What every rule reads: the exchange being judged and the rule context (spec/rules.md).

The checker (``engine``) makes one ``RuleContext`` per trace and one ``Exchange`` per request;
the rule modules in ``rules/`` take them as their first arguments, read the profile, limits and
observed state from the context and report through it. Pure: no files, no sockets.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, TypeVar

from ..protocol import catalog as cat
from ..protocol import messages as m
from ..protocol.numbers import first_int
from ..trace.records import FrameRecord
from .findings import FAIL, INAPPLICABLE, NON_STRICT, PASS, Finding, worse
from .observed_program import ObservedProgram
from .observed_vision import ObservedVision
from .reference_replay import ReferenceReplay
from .rules.catalog import RULE_IDS, RULES

T = TypeVar("T")


@dataclass(slots=True)
class Exchange:
    """One request and, once it arrives, its response; what every rule reads."""
    conn: int
    req: FrameRecord
    req_index: int
    fields: list[str]                    # request fields, read tolerantly (FRM-001)
    cmd: int | None                      # the request's first field when it is an integer
    request: m.Request | None = None     # None when the request could not be parsed
    expected: m.Response | None = None   # the reference model's answer (scene known)
    expected_status: int | None = None
    resp: FrameRecord | None = None
    resp_index: int | None = None
    resp_fields: list[str] = field(default_factory=list)
    resp_cmd: int | None = None
    response: m.Response | None = None   # None when the response could not be parsed
    claimed: set[str] = field(default_factory=set)   # rules already reported for this exchange
    status: int | None = None            # the response's status field as sent (see response_status)

    def answer(self, resp: FrameRecord, resp_index: int, fields: list[str], cmd: int | None) -> None:
        """The response arrived (read as ``framing.read_frame`` reads it)."""
        self.resp, self.resp_index, self.resp_fields, self.resp_cmd = resp, resp_index, fields, cmd
        self.status = response_status(cmd, fields)


def response_status(resp_cmd: int | None, resp_fields: list[str]) -> int | None:
    """A response's status field as sent (None for 601 and when it is not an integer)."""
    spec = cat.COMMANDS.get(resp_cmd) if resp_cmd is not None else None
    if spec is not None and not spec.status_field or len(resp_fields) < 2:
        return None
    return first_int(resp_fields[1:])


class RuleContext:
    """What rule modules see: profile, limits, shared state, and the one way to report."""

    def __init__(self, profile: cat.Profile, max_per_reply: int, replay: ReferenceReplay | None) -> None:
        self.profile = profile
        self.max_per_reply = max_per_reply
        self.replay = replay
        self.vision = ObservedVision()
        self.program = ObservedProgram()
        self.results: dict[str, str] = {rule_id: INAPPLICABLE for rule_id in RULE_IDS}
        self.out: list[Finding] = []
        self.index = 0                       # file position of the record being fed
        self._module_state: dict[str, Any] = {}

    def state(self, key: str, factory: Callable[[], T]) -> T:
        """Per-module bookkeeping (e.g. TRC-002's last sequence per channel), made on first use."""
        value = self._module_state.get(key)
        if value is None:
            value = self._module_state[key] = factory()
        return value

    def judged(self, *rule_ids: str) -> None:
        """Each rule had something to judge (PASS unless a finding says otherwise)."""
        for rule_id in rule_ids:
            if self.results[rule_id] == INAPPLICABLE:
                self.results[rule_id] = PASS

    def report(self, rule_id: str, record: object, expected: str | None, observed: str | None, *,
               side: str | None = None, conn: int | None = None, verdict: str | None = None,
               index: int | None = None, exchange: Exchange | None = None) -> None:
        """One finding. ``record`` is the offending frame/event: its ``channel``, ``sequence``,
        ``log_time``, ``conn`` and ``direction`` are read where it has them (None: none)."""
        rule = RULES[rule_id]
        if verdict is None:
            verdict = FAIL if rule.level == "MUST" else NON_STRICT
        if side is None:
            side = rule.side if rule.side != "both" else _side_of(record)
        if conn is None:
            conn = getattr(record, "conn", None)
        self.results[rule_id] = worse(verdict, self.results[rule_id])
        if exchange is not None:
            exchange.claimed.add(rule_id)
        self.out.append(Finding(
            rule=rule_id, verdict=verdict, level=rule.level, side=side, conn=conn,
            channel=getattr(record, "channel", None), sequence=getattr(record, "sequence", None),
            log_time=getattr(record, "log_time", None), expected=expected, observed=observed,
            index=self.index if index is None else index,
        ))


def _side_of(record: object) -> str:
    direction = getattr(record, "direction", None)
    return "vision" if direction == "response" else "robot"


__all__ = ["Exchange", "RuleContext"]
