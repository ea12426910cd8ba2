"""The run config: YAML validated into pydantic models.

Each plugin section is ``{plugin: NAME, ...options}``. The keys the core itself reads
(``plugin``, the anticipator's ``horizon`` and ``fallback``, the planner's
``time_limit``) are taken out here; the rest are the plugin's own options, validated
later by the plugin's ``Options`` model (see :mod:`aa_framework.registry`). Paths in a
config are relative to the config file.
"""

from __future__ import annotations

import difflib
import hashlib
import json
import math
import os
from pathlib import Path
from typing import Any, Iterable, Literal, get_args, get_origin

from pydantic import BaseModel, ConfigDict, Field, PrivateAttr, ValidationError, field_validator, model_validator

from .errors import BadInput
from .limits import (MAX_ACTIVITIES, MAX_DAYS, MAX_HORIZON, MAX_REPETITIONS, MAX_REPLANS,  # noqa: F401
                     MAX_TIME_LIMIT, MAX_TRIALS, MAX_UTILITY, MAX_WORKERS)
from .yamlio import YAMLLimit, load_yaml, parse_yaml, where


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
    horizon: int = Field(3, ge=0, le=MAX_HORIZON, description="How many tasks to anticipate (0: myopic).")
    fallback: str | None = Field(
        "markov", description="Anticipator used when this one fails (None: fail the episode)."
    )


class PlannerSection(PluginSection):
    plugin: str = "fast-downward"
    time_limit: float = Field(30.0, gt=0, le=MAX_TIME_LIMIT, description="Seconds per planner call, enforced from outside.")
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
    activities: int | None = Field(3, ge=1, le=MAX_ACTIVITIES, description="How many activities are interleaved.")
    seed: int = 1
    tasks: list[str] | None = Field(None, description="An explicit routine (task ids); overrides the generator.")


class HistorySpec(Section):
    days: int = Field(2, ge=0, le=MAX_DAYS, description="Earlier days' routines given to the anticipator.")
    seed: int = 1
    activities: int | None = Field(None, ge=1, le=MAX_ACTIVITIES, description="Activities per earlier day (None: all).")


class Interruption(Section):
    after_step: int | None = Field(
        None, ge=0, description="Interrupt once this many steps of the episode have run (each agent counts its "
        "own: the anticipating and the myopic agent are interrupted at different points of the day)."
    )
    after_task: int | None = Field(
        None, ge=0, description="Interrupt once this many of the day's tasks have come, before the next one: the "
        "same point of the day for every agent (what a comparison with the myopic agent needs)."
    )
    prompt: str = Field(description="What the person says.")
    tasks: list[str] | None = Field(
        None, description="The revised remaining tasks; None asks the anticipator to revise them."
    )

    @model_validator(mode="after")
    def _one_moment(self) -> "Interruption":
        if (self.after_step is None) == (self.after_task is None):
            raise ValueError("an interruption comes either after_step: N (steps run) or after_task: N (tasks "
                             "come), one of the two")
        return self


