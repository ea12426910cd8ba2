"""The guarded joint plan: the tasks planned one after another are the incumbent, the joint
plan runs only when it pays (weighed by the anticipation's confidence). Real household PDDL,
real Fast Downward; the plans of the one-shot configurations used here are deterministic."""

from __future__ import annotations

import dataclasses

import pytest

from aa_framework import Anticipation
from aa_framework.config import validate_config
from aa_framework.episode import run_episode
from aa_framework.errors import BadInput
from aa_framework.setup import build

pytestmark = pytest.mark.slow


def household(config: str, horizon: int = 1, **episode):
    return build(validate_config({
        "domain": "household",
        "anticipator": {"plugin": "oracle", "horizon": horizon, "fallback": None},
        "planner": {"plugin": "fast-downward", "config": config, "time_limit": 20},
        "episode": {"strategy": "chunk", **episode},
    }))


class Scripted:
    """Anticipates the given tasks with the given confidences (None: it gives none)."""

    def __init__(self, tasks, confidence=None):
        self.tasks, self.confidence = tasks, confidence

    def anticipate(self, request):
        return Anticipation(tasks=self.tasks, confidence=self.confidence)


# lama-first plans with unit costs: alone, each vegetable task is a short plan (105 s in all);
# jointly it fetches the carrot by a dearer way (320 s).
DEARER_JOINTLY = ["get_vegetable", "clean_vegetable"]
# lama-cost-first: collecting the supplies and dusting with them, jointly, saves a trip.
CHEAPER_JOINTLY = ["collect_cleaning_supplies", "dust_surfaces"]


@pytest.mark.parametrize("fallback", ["sequential", "current"])
def test_the_tasks_one_by_one_win_when_the_joint_plan_costs_more(fallback):
    setup = household("lama-first", guard_fallback=fallback)
    record = run_episode(setup, DEARER_JOINTLY, [], anticipate=True, seed=1)
    myopic = run_episode(setup, DEARER_JOINTLY, [], anticipate=False, seed=1)
    assert record["status"] == myopic["status"] == "ok"
    first = record["plans"][0]
    guard = first["guard"]
    assert guard["joint"]["cost"] > guard["sequential"]["cost"]
    assert guard["sequential"]["tasks"] == DEARER_JOINTLY
    if fallback == "sequential":  # the chunk runs the incumbent: the second task is done on arrival
        assert guard["winner"] == "sequential" and first["tasks"] == DEARER_JOINTLY
        assert first["cost"] == guard["sequential"]["cost"] == sum(guard["sequential"]["costs"])
        assert [t["status"] for t in record["tasks"]] == ["done", "already-done"]
    else:  # only the current task runs; the next one is planned when it comes
        assert guard["winner"] == "alone" and first["tasks"] == DEARER_JOINTLY[:1]
        assert first["cost"] == guard["sequential"]["costs"][0]
        assert [t["status"] for t in record["tasks"]] == ["done", "done"]
    # either way the agent paid what the myopic agent paid
    assert record["execution_time"] == myopic["execution_time"] == guard["sequential"]["cost"]
    # without the guard the dearer joint plan runs
    unguarded = run_episode(household("lama-first", guard=False), DEARER_JOINTLY, [], anticipate=True, seed=1)
    if fallback == "current":
        return
    assert "guard" not in unguarded["plans"][0]
    assert unguarded["execution_time"] == guard["joint"]["cost"] > myopic["execution_time"]


def test_the_joint_plan_wins_when_it_is_cheaper():
    setup = household("lama-cost-first")
    record = run_episode(setup, CHEAPER_JOINTLY, [], anticipate=True, seed=1)
    myopic = run_episode(setup, CHEAPER_JOINTLY, [], anticipate=False, seed=1)
    guard = record["plans"][0]["guard"]
    assert guard["winner"] == "joint"
    assert guard["joint"]["cost"] < guard["sequential"]["cost"]
    assert guard["gain"]["joint"] == pytest.approx(guard["sequential"]["cost"] - guard["joint"]["cost"])
    assert record["plans"][0]["tasks"] == CHEAPER_JOINTLY
    assert record["execution_time"] == guard["joint"]["cost"] < myopic["execution_time"]
    assert record["planning_time"] == pytest.approx(sum(p["planning_time"] for p in record["plans"]))


# a day interleaves activities: one by one the agent leaves the kitchen for the cleaning
# supplies and comes back; with each activity's tasks together it does not
INTERLEAVED = ["get_vegetable", "collect_cleaning_supplies", "clean_vegetable"]


