"""``aa run``: run a config's episode or experiment into a results folder."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import click

from ..config import load_config
from ..errors import RunError


def _interactive() -> bool:
    return sys.stderr.isatty() and not os.environ.get("CI")


@click.command("run")
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", "output", type=click.Path(file_okay=False, path_type=Path),
              help="Results folder (default: the config's `output`, relative to the config file).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE",
              help="Override a config key, e.g. --set planner.config=lama-first (repeatable).")
@click.option("-j", "--workers", type=int, default=None, help="Trials at once (default: experiment.workers).")
@click.option("--interactive", is_flag=True,
              help="Let a person type an interruption between steps (press Enter to go on).")
@click.option("-q", "--quiet", is_flag=True, help="No progress display.")
def command(config: Path, output: Path | None, overrides: tuple[str, ...], workers: int | None,
            interactive: bool, quiet: bool) -> None:
    """Run CONFIG: today's episode (or the config's experiment) with the plugins it names.

    Writes DIR/results.jsonl (one record per finished episode or trial, flushed as it
    finishes), DIR/summary.json and DIR/summary.md. Running again into the same DIR
    resumes: finished trials are skipped, nothing is repeated or duplicated.

    \b
    Examples:
      aa run configs/default.yaml
      aa run configs/paper/planning-fast.yaml -o runs/planning -j 2
      aa run configs/default.yaml --set anticipator=oracle --set compare=[]
    """
    from .. import pipeline
    from .progress import Progress

    cfg = load_config(config, overrides)
    show = _interactive() and not quiet and not interactive
    with Progress(enabled=show) as progress:
        step_cb = progress.step if show else None
        if interactive:
            step_cb = progress.interactive_step(cfg)
            workers = 1  # a person answers one episode at a time
        outcome = pipeline.run(cfg, output, workers=workers, on_trial=progress.trial, progress=step_cb)
    click.echo(
        f"{outcome.finished} trial(s) finished, {outcome.skipped} already done, "
        f"{len(outcome.failed)} failed -> {outcome.folder}/summary.md"
    )
    if outcome.interrupted:
        raise RunError(f"interrupted; rerun the same command to resume from {outcome.folder}")
    if outcome.failed:
        first = outcome.failed[0]
        raise RunError(f"{len(outcome.failed)} trial(s) failed (see {outcome.folder}/errors.jsonl); first: {first['error']}")
