"""Bad input: each case exits with status 2 and one `error: ...` line saying what and
where, without a traceback."""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import run_aa

GOOD = """\
domain: household
routine: {generator: paper, activities: 2, seed: 3}
anticipator: {plugin: oracle, horizon: 2}
planner: {plugin: fast-downward, config: lama-first, time_limit: 10}
executor: {plugin: simulator}
"""


def one_error(out) -> str:
    assert out.returncode == 2, (out.returncode, out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("error: ")
    assert "Traceback" not in out.stderr
    return lines[0]


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "config.yaml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("command", ["run", "validate"])
def test_yaml_syntax_error_names_the_line(tmp_path, command):
    path = write(tmp_path, GOOD + "compare: [myopic\nseed: 2\n")
    line = one_error(run_aa(command, str(path)))
    assert f"{path}:" in line and "YAML syntax error" in line
    assert line.split(f"{path}:")[1].split(":")[0] in {"6", "7"}


def test_unknown_key_names_key_and_line(tmp_path):
    path = write(tmp_path, GOOD + "comprae: [myopic]\n")
    line = one_error(run_aa("validate", str(path)))
    assert line == f"error: {path}:6: unknown key 'comprae'; did you mean 'compare'?"


def test_wrong_type(tmp_path):
    path = write(tmp_path, GOOD + "seed: many\n")
    line = one_error(run_aa("validate", str(path)))
    assert f"{path}:6:" in line and "seed" in line and "integer" in line and "'many'" in line


def test_nested_wrong_type(tmp_path):
    path = write(tmp_path, GOOD.replace("horizon: 2", "horizon: -1"))
    line = one_error(run_aa("validate", str(path)))
    assert f"{path}:3:" in line and "anticipator.horizon" in line


def test_missing_config_file(tmp_path):
    line = one_error(run_aa("run", str(tmp_path / "nope.yaml")))
    assert line == f"error: config file not found: {tmp_path / 'nope.yaml'}"


def test_missing_domain_file(tmp_path):
    path = write(tmp_path, "domain: {domain: d.pddl, problem: p.pddl}\n")
    line = one_error(run_aa("validate", str(path)))
    assert "domain file not found" in line and "d.pddl" in line


def test_unknown_plugin_lists_the_known_and_suggests(tmp_path):
    path = write(tmp_path, GOOD.replace("plugin: oracle", "plugin: markv"))
    line = one_error(run_aa("validate", str(path)))
    assert "unknown anticipator 'markv'" in line
    assert "oracle" in line and "markov" in line  # the known ones
    assert "did you mean 'markov'?" in line
    assert f"{path}:3" in line


def test_unknown_plugin_option(tmp_path):
    path = write(tmp_path, GOOD.replace("config: lama-first", "confg: lama-first"))
    line = one_error(run_aa("validate", str(path)))
    assert "unknown option 'confg' for planner 'fast-downward'" in line and f"{path}:4" in line


def test_unknown_task_in_routine(tmp_path):
    path = write(tmp_path, GOOD.replace("routine: {generator: paper, activities: 2, seed: 3}",
                                        "routine: [get_vegetable, cut_the_vegetabel]"))
    line = one_error(run_aa("validate", str(path)))
    assert "unknown task 'cut_the_vegetabel'" in line and f"{path}:2" in line


def test_bad_set_override(tmp_path):
    path = write(tmp_path, GOOD)
    line = one_error(run_aa("run", str(path), "--set", "seed"))
    assert "--set wants KEY=VALUE" in line
    line = one_error(run_aa("validate", str(path), "--set", "planner.plugin=fast-downwrd"))
    assert "unknown planner 'fast-downwrd'" in line and "did you mean 'fast-downward'?" in line


def test_source_is_the_loaders_not_a_key(tmp_path):
    path = write(tmp_path, GOOD + "source: elsewhere.yaml\n")
    line = one_error(run_aa("validate", str(path)))
    assert line.startswith(f"error: {path}:6: unknown key 'source'"), line
    line = one_error(run_aa("validate", str(write(tmp_path, GOOD)), "--set", "source=x"))
    assert line.startswith("error: --set source=x: unknown key 'source'"), line


def test_a_set_is_blamed_for_the_routine_or_history_it_made_impossible(tmp_path):
    path = write(tmp_path, GOOD)
    line = one_error(run_aa("validate", str(path), "--set", "routine.activities=7"))
    assert line == "error: --set routine.activities=7: a routine needs 1 to 6 activities, not 7"
    line = one_error(run_aa("validate", str(path), "--set", "history.activities=7"))
    assert line == "error: --set history.activities=7: history: a routine needs 1 to 6 activities, not 7"
    line = one_error(run_aa("validate", str(path), "--set", "routine.generator=random"))
    assert line.startswith("error: --set routine.generator=random: unknown routine generator 'random'"), line


def test_a_bad_value_of_a_sweep_is_blamed_on_the_sweeps_line(tmp_path):
    sweep = "experiment:\n  kind: episodes\n  sweep:\n    anticipator.horizon: [2, 1000]\n"
    path = write(tmp_path, GOOD + sweep)
    line = one_error(run_aa("validate", str(path)))
    assert line.startswith(f"error: {path}:9: experiment cell anticipator.horizon=1000: anticipator.horizon: "), line
    path = write(tmp_path, GOOD + sweep.replace("anticipator.horizon: [2, 1000]", "planner.config: [bogus-alias]"))
    line = one_error(run_aa("validate", str(path)))
    assert line.startswith(f"error: {path}:9: experiment cell planner.config=bogus-alias: planner 'fast-downward' "
                           "option 'config': unknown Fast Downward alias 'bogus-alias'"), line


def test_unknown_command_option():
    out = run_aa("run", "--frobnicate", "x.yaml")
    line = one_error(out)
    assert "--frobnicate" in line


def test_good_config_validates(tmp_path):
    out = run_aa("validate", str(write(tmp_path, GOOD)))
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("ok: ")
