"""The core's imports go one way: no module of aa_framework imports a plugin (the core knows
only the interfaces; plugins register through entry points), and no module imports its way
back up to one that imports it. Read from the source with ``ast``: every import, at the top or inside a function,
but those under ``if TYPE_CHECKING:`` (annotations only)."""

from __future__ import annotations

import ast
from pathlib import Path

import aa_framework

CORE = Path(aa_framework.__file__).parent

# the one place the core names a built-in plugin's module, and why: `aa plan` starts Fast
# Downward's translator before the registry is read (aa_framework/cli/plan.py, start-up is
# the point); it is optional there (an ImportError skips it)
ALLOWED_PLUGIN_IMPORTS = {("aa_framework.cli.plan", "aa_plugins.fast_downward_worker")}


def modules() -> dict[str, Path]:
    out = {}
    for path in CORE.rglob("*.py"):
        parts = path.relative_to(CORE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _runtime_nodes(tree: ast.AST):
    """The import statements of ``tree`` outside ``if TYPE_CHECKING:`` blocks."""
    stack = [tree]
    while stack:
        node = stack.pop()
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            stack.extend(node.orelse)
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        stack.extend(ast.iter_child_nodes(node))


def imports(name: str, path: Path, known: dict[str, Path]) -> set[str]:
    """The modules of aa_framework and aa_plugins that module ``name`` imports."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    out: set[str] = set()
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            base = node.module or ""
            if node.level:
                up = package
                for _ in range(node.level - 1):
                    up = up.rpartition(".")[0]
                base = f"{up}.{node.module}" if node.module else up
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
        out |= {t for t in targets if t.split(".")[0] in ("aa_framework", "aa_plugins")}
    out.discard(name)
    return out


def test_the_core_imports_no_plugin():
    known = modules()
    found = {(name, t) for name, path in known.items() for t in imports(name, path, known) if t.startswith("aa_plugins")}
    assert found == ALLOWED_PLUGIN_IMPORTS


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles a depth-first walk of ``graph`` meets, each as a path back to its start."""
    found: list[list[str]] = []
    state: dict[str, int] = {}  # 1: on the walk's stack, 2: done
    stack: list[str] = []

    def visit(node: str) -> None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == 1:
                found.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt)
        stack.pop()
        state[node] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name)
    return found


def test_no_core_module_imports_its_way_back_up():
    known = modules()
    # the package itself re-exports the public names; a module that imports from it takes
    # what the package took from elsewhere, so edges to it are left out
    graph = {name: {t for t in imports(name, path, known) if t in known and t != "aa_framework"}
             for name, path in known.items()}
    found = cycles(graph)
    assert not found, "import cycles: " + "; ".join(" -> ".join(c) for c in found)
    assert "aa_framework.guard" in graph["aa_framework.episode"]  # the graph is read at all


def test_a_cycle_is_found_where_there_is_one(tmp_path):
    # the reader and the walk on modules that import each other, one of them lazily, and
    # one that imports only for its annotations
    pkg = tmp_path / "aa_framework"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from .b import x\n")
    (pkg / "b.py").write_text("def f():\n    from . import a\n")
    (pkg / "c.py").write_text("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .a import y\n")
    known = {f"aa_framework.{m}": pkg / f"{m}.py" for m in "abc"}
    graph = {name: imports(name, path, known) for name, path in known.items()}
    assert graph == {"aa_framework.a": {"aa_framework.b"}, "aa_framework.b": {"aa_framework.a"}, "aa_framework.c": set()}
    assert cycles(graph) == [["aa_framework.a", "aa_framework.b", "aa_framework.a"]]
