"""Replanning windows of a plan (aa_framework/improve.py) with the real Fast Downward, on the
household domain: what the rest of a plan needs, a detour taken out, the plugin's option."""

from __future__ import annotations

import pytest

from aa_framework import PlanStep, planning
from aa_framework.improve import improve, needs, states
from aa_framework.pddl import read_problem
from aa_framework.registry import registry
from aa_framework.simulation import StepError, World


@pytest.fixture(scope="module")
def household():
    return registry().build("domain", "household")


def _problem(household, tasks):
    scene = household.scene("default")
    return household.problem(scene, scene.state(), household.goal_of(tasks))


def _detour(world, facts, plan):
    """The plan with a walk to a neighbouring room and back put in front of it."""
    here = next(a for a in facts if a.startswith("(agent-at "))[1:-1].split()[1]
    for a in sorted(facts):
        parts = a[1:-1].split()
        if parts[0] == "path" and parts[1] == here:
            there = parts[2]
            trip = [PlanStep(action="go", args=[here, there]), PlanStep(action="go", args=[there, here])]
            try:
                states(world, facts, trip)
            except StepError:
                continue
            return trip + list(plan)
    raise AssertionError(f"no way out of {here} and back")


def test_what_the_rest_of_a_plan_needs_is_enough_to_run_it(household):
    problem = _problem(household, ["get_vegetable", "clean_vegetable", "cut_vegetable"])
    result = registry().build("planner", "fast-downward", {}).solve(problem, 30)
    p = read_problem(problem.problem)
    world = World(problem.domain, objects=p.objects, numeric=p.numeric)
    facts, reads = states(world, frozenset(p.init), result.steps)
    need = needs(world, p.goal_expr, facts, reads)
    assert len(need) == len(result.steps) + 1
    # at the end: the goal's atoms; before the first step: at least its precondition's
    assert {a for a in need[-1]} >= set(p.goal)
    assert any(a.startswith("(agent-at ") for a in need[0])
    for j in (0, len(result.steps) // 2):
        # change every atom the suffix does not need: it still runs and ends in the goal
        others = {a for a in facts[j] if a not in need[j]}
        assert others, "a state with nothing to change proves nothing"
        changed = frozenset(facts[j] - others)
        end = states(world, changed, result.steps[j:])[0][-1]
        assert world.holds(p.goal_expr, end, {})
        # and taking away a needed atom breaks it
        needed_true = sorted(a for a in need[j] if a in facts[j])
        broken = frozenset(facts[j] - {needed_true[0]})
        with pytest.raises((StepError, AssertionError)):
            end = states(world, broken, result.steps[j:])[0][-1]
            assert world.holds(p.goal_expr, end, {})


def test_a_detour_is_replanned_away(household):
    problem = _problem(household, ["get_vegetable", "clean_vegetable", "cut_vegetable"])
    fd = registry().build("planner", "fast-downward", {})
    result = fd.solve(problem, 30)
    p = read_problem(problem.problem)
    world = World(problem.domain, objects=p.objects, numeric=p.numeric)
    longer = _detour(world, frozenset(p.init), result.steps)
    dear = planning.validate(problem, longer)
    assert dear.valid and dear.cost > result.cost
    steps, report = improve(problem, longer, fd.solve, 60, window=8)
    check = planning.validate(problem, steps)
    assert check.valid, check.message
    assert report.before == dear.cost
    assert report.after == check.cost <= result.cost
    assert report.improved >= 1 and report.windows >= report.improved


def test_the_plugin_option_improves_and_says_so(household):
    # lama-first plans with unit costs and walks across the house to save an action (645 s
    # here); the option replans windows of its plan with the default cost-aware strategy
    problem = _problem(household, ["get_vegetable", "clean_vegetable", "cut_vegetable", "cook_vegetable"])
    plain = registry().build("planner", "fast-downward", {"config": "lama-first"}).solve(problem, 30)
    fd = registry().build("planner", "fast-downward", {"config": "lama-first", "improve": 30, "improve_window": 10})
    better = fd.solve(problem, 30)
    check = planning.validate(problem, [PlanStep(action=s.action, args=s.args) for s in better.steps])
    assert check.valid, check.message
    assert better.cost == pytest.approx(check.cost)
    assert better.cost < plain.cost
    assert f"improved by replanning windows: {plain.cost:g} -> {better.cost:g}" in better.message
    report = fd.last_improvement
    assert report.before == plain.cost and report.after == better.cost and report.improved >= 1
