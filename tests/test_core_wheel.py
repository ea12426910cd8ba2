"""The built wheel carries everything a run needs (domain data, prompt templates) and
works outside the checkout."""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import yaml

from conftest import ROOT, make_venv, run_aa

pytestmark = pytest.mark.slow  # builds a wheel and installs it


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    build = subprocess.run(
        [sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(out), str(ROOT)],
        capture_output=True, text=True,
    )
    assert build.returncode == 0, build.stderr
    (path,) = out.glob("aa_framework-*.whl")
    return path


def test_wheel_ships_the_data(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for needed in (
        "aa_domains/household/domain.pddl",
        "aa_domains/household/tasks.yaml",
        "aa_domains/household/scenes/default.yaml",
        "aa_plugins/prompts/user.txt",
        "aa_plugins/prompts/score.txt",
        "aa_plugins/llm/__init__.py",
        "aa_plugins/llm/scoring.py",
        "aa_plugins/llm/local.py",
        "aa_plugins/household.py",
        "aa_framework/cli/__init__.py",
    ):
        assert needed in names, needed
    entry_points = next(n for n in names if n.endswith("entry_points.txt"))
    text = zipfile.ZipFile(wheel).read(entry_points).decode()
    assert "[aa_framework]" in text and "household = aa_plugins.household" in text
    assert "llm = aa_plugins.llm" in text


def test_installed_wheel_runs_outside_the_checkout(wheel, tmp_path):
    python = make_venv(tmp_path / "venv")
    install = subprocess.run(
        [str(python), "-m", "pip", "install", "--no-deps", "--no-index", "-q", str(wheel)],
        capture_output=True, text=True,
    )
    assert install.returncode == 0, install.stderr
    where = subprocess.run(
        [str(python), "-c", "import aa_domains.household, aa_framework, aa_plugins.llm.scoring; "
         "print(aa_domains.household.__file__); print(aa_framework.__file__); print(aa_plugins.llm.scoring.__file__)"],
        capture_output=True, text=True, cwd=tmp_path,
    )
    assert str(ROOT) not in where.stdout and str(tmp_path / "venv") in where.stdout, where.stdout
    config = tmp_path / "day.yaml"
    config.write_text(yaml.safe_dump({
        "domain": "household",
        "routine": {"generator": "paper", "activities": 1, "seed": 2},
        "history": {"days": 1},
        "anticipator": {"plugin": "oracle", "horizon": 2},
        "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 30},
        "executor": {"plugin": "simulator"},
        "output": "out",
    }))
    out = run_aa("run", str(config), python=str(python), cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    (record,) = [json.loads(l) for l in (tmp_path / "out" / "results.jsonl").read_text().splitlines()]
    assert record["anticipating"]["status"] == "ok"
    assert record["plugins"]["domain"]["distribution"] == "aa-framework"