class EpisodeSection(Section):
    strategy: Literal["chunk", "receding"] = Field(
        "chunk", description="chunk: execute the whole joint plan; receding: replan after each task."
    )
    anticipated_goals: Literal["hard", "soft"] = Field(
        "hard", description="soft: anticipated tasks may be dropped by the planner."
    )
    soft_utility: float = Field(1000.0, gt=0, le=MAX_UTILITY, description="Utility of one anticipated task as a soft goal.")
    guard: bool = Field(
        True, description="Also plan the tasks one after another (as the myopic agent would) and keep the joint "
        "plan only when it pays: cheaper, weighed by the anticipation's confidence (hard goals only)."
    )
    groups: int = Field(
        3, ge=1, le=16, description="Guard: also plan the tasks in consecutive groups of at most this many, each "
        "group jointly, and keep the cheapest grouping (1: not at all)."
    )
    by_activity: bool = Field(
        True, description="Guard: also group the tasks with each activity's tasks together (activities in the "
        "order they first come, each activity's tasks in their order), a candidate for all of them."
    )
    activity_orders: Literal["first", "every"] = Field(
        "first", description="Guard, by_activity: the consecutive groups with the activities in the order they "
        "first come, or in every order (at most three activities: six orders; more planning)."
    )
    rolling: int = Field(
        3, ge=0, le=16, description="Guard: also plan the tasks as a receding agent would within the call: each "
        "task jointly with the next rolling - 1 (each window a planner call), carried out up to its goal; a "
        "candidate for all of them when there are more than rolling (0: none; 1 would be the tasks one by one)."
    )
    merge: float = Field(
        0.0, ge=0, le=600, description="Guard: seconds at most for making the tasks-one-by-one plan cheaper by "
        "replanning windows of it (aa_framework/improve.py), a candidate beside the joint plan (0: none)."
    )
    portfolio: list[PluginSection] = Field(
        default_factory=list, description="Guard: more planners for the joint goal, after the main planner's "
        "joint search, one after another, portfolio_time seconds each (beyond the call's budget); each one's plan "
        "is a candidate of its own, named by its plugin (e.g. [{plugin: lpg}], or [lpg])."
    )
    portfolio_time: float = Field(
        10.0, gt=0, le=MAX_TIME_LIMIT, description="Guard: seconds for each planner of the portfolio, each joint call."
    )
    guard_fallback: Literal["sequential", "current"] = Field(
        "current", description="What runs when the joint plan does not pay: the incumbent (the tasks one after "
        "another, as a chunk) or only the current task (the next task then plans afresh)."
    )
    default_confidence: float = Field(
        1.0, gt=0, le=1, description="Confidence of an anticipated task when the anticipator gives none."
    )
    min_confidence: float = Field(
        0.4, ge=0, le=1, description="Guard: anticipated tasks are planned for only while the probability that the "
        "anticipation is right up to them (the product of the confidences) is at least this; the rest are left out."
    )
    max_replans: int = Field(5, ge=0, le=MAX_REPLANS, description="Replans after execution failures, per task.")
    failure_probability: float = Field(0.0, ge=0, le=1, description="Chance that a step fails (noise).")

    @model_validator(mode="after")
    def _portfolio_guarded(self) -> "EpisodeSection":
        if self.portfolio and not (self.guard and self.anticipated_goals == "hard"):
            raise ValueError("episode.portfolio's plans are candidates of the guard: it needs guard: true and "
                             "anticipated_goals: hard")
        if self.rolling == 1:
            raise ValueError("episode.rolling: 1 plans each task alone, which is the incumbent (the tasks one by "
                             "one); give 0 for no rolling candidate, or 2 and up for each task with the next ones")
        return self


class ExperimentSection(Section):
    kind: Literal["episodes", "anticipation", "context"] = "episodes"
    repetitions: int = Field(1, ge=1, le=MAX_REPETITIONS,
                             description="Paired repetitions: cells share scenes, routines, prompts.")
    sweep: dict[str, list[Any]] = Field(default_factory=dict, description="Dotted config key -> values.")
    workers: int = Field(1, ge=1, le=MAX_WORKERS, description="Trials run at once.")
    runner: RunnerSection = Field(default_factory=RunnerSection)
    options: dict[str, Any] = Field(default_factory=dict, description="Kind-specific settings.")

    @field_validator("sweep")
    @classmethod
    def _values_given(cls, sweep: dict[str, list[Any]]) -> dict[str, list[Any]]:
        for key, values in sweep.items():
            if not key.strip() or not all(part.strip() for part in key.split(".")):
                raise ValueError(f"{key!r} is no dotted config key")
            if not values:
                raise ValueError(f"{key!r} has no values (an empty list would make no trial)")
        return sweep

    @model_validator(mode="after")
    def _bounded(self) -> "ExperimentSection":
        trials = self.repetitions * math.prod(len(v) for v in self.sweep.values())
        if trials > MAX_TRIALS:
            raise ValueError(f"{trials:,} trials (repetitions x sweep cells); the limit is {MAX_TRIALS:,}")
        return self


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
    _overrides: list[tuple[tuple[str, ...], str]] = PrivateAttr(default_factory=list)
    _notes: list[str] = PrivateAttr(default_factory=list)

    @property
    def overrides(self) -> list[str]:
        """The ``--set KEY=VALUE`` texts applied, in order."""
        return [text for _, text in self._overrides]

    @property
    def notes(self) -> list[str]:
        """What the overrides left out, for the user (``--set anticipator=oracle`` drops ``model``)."""
        return list(self._notes)

    def where(self, keys: tuple[Any, ...] = (), inside: bool = False) -> str | None:
        """Where the value of ``keys`` came from: the ``--set`` that gave it (with ``inside``,
        or one of the keys inside it: ``routine.activities=7`` for a bad ``routine``), else the
        config file and line."""
        return (blame(self._overrides, keys) or (_blame_inside(self._overrides, keys) if inside else None)
                or where(self.source, keys))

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
    if not key.strip() or "" in key.strip().split("."):
        raise BadInput(f"--set wants KEY=VALUE, got {text!r}")
    try:
        value = parse_yaml(raw, f"--set {key.strip()}") if raw.strip() else ""
    except YAMLLimit:
        raise
    except BadInput:  # not YAML: the text itself
        value = raw
    keys = key.strip().split(".")
    if keys[:2] == ["experiment", "sweep"] and len(keys) > 3:  # a sweep's keys are dotted themselves
        keys = [*keys[:2], ".".join(keys[2:])]
    return keys, value


