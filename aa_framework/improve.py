"""Making a plan cheaper after the search: replanning windows of it.

A planner's best plan is often good in its large structure and wasteful in parts (a detour,
an object picked up twice, two trips where one would do). :func:`improve` takes a valid plan
and, for a window of consecutive steps ``i..j-1``, asks the planner for a cheaper way from
the state before step ``i`` to *what the rest of the plan needs* at step ``j``; a cheaper
window found is spliced in, and the windows move on until a whole pass finds nothing or the
time is up. The result is a valid plan at most as dear as the one given.

What the rest of the plan needs at step ``j`` (:func:`needs`) is found by replaying the
suffix ``j..n`` and the goal test in this project's simulator (:mod:`aa_framework.simulation`)
while recording every atom that a precondition, a conditional effect's condition or the goal
reads, unless a step of the suffix changed it before: any state that agrees with the plan's
state at ``j`` on those atoms runs the suffix the same way and ends in the goal. So the
window's goal is weaker than the whole state at ``j``: the window may leave things where the
rest does not care, or do the same work in another order. (In the household domain a window
spanning two tasks can interleave their trips.)

It works for any PDDL that the simulator runs (typing, negative and disjunctive
preconditions, quantifiers, conditional effects, action costs), with any planner: the window
problems are ordinary PDDL problems with the plan's objects and static numbers, an :init that
is the state before the window and a :goal that is a conjunction of literals, bounded by the
window's cost (``PlanningProblem.bound``). The fast-downward plugin runs it after its search
(option ``improve``); benchmarks/improve.py measures it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable

from .model import PlanningProblem, PlanResult, PlanStep
from .pddl import write_problem
from .planning import checked
from .simulation import StepError, World

Solve = Callable[[PlanningProblem, float], PlanResult]


class _Reads:
    """A state that records which atoms are looked up in it (duck-types the frozenset that
    :meth:`World.holds` tests with ``in``)."""

    def __init__(self, facts: frozenset[str]):
        self.facts = facts
        self.read: set[str] = set()

    def __contains__(self, atom: str) -> bool:
        self.read.add(atom)
        return atom in self.facts


def _step(world: World, facts: frozenset[str], step: PlanStep) -> tuple[frozenset[str], set[str]]:
    """The state after ``step`` and the atoms its precondition and conditions read."""
    probe = _Reads(facts)
    action, b = world.check(step, probe)
    adds: set[str] = set()
    dels: set[str] = set()
    world._effect(action.effect, probe, b, adds, dels)
    return frozenset((facts - dels) | adds), probe.read


def states(world: World, init: frozenset[str], steps: list[PlanStep]) -> tuple[list[frozenset[str]], list[set[str]]]:
    """The states before each step and after the last (``n + 1``), and each step's reads."""
    out, reads = [init], []
    for s in steps:
        nxt, r = _step(world, out[-1], s)
        out.append(nxt)
        reads.append(r)
    return out, reads


def needs(world: World, goal_expr: list, facts: list[frozenset[str]], reads: list[set[str]]) -> list[set[str]]:
    """For each position ``j`` (0..n), the atoms whose values at ``j`` decide that the steps
    ``j..n-1`` run and end in the goal (see the module's text)."""
    probe = _Reads(facts[-1])
    world.holds(goal_expr, probe, {})
    need = [set() for _ in facts]
    need[-1] = set(probe.read)
    for j in range(len(reads) - 1, -1, -1):
        changed = facts[j] ^ facts[j + 1]
        need[j] = reads[j] | (need[j + 1] - changed)
    return need


def window_goal(facts: frozenset[str], need: set[str]) -> str:
    """The window's goal: each needed atom as it is at the window's end."""
    lits = [a if a in facts else f"(not {a})" for a in sorted(need)]
    return "(and " + " ".join(lits) + ")" if lits else "(and)"


@dataclass
class Improvement:
    """What :func:`improve` did: the plan's cost before and after, the windows tried and
    improved, and the seconds it took."""

    before: float
    after: float
    windows: int = 0
    improved: int = 0
    seconds: float = 0.0
    passes: int = 0
    notes: list[str] = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"before": self.before, "after": self.after, "windows": self.windows, "improved": self.improved,
                "seconds": round(self.seconds, 3), "passes": self.passes}


def improve(problem: PlanningProblem, steps: list[PlanStep], solve: Solve, time_limit: float, *,
            window: int = 24, window_limit: float = 5.0) -> tuple[list[PlanStep], Improvement]:
    """A plan at most as dear as ``steps`` (valid for ``problem``), found by replanning windows
    of ``window`` steps (half-overlapping) with ``solve(window_problem, seconds)`` within
    ``time_limit`` seconds; each window gets at most ``window_limit`` of them. Passes repeat
    while one improves the plan."""
    start = time.monotonic()
    pair = checked(problem)
    p = pair.problem
    world = World(problem.domain, where=problem.domain_path or "domain.pddl", objects=p.objects, numeric=p.numeric)
    init, goal_expr = frozenset(p.init), p.goal_expr
    plan = list(steps)
    costs = [world.cost(s) for s in plan]
    facts, reads = states(world, init, plan)
    need = needs(world, goal_expr, facts, reads)  # the states and needs change only with the plan
    report = Improvement(before=sum(costs), after=sum(costs))
    stride = max(1, window // 2)
    improved_in_pass, out_of_time = True, False
    while improved_in_pass and not out_of_time:
        improved_in_pass = False
        report.passes += 1
        i = 0
        while i < len(plan):
            left = time_limit - (time.monotonic() - start)
            if left <= 0.05:
                report.notes.append("time limit")
                out_of_time = True
                break
            j = min(len(plan), i + window)
            old = sum(costs[i:j])
            if old <= 0:
                i += stride
                continue
            text = write_problem(p.domain, p.objects, facts[i], [], numeric=p.numeric,
                                 name="window", goal_text=window_goal(facts[j], need[j]))
            sub = problem.model_copy(update={"problem": text, "soft_goals": [], "bound": old, "problem_path": None,
                                             "name": f"{problem.name}-window"})
            report.windows += 1
            result = solve(sub, min(window_limit, left))
            if result.solved and result.cost is not None and result.cost < old - 1e-9:
                candidate = plan[:i] + list(result.steps) + plan[j:]
                try:
                    check, check_reads = states(world, init, candidate)
                except StepError as exc:  # cannot happen by construction; keep the old plan if it does
                    report.notes.append(f"window {i}..{j}: spliced plan breaks: {exc}")
                else:
                    if world.holds(goal_expr, check[-1], {}):
                        plan, facts, reads = candidate, check, check_reads
                        need = needs(world, goal_expr, facts, reads)
                        costs = [world.cost(s) for s in plan]
                        report.improved += 1
                        improved_in_pass = True
            i += stride
    report.after = sum(costs)
    report.seconds = time.monotonic() - start
    return plan, report


def cheaper(problem: PlanningProblem, steps: list[PlanStep], solve: Solve, seconds: float, *,
            window: int = 24) -> tuple[list[PlanStep] | None, float | None, Improvement]:
    """:func:`improve` with ``seconds`` (a quarter of them at most a window), the result
    validated by :func:`aa_framework.planning.validate`: (its steps with their costs, its cost,
    the report) when it is valid and cheaper than ``steps``, else (None, None, the report)."""
    from .planning import validate

    new, report = improve(problem, steps, solve, seconds, window=window, window_limit=max(1.0, seconds / 4))
    v = validate(problem, new) if report.after < report.before else None
    if v is None or not v.valid or v.cost is None or v.cost >= report.before:
        return None, None, report
    return v.steps_with_costs(new), v.cost, report
