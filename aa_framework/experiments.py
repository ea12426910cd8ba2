"""The paper's experiments as trial kinds, and their summaries.

``experiment.kind`` picks what one trial is (:data:`TRIAL_KINDS`); the pipeline sweeps,
pairs, runs and stores them, and :mod:`aa_framework.report` calls :data:`SUMMARISERS`.

``episodes``
    (the pipeline's own trial) today's episode, anticipating, planned and executed: the
    paper's Table III and Fig. 5 when swept over ``anticipator.horizon`` and
    ``planner.config``. Summary: plan length and execution time per cell, and each trial's
    ratio to its own myopic run (the same repetition and cell with horizon 0, or the
    record's own ``myopic`` part with ``compare: [myopic]``), averaged.
``anticipation``
    the paper's Table I and the Markov comparison. One experiment picks ``activities``
    (3) activities at random, gives the first task of each as today's tasks, asks for
    the rest and scores the answer with :func:`aa_framework.metrics.anticipation_scores`.
``context``
    the paper's Table II. The earlier days are a weekly schedule (one routine per
    weekday); today is one of those days with a constraint ("Today is a Monday. I have an
    urgent meeting in the morning."); an experiment succeeds when the anticipated tasks
    keep the day's remaining tasks and add the extra tasks the constraint calls for.

A trial runs ``per_trial`` experiments (default 1), all in one call of the anticipator's
``anticipate_many`` when it has one (the llm plugin does them concurrently). Each
experiment's seed comes from the trial's seed, so every cell of a repetition sees the
same activities, history and prompts.
"""

from __future__ import annotations

import random
from collections import defaultdict
from statistics import mean
from typing import Any, Callable, Iterable

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from .errors import BadInput, RunError
from .metrics import KEYS, anticipation_scores, mean_scores
from .model import Anticipation, AnticipationRequest, TaskLibrary
from .setup import setup_of
from .world import AnticipationFailed

# --------------------------------------------------------------------------- the paper's figures
# (from the paper, Tables I-III and Fig. 5; copied here so that reports need nothing else)

PAPER_TABLE_1 = {
    "without examples": {
        "PaLM": {"miss_ratio": 0.361, "poc": 0.974, "krcc": 0.993},
        "GPT-3.5-turbo": {"miss_ratio": 0.282, "poc": 0.676, "krcc": 0.906},
        "GPT-4": {"miss_ratio": 0.037, "poc": 0.960, "krcc": 0.995},
    },
    "with examples": {
        "PaLM": {"miss_ratio": 0.034, "poc": 0.994, "krcc": 0.996},
        "GPT-3.5-turbo": {"miss_ratio": 0.0698, "poc": 0.806, "krcc": 0.976},
        "GPT-4": {"miss_ratio": 0.0006, "poc": 1.0, "krcc": 1.0},
    },
}
PAPER_MARKOV = {
    "GPT-4": {"miss_ratio": 0.0006, "poc": 1.0, "krcc": 1.0, "incorrect": 0, "repeats": 0},
    "Markovian": {"miss_ratio": 0.413, "poc": 0.364, "krcc": 0.908, "incorrect": 6.28, "repeats": 1.49},
}
PAPER_TABLE_2 = {"GPT-3.5-turbo": 0.65, "GPT-4": 0.8}
PAPER_TABLE_3 = {  # horizon -> (plan length, execution seconds)
    "seq-sat-fd-autotune-1": {"name": "AT-1", 0: (70.3, 2051), 3: (65.2, 1658), 6: (61.8, 1390)},
    "seq-sat-lama-2011": {"name": "LAMA", 0: (65.7, 1835), 3: (62.5, 1613), 6: (61.2, 1599)},
    "seq-sat-fd-autotune-2": {"name": "AT-2", 0: (67.2, 1847), 3: (64.3, 1591), 6: (60.2, 1377)},
}
PAPER_FIG_5 = "AT-1 at 6 anticipated tasks: about 0.69 of the myopic execution time and 0.88 of its plan length"