_SHORT = ("anticipator", "planner", "executor", "domain")  # `planner: NAME` is `planner: {plugin: NAME}`


def set_key(data: dict, keys: list[str], value: Any) -> None:
    """Set ``data[k1][k2]... = value``, making the mappings on the way; a number indexes a
    list (``interruptions.0.tasks``)."""
    node: Any = data
    for depth, k in enumerate(keys):
        last = depth == len(keys) - 1
        if isinstance(node, list):
            if not k.isdigit() or int(k) > len(node):
                at = ".".join(keys[:depth])
                raise BadInput(f"--set {'.'.join(keys)}: {at} is a list of {len(node)} item(s); "
                               f"{k!r} is no index of it (0 to {len(node)})")
            i = int(k)
            if i == len(node):
                node.append({})
            if last:
                node[i] = value
                return
            if not isinstance(node[i], (dict, list)):
                node[i] = {}
            node = node[i]
            continue
        if last:
            node[k] = value
            return
        nxt = node.get(k)
        if isinstance(nxt, str) and depth == 0 and k in _SHORT:
            nxt = {"plugin": nxt}
        if not isinstance(nxt, (dict, list)):
            nxt = [] if nxt is None and keys[depth + 1].isdigit() else {}
        node[k] = nxt
        node = nxt


def _normalise(data: dict) -> dict:
    # `planner: fast-downward` is short for `planner: {plugin: fast-downward}`
    for key in ("anticipator", "planner", "executor"):
        if isinstance(data.get(key), str):
            data[key] = {"plugin": data[key]}
    ep = data.get("episode")
    if isinstance(ep, dict) and isinstance(ep.get("portfolio"), list):  # [lpg] is [{plugin: lpg}]
        data["episode"] = {**ep, "portfolio": [{"plugin": p} if isinstance(p, str) else p for p in ep["portfolio"]]}
    exp = data.get("experiment")
    if isinstance(exp, dict) and isinstance(exp.get("runner"), str):
        data["experiment"] = {**exp, "runner": {"plugin": exp["runner"]}}
    return data


# --------------------------------------------------------------------------- --set on a plugin section

# the plugin sections: key path -> (plugin kind, the section's model)
PLUGIN_SECTIONS: dict[tuple[str, ...], tuple[str, type[PluginSection]]] = {
    ("anticipator",): ("anticipator", AnticipatorSection),
    ("planner",): ("planner", PlannerSection),
    ("executor",): ("executor", ExecutorSection),
    ("experiment", "runner"): ("runner", RunnerSection),
    ("domain",): ("domain", PluginSection),
}


def _get(data: dict, keys: tuple[str, ...]) -> Any:
    node: Any = data
    for k in keys:
        node = node.get(k) if isinstance(node, dict) else None
    return node


