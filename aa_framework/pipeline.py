"""``aa run``: a config becomes trials, trials become records, records become a summary.

A plain config is one trial: today's episode, anticipating, and (with ``compare:
[myopic]``) the same episode again without anticipation. An ``experiment:`` section
sweeps config keys over paired repetitions: for a given repetition every cell sees
the same scene, routine, history and seeds, so cells can be compared trial by trial.

Before anything runs, every cell of the sweep is built (its plugins, their options, the
domain, its routine and history): bad input in any cell stops the run with exit status
2 before the first trial. Trials run through a runner plugin (``local`` processes by
default, ``ray`` for a cluster), with the results folder locked against a second run.
Each finished trial is appended to ``results.jsonl`` at once, so a killed run loses
nothing and a rerun in the same folder picks up where it stopped.

A trial *fails* (``errors.jsonl``, retried by the next run, exit status 1) when it raised,
or when one of its episodes stopped on an error or did none of its tasks. An episode that
did some of its tasks is a result (``status: failed``), summarised with the others.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterator

from . import __version__, experiments
from .config import MAX_WORKERS, Config, ExperimentSection, set_key, validate_config
from .errors import AAError, BadInput, terminate_as_interrupt
from .results import ResultStore, git_commit
from .setup import Setup, setup_of
from .yamlio import where


@dataclass
class Trial:
    """One unit of work: a fully resolved config (as data) and where it sits in the sweep."""

    key: str
    kind: str
    config: dict[str, Any]
    source: str | None
    cell: dict[str, Any] = field(default_factory=dict)
    repetition: int = 0
    seed: int = 0
    options: dict[str, Any] = field(default_factory=dict)  # experiment.options (kind-specific)
    overrides: list[str] = field(default_factory=list)  # the --set texts, so that errors blame them

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _cells(sweep: dict[str, list[Any]]) -> list[dict[str, Any]]:
    if not sweep:
        return [{}]
    keys = list(sweep)
    return [dict(zip(keys, values)) for values in itertools.product(*(sweep[k] for k in keys))]


def expand(cfg: Config) -> list[Trial]:
    """Every trial a config asks for, in a stable order (repetition-major: early results
    cover every cell)."""
    exp = cfg.experiment or ExperimentSection()
    base = cfg.model_dump(mode="json", exclude={"source"})
    base.pop("experiment", None)
    trials = []
    for rep in range(exp.repetitions):
        for cell in _cells(exp.sweep):
            data = json.loads(json.dumps(base))
            for dotted, value in cell.items():
                set_key(data, dotted.split("."), value)
            # paired repetitions: every cell of repetition `rep` shares these seeds
            data["seed"] = cfg.seed + rep
            if isinstance(data.get("routine"), dict):
                data["routine"]["seed"] = data["routine"].get("seed", 1) + rep
            data["history"]["seed"] = data["history"].get("seed", 1) + rep
            try:
                trial_cfg = validate_config(data, cfg.source, cfg.overrides)
            except BadInput as exc:
                raise BadInput(f"experiment cell {experiments.cell_name(cell)}: {exc.message}",
                               _cell_where(cfg.source, cell, exc.where)) from None
            key = f"{exp.kind}:{trial_cfg.digest()}:{rep}"
            if exp.options:  # kind-specific settings change the results too
                key += ":" + hashlib.sha256(json.dumps(exp.options, sort_keys=True, default=str).encode()).hexdigest()[:8]
            trials.append(
                Trial(key, exp.kind, trial_cfg.model_dump(mode="json", exclude={"source"}), cfg.source, cell, rep,
                      cfg.seed + rep, exp.options, cfg.overrides)
            )
    return trials


def _cell_where(source: str | None, cell: dict, at: str | None) -> str | None:
    """Where a cell's bad input came from: the sweep's line for a key of the cell, when the
    error points at that key's place in the file (or at no line: the value is the sweep's),
    else where the error said."""
    if source is None:
        return at
    for dotted in cell:
        keys = tuple(dotted.split("."))
        spots = {where(source, keys[:i]) for i in range(1, len(keys) + 1)}  # the key's line, or its section's
        if at is None or not re.search(r":\d+$", at) or at in spots:
            return where(source, ("experiment", "sweep", dotted))
    return at


def _cell_error(trial: Trial, exc: AAError) -> BadInput:
    if not trial.cell:
        return exc if isinstance(exc, BadInput) else BadInput(exc.message, exc.where)
    return BadInput(f"experiment cell {experiments.cell_name(trial.cell)}: {exc.message}",
                    _cell_where(trial.source, trial.cell, exc.where))


def check(trials: list[Trial]) -> list[BadInput]:
    """The bad input of every sweep cell, found by building it: its plugins and their
    options, its domain and scene, its routine and history (the first repetition of each
    cell; the others differ only in seeds). An empty list when every cell is sound."""
    problems: list[BadInput] = []
    kinds = trial_kinds()
    for t in trials:
        if t.repetition != 0:
            continue
        try:
            if t.kind not in kinds:
                raise BadInput(f"unknown experiment kind {t.kind!r} (known: {', '.join(kinds)})")
            setup = setup_for(t)
            cfg = setup.config
            spec = cfg.routine_spec()
            made = [("history", lambda: setup.domain.history(cfg.history.days, cfg.history.seed, cfg.history.activities))]
            if t.kind == "episodes" and not spec.tasks:
                made.insert(0, ("routine", lambda: setup.domain.routine(spec.activities, spec.seed, spec.generator)))
            for section, make in made:
                try:
                    make()
                except BadInput as exc:  # a --set that gave a key of the section is to blame, else the file
                    message = exc.message if section == "routine" else f"{section}: {exc.message}"
                    raise BadInput(message, exc.where or cfg.where((section,), inside=True)) from None
        except AAError as exc:
            problems.append(_cell_error(t, exc))
    return problems


# --------------------------------------------------------------------------- trials

def setup_for(trial: Trial | dict) -> Setup:
    """The Setup of a trial's config, built once per process and reused."""
    t = trial if isinstance(trial, Trial) else Trial(**trial)
    return setup_of(t.config, t.source, t.overrides)


