"""``aa plugins``: what is installed, and which distribution provides it."""

from __future__ import annotations

import json

import click


_JSON_KINDS = ("anticipator", "planner", "executor", "domain")


@click.command("plugins")
@click.option("--json", "as_json", is_flag=True,
              help='A JSON list of {"kind", "name", "distribution"} (kinds: anticipator, planner, executor, domain).')
def command(as_json: bool) -> None:
    """List every registered anticipator, planner, executor, domain (and trial runner),
    with the distribution that provides it, and the planners' features.

    A plugin that fails to import is reported as an error naming it and its
    distribution (exit status 2); the others are still listed and keep working.
    Set AA_FRAMEWORK_PLUGINS=a,b to load only the named entry points."""
    from ..registry import registry

    reg = registry()
    if as_json:
        rows = [
            {"kind": r.kind, "name": r.name, "distribution": r.distribution, "version": r.version}
            for r in reg.all()
            if r.kind in _JSON_KINDS
        ]
        click.echo(json.dumps(rows, indent=2))
    else:
        from rich.console import Console
        from rich.table import Table

        table = Table(title="aa-framework plugins", show_lines=False)
        for col in ("kind", "name", "distribution", "version", "about"):
            table.add_column(col)
        for r in reg.all():
            doc = (r.cls.__doc__ or "").strip().splitlines()
            table.add_row(r.kind, r.name, r.distribution, r.version, doc[0] if doc else "")
        console = Console(width=None if Console().is_terminal else 120)
        console.print(table)
        features = _feature_table(reg)
        if features is not None:
            console.print(features)
    for regs in reg.conflicts():
        who = " and ".join(f"plugin {r.plugin!r} ({r.distribution})" for r in regs)
        click.echo(f"error: {regs[0].kind} {regs[0].name!r} is registered twice: by {who}", err=True)
    for b in reg.broken:
        click.echo(f"error: {b.message()}", err=True)
    if reg.broken or reg.conflicts():
        raise SystemExit(2)


def _feature_table(reg):
    """Planners against the PDDL features they handle (a planner class may declare
    ``FEATURES = {"soft goals": True, ...}``)."""
    from rich.table import Table

    planners = [r for r in reg.all() if r.kind == "planner"]
    feats = sorted({f for r in planners for f in getattr(r.cls, "FEATURES", {})})
    if not feats:
        return None
    table = Table(title="planners and the PDDL features they handle")
    table.add_column("feature")
    for r in planners:
        table.add_column(r.name)
    for f in feats:
        table.add_row(f, *("yes" if getattr(r.cls, "FEATURES", {}).get(f) else "no" for r in planners))
    return table
