"""Domains: the PDDL, the task library, the scenes and the routines of a world.

A domain plugin registers a :class:`Domain` subclass. Most worlds are a folder laid
out like ``domains/household`` and need only :class:`FolderDomain`::

    my_world/
      domain.pddl          the PDDL domain (action costs in :metric total-cost)
      tasks.yaml           activities (ordered tasks with goals) and extra tasks
      scenes/default.yaml  initial states: objects, atoms, static numbers
      scenes/*.yaml        variants; ``extends: default`` starts from another scene

A bare ``domain.pddl`` + ``problem.pddl`` pair is :class:`PddlPairDomain`: one task,
the problem's goal, one scene, the problem's initial state.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from .errors import BadInput
from .model import PlanningProblem, Scene, SoftGoal, State, Task, TaskLibrary, atom
from .pddl import DomainInfo, read_domain, read_problem, read_text, same_domain, write_problem


class Domain:
    """The interface the pipeline uses. Subclasses override what their world needs."""

    name: str = "domain"
    folder: Path | None = None

    # --- what a subclass provides
    def pddl(self) -> str:
        raise NotImplementedError

    def tasks(self) -> TaskLibrary:
        raise NotImplementedError

    def scenes(self) -> list[str]:
        return ["default"]

    def scene(self, name: str = "default") -> Scene:
        raise NotImplementedError

    # --- routines: the paper's generator by default
    def routine(self, activities: int | None = None, seed: int = 0, generator: str = "paper") -> list[str]:
        """One day's tasks, in order."""
        from .routines import generate_routine

        if generator != "paper":
            raise BadInput(f"unknown routine generator {generator!r} (known: paper)")
        return generate_routine(self.tasks(), activities=activities, seed=seed)

    def history(self, days: int, seed: int = 0, activities: int | None = None) -> list[list[str]]:
        """Earlier days' routines for prompts: ``days`` routines, seeded apart from today's."""
        return [self.routine(activities=activities, seed=10_000 + seed * 101 + d) for d in range(days)]

    # --- shared machinery
    @functools.cached_property
    def info(self) -> DomainInfo:
        return read_domain(self.pddl(), where=self.pddl_path or f"{self.name}/domain.pddl")

    @property
    def pddl_path(self) -> str | None:
        return str(self.folder / "domain.pddl") if self.folder else None

    def file(self, relative: str) -> Path:
        """A data file of this domain, e.g. its VirtualHome mapping."""
        if self.folder is None:
            raise BadInput(f"domain {self.name!r} has no folder, so no {relative}")
        return self.folder / relative

    def goal_of(self, task_ids: list[str]) -> list[str]:
        """The conjunction of the tasks' goals, in order, without duplicates."""
        lib = self.tasks()
        seen: dict[str, None] = {}
        for tid in task_ids:
            for a in lib.get(tid).goal:
                seen.setdefault(a)
        return list(seen)

    def problem(
        self,
        scene: Scene,
        state: State,
        goals: list[str],
        soft_goals: list[SoftGoal] | None = None,
        name: str = "joint",
    ) -> PlanningProblem:
        """A planning problem from ``state`` with ``goals`` (atoms) hard and ``soft_goals`` soft."""
        text = write_problem(
            self.info.name,
            scene.objects,
            state.facts,
            goals,
            scene.numeric,
            name=name,
            metric="total-cost" in self.info.functions,
        )
        return PlanningProblem(
            name=name,
            domain=self.pddl(),
            problem=text,
            soft_goals=list(soft_goals or []),
            domain_path=self.pddl_path,
        )

    def check(self) -> list[str]:
        """Problems with the task library and scenes against the PDDL, one line each
        (tarski's typed reading of the domain; see :mod:`aa_framework.checks`)."""
        from .checks import check_domain

        return check_domain(self)


