"""``aa tasks``: a domain's task library and scenes."""

from __future__ import annotations

import json
from pathlib import Path

import click

from ..errors import BadInput


def _domain(spec: str):
    """A registered domain name, a domain folder, or a config file (its domain)."""
    from ..domain import FolderDomain
    from ..registry import registry
    from ..setup import build_domain

    path = Path(spec)
    if path.suffix in (".yaml", ".yml"):
        from ..config import load_config

        return build_domain(load_config(path))
    if path.is_dir():
        return FolderDomain(path)
    if "/" in spec or "\\" in spec:
        raise BadInput(f"no domain folder or config file at {spec}")
    return registry().build("domain", spec)


def _shell_complete(ctx, param, incomplete):
    from ..registry import registry

    return [n for n in registry().names("domain") if n.startswith(incomplete)]


@click.command("tasks")
@click.argument("domain", default="household", required=False, shell_complete=_shell_complete)
@click.option("--json", "as_json", is_flag=True, help="Print the tasks and scenes as JSON.")
def command(domain: str, as_json: bool) -> None:
    """List DOMAIN's tasks (id, name, activity and place in it, kind) and its scenes: the
    ids that `routine:`, `interruptions:` and anticipators use. DOMAIN is a registered
    domain (default: household; `aa plugins` lists them), a domain folder, or a config
    file (its domain)."""
    dom = _domain(domain)
    library = dom.tasks()
    scenes = dom.scenes()
    if as_json:
        click.echo(json.dumps({
            "domain": dom.name, "scenes": scenes, "activities": library.activities,
            "tasks": [t.model_dump(mode="json", include={"id", "name", "activity", "position", "kind", "agent_busy", "goal"})
                      for t in library],
        }, indent=2))
        return
    from ..report import text_table

    rows = []
    for t in sorted(library, key=lambda t: (t.activity is None, t.activity or "", t.position or 0, t.id)):
        activity = f"{t.activity} ({t.position + 1}/{len(library.activities.get(t.activity, []))})" if t.activity else "–"
        notes = [] if t.kind == "routine" else [t.kind]
        if not t.agent_busy:
            notes.append("runs without the agent")
        rows.append([t.id, t.name, activity, ", ".join(notes)])
    click.echo(f"{dom.name}: {len(library)} tasks, {len(library.activities)} activities; "
               f"scenes: {', '.join(scenes)}\n")
    click.echo(text_table(["id", "name", "activity (place)", "notes"], rows))
