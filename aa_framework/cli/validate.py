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
    sweep (every cell, built as `aa run` builds it before its first trial). Lists every
    problem found, one `error:` line each; exit status 2 if any."""
    from ..pipeline import check, expand, setup_for
    from ..setup import build

    cfg = load(config, overrides)
    problems: list[str] = []
    try:
        trials = expand(cfg)
    except AAError as exc:
        problems.append(str(exc))
        trials = []
        try:  # the config as written may have more to say
            build(cfg)
        except AAError as exc2:
            problems.append(str(exc2))
    # every sweep cell is built, as `aa run` does before its first trial
    problems += [str(p) for p in check(trials)]
    setups = []
    if not problems:
        setups = [setup_for(t) for t in trials if t.repetition == 0]
        checked = set()
        for setup in setups:  # each distinct domain once
            d = setup.domain
            key = (type(d).__name__, d.name, d.pddl_path)
            if key not in checked:
                checked.add(key)
                problems += d.check()
    if not problems:
        setup = setups[0]
        click.echo(
            f"ok: {config}: domain {setup.domain.name} ({len(setup.library)} tasks, scene {setup.scene.name}), "
            f"anticipator {cfg.anticipator.plugin}, planner {cfg.planner.plugin}, "
            f"executor {cfg.executor.plugin}; {len(trials)} trial(s)"
            + (f" in {len(setups)} sweep cells" if len(setups) > 1 else "")
        )
        return
    for problem in problems[:-1]:
        click.echo(f"error: {problem}", err=True)
    raise BadInput(problems[-1])
