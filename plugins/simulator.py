"""The ``simulator`` executor: runs a plan on the PDDL state itself.

Each ground step is checked against the state (types, preconditions, negative ones
too) and applied; its duration is the action's cost in the domain
(``(increase (total-cost) ...)``, e.g. the travel time between two rooms). A step whose
precondition fails ends the run with status ``failed``, so the episode replans from the
real state. Two kinds of noise exercise that replanning, both seeded by ``env.seed``:

- ``failure_probability``: a step fails (its time is spent, its effects do not happen);
- ``misplace``: before a step, an object it uses is not where the state says: one of the
  object's location atoms (predicates in ``misplace_predicates``) points elsewhere.

``env.options["failure_probability"]`` (the episode's setting) raises the option's value.
"""

from __future__ import annotations

import random

from pydantic import BaseModel, ConfigDict, Field

from aa_framework import Environment, ExecutionResult, PlanStep, State, TraceStep, hookimpl
from aa_framework.simulation import StepError, World, step_done


class Simulator:
    """Applies each step to the PDDL state, checking preconditions; optional seeded noise."""

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid", defer_build=True)
        failure_probability: float = Field(0.0, ge=0, le=1, description="Chance that a step fails.")
        misplace: float = Field(
            0.0, ge=0, le=1, description="Chance, per step, that an object the step uses is somewhere else."
        )
        misplace_predicates: list[str] = Field(
            default_factory=lambda: ["obj_at", "at", "in", "on", "inside", "placed"],
            description="Location predicates (object first, place last) that misplacing may change.",
        )

    def __init__(self, options: Options | None = None):
        self.options = options or self.Options()

    def execute(self, plan: list[PlanStep], state: State, env: Environment) -> ExecutionResult:
        world = World(env.domain_pddl, env.scene)
        opts = self.options
        p_fail = max(opts.failure_probability, float(env.options.get("failure_probability", 0.0)))
        rng = random.Random(f"simulator:{env.seed}")
        facts = frozenset(state.facts)
        trace: list[TraceStep] = []
        notes: list[str] = []
        elapsed = 0.0

        def result(status: str, **kw) -> ExecutionResult:
            return ExecutionResult(
                status=status, trace=trace, state=State.model_construct(facts=facts), elapsed=elapsed, notes=notes, **kw
            )

        for i, step in enumerate(plan):
            start = env.start + elapsed
            if opts.misplace and rng.random() < opts.misplace:
                facts = self._misplace(world, facts, step, rng, notes)
            try:
                action, binding = world.check(step, facts)
                duration = sum(world.value(c, binding) for c in action.cost_terms)
            except StepError as exc:
                trace.append(TraceStep(step=step, start=start, duration=0.0, ok=False, error=str(exc)))
                details = {} if exc.kind == "precondition" else {"fault": exc.kind}
                return result("failed", failed_step=i, error=str(exc), details=details)
            done = step.model_copy(update={"cost": duration})
            if p_fail and rng.random() < p_fail:
                error = f"{step} failed (injected, failure_probability={p_fail:g})"
                elapsed += duration
                trace.append(TraceStep(step=done, start=start, duration=duration, ok=False, error=error))
                return result("failed", failed_step=i, error=error)
            facts = world.apply(facts, step, check=False)
            elapsed += duration
            if step_done(env, trace, i, TraceStep(step=done, start=start, duration=duration)):
                return result("interrupted")
        return result("completed")

    def _misplace(self, world: World, facts: frozenset[str], step: PlanStep, rng: random.Random, notes: list[str]):
        """Move one object the step names to another place of the right type."""
        preds = [p for p in self.options.misplace_predicates if p in world.info.predicates]
        args = {a.lower() for a in step.args}
        candidates = []
        for fact in sorted(facts):
            terms = fact[1:-1].split(" ")
            if terms[0] in preds and len(terms) >= 3 and terms[1] in args:
                candidates.append(terms)
        rng.shuffle(candidates)
        for terms in candidates:
            place_type = world.info.predicates[terms[0]][-1]
            others = [o for o in world.of_type(place_type) if o != terms[-1]]
            if not others:
                continue
            new = [*terms[:-1], rng.choice(others)]
            old_atom, new_atom = "(" + " ".join(terms) + ")", "(" + " ".join(new) + ")"
            notes.append(f"before {step}: {terms[1]} was misplaced: {old_atom} -> {new_atom}")
            return (facts - {old_atom}) | {new_atom}
        return facts


@hookimpl
def register_executors(register):
    register("simulator", Simulator)
