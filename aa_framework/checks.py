"""Checking a domain's task library and scenes against its PDDL, with tarski.

The PDDL domain is read by tarski into a typed first-order language; every atom of a
scene's initial state and of a task's goal is then built as a tarski term from the
scene's objects (constants of their declared sorts), so an unknown predicate, a wrong
number of arguments or an argument of the wrong type (``(holding carrot fridge)``: a
vegetable where a hand goes) is caught the way tarski's type system sees it, subtypes
included. Numbers (``(travel kitchen pantry)``) are checked against the functions.

:func:`check_domain` returns one line per problem, each starting with the file and line
where it is (for a :class:`~aa_framework.domain.FolderDomain`), then the task or scene
and the name at fault. ``Domain.check()`` calls it; ``aa validate`` prints the lines.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Callable

from .errors import AAError
from .model import Scene, Task, atom, atom_terms, normalise_name

if TYPE_CHECKING:
    from .domain import Domain

_ATOM = re.compile(r"\([^()]*\)")


@dataclass
class Signature:
    """What tarski read from a domain: its language and which predicates actions add."""

    language: Any
    added: set[str]  # predicates some action adds
    constants: dict[str, str]


@functools.lru_cache(maxsize=8)
def signature(pddl: str) -> Signature:
    """tarski's reading of a domain (cached per text). Raises ``ValueError`` with tarski's
    message when tarski cannot read it."""
    from tarski.io import PDDLReader

    reader = PDDLReader(raise_on_error=True)
    try:
        reader.parse_domain_string(pddl)
    except Exception as exc:  # tarski raises several kinds; all mean the same here
        raise ValueError(f"{type(exc).__name__}: {exc}") from None
    problem = reader.problem
    added: set[str] = set()
    for action in problem.actions.values():
        for eff in action.effects:
            if type(eff).__name__ == "AddEffect":
                added.add(eff.atom.predicate.name)
    lang = problem.language
    constants = {c.name: c.sort.name for c in lang.constants()}
    return Signature(lang, added, constants)


# ----------------------------------------------------------------------------- places


class Places:
    """Where a task or a scene's entry is written down, for messages ("file:line")."""

    def __init__(self, domain: "Domain"):
        self.domain = domain
        self.folder: Path | None = domain.folder

    def task(self, task: Task, lib_tasks: list[Task], goal: int | None = None) -> str:
        """``file:line: task 'id'``, at the task's ``goal``-th goal atom when given."""
        from .yamlio import where

        label = f"task {task.id!r}"
        if self.folder is None or not (self.folder / "tasks.yaml").is_file():
            return label
        path = self.folder / "tasks.yaml"
        if task.activity is not None and task.position is not None:
            keys: tuple = ("activities", task.activity, "tasks", task.position)
        else:
            extras = [t.id for t in lib_tasks if t.activity is None]
            keys = ("extra", extras.index(task.id)) if task.id in extras else ()
        if keys and goal is not None:
            keys = (*keys, "goal", goal)
        return f"{where(path, keys)}: {label}"

    def scene_files(self, name: str) -> list[Path]:
        """The scene's file and the files it extends, nearest first."""
        from .yamlio import load_yaml

        files: list[Path] = []
        if self.folder is None:
            return files
        seen: set[str] = set()
        while name and name not in seen:
            seen.add(name)
            path = self.folder / "scenes" / f"{name}.yaml"
            if not path.is_file():
                break
            files.append(path)
            try:
                data = load_yaml(path, "scene") or {}
            except AAError:
                break
            name = data.get("extends") if isinstance(data, dict) else None
        return files

    def scene(self, name: str, found: Callable[[str], bool] | None = None) -> str | None:
        """``file:line`` of the first line of the scene (or a scene it extends) where
        ``found(line)`` holds; the scene's file without a line otherwise; None without files."""
        files = self.scene_files(name)
        if not files:
            return None
        if found is not None:
            for path in files:
                for i, line in enumerate(path.read_text().splitlines(), 1):
                    if found(line.split("#", 1)[0]):
                        return f"{path}:{i}"
        return str(files[0])

    def scene_atom(self, name: str, text: str) -> str | None:
        want = atom(text)

        def found(line: str) -> bool:
            for m in _ATOM.finditer(line):
                try:
                    if atom(m.group(0)) == want:
                        return True
                except ValueError:
                    pass
            return False

        return self.scene(name, found)

    def scene_object(self, name: str, obj: str) -> str | None:
        word = re.compile(rf"(^|[\s\[,]){re.escape(obj)}($|[\s\],:])", re.IGNORECASE)
        return self.scene(name, lambda line: bool(word.search(line)) and "(" not in line)


# ----------------------------------------------------------------------------- checks


