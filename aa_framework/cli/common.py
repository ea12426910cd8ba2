"""What several commands share: loading a config with its ``--set`` overrides."""

from __future__ import annotations

import sys
from pathlib import Path

import click

SET_HELP = ("Override a config key, e.g. --set planner.config=lama-first; --set anticipator=oracle "
            "changes the plugin and keeps the section's keys it accepts (repeatable).")


def load(config: Path, overrides: tuple[str, ...]):
    """The config, with what the overrides left out said on stderr (``note: ...``)."""
    from ..config import load_config

    cfg = load_config(config, overrides)
    for note in cfg.notes:
        click.echo(f"note: {note}", err=True)
    return cfg


def print_tables(rows: list[dict]) -> None:
    """The results table(s) of ``rows`` (:func:`aa_framework.report.table_rows`): drawn by
    rich on a terminal, plain text otherwise (a pipe, a log, CI)."""
    from ..report import tables, text_table

    for title, headers, cells in tables(rows):
        if sys.stdout.isatty():
            from rich import box
            from rich.console import Console
            from rich.table import Table

            table = Table(title=title, title_justify="left", box=box.SIMPLE_HEAD, pad_edge=False, collapse_padding=True)
            for h in headers:
                table.add_column(_two_lines(h), justify="left" if h in ("cell", "agent") else "right",
                                 no_wrap=h != "cell")
            for row in cells:
                table.add_row(*row)
            Console().print(table)
        else:
            click.echo(f"{title}\n{text_table(headers, cells)}\n")


def _two_lines(header: str) -> str:
    """A header broken at the space that makes its longest line shortest (so that a table
    fits a terminal without wrapping its figures)."""
    words = header.split(" ")
    splits = [(" ".join(words[:i]), " ".join(words[i:])) for i in range(1, len(words))]
    if not splits:
        return header
    first, second = min(splits, key=lambda pair: max(len(pair[0]), len(pair[1])))
    return f"{first}\n{second}"
