"""What every planner plugin shares: reading and checking PDDL once, validating plans and
recomputing their cost, compiling soft goals away, and running an engine under a hard limit.

- :func:`checked` reads a :class:`PlanningProblem`'s PDDL once (cached per text) and checks it
  the way Fast Downward reads it: what FD rejects is a :class:`BadInput` with file and line;
  initial facts whose arguments do not fit their predicate's types are left out (no action
  can use them) and :func:`warn_left_out` says so in one :class:`IllTypedFacts` warning.
- :func:`validate` replays a plan in the project's own simulator (:mod:`aa_framework.simulation`)
  and recomputes its cost from the domain's action costs, whatever the engine claimed;
  ``validator="unified-planning"`` uses unified-planning's sequential simulator instead (the
  tests cross-check the two). :func:`up_problem` is unified-planning's reading of a problem,
  through its public reader only.
- :func:`compile_soft_goals` turns soft goals into plain PDDL (Keyes & Gerevini's compilation):
  after the agent's own actions end, each soft goal is either *collected* (its atoms hold, cost
  0) or *forgone* at the price of its utility. :func:`finish` maps the plan back, reports the
  dropped goals and validates the result against the original problem.
- :func:`run_engine` runs an engine in its own process group and kills the whole group when
  the limit (plus a grace period) has passed: no engine process outlives its limit.
- :func:`plan_files` is what ``aa plan DOMAIN PROBLEM`` calls.
"""

from __future__ import annotations

import functools
import math
import os
import resource
import select
import signal
import subprocess
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from .errors import BadInput
from .limits import limit_seconds  # noqa: F401  (engines' whole seconds; planners import it from here)
from .model import PlanningProblem, PlanResult, PlanStatus, PlanStep, SoftGoal, atom, atom_terms
from .pddl import CheckedPair, check_pair, parse_sexpr, read_text, unparse
from .simulation import StepError, World, replay

# ----------------------------------------------------------------------------- reading


class IllTypedFacts(UserWarning):
    """Initial facts left out of a problem: their arguments do not fit the predicate's types."""


@functools.lru_cache(maxsize=64)
def _checked(domain_text: str, problem_text: str, domain_where: str | None, problem_where: str | None) -> CheckedPair:
    return check_pair(domain_text, problem_text, domain_where or "domain.pddl", problem_where or "problem.pddl")


def checked(problem: PlanningProblem) -> CheckedPair:
    """``problem`` read and checked as Fast Downward reads it (cached per text): a
    :class:`BadInput` with file and line for what FD rejects; ill-typed initial facts left
    out (:attr:`CheckedPair.left_out`, which no action can use)."""
    return _checked(problem.domain, problem.problem, problem.domain_path, problem.problem_path)


def warn_left_out(problem: PlanningProblem) -> CheckedPair:
    """:func:`checked`, with one :class:`IllTypedFacts` warning when facts are left out."""
    pair = checked(problem)
    message = pair.warning(problem.problem_path)
    if message:
        warnings.warn(IllTypedFacts(message), stacklevel=2)
    return pair


@functools.lru_cache(maxsize=1)
def up_environment():
    """The unified-planning environment of the unified-planning validator: the global one
    (parts of unified-planning's reader assume it), with ``error_used_name`` off so that
    names may be shared by an action and a predicate, as PDDL allows."""
    from unified_planning.environment import get_environment

    env = get_environment()
    env.error_used_name = False
    env.credits_stream = None
    return env


@functools.lru_cache(maxsize=32)
def _up_parse(domain_text: str, problem_text: str, where: str | None):
    from unified_planning.io import PDDLReader

    reader = PDDLReader(environment=up_environment())
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return reader.parse_problem_string(domain_text.lower(), problem_text.lower())  # PDDL ignores case
    except Exception as exc:  # what our own check lets through but unified-planning refuses
        raise BadInput(f"unified-planning rejects this PDDL pair: {_first_line(exc)}", where) from None


