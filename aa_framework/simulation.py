"""A small PDDL interpreter: apply ground actions to a state, check their preconditions,
compute their cost.

It covers what classical household domains use: typed parameters and constants,
``and``/``or``/``not``/``imply``/``=``, ``forall``/``exists`` over typed variables,
conditional effects (``when``, also inside ``forall``), and action costs
``(increase (total-cost) EXPR)`` where ``EXPR`` is a number, a static numeric fluent of
the scene such as ``(travel ?from ?to)``, or arithmetic over them. Numeric effects on
other fluents are rejected when the domain is read.

The domain is parsed once per domain text (:func:`compiled`) and grounded lazily, one
step at a time, so applying a plan costs microseconds per step. It validates every plan
a planner returns (:func:`replay`, through :func:`aa_framework.planning.validate`, which
the tests cross-check against unified-planning's validator); the simulator executor and
the VirtualHome executor track the PDDL state with it, and the episode loop uses it to
find where a plan achieves a task (the receding strategy)::

    world = World(domain_text, scene)
    facts = world.apply(scene.state().facts, PlanStep(action="move", args=["kitchen", "pantry"]))
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

from .errors import BadInput
from .model import PlanStep, Scene
from .pddl import DomainInfo, keyed, parse_sexpr, read_domain, typed_list, unparse

_CONNECTIVES = {"and", "or", "not", "imply", "forall", "exists", "when", "=", "<", ">", "<=", ">="}
_ARITH = {"+", "-", "*", "/"}


class StepError(Exception):
    """A step that cannot be applied: unknown action, wrong arguments, or a precondition
    that does not hold. ``kind`` is ``"unknown-action"``, ``"bad-arguments"`` or
    ``"precondition"``; the message is one line."""

    def __init__(self, message: str, kind: str):
        super().__init__(message)
        self.kind = kind


@dataclass
class Action:
    name: str
    params: list[tuple[str, str]]  # (?var, type)
    pre: list | None
    effect: list | None
    cost_terms: list = field(default_factory=list)  # the X of each (increase (total-cost) X)


@dataclass
class CompiledDomain:
    info: DomainInfo
    actions: dict[str, Action]


def _collect_costs(effect, name: str, out: list) -> None:
    """Find the cost terms of an effect; reject numeric effects on anything but total-cost."""
    if not isinstance(effect, list) or not effect:
        return
    head = effect[0]
    if head == "and":
        for e in effect[1:]:
            _collect_costs(e, name, out)
    elif head in ("increase", "decrease", "assign", "scale-up", "scale-down"):
        target = effect[1] if len(effect) > 1 else None
        if head == "increase" and target in (["total-cost"], "total-cost"):
            out.append(effect[2] if len(effect) > 2 else "0")
        else:
            raise BadInput(f"action {name}: numeric effect {unparse(effect)} is not supported (only increase of total-cost)")
    elif head == "forall":
        for e in effect[2:]:
            if _has_cost(e):
                raise BadInput(f"action {name}: a cost inside forall is not supported")
    elif head == "when":
        if _has_cost(effect[2] if len(effect) > 2 else None):
            raise BadInput(f"action {name}: a cost inside when is not supported")


def _has_cost(effect) -> bool:
    if not isinstance(effect, list):
        return False
    if effect[:1] == ["increase"]:
        return True
    return any(_has_cost(e) for e in effect[1:])


@functools.lru_cache(maxsize=16)
def compiled(domain_text: str, where: str = "domain.pddl") -> CompiledDomain:
    """The domain's actions, parsed once per domain text."""
    info = read_domain(domain_text, where)
    expr = parse_sexpr(domain_text, where)
    actions: dict[str, Action] = {}
    for item in expr:
        if not (isinstance(item, list) and item[:1] == [":action"] and len(item) > 1):
            continue
        name = item[1]
        params = typed_list(keyed(item, ":parameters") or [])
        effect = keyed(item, ":effect")
        costs: list = []
        _collect_costs(effect, name, costs)
        actions[name] = Action(name, params, keyed(item, ":precondition"), effect, cost_terms=costs)
    return CompiledDomain(info, actions)


