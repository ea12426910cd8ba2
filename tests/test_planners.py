"""The planner plugins on real engines: Fast Downward (every configuration), ENHSP and LPG, on the
household domain and on small odd-but-legal PDDL (tests/pddl). Every plan is replayed
independently here, every failure status comes from a real case."""

from __future__ import annotations

from pathlib import Path

import pytest

from aa_framework import BadInput, PlanStatus, PlanStep, PluginError, SoftGoal
from aa_framework import planning
from aa_framework.registry import registry
from conftest import group_alive

PDDL = Path(__file__).parent / "pddl"
FD_CONFIGS = ["seq-sat-fd-autotune-1", "seq-sat-fd-autotune-2", "seq-sat-lama-2011", "lama-first", "lama-cost-first", "seq-opt-lmcut"]
ODD = {  # name -> (domain, problem): legal PDDL with features unified-planning's reader or planners trip on
    "kitchen": ("kitchen-domain", "kitchen-easy"),  # action costs from static travel times
    "same-name": ("samename-domain", "samename-problem"),  # action and predicate share a name
    "disjunctive": ("disjunctive-domain", "disjunctive-problem"),  # or / exists preconditions
    "constants": ("constants-domain", "constants-problem"),  # domain constants, no typing, unit cost
}


def pair(domain: str, problem: str, soft=None):
    return planning.load_problem(PDDL / f"{domain}.pddl", PDDL / f"{problem}.pddl", soft)


def planner(name: str, **options):
    return registry().build("planner", name, options)


def assert_valid(problem, result):
    """Replay the plan on our own and compare with what the result says."""
    assert result.solved, result.message
    check = planning.validate(problem, [PlanStep(action=s.action, args=s.args) for s in result.steps])
    assert check.valid, check.message
    assert result.cost == pytest.approx(check.cost)
    assert [s.cost for s in result.steps] == pytest.approx(check.step_costs)


# --------------------------------------------------------------------------- household


@pytest.fixture(scope="module")
def household():
    return registry().build("domain", "household")


def household_problem(domain, n_tasks: int, activity: int = 0):
    """The first ``n_tasks`` tasks of one activity as a joint goal from the default scene."""
    lib = domain.tasks()
    tasks = list(lib.activities.values())[activity][:n_tasks]
    scene = domain.scene("default")
    return tasks, domain.problem(scene, scene.state(), domain.goal_of(tasks))


@pytest.fixture(scope="module")
def household_optimum(household):
    _, problem = household_problem(household, 3)
    result = planner("fast-downward", config="seq-opt-lmcut").solve(problem, 20)
    assert result.status == PlanStatus.SOLVED_OPTIMALLY, result.message
    return problem, result


@pytest.mark.slow
@pytest.mark.parametrize("config", FD_CONFIGS)
def test_fast_downward_household(config, household, household_optimum):
    problem, optimum = household_optimum
    result = planner("fast-downward", config=config).solve(problem, 4)
    assert_valid(problem, result)
    assert result.engine == "fast-downward" and result.configuration == config
    assert result.cost >= optimum.cost - 1e-9  # nothing beats a proven optimum
    assert 0 < result.planning_time < 4 + 3


def test_household_costs_come_from_the_domain(household, household_optimum):
    """Step costs are the domain's: a move costs the scene's travel time between its rooms."""
    problem, result = household_optimum
    scene = household.scene("default")
    checked = 0
    for step in result.steps:
        key = "(travel " + " ".join(step.args[-2:]) + ")"
        if key in scene.numeric:
            assert step.cost == scene.numeric[key]
            checked += 1
    assert checked > 0 or not any(k.startswith("(travel") for k in scene.numeric)


@pytest.mark.slow
def test_enhsp_household(household, household_optimum):
    problem, optimum = household_optimum
    result = planner("enhsp").solve(problem, 20)
    assert_valid(problem, result)
    assert result.cost >= optimum.cost - 1e-9


def test_household_soft_goals(household):
    """The current task is hard; anticipated tasks are soft: worth a lot they are planned
    for, worth almost nothing they are dropped, and the plan says which."""
    lib = household.tasks()
    current, *later = list(lib.activities.values())[0][:3]
    scene = household.scene("default")
    hard = household.goal_of([current])
    rich = [SoftGoal(label=t, atoms=lib[t].goal, utility=10_000) for t in later]
    poor = [SoftGoal(label=t, atoms=lib[t].goal, utility=1) for t in later]
    fd = planner("fast-downward", config="seq-opt-lmcut")
    kept = fd.solve(household.problem(scene, scene.state(), hard, rich), 20)
    dropped = fd.solve(household.problem(scene, scene.state(), hard, poor), 20)
    plain = fd.solve(household.problem(scene, scene.state(), hard), 20)
    assert kept.solved and dropped.solved and plain.solved
    assert kept.dropped_goals == []
    assert_valid(household.problem(scene, scene.state(), household.goal_of([current, *later])), kept)
    assert set(dropped.dropped_goals) == {t for t in later if not scene.state().holds(lib[t].goal)}
    assert dropped.cost == pytest.approx(plain.cost)


