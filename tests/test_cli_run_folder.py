"""`aa run` as a person reads it: the results table at the end (plain text off a terminal,
JSON for scripts), the results folder keeping its config and refusing another config's
trials, --fresh, --dry-run, and what summary.md and summary.json say about the run.

Real runs: the household domain, a three-task day, the oracle, Fast Downward's
lama-first and the simulator (seconds per run)."""

from __future__ import annotations

import json
import platform
import re
import shutil
from pathlib import Path

import pytest
import yaml

from conftest import SMALL_DAY, run_aa

DAY = SMALL_DAY


def lines_of(text: str) -> list[str]:
    return [line.rstrip() for line in text.splitlines()]


@pytest.fixture(scope="module")
def day(tmp_path_factory):
    """A config and the folder of its one finished run (stdout and stderr kept)."""
    root = tmp_path_factory.mktemp("day")
    config = root / "day.yaml"
    config.write_text(DAY)
    out = run_aa("run", str(config), "--set", "seed=1")
    assert out.returncode == 0, out.stderr
    return config, root / "out", out


def copy_of(day, tmp_path) -> tuple[Path, Path]:
    config, folder, _ = day
    shutil.copy(config, tmp_path / "day.yaml")
    shutil.copytree(folder, tmp_path / "out")
    return tmp_path / "day.yaml", tmp_path / "out"


@pytest.mark.slow
def test_the_run_ends_with_the_results_table(day):
    _, folder, out = day
    summary = json.loads((folder / "summary.json").read_text())
    rec = json.loads((folder / "results.jsonl").read_text().splitlines()[0])
    a, m = rec["anticipating"], rec["myopic"]
    lines = lines_of(out.stdout)
    assert lines[0] == "episodes"
    assert lines[1].split("  ")[0] == "agent" and "ratio to myopic" in lines[1] and "anticipations right" in lines[1]
    myopic = next(line for line in lines if line.startswith("myopic"))
    antic = next(line for line in lines if line.startswith("anticipating, k=2"))
    # the figures are the record's own
    assert f"{m['execution_time']:.0f}" in myopic.split() and str(m["plan_length"]) in myopic.split()
    ratio = a["execution_time"] / m["execution_time"]
    right = sum(c for x in a["anticipations"] for c in x["correct"])
    asked = sum(len(x["correct"]) for x in a["anticipations"])
    assert antic.split()[-2:] == [f"{ratio:.3f}", f"{right}/{asked}"]
    assert lines[-1] == f"1 trial(s) finished, 0 already done, 0 failed -> {folder}/summary.md"
    # the same rows are summary.json's table
    row = next(r for r in summary["table"] if r["agent"] == "anticipating")
    assert row["ratio_to_myopic"] == pytest.approx(ratio) and row["anticipations_right"] == right


@pytest.mark.slow
def test_json_gives_the_table_to_scripts(day, tmp_path):
    config, folder = copy_of(day, tmp_path)
    out = run_aa("run", str(config), "--set", "seed=1", "--json")  # resumes: nothing to run
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert (data["finished"], data["skipped"], data["failed"]) == (0, 1, 0)
    assert data["folder"] == str(folder)
    assert data["table"] == json.loads((folder / "summary.json").read_text())["table"]
    assert {r["agent"] for r in data["table"]} == {"anticipating", "myopic"}


@pytest.mark.slow
def test_the_folder_keeps_the_resolved_config_and_the_run(day):
    config, folder, _ = day
    kept = yaml.safe_load((folder / "config.yaml").read_text())
    assert kept["anticipator"] == {"plugin": "oracle", "horizon": 2, "fallback": None}
    assert kept["planner"]["config"] == "lama-first" and kept["planner"]["fallback"] == "auto"  # defaults filled in
    info = json.loads((folder / "run.json").read_text())
    assert info["config"] == str(config) and info["overrides"] == ["seed=1"]
    run = info["runs"][0]
    assert run["machine"]["host"] == platform.node() and run["machine"]["cpus"]
    assert run["versions"]["engines"]["up-fast-downward"]
    assert run["started"] <= run["finished"] and run["trials_finished"] == 1


