"""The run config: YAML validated into pydantic models.

Each plugin section is ``{plugin: NAME, ...options}``. The keys the core itself reads
(``plugin``, the anticipator's ``horizon`` and ``fallback``, the planner's
``time_limit``) are taken out here; the rest are the plugin's own options, validated
later by the plugin's ``Options`` model (see :mod:`aa_framework.registry`). Paths in a
config are relative to the config file.
"""

from __future__ import annotations

import hashlib
import os
import json
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .errors import BadInput
from .yamlio import load_yaml, where


class Section(BaseModel):
    model_config = ConfigDict(extra="forbid")


class PluginSection(BaseModel):
    """``{plugin: NAME, ...}``: every key besides those declared here is the plugin's option."""

    model_config = ConfigDict(extra="allow")

    plugin: str = Field(description="A registered plugin name (see `aa plugins`).")

    @property
    def options(self) -> dict[str, Any]:
        return dict(self.model_extra or {})


class AnticipatorSection(PluginSection):
    plugin: str = "oracle"
    horizon: int = Field(3, ge=0, description="How many tasks to anticipate (0: myopic).")
    fallback: str | None = Field(
        "markov", description="Anticipator used when this one fails (None: fail the episode)."
    )


class PlannerSection(PluginSection):
    plugin: str = "fast-downward"
    time_limit: float = Field(30.0, gt=0, description="Seconds per planner call, enforced from outside.")
    time_limit_per_task: bool = Field(
        False, description="Multiply time_limit by the number of tasks planned jointly (the paper: 30 s x (k+1))."
    )


class ExecutorSection(PluginSection):
    plugin: str = "simulator"


class RunnerSection(PluginSection):
    plugin: str = "local"


class DomainFiles(Section):
    """A bare PDDL pair, or a domain folder of your own."""

    domain: str | None = Field(None, description="Path of a domain.pddl.")
    problem: str | None = Field(None, description="Path of a problem.pddl (with `domain`).")
    path: str | None = Field(None, description="A domain folder laid out like domains/household.")

    @model_validator(mode="after")
    def _one_form(self) -> "DomainFiles":
        if self.path is None and not (self.domain and self.problem):
            raise ValueError("give either path: FOLDER or both domain: and problem:")
        if self.path is not None and (self.domain or self.problem):
            raise ValueError("give either path: or domain:/problem:, not both")
        return self


class RoutineSpec(Section):
    generator: str = Field("paper", description="How today's routine is made.")
    activities: int | None = Field(3, ge=1, description="How many activities are interleaved.")
    seed: int = 1
    tasks: list[str] | None = Field(None, description="An explicit routine (task ids); overrides the generator.")


class HistorySpec(Section):
    days: int = Field(2, ge=0, description="Earlier days' routines given to the anticipator.")
    seed: int = 1
    activities: int | None = Field(None, ge=1, description="Activities per earlier day (None: all).")


class Interruption(Section):
    after_step: int = Field(ge=0, description="Interrupt once this many steps of the episode have run.")
    prompt: str = Field(description="What the person says.")
    tasks: list[str] | None = Field(
        None, description="The revised remaining tasks; None asks the anticipator to revise them."
    )


class EpisodeSection(Section):
    strategy: Literal["chunk", "receding"] = Field(
        "chunk", description="chunk: execute the whole joint plan; receding: replan after each task."
    )
    anticipated_goals: Literal["hard", "soft"] = Field(
        "hard", description="soft: anticipated tasks may be dropped by the planner."
    )
    soft_utility: float = Field(1000.0, gt=0, description="Utility of one anticipated task as a soft goal.")
    max_replans: int = Field(5, ge=0, description="Replans after execution failures, per task.")
    failure_probability: float = Field(0.0, ge=0, le=1, description="Chance that a step fails (noise).")


class ExperimentSection(Section):
    kind: Literal["episodes", "anticipation", "context"] = "episodes"
    repetitions: int = Field(1, ge=1, description="Paired repetitions: cells share scenes, routines, prompts.")
    sweep: dict[str, list[Any]] = Field(default_factory=dict, description="Dotted config key -> values.")
    workers: int = Field(1, ge=1, description="Trials run at once.")
    runner: RunnerSection = Field(default_factory=RunnerSection)
    options: dict[str, Any] = Field(default_factory=dict, description="Kind-specific settings.")


