"""The ``fast-downward`` planner: Fast Downward as bundled by up-fast-downward.

FD runs on the PDDL text itself (so it plans any PDDL that FD accepts, also what
unified-planning's reader would refuse), in a temporary folder, as FD's own driver would
run it but without the driver's start-up: FD's translator runs in a warm worker process
(:mod:`aa_plugins.fast_downward_worker`, one fresh child per problem), then the search
binary runs on its ``output.sas`` with the configuration's search options (an alias's as
FD's ``aliases.py`` has them; a portfolio goes through FD's driver on that ``output.sas``).
Within a process, later calls on a domain mostly skip the translator: their problem is
written into a translation kept from an earlier call (:mod:`aa_plugins.fast_downward_sas`,
option ``reuse``), when that translation provably serves it. ``aa plan`` starts the
translation of its files before it imports the framework, and the plugin takes it when it is
asked for exactly those texts (``take_ahead``, a head start).
Each part gets the CPU limit FD's driver would give it, and the time limit is enforced
from outside too: a translation or search still running at the limit plus :data:`GRACE`
is killed with its whole process group. Anytime configurations write ``sas_plan.1``,
``sas_plan.2``...; once the limit has passed with a complete plan they are stopped, and
the best plan is the result. ``driver: true`` runs FD's own driver for each call instead
(and it takes over when no worker can start). Every plan is replayed by
:mod:`aa_framework.planning`, which recomputes its cost; an invalid plan is an error,
never a result.

Options::

    planner: {plugin: fast-downward, config: seq-sat-fd-autotune-1, time_limit: 30}
    planner: {plugin: fast-downward, search: "astar(blind())", optimal: true}

``config`` is any FD alias or portfolio (the paper's ``seq-sat-fd-autotune-1``,
``seq-sat-fd-autotune-2``, ``seq-sat-lama-2011``; also ``lama-first``, ``seq-opt-lmcut``...),
one of this plugin's own one-shot configurations (:data:`CONFIGS`: ``lama-cost-first``), or its
strategy ``wastar-restarts`` (:func:`restarts`, the default: restarts of cost-aware weighted A*,
the cheapest plan kept); ``search`` a raw search string instead.
"""

from __future__ import annotations

import functools
import importlib.util
import math
import re
import sys
import tempfile
import time
import warnings
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from aa_framework import BadInput, PlanningProblem, PlanResult, PlanStatus, hookimpl
from aa_framework.planning import (EngineRun, compile_soft_goals, error_line, finish, limit_seconds, package_folder,
                                   parse_plan, run_engine)

from .fast_downward_worker import GRACE, POOL, TRANSLATE_ARGS, Translation, WorkerGone, take_ahead, translate

ENGINE = "fast-downward"

# One-shot configurations of this plugin, by name, beside FD's aliases. ``lama-cost-first`` is
# LAMA 2011's first cost-sensitive iteration run on its own: lazy weighted A* (w = 5) on the FF
# and landmark-sum heuristics with costs + 1 and preferred operators. ``lama-first`` (FD's
# alias) is LAMA's unit-cost first iteration, fast but blind to action costs; this one plans
# for cost and stops at its first plan (docs/performance.md has the figures).
_FF = "let(hff, eval_modify_costs(ff(),cost_type=plusone),"
_LM = "let(hlm, eval_modify_costs(landmark_sum(lm_reasonable_orders_hps(lm_rhw()),pref=true),cost_type=plusone),"
_LAMA_PLUSONE = _LM + _FF
CONFIGS = {
    "lama-cost-first": _LAMA_PLUSONE + "lazy_wastar([hff,hlm],preferred=[hff,hlm],w=5)))",
}
# With ``fallback: auto``: the cost-aware search can get lost on very large goals (all 34
# household tasks at once) where the unit-cost one finds a plan in a second.
FALLBACKS = {"lama-cost-first": "lama-first"}


