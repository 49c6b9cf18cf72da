"""protocol/status.py is protocol.md §6's table, code for code (docs/spec/protocol.md, the
project's own copy): every error code with the meaning §6 gives it, every success code the §4
command tables name, the robot-local codes §6 declares. Read from the spec text, not from the
module, so that a code moved or dropped in the module shows here."""
from __future__ import annotations

import re
from pathlib import Path

from arcsmm.conformance.protocol import status as st
from arcsmm.conformance.protocol.status import STATUS_CODES

SPEC = (Path(__file__).resolve().parents[2] / "docs" / "spec" / "protocol.md").read_text(encoding="utf-8")


def _section(start: str, end: str) -> str:
    return SPEC[SPEC.index(start):SPEC.index(end)]


def spec_error_meanings() -> dict[int, str]:
    """§6's lists: "Mech-Vision errors: 1001 unregistered project in solution · 1002 ..."."""
    text = " ".join(_section("## 6. Status codes", "**Reference server").split())
    out = {}
    for listed in re.findall(r"(?:Mech-Vision errors|Mech-Viz errors|Communication component|Calibration): "
                             r"(.*?)\.(?= [A-Z]|$)", text):
        for item in listed.split(" · "):
            code, meaning = item.split(" ", 1)
            out[int(code)] = meaning
    return out


def spec_command_success_codes() -> set[int]:
    """The Code column of §4's command tables."""
    return {int(c) for c in re.findall(r"\| (\d{4}) \|\s*$", _section("## 4. Commands", "## 5."), re.M)}


def test_the_spec_lists_are_read():
    errors = spec_error_meanings()
    assert len(errors) >= 80 and errors[1002] == "no vision result" and errors[7004].startswith("robot failed")
    assert {1100, 1102, 2100, 2102, 7101} <= spec_command_success_codes()


def test_every_listed_code_has_the_meaning_the_spec_gives_it():
    # The module writes "differs from" where §6 writes "≠": generated programs are ASCII.
    for code, meaning in spec_error_meanings().items():
        assert code in STATUS_CODES, code
        assert STATUS_CODES[code].meaning == meaning.replace("≠", "differs from"), code


def test_every_command_success_code_is_a_success():
    for code in spec_command_success_codes():
        assert code in STATUS_CODES and STATUS_CODES[code].success, code


def test_the_robot_local_codes_never_travel():
    local = {code for code, status in STATUS_CODES.items() if not status.on_wire}
    assert local == {3097, 3098, 3099} == set(st.LOCAL_CODES)
    assert not any(STATUS_CODES[code].success for code in local)     # each a failure the library sets
    assert all(f"{code} " in SPEC for code in local)


def test_every_catalogue_success_code_is_a_success_of_the_table():
    # 502's 2107 is named only in §7's profile table ("502 (Viz external TCP, 2107)"), not in a §4
    # row: the catalogue's success codes and the status table must still agree on it.
    from arcsmm.conformance.protocol import catalog as cat
    for command in cat.COMMANDS.values():
        for code in command.success:
            assert code in STATUS_CODES and STATUS_CODES[code].success, (command.code, code)
    assert "502 (Viz external TCP, 2107)" in SPEC


def test_project_defined_codes_span_6001_to_6199():
    from arcsmm.conformance.protocol.status import meaning
    assert meaning(6001) == meaning(6199) == "defined by the Mech-Vision project"
    assert meaning(6000) == meaning(6200) == "unknown status code"
