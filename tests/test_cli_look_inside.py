"""Looking inside, through the real CLI: `aa show` on a real results folder, `aa tasks`,
`aa plugins show`, the plain about column of `aa plugins`, `aa schema` with every plugin's
options, `--debug` anywhere, and shell completion."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from conftest import ROOT, SMALL_DAY, run_aa

DAY = SMALL_DAY


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("show")
    (root / "day.yaml").write_text(DAY + "experiment: {repetitions: 2}\n")
    out = run_aa("run", str(root / "day.yaml"))
    assert out.returncode == 0, out.stderr
    return root / "out"


def record(folder: Path, number: int) -> dict:
    return json.loads((folder / "results.jsonl").read_text().splitlines()[number - 1])


@pytest.mark.slow
def test_show_tells_one_trial_from_results_jsonl(folder):
    out = run_aa("show", str(folder), "--trial", "2")
    assert out.returncode == 0, out.stderr
    rec = record(folder, 2)
    a, m = rec["anticipating"], rec["myopic"]
    text = out.stdout
    assert text.startswith(f"trial 2 of 2: episodes, cell (all), repetition 1, seed {rec['seed']} (key {rec['key']})")
    assert f"routine (3 tasks): {', '.join(rec['routine'])}" in text
    assert (f"anticipating, k=2: {a['status']}, {a['tasks_done']}/{a['tasks_total']} tasks, execution time "
            f"{a['execution_time']:.0f} s, plan length {a['plan_length']}") in text
    # every plan made, with its tasks, status and cost, under the task it was made for
    for i, p in enumerate(a["plans"] + m["plans"]):
        assert f": {p['status']}, cost {p['cost']:.0f}, {p['length']} step(s)" in text
    first = a["plans"][0]
    assert f"plan 1: {' + '.join(first['tasks'])}: {first['status']}, cost {first['cost']:.0f}" in text
    # a guarded plan: which candidate ran, each one's gain, the tasks one by one, the joint search
    g = first["guard"]
    line = next(x for x in text.splitlines() if x.strip().startswith("guard: "))
    assert line.strip().startswith(f"guard: {g['winner']} ran (gains over the current task alone: ")
    assert all(f"{name} {gain:.0f}" in line for name, gain in g["gain"].items()) and len(g["gain"]) >= 2
    assert f"the tasks one by one {g['sequential']['cost']:.0f} s" in line
    assert f"joint search {g['joint']['status']}" in line
    # the anticipations, with what really came next
    antic = a["anticipations"][0]
    assert f"(true next: {', '.join(antic['true_next'])})" in text
    picture = folder / "timeline-2.png"
    assert f"timeline: {picture}" in text and picture.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "(2 trials in" in text


@pytest.mark.slow
def test_show_lists_trials_and_prints_a_record_as_json(folder):
    listing = run_aa("show", str(folder), "--list")
    assert listing.returncode == 0, listing.stderr
    rows = [line.split() for line in listing.stdout.splitlines()[2:]]
    assert [r[0] for r in rows] == ["1", "2"]
    assert rows[0][-2:] == [f"{record(folder, 1)['anticipating']['execution_time']:.0f}",
                            f"{record(folder, 1)['myopic']['execution_time']:.0f}"]
    out = run_aa("show", str(folder), "--trial", "1", "--json")
    assert json.loads(out.stdout) == record(folder, 1)
    steps = run_aa("show", str(folder), "--steps", "--no-picture")
    for s in record(folder, 1)["myopic"]["trace"]:
        assert s["action"] in steps.stdout
    bad = run_aa("show", str(folder), "--trial", "3")
    assert bad.returncode == 2 and "has trials 1 to 2" in bad.stderr


@pytest.mark.slow
def test_the_run_draws_the_timeline_and_report_redraws_it(folder):
    picture = folder / "timeline.png"
    assert picture.is_file()
    picture.unlink()
    out = run_aa("report", str(folder))
    assert out.returncode == 0 and str(picture) in out.stdout.splitlines()
    assert "![timeline.png](timeline.png)" in (folder / "summary.md").read_text()


def test_show_needs_a_results_folder(tmp_path):
    out = run_aa("show", str(tmp_path))
    assert out.returncode == 2 and out.stderr.strip() == f"error: no results.jsonl in {tmp_path}"


def test_timeline_rooms_come_from_replaying_the_trace():
    """The agent's room during each step, found by replaying the episode on the domain."""
    from aa_framework import timeline
    from aa_framework.registry import registry

    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    start = next(f for f in scene.state().facts if f.startswith("(agent-at "))[1:-1].split()[1]
    trace = [{"action": f"(go {start} kitchen)", "start": 0, "duration": 60, "ok": True},
             {"action": "(pick-up towel counter left kitchen)", "start": 60, "duration": 5, "ok": True}]
    assert timeline.places(domain.pddl(), scene, trace) == [None, "kitchen"]
    # a trace that is not of this scene cannot be replayed: no rooms (the picture colours by task)
    elsewhere = "garden" if start != "garden" else "pantry"
    assert timeline.places(domain.pddl(), scene, [{"action": f"(go {elsewhere} kitchen)", "start": 0, "duration": 1}]) is None