HORIZON_KEY = "anticipator.horizon"


# --------------------------------------------------------------------------- asking


def ask(setup, requests: list[AnticipationRequest]) -> list[tuple[Anticipation, str | None]]:
    """Each request's answer, with the fallback anticipator's when the configured one
    raises :class:`AnticipationFailed`: ``[(answer, why it fell back or None), ...]``.

    Uses the anticipator's ``anticipate_many(requests)`` when it has one (which returns an
    answer or an ``AnticipationFailed`` per request)."""
    a = setup.anticipator
    if hasattr(a, "anticipate_many") and len(requests) > 1:
        answers: list[Any] = list(a.anticipate_many(requests))
    else:
        answers = []
        for req in requests:
            try:
                answers.append(a.anticipate(req))
            except AnticipationFailed as exc:
                answers.append(exc)
    out = []
    name = setup.config.anticipator.plugin
    for req, ans in zip(requests, answers):
        if isinstance(ans, AnticipationFailed):
            why = f"{name} gave up: {ans}"
            if setup.fallback is None:
                raise RunError(f"{why} (and no fallback anticipator is configured)")
            out.append((setup.fallback.anticipate(req), f"{setup.config.anticipator.fallback} ({why})"))
        elif isinstance(ans, BaseException):
            raise ans
        else:
            out.append((ans, ans.fallback))
    return out


def _options(model: type[BaseModel], trial) -> BaseModel:
    try:
        return model.model_validate(trial.options or {})
    except ValidationError as exc:
        err = exc.errors()[0]
        loc = ".".join(str(p) for p in err["loc"])
        msg = "unknown key" if err["type"] == "extra_forbidden" else err["msg"]
        raise BadInput(f"experiment.options.{loc}: {msg} (kind {trial.kind!r})", trial.source) from None


def _seeds(trial, per_trial: int) -> list[int]:
    return [trial.seed * per_trial + i for i in range(per_trial)]


def _answer_record(ans: Anticipation, fallback: str | None) -> dict[str, Any]:
    return {
        "predicted": list(ans.tasks),
        **({"answered": list(ans.answered)} if ans.answered is not None else {}),
        "confidence": ans.confidence,
        "hallucinated": len(ans.hallucinated),
        "hallucinated_names": list(ans.hallucinated),
        "dropped_repeats": ans.repeats,
        "fallback": fallback,
        "usage": ans.usage,
        "raw": ans.raw,
    }


# --------------------------------------------------------------------------- anticipation (Table I)


class AnticipationOptions(BaseModel):
    model_config = ConfigDict(extra="forbid")
    activities: int = Field(3, ge=1, description="Activities picked per experiment.")
    per_trial: int = Field(1, ge=1, description="Experiments per trial (asked together with anticipate_many).")


def pick_activities(library: TaskLibrary, count: int, seed: int) -> list[str]:
    """``count`` activities picked at random (seeded), in the order of their priority."""
    names = sorted(library.activities)
    if count > len(names):
        raise BadInput(f"experiment.options.activities: {count} wanted, the task library has {len(names)}")
    chosen = random.Random(seed).sample(names, count)
    return sorted(chosen, key=lambda a: (-library.priorities.get(a, 0.0), a))


def anticipation_case(library: TaskLibrary, count: int, seed: int) -> dict[str, Any]:
    """One experiment of Table I: today's tasks are the chosen activities' first tasks,
    the truth their remaining tasks (each activity's in its order, activities by priority)."""
    chosen = pick_activities(library, count, seed)
    observed = [library.activities[a][0] for a in chosen]
    truth = [t for a in chosen for t in library.activities[a][1:]]
    return {"activities": chosen, "observed": observed, "truth": truth}


