"""Episodes on tests/episode_world with the oracle, Fast Downward and the simulator."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from aa_framework import Anticipation, PlanResult, PlanStatus, PlanStep
from aa_framework.config import validate_config
from aa_framework.episode import run_episode
from aa_framework.setup import build
from aa_framework.simulation import World

WORLD = Path(__file__).parent / "episode_world"
ROUTINE = ["get_apple", "get_carrot", "clean_apple", "water_garden", "clean_carrot", "cut_apple", "store_hose"]


def make_setup(**overrides):
    data = {
        "domain": {"path": str(WORLD)},
        "anticipator": {"plugin": "oracle", "horizon": 3, "fallback": None},
        "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 20},
        "executor": {"plugin": "simulator"},
    }
    for key, value in overrides.items():
        data[key] = {**data[key], **value} if isinstance(data.get(key), dict) and isinstance(value, dict) else value
    return build(validate_config(data))


@pytest.fixture(scope="module")
def setup():
    return make_setup()


def replay(setup, record):
    """Re-run the record's successful steps from the scene: the states after each, and the durations."""
    world = World(setup.domain.pddl(), setup.scene)
    facts = setup.scene.state().facts
    states, durations = [], []
    for s in record["trace"]:
        name, *args = s["action"].strip("()").split()
        step = PlanStep(action=name, args=args)
        if s["ok"]:
            facts = world.apply(facts, step)
        states.append(facts)
        durations.append(world.cost(step))
    return states, durations


def check_consistent(setup, record):
    """The record adds up: times, lengths, the replayed trace reaches every task's goal."""
    json.dumps(record)  # JSON-able
    states, durations = replay(setup, record)
    assert record["execution_time"] == pytest.approx(sum(s["duration"] for s in record["trace"]))
    assert [s["duration"] for s in record["trace"]] == pytest.approx(durations)
    assert record["execution_time"] == pytest.approx(sum(t["time"] for t in record["tasks"]))
    assert record["plan_length"] == sum(t["steps"] for t in record["tasks"]) == sum(s["ok"] for s in record["trace"])
    # steps follow each other in domain time
    clock = 0.0
    for s in record["trace"]:
        assert s["start"] == pytest.approx(clock)
        clock += s["duration"]
    final = states[-1] if states else setup.scene.state().facts
    assert sorted(final) == record["final_state"]
    assert record["planning_time"] == pytest.approx(sum(p["planning_time"] for p in record["plans"]))
    return states


@pytest.mark.parametrize("anticipate", [False, True])
def test_episode_achieves_every_task(setup, anticipate):
    record = run_episode(setup, ROUTINE, [], anticipate=anticipate, seed=1)
    assert record["status"] == "ok", record.get("error") or [t for t in record["tasks"] if t["status"] != "done"]
    assert record["mode"] == ("anticipating" if anticipate else "myopic")
    assert [t["task"] for t in record["tasks"]] == ROUTINE
    assert record["tasks_done"] == len(ROUTINE)
    assert all(record["final_check"].values())
    states = check_consistent(setup, record)
    # each task's goal holds at the step where the task was finished
    end = 0
    for task in record["tasks"]:
        end += sum(1 for s in record["trace"] if s["task"] == task["task"])
        here = states[end - 1] if end else setup.scene.state().facts
        assert set(task["goal"]) <= here, task["task"]
    if anticipate:
        assert len(record["anticipations"]) == sum(1 for t in record["tasks"] if t["status"] == "done")
        first = record["anticipations"][0]
        assert first["anticipated"] == ROUTINE[1:4] and all(first["correct"])
        assert record["wrong_anticipations"] == 0 and record["anticipation_accuracy"] == 1.0
        # tasks planned ahead cost nothing when they come
        assert any(t["status"] == "already-done" and t["time"] == 0 and t["steps"] == 0 for t in record["tasks"])
        assert any(len(p["tasks"]) > 1 for p in record["plans"])
    else:
        assert record["anticipations"] == [] and all(len(p["tasks"]) == 1 for p in record["plans"])


def test_receding_executes_until_the_current_task_is_done():
    setup = make_setup(episode={"strategy": "receding"})
    record = run_episode(setup, ROUTINE, [], anticipate=True, seed=1)
    assert record["status"] == "ok"
    states = check_consistent(setup, record)
    end = 0
    for task in record["tasks"]:
        n = sum(1 for s in record["trace"] if s["task"] == task["task"])
        end += n
        if n:
            # the task's own steps stop at the first state where its goal holds
            before = states[end - 2] if end >= 2 else setup.scene.state().facts
            assert set(task["goal"]) <= states[end - 1]
            assert not set(task["goal"]) <= before
    # it re-anticipates for each task it has to work on, with what is known by then
    worked = [t for t in record["tasks"] if t["status"] == "done"]
    assert len(record["anticipations"]) == len(worked) > 1