def episode_trial(trial: Trial, progress: Callable | None = None) -> dict[str, Any]:
    """Today's episode, anticipating, and myopic too with ``compare: [myopic]``."""
    from .episode import run_episode

    setup = setup_for(trial)
    cfg = setup.config
    spec = cfg.routine_spec()
    routine = list(spec.tasks) if spec.tasks else setup.domain.routine(spec.activities, spec.seed, spec.generator)
    history = setup.domain.history(cfg.history.days, cfg.history.seed, cfg.history.activities)
    out: dict[str, Any] = {"routine": routine, "history": history}
    anticipating = cfg.anticipator.horizon > 0
    out["anticipating" if anticipating else "myopic"] = run_episode(
        setup, routine, history, anticipate=anticipating, seed=trial.seed,
        interruptions=cfg.interruptions, progress=progress,
    )
    if "myopic" in cfg.compare and anticipating:
        out["myopic"] = run_episode(
            setup, routine, history, anticipate=False, seed=trial.seed,
            interruptions=cfg.interruptions, progress=progress,
        )
    if "anticipating" in out and "myopic" in out:
        a, m = out["anticipating"], out["myopic"]
        why = experiments.not_comparable(a, m)
        out["ratios"] = {
            k: (a[k] / m[k] if m.get(k) and not why else None) for k in ("execution_time", "plan_length") if k in a and k in m
        }
        if why:
            out["ratios_note"] = f"no ratio: {why}"
    out["status"] = "ok" if all(out[k].get("status") == "ok" for k in ("anticipating", "myopic") if k in out) else "failed"
    return out


def trial_kinds() -> dict[str, Callable[..., dict[str, Any]]]:
    return {"episodes": episode_trial, **experiments.TRIAL_KINDS}


def run_trial(trial: Trial | dict, progress: Callable | None = None) -> dict[str, Any]:
    """Run one trial and return its record (``{"error": ...}`` instead when it failed)."""
    t = trial if isinstance(trial, Trial) else Trial(**trial)
    started = time.time()
    record: dict[str, Any] = {
        "key": t.key,
        "kind": t.kind,
        "cell": t.cell,
        "repetition": t.repetition,
        "seed": t.seed,
    }
    try:
        setup = setup_for(t)
        record.update(
            config_hash=setup.config.digest(),
            plugins=setup.plugins,
            aa_version=__version__,
            git_commit=git_commit(),
        )
        kinds = trial_kinds()
        if t.kind not in kinds:
            raise BadInput(f"unknown experiment kind {t.kind!r} (known: {', '.join(kinds)})")
        record.update(kinds[t.kind](t, progress=progress) if progress else kinds[t.kind](t))
    except AAError as exc:
        record["error"] = str(exc)
        record["error_kind"] = type(exc).__name__
    except Exception as exc:  # a trial's bug must not take the sweep down
        record["error"] = f"{type(exc).__name__}: {exc}"
        record["traceback"] = traceback.format_exc(limit=8)
    if "error" not in record and (why := failure(record)):
        record["error"] = why
        record["error_kind"] = "EpisodeFailed"
    record["started"] = started
    record["seconds"] = round(time.time() - started, 3)
    return record