class Config(Section):
    """An aa-framework run. `aa schema` prints this as JSON Schema."""

    domain: str | DomainFiles | PluginSection = Field(
        "household", description="A registered domain, {plugin: NAME, ...}, {path: FOLDER} or {domain:, problem:}."
    )
    scene: str = "default"
    routine: RoutineSpec | list[str] = Field(default_factory=RoutineSpec)
    history: HistorySpec = Field(default_factory=HistorySpec)
    context: str | None = Field(None, description="Free text for the anticipator, e.g. 'Today is Monday...'.")
    anticipator: AnticipatorSection = Field(default_factory=AnticipatorSection)
    planner: PlannerSection = Field(default_factory=PlannerSection)
    executor: ExecutorSection = Field(default_factory=ExecutorSection)
    episode: EpisodeSection = Field(default_factory=EpisodeSection)
    interruptions: list[Interruption] = Field(default_factory=list)
    compare: list[Literal["myopic"]] = Field(default_factory=list, description="Also run the episode myopically.")
    seed: int = 1
    output: str = Field("runs/default", description="Results folder (relative to the config file).")
    experiment: ExperimentSection | None = None

    @field_validator("domain", mode="before")
    @classmethod
    def _domain_form(cls, value: Any) -> Any:
        if isinstance(value, dict):
            model = PluginSection if "plugin" in value else DomainFiles
            try:
                return model.model_validate(value)
            except ValidationError as exc:
                err = exc.errors()[0]
                loc = ".".join(map(str, err["loc"]))
                text = f"unknown key {loc!r}" if err["type"] == "extra_forbidden" else err["msg"]
                raise ValueError(text.removeprefix("Value error, ")) from None
        return value

    # set by load_config, not by YAML
    source: str | None = Field(None, exclude=True, description="The config file (set by the loader).")

    def base_dir(self) -> Path:
        return Path(self.source).parent if self.source else Path.cwd()

    def resolve(self, path: str) -> Path:
        p = Path(path).expanduser()
        return Path(os.path.normpath(p if p.is_absolute() else self.base_dir() / p))

    def routine_spec(self) -> RoutineSpec:
        if isinstance(self.routine, list):
            return RoutineSpec(tasks=self.routine)
        return self.routine

    def digest(self) -> str:
        """A hash of what determines the results (not where they go)."""
        data = self.model_dump(mode="json", exclude={"output", "source"})
        text = json.dumps(data, sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"a.b=c"`` -> ``(["a", "b"], "c")``, the value read as YAML (``3``, ``true``, ``[a, b]``)."""
    if "=" not in text:
        raise BadInput(f"--set wants KEY=VALUE, got {text!r}")
    key, _, raw = text.partition("=")
    if not key.strip():
        raise BadInput(f"--set wants KEY=VALUE, got {text!r}")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        value = raw
    return key.strip().split("."), value


def set_key(data: dict, keys: list[str], value: Any) -> None:
    node = data
    for k in keys[:-1]:
        nxt = node.get(k)
        if isinstance(nxt, str) and k in ("anticipator", "planner", "executor", "domain"):
            nxt = {"plugin": nxt}
        if not isinstance(nxt, dict):
            nxt = {}
        node[k] = nxt
        node = nxt
    node[keys[-1]] = value


def _normalise(data: dict) -> dict:
    # `planner: fast-downward` is short for `planner: {plugin: fast-downward}`
    for key in ("anticipator", "planner", "executor"):
        if isinstance(data.get(key), str):
            data[key] = {"plugin": data[key]}
    return data


def validate_config(data: Any, source: str | None = None) -> Config:
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise BadInput("a config is a YAML mapping of keys", source)
    data = _normalise(dict(data))
    try:
        cfg = Config.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, source) from None
    cfg.source = source
    return cfg


def config_error(exc: ValidationError, source: str | None) -> BadInput:
    errors = exc.errors()
    # prefer the most specific error of a union (the deepest location)
    err = max(errors, key=lambda e: len(e["loc"]))
    loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and ("[" in p or p in ("str", "list[str]", "RoutineSpec", "DomainFiles", "PluginSection"))))
    dotted = ".".join(map(str, loc)) or "(top level)"
    if err["type"] == "extra_forbidden":
        msg = f"unknown key {dotted!r}"
    elif err["type"] == "missing":
        msg = f"missing key {dotted!r}"
    else:
        msg = f"{dotted}: {err['msg'].removeprefix('Value error, ')}"
        if "input" in err and not isinstance(err["input"], (dict, list)):
            msg += f" (got {err['input']!r})"
    more = len({e['loc'][0] for e in errors if e['loc']}) - 1
    if more > 0:
        msg += f" (and {more} more)"
    return BadInput(msg, where(source, loc) if source else None)


def load_config(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """Read a YAML config, apply ``--set`` overrides, validate it."""
    data = load_yaml(path, "config file")
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise BadInput("a config is a YAML mapping of keys", str(path))
    data = _normalise(data)
    for text in overrides:
        keys, value = parse_override(text)
        set_key(data, keys, value)
    return validate_config(data, str(path))
