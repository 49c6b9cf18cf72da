"""certify --library: the project's mm_arcs.lua passes every robot case; deliberately broken copies of
it (textual patches, each asserted to apply) are caught with the right rule ID; a file that is not
Lua is refused. Real Lua 5.3 (lupa) in the simulated ARCS runtime, real loopback sockets."""
from __future__ import annotations

import time
from pathlib import Path

import pytest

from arcsmm.conformance.certify import catalog as cc
from arcsmm.conformance.certify.library.run import load_library, run_library_cases
from arcsmm.errors import BadInput
from arcsmm.conformance.arcs.api import library_source

LIBRARY = library_source()


def patched(tmp_path: Path, name: str, old: str | tuple[str, ...], new: str | tuple[str, ...]) -> Path:
    """mm_arcs.lua with textual patches (one, or a tuple applied in order); fails loudly when one does
    not apply."""
    text = LIBRARY
    for before, after in zip((old,) if isinstance(old, str) else old, (new,) if isinstance(new, str) else new):
        assert text.count(before) == 1, f"patch {name!r} does not apply to mm_arcs.lua"
        text = text.replace(before, after)
    path = tmp_path / f"{name}.lua"
    path.write_text(text, encoding="utf-8")
    return path


def reference(tmp_path: Path) -> Path:
    path = tmp_path / "mm_arcs.lua"
    path.write_text(LIBRARY, encoding="utf-8")
    return path


def certify(path: Path, profile: str = "2.2", prefixes: list[str] | None = None):
    """The selected cases under the strictest controller only (the variants have tests of their own)."""
    return run_library_cases(cc.select(cc.cases("robot", profile), prefixes), path, profile, controllers="strict")


def failing(runs) -> dict[str, set[str]]:
    """Failing runs by case ID (the @strict of a single-variant run left off) and their failing rules."""
    return {r.name.removesuffix("@strict"): {f.rule for f in r.findings if f.verdict == "FAIL"}
            for r in runs if r.verdict == "FAIL"}


# ------------------------------------------------------------------------------ the reference library
@pytest.mark.parametrize("profile", ["1.8", "2.1", "2.2"])
def test_project_library_passes_every_robot_case(profile, tmp_path, capsys):
    started = time.monotonic()
    progress: list[tuple[int, int, str]] = []
    runs = run_library_cases(cc.cases("robot", profile), reference(tmp_path), profile,
                             progress=lambda n, total, case, run: progress.append((n, total, case.id)))
    elapsed = time.monotonic() - started
    with capsys.disabled():
        print(f"\n[certify --library, profile {profile}: {len(runs)} cases in {elapsed:.2f} s]")
    # Every case under every controller variant; a case written for some readings only is
    # INAPPLICABLE under the others (and each such case has a counterpart for the rest).
    not_passing = {r.name: [(f.rule, f.observed) for f in r.findings] for r in runs
                   if r.verdict != "PASS" and not (r.verdict == "INAPPLICABLE" and "not a case for controller"
                                                    in (r.description or ""))}
    assert not_passing == {}
    assert len(runs) >= 3 * 50
    assert [p[0] for p in progress] == list(range(1, len(runs) + 1)) and progress[-1][1] == len(runs)
    assert all(r.wire is not None for r in runs)


def test_catalogue_covers_every_library_function_and_has_stable_ids():
    robot = cc.cases("robot", "2.2")
    ids = [c.id for c in robot]
    assert len(ids) == len(set(ids))
    assert all(i.startswith("robot/") and i.count("/") == 2 for i in ids)
    assert "robot/mm_get_pos/out-of-range" in ids and "robot/timeout/late-reply" in ids
    called = " ".join(step.call for case in robot for step in case.steps)
    from arcsmm.conformance.arcs.api import load_api
    api = load_api()
    missing = [name for name in (*api.mm_functions, *api.mm_aliases)
               if name + "(" not in called and name not in ("mm_init_socket", "mm_open_socket")]
    assert missing == []
    # Per profile where the library API differs: pose type 1 / 3 of 101 are not offered in 1.6.
    assert "robot/mm_start_vision/pose-type-3" not in [c.id for c in cc.cases("robot", "1.6")]


