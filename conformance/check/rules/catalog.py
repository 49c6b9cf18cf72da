"""The rule catalogue of spec/rules.md as data: every rule's ID, level, side, text and needs.

The one place a rule's metadata lives; the checker, reports, ``check --list-rules`` and docs
read it from here. Titles are the project's short labels for reports (spec/rules.md gives each
rule's text, which stays the rule; a title never adds to it). It holds no checking logic (that lives in the ``rules_*`` modules).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Level = Literal["MUST", "SHOULD"]
Side = Literal["robot", "vision", "trace", "both"]

GROUPS: dict[str, str] = {
    "FRM": "framing (protocol.md §1)",
    "STS": "status codes (§6)",
    "SEQ": "calling sequence (§5)",
    "IDX": "indexes, counts, batching (§2, §3)",
    "VAL": "values (§2)",
    "TRC": "the trace itself (trace-format.md)",
}


@dataclass(frozen=True)
class Rule:
    id: str
    title: str             # a short label for reports (the rule is its text; the title only names it)
    level: Level
    side: Side
    program: bool          # needs the robot-program event channel (/arcs/event)
    text: str

    @property
    def group(self) -> str:
        return self.id.partition("-")[0]


def _rule(rule_id: str, title: str, level: Level, side: Side, program: bool, text: str) -> Rule:
    return Rule(rule_id, title, level, side, program, text)


RULES: dict[str, Rule] = {r.id: r for r in [
    _rule('FRM-001', 'each message ends with one \\r', 'MUST', 'both', False,
          'Every message ends with exactly one `\\r`; no other control characters inside a message. (Later rules read such a frame with the control characters removed.)'),
    _rule('FRM-002', 'decimal number fields', 'MUST', 'both', False,
          'Fields are comma-separated decimal numbers; integer fields (command, ids, counts, flags, status) carry no decimal point or exponent.'),
    _rule('FRM-003', 'one response per request, in order', 'MUST', 'vision', False,
          'Exactly one response per request, in request order, on the same connection; no unsolicited message. A request still unanswered when its connection closes, or when a complete trace ends, violates it.'),
    _rule('FRM-004', 'response echoes the command code', 'MUST', 'vision', False,
          "A response's first field echoes the request's command code (not judged when the request's first field is not an integer: then the echo is 0)."),
    _rule('FRM-005', 'request field count', 'MUST', 'robot', False,
          'A request of a command the profile defines has the field count of its layout for the given pose type / format / profile.'),
    _rule('FRM-006', 'success response field count', 'MUST', 'vision', False,
          "A success response's field count matches the layout implied by its command, counts, flags and format. (An error response's shape is judged by STS-003 alone.)"),
    _rule('FRM-007', 'command defined by the profile', 'MUST', 'robot', False,
          'The command code is one the selected profile defines.'),
    _rule('FRM-008', 'no spaces around fields', 'SHOULD', 'both', False,
          'No spaces around fields (tolerated by parsers, but not written).'),
    _rule('FRM-009', 'one request at a time per connection', 'MUST', 'robot', False,
          'A robot sends no request on a connection while an earlier request on that connection is unanswered (after a timeout it closes the connection and opens a new one, so a late reply can never be taken for the answer to a newer request).'),
    _rule('STS-001', 'the command\'s success code', 'MUST', 'vision', False,
          "A response whose status lies in a success range (1100–1199, 2100–2199, 7100–7199, 9100) carries its command's success code (1102 for 101, 1100 for 102/110, 1103 for 105/111, 1106, 1107, 1108, 2100 for 205/210, 2102, 2103, 2104, 2105, 2106, 2108, 2109, 7101, 1101 or 9100 for 901 per profile). 601 carries no status."),
    _rule('STS-002', 'error code from the command\'s range', 'MUST', 'vision', False,
          'Every other status is an error code the profile defines, from a range its command may use: Mech-Vision commands 1001–1099, 6001–6199 (project-defined) or 3001–3096; Mech-Viz commands 2001–2099 or 3001–3096; 701 7001–7099 or 3001–3096. 3097–3099 are robot-local and never on the wire.'),
    _rule('STS-003', 'error response is <cmd>,<code>', 'SHOULD', 'vision', False,
          'An error response is exactly `<cmd>,<code>`.'),
    _rule('STS-004', 'status as the reference model gives', 'MUST', 'vision', False,
          'Where the scene is known (a `scene.json` attachment, `replay --against`, `certify`), the status equals the one the reference model gives for that request.'),
    _rule('STS-005', 'no fetch after a failed 101', 'MUST', 'robot', False,
          'After a failed 101, the robot sends no fetch (102/105/110/111/106) for that project until a later 101 for it succeeds.'),
    _rule('STS-006', 'no Viz command after a failed 201', 'MUST', 'robot', False,
          'After a failed 201, the robot sends no 203/204/205/206/210 until a later 201 succeeds.'),
    _rule('STS-007', 'g_mm_status holds the reply\'s status', 'MUST', 'robot', True,
          "in the `call` event of each mm_* function that sent a command, `g_mm_status` is that reply's status (601: left as it was); after a local communication failure it is 3099; an mm_get_pos-family call with an index outside 1..pose_num leaves 3098; an unknown dispatcher option 3097; other calls leave it unchanged."),
    _rule('STS-008', 'no use of poses after a failed fetch', 'MUST', 'robot', True,
          'after a failed fetch and until the next successful fetch from that source, the program makes no mm_get_pos-family call on that store and no motion to a pose obtained from it.'),
    _rule('SEQ-001', 'fetch preceded by 101', 'MUST', 'robot', False,
          'A fetch 102/105/110/111 for a project is preceded by a 101 for that project (a failed one is STS-005).'),
    _rule('SEQ-002', '103 / 501 before the cycle\'s 101', 'MUST', 'robot', False,
          "103 and 501 for a project are sent before that cycle's 101, never between a 101 and the end of its fetch."),
    _rule('SEQ-003', 'one fetch family per cycle', 'MUST', 'robot', False,
          'One cycle uses one fetch family: 102, 105, 110 or 111, not a mix.'),
    _rule('SEQ-004', 'batch fetch continued to all-sent 1', 'SHOULD', 'robot', False,
          'After a batch with all-sent 0, the next fetch for that project is the same command, and no new 101 for it comes before all-sent 1 (other commands in between are allowed; otherwise results are discarded).'),
    _rule('SEQ-005', '207 / 208 while Mech-Viz is stopped', 'MUST', 'robot', False,
          '207 and 208 are sent while Mech-Viz is not running (before 201, or after 202).'),
    _rule('SEQ-006', '203 / 204 between 201 and 202', 'MUST', 'robot', False,
          '203 and 204 are sent only after a 201 and before the following 202 (a failed 201 is STS-006).'),
    _rule('SEQ-007', '204 before 203', 'SHOULD', 'robot', False,
          'When a Viz cycle sets both an index and a branch, 204 comes before 203.'),
    _rule('SEQ-008', 'one Viz fetch command, after 201', 'MUST', 'robot', False,
          'A Viz cycle fetches with 205 or with 210, not both; a Viz fetch is preceded by a 201 (a failed one is STS-006).'),
    _rule('SEQ-009', '106 / 206 after a completed fetch', 'MUST', 'robot', False,
          '106 for a project follows a completed 105 or 111 fetch for it since its last 101; 206 follows a completed 205 or 210 fetch since the last 201.'),
    _rule('SEQ-010', '601 first after the start', 'SHOULD', 'robot', False,
          "A 601, when a cycle sends one, is the first request on that connection after the cycle's successful 101 or 201 (the message lives 3 s). A cycle without 601 is not judged."),
    _rule('SEQ-011', '701 calibration loop order', 'MUST', 'robot', False,
          'A 701 loop starts with calibStatus 0, continues with 1 or 2 after each calibState 0, and sends no continuation after calibState 1; a loop unfinished at the end of a complete trace fails.'),
    _rule('SEQ-012', 'no fetch after the last batch', 'SHOULD', 'robot', False,
          'A fetch after the last batch (all-sent 1) without a new start is not sent.'),
    _rule('IDX-001', 'batch size within the limit', 'MUST', 'vision', False,
          'A 102/105/205 reply carries 0 < n ≤ the batch limit (20 by default; the trace metadata may declare 1–30).'),
    _rule('IDX-002', 'at most expectedCount points', 'MUST', 'vision', False,
          'With expectedCount N > 0 in 101, the points delivered over the cycle total at most N.'),
    _rule('IDX-003', 'all-sent flag kept', 'MUST', 'vision', False,
          'A batch with all-sent 0 promises more: when the robot repeats that fetch in the same cycle it gets a further batch (or an error other than the command\'s "no result" code). After all-sent 1, a repeat without a new start gets the "no result" code, not a batch. A fetch the robot abandons is judged by SEQ-004, not here. 110/111/210 carry exactly one point per reply.'),
    _rule('IDX-004', 'Vision Move position within the path', 'MUST', 'vision', False,
          "The Vision Move position is 0 or a 1-based position within the path (≤ the number of waypoints it counts over). **[decision]** A later reply of a fetch that instead repeats the first reply's position in the whole path (the absolute reading, protocol.md §5) is `NON_STRICT`, its message naming both readings."),
    _rule('IDX-005', '203 / 204 index >= 1', 'MUST', 'robot', False,
          "203's exit N and 204's index N are ≥ 1 (they select N−1)."),
    _rule('IDX-006', 'mm_get_pos index within the fetch', 'MUST', 'robot', True,
          'mm_get_pos-family indexes are within 1..pose_num of the last fetch, and index i yields the i-th point delivered (1-based).'),
    _rule('IDX-007', 'DO list of 64 entries', 'MUST', 'vision', False,
          'A DO list has exactly 64 entries, each −1 or 0–999.'),
    _rule('IDX-008', 'plan data of 21 values', 'MUST', 'vision', False,
          'Plan data has exactly 21 values; the first 10 (labels) are integers.'),
    _rule('IDX-009', 'request parameters in range', 'MUST', 'robot', False,
          "Project ID 1–99, recipe 1–99, pose type within the profile's range, expectedCount ≥ 0, wpPoseType 1–2 (210: 1–4), box dimensions > 0."),
    _rule('IDX-010', 'custom-data count matches', 'MUST', 'vision', False,
          'A 110/111/210 custom-data count N equals the number of elements that follow (a 111/210 Vision Move waypoint that ends after its plan data has N = 0).'),
    _rule('IDX-011', 'mm_get_*_data returns the point count', 'MUST', 'robot', True,
          'an mm_get_*_data call keeps fetching until all-sent 1 or an error; when it ends with all-sent 1 it returns the number of points its replies delivered, when it ends with an error it returns 0.'),
    _rule('VAL-001', 'finite poses, angles within ±360°', 'MUST', 'both', False,
          'Every pose value is finite; joint values within ±360°; Euler angles within ±360°.'),
    _rule('VAL-002', 'pose matches the pose type', 'MUST', 'robot', False,
          'The pose sent with 101/201 matches the pose type: six zeros for type 0 (judged only when the field count is right; otherwise FRM-005 alone).'),
    _rule('VAL-003', 'pose sent is the robot\'s pose', 'MUST', 'robot', True,
          'with 101 pose type 1 or 2 or 201 pose type 1, the pose sent equals the last `state` event of the matching reader (`getJointPositions`, `getToolPose`) before the request (joints rad→deg; flange m→mm and RPY rad→deg) within 0.01 mm / 0.001°; with 101 type 3 or 201 type 2, the joints sent are the ones the program passed to the start call. Without such an event, INAPPLICABLE for that request.'),
    _rule('VAL-004', 'motion goes to the fetched point', 'MUST', 'robot', True,
          'the first motion after an mm_get_pos-family call that returned a point, and that the program makes to that point, equals it (mm/deg → m/rad) within 0.001 mm / 0.0001° and keeps its orientation; concretely, the move that precedes the gripper switching on equals the point. (A motion after a failed fetch is STS-008.)'),
    _rule('VAL-005', 'values as the reference model gives', 'MUST', 'vision', False,
          "Where the scene is known, every value the scene prescribes that no more specific rule covers agrees with the reference model's response: for the certification fixture its counts, labels, positions, lists, custom and plan data counts, property values, notify messages and calibration states; for a full scene every value, floats within 1e-4 and orientations compared as rotations."),
    _rule('TRC-001', 'readable trace with metadata', 'MUST', 'trace', False,
          "The file is a readable MCAP with the project's trace metadata, schemas and channels. A file that is not MCAP, or that lacks `arcsmm.trace`, is refused (exit 2, a one-line reason naming TRC-001); a missing schema or channel is a FAIL finding."),
    _rule('TRC-002', 'no sequence gaps', 'MUST', 'trace', False,
          'Per-channel sequence numbers increase by 1 (a gap means lost frames).'),
    _rule('TRC-003', 'complete recording', 'MUST', 'trace', False,
          "The recording is complete (footer present). A truncated file is salvaged in file order; its findings up to the cut are reported, conditions judgeable only at the end of a recording (an unanswered last request, an unfinished fetch or 701 loop, open connections) are not, and the run's verdict is `TRUNCATED`."),
    _rule('TRC-004', 'log times do not go backwards', 'SHOULD', 'trace', False,
          'Log times do not go backwards within a connection.'),
    _rule('TRC-005', 'frame annotations match the text', 'MUST', 'trace', False,
          "A frame's `cmd` / `status` annotations agree with its `text` parsed as §1 allows (`null` where the text has none, and `status` always `null` for 601 responses)."),
]}

RULE_IDS: tuple[str, ...] = tuple(RULES)


def catalogue_text(width: int | None = None) -> str:
    """The catalogue as plain text, one rule per paragraph (``arcsmm check --list-rules``); with
    ``width`` (a terminal's), each paragraph wrapped to it under its rule ID."""
    import textwrap

    lines: list[str] = []
    for group, title in GROUPS.items():
        lines.append(f"{group} — {title}")
        for r in RULES.values():
            if r.group == group:
                need = " [program]" if r.program else ""
                line = f"  {r.id}  {r.level:<6} {r.side:<6}{need}  {r.title}: {r.text}"
                if width is None:
                    lines.append(line)
                else:
                    lines.extend(textwrap.wrap(line, width=max(40, width), subsequent_indent=" " * 11,
                                               break_on_hyphens=False, break_long_words=False))
        lines.append("")
    return "\n".join(lines)
