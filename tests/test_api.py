"""The documented Python API (aa_framework.api) on a real run: run a config, load the
results folder as rows and as a pandas DataFrame, and the folder rules."""

from __future__ import annotations

import json

import pytest

from aa_framework import BadInput, api

DAY = {
    "domain": "household",
    "routine": ["get_vegetable", "clean_vegetable", "collect_dirty_dishes"],
    "history": {"days": 0},
    "anticipator": {"plugin": "oracle", "horizon": 0, "fallback": None},
    "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 20},
    "executor": {"plugin": "simulator"},
    "experiment": {"sweep": {"anticipator.horizon": [0, 2]}},
}


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    folder = tmp_path_factory.mktemp("api") / "out"
    outcome = api.run(DAY, output=folder, overrides=["seed=3"])
    return folder, outcome


@pytest.mark.slow
def test_run_a_config_and_load_its_folder(done):
    folder, outcome = done
    assert (outcome.finished, outcome.skipped, outcome.failed) == (2, 0, [])
    results = api.load(folder)
    assert results.config["seed"] == 3 and results.config["experiment"]["sweep"] == {"anticipator.horizon": [0, 2]}
    assert results.runs[0]["overrides"] == ["seed=3"]
    assert results.table == outcome.summary["table"]
    records = [json.loads(line) for line in (folder / "results.jsonl").read_text().splitlines()]
    assert results.records == records


@pytest.mark.slow
def test_rows_are_one_per_trial_and_agent(done):
    folder, _ = done
    results = api.load(folder)
    rows = results.rows()
    assert [(r["trial"], r["cell.anticipator.horizon"], r["agent"]) for r in rows] == [
        (1, 0, "myopic"), (2, 2, "anticipating")]
    for row, rec in zip(rows, results.records):
        episode = rec[row["agent"]]
        assert row["execution_time"] == episode["execution_time"] and row["plan_length"] == episode["plan_length"]
        assert row["seed"] == 3 and row["status"] == episode["status"]
        assert not any(isinstance(v, (dict, list)) for v in row.values())
    assert rows[1]["anticipations"] == sum(len(a["correct"]) for a in results.records[1]["anticipating"]["anticipations"])


@pytest.mark.slow
def test_dataframe(done):
    import pandas  # the test extra
    folder, _ = done
    frame = api.load(folder).dataframe()
    assert isinstance(frame, pandas.DataFrame) and len(frame) == 2
    by_agent = frame.groupby("agent")["execution_time"].mean()
    rows = api.load(folder).rows()
    assert by_agent["myopic"] == next(r["execution_time"] for r in rows if r["agent"] == "myopic")


@pytest.mark.slow
def test_the_api_keeps_the_folder_rules(done):
    folder, _ = done
    with pytest.raises(BadInput, match="holds trials of another config"):
        api.run(DAY, output=folder, overrides=["seed=4"])
    again = api.run(DAY, output=folder, overrides=["seed=3"])
    assert (again.finished, again.skipped) == (0, 2)


def test_config_takes_files_mappings_and_overrides(tmp_path):
    cfg = api.config(DAY, ["anticipator=markov", "anticipator.horizon=1"])
    assert cfg.anticipator.plugin == "markov" and cfg.anticipator.fallback is None and cfg.anticipator.horizon == 1
    assert cfg.overrides == ["anticipator=markov", "anticipator.horizon=1"]
    path = tmp_path / "c.yaml"
    path.write_text("anticipator: {plugin: oracle, horizon: 2}\n")
    assert api.config(path, ["seed=5"]).seed == 5
    with pytest.raises(BadInput, match="no results.jsonl"):
        api.load(tmp_path)
