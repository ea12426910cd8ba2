"""``aa report``: rebuild the summary and plots of a results folder."""

from __future__ import annotations

from pathlib import Path

import click

from ..errors import BadInput


@click.command("report")
@click.argument("folder", type=click.Path(file_okay=False, path_type=Path))
def command(folder: Path) -> None:
    """Rebuild FOLDER/summary.json, FOLDER/summary.md and the PNG plots from
    FOLDER/results.jsonl, e.g. after a sweep was interrupted or merged."""
    from .. import report

    if not (folder / "results.jsonl").is_file():
        raise BadInput(f"no results.jsonl in {folder}")
    for path in report.rebuild(folder):
        click.echo(str(path))
