"""The virtualhome executor: household plans run in VirtualHome's evolving-graph simulator."""

from __future__ import annotations

import subprocess
import sys

import pytest

pytest.importorskip("virtualhome_eval", reason="the virtualhome extra is not installed")

from aa_framework import Environment, PlanStep  # noqa: E402
from aa_framework.config import validate_config  # noqa: E402
from aa_framework.episode import run_episode  # noqa: E402
from aa_framework.registry import registry  # noqa: E402
from aa_framework.setup import build  # noqa: E402


def steps(*texts):
    return [PlanStep(action=t.strip("()").split()[0], args=t.strip("()").split()[1:]) for t in texts]


@pytest.fixture(scope="module")
def household():
    return registry().build("domain", "household", {})


def env_for(domain):
    return Environment(domain_pddl=domain.pddl(), scene=domain.scene(), domain_folder=domain.folder, seed=1)


def graph_facts(session):
    """(class, relation, class) triples and (class, state) pairs of the session's graph."""
    g = session.state.to_dict()
    names = {n["id"]: n["class_name"] for n in g["nodes"]}
    edges = {(names[e["from_id"]], e["relation_type"], names[e["to_id"]]) for e in g["edges"]}
    states = {(n["class_name"], s) for n in g["nodes"] for s in n["states"]}
    return edges, states


def test_a_planned_task_runs_in_virtualhome_and_the_graph_shows_it(household):
    setup = build(validate_config({"domain": "household", "executor": {"plugin": "virtualhome"},
                                   "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 30}}))
    scene = setup.scene
    goals = setup.domain.goal_of(["get_vegetable", "clean_vegetable"])
    plan = setup.planner.solve(setup.domain.problem(scene, scene.state(), goals), 30)
    assert plan.solved
    vh = setup.executor
    res = vh.execute(plan.steps, scene.state(), env_for(setup.domain))
    assert res.status == "completed", res.error
    assert res.state.holds(goals)
    assert res.elapsed == pytest.approx(plan.cost)
    # the program VirtualHome ran, line by line
    program = res.details["program"]
    assert any(line.startswith("[Grab] <carrot>") for line in program)
    assert any(line.startswith("[Rinse] <carrot>") for line in program)
    assert any(line.startswith("[Open] <freezer>") for line in program)  # the fridge was closed
    # the final graph: the carrot on the kitchen counter, clean, the agent in the kitchen
    edges, states = graph_facts(vh._session)
    assert ("carrot", "ON", "kitchen_counter") in edges
    assert ("carrot", "CLEAN") in states
    assert ("character", "INSIDE", "dining_room") in edges
    assert ("freezer", "OPEN") in states
    checked = res.details["checked"]
    assert checked["(placed carrot counter)"] and checked["(rinsed carrot)"] and checked["(at carrot counter)"]
    assert all(checked.values())
    # what the scene lacked was added, and the notes say so
    assert any(n == "added carrot as carrot (%d)" % vh._session.ids["carrot"] for n in res.notes)
    assert any(n.startswith("added room garden as garden") for n in res.notes)
    assert not any("fridge" in n for n in res.notes)  # the scene has a freezer: it was reused


def test_virtualhome_refusal_is_an_execution_failure(household):
    vh = registry().build("executor", "virtualhome", {})
    # legal in PDDL (two hands, both full), but VirtualHome needs a free hand to open the fridge
    plan = steps("(go bedroom kitchen)", "(pick-up knife counter left kitchen)",
                 "(pick-up towel counter right kitchen)", "(put-down knife fridge left kitchen)")
    res = vh.execute(plan, household.scene().state(), env_for(household))
    assert res.status == "failed" and res.failed_step == 3
    assert "VirtualHome refused [Open] <freezer>" in res.error and "free hand" in res.error
    assert res.state.holds(["(holding left knife)", "(holding right towel)"])  # the first steps happened
    assert res.trace[-1].ok is False


def test_unmapped_action_is_a_fault(household, tmp_path):
    mapping = (household.folder / "virtualhome.yaml").read_text().replace("  go: [\"[Walk] <{to}>\"]\n", "")
    (tmp_path / "vh.yaml").write_text(mapping)
    vh = registry().build("executor", "virtualhome", {"mapping": str(tmp_path / "vh.yaml")})
    res = vh.execute(steps("(go bedroom kitchen)"), household.scene().state(), env_for(household))
    assert res.status == "failed" and res.details["fault"] == "unknown-action"
    assert "has no VirtualHome script" in res.error


def test_episode_through_virtualhome_checks_the_goals_on_the_graph():
    setup = build(validate_config({
        "domain": "household", "executor": {"plugin": "virtualhome"},
        "anticipator": {"plugin": "oracle", "horizon": 2, "fallback": None},
        "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 30},
    }))
    record = run_episode(setup, ["get_vegetable", "clean_vegetable", "set_up_laptop"], [], anticipate=True, seed=1)
    assert record["status"] == "ok", record["tasks"]
    assert record["graph_check"] == {"get_vegetable": True, "clean_vegetable": True, "set_up_laptop": True}


def test_missing_extra_names_the_install_command():
    code = (
        "import sys; sys.modules['virtualhome_eval'] = None\n"
        "from aa_framework.registry import registry\n"
        "from aa_framework import BadInput\n"
        "try:\n    registry().build('executor', 'virtualhome', {})\n"
        "except BadInput as e:\n    print(e)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "pip install 'aa-framework[virtualhome]'" in out.stdout, out.stderr
