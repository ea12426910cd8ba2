"""Summaries of a results folder: ``summary.json``, ``summary.md``, the results table and
PNG plots.

``summarise(records, cfg, info)`` is called at the end of every ``aa run``; each
experiment kind contributes its own tables (:data:`aa_framework.experiments.SUMMARISERS`),
and :func:`table_rows` the results table that ``aa run`` prints (``summary.json``'s
``table``). The header names the config, overrides, plugins, start, machine, seeds and
versions, from the folder's ``run.json`` (:mod:`aa_framework.runfolder`).
``rebuild(folder)`` (``aa report DIR``) reads ``results.jsonl`` again and rewrites the
summaries and the plots:

- ``ratio_to_myopic.png``: the paper's Fig. 5, execution time and plan length of each
  trial as a fraction of its own myopic run, against the number of anticipated tasks:
  each pair as a dot, mean ± standard deviation and n per horizon, one colour per cell;
- ``execution_time.png``: mean execution time and plan length per horizon (± standard
  deviation, n), with the paper's Table III beside;
- ``anticipation.png``: the anticipation measures per cell (kind ``anticipation``);
- ``context.png``: success, kept and added per cell (kind ``context``);
- ``timeline.png``: the first trial's episodes over time (:mod:`aa_framework.timeline`).
"""

from __future__ import annotations

import json
from collections import defaultdict
from pathlib import Path
from statistics import mean, stdev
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


# --------------------------------------------------------------------------- the results table


def _stats(values: list[float]) -> tuple[float | None, float | None]:
    """(mean, sample standard deviation or None for fewer than two values)."""
    vals = [v for v in values if v is not None]
    if not vals:
        return None, None
    return mean(vals), (stdev(vals) if len(vals) > 1 else None)


def episode_rows(records: list[dict]) -> list[dict]:
    """The results table of ``episodes`` trials: one row per cell and agent. Means (and
    standard deviations with repetitions) over the episodes that did every task; the
    anticipating agent's execution time as a fraction of its own paired myopic run."""
    from .experiments import HORIZON_KEY, _horizon, cell_name, paired_ratios

    groups: dict[tuple[str, Any, str], list[dict]] = defaultdict(list)
    myopic_seen: set[tuple[str, Any]] = set()
    for r in records:
        group = cell_name(r.get("cell", {}), [HORIZON_KEY])
        for mode in ("anticipating", "myopic"):
            if not r.get(mode):
                continue
            if mode == "myopic":
                # a horizon-0 cell and each cell's own comparison are the same day, seeds and
                # plugins: one myopic row per cell, each repetition once
                if (group, r.get("repetition")) in myopic_seen:
                    continue
                myopic_seen.add((group, r.get("repetition")))
            groups[(group, _horizon(r) if mode == "anticipating" else 0, mode)].append(r[mode])
    pairs: dict[tuple[str, Any], list[dict]] = defaultdict(list)
    for x in paired_ratios(records):
        pairs[(x["group"], x["horizon"])].append(x)
    rows = []
    order = sorted(groups, key=lambda k: (k[0], k[1] if k[1] is not None else -1, k[2] != "anticipating"))
    for group, horizon, mode in order:
        eps = groups[(group, horizon, mode)]
        ok = [e for e in eps if e.get("status") == "ok"]
        ex, ex_sd = _stats([e.get("execution_time") for e in ok])
        pl, pl_sd = _stats([e.get("plan_length") for e in ok])
        row: dict[str, Any] = {
            "kind": "episodes", "cell": group, "agent": mode,
            "horizon": horizon if mode == "anticipating" else 0,
            "trials": len(eps), "ok": len(ok),
            "execution_time": ex, "execution_time_sd": ex_sd, "plan_length": pl, "plan_length_sd": pl_sd,
        }
        if mode == "anticipating":
            mine = pairs.get((group, horizon), [])
            row["ratio_to_myopic"], row["ratio_to_myopic_sd"] = _stats([x["execution_time"] for x in mine])
            row["ratio_plan_length"], _ = _stats([x["plan_length"] for x in mine])
            row["pairs"] = len(mine)
            antic = [c for e in eps for a in e.get("anticipations") or [] for c in a.get("correct", [])]
            row["anticipations_right"], row["anticipations"] = sum(bool(c) for c in antic), len(antic)
        rows.append(row)
    return rows