# --------------------------------------------------------------------------- odd PDDL


@pytest.mark.parametrize("config", FD_CONFIGS)
@pytest.mark.parametrize("case", list(ODD))
def test_fast_downward_odd_pddl(config, case):
    problem = pair(*ODD[case])
    result = planner("fast-downward", config=config).solve(problem, 5)
    assert_valid(problem, result)
    if config == "seq-opt-lmcut":
        assert result.status == PlanStatus.SOLVED_OPTIMALLY
        others = [planner("fast-downward", config=c).solve(problem, 5) for c in ("lama-first", "seq-sat-fd-autotune-2")]
        assert all(o.cost >= result.cost - 1e-9 for o in others)


@pytest.mark.parametrize("config", [{}, {"config": "opt-blind"}])
@pytest.mark.parametrize("case", list(ODD))
def test_enhsp_odd_pddl(config, case):
    problem = pair(*ODD[case])
    result = planner("enhsp", **config).solve(problem, 10)
    assert_valid(problem, result)
    if config:
        assert result.status == PlanStatus.SOLVED_OPTIMALLY
        assert result.cost == pytest.approx(planner("fast-downward", config="seq-opt-lmcut").solve(problem, 10).cost)


@pytest.mark.parametrize("case", list(ODD))
def test_lpg_odd_pddl(case):
    problem = pair(*ODD[case])
    result = planner("lpg").solve(problem, 2)
    assert_valid(problem, result)
    assert result.engine == "lpg" and result.status == PlanStatus.SOLVED  # never proven optimal
    optimum = planner("fast-downward", config="seq-opt-lmcut").solve(problem, 10)
    assert result.cost >= optimum.cost - 1e-9


@pytest.mark.slow
def test_lpg_household_improves_on_its_first_plan_and_is_repeatable(household, household_optimum):
    """Anytime: later plans are cheaper (the best is the result); the same seed, the same plans
    (counted in plans, not seconds: how many plans 4 CPU seconds find depends on the machine)."""
    tasks, problem = household_problem(household, 5, activity=1)
    lpg = planner("lpg")
    result = lpg.solve(problem, 4)
    assert_valid(problem, result)
    first = planner("lpg", solutions=1).solve(problem, 4)
    assert_valid(problem, first)
    assert len(lpg.last_run.arrivals) > 1 and result.cost < first.cost  # here its first plan costs twice as much
    sixth, again = (planner("lpg", solutions=6).solve(problem, 30) for _ in range(2))
    assert_valid(problem, sixth)
    assert again.steps == sixth.steps and again.cost == sixth.cost < first.cost
    problem, optimum = household_optimum
    assert planner("lpg").solve(problem, 3).cost >= optimum.cost - 1e-9


def test_lpg_timeout_and_unsolvable():
    lpg = planner("lpg")
    result = lpg.solve(pair("kitchen-domain", "kitchen-unsolvable"), 5)
    assert result.status == PlanStatus.UNSOLVABLE and "lpg" in result.message and result.steps == []
    result = lpg.solve(pair("kitchen-domain", "kitchen-hard"), 1)
    assert result.solved  # anytime: stopped at its CPU limit (or killed after the grace) with its best plan
    assert result.planning_time < 1 + 1.0 + 1.0
    assert group_alive(lpg.last_run.pgid) == []


def test_unified_planning_rejects_shared_names_by_default():
    """The reason for error_used_name = False: UP's default environment refuses this PDDL."""
    from unified_planning.environment import Environment
    from unified_planning.io import PDDLReader

    strict = Environment()
    assert strict.error_used_name
    with pytest.raises(Exception, match="already defined"):
        PDDLReader(environment=strict).parse_problem(str(PDDL / "samename-domain.pddl"), str(PDDL / "samename-problem.pddl"))
    assert planning.up_problem(pair("samename-domain", "samename-problem")).action("open") is not None


