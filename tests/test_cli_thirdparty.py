"""A third-party plugin package, installed into a fresh environment, with nothing in this
repository changed: `aa plugins` lists it and `aa run` uses it from a config. Plus the
plugin faults DESIGN.md names: a plugin that fails to import, and a name registered twice."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from conftest import make_venv, pip_install, run_aa
from thirdparty.make import BROKEN, DUPLICATE, HELLO, HELLO_DATA, write_package

pytestmark = pytest.mark.slow  # builds virtual environments and installs packages into them


@pytest.fixture(scope="module")
def hello_env(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("thirdparty")
    python = make_venv(root / "venv")
    pip_install(python, write_package(root / "src", "aa-hello", "hello", "aa_hello", HELLO, HELLO_DATA))
    return python


@pytest.fixture(scope="module")
def faulty_env(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("faulty")
    python = make_venv(root / "venv")
    src = root / "src"
    pip_install(python, write_package(src, "aa-hello", "hello", "aa_hello", HELLO, HELLO_DATA))
    pip_install(python, write_package(src, "aa-broken", "broken", "aa_broken", BROKEN))
    pip_install(python, write_package(src, "aa-again", "again", "aa_again", DUPLICATE))
    return python


def corridor_config(tmp_path: Path, anticipator: str = "in-order") -> Path:
    cfg = {
        "domain": "corridor",
        "routine": ["light_a", "light_b", "light_c"],
        "history": {"days": 0},
        "anticipator": {"plugin": anticipator, "horizon": 2, **({"greeting": "hi"} if anticipator == "in-order" else {})},
        "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 20},
        "executor": {"plugin": "simulator"},
        "compare": ["myopic"],
        "output": "out",
    }
    path = tmp_path / "corridor.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_plugins_lists_the_third_party_plugin(hello_env):
    out = run_aa("plugins", "--json", python=str(hello_env))
    assert out.returncode == 0, out.stderr
    rows = json.loads(out.stdout)
    assert {"kind": "anticipator", "name": "in-order", "distribution": "aa-hello"} in [
        {k: r[k] for k in ("kind", "name", "distribution")} for r in rows
    ]
    assert {"kind": "domain", "name": "corridor", "distribution": "aa-hello"} in [
        {k: r[k] for k in ("kind", "name", "distribution")} for r in rows
    ]
    assert {r["kind"] for r in rows} <= {"anticipator", "planner", "executor", "domain"}
    # the built-ins come through the same entry points
    assert {"kind": "planner", "name": "fast-downward", "distribution": "aa-framework"} in [
        {k: r[k] for k in ("kind", "name", "distribution")} for r in rows
    ]


def test_run_uses_the_third_party_plugin(hello_env, tmp_path):
    config = corridor_config(tmp_path)
    out = run_aa("run", str(config), python=str(hello_env))
    assert out.returncode == 0, out.stderr
    records = [json.loads(l) for l in (tmp_path / "out" / "results.jsonl").read_text().splitlines()]
    assert len(records) == 1
    rec = records[0]
    assert rec["plugins"]["anticipator"] == {"name": "in-order", "distribution": "aa-hello", "version": "0.3.0"}
    assert rec["plugins"]["domain"]["distribution"] == "aa-hello"
    # it anticipated the rest of the corridor on the first task
    first = rec["anticipating"]["anticipations"][0]
    assert first["observed"] == ["light_a"] and first["anticipated"] == ["light_b", "light_c"]
    for mode in ("anticipating", "myopic"):
        assert rec[mode]["status"] == "ok"
        assert rec[mode]["tasks_done"] == 3
        assert rec[mode]["final_check"] == {"light_a": True, "light_b": True, "light_c": True}
    # two walks and three switches, whichever way it is planned
    assert rec["anticipating"]["execution_time"] == rec["myopic"]["execution_time"] == 2 * 10 + 3 * 2
    assert out.stderr == ""  # no progress or chatter outside a terminal
    # resuming the same folder does not repeat the finished trial
    again = run_aa("run", str(config), python=str(hello_env))
    assert again.returncode == 0, again.stderr
    assert len((tmp_path / "out" / "results.jsonl").read_text().splitlines()) == 1
    assert "1 already done" in again.stdout


def test_the_plugin_is_not_visible_outside_its_environment(tmp_path):
    out = run_aa("validate", str(corridor_config(tmp_path)))
    assert out.returncode == 2
    assert out.stderr.startswith("error: ")
    assert "unknown domain 'corridor'" in out.stderr


def test_a_plugin_that_fails_to_import_is_named_and_the_others_keep_working(faulty_env, tmp_path):
    out = run_aa("plugins", python=str(faulty_env))
    assert out.returncode == 2
    assert ("error: plugin 'broken' (distribution aa-broken) failed to import: "
            "ModuleNotFoundError: No module named 'a_module_that_does_not_exist'") in out.stderr
    assert "Traceback" not in out.stderr
    assert "fast-downward" in out.stdout  # still listed
    ok = run_aa("validate", str(corridor_config(tmp_path, anticipator="oracle")), python=str(faulty_env))
    assert ok.returncode == 0, ok.stderr


def test_two_plugins_registering_one_name_are_both_named(faulty_env, tmp_path):
    out = run_aa("validate", str(corridor_config(tmp_path)), python=str(faulty_env))
    assert out.returncode == 2
    line = out.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ")
    assert "anticipator 'in-order' is registered twice" in line
    assert "'hello' (aa-hello)" in line and "'again' (aa-again)" in line