def table_rows(records: list[dict], summary: dict) -> list[dict]:
    """The rows of the end-of-run table (also ``summary.json``'s ``table``): episodes per
    cell and agent; anticipation and context experiments per cell."""
    rows = episode_rows([r for r in records if r.get("kind", "episodes") == "episodes"])
    kinds = summary.get("kinds", {})
    for name, c in (kinds.get("anticipation", {}).get("cells") or {}).items():
        rows.append({"kind": "anticipation", "cell": name, "experiments": c.get("experiments"),
                     **{k: c.get(k) for k in ("miss_ratio", "poc", "krcc", "success", "incorrect")},
                     "fallbacks": c.get("fallbacks")})
    for name, c in (kinds.get("context", {}).get("cells") or {}).items():
        rows.append({"kind": "context", "cell": name, "experiments": c.get("experiments"),
                     **{k: c.get(k) for k in ("success", "kept", "added", "incorrect")}, "fallbacks": c.get("fallbacks")})
    return rows


def _num(value: Any, digits: int = 0, sd: Any = None) -> str:
    if value is None:
        return "–"
    if sd is not None:
        return f"{float(value):.{digits}f} ± {sd:.{digits}f}"
    return f"{value:.{digits}f}" if isinstance(value, float) else str(value)


def _agent(row: dict) -> str:
    return f"anticipating, k={row['horizon']}" if row["agent"] == "anticipating" else "myopic"


# per kind: (title, [(header, cell text of a row)])
COLUMNS: dict[str, tuple[str, list[tuple[str, Callable[[dict], str]]]]] = {
    "episodes": ("episodes", [
        ("cell", lambda r: r["cell"]),
        ("agent", _agent),
        ("trials (ok)", lambda r: f"{r['trials']} ({r['ok']})"),
        ("execution time (s)", lambda r: _num(r["execution_time"], 0, r.get("execution_time_sd"))),
        ("plan length", lambda r: _num(r["plan_length"], 1 if r["ok"] > 1 else 0, r.get("plan_length_sd"))),
        ("ratio to myopic", lambda r: _num(r.get("ratio_to_myopic"), 3, r.get("ratio_to_myopic_sd"))
         if r["agent"] == "anticipating" else "–"),
        ("anticipations right", lambda r: f"{r['anticipations_right']}/{r['anticipations']}"
         if r.get("anticipations") else "–"),
    ]),
    "anticipation": ("anticipation", [
        ("cell", lambda r: r["cell"]), ("experiments", lambda r: _num(r["experiments"])),
        *[(h, (lambda k: lambda r: _num(r.get(k), 3))(k)) for h, k in
          (("miss", "miss_ratio"), ("POC", "poc"), ("KRCC", "krcc"), ("success", "success"))],
        ("fallbacks", lambda r: _num(r.get("fallbacks"))),
    ]),
    "context": ("context", [
        ("cell", lambda r: r["cell"]), ("experiments", lambda r: _num(r["experiments"])),
        *[(h, (lambda k: lambda r: _num(r.get(k), 3))(k)) for h, k in
          (("success", "success"), ("expected kept", "kept"), ("extras added", "added"))],
        ("fallbacks", lambda r: _num(r.get("fallbacks"))),
    ]),
}


def tables(rows: list[dict]) -> list[tuple[str, list[str], list[list[str]]]]:
    """``rows`` as text tables, one per kind: ``[(title, headers, [[cell, ...], ...])]``.
    The cell column is left out when there is only the one cell ``(all)``."""
    out = []
    for kind, (title, columns) in COLUMNS.items():
        mine = [r for r in rows if r.get("kind") == kind]
        if not mine:
            continue
        cols = [c for c in columns if not (c[0] == "cell" and {r["cell"] for r in mine} == {"(all)"})]
        out.append((title, [h for h, _ in cols], [[fn(r) for _, fn in cols] for r in mine]))
    return out


def text_table(headers: list[str], cells: list[list[str]]) -> str:
    """A plain-text table: columns padded to their widest cell, numbers to the right."""
    widths = [max(len(x) for x in [h, *(row[i] for row in cells)]) for i, h in enumerate(headers)]

    def numeric(i: int) -> bool:
        return i > 0 and all(c[:1].isdigit() or c[:1] in "–-" for c in (row[i] for row in cells))

    def line(values: list[str]) -> str:
        return "  ".join(v.rjust(w) if numeric(i) else v.ljust(w) for i, (v, w) in enumerate(zip(values, widths))).rstrip()

    return "\n".join([line(headers), line(["-" * w for w in widths]), *(line(r) for r in cells)])


# --------------------------------------------------------------------------- summary.json, summary.md