def test_a_portfolio_planner_wins_where_the_main_planner_is_lost():
    """lama-first plans the vegetable tasks jointly at 320 s (unit costs: the dear way); LPG,
    in the portfolio, plans them at 100 s, cheaper than one by one (105 s): its plan runs. On
    a tie the main planner's plan is kept."""
    setup = household("lama-first", portfolio=[{"plugin": "lpg"}], portfolio_time=3)
    record = run_episode(setup, DEARER_JOINTLY, [], anticipate=True, seed=1)
    first, guard = record["plans"][0], record["plans"][0]["guard"]
    assert guard["joint"]["cost"] > guard["sequential"]["cost"]
    lpg = guard["portfolio"]["lpg"]
    assert lpg["status"] == "solved" and lpg["cost"] < guard["sequential"]["cost"]
    assert 3 <= lpg["planning_time"] < 3 + 2
    assert guard["winner"] == "lpg" and first["tasks"] == DEARER_JOINTLY
    assert record["execution_time"] == first["cost"] == lpg["cost"]
    assert guard["gain"]["lpg"] == pytest.approx(guard["sequential"]["cost"] - lpg["cost"])
    tie = run_episode(household("lama-cost-first", portfolio=[{"plugin": "lpg"}], portfolio_time=3),
                      DEARER_JOINTLY, [], anticipate=True, seed=1)["plans"][0]["guard"]
    assert tie["joint"]["cost"] == tie["portfolio"]["lpg"]["cost"] and tie["winner"] == "joint"


def test_the_tasks_grouped_by_activity_win_when_the_day_interleaves_activities():
    setup = household("lama-cost-first", horizon=2)
    record = run_episode(setup, INTERLEAVED, [], anticipate=True, seed=1)
    myopic = run_episode(setup, INTERLEAVED, [], anticipate=False, seed=1)
    first = record["plans"][0]
    guard = first["guard"]
    assert guard["by_activity"]["order"] == ["get_vegetable", "clean_vegetable", "collect_cleaning_supplies"]
    assert sum(guard["by_activity"]["groups"]) == 3
    assert guard["winner"] == "by_activity" and first["tasks"] == INTERLEAVED
    others = [guard["sequential"]["cost"], guard["joint"]["cost"], guard["grouped"]["3"]["cost"]]
    assert guard["by_activity"]["cost"] < min(c for c in others if c is not None)
    assert guard["gain"]["by_activity"] == pytest.approx(guard["sequential"]["cost"] - guard["by_activity"]["cost"])
    assert [t["status"] for t in record["tasks"]] == ["done", "already-done", "already-done"]
    assert record["execution_time"] == first["cost"] == guard["by_activity"]["cost"] < myopic["execution_time"]
    assert guard["by_activity"]["orders_grouped"] == 1  # the activities in the order they first come
    # every order of the activities in groups too: here also the cleaning supplies first
    every = run_episode(household("lama-cost-first", horizon=2, activity_orders="every"), INTERLEAVED, [],
                        anticipate=True, seed=1)["plans"][0]["guard"]
    assert every["by_activity"]["orders_grouped"] == 2
    assert every["by_activity"]["cost"] <= guard["by_activity"]["cost"]
    # off: no such candidate, and a dearer day
    off = run_episode(household("lama-cost-first", horizon=2, by_activity=False), INTERLEAVED, [], anticipate=True, seed=1)
    assert "by_activity" not in off["plans"][0]["guard"] and "by_activity" not in off["plans"][0]["guard"]["gain"]
    assert off["execution_time"] > record["execution_time"]


# lama-cost-first: collect the dirty clothes, load the washer, take out the trash. Planned with
# the next task in view, the clothes go to the basket and the washer on the way; one by one,
# jointly (all three) and in groups the agent pays more.
ROLLING = ["collect_dirty_clothes", "load_washing_machine", "take_out_trash"]