class World:
    """A domain with a scene's objects and static numbers: grounds and applies steps."""

    def __init__(self, domain_text: str, scene: Scene | None = None, where: str = "domain.pddl", *,
                 objects: dict[str, str] | None = None, numeric: dict[str, float] | None = None):
        self.domain = compiled(domain_text, where)
        self.info = self.domain.info
        objects = scene.objects if scene is not None else (objects or {})
        self.objects: dict[str, str] = {**self.info.constants, **objects}
        self.numeric = dict(scene.numeric if scene is not None else (numeric or {}))
        self._by_type: dict[str, list[str]] = {}

    # ------------------------------------------------------------------ grounding
    def of_type(self, typ: str) -> list[str]:
        if typ not in self._by_type:
            self._by_type[typ] = sorted(o for o, t in self.objects.items() if self.info.is_subtype(t, typ))
        return self._by_type[typ]

    def ground(self, step: PlanStep) -> tuple[Action, dict[str, str]]:
        """The action and the binding of its parameters; :class:`StepError` when it does not fit."""
        name = step.action.lower()
        action = self.domain.actions.get(name)
        if action is None:
            raise StepError(f"unknown action {name!r} in {step}", "unknown-action")
        args = [a.lower() for a in step.args]
        if len(args) != len(action.params):
            raise StepError(f"{step}: {name} takes {len(action.params)} arguments, got {len(args)}", "bad-arguments")
        binding: dict[str, str] = {}
        for (var, typ), arg in zip(action.params, args):
            have = self.objects.get(arg)
            if have is None:
                raise StepError(f"{step}: unknown object {arg!r}", "bad-arguments")
            if not self.info.is_subtype(have, typ):
                raise StepError(f"{step}: {arg!r} is a {have}, {var} wants a {typ}", "bad-arguments")
            binding[var] = arg
        return action, binding

    # ------------------------------------------------------------------ formulas
    def _term(self, t: str, b: dict[str, str]) -> str:
        return b.get(t, t) if t.startswith("?") else t

    def _atom(self, expr: list, b: dict[str, str]) -> str:
        return "(" + " ".join([expr[0], *(self._term(t, b) for t in expr[1:])]) + ")"

    def _bindings(self, variables: list, b: dict[str, str]):
        typed = typed_list(variables)

        def rec(i: int, cur: dict[str, str]):
            if i == len(typed):
                yield cur
                return
            var, typ = typed[i]
            for obj in self.of_type(typ):
                yield from rec(i + 1, {**cur, var: obj})

        yield from rec(0, dict(b))

    def value(self, expr, b: dict[str, str]) -> float:
        """A numeric expression: a number, a static fluent of the scene, or arithmetic."""
        if isinstance(expr, str):
            try:
                return float(expr)
            except ValueError:
                key = "(" + self._term(expr, b) + ")"
                if key in self.numeric:
                    return self.numeric[key]
                raise StepError(f"numeric value {expr!r} is not defined in the scene", "precondition") from None
        if expr and expr[0] in _ARITH:
            vals = [self.value(e, b) for e in expr[1:]]
            if expr[0] == "+":
                return sum(vals)
            if expr[0] == "*":
                out = 1.0
                for v in vals:
                    out *= v
                return out
            if expr[0] == "-":
                return -vals[0] if len(vals) == 1 else vals[0] - sum(vals[1:])
            return vals[0] / vals[1]
        key = self._atom(expr, b)
        if key in self.numeric:
            return self.numeric[key]
        raise StepError(f"numeric fluent {key} is not defined in the scene", "precondition")

    def holds(self, expr, facts: frozenset[str] | set[str], b: dict[str, str]) -> bool:
        if not expr:
            return True
        head = expr[0]
        if head == "and":
            return all(self.holds(e, facts, b) for e in expr[1:])
        if head == "or":
            return any(self.holds(e, facts, b) for e in expr[1:])
        if head == "not":
            return not self.holds(expr[1], facts, b)
        if head == "imply":
            return (not self.holds(expr[1], facts, b)) or self.holds(expr[2], facts, b)
        if head == "forall":
            return all(self.holds(expr[2], facts, nb) for nb in self._bindings(expr[1], b))
        if head == "exists":
            return any(self.holds(expr[2], facts, nb) for nb in self._bindings(expr[1], b))
        if head == "=" and all(isinstance(x, str) for x in expr[1:]) and not any(
            _is_number(x) for x in expr[1:]
        ):
            return self._term(expr[1], b) == self._term(expr[2], b)
        if head in ("=", "<", ">", "<=", ">="):
            x, y = self.value(expr[1], b), self.value(expr[2], b)
            return {"=": x == y, "<": x < y, ">": x > y, "<=": x <= y, ">=": x >= y}[head]
        return self._atom(expr, b) in facts

    def why_not(self, expr, facts, b: dict[str, str]) -> str:
        """The first part of a false formula that fails, as one line of text."""
        head = expr[0]
        if head == "and":
            for e in expr[1:]:
                if not self.holds(e, facts, b):
                    return self.why_not(e, facts, b)
        if head == "not" and isinstance(expr[1], list) and expr[1] and expr[1][0] not in _CONNECTIVES:
            return f"{self._atom(expr[1], b)} is true"
        if head not in _CONNECTIVES:
            return f"{self._atom(expr, b)} is false"
        return f"{_substitute(expr, b)} does not hold"

    # ------------------------------------------------------------------ steps
    def check(self, step: PlanStep, facts) -> tuple[Action, dict[str, str]]:
        """Ground ``step`` and check its precondition in ``facts``; :class:`StepError` if it fails."""
        action, b = self.ground(step)
        if action.pre is not None and not self.holds(action.pre, facts, b):
            raise StepError(f"{step}: precondition {self.why_not(action.pre, facts, b)}", "precondition")
        return action, b

    def cost(self, step: PlanStep) -> float:
        action, b = self.ground(step)
        return sum(self.value(c, b) for c in action.cost_terms)

    def apply(self, facts: frozenset[str], step: PlanStep, check: bool = True) -> frozenset[str]:
        """The state after ``step`` (preconditions checked unless ``check=False``)."""
        action, b = self.check(step, facts) if check else self.ground(step)
        adds: set[str] = set()
        dels: set[str] = set()
        self._effect(action.effect, facts, b, adds, dels)
        return frozenset((facts - dels) | adds)

    def _effect(self, eff, facts, b, adds: set, dels: set) -> None:
        if not eff:
            return
        head = eff[0]
        if head == "and":
            for e in eff[1:]:
                self._effect(e, facts, b, adds, dels)
        elif head == "not":
            dels.add(self._atom(eff[1], b))
        elif head == "forall":
            for nb in self._bindings(eff[1], b):
                for e in eff[2:]:
                    self._effect(e, facts, nb, adds, dels)
        elif head == "when":
            if self.holds(eff[1], facts, b):
                self._effect(eff[2], facts, b, adds, dels)
        elif head in ("increase", "decrease", "assign", "scale-up", "scale-down"):
            return  # costs are computed by cost()
        else:
            adds.add(self._atom(eff, b))

    def run(self, facts: frozenset[str], steps: list[PlanStep]) -> list[frozenset[str]]:
        """The states after each step (preconditions checked)."""
        out = []
        for s in steps:
            facts = self.apply(facts, s)
            out.append(facts)
        return out

    def first_achieving(self, facts: frozenset[str], steps: list[PlanStep], goal: list[str]) -> int | None:
        """How many steps of ``steps`` it takes until every atom of ``goal`` holds (0: already),
        or None when the plan never achieves it (or breaks on the way)."""
        want = set(goal)
        if want <= facts:
            return 0
        for i, s in enumerate(steps):
            try:
                facts = self.apply(facts, s)
            except StepError:
                return None
            if want <= facts:
                return i + 1
        return None