def subject(config: dict | None) -> str:
    """``anticipator llm (local/smollm2), planner fast-downward (wastar-restarts)``, from a
    resolved config (as data): what the plots' titles name."""
    if not isinstance(config, dict):
        return ""
    swept = set((config.get("experiment") or {}).get("sweep") or {})
    parts = []
    for key, option in (("anticipator", "model"), ("planner", "config")):
        section = config.get(key) or {}
        if key in swept:
            parts.append(f"{key} swept")
            continue
        name = section.get("plugin", "?") if isinstance(section, dict) else str(section)
        detail = "swept" if f"{key}.{option}" in swept else (section.get(option) if isinstance(section, dict) else None)
        parts.append(f"{key} {name}" + (f" ({detail})" if detail else ""))
    return ", ".join(parts)


def run_info(info: dict, records: list[dict], cfg: Any = None) -> dict[str, Any]:
    """What summary.json and summary.md say about how the results were made: config,
    overrides, seeds, the runs into the folder (start, machine), versions."""
    runs = info.get("runs") or []
    resolved = info.get("resolved") if isinstance(info.get("resolved"), dict) else None
    out: dict[str, Any] = {
        "config": info.get("config") or (cfg.source if cfg is not None else None),
        "overrides": info.get("overrides", cfg.overrides if cfg is not None else []),
        "started": runs[0]["started"] if runs else None,
        "runs": [{k: r.get(k) for k in ("started", "finished", "overrides", "trials_finished", "trials_failed",
                                        "interrupted", "workers")} for r in runs],
        "machine": runs[-1].get("machine") if runs else None,
        "versions": runs[-1].get("versions") if runs else None,
        "subject": subject(resolved),
    }
    seeds = sorted({r["seed"] for r in records if isinstance(r.get("seed"), int)})
    base = resolved or (cfg.model_dump(mode="json") if cfg is not None else {})
    routine = base.get("routine") if isinstance(base.get("routine"), dict) else {}
    out["seeds"] = {"seed": base.get("seed"), "routine.seed": routine.get("seed"),
                    "history.seed": (base.get("history") or {}).get("seed"), "trials": seeds}
    return out


def _header(run: dict, trials: int) -> list[str]:
    lines = []
    if run.get("config"):
        lines.append(f"Config: `{run['config']}`" + (f" (resolved: [config.yaml](config.yaml))" if run.get("subject") else ""))
    lines.append("Overrides: " + (" ".join(f"`--set {o}`" for o in run["overrides"]) if run.get("overrides") else "none"))
    if run.get("subject"):
        lines.append(f"Plugins: {run['subject']}")
    if run.get("started"):
        m = run.get("machine") or {}
        more = f"; {len(run['runs'])} runs into this folder (below)" if len(run.get("runs", [])) > 1 else ""
        lines.append(f"Started: {run['started']} on {m.get('host', '?')} ({m.get('system', '?')}, "
                     f"Python {m.get('python', '?')}, {m.get('cpus', '?')} CPUs, {m.get('memory_gib', '?')} GiB){more}")
    sd = run.get("seeds") or {}
    if sd.get("seed") is not None:
        trial_seeds = sd.get("trials") or []
        shown = ", ".join(map(str, trial_seeds[:10])) + (", ..." if len(trial_seeds) > 10 else "")
        given = ", ".join(f"{k} {v}" for k, v in sd.items() if k != "trials" and v is not None)
        lines.append(f"Seeds: {given} (repetition r adds r to each); the trials': {shown or 'none'}")
    lines.append(f"Trials: {trials}")
    return [line + "  " for line in lines[:-1]] + lines[-1:]


def _versions_md(versions: dict | None) -> list[str]:
    if not versions:
        return []
    lines = ["## versions", "", "| what | version |", "|---|---|"]
    commit = versions.get("git_commit")
    lines.append(f"| aa-framework | {versions.get('aa-framework')}{f' (git {commit[:12]})' if commit else ''} |")
    lines.append(f"| Python | {versions.get('python')} |")
    for role, dist in (versions.get("plugins") or {}).items():
        lines.append(f"| {role} | {dist} |")
    for name, version in (versions.get("engines") or {}).items():
        lines.append(f"| {name} | {version} |")
    for m in versions.get("models") or []:
        detail = ", ".join(f"{k} {v}" for k, v in m.items() if k != "model")
        lines.append(f"| model {m.get('model')} | {detail or '(served remotely; no file here)'} |")
    return lines + [""]


