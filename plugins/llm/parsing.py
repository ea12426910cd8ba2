"""Reading a model's answer: untrusted text, parsed as JSON (never evaluated), in linear
time and within a size cap, and matched against the closed task set."""

from __future__ import annotations

import json
import re
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from aa_framework import AnticipationRequest, TaskLibrary

MAX_ANSWER = 32_000  # characters of an answer that are read; a longer one is malformed
MAX_STARTS = 16  # JSON starts tried in prose, so parsing stays linear in the answer's size

_FENCE = re.compile(r"```(?:json)?[ \t]*\n?(.*?)```", re.S)
_START = re.compile(r"[\[{]")


class Malformed(ValueError):
    """The model's text is not JSON of the asked shape."""


def parse_json(text: str | None, limit: int = MAX_ANSWER) -> Any:
    """The first JSON value in ``text`` (code fences and prose around it are tolerated).

    An answer longer than ``limit`` characters is :class:`Malformed` without being read;
    at most :data:`MAX_STARTS` opening brackets are tried, each a linear scan, so a
    pathological answer (a megabyte of ``{``) costs linear time, not quadratic."""
    if text is None or not text.strip():
        raise Malformed("the answer was empty")
    if len(text) > limit:
        raise Malformed(f"the answer is {len(text)} characters long, more than the {limit} read")
    fenced = _FENCE.search(text)
    body = fenced.group(1) if fenced else text
    try:
        return json.loads(body)
    except (json.JSONDecodeError, RecursionError):
        pass
    decoder = json.JSONDecoder()
    for i, m in enumerate(_START.finditer(body)):
        if i == MAX_STARTS:
            break
        try:
            value, _ = decoder.raw_decode(body, m.start())
            return value
        except (json.JSONDecodeError, RecursionError):
            continue
    raise Malformed("the answer is not JSON" + (f": {body.strip()[:80]!r}" if body.strip() else " (it was empty)"))


def names_in(value: Any, key: str = "tasks") -> list[str]:
    """The list of names in ``{"tasks": [...]}`` (or a bare list, or ``{"task": x}``)."""
    if isinstance(value, dict):
        if key in value:
            value = value[key]
        elif "task" in value:
            value = [value["task"]]
        elif "tasks" in value:
            value = value["tasks"]
        else:
            raise Malformed(f'expected a JSON object with the key "{key}", got keys {sorted(value)[:5]}')
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list):
        raise Malformed(f"expected a list of task ids, got {type(value).__name__}")
    names = []
    for item in value:
        if isinstance(item, dict):
            item = item.get("id") or item.get("task") or item.get("name")
        if not isinstance(item, str):
            raise Malformed(f"expected task ids as strings, got {item!r}"[:120])
        names.append(item)
    return names


def allowed_next(library: TaskLibrary, done: list[str], include_extra: bool = False) -> list[str]:
    """The tasks that can come next: each activity's next task after its last done one
    (its first task if none is done), plus, with ``include_extra``, the tasks outside any
    activity that are not done yet."""
    seen = set(done)
    allowed = []
    for ids in library.activities.values():
        last = max((i for i, tid in enumerate(ids) if tid in seen), default=-1)
        if last + 1 < len(ids):
            allowed.append(ids[last + 1])
    if include_extra:
        allowed += [t.id for t in library if t.activity is None and t.id not in seen]
    return allowed


class Matched(BaseModel):
    model_config = ConfigDict(defer_build=True)  # built on first use, not when the plugin loads

    tasks: list[str] = Field(default_factory=list)
    hallucinated: list[str] = Field(default_factory=list)
    repeats: int = 0
    out_of_order: list[str] = Field(default_factory=list)
    answered: list[str] | None = None  # the names as given, mapped to ids where known (Anticipation.answered)


def match(names: list[str], request: AnticipationRequest, order: bool, include_extra: bool,
          before: list[str] | None = None) -> Matched:
    """Map names onto the task library; drop and count what does not fit."""
    out = Matched()
    done = list(request.observed) + list(before or [])
    out.answered = []
    for name in names:
        task = request.tasks.find(name)
        out.answered.append(name if task is None else task.id)
        if task is None:
            out.hallucinated.append(name)
            continue
        if task.id in done:
            out.repeats += 1
            continue
        if order and (out.out_of_order or task.id not in allowed_next(request.tasks, done, include_extra)):
            out.out_of_order.append(task.id)  # everything after the first violation is cut
            continue
        out.tasks.append(task.id)
        done.append(task.id)
    return out
