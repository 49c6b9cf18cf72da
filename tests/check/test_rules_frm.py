"""FRM rules (framing, protocol.md §1; layouts §4; profiles §7) at their edges (docs/spec/rules.md).

Expected findings are written here by hand from each rule's sentence, never produced by the
checker: the limit itself passes, one step past it fails, on both sides.

``check_conversation`` writes every text with one ``\\r``; where a test needs the bytes themselves
(control characters, a missing or an extra ``\\r``, several connections, a response on its own, a
truncated trace) it builds the records with the local helpers below (``wire``), as a recorder
would have written them.
"""
from __future__ import annotations

import dataclasses

import pytest

from arcsmm.conformance.check.engine import Checker
from arcsmm.conformance.check.findings import Finding
from arcsmm.conformance.protocol import catalog as cat
from arcsmm.conformance.trace.format import TOPIC_CONNECTION
from arcsmm.conformance.trace.records import ConnectionRecord, FrameRecord, TraceRecord

from ..support.in_memory import check_conversation
from ..support.rule_cases import ZEROS, START, VIZ_START, verdicts, poses

T0 = 1_700_000_000_000_000_000
STEP_NS = 1_000_000


# ------------------------------------------------------------------------------- local helpers
# Events of a recording: ("open" | "close" | "reset", conn) or ("request" | "response", conn, bytes,
# partial). Frame bytes are taken as given: nothing adds a "\r".
def rq(data: str, conn: int = 1, partial: bool = False) -> tuple:
    return ("request", conn, data.encode("latin-1"), partial)


def rs(data: str, conn: int = 1, partial: bool = False) -> tuple:
    return ("response", conn, data.encode("latin-1"), partial)


def opened(conn: int = 1) -> tuple:
    return ("open", conn)


def closed(conn: int = 1, event: str = "close") -> tuple:
    return (event, conn)


def wire(*events: tuple, profile: str = "2.2", complete: bool = True) -> list[Finding]:
    """Every finding for the recording: records made in order, sequence numbers per channel."""
    checker = Checker(cat.get_profile(profile), 20)
    sequences: dict[str, int] = {}
    now = T0
    found: list[Finding] = []

    def next_sequence(channel: str) -> int:
        sequences[channel] = sequences.get(channel, 0) + 1
        return sequences[channel]

    for event in events:
        now += STEP_NS
        if event[0] in ("request", "response"):
            direction, conn, data, partial = event
            record: TraceRecord = FrameRecord.of(conn, direction, next_sequence(direction), now, data, partial)
        else:
            kind, conn = event
            record = ConnectionRecord(conn, kind, f"127.0.0.1:{40000 + conn}", TOPIC_CONNECTION,
                                      next_sequence(TOPIC_CONNECTION), now, {})
        found.extend(checker.feed(record))
    found.extend(checker.finish(complete=complete))
    return found


def of(found: list[Finding], rule: str) -> list[str]:
    return [f.verdict for f in found if f.rule == rule]


def sides(found: list[Finding], rule: str) -> list[str]:
    return [f.side for f in found if f.rule == rule]


START_R = f"101,1,0,0,{ZEROS}\r"
STARTED_R = "101,1102\r"
FETCH_R = "102,1\r"
FETCHED_R = f"102,1100,1,1,0,{poses(1)}\r"


# ---------------------------------------------------------------------------------------- FRM-001
# "Every message ends with exactly one `\r`; no other control characters inside a message. (Later
# rules read such a frame with the control characters removed.)" (MUST, both: each finding names
# the party.) Precedence 6: "bytes that arrived without `\r` before the timeout are FRM-001;
# nothing at all is FRM-003."
def test_frm_001_one_terminator_passes():
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), rs(FETCHED_R), closed())
    assert of(found, "FRM-001") == []


@pytest.mark.parametrize("control", ["\x00", "\t", "\n", "\x0b", "\x1b", "\x1f", "\x7f"])
@pytest.mark.parametrize("direction", ["request", "response"])
def test_frm_001_a_control_character_inside(control, direction):
    request, response = FETCH_R, FETCHED_R
    if direction == "request":
        request = f"102,{control}1\r"
    else:
        response = response.replace(",1,1,0,", f",1,{control}1,0,", 1)
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(request), rs(response), closed())
    assert of(found, "FRM-001") == ["FAIL"]
    assert sides(found, "FRM-001") == ["robot" if direction == "request" else "vision"]


@pytest.mark.parametrize("text", [" ", "~", "0"])
def test_frm_001_a_printable_character_is_no_control_character(text):
    # A space (FRM-008's) or any other printable byte is not FRM-001's.
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(f"102,{text}1\r"), rs("102,1100\r"), closed())
    assert of(found, "FRM-001") == []


@pytest.mark.parametrize("direction", ["request", "response"])
def test_frm_001_a_frame_is_read_with_its_control_characters_removed(direction):
    # "102,\t1" is read as "102,1": one FRM-001 finding and nothing else about it (no malformed
    # field, no wrong field count, the fetch follows its start). A reply too: its points are read.
    request, response = FETCH_R, FETCHED_R
    if direction == "request":
        request = "102,\t1\r"
    else:
        response = FETCHED_R.replace(",1,1,0,", ",1,1,0,\x01", 1)
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(request), rs(response), closed())
    assert [(f.rule, f.verdict) for f in found if f.verdict != "PASS"] == [("FRM-001", "FAIL")]


@pytest.mark.parametrize("direction", ["request", "response"])
def test_frm_001_a_missing_terminator_is_cut_off_by_the_close(direction):
    # The bytes arrived without "\r" before the connection closed: FRM-001, and (for a response)
    # the request was not left with nothing at all, so not FRM-003 (precedence 6).
    if direction == "request":
        events = [opened(), rq(START_R), rs(STARTED_R), rq("102,1", partial=True), closed()]
    else:
        events = [opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), rs("102,1100,1,1", partial=True), closed()]
    found = wire(*events)
    assert of(found, "FRM-001") == ["FAIL"]
    assert sides(found, "FRM-001") == ["robot" if direction == "request" else "vision"]
    assert of(found, "FRM-003") == []


