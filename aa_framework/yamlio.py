"""YAML in, with line numbers kept for error messages."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from .errors import BadInput


def load_yaml(path: str | Path, what: str = "file") -> Any:
    """Parse a YAML file; a missing file or a syntax error is a :class:`BadInput` with the line."""
    p = Path(path)
    if not p.is_file():
        raise BadInput(f"{what} not found: {p}")
    text = p.read_text()
    try:
        return yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = f"{p}:{mark.line + 1}" if mark else str(p)
        raise BadInput(f"YAML syntax error: {exc.problem or exc.context}", line) from None
    except yaml.YAMLError as exc:
        raise BadInput(f"YAML error: {exc}", str(p)) from None


def key_line(path: str | Path, keys: tuple[Any, ...]) -> int | None:
    """The 1-based line of ``keys`` (a path of mapping keys and list indices) in a YAML file."""
    try:
        node = yaml.compose(Path(path).read_text())
    except Exception:
        return None
    line = None
    for key in keys:
        if isinstance(node, yaml.MappingNode):
            for k, v in node.value:
                if k.value == str(key):
                    line, node = k.start_mark.line + 1, v
                    break
            else:
                return line
        elif isinstance(node, yaml.SequenceNode) and isinstance(key, int) and key < len(node.value):
            node = node.value[key]
            line = node.start_mark.line + 1
        else:
            return line
    return line


def where(path: str | Path | None, keys: tuple[Any, ...] = ()) -> str | None:
    """``"file.yaml:12"`` for a key path, ``"file.yaml"`` when the line is unknown."""
    if path is None:
        return None
    line = key_line(path, keys) if keys else None
    return f"{path}:{line}" if line else str(path)