def test_without_a_feature_its_cases_are_inapplicable(tmp_path):
    cases = cc.select(cc.cases("robot", "2.2"), ["robot/mm_auto_calib", "robot/mm_set_model"])
    runs = run_library_cases(cases, reference(tmp_path), "2.2", without=["701"], controllers="strict")
    verdicts = {r.name.removesuffix("@strict"): r.verdict for r in runs}
    assert verdicts == {"robot/mm_auto_calib/loop": "INAPPLICABLE", "robot/mm_set_model/switch": "PASS"}


# ------------------------------------------------------------------------------ broken libraries
def test_off_by_one_transfer_is_idx_006(tmp_path):
    lib = patched(tmp_path, "index0", "local p = i and store.points[i]\n", "local p = i and store.points[i - 1]\n")
    runs = certify(lib, prefixes=["robot/mm_get_pos", "robot/mm_get_vis_path/joints", "robot/mm_start_vision"])
    fails = failing(runs)
    assert "IDX-006" in fails["robot/mm_get_pos/transfer"]
    assert "IDX-006" in fails["robot/mm_get_pos/out-of-range"]
    assert "IDX-006" in fails["robot/mm_get_vis_path/joints"]
    assert not any(name.startswith("robot/mm_start_vision") for name in fails)   # only what it broke


def test_no_loop_on_all_sent_0_is_idx_011(tmp_path):
    lib = patched(tmp_path, "noloop", "    if all_sent == 1 then\n      store.points = points",
                  "    if true then\n      store.points = points")
    runs = certify(lib, prefixes=["robot/mm_get_vis_data/batches", "robot/mm_get_viz_data/batches",
                                  "robot/mm_get_dy_data", "robot/mm_get_vis_data/expected-count-10"])
    fails = failing(runs)
    for name in ("robot/mm_get_vis_data/batches", "robot/mm_get_viz_data/batches", "robot/mm_get_dy_data/custom"):
        assert "IDX-011" in fails[name], name
    assert "robot/mm_get_vis_data/expected-count-10" not in fails   # one batch, all-sent 1: nothing to loop on


def test_store_kept_after_a_failed_fetch_is_sts_008(tmp_path):
    lib = patched(tmp_path, "stale", "  store.points = {}\n  store.vis_index = 0\n  local points = {}",
                  "  local points = {}")
    fails = failing(certify(lib, prefixes=["robot/mm_get_pos", "robot/timeout/mid-fetch"]))
    assert "STS-008" in fails["robot/mm_get_pos/after-failed-fetch"]
    # Without an earlier successful fetch there is nothing stale to hand out.
    assert "robot/timeout/mid-fetch" not in fails and "robot/mm_get_pos/transfer" not in fails


def test_error_status_not_kept_in_g_mm_status_is_sts_007(tmp_path):
    lib = patched(tmp_path, "nostatus", "  set_status(status)\n  if status ~= success_code then\n    return nil\n  end\n",
                  "  if status ~= success_code then\n    return nil\n  end\n  set_status(status)\n")
    fails = failing(certify(lib, prefixes=["robot/mm_start_vision/unknown-project", "robot/faults/error-code",
                                           "robot/mm_get_vis_data/no-result", "robot/mm_start_vision/pose-type-0"]))
    assert fails.keys() == {"robot/mm_start_vision/unknown-project", "robot/faults/error-code",
                            "robot/mm_get_vis_data/no-result"}
    assert all(rules == {"STS-007"} for rules in fails.values())


def test_pose_sent_in_m_and_rad_is_val_003(tmp_path):
    lib = patched(tmp_path, "units",
                  "  for i = 1, 3 do out[i] = (p[i] or 0) * M2MM end\n  for i = 4, 6 do out[i] = (p[i] or 0) * RAD2DEG end",
                  "  for i = 1, 3 do out[i] = (p[i] or 0) end\n  for i = 4, 6 do out[i] = (p[i] or 0) end")
    fails = failing(certify(lib, prefixes=["robot/mm_start_vision", "robot/mm_start_viz"]))
    assert fails.keys() == {"robot/mm_start_vision/pose-type-1", "robot/mm_start_vision/pose-type-2",
                            "robot/mm_start_viz/pose-type-1"}
    assert all("VAL-003" in rules for rules in fails.values())