@pytest.mark.slow
def test_summary_names_config_overrides_versions_seeds_start_and_machine(day):
    config, folder, _ = day
    md = (folder / "summary.md").read_text()
    info = json.loads((folder / "run.json").read_text())
    from importlib import metadata

    assert f"Config: `{config}`" in md and "Overrides: `--set seed=1`" in md
    assert f"Started: {info['runs'][0]['started']} on {platform.node()}" in md
    assert "Seeds: seed 1, history.seed 1 (repetition r adds r to each); the trials': 1" in md
    assert f"| up-fast-downward | {metadata.version('up-fast-downward')} |" in md
    assert f"| unified-planning | {metadata.version('unified-planning')} |" in md
    assert "Plugins: anticipator oracle, planner fast-downward (lama-first)" in md
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["run"]["overrides"] == ["seed=1"] and summary["run"]["seeds"]["trials"] == [1]
    assert summary["run"]["versions"]["engines"]["unified-planning"] == metadata.version("unified-planning")
    assert (folder / "timeline.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_another_config_into_the_folder_is_refused(day, tmp_path):
    config, folder = copy_of(day, tmp_path)
    before = (folder / "results.jsonl").read_text()
    out = run_aa("run", str(config), "--set", "seed=1", "--set", "planner.config=lama")
    assert out.returncode == 2, out.stderr
    (line,) = out.stderr.strip().splitlines()
    assert line.startswith(f"error: {folder} holds trials of another config (planner.config: lama-first -> lama)")
    assert "--fresh" in line and "-o DIR" in line
    assert (folder / "results.jsonl").read_text() == before  # nothing touched
    # the config file edited: refused too, and --set that only restates a default is no change
    config.write_text(DAY.replace("horizon: 2", "horizon: 1"))
    out = run_aa("run", str(config), "--set", "seed=1", "--set", "planner.fallback=auto")
    assert out.returncode == 2 and "(anticipator.horizon: 2 -> 1)" in out.stderr, out.stderr


@pytest.mark.slow
def test_keys_that_add_trials_or_change_how_they_run_are_allowed(day, tmp_path):
    config, folder = copy_of(day, tmp_path)
    out = run_aa("run", str(config), "--set", "seed=1", "--set", "experiment.repetitions=2", "-j", "1")
    assert out.returncode == 0, out.stderr
    assert "1 trial(s) finished, 1 already done" in out.stdout
    kept = yaml.safe_load((folder / "config.yaml").read_text())
    assert kept["experiment"]["repetitions"] == 2
    # a sweep whose values include the folder's, and workers: allowed (nothing new to run here)
    out = run_aa("run", str(config), "--set", "seed=1", "--set", "experiment.repetitions=2",
                 "--set", "experiment.workers=2", "--dry-run")
    assert out.returncode == 0, out.stderr
    assert "# 2 trial(s): 2 in the folder already, 0 to run; nothing was run" in out.stdout
    runs = json.loads((folder / "run.json").read_text())["runs"]
    assert [r["overrides"] for r in runs] == [["seed=1"], ["seed=1", "experiment.repetitions=2"]]
    assert "## runs into this folder" in (folder / "summary.md").read_text()


@pytest.mark.slow
def test_fresh_starts_the_folder_afresh(day, tmp_path):
    config, folder = copy_of(day, tmp_path)
    (folder / "notes.txt").write_text("mine")
    out = run_aa("run", str(config), "--set", "seed=2", "--fresh")
    assert out.returncode == 0, out.stderr
    recs = [json.loads(line) for line in (folder / "results.jsonl").read_text().splitlines()]
    assert [r["seed"] for r in recs] == [2]
    assert (folder / "notes.txt").read_text() == "mine"  # only what aa wrote goes
    assert len(json.loads((folder / "run.json").read_text())["runs"]) == 1


def test_a_folder_of_an_older_version_is_checked_by_its_trial_keys(day, tmp_path):
    config, folder = copy_of(day, tmp_path)
    (folder / "config.yaml").unlink()
    (folder / "run.json").unlink()
    ok = run_aa("run", str(config), "--set", "seed=1", "--dry-run")
    assert ok.returncode == 0 and "1 in the folder already" in ok.stdout
    bad = run_aa("run", str(config), "--set", "seed=1", "--set", "anticipator.horizon=1", "--dry-run")
    assert bad.returncode == 2 and "holds 1 trial(s) that this config does not make" in bad.stderr


def test_dry_run_lists_the_trials_and_writes_nothing(tmp_path):
    config = tmp_path / "day.yaml"
    config.write_text(DAY + "experiment: {repetitions: 2, sweep: {anticipator.horizon: [0, 2]}}\n")
    out = run_aa("run", str(config), "--dry-run")
    assert out.returncode == 0, out.stderr
    assert not (tmp_path / "out").exists()
    text = out.stdout
    assert text.startswith(f"# config {config}, overrides: none; results folder {tmp_path / 'out'}")
    resolved = yaml.safe_load(text.split("\n# ")[0])
    assert resolved["planner"]["config"] == "lama-first" and resolved["experiment"]["repetitions"] == 2
    assert "# 4 trial(s): 0 in the folder already, 4 to run; nothing was run" in text
    rows = [line.split() for line in text.splitlines() if line[:1].isdigit()]
    assert [(r[2], r[3], r[4], r[-1]) for r in rows] == [
        ("anticipator.horizon=0", "0", "1", "run"), ("anticipator.horizon=2", "0", "1", "run"),
        ("anticipator.horizon=0", "1", "2", "run"), ("anticipator.horizon=2", "1", "2", "run")]
    data = json.loads(run_aa("run", str(config), "--dry-run", "--json").stdout)
    assert [t["cell"] for t in data["trials"]] == [{"anticipator.horizon": h} for h in (0, 2, 0, 2)]
    assert not any(t["done"] for t in data["trials"])


def test_readme_and_config_recipes_write_to_their_own_folders():
    """A recipe that changes what the trials are writes elsewhere, or the second recipe run
    after the first would be refused."""
    root = Path(__file__).resolve().parent.parent
    texts = [root / "README.md", *sorted((root / "configs").rglob("*.yaml")), *sorted((root / "docs").glob("*.md"))]
    for path in texts:
        text = path.read_text().replace("\\\n#", " ").replace("\\\n", " ")  # commands continued over lines
        for line in text.splitlines():
            if "aa run " in line and "--set" in line and "--dry-run" not in line:
                assert re.search(r"(^|[\s\[`])(-o|--output) ", line), f"{path.name}: {line.strip()}"