@pytest.mark.parametrize("overlong", [True, False, None])
def test_frm_001_an_overlong_frame_is_explained_as_one(overlong):
    # The recorder keeps the first 64 KiB of a frame with no terminator and marks the record
    # "overlong" (trace-format.md); the finding says so, instead of "no terminator", only then.
    raw = {} if overlong is None else {"overlong": overlong}
    cut = dataclasses.replace(FrameRecord.of(1, "response", 2, T0 + 2, b"102,1100,1," + b"9" * 100, True), raw=raw)
    checker = Checker(cat.get_profile("2.2"), 20)
    found = [f for record in (FrameRecord.of(1, "request", 1, T0 + 1, FETCH_R.encode()), cut)
             for f in checker.feed(record) if f.rule == "FRM-001"]
    assert [f.verdict for f in found] == ["FAIL"]
    observed = found[0].observed or ""
    assert ("bytes the recorder keeps of a frame (an overlong message" in observed) is (overlong is True)
    assert observed.endswith("(no terminator)") is (overlong is not True)


def test_frm_001_nothing_at_all_is_frm_003_not_frm_001():
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), closed())
    assert of(found, "FRM-001") == []
    assert of(found, "FRM-003") == ["FAIL"]


@pytest.mark.parametrize("data", [
    "102,1\r\r",            # two terminators at the end of one frame
    "102\r,1\r",            # a "\r" inside the message
    "102,1\r\n",            # a control character after the terminator
])
def test_frm_001_not_exactly_one_terminator_in_a_frame(data):
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(data), rs(FETCHED_R), closed())
    assert of(found, "FRM-001") == ["FAIL"]
    assert sides(found, "FRM-001") == ["robot"]


@pytest.mark.parametrize("extra, expected", [
    # An extra "\r" after a frame ("102,1\r\r"): a recorder splits it off as an empty frame.
    ("\r", ["FAIL"]),
    ("\n\r", ["FAIL"]),          # "\r\n\r": the "\n" ignored, then an empty frame
    ("\n102,1\r", ["FAIL"]),    # "\r\n": the "\n" begins the next frame
    ("\n", ["FAIL"]),           # ... or is all that follows (cut off by the close)
])
def test_frm_001_an_extra_terminator_as_a_recorder_splits_it(extra, expected):
    events = [opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), rs(FETCHED_R)]
    if extra.endswith("\r"):
        events.append(rq(extra))
    else:
        events.append(rq(extra, partial=True))
    found = wire(*events, closed())
    assert of(found, "FRM-001") == expected
    assert set(sides(found, "FRM-001")) == {"robot"}


def test_frm_001_a_second_ordinary_request_is_no_extra_terminator():
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), rs(FETCHED_R), rq(START_R), rs(STARTED_R),
                 closed())
    assert of(found, "FRM-001") == []


def test_frm_001_an_extra_terminator_is_the_robots_alone():
    # "102,1\r\r": the vision system answers the 102 and ignores the empty frame (protocol.md §1).
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), rq("\r"), rs(FETCHED_R), closed())
    assert [(f.rule, f.verdict, f.side) for f in found if f.verdict != "PASS"] == [("FRM-001", "FAIL", "robot")]


def test_frm_001_an_empty_response_frame_is_the_vision_systems_and_pairs_with_nothing():
    # "102,1100,...\r\r" from the vision side: the extra \r is its FRM-001, not an unsolicited reply.
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), rs(FETCHED_R), rs("\r"), closed())
    assert [(f.rule, f.verdict, f.side) for f in found if f.verdict != "PASS"] == [("FRM-001", "FAIL", "vision")]


# ---------------------------------------------------------------------------------------- FRM-002
# "Fields are comma-separated decimal numbers; integer fields (command, ids, counts, flags, status)
# carry no decimal point or exponent." (MUST, both.)
@pytest.mark.parametrize("sent, expected", [
    ("102,1", []),
    ("102,1.0", ["FAIL"]),          # an id with a decimal point
    ("102,1.", ["FAIL"]),
    ("102,1e0", ["FAIL"]),          # ... or an exponent
    ("102.0,1", ["FAIL"]),          # the command
    ("102,abc", ["FAIL"]),          # not a number
    ("102,0x1", ["FAIL"]),          # not decimal
    ("102,1 0", ["FAIL"]),          # a space inside a number
    ("102,+1", []),                 # a leading + is decimal text (protocol.md §1): no point, no exponent
    ("601,abc", []),                # 601's extra request fields are ignored (protocol.md §4): not fields
])
def test_frm_002_integer_fields_of_a_request(sent, expected):
    reply = "601,0" if sent.startswith("601") else f"102,1100,1,1,0,{poses(1)}"
    found = check_conversation([START, (sent, reply)])
    assert of(found, "FRM-002") == expected
    assert set(sides(found, "FRM-002")) <= {"robot"}


@pytest.mark.parametrize("field, expected", [
    ("0", []), ("1", []), ("1.0", ["FAIL"]), ("1e0", ["FAIL"]), ("", ["FAIL"]),
])
def test_frm_002_the_expected_count_of_a_start(field, expected):
    assert verdicts([(f"101,1,{field},0,{ZEROS}", "101,1102")], "FRM-002") == expected


@pytest.mark.parametrize("value, expected", [
    ("180", []), ("180.0", []), ("-0", []), ("95.7806", []), ("+5.5", []), ("-0.5", []),  # §1 allows these
    ("abc", ["FAIL"]), ("0x10", ["FAIL"]), ("", ["FAIL"]),
    # "plain decimal text" (protocol.md §1), never exponents: the checker reads an exponent as no
    # decimal number even in a float field, a defensible reading of "decimal numbers".
    ("1e2", ["FAIL"]), ("1E2", ["FAIL"]),
])
def test_frm_002_float_fields_of_a_start(value, expected):
    joints = ",".join([value] + ["10.0"] * 5)
    assert verdicts([(f"101,1,0,3,{joints}", "101,1102")], "FRM-002") == expected