def test_conflicting_anticipation_falls_back_to_the_task_alone():
    # the oracle anticipates apple_back after get_apple; the two goals cannot both hold
    setup = make_setup(episode={"guard": False})
    routine = ["get_apple", "apple_back", "shirt_to_bedroom"]
    record = run_episode(setup, routine, [], anticipate=True, seed=2)
    assert record["status"] == "ok"
    first = record["plans"][0]
    assert first["tasks"] == ["get_apple", "apple_back", "shirt_to_bedroom"]
    assert first["status"] == "unsolvable"
    assert record["plans"][1]["tasks"] == ["get_apple"] and record["plans"][1]["status"].startswith("solved")
    assert any("planning it alone" in n for n in record["notes"])
    check_consistent(setup, record)


def test_guarded_conflicting_anticipation_runs_the_task_alone(setup):
    # guarded: the joint problem is unsolvable, and the tasks one after another do not end with
    # every goal holding (apple_back undoes get_apple): only the current task runs
    routine = ["get_apple", "apple_back", "shirt_to_bedroom"]
    record = run_episode(setup, routine, [], anticipate=True, seed=2)
    assert record["status"] == "ok"
    first = record["plans"][0]
    assert first["guard"]["joint"]["status"] == "unsolvable"
    assert first["guard"]["winner"] == "alone" and first["tasks"] == ["get_apple"]
    assert "sequential" not in first["guard"]["gain"]
    check_consistent(setup, record)


class Scripted:
    """An anticipator that always answers the same tasks (a wrong one, here)."""

    def __init__(self, tasks):
        self.tasks = tasks

    def anticipate(self, request):
        return Anticipation(tasks=self.tasks)


def test_wrong_anticipations_are_counted_and_their_effort_too(setup):
    # unguarded, the agent acts on whatever it anticipates (tests/test_guard.py: the guard)
    routine = ["get_apple", "shirt_to_bedroom"]
    unguarded = make_setup(episode={"guard": False})
    wrong = dataclasses.replace(unguarded, anticipator=Scripted(["water_garden", "shirt_to_bedroom", "not_a_task"]))
    record = run_episode(wrong, routine, [], anticipate=True, seed=1)
    myopic = run_episode(setup, routine, [], anticipate=False, seed=1)
    assert record["status"] == myopic["status"] == "ok"
    first = record["anticipations"][0]
    assert first["anticipated"] == ["water_garden", "shirt_to_bedroom"] and first["unknown"] == ["not_a_task"]
    assert first["correct"] == [False, False] and first["in_next"] == [False, True]
    assert first["wrong"] == ["water_garden"]
    assert record["wrong_anticipations"] == 1
    # watering the garden was done although nobody asked: its time is in the execution time
    assert any(s["action"].startswith("(water ") for s in record["trace"])
    assert record["execution_time"] > myopic["execution_time"]
    check_consistent(setup, record)


def test_soft_anticipated_goals_can_be_dropped():
    setup = make_setup(episode={"anticipated_goals": "soft", "soft_utility": 500})
    routine = ["get_apple", "apple_back", "shirt_to_bedroom"]
    record = run_episode(setup, routine, [], anticipate=True, seed=2)
    assert record["status"] == "ok"
    first = record["plans"][0]
    assert first["soft"] == ["apple_back", "shirt_to_bedroom"]
    assert first["status"].startswith("solved")
    assert "apple_back" in first["dropped"]  # it conflicts with the hard goal
    check_consistent(setup, record)
    assert record["final_check"] == {"get_apple": False, "apple_back": True, "shirt_to_bedroom": True}
    assert all(t["status"] in ("done", "already-done") for t in record["tasks"])


