"""A results folder's record of what it holds: ``config.yaml`` and ``run.json``.

``config.yaml``
    the resolved config whose trials the folder holds: every key, each plugin section with
    its options' defaults filled in, and the ``--set`` overrides applied. A later run into
    the folder must ask for trials of the same config (see :func:`check`), so that one
    folder never mixes two configs under one summary.
``run.json``
    ``{"config": file, "overrides": [...], "config_hash", "runs": [...]}``: one entry per
    ``aa run`` into the folder, with its start and end, command line, overrides, the
    machine, and the versions of every engine and model file used (with the file's hash).

Only these keys may differ in a later run, because they only add trials or change how
they run: ``experiment.repetitions``, ``experiment.workers``, ``experiment.runner``, the
values of a sweep (added, or left out), and ``output``. Anything else is refused; ``aa
run --fresh`` starts the folder afresh, ``-o`` picks another.
"""

from __future__ import annotations

import datetime as _dt
import json
import os
import platform
import sys
from copy import deepcopy
from pathlib import Path
from typing import Any, Iterable

import yaml

from . import __version__
from .config import PLUGIN_SECTIONS, Config, _get, set_key, validate_config
from .errors import BadInput
from .results import ResultStore, git_commit, scrub

CONFIG = "config.yaml"
RUN = "run.json"
# what `aa run` writes into a folder, and so what --fresh removes (nothing else)
WRITTEN = ("results.jsonl", "errors.jsonl", "summary.json", "summary.md", CONFIG, RUN)
WRITTEN_GLOBS = ("ratio_to_myopic.png", "execution_time.png", "anticipation.png", "context.png", "timeline*.png")
HOW_KEYS = ("repetitions", "workers", "runner")  # experiment keys that only add trials or change how they run


# --------------------------------------------------------------------------- the resolved config


def resolved(cfg: Config, registry: Any = None) -> dict[str, Any]:
    """``cfg`` as data, each plugin section with its plugin's option defaults filled in
    (so that giving a default explicitly is the same config as leaving it out)."""
    data = cfg.model_dump(mode="json")
    if registry is None:
        return data
    for keys, (kind, _) in PLUGIN_SECTIONS.items():
        if keys == ("experiment", "runner"):
            continue  # how trials run, not what they are
        section = _get(data, keys)
        if not isinstance(section, dict) or "plugin" not in section:
            continue
        try:
            model = registry.get(kind, section["plugin"]).options_model
        except BadInput:
            continue
        if model is None:
            continue
        core = {k: v for k, v in section.items() if k == "plugin" or k in _core_keys(keys)}
        options = {k: v for k, v in section.items() if k not in core}
        try:
            full = model.model_validate(options).model_dump(mode="json")
        except Exception:  # noqa: BLE001 - the build reports bad options; keep them as given
            continue
        section.clear()
        section.update({**core, **full})
    return data


def _core_keys(keys: tuple[str, ...]) -> set[str]:
    return set(PLUGIN_SECTIONS[keys][1].model_fields)


def _split(data: dict[str, Any]) -> tuple[dict[str, Any], dict[str, list[Any]]]:
    """(what determines the trials but the sweep's values, the sweep)."""
    d = deepcopy(data)
    d.pop("output", None)
    exp = d.get("experiment") or {}
    sweep = exp.get("sweep") or {}
    rest = {k: v for k, v in exp.items() if k not in (*HOW_KEYS, "sweep")}
    rest.setdefault("kind", "episodes")
    rest.setdefault("options", {})
    d["experiment"] = {**rest, "sweep keys": sorted(sweep)}
    return d, sweep