# ``wastar-restarts``, the default: restarts of cost-aware weighted A*, in one FD search process
# on one translation. FD's anytime configurations (seq-sat-lama-2011's later iterations, bounded
# by the first plan) mostly never improve their first plan on the household problems; restarting
# lazy weighted A* with other weights, heuristics and successor orders, each restart unbounded and
# stopping at its own first plan, does (docs/performance.md, "Joint plans that pay"). FD's
# ``iterated`` search runs the phases one after another and writes each plan cheaper than the best
# so far (sas_plan.1, .2...); each phase has a CPU-time limit of its own (FD's ``max_time``), so
# which phases find which plans does not depend on the machine's load, only the overall limit does.
_RESTART_KINDS = [("ff+lm", 5), ("ff", 5), ("ff", 10), ("ff+lm", 3), ("ff", 3), ("ff+lm", 2), ("ff", 2), ("ff", 7)]
_UNIT = ("let(hlm1, eval_modify_costs(landmark_sum(lm_factory=lm_reasonable_orders_hps(lm_rhw()),pref=false),"
         "cost_type=one),let(hff1, eval_modify_costs(ff(),cost_type=one),")


def restarts(phases: int, phase_time: float, bounded: bool = False, first: str = "unit") -> str:
    """The ``wastar-restarts`` search string. First a plan, fast: greedy search on FF with unit
    costs (the most robust first-plan search here: lama-first's landmarks lose it on the
    household laundry, cost-aware searches on the paper's 17-goal problem); then lama-first
    (at most 5 x ``phase_time``); then ``phases`` lazy weighted A* searches with costs + 1 and
    preferred operators, on FF + landmark-sum or FF alone, w = 5, 5, 10, 3, 3, 2, 2, 7; the first
    round in FD's successor order, later rounds with randomised successor orders (seeded: the
    same problem gets the same plans). Each of those gets ``phase_time`` CPU seconds at most.
    (FD's iterated search gives up when a phase fails before any plan was found, so the first
    phase has no limit of its own.) ``first="cost"``: the first phase is lazy weighted A* with
    costs + 1 on FF + landmark-sum, w = 5 (lama-cost-first's search), the plugin's second try
    where the unit-cost greedy search gets lost (``switch_after``)."""
    unit = "lazy_greedy([hff1],preferred=[hff1],cost_type=one)"
    ph = [unit if first == "unit" else "lazy_wastar([hff,hlm],preferred=[hff,hlm],w=5)",
          f"lazy_greedy([hff1,hlm1],preferred=[hff1,hlm1],cost_type=one,reopen_closed=false,max_time={5 * phase_time:g})"]
    for i in range(phases):
        h, w = _RESTART_KINDS[i % len(_RESTART_KINDS)]
        hs = "[hff,hlm]" if h == "ff+lm" else "[hff]"
        rand = f",randomize_successors=true,random_seed={i}" if i >= len(_RESTART_KINDS) else ""
        ph.append(f"lazy_wastar({hs},preferred={hs},w={w}{rand},max_time={phase_time:g})")
    bound = "true" if bounded else "false"
    return _UNIT + _LM + _FF + "iterated([" + ",".join(ph) + f"],pass_bound={bound},repeat_last=false)))))"


STRATEGIES = {"wastar-restarts": restarts}
DEFAULT_CONFIG = "wastar-restarts"

# https://www.fast-downward.org/ExitCodes
_UNSOLVABLE = {10: "proven unsolvable (translator)", 11: "proven unsolvable (search)",
               12: "search space exhausted without a plan (incomplete search, not a proof)"}
_TIMEOUT = {21: "translator out of time", 23: "search out of time", 24: "search out of memory and time",
            232: "CPU time limit (SIGXCPU)", -24: "CPU time limit (SIGXCPU)"}
_ERRORS = {20: "translator out of memory", 22: "search out of memory", 30: "translator critical error",
           31: "translator input error (PDDL Fast Downward cannot read)", 32: "search critical error",
           33: "search input error", 34: "feature not supported by this configuration",
           35: "driver critical error", 36: "driver input error", 37: "driver: unsupported"}


