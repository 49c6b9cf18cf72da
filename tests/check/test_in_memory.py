"""The in-memory feed (tests/support/in_memory.py) gives the findings ``check_trace`` gives for the
same conversation written to a real MCAP file, so tests that need no file may skip writing one."""
from __future__ import annotations

from pathlib import Path

import pytest

from arcsmm.conformance.report.checking import check_trace
from arcsmm.conformance.trace.synthetic import SyntheticTrace

from ..support.in_memory import check_conversation

P6 = "800.0,-240.0,120.0,180.0,0.0,45.0"
CONVERSATIONS: dict[str, list[tuple[str, str | None]]] = {
    "clean": [("101,1,0,0,0,0,0,0,0,0", "101,1102"), ("102,1", f"102,1100,1,1,0,{P6},1,0")],
    "fetch-before-trigger": [("102,1", "102,1100,1,0")],
    "garbled-value": [("202", "202,2200"), ("207,2", "207,2109,fast")],
    "wrong-echo": [("101,1,0,0,0,0,0,0,0,0", "102,1102")],
    "unanswered": [("101,1,0,0,0,0,0,0,0,0", None)],
}


def _on_file(path: Path, conversation) -> list[tuple[str, str]]:
    with SyntheticTrace(path) as trace:
        for request, response in conversation:
            if response is None:
                trace.request(request)
            else:
                trace.ask(request, response)
        trace.close()
    return [(f.rule, f.verdict) for f in check_trace(path).run.findings]


@pytest.mark.parametrize("name", CONVERSATIONS)
def test_in_memory_findings_are_the_files_findings(tmp_path: Path, name: str) -> None:
    conversation = CONVERSATIONS[name]
    in_memory = [(f.rule, f.verdict) for f in check_conversation(conversation)]
    assert in_memory == _on_file(tmp_path / f"{name}.mcap", conversation)
    if name != "clean":
        assert in_memory, f"{name}: a broken conversation must give findings"
    else:
        assert in_memory == []