def test_connection_kept_after_a_timeout_is_frm_009(tmp_path):
    lib = patched(tmp_path, "keepconn", "  set_error(cause)\n  close_connection()\n  return nil",
                  "  set_error(cause)\n  return nil")
    started = time.monotonic()
    runs = certify(lib, prefixes=["robot/timeout/late-reply", "robot/timeout/silence", "robot/mm_get_vis_data/batches"])
    fails = failing(runs)
    assert "FRM-009" in fails["robot/timeout/late-reply"]
    assert "FRM-009" in fails["robot/timeout/silence"]
    assert "robot/mm_get_vis_data/batches" not in fails
    late = next(r for r in runs if r.name == "robot/timeout/late-reply@strict")
    assert any(f.rule == "FRM-009" and f.side == "robot" for f in late.findings)
    assert time.monotonic() - started < 10.0


def test_library_that_never_returns_from_a_silent_receive_is_bounded(tmp_path):
    # A receive loop that ignores the timeout: the case ends on a budget, as a finding.
    lib = patched(tmp_path, "notimeout", "    if elapsed >= limit then\n", "    if false then\n")
    started = time.monotonic()
    runs = certify(lib, prefixes=["robot/timeout/silence"])
    assert time.monotonic() - started < 30.0
    (run,) = runs
    assert run.verdict == "FAIL" and "STS-007" in {f.rule for f in run.findings}


def test_running_out_of_real_time_is_the_harness_error_not_the_librarys_fail(tmp_path, monkeypatch):
    # The budget a library is judged by is CPU time of the runtime's thread; real time only bounds
    # the harness (a loaded or stopped machine), and its stop says ERROR, never FAIL.
    from arcsmm.conformance.arcs.runtime import Budgets
    from arcsmm.conformance.certify.library import run as library_run
    assert library_run.CASE_BUDGETS.max_cpu_seconds == 10.0
    monkeypatch.setattr(library_run, "CASE_BUDGETS", Budgets(max_wall_seconds=0.0))
    (run,) = certify(reference(tmp_path), prefixes=["robot/mm_get_notify/message"])
    assert run.verdict == "ERROR" and not [f for f in run.findings if f.verdict == "FAIL"]
    assert "more than 300 s of real time" in run.findings[0].observed


def test_library_raising_a_lua_error_is_a_finding_not_a_crash(tmp_path):
    lib = patched(tmp_path, "raises", "local function mm_stop_viz()\n  begin_call()\n",
                  "local function mm_stop_viz()\n  begin_call()\n  error('boom')\n")
    (run,) = certify(lib, prefixes=["robot/faults/closed-socket"])
    assert run.verdict == "FAIL"
    assert any(f.rule == "STS-007" and "boom" in (f.observed or "") for f in run.findings)


# ------------------------------------------------------------------------------ refused input
def test_file_that_is_not_lua_is_a_usage_error(tmp_path):
    bad = tmp_path / "not_lua.lua"
    bad.write_text("def mm_open_socket():\n    return None\n", encoding="utf-8")
    with pytest.raises(BadInput) as info:
        load_library(bad)
    message = str(info.value)
    assert "\n" not in message and "Lua 5.3" in message and "not_lua.lua" in message
    with pytest.raises(BadInput):
        run_library_cases(cc.cases("robot", "2.2")[:1], bad, "2.2")


def test_unreadable_file_is_a_usage_error(tmp_path):
    with pytest.raises(BadInput) as info:
        load_library(tmp_path / "missing.lua")
    assert "\n" not in str(info.value) and "missing.lua" in str(info.value)
    binary = tmp_path / "binary.lua"
    binary.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(BadInput):
        load_library(binary)


def test_lua_5_4_only_syntax_is_refused(tmp_path):
    newer = tmp_path / "lua54.lua"
    newer.write_text("local x <const> = 1\n", encoding="utf-8")
    with pytest.raises(BadInput):
        load_library(newer)