def term_problem(sig: Signature, terms: tuple[str, ...], objects: dict[str, str], function: bool = False) -> str | None:
    """Why ``(pred a b)`` is not a well-typed atom (or numeric term) of the language, or None."""
    from tarski.syntax import Constant

    lang = sig.language
    name, args = terms[0], terms[1:]
    kind = "function" if function else "predicate"
    try:
        symbol = lang.get_function(name) if function else lang.get_predicate(name)
    except Exception:
        other = "a predicate" if function and lang.has_predicate(name) else (
            "a function" if not function and lang.has_function(name) else None)
        return f"{name!r} is {other}, not a {kind}" if other else f"unknown {kind} {name!r}"
    consts = []
    for arg in args:
        typ = objects.get(arg) or sig.constants.get(arg)
        if typ is None:
            return f"unknown object {arg!r}"
        try:
            sort = lang.get_sort(typ)
        except Exception:
            return f"object {arg!r} has unknown type {typ!r}"
        consts.append(Constant(arg, sort))
    try:
        symbol(*consts)
    except Exception as exc:
        kind_name = type(exc).__name__
        if kind_name == "ArityMismatch":
            return f"{name} takes {symbol.arity} arguments, not {len(args)}"
        if kind_name == "SortMismatch":
            domain_sorts = symbol.domain if hasattr(symbol, "domain") else symbol.sort
            for arg, const, want in zip(args, consts, domain_sorts):
                if not lang.is_subtype(const.sort, want):
                    return f"{arg!r} is a {const.sort.name}, {name} wants a {want.name} there"
        return f"{kind_name}: {exc}"
    return None


def check_domain(domain: "Domain") -> list[str]:
    """Every problem of ``domain``'s task library and scenes against its PDDL, one line each."""
    places = Places(domain)
    pddl_where = domain.pddl_path or f"{domain.name}/domain.pddl"
    try:
        sig = signature(domain.pddl())
    except ValueError as exc:
        return [f"{pddl_where}: tarski cannot read the domain: {exc}"]
    except AAError as exc:
        return [str(exc)]
    lang = sig.language
    problems: list[str] = []

    try:
        lib = domain.tasks()
    except AAError as exc:
        return [str(exc)]

    scenes: dict[str, Scene] = {}
    for name in domain.scenes():
        try:
            scenes[name] = domain.scene(name)
        except AAError as exc:
            problems.append(str(exc))

    # a problem inherited from a parent scene is reported once, naming every scene it affects
    found: dict[tuple[str | None, str], list[str]] = {}
    for name, scene in scenes.items():
        for obj, typ in scene.objects.items():
            if not lang.has_sort(typ):
                found.setdefault((places.scene_object(name, typ), f"object {obj!r} has unknown type {typ!r}"), []).append(name)
            elif obj in sig.constants:
                found.setdefault((places.scene_object(name, obj), f"object {obj!r} is also a constant of the domain"), []).append(name)
        for a in scene.init:
            why = term_problem(sig, atom_terms(a), scene.objects)
            if why:
                found.setdefault((places.scene_atom(name, a), f"{a}: {why}"), []).append(name)
        for key, value in scene.numeric.items():
            why = term_problem(sig, atom_terms(key), scene.objects, function=True)
            if why is None and (value < 0 or value != int(value)):
                why = f"= {value:g}: action costs must be non-negative whole numbers (Fast Downward's rule)"
            if why:
                found.setdefault((places.scene_atom(name, key), f"{key} {why}" if why.startswith("=") else f"{key}: {why}"), []).append(name)
    for (place, detail), names_ in found.items():
        also = f" (and {', '.join(map(repr, names_[1:]))})" if len(names_) > 1 else ""
        problems.append(f"{place + ': ' if place else ''}scene {names_[0]!r}{also}: {detail}")

    all_tasks = list(lib)
    names: dict[str, str] = {}
    for task in all_tasks:
        where = places.task(task, all_tasks)
        key = normalise_name(task.name)
        if key in names and names[key] != task.id:
            problems.append(f"{where}: name {task.name!r} is also the name of task {names[key]!r}")
        names.setdefault(key, task.id)
        if not task.goal:
            problems.append(f"{where}: has an empty goal")
        for i, a in enumerate(task.goal):
            where = places.task(task, all_tasks, goal=i)
            terms = atom_terms(a)
            reported = False
            missing_in: list[str] = []
            for sname, scene in scenes.items():
                why = term_problem(sig, terms, scene.objects)
                if why is None:
                    continue
                if why.startswith("unknown object") and any(
                    term_problem(sig, terms, s.objects) is None for s in scenes.values()
                ):
                    missing_in.append(sname)
                    continue
                problems.append(f"{where}: goal {a}: {why}")
                reported = True
                break
            if missing_in and not reported:
                problems.append(f"{where}: goal {a} names an object that scene(s) {', '.join(missing_in)} lack")
            if not reported and lang.has_predicate(terms[0]) and terms[0] not in sig.added:
                never = [s for s, sc in scenes.items() if a not in sc.init]
                if never:
                    problems.append(
                        f"{where}: goal {a} can never become true in scene(s) {', '.join(never)}:"
                        f" no action adds {terms[0]!r}"
                    )

    for act, ids in lib.activities.items():
        for tid in ids:
            if tid not in lib:
                problems.append(f"activity {act!r}: unknown task {tid!r}")
        for tid in ids:
            if tid in lib and lib.get(tid).activity not in (None, act):
                problems.append(f"activity {act!r}: task {tid!r} belongs to activity {lib.get(tid).activity!r}")
    return problems