def anticipation_trial(trial, progress: Callable | None = None) -> dict[str, Any]:
    opts = _options(AnticipationOptions, trial)
    setup = setup_of(trial.config, trial.source)
    cfg, lib = setup.config, setup.library
    cases, requests = [], []
    for i, seed in enumerate(_seeds(trial, opts.per_trial)):
        case = anticipation_case(lib, opts.activities, seed)
        hseed = cfg.history.seed * opts.per_trial + i
        history = setup.domain.history(cfg.history.days, hseed, cfg.history.activities)
        case.update(seed=seed, history=history)
        cases.append(case)
        requests.append(
            AnticipationRequest(
                observed=case["observed"], horizon=len(case["truth"]), tasks=lib, history=history,
                context=cfg.context, seed=seed, future=case["truth"],
            )
        )
    experiments = []
    for case, (ans, fallback) in zip(cases, ask(setup, requests)):
        case.update(_answer_record(ans, fallback))
        # the answer as given (an LLM's repeats, unknown names and tasks already seen kept), as
        # markov's is: what the paper's incorrect and repeats count
        given = ans.answered if ans.answered is not None else ans.tasks
        case["scores"] = anticipation_scores(given, case["truth"], lib.activities)
        experiments.append(case)
    return {"experiments": experiments, "scores": mean_scores(e["scores"] for e in experiments), "status": "ok"}


# --------------------------------------------------------------------------- context (Table II)

WEEKDAYS = ("Monday", "Tuesday", "Wednesday", "Thursday", "Friday", "Saturday", "Sunday")


class ContextOptions(BaseModel):
    model_config = ConfigDict(extra="forbid")
    day: str = Field("Monday", description="The weekday that deviates.")
    context: str = Field(
        "Today is a Monday. I have an urgent meeting in the morning.", description="What the person says today."
    )
    extra: list[str] | None = Field(
        None, description="Task ids the constraint calls for (default: the library's context tasks)."
    )
    observed: int = Field(1, ge=0, description="Tasks of the day already seen.")
    keep: float = Field(1.0, ge=0, le=1, description="Fraction of the day's remaining tasks that must be kept.")
    activities: int | None = Field(None, ge=1, description="Activities per weekday routine (default: routine.activities).")
    per_trial: int = Field(1, ge=1)


def weekly_schedule(setup, seed: int, activities: int | None) -> list[list[str]]:
    """Seven routines, Monday first, seeded by ``seed``."""
    return [setup.domain.routine(activities=activities, seed=seed * 7 + d) for d in range(7)]


def schedule_text(day: str, context: str) -> str:
    days = ", ".join(f"Day {i + 1} is {d}" for i, d in enumerate(WEEKDAYS))
    return f"The earlier days are the weekly schedule: {days}. {context}"


def context_trial(trial, progress: Callable | None = None) -> dict[str, Any]:
    opts = _options(ContextOptions, trial)
    setup = setup_of(trial.config, trial.source)
    cfg, lib = setup.config, setup.library
    day = opts.day.capitalize()
    if day not in WEEKDAYS:
        raise BadInput(f"experiment.options.day: {opts.day!r} is no weekday (Monday..Sunday)", trial.source)
    extra = opts.extra if opts.extra is not None else [t.id for t in lib if t.kind == "context"]
    for tid in extra:
        lib.get(tid)  # unknown ids are a BadInput naming the closest
    if not extra:
        raise BadInput("experiment.options.extra: no extra tasks given and the task library has none of kind 'context'")
    activities = opts.activities or cfg.routine_spec().activities
    cases, requests = [], []
    for seed in _seeds(trial, opts.per_trial):
        week = weekly_schedule(setup, seed, activities)
        today = week[WEEKDAYS.index(day)]
        observed, expected = today[: opts.observed], today[opts.observed:]
        truth = expected + [t for t in extra if t not in expected]
        context = schedule_text(day, opts.context)
        cases.append({"seed": seed, "day": day, "week": week, "observed": observed, "expected": expected,
                      "extra": extra, "truth": truth, "context": context})
        requests.append(AnticipationRequest(observed=observed, horizon=len(truth), tasks=lib, history=week,
                                            context=context, seed=seed, future=truth))
    experiments = []
    for case, (ans, fallback) in zip(cases, ask(setup, requests)):
        case.update(_answer_record(ans, fallback))
        got = set(ans.tasks)
        kept = sum(1 for t in case["expected"] if t in got) / len(case["expected"]) if case["expected"] else 1.0
        added = sum(1 for t in extra if t in got) / len(extra)
        case["kept"], case["added"] = kept, added
        case["positions"] = {t: ans.tasks.index(t) for t in extra if t in got}
        case["success"] = 1.0 if (added == 1.0 and kept >= opts.keep) else 0.0
        case["scores"] = anticipation_scores(ans.tasks, case["truth"], lib.activities)
        experiments.append(case)
    return {
        "experiments": experiments,
        "success": mean(e["success"] for e in experiments),
        "scores": mean_scores(e["scores"] for e in experiments),
        "status": "ok",
    }


