"""``aa validate``: check a config, the plugins it names and the domain."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import AAError, BadInput
from .common import SET_HELP, load


@click.command("validate")
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
def command(config: Path, overrides: tuple[str, ...]) -> None:
    """Check CONFIG without running it: the YAML, every key, the plugins it names and their
    options, the domain's task library and scenes against its PDDL, and the experiment's
    sweep. Lists every problem found, one `error:` line each; exit status 2 if any."""
    from ..pipeline import expand
    from ..setup import build

    cfg = load(config, overrides)
    problems: list[str] = []
    setup = None
    try:
        setup = build(cfg)
    except AAError as exc:
        problems.append(str(exc))
    if setup is not None:
        problems += setup.domain.check()
        try:
            trials = expand(cfg)
        except AAError as exc:
            problems.append(str(exc))
            trials = []
        if not problems:
            click.echo(
                f"ok: {config}: domain {setup.domain.name} ({len(setup.library)} tasks, scene {setup.scene.name}), "
                f"anticipator {cfg.anticipator.plugin}, planner {cfg.planner.plugin}, "
                f"executor {cfg.executor.plugin}; {len(trials)} trial(s)"
            )
            return
    for problem in problems[:-1]:
        click.echo(f"error: {problem}", err=True)
    raise BadInput(problems[-1])
