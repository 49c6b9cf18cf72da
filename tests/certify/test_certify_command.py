"""`arcsmm certify` as a user runs it: exit codes, the progress lines, the table, the JSON / JUnit reports,
`--list`, `--cases`, `--without`, `--merge` and the HTML matrix.

The good implementation is a real `arcsmm serve --scene certification` process; the broken one the
reference vision system in-process with a byte-level defect on its replies. `certify` itself runs as a
real `python -m arcsmm` process wherever its exit code, streams or command line matter.
"""
from __future__ import annotations

import html
import json
import re
import socket
import subprocess
import sys
import time
from html.parser import HTMLParser
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest

from arcsmm import __version__
from arcsmm.conformance.certify import catalog as cc
from arcsmm.conformance.check.rules.catalog import RULES
from arcsmm.conformance.certify.vision import run as certify_vision
from arcsmm.cli import main as cli_main
from arcsmm.conformance.report.formats import REPORT_KEYS, RUN_KEYS
from arcsmm.conformance.net.server import ServerThread
from arcsmm.conformance.vision.system import VisionSystem
from arcsmm.conformance.protocol.clock import WallClock

PROFILE = "2.2"
BROKEN_CASES = ["vision/101/start", "vision/101/pose-type-1", "vision/errors/unknown-project", "vision/901"]


def certify(argv: list[str]) -> int:
    """`arcsmm certify ARGV` in-process, through the real command line."""
    return cli_main(["certify", *argv])


def arcsmm(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "arcsmm", *args], capture_output=True, text=True,
                          timeout=timeout)


class Broken:
    """The fixture's reference model, but 101 answers 1103 instead of 1102 (STS-001) and an error
    reply carries an extra field (STS-003, a SHOULD: NON_STRICT)."""

    def __init__(self, profile: str = PROFILE) -> None:
        self.model = VisionSystem("certification", profile, clock=WallClock())

    def handle_frame(self, frame: bytes) -> bytes:
        reply = self.model.handle_frame(frame)
        if reply.startswith(b"101,1102"):
            return reply.replace(b"101,1102", b"101,1103", 1)
        if reply == b"101,1011\r":
            return b"101,1011,0\r"
        return reply


