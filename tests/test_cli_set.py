"""`--set` through the real CLI: `--set SECTION=NAME` changes the plugin and keeps the
section's keys the new plugin takes (saying what it left out), list indices, errors
blamed on the `--set` that caused them, and "did you mean" for misspelt keys, options,
plugins, scenes and task ids. `aa run --dry-run --json` shows the resolved config."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from conftest import ROOT, run_aa


def resolved(config: Path, *sets: str) -> tuple[dict, str]:
    args = [a for s in sets for a in ("--set", s)]
    out = run_aa("run", str(config), *args, "--dry-run", "--json", "-o", str(config.parent / "never"))
    assert out.returncode == 0, out.stderr
    assert not (config.parent / "never").exists()
    return json.loads(out.stdout)["resolved"], out.stderr


def one_error(out) -> str:
    assert out.returncode == 2, (out.returncode, out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "Traceback" not in out.stderr, out.stderr
    return lines[0]


@pytest.fixture
def default(tmp_path) -> Path:
    path = tmp_path / "default.yaml"
    shutil.copy(ROOT / "configs" / "default.yaml", path)
    return path


def test_a_section_set_to_a_plugin_keeps_the_keys_it_takes(default):
    data, err = resolved(default, "anticipator.horizon=6", "anticipator=oracle")
    assert data["anticipator"] == {"plugin": "oracle", "horizon": 6, "fallback": "markov"}
    (note,) = err.strip().splitlines()
    assert note == (f"note: --set anticipator=oracle: left out model, examples, constrain, which anticipator "
                    f"'oracle' does not take (`aa plugins show oracle` lists its options)")


def test_the_order_of_sets_matters(default):
    data, _ = resolved(default, "anticipator=oracle", "anticipator.horizon=6")
    assert data["anticipator"]["horizon"] == 6
    data, _ = resolved(default, "anticipator=markov", "anticipator=llm")  # llm's options went with markov
    assert data["anticipator"]["model"] == "local/gemma3" and data["anticipator"]["examples"] is False


def test_a_section_keeps_a_fallback_switched_off(tmp_path):
    path = tmp_path / "planning-fast.yaml"
    shutil.copy(ROOT / "configs" / "paper" / "planning-fast.yaml", path)
    data, err = resolved(path, "anticipator=markov")
    assert data["anticipator"]["fallback"] is None and data["anticipator"]["horizon"] == 0
    assert err == ""  # nothing was left out


def test_an_option_both_plugins_have_is_kept_and_said(default):
    data, err = resolved(default, "planner=enhsp")
    assert data["planner"]["plugin"] == "enhsp" and data["planner"]["config"] == "wastar-restarts"
    assert data["planner"]["time_limit"] == 30
    assert 'kept config="wastar-restarts", an option of planner \'enhsp\' too' in err


def test_a_mapping_replaces_the_section_as_written(default):
    data, err = resolved(default, "anticipator={plugin: oracle}")
    assert data["anticipator"] == {"plugin": "oracle", "horizon": 3, "fallback": "markov"} and err == ""


def test_an_unknown_plugin_is_refused_and_blamed_on_the_set(default):
    line = one_error(run_aa("validate", str(default), "--set", "anticipator=orcale"))
    assert line == ("error: --set anticipator=orcale: unknown anticipator 'orcale' (known: llm, markov, oracle); "
                    "did you mean 'oracle'?")


def test_an_unknown_option_given_by_set_is_blamed_on_the_set(default):
    line = one_error(run_aa("validate", str(default), "--set", "planner.confg=lama-first"))
    assert line.startswith("error: --set planner.confg=lama-first: unknown option 'confg' for planner 'fast-downward'")
    assert line.endswith("did you mean 'config'?")
    line = one_error(run_aa("run", str(default), "--set", "anticipator.horzion=2", "-o", str(default.parent / "x")))
    assert line.startswith("error: --set anticipator.horzion=2: unknown option 'horzion' for anticipator 'llm'")
    assert line.endswith("did you mean 'horizon'?")
    line = one_error(run_aa("validate", str(default), "--set", "planner.time_limit=-1"))
    assert line.startswith("error: --set planner.time_limit=-1: planner.time_limit:")


def test_an_option_in_the_file_is_still_blamed_on_its_line(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("anticipator: {plugin: oracle}\nplanner:\n  plugin: fast-downward\n  confg: lama-first\n")
    line = one_error(run_aa("validate", str(path), "--set", "anticipator.horizon=2"))
    assert line.startswith(f"error: {path}:4: unknown option 'confg'")


def test_misspelt_keys_scenes_and_tasks_get_a_did_you_mean(default):
    assert one_error(run_aa("validate", str(default), "--set", "comprae=[]")) == \
        "error: --set comprae=[]: unknown key 'comprae'; did you mean 'compare'?"
    assert one_error(run_aa("validate", str(default), "--set", "episode.stratgy=receding")).endswith(
        "unknown key 'episode.stratgy'; did you mean 'strategy'?")
    assert "did you mean 'default'?" in one_error(run_aa("validate", str(default), "--set", "scene=defualt"))
    line = one_error(run_aa("validate", str(default), "--set", "routine=[get_vegetable, clean_vegetabel]"))
    assert line.startswith("error: --set routine=[get_vegetable, clean_vegetabel]: unknown task 'clean_vegetabel'")
    assert "'clean_vegetable'" in line


def test_list_items_are_set_by_index(tmp_path):
    path = tmp_path / "interruption.yaml"
    shutil.copy(ROOT / "configs" / "paper" / "interruption.yaml", path)
    data, _ = resolved(path, "interruptions.0.tasks=null")  # the config's own recipe
    assert data["interruptions"][0]["tasks"] is None and data["interruptions"][0]["after_step"] == 6
    line = one_error(run_aa("validate", str(path), "--set", "interruptions.3.prompt=x"))
    assert "interruptions is a list of 1 item(s); '3' is no index of it" in line
    line = one_error(run_aa("validate", str(path), "--set", "interruptions.1.prompt=stop"))
    assert line == ("error: --set interruptions.1.prompt=stop: interruptions.1: an interruption comes either "
                    "after_step: N (steps run) or after_task: N (tasks come), one of the two")


def test_a_sweep_key_is_set_with_its_dots(default):
    data, _ = resolved(default, "experiment.sweep.anticipator.horizon=[0, 3]")
    assert data["experiment"]["sweep"] == {"anticipator.horizon": [0, 3]}
