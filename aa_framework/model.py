"""The data that flows through a run: tasks, states, plans, traces, anticipations.

Everything here is a pydantic model, so it validates on the way in and serialises to
JSON on the way out (``model.model_dump(mode="json")``). Ground atoms are canonical
strings, ``"(at apple fridge)"``: lower case, one space between terms, always in
parentheses. :func:`atom` makes one from any spelling.
"""

from __future__ import annotations

import difflib
import re
from enum import Enum
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from .errors import BadInput

_SPACES = re.compile(r"\s+")


def atom(text: str | tuple[str, ...] | list[str]) -> str:
    """The canonical form of a ground atom: ``atom("( At  Apple fridge)") == "(at apple fridge)"``."""
    if isinstance(text, (tuple, list)):
        parts = [str(p) for p in text]
    else:
        inner = text.strip()
        if inner.startswith("(") and inner.endswith(")"):
            inner = inner[1:-1]
        parts = _SPACES.split(inner.strip())
    parts = [p.lower() for p in parts if p]
    if not parts:
        raise ValueError(f"empty atom: {text!r}")
    return "(" + " ".join(parts) + ")"


def atom_terms(text: str) -> tuple[str, ...]:
    """``("at", "apple", "fridge")`` for ``"(at apple fridge)"``: predicate first."""
    return tuple(atom(text)[1:-1].split(" "))


def normalise_name(text: str) -> str:
    """How task names are compared: case, spacing, underscores and hyphens do not matter."""
    return _SPACES.sub(" ", re.sub(r"[_\-]+", " ", text)).strip().lower()


class Model(BaseModel):
    """Base of the framework's records: unknown fields are errors."""

    model_config = ConfigDict(extra="forbid", defer_build=True)


# ---------------------------------------------------------------------------- tasks


class Task(Model):
    """One high-level task of the library, e.g. "Cut the vegetable"."""

    id: str = Field(description="Stable identifier, e.g. 'cut_vegetable'.")
    name: str = Field(description="Human name, as the language model sees it.")
    activity: str | None = Field(None, description="Activity it belongs to; None for extra tasks.")
    position: int | None = Field(None, description="0-based position within its activity.")
    goal: list[str] = Field(description="Ground atoms that hold once the task is done.")
    agent_busy: bool = Field(True, description="False when the task runs without the agent (a machine).")
    kind: Literal["routine", "context", "undo"] = "routine"
    description: str = ""

    @field_validator("goal")
    @classmethod
    def _canonical_goal(cls, value: list[str]) -> list[str]:
        return [atom(a) for a in value]


class TaskLibrary(Model):
    """The closed set of tasks an anticipator may choose from, and the activities' order."""

    tasks: list[Task]
    activities: dict[str, list[str]] = Field(
        default_factory=dict, description="Activity name -> its task ids, in their fixed order."
    )
    priorities: dict[str, float] = Field(
        default_factory=dict, description="Activity name -> how early in a day it tends to run."
    )

    def model_post_init(self, __context: Any) -> None:
        self._by_id = {t.id: t for t in self.tasks}
        self._by_name = {normalise_name(t.name): t for t in self.tasks}
        self._by_name.update({normalise_name(t.id): t for t in self.tasks})

    def __getitem__(self, task_id: str) -> Task:
        return self.get(task_id)

    def __contains__(self, task_id: object) -> bool:
        return task_id in self._by_id

    def __iter__(self):  # type: ignore[override]
        return iter(self.tasks)

    def __len__(self) -> int:
        return len(self.tasks)

    def ids(self) -> list[str]:
        return [t.id for t in self.tasks]

    def get(self, task_id: str) -> Task:
        """The task with this id; :class:`BadInput` (with the closest ids) otherwise."""
        try:
            return self._by_id[task_id]
        except KeyError:
            raise BadInput(f"unknown task {task_id!r}{self._suggest(task_id)}") from None

    def find(self, text: str) -> Task | None:
        """The task whose id or name matches ``text`` after normalising case and spacing."""
        return self._by_name.get(normalise_name(text))

    def resolve(self, text: str) -> Task:
        """Like :meth:`find`, but unknown names are a :class:`BadInput`."""
        task = self.find(text)
        if task is None:
            raise BadInput(f"unknown task {text!r}{self._suggest(text)}")
        return task

    def _suggest(self, text: str) -> str:
        close = difflib.get_close_matches(text, self.ids() + [t.name for t in self.tasks], n=3)
        return f" (did you mean {', '.join(map(repr, close))}?)" if close else ""


# ---------------------------------------------------------------------------- states


class Scene(Model):
    """An initial state: the objects, the true atoms, and static numbers such as travel times."""

    name: str
    objects: dict[str, str] = Field(description="Object name -> PDDL type.")
    init: list[str] = Field(description="Ground atoms true at the start.")
    numeric: dict[str, float] = Field(
        default_factory=dict, description="Static numeric fluents, e.g. '(travel kitchen pantry)': 80."
    )
    description: str = ""

    @field_validator("init")
    @classmethod
    def _canonical_init(cls, value: list[str]) -> list[str]:
        return sorted({atom(a) for a in value})

    @field_validator("numeric")
    @classmethod
    def _canonical_numeric(cls, value: dict[str, float]) -> dict[str, float]:
        return {atom(k): float(v) for k, v in value.items()}

    def state(self) -> "State":
        return State(facts=frozenset(self.init))


