"""``aa plugins``: what is installed, which distribution provides it, and its options."""

from __future__ import annotations

import json
import re
import textwrap
from typing import Any

import click

from ..errors import BadInput

_JSON_KINDS = ("anticipator", "planner", "executor", "domain")


def plain(doc: str | None) -> str:
    """A docstring's first paragraph as plain text: reST roles and literals unwrapped
    (``:class:`~a.FolderDomain``` reads ``FolderDomain``), lines joined."""
    para = (doc or "").strip().split("\n\n")[0]
    text = " ".join(line.strip() for line in para.splitlines())
    text = re.sub(r":[a-z]+:`~?(?:[\w.]*\.)?([^`]+)`", r"\1", text)  # :class:`~pkg.Name` -> Name
    text = re.sub(r"``([^`]+)``", r"\1", text)
    text = re.sub(r"`([^`]+)`", r"\1", text)
    text = re.sub(r"\*\*([^*]+)\*\*|\*([^*]+)\*", lambda m: m.group(1) or m.group(2), text)
    return text


def _complete_names(ctx, param, incomplete):
    from ..registry import registry

    return sorted({r.name for r in registry().all() if r.name.startswith(incomplete)})


@click.group("plugins", invoke_without_command=True)
@click.option("--json", "as_json", is_flag=True,
              help='A JSON list of {"kind", "name", "distribution"} (kinds: anticipator, planner, executor, domain).')
@click.pass_context
def command(ctx: click.Context, as_json: bool) -> None:
    """List every registered anticipator, planner, executor, domain (and trial runner),
    with the distribution that provides it, and the planners' features.
    `aa plugins show NAME` prints a plugin's options.

    A plugin that fails to import is reported as an error naming it and its
    distribution (exit status 2); the others are still listed and keep working.
    Set AA_FRAMEWORK_PLUGINS=a,b to load only the named entry points."""
    if ctx.invoked_subcommand is not None:
        return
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
            table.add_row(r.kind, r.name, r.distribution, r.version, plain(r.cls.__doc__))
        console = Console(width=None if Console().is_terminal else 120)
        console.print(table)
        features = _feature_table(reg)
        if features is not None:
            console.print(features)
        console.print("Options of one: aa plugins show NAME")
    _report_broken(reg)


def _report_broken(reg) -> None:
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


# --------------------------------------------------------------------------- aa plugins show


def type_name(annotation: Any) -> str:
    """``str | None``, ``auto | none | order`` (a Literal), ``list[str]``: a field's type as a person reads it."""
    import types
    import typing

    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        return " | ".join(json.dumps(a) if not isinstance(a, str) else a for a in typing.get_args(annotation))
    if origin in (typing.Union, types.UnionType):
        return " | ".join(type_name(a) for a in typing.get_args(annotation))
    if annotation is type(None):
        return "None"
    if isinstance(annotation, type) and origin is None:
        return annotation.__name__
    return str(annotation).replace("typing.", "")


def option_rows(model: Any) -> list[dict[str, Any]]:
    """``[{name, type, default, description}]`` of a pydantic model's fields."""
    from pydantic_core import PydanticUndefined

    rows = []
    for name, f in model.model_fields.items():
        if f.default is not PydanticUndefined:
            default = f.default
        elif f.default_factory is not None:
            default = f.default_factory()
        else:
            default = "(required)"
        rows.append({"name": name, "type": type_name(f.annotation), "default": default,
                     "description": f.description or ""})
    return rows


def _default_text(value: Any) -> str:
    if value == "(required)":
        return value
    return json.dumps(value) if not isinstance(value, str) else value


@command.command("show")
@click.argument("name", shell_complete=_complete_names)
@click.option("--kind", type=click.Choice(["anticipator", "planner", "executor", "domain", "runner"]),
              help="When NAME is registered for more than one kind.")
@click.option("--json", "as_json", is_flag=True, help="Print the plugin and its options as JSON.")
def show(name: str, kind: str | None, as_json: bool) -> None:
    """Print plugin NAME: its kind, distribution, what it does, the keys of its config
    section that the core reads, and its own options with types, defaults and
    descriptions (from the plugin's pydantic `Options`)."""
    from ..config import PLUGIN_SECTIONS, did_you_mean
    from ..registry import registry

    reg = registry()
    found = [r for r in reg.all() if r.name == name and (kind is None or r.kind == kind)]
    if not found:
        names = sorted({r.name for r in reg.all() if kind is None or r.kind == kind})
        raise BadInput(f"no plugin {name!r}{f' of kind {kind}' if kind else ''} (known: {', '.join(names)})"
                       + did_you_mean(name, names))
    if len(found) > 1:
        raise BadInput(f"{name!r} is a plugin of kinds {', '.join(r.kind for r in found)}: give --kind")
    r = found[0]
    sections = {k: v for k, v in PLUGIN_SECTIONS.values()}
    section = sections.get(r.kind)
    core = [row for row in option_rows(section) if row["name"] != "plugin"] if section else []
    options = option_rows(r.options_model) if r.options_model is not None else []
    key = "experiment.runner" if r.kind == "runner" else r.kind
    if as_json:
        click.echo(json.dumps({"kind": r.kind, "name": r.name, "distribution": r.distribution, "version": r.version,
                               "entry_point": r.plugin, "about": plain(r.cls.__doc__), "section": key,
                               "section_keys": core, "options": options}, indent=2, default=str))
        return
    click.echo(f"{r.kind} {r.name} ({r.distribution} {r.version}, entry point {r.plugin!r})")
    click.echo(plain(r.cls.__doc__) or "(no description)")
    click.echo(f"\nIn a config: {key}: {{plugin: {r.name}, ...}}")
    for title, rows in ((f"Keys of the {key} section that aa-framework reads itself:", core),
                        (f"Options of {r.kind} {r.name}:", options)):
        if not rows:
            continue
        click.echo(f"\n{title}")
        for row in rows:
            click.echo(f"  {row['name']}: {row['type']} = {_default_text(row['default'])}")
            if row["description"]:
                for line in textwrap.wrap(row["description"], 84):
                    click.echo(f"      {line}")
    if not options:
        click.echo(f"\n{r.kind} {r.name} takes no options of its own.")
