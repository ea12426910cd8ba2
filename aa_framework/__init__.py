"""aa-framework: anticipate upcoming household tasks with a language model, plan them
jointly with a classical planner, act in simulation.

Everything a plugin needs is importable from here::

    from aa_framework import hookimpl, AnticipationRequest, Anticipation

    @hookimpl
    def register_anticipators(register):
        register("my-anticipator", MyAnticipator)
"""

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

__version__ = "0.1.0"

__all__ = [
    "AAError",
    "Anticipation",
    "AnticipationFailed",
    "AnticipationRequest",
    "BadInput",
    "Domain",
    "Environment",
    "ExecutionResult",
    "FolderDomain",
    "PddlPairDomain",
    "PlanResult",
    "PlanStatus",
    "PlanStep",
    "PlanningProblem",
    "PluginError",
    "RunError",
    "Scene",
    "SoftGoal",
    "State",
    "Task",
    "TaskLibrary",
    "TraceStep",
    "atom",
    "atom_terms",
    "hookimpl",
    "hookspec",
    "normalise_name",
]
