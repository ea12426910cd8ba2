"""Config loading: YAML into pydantic, --set overrides, paths, hashing, the schema."""

from __future__ import annotations

import json

import pytest

from aa_framework.config import load_config, parse_override, validate_config
from aa_framework.errors import BadInput
from conftest import run_aa


def test_plugin_sections_keep_their_own_options(tmp_path):
    cfg = validate_config({"planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 5}})
    assert cfg.planner.plugin == "fast-downward"
    assert cfg.planner.time_limit == 5
    assert cfg.planner.options == {"config": "lama-first"}


def test_short_plugin_form():
    cfg = validate_config({"planner": "enhsp", "anticipator": "markov"})
    assert cfg.planner.plugin == "enhsp" and cfg.planner.options == {}
    assert cfg.anticipator.plugin == "markov" and cfg.anticipator.horizon == 3


def test_a_portfolio_is_planner_sections_and_needs_the_guard():
    cfg = validate_config({"episode": {"portfolio": [{"plugin": "lpg", "seed": 2}, "lpg"]}})
    assert [(p.plugin, p.options) for p in cfg.episode.portfolio] == [("lpg", {"seed": 2}), ("lpg", {})]
    with pytest.raises(BadInput, match="needs guard: true"):
        validate_config({"episode": {"guard": False, "portfolio": [{"plugin": "lpg"}]}})
    from aa_framework.setup import build

    setup = build(validate_config({"anticipator": "oracle", "episode": {"portfolio": [{"plugin": "lpg", "seed": 2}, "lpg"]}}))
    assert [name for name, _ in setup.portfolio] == ["lpg", "lpg-2"]
    assert [p.options.seed for _, p in setup.portfolio] == [2, 1]


def test_set_overrides_any_key(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("anticipator: {plugin: oracle, horizon: 2}\nplanner: fast-downward\n")
    cfg = load_config(path, ["anticipator.horizon=5", "planner.config=seq-opt-lmcut", "compare=[myopic]",
                             "episode.strategy=receding", "context=Today is Monday"])
    assert cfg.anticipator.horizon == 5
    assert cfg.planner.options == {"config": "seq-opt-lmcut"}
    assert cfg.compare == ["myopic"]
    assert cfg.episode.strategy == "receding"
    assert cfg.context == "Today is Monday"


def test_override_values_are_yaml():
    assert parse_override("a.b=3") == (["a", "b"], 3)
    assert parse_override("a=[x, y]") == (["a"], ["x", "y"])
    assert parse_override("a=true") == (["a"], True)
    assert parse_override("a=x=y") == (["a"], "x=y")
    with pytest.raises(BadInput):
        parse_override("novalue")


def test_paths_are_relative_to_the_config_file(tmp_path):
    (tmp_path / "sub").mkdir()
    path = tmp_path / "sub" / "c.yaml"
    path.write_text("output: ../runs/x\ndomain: {domain: d.pddl, problem: p.pddl}\n")
    cfg = load_config(path)
    assert cfg.resolve(cfg.output).resolve() == (tmp_path / "runs" / "x").resolve()
    assert cfg.resolve(cfg.domain.domain) == tmp_path / "sub" / "d.pddl"


def test_digest_ignores_the_output_folder_but_not_the_seed():
    a = validate_config({"output": "a"})
    b = validate_config({"output": "b"})
    c = validate_config({"seed": 2})
    assert a.digest() == b.digest() != c.digest()


def test_domain_files_need_both_or_a_folder():
    with pytest.raises(BadInput, match="give either path"):
        validate_config({"domain": {"domain": "d.pddl"}})


def test_schema_command_prints_the_json_schema():
    out = run_aa("schema")
    assert out.returncode == 0, out.stderr
    schema = json.loads(out.stdout)
    assert schema["title"] == "aa-framework config"
    for key in ("domain", "anticipator", "planner", "executor", "compare", "output", "experiment"):
        assert key in schema["properties"]
