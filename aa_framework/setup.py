"""From a validated config to live objects: the domain, the scene, the plugins."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Iterable

from pydantic import ValidationError

from .config import Config, did_you_mean, validate_config
from .domain import Domain, FolderDomain, PddlPairDomain
from .errors import BadInput, PluginError
from .model import Scene, TaskLibrary
from .registry import Registry, registry


@dataclass
class Setup:
    """Everything one config builds. Episodes and experiments run on a Setup."""

    config: Config
    registry: Registry
    domain: Domain
    scene: Scene
    library: TaskLibrary
    anticipator: Any
    fallback: Any | None
    planner: Any
    executor: Any
    plugins: dict[str, dict[str, str]] = field(default_factory=dict)
    portfolio: list[tuple[str, Any]] = field(default_factory=list)  # episode.portfolio: (candidate name, planner)

    def time_limit(self, tasks: int) -> float:
        p = self.config.planner
        return p.time_limit * (max(tasks, 1) if p.time_limit_per_task else 1)


def build_domain(cfg: Config, reg: Registry | None = None) -> Domain:
    reg = reg or registry()
    spec = cfg.domain
    if isinstance(spec, str):
        return reg.build("domain", spec, {}, cfg.where(("domain",)))
    if hasattr(spec, "plugin"):
        return build_plugin(cfg, reg, "domain", ("domain",), spec.plugin, spec.options)
    if spec.path:
        return FolderDomain(cfg.resolve(spec.path))
    return PddlPairDomain(cfg.resolve(spec.domain), cfg.resolve(spec.problem))


def _describe(reg: Registry, kind: str, name: str) -> dict[str, str]:
    r = reg.get(kind, name)
    return {"name": name, "distribution": r.distribution, "version": r.version}


def build_plugin(cfg: Config, reg: Registry, kind: str, keys: tuple[str, ...], name: str,
                 options: dict[str, Any], core: Iterable[str] = ()) -> Any:
    """The plugin a config section names, built with its options. Errors say where the
    offending key came from (the config's line, or the ``--set`` that gave it); a misspelt
    option gets the closest of the plugin's options and the section's own keys (``core``)."""
    reg_ = reg.get(kind, name, cfg.where((*keys, "plugin")))
    model = reg_.options_model
    known = list(model.model_fields) if model is not None else []
    for option in options:
        if option not in known:
            hint = did_you_mean(option, [*known, *core])
            text = (f"unknown option {option!r} for {kind} {name!r} (known: {', '.join(known)}){hint}" if known
                    else f"{kind} {name!r} takes no options, got {option!r}{hint}")
            raise PluginError(text, cfg.where((*keys, option)))
    at = cfg.where(keys)
    if model is not None:
        try:
            model.model_validate(options)
        except ValidationError as exc:
            loc = exc.errors()[0]["loc"]
            at = cfg.where((*keys, *loc[:1]))
    return reg.build(kind, name, options, at)


def build(cfg: Config, reg: Registry | None = None) -> Setup:
    """Build every part a config names; the first problem found is a :class:`BadInput`."""
    reg = reg or registry()
    domain = build_domain(cfg, reg)
    if cfg.scene not in domain.scenes():
        raise BadInput(
            f"unknown scene {cfg.scene!r} for domain {domain.name!r} (known: {', '.join(domain.scenes())})"
            + did_you_mean(cfg.scene, domain.scenes()),
            cfg.where(("scene",)),
        )
    scene = domain.scene(cfg.scene)
    library = domain.tasks()
    spec = cfg.routine_spec()
    if spec.tasks:
        for i, tid in enumerate(spec.tasks):
            if tid not in library:
                raise BadInput(library_error(library, tid),
                               cfg.where(("routine", i) if isinstance(cfg.routine, list) else ("routine", "tasks", i)))
    for i, intr in enumerate(cfg.interruptions):
        for j, tid in enumerate(intr.tasks or []):
            if tid not in library:
                raise BadInput(library_error(library, tid), cfg.where(("interruptions", i, "tasks", j)))

    a = cfg.anticipator
    anticipator = build_plugin(cfg, reg, "anticipator", ("anticipator",), a.plugin, a.options, _core(a))
    fallback = None
    if a.fallback and a.fallback != a.plugin:
        fallback = reg.build("anticipator", a.fallback, {}, cfg.where(("anticipator", "fallback")))
    planner = build_plugin(cfg, reg, "planner", ("planner",), cfg.planner.plugin, cfg.planner.options, _core(cfg.planner))
    executor = build_plugin(cfg, reg, "executor", ("executor",), cfg.executor.plugin, cfg.executor.options,
                            _core(cfg.executor))
    portfolio = []
    for i, p in enumerate(cfg.episode.portfolio):  # named by plugin; a plugin listed again by its place too
        name = p.plugin if p.plugin not in (n for n, _ in portfolio) else f"{p.plugin}-{i + 1}"
        portfolio.append((name, build_plugin(cfg, reg, "planner", ("episode", "portfolio", i), p.plugin, p.options)))
    plugins = {
        "anticipator": _describe(reg, "anticipator", a.plugin),
        "planner": _describe(reg, "planner", cfg.planner.plugin),
        "executor": _describe(reg, "executor", cfg.executor.plugin),
    }
    if a.fallback and a.fallback != a.plugin:
        plugins["fallback"] = _describe(reg, "anticipator", a.fallback)
    dom = cfg.domain if isinstance(cfg.domain, str) else getattr(cfg.domain, "plugin", None)
    plugins["domain"] = _describe(reg, "domain", dom) if dom else {"name": domain.name, "distribution": "(files)", "version": ""}
    for i, p in enumerate(cfg.episode.portfolio):
        plugins[f"portfolio[{i}]"] = _describe(reg, "planner", p.plugin)
    return Setup(cfg, reg, domain, scene, library, anticipator, fallback, planner, executor, plugins, portfolio)


def _core(section: Any) -> list[str]:
    return [k for k in type(section).model_fields if k != "plugin"]


def library_error(library: TaskLibrary, tid: str) -> str:
    try:
        library.get(tid)
    except BadInput as exc:
        return exc.message
    return f"unknown task {tid!r}"


_BUILT: dict[str, Setup] = {}


def setup_of(config: dict[str, Any] | Config, source: str | None = None, overrides: list[str] | tuple[str, ...] = ()) -> Setup:
    """The Setup of a config (as data, as trials carry it), built once per process and reused.
    ``overrides``: the ``--set`` texts that made it, so that errors blame them."""
    cfg = config if isinstance(config, Config) else validate_config(config, source, overrides)
    key = cfg.digest()
    if key not in _BUILT:
        _BUILT[key] = build(cfg)
    return _BUILT[key]
