"""The prompts: template files in ``aa_plugins/prompts`` filled with :class:`string.Template`
(``$name``; a missing variable is a :class:`BadInput`), replaced by a folder (``prompt_dir``)
or single files (``*_template`` options).

Two kinds of prompt are built here. The chat prompt (:meth:`LLMPrompts.messages`) follows
the paper: the task library as JSON, the earlier days' routines, optionally three worked
examples and the person's words, then today's tasks, then a question (the whole list, or
one step). The scoring prompt (:meth:`LLMPrompts.scoring`) is plain text for a model to
continue: the earlier days (and, with ``examples``, example days) as lists of task names,
one a line, then today's list so far; what stays the same during a day comes first, so
its evaluation is reused.
"""

from __future__ import annotations

import json
import random
import string
from importlib import resources
from pathlib import Path
from typing import Any

from aa_framework import AnticipationRequest, BadInput, TaskLibrary

# the routine generator's seeds of the three worked example days (the ``example_seeds`` option;
# the third since 2026-12-25: docs/anticipators.md, "All pairs, and a third day")
EXAMPLE_SEEDS = (900_001, 900_002, 900_023)

TEMPLATES = ("system", "user", "example", "examples", "context", "question", "step", "retry",
             "score", "score_day", "score_context")


class Prompts:
    """The prompt templates: package defaults, a folder of replacements, or single files."""

    def __init__(self, folder: str | None = None, files: dict[str, str | None] | None = None):
        self.text: dict[str, str] = {}
        for name in TEMPLATES:
            path = (files or {}).get(name)
            if path is None and folder is not None and (Path(folder) / f"{name}.txt").is_file():
                path = str(Path(folder) / f"{name}.txt")
            if path is not None:
                try:
                    self.text[name] = Path(path).read_text(encoding="utf-8")
                except OSError as exc:
                    raise BadInput(f"cannot read prompt template {name!r}: {exc.strerror}", path) from None
            else:
                self.text[name] = resources.files("aa_plugins.prompts").joinpath(f"{name}.txt").read_text("utf-8")
        if folder is not None and not Path(folder).is_dir():
            raise BadInput(f"prompt_dir is not a folder: {folder}")

    def fill(self, name: str, **values: Any) -> str:
        try:
            return string.Template(self.text[name]).substitute(values)
        except KeyError as exc:
            known = ", ".join(sorted(values))
            raise BadInput(f"prompt template {name!r} uses ${exc.args[0]}, which is not one of: {known}") from None
        except ValueError as exc:  # a lone "$"
            raise BadInput(f"prompt template {name!r}: {exc} (write $$ for a dollar sign)") from None


def ids_json(ids: list[str]) -> str:
    return json.dumps(list(ids))


def library_json(library: TaskLibrary, include_extra: bool) -> str:
    """The task library as JSON, compact: activity -> its task ids in order (tasks outside
    any activity under "other", when ``include_extra``). Small models pay per token."""
    groups: dict[str, list[str]] = {name: list(ids) for name, ids in library.activities.items()}
    other = [t.id for t in library if t.activity is None]
    if include_extra and other:
        groups["other"] = other
    return json.dumps(groups)


def library_names_json(library: TaskLibrary, include_extra: bool) -> str:
    """The task library as JSON with the human names: a list of {id, name, activity}."""
    tasks = [
        {"id": t.id, "name": t.name, **({"activity": t.activity} if t.activity else {})}
        for t in library
        if t.activity is not None or include_extra
    ]
    return json.dumps(tasks)