def _runs_md(runs: list[dict]) -> list[str]:
    if len(runs) < 2:
        return []
    lines = ["## runs into this folder", "", "| started | finished | overrides | trials run (failed) |", "|---|---|---|---|"]
    for r in runs:
        over = " ".join(f"`--set {o}`" for o in r.get("overrides") or []) or "none"
        lines.append(f"| {r.get('started')} | {r.get('finished') or '(interrupted or running)'} | {over} | "
                     f"{r.get('trials_finished', '–')} ({r.get('trials_failed', '–')}) |")
    return lines + [""]


def _robust(fn: Callable[[list[dict]], Any], recs: list[dict], what: str, warnings: list[str] | None) -> Any:
    """``fn(recs)``; when a record breaks it (a hand-edited or foreign line), that record
    is left out with a warning instead of the whole report failing."""
    try:
        return fn(recs)
    except Exception:  # noqa: BLE001 - find the records at fault
        pass
    good = []
    for r in recs:
        try:
            fn([r])
            good.append(r)
        except Exception as exc:  # noqa: BLE001
            if warnings is not None:
                warnings.append(f"record {r.get('key')!r} left out of the {what}: {type(exc).__name__}: {exc}")
    return fn(good)


def summarise(records: list[dict], cfg: Any = None, info: dict | None = None,
              warnings: list[str] | None = None) -> tuple[dict, str]:
    """``(summary, markdown)`` for all records, grouped by experiment kind. ``info`` is the
    folder's own record (:func:`aa_framework.runfolder.load`): config, runs, versions.
    Records a summary cannot read are left out, each with a line in ``warnings``."""
    records = latest(records)
    by_kind: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        by_kind[r.get("kind", "episodes")].append(r)
    run = run_info(info or {}, records, cfg)
    summary: dict[str, Any] = {"trials": len(records), "run": run, "kinds": {}}
    if cfg is not None:
        summary["config_hash"] = cfg.digest()
    parts = ["# aa-framework results", "", *_header(run, len(records)), ""]
    summarisers = _summarisers()
    for kind, recs in by_kind.items():
        fn = summarisers.get(kind)
        if fn is None:
            continue
        data, md = _robust(fn, recs, f"{kind} summary", warnings)
        summary["kinds"][kind] = data
        parts += [f"## {kind}", "", md]
        if kind == "episodes" and len(recs) <= DETAILED:
            parts += ["### each episode", "", _robust(episode_table, recs, "table of episodes", warnings)]
    summary["table"] = _robust(lambda rs: table_rows(rs, summary), records, "results table", warnings)
    summary = json.loads(json.dumps(summary, default=str))
    images = [name for name, _ in plots_for(summary)]
    if _first_episode(records) is not None:
        images.append(TIMELINE)
    if images:
        parts += ["## plots", ""] + [f"![{name}]({name})" for name in images] + [""]
    parts += _versions_md(run.get("versions")) + _runs_md(run.get("runs") or [])
    return summary, "\n".join(parts)


TIMELINE = "timeline.png"


def _first_episode(records: list[dict]) -> dict | None:
    return next((r for r in records if r.get("kind", "episodes") == "episodes"
                 and (r.get("anticipating") or r.get("myopic"))), None)


def draw_timeline(record: dict, info: dict, path: str | Path) -> Path:
    """The timeline picture (:mod:`aa_framework.timeline`) of one trial's episodes; rooms
    come from replaying the trace on the trial's domain and scene when the folder keeps
    its config."""
    from . import timeline
    from .runfolder import cell_config

    cfg = cell_config(info, record)
    domain = scene = None
    if cfg is not None:
        try:
            from .setup import build_domain

            domain = build_domain(cfg)
            scene = domain.scene(cfg.scene)
        except Exception:  # noqa: BLE001 - a domain that no longer builds: colour by task
            domain = None
    rows = []
    for mode in ("anticipating", "myopic"):
        e = record.get(mode)
        if not e:
            continue
        label = f"anticipating, k={e.get('horizon')}" if mode == "anticipating" else "myopic"
        rows.append((label, e, timeline.places(domain.pddl(), scene, e.get("trace", [])) if domain else None))
    title = ", ".join(f"{k}={v}" for k, v in (record.get("cell") or {}).items()) or None
    return timeline.draw(rows, path, title)