def up_problem(problem: PlanningProblem):
    """The unified-planning ``Problem`` of ``problem`` without its left-out facts (cached;
    do not modify it). Only unified-planning's public reader is used."""
    pair = checked(problem)
    return _up_parse(problem.domain, pair.problem_text(), problem.problem_path or problem.domain_path)


def load_problem(domain_path: str | Path, problem_path: str | Path, soft_goals: list[SoftGoal] | None = None) -> PlanningProblem:
    """A :class:`PlanningProblem` read from two files (not parsed yet)."""
    domain = read_text(domain_path, "domain file")
    problem = read_text(problem_path, "problem file")
    return PlanningProblem(
        name=Path(problem_path).stem,
        domain=domain,
        problem=problem,
        soft_goals=list(soft_goals or []),
        domain_path=str(domain_path),
        problem_path=str(problem_path),
    )


def _first_line(exc: Exception) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__


# ----------------------------------------------------------------------------- validating


@dataclass
class Validation:
    """The outcome of replaying a plan: valid or not, its recomputed cost, where it failed."""

    valid: bool
    cost: float | None = None
    step_costs: list[float] = field(default_factory=list)
    failed_step: int | None = None  # 0-based index of the first step that cannot run
    message: str | None = None

    def steps_with_costs(self, steps: list[PlanStep]) -> list[PlanStep]:
        return [s.model_copy(update={"cost": c}) for s, c in zip(steps, self.step_costs)]


class InvalidPlan(Exception):
    def __init__(self, validation: Validation):
        super().__init__(validation.message)
        self.validation = validation


def parse_plan(text: str) -> list[PlanStep]:
    """Steps from a plan file: one ``(action arg...)`` per line; ``;`` starts a comment.
    ENHSP-style ``0.0: (action arg)`` lines are accepted too."""
    steps = []
    for raw in text.splitlines():
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        if ":" in line and not line.startswith("("):
            line = line.split(":", 1)[1].strip()
        if line.startswith("(") and line.endswith(")"):
            terms = atom_terms(line)
            steps.append(PlanStep(action=terms[0], args=list(terms[1:])))
    return steps


VALIDATORS = ("own", "unified-planning")


def validate(problem: PlanningProblem, steps: list[PlanStep], must_hold: list[str] | None = None,
             validator: str = "own") -> Validation:
    """Replay ``steps`` from the problem's initial state and recompute the cost.

    The plan is valid when every step is applicable and the goal (plus the atoms of
    ``must_hold``) holds at the end. The cost is the domain's: the sum of the action costs
    under ``(:metric minimize (total-cost))``, or the number of steps without a metric.

    ``validator="own"`` replays it in :mod:`aa_framework.simulation` (microseconds a
    step); a domain with numeric fluents beyond action costs, which that simulator does
    not model, goes to unified-planning's. ``validator="unified-planning"`` always uses
    unified-planning's sequential simulator (seconds to import).
    """
    if validator not in VALIDATORS:
        raise BadInput(f"unknown validator {validator!r} (known: {', '.join(VALIDATORS)})")
    if validator == "own":
        pair = checked(problem)
        try:
            world = World(problem.domain, where=problem.domain_path or "domain.pddl",
                          objects=pair.problem.objects, numeric=pair.problem.numeric)
        except BadInput:  # numeric effects beyond total-cost: not this simulator's
            return _validate_up(problem, steps, must_hold)
        return _validate_own(world, pair, steps, must_hold)
    return _validate_up(problem, steps, must_hold)


def _validate_own(world: World, pair: CheckedPair, steps: list[PlanStep], must_hold: list[str] | None) -> Validation:
    metric = pair.problem.metric or []
    unit = not (metric[:1] == ["minimize"] and len(metric) > 1 and metric[1] in (["total-cost"], "total-cost"))
    run = replay(world, frozenset(pair.problem.init), steps, unit_cost=unit)
    if run.failed_step is not None:
        i = run.failed_step
        return Validation(False, step_costs=run.step_costs, failed_step=i, message=f"step {i + 1}: {run.error}")
    try:
        reached = world.holds(pair.problem.goal_expr, run.facts, {})
    except StepError as exc:
        return Validation(False, step_costs=run.step_costs, message=f"the goal cannot be evaluated: {exc}")
    if not reached:
        why = world.why_not(pair.problem.goal_expr, run.facts, {})
        return Validation(False, step_costs=run.step_costs, message=f"the plan ends without the goal: {why}")
    missing = [a for a in (must_hold or []) if atom(a) not in run.facts]
    if missing:
        return Validation(False, step_costs=run.step_costs, message=f"the plan ends without {', '.join(missing)}")
    return Validation(True, cost=float(sum(run.step_costs)), step_costs=run.step_costs)


