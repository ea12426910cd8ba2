"""What every planner plugin shares: reading PDDL with unified-planning, validating plans and
recomputing their cost, compiling soft goals away, and running an engine under a hard limit.

- :func:`up_problem` parses a :class:`PlanningProblem` with unified-planning (on a private
  environment with ``error_used_name = False``, so an action and a predicate may share a
  name). The parsed domain is cached per domain text; malformed PDDL is a :class:`BadInput`
  that names the file and line.
- :func:`validate` replays a plan in unified-planning's sequential simulator and recomputes its
  cost from the domain's action costs, whatever the engine claimed.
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
import signal
import subprocess
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .errors import BadInput
from .model import PlanningProblem, PlanResult, PlanStatus, PlanStep, SoftGoal, atom, atom_terms
from .pddl import parse_sexpr, read_text, unparse

# ----------------------------------------------------------------------------- reading


@functools.lru_cache(maxsize=1)
def up_environment():
    """The unified-planning environment the framework parses with: the global one (parts of
    unified-planning's reader assume it), with ``error_used_name`` off so that names may be
    shared by an action and a predicate, as PDDL allows."""
    from unified_planning.environment import get_environment

    env = get_environment()
    env.error_used_name = False
    env.credits_stream = None
    return env


@functools.lru_cache(maxsize=1)
def _reader():
    from unified_planning.io import PDDLReader

    return PDDLReader(environment=up_environment())


def _parse_error(exc: Exception, what: str, where: str | None) -> BadInput:
    line = getattr(exc, "lineno", None)
    msg = getattr(exc, "msg", None) or _first_line(exc)
    place = where or what
    if line is not None:
        place = f"{place}:{line}"
    return BadInput(f"unified-planning cannot read this {what}: {msg}", place)


@functools.lru_cache(maxsize=16)
def _domain_parse(domain_text: str, where: str | None):
    from unified_planning.io.utils import parse_string

    reader = _reader()
    text = domain_text.replace("\t", " ").lower()
    try:
        return parse_string(reader._pp_domain, text, parse_all=True), text
    except Exception as exc:  # pyparsing.ParseException and friends
        raise _parse_error(exc, "PDDL domain", where) from None


@functools.lru_cache(maxsize=64)
def _problem_parse(domain_text: str, problem_text: str, domain_where: str | None, problem_where: str | None):
    from unified_planning.io.utils import parse_string

    reader = _reader()
    domain_res, domain_lower = _domain_parse(domain_text, domain_where)
    text = problem_text.replace("\t", " ").lower()
    try:
        problem_res = parse_string(reader._pp_problem, text, parse_all=True)
    except Exception as exc:
        raise _parse_error(exc, "PDDL problem", problem_where) from None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return reader._parse_problem(domain_res, domain_lower, problem_res, text)
    except Exception as exc:  # a semantic error: undeclared names, wrong arity...
        where = problem_where or domain_where
        raise BadInput(f"unified-planning rejects this PDDL pair: {_first_line(exc)}", where) from None


def up_problem(problem: PlanningProblem):
    """The unified-planning ``Problem`` of ``problem`` (cached; do not modify it)."""
    return _problem_parse(problem.domain, problem.problem, problem.domain_path, problem.problem_path)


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


def validate(problem: PlanningProblem, steps: list[PlanStep], must_hold: list[str] | None = None) -> Validation:
    """Replay ``steps`` from the problem's initial state and recompute the cost.

    The plan is valid when every step is applicable and the goal (plus the atoms of
    ``must_hold``) holds at the end. The cost is the domain's: the sum of the action costs
    under ``(:metric minimize (total-cost))``, or the number of steps without a metric.
    """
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


def check_plan(problem: PlanningProblem, steps: list[PlanStep]) -> float:
    """The recomputed cost of a valid plan; :class:`InvalidPlan` (with the failing step) otherwise."""
    v = validate(problem, steps)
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


def run_engine(cmd: list[str], cwd: str | Path, time_limit: float, grace: float = 2.0,
               env: dict[str, str] | None = None, watch: str | None = None) -> EngineRun:
    """Run ``cmd`` in a new process group; kill the whole group after ``time_limit + grace``
    seconds of wall clock (and in any case before returning). Files matching the glob
    ``watch`` in ``cwd`` are noted with the time they appeared (plans of anytime engines)."""
    folder = Path(cwd)
    log_path = folder / "engine.log"
    start = time.monotonic()
    deadline = start + time_limit + grace
    killed = False
    arrivals: dict[str, float] = {}
    with open(log_path, "wb") as log:
        proc = subprocess.Popen(cmd, cwd=cwd, stdout=log, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True, env=env)
        try:
            while True:
                try:
                    proc.wait(timeout=0.02 if watch else max(0.0, deadline - time.monotonic()))
                    break
                except subprocess.TimeoutExpired:
                    pass
                if watch:
                    now = time.monotonic() - start
                    for p in folder.glob(watch):
                        arrivals.setdefault(p.name, now)
                if time.monotonic() >= deadline:
                    killed = True
                    break
        finally:
            _kill_group(proc)
    wall = time.monotonic() - start
    if watch:
        for p in folder.glob(watch):
            arrivals.setdefault(p.name, wall)
    text = log_path.read_text(errors="replace")
    return EngineRun(None if killed else proc.returncode, text, wall, killed, arrivals, proc.pid)


def _kill_group(proc: subprocess.Popen) -> None:
    """SIGKILL the engine's whole process group and wait until none of it is left running
    (a killed grandchild, such as FD's search, may take a moment to go)."""
    try:
        os.killpg(proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    proc.wait()
    deadline = time.monotonic() + 5.0
    while _group_members(proc.pid) and time.monotonic() < deadline:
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
        v = validate(compiled.original, steps, must_hold=compiled.kept_atoms(dropped))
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
) -> PlanResult:
    """Plan a PDDL pair with a registered planner: ``aa plan DOMAIN PROBLEM``.

    ``config`` is the planner's configuration name (``--config``, e.g. an FD alias) or a
    dict of its options. Malformed PDDL is a :class:`BadInput` naming the file.
    """
    from .registry import registry

    problem = load_problem(domain_path, problem_path)
    up_problem(problem)  # malformed PDDL: BadInput now, not an engine error later
    if isinstance(config, str):
        options: dict[str, Any] = {"config": config}
    else:
        options = dict(config or {})
    planner = registry().build("planner", planner_name, options)
    return planner.solve(problem, time_limit)


def limit_seconds(time_limit: float) -> int:
    """A whole number of seconds for engines that take one (at least 1)."""
    return max(1, math.ceil(time_limit))
