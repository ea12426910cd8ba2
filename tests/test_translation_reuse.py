"""The fast-downward plugin's ``reuse``: one translation for an episode's calls
(plugins/fast_downward_sas.py), with real FD translations and searches."""

from __future__ import annotations

from pathlib import Path

import pytest

from aa_framework import PlanStatus, PlanningProblem, State
from aa_framework.registry import registry
from aa_framework.simulation import World, replay

PDDL = Path(__file__).parent / "pddl"


@pytest.fixture
def kept():
    from aa_plugins.fast_downward_sas import KEPT

    KEPT.clear()
    KEPT.hits = KEPT.misses = 0
    yield KEPT
    KEPT.clear()


def fd(**options):
    return registry().build("planner", "fast-downward", options)


def test_an_episodes_calls_reuse_one_translation_and_plan_as_fresh_translations_do(kept):
    """Six household tasks one after another, each from the state the last plan leaves: with
    reuse, FD's translator runs twice (the first call as FD's driver would, the second kept)
    and the other four are written into the kept task; the plans cost what FD's own
    translations give."""
    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    world = World(domain.pddl(), scene)
    tasks = domain.routine(activities=3, seed=1)[:6]

    def day(planner):
        facts, costs, logs = scene.state().facts, [], []
        for task in tasks:
            result = planner.solve(domain.problem(scene, State(facts=facts), domain.goal_of([task])), 20)
            assert result.solved, result.message
            costs.append(result.cost)
            logs.append(planner.last_run.log)
            facts = replay(world, facts, result.steps).facts
        return costs, logs

    fresh, _ = day(fd(config="lama-first", reuse=False))
    assert kept.hits == kept.misses == 0
    reused, logs = day(fd(config="lama-first"))
    assert reused == fresh
    assert (kept.hits, kept.misses) == (4, 1)
    assert ["kept translation" in log for log in logs] == [False, False, True, True, True, True]


def kitchen(init_extra: str = "", goal: str = "(clean cup)", at: str = "(at cup living)") -> PlanningProblem:
    text = (PDDL / "kitchen-easy.pddl").read_text()
    start, end = text.index("(:goal"), text.index("(:metric")
    text = text[:start] + f"(:goal (and {goal}))\n  " + text[end:]
    text = text.replace("(at cup living)", at).replace("(hand-free)", "(hand-free) " + init_extra)
    return PlanningProblem(domain=(PDDL / "kitchen-domain.pddl").read_text(), problem=text)


def test_a_state_that_the_kept_translation_did_not_reach_is_translated_afresh(kept):
    """A sink in the bedroom: a static atom the kept task took as false. Written into that
    task, the agent would not know the sink; the check refuses it, FD translates the
    problem again, and the plan washes the cup in the bedroom."""
    planner = fd(config="seq-opt-lmcut")
    base = planner.solve(kitchen(at="(at cup bedroom)"), 20)
    planner.solve(kitchen(at="(at cup bedroom)"), 20)  # the key's second translation is kept
    assert base.status == PlanStatus.SOLVED_OPTIMALLY and kept.misses == 1
    sink = planner.solve(kitchen("(has-sink bedroom)", at="(at cup bedroom)"), 20)
    assert kept.misses == 2 and "kept translation" not in planner.last_run.log
    assert sink.status == PlanStatus.SOLVED_OPTIMALLY and sink.cost < base.cost
    assert "(wash cup bedroom)" in [str(s) for s in sink.steps]
    again = planner.solve(kitchen("(has-sink bedroom)", at="(at cup living)"), 20)  # served by the new one
    assert kept.hits == 1 and "kept translation" in planner.last_run.log
    assert again.status == PlanStatus.SOLVED_OPTIMALLY


ONEWAY = """(define (domain oneway) (:requirements :strips :typing)
  (:types thing)
  (:predicates (whole ?x - thing) (burnt ?x - thing) (handled ?x - thing))
  (:action burn :parameters (?x - thing) :precondition (whole ?x) :effect (and (not (whole ?x)) (burnt ?x)))
  (:action handle :parameters (?x - thing) :precondition (whole ?x) :effect (handled ?x)))
"""


def oneway(init: str, goal: str) -> PlanningProblem:
    return PlanningProblem(domain=ONEWAY, problem=f"(define (problem p) (:domain oneway) (:objects a - thing)"
                                                  f" (:init {init}) (:goal (and {goal})))")


def test_a_kept_task_that_the_search_finds_unsolvable_is_translated_again_for_the_verdict(kept):
    """Burnt, the thing can no longer be handled. Written into the task kept from the whole
    thing, the search finds no plan; the call translates again, and the verdict is FD's
    own (its translator finds the goal unreachable)."""
    planner = fd(config="lama-first")
    assert planner.solve(oneway("(whole a)", "(burnt a)"), 10).solved
    assert planner.solve(oneway("(whole a)", "(handled a)"), 10).solved  # kept
    result = planner.solve(oneway("(burnt a)", "(handled a)"), 10)
    assert kept.hits == 1
    assert result.status == PlanStatus.UNSOLVABLE, result.message
    assert "no plan on the kept translation" in planner.last_run.log
    assert "No relaxed solution" in planner.last_run.log  # FD's translator ran again, and saw it
    assert fd(config="lama-first", reuse=False).solve(oneway("(burnt a)", "(handled a)"), 10).status == PlanStatus.UNSOLVABLE


def test_goals_that_a_kept_task_cannot_say_are_translated_afresh(kept):
    """Two places for one cup at once (one variable, two values: FD's translator says the goal
    violates a mutex) and a negative goal: not written into the kept task."""
    planner = fd(config="lama-first")
    planner.solve(kitchen(), 10)
    planner.solve(kitchen(), 10)
    both = planner.solve(kitchen(goal="(at cup kitchen) (at cup bedroom)"), 10)
    assert both.status == PlanStatus.UNSOLVABLE and "kept translation" not in planner.last_run.log
    negative = planner.solve(kitchen(goal="(not (at cup living))"), 10)
    assert negative.solved and "kept translation" not in planner.last_run.log
    assert kept.hits == 0