class LLMPrompts(Prompts):
    """The prompts of one anticipator (``examples`` on or off)."""

    def __init__(self, folder: str | None, files: dict[str, str | None], examples: bool, examples_at: str = "end",
                 example_seeds: tuple[int, ...] = EXAMPLE_SEEDS, day_activities: bool = False):
        super().__init__(folder, files)
        self.examples = examples
        self.examples_at = examples_at
        self.example_seeds = tuple(example_seeds)
        self.day_activities = day_activities

    def messages(self, request: AnticipationRequest) -> list[dict[str, str]]:
        """The system and user messages for ``request`` (without the final question)."""
        extra = request.context is not None
        history = "\n".join(f"Day {i + 1}: {ids_json(day)}" for i, day in enumerate(request.history)) or "(none)"
        examples = ""
        if self.examples:
            shown = [
                self.fill("example", number=i + 1, observed=ids_json(obs), answer=json.dumps({"tasks": ans}))
                for i, (obs, ans) in enumerate(worked_examples(request, self.example_seeds))
            ]
            examples = self.fill("examples", examples="\n".join(shown)) if shown else ""
        context = self.fill("context", context=request.context) if request.context else ""
        user = self.fill(
            "user",
            tasks=library_json(request.tasks, extra),
            tasks_with_names=library_names_json(request.tasks, extra),
            history=history,
            examples=examples,
            context=context,
            observed=ids_json(request.observed) if request.observed else "[] (none yet)",
            horizon=request.horizon,
        )
        return [{"role": "system", "content": self.fill("system")}, {"role": "user", "content": user}]

    # --- the scoring prompt

    @staticmethod
    def line(library: TaskLibrary, task_id: str) -> str:
        """One task in a day's list: its name and the line's end."""
        return library[task_id].name + "\n"

    def day_end(self) -> tuple[str, str] | None:
        """What follows a task's name in a day's list when the day ends there, and when it goes
        on (the line's end alone): with the default ``score_day`` template, a blank line
        (``"\n\n"``) against ``"\n"``. None when the template puts nothing after a day's
        tasks, so that its end does not show (then no anticipation ends before its horizon)."""
        marker = "\x00TASKS\x00"
        tail = self.fill("score_day", number=1, tasks=marker).partition(marker)[2]
        return ("\n" + tail, "\n") if tail else None

    def number(self, library: TaskLibrary, number: int, day: list[str]) -> str:
        """A whole day's ``$number`` in its header: with ``day_activities`` the activities it
        holds follow it, in the library's order ("2 (Cooking, Gardening)"); today's header
        never has them (they are what is not known yet)."""
        if not self.day_activities:
            return str(number)
        held = [name for name, ids in library.activities.items() if any(t in ids for t in day)]
        return f"{number} ({', '.join(held)})" if held else str(number)

    def scoring(self, request: AnticipationRequest) -> tuple[str, str]:
        """(what stays the same during the day, today's part so far). The example days come
        after the earlier days (``examples_at: end``: the days nearest to today are shaped
        like today) or before them (``start``)."""
        lib = request.tasks
        days = [list(d) for d in request.history]
        if self.examples:
            shown = [obs + ans for obs, ans in example_days(request, self.example_seeds)]
            days = days + shown if self.examples_at == "end" else shown + days
        text = "".join(
            self.fill("score_day", number=self.number(lib, i + 1, day), tasks="".join(self.line(lib, t) for t in day))
            for i, day in enumerate(days)
        )
        context = self.fill("score_context", context=request.context) if request.context else ""
        today = f"Day {len(days) + 1}:\n" + "".join(self.line(lib, t) for t in request.observed)
        marker = "\x00TODAY\x00"
        whole = self.fill("score", days=text, context=context, today=marker)
        before, _, after = whole.partition(marker)
        if after:  # a template that puts something after today: nothing to reuse
            return "", before + today + after
        return before, today


def example_days(request: AnticipationRequest,
                 seeds: tuple[int, ...] = EXAMPLE_SEEDS) -> list[tuple[list[str], list[str]]]:
    """Whole example days for the scoring prompt, shaped like the request's worked examples."""
    return worked_examples(request.model_copy(update={"horizon": 10_000}), seeds)


def shows_day(library: TaskLibrary, day: list[str], seeds: tuple[int, ...] = EXAMPLE_SEEDS) -> bool:
    """Whether ``day`` (a whole routine) is one of the example days that the scoring prompt
    shows for some part of it: the generator makes one day per set of activities, so a real
    day can be an example day, its answers included (docs/anticipators.md, "The prompt");
    ``example_seeds`` moves them."""
    return any(day in [o + a for o, a in example_days(AnticipationRequest(observed=day[:k], horizon=1, tasks=library,
                                                                          history=[]), seeds)]
               for k in range(1, len(day)))


def worked_examples(request: AnticipationRequest,
                    seeds: tuple[int, ...] = EXAMPLE_SEEDS) -> list[tuple[list[str], list[str]]]:
    """As many partial days as ``seeds`` (the ``example_seeds`` option) and their expected
    continuations, shaped like ``request`` and seeded apart from any real day. When today's
    tasks are each the first task of its activity (the paper's anticipation prompts), an
    example does the same for as many activities drawn with its seed, and expects their
    remaining tasks: the same examples for every request, but that a draw of today's very
    activities (whose answer is today's), or one drawn already, is replaced by the draw of
    the next seed after the last of ``seeds``, so that no example holds today's answer (none
    when today has every activity). Otherwise it cuts a routine of the domain's generator
    (one for each seed) after as many tasks as were observed (falling back to the earlier
    days). Answers are cut to the horizon."""
    lib = request.tasks
    firsts = {ids[0]: name for name, ids in lib.activities.items() if ids}
    observed = list(request.observed)
    out: list[tuple[list[str], list[str]]] = []
    if observed and all(t in firsts for t in observed) and len(set(observed)) == len(observed):
        names = list(lib.activities)
        k = min(len(observed), len(names))
        today = {firsts[t] for t in observed}
        drawn: list[set[str]] = []
        count, after = len(seeds), max(seeds, default=EXAMPLE_SEEDS[-1]) + 1
        for seed in [*seeds, *range(after, after + 64)]:
            if len(out) == count:
                break
            chosen = random.Random(seed).sample(names, k)
            if set(chosen) == today or set(chosen) in drawn:
                continue
            drawn.append(set(chosen))
            chosen.sort(key=lambda a: (-lib.priorities.get(a, 0.0), names.index(a)))
            rest = [t for a in chosen for t in lib.activities[a][1:]]
            out.append(([lib.activities[a][0] for a in chosen], rest[: request.horizon]))
        return out
    try:
        from aa_framework.routines import generate_routine

        routines = [generate_routine(lib, activities=min(3, len(lib.activities)) or None, seed=seed) for seed in seeds]
    except Exception:  # no generator for this library: use earlier days
        routines = [list(day) for day in request.history[:len(seeds)]]
    cut = max(1, len(observed))
    for r in routines:
        if len(r) > cut:
            out.append((r[:cut], r[cut: cut + request.horizon]))
    return out