@pytest.mark.parametrize("response, expected", [
    (f"102,1100,1,1,0,{poses(1)}", []),
    (f"102,1100.0,1,1,0,{poses(1)}", ["FAIL"]),         # the status
    (f"102,1100,1.0,1,0,{poses(1)}", ["FAIL"]),         # the all-sent flag
    (f"102,1100,1,1.0,0,{poses(1)}", ["FAIL"]),         # the count
    (f"102,1100,1,1e0,0,{poses(1)}", ["FAIL"]),
    ("102,1100,1,1,0,100.0,0.0,300.0,180.0,0.0,0.0,1.0,0", ["FAIL"]),   # the label
    ("102,1100,1,1,0,100,0,300,180,-0,+0.0,1,0", []),   # floats without a decimal point, -0, a leading +
    ("102,1100,1,1,0,100.0,0.0,3oo.0,180.0,0.0,0.0,1,0", ["FAIL"]),     # a pose value that is no number
])
def test_frm_002_fields_of_a_response(response, expected):
    found = check_conversation([START, ("102,1", response)])
    assert of(found, "FRM-002") == expected
    assert set(sides(found, "FRM-002")) <= {"vision"}


@pytest.mark.parametrize("response, expected", [
    ("601,0", []), ("601,7", []), ("601,abc", ["FAIL"]), ("601,1.5", ["FAIL"]),   # the message: a positive integer
])
def test_frm_002_the_message_of_a_notify_response(response, expected):
    found = check_conversation([("601", response)])
    assert of(found, "FRM-002") == expected
    assert set(sides(found, "FRM-002")) <= {"vision"}


@pytest.mark.parametrize("direction", ["request", "response"])
def test_frm_002_a_pose_value_with_a_decimal_point_in_a_spaced_frame(direction):
    # A space is FRM-008's; it does not turn a decimal point in a pose field, which may carry one,
    # into an FRM-002 (only the integer fields may not).
    pose = " 0.5," + ",".join(["10.0"] * 5)
    if direction == "request":
        found = check_conversation([(f"101,1,0,3,{pose}", "101,1102")])
    else:
        found = check_conversation([START, ("102,1", f"102,1100,1,1,0,{pose},1,0")])
    assert of(found, "FRM-008") == ["NON_STRICT"]     # a SHOULD
    assert of(found, "FRM-002") == []


# FRM-006: "A success response has exactly the fields its layout defines for the profile."
@pytest.mark.parametrize("response, expected", [
    ("102", "102,<status>..."),                                       # not even a status
    ("102,1100", "the field count of the 102 success layout"),        # a status and nothing after it
    ("102,1100,1", "the field count of the 102 success layout"),
])
def test_frm_006_names_what_a_short_success_response_lacks(response, expected):
    found = check_conversation([START, ("102,1", response)])
    assert [(f.verdict, f.expected) for f in found if f.rule == "FRM-006"] == [("FAIL", expected)]


@pytest.mark.parametrize("sent", ["102.0,1", "102.0, 1"])
def test_frm_002_a_command_code_with_a_decimal_point_is_field_0(sent):
    found = check_conversation([START, (sent, "102,1100,1,1,0," + poses(1))])
    assert [(f.verdict, f.expected) for f in found if f.rule == "FRM-002"] == [
        ("FAIL", "field 0 an integer command code")]


@pytest.mark.parametrize("response, expected", [("102,1002", []), ("102,1002.0", ["FAIL"]), ("102,1e3", ["FAIL"])])
def test_frm_002_the_status_of_an_error_response(response, expected):
    assert verdicts([START, ("102,1", response)], "FRM-002") == expected


def test_frm_002_a_malformed_frame_is_read_tolerantly():
    # Precedence 1: "a frame that breaks FRM-001 or FRM-002 is reported so and then read
    # tolerantly": "102,1.0" is still a 102 of two fields.
    found = check_conversation([START, ("102,1.0", f"102,1100,1,1,0,{poses(1)}")])
    assert of(found, "FRM-002") == ["FAIL"]
    assert of(found, "FRM-005") == []


# ---------------------------------------------------------------------------------------- FRM-003
# "Exactly one response per request, in request order, on the same connection; no unsolicited
# message. A request still unanswered when its connection closes, or when a complete trace ends,
# violates it." (MUST, vision.)
def test_frm_003_one_response_per_request_passes():
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), rs(FETCHED_R), closed())
    assert of(found, "FRM-003") == []


def test_frm_003_one_connection_per_command_passes():
    found = wire(opened(1), rq(START_R, 1), rs(STARTED_R, 1), closed(1),
                 opened(2), rq(FETCH_R, 2), rs(FETCHED_R, 2), closed(2))
    assert of(found, "FRM-003") == []


@pytest.mark.parametrize("ending", ["close", "reset"])
def test_frm_003_unanswered_when_the_connection_closes(ending):
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), closed(event=ending))
    assert of(found, "FRM-003") == ["FAIL"]
    assert sides(found, "FRM-003") == ["vision"]


@pytest.mark.parametrize("complete, expected", [
    (True, ["FAIL"]),      # a complete trace ends with the request unanswered
    (False, []),           # a truncated one: judgeable only at the end of a recording (TRC-003)
])
def test_frm_003_unanswered_when_the_trace_ends(complete, expected):
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), complete=complete)
    assert of(found, "FRM-003") == expected


def test_frm_003_unanswered_at_the_end_through_check_conversation():
    assert verdicts([START, ("102,1", None)], "FRM-003") == ["FAIL"]


def test_frm_003_an_unsolicited_response():
    found = wire(opened(), rs("601,0\r"), rq(START_R), rs(STARTED_R), closed())
    assert of(found, "FRM-003") == ["FAIL"]
    assert sides(found, "FRM-003") == ["vision"]


def test_frm_003_a_second_response_to_one_request():
    found = wire(opened(), rq(START_R), rs(STARTED_R), rs(STARTED_R), closed())
    assert of(found, "FRM-003") == ["FAIL"]


def test_frm_003_a_response_on_another_connection():
    # The request on connection 1 is never answered there (FAIL when 1 closes); the response on
    # connection 2 answers nothing sent on 2 (unsolicited: FAIL). Two observations.
    found = wire(opened(1), opened(2), rq(START_R, 1), rs(STARTED_R, 2), closed(1), closed(2))
    assert of(found, "FRM-003") == ["FAIL", "FAIL"]
    assert {f.conn for f in found if f.rule == "FRM-003"} == {1, 2}


def test_frm_003_interleaved_connections_each_answered_pass():
    found = wire(opened(1), opened(2), rq(START_R, 1), rq("601\r", 2), rs("601,0\r", 2), rs(STARTED_R, 1),
                 closed(1), closed(2))
    assert of(found, "FRM-003") == []