def test_interruption_replans_for_the_revised_tasks():
    setup = make_setup(
        interruptions=[{"after_step": 3, "prompt": "Guests are coming; put the apple back and bring the shirt",
                        "tasks": ["apple_back", "shirt_to_bedroom"]}],
    )
    routine = ["get_apple", "clean_apple", "cut_apple"]
    record = run_episode(setup, routine, [], anticipate=True, seed=1, interruptions=setup.config.interruptions)
    assert record["status"] == "ok"
    (intr,) = record["interruptions"]
    assert intr["after_step"] == 3 and intr["task"] == "get_apple"
    assert intr["revised"] == ["apple_back", "shirt_to_bedroom"]
    assert set(intr["dropped"]) == {"get_apple", "clean_apple", "cut_apple"}
    assert intr["plan_before"] and intr["plan_after"]
    assert intr["plan_before"] != intr["plan_after"]
    assert [t["task"] for t in record["tasks"]] == ["get_apple", "apple_back", "shirt_to_bedroom"]
    assert record["tasks"][0]["status"] == "interrupted" and record["tasks"][0]["steps"] == 3
    states = check_consistent(setup, record)
    assert {"(obj_at apple pantry)", "(obj_at shirt bedroom)"} <= states[-1]
    assert record["final_check"]["apple_back"] and record["final_check"]["shirt_to_bedroom"]


def test_an_interruption_after_a_task_comes_at_the_same_point_of_the_day_for_both_agents(tmp_path):
    """after_step counts each agent's own steps: the anticipating agent, ahead on its
    anticipated tasks, is cut at another point of the day than the myopic one, and the two
    then did different tasks: no ratio. after_task comes between the same two tasks of the
    day for both, and their times compare."""
    from aa_framework import api

    revised = ["apple_back", "shirt_to_bedroom"]
    config = {
        "domain": {"path": str(WORLD)}, "routine": ROUTINE, "history": {"days": 0},
        "anticipator": {"plugin": "oracle", "horizon": 3, "fallback": None},
        "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 20},
        "executor": {"plugin": "simulator"}, "compare": ["myopic"],
        "experiment": {"sweep": {"interruptions": [
            [{"after_step": 11, "prompt": "Guests are coming", "tasks": revised}],
            [{"after_task": 3, "prompt": "Guests are coming", "tasks": revised}],
        ]}},
    }
    outcome = api.run(config, output=tmp_path / "out")
    assert (outcome.finished, outcome.failed) == (2, [])
    by_step, by_task = api.load(tmp_path / "out").records
    a, m = by_step["anticipating"], by_step["myopic"]
    assert [t["task"] for t in a["tasks"]] != [t["task"] for t in m["tasks"]]
    assert by_step["ratios"] == {"execution_time": None, "plan_length": None}
    assert "not given the same tasks" in by_step["ratios_note"]
    a, m = by_task["anticipating"], by_task["myopic"]
    assert [t["task"] for t in a["tasks"]] == [t["task"] for t in m["tasks"]] == ROUTINE[:3] + revised
    for e in (a, m):
        (intr,) = e["interruptions"]
        assert intr["after_task"] == intr["requested_after_task"] == 3 and intr["task"] is None
        assert e["status"] == "ok" and e["final_check"]["apple_back"] and e["final_check"]["shirt_to_bedroom"]
    assert by_task["ratios"]["execution_time"] == a["execution_time"] / m["execution_time"]
    assert "ratios_note" not in by_task
    rows = [r for r in outcome.summary["table"] if r["agent"] == "anticipating"]
    assert [("after_step" in r["cell"], r["pairs"], r["ratio_to_myopic"]) for r in rows] == [
        (True, 0, None), (False, 1, by_task["ratios"]["execution_time"])]


def test_a_day_that_an_agent_did_not_finish_has_no_ratio(tmp_path):
    from aa_framework import api

    config = {
        "domain": {"path": str(WORLD)}, "routine": ROUTINE, "history": {"days": 0},
        "anticipator": {"plugin": "oracle", "horizon": 3, "fallback": None},
        "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 20},
        "executor": {"plugin": "simulator"}, "compare": ["myopic"], "seed": 8,
        "episode": {"failure_probability": 0.25, "max_replans": 0, "guard": False},
    }
    api.run(config, output=tmp_path / "out")
    (record,) = api.load(tmp_path / "out").records
    assert record["anticipating"]["status"] == "failed" and 0 < record["anticipating"]["tasks_done"] < len(ROUTINE)
    assert record["ratios"] == {"execution_time": None, "plan_length": None}
    assert record["ratios_note"] == "no ratio: the anticipating episode did not do every task (status failed)"