def test_the_rolling_candidate_plans_each_task_with_the_next_as_a_receding_agent_would():
    setup = household("lama-cost-first", horizon=2, rolling=2)
    record = run_episode(setup, ROLLING, [], anticipate=True, seed=1)
    myopic = run_episode(setup, ROLLING, [], anticipate=False, seed=1)
    first, guard = record["plans"][0], record["plans"][0]["guard"]
    assert guard["winner"] == "rolling" and first["tasks"] == ROLLING
    others = [guard["sequential"]["cost"], guard["joint"]["cost"], guard["grouped"]["3"]["cost"]]
    assert guard["rolling"]["cost"] < min(c for c in others if c is not None)
    assert guard["gain"]["rolling"] == pytest.approx(guard["sequential"]["cost"] - guard["rolling"]["cost"])
    assert first["message"] == "each task with the next 1, up to its goal"
    assert [t["status"] for t in record["tasks"]] == ["done", "already-done", "already-done"]
    assert record["execution_time"] == first["cost"] == guard["rolling"]["cost"] < myopic["execution_time"]
    # off: no such candidate, and a dearer day; nor with a window as large as the call (the
    # joint problem; the default, 3, here)
    off = run_episode(household("lama-cost-first", horizon=2, rolling=0), ROLLING, [], anticipate=True, seed=1)
    assert "rolling" not in off["plans"][0]["guard"] and "rolling" not in off["plans"][0]["guard"]["gain"]
    assert off["execution_time"] > record["execution_time"]
    whole = run_episode(household("lama-cost-first", horizon=2), ROLLING, [], anticipate=True, seed=1)
    assert "rolling" not in whole["plans"][0]["guard"]
    assert whole["execution_time"] == off["execution_time"]


def test_a_rolling_window_of_one_is_refused():
    with pytest.raises(BadInput, match="rolling: 1 plans each task alone"):
        validate_config({"domain": "household", "episode": {"rolling": 1}})


def test_the_merged_candidate_is_the_tasks_one_by_one_with_windows_replanned():
    # collecting the supplies, then dusting: one by one the agent walks twice; a window over
    # both tasks' steps (the whole plan here) merges the trips, as the joint plan does
    setup = household("lama-cost-first", merge=10)
    record = run_episode(setup, CHEAPER_JOINTLY, [], anticipate=True, seed=1)
    myopic = run_episode(setup, CHEAPER_JOINTLY, [], anticipate=False, seed=1)
    guard = record["plans"][0]["guard"]
    assert guard["merged"]["cost"] < guard["sequential"]["cost"] == myopic["execution_time"]
    assert guard["gain"]["merged"] == pytest.approx(guard["sequential"]["cost"] - guard["merged"]["cost"])
    # the cheaper of it and the joint plan runs (merged first: the joint plan only if it pays strictly more)
    assert guard["winner"] == ("joint" if guard["joint"]["cost"] < guard["merged"]["cost"] else "merged")
    assert record["execution_time"] == min(guard["merged"]["cost"], guard["joint"]["cost"]) == record["plans"][0]["cost"]
    assert record["planning_time"] == pytest.approx(sum(p["planning_time"] for p in record["plans"]))
    # where no window gets cheaper there is no such candidate
    dearer = run_episode(household("lama-first", merge=10), DEARER_JOINTLY, [], anticipate=True, seed=1)
    assert "merged" not in dearer["plans"][0]["guard"] and dearer["plans"][0]["guard"]["winner"] == "alone"
    # and by default none is planned
    plain = run_episode(household("lama-cost-first"), CHEAPER_JOINTLY, [], anticipate=True, seed=1)
    assert "merged" not in plain["plans"][0]["guard"] and "merged" not in plain["plans"][0]["guard"]["gain"]


def test_a_low_confidence_anticipation_is_not_acted_on_when_it_does_not_pay():
    base = household("lama-cost-first", min_confidence=0)  # planned, and weighed
    myopic = run_episode(base, CHEAPER_JOINTLY, [], anticipate=False, seed=1)
    unsure = dataclasses.replace(base, anticipator=Scripted([CHEAPER_JOINTLY[1]], [0.05]))
    record = run_episode(unsure, CHEAPER_JOINTLY, [], anticipate=True, seed=1)
    first = record["plans"][0]
    assert record["anticipations"][0]["confidence"] == [0.05]
    assert first["guard"]["winner"] == "alone" and first["tasks"] == [CHEAPER_JOINTLY[0]]
    assert first["guard"]["gain"]["joint"] < 0  # 0.05 of the later work does not pay the extra now
    # the agent did the current task alone, then the next one when it came: the myopic day
    assert [t["status"] for t in record["tasks"]] == ["done", "done"]
    assert record["execution_time"] == myopic["execution_time"]