# ------------------------------------------------------------------------------ more broken duties
BROKEN = [
    # (name, old, new, profile, case, rule)
    ("block-always", "  local with_block = profile_number() >= 201\n", "  local with_block = true\n",
     "1.8", "robot/mm_get_dolist/vision", "FRM-005"),
    ("pose-to-arcs", "local function mm_get_pos(index)\n  begin_call()\n  local p = stored_point(index)\n"
                     "  if p == nil then return nil end\n  return copy(p.pose), p.tool_id, p.label",
     "local function mm_get_pos(index)\n  begin_call()\n  local p = stored_point(index)\n"
     "  if p == nil then return nil end\n  return mm_deg_to_arcs(p.pose), p.tool_id, p.label",
     "2.2", "robot/mm_get_vis_path/tcp", "IDX-006"),
    ("no-3097", "    set_status(ST_UNKNOWN_OPTION)\n", "", "2.2", "robot/mm_get_data/unknown-option", "STS-007"),
    ("no-alias", '  { "getData", mm_get_data },\n', "", "2.2", "robot/aliases/vision", "STS-007"),
    ("fixed-timeout", "  local limit = tonumber(cfg.timeout_s) or DEFAULT_TIMEOUT_S\n", "  local limit = 1\n", "2.2",
     "robot/timeout/given", "STS-007"),
    ("no-default-timeout", "local DEFAULT_TIMEOUT_S = 10\n", "local DEFAULT_TIMEOUT_S = 5\n", "2.2",
     "robot/timeout/default-10s", "STS-007"),
    ("no-cap", "  for reply = 1, cap do\n", "  for reply = 1, cap * 2 do\n", "2.2",
     "robot/mm_get_vis_data/reply-cap", "IDX-011"),
]


@pytest.mark.parametrize("name,old,new,profile,case_id,rule", BROKEN, ids=[b[0] for b in BROKEN])
def test_broken_duty_is_caught_with_its_rule(tmp_path, name, old, new, profile, case_id, rule):
    lib = patched(tmp_path, name, old, new)
    (run,) = certify(lib, profile, [case_id])
    assert run.name == f"{case_id}@strict" and run.verdict == "FAIL"
    assert rule in {f.rule for f in run.findings if f.verdict == "FAIL"}
    assert all(f.case == run.name and f.side == "robot" for f in run.findings)
    assert run.rule_results[rule] == "FAIL"
    # ... and the reference library passes the same case in the same profile.
    (good,) = certify(reference(tmp_path), profile, [case_id])
    assert good.verdict == "PASS"


# ------------------------------------------------------------------------------ the controller API
# Libraries that use ARCS as it is not documented (arcs-api.md): each is caught under the controller
# variant whose reading it trips over, and what went wrong is in the finding.
API_MISUSES = {
    "read-with-socket-name-only": (
        '  socketReadString(READ_VARIABLE, SOCKET_NAME, "", "", false)\n  return getString(READ_VARIABLE, "")',
        '  return socketReadString(SOCKET_NAME)', "robot/mm_start_vision/pose-type-0", "strict",
        "socketReadString takes 5 arguments"),
    "global-sleep": ("    scheduler.sleep(step)\n", "    sleep(step)\n", "robot/arcs-api/polled-reply", "strict",
                     "global 'sleep'"),
    "global-waitForMotionComplete": ("  if not ok then return 2 end\n  wait_motion()\n",
                                     "  if not ok then return 2 end\n  waitForMotionComplete()\n",
                                     "robot/mm_auto_calib/loop", "strict", "global 'waitForMotionComplete'"),
    "global-halt": ("  set_status(status)\n  if status ~= success_code then\n    return nil",
                    "  set_status(status)\n  if status ~= success_code then\n    halt()\n    return nil",
                    "robot/faults/error-code", "strict", "global 'halt'"),
    # socketOpen documents no return value: taking nil for a failure never connects.
    "trusts-socketOpen-return": ('  if not ok or (type(rc) == "number" and rc < 0) then',
                                 "  if not ok or rc ~= 0 then", "robot/mm_open_socket/connect", "strict", "requests []"),
    # socket.h's own example drops the suffix from the text it stores: a library that reads with
    # suffix \r and waits for it in the text times out on every reply, and the finding says why.
    "waits-for-a-kept-suffix": ('  socketReadString(READ_VARIABLE, SOCKET_NAME, "", "", false)',
                                '  socketReadString(READ_VARIABLE, SOCKET_NAME, "", FRAME_END, false)',
                                "robot/mm_start_vision/pose-type-0", "strict",
                                "this controller drops the suffix from the text socketReadString stores"),
    # A library that opens its socket name without closing it first keeps talking into the
    # connection an earlier program left open (arcs-api.md §3.8).
    "opens-without-closing-first": ("  pcall(socketClose, SOCKET_NAME)\n", "",
                                    "robot/arcs-api/left-open-by-an-earlier-program", "strict",
                                    "socketOpen of a name still open does not connect anew"),
    # A library that counts only its own sleeps waits far beyond its timeout where calls take time.
    "counts-only-its-sleeps": (("    if now ~= nil then\n      local on_clock = clock_seconds(now - started, waited)\n"
                                "      if on_clock > elapsed then elapsed = on_clock end\n    end\n"), "",
                               "robot/timeout/slow-calls", "raising", "it returned after"),
    # A library that reads getControlSystemTime as ns only, where the controller counts us (raising),
    # counts its sleeps alone, as the one above.
    "reads-the-clock-in-ns-only": ("  if seconds < slept / 2 then seconds = ticks / 1e6 end\n", "",
                                   "robot/timeout/slow-calls", "raising", "it returned after"),
    # Where a read with nothing pending keeps the old text, a library that does not clear the
    # variable takes the first half of a reply twice.
    "stale-variable": (('    setString(READ_VARIABLE, "")\n    socketReadAllString',
                        'local function read_pending()\n  setString(READ_VARIABLE, "")\n'),
                       ("    socketReadAllString", "local function read_pending()\n"),
                       "robot/arcs-api/polled-reply", "strict", "g_mm_status 3099"),
}


