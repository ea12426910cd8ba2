"""The Python API: run a config, and read a results folder as rows.

::

    from aa_framework import api

    outcome = api.run("configs/default.yaml", overrides=["anticipator=oracle"], output="runs/oracle")
    results = api.load("runs/oracle")
    results.table          # the results table, as `aa run` prints it (and --json gives it)
    results.rows()         # one flat dict per trial and agent (per experiment for
                           # anticipation and context trials)
    results.dataframe()    # the same rows as a pandas DataFrame (needs pandas)

:func:`run` is ``aa run`` without the terminal: the same folder rules (a folder holding
another config's trials is refused with :class:`aa_framework.BadInput`; ``fresh=True``
starts it afresh), the same files written. docs/api.md has more.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from .config import Config, apply_override, load_config, validate_config
from .errors import BadInput
from .pipeline import RunOutcome

__all__ = ["Results", "config", "load", "run"]


def config(source: str | Path | Mapping[str, Any] | Config, overrides: list[str] | tuple[str, ...] = ()) -> Config:
    """A validated config from a YAML file, a mapping (paths in it are relative to the
    current folder) or a :class:`Config`, with ``--set``-style overrides applied."""
    if isinstance(source, Config):
        if not overrides:
            return source
        source = source.model_dump(mode="json")
    if isinstance(source, Mapping):
        data = dict(source)
        for text in overrides:
            apply_override(data, text)
        return validate_config(data, None, overrides)
    return load_config(source, overrides)


def run(source: str | Path | Mapping[str, Any] | Config, *, overrides: list[str] | tuple[str, ...] = (),
        output: str | Path | None = None, workers: int | None = None, fresh: bool = False,
        on_trial: Callable[[dict, int, int], None] | None = None) -> RunOutcome:
    """Run (or resume) a config's trials into ``output`` (default: the config's
    ``output``) and summarise them, as ``aa run`` does. ``on_trial(record, done, total)``
    is called as each trial finishes. Returns the :class:`~aa_framework.pipeline.RunOutcome`
    (``folder``, ``finished``, ``skipped``, ``failed``, ``summary``)."""
    from . import pipeline

    return pipeline.run(config(source, overrides), output, workers=workers, on_trial=on_trial, fresh=fresh)


@dataclass
class Results:
    """A results folder, read: ``records`` (results.jsonl, one per trial, the latest of
    each key), ``summary`` (summary.json), ``config`` (the resolved config.yaml, or None
    for a folder made by an older version) and ``runs`` (run.json's runs)."""

    folder: Path
    records: list[dict]
    summary: dict = field(default_factory=dict)
    config: dict | None = None
    runs: list[dict] = field(default_factory=list)

    @property
    def table(self) -> list[dict]:
        """The results table's rows (:func:`aa_framework.report.table_rows`)."""
        from .report import table_rows

        return self.summary.get("table") or table_rows(self.records, self.summary)

    def rows(self) -> list[dict[str, Any]]:
        """One flat dict per trial and agent (``anticipating``, ``myopic``) for episodes,
        per experiment for anticipation and context trials: the trial's number, key,
        kind, repetition and seed, one ``cell.KEY`` column per swept key, and every plain
        value of the episode (execution_time, plan_length, planning_time, status, ...)
        or experiment (scores, fallback, ...), with ``anticipations_right`` and
        ``anticipations`` counted."""
        from .experiments import value_name

        out = []
        for number, r in enumerate(self.records, 1):
            base: dict[str, Any] = {"trial": number, "key": r.get("key"), "kind": r.get("kind", "episodes"),
                                    "repetition": r.get("repetition"), "seed": r.get("seed")}
            base.update({f"cell.{k}": value_name(v) if isinstance(v, (dict, list)) else v
                         for k, v in (r.get("cell") or {}).items()})
            for agent in ("anticipating", "myopic"):
                e = r.get(agent)
                if not isinstance(e, dict):
                    continue
                row = {**base, "agent": agent, **_plain(e)}
                antic = [c for a in e.get("anticipations") or [] for c in a.get("correct", [])]
                row["anticipations_right"], row["anticipations"] = sum(bool(c) for c in antic), len(antic)
                out.append(row)
            for i, x in enumerate(r.get("experiments") or []):
                out.append({**base, "experiment": i + 1, **_plain(x), **(x.get("scores") or {})})
        return out

    def dataframe(self):
        """:meth:`rows` as a pandas DataFrame (``pip install pandas``)."""
        try:
            import pandas
        except ImportError:
            raise BadInput("Results.dataframe() needs pandas: pip install pandas (or use Results.rows())") from None
        return pandas.DataFrame(self.rows())


def _plain(data: dict) -> dict[str, Any]:
    return {k: v for k, v in data.items() if not isinstance(v, (dict, list))}


def load(folder: str | Path) -> Results:
    """Read a results folder (``results.jsonl``, ``summary.json``, ``config.yaml``,
    ``run.json``); nothing is written. A folder without results.jsonl is a :class:`BadInput`."""
    import json

    from . import runfolder
    from .results import latest

    folder = Path(folder)
    if not (folder / "results.jsonl").is_file():
        raise BadInput(f"no results.jsonl in {folder}")
    try:
        summary = json.loads((folder / "summary.json").read_text())
    except (OSError, ValueError):
        summary = {}
    info = runfolder.load(folder)
    return Results(folder, latest(runfolder.read(folder)), summary, info.get("resolved"), info.get("runs") or [])