TRIAL_KINDS: dict[str, Callable[..., dict[str, Any]]] = {
    "anticipation": anticipation_trial,
    "context": context_trial,
}


# --------------------------------------------------------------------------- summaries


def _mean(values: Iterable[float | None]) -> float | None:
    vals = [v for v in values if v is not None]
    return mean(vals) if vals else None


def _fmt(v: Any, digits: int = 3) -> str:
    if v is None:
        return "–"
    if isinstance(v, float):
        return f"{v:.{digits}f}" if abs(v) < 1000 else f"{v:.0f}"
    return str(v)


def value_name(value: Any) -> str:
    """A sweep value as a short label: a plugin section ``{plugin: llm, examples: true}``
    reads ``llm(examples=true)``."""
    if isinstance(value, dict):
        inner = ",".join(f"{k}={value_name(v)}" for k, v in value.items() if k != "plugin")
        if "plugin" in value:
            return f"{value['plugin']}({inner})" if inner else str(value["plugin"])
        return "{" + inner + "}"
    if isinstance(value, bool):
        return "true" if value else "false"
    return str(value)


def cell_name(cell: dict[str, Any], without: Iterable[str] = ()) -> str:
    skip = set(without)
    return ", ".join(f"{k}={value_name(v)}" for k, v in cell.items() if k not in skip) or "(all)"


def _by_cell(records: list[dict]) -> dict[str, list[dict]]:
    cells: dict[str, list[dict]] = defaultdict(list)
    for r in records:
        cells[cell_name(r.get("cell", {}))].append(r)
    return cells


def _usage_totals(experiments: list[dict]) -> dict[str, float]:
    tot: dict[str, float] = defaultdict(float)
    for e in experiments:
        for k, v in (e.get("usage") or {}).items():
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                tot[k] += v
    return {k: round(v, 4) for k, v in tot.items()}


def summarise_anticipation(records: list[dict]) -> tuple[dict, str]:
    rows: dict[str, dict] = {}
    for name, recs in _by_cell(records).items():
        exps = [e for r in recs for e in r.get("experiments", [])]
        row: dict[str, Any] = {"trials": len(recs), "experiments": len(exps)}
        row.update(mean_scores(e["scores"] for e in exps))
        row["fallbacks"] = sum(1 for e in exps if e.get("fallback"))
        row["hallucinated"] = _mean(e.get("hallucinated", 0) for e in exps)
        row["usage"] = _usage_totals(exps)
        rows[name] = row
    head = "| cell | experiments | miss | POC | KRCC | incorrect | repeats | success | fallbacks |"
    lines = [head, "|---|---|---|---|---|---|---|---|---|"]
    for name, row in rows.items():
        lines.append(
            f"| {name} | {row['experiments']} | "
            + " | ".join(_fmt(row[k]) for k in KEYS)
            + f" | {row['fallbacks']} |"
        )
    lines += ["", "The paper (Table I, 500 experiments; 'with examples' is its 'with context'):", "",
              "| model | examples | miss | POC | KRCC |", "|---|---|---|---|---|"]
    for setting, models in PAPER_TABLE_1.items():
        for model, m in models.items():
            lines.append(f"| {model} | {setting} | {m['miss_ratio']} | {m['poc']} | {m['krcc']} |")
    lines += ["", "The paper (Markov comparison):", "", "| model | miss | POC | KRCC | incorrect | repeats |",
              "|---|---|---|---|---|---|"]
    for model, m in PAPER_MARKOV.items():
        lines.append(f"| {model} | {m['miss_ratio']} | {m['poc']} | {m['krcc']} | {m['incorrect']} | {m['repeats']} |")
    return {"cells": rows, "paper": {"table_1": PAPER_TABLE_1, "markov": PAPER_MARKOV}}, "\n".join(lines) + "\n"


