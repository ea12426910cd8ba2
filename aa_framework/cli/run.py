"""``aa run``: run a config's episode or experiment into a results folder."""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import click

from ..errors import RunError
from .common import SET_HELP, load, print_tables


def _interactive() -> bool:
    return sys.stderr.isatty() and not os.environ.get("CI")


@click.command("run")
@click.argument("config", type=click.Path(dir_okay=False, path_type=Path))
@click.option("-o", "--output", "output", type=click.Path(file_okay=False, path_type=Path),
              help="Results folder (default: the config's `output`, relative to the config file).")
@click.option("--set", "overrides", multiple=True, metavar="KEY=VALUE", help=SET_HELP)
@click.option("-j", "--workers", type=click.IntRange(1, 1024), default=None,  # 1024: config.MAX_WORKERS
              help="Trials at once, 1 to 1024 (default: experiment.workers).")
@click.option("--fresh", is_flag=True,
              help="Start the folder afresh: first delete what earlier runs wrote there (results, summaries, plots).")
@click.option("--dry-run", is_flag=True,
              help="Print the resolved config and the trials it makes (and which the folder has); run nothing.")
@click.option("--json", "as_json", is_flag=True, help="Print the outcome and the results table as JSON, for scripts.")
@click.option("--interactive", is_flag=True,
              help="Let a person type an interruption between steps (press Enter to go on).")
@click.option("-q", "--quiet", is_flag=True, help="No progress display.")
def command(config: Path, output: Path | None, overrides: tuple[str, ...], workers: int | None, fresh: bool,
            dry_run: bool, as_json: bool, interactive: bool, quiet: bool) -> None:
    """Run CONFIG: today's episode (or the config's experiment) with the plugins it names,
    then print the results table (per cell and agent: execution time, plan length, ratio to
    the myopic run, anticipations right).

    Writes DIR/results.jsonl (one record per finished episode or trial, flushed as it
    finishes), DIR/summary.json, DIR/summary.md, the plots, and DIR/config.yaml and
    DIR/run.json (the resolved config, the overrides, versions, machine). Running again
    into the same DIR resumes: finished trials are skipped, nothing is repeated. A DIR that
    holds trials of another config is refused (exit status 2): use --fresh or -o. One run
    at a time writes to a DIR.

    Exit status 0 when every trial finished, 1 when a trial failed (it raised, or an
    episode did none of its tasks; see DIR/errors.jsonl) or the run was interrupted, 2 for
    bad input in any sweep cell, a DIR that cannot be written, or one another run is using.

    \b
    Examples:
      aa run configs/default.yaml
      aa run configs/default.yaml --set anticipator=oracle -o runs/oracle
      aa run configs/paper/planning-fast.yaml -j 2 --dry-run
    """
    from .. import pipeline
    from .progress import Progress

    cfg = load(config, overrides)
    if dry_run:
        from .dryrun import show

        show(cfg, output, fresh, as_json)
        return
    show_progress = _interactive() and not quiet and not interactive
    with Progress(enabled=show_progress) as progress:
        step_cb = progress.step if show_progress else None
        if interactive:
            step_cb = progress.interactive_step(cfg)
            workers = 1  # a person answers one episode at a time
        outcome = pipeline.run(cfg, output, workers=workers, on_trial=progress.trial, progress=step_cb, fresh=fresh)
    for warning in outcome.warnings:
        click.echo(f"warning: {warning}", err=True)
    rows = outcome.summary.get("table", [])
    partly = f" ({outcome.with_failed_tasks} with tasks not done)" if outcome.with_failed_tasks else ""
    line = (f"{outcome.finished} trial(s) finished{partly}, {outcome.skipped} already done, "
            f"{len(outcome.failed)} failed -> {outcome.folder}/summary.md")
    if as_json:
        click.echo(json.dumps({
            "folder": str(outcome.folder), "trials": outcome.total, "finished": outcome.finished,
            "skipped": outcome.skipped, "failed": len(outcome.failed), "interrupted": outcome.interrupted,
            "with_failed_tasks": outcome.with_failed_tasks, "warnings": outcome.warnings,
            "summary": str(outcome.folder / "summary.md"), "table": rows,
        }, indent=2, default=str))
    else:
        print_tables(rows)
        click.echo(line)
    if outcome.interrupted:
        raise RunError(f"interrupted; rerun the same command to resume from {outcome.folder}")
    if outcome.failed:
        first = outcome.failed[0]
        raise RunError(f"{len(outcome.failed)} trial(s) failed (see {outcome.folder}/errors.jsonl); first: {first['error']}")