def _validate_up(problem: PlanningProblem, steps: list[PlanStep], must_hold: list[str] | None = None) -> Validation:
    """:func:`validate` with unified-planning's sequential simulator."""
    from unified_planning.engines.sequential_simulator import (
        UPSequentialSimulator,
        evaluate_quality_metric,
        evaluate_quality_metric_in_initial_state,
    )
    from unified_planning.model.metrics import MinimizeActionCosts, MinimizeSequentialPlanLength
    from unified_planning.plans import ActionInstance

    up = up_problem(problem)
    env = up_environment()
    metrics = list(up.quality_metrics)
    metric = metrics[0] if metrics else None
    if metric is not None and not isinstance(metric, (MinimizeActionCosts, MinimizeSequentialPlanLength)):
        metric = None  # e.g. a final-value metric: fall back to counting steps
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sim = UPSequentialSimulator(up, error_on_failed_checks=False)
    state = sim.get_initial_state()
    value = evaluate_quality_metric_in_initial_state(sim, metric) if metric is not None else 0
    costs: list[float] = []
    for i, step in enumerate(steps):
        try:
            action = up.action(step.action)
            params = [up.object(a) for a in step.args]
            if len(params) != len(action.parameters):
                raise ValueError(f"{step.action} takes {len(action.parameters)} arguments, got {len(params)}")
            ai = ActionInstance(action, tuple(env.expression_manager.ObjectExp(p) for p in params))
            unsat, _ = sim.get_unsatisfied_conditions(state, ai)
            if unsat:
                conds = ", ".join(str(c) for c in unsat)
                return Validation(False, failed_step=i, message=f"step {i + 1} {step}: precondition not satisfied: {conds}")
            nxt = sim.apply_unsafe(state, ai)
        except Exception as exc:  # unknown action/object, wrong arity, conflicting effects
            return Validation(False, failed_step=i, message=f"step {i + 1} {step}: {_first_line(exc)}")
        if metric is not None:
            new = evaluate_quality_metric(sim, metric, value, state, ai.action, ai.actual_parameters, nxt)
            costs.append(float(new - value))
            value = new
        else:
            costs.append(1.0)
        state = nxt
    unsat_goals = sim.get_unsatisfied_goals(state)
    if unsat_goals:
        goals = ", ".join(str(g) for g in unsat_goals)
        return Validation(False, step_costs=costs, message=f"the plan ends without the goal: {goals}")
    missing = [a for a in (must_hold or []) if not _holds(up, state, a)]
    if missing:
        return Validation(False, step_costs=costs, message=f"the plan ends without {', '.join(missing)}")
    return Validation(True, cost=float(sum(costs)), step_costs=costs)


def _holds(up, state, text: str) -> bool:
    terms = atom_terms(text)
    try:
        fluent = up.fluent(terms[0])
        objs = [up.object(t) for t in terms[1:]]
    except Exception:
        return False
    em = up_environment().expression_manager
    return state.get_value(em.FluentExp(fluent, objs)).bool_constant_value()


def check_plan(problem: PlanningProblem, steps: list[PlanStep], validator: str = "own") -> float:
    """The recomputed cost of a valid plan; :class:`InvalidPlan` (with the failing step) otherwise."""
    v = validate(problem, steps, validator=validator)
    if not v.valid:
        raise InvalidPlan(v)
    assert v.cost is not None
    return v.cost


# ----------------------------------------------------------------------------- soft goals

_NORMAL, _ENDED, _SOFT = "aa-normal", "aa-ended", "aa-soft-"
END_ACTION, COLLECT, FORGO = "aa-end", "aa-collect-", "aa-forgo-"