def summarise_context(records: list[dict]) -> tuple[dict, str]:
    rows: dict[str, dict] = {}
    for name, recs in _by_cell(records).items():
        exps = [e for r in recs for e in r.get("experiments", [])]
        rows[name] = {
            "experiments": len(exps),
            "success": _mean(e["success"] for e in exps),
            "kept": _mean(e["kept"] for e in exps),
            "added": _mean(e["added"] for e in exps),
            "fallbacks": sum(1 for e in exps if e.get("fallback")),
            **{k: v for k, v in mean_scores(e["scores"] for e in exps).items() if k in ("incorrect", "repeats")},
        }
    lines = ["| cell | experiments | success | expected kept | extras added | incorrect | fallbacks |",
             "|---|---|---|---|---|---|---|"]
    for name, row in rows.items():
        lines.append(f"| {name} | {row['experiments']} | {_fmt(row['success'])} | {_fmt(row['kept'])} | "
                     f"{_fmt(row['added'])} | {_fmt(row['incorrect'])} | {row['fallbacks']} |")
    lines += ["", "The paper (Table II, success ratio over 20 experiments): "
              + ", ".join(f"{m} {v}" for m, v in PAPER_TABLE_2.items())]
    return {"cells": rows, "paper": PAPER_TABLE_2}, "\n".join(lines) + "\n"


def _horizon(r: dict) -> int | None:
    h = r.get("cell", {}).get(HORIZON_KEY)
    if h is None:
        ep = r.get("anticipating") or r.get("myopic") or {}
        h = ep.get("horizon")
    return h


def _ratio(a: dict, m: dict, key: str) -> float | None:
    if a.get(key) is None or not m.get(key):
        return None
    return a[key] / m[key]


def not_comparable(a: dict, m: dict) -> str | None:
    """Why the times of an anticipating and a myopic episode of a day do not compare, or None.
    They compare when both did every task and were given the same tasks, with the same ones
    cut short by an interruption. An interruption ``after_step`` comes at each agent's own
    step, so the two may not be (``after_task`` is the same point of the day for both)."""
    for name, e in (("anticipating", a), ("myopic", m)):
        if e.get("status") != "ok":
            return f"the {name} episode did not do every task (status {e.get('status')})"

    def tasks(e: dict) -> list[tuple[Any, bool]]:
        return [(t.get("task"), t.get("status") == "interrupted") for t in e.get("tasks") or []]
    if tasks(a) != tasks(m):
        return ("the two agents were not given the same tasks (an interruption after_step comes at each "
                "agent's own step; after_task is the same point of the day)")
    return None


def paired_ratios(records: list[dict]) -> list[dict]:
    """Each anticipating trial's execution time and plan length as fractions of its own
    myopic run: the record's ``myopic`` part, else the horizon-0 trial of the same
    repetition and the same cell otherwise. ``[{group, horizon, repetition, execution_time, plan_length}]``."""
    myopic: dict[tuple, dict] = {}
    for r in records:
        if _horizon(r) == 0 and r.get("myopic"):
            myopic[(cell_name(r.get("cell", {}), [HORIZON_KEY]), r.get("repetition"))] = r["myopic"]
    out = []
    for r in records:
        h = _horizon(r)
        a = r.get("anticipating")
        if not h or not a:
            continue
        group = cell_name(r.get("cell", {}), [HORIZON_KEY])
        m = r.get("myopic") or myopic.get((group, r.get("repetition")))
        if not m or not_comparable(a, m):
            continue  # a pair is compared only when both runs did every task, and the same ones
        out.append({"group": group, "horizon": h, "repetition": r.get("repetition"),
                    "execution_time": _ratio(a, m, "execution_time"), "plan_length": _ratio(a, m, "plan_length")})
    return out


