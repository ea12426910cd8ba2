"""Summaries of a results folder: ``summary.json``, ``summary.md`` and PNG plots.

``summarise(records, cfg)`` is called at the end of every ``aa run``; each experiment
kind contributes its own tables (:data:`aa_framework.experiments.SUMMARISERS`).
``rebuild(folder)`` (``aa report DIR``) reads ``results.jsonl`` again and rewrites the
summaries and the plots:

- ``ratio_to_myopic.png``: the paper's Fig. 5, execution time and plan length of each
  trial as a fraction of its own myopic run, against the number of anticipated tasks,
  one line per planner configuration (sweeps of kind ``episodes`` over horizons);
- ``execution_time.png``: mean execution time and plan length per horizon, with the
  paper's Table III beside;
- ``anticipation.png``: the anticipation measures per cell (kind ``anticipation``);
- ``context.png``: success, kept and added per cell (kind ``context``).
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from typing import Any, Callable

from .results import ResultStore, latest


def _summarisers() -> dict[str, Callable[[list[dict]], tuple[dict, str]]]:
    from .experiments import SUMMARISERS

    return SUMMARISERS


DETAILED = 12  # up to this many episode trials, summary.md shows each one


def _cell(value: Any, digits: int = 0) -> str:
    if value is None:
        return "–"
    return f"{value:.{digits}f}" if isinstance(value, float) else str(value)


def episode_table(records: list[dict]) -> str:
    """One row per episode and mode: what the agent did, how long it took, and how well
    it anticipated."""
    lines = ["| trial | agent | status | tasks done | execution time (s) | plan length | planning time (s) "
             "| planner calls | anticipations right | fallbacks |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        name = ", ".join(f"{k}={v}" for k, v in r.get("cell", {}).items()) or f"repetition {r.get('repetition', 0)}"
        for mode in ("anticipating", "myopic"):
            e = r.get(mode)
            if not e:
                continue
            antic = e.get("anticipations") or []
            right = sum(sum(bool(c) for c in a.get("correct", [])) for a in antic)
            asked = sum(len(a.get("correct", [])) for a in antic)
            fallbacks = sum(1 for a in antic if a.get("fallback"))
            lines.append(
                f"| {name} | {mode} | {e.get('status')} | {e.get('tasks_done')}/{e.get('tasks_total')} | "
                f"{_cell(e.get('execution_time'))} | {_cell(e.get('plan_length'))} | {_cell(e.get('planning_time'), 2)} | "
                f"{_cell(e.get('planner_calls'))} | {f'{right}/{asked}' if mode == 'anticipating' and asked else '–'} | "
                f"{fallbacks if mode == 'anticipating' else '–'} |"
            )
    return "\n".join(lines) + "\n\n'Anticipations right': anticipated tasks that were the routine's next ones, out of all anticipated.\n"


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
    summarisers = _summarisers()
    for kind, recs in by_kind.items():
        fn = summarisers.get(kind)
        if fn is None:
            continue
        data, md = fn(recs)
        summary["kinds"][kind] = data
        parts += [f"## {kind}", "", md]
        if kind == "episodes" and len(recs) <= DETAILED:
            parts += ["### each episode", "", episode_table(recs)]
    summary = json.loads(json.dumps(summary, default=str))
    images = [name for name, _ in plots_for(summary)]
    if images:
        parts += ["## plots", ""] + [f"![{name}]({name})" for name in images] + [""]
    return summary, "\n".join(parts)


def rebuild(folder: str | Path, cfg: Any = None) -> list[Path]:
    """Rewrite ``summary.json``, ``summary.md`` and the plots of a results folder from its
    ``results.jsonl``; returns the files written."""
    store = ResultStore(folder)
    summary, markdown = summarise(store.records(), cfg)
    store.write_summary(summary, markdown)
    written = [store.folder / "summary.json", store.folder / "summary.md"]
    for name, draw in plots_for(summary):
        path = store.folder / name
        draw(summary, path)
        written.append(path)
    return written


# --------------------------------------------------------------------------- plots


def plots_for(summary: dict) -> list[tuple[str, Callable[[dict, Path], None]]]:
    """The plots a summary has data for: ``[(file name, draw(summary, path))]``."""
    kinds = summary.get("kinds", {})
    out: list[tuple[str, Callable[[dict, Path], None]]] = []
    ep = kinds.get("episodes", {})
    if ep.get("ratios"):
        out.append(("ratio_to_myopic.png", plot_ratios))
    if len({c.get("horizon") for c in ep.get("cells", [])}) > 1:
        out.append(("execution_time.png", plot_execution))
    if kinds.get("anticipation", {}).get("cells"):
        out.append(("anticipation.png", plot_anticipation))
    if kinds.get("context", {}).get("cells"):
        out.append(("context.png", plot_context))
    return out


def _figure(width: float = 10, height: float = 4, cols: int = 2):
    from matplotlib.figure import Figure  # no pyplot: no global state, no GUI backend

    fig = Figure(figsize=(width, height), layout="constrained")
    axes = fig.subplots(1, cols)
    return fig, axes


def _by_group(cells: list[dict]) -> dict[str, list[dict]]:
    groups: dict[str, list[dict]] = defaultdict(list)
    for c in cells:
        if c.get("horizon") is not None:
            groups[c["group"]].append(c)
    return {g: sorted(cs, key=lambda c: c["horizon"]) for g, cs in groups.items()}


def plot_ratios(summary: dict, path: Path) -> None:
    cells = summary["kinds"]["episodes"]["cells"]
    fig, axes = _figure()
    for ax, key, title in zip(axes, ("ratio_execution_time", "ratio_plan_length"), ("execution time", "plan length")):
        for group, cs in _by_group(cells).items():
            pts = [(0, 1.0)] + [(c["horizon"], c[key]) for c in cs if c["horizon"] and c[key] is not None]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=group)
        ax.axhline(1.0, color="grey", lw=0.8, ls=":")
        ax.set_xlabel("anticipated tasks")
        ax.set_ylabel(f"{title} / myopic")
        ax.set_title(f"{title}, ratio to the paired myopic run")
    axes[0].plot([6], [0.69], marker="*", ms=12, ls="", color="black", label="paper AT-1 at 6")
    axes[1].plot([6], [0.88], marker="*", ms=12, ls="", color="black", label="paper AT-1 at 6")
    axes[0].legend(fontsize=7)
    fig.savefig(path, dpi=110)


def plot_execution(summary: dict, path: Path) -> None:
    ep = summary["kinds"]["episodes"]
    fig, axes = _figure()
    for ax, key, idx, title in zip(axes, ("execution_time", "plan_length"), (1, 0), ("execution time (s)", "plan length")):
        for group, cs in _by_group(ep["cells"]).items():
            line = ax.plot([c["horizon"] for c in cs], [c[key] for c in cs], marker="o", label=group)[0]
            paper = [(c["horizon"], c.get(f"paper_{key}")) for c in cs if c.get(f"paper_{key}") is not None]
            if paper:
                ax.plot([p[0] for p in paper], [p[1] for p in paper], marker="s", ls="--", color=line.get_color(),
                        alpha=0.5, label=f"paper {cs[0].get('paper_name', '')}")
        ax.set_xlabel("anticipated tasks")
        ax.set_title(title)
    axes[0].legend(fontsize=7)
    fig.savefig(path, dpi=110)


def _bars(ax, names: list[str], rows: list[dict], keys: tuple[str, ...], labels: tuple[str, ...]) -> None:
    width = 0.8 / max(len(names), 1)
    for i, (name, row) in enumerate(zip(names, rows)):
        xs = [j + i * width for j in range(len(keys))]
        ax.bar(xs, [row.get(k) or 0.0 for k in keys], width, label=name)
    ax.set_xticks([j + width * (len(names) - 1) / 2 for j in range(len(keys))], labels)


def plot_anticipation(summary: dict, path: Path) -> None:
    cells = summary["kinds"]["anticipation"]["cells"]
    names, rows = list(cells), list(cells.values())
    fig, axes = _figure(11, 4.5)
    _bars(axes[0], names, rows, ("miss_ratio", "poc", "krcc", "success"), ("miss", "POC", "KRCC", "success"))
    axes[0].set_ylim(min(0, *(r.get("krcc") or 0 for r in rows)), 1.05)
    axes[0].set_title("per experiment, averaged")
    _bars(axes[1], names, rows, ("incorrect", "repeats"), ("incorrect", "repeats"))
    axes[1].set_title("tasks per experiment")
    axes[1].legend(fontsize=7)
    fig.savefig(path, dpi=110)


def plot_context(summary: dict, path: Path) -> None:
    cells = summary["kinds"]["context"]["cells"]
    fig, axes = _figure(6, 4, cols=1)
    _bars(axes, list(cells), list(cells.values()), ("success", "kept", "added"),
          ("success", "expected kept", "extras added"))
    axes.axhline(0.8, color="black", ls=":", lw=0.8, label="paper GPT-4 success")
    axes.set_ylim(0, 1.05)
    axes.legend(fontsize=7)
    fig.savefig(path, dpi=110)