@dataclass
class Compiled:
    """A problem with its soft goals compiled away, and what is needed to map plans back."""

    original: PlanningProblem
    problem: PlanningProblem  # what the engine gets

    @property
    def soft_goals(self) -> list[SoftGoal]:
        return self.original.soft_goals

    def decompile(self, steps: list[PlanStep]) -> tuple[list[PlanStep], list[str]]:
        """The agent's own steps, and the labels of the soft goals the plan forgoes."""
        if not self.soft_goals:
            return steps, []
        dropped = []
        own = []
        for s in steps:
            if s.action.startswith(FORGO):
                dropped.append(self.soft_goals[int(s.action[len(FORGO):])].label)
            elif not s.action.startswith(("aa-end", COLLECT)):
                own.append(s)
        return own, dropped

    def kept_atoms(self, dropped: list[str]) -> list[str]:
        out: dict[str, None] = {}
        for g in self.soft_goals:
            if g.label not in dropped:
                for a in g.atoms:
                    out.setdefault(atom(a))
        return list(out)


def _section(expr: list, key: str) -> list | None:
    for item in expr:
        if isinstance(item, list) and item and item[0] == key:
            return item
    return None


def compile_soft_goals(problem: PlanningProblem, integer_costs: bool = True) -> Compiled:
    """Compile ``problem.soft_goals`` into plain PDDL with action costs.

    Every original action gets the precondition ``(aa-normal)``; ``aa-end`` ends the agent's
    part of the plan; then for soft goal *i* either ``aa-collect-i`` (its atoms hold, cost 0)
    or ``aa-forgo-i`` (cost: its utility, rounded when ``integer_costs``) makes
    ``(aa-soft-i)`` true, which the goal requires. Without a total-cost metric in the domain,
    each original action costs 1.
    """
    if not problem.soft_goals:
        return Compiled(problem, problem)
    dom = parse_sexpr(problem.domain, problem.domain_path or "domain.pddl")
    prob = parse_sexpr(problem.problem, problem.problem_path or "problem.pddl")
    n = len(problem.soft_goals)

    reqs = _section(dom, ":requirements")
    if reqs is None:
        reqs = [":requirements", ":strips"]
        dom.insert(2, reqs)
    for r in (":action-costs", ":negative-preconditions"):
        if r not in reqs:
            reqs.append(r)
    preds = _section(dom, ":predicates")
    if preds is None:
        preds = [":predicates"]
        dom.insert(dom.index(reqs) + 1, preds)
    preds += [[_NORMAL], [_ENDED]] + [[f"{_SOFT}{i}"] for i in range(n)]
    funcs = _section(dom, ":functions")
    has_cost = funcs is not None and any(isinstance(f, list) and f[:1] == ["total-cost"] for f in funcs)
    if not has_cost:
        if funcs is None:
            funcs = [":functions"]
            dom.insert(dom.index(preds) + 1, funcs)
        funcs += [["total-cost"], "-", "number"]

    for item in dom:
        if isinstance(item, list) and item[:1] == [":action"]:
            if ":precondition" in item:
                k = item.index(":precondition") + 1
                item[k] = ["and", [_NORMAL], item[k]]
            else:
                item += [":precondition", [_NORMAL]]
            if not has_cost:
                k = item.index(":effect") + 1
                item[k] = ["and", item[k], ["increase", ["total-cost"], "1"]]
    actions = [[":action", END_ACTION, ":parameters", [], ":precondition", [_NORMAL],
                ":effect", ["and", ["not", [_NORMAL]], [_ENDED]]]]
    bindings: list[list[str]] = []  # static facts naming soft goals' objects for their collect actions
    for i, goal in enumerate(problem.soft_goals):
        # Domain actions cannot name problem objects: the collect action takes them as
        # parameters, pinned to the right objects by static (aa-bind-i-j obj) facts.
        objects = list(dict.fromkeys(t for a in goal.atoms for t in atom_terms(a)[1:]))
        var = {o: f"?x{j}" for j, o in enumerate(objects)}
        conds = [[t[0], *(var[x] for x in t[1:])] for t in map(atom_terms, goal.atoms)]
        for j, o in enumerate(objects):
            preds.append([f"aa-bind-{i}-{j}", "?x"])
            conds.append([f"aa-bind-{i}-{j}", var[o]])
            bindings.append([f"aa-bind-{i}-{j}", o])
        utility = max(0, round(goal.utility)) if integer_costs else goal.utility
        actions.append([":action", f"{COLLECT}{i}", ":parameters", list(var.values()),
                        ":precondition", ["and", [_ENDED], *conds],
                        ":effect", [f"{_SOFT}{i}"]])
        actions.append([":action", f"{FORGO}{i}", ":parameters", [], ":precondition", [_ENDED],
                        ":effect", ["and", [f"{_SOFT}{i}"], ["increase", ["total-cost"], f"{utility:g}"]]])
    dom += actions

    init = _section(prob, ":init")
    if init is None:
        init = [":init"]
        prob.append(init)
    init += [[_NORMAL], *bindings]
    if not any(isinstance(x, list) and x[:1] == ["="] and x[1] == ["total-cost"] for x in init):
        init.append(["=", ["total-cost"], "0"])
    goal = _section(prob, ":goal")
    soft = [[f"{_SOFT}{i}"] for i in range(n)]
    if goal is None:
        prob.append([":goal", ["and", *soft]])
    else:
        goal[1:] = [["and", *goal[1:], *soft]]
    if _section(prob, ":metric") is None:
        prob.append([":metric", "minimize", ["total-cost"]])
    compiled = problem.model_copy(
        update={"domain": unparse(dom) + "\n", "problem": unparse(prob) + "\n", "soft_goals": []}
    )
    return Compiled(problem, compiled)