@pytest.fixture(scope="module")
def serve_process():
    proc = subprocess.Popen([sys.executable, "-m", "arcsmm", "serve", "--scene", "certification", "--port", "0",
                             "--profile", PROFILE], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        line = proc.stdout.readline()
        assert line.startswith("listening on 127.0.0.1:"), (line, proc.poll())
        yield line.split()[-1]
    finally:
        proc.terminate()
        proc.communicate(timeout=10)


@pytest.fixture(scope="module")
def good(serve_process, tmp_path_factory):
    """One full certify run of the simulated server: (process, report path, html path)."""
    out = tmp_path_factory.mktemp("good")
    report, page = out / "good.json", out / "good.html"
    proc = arcsmm("certify", "--target", serve_process, "--profile", PROFILE, "--name", "simulated",
                  "--timeout", "2", "--format", "json", "-o", str(report), "--html", str(page))
    return proc, report, page


@pytest.fixture(scope="module")
def broken_server():
    with ServerThread(Broken(), "127.0.0.1", 0) as server:
        host, port = server.address
        yield f"{host}:{port}"


@pytest.fixture(scope="module")
def broken(broken_server, tmp_path_factory):
    report = tmp_path_factory.mktemp("broken") / "broken.json"
    args = ["certify", "--target", broken_server, "--name", "broken-build", "--timeout", "1",
            "--format", "json", "-o", str(report)]
    for prefix in BROKEN_CASES:
        args += ["--cases", prefix]
    return arcsmm(*args), report


# ------------------------------------------------------------------ the good implementation
@pytest.mark.slow
def test_the_simulated_server_passes_every_case_of_the_profile(good):
    proc, report, _ = good
    assert proc.returncode == 0, proc.stderr[-2000:]
    expected = [c.id for c in cc.cases("vision", PROFILE)]
    # a progress line per case on stderr (plain lines: stderr is not a TTY) ...
    progress = [line for line in proc.stderr.splitlines() if line.startswith("[")]
    assert len(progress) == len(expected)
    assert [line.split()[-3] for line in progress] == expected
    assert all(" PASS " in line for line in progress)
    assert progress[-1].startswith(f"[{len(expected)}/{len(expected)}]")
    # ... then the table, on stderr too (the JSON went to -o, and nothing else goes to stdout)
    assert proc.stdout == ""
    rows = {line.split()[0]: line.split()[1:] for line in proc.stderr.splitlines() if line.startswith("vision/")}
    assert list(rows) == expected
    assert all(cols[0] == "PASS" for cols in rows.values())
    assert "STS-001" in " ".join(rows["vision/101/start"])
    assert f"summary: PASS {len(expected)} ({len(expected)} cases)" in proc.stderr


@pytest.mark.slow
def test_the_json_report_identifies_the_run_so_it_can_be_reproduced(good, serve_process):
    proc, path, _ = good
    data = json.loads(path.read_text())
    assert tuple(data) == REPORT_KEYS
    assert data["tool"] == "arcsmm" and data["version"] == __version__
    assert data["profile"] == PROFILE and data["strict"] is False
    assert data["target"] == serve_process
    assert data["implementation"] == "simulated"
    assert data["catalogue_version"] == cc.catalogue_version()
    assert re.fullmatch(r"[0-9.]+(/[0-9.]+)?\+sha256:[0-9a-f]{64}", data["catalogue_version"])
    assert data["command_line"].startswith("arcsmm certify --target ")
    assert "--name simulated" in data["command_line"] and "--profile 2.2" in data["command_line"]
    cases = cc.cases("vision", PROFILE)
    assert [r["name"] for r in data["runs"]] == [c.id for c in cases]
    assert data["summary"]["PASS"] == len(cases) and sum(data["summary"].values()) == len(cases)
    by_id = {c.id: c for c in cases}
    for run in data["runs"]:
        assert tuple(run) == RUN_KEYS
        assert run["description"] == by_id[run["name"]].description
        assert set(by_id[run["name"]].rules) <= set(run["rules"])
        assert run["wire"], run["name"]
        assert run["frames"] == len(run["wire"])
        for entry in run["wire"]:
            assert set(entry) == {"dir", "conn", "text", "log_time"}
            assert entry["dir"] in ("request", "response")
    # the wire log is the real conversation: the first request of vision/101/start and its answer
    start = next(r for r in data["runs"] if r["name"] == "vision/101/start")
    assert start["wire"][0]["text"].startswith("101,1,0,0,") and start["wire"][0]["text"].endswith("\r")
    assert start["wire"][1] == {**start["wire"][1], "dir": "response", "text": "101,1102\r"}


# ------------------------------------------------------------------ the broken implementation
def test_a_broken_vision_system_exits_1_and_the_json_names_the_rule(broken):
    proc, path = broken
    assert proc.returncode == 1, proc.stderr
    data = json.loads(path.read_text())
    verdicts = {r["name"]: r["verdict"] for r in data["runs"]}
    assert verdicts["vision/101/start"] == "FAIL"
    assert verdicts["vision/errors/unknown-project"] == "NON_STRICT"
    assert verdicts["vision/901/status"] == "PASS"
    start = next(r for r in data["runs"] if r["name"] == "vision/101/start")
    assert start["rule_results"]["STS-001"] == "FAIL"
    (finding,) = [f for f in start["findings"] if f["verdict"] == "FAIL"]
    assert finding["rule"] == "STS-001" and finding["side"] == "vision" and finding["case"] == "vision/101/start"
    assert "101,1103" in finding["observed"]
    assert {"dir": "response", "text": "101,1103\r"}.items() <= start["wire"][1].items()
    # the table (on stderr: -o took the report, stdout stays empty) shows the failing rule and the finding
    assert proc.stdout == ""
    assert re.search(r"vision/101/start\s+FAIL\s+STS-001 FAIL", proc.stderr)
    assert "observed: 101,1103" in proc.stderr


def test_strict_fails_a_should_violation(broken_server, capsys):
    args = ["--target", broken_server, "--cases", "vision/errors/unknown-project", "--no-progress"]
    assert certify(args) == 0                    # NON_STRICT alone passes ...
    assert certify(args + ["--strict"]) == 1     # ... unless --strict
    out = capsys.readouterr().out
    assert "STS-003 NON_STRICT" in out


def test_junit_report_parses_and_carries_the_failure(broken_server, tmp_path, capsys):
    path = tmp_path / "r.xml"
    code = certify(["--target", broken_server, "--cases", "vision/101/start", "--cases", "vision/901/status",
                    "--cases", "vision/501/set-dimensions", "--without", "501",
                    "--format", "junit", "-o", str(path), "--no-progress"])
    assert code == 1
    root = ET.parse(path).getroot()
    # h2spec's shape: a testsuite per case group, a testcase per case with its description
    suites = {s.get("name"): s for s in root.iter("testsuite")}
    assert set(suites) == {"vision/101", "vision/901", "vision/501"}
    cases = {c.get("name"): c for c in root.iter("testcase")}
    assert set(cases) == {"vision/101/start", "vision/901/status", "vision/501/set-dimensions"}
    assert suites["vision/101"].get("failures") == "1" and suites["vision/901"].get("failures") == "0"
    catalogue = {c.id: c for c in cc.cases("vision", "2.2")}
    for name, case in cases.items():
        assert case.get("classname") == name.rsplit("/", 1)[0]
        assert case.find("properties/property[@name='description']").get("value").startswith(
            catalogue[name].description)
    failure = cases["vision/101/start"].find("failure")
    assert failure is not None and failure.get("type") == "FAIL"
    assert failure.get("message").startswith("STS-001: expected ") and "observed 101,1103" in failure.get("message")
    assert "expected: " in failure.text and "observed: 101,1103" in failure.text
    assert cases["vision/901/status"].find("failure") is None and root.get("tests") == "3"
    skipped = cases["vision/501/set-dimensions"].find("skipped")      # skipped, saying why
    assert skipped is not None and "feature 501 declared unsupported" in skipped.get("message")
    assert suites["vision/501"].get("skipped") == "1" and root.get("skipped") == "1"


# ------------------------------------------------------------------ exit 2 and 3
def test_an_unreachable_target_exits_2_with_one_line():
    with socket.socket() as probe:          # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    proc = arcsmm("certify", "--target", f"127.0.0.1:{port}", "--timeout", "1")
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr
    assert "unreachable" in lines[0] and str(port) in lines[0]


def test_a_target_that_answers_nothing_exits_2_with_one_line_within_seconds():
    from .test_certify_vision import SilentTarget

    with SilentTarget() as target:
        host, port = target.address
        started = time.monotonic()
        proc = arcsmm("certify", "--target", f"{host}:{port}", "--timeout", "0.2", "--no-progress", timeout=120)
        elapsed = time.monotonic() - started
    assert proc.returncode == 2, proc.stderr
    assert proc.stdout == "" and "Traceback" not in proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith(f"arcsmm: error: target {host}:{port} accepts connections but answers nothing "
                           "after 3 requests")
    assert elapsed < 15, elapsed          # the first 3 cases' timeouts, not 137 of them


def test_a_target_that_sends_non_ascii_fails_exit_1_naming_frm_002(tmp_path, capsys):
    class NonAscii(Broken):
        def handle_frame(self, frame: bytes) -> bytes:
            return self.model.handle_frame(frame).replace(b",", b",\xe9", 1)   # 901,\xe99100,...

    path = tmp_path / "r.json"
    with ServerThread(NonAscii(), "127.0.0.1", 0) as server:
        host, port = server.address
        code = certify(["--target", f"{host}:{port}", "--cases", "vision/901", "--cases", "vision/101/start",
                        "--timeout", "1", "--format", "json", "-o", str(path), "--no-progress"])
    assert code == 1, capsys.readouterr().err
    runs = json.loads(path.read_text())["runs"]
    assert runs and {r["verdict"] for r in runs} == {"FAIL"}
    assert {(f["rule"], f["side"]) for r in runs for f in r["findings"]} == {("FRM-002", "vision")}
    assert all(f["observed"].startswith("a byte that is not ASCII: ") for r in runs for f in r["findings"])


def test_an_unknown_without_feature_exits_2_before_connecting():
    proc = arcsmm("certify", "--target", "127.0.0.1:9", "--without", "999")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "999" in lines[0] and "701" in lines[0]     # names the known features


@pytest.mark.parametrize("argv, words", [
    ([], "--target"),                                                     # nothing to certify
    (["--target", "127.0.0.1:9", "--cases", "vision/nothing-like-this"], "no vision-side case"),
    (["--library", "/nonexistent/mm.lua"], "not found"),
    (["--merge", __file__], "not a JSON report"),
])
def test_bad_arguments_exit_2_with_one_line(argv, words, capsys):
    assert certify(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0]


def test_library_without_the_robot_side_engine_says_so_in_one_line(tmp_path):
    library = tmp_path / "mm.lua"
    library.write_text("-- an mm_* library\n")
    code = ("import sys; sys.modules['arcsmm.conformance.certify.library.run'] = None\n"
            "from arcsmm.cli import main; sys.exit(main(sys.argv[1:]))")
    proc = subprocess.run([sys.executable, "-c", code, "certify", "--library", str(library)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "--library" in lines[0] and "Traceback" not in proc.stderr


def test_a_harness_error_is_an_error_run_and_exit_3(serve_scene, monkeypatch, tmp_path, capsys):
    host, port = serve_scene("certification", PROFILE)

    def explode(self):
        raise RuntimeError("harness bug")
    monkeypatch.setattr(certify_vision._CaseDriver, "run", explode)
    path = tmp_path / "r.json"
    assert certify(["--target", f"{host}:{port}", "--cases", "vision/901/status", "--format", "json",
                    "-o", str(path), "--no-progress"]) == 3
    (run,) = json.loads(path.read_text())["runs"]
    assert run["verdict"] == "ERROR" and "harness bug" in run["findings"][0]["observed"]


# ------------------------------------------------------------------ selection and --list
def test_cases_prefixes_select_and_without_makes_inapplicable(serve_scene, tmp_path, capsys):
    host, port = serve_scene("certification", PROFILE)
    path = tmp_path / "r.json"
    code = certify(["--target", f"{host}:{port}", "--cases", "vision/701", "--cases", "vision/901/status",
                    "--without", "701", "--format", "json", "-o", str(path)])
    assert code == 0
    runs = json.loads(path.read_text())["runs"]
    expected = [c.id for c in cc.select(cc.cases("vision", PROFILE), ["vision/701", "vision/901/status"])]
    assert [r["name"] for r in runs] == expected
    assert {r["name"]: r["verdict"] for r in runs if r["name"].startswith("vision/701/")} == \
        {name: "INAPPLICABLE" for name in expected if name.startswith("vision/701/")}
    assert next(r for r in runs if r["name"] == "vision/901/status")["verdict"] == "PASS"
    err = capsys.readouterr().err
    assert len([line for line in err.splitlines() if line.startswith("[")]) == len(expected)


def test_list_text_and_json_need_no_target(capsys):
    assert certify(["--list", "--profile", "1.6"]) == 0
    text = capsys.readouterr().out
    vision = cc.cases("vision", "1.6")
    robot = cc.cases("robot", "1.6")
    assert cc.catalogue_version() in text.splitlines()[0]
    listed = [line.split()[0] for line in text.splitlines()[1:]]
    assert listed == [c.id for c in vision + robot]

    assert certify(["--list", "--format", "json", "--target", "127.0.0.1:9", "--cases", "vision/10"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["catalogue_version"] == cc.catalogue_version() and data["profile"] == "2.2"
    assert data["cases"] == [c.summary() for c in cc.select(cc.cases("vision", "2.2"), ["vision/10"])]
    assert data["cases"] and all(c["side"] == "vision" for c in data["cases"])
    # profiles filter: a case of 2.x only is not listed for 1.6
    only_new = {c.id for c in cc.cases("vision", "2.2")} - {c.id for c in vision}
    assert only_new and not only_new & set(listed)


# ------------------------------------------------------------------ --merge and the HTML matrix
class _Cells(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.cells: dict[tuple[str, str], str] = {}
        self.heads: list[str] = []
        self.details: set[tuple[str, str]] = set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "td" and "data-case" in a:
            self.cells[(a["data-case"], a["data-impl"])] = a["class"]
        elif tag == "th" and "data-impl" in a:
            self.heads.append(a["data-impl"])
        elif tag == "details" and "data-case" in a:
            self.details.add((a["data-case"], a["data-impl"]))


@pytest.mark.slow
def test_merge_two_reports_into_a_matrix(good, broken, tmp_path):
    _, good_json, single_page = good
    _, broken_json = broken
    page = tmp_path / "matrix.html"
    proc = arcsmm("certify", "--merge", str(good_json), str(broken_json), "--html", str(page))
    assert proc.returncode == 0, proc.stderr
    # the text matrix: one column per implementation
    header = proc.stdout.splitlines()[0].split()
    assert header == ["case", "simulated", "broken-build"]
    assert re.search(r"^vision/101/start\s+PASS\s+FAIL$", proc.stdout, re.M)
    assert re.search(r"^vision/102/batches\s+PASS\s+—$", proc.stdout, re.M)      # not run by the second

    parsed = _Cells()
    parsed.feed(page.read_text())
    assert parsed.heads == ["simulated", "broken-build"]
    assert "v-FAIL" in parsed.cells[("vision/101/start", "broken-build")].split()
    assert "v-PASS" in parsed.cells[("vision/101/start", "simulated")].split()
    assert "v-NON_STRICT" in parsed.cells[("vision/errors/unknown-project", "broken-build")].split()
    assert "v-missing" in parsed.cells[("vision/102/batches", "broken-build")].split()
    n_cases = len(cc.cases("vision", PROFILE))
    assert len({case for case, _ in parsed.cells}) == n_cases
    # every cell that ran links to its case's details (findings and wire log)
    assert ("vision/101/start", "broken-build") in parsed.details
    assert len(parsed.details) == n_cases + len(json.loads(broken_json.read_text())["runs"])
    text = page.read_text()
    assert "observed: 101,1103" in text and "101,1103\\r" in text
    # each rule chip of a run says its result, then the rule's title and statement from the catalogue
    chips = re.findall(r'class="badge [^"]*" title="([^"]*)">([A-Z]{3}-\d{3})</span>', text)
    assert len(chips) > n_cases
    for title, rule in chips:
        result, described = html.unescape(title).split(": ", 1)
        assert result in ("PASS", "FAIL", "NON_STRICT", "INAPPLICABLE", "ERROR", "TRUNCATED")
        assert described.startswith(f"{rule} {RULES[rule].title} ("), (rule, described)

    # certify --html of one run: the same matrix with one column
    single = _Cells()
    single.feed(single_page.read_text())
    assert single.heads == ["simulated"] and len(single.cells) == n_cases

    # --merge --format json: the matrix as data
    proc = arcsmm("certify", "--merge", str(good_json), str(broken_json), "--format", "json")
    data = json.loads(proc.stdout)
    assert [i["label"] for i in data["implementations"]] == ["simulated", "broken-build"]
    start = next(c for c in data["cases"] if c["id"] == "vision/101/start")
    assert start["verdicts"] == {"simulated": "PASS", "broken-build": "FAIL"}


def test_merge_refuses_a_report_that_is_not_from_certify(tmp_path, capsys):
    other = tmp_path / "check.json"
    other.write_text(json.dumps({"tool": "arcsmm", "runs": [{"name": "t.mcap", "verdict": "PASS"}],
                                 "catalogue_version": None}))
    assert certify(["--merge", str(other)]) == 2
    assert "not a certify report" in capsys.readouterr().err


@pytest.mark.parametrize("runs, words", [
    ([{"name": None, "verdict": "PASS"}], "runs[0].name: not a case name"),
    ([{"name": "a", "verdict": "BOGUS"}], "runs[0].verdict: 'BOGUS' is not one of PASS"),
    ([{"name": "a", "verdict": "FAIL", "findings": [{"x": 1}]}], "runs[0].findings[0]: not a finding"),
    ([{"name": "a", "verdict": "PASS"}, {"name": "b", "verdict": "PASS", "rule_results": {"FRM-001": 3}}],
     "runs[1].rule_results: not rule IDs with their verdicts"),
    ("deep", "nested more than 64 levels deep"),
])
def test_merge_refuses_a_damaged_report_naming_the_field(tmp_path, capsys, runs, words):
    report = tmp_path / "r.json"
    if runs == "deep":
        report.write_text('{"catalogue_version": "1", "runs": ' + "[" * 100_000 + "]" * 100_000 + "}")
    else:
        report.write_text(json.dumps({"tool": "arcsmm", "catalogue_version": "1", "runs": runs}))
    assert certify(["--merge", str(report)]) == 2
    err = capsys.readouterr().err
    assert words in err and err.count("\n") == 1, err


def test_help_lists_the_options():
    proc = arcsmm("certify", "--help")
    assert proc.returncode == 0
    for option in ("--target", "--library", "--list", "--cases", "--profile", "--without", "--timeout",
                   "--name", "--format", "--strict", "--html", "--merge", "-o"):
        assert option in proc.stdout
    assert "certification.md" in proc.stdout
    top = arcsmm("--help")
    assert "certify" in top.stdout


def test_library_side_runs_through_the_same_command(tmp_path, capsys):
    """--library runs the shipped robot-side cases like --target (the engine's own judging is tested in
    test_certify_library.py; this is the command around it)."""
    robot = cc.cases("robot", PROFILE)
    assert robot, "the shipped robot-side catalogue (conformance/data/cert_cases_robot.yaml) holds no case"
    library = Path(__file__).resolve().parents[2] / "templates" / "arcs_lua" / "mm_arcs.lua"
    chosen = [c.id for c in robot[:3]]
    path = tmp_path / "lib.json"
    code = certify(["--library", str(library), *[a for c in chosen for a in ("--cases", c)], "--name", "mm_arcs",
                    "--format", "json", "-o", str(path)])
    data = json.loads(path.read_text())
    assert data["target"] == str(library) and data["implementation"] == "mm_arcs"
    assert data["catalogue_version"] == cc.catalogue_version()
    # Every case under every controller variant, variant by variant (CASE@VARIANT).
    from arcsmm.conformance.arcs.variants import PRESETS
    assert [r["name"] for r in data["runs"]] == [f"{c.id}@{v}" for v in PRESETS for c in cc.select(robot, chosen)]
    assert code == 0, [(r["name"], r["findings"]) for r in data["runs"] if r["verdict"] != "PASS"]
    assert len([line for line in capsys.readouterr().err.splitlines() if line.startswith("[")]) == len(data["runs"])
    # One variant on request; --controller means nothing for a vision system.
    assert certify(["--library", str(library), "--cases", chosen[0], "--controller", "codes", "--format", "json",
                    "-o", str(path)]) == 0
    assert [r["name"] for r in json.loads(path.read_text())["runs"]] == [f"{chosen[0]}@codes"]
    assert certify(["--target", "127.0.0.1:1", "--controller", "strict"]) == 2
    assert "--controller is for --library" in capsys.readouterr().err


def test_json_on_stdout_keeps_stdout_machine_readable(serve_scene, capsys):
    host, port = serve_scene("certification", PROFILE)
    assert certify(["--target", f"{host}:{port}", "--cases", "vision/901/status", "--format", "json"]) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)                 # nothing but the report on stdout
    assert [r["name"] for r in data["runs"]] == ["vision/901/status"]
    assert "vision/901/status" in captured.err and "summary: PASS 1" in captured.err   # progress and table


def test_merge_can_select_cases(good, broken, capsys):
    code = certify(["--merge", str(good[1]), str(broken[1]), "--cases", "vision/101/start", "--format", "json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert [c["id"] for c in data["cases"]] == ["vision/101/start"]
    assert certify(["--merge", str(good[1]), "--cases", "vision/nothing"]) == 2


def test_a_target_that_sends_a_field_of_5000_digits_gets_a_framing_finding_not_an_error(tmp_path, capsys):
    """Python's int() refuses more than 4,300 digits with an exception; such a field is no number the
    protocol can mean, so it is an FRM finding and exit 1, never a harness ERROR (exit 3)."""
    class Digits(Broken):
        def handle_frame(self, frame: bytes) -> bytes:
            return self.model.handle_frame(frame).replace(b",", b"," + b"9" * 5000 + b",", 1)

    path = tmp_path / "r.json"
    with ServerThread(Digits(), "127.0.0.1", 0) as server:
        host, port = server.address
        code = certify(["--target", f"{host}:{port}", "--cases", "vision/101/start", "--timeout", "1",
                        "--format", "json", "-o", str(path), "--no-progress"])
    assert code == 1, capsys.readouterr().err
    (run,) = json.loads(path.read_text())["runs"]
    assert run["verdict"] == "FAIL" and "ERROR" not in run["rule_results"].values()
    assert {f["rule"] for f in run["findings"]} <= {"FRM-002", "FRM-006", "STS-001"}
    assert all(len(f["observed"] or "") < 1000 for f in run["findings"])


class _Trickle:
    """A target that answers correctly, one byte every ``gap`` seconds (or streams digits forever)."""

    def __init__(self, gap: float = 0.2, digits: bool = False) -> None:
        import socket as socket_module
        import threading
        self.model = VisionSystem("certification", PROFILE, clock=WallClock())
        self.server = socket_module.create_server(("127.0.0.1", 0))
        self.address = self.server.getsockname()
        self.gap, self.digits, self.stop = gap, digits, threading.Event()
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        import threading
        while not self.stop.is_set():
            try:
                conn, _ = self.server.accept()
            except OSError:
                return
            threading.Thread(target=self._serve, args=(conn,), daemon=True).start()

    def _serve(self, conn) -> None:
        buffer = b""
        with conn:
            try:
                while not self.stop.is_set():
                    data = conn.recv(4096)
                    if not data:
                        return
                    buffer += data
                    while b"\r" in buffer:
                        frame, _, buffer = buffer.partition(b"\r")
                        if self.digits:
                            while not self.stop.is_set():
                                conn.sendall(b"9" * 65536)
                        for byte in self.model.handle_frame(frame + b"\r"):
                            conn.sendall(bytes([byte]))
                            time.sleep(self.gap)
            except OSError:
                return

    def close(self) -> None:
        self.stop.set()
        self.server.close()


@pytest.mark.parametrize("digits", [False, True], ids=["a-byte-at-a-time", "digits-without-end"])
def test_a_slow_or_endless_target_costs_at_most_one_timeout_a_case(tmp_path, capsys, digits):
    """--timeout is the whole reply's budget and a reply holds at most 1 MiB: a target that sends a
    byte at a time, or digits without a \\r, is judged (FRM findings, exit 1) within cases x timeout."""
    target = _Trickle(digits=digits)
    path = tmp_path / "r.json"
    started = time.monotonic()
    try:
        code = certify(["--target", f"{target.address[0]}:{target.address[1]}", "--cases", "vision/901",
                        "--timeout", "1", "--format", "json", "-o", str(path), "--no-progress"])
    finally:
        target.close()
    took = time.monotonic() - started
    runs = json.loads(path.read_text())["runs"]
    assert code == 1, capsys.readouterr().err
    assert took <= len(runs) * 1.0 + 3.0, took
    assert {r["verdict"] for r in runs} == {"FAIL"}
    assert any(f["rule"].startswith("FRM-") for r in runs for f in r["findings"])
