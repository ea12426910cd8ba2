"""One day in the house: the act loop.

Today's routine arrives one task at a time. The **myopic** agent plans and executes each
task alone from the state it is in. The **anticipating** agent, on each new task, asks
its anticipator for the next ``horizon`` tasks, plans the current task jointly with them
(as hard goals, or as soft goals the planner may drop), and executes:

- ``strategy: chunk`` (the paper) executes the whole joint plan;
- ``strategy: receding`` executes the plan only until the current task's goal holds,
  then takes the next task, re-anticipates with what is now known, and replans.

A task whose goal already holds when it arrives costs nothing; effort spent on an
anticipation that proves wrong is part of the execution time, and the record counts
such anticipations. A failed step (a precondition that does not hold, injected noise)
makes the agent replan from the real state, at most ``max_replans`` times per task.

Interruptions (config ``interruptions:`` or a prompt typed into the progress callback)
stop the agent after a step, at a consistent state; it takes the revised task list
(given, or asked of the anticipator with the prompt as context and the state), replaces
the rest of the routine with it, replans from where it is and continues.

:func:`run_episode` returns a JSON-able record. Its headline keys:

``status``            ``ok`` (every task's goal held when it was finished), ``failed``, or ``error``
                      (a fault stopped the episode: see ``error``)
``execution_time``    domain seconds, the sum of the executed (and failed) steps' durations
``plan_length``       executed steps that succeeded
``planning_time``     wall-clock seconds in the planner, all calls
``tasks_done`` / ``tasks_total``  (tasks cut short by an interruption are ``tasks_interrupted``)
``tasks``             per task: goal, status, the plans made for it, steps and time spent
``plans``             every planner call: goals, status, cost, steps, planning time
``trace``             every executed step: task, action, start, duration, ok, error
``anticipations``     each answer with what really came next (``correct``, ``in_next``)
``interruptions``     prompt, revised tasks, plans before and after
``final_check``       task id -> does its goal hold in the final state
``graph_check``       (executors that keep a world of their own, e.g. VirtualHome) task id -> did
                      that world agree with the task's goal atoms it could check

Executors mark a failure that replanning cannot fix (an action they do not know, bad
arguments) with ``ExecutionResult.details["fault"]``; the task then fails at once.
"""

from __future__ import annotations

import math
import time as _time
import zlib
from collections import deque
from typing import Any, Callable

from . import guard
from .config import Interruption
from .errors import AAError
from .model import AnticipationRequest, ExecutionResult, PlanResult, PlanStep, SoftGoal, State
from .world import AnticipationFailed, Environment

DONE = ("done", "already-done")


def _seed(*parts: Any) -> int:
    return zlib.crc32(":".join(map(str, parts)).encode())