def rebuild(folder: str | Path, cfg: Any = None, warnings: list[str] | None = None) -> list[Path]:
    """Rewrite ``summary.json``, ``summary.md`` and the plots of a results folder from its
    ``results.jsonl`` (and its ``config.yaml`` and ``run.json``); returns the files written.
    What could not be read (bad lines, records a summary cannot use) is skipped, a line
    each in ``warnings``."""
    from .runfolder import load

    store = ResultStore(folder)
    info = load(store.folder)
    records = store.records()
    notes: list[str] = []
    summary, markdown = summarise(records, cfg, info, notes)
    store.write_summary(summary, markdown)
    written = [store.folder / "summary.json", store.folder / "summary.md"]
    for name, draw in plots_for(summary):
        path = store.output(name)
        draw(summary, path)
        written.append(path)
    first = _first_episode(latest(records))
    if first is not None:
        try:
            written.append(draw_timeline(first, info, store.output(TIMELINE)))
        except Exception as exc:  # noqa: BLE001 - a record the timeline cannot draw
            notes.append(f"record {first.get('key')!r} has no timeline: {type(exc).__name__}: {exc}")
    if warnings is not None:
        warnings += [w for w in dict.fromkeys(store.warnings + notes) if w not in warnings]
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


def _title(fig, summary: dict, what: str) -> None:
    about = (summary.get("run") or {}).get("subject")
    fig.suptitle(f"{about}\n{what}" if about else what, fontsize=10)


def _horizon_axis(ax, horizons: list[int]) -> None:
    """Integer ticks at the horizons measured, nothing in between."""
    ax.set_xticks(sorted(set(horizons)))
    ax.set_xlim(min(horizons) - 0.5, max(horizons) + 0.5)
    ax.set_xlabel("anticipated tasks (horizon)")


def _label(group: str) -> str:
    return "this config" if group == "(all)" else group


def plot_ratios(summary: dict, path: Path) -> None:
    """Each anticipating trial's execution time and plan length over its own paired myopic
    run, per horizon: every pair as a dot, their mean ± standard deviation, and n."""
    pairs = summary["kinds"]["episodes"]["ratios"]
    groups = sorted({x["group"] for x in pairs})
    horizons = sorted({x["horizon"] for x in pairs})
    fig, axes = _figure()
    colours = [f"C{i}" for i in range(len(groups))]
    for ax, key, what in zip(axes, ("execution_time", "plan_length"), ("execution time", "plan length")):
        for i, (group, colour) in enumerate(zip(groups, colours)):
            dx = (i - (len(groups) - 1) / 2) * 0.1  # side by side, not on top of each other
            points = []
            for h in horizons:
                vals = [x[key] for x in pairs if x["group"] == group and x["horizon"] == h and x[key] is not None]
                if not vals:
                    continue
                ax.scatter([h + dx] * len(vals), vals, s=10, alpha=0.35, color=colour, linewidths=0)
                m, sd = _stats(vals)
                points.append((h + dx, m, sd or 0.0, len(vals)))
            if not points:
                continue
            xs, ms, sds, ns = zip(*points)
            ax.errorbar(xs, ms, yerr=sds, marker="o", capsize=3, color=colour, label=_label(group),
                        ls="-" if len(points) > 1 else "")
            for x, m, n in zip(xs, ms, ns):
                ax.annotate(f"n={n}", (x, m), textcoords="offset points", xytext=(5, 4), fontsize=7, color=colour)
        ax.axhline(1.0, color="grey", lw=0.8, ls=":", label="myopic (= 1)")
        ax.margins(y=0.15)
        if 6 in horizons:
            paper = {"execution_time": 0.69, "plan_length": 0.88}[key]
            ax.plot([6], [paper], marker="*", ms=11, ls="", color="black", label="the paper, AT-1 at 6")
        _horizon_axis(ax, horizons)
        ax.set_ylabel(f"{what} / paired myopic run")
        ax.set_title(f"{what}, ratio to the paired myopic run", fontsize=9)
    axes[0].legend(fontsize=7)
    repeated = len({(x["group"], x["horizon"], x["repetition"]) for x in pairs}) > len({(x["group"], x["horizon"]) for x in pairs})
    _title(fig, summary, "mean ± standard deviation over paired repetitions; dots: each pair" if repeated
           else "one pair per point (no repetitions, so no spread)")
    fig.savefig(path, dpi=110)