def _paper_row(group: str) -> dict | None:
    for config, row in PAPER_TABLE_3.items():
        if config in group:
            return row
    return None


def summarise_episodes(records: list[dict]) -> tuple[dict, str]:
    """Plan length and execution time per (group, horizon), with the paired ratios to myopic."""
    cells: dict[tuple[str, Any], list[dict]] = defaultdict(list)
    for r in records:
        cells[(cell_name(r.get("cell", {}), [HORIZON_KEY]), _horizon(r))].append(r)
    ratios = paired_ratios(records)
    rows: list[dict] = []
    for (group, h), recs in sorted(cells.items(), key=lambda kv: (kv[0][0], kv[0][1] if kv[0][1] is not None else -1)):
        every = [e for e in (r.get("anticipating") or r.get("myopic") for r in recs) if e]
        eps = [e for e in every if e.get("status") == "ok"]  # means over the episodes that did every task
        mine = [x for x in ratios if x["group"] == group and x["horizon"] == h]
        row = {
            "group": group, "horizon": h, "trials": len(recs),
            "ok": len(eps),
            "failed": sum(1 for e in every if e.get("status") == "failed"),  # some tasks not done
            "plan_length": _mean(e.get("plan_length") for e in eps),
            "execution_time": _mean(e.get("execution_time") for e in eps),
            "planning_time": _mean(e.get("planning_time") for e in eps),
            "tasks_done": _mean(e.get("tasks_done") for e in eps),
            "ratio_execution_time": _mean(x["execution_time"] for x in mine),
            "ratio_plan_length": _mean(x["plan_length"] for x in mine),
            "paired": len(mine),
        }
        paper = _paper_row(group)
        if paper and h in paper:
            row["paper_plan_length"], row["paper_execution_time"] = paper[h]
            row["paper_name"] = paper["name"]
        rows.append(row)
    lines = ["| cell | anticipated | trials (ok) | plan length | execution time (s) | planning time (s) "
             "| ratio exe. time | ratio plan length | pairs | paper plan length | paper exe. time |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        h = row["horizon"]
        lines.append(
            f"| {row['group']} | {'0 (myopic)' if h == 0 else _fmt(h)} | {row['trials']} ({row['ok']}) | "
            f"{_fmt(row['plan_length'], 1)} | {_fmt(row['execution_time'], 0)} | {_fmt(row['planning_time'], 2)} | "
            f"{_fmt(row['ratio_execution_time'])} | {_fmt(row['ratio_plan_length'])} | {row['paired'] if h else ''} | "
            f"{_fmt(row.get('paper_plan_length'))} | {_fmt(row.get('paper_execution_time'))} |"
        )
    failed = sum(row["failed"] for row in rows)
    lines += ["", *([f"{failed} episode(s) did some of their tasks and not others (status failed)."] if failed else []),
              "Means over the episodes that did every task (ok). "
              "Ratios: each trial against its own myopic run (paired by repetition; pairs where either run "
              "failed a task are left out), then averaged. "
              f"The paper's Fig. 5: {PAPER_FIG_5}."]
    return {"cells": rows, "ratios": ratios, "paper": {str(k): v for k, v in PAPER_TABLE_3.items()}}, "\n".join(lines) + "\n"


SUMMARISERS: dict[str, Callable[[list[dict]], tuple[dict, str]]] = {
    "episodes": summarise_episodes,
    "anticipation": summarise_anticipation,
    "context": summarise_context,
}