@pytest.mark.parametrize("events", [
    # Answers swapped on one connection, and answers swapped between two connections.
    [opened(), rq(START_R), rq("601\r"), rs("601,0\r"), rs(STARTED_R), closed()],
    [opened(1), opened(2), rq(START_R, 1), rq("601\r", 2), rs(STARTED_R, 2), rs("601,0\r", 1), closed(1), closed(2)],
])
def test_frm_003_answers_out_of_order_are_wrong_echoes(events):
    # Responses carry no request number: they pair with requests by position on their connection,
    # so an answer out of request order (or on the other connection) is seen as a response that
    # does not echo its request's command, FRM-004's (each response once), not as a second finding
    # of FRM-003: every request still got exactly one response on its connection. The sentence of
    # FRM-003 also names "in request order"; the checker's positional reading is a defensible one.
    found = wire(*events)
    assert of(found, "FRM-003") == []
    assert of(found, "FRM-004") == ["FAIL", "FAIL"]


def test_frm_003_pipelined_requests_answered_in_order_pass():
    # The robot breaks FRM-009; the vision system answers each request once, in order.
    found = wire(opened(), rq(START_R), rq("601\r"), rs(STARTED_R), rs("601,0\r"), closed())
    assert of(found, "FRM-003") == []


# ---------------------------------------------------------------------------------------- FRM-004
# "A response's first field echoes the request's command code (not judged when the request's
# first field is not an integer: then the echo is 0)." (MUST, vision.)
@pytest.mark.parametrize("sent, response, expected", [
    (f"101,1,0,0,{ZEROS}", "101,1102", []),
    (f"101,1,0,0,{ZEROS}", "102,1102", ["FAIL"]),
    (f"101,1,0,0,{ZEROS}", "0,1102", ["FAIL"]),
    ("102,1", "102,1020", []),                   # an error response echoes too
    ("102,1", "101,1020", ["FAIL"]),
    ("102,1", "0,3002", ["FAIL"]),               # the request's first field is an integer: echo it
    ("999", "999,3001", []),                     # an unknown command is echoed
    ("999", "0,3001", ["FAIL"]),
    ("601", "601,0", []),
    ("601", "602,0", ["FAIL"]),
    ("abc,1", "0,3002", []),                     # first field no integer: the echo is 0
    ("abc,1", "7,3002", []),                     # ... and it is not judged
])
def test_frm_004_the_echo(sent, response, expected):
    found = check_conversation([(sent, response)])
    assert of(found, "FRM-004") == expected
    assert set(sides(found, "FRM-004")) <= {"vision"}


def test_frm_004_a_first_field_that_is_no_number_is_frm_002s():
    # "abc" is no integer: one observation, reported as FRM-002 (precedence 1: "reported so and then
    # read tolerantly"), where a tolerant reading finds no code to compare. The checker reads it so,
    # a defensible reading of "one observation, one finding"; a wrong number is FRM-004's (above).
    found = check_conversation([(f"101,1,0,0,{ZEROS}", "abc,1102")])
    assert of(found, "FRM-002") == ["FAIL"]
    assert sides(found, "FRM-002") == ["vision"]
    assert of(found, "FRM-004") == []


# ---------------------------------------------------------------------------------------- FRM-005
# "A request of a command the profile defines has the field count of its layout for the given pose
# type / format / profile." (MUST, robot.) Precedence 3: "IDX-007 / IDX-008 / IDX-010 and VAL-002
# over FRM-005 / FRM-006 for the same field"; VAL-002 is "judged only when the field count is right;
# otherwise FRM-005 alone".
def values(n: int, value: str = "1.0") -> str:
    return ",".join([value] * n)


def with_values(head: str, n: int, value: str = "1.0") -> str:
    return f"{head},{values(n, value)}" if n else head


@pytest.mark.parametrize("profile, pose_type, n, expected", [
    # 101 pose type 0: six zeros; 1: current joints P6 then flange P6 (P12); 2: flange P6; 3: joints P6.
    ("2.2", 0, 6, []), ("2.2", 0, 5, ["FAIL"]), ("2.2", 0, 7, ["FAIL"]), ("2.2", 0, 0, ["FAIL"]),
    ("2.2", 1, 12, []), ("2.2", 1, 11, ["FAIL"]), ("2.2", 1, 13, ["FAIL"]), ("2.2", 1, 6, ["FAIL"]),
    ("2.2", 2, 6, []), ("2.2", 2, 5, ["FAIL"]), ("2.2", 2, 7, ["FAIL"]), ("2.2", 2, 12, ["FAIL"]),
    ("2.2", 3, 6, []), ("2.2", 3, 5, ["FAIL"]), ("2.2", 3, 7, ["FAIL"]),
    ("1.8", 1, 12, []), ("1.8", 1, 6, ["FAIL"]), ("1.8", 3, 6, []), ("1.8", 3, 7, ["FAIL"]),
    # profile 1.6: pose type 1 is six current joints.
    ("1.6", 1, 6, []), ("1.6", 1, 5, ["FAIL"]), ("1.6", 1, 7, ["FAIL"]), ("1.6", 1, 12, ["FAIL"]),
    ("1.6", 2, 6, []), ("1.6", 2, 7, ["FAIL"]),
])
def test_frm_005_a_mech_vision_start(profile, pose_type, n, expected):
    request = with_values(f"101,1,0,{pose_type}", n, "0.0" if pose_type == 0 else "1.0")
    reply = "101,1102" if not expected else "101,3002"
    assert verdicts([(request, reply)], "FRM-005", profile=profile) == expected


@pytest.mark.parametrize("pose_type, n, expected", [
    (0, 6, []), (0, 5, ["FAIL"]), (0, 7, ["FAIL"]),
    (1, 12, []), (1, 11, ["FAIL"]), (1, 13, ["FAIL"]),
    (2, 6, []), (2, 5, ["FAIL"]), (2, 7, ["FAIL"]),
])
def test_frm_005_a_mech_viz_start(pose_type, n, expected):
    request = with_values(f"201,{pose_type}", n, "0.0" if pose_type == 0 else "1.0")
    reply = "201,2103" if not expected else "201,3002"
    assert verdicts([(request, reply)], "FRM-005") == expected


