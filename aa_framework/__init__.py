"""aa-framework: anticipate upcoming household tasks with a language model, plan them
jointly with a classical planner, act in simulation.

Everything a plugin needs is importable from here::

    from aa_framework import hookimpl, AnticipationRequest, Anticipation

    @hookimpl
    def register_anticipators(register):
        register("my-anticipator", MyAnticipator)
"""

from typing import TYPE_CHECKING

__version__ = "0.1.0"

# Each name is imported from its module on first use (PEP 562), so that ``import
# aa_framework`` (and ``aa --version``) costs nothing: the data model imports pydantic.
_EXPORTS = {
    "domain": ["Domain", "FolderDomain", "PddlPairDomain"],
    "errors": ["AAError", "BadInput", "PluginError", "RunError"],
    "hookspecs": ["hookimpl", "hookspec"],
    "model": ["Anticipation", "AnticipationRequest", "ExecutionResult", "PlanningProblem", "PlanResult",
              "PlanStatus", "PlanStep", "Scene", "SoftGoal", "State", "Task", "TaskLibrary", "TraceStep",
              "atom", "atom_terms", "normalise_name"],
    "world": ["AnticipationFailed", "Environment"],
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_WHERE)


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'aa_framework' has no attribute {name!r}")
    import importlib

    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted([*globals(), *_WHERE])


if TYPE_CHECKING:
    from .domain import Domain, FolderDomain, PddlPairDomain
    from .errors import AAError, BadInput, PluginError, RunError
    from .hookspecs import hookimpl, hookspec
    from .model import (
        Anticipation,
        AnticipationRequest,
        ExecutionResult,
        PlanningProblem,
        PlanResult,
        PlanStatus,
        PlanStep,
        Scene,
        SoftGoal,
        State,
        Task,
        TaskLibrary,
        TraceStep,
        atom,
        atom_terms,
        normalise_name,
    )
    from .world import AnticipationFailed, Environment