def test_tasks_lists_ids_names_activities_and_scenes():
    from aa_framework.registry import registry

    domain = registry().build("domain", "household")
    lib = domain.tasks()
    out = run_aa("tasks")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == (f"household: {len(lib)} tasks, {len(lib.activities)} activities; scenes: "
                        f"{', '.join(domain.scenes())}")
    ids = [line.split()[0] for line in lines[4:]]
    assert sorted(ids) == sorted(lib.ids())
    cut = next(line for line in lines if line.startswith("cut_vegetable "))
    t = lib.get("cut_vegetable")
    assert t.name in cut and f"{t.activity} ({t.position + 1}/{len(lib.activities[t.activity])})" in cut
    data = json.loads(run_aa("tasks", "household", "--json").stdout)
    assert data["scenes"] == domain.scenes() and len(data["tasks"]) == len(lib)
    bad = run_aa("tasks", "housheold")
    assert bad.returncode == 2 and "did you mean 'household'?" in bad.stderr


def test_plugins_show_prints_options_with_types_defaults_and_descriptions():
    from aa_framework.registry import registry

    out = run_aa("plugins", "show", "fast-downward")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0].startswith("planner fast-downward (aa-framework ")
    model = registry().get("planner", "fast-downward").options_model
    for name, f in model.model_fields.items():
        assert any(line.startswith(f"  {name}: ") for line in lines), name
        if f.description:
            assert f.description.split()[0] in out.stdout
    assert "  fallback_after: float = 0.5" in lines
    assert "  time_limit: float = 30.0" in lines  # a key of the section the core reads
    oracle = run_aa("plugins", "show", "oracle").stdout
    assert "anticipator oracle takes no options of its own." in oracle and "  horizon: int = 3" in oracle
    data = json.loads(run_aa("plugins", "show", "llm", "--json").stdout)
    assert {o["name"] for o in data["options"]} == set(registry().get("anticipator", "llm").options_model.model_fields)
    assert next(o for o in data["options"] if o["name"] == "constrain")["type"] == "auto | none | order"
    bad = run_aa("plugins", "show", "orcale")
    assert bad.returncode == 2 and "did you mean 'oracle'?" in bad.stderr


def test_plugins_about_column_is_plain_text():
    out = run_aa("plugins")
    assert out.returncode == 0, out.stderr
    assert ":class:" not in out.stdout and "``" not in out.stdout
    assert "The household domain (a FolderDomain over the packaged data)." in " ".join(out.stdout.split())
    assert json.loads(run_aa("plugins", "--json").stdout)  # the listing's JSON form still works


def test_schema_closes_each_plugin_section_to_its_options():
    import jsonschema  # the test extra
    out = run_aa("schema")
    assert out.returncode == 0, out.stderr
    schema = json.loads(out.stdout)
    validator = jsonschema.Draft202012Validator(schema)
    for path in [ROOT / "configs" / "default.yaml", *sorted((ROOT / "configs" / "paper").glob("*.yaml"))]:
        errors = list(validator.iter_errors(yaml.safe_load(path.read_text())))
        assert not errors, (path.name, [e.message for e in errors])
    config = yaml.safe_load((ROOT / "configs" / "default.yaml").read_text())
    config["anticipator"]["modle"] = "local/smollm2"
    assert list(validator.iter_errors(config))
    config["anticipator"] = {"plugin": "oracle", "horizon": 2}
    assert not list(validator.iter_errors(config))
    config["anticipator"]["examples"] = True  # an llm option, not the oracle's
    assert list(validator.iter_errors(config))
    branches = schema["$defs"]["PlannerSection"]["anyOf"]
    fd = next(b for b in branches if b.get("title") == "planner fast-downward")
    assert {"config", "search", "time_limit", "fallback_after"} <= set(fd["properties"])


def test_debug_is_accepted_anywhere_on_the_line(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text(DAY)
    assert run_aa("validate", str(path), "--debug").returncode == 0
    bad = run_aa("validate", str(path), "--set", "seed=many", "--debug")
    assert bad.returncode == 2 and "Traceback" in bad.stderr and "error: " in bad.stderr
    plain = run_aa("validate", str(path), "--set", "seed=many")
    assert plain.returncode == 2 and "Traceback" not in plain.stderr


def test_shell_completion_completes_commands_and_plugin_names():
    env = {**os.environ, "_AA_COMPLETE": "bash_complete", "COMP_WORDS": "aa plugins show fast", "COMP_CWORD": "3"}
    out = subprocess.run([sys.executable, "-m", "aa_framework"], env=env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    assert "plain,fast-downward" in out.stdout.splitlines()
    env.update(COMP_WORDS="aa sh", COMP_CWORD="1")
    out = subprocess.run([sys.executable, "-m", "aa_framework"], env=env, capture_output=True, text=True)
    assert "plain,show" in out.stdout.splitlines()
    source = subprocess.run([sys.executable, "-m", "aa_framework"], env={**os.environ, "_AA_COMPLETE": "bash_source"},
                            capture_output=True, text=True)
    assert "_aa_completion" in source.stdout
