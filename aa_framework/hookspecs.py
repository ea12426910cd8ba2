"""The four hooks a plugin can implement. Each receives ``register(name, cls)``.

``cls`` may declare ``cls.Options``, a pydantic model of its options; the core
validates the config section into it (unknown keys are errors) and builds the plugin
as ``cls(options)``, or ``cls()`` when there is no ``Options``.
"""

import pluggy

hookspec = pluggy.HookspecMarker("aa_framework")
hookimpl = pluggy.HookimplMarker("aa_framework")


@hookspec
def register_anticipators(register):
    """Register anticipators: classes with ``anticipate(request) -> Anticipation``."""


@hookspec
def register_planners(register):
    """Register planners: classes with ``solve(problem, time_limit) -> PlanResult``."""


@hookspec
def register_executors(register):
    """Register executors: classes with ``execute(plan, state, env) -> ExecutionResult``."""


@hookspec
def register_domains(register):
    """Register domains: :class:`aa_framework.Domain` subclasses (tasks, scenes, PDDL)."""


@hookspec
def register_runners(register):
    """Register trial runners: classes with ``map(function, trials)`` yielding results."""
