"""The simulator executor and the PDDL interpreter under it, on tests/episode_world."""

from __future__ import annotations

from pathlib import Path

import pytest

from aa_framework import BadInput, Environment, FolderDomain, PlanStep, Scene, State
from aa_framework.registry import registry
from aa_framework.simulation import StepError, World

WORLD = Path(__file__).parent / "episode_world"


def steps(*texts: str) -> list[PlanStep]:
    out = []
    for t in texts:
        name, *args = t.strip("()").split()
        out.append(PlanStep(action=name, args=args))
    return out


@pytest.fixture(scope="module")
def domain():
    return FolderDomain(WORLD)


@pytest.fixture
def env(domain):
    return Environment(domain_pddl=domain.pddl(), scene=domain.scene(), seed=3)


def simulator(**options):
    return registry().build("executor", "simulator", options)


FETCH_APPLE = steps(
    "(move bedroom pantry)", "(pickup apple pantry)", "(move pantry kitchen)", "(drop apple kitchen)",
    "(wash_all kitchen)", "(cut apple kitchen)",
)


def test_plan_runs_and_durations_come_from_the_domain(domain, env):
    res = simulator().execute(FETCH_APPLE, domain.scene().state(), env)
    assert res.status == "completed"
    durations = [t.duration for t in res.trace]
    # travel times are the scene's static numbers, the rest the actions' constants
    assert durations == [140, 5, 80, 5, 20, 10]
    assert res.elapsed == sum(durations)
    assert [t.start for t in res.trace] == [0, 140, 145, 225, 230, 250]
    assert res.state.holds(["(obj_at apple kitchen)", "(clean apple)", "(cut apple)", "(agent_at kitchen)"])
    assert not res.state.holds("(obj_at apple pantry)")
    # wash_all's forall/when cleaned only what was in the kitchen
    assert not res.state.holds("(clean carrot)")


def test_start_time_offsets_the_trace(domain, env):
    env.start = 1000.0
    res = simulator().execute(FETCH_APPLE[:1], domain.scene().state(), env)
    assert res.trace[0].start == 1000.0 and res.elapsed == 140


def test_failing_precondition_stops_with_the_reason(domain, env):
    plan = steps("(move bedroom kitchen)", "(pickup apple kitchen)", "(drop apple kitchen)")
    res = simulator().execute(plan, domain.scene().state(), env)
    assert res.status == "failed" and res.failed_step == 1
    assert "(obj_at apple kitchen) is false" in res.error
    assert "\n" not in res.error
    assert len(res.trace) == 2 and res.trace[1].ok is False and res.trace[1].duration == 0
    assert res.state.holds("(agent_at kitchen)")  # the first step happened
    assert res.elapsed == 60


def test_negative_precondition_and_equality(domain, env):
    start = domain.scene().state()
    res = simulator().execute(steps("(move bedroom bedroom)"), start, env)
    assert res.status == "failed" and "(= bedroom bedroom)" in res.error
    cut_twice = FETCH_APPLE + steps("(cut apple kitchen)")
    res = simulator().execute(cut_twice, start, env)
    assert res.status == "failed" and res.failed_step == 6 and "(cut apple) is true" in res.error


def test_unknown_action_and_bad_arguments_are_faults(domain, env):
    start = domain.scene().state()
    res = simulator().execute(steps("(teleport bedroom garden)"), start, env)
    assert res.status == "failed" and res.details["fault"] == "unknown-action"
    assert "unknown action 'teleport'" in res.error
    res = simulator().execute(steps("(pickup kitchen pantry)"), start, env)
    assert res.details["fault"] == "bad-arguments" and "'kitchen' is a room" in res.error
    res = simulator().execute(steps("(move bedroom)"), start, env)
    assert res.details["fault"] == "bad-arguments"


def test_stop_interrupts_at_a_consistent_state(domain, env):
    seen = []
    env.on_step = lambda i, t: seen.append((i, str(t.step)))
    env.stop = lambda i, t: i == 2
    res = simulator().execute(FETCH_APPLE, domain.scene().state(), env)
    assert res.status == "interrupted"
    assert len(res.trace) == 3 and seen == [(0, "(move bedroom pantry)"), (1, "(pickup apple pantry)"), (2, "(move pantry kitchen)")]
    assert res.state.holds(["(holding apple)", "(agent_at kitchen)"])
    assert res.elapsed == 225


