"""From a validated config to live objects: the domain, the scene, the plugins."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .config import Config, validate_config
from .domain import Domain, FolderDomain, PddlPairDomain
from .errors import BadInput
from .model import Scene, TaskLibrary
from .registry import Registry, registry
from .yamlio import where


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

    def time_limit(self, tasks: int) -> float:
        p = self.config.planner
        return p.time_limit * (max(tasks, 1) if p.time_limit_per_task else 1)


def build_domain(cfg: Config, reg: Registry | None = None) -> Domain:
    reg = reg or registry()
    spec = cfg.domain
    src = cfg.source
    if isinstance(spec, str):
        return reg.build("domain", spec, {}, where(src, ("domain",)))
    if hasattr(spec, "plugin"):
        return reg.build("domain", spec.plugin, spec.options, where(src, ("domain",)))
    if spec.path:
        return FolderDomain(cfg.resolve(spec.path))
    return PddlPairDomain(cfg.resolve(spec.domain), cfg.resolve(spec.problem))


def _describe(reg: Registry, kind: str, name: str) -> dict[str, str]:
    r = reg.get(kind, name)
    return {"name": name, "distribution": r.distribution, "version": r.version}


def build(cfg: Config, reg: Registry | None = None) -> Setup:
    """Build every part a config names; the first problem found is a :class:`BadInput`."""
    reg = reg or registry()
    src = cfg.source
    domain = build_domain(cfg, reg)
    if cfg.scene not in domain.scenes():
        raise BadInput(
            f"unknown scene {cfg.scene!r} for domain {domain.name!r} (known: {', '.join(domain.scenes())})",
            where(src, ("scene",)),
        )
    scene = domain.scene(cfg.scene)
    library = domain.tasks()
    spec = cfg.routine_spec()
    if spec.tasks:
        for i, tid in enumerate(spec.tasks):
            if tid not in library:
                raise BadInput(library_error(library, tid), where(src, ("routine", i) if isinstance(cfg.routine, list) else ("routine", "tasks", i)))
    for i, intr in enumerate(cfg.interruptions):
        for j, tid in enumerate(intr.tasks or []):
            if tid not in library:
                raise BadInput(library_error(library, tid), where(src, ("interruptions", i, "tasks", j)))

    a = cfg.anticipator
    anticipator = reg.build("anticipator", a.plugin, a.options, where(src, ("anticipator",)))
    fallback = None
    if a.fallback and a.fallback != a.plugin:
        fallback = reg.build("anticipator", a.fallback, {}, where(src, ("anticipator", "fallback")))
    planner = reg.build("planner", cfg.planner.plugin, cfg.planner.options, where(src, ("planner",)))
    executor = reg.build("executor", cfg.executor.plugin, cfg.executor.options, where(src, ("executor",)))
    plugins = {
        "anticipator": _describe(reg, "anticipator", a.plugin),
        "planner": _describe(reg, "planner", cfg.planner.plugin),
        "executor": _describe(reg, "executor", cfg.executor.plugin),
    }
    if a.fallback and a.fallback != a.plugin:
        plugins["fallback"] = _describe(reg, "anticipator", a.fallback)
    dom = cfg.domain if isinstance(cfg.domain, str) else getattr(cfg.domain, "plugin", None)
    plugins["domain"] = _describe(reg, "domain", dom) if dom else {"name": domain.name, "distribution": "(files)", "version": ""}
    return Setup(cfg, reg, domain, scene, library, anticipator, fallback, planner, executor, plugins)


def library_error(library: TaskLibrary, tid: str) -> str:
    try:
        library.get(tid)
    except BadInput as exc:
        return exc.message
    return f"unknown task {tid!r}"


_BUILT: dict[str, Setup] = {}


def setup_of(config: dict[str, Any] | Config, source: str | None = None) -> Setup:
    """The Setup of a config (as data, as trials carry it), built once per process and reused."""
    cfg = config if isinstance(config, Config) else validate_config(config, source)
    key = cfg.digest()
    if key not in _BUILT:
        _BUILT[key] = build(cfg)
    return _BUILT[key]
