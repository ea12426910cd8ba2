"""The guarded joint plan: a joint plan runs only when it pays.

The act loop (:mod:`aa_framework.episode`) calls :func:`guarded` for every joint planning
call with hard goals (``episode.guard: true``, the default). Candidates, all planned from
the state the agent is in:

- ``alone``: the current task planned alone (what the myopic agent would do now);
- ``sequential``: the incumbent, the tasks planned one after another, each from the state
  the previous plan leaves (what the myopic agent would do for them all);
- ``grouped``: the tasks in consecutive groups of at most ``episode.groups``, each group
  planned jointly from the state the previous one leaves; for each prefix of the tasks, the
  cheapest such plan (dynamic programming over the task order). Small joint problems are
  where a planner's plans are good; they are planned first, with at most half of what is
  left of the call's budget;
- ``by_activity`` (``episode.by_activity``, on by default): the tasks with each activity's
  tasks together (:func:`activity_groups`), in consecutive groups as above (the
  activities in the order they first come, or with ``episode.activity_orders: every`` in
  every order), and each activity's tasks as one joint group with the activities in every
  order (:meth:`Call.activities_whole`); the cheapest of these, for all the tasks (a day
  interleaves activities, and one activity's tasks share rooms and things); within the
  same half;
- ``kept`` (``strategy: receding`` only): the last plan's steps that were not carried out
  (it ran only up to the previous task's goal), when they still run from this state, then
  the tasks they do not do, one after another (:meth:`Call.kept`); without it a receding
  agent would throw away a good joint plan for a worse one at the next task;
- ``rolling`` (``episode.rolling`` tasks a window, 3 by default, off with 0; only when there
  are more tasks than that): the tasks as a receding agent would do them, within the call:
  each task planned jointly with the next few from the state the steps so far leave, that
  plan carried out up to the task's goal (:meth:`Call.rolling`); each window a planner call
  with the planner's time limit, not counted in the joint search's budget;
- ``merged`` (``episode.merge`` seconds, off by default): the incumbent with windows of its
  steps replanned (:func:`aa_framework.improve.cheaper`), so that a window across a task's
  end may merge two tasks' trips (:meth:`Call.merged`);
- ``joint``: all the tasks planned as one joint goal, with the rest of the call's budget and
  the cheapest of the incumbent, ``kept``, ``rolling`` and ``merged`` as the problem's
  ``bound``;
- the portfolio's planners (``episode.portfolio``, none by default; e.g. ``lpg``, local
  search): the same joint goal, ``episode.portfolio_time`` seconds each, one after another
  after ``joint``; each a candidate named by its plugin (the main planner's plan wins a tie).

The plan kept is the one of highest expected gain over ``alone`` (:meth:`Call.gain`): for a
plan that does the current task and the anticipated tasks 1..j-1 at cost C,
``sum(p_i c_i) - (C - c_0)``, the later work it saves (c_i: task i's cost in the incumbent,
p_i: the probability that the anticipation is right up to task i, the product of the
confidences so far) minus what it costs now beyond the current task (c_0). With perfect
confidence that is the incumbent's cost minus the plan's: a plan is kept only when it is
cheaper than the same tasks one by one. When nothing pays, ``episode.guard_fallback`` says
what runs: the current task alone (``current``) or the incumbent (``sequential``).

Anticipated tasks whose probability (that product) is below ``episode.min_confidence`` are
left out before anything is planned: the little they could save is not worth the planning
time (the record keeps them under ``guard.left_out``). The call's plan record gets every
candidate's cost, the joint search's status and time, the gains and the ``winner`` under
``guard`` (docs/episodes.md, "The guarded joint plan").
"""

from __future__ import annotations

import itertools
import math
import time as _time
from typing import Any

from .model import PlanResult, PlanStep, State

MAX_ACTIVITIES = 3  # the by_activity candidate tries every order of at most this many activities

# a plan of some of the tasks in groups: cost, the state it leaves, the group sizes, the steps
Grouping = tuple[float, frozenset[str], list[int], list[PlanStep]]


def guarded(episode: Any, tid: str, extra: list[str], confidence: list[float]) -> PlanResult | None:
    """The plan to run for the current task ``tid`` with the anticipated tasks ``extra``
    (their ``confidence``, one per task), recorded in ``episode``'s plans; None: no plan.
    ``episode`` is the act loop's :class:`aa_framework.episode.Episode`: its state, planner
    calls (``solve``), world and plan records."""
    return Call(episode, tid, extra, confidence).run()


