"""``aa plan``: plan any PDDL pair, validate the plan, print it with its cost."""

from __future__ import annotations

import json
import math
from pathlib import Path

import click

from ..errors import RunError


def _seconds(ctx: click.Context, param: click.Parameter, value: float) -> float:
    from ..limits import MAX_TIME_LIMIT

    if not (math.isfinite(value) and 0 < value <= MAX_TIME_LIMIT):
        raise click.BadParameter(f"seconds, more than 0 and at most {MAX_TIME_LIMIT:g}; not {value:g}")
    return value


def _head_start(domain: Path, problem: Path, time_limit: float) -> None:
    """Start Fast Downward's translator on the two files now, before the framework is imported
    (about 0.2 s, in which the translator runs on another core): the fast-downward plugin
    takes this translation when it is asked for exactly these texts, and any not taken is
    killed at exit. Unreadable files: no head start (the error comes from reading them)."""
    try:
        texts = domain.read_bytes().decode("utf-8"), problem.read_bytes().decode("utf-8")  # as the framework reads them
    except (OSError, UnicodeError):
        return
    try:  # the one place the framework names a built-in plugin's module: start-up is the point
        from aa_plugins.fast_downward_worker import translate_ahead
    except ImportError:
        return
    translate_ahead(*texts, time_limit)


@click.command("plan")
@click.argument("domain", type=click.Path(dir_okay=False, path_type=Path))
@click.argument("problem", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--planner", "planner", default="fast-downward", show_default=True, help="A registered planner.")
@click.option("--config", "config", default=None,
              help="The planner's configuration (default: the plugin's own; fast-downward's is wastar-restarts), "
              "e.g. seq-sat-lama-2011, lama-first, seq-opt-lmcut.")
@click.option("--time-limit", type=float, default=30.0, show_default=True, callback=_seconds,
              help="Seconds (more than 0, at most a day), enforced from outside.")
@click.option("--validator", type=click.Choice(["own", "unified-planning"]), default="own", show_default=True,
              help="Replay the plan in the project's own simulator, or in unified-planning's as well "
                   "(slower to start: seconds).")
@click.option("--json", "as_json", is_flag=True, help='Print {"status", "cost", "steps"} as JSON.')
def command(domain: Path, problem: Path, planner: str, config: str | None, time_limit: float, validator: str,
            as_json: bool) -> None:
    """Plan DOMAIN.pddl + PROBLEM.pddl with a planner plugin. The plan is validated against
    the problem and its cost recomputed from the domain, independently of the engine.

    The files are read as Fast Downward reads them: what it rejects (an undefined
    predicate or object, a wrong number of arguments, unbalanced parentheses) is an error
    naming the file and line; initial facts whose arguments do not fit the predicate's
    types are left out, with one warning naming them (no action can use them).

    Exit status 0 when a plan was found, 1 when the planner found none (unsolvable,
    timeout, engine error), 2 for bad input (missing or malformed files)."""
    if planner == "fast-downward":
        _head_start(domain, problem, time_limit)
    import warnings

    from ..planning import IllTypedFacts, plan_files

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", IllTypedFacts)
        result = plan_files(domain, problem, planner, config, time_limit, validator=validator)
    for w in caught:
        if issubclass(w.category, IllTypedFacts):
            click.echo(f"warning: {w.message}", err=True)
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    if as_json:
        click.echo(json.dumps({
            "status": result.status.value,
            "cost": result.cost,
            "steps": [str(s) for s in result.steps],
            "length": result.length,
            "planning_time": round(result.planning_time, 3),
            "engine": result.engine,
            "configuration": result.configuration,
            **({"message": result.message} if result.message else {}),
        }, indent=2))
    else:
        for s in result.steps:
            click.echo(f"{str(s)}  ; {s.cost:g}")
        if result.solved:
            click.echo(f"; {result.status.value}: {result.length} steps, cost {result.cost:g}, "
                       f"{result.planning_time:.2f} s ({result.engine} {result.configuration or ''})".rstrip())
    if not result.solved:
        raise RunError(result.message or f"{result.engine or planner}: {result.status.value}")
