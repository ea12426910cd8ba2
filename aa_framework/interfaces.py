"""The interfaces of plugins, as :class:`typing.Protocol` classes for plugin authors.

A plugin needs no base class: the registry builds whatever class it is given. These
protocols say what the core calls, so that a type checker (mypy, pyright) can check a
plugin against them, and :func:`conforms` checks a class at run time (the test suite
checks every built-in plugin with it)::

    from aa_framework.interfaces import Anticipator

    class MyAnticipator:
        def anticipate(self, request: AnticipationRequest) -> Anticipation: ...

    _: type[Anticipator] = MyAnticipator      # a type checker verifies the method

Optional methods the core uses when a plugin has them: ``anticipate_many(requests)`` on
an anticipator (several requests at once: :class:`BatchAnticipator`), ``versions()`` on any
plugin (what it runs on, for the results folder: :class:`Versioned`). Domains subclass
:class:`aa_framework.Domain` instead.
"""

from __future__ import annotations

import inspect
import typing
from typing import Any, Callable, Iterable, Iterator, Protocol, runtime_checkable

from .model import Anticipation, AnticipationRequest, ExecutionResult, PlanningProblem, PlanResult, PlanStep, State
from .world import AnticipationFailed, Environment


@runtime_checkable
class Anticipator(Protocol):
    """Which tasks come next: ``request.horizon`` task ids from ``request.tasks``, in order.
    Raise :class:`aa_framework.AnticipationFailed` when there is no usable answer."""

    def anticipate(self, request: AnticipationRequest) -> Anticipation: ...


@runtime_checkable
class BatchAnticipator(Anticipator, Protocol):
    """An anticipator that answers several requests at once (the experiments use it): one
    answer, or an :class:`AnticipationFailed`, per request, in order."""

    def anticipate_many(self, requests: list[AnticipationRequest]) -> list[Anticipation | AnticipationFailed]: ...


@runtime_checkable
class Planner(Protocol):
    """A plan for ``problem`` (PDDL text) within ``time_limit`` seconds, enforced by the planner."""

    def solve(self, problem: PlanningProblem, time_limit: float) -> PlanResult: ...


@runtime_checkable
class Executor(Protocol):
    """Run ``plan`` from ``state``: report each step with ``env.on_step``, stop when
    ``env.stop`` says so, return the trace, the final state and the elapsed domain time."""

    def execute(self, plan: list[PlanStep], state: State, env: Environment) -> ExecutionResult: ...


@runtime_checkable
class Runner(Protocol):
    """Trials somewhere: ``function(item)`` for every item, yielded as each finishes (any order)."""

    def map(self, function: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]: ...


@runtime_checkable
class Versioned(Protocol):
    """What a plugin runs on: ``{"engines": {name: version}, "models": [{"model", "file",
    "sha256", ...}]}``, recorded in the results folder's run.json and summary."""

    def versions(self) -> dict[str, Any]: ...


PROTOCOLS: dict[str, type] = {"anticipator": Anticipator, "planner": Planner, "executor": Executor, "runner": Runner}


def conforms(cls: type, protocol: type) -> list[str]:
    """What ``cls`` lacks to implement ``protocol``: each method it must have, with as many
    positional parameters (beyond ``self``) as the protocol's; ``[]`` when it conforms."""
    problems = []
    members = {name: want for base in reversed(protocol.__mro__) if base not in (object, Protocol)
               and getattr(base, "_is_protocol", False) for name, want in vars(base).items()}
    for name, want in members.items():
        if name.startswith("_") or not callable(want):
            continue
        have = getattr(cls, name, None)
        if not callable(have):
            problems.append(f"{cls.__name__} has no method {name}()")
            continue
        n_want = _positional(want)
        n_have = _positional(have)
        accepts_more = any(p.kind is p.VAR_POSITIONAL for p in inspect.signature(have).parameters.values())
        if n_have < n_want and not accepts_more:
            problems.append(f"{cls.__name__}.{name}() takes {n_have} argument(s), the protocol passes {n_want}")
        required = [p for p in list(inspect.signature(have).parameters.values())[1:]
                    if p.default is p.empty and p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
        if len(required) > n_want:
            problems.append(f"{cls.__name__}.{name}() requires {len(required)} argument(s), the protocol passes {n_want}")
        ret = _hints(have).get("return")
        if ret is not None and not _fits(ret, _hints(want).get("return")):
            problems.append(f"{cls.__name__}.{name}() is annotated to return {ret}, the protocol wants "
                            f"{_hints(want).get('return')}")
    return problems


def _hints(fn: Any) -> dict[str, Any]:
    """Resolved annotations, or {} when they cannot be resolved (names only a type checker sees)."""
    try:
        return typing.get_type_hints(fn)
    except Exception:  # noqa: BLE001
        return {}


def _fits(have: Any, want: Any) -> bool:
    if want is None or have == want:
        return True
    return isinstance(have, type) and isinstance(want, type) and issubclass(have, want)


def _positional(fn: Any) -> int:
    params = list(inspect.signature(fn).parameters.values())[1:]  # without self
    return sum(1 for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD))