def _err(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    if isinstance(exc, AAError):
        return text
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _probability(value: Any) -> float | None:
    """A confidence as a probability in [0, 1] (None when it is not a number)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return min(1.0, max(0.0, v)) if math.isfinite(v) else None


class _Stop(Exception):
    """A fault that ends the episode (the record keeps everything done so far)."""


class Episode:
    def __init__(self, setup, routine, history, *, anticipate, seed, interruptions=(), progress=None):
        self.setup = setup
        self.cfg = setup.config
        self.ep = setup.config.episode
        self.lib = setup.library
        self.routine = list(routine)
        self.history = [list(d) for d in history]
        self.horizon = setup.config.anticipator.horizon if anticipate else 0
        self.mode = "anticipating" if self.horizon > 0 else "myopic"
        self.seed = seed
        self.progress = progress
        given = [i if isinstance(i, Interruption) else Interruption.model_validate(i) for i in interruptions]
        # after so many steps (each agent's own), or after so many of the day's tasks (the same
        # point of the day for both agents); each kind in its order
        self.pending_interruptions = sorted((i for i in given if i.after_step is not None), key=lambda i: i.after_step)
        self.pending_at_tasks = sorted((i for i in given if i.after_task is not None), key=lambda i: i.after_task)
        self.state: State = setup.scene.state()
        self.time = 0.0
        self.steps = 0
        self.calls = 0
        self.tasks: list[dict] = []
        self.plans: list[dict] = []
        self.trace: list[dict] = []
        self.anticipations: list[dict] = []
        self.interruptions: list[dict] = []
        self.notes: list[str] = []
        self.checked: dict[str, bool] = {}  # atom -> does the executor's own world agree (VirtualHome)
        self.error: str | None = None
        self.planning_time = 0.0
        self.planner_calls = 0
        self._solved: dict[tuple, PlanResult] = {}  # single-task problems already planned
        self.replans = 0
        self._world = None
        self._due: Interruption | None = None
        self._after: dict | None = None  # the interruption waiting for its plan_after
        self._rest: list[PlanStep] | None = None  # receding: the last plan's steps not carried out
        self.total = len(self.routine)

    # ------------------------------------------------------------------ helpers
    @property
    def world(self):
        if self._world is None:
            from .simulation import World

            self._world = World(self.setup.domain.pddl(), self.setup.scene)
        return self._world

    def goal(self, tid: str) -> list[str]:
        return self.lib.get(tid).goal

    def _tell(self, task_no: int, action: str, now: float | None = None, event: str = "step") -> str | None:
        if self.progress is None:
            return None
        info = {"task": task_no, "tasks": self.total, "action": action,
                "time": self.time if now is None else now, "mode": self.mode, "event": event}
        try:
            answer = self.progress(info)
        except Exception as exc:  # a broken progress display must not end the episode
            self.notes.append(f"progress callback raised {_err(exc)}; progress off")
            self.progress = None
            return None
        return answer if isinstance(answer, str) and answer.strip() else None

    # ------------------------------------------------------------------ anticipating
    def _ask(self, request: AnticipationRequest) -> tuple[Any, str | None, str | None]:
        """The anticipator's answer, the fallback's when it fails; (answer, fallback note, error)."""
        try:
            return self.setup.anticipator.anticipate(request), None, None
        except Exception as exc:
            why = _err(exc)
            kind = "gave up" if isinstance(exc, AnticipationFailed) else "raised"
            note = f"{self.cfg.anticipator.plugin} {kind}: {why}"
            if self.setup.fallback is None:
                return None, None, note
            try:
                answer = self.setup.fallback.anticipate(request)
            except Exception as exc2:
                return None, None, f"{note}; fallback {self.cfg.anticipator.fallback} raised {_err(exc2)}"
            return answer, f"{self.cfg.anticipator.fallback} ({note})", None

    def anticipate(self, observed: list[str], pending: deque) -> tuple[list[str], list[float]]:
        """The anticipated tasks to plan with the current one, and their confidences."""
        current = observed[-1]
        request = AnticipationRequest(
            observed=list(observed), horizon=self.horizon, tasks=self.lib, history=self.history,
            context=self.cfg.context, state=self.state, seed=_seed(self.seed, "anticipate", len(observed)),
            future=list(pending),
        )
        answer, fallback, error = self._ask(request)
        raw = list(answer.tasks) if answer is not None else []
        given = list(answer.confidence or []) if answer is not None else []
        if len(given) != len(raw):
            given = []  # not aligned with the tasks: as if the anticipator gave none
        used: list[str] = []
        confidence: list[float | None] = []
        unknown = [t for t in raw if t not in self.lib]
        for j, t in enumerate(raw):
            if t in self.lib and t != current and t not in used and len(used) < self.horizon:
                used.append(t)
                confidence.append(_probability(given[j]) if given else None)
        planned = used  # also those whose goal holds now: the joint plan must keep them
        true_next = list(pending)[: self.horizon]
        rest = set(pending)
        self.anticipations.append({
            "at_task": len(self.tasks) - 1,
            "observed": list(observed),
            "anticipated": used,
            "planned": planned,
            "true_next": true_next,
            "confidence": confidence if given else None,
            "correct": [i < len(true_next) and t == true_next[i] for i, t in enumerate(used)],
            "in_next": [t in true_next for t in used],
            "wrong": [t for t in used if t not in rest],
            "unknown": unknown,
            "hallucinated": list(answer.hallucinated) if answer is not None else [],
            "fallback": fallback or (answer.fallback if answer is not None else None),
            "error": error,
            "usage": dict(answer.usage) if answer is not None else {},
        })
        if error:
            self.notes.append(f"task {current}: no anticipation ({error}); planned it alone")
        default = self.ep.default_confidence
        return planned, [default if c is None else c for c in confidence]

    # ------------------------------------------------------------------ planning
    def solve(self, state: State, goals: list[str], soft_goals: list[SoftGoal], tasks: int,
              bound: float | None = None, limit: float | None = None, planner: tuple[str, Any] | None = None) -> PlanResult:
        """One planner call from ``state`` (counted, timed; single-task plans are reused within
        the episode when the same problem comes again). ``planner``: one of the portfolio's
        (name, planner) instead of the config's planner."""
        t0 = _time.perf_counter()
        try:
            problem = self.setup.domain.problem(self.setup.scene, state, goals, soft_goals)
            if bound is not None:
                problem = problem.model_copy(update={"bound": bound})
            limit = self.setup.time_limit(tasks) if limit is None else limit
            key = (problem.problem, tuple(g.label for g in soft_goals), bound, limit)
            if planner is None and tasks == 1 and key in self._solved:
                return self._solved[key].model_copy(update={"planning_time": 0.0})
            self.planner_calls += 1
            result = (planner[1] if planner else self.setup.planner).solve(problem, limit)
            if planner is None and tasks == 1 and result.solved:
                self._solved[key] = result
        except Exception as exc:
            name = planner[0] if planner else self.cfg.planner.plugin
            result = PlanResult(status="error", message=f"planner {name} raised {_err(exc)}",
                                planning_time=_time.perf_counter() - t0)
        self.planning_time += result.planning_time
        return result

    def _entry(self, tid: str, tasks: list[str], result: PlanResult, soft: list[str]) -> dict[str, Any]:
        entry: dict[str, Any] = {
            "task": tid, "index": len(self.tasks), "tasks": tasks, "soft": soft,
            "from_step": self.steps, "from_time": self.time,
            "status": result.status.value, "cost": result.cost, "length": result.length,
            "planning_time": result.planning_time, "steps": [str(s) for s in result.steps],
            "dropped": list(result.dropped_goals), "message": result.message,
        }
        self.plans.append(entry)
        if self._after is not None:
            self._after["plan_after"] = entry["steps"]
            self._after = None
        return entry

    def plan(self, tid: str, anticipated: list[str], confidence: list[float] | None = None) -> PlanResult | None:
        """The plan to run for task ``tid`` with the ``anticipated`` tasks (None: no plan)."""
        if anticipated and self.ep.guard and self.ep.anticipated_goals == "hard":
            conf = list(confidence or [])
            conf += [self.ep.default_confidence] * (len(anticipated) - len(conf))
            return self.guarded(tid, anticipated, conf)
        soft = self.ep.anticipated_goals == "soft" and bool(anticipated)
        attempts = [anticipated, []] if anticipated else [[]]
        for extra in attempts:
            goals = list(dict.fromkeys(self.goal(tid) + ([] if soft and extra else self.setup.domain.goal_of(extra))))
            soft_goals = (
                [SoftGoal(label=t, atoms=self.goal(t), utility=self.ep.soft_utility) for t in extra] if soft and extra else []
            )
            result = self.solve(self.state, goals, soft_goals, 1 + len(extra))
            self._entry(tid, [tid, *extra], result, [g.label for g in soft_goals])
            if result.solved:
                return result
            if extra:
                self.notes.append(f"task {tid}: joint plan with {extra} {result.status.value}; planning it alone")
        return None

    def guarded(self, tid: str, extra: list[str], confidence: list[float]) -> PlanResult | None:
        """The guarded joint plan (:mod:`aa_framework.guard`: its candidates, their gains and
        the choice): a joint plan runs only when it pays against the same tasks one by one."""
        return guard.guarded(self, tid, extra, confidence)

    # ------------------------------------------------------------------ acting
    def execute(self, steps: list[PlanStep], tid: str, task_no: int) -> ExecutionResult:
        base = self.steps

        def on_step(i: int, ts) -> None:
            typed = self._tell(task_no, str(ts.step), ts.start + ts.duration)
            if typed and self._due is None:
                self._due = Interruption(after_step=base + i + 1, prompt=typed)

        def stop(i: int, ts) -> bool:
            if self._due is None and self.pending_interruptions and self.pending_interruptions[0].after_step <= base + i + 1:
                self._due = self.pending_interruptions.pop(0)
            return self._due is not None

        self.calls += 1
        env = Environment(
            domain_pddl=self.setup.domain.pddl(), scene=self.setup.scene, domain_folder=self.setup.domain.folder,
            seed=_seed(self.seed, "execute", self.calls), start=self.time, stop=stop, on_step=on_step,
            options={"failure_probability": self.ep.failure_probability},
        )
        try:
            res = self.setup.executor.execute(steps, self.state, env)
        except Exception as exc:
            raise _Stop(f"executor {self.cfg.executor.plugin} raised {_err(exc)} while running task {tid}") from None
        if not isinstance(res, ExecutionResult):
            raise _Stop(f"executor {self.cfg.executor.plugin} returned {type(res).__name__}, not an ExecutionResult")
        for ts in res.trace:
            self.trace.append({
                "task": tid, "action": str(ts.step), "start": ts.start, "duration": ts.duration,
                "ok": ts.ok, **({"error": ts.error} if ts.error else {}),
            })
        self.steps += sum(1 for ts in res.trace if ts.ok)
        self.time += res.elapsed
        self.state = res.state
        self.notes += [f"task {tid}: {n}" for n in res.notes]
        self.checked.update(res.details.get("checked") or {})
        return res

    # ------------------------------------------------------------------ interruptions
    def interrupt(self, intr: Interruption, observed: list[str], pending: deque, current: str | None,
                  remaining: list[str]) -> None:
        self._rest = None  # the routine changes: the last plan's rest was made for the old one
        rec: dict[str, Any] = {
            "after_step": self.steps, "after_task": len(self.tasks), **_requested(intr), "time": self.time,
            "prompt": intr.prompt, "task": current, "tasks_before": ([current] if current else []) + list(pending),
            "plan_before": remaining, "plan_after": None, "source": "given" if intr.tasks is not None else "anticipator",
        }
        if intr.tasks is not None:
            revised = list(intr.tasks)
        else:
            context = "\n".join(x for x in (self.cfg.context, intr.prompt) if x)
            request = AnticipationRequest(
                observed=list(observed), horizon=max(self.cfg.anticipator.horizon, len(rec["tasks_before"])),
                tasks=self.lib, history=self.history, context=context, state=self.state,
                seed=_seed(self.seed, "interrupt", len(self.interruptions)), future=None,
            )
            answer, fallback, error = self._ask(request)
            revised = list(answer.tasks) if answer is not None else list(rec["tasks_before"])
            rec["fallback"] = fallback
            if error:
                rec["error"] = f"no revised task list ({error}); kept the tasks as they were"
        unknown = [t for t in revised if t not in self.lib]
        if unknown:
            rec["error"] = f"the revised tasks name unknown tasks {unknown}; they were left out"
        revised = [t for t in dict.fromkeys(revised) if t in self.lib]
        rec["revised"] = revised
        rec["dropped"] = [t for t in rec["tasks_before"] if t not in revised]
        self.interruptions.append(rec)
        pending.clear()
        pending.extend(revised)
        self.total = len(self.tasks) + len(revised)
        self._after = rec

    def _take_due(self, between_tasks: bool = False) -> Interruption | None:
        if self._due is None and self.pending_interruptions and self.pending_interruptions[0].after_step <= self.steps:
            self._due = self.pending_interruptions.pop(0)
        if (self._due is None and between_tasks and self.pending_at_tasks
                and self.pending_at_tasks[0].after_task <= len(self.tasks)):
            self._due = self.pending_at_tasks.pop(0)
        due, self._due = self._due, None
        return due

    # ------------------------------------------------------------------ the loop
    def run(self) -> dict[str, Any]:
        pending: deque[str] = deque(self.routine)
        observed: list[str] = []
        wall = _time.perf_counter()
        try:
            while True:
                while (due := self._take_due(between_tasks=True)) is not None:
                    self.interrupt(due, observed, pending, None, [])
                if not pending:
                    break
                self.task(pending.popleft(), observed, pending)
        except _Stop as exc:
            self.error = str(exc)
        except AAError as exc:
            self.error = str(exc)
        return self.record(_time.perf_counter() - wall)

    def task(self, tid: str, observed: list[str], pending: deque) -> None:
        observed.append(tid)
        task_no = len(self.tasks) + 1
        goal = self.goal(tid)
        rec: dict[str, Any] = {
            "task": tid, "name": self.lib.get(tid).name, "goal": goal, "agent_busy": self.lib.get(tid).agent_busy,
            "status": "pending", "plans": [], "steps": 0, "time": 0.0, "start": self.time,
            "planning_time": 0.0, "replans": 0,
        }
        self.tasks.append(rec)
        if self.state.holds(goal):
            rec["status"] = "already-done"
            self._tell(task_no, "already done", event="done")
            return
        steps0, time0 = self.steps, self.time
        try:
            anticipated, confidence = self.anticipate(observed, pending) if self.horizon > 0 else ([], [])
            while True:
                self._tell(task_no, "planning", event="plan")
                # a replan keeps the task's anticipation
                n_plans = len(self.plans)
                result = self.plan(tid, anticipated, confidence)
                rec["plans"] += list(range(n_plans, len(self.plans)))
                rec["planning_time"] += sum(p["planning_time"] for p in self.plans[n_plans:])
                if result is None:
                    rec["status"] = "unplanned"
                    rec["error"] = self.plans[-1]["message"] or f"planner: {self.plans[-1]['status']}"
                    return
                steps = list(result.steps)
                planned_extra = len(self.plans[-1]["tasks"]) > 1
                self._rest = None
                if self.ep.strategy == "receding" and planned_extra:
                    cut = self.world.first_achieving(self.state.facts, steps, goal)
                    if cut is not None:
                        steps, self._rest = steps[:cut], steps[cut:] or None
                res = self.execute(steps, tid, task_no)
                if res.status != "completed":
                    self._rest = None
                if res.status == "interrupted":
                    due = self._take_due()
                    done_idx = len(res.trace)
                    remaining = [str(s) for s in steps[done_idx:]]
                    rec["status"] = "done" if self.state.holds(goal) else "interrupted"
                    if due is not None:
                        self.interrupt(due, observed, pending, tid, remaining)
                    return
                if res.status == "completed" and self.state.holds(goal):
                    rec["status"] = "done"
                    return
                if res.status == "completed":
                    why = f"the plan ran but {self.state.missing(goal)} do not hold"
                else:
                    why = res.error or "execution failed"
                if self.state.holds(goal):
                    # a step after this task's goal failed (a joint plan's work on anticipated
                    # tasks): this task is done; those tasks are planned again when they come
                    rec.setdefault("failures", []).append(f"after its goal held: {why}")
                    rec["status"] = "done"
                    return
                if res.details.get("fault"):
                    rec["status"] = "failed"
                    rec["error"] = why
                    return
                rec.setdefault("failures", []).append(why)
                if rec["replans"] >= self.ep.max_replans:
                    rec["status"] = "failed"
                    rec["error"] = f"gave up after {rec['replans']} replans; last: {why}"
                    return
                rec["replans"] += 1
                self.replans += 1
        finally:
            rec["steps"] = self.steps - steps0
            rec["time"] = self.time - time0
            rec["end"] = self.time

    # ------------------------------------------------------------------ the record
    def record(self, wall: float) -> dict[str, Any]:
        for intr in self.pending_interruptions + self.pending_at_tasks:
            self.interruptions.append({**_requested(intr), "prompt": intr.prompt, "reached": False,
                                       "tasks": intr.tasks})
        final = {t["task"]: self.state.holds(t["goal"]) for t in self.tasks}
        # a task cut short by an interruption is the revision's business, not a failure
        counted = [t for t in self.tasks if t["status"] != "interrupted"]
        done = sum(1 for t in counted if t["status"] in DONE)
        status = "error" if self.error else ("ok" if done == len(counted) else "failed")
        wrong = sum(len(a["wrong"]) for a in self.anticipations)
        scored = [c for a in self.anticipations for c in a["correct"]]
        return {
            "mode": self.mode,
            "strategy": self.ep.strategy,
            "anticipated_goals": self.ep.anticipated_goals,
            "horizon": self.horizon,
            "seed": self.seed,
            "status": status,
            **({"error": self.error} if self.error else {}),
            "routine": self.routine,
            "tasks_done": done,
            "tasks_total": len(counted),
            "tasks_interrupted": len(self.tasks) - len(counted),
            "execution_time": sum(s["duration"] for s in self.trace),
            "plan_length": sum(1 for s in self.trace if s["ok"]),
            "planning_time": self.planning_time,
            "planner_calls": self.planner_calls,
            "replans": self.replans,
            "wall_time": wall,
            "wrong_anticipations": wrong,
            "anticipation_accuracy": (sum(scored) / len(scored)) if scored else None,
            "tasks": self.tasks,
            "plans": self.plans,
            "trace": self.trace,
            "anticipations": self.anticipations,
            "interruptions": self.interruptions,
            "final_check": final,
            "final_state": sorted(self.state.facts),
            **({"graph_check": self._graph_check()} if self.checked else {}),
            "notes": self.notes,
        }


    def _graph_check(self) -> dict[str, bool | None]:
        """Task id -> whether the executor's world agreed with every goal atom it could check
        (None: it checked none of them)."""
        out: dict[str, bool | None] = {}
        for t in self.tasks:
            seen = [self.checked[a] for a in t["goal"] if a in self.checked]
            out[t["task"]] = all(seen) if seen else None
        return out


def _requested(intr: Interruption) -> dict[str, int]:
    """When an interruption asked to come, as its record says it."""
    if intr.after_task is not None:
        return {"requested_after_task": intr.after_task}
    return {"requested_after_step": intr.after_step}


def run_episode(setup, routine: list[str], history: list[list[str]], *, anticipate: bool, seed: int,
                interruptions=(), progress: Callable[[dict], Any] | None = None) -> dict[str, Any]:
    """Run one episode (see the module docstring) and return its JSON-able record.

    ``progress(info)`` is called before each plan and after each executed step with
    ``{"task": i, "tasks": n, "action": text, "time": seconds, "mode": m, "event": e}``
    (``e``: ``plan``, ``step`` or ``done`` for a task already done); when it returns a
    non-empty string after a step, that is an interruption prompt typed by a person."""
    return Episode(setup, routine, history, anticipate=anticipate, seed=seed,
                   interruptions=interruptions, progress=progress).run()