def switch_plugin(data: dict, keys: tuple[str, ...], name: str, text: str) -> str | None:
    """``--set SECTION=NAME``: the section gets plugin NAME and keeps its other keys that
    still apply (the core's keys such as ``horizon``, and the options NAME's ``Options``
    accepts, with values it accepts). Returns a note naming what was left out, or None.
    An unknown NAME, or kept options that NAME rejects together, are a :class:`BadInput`
    blamed on the ``--set``."""
    from .registry import registry

    kind, section = PLUGIN_SECTIONS[keys]
    at = f"--set {text}"
    reg = registry().get(kind, name, at)
    current = _get(data, keys)
    if isinstance(current, str):
        current = {"plugin": current}
    current = dict(current) if isinstance(current, dict) else {}
    core = [k for k in section.model_fields if k != "plugin"]
    model = reg.options_model
    accepted = set(model.model_fields) if model is not None else set()
    kept = {k: v for k, v in current.items() if k in core}
    options = {k: v for k, v in current.items() if k != "plugin" and k not in core and k in accepted}
    left_out = {k: "no such option" for k in current if k != "plugin" and k not in core and k not in accepted}
    while options and model is not None:  # values the new plugin rejects are left out too
        try:
            model.model_validate(options)
            break
        except ValidationError as exc:
            bad = {e["loc"][0]: e["msg"] for e in exc.errors() if e["loc"] and e["loc"][0] in options}
            if not bad:
                msg = exc.errors()[0]["msg"].removeprefix("Value error, ")
                raise BadInput(f"{kind} {name!r} rejects the section's options {sorted(options)}: {msg}", at) from None
            for k, msg in bad.items():
                left_out[k] = msg.removeprefix("Value error, ")
                options.pop(k)
    new = {"plugin": name, **kept, **options}
    if keys == ("domain",) and len(new) == 1:
        new = name
    set_key(data, list(keys), new)
    if not left_out and not options:
        return None
    parts = []
    if left_out:
        what = ", ".join(k if why == "no such option" else f"{k} ({why})" for k, why in left_out.items())
        parts.append(f"left out {what}, which {kind} {name!r} does not take")
    if options:  # a name the two plugins share may not mean the same: say so
        kept_text = ", ".join(f"{k}={json.dumps(v)}" for k, v in options.items())
        parts.append(f"kept {kept_text}, an option of {kind} {name!r} too")
    return f"{at}: {'; '.join(parts)} (`aa plugins show {name}` lists its options)"


def apply_override(data: dict, text: str) -> str | None:
    """Apply one ``--set KEY=VALUE`` to the config's data; a note for the user, or None."""
    keys, value = parse_override(text)
    if tuple(keys) in PLUGIN_SECTIONS and isinstance(value, str) and value:
        return switch_plugin(data, tuple(keys), value, text)
    set_key(data, keys, value)
    return None


# --------------------------------------------------------------------------- validation and errors


def _not_finite(data: Any, path: tuple = ()) -> tuple | None:
    """The key path of the first number in ``data`` that is not finite (``.inf``, ``.nan``)."""
    if isinstance(data, float) and not math.isfinite(data):
        return path
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for k, v in items:
        if (found := _not_finite(v, (*path, k))) is not None:
            return found
    return None