def test_interruption_faults_are_recorded_and_the_run_goes_on(setup):
    routine = ["get_apple", "clean_apple"]
    record = run_episode(
        setup, routine, [], anticipate=False, seed=1,
        interruptions=[{"after_step": 2, "prompt": "Do this instead", "tasks": ["shirt_to_bedroom", "no_such_task"]},
                       {"after_step": 10_000, "prompt": "never reached"}],
    )
    first, late = record["interruptions"]
    assert "unknown tasks ['no_such_task']" in first["error"]
    assert first["revised"] == ["shirt_to_bedroom"]
    assert late["reached"] is False
    assert record["status"] == "ok" and record["final_check"]["shirt_to_bedroom"]
    # without given tasks the anticipator is asked; the oracle cannot answer without the future
    record = run_episode(setup, routine, [], anticipate=False, seed=1,
                         interruptions=[{"after_step": 1, "prompt": "Meeting now"}])
    (intr,) = record["interruptions"]
    assert "no revised task list" in intr["error"] and "oracle" in intr["error"]
    assert intr["revised"] == routine and record["status"] == "ok"


def test_progress_reports_steps_and_takes_typed_interruptions(setup):
    seen = []

    def progress(info):
        seen.append(info)
        if info["action"].startswith("(pickup"):
            return "Stop, I need the shirt instead"
        return None

    record = run_episode(setup, ["get_apple"], [], anticipate=False, seed=1, progress=progress)
    assert seen[0] == {"task": 1, "tasks": 1, "action": "planning", "time": 0.0, "mode": "myopic", "event": "plan"}
    actions = [s["action"] for s in record["trace"]]
    told = [i for i in seen if i["action"] != "planning"]
    assert [i["action"] for i in told] == actions
    assert {i["event"] for i in told} == {"step"}
    # the time so far: the domain time after each step
    assert [i["time"] for i in told] == [s["start"] + s["duration"] for s in record["trace"]]
    (intr,) = record["interruptions"]
    assert intr["prompt"] == "Stop, I need the shirt instead"
    # it stopped right after the first step the person answered
    assert actions[intr["after_step"] - 1].startswith("(pickup")
    assert not any(a.startswith("(pickup") for a in actions[: intr["after_step"] - 1])


def test_noise_makes_the_agent_replan_and_still_finish():
    setup = make_setup(episode={"failure_probability": 0.15, "max_replans": 20})
    record = run_episode(setup, ROUTINE, [], anticipate=True, seed=4)
    assert record["status"] == "ok"
    assert record["replans"] > 0
    failed = [s for s in record["trace"] if not s["ok"]]
    assert len(failed) == record["replans"] and all("injected" in s["error"] for s in failed)
    check_consistent(setup, record)
    again = run_episode(setup, ROUTINE, [], anticipate=True, seed=4)
    assert [s["action"] for s in again["trace"]] == [s["action"] for s in record["trace"]]


def test_misplaced_objects_trigger_replanning():
    setup = make_setup(executor={"plugin": "simulator", "misplace": 0.5, "misplace_predicates": ["obj_at"]},
                       episode={"max_replans": 20})
    record = run_episode(setup, ROUTINE[:3], [], anticipate=False, seed=3)
    assert record["status"] == "ok" and record["replans"] > 0
    assert any("misplaced" in n for n in record["notes"])
    assert any("is false" in f for t in record["tasks"] for f in t.get("failures", []))


def test_max_replans_bounds_the_retries():
    setup = make_setup(episode={"failure_probability": 1.0, "max_replans": 2})
    record = run_episode(setup, ["get_apple", "shirt_to_bedroom"], [], anticipate=False, seed=1)
    assert record["status"] == "failed"
    assert [t["status"] for t in record["tasks"]] == ["failed", "failed"]
    assert "gave up after 2 replans" in record["tasks"][0]["error"]
    assert len(record["plans"]) == 6 and record["plan_length"] == 0
    assert record["execution_time"] > 0  # the failed attempts took time


def test_a_task_whose_goal_holds_is_done_though_a_later_step_of_its_plan_failed():
    """A chunk's joint plan reaches the current task's goal and goes on with the anticipated
    tasks; a step failing there does not fail the current task (those tasks are planned
    again when they come), and a task recorded failed is one whose goal did not hold."""
    setup = make_setup(episode={"failure_probability": 0.25, "max_replans": 0, "guard": False})
    record = run_episode(setup, ROUTINE, [], anticipate=True, seed=8)
    states = check_consistent(setup, record)
    late = [t for t in record["tasks"] if any(f.startswith("after its goal held: ") for f in t.get("failures", []))]
    assert late and all(t["status"] == "done" for t in late), [(t["task"], t["status"]) for t in record["tasks"]]
    for t in record["tasks"]:
        if t["status"] != "failed":
            continue
        ran = [i for i, s in enumerate(record["trace"]) if s["start"] < t["end"]]
        facts = states[ran[-1]] if ran else setup.scene.state().facts
        assert not all(g in facts for g in t["goal"]), t["task"]