def _flat(data: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(data, dict) and data:
        out: dict[str, Any] = {}
        for k, v in data.items():
            out.update(_flat(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: data}


def differences(old: dict[str, Any], new: dict[str, Any]) -> list[str]:
    """The keys whose values differ in a way that changes the trials, as ``key: old -> new``."""
    a, b = (_flat(_split(x)[0]) for x in (old, new))
    # a section whose plugin changed is one difference, not one per option
    switched = [k[: -len(".plugin")] for k in set(a) | set(b) if k.endswith(".plugin") and a.get(k) != b.get(k)]
    out = []
    for key in sorted(set(a) | set(b), key=lambda k: (not k.endswith(".plugin"), k)):
        if any(key.startswith(s + ".") and key != s + ".plugin" for s in switched):
            continue
        if a.get(key, "(unset)") != b.get(key, "(unset)"):
            out.append(f"{key}: {_short(a.get(key, '(unset)'))} -> {_short(b.get(key, '(unset)'))}")
    return out


def _short(value: Any) -> str:
    text = value if isinstance(value, str) else json.dumps(value)
    return text if len(text) <= 60 else text[:57] + "..."


def merged(old: dict[str, Any], new: dict[str, Any]) -> dict[str, Any]:
    """The config of a folder that held ``old``'s trials and gets ``new``'s: ``new`` with
    every sweep value of both and the larger number of repetitions."""
    out = deepcopy(new)
    o = old.get("experiment") or {}
    if not o:
        return out
    n = out.get("experiment") or {}
    n["repetitions"] = max(o.get("repetitions", 1), n.get("repetitions", 1))
    sweep = dict(n.get("sweep") or {})
    for key, values in (o.get("sweep") or {}).items():
        sweep[key] = list(values) + [v for v in sweep.get(key, []) if v not in values]
    n["sweep"] = sweep
    out["experiment"] = n
    return out


# --------------------------------------------------------------------------- the folder


def load(folder: str | Path) -> dict[str, Any]:
    """``run.json`` of a folder, with ``config`` (``config.yaml`` as data) added; ``{}`` when
    the folder has none (made by an older version, or not by ``aa run``)."""
    folder = Path(folder)
    info: dict[str, Any] = {}
    try:
        info = json.loads((folder / RUN).read_text())
    except (OSError, ValueError):
        pass
    if not isinstance(info, dict):
        info = {}
    try:
        info["resolved"] = yaml.safe_load((folder / CONFIG).read_text())
    except (OSError, ValueError, yaml.YAMLError):  # ValueError: not UTF-8
        pass
    return info


def cell_config(info: dict[str, Any], record: dict[str, Any]) -> Config | None:
    """The config of a trial's cell (its domain, scene, plugins; the seeds are the
    folder's, not the repetition's): the folder's config (``load(folder)``) with the
    trial's swept values set; None when the folder keeps no config."""
    folder_config = info.get("resolved")
    if not isinstance(folder_config, dict):
        return None
    data = deepcopy(folder_config)
    data.pop("experiment", None)
    for dotted, value in (record.get("cell") or {}).items():
        set_key(data, dotted.split("."), value)
    try:
        return validate_config(data, info.get("config_path") or info.get("config"))
    except BadInput:
        return None


def read(folder: str | Path) -> list[dict[str, Any]]:
    """The records of the folder's ``results.jsonl``, read without writing anything (a
    line cut short by a killed process, and lines that are no trial's record, are skipped:
    :meth:`aa_framework.results.ResultStore.records`)."""
    return ResultStore(folder, create=False).records()


def done_keys(folder: str | Path) -> set[str]:
    """The keys of the trials in the folder's ``results.jsonl``."""
    return {r["key"] for r in read(folder) if "key" in r}


def check(folder: str | Path, cfg: Config, keys: Iterable[str], registry: Any = None) -> dict[str, Any]:
    """The config the folder will hold after this run; a :class:`BadInput` when the folder
    holds trials of another config (the message names the keys that differ and the way out)."""
    folder = Path(folder)
    new = resolved(cfg, registry)
    way_out = "use --fresh to start it afresh (its results are deleted) or -o DIR to write elsewhere"
    old = load(folder).get("resolved")
    have = done_keys(folder)
    if not have:  # nothing to mix with
        return new
    if isinstance(old, dict):
        diffs = differences(old, new)
        if diffs:
            more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
            raise BadInput(f"{folder} holds trials of another config ({'; '.join(diffs[:3])}{more}); {way_out}")
        return merged(old, new)
    # a folder without config.yaml (an older version's): its trials must be among this run's
    if not have <= set(keys):
        raise BadInput(f"{folder} holds {len(have - set(keys))} trial(s) that this config does not make; {way_out}")
    return new


def start_afresh(folder: str | Path) -> list[Path]:
    """Remove what ``aa run`` wrote into the folder (nothing else); returns what went."""
    folder = Path(folder)
    gone = [folder / n for n in WRITTEN if (folder / n).exists()]
    for pattern in WRITTEN_GLOBS:
        gone += sorted(folder.glob(pattern))
    for path in gone:
        path.unlink()
    return gone


def now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).astimezone().isoformat(timespec="seconds")


def machine() -> dict[str, Any]:
    """Which machine ran it: host, system, Python, CPUs, memory."""
    out: dict[str, Any] = {
        "host": platform.node(),
        "system": platform.platform(),
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
    }
    try:
        out["memory_gib"] = round(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30, 1)
    except (ValueError, OSError, AttributeError):
        pass
    return out


def versions(setups: Iterable[Any]) -> dict[str, Any]:
    """aa-framework's version and commit, every plugin used (distribution and version), and
    what the plugins run on: each plugin object's optional ``versions()``, which returns
    ``{"engines": {name: version}, "models": [{"model", "file", "sha256", ...}]}``."""
    out: dict[str, Any] = {"aa-framework": __version__, "git_commit": git_commit(), "python": platform.python_version(),
                           "plugins": {}, "engines": {}, "models": []}
    for setup in setups:
        for role, about in setup.plugins.items():
            out["plugins"][f"{role} {about['name']}"] = f"{about['distribution']} {about['version']}".strip()
        portfolio = [planner for _, planner in getattr(setup, "portfolio", ())]
        for part in (setup.anticipator, setup.fallback, setup.planner, *portfolio, setup.executor, setup.domain):
            fn = getattr(part, "versions", None)
            if not callable(fn):
                continue
            about = fn() or {}
            out["engines"].update(about.get("engines") or {})
            for m in about.get("models") or []:
                if m not in out["models"]:
                    out["models"].append(m)
    return out


def begin(folder: str | Path, cfg: Config, config_data: dict[str, Any], setups: Iterable[Any],
          workers: int | None, trials: int, todo: int) -> dict[str, Any]:
    """Write ``config.yaml`` and add this run to ``run.json``; returns the run's entry."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    info = load(folder)
    info.pop("resolved", None)
    run = {
        "started": now(),
        "argv": ["aa", *sys.argv[1:]] if Path(sys.argv[0]).name in ("aa", "__main__.py") else None,
        "overrides": cfg.overrides,
        "config_hash": cfg.digest(),
        "workers": workers,
        "trials": trials,
        "to_run": todo,
        "machine": machine(),
        "versions": versions(setups),
    }
    info.setdefault("config", cfg.source)
    info.setdefault("config_path", os.path.abspath(cfg.source) if cfg.source else None)
    info.setdefault("overrides", cfg.overrides)
    info["runs"] = [*info.get("runs", []), run]
    text = "# The resolved config of the trials in this folder (aa run writes it; see docs/cli.md).\n"
    (folder / CONFIG).write_text(text + yaml.safe_dump(scrub(config_data), sort_keys=False, allow_unicode=True))
    _write(folder, info)
    return run


def end(folder: str | Path, finished: int, failed: int, interrupted: bool) -> None:
    """Close this run's entry in ``run.json``."""
    folder = Path(folder)
    info = load(folder)
    info.pop("resolved", None)
    if info.get("runs"):
        info["runs"][-1].update(finished=now(), trials_finished=finished, trials_failed=failed,
                                interrupted=interrupted)
        _write(folder, info)


def _write(folder: Path, info: dict[str, Any]) -> None:
    tmp = folder / (RUN + ".tmp")
    tmp.write_text(json.dumps(scrub(info), indent=2, default=str) + "\n")
    os.replace(tmp, folder / RUN)
