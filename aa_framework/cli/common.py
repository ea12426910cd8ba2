"""What several commands share: loading a config with its ``--set`` overrides."""

from __future__ import annotations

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