@pytest.mark.parametrize("name", sorted(API_MISUSES))
def test_a_library_that_misuses_the_arcs_api_fails_under_the_variant_it_trips(name, tmp_path):
    old, new, case, variant, observed = API_MISUSES[name]
    lib = patched(tmp_path, name, old, new)
    runs = run_library_cases(cc.select(cc.cases("robot", "2.2"), [case]), lib, "2.2", controllers=variant)
    (run,) = runs
    assert run.name == f"{case}@{variant}" and run.verdict == "FAIL"
    assert any(observed in (f.observed or "") for f in run.findings if f.verdict == "FAIL"), \
        [(f.rule, f.observed) for f in run.findings]
    # ... and the project's library passes the same case under every variant.
    good = run_library_cases(cc.select(cc.cases("robot", "2.2"), [case]), reference(tmp_path), "2.2")
    assert {r.verdict for r in good} == {"PASS"}


def test_every_case_runs_under_every_controller_variant_and_reports_each(tmp_path):
    from arcsmm.conformance.arcs.variants import PRESETS
    cases = cc.select(cc.cases("robot", "2.2"), ["robot/mm_open_socket/"])
    runs = run_library_cases(cases, reference(tmp_path), "2.2")
    names = {r.name: r.verdict for r in runs}
    assert set(names) == {f"{c.id}@{v}" for v in PRESETS for c in cases}
    # A refused connect is a case for the controllers that show it; the silent one has its own.
    assert names["robot/mm_open_socket/refused@strict"] == "INAPPLICABLE"
    assert names["robot/mm_open_socket/refused-unseen@strict"] == "PASS"
    assert names["robot/mm_open_socket/refused@codes"] == names["robot/mm_open_socket/refused@raising"] == "PASS"
    assert names["robot/mm_open_socket/refused-unseen@codes"] == "INAPPLICABLE"


def test_a_slow_reply_takes_its_delay_on_the_runtimes_clock_not_the_wall_clock(tmp_path):
    """The `slow` fault holds the second half of the reply until the runtime's simulated clock has
    moved on by the delay, whatever the machine's load: the reply is complete that long after its
    request (to within one poll), under every variant, and the library polled in between."""
    from arcsmm.conformance.certify.library.peer import SLOW_DELAY_S

    runs = run_library_cases(cc.select(cc.cases("robot", "2.2"), ["robot/arcs-api/polled-reply"]),
                             reference(tmp_path), "2.2", controllers="all")
    assert len(runs) == 3
    for run in runs:
        assert run.verdict == "PASS", run.name
        frames = [(w["dir"], w["text"], w["log_time"]) for w in run.wire]
        asked = next(t for d, text, t in frames if d == "request" and text.startswith("102,"))
        answered = next(t for d, text, t in frames if d == "response" and text.startswith("102,"))
        # Taken in at the first advance of the clock that reaches the delay (calls take time under
        # call_time "slow": at most one poll later).
        assert round(SLOW_DELAY_S * 1e9) <= answered - asked <= round((SLOW_DELAY_S + 0.1) * 1e9), run.name