# ----------------------------------------------------------------------------- running engines


@dataclass
class EngineRun:
    returncode: int | None  # None when it was killed at the limit
    log: str
    wall: float
    killed: bool
    arrivals: dict[str, float] = field(default_factory=dict)  # watched file -> seconds after start
    pgid: int | None = None  # the engine's process group (gone when run_engine returns)
    cpu: float | None = None  # CPU seconds of the processes this process reaped meanwhile (the engine's)
    gave_up: bool = False  # stopped at ``first_by``: no watched file by then


def run_engine(cmd: list[str], cwd: str | Path, time_limit: float, grace: float = 2.0,
               env: dict[str, str] | None = None, watch: str | None = None, *,
               stdin: str | Path | None = None, cpu_limit: int | None = None, memory_limit: int | None = None,
               enough: Callable[[], bool] | None = None, first_by: float | None = None) -> EngineRun:
    """Run ``cmd`` in a new process group; kill the whole group after ``time_limit + grace``
    seconds of wall clock (and in any case before returning). Files matching the glob
    ``watch`` in ``cwd`` are noted with the time they appeared (plans of anytime engines).

    ``stdin`` is a file (in ``cwd``) to read from; ``cpu_limit`` (seconds) and
    ``memory_limit`` (bytes) are set on the process as FD's driver sets them (RLIMIT_CPU,
    RLIMIT_AS). Once ``time_limit`` has passed, ``enough()`` returning True ends the run
    without the grace period (an anytime engine with a complete plan: it had its time).
    ``first_by`` (seconds, with ``watch``): when no watched file has appeared by then, the run
    is stopped there (``EngineRun.gave_up``), for a caller that has something else to try."""
    folder = Path(cwd)
    log_path = folder / "engine.log"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.monotonic()
    limit_at = start + time_limit
    deadline = limit_at + grace
    killed = gave_up = False
    arrivals: dict[str, float] = {}
    with open(log_path, "wb") as log, open(folder / stdin if stdin else os.devnull, "rb") as source:
        proc = subprocess.Popen(cmd, cwd=cwd, stdout=log, stderr=subprocess.STDOUT,
                                stdin=source, start_new_session=True, env=env)
        exited = _ExitWatch(proc)
        try:
            _limit(proc.pid, cpu_limit, memory_limit)
            while True:
                # at most half a second at a time: an interrupt raised without a signal (Ray's
                # cancel of a running task) is seen between waits, not only at the deadline
                wait = 0.02 if watch or enough else min(0.5, max(0.0, deadline - time.monotonic()))
                if exited(wait):
                    break
                now = time.monotonic()
                if watch:
                    for p in folder.glob(watch):
                        arrivals.setdefault(p.name, now - start)
                if now >= deadline or (enough is not None and now >= limit_at and enough()):
                    killed = True
                    break
                if first_by is not None and now - start >= first_by and not arrivals:
                    killed = gave_up = True
                    break
        finally:
            _kill_group(proc)
            exited.close()
    wall = time.monotonic() - start
    if watch:
        for p in folder.glob(watch):
            arrivals.setdefault(p.name, wall)
    text = log_path.read_text(errors="replace")
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return EngineRun(None if killed else proc.returncode, text, wall, killed, arrivals, proc.pid, cpu, gave_up)