def failure(record: dict[str, Any]) -> str | None:
    """Why a trial's record is a failure rather than a result, or None: one of its
    episodes stopped on an error, or did none of its tasks (an episode that did some is a
    result with ``status: failed``)."""
    for mode in ("anticipating", "myopic"):
        ep = record.get(mode)
        if not isinstance(ep, dict):
            continue
        if ep.get("status") == "error":
            return f"the {mode} episode stopped: {ep.get('error')}"
        if ep.get("tasks_total") and not ep.get("tasks_done"):
            first = next((t for t in ep.get("tasks") or [] if t.get("error")), None)
            why = f"; task {first['task']}: {first['error']}" if first else ""
            return f"the {mode} episode did none of its {ep['tasks_total']} task(s){why}"
    return None


# --------------------------------------------------------------------------- the run


@dataclass
class RunOutcome:
    folder: Path
    total: int
    skipped: int
    finished: int
    failed: list[dict]
    summary: dict[str, Any]
    interrupted: bool = False
    with_failed_tasks: int = 0  # finished trials with an episode of status `failed`
    warnings: list[str] = field(default_factory=list)  # what reading the folder found wrong


def _inline(trials: list[Trial], progress: Callable | None) -> Iterator[dict]:
    for t in trials:
        yield run_trial(t, progress)


def run(
    cfg: Config,
    folder: str | Path | None = None,
    workers: int | None = None,
    on_trial: Callable[[dict, int, int], None] | None = None,
    progress: Callable | None = None,
    fresh: bool = False,
) -> RunOutcome:
    """Run (or resume) every trial of ``cfg`` into ``folder``, then summarise. A folder that
    holds trials of another config is refused (:mod:`aa_framework.runfolder`); ``fresh``
    first removes what an earlier run wrote there.

    Bad input (any sweep cell's, the folder's) is a :class:`BadInput` before anything
    runs; so is a folder another run holds (:class:`aa_framework.results.FolderInUse`):
    everything below happens under the folder's lock."""
    from . import runfolder
    from .report import rebuild

    out = Path(folder) if folder else cfg.resolve(cfg.output)
    trials = expand(cfg)
    if problems := check(trials):  # every cell, before any trial runs
        raise problems[0]
    first = setup_for(trials[0])
    exp = cfg.experiment or ExperimentSection()
    n_workers = workers or exp.workers
    if not 1 <= n_workers <= MAX_WORKERS:
        raise BadInput(f"workers: 1 to {MAX_WORKERS}, not {n_workers}")
    store = ResultStore(out)
    with store.lock():
        for name in runfolder.WRITTEN:  # a folder where a file of ours belongs is set aside
            store.output(name)
        if fresh:
            runfolder.start_afresh(out)
        folder_config = runfolder.check(out, cfg, [t.key for t in trials], first.registry)
        done = store.done()
        todo = [t for t in trials if t.key not in done]
        cells = [setup_for(t) for t in trials if t.repetition == trials[0].repetition]  # for their versions
        runfolder.begin(out, cfg, folder_config, cells, n_workers, len(trials), len(todo))
        if n_workers <= 1 and exp.runner.plugin == "local" and not exp.runner.options:
            results = _inline(todo, progress)
        else:
            runner = first.registry.build("runner", exp.runner.plugin, {**exp.runner.options, "workers": n_workers})
            results = runner.map(run_trial, [t.as_dict() for t in todo])

        with terminate_as_interrupt():
            finished, failed, with_failed_tasks, interrupted = _collect(results, store, on_trial, len(todo))
        runfolder.end(out, finished, len(failed), interrupted)
        warnings = list(store.warnings)
        rebuild(out, cfg, warnings)  # summary.json, summary.md and the plots
    summary = json.loads((out / "summary.json").read_text())
    return RunOutcome(out, len(trials), len(trials) - len(todo), finished, failed, summary, interrupted,
                      with_failed_tasks, warnings)


def _collect(results: Iterator[dict], store: ResultStore, on_trial, todo: int) -> tuple[int, list[dict], int, bool]:
    """Append each record as it comes: (finished, failed records, finished with failed tasks,
    interrupted)."""
    failed: list[dict] = []
    finished = with_failed_tasks = 0
    interrupted = False
    try:
        for record in results:
            if "error" in record:
                store.append_error(record)
                failed.append(record)
            else:
                store.append(record)
                finished += 1
                with_failed_tasks += record.get("status") == "failed"
            if on_trial:
                on_trial(record, finished + len(failed), todo)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        close = getattr(results, "close", None)
        if close:  # stop the runner's workers now, not when the generator is collected
            close()
    return finished, failed, with_failed_tasks, interrupted