def test_failure_injection_is_seeded(domain, env):
    start = domain.scene().state()
    runs = {}
    for seed in range(12):
        env.seed = seed
        a = simulator(failure_probability=0.3).execute(FETCH_APPLE, start, env)
        b = simulator(failure_probability=0.3).execute(FETCH_APPLE, start, env)
        assert (a.status, a.failed_step, a.elapsed) == (b.status, b.failed_step, b.elapsed)
        runs[seed] = a
    failed = [r for r in runs.values() if r.status == "failed"]
    assert failed and len(failed) < len(runs)  # some fail, some do not: p = 0.3 over 6 steps
    for r in failed:
        bad = r.trace[r.failed_step]
        assert "injected" in r.error and not bad.ok
        assert bad.duration > 0  # the attempt took its time, counted in elapsed
        assert r.elapsed == sum(t.duration for t in r.trace)
    # the episode's setting reaches the executor through env.options
    env.options = {"failure_probability": 1.0}
    res = simulator().execute(FETCH_APPLE, start, env)
    assert res.status == "failed" and res.failed_step == 0


def test_misplace_moves_an_object_the_step_uses(domain, env):
    start = domain.scene().state()
    env.seed = 0
    res = simulator(misplace=1.0, misplace_predicates=["obj_at"]).execute(FETCH_APPLE, start, env)
    # the apple is not where the state says when the agent reaches for it
    assert res.status == "failed" and res.failed_step == 1
    assert any("apple was misplaced" in n for n in res.notes)
    assert not res.state.holds("(obj_at apple pantry)")
    assert sum(1 for f in res.state.facts if f.startswith("(obj_at apple ")) == 1


def test_options_are_validated():
    with pytest.raises(BadInput, match="unknown option 'failure_rate'"):
        simulator(failure_rate=0.1)
    with pytest.raises(BadInput, match="failure_probability"):
        simulator(failure_probability=2)


ARITH = """(define (domain arith) (:requirements :typing :action-costs :conditional-effects)
  (:types box) (:predicates (open ?b - box) (full ?b - box) (seen))
  (:functions (weight ?b - box) (total-cost))
  (:action lift :parameters (?b - box)
     :precondition (or (open ?b) (exists (?c - box) (full ?c)))
     :effect (and (seen) (forall (?c - box) (when (and (full ?c) (not (open ?c))) (open ?c)))
                  (increase (total-cost) (+ 1 (* 2 (weight ?b)))))))"""


def test_interpreter_handles_or_exists_arithmetic_costs():
    scene = Scene(name="s", objects={"a": "box", "b": "box"}, init=["(full b)"], numeric={"(weight a)": 4})
    world = World(ARITH, scene)
    step = PlanStep(action="lift", args=["a"])
    facts = world.apply(scene.state().facts, step)
    assert world.cost(step) == 9
    assert facts == {"(full b)", "(open b)", "(seen)"}
    with pytest.raises(StepError, match="numeric fluent \\(weight b\\) is not defined"):
        world.cost(PlanStep(action="lift", args=["b"]))
    with pytest.raises(StepError, match="does not hold"):
        world.apply(frozenset(), step)


def test_unsupported_numeric_effects_are_bad_input():
    text = ARITH.replace("(increase (total-cost)", "(increase (weight ?b)")
    with pytest.raises(BadInput, match="numeric effect .* not supported"):
        World(text, Scene(name="s", objects={}, init=[]))


def test_first_achieving(domain):
    world = World(domain.pddl(), domain.scene())
    start = domain.scene().state().facts
    assert world.first_achieving(start, FETCH_APPLE, ["(obj_at apple kitchen)"]) == 4
    assert world.first_achieving(start, FETCH_APPLE, ["(agent_at bedroom)"]) == 0
    assert world.first_achieving(start, FETCH_APPLE, ["(watered garden)"]) is None


def test_state_type_is_kept(domain, env):
    res = simulator().execute([], domain.scene().state(), env)
    assert res.status == "completed" and isinstance(res.state, State) and res.elapsed == 0
    assert res.state.facts == domain.scene().state().facts
