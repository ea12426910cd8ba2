"""Finding plugins: entry points of the group ``aa_framework``, through pluggy.

Built-in plugins are entry points of this distribution, exactly as a third-party
package's would be. ``AA_FRAMEWORK_PLUGINS=a,b`` loads only the named entry points
(``AA_FRAMEWORK_PLUGINS=`` loads none). A plugin that fails to import is kept as a
:class:`Broken` record that names it and its distribution; the others keep working.

The entry points are read from the installed distributions' ``entry_points.txt`` files
directly (:func:`entry_points`), where :mod:`importlib.metadata` finds them, and the same
scan tells pydantic when no pydantic plugin is installed, so that it does not scan for them
itself (``PYDANTIC_DISABLE_PLUGINS``, set only then and only when unset): together about
20 ms of a small ``aa plan``'s 0.25-0.45 s (docs/performance.md).
"""

from __future__ import annotations

import difflib
import importlib
import os
import re
import sys
from dataclasses import dataclass, field
from typing import Any

import pluggy
from pydantic import BaseModel, ValidationError

from . import hookspecs
from .errors import PluginError

GROUP = "aa_framework"
KINDS = ("anticipator", "planner", "executor", "domain", "runner")
_HOOKS = {kind: f"register_{kind}s" for kind in KINDS}


@dataclass(frozen=True)
class EntryPoint:
    """One entry point of a distribution: ``name = module[:attribute]``."""

    name: str
    value: str
    group: str
    dist_name: str
    dist_version: str

    def load(self) -> Any:
        module, _, attr = self.value.partition(":")
        obj = importlib.import_module(module.strip())
        for part in filter(None, attr.strip().split(".")):
            obj = getattr(obj, part)
        return obj


def _headers(folder: str) -> dict[str, str]:
    """The ``name`` and ``version`` of a distribution, read once from its METADATA (or
    PKG-INFO) file, whose headers come first."""
    for meta in ("METADATA", "PKG-INFO"):
        found: dict[str, str] = {}
        try:
            with open(os.path.join(folder, meta), encoding="utf-8", errors="replace") as f:
                for line in f:
                    if not line.strip():
                        break  # the end of the headers
                    key, sep, value = line.partition(":")
                    key = key.strip().lower()
                    if sep and key in ("name", "version"):
                        found.setdefault(key, value.strip())
        except OSError:
            continue
        return found
    return {}


def _normalised(name: str) -> str:
    """A distribution's name as importlib.metadata compares them."""
    return re.sub(r"[-_.]+", "_", name).lower()


def entry_points(group: str | None = None, path: list[str] | None = None) -> list[EntryPoint]:
    """The entry points (of ``group``, or all) in the distributions on ``path`` (default
    ``sys.path``), as :func:`importlib.metadata.entry_points` finds them: the
    ``*.dist-info`` and ``*.egg-info`` folders of every path entry, the first distribution
    of a name winning. A path with a file on it (a zip archive) is left to importlib.metadata."""
    found = _all_entry_points(list(sys.path if path is None else path))
    return [ep for ep in found if group is None or ep.group == group]


def _all_entry_points(path: list[str]) -> list[EntryPoint]:
    if any(entry and os.path.isfile(entry) for entry in path):
        from importlib import metadata

        out, seen = [], set()
        for dist in metadata.distributions(path=path):
            key = _normalised(dist.name or "")
            if key in seen:
                continue
            seen.add(key)
            out.extend(EntryPoint(ep.name, ep.value, ep.group, dist.name or "unknown", dist.version or "unknown")
                       for ep in dist.entry_points)
        return out
    out: list[EntryPoint] = []
    seen: set[str] = set()
    for entry in path:
        try:
            names = os.listdir(entry or ".")
        except OSError:
            continue
        for name in names:
            if not name.lower().endswith((".dist-info", ".egg-info")):
                continue
            stem_name = name.rpartition(".")[0].partition("-")[0]  # as importlib.metadata names it
            key = _normalised(stem_name)
            if key in seen:
                continue
            seen.add(key)
            folder = os.path.join(entry or ".", name)
            try:
                with open(os.path.join(folder, "entry_points.txt"), encoding="utf-8") as f:
                    found = _sections(f.read())
            except OSError:
                continue
            if not found:
                continue
            headers = _headers(folder)
            dist, version = headers.get("name") or stem_name, headers.get("version") or "unknown"
            out.extend(EntryPoint(n, v, g, dist, version) for g, n, v in found)
    return out


def _sections(text: str) -> list[tuple[str, str, str]]:
    """(group, name, value) of each ``name = value`` line of an entry_points.txt file."""
    out, group = [], None
    for raw in text.splitlines():
        line = raw.strip()
        if not line or line[0] in "#;":
            continue
        if line.startswith("[") and line.endswith("]"):
            group = line[1:-1].strip()
            continue
        name, sep, value = line.partition("=")
        if sep and group is not None:
            out.append((group, name.strip(), value.strip()))
    return out


@dataclass(frozen=True)
class Registration:
    kind: str
    name: str
    cls: type
    plugin: str  # the entry point (or module) that registered it
    distribution: str
    version: str

    @property
    def options_model(self) -> type[BaseModel] | None:
        return getattr(self.cls, "Options", None)


@dataclass(frozen=True)
class Broken:
    plugin: str
    distribution: str
    error: str

    def message(self) -> str:
        return f"plugin {self.plugin!r} (distribution {self.distribution}) failed to import: {self.error}"


