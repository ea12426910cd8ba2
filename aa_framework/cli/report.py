"""``aa report``: rebuild the summary and plots of a results folder."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import BadInput


@click.command("report")
@click.argument("folder", type=click.Path(file_okay=False, path_type=Path))
def command(folder: Path) -> None:
    """Rebuild FOLDER/summary.json, FOLDER/summary.md and the PNG plots from
    FOLDER/results.jsonl, e.g. after a sweep was interrupted or merged. It only reads
    results.jsonl (a run may be writing it): lines that are not a trial's record are
    reported (`warning:` on stderr) and skipped."""
    from .. import report

    results = folder / "results.jsonl"
    if results.exists() and not results.is_file():
        raise BadInput(f"{results} is not a file (set it aside; `aa run` on {folder} does so)")
    if not results.is_file():
        raise BadInput(f"no results.jsonl in {folder}")
    warnings: list[str] = []
    written = report.rebuild(folder, warnings=warnings)
    for warning in warnings:
        click.echo(f"warning: {warning}", err=True)
    for path in written:
        click.echo(str(path))