@functools.lru_cache(maxsize=1)
def downward() -> Path:
    """The bundled ``fast-downward.py`` driver (as up_fast_downward locates it)."""
    path = package_folder("up_fast_downward") / "downward" / "fast-downward.py"
    if not path.is_file():
        raise FileNotFoundError(f"up-fast-downward ships no driver at {path}")
    return path


@functools.lru_cache(maxsize=1)
def aliases() -> list[str]:
    """FD's aliases and portfolios, read from the bundled driver."""
    driver = downward().parent / "driver"
    names = re.findall(r'ALIASES\["([^"]+)"\]', (driver / "aliases.py").read_text())
    names += [p.stem.replace("_", "-") for p in (driver / "portfolios").glob("*.py")]
    return sorted(set(names))


@functools.lru_cache(maxsize=1)
def _driver_aliases():
    """The bundled driver's ``aliases`` module (FD's own table of aliases and portfolios),
    loaded under a private package name so that nothing else of the driver is imported."""
    folder = downward().parent / "driver"
    name = "_aa_fd_driver"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, folder / "__init__.py", submodule_search_locations=[str(folder)])
        package = importlib.util.module_from_spec(spec)
        sys.modules[name] = package
        spec.loader.exec_module(package)
    return importlib.import_module(f"{name}.aliases")


def search_options(alias: str) -> list[str] | None:
    """The search binary's options of an FD alias, as FD's driver passes them; None for a
    portfolio (which FD's driver runs itself)."""
    table = _driver_aliases()
    if alias in table.ALIASES:
        return [x.replace(" ", "").replace("\n", "") for x in table.ALIASES[alias]]
    if alias in table.PORTFOLIOS:
        return None
    raise KeyError(alias)


@functools.lru_cache(maxsize=1)
def search_binary() -> Path:
    path = downward().parent / "builds" / "release" / "bin" / "downward"
    if not path.is_file():
        raise FileNotFoundError(f"up-fast-downward ships no search binary at {path}")
    return path


def _memory_bytes(text: str | None) -> int | None:
    """FD's memory limit syntax: a number of bytes with an optional K, M or G suffix (binary)."""
    if not text:
        return None
    m = re.fullmatch(r"\s*(\d+)\s*([KMG]?)B?\s*", text, re.IGNORECASE)
    if not m:
        raise ValueError(f"memory limit {text!r}: want e.g. 4G, 512M")
    return int(m.group(1)) * 1024 ** " KMG".index((m.group(2) or " ").upper())


