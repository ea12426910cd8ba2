"""Summaries of a results folder: ``summary.json`` and ``summary.md``.

``summarise(records, cfg)`` is called at the end of every ``aa run`` (and by ``aa
report``); each experiment kind contributes its own tables.
"""

from __future__ import annotations

import json
from collections import defaultdict
from statistics import mean
from typing import Any

from .results import latest


def _mean(values: list[float]) -> float | None:
    vals = [v for v in values if v is not None]
    return round(mean(vals), 4) if vals else None


def _cell_name(cell: dict[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in cell.items()) or "(single)"


def summarise_episodes(records: list[dict]) -> tuple[dict, str]:
    cells: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        cells[_cell_name(r.get("cell", {}))].append(r)
    rows = {}
    for name, recs in cells.items():
        row: dict[str, Any] = {"trials": len(recs)}
        for mode in ("anticipating", "myopic"):
            eps = [r[mode] for r in recs if mode in r]
            if eps:
                row[mode] = {
                    k: _mean([e.get(k) for e in eps])
                    for k in ("execution_time", "plan_length", "planning_time", "tasks_done")
                }
        ratios = [r["ratios"] for r in recs if r.get("ratios")]
        if ratios:
            row["ratio_to_myopic"] = {
                k: _mean([x.get(k) for x in ratios]) for k in ("execution_time", "plan_length")
            }
        rows[name] = row
    lines = ["| cell | trials | mode | execution time (s) | plan length | planning time (s) |", "|---|---|---|---|---|---|"]
    for name, row in rows.items():
        for mode in ("anticipating", "myopic"):
            if mode in row:
                m = row[mode]
                lines.append(
                    f"| {name} | {row['trials']} | {mode} | {m['execution_time']} | {m['plan_length']} | {m['planning_time']} |"
                )
        if "ratio_to_myopic" in row:
            r = row["ratio_to_myopic"]
            lines.append(f"| {name} | {row['trials']} | ratio to myopic | {r['execution_time']} | {r['plan_length']} | |")
    return {"cells": rows}, "\n".join(lines) + "\n"


SUMMARISERS = {"episodes": summarise_episodes}


def summarise(records: list[dict], cfg: Any = None) -> tuple[dict, str]:
    """``(summary, markdown)`` for all records, grouped by experiment kind."""
    records = latest(records)
    by_kind: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        by_kind[r.get("kind", "episodes")].append(r)
    summary: dict[str, Any] = {"trials": len(records), "kinds": {}}
    parts = ["# aa-framework results", ""]
    if cfg is not None:
        summary["config_hash"] = cfg.digest()
        if cfg.source:
            parts.append(f"Config: `{cfg.source}`  ")
    parts.append(f"Trials: {len(records)}")
    parts.append("")
    try:
        from . import experiments

        summarisers = {**SUMMARISERS, **getattr(experiments, "SUMMARISERS", {})}
    except ImportError:
        summarisers = SUMMARISERS
    for kind, recs in by_kind.items():
        fn = summarisers.get(kind)
        if fn is None:
            continue
        data, md = fn(recs)
        summary["kinds"][kind] = data
        parts += [f"## {kind}", "", md]
    return json.loads(json.dumps(summary, default=str)), "\n".join(parts)