@dataclass
class Replay:
    """What replaying a plan found: the cost of each step that ran, the final state, and
    the first step that could not run (0-based) with why."""

    step_costs: list[float]
    facts: frozenset[str]
    failed_step: int | None = None
    error: str | None = None


def replay(world: World, facts: frozenset[str], steps: list[PlanStep], unit_cost: bool = False) -> Replay:
    """Apply ``steps`` from ``facts``, checking each precondition, and cost each step (the
    domain's ``(increase (total-cost) ...)`` terms; 1 each with ``unit_cost``)."""
    costs: list[float] = []
    for i, step in enumerate(steps):
        try:
            action, b = world.check(step, facts)
            cost = 1.0 if unit_cost else sum(world.value(c, b) for c in action.cost_terms)
            adds: set[str] = set()
            dels: set[str] = set()
            world._effect(action.effect, facts, b, adds, dels)
        except StepError as exc:
            return Replay(costs, facts, i, str(exc))
        facts = frozenset((facts - dels) | adds)
        costs.append(float(cost))
    return Replay(costs, facts)


def step_done(env, trace: list, i: int, ts) -> bool:
    """For executors: record executed step ``i`` in ``trace``, call the environment's
    ``on_step`` and ``stop`` hooks; True when the executor must stop there (interrupted)."""
    trace.append(ts)
    if env.on_step is not None:
        env.on_step(i, ts)
    return env.stop is not None and bool(env.stop(i, ts))


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def _substitute(expr, b: dict[str, str]) -> str:
    if isinstance(expr, list):
        return "(" + " ".join(_substitute(e, b) for e in expr) + ")"
    return b.get(expr, expr)
