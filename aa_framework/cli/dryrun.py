"""``aa run --dry-run``: the resolved config and the trials it makes, nothing run."""

from __future__ import annotations

import json
from pathlib import Path

import click
import yaml


def show(cfg, output: Path | None, fresh: bool, as_json: bool) -> None:
    """Print what ``aa run`` would do: the resolved config, each trial and whether the
    folder has it already. A folder that ``aa run`` would refuse is refused here too."""
    from .. import runfolder
    from ..experiments import cell_name
    from ..pipeline import check, expand, setup_for
    from ..results import scrub

    folder = Path(output) if output else cfg.resolve(cfg.output)
    trials = expand(cfg)
    if problems := check(trials):  # bad plugins or options in any cell fail here, as in a run
        raise problems[0]
    setup = setup_for(trials[0])
    keys = [t.key for t in trials]
    if fresh:
        done: set[str] = set()
    else:
        runfolder.check(folder, cfg, keys, setup.registry)
        done = runfolder.done_keys(folder)
    resolved = scrub(runfolder.resolved(cfg, setup.registry))
    rows = [{"trial": i + 1, "key": t.key, "kind": t.kind, "cell": t.cell, "repetition": t.repetition,
             "seed": t.seed, "done": t.key in done} for i, t in enumerate(trials)]
    if as_json:
        click.echo(json.dumps({"folder": str(folder), "config": cfg.source, "overrides": cfg.overrides,
                               "fresh": fresh, "resolved": resolved, "trials": rows}, indent=2, default=str))
        return
    from ..report import text_table

    over = " ".join(f"--set {o}" for o in cfg.overrides) or "none"
    click.echo(f"# config {cfg.source}, overrides: {over}; results folder {folder}"
               + (" (--fresh: its earlier results would be deleted first)" if fresh else ""))
    click.echo(yaml.safe_dump(resolved, sort_keys=False, allow_unicode=True).rstrip())
    n_done = sum(r["done"] for r in rows)
    click.echo(f"\n# {len(rows)} trial(s): {n_done} in the folder already, {len(rows) - n_done} to run; nothing was run")
    cells = [[str(r["trial"]), r["kind"], cell_name(r["cell"]), str(r["repetition"]), str(r["seed"]),
              "done" if r["done"] else "to run"] for r in rows]
    click.echo(text_table(["trial", "kind", "cell", "repetition", "seed", "state"], cells))