@pytest.mark.parametrize("n, frm_005, val_002", [
    (6, [], ["FAIL"]),          # the right count: the values are VAL-002's
    (5, ["FAIL"], []),          # a wrong count: FRM-005 alone
    (7, ["FAIL"], []),
])
def test_frm_005_a_type_0_pose_that_is_not_zeros_goes_to_val_002(n, frm_005, val_002):
    request = with_values("101,1,0,0", n, "5.0")
    found = check_conversation([(request, "101,1102")])
    assert of(found, "FRM-005") == frm_005
    assert of(found, "VAL-002") == val_002


# Fixed layouts: (the conversation before, the request's head, its field count in the layout, reply).
FIXED = {
    "102": ([START], "102", 2, "102,1002"),
    "103": ([], "103", 3, "103,1107"),
    "105": ([START], "105", 3, "105,1002"),
    "110": ([START], "110", 2, "110,1002"),
    "111": ([START], "111", 3, "111,1002"),
    "501": ([], "501", 5, "501,1108"),
    "202": ([VIZ_START], "202", 1, "202,2104"),
    "203": ([VIZ_START], "203", 3, "203,2105"),
    "204": ([VIZ_START], "204", 3, "204,2106"),
    "205": ([VIZ_START], "205", 2, "205,2022"),
    "207": ([], "207", 2, "207,2109,1"),
    "208": ([], "208", 2, "208,2108"),
    "210": ([VIZ_START], "210", 2, "210,2022"),
    "601": ([], "601", 1, "601,0"),
    "701": ([], "701", 14, f"701,7101,1,{ZEROS},{ZEROS}"),
    "901": ([], "901", 1, "901,9100,1,1,1"),
}


def fixed_cases():
    for command in sorted(FIXED):
        count = FIXED[command][2]
        yield command, 0, []                                # the layout's count
        if count > 1:                                       # (a command alone has no fewer)
            yield command, -1, ["FAIL"]
        # 601's layout ends with "extra request fields are ignored" (protocol.md §4): they are no
        # other layout's field count; every other command's count + 1 fails.
        yield command, 1, [] if command == "601" else ["FAIL"]


@pytest.mark.parametrize("command, delta, expected", list(fixed_cases()))
def test_frm_005_fixed_layouts(command, delta, expected):
    before, head, count, reply = FIXED[command]
    # Every field after the command is an integer 1 (a valid id, flag, format or status here),
    # but 701's, which start with calibStatus 0.
    fill = ["1"] * (count - 1 + delta)
    if command == "701" and fill:
        fill[0] = "0"
    request = ",".join([head, *fill])
    assert verdicts([*before, (request, reply)], "FRM-005") == expected


@pytest.mark.parametrize("profile, sent, expected", [
    # 106: profiles <= 2.0 `106,proj`; >= 2.1 `106,proj,blockNum`.
    ("2.2", "106,1,1", []), ("2.2", "106,1", ["FAIL"]), ("2.2", "106,1,1,1", ["FAIL"]),
    ("2.1", "106,1,1", []), ("2.1", "106,1", ["FAIL"]),
    ("1.8", "106,1", []), ("1.8", "106,1,1", ["FAIL"]), ("1.8", "106", ["FAIL"]),
    ("1.6", "106,1", []), ("1.6", "106,1,1", ["FAIL"]),
])
def test_frm_005_the_mech_vision_do_list_per_profile(profile, sent, expected):
    path = ("105,1,2", f"105,1103,1,1,0,{poses(1)}")
    reply = f"106,1106,{values(64, '-1')}"
    assert verdicts([START, path, (sent, reply)], "FRM-005", profile=profile) == expected


@pytest.mark.parametrize("profile, sent, expected", [
    # 206: profiles <= 2.0 bare; >= 2.1 `206,blockNum`.
    ("2.2", "206,1", []), ("2.2", "206", ["FAIL"]), ("2.2", "206,1,1", ["FAIL"]),
    ("2.1", "206,1", []), ("2.1", "206", ["FAIL"]),
    ("1.8", "206", []), ("1.8", "206,1", ["FAIL"]),
    ("1.6", "206", []), ("1.6", "206,1", ["FAIL"]),
])
def test_frm_005_the_mech_viz_do_list_per_profile(profile, sent, expected):
    fetch = ("205,1", f"205,2100,1,1,0,{poses(1)}")
    reply = f"206,2102,{values(64, '-1')}"
    assert verdicts([VIZ_START, fetch, (sent, reply)], "FRM-005", profile=profile) == expected


@pytest.mark.parametrize("sent", ["999,1,2,3", "999", "502,1,2,3,4,5,6,7,8,9"])
def test_frm_005_a_command_the_profile_does_not_define_is_not_judged(sent):
    # "A request of a command the profile defines": an undefined one is FRM-007's alone.
    found = check_conversation([(sent, f"{sent.split(',')[0]},3001")])
    assert of(found, "FRM-005") == []
    assert of(found, "FRM-007") == ["FAIL"]


def test_frm_005_spaces_around_fields_are_not_fields():
    found = check_conversation([START, ("102, 1", f"102,1100,1,1,0,{poses(1)}")])
    assert of(found, "FRM-005") == []


# ---------------------------------------------------------------------------------------- FRM-006
# "A success response's field count matches the layout implied by its command, counts, flags and
# format. (An error response's shape is judged by STS-003 alone.)" (MUST, vision.) Precedence 3:
# IDX-007 (DO list), IDX-008 (plan data), IDX-010 (custom-data count) over FRM-006 for the same
# field; precedence 4: STS-003 over FRM-006 for error responses.
def extra(reply: str) -> str:
    return reply + ",0"


def short(reply: str) -> str:
    return reply.rsplit(",", 1)[0]


def waypoints(n: int) -> str:
    return ",".join(f"{10.0 + i},20.0,30.0,40.0,50.0,60.0,0,0" for i in range(n))


SHAPES = {"exact": lambda reply: reply, "one more": extra, "one fewer": short}


@pytest.mark.parametrize("shape, expected", [("exact", []), ("one more", ["FAIL"]), ("one fewer", ["FAIL"])])
@pytest.mark.parametrize("n", [1, 3, 20])
def test_frm_006_a_vision_result(n, shape, expected):
    # `102,1100,allSent,n,0,` n × (x,y,z,a,b,c,label,8th): 5 + 8n fields.
    reply = SHAPES[shape](f"102,1100,1,{n},0,{poses(n)}")
    assert verdicts([START, ("102,1", reply)], "FRM-006") == expected


