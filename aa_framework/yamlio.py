"""YAML in, bounded, with line numbers kept for error messages.

Every YAML the framework reads (configs, ``--set`` values, task libraries, scenes) goes
through :func:`parse_yaml`, PyYAML's safe loader with three limits checked before
anything is built from the text: its size (:data:`MAX_BYTES`), its nesting
(:data:`MAX_DEPTH`) and its size once aliases are expanded (:data:`MAX_NODES`; an
832-byte "billion laughs" file expands to a billion nodes). A recursive alias is refused
too. Text that is not UTF-8 is a :class:`BadInput` naming the first bad byte.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from .errors import BadInput, read_utf8

MAX_BYTES = 1_000_000  # a config is a few kB; the household's largest YAML file is 6 kB
MAX_DEPTH = 50  # configs nest about 6 deep (experiment.sweep.anticipator[0].options...)
MAX_NODES = 100_000  # scalars, lists and mappings once aliases are expanded


class _Loader(yaml.SafeLoader):
    """The safe loader, refusing nesting deeper than :data:`MAX_DEPTH` as it composes
    (PyYAML's composer recurses once per level: 5000 levels are a RecursionError)."""

    def __init__(self, stream: str):
        super().__init__(stream)
        self._depth = 0

    def compose_node(self, parent: Any, index: Any) -> Any:
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH:
                mark = self.peek_event().start_mark
                raise _Limit(f"YAML nested deeper than {MAX_DEPTH} levels", mark)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


class _Limit(Exception):
    def __init__(self, message: str, mark: Any = None):
        super().__init__(message)
        self.message, self.mark = message, mark


class YAMLLimit(BadInput):
    """YAML past one of the limits (size, nesting, expanded size, a recursive alias)."""


def _expanded_size(root: yaml.Node) -> int:
    """How many nodes ``root`` is once every alias is expanded (shared nodes counted each
    time they are used), without expanding anything; :class:`_Limit` for a recursive alias."""
    sizes: dict[int, int] = {}
    open_: set[int] = set()
    stack: list[tuple[yaml.Node, bool]] = [(root, False)]
    while stack:
        node, children_done = stack.pop()
        key = id(node)
        if children_done:
            open_.discard(key)
            total = 1 + sum(sizes[id(c)] for c in _children(node))
            sizes[key] = min(total, MAX_NODES + 1)  # enough to know it is too big
            continue
        if key in sizes:
            continue
        if key in open_:
            raise _Limit("a YAML alias that refers to itself", node.start_mark)
        open_.add(key)
        stack.append((node, True))
        stack.extend((c, False) for c in _children(node) if id(c) not in sizes)
    return sizes[id(root)]


def _children(node: yaml.Node) -> list[yaml.Node]:
    if isinstance(node, yaml.SequenceNode):
        return list(node.value)
    if isinstance(node, yaml.MappingNode):
        return [n for pair in node.value for n in pair]
    return []


def parse_yaml(text: str, where: str = "<yaml>") -> Any:
    """``text`` as data (safe YAML, bounded); a :class:`BadInput` naming ``where`` and the
    line for a syntax error or a limit passed."""
    if len(text) > MAX_BYTES:
        raise YAMLLimit(f"YAML text of {len(text):,} characters; the limit is {MAX_BYTES:,}", where)
    loader = _Loader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        if _expanded_size(node) > MAX_NODES:
            raise _Limit(f"YAML that expands (aliases included) to more than {MAX_NODES:,} values", node.start_mark)
        return loader.construct_document(node)
    except _Limit as exc:
        raise YAMLLimit(exc.message, _at(where, exc.mark)) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        raise BadInput(f"YAML syntax error: {exc.problem or exc.context}", _at(where, mark)) from None
    except yaml.YAMLError as exc:
        raise BadInput(f"YAML error: {exc}", where) from None
    finally:
        loader.dispose()


def _at(where: str, mark: Any) -> str:
    return f"{where}:{mark.line + 1}" if mark is not None else where


def load_yaml(path: str | Path, what: str = "file") -> Any:
    """Parse a YAML file; a missing file, a syntax error or a limit passed is a
    :class:`BadInput` with the line."""
    p = Path(path)
    if p.is_file() and p.stat().st_size > MAX_BYTES:
        raise YAMLLimit(f"{what} of {p.stat().st_size:,} bytes; the limit is {MAX_BYTES:,}", str(p))
    return parse_yaml(read_utf8(p, what), str(p))


def key_line(path: str | Path, keys: tuple[Any, ...]) -> int | None:
    """The 1-based line of ``keys`` (a path of mapping keys and list indices) in a YAML file."""
    try:
        p = Path(path)
        if p.stat().st_size > MAX_BYTES:
            return None
        node = _Loader(p.read_text(encoding="utf-8")).get_single_node()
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