def test_a_wrong_anticipation_with_low_confidence_costs_nothing():
    base = household("lama-cost-first", min_confidence=0)
    routine = ["collect_cleaning_supplies", "set_up_laptop"]
    myopic = run_episode(base, routine, [], anticipate=False, seed=1)
    wrong = dataclasses.replace(base, anticipator=Scripted(["dust_surfaces"], [0.1]))
    record = run_episode(wrong, routine, [], anticipate=True, seed=1)
    assert record["anticipations"][0]["wrong"] == ["dust_surfaces"]
    assert record["plans"][0]["guard"]["winner"] == "alone"
    assert not any(s["action"].startswith("(dust-surface") for s in record["trace"])
    assert record["execution_time"] == myopic["execution_time"]
    # believed (confidence 1), the same wrong anticipation is acted on and its effort is paid
    believed = run_episode(dataclasses.replace(base, anticipator=Scripted(["dust_surfaces"], [1.0])), routine, [],
                           anticipate=True, seed=1)
    assert any(s["action"].startswith("(dust-surface") for s in believed["trace"])
    assert believed["execution_time"] > myopic["execution_time"]


def test_default_confidence_stands_in_when_the_anticipator_gives_none():
    setup = household("lama-cost-first", default_confidence=0.05, min_confidence=0)
    silent = dataclasses.replace(setup, anticipator=Scripted([CHEAPER_JOINTLY[1]]))
    record = run_episode(silent, CHEAPER_JOINTLY, [], anticipate=True, seed=1)
    assert record["anticipations"][0]["confidence"] is None
    assert record["plans"][0]["guard"]["confidence"] == [0.05]
    assert record["plans"][0]["guard"]["winner"] == "alone"


def test_tasks_below_min_confidence_are_not_planned_for():
    base = household("lama-cost-first", horizon=2)  # episode.min_confidence 0.4, the default
    sure_then_unsure = Scripted([CHEAPER_JOINTLY[1], "set_up_laptop"], [0.9, 0.2])  # 0.9, then 0.9 x 0.2 = 0.18
    record = run_episode(dataclasses.replace(base, anticipator=sure_then_unsure), CHEAPER_JOINTLY, [],
                         anticipate=True, seed=1)
    first = record["plans"][0]
    assert first["guard"]["left_out"] == ["set_up_laptop"]
    assert first["guard"]["winner"] == "joint" and first["tasks"] == CHEAPER_JOINTLY
    assert not any(t == "set_up_laptop" for p in record["plans"] for t in p["tasks"])
    assert not any(s["action"].startswith("(set-up") for s in record["trace"])
    # a first anticipation below the threshold: the current task alone, one planner call, as the myopic agent
    unsure = Scripted([CHEAPER_JOINTLY[1]], [0.3])
    alone = run_episode(dataclasses.replace(base, anticipator=unsure), CHEAPER_JOINTLY[:1], [], anticipate=True, seed=1)
    myopic = run_episode(base, CHEAPER_JOINTLY[:1], [], anticipate=False, seed=1)
    assert alone["plans"][0]["guard"] == {**alone["plans"][0]["guard"], "left_out": [CHEAPER_JOINTLY[1]], "winner": "alone"}
    assert alone["planner_calls"] == myopic["planner_calls"] == 1
    assert alone["execution_time"] == myopic["execution_time"]


def test_the_receding_agent_keeps_the_rest_of_its_plan_unless_a_new_one_pays_more():
    # the first call plans the supplies, the dusting and the vacuuming jointly (a trip saved)
    # and carries it out up to the supplies' goal; at the next task the rest of that plan is
    # the `kept` candidate beside the new plans from where the agent is, and it wins: planned
    # anew from there, the dusting and vacuuming save nothing over doing them one by one
    routine = [*CHEAPER_JOINTLY, "vacuum_floors"]
    record = run_episode(household("lama-cost-first", horizon=2, strategy="receding"), routine, [], anticipate=True, seed=1)
    chunk = run_episode(household("lama-cost-first", horizon=2), routine, [], anticipate=True, seed=1)
    myopic = run_episode(household("lama-cost-first"), routine, [], anticipate=False, seed=1)
    assert record["status"] == chunk["status"] == myopic["status"] == "ok"
    first, second = record["plans"][0], record["plans"][1]
    assert first["guard"]["winner"] == "joint" and first["tasks"] == routine
    carried = [s["action"] for s in record["trace"] if s["task"] == routine[0]]
    rest = first["steps"][len(carried):]
    assert carried == first["steps"][:len(carried)] and rest
    guard = second["guard"]
    assert second["task"] == routine[1] and guard["winner"] == "kept"
    assert guard["gain"]["kept"] > max(guard["gain"]["joint"], guard["gain"]["sequential"])
    assert second["steps"] == rest and guard["kept"]["cost"] == second["cost"] == first["cost"] - sum(
        s["duration"] for s in record["trace"] if s["task"] == routine[0])
    # so the receding agent pays what the chunk agent pays for the joint plan, less than the myopic one
    assert record["execution_time"] == chunk["execution_time"] == first["cost"] < myopic["execution_time"]