class FastDownward:
    """Fast Downward (bundled by up-fast-downward): any alias, portfolio or search string."""

    FEATURES = {"STRIPS": True, "typing": True, "negative preconditions": True, "disjunctive preconditions": True,
                "conditional effects": True, "action costs": True, "soft goals": True, "numeric fluents": False}

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid", defer_build=True)

        config: str | None = Field(
            None, description=f"An FD alias or portfolio (`fast-downward.py --show-aliases`), one of this plugin's "
            f"configurations ({', '.join(CONFIGS)}) or strategies ({', '.join(STRATEGIES)}); default {DEFAULT_CONFIG}."
        )
        search: str | None = Field(None, description="A raw FD search string, instead of an alias.")
        translate_options: list[str] = Field(default_factory=list, description="Extra options for FD's translator.")
        memory_limit: str | None = Field(None, description="FD's --overall-memory-limit, e.g. '4G'.")
        optimal: bool | None = Field(
            None, description="Whether a completed search proves optimality (default: aliases named seq-opt-*)."
        )
        fallback: str | None = Field(
            "auto",
            description="A configuration that gets the rest of the time limit when this one finds no plan "
            "within `fallback_after` of it ('auto': lama-first after lama-cost-first, none otherwise; null: none).",
        )
        fallback_after: float = Field(0.5, gt=0, lt=1, description="Share of the time limit before the fallback.")
        phases: int = Field(32, ge=1, le=1000, description="wastar-restarts: the number of weighted A* restarts.")
        phase_time: float = Field(
            1.0, gt=0, le=3600, description="wastar-restarts: CPU seconds at most for each restart (FD's max_time)."
        )
        switch_after: float = Field(
            3.0, ge=0, le=3600, description="wastar-restarts: when its first phase (greedy search, unit costs) has "
            "found no plan after this many seconds, the restarts run again with a cost-aware first phase for the "
            "rest of the limit (0: never; not with driver: true).")
        bounded: bool = Field(
            False, description="wastar-restarts: bound each phase by the cheapest plan so far (FD's pass_bound).")
        improve: float = Field(
            0.0, ge=0, le=3600, description="Seconds at most for making the best plan cheaper after the search, by "
            "replanning windows of it with the default strategy (aa_framework/improve.py; 0: none). Measured on the "
            "household joint problems: about 1 % cheaper for 7 to 40 s (docs/performance.md).")
        improve_window: int = Field(24, ge=2, le=1000, description="improve: the steps of a window (half-overlapping).")
        reuse: bool = Field(
            True, description="From the second call on a domain, keep the SAS task (translated with "
            "--keep-unimportant-variables) and reuse it for later problems of the same domain, objects and numeric "
            "values from states that follow from it (an episode's calls): each gets its own initial state and goal "
            "written in, pruned to what its goal needs, and goes straight to the search (plugins/fast_downward_sas.py "
            "says when that is sound; otherwise FD translates).")
        driver: bool = Field(
            False, description="Run FD's own driver (fast-downward.py) for every call, instead of its translator "
            "in a warm worker process and the search binary directly (same results; slower by the driver's start-up).",
        )

        @field_validator("config")
        @classmethod
        def _known_alias(cls, value: str | None) -> str | None:
            if value is not None and value not in aliases() and value not in CONFIGS and value not in STRATEGIES:
                known = ", ".join(sorted([*aliases(), *CONFIGS, *STRATEGIES]))
                raise ValueError(f"unknown Fast Downward alias {value!r} (known: {known})")
            return value

        @field_validator("memory_limit")
        @classmethod
        def _memory(cls, value: str | None) -> str | None:
            _memory_bytes(value)
            return value

        @field_validator("fallback")
        @classmethod
        def _known_fallback(cls, value: str | None) -> str | None:
            if value not in (None, "auto") and value not in aliases() and value not in CONFIGS:
                raise ValueError(f"unknown Fast Downward alias {value!r} for fallback")
            return value

        @model_validator(mode="after")
        def _one_of(self) -> "FastDownward.Options":
            if self.config and self.search:
                raise ValueError("give either config (an alias) or search (a search string), not both")
            return self

    @property
    def fallback(self) -> "FastDownward | None":
        """The planner that gets the rest of the time when this configuration finds nothing."""
        o = self.options
        name = FALLBACKS.get(self.configuration) if o.fallback == "auto" and not o.search else o.fallback
        if not name or name == "auto" or name == self.configuration:
            return None
        return FastDownward(o.model_copy(update={"config": name, "search": None, "fallback": None}))

    def __init__(self, options: Options | None = None):
        self.options = options or self.Options()
        self.last_run = None  # the last EngineRun (with plan arrival times), for benchmarks
        self.last_improvement = None  # the last aa_framework.improve.Improvement (option improve)
        if not self.options.driver:
            POOL.warm()  # the translator worker starts while the caller prepares the problem

    def versions(self) -> dict:
        """What it runs on (recorded in the results folder's run.json and summary)."""
        from importlib import metadata  # not at import: `aa plan` never asks

        return {"engines": {n: metadata.version(n) for n in ("unified-planning", "up-fast-downward")}}

    @property
    def configuration(self) -> str:
        o = self.options
        return o.search if o.search else (o.config or DEFAULT_CONFIG)

    @property
    def optimal(self) -> bool:
        if self.options.optimal is not None:
            return self.options.optimal
        return not self.options.search and self.configuration.startswith("seq-opt")

    def search_string(self) -> str | None:
        """The search of this configuration as FD's ``--search`` string: the raw ``search``
        option or one of :data:`CONFIGS`; None for an FD alias or portfolio (``--alias``).
        Both ways of running FD (:meth:`command`, the driver's command line, and the warm
        translator with the search binary) take the search from here."""
        tries = self.search_strings()
        return tries[0] if tries else None

    def search_strings(self) -> list[str]:
        """:meth:`search_string`, then the searches to try when it finds no first plan within
        ``switch_after`` seconds (``wastar-restarts``: the same restarts with a cost-aware first
        phase); empty for an FD alias or portfolio."""
        o = self.options
        if not o.search and self.configuration in STRATEGIES:
            make = STRATEGIES[self.configuration]
            tries = [make(o.phases, o.phase_time, o.bounded)]
            if o.switch_after > 0:
                tries.append(make(o.phases, o.phase_time, o.bounded, first="cost"))
            return tries
        one = o.search or CONFIGS.get(self.configuration)
        return [one] if one else []

    def command(self, domain: str, problem: str, time_limit: float) -> list[str]:
        """FD's driver's command line for this configuration (run with ``driver: true``, and
        shown in results as what reproduces a run)."""
        o = self.options
        # FD's driver floors the translator's share of the limit: below 2 s it would get none.
        # Short limits are enforced from outside (run_engine) instead.
        fd_limit = max(2, limit_seconds(time_limit))
        cmd = [sys.executable, str(downward()), "--overall-time-limit", f"{fd_limit}s"]
        if o.memory_limit:
            cmd += ["--overall-memory-limit", o.memory_limit]
        cmd += ["--plan-file", "sas_plan"]
        search = self.search_string()
        if not search:
            cmd += ["--alias", self.configuration]
        cmd += [domain, problem]
        if o.translate_options:
            cmd += ["--translate-options", *o.translate_options]
        if search:
            cmd += (["--search-options"] if o.translate_options else []) + ["--search", search]
        return cmd

    def solve(self, problem: PlanningProblem, time_limit: float) -> PlanResult:
        """Plan ``problem`` within ``time_limit`` seconds; with a fallback configuration, this
        one gets ``fallback_after`` of the limit and, if it finds no plan, the fallback the rest."""
        backup = self.fallback
        if backup is None:
            return self._solve(problem, time_limit)
        start = time.monotonic()
        first = self._solve(problem, time_limit * self.options.fallback_after)
        if first.status != PlanStatus.TIMEOUT:
            return first
        rest = max(time_limit - (time.monotonic() - start), 1.0)
        result = backup._solve(problem, rest)
        self.last_run = backup.last_run
        result.planning_time = time.monotonic() - start
        result.message = "; ".join(m for m in (first.message, f"fell back to {backup.configuration}", result.message) if m)
        return result

    def _solve(self, problem: PlanningProblem, time_limit: float) -> PlanResult:
        result = self._search(problem, time_limit)
        o = self.options
        if o.improve > 0 and result.solved and not problem.soft_goals and len(result.steps) > 1:
            result = self._improve(problem, result)
        return result

    def _improve(self, problem: PlanningProblem, result: PlanResult) -> PlanResult:
        """``result`` made cheaper by replanning windows of it (:func:`aa_framework.improve.improve`),
        each window with the default strategy (cost-aware restarts), for at most ``improve`` seconds."""
        from aa_framework.improve import cheaper

        o = self.options
        windows = FastDownward(o.model_copy(update={"improve": 0.0, "fallback": None, "config": None, "search": None}))
        start = time.monotonic()
        steps, cost, report = cheaper(problem, result.steps, windows.solve, o.improve, window=o.improve_window)
        if steps is not None and cost < (result.cost or 0):
            result = result.model_copy(update={"steps": steps, "cost": cost})
            note = f"improved by replanning windows: {report.before:g} -> {report.after:g}"
            result.message = "; ".join(m for m in (result.message, note) if m)
        result.planning_time += time.monotonic() - start
        self.last_improvement = report
        return result

    def _search(self, problem: PlanningProblem, time_limit: float) -> PlanResult:
        start = time.monotonic()
        compiled = compile_soft_goals(problem, integer_costs=True)
        cmd = self.command("domain.pddl", "problem.pddl", time_limit)
        with tempfile.TemporaryDirectory(prefix="aa-fd-") as tmp:
            folder = Path(tmp)
            (folder / "domain.pddl").write_text(compiled.problem.domain)
            (folder / "problem.pddl").write_text(compiled.problem.problem)
            run = None
            if not self.options.driver:
                try:
                    run = self._run(folder, compiled.problem, start, time_limit)
                except WorkerGone as exc:  # no warm translator here: FD's own driver does it all
                    warnings.warn(f"{ENGINE}: {exc}; running FD's driver instead", RuntimeWarning, stacklevel=2)
                    for leftover in folder.glob("sas_plan*"):
                        leftover.unlink()
            if run is None:
                left = max(time_limit - (time.monotonic() - start), 0.0)
                run = run_engine(cmd, folder, left, grace=GRACE, watch="sas_plan*", enough=_has_plan(folder))
            self.last_run = run
            plans = [parse_plan(text) for text in _plan_texts(folder)]
        shown = ["fast-downward.py", *cmd[2:]]  # as a user would type it (files: the problem's PDDL)
        rc = run.returncode
        name = f"{ENGINE} ({self.configuration})" if not self.options.search else ENGINE
        if plans:
            proven = self.optimal and rc == 0
            note = None
            if run.killed:
                note = f"{name}: stopped at the time limit ({time_limit:g} s); best of {len(plans)} plan(s)"
            status = PlanStatus.SOLVED_OPTIMALLY if proven else PlanStatus.SOLVED
        elif run.killed or rc in _TIMEOUT:
            status = PlanStatus.TIMEOUT
            why = _TIMEOUT.get(rc, "killed at the time limit") if rc is not None else "killed at the time limit"
            note = f"{name}: no plan within {time_limit:g} s ({why})"
        elif rc in _UNSOLVABLE:
            status = PlanStatus.UNSOLVABLE
            note = f"{name}: {_UNSOLVABLE[rc]}"
        else:
            status = PlanStatus.ERROR
            why = _ERRORS.get(rc, f"exit status {rc}")
            note = f"{name}: {why}: {error_line(run.log)}"
        result = finish(compiled, plans, status, engine=ENGINE, configuration=self.configuration,
                        planning_time=0.0, log=run.log, command=shown, message=note)
        result.planning_time = time.monotonic() - start
        if result.solved:
            result.log = None
            if problem.bound is not None and result.cost is not None and result.cost >= problem.bound:
                result.message = "; ".join(m for m in (result.message, f"none cheaper than the bound {problem.bound:g}") if m)
        return result

    def _run(self, folder: Path, problem: PlanningProblem, start: float, time_limit: float,
             reuse: bool = True) -> EngineRun:
        """Translate ``problem`` (written in ``folder``) in a warm worker, or reuse a translation,
        then run the search binary on ``output.sas`` (FD's driver for a portfolio), as FD's driver would: the CPU limit the
        driver would set, and the whole time limit plus :data:`GRACE` enforced from outside on
        each part. A search that proves a reused task unsolvable runs again on FD's own
        translation, so that the verdict is FD's."""
        o = self.options
        memory = _memory_bytes(o.memory_limit)
        deadline = start + time_limit + GRACE
        tr = self._translate(folder, problem, deadline, limit_seconds(time_limit), memory, reuse=reuse and o.reuse)
        if tr.returncode != 0:
            return EngineRun(tr.returncode, tr.log, tr.wall, tr.returncode is None, cpu=tr.cpu)
        searches = self.search_strings() or [None]
        log, given_up_cpu = tr.log, 0.0
        for i, search in enumerate(searches):
            left = time_limit - (time.monotonic() - start)
            options = ["--search", search] if search else search_options(self.configuration)
            if options is None:  # a portfolio: FD's driver runs its parts, on our translation
                fd_limit = max(1, math.ceil(left))
                cmd = [sys.executable, str(downward()), "--overall-time-limit", f"{fd_limit}s", "--plan-file", "sas_plan",
                       "--alias", self.configuration, "output.sas"]
                cpu = None
            else:
                cmd = [str(search_binary()), *options, "--internal-plan-file", "sas_plan"]
                cpu = max(1, math.ceil(left))
            switch = o.switch_after if i < len(searches) - 1 and left > 2 * o.switch_after else None
            offset = time.monotonic() - start
            run = run_engine(cmd, folder, max(left, 0.0), grace=GRACE, watch="sas_plan*",
                             stdin=None if cpu is None else "output.sas", cpu_limit=cpu, memory_limit=memory,
                             enough=_has_plan(folder), first_by=switch)
            if not run.gave_up:
                break
            log += run.log + f"\n[aa] no first plan within {o.switch_after:g} s: the next search\n"
            given_up_cpu += run.cpu or 0.0
        if tr.reused and run.returncode in _UNSOLVABLE and not _plan_texts(folder):
            again = self._run(folder, problem, start, time_limit, reuse=False)
            again.log = f"[aa] no plan on the kept translation ({_UNSOLVABLE[run.returncode]}): translated again\n" + again.log
            return again
        run.log = log + run.log
        run.wall = time.monotonic() - start
        run.cpu = (run.cpu or 0.0) + (tr.cpu or 0.0) + given_up_cpu
        run.arrivals = {k: v + offset for k, v in run.arrivals.items()}
        return run

    def _translate(self, folder: Path, problem: PlanningProblem, deadline: float, cpu_limit: int,
                   memory: int | None, reuse: bool) -> Translation:
        """``output.sas`` in ``folder``: from a kept translation when one serves the problem
        (``reuse``), else from FD's translator in a warm worker."""
        o = self.options
        args = [*TRANSLATE_ARGS, *o.translate_options]
        ahead = take_ahead(problem.domain, problem.problem, args, folder, deadline, memory)  # aa plan's head start
        if ahead is not None:
            return ahead
        if not reuse:
            return translate(folder, args, deadline, cpu_limit=cpu_limit, memory_limit=memory)
        from .fast_downward_sas import KEEP_OPTION, KEPT

        t = time.monotonic()
        try:
            task, k, info = KEPT.task_for(problem.domain, problem.problem, o.translate_options)
        except (BadInput, ValueError):  # PDDL the project's reader refuses: FD's translator says what it says
            task, k, info = None, None, None
        if task is not None:
            (folder / "output.sas").write_text(task)
            return Translation(0, "[aa] the SAS task of a kept translation, with this problem's initial state and "
                               "goal (option reuse)\n", time.monotonic() - t, cpu=0.0, reused=True)
        if k is not None and KEEP_OPTION not in args:
            args.append(KEEP_OPTION)
        tr = translate(folder, args, deadline, cpu_limit=cpu_limit, memory_limit=memory)
        if tr.returncode == 0 and k is not None:
            KEPT.keep(k, (folder / "output.sas").read_text(), info)
        return tr


def _has_plan(folder: Path):
    return lambda: bool(_plan_texts(folder))


def _plan_texts(folder: Path) -> list[str]:
    """The complete plan files, oldest first (``sas_plan`` or ``sas_plan.1``, ``.2``...)."""
    files = [p for p in folder.glob("sas_plan*")]
    files.sort(key=lambda p: int(p.suffix[1:]) if p.suffix[1:].isdigit() else 0)
    texts = []
    for p in files:
        text = p.read_text(errors="replace")
        if "; cost =" in text:  # FD writes this trailer last: a plan cut off by a kill has none
            texts.append(text)
    return texts


@hookimpl
def register_planners(register):
    register("fast-downward", FastDownward)