def validate_config(data: Any, source: str | None = None, overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """``data`` (a config as a mapping) validated into a :class:`Config`. ``overrides`` are
    the ``--set`` texts already applied to ``data``: errors in the keys they set are blamed
    on them, not on the config file."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise BadInput("a config is a YAML mapping of keys", source)
    data = _normalise(dict(data))
    given = [(tuple(parse_override(t)[0]), t) for t in overrides]
    if "source" in data:  # a field of the loaded config, not a key of the file
        raise BadInput("unknown key 'source' (the config's file is where it was read from)",
                       blame(given, ("source",)) or where(source, ("source",)))
    if (bad := _not_finite(data)) is not None:
        # plugin options too: a limit of .inf or .nan is no limit (and breaks timers)
        value = data
        for k in bad:
            value = value[k]
        raise BadInput(f"{'.'.join(map(str, bad))}: a finite number is needed (got {value})",
                       blame(given, bad) or (where(source, bad) if source else None))
    try:
        cfg = Config.model_validate(data)
    except ValidationError as exc:
        raise config_error(exc, source, given) from None
    cfg.source = source
    cfg._overrides = given
    return cfg


_UNION_TAGS = ("str", "list[str]", "RoutineSpec", "DomainFiles", "PluginSection")


def blame(overrides: list[tuple[tuple[str, ...], str]], keys: tuple[Any, ...]) -> str | None:
    """``"--set TEXT"`` when the last ``--set`` that touched ``keys`` (it or a section
    around it) gave its value, else None."""
    path = tuple(str(k) for k in keys)
    for given, text in reversed(overrides):
        if path[: len(given)] == given:
            return f"--set {text}"
    return None


def _blame_inside(overrides: list[tuple[tuple[str, ...], str]], keys: tuple[Any, ...]) -> str | None:
    """``"--set TEXT"`` for the last ``--set`` that set a key inside the mapping at ``keys``
    (the one that made it), else None: a key missing there (``interruptions.0.prompt`` set,
    ``after_step`` missing) or a list item wrong as a whole is its fault."""
    parent = tuple(str(k) for k in keys)
    for given, text in reversed(overrides):
        if len(given) > len(parent) and given[: len(parent)] == parent:
            return f"--set {text}"
    return None


def _models(annotation: Any) -> list[type[BaseModel]]:
    """The pydantic models inside a field's annotation (through unions and Optional)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in get_args(annotation) if get_origin(arg) is not list for m in _models(arg)]


def _known_keys(loc: tuple[Any, ...]) -> list[str]:
    """The keys a config may have at ``loc`` (a path of keys and list indices)."""
    annotations: list[Any] = [Config]
    for key in loc:
        nxt: list[Any] = []
        for ann in annotations:
            if isinstance(key, int):
                nxt += [get_args(a)[0] for a in (ann, *get_args(ann)) if get_origin(a) is list and get_args(a)]
            else:
                nxt += [m.model_fields[key].annotation for m in _models(ann) if key in m.model_fields]
        annotations = nxt
    return sorted({f for ann in annotations for m in _models(ann) for f in m.model_fields if f != "source"})


def did_you_mean(word: str, known: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest known word, or ``""``."""
    close = difflib.get_close_matches(str(word), list(known), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def config_error(exc: ValidationError, source: str | None, overrides=()) -> BadInput:
    errors = exc.errors()
    # prefer the most specific error of a union (the deepest location)
    err = max(errors, key=lambda e: len(e["loc"]))
    loc = tuple(p for p in err["loc"] if not (isinstance(p, str) and ("[" in p or p in _UNION_TAGS)))
    dotted = ".".join(map(str, loc)) or "(top level)"
    if err["type"] == "extra_forbidden":
        msg = f"unknown key {dotted!r}" + did_you_mean(loc[-1], _known_keys(loc[:-1]))
    elif err["type"] == "missing":
        msg = f"missing key {dotted!r}"
    else:
        msg = f"{dotted}: {err['msg'].removeprefix('Value error, ')}"
        if "input" in err and not isinstance(err["input"], (dict, list)):
            msg += f" (got {err['input']!r})"
    more = len({e['loc'][0] for e in errors if e['loc']}) - 1
    if more > 0:
        msg += f" (and {more} more)"
    given = list(overrides)
    at = blame(given, loc)
    if at is None and err["type"] == "missing":
        at = _blame_inside(given, loc[:-1])
    elif at is None and loc and isinstance(loc[-1], int):  # a list item as a whole
        at = _blame_inside(given, loc)
    return BadInput(msg, at or (where(source, loc) if source else None))


def load_config(path: str | Path, overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """Read a YAML config, apply ``--set`` overrides in order, validate it. What an
    override left out (``--set anticipator=oracle`` drops the llm's ``model``) is in
    ``cfg.notes``."""
    data = load_yaml(path, "config file")
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise BadInput("a config is a YAML mapping of keys", str(path))
    data = _normalise(data)
    notes = [n for n in (apply_override(data, text) for text in overrides) if n]
    cfg = validate_config(data, str(path), overrides)
    cfg._notes = notes
    return cfg