@pytest.mark.parametrize("shape, expected", [("exact", []), ("one more", ["FAIL"]), ("one fewer", ["FAIL"])])
@pytest.mark.parametrize("n", [1, 2])
def test_frm_006_a_planned_path(n, shape, expected):
    reply = SHAPES[shape](f"105,1103,1,{n},0,{waypoints(n)}")
    assert verdicts([START, ("105,1,1", reply)], "FRM-006") == expected


@pytest.mark.parametrize("shape, expected", [("exact", []), ("one more", ["FAIL"]), ("one fewer", ["FAIL"])])
@pytest.mark.parametrize("n", [1, 2])
def test_frm_006_a_viz_path(n, shape, expected):
    reply = SHAPES[shape](f"205,2100,1,{n},0,{waypoints(n)}")
    assert verdicts([VIZ_START, ("205,1", reply)], "FRM-006") == expected


def test_frm_006_a_reply_of_no_pose_has_the_layout_of_n_0():
    # 5 + 8·0 fields: the count is IDX-001's to judge, the shape matches it.
    found = check_conversation([START, ("102,1", "102,1100,1,0,0")])
    assert of(found, "FRM-006") == []
    assert of(found, "IDX-001") == ["FAIL"]


def test_frm_006_a_count_that_disagrees_with_the_poses():
    # n says 2, one pose follows: the layout implied by the count is 21 fields, not 13.
    assert verdicts([START, ("102,1", f"102,1100,1,2,0,{poses(1)}")], "FRM-006") == ["FAIL"]


@pytest.mark.parametrize("n, elements, frm_006, idx_010", [
    (0, 0, [], []), (2, 2, [], []),
    (2, 1, [], ["FAIL"]), (2, 3, [], ["FAIL"]),      # N against the elements: IDX-010's
])
def test_frm_006_custom_data(n, elements, frm_006, idx_010):
    # `110,1100,allSent,N,x,y,z,a,b,c,label,e1..eN`
    tail = "".join(f",{5.0 + i}" for i in range(elements))
    reply = f"110,1100,1,{n},100.0,0.0,300.0,180.0,0.0,0.0,1{tail}"
    found = check_conversation([START, ("110,1", reply)])
    assert of(found, "FRM-006") == frm_006
    assert of(found, "IDX-010") == idx_010


PLAN = ",".join(["0"] * 10 + ["1", "1", "1", "0.0", "0.0", "0.0", "0", "0", "100.0", "100.0", "100.0"])
WAYPOINT = "10.0,20.0,30.0,40.0,50.0,60.0,1,0,50"      # p1..p6, moveType, toolId, speed


@pytest.mark.parametrize("reply, frm_006", [
    # `111,1103,allSent,isVM,p1..p6,moveType,toolId,speed` and, only when isVM = 1,
    # `plan1..plan21,N,e1..eN`.
    (f"111,1103,1,0,{WAYPOINT}", []),
    (f"111,1103,1,0,{WAYPOINT},0", ["FAIL"]),
    (f"111,1103,1,0,{short(WAYPOINT)}", ["FAIL"]),
    (f"111,1103,1,1,{WAYPOINT},{PLAN},2,7.0,8.0", []),
    (f"111,1103,1,1,{WAYPOINT},{PLAN},0", []),
    (f"111,1103,1,1,{WAYPOINT},{PLAN}", []),            # ends after its plan data: N = 0 (IDX-010)
])
def test_frm_006_a_waypoint_with_vision_move_data(reply, frm_006):
    assert verdicts([START, ("111,1,1", reply)], "FRM-006") == frm_006


@pytest.mark.parametrize("conversation", [
    [START, ("111,1,1", f"111,1103,1,1,{WAYPOINT},{PLAN},2,7.0")],          # N = 2, one element
    [START, ("111,1,1", f"111,1103,1,1,{WAYPOINT},{PLAN},2,7.0,8.0,9.0")],  # N = 2, three elements
    [VIZ_START, ("210,3", f"210,2100,1,1,{WAYPOINT},{PLAN},0,7.0")],        # N = 0, one element
    [VIZ_START, ("210,1", f"210,2100,1,1,{WAYPOINT},1")],                   # N = 1, none
    [VIZ_START, ("210,2", f"210,2100,1,1,{WAYPOINT},1,7.0,8.0")],           # N = 1, two
])
def test_frm_006_the_custom_data_of_a_waypoint_goes_to_idx_010(conversation):
    found = check_conversation(conversation)
    assert of(found, "IDX-010") == ["FAIL"]
    assert of(found, "FRM-006") == []


PLAN_20 = PLAN.rsplit(",", 1)[0]


@pytest.mark.parametrize("conversation", [
    [START, ("111,1,1", f"111,1103,1,1,{WAYPOINT},{PLAN_20}")],
    [VIZ_START, ("210,3", f"210,2100,1,1,{WAYPOINT},{PLAN_20}")],
])
def test_frm_006_plan_data_of_20_values_goes_to_idx_008(conversation):
    found = check_conversation(conversation)
    assert of(found, "IDX-008") == ["FAIL"]
    assert of(found, "FRM-006") == []


@pytest.mark.parametrize("fmt, reply, expected", [
    # `210,2100,allSent,isVM,p1..p6,moveType,toolId,speed` then, only when isVM = 1:
    # formats 1/2 `N,e1..eN`; formats 3/4 `plan1..plan21,N,e1..eN`.
    (1, f"210,2100,1,0,{WAYPOINT}", []),
    (1, f"210,2100,1,0,{WAYPOINT},0", ["FAIL"]),
    (1, f"210,2100,1,0,{short(WAYPOINT)}", ["FAIL"]),
    (2, f"210,2100,1,1,{WAYPOINT},1,7.0", []),
    (2, f"210,2100,1,1,{WAYPOINT},0", []),
    # Formats 1/2 carry no plan data: their Vision Move waypoint needs its N (IDX-010's "N = 0" is
    # for "a 111/210 Vision Move waypoint that ends after its plan data", formats 3/4).
    (1, f"210,2100,1,1,{WAYPOINT}", ["FAIL"]),
    (2, f"210,2100,1,1,{WAYPOINT}", ["FAIL"]),
    (3, f"210,2100,1,0,{WAYPOINT}", []),
    (3, f"210,2100,1,0,{WAYPOINT},0", ["FAIL"]),
    (4, f"210,2100,1,1,{WAYPOINT},{PLAN},1,7.0", []),
    (4, f"210,2100,1,1,{WAYPOINT},{PLAN},0", []),
    (3, f"210,2100,1,1,{WAYPOINT},{PLAN}", []),          # ends after its plan data: N = 0 (IDX-010)
])
def test_frm_006_a_viz_waypoint_per_format(fmt, reply, expected):
    assert verdicts([VIZ_START, (f"210,{fmt}", reply)], "FRM-006") == expected