@dataclass
class Registry:
    entries: dict[str, dict[str, list[Registration]]] = field(
        default_factory=lambda: {k: {} for k in KINDS}
    )
    broken: list[Broken] = field(default_factory=list)
    pm: pluggy.PluginManager | None = None

    def add(self, reg: Registration) -> None:
        self.entries[reg.kind].setdefault(reg.name, []).append(reg)

    def names(self, kind: str) -> list[str]:
        return sorted(self.entries[kind])

    def all(self) -> list[Registration]:
        return [regs[0] for kind in KINDS for _, regs in sorted(self.entries[kind].items())]

    def conflicts(self) -> list[list[Registration]]:
        return [regs for kind in KINDS for regs in self.entries[kind].values() if len(regs) > 1]

    def get(self, kind: str, name: str, where: str | None = None) -> Registration:
        """The one registration of ``name``; a :class:`PluginError` that helps otherwise."""
        regs = self.entries[kind].get(name)
        if not regs:
            known = self.names(kind)
            close = difflib.get_close_matches(name, known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            msg = f"unknown {kind} {name!r} (known: {', '.join(known) or 'none'}){hint}"
            if self.broken:
                names = ", ".join(f"{b.plugin!r} ({b.distribution})" for b in self.broken)
                msg += f"; plugins that failed to import: {names} (`aa plugins` says why)"
            raise PluginError(msg, where)
        if len(regs) > 1:
            who = " and ".join(f"plugin {r.plugin!r} ({r.distribution})" for r in regs)
            raise PluginError(f"{kind} {name!r} is registered twice: by {who}", where)
        return regs[0]

    def build(self, kind: str, name: str, options: dict[str, Any] | None = None, where: str | None = None):
        """Validate ``options`` into the plugin's ``Options`` and instantiate it."""
        reg = self.get(kind, name, where)
        model = reg.options_model
        options = dict(options or {})
        if model is None:
            if options:
                raise PluginError(
                    f"{kind} {name!r} takes no options, got: {', '.join(sorted(options))}", where
                )
            return reg.cls()
        return reg.cls(validate_options(reg, options, where))


def validate_options(reg: Registration, options: dict[str, Any], where: str | None = None) -> BaseModel:
    model = reg.options_model
    assert model is not None
    try:
        return model.model_validate(options)
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        if err["type"] == "extra_forbidden":
            known = ", ".join(model.model_fields)
            text = f"unknown option {loc!r} for {reg.kind} {reg.name!r} (known: {known})"
        else:
            text = f"{reg.kind} {reg.name!r} option {loc!r}: {err['msg'].removeprefix('Value error, ')}"
        more = len(exc.errors()) - 1
        if more:
            text += f" (and {more} more)"
        raise PluginError(text, where) from None


_cache: Registry | None = None


def registry(refresh: bool = False) -> Registry:
    """The registry of every installed plugin, loaded once per process."""
    global _cache
    if _cache is None or refresh:
        _cache = load()
    return _cache


def _pinned() -> set[str] | None:
    value = os.environ.get("AA_FRAMEWORK_PLUGINS")
    if value is None:
        return None
    return {p.strip() for p in value.split(",") if p.strip()}


def load(extra_modules: list[Any] | None = None) -> Registry:
    """Load every entry point of the group (and ``extra_modules``) and ask them to register."""
    pm = pluggy.PluginManager(GROUP)
    pm.add_hookspecs(hookspecs)
    reg = Registry(pm=pm)
    pinned = _pinned()
    sources: dict[str, tuple[str, str, str]] = {}  # pluggy name -> (plugin, dist, version)

    found = entry_points()
    if not any(ep.group == "pydantic" for ep in found):
        # pydantic looks for its own plugins (entry points of the group "pydantic") in every
        # installed distribution the first time it validates, to find what this scan has
        # just found: none
        os.environ.setdefault("PYDANTIC_DISABLE_PLUGINS", "__all__")
    for ep in sorted((ep for ep in found if ep.group == GROUP), key=lambda e: e.name):
        if pinned is not None and ep.name not in pinned:
            continue
        dist, version = ep.dist_name, ep.dist_version
        try:
            module = ep.load()
        except Exception as exc:  # a broken plugin must not take the others down
            reg.broken.append(Broken(ep.name, dist, f"{type(exc).__name__}: {exc}"))
            continue
        if pm.is_registered(module):
            continue
        pm.register(module, name=ep.name)
        sources[ep.name] = (ep.name, dist, version)

    for module in extra_modules or []:
        name = getattr(module, "__name__", repr(module))
        pm.register(module, name=name)
        sources[name] = (name, "(in process)", "")

    try:
        pm.check_pending()
    except pluggy.PluginValidationError as exc:
        raise PluginError(f"plugin {exc.plugin_name!r} implements an unknown hook: {exc}") from None

    for kind, hook_name in _HOOKS.items():
        hook = getattr(pm.hook, hook_name)
        for impl in hook.get_hookimpls():
            plugin, dist, version = sources.get(impl.plugin_name, (impl.plugin_name, "unknown", ""))

            def register(name: str, cls: type, _kind=kind, _p=plugin, _d=dist, _v=version) -> None:
                reg.add(Registration(_kind, name, cls, _p, _d, _v))

            try:
                impl.function(register=register)
            except Exception as exc:
                reg.broken.append(Broken(plugin, dist, f"{hook_name} raised {type(exc).__name__}: {exc}"))
    return reg