def activity_groups(lib: Any, tasks: list[str]) -> list[list[str]]:
    """``tasks`` by activity (``lib``, the task library, says each task's): one list per
    activity, in the order the activities first come, each with its tasks in their own order
    (a task of no activity is a list of its own); the first task's activity first."""
    groups: dict[str, list[str]] = {}
    for t in tasks:
        groups.setdefault(lib.get(t).activity or f"\0{t}", []).append(t)
    return list(groups.values())


class Call:
    """One guarded planning call: its candidates, their gains, and the choice."""

    def __init__(self, episode: Any, tid: str, extra: list[str], confidence: list[float]):
        self.e, self.ep, self.tid = episode, episode.ep, tid
        p, run = [], 1.0
        for c in confidence:
            run *= c
            p.append(run)
        keep = next((i for i, x in enumerate(p) if x < self.ep.min_confidence), len(p))
        self.left_out, extra = extra[keep:], extra[:keep]
        self.confidence, self.p = confidence[:keep], p[:keep]
        self.budget = episode.setup.time_limit(1 + len(extra))
        self.t0, self.spent = _time.perf_counter(), episode.planning_time
        self.tasks = [tid, *extra]
        self.n = len(self.tasks)
        self.failures: list[PlanResult] = []
        self.made: dict[tuple, tuple[PlanResult | None, frozenset[str]]] = {}  # (facts, group) -> a plan found in this call
        self.until = 0.0  # when the groups' half of the budget ends
        self.costs: list[float] = []  # the incumbent's, task by task

    def holds(self, tasks: list[str], facts: frozenset[str]) -> bool:
        return all(set(self.e.goal(t)) <= facts for t in tasks)

    # ------------------------------------------------------------------ planning pieces
    def plan_group(self, facts: frozenset[str], group: list[str], bound: float | None = None,
                   limit: float | None = None) -> tuple[PlanResult | None, frozenset[str]]:
        """A plan for ``group`` from ``facts`` and the state it leaves (None: no plan); a group
        planned from the same state earlier in this call is not planned again."""
        if self.holds(group, facts):
            return PlanResult(status="solved", steps=[], cost=0.0), facts
        key = (facts, tuple(group))
        if bound is None and key in self.made:
            return self.made[key]
        e = self.e
        r = e.solve(State(facts=facts), e.setup.domain.goal_of(group), [], len(group), bound=bound, limit=limit)
        if not r.solved:
            self.failures.append(r)
            return None, facts
        try:
            out = r, (e.world.run(facts, list(r.steps))[-1] if r.steps else facts)
        except Exception:  # the executor's world may differ from the planner's
            return None, facts
        if bound is None:
            self.made[key] = out
        return out

    def one_by_one(self, facts: frozenset[str], group: list[str]) -> tuple[list[PlanResult], frozenset[str]]:
        """Plans for ``group``'s tasks one after another from ``facts``, up to the first that
        fails, and the state they leave."""
        out = []
        for t in group:
            r, facts = self.plan_group(facts, [t])
            if r is None:
                break
            out.append(r)
        return out, facts

    def groups_of(self, order: list[str]) -> list[Grouping | None]:
        """For each prefix of ``order``, its cheapest plan in consecutive groups (dynamic
        programming), planned until the groups' half of the budget ends."""
        n = self.n
        best: list[Grouping | None] = [None] * (n + 1)
        best[0] = (0.0, self.e.state.facts, [], [])
        for j in range(1, n + 1):
            for g in range(1, min(self.ep.groups, j, n - 1) + 1):  # a group of all n: the joint call
                prev = best[j - g]
                left = self.until - _time.perf_counter()
                if prev is None or (g > 1 and left <= 0):
                    continue
                r, after = self.plan_group(prev[1], order[j - g:j],
                                           limit=None if g == 1 else min(left, self.e.setup.time_limit(g)))
                if r is None or not self.holds(order[:j], after):
                    continue
                if best[j] is None or prev[0] + r.cost < best[j][0]:
                    best[j] = (prev[0] + r.cost, after, prev[2] + [g], prev[3] + list(r.steps))
        return best

    def activities_whole(self, acts: list[list[str]]) -> list[tuple]:
        """Each activity's tasks (``acts``, from :func:`activity_groups`) planned as one joint
        group, the activities one after another in every order (at most
        :data:`MAX_ACTIVITIES` activities; a group's plan from a state is made once): (cost, the
        state it leaves, the group sizes, the steps, the task order) for each order that plans,
        until the groups' half of the budget ends. An order may put the current task after
        another activity's tasks, as a joint plan may."""
        if len(acts) < 2 or len(acts) > MAX_ACTIVITIES or all(len(a) == 1 for a in acts):
            return []
        tasks = [t for a in acts for t in a]
        made: dict[tuple, tuple] = {}
        out = []
        for perm in itertools.permutations(acts):
            facts, cost, steps = self.e.state.facts, 0.0, []
            for group in perm:
                key = (facts, tuple(group))
                if key not in made:
                    left = self.until - _time.perf_counter()
                    if left <= 0:
                        return out
                    made[key] = self.plan_group(facts, list(group), limit=min(left, self.e.setup.time_limit(len(group))))
                r, after = made[key]
                if r is None:
                    break
                facts, cost, steps = after, cost + r.cost, steps + list(r.steps)
            else:
                if self.holds(tasks, facts):
                    out.append((cost, facts, [len(g) for g in perm], steps, [t for g in perm for t in g]))
        return out

    def by_activity(self) -> tuple[tuple | None, int]:
        """The ``by_activity`` candidate, (cost, state, group sizes, steps, order) or None, and
        how many activity orders were planned in consecutive groups."""
        by_activity, orders_grouped = None, 0
        tasks, n = self.tasks, self.n
        # the tasks with each activity's tasks together (tasks of one activity share rooms and
        # things, and a day interleaves activities), and each activity's tasks as one group, the
        # activities in every order: candidates for all the tasks only (a prefix of such an
        # order is not a prefix of the tasks)
        acts = activity_groups(self.e.lib, tasks)
        orders = ([acts] if self.ep.activity_orders == "first" or len(acts) > MAX_ACTIVITIES
                  else list(itertools.permutations(acts)))
        for perm in orders:
            order = [t for a in perm for t in a]
            if order != tasks and self.ep.groups > 1:
                orders_grouped += 1
                dp = self.groups_of(order)[n]
                if dp is not None and (by_activity is None or dp[0] < by_activity[0]):
                    by_activity = (*dp, order)
        for c in self.activities_whole(acts):
            if by_activity is None or c[0] < by_activity[0]:
                by_activity = c
        return by_activity, orders_grouped

    def rolling(self) -> PlanResult | None:
        """The tasks as a receding agent would do them within this call: each task planned
        jointly with the next ``episode.rolling - 1`` from the state the steps so far leave,
        that plan carried out up to the task's goal (a window that does not plan in time: the
        task alone). None when a task does not plan at all or the tasks' goals do not all hold
        at the end."""
        tasks, world = self.tasks, self.e.world
        facts, steps = self.e.state.facts, []
        for i, t in enumerate(tasks):
            if self.holds(tasks[:i + 1], facts):
                continue
            window = tasks[i:i + self.ep.rolling]
            r, _ = self.plan_group(facts, window)
            if r is None and len(window) > 1:  # the window did not plan in time: the task alone
                r, _ = self.plan_group(facts, [t])
            if r is None:
                return None
            planned = list(r.steps)
            cut = world.first_achieving(facts, planned, self.e.goal(t))
            if cut is None:
                return None
            part = planned[:cut]
            if part:
                facts = world.run(facts, part)[-1]
            steps += part
        if not self.holds(tasks, facts):
            return None
        return PlanResult(status="solved", steps=steps, cost=sum(s.cost for s in steps),
                          message=f"each task with the next {self.ep.rolling - 1}, up to its goal")

    def kept(self) -> PlanResult | None:
        """Receding: the last plan's steps not carried out, when they still run from this state
        and do the first of the tasks, then the tasks they do not do, one after another (the
        receding agent keeps its plan unless a new one pays more). None when there is no such
        rest, or it no longer runs. Either way the episode's rest is used up."""
        e, tasks = self.e, self.tasks
        rest, e._rest = e._rest, None
        if not rest:
            return None
        try:
            facts = e.world.run(e.state.facts, rest)[-1]
        except Exception:  # the state is not the one the plan expected
            return None
        done = 0
        while done < len(tasks) and self.holds(tasks[:done + 1], facts):
            done += 1
        if done == 0:
            return None
        tail, facts = self.one_by_one(facts, tasks[done:])
        if len(tail) < len(tasks) - done or not self.holds(tasks, facts):
            return None
        steps = [*rest, *(s for r in tail for s in r.steps)]
        cost = sum(s.cost for s in rest) + sum(r.cost for r in tail)
        return PlanResult(status="solved", steps=steps, cost=cost, message="the last plan, kept")

    def merged(self, pieces: list[PlanResult]) -> PlanResult | None:
        """The tasks one after another (``pieces``) with windows of that plan replanned by the
        planner (:func:`aa_framework.improve.cheaper`, ``episode.merge`` seconds at most): a
        window across a task's end may merge two tasks' trips. None when no window got cheaper."""
        from .improve import cheaper

        e = self.e
        t0 = _time.perf_counter()
        steps = [s for r in pieces for s in r.steps]
        problem = e.setup.domain.problem(e.setup.scene, e.state, e.setup.domain.goal_of(self.tasks))
        try:
            new, cost, report = cheaper(problem, steps, e.setup.planner.solve, self.ep.merge)
        except Exception:  # a domain the project's simulator cannot replay: no such candidate
            new = None
        seconds = _time.perf_counter() - t0
        e.planning_time += seconds
        if new is None:
            return None
        return PlanResult(status="solved", steps=new, cost=cost, planning_time=seconds,
                          message=f"the tasks one by one, windows replanned: {report.before:g} -> {cost:g}")

    def gain(self, cost: float, covered: int) -> float:
        """The expected gain over ``alone`` of a plan of the first ``covered`` tasks at ``cost``;
        tasks the incumbent could not plan (it stopped at the first that failed) are credited
        nothing."""
        p, costs = self.p, self.costs
        return sum(p[i - 1] * costs[i] for i in range(1, min(covered, len(costs)))) - (cost - costs[0])

    # ------------------------------------------------------------------ the call
    def run(self) -> PlanResult | None:
        e, ep, tid, tasks, n = self.e, self.ep, self.tid, self.tasks, self.n
        gain = self.gain
        # the incumbent: one task after another
        pieces, facts = self.one_by_one(e.state.facts, tasks)
        seq_planning = e.planning_time - self.spent
        self.costs = costs = [r.cost for r in pieces]
        # a chunk only when every task's goal still holds at its end (a later task may undo an
        # earlier one's goal: then only the current task alone is an option)
        complete = len(pieces) == n and self.holds(tasks, facts)
        seq_cost = sum(costs) if complete else None
        sequential = {"cost": seq_cost, "costs": costs, "tasks": tasks[:len(pieces)], "planning_time": seq_planning}
        kept = self.kept() if n > 1 and complete else None
        merged = self.merged(pieces) if n > 1 and complete and ep.merge > 0 else None
        if n == 1:  # every anticipated task left out: the current task alone, as the myopic agent
            result = pieces[0] if pieces else self.failures[-1]
            entry = e._entry(tid, tasks, result, [])
            entry["guard"] = {"sequential": sequential, "confidence": [], "left_out": self.left_out,
                              "winner": "alone" if pieces else None}
            return result if pieces else None
        # consecutive groups, the cheapest per prefix: small joint problems, mostly planned in a
        # second or two; they may use half of what is left of the call's budget
        self.until = self.t0 + self.budget - 0.5 * (self.budget - (_time.perf_counter() - self.t0))
        best: list = [None] * (n + 1)
        by_activity, orders_grouped = None, 0
        if len(pieces) == n and ep.groups > 1:
            best = self.groups_of(tasks)
        if len(pieces) == n and ep.by_activity:
            by_activity, orders_grouped = self.by_activity()
        # each task with the next few, as a receding agent would (each window a planner call of its own)
        rolling_start = _time.perf_counter()
        rolling = (self.rolling()  # a window of all the tasks would be the joint problem
                   if len(pieces) == n and 1 < ep.rolling < n else None)
        rolling_time = _time.perf_counter() - rolling_start  # beyond the call's budget
        # all the tasks jointly, with the rest of the budget
        bound = min([seq_cost] + [c.cost for c in (kept, merged, rolling) if c is not None])
        joint = e.solve(e.state, e.setup.domain.goal_of(tasks), [], n, bound=bound,
                        limit=max(self.budget - (_time.perf_counter() - self.t0 - rolling_time), 0.25 * self.budget))
        # the portfolio's planners on the same joint goal, portfolio_time seconds each
        portfolio: dict[str, PlanResult] = {}
        for name, planner in e.setup.portfolio:
            known = [c for c in (bound, joint.cost, *(r.cost for r in portfolio.values())) if c is not None]
            portfolio[name] = e.solve(e.state, e.setup.domain.goal_of(tasks), [], n, bound=min(known, default=None),
                                      limit=ep.portfolio_time, planner=(name, planner))

        options: dict[str, tuple[float, int, PlanResult]] = {}  # name -> (gain, tasks covered, plan)
        if pieces:
            options["alone"] = (0.0, 1, pieces[0])
        if complete:
            steps = [s for r in pieces for s in r.steps]
            options["sequential"] = (gain(seq_cost, n), n, PlanResult(status="solved", steps=steps, cost=seq_cost))
        grouped = [(gain(b[0], j), j, b) for j, b in enumerate(best) if j >= 2 and b is not None and pieces
                   and any(g > 1 for g in b[2])]
        if grouped:
            g_gain, j, b = max(grouped, key=lambda x: (x[0], x[1]))
            options["grouped"] = (g_gain, j, PlanResult(status="solved", steps=b[3], cost=b[0]))
        if by_activity is not None and complete:
            options["by_activity"] = (gain(by_activity[0], n), n, PlanResult(status="solved", steps=by_activity[3],
                                                                              cost=by_activity[0]))
        if rolling is not None:
            options["rolling"] = (gain(rolling.cost, n), n, rolling)
        if kept is not None:
            options["kept"] = (gain(kept.cost, n), n, kept)
        if merged is not None:
            options["merged"] = (gain(merged.cost, n), n, merged)
        if joint.solved:
            options["joint"] = (gain(joint.cost, n) if pieces else math.inf, n, joint)
        for name, r in portfolio.items():
            if r.solved:
                options[name] = (gain(r.cost, n) if pieces else math.inf, n, r)
        record = {
            "sequential": sequential,
            **({"kept": {"cost": kept.cost, "length": kept.length}} if kept is not None else {}),
            **({"rolling": {"cost": rolling.cost, "length": rolling.length}} if rolling is not None else {}),
            **({"merged": {"cost": merged.cost, "length": merged.length, "planning_time": merged.planning_time}}
               if merged is not None else {}),
            "joint": {"status": joint.status.value, "cost": joint.cost, "planning_time": joint.planning_time,
                      "message": joint.message},
            **({"portfolio": {name: {"status": r.status.value, "cost": r.cost, "planning_time": r.planning_time,
                                     "message": r.message} for name, r in portfolio.items()}} if portfolio else {}),
            "grouped": {str(j): {"cost": b[0], "groups": b[2]} for j, b in enumerate(best) if j >= 1 and b is not None},
            **({"by_activity": {"order": by_activity[4], "cost": by_activity[0], "groups": by_activity[2],
                                "orders_grouped": orders_grouped}}
               if by_activity is not None else {}),
            "confidence": self.confidence, "gain": {k: v[0] for k, v in options.items()},
            **({"left_out": self.left_out} if self.left_out else {}),
        }
        if not options:
            entry = e._entry(tid, tasks, joint, [])
            entry["guard"] = {**record, "winner": None}
            return None
        prefer = "sequential" if ep.guard_fallback == "sequential" and "sequential" in options else "alone"
        winner = prefer if prefer in options else next(iter(options))
        doing_more = ("kept", "merged", "rolling", "joint", "grouped", "by_activity", *portfolio)
        for name in doing_more:  # a plan that does more only when it strictly pays more
            if name in options and options[name][0] > options[winner][0]:
                winner = name
        if winner not in doing_more and "sequential" in options and options["sequential"][0] > options[winner][0]:
            winner = "sequential"
        _, covered, result = options[winner]
        if winner == "grouped":
            groups = best[covered][2]
            result = result.model_copy(update={"message": f"the tasks in groups of {groups}"})
            record["groups"] = groups
        elif winner == "by_activity":
            result = result.model_copy(update={
                "message": f"the tasks by activity, {' '.join(by_activity[4])}, in groups of {by_activity[2]}"})
            record["groups"] = by_activity[2]
        result = result.model_copy(update={
            "planning_time": e.planning_time - self.spent, "engine": result.engine or joint.engine,
            "configuration": result.configuration or joint.configuration})
        entry = e._entry(tid, tasks[:covered], result, [])
        entry["guard"] = {**record, "winner": winner}
        return result