class Raises:
    def execute(self, plan, state, env):
        raise RuntimeError("the robot's arm is disconnected")


class FixedPlan:
    """A planner that always answers the same plan (steps the domain does not have)."""

    def solve(self, problem, time_limit):
        return PlanResult(status=PlanStatus.SOLVED, steps=[PlanStep(action="teleport", args=["pantry"])], cost=1)


def test_executor_that_raises_ends_the_episode_cleanly(setup):
    done = run_episode(setup, ["get_apple"], [], anticipate=False, seed=1)
    broken = dataclasses.replace(setup, executor=Raises())
    record = run_episode(broken, ["shirt_to_bedroom", "get_apple"], [], anticipate=False, seed=1)
    assert record["status"] == "error"
    assert record["error"] == ("executor simulator raised RuntimeError: the robot's arm is disconnected "
                               "while running task shirt_to_bedroom")
    assert len(record["tasks"]) == 1 and record["plans"][0]["status"].startswith("solved")
    json.dumps(record)
    assert done["status"] == "ok"


def test_unknown_plan_step_fails_the_task_and_the_run_goes_on(setup):
    odd = dataclasses.replace(setup, planner=FixedPlan())
    record = run_episode(odd, ["get_apple", "shirt_to_bedroom"], [], anticipate=False, seed=1)
    assert record["status"] == "failed"
    assert [t["status"] for t in record["tasks"]] == ["failed", "failed"]
    assert "unknown action 'teleport'" in record["tasks"][0]["error"]
    assert len(record["plans"]) == 2  # no replanning for a fault


def test_task_already_done_costs_nothing(setup):
    record = run_episode(setup, ["get_apple", "get_apple"], [], anticipate=False, seed=1)
    assert [t["status"] for t in record["tasks"]] == ["done", "already-done"]
    assert record["tasks"][1]["time"] == 0 and len(record["plans"]) == 1


# ------------------------------------------------------------------ the household domain

HOUSEHOLD_ROUTINE = ["get_vegetable", "collect_dirty_dishes", "clean_vegetable", "load_dishwasher",
                     "cut_vegetable", "run_dishwasher", "set_up_laptop"]


@pytest.fixture(scope="module")
def household():
    return build(validate_config({
        "domain": "household",
        "anticipator": {"plugin": "oracle", "horizon": 2, "fallback": None},
        "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 30},
        # the interruption's scenario needs the vegetable taken out first: with by_activity the
        # guard's first chunk collects the dishes first (5 s cheaper), and nothing is to undo
        "episode": {"by_activity": False},
        "interruptions": [{"after_step": 4, "prompt": "There is an urgent meeting now. Do not prepare breakfast",
                           "tasks": ["put_vegetables_back", "set_up_laptop", "prepare_clean_clothes"]}],
    }))


@pytest.mark.slow
@pytest.mark.parametrize("anticipate", [False, True])
def test_household_episode(household, anticipate):
    record = run_episode(household, HOUSEHOLD_ROUTINE, [], anticipate=anticipate, seed=1)
    assert record["status"] == "ok", record.get("error") or [t for t in record["tasks"] if t["status"] not in ("done", "already-done")]
    assert all(record["final_check"].values())  # the household's goals are sticky
    check_consistent(household, record)
    agent_free = [t for t in record["tasks"] if not t["agent_busy"]]
    assert [t["task"] for t in agent_free] == ["run_dishwasher"]  # an ordinary goal here


@pytest.mark.slow
def test_household_interruption(household):
    record = run_episode(household, HOUSEHOLD_ROUTINE, [], anticipate=True, seed=1,
                         interruptions=household.config.interruptions)
    assert record["status"] == "ok"
    (intr,) = record["interruptions"]
    assert intr["after_step"] == 4 and intr["plan_before"] and intr["plan_after"]
    states = check_consistent(household, record)
    lib = household.library
    for tid in intr["revised"]:
        assert set(lib[tid].goal) <= states[-1], tid
    # the vegetable went back to the fridge after the agent had taken it out
    taken = [i for i, s in enumerate(record["trace"]) if s["action"].startswith("(pick-up carrot fridge")]
    assert taken and taken[0] < 4
    assert "(at carrot fridge)" in record["final_state"]
