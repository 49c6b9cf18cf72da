"""arcs_api.json is what scripts/make_arcs_api.py makes of the catalog transcription, and the
loader gives the documented ARCS API (docs/spec/arcs-api.md), nothing a program merely wants."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from arcsmm.conformance.arcs.api import ApiFunction, load_api, parse_api

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "make_arcs_api.py"
JSON_FILE = ROOT / "templates" / "arcs_lua" / "arcs_api.json"
CATALOG = ROOT / "docs" / "reference" / "arcs-catalog-0.27.1.txt"


def make(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=60)


def test_committed_json_is_what_the_script_makes_of_the_catalog():
    result = make("--check")
    assert result.returncode == 0, result.stderr


def test_check_fails_on_a_stale_json_and_writing_repairs_it(tmp_path):
    stale = tmp_path / "arcs_api.json"
    data = json.loads(JSON_FILE.read_text(encoding="utf-8"))
    data["globals"]["sleep"] = dict(data["globals"]["textmsg"])  # a name no catalog lists
    stale.write_text(json.dumps(data), encoding="utf-8")
    assert make(str(CATALOG), "--output", str(stale), "--check").returncode == 1
    assert make(str(CATALOG), "--output", str(stale)).returncode == 0
    assert stale.read_text(encoding="utf-8") == JSON_FILE.read_text(encoding="utf-8")


def test_a_malformed_catalog_is_exit_2(tmp_path):
    bad = tmp_path / "catalog.txt"
    bad.write_text(CATALOG.read_text(encoding="utf-8").replace("AuboSdk.abort()  [lua]\n", "", 1),
                   encoding="utf-8")  # the module now lists 822 of its 823 methods
    out = tmp_path / "out.json"
    out.write_text(JSON_FILE.read_text(encoding="utf-8"), encoding="utf-8")
    result = make(str(bad), "--output", str(out))
    assert result.returncode == 2 and "methods=823" in result.stderr


def test_the_json_is_deterministic_sorted_and_one_entry_per_line():
    text = JSON_FILE.read_text(encoding="utf-8")
    data = json.loads(text)
    assert list(data) == sorted(data)
    assert list(data["globals"]) == sorted(data["globals"])
    assert sum(line.startswith('    "') and '"catalog": "AuboSdk"' in line for line in text.splitlines()) == 823
    assert data["format_version"] == 2
    assert data["source"] == {"catalog": "AuboRobot/auboscript-vscode api/catalog.json",
                              "commit": "413b464e44d5c3f0b059b85fe834e4827995c2e5",
                              "interface_version": "0.27.1-rc.4",
                              "transcription": "docs/reference/arcs-catalog-0.27.1.txt"}


def test_globals_are_the_823_aubosdk_methods_and_sched_the_22_scheduler_methods():
    api = load_api()
    assert len(api.globals) == 823 and len(api.sched) == 22
    assert {f.catalog for f in api.globals.values()} == {"AuboSdk"}
    assert {f.catalog for f in api.sched.values()} == {"Scheduler"}
    assert api.arcs_functions == tuple(sorted(api.globals))
    assert len(api.math) == 20 and len(api.aubo_functions) == 3
    assert api.aubo_properties == ("sched", "api", "math", "realtime", "variable", "print_globals")


@pytest.mark.parametrize("name", ["sleep", "halt", "sync", "select_robot", "waitForMotionComplete"])
def test_scheduler_names_and_waitForMotionComplete_are_no_globals(name):
    assert name not in load_api().globals


@pytest.mark.parametrize("name", ["sleep", "halt", "sync", "select_robot", "current_thread_id",
                                  "cancel_point", "sync_program_point", "thread", "run", "kill", "join"])
def test_scheduler_functions_are_sched_fields(name):
    assert name in load_api().sched


def test_waitForMotionComplete_is_nowhere():
    api = load_api()
    assert all("waitForMotionComplete" not in section
               for section in (api.globals, api.sched, api.math, api.aubo_functions))


def test_documented_prototypes():
    api = load_api()
    assert api.globals["socketReadString"] == ApiFunction(
        "socketReadString", ("variable", "socket_name", "prefix", "suffix", "interpret_escape"), None,
        "AuboSdk", "Socket", "include/aubo/socket.h", True)
    assert api.globals["getString"].params == ("key", "default_value")
    assert api.globals["moveLine"].params == ("pose", "a", "v", "blend_radius", "duration")
    assert api.globals["moveLine"].sdk_header == "include/aubo/robot/motion_control.h"
    assert api.globals["getControlSystemTime"].module == "SystemInfo"
    assert api.sched["sleep"].params == ("time",) and api.sched["sleep"].params_listed
    assert api.sched["select_robot"].returns == "RobotEnvironment"


def test_only_the_catalogs_own_script_shape_lets_an_argument_be_left_out():
    # api-context.ts writes `local _ENV = sched.select_robot(1)`: select_robot(n, lua_runtime_scope)
    api = load_api()
    assert api.sched["select_robot"].min_args == 1
    short = [f.name for section in (api.globals, api.sched, api.math, api.aubo_functions)
             for f in section.values() if f.min_args is not None]
    assert short == ["select_robot"]


def test_an_entry_without_a_parameter_list_says_so():
    halt = load_api().sched["halt"]
    assert halt.params == () and halt.params_listed is False
    assert load_api().globals["getQueueSize"].params_listed is True


def test_module_is_the_object_module_with_the_same_parameters():
    api = load_api()
    assert api.globals["getTrace"].module == "RobotInterface"  # AuboApi.getTrace(name) differs
    assert api.globals["poseAdd"].module == "Math"
    assert api.globals["str_cat"].module is None and api.globals["str_cat"].sdk_header is None
    headers = {f.module: f.sdk_header for f in api.globals.values() if f.sdk_header}
    assert set(headers) == {"Socket", "RegisterControl", "Trace", "MotionControl", "RobotState",
                            "RobotConfig", "IoControl", "RobotAlgorithm", "SystemInfo"}


def test_mm_library_is_kept():
    api = load_api()
    assert len(api.mm_functions) == 28 and len(api.mm_aliases) == 10
    assert "g_mm_status" in api.mm_variables and "mm_get_data" in api.mm_dispatchers


def test_an_old_format_is_refused():
    with pytest.raises(ValueError, match="format_version"):
        parse_api({"format_version": 1, "arcs_functions": {}, "mm_library": {}})
