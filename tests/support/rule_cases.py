"""Helpers of the hand-written rule boundary tests (tests/check/test_rules_*.py): conversations
of frame texts and the verdicts one rule gives them. Nothing here decides an expected finding."""
from __future__ import annotations

from .in_memory import check_conversation

ZEROS = ",".join(["0.0"] * 6)
START = (f"101,1,0,0,{ZEROS}", "101,1102")          # a Mech-Vision start of project 1
VIZ_START = (f"201,0,{ZEROS}", "201,2103")           # a Mech-Viz start


def verdicts(conversation, rule: str, max_per_reply: int = 20, profile: str = "2.2") -> list[str]:
    """The verdicts of ``rule``'s findings for the conversation, in order."""
    return [f.verdict for f in check_conversation(conversation, profile=profile, max_per_reply=max_per_reply)
            if f.rule == rule]


def poses(n: int, a: float = 180.0, b: float = 0.0, c: float = 0.0) -> str:
    """n pose entries of a 102 reply: x,y,z,a,b,c,label,8th."""
    return ",".join(f"{100.0 + i},0.0,300.0,{a!r},{b!r},{c!r},1,0" for i in range(n))