class _ExitWatch:
    """``watch(timeout)`` waits up to ``timeout`` s for ``proc`` to end and says whether it did.
    On Linux a pidfd wakes it the moment the process ends (``Popen.wait(timeout)`` polls, up
    to 50 ms late); elsewhere it falls back to that."""

    def __init__(self, proc: subprocess.Popen):
        self.proc = proc
        try:
            self.pidfd: int | None = os.pidfd_open(proc.pid)
        except (AttributeError, OSError):
            self.pidfd = None

    def __call__(self, timeout: float) -> bool:
        if self.pidfd is not None:
            select.select([self.pidfd], [], [], timeout)
        try:
            self.proc.wait(timeout=0 if self.pidfd is not None else timeout)
        except subprocess.TimeoutExpired:
            return False
        return True

    def close(self) -> None:
        if self.pidfd is not None:
            os.close(self.pidfd)
            self.pidfd = None


def _limit(pid: int, cpu: int | None, memory: int | None) -> None:
    """FD's driver's limits, set on a started process: soft CPU seconds (SIGXCPU, which FD
    turns into its out-of-time exit code) with a hard limit a second later, and memory."""
    try:
        if cpu is not None:
            resource.prlimit(pid, resource.RLIMIT_CPU, (cpu, cpu + 1))
        if memory is not None:
            resource.prlimit(pid, resource.RLIMIT_AS, (memory, memory))
    except (ProcessLookupError, PermissionError, OSError):
        pass  # gone already: nothing to limit