def _points(rows: list[dict]) -> dict[str, list[dict]]:
    """Per cell, one table row per horizon: the anticipating rows, and one myopic row at 0
    (a horizon-0 cell and every cell's own myopic comparison are the same episodes)."""
    out: dict[str, dict[int, dict]] = defaultdict(dict)
    for r in rows:
        if r.get("kind") != "episodes" or r.get("execution_time") is None:
            continue
        h = r["horizon"]
        if h not in out[r["cell"]] or r["ok"] > out[r["cell"]][h]["ok"]:
            out[r["cell"]][h] = r
    return {g: [by_h[h] for h in sorted(by_h)] for g, by_h in out.items()}


def plot_execution(summary: dict, path: Path) -> None:
    """Mean execution time and plan length per horizon (± standard deviation, with n), and
    the paper's Table III beside."""
    ep = summary["kinds"]["episodes"]
    points = _points(summary.get("table") or [])
    paper = {(c["group"], c["horizon"]): c for c in ep["cells"] if c.get("paper_name")}
    horizons = [r["horizon"] for rs in points.values() for r in rs] or [0]
    fig, axes = _figure()
    for ax, key, what in zip(axes, ("execution_time", "plan_length"), ("execution time (s)", "plan length (steps)")):
        for i, (group, rs) in enumerate(sorted(points.items())):
            colour = f"C{i}"
            xs = [r["horizon"] for r in rs]
            ax.errorbar(xs, [r[key] for r in rs], yerr=[r.get(f"{key}_sd") or 0.0 for r in rs], marker="o",
                        capsize=3, color=colour, label=_label(group), ls="-" if len(rs) > 1 else "")
            for r in rs:
                ax.annotate(f"n={r['ok']}", (r["horizon"], r[key]), textcoords="offset points", xytext=(5, 4),
                            fontsize=7, color=colour)
            ref = [(h, paper[(group, h)].get(f"paper_{key}")) for h in xs if (group, h) in paper]
            if ref:
                ax.plot([x for x, _ in ref], [y for _, y in ref], marker="s", ls="--", color=colour, alpha=0.5,
                        label=f"the paper, {paper[(group, ref[0][0])]['paper_name']}")
        _horizon_axis(ax, horizons)
        ax.margins(y=0.15)
        ax.set_ylabel(what)
        ax.set_title(what.split(" (")[0] + " per horizon (0: myopic)", fontsize=9)
    axes[0].legend(fontsize=7)
    _title(fig, summary, "mean ± standard deviation over the episodes that did every task")
    fig.savefig(path, dpi=110)


def _bars(ax, names: list[str], rows: list[dict], keys: tuple[str, ...], labels: tuple[str, ...]) -> None:
    width = 0.8 / max(len(names), 1)
    for i, (name, row) in enumerate(zip(names, rows)):
        xs = [j + i * width for j in range(len(keys))]
        ax.bar(xs, [row.get(k) or 0.0 for k in keys], width, label=name)
    ax.set_xticks([j + width * (len(names) - 1) / 2 for j in range(len(keys))], labels)


def plot_anticipation(summary: dict, path: Path) -> None:
    cells = summary["kinds"]["anticipation"]["cells"]
    names, rows = [f"{n} (n={c['experiments']})" for n, c in cells.items()], list(cells.values())
    fig, axes = _figure(11, 4.5)
    _bars(axes[0], names, rows, ("miss_ratio", "poc", "krcc", "success"), ("miss", "POC", "KRCC", "success"))
    axes[0].set_ylim(min(0, *(r.get("krcc") or 0 for r in rows)), 1.05)
    axes[0].set_ylabel("mean over the experiments")
    axes[0].set_title("anticipation measures", fontsize=9)
    _bars(axes[1], names, rows, ("incorrect", "repeats"), ("incorrect", "repeats"))
    axes[1].set_ylabel("tasks per experiment (mean)")
    axes[1].set_title("tasks not in the truth, tasks repeated", fontsize=9)
    axes[1].legend(fontsize=7)
    _title(fig, summary, "per cell; n: experiments")
    fig.savefig(path, dpi=110)


def plot_context(summary: dict, path: Path) -> None:
    cells = summary["kinds"]["context"]["cells"]
    fig, axes = _figure(6, 4, cols=1)
    _bars(axes, [f"{n} (n={c['experiments']})" for n, c in cells.items()], list(cells.values()),
          ("success", "kept", "added"), ("success", "expected kept", "extras added"))
    axes.axhline(0.8, color="black", ls=":", lw=0.8, label="paper GPT-4 success")
    axes.set_ylim(0, 1.05)
    axes.set_ylabel("mean over the experiments")
    axes.legend(fontsize=7)
    _title(fig, summary, "context experiments per cell; n: experiments")
    fig.savefig(path, dpi=110)
