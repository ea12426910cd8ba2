"""The generate mode: the model writes its answer as JSON, which is parsed and matched.

``constrain: order`` with a backend that takes a JSON schema chooses step by step among
the allowed next tasks with an enum schema (:func:`stepwise`); otherwise the whole list
is asked for and validated, and re-asked with the error (:func:`whole`). Providers
without log-probabilities use this mode.
"""

from __future__ import annotations

import time
from typing import Any

from aa_framework import AnticipationFailed, AnticipationRequest

from .calls import Call
from .parsing import Malformed, Matched, allowed_next, match, names_in, parse_json
from .prompts import ids_json


class Stats:
    """What one anticipation's calls cost: calls, tokens, cost, retries, seconds."""

    def __init__(self, model: str):
        self.model = model
        self.calls: list[Call] = []
        self.raw: list[str] = []
        self.retries = 0
        self.started = time.perf_counter()

    def add(self, call: Call) -> None:
        self.calls.append(call)
        self.raw.append(call.text)

    def usage(self) -> dict[str, Any]:
        costs = [c.cost for c in self.calls]
        return {
            "model": self.model,
            "calls": len(self.calls),
            "cached_calls": sum(c.cached for c in self.calls),
            "prompt_tokens": sum(c.prompt_tokens for c in self.calls),
            "completion_tokens": sum(c.completion_tokens for c in self.calls),
            "cost": None if any(c is None for c in costs) else round(sum(costs), 8),
            "retries": self.retries,
            "transient_retries": sum(c.transient_retries for c in self.calls),
            "seconds": round(time.perf_counter() - self.started, 4),
        }


def parsable(key: str):
    """Whether a text is JSON naming tasks under ``key``: only such answers are cached."""

    def check(text: str) -> bool:
        try:
            return bool(names_in(parse_json(text), key=key))
        except Malformed:
            return False

    return check


def whole(llm, request: AnticipationRequest, base: list[dict], stats: Stats) -> Matched:
    """Ask for the whole list at once; validate it, re-ask with the error."""
    o = llm.options
    extra = request.context is not None
    question = llm.prompts.fill("question", horizon=request.horizon)
    longest = max(len(s) for t in request.tasks for s in (t.id, t.name))
    messages = [base[0], {"role": "user", "content": base[1]["content"] + question}]
    schema = {
        "type": "object",
        "properties": {"tasks": {"type": "array", "items": {"type": "string", "maxLength": longest + 8},
                                 "minItems": 1, "maxItems": request.horizon}},
        "required": ["tasks"],
    }
    max_tokens = o.max_tokens or 16 * request.horizon + 32
    error = ""
    for attempt in range(o.retries + 1):
        text = llm.call(messages, schema, max_tokens, request.seed, stats, usable=parsable("tasks"))
        try:
            names = names_in(parse_json(text))
        except Malformed as exc:
            error = str(exc)
        else:
            m = match(names, request, llm.order, extra)
            m.tasks = m.tasks[: request.horizon]
            m.answered = m.answered[: request.horizon] if m.answered is not None else None
            if m.tasks and not (llm.order and m.out_of_order and attempt < o.retries):
                return m
            if m.tasks:
                allowed = allowed_next(request.tasks, request.observed + m.tasks, extra)
                error = (f"{m.out_of_order[0]!r} cannot come next after {ids_json(m.tasks)}; "
                         f"the tasks that can come next are {ids_json(allowed)}")
            elif m.hallucinated:
                error = f"none of {ids_json(m.hallucinated[:5])} is a known task id"
            elif m.out_of_order:
                allowed = allowed_next(request.tasks, list(request.observed), extra)
                error = f"{m.out_of_order[0]!r} cannot come next; the tasks that can come next are {ids_json(allowed)}"
            else:
                error = "it named no task that was not already seen"
            if attempt == o.retries and m.tasks:
                return m
        stats.retries += attempt < o.retries
        messages = messages + [
            {"role": "assistant", "content": text},
            {"role": "user", "content": llm.prompts.fill("retry", error=error)},
        ]
    raise AnticipationFailed(f"{o.model}: no usable answer after {o.retries + 1} tries: {error}")

# --- constrained: choose among the allowed next tasks, one at a time

def stepwise(llm, request: AnticipationRequest, base: list[dict], stats: Stats) -> tuple[list[str], dict]:
    """Choose among the allowed next tasks, one call per task, with an enum schema."""
    o = llm.options
    extra = request.context is not None
    chosen: list[str] = []
    rejected: dict[str, Any] = {"hallucinated": [], "repeats": 0, "out_of_order": []}
    max_tokens = o.max_tokens or 32
    while len(chosen) < request.horizon:
        allowed = allowed_next(request.tasks, list(request.observed) + chosen, extra)
        if not allowed:
            break
        step = llm.prompts.fill("step", anticipated=ids_json(chosen) if chosen else "(none yet)",
                                 allowed=ids_json(allowed))
        messages = [base[0], {"role": "user", "content": base[1]["content"] + step}]
        schema: dict[str, Any] = {"type": "string", "enum": allowed}  # a bare string: fewest tokens
        if not llm.local:  # providers' structured output wants an object at the root
            schema = {"type": "object", "properties": {"task": schema}, "required": ["task"]}
        for attempt in range(o.retries + 1):
            text = llm.call(messages, schema, max_tokens, request.seed, stats, usable=parsable("task"))
            try:
                names = names_in(parse_json(text), key="task")[:1]
                if not names:
                    raise Malformed("it named no task")
            except Malformed as exc:
                error = str(exc)
            else:
                m = match(names, request, True, extra, before=chosen)
                if m.tasks:
                    chosen.append(m.tasks[0])
                    break
                rejected["hallucinated"] += m.hallucinated
                rejected["repeats"] += m.repeats
                rejected["out_of_order"] += m.out_of_order
                error = f"{names[0]!r} is not one of {ids_json(allowed)}"
            if attempt == o.retries:
                if chosen:
                    return chosen, rejected
                raise AnticipationFailed(f"{o.model}: no usable answer after {o.retries + 1} tries: {error}")
            stats.retries += 1
            messages = messages + [
                {"role": "assistant", "content": text},
                {"role": "user", "content": llm.prompts.fill("retry", error=error)},
            ]
    return chosen, rejected