@pytest.mark.parametrize("count, frm_006, idx_007", [(64, [], []), (63, [], ["FAIL"]), (65, [], ["FAIL"])])
@pytest.mark.parametrize("side", ["vision", "viz"])
def test_frm_006_a_do_list_of_the_wrong_length_is_idx_007s(side, count, frm_006, idx_007):
    if side == "vision":
        conversation = [START, ("105,1,2", f"105,1103,1,1,0,{waypoints(1)}"),
                        ("106,1,1", f"106,1106,{values(count, '-1')}")]
    else:
        conversation = [VIZ_START, ("205,1", f"205,2100,1,1,0,{waypoints(1)}"),
                        ("206,1", f"206,2102,{values(count, '-1')}")]
    found = check_conversation(conversation)
    assert of(found, "FRM-006") == frm_006
    assert of(found, "IDX-007") == idx_007


# Fixed success layouts: (conversation before, request, the exact success response).
FIXED_REPLIES = {
    "101": ([], f"101,1,0,0,{ZEROS}", "101,1102"),
    "103": ([], "103,1,1", "103,1107"),
    "501": ([], "501,1,10.0,10.0,10.0", "501,1108"),
    "201": ([], f"201,0,{ZEROS}", "201,2103"),
    "202": ([VIZ_START], "202", "202,2104"),
    "203": ([VIZ_START], "203,1,1", "203,2105"),
    "204": ([VIZ_START], "204,1,1", "204,2106"),
    "207": ([], "207,1", "207,2109,5"),
    "208": ([], "208,2", "208,2108"),
    "601": ([], "601", "601,0"),
    "701": ([], f"701,0,{ZEROS},{ZEROS}", f"701,7101,1,{ZEROS},{ZEROS}"),
    "901": ([], "901", "901,9100,1,1,1"),
}


@pytest.mark.parametrize("shape, expected", [("exact", []), ("one more", ["FAIL"]), ("one fewer", ["FAIL"])])
@pytest.mark.parametrize("command", sorted(FIXED_REPLIES))
def test_frm_006_fixed_layouts(command, shape, expected):
    before, request, reply = FIXED_REPLIES[command]
    assert verdicts([*before, (request, SHAPES[shape](reply))], "FRM-006") == expected


@pytest.mark.parametrize("profile, reply, expected", [
    # 901: profiles <= 1.8 `901,1101`; >= 2.1 `901,9100,visionOpen,vizOpen,camerasOk`.
    ("1.8", "901,1101", []), ("1.8", "901,1101,1", ["FAIL"]),
    ("1.6", "901,1101", []), ("1.6", "901,1101,1", ["FAIL"]),
    ("2.1", "901,9100,1,1,1", []), ("2.1", "901,9100,1,1", ["FAIL"]), ("2.1", "901,9100,1,1,1,1", ["FAIL"]),
])
def test_frm_006_system_status_per_profile(profile, reply, expected):
    assert verdicts([("901", reply)], "FRM-006", profile=profile) == expected


@pytest.mark.parametrize("sent, reply", [
    ("102,1", "102,1002,5"), ("102,1", "102,1002,1,1,0"), ("205,1", "205,2022,0"), ("101,1", "101,3002,1"),
])
def test_frm_006_an_error_response_is_sts_003s(sent, reply):
    before = [VIZ_START] if sent.startswith("205") else [START]
    found = check_conversation([*before, (sent, reply)])
    assert of(found, "FRM-006") == []
    assert of(found, "STS-003") == ["NON_STRICT"]


# ---------------------------------------------------------------------------------------- FRM-007
# "The command code is one the selected profile defines." (MUST, robot.) protocol.md §7: 1.6 has
# the command set of 1.8; 1.8 has 502; 2.1 adds 100/104/200/503–507 and drops 502; 2.2 as 2.1.
@pytest.mark.parametrize("command, reply", [
    ("101", "101,1102"), ("102", "102,1020"), ("103", "103,1107"), ("105", "105,1020"), ("106", "106,1008"),
    ("110", "110,1020"), ("111", "111,1020"), ("501", "501,1108"),
    ("201", "201,2103"), ("202", "202,2104"), ("203", "203,2019"), ("204", "204,2028"), ("205", "205,2022"),
    ("206", "206,2011"), ("207", "207,3008"), ("208", "208,3008"), ("210", "210,2022"),
    ("601", "601,0"), ("701", "701,7001"), ("901", "901,1101"),
])
@pytest.mark.parametrize("profile", ["1.6", "1.8", "2.1", "2.2"])
def test_frm_007_the_commands_of_every_profile(profile, command, reply):
    # (The field counts are not FRM-007's: a bare code is enough here.)
    assert verdicts([(command, reply)], "FRM-007", profile=profile) == []