def test_plan_files_and_raw_search_string():
    result = planning.plan_files(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-easy.pddl", "fast-downward",
                                 {"search": "astar(blind())", "optimal": True}, 10)
    assert result.status == PlanStatus.SOLVED_OPTIMALLY
    assert result.configuration == "astar(blind())"
    lmcut = planning.plan_files(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-easy.pddl", "fast-downward", "seq-opt-lmcut", 10)
    assert result.cost == lmcut.cost


# --------------------------------------------------------------------------- validation


def test_validation_names_the_failing_step():
    problem = pair("samename-domain", "samename-problem")
    good = planning.parse_plan("(unlock front brass)\n(open front)\n(open back)\n; cost = 3 (unit cost)\n")
    assert planning.check_plan(problem, good) == 3
    bad = planning.validate(problem, [good[1], good[0], good[2]])
    assert not bad.valid and bad.failed_step == 0 and "(open front)" in bad.message
    short = planning.validate(problem, good[:2])
    assert not short.valid and short.failed_step is None and "goal" in short.message
    unknown = planning.validate(problem, [PlanStep(action="fly", args=["front"])])
    assert not unknown.valid and unknown.failed_step == 0
    with pytest.raises(planning.InvalidPlan):
        planning.check_plan(problem, good[1:])


def test_cost_is_recomputed_not_claimed():
    problem = pair("kitchen-domain", "kitchen-easy")
    steps = planning.parse_plan("(walk kitchen pantry)\n(pick apple pantry)\n; cost = 1 (general cost)\n")
    check = planning.validate(problem.model_copy(update={"problem": problem.problem.replace(
        "(:goal (and (at apple kitchen) (clean cup) (at cup kitchen)))", "(:goal (holding apple))")}), steps)
    assert check.valid and check.step_costs == [5.0, 2.0] and check.cost == 7.0


def test_malformed_pddl_is_bad_input_naming_the_file():
    with pytest.raises(BadInput, match=r"malformed-domain\.pddl:\d+"):
        planning.plan_files(PDDL / "malformed-domain.pddl", PDDL / "samename-problem.pddl")
    with pytest.raises(BadInput, match=r"malformed-problem\.pddl:\d+"):
        planning.plan_files(PDDL / "kitchen-domain.pddl", PDDL / "malformed-problem.pddl")
    with pytest.raises(BadInput, match="not found"):
        planning.plan_files(PDDL / "nope.pddl", PDDL / "kitchen-easy.pddl")


# --------------------------------------------------------------------------- failures


@pytest.mark.parametrize("name,options", [("fast-downward", {"config": c}) for c in FD_CONFIGS] + [("enhsp", {})])
def test_unsolvable(name, options):
    result = planner(name, **options).solve(pair("kitchen-domain", "kitchen-unsolvable"), 10)
    assert result.status == PlanStatus.UNSOLVABLE
    assert result.steps == [] and result.cost is None
    assert name in result.message and result.command


def test_time_limit_too_short_and_no_process_outlives_it():
    fd = planner("fast-downward", config="seq-opt-lmcut")
    result = fd.solve(pair("kitchen-domain", "kitchen-hard"), 1)
    assert result.status == PlanStatus.TIMEOUT, result.message
    assert result.planning_time < 1 + 1.5 + 1.0  # limit + grace + the validator's start
    assert "fast-downward" in result.message and result.log and "--alias" in result.command
    assert group_alive(fd.last_run.pgid) == []


def test_enhsp_timeout_is_enforced_from_outside():
    enhsp = planner("enhsp", config="opt-blind")
    result = enhsp.solve(pair("kitchen-domain", "kitchen-hard"), 1)
    assert result.status == PlanStatus.TIMEOUT
    assert enhsp.last_run.killed and result.planning_time < 1 + 1.0 + 1.0
    assert group_alive(enhsp.last_run.pgid) == []


@pytest.mark.slow
def test_anytime_keeps_the_best_plan_at_the_limit():
    fd = planner("fast-downward", config="seq-sat-lama-2011")
    problem = pair("kitchen-domain", "kitchen-hard")
    result = fd.solve(problem, 3)
    assert result.status == PlanStatus.SOLVED  # not proven optimal
    assert len(fd.last_run.arrivals) > 1  # it improved on its first plan
    assert_valid(problem, result)
    first = planner("fast-downward", config="lama-first").solve(problem, 3)
    assert result.cost < first.cost
    assert group_alive(fd.last_run.pgid) == []


def test_unsupported_feature_is_an_error_naming_the_engine():
    problem = pair("numeric-domain", "numeric-problem")
    result = planner("fast-downward", config="lama-first").solve(problem, 10)
    assert result.status == PlanStatus.ERROR
    assert result.message.startswith("fast-downward") and result.log and result.command
    assert_valid(problem, planner("enhsp").solve(problem, 10))  # ENHSP plans numeric PDDL


def test_lpg_refuses_conditional_effects_saying_so():
    problem = pair("conditional-domain", "conditional-problem")
    result = planner("lpg").solve(problem, 5)
    assert result.status == PlanStatus.ERROR
    assert result.message.startswith("lpg") and "conditional effects not supported" in result.message.lower()
    assert_valid(problem, planner("fast-downward", config="lama-first").solve(problem, 10))  # FD plans them


def test_java_missing_is_said_so():
    result = planner("enhsp", java="no-such-java-here").solve(pair("kitchen-domain", "kitchen-easy"), 10)
    assert result.status == PlanStatus.ERROR and "Java is missing" in result.message


def test_soft_goals_with_an_unreachable_hard_goal():
    soft = [SoftGoal(label="towel", atoms=["(at towel kitchen)"], utility=50)]
    result = planner("fast-downward", config="lama-first").solve(pair("kitchen-domain", "kitchen-unsolvable", soft), 10)
    assert result.status == PlanStatus.UNSOLVABLE and "hard goal" in result.message


@pytest.mark.parametrize("name,options", [("fast-downward", {"config": "seq-opt-lmcut"}), ("enhsp", {"config": "opt-blind"})])
def test_soft_goals_kept_when_worth_it_dropped_when_not(name, options):
    soft = [
        SoftGoal(label="towel-home", atoms=["(at towel kitchen)"], utility=200),  # costs 2*15+4: worth it
        SoftGoal(label="clean-towel", atoms=["(clean towel)"], utility=3),  # costs more than 3: dropped
        SoftGoal(label="cup-away", atoms=["(at cup bedroom)"], utility=10_000),  # contradicts the hard goal
    ]
    problem = pair("kitchen-domain", "kitchen-easy", soft)
    result = planner(name, **options).solve(problem, 20)
    assert result.status == PlanStatus.SOLVED_OPTIMALLY
    assert sorted(result.dropped_goals) == ["clean-towel", "cup-away"]
    assert_valid(pair("kitchen-domain", "kitchen-easy"), result)
    final = planning.validate(pair("kitchen-domain", "kitchen-easy"), result.steps, must_hold=["(at towel kitchen)"])
    assert final.valid


def test_options_are_checked():
    with pytest.raises(PluginError, match="unknown option"):
        planner("fast-downward", configuration="lama-first")
    with pytest.raises(PluginError, match="unknown Fast Downward alias"):
        planner("fast-downward", config="lama-firts")
    with pytest.raises(PluginError, match="not both"):
        planner("fast-downward", config="lama-first", search="astar(blind())")
    with pytest.raises(PluginError, match="unknown option"):
        planner("enhsp", heuristics="hadd")
    with pytest.raises(PluginError, match="solutions"):
        planner("lpg", solutions=0)


@pytest.mark.slow
def test_lama_cost_first_falls_back_to_lama_first_on_a_goal_it_gets_lost_in(household):
    # every household task at once, one hand: the cost-aware search finds nothing in 5 s,
    # unit-cost LAMA finds a plan in about a second
    scene = household.scene("capacity1")
    everything = household.tasks().ids()
    problem = household.problem(scene, scene.state(), household.goal_of(everything))
    alone = planner("fast-downward", config="lama-cost-first", fallback=None).solve(problem, 5)
    assert alone.status == PlanStatus.TIMEOUT
    result = planner("fast-downward", config="lama-cost-first").solve(problem, 10)
    assert result.solved, result.message
    assert result.configuration == "lama-first"
    assert "fell back to lama-first" in result.message
    assert_valid(problem, result)
    assert result.planning_time < 10 + 2 * 1.5 + 1  # the limit, two outside kills' grace, validation


@pytest.mark.slow
def test_wastar_restarts_tries_a_cost_aware_first_phase_where_the_greedy_one_is_lost(household):
    # a day's first seven tasks (routine seed 7: dishes, cleaning) as one goal: the unit-cost
    # greedy first phase wanders into washing the dishes before collecting them dirty (a dead
    # end its heuristic does not see) and has no plan after 10 s; the cost-aware one has one at once
    scene = household.scene("default")
    tasks = ["collect_dirty_dishes", "load_dishwasher", "run_dishwasher", "collect_cleaning_supplies",
             "dust_surfaces", "put_away_dishes", "vacuum_floors"]
    problem = household.problem(scene, scene.state(), household.goal_of(tasks))
    lost = planner("fast-downward", switch_after=0).solve(problem, 10)
    assert lost.status == PlanStatus.TIMEOUT, lost.message
    fd = planner("fast-downward")
    result = fd.solve(problem, 20)
    assert "[aa] no first plan within 3 s: the next search" in fd.last_run.log
    assert_valid(problem, result)
    # and where the greedy phase finds its plan at once, no second try
    fd.solve(household.problem(scene, scene.state(), household.goal_of(tasks[:2])), 20)
    assert "[aa] no first plan" not in fd.last_run.log


def test_fallback_must_be_a_known_configuration():
    with pytest.raises(BadInput, match="fallback"):
        planner("fast-downward", config="lama-cost-first", fallback="lama-frist")
