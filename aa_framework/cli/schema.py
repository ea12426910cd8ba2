"""``aa schema``: the JSON Schema of the config, with every installed plugin's options."""

from __future__ import annotations

import json
from typing import Any

import click


def plugin_branch(kind: str, name: str, section_schema: dict, model: Any, defs: dict) -> dict:
    """The schema of ``{plugin: NAME, ...}``: the section's own keys and the plugin's options
    (their nested models go into ``defs`` under a prefix of their own), nothing else."""
    props = {k: v for k, v in (section_schema.get("properties") or {}).items() if k != "plugin"}
    if model is not None:
        prefix = f"{kind}.{name}."
        sub = model.model_json_schema(ref_template=f"#/$defs/{prefix}{{model}}")
        for key, value in (sub.pop("$defs", None) or {}).items():
            defs[prefix + key] = value
        props.update(sub.get("properties") or {})
    return {
        "type": "object",
        "title": f"{kind} {name}",
        "properties": {"plugin": {"const": name, "description": f"The {kind} {name!r} (`aa plugins show {name}`)."},
                       **props},
        "required": ["plugin"],
        "additionalProperties": False,
    }


def config_schema() -> dict:
    """The config's JSON Schema, each plugin section closed to the keys of the plugin it names."""
    from ..config import PLUGIN_SECTIONS, Config
    from ..registry import registry

    reg = registry()
    schema = Config.model_json_schema()
    schema.get("properties", {}).pop("source", None)  # set by the loader, refused in a file
    defs = schema.setdefault("$defs", {})
    for _, (kind, section) in PLUGIN_SECTIONS.items():
        name = section.__name__
        if name not in defs:
            continue
        names = reg.names(kind)
        branches = [plugin_branch(kind, n, defs[name], reg.get(kind, n).options_model, defs) for n in names]
        if kind != "runner":  # `planner: NAME` is short for `planner: {plugin: NAME}`
            branches.append({"type": "string", "enum": names, "description": f"Short for {{plugin: NAME}}: a {kind}."})
        defs[name] = {"description": defs[name].get("description", ""), "anyOf": branches}
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "aa-framework config"
    return schema


@click.command("schema")
def command() -> None:
    """Print the JSON Schema of the config file format, with the options of every
    installed plugin: each plugin section ({plugin: NAME, ...}) allows exactly NAME's
    options and the keys the core reads there, so an editor can complete and check
    them. Point your editor's YAML support at it, e.g. `aa schema >
    aa-config.schema.json` and `# yaml-language-server: $schema=aa-config.schema.json`
    at the top of a config."""
    click.echo(json.dumps(config_schema(), indent=2, default=str))