@pytest.mark.parametrize("command, profile, expected", [
    # 502 exists up to 1.8 (and 1.6, which has 1.8's command set), is gone from 2.1.
    ("502", "1.6", []), ("502", "1.8", []), ("502", "2.1", ["FAIL"]), ("502", "2.2", ["FAIL"]),
    # 100 / 104 / 200 / 503–507 exist from 2.1 on.
    ("100", "2.2", []), ("100", "2.1", []), ("100", "1.8", ["FAIL"]), ("100", "1.6", ["FAIL"]),
    ("104", "2.1", []), ("104", "1.8", ["FAIL"]),
    ("200", "2.2", []), ("200", "1.8", ["FAIL"]),
    ("503", "2.1", []), ("503", "1.8", ["FAIL"]),
    ("504", "2.1", []), ("505", "2.2", []), ("506", "2.1", []), ("505", "1.8", ["FAIL"]),
    ("507", "2.2", []), ("507", "1.8", ["FAIL"]),
    ("502", "2.2", ["FAIL"]), ("508", "2.2", ["FAIL"]), ("508", "1.8", ["FAIL"]),   # just past 503–507
    # Never defined.
    ("999", "2.2", ["FAIL"]), ("999", "1.6", ["FAIL"]), ("0", "2.2", ["FAIL"]), ("107", "2.2", ["FAIL"]),
    ("209", "2.2", ["FAIL"]), ("602", "2.2", ["FAIL"]), ("702", "1.8", ["FAIL"]), ("900", "2.2", ["FAIL"]),
])
def test_frm_007_a_command_the_profile_may_not_define(command, profile, expected):
    found = check_conversation([(command, f"{command},3001")], profile=profile)
    assert of(found, "FRM-007") == expected
    assert set(sides(found, "FRM-007")) <= {"robot"}


# ---------------------------------------------------------------------------------------- FRM-008
# "No spaces around fields (tolerated by parsers, but not written)." (SHOULD: NON_STRICT; both.)
@pytest.mark.parametrize("sent, expected", [
    ("102,1", []),
    ("102, 1", ["NON_STRICT"]),        # after a comma
    ("102 ,1", ["NON_STRICT"]),        # before a comma
    (" 102,1", ["NON_STRICT"]),        # at the start
    ("102,1 ", ["NON_STRICT"]),        # before the terminator
    ("102,  1", ["NON_STRICT"]),       # several
    ("102,1 0", []),                   # a space inside a number is no space around a field (FRM-002's)
])
def test_frm_008_a_request(sent, expected):
    found = check_conversation([START, (sent, f"102,1100,1,1,0,{poses(1)}")])
    assert of(found, "FRM-008") == expected
    assert set(sides(found, "FRM-008")) <= {"robot"}


@pytest.mark.parametrize("response, expected", [
    (f"102,1100,1,1,0,{poses(1)}", []),
    (f"102, 1100,1,1,0,{poses(1)}", ["NON_STRICT"]),
    (f"102,1100,1,1,0,{poses(1)} ", ["NON_STRICT"]),
    ("102,1100,1,1,0,100.0 ,0.0,300.0,180.0,0.0,0.0,1,0", ["NON_STRICT"]),
    ("102,1002 ", ["NON_STRICT"]),       # an error response too
])
def test_frm_008_a_response(response, expected):
    found = check_conversation([START, ("102,1", response)])
    assert of(found, "FRM-008") == expected
    assert set(sides(found, "FRM-008")) <= {"vision"}


def test_frm_008_each_party_is_named():
    found = check_conversation([START, ("102, 1", f"102, 1100,1,1,0,{poses(1)}")])
    assert sorted(sides(found, "FRM-008")) == ["robot", "vision"]
    assert of(found, "FRM-008") == ["NON_STRICT", "NON_STRICT"]


def test_frm_008_spaces_are_tolerated_by_the_other_rules():
    # The parsers tolerate them: the request is a well-formed 102, the reply a well-formed batch.
    found = check_conversation([START, ("102, 1", f"102, 1100, 1, 1, 0, {poses(1).replace(',', ', ')}")])
    assert [f.rule for f in found if f.verdict != "PASS" and f.rule != "FRM-008"] == []


def test_frm_008_a_tab_is_a_control_character_not_a_space():
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq("102,\t1\r"), rs(FETCHED_R), closed())
    assert of(found, "FRM-008") == []
    assert of(found, "FRM-001") == ["FAIL"]


# ---------------------------------------------------------------------------------------- FRM-009
# "A robot sends no request on a connection while an earlier request on that connection is
# unanswered (after a timeout it closes the connection and opens a new one, ...)." (MUST, robot.)
def test_frm_009_each_request_after_the_previous_answer_passes():
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), rs(FETCHED_R), closed())
    assert of(found, "FRM-009") == []


def test_frm_009_a_request_before_the_previous_answer():
    found = wire(opened(), rq(START_R), rq(FETCH_R), rs(STARTED_R), rs(FETCHED_R), closed())
    assert of(found, "FRM-009") == ["FAIL"]
    assert sides(found, "FRM-009") == ["robot"]


def test_frm_009_two_requests_before_any_answer():
    # The second and the third request are each sent while an earlier one is unanswered.
    found = wire(opened(), rq(START_R), rq("601\r"), rq("601\r"), rs(STARTED_R), rs("601,0\r"), rs("601,0\r"),
                 closed())
    assert of(found, "FRM-009") == ["FAIL", "FAIL"]


def test_frm_009_a_request_after_an_unanswered_one_that_the_trace_never_answers():
    found = wire(opened(), rq(START_R), rs(STARTED_R), rq(FETCH_R), rq(FETCH_R), closed())
    assert of(found, "FRM-009") == ["FAIL"]


def test_frm_009_after_a_timeout_a_new_connection_passes():
    # The robot closes the connection of the unanswered request and asks again on a new one:
    # FRM-009 passes; the unanswered request is FRM-003's (the vision system's).
    found = wire(opened(1), rq(START_R, 1), rs(STARTED_R, 1), rq(FETCH_R, 1), closed(1),
                 opened(2), rq(FETCH_R, 2), rs(FETCHED_R, 2), closed(2))
    assert of(found, "FRM-009") == []
    assert of(found, "FRM-003") == ["FAIL"]


def test_frm_009_a_request_on_another_open_connection_passes():
    # Only the requests of one connection are paired: connection 2 may ask while 1 waits.
    found = wire(opened(1), opened(2), rq(START_R, 1), rq("601\r", 2), rs("601,0\r", 2), rs(STARTED_R, 1),
                 closed(1), closed(2))
    assert of(found, "FRM-009") == []


def test_frm_009_a_request_after_a_cut_off_answer_passes():
    # A response cut off by ... nothing can follow a close on that connection; a partial response
    # still answered its request (precedence 6), so a new connection's request is fine.
    found = wire(opened(1), rq(START_R, 1), rs("101,11", 1, partial=True), closed(1),
                 opened(2), rq(START_R, 2), rs(STARTED_R, 2), closed(2))
    assert of(found, "FRM-009") == []
