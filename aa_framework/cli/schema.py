"""``aa schema``: the JSON Schema of the config."""

from __future__ import annotations

import json

import click


@click.command("schema")
def command() -> None:
    """Print the JSON Schema of the config file format (point your editor's YAML
    support at it, e.g. `aa schema > aa-config.schema.json`). Plugin sections allow
    the plugin's own options; `aa validate` checks those."""
    from ..config import Config

    schema = Config.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "aa-framework config"
    click.echo(json.dumps(schema, indent=2))