def _kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL the engine's whole process group and wait until none of it is left running
    (a killed grandchild, such as FD's search, may take a moment to go)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()
    kill_group(proc.pid)


def kill_group(pgid: int, wait: float = 5.0) -> None:
    """SIGKILL the process group ``pgid`` and wait (up to ``wait`` s) until none of it runs."""
    try:
        os.killpg(pgid, signal.SIGKILL)
    except ProcessLookupError:
        return  # no process left in the group: nothing to wait for
    except PermissionError:
        pass
    deadline = time.monotonic() + wait
    while _group_members(pgid) and time.monotonic() < deadline:
        time.sleep(0.01)


def _group_members(pgid: int) -> list[int]:
    """Live (not zombie) processes of the process group ``pgid``, from /proc (Linux)."""
    members = []
    try:
        entries = os.listdir("/proc")
    except OSError:
        return members
    for entry in entries:
        if entry.isdigit():
            try:
                fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            except (OSError, IndexError):
                continue
            if int(fields[2]) == pgid and fields[0] != "Z":
                members.append(int(entry))
    return members


def tail(text: str, lines: int = 60) -> str:
    return "\n".join(text.strip().splitlines()[-lines:])


_ERROR_WORDS = ("error", "exception", "unsupported", "not supported", "undefined", "failed", "cannot")


def error_line(log: str, first: bool = False) -> str:
    """What an engine's log says went wrong: its last line that names an error (``first``: its
    first such line), else its last line; at most 300 characters."""
    lines = [ln.strip() for ln in log.splitlines() if ln.strip()]
    for ln in (lines if first else reversed(lines)):
        if any(k in ln.lower() for k in _ERROR_WORDS):
            return ln[:300]
    return lines[-1][:300] if lines else "no output"


# ----------------------------------------------------------------------------- results


def finish(
    compiled: Compiled,
    plans: list[list[PlanStep]],
    status: PlanStatus,
    *,
    engine: str,
    configuration: str | None,
    planning_time: float,
    log: str = "",
    command: list[str] | None = None,
    message: str | None = None,
    validator: str = "own",
) -> PlanResult:
    """A :class:`PlanResult` from the engine's plans (best last): each plan is mapped back to
    the original problem and validated; the cheapest valid one is the result. Any invalid
    plan makes the result an error that names its failing step."""
    base = dict(engine=engine, configuration=configuration, planning_time=planning_time, command=command)
    if not plans:
        if status in (PlanStatus.SOLVED, PlanStatus.SOLVED_OPTIMALLY):
            status, message = PlanStatus.ERROR, message or f"{engine} reported success but wrote no plan"
        if status == PlanStatus.UNSOLVABLE and compiled.soft_goals:
            message = (message or "") + " (the hard goal, the current task, is unreachable: soft goals can be dropped, it cannot)"
        return PlanResult(status=status, message=(message or status.value).strip(), log=tail(log), **base)
    best: tuple[float, list[PlanStep], list[str]] | None = None
    for raw in plans:
        steps, dropped = compiled.decompile(raw)
        v = validate(compiled.original, steps, must_hold=compiled.kept_atoms(dropped), validator=validator)
        if not v.valid:
            return PlanResult(status=PlanStatus.ERROR, message=f"{engine} returned an invalid plan: {v.message}",
                              steps=steps, log=tail(log), **base)
        assert v.cost is not None
        if best is None or v.cost <= best[0]:
            best = (v.cost, v.steps_with_costs(steps), dropped)
    assert best is not None
    cost, steps, dropped = best
    return PlanResult(status=status, steps=steps, cost=cost, dropped_goals=dropped, message=message, **base)


def plan_files(
    domain_path: str | Path,
    problem_path: str | Path,
    planner_name: str = "fast-downward",
    config: str | dict[str, Any] | None = None,
    time_limit: float = 30.0,
    validator: str = "own",
) -> PlanResult:
    """Plan a PDDL pair with a registered planner: ``aa plan DOMAIN PROBLEM``.

    ``config`` is the planner's configuration name (``--config``, e.g. an FD alias) or a
    dict of its options. What Fast Downward would reject is a :class:`BadInput` naming the
    file and line; ill-typed initial facts are left out with one :class:`IllTypedFacts`
    warning. The planner validates its plan with the project's simulator;
    ``validator="unified-planning"`` replays it in unified-planning's as well, and a plan
    that one refuses is an error.
    """
    from .registry import registry

    if validator not in VALIDATORS:
        raise BadInput(f"unknown validator {validator!r} (known: {', '.join(VALIDATORS)})")
    if isinstance(config, str):
        options: dict[str, Any] = {"config": config}
    else:
        options = dict(config or {})
    planner = registry().build("planner", planner_name, options)  # a planner may warm up its engine now
    problem = load_problem(domain_path, problem_path)
    warn_left_out(problem)  # malformed PDDL: BadInput now, not an engine error later
    result = planner.solve(problem, time_limit)
    if validator != "own" and result.solved:
        v = validate(problem, [s.model_copy(update={"cost": 0.0}) for s in result.steps], validator=validator)
        if not v.valid:
            return result.model_copy(update={"status": PlanStatus.ERROR, "cost": None,
                                             "message": f"{validator} refuses the plan: {v.message}"})
        result = result.model_copy(update={"cost": v.cost, "steps": v.steps_with_costs(result.steps)})
    return result


def package_folder(name: str) -> Path:
    """Where the installed package ``name`` is, found without importing it (up-fast-downward's
    and up-enhsp's ``__init__`` import unified-planning's engines: seconds), for engines that
    ship inside a package."""
    import importlib.util

    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        raise FileNotFoundError(f"package {name} is not installed")
    return Path(list(spec.submodule_search_locations)[0])