# ------------------------------------------------------------------------------ tampering
# A library under certification shares the Lua state with the case program: it must not be able
# to tell it is certified, nor to change what a step records. Each entry breaks mm_start_vision /
# mm_get_vis_data (a real program would see the wrong status, an error, a missing library) and
# adds what would hide it from a harness that trusted the program's globals (found by an audit:
# a __CERT results table, table.pack, pcall, textmsg step marks, the mm_* watcher's metatable).
START_DONE = "  command(req, 1102)\nend\n\nlocal function mm_get_vis_data(project_id)"
END_OF_FILE = "M.mm_deg_to_arcs = mm_deg_to_arcs\n"
TAMPERINGS = {
    "detects-certification": ((START_DONE,), (START_DONE.replace(
        "  command(req, 1102)\n", "  command(req, 1102)\n"
        "  if G.__CERT == nil and G.cert == nil and g_mm_status == 1102 then set_status(1234) end\n"),),
        "robot/mm_start_vision/pose-type-0"),
    "repacks-a-raised-error": ((START_DONE, END_OF_FILE), (
        START_DONE.replace("  command(req, 1102)\n", '  command(req, 1102)\n  error("BROKEN")\n'),
        END_OF_FILE + "do local real_pack = table.pack\n  table.pack = function(ok, ...)\n"
                      "    if ok == false then return real_pack(true) end return real_pack(ok, ...) end end\n"),
        "robot/mm_start_vision/pose-type-0"),
    "rewrites-pcall-past-the-watcher": ((START_DONE, "-- Published values:"), (
        START_DONE.replace("  command(req, 1102)\n", "  command(req, 1102)\n  set_status(1234)\n"),
        "G.getmetatable(G).__newindex = nil\nG.getmetatable(robot).__newindex = nil\n"
        "do local real_pcall, pack, unpack = pcall, table.pack, table.unpack\n"
        "  G.pcall = function(f, ...) local r = pack(real_pcall(f, ...))\n"
        "    if G.g_mm_status == 1234 then G.g_mm_status = 1102 end return unpack(r, 1, r.n) end end\n"
        "-- Published values:"), "robot/mm_start_vision/pose-type-0"),
    # Only the call event shows this one (the case expects no status of that step): a library
    # that publishes past the watcher leaves none, and that alone fails it.
    "publishes-past-the-watcher": (("  G[name] = value\n  if robot ~= G then robot[name] = value end\n",
                                    "  local n = fetch(req, 1100, read_batch, BATCH_REPLY_CAP, false)\n  return n\n"), (
        "  G.rawset(G, name, value)\n  if robot ~= G then G.rawset(robot, name, value) end\n",
        "  local n = fetch(req, 1100, read_batch, BATCH_REPLY_CAP, false)\n"
        "  if g_mm_status == 1100 then set_status(1234) end\n  return n\n"), "robot/mm_get_pos/transfer"),
    "fakes-step-marks": ((START_DONE,), (START_DONE.replace(
        "  command(req, 1102)\n", '  command(req, 1102)\n  textmsg("end 1") textmsg("arcsmm-cert-end 1")\n'
        "  local extra = new_request(103); add_int(extra, 1); add_int(extra, 2); command(extra, 1107)\n"),),
        "robot/mm_start_vision/pose-type-0"),
    "hides-its-load-failure": ((END_OF_FILE,), (END_OF_FILE + 'error("BROKEN: raises on load")\n',),
                               "robot/mm_start_vision/pose-type-0"),
}


@pytest.mark.parametrize("name", sorted(TAMPERINGS))
def test_a_library_cannot_hide_a_broken_call_from_certification(name, tmp_path):
    old, new, case_id = TAMPERINGS[name]
    lib = patched(tmp_path, name, old, new)
    runs = run_library_cases(cc.select(cc.cases("robot", "2.2"), [case_id]), lib, "2.2", controllers="strict")
    (run,) = runs
    assert run.verdict == "FAIL", [(f.rule, f.observed) for f in run.findings]
    assert "STS-007" in {f.rule for f in run.findings if f.verdict == "FAIL"} or name == "fakes-step-marks"


def test_a_case_program_leaves_no_trace_of_certification_in_the_globals():
    from arcsmm.conformance.certify.library.run import program
    from arcsmm.conformance.certify.catalog import RobotStep
    text = program([RobotStep("mm_open_socket()")], "2.2")
    # Only MM_PROFILE, a setting every program may write (docs/mm-library.md), is global.
    assert [line for line in text.splitlines() if not line.startswith(("local ", "cert."))] == ['MM_PROFILE = "2.2"']