class FolderDomain(Domain):
    """A domain read from a folder (see the module docstring for the layout)."""

    def __init__(self, folder: str | Path, name: str | None = None):
        self.folder = Path(folder)
        self.name = name or self.folder.name
        if not (self.folder / "domain.pddl").is_file():
            raise BadInput(f"domain folder {self.folder} has no domain.pddl")

    @functools.lru_cache(maxsize=None)
    def pddl(self) -> str:
        return read_text(self.folder / "domain.pddl", "domain file")

    @functools.lru_cache(maxsize=None)
    def tasks(self) -> TaskLibrary:
        from .yamlio import load_yaml  # PyYAML when a file is read, not when a plugin loads

        path = self.folder / "tasks.yaml"
        data = load_yaml(path, "task library")
        if not isinstance(data, dict):
            raise BadInput("the task library must be a mapping with 'activities'", str(path))
        tasks: list[Task] = []
        activities: dict[str, list[str]] = {}
        priorities: dict[str, float] = {}
        for act, body in (data.get("activities") or {}).items():
            priorities[act] = float(body.get("priority", 0.5))
            ids = []
            for pos, raw in enumerate(body.get("tasks") or []):
                task = _task(raw, path, ("activities", act, "tasks", pos), activity=act, position=pos)
                tasks.append(task)
                ids.append(task.id)
            activities[act] = ids
        for i, raw in enumerate(data.get("extra") or []):
            tasks.append(_task(raw, path, ("extra", i)))
        seen: set[str] = set()
        for t in tasks:
            if t.id in seen:
                raise BadInput(f"task id {t.id!r} is defined twice", str(path))
            seen.add(t.id)
        return TaskLibrary(tasks=tasks, activities=activities, priorities=priorities)

    def scenes(self) -> list[str]:
        names = sorted(p.stem for p in (self.folder / "scenes").glob("*.yaml"))
        if "default" in names:
            names.remove("default")
            names.insert(0, "default")
        return names

    def scene(self, name: str = "default") -> Scene:
        return self._scene(name, ())

    @functools.lru_cache(maxsize=None)
    def _scene(self, name: str, children: tuple[str, ...]) -> Scene:
        path = self.folder / "scenes" / f"{name}.yaml"
        if not path.is_file():
            raise BadInput(f"unknown scene {name!r} for domain {self.name!r} (known: {', '.join(self.scenes())})")
        from .yamlio import load_yaml, where

        data = load_yaml(path, "scene") or {}
        if not isinstance(data, dict):
            raise BadInput("a scene is a mapping with objects, init and numeric", str(path))
        base: dict[str, Any] = {"objects": {}, "init": [], "numeric": {}}
        if parent := data.get("extends"):
            if parent == name or parent in children:
                raise BadInput(f"scene {name!r} extends itself (through {' -> '.join((*children, name, parent))})", where(path, ("extends",)))
            if not (self.folder / "scenes" / f"{parent}.yaml").is_file():
                raise BadInput(f"scene {name!r} extends unknown scene {parent!r}", where(path, ("extends",)))
            p = self._scene(parent, (*children, name))
            base = {"objects": dict(p.objects), "init": list(p.init), "numeric": dict(p.numeric)}
        objects = base["objects"]
        for key, value in (data.get("objects") or {}).items():
            # either  type: [names]  or  name: type
            if isinstance(value, list):
                objects.update({str(o): str(key) for o in value})
            else:
                objects[str(key)] = str(value)
        for obj in data.get("remove_objects") or []:
            objects.pop(obj, None)
        remove = {atom(a) for a in data.get("remove") or []}
        init = [a for a in base["init"] if atom(a) not in remove] + list(data.get("init") or [])
        numeric = {**base["numeric"], **(data.get("numeric") or {})}
        try:
            return Scene(
                name=name,
                objects=objects,
                init=init,
                numeric=numeric,
                description=data.get("description", ""),
            )
        except (ValidationError, ValueError) as exc:
            raise BadInput(f"bad scene: {exc}", str(path)) from None


def _task(raw: Any, path: Path, keys: tuple, **extra: Any) -> Task:
    from .yamlio import where

    if not isinstance(raw, dict):
        raise BadInput("a task is a mapping with id, name and goal", where(path, keys))
    try:
        return Task(**{**extra, **raw})
    except (ValidationError, ValueError) as exc:
        msg = exc.errors()[0]["msg"] if isinstance(exc, ValidationError) else str(exc)
        loc = ".".join(map(str, exc.errors()[0]["loc"])) if isinstance(exc, ValidationError) else ""
        raise BadInput(f"task {raw.get('id', '?')!r}: {loc} {msg}".replace("  ", " "), where(path, keys)) from None


class PddlPairDomain(Domain):
    """A bare ``domain.pddl`` + ``problem.pddl``: one task (the problem's goal), one scene."""

    def __init__(self, domain: str | Path, problem: str | Path):
        self.domain_file, self.problem_file = Path(domain), Path(problem)
        self._pddl = read_text(self.domain_file, "domain file")
        self._problem_text = read_text(self.problem_file, "problem file")
        self._info = read_problem(self._problem_text, str(self.problem_file))
        same_domain(read_domain(self._pddl, str(self.domain_file)), self._info, str(self.problem_file))
        self.name = self._info.name
        self.folder = self.domain_file.parent

    @property
    def pddl_path(self) -> str | None:
        return str(self.domain_file)

    def pddl(self) -> str:
        return self._pddl

    def tasks(self) -> TaskLibrary:
        goal = self._info.goal or []
        return TaskLibrary(tasks=[Task(id="goal", name=f"Goal of {self.name}", goal=goal)])

    def scene(self, name: str = "default") -> Scene:
        if name != "default":
            raise BadInput(f"a PDDL pair has one scene, 'default', not {name!r}")
        return Scene(name="default", objects=self._info.objects, init=self._info.init, numeric=self._info.numeric)

    def routine(self, activities: int | None = None, seed: int = 0, generator: str = "paper") -> list[str]:
        return ["goal"]

    def history(self, days: int, seed: int = 0, activities: int | None = None) -> list[list[str]]:
        return []

    def problem(self, scene, state, goals, soft_goals=None, name="joint") -> PlanningProblem:
        # The problem file as given when planning from its own initial state; otherwise ours.
        if self._info.goal is None or (state.facts == scene.state().facts and goals == self._info.goal):
            if soft_goals:
                raise BadInput("soft goals need a problem whose goal is a conjunction of atoms")
            return PlanningProblem(
                name=self.name,
                domain=self._pddl,
                problem=self._problem_text,
                domain_path=str(self.domain_file),
                problem_path=str(self.problem_file),
            )
        return super().problem(scene, state, goals, soft_goals, name)

    def check(self) -> list[str]:
        return []
