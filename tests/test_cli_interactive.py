"""`aa run --interactive`: a person types an interruption between steps."""

from __future__ import annotations

import json

import pytest
import yaml

from conftest import run_aa


@pytest.mark.slow
def test_a_typed_line_interrupts_after_that_step(tmp_path):
    config = tmp_path / "day.yaml"
    config.write_text(yaml.safe_dump({
        "domain": "household",
        "routine": ["get_vegetable", "clean_vegetable", "cut_vegetable"],
        "history": {"days": 1},
        "anticipator": {"plugin": "markov", "horizon": 2},
        "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 20},
        "output": "out",
    }))
    prompt = "There is an urgent meeting now. Do not prepare breakfast"
    out = run_aa("run", str(config), "--interactive", input=f"\n\n{prompt}\n")
    assert out.returncode == 0, out.stderr
    # each executed step was shown before the question
    shown = [l for l in out.stderr.splitlines() if l.startswith("[anticipating task")]
    assert len(shown) >= 3
    (record,) = [json.loads(l) for l in (tmp_path / "out" / "results.jsonl").read_text().splitlines()]
    episode = record["anticipating"]
    (interruption,) = episode["interruptions"]
    assert interruption["prompt"] == prompt
    assert interruption["after_step"] == 3  # typed after the third step
    assert shown[2].endswith(episode["trace"][2]["action"])
    assert interruption["time"] == episode["trace"][2]["start"] + episode["trace"][2]["duration"]
    assert "revised" in interruption