class State(Model):
    """The atoms that are true now (closed world: everything else is false)."""

    model_config = ConfigDict(extra="forbid", frozen=True, defer_build=True)

    facts: frozenset[str]

    @field_validator("facts", mode="before")
    @classmethod
    def _canonical(cls, value: Any) -> frozenset[str]:
        return frozenset(atom(a) for a in value)

    def holds(self, goal: list[str] | str) -> bool:
        goals = [goal] if isinstance(goal, str) else goal
        return all(atom(g) in self.facts for g in goals)

    def missing(self, goal: list[str]) -> list[str]:
        return [g for g in (atom(x) for x in goal) if g not in self.facts]


# ---------------------------------------------------------------------------- planning


class SoftGoal(Model):
    """A goal the planner may drop: achieving ``atoms`` is worth ``utility`` (in cost units)."""

    label: str = Field(description="What it stands for, usually a task id.")
    atoms: list[str]
    utility: float = Field(gt=0)


class PlanningProblem(Model):
    """What a planner gets: PDDL text for the domain and the problem (whose goal is the hard
    goal), plus optional soft goals. File paths are kept for error messages only."""

    name: str = "problem"
    domain: str = Field(description="PDDL domain text.")
    problem: str = Field(description="PDDL problem text; its :goal is the hard goal.")
    soft_goals: list[SoftGoal] = Field(default_factory=list)
    bound: float | None = Field(
        None, description="The cost of a plan already in hand: only cheaper plans are of use. Planners that "
        "can prune by it may; a plan at or above it is still a result (the caller compares)."
    )
    domain_path: str | None = None
    problem_path: str | None = None


class PlanStatus(str, Enum):
    SOLVED = "solved"
    SOLVED_OPTIMALLY = "solved-optimally"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    ERROR = "error"


class PlanStep(Model):
    """One ground action of a plan, with its cost (seconds in the household domain)."""

    action: str
    args: list[str] = Field(default_factory=list)
    cost: float = 0.0

    def __str__(self) -> str:
        return "(" + " ".join([self.action, *self.args]) + ")"


class PlanResult(Model):
    """What a planner returns. ``cost`` is recomputed from the domain, not the engine's claim."""

    status: PlanStatus
    steps: list[PlanStep] = Field(default_factory=list)
    cost: float | None = None
    planning_time: float = Field(0.0, description="Wall-clock seconds, translation included.")
    engine: str = ""
    configuration: str | None = None
    dropped_goals: list[str] = Field(default_factory=list, description="Soft goals left out.")
    message: str | None = Field(None, description="Why it failed, in one line.")
    log: str | None = Field(None, description="The engine's output, kept on failure.")
    command: list[str] | None = Field(None, description="The engine's command line, where known.")

    @property
    def solved(self) -> bool:
        return self.status in (PlanStatus.SOLVED, PlanStatus.SOLVED_OPTIMALLY)

    @property
    def length(self) -> int:
        return len(self.steps)


# ---------------------------------------------------------------------------- acting


class TraceStep(Model):
    """One executed (or attempted) step."""

    step: PlanStep
    start: float = Field(description="Seconds since the episode began, in domain time.")
    duration: float
    ok: bool = True
    error: str | None = None


class ExecutionResult(Model):
    """What an executor returns: what ran, the state it left, and the time it took."""

    status: Literal["completed", "failed", "interrupted"]
    trace: list[TraceStep] = Field(default_factory=list)
    state: State
    elapsed: float = Field(0.0, description="Domain seconds: the sum of the executed steps' durations.")
    failed_step: int | None = None
    error: str | None = None
    notes: list[str] = Field(default_factory=list)
    details: dict[str, Any] = Field(default_factory=dict, description="Executor-specific extras.")


# ---------------------------------------------------------------------------- anticipating


class AnticipationRequest(Model):
    """What an anticipator is asked."""

    observed: list[str] = Field(description="Task ids seen so far today, in order.")
    horizon: int = Field(ge=0, description="How many tasks to anticipate.")
    tasks: TaskLibrary
    history: list[list[str]] = Field(default_factory=list, description="Earlier days' routines.")
    context: str | None = Field(None, description="Free text such as 'Today is Monday...'.")
    state: State | None = Field(None, description="The world now, when the caller has it.")
    seed: int = 0
    future: list[str] | None = Field(
        None, description="The routine's true next tasks. Only oracle-style plugins may look."
    )


class Anticipation(Model):
    """An anticipator's answer: the ordered task ids it expects next."""

    tasks: list[str]
    confidence: list[float] | None = None
    hallucinated: list[str] = Field(default_factory=list, description="Names outside the task library.")
    repeats: int = Field(0, description="Repeated or already observed tasks that were dropped.")
    answered: list[str] | None = Field(
        None, description="The answer as the model gave it, before it was cleaned (cut to the horizon): task ids "
        "where a name was known, the name where not, repeats and tasks already seen kept; what the paper's "
        "measures score. None: the same as tasks."
    )
    fallback: str | None = Field(None, description="The plugin that answered instead, and why.")
    usage: dict[str, Any] = Field(default_factory=dict, description="Tokens, cost, latency, retries.")
    raw: str | None = Field(None, description="The model's raw text, when there was one.")
