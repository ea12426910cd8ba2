"""The ``fast-downward`` planner: Fast Downward as bundled by up-fast-downward.

FD's own driver runs on the PDDL text itself (so it plans any PDDL that FD accepts, also
what unified-planning's reader would refuse), in a temporary folder, with the time limit
given to FD (``--overall-time-limit``) and enforced from outside: the whole process group
is killed at the limit plus a grace period. Anytime configurations write ``sas_plan.1``,
``sas_plan.2``...; the best plan found when the time is up is the result. Every plan is
replayed by :mod:`aa_framework.planning`, which recomputes its cost; an invalid plan is an
error, never a result.

Options::

    planner: {plugin: fast-downward, config: seq-sat-fd-autotune-1, time_limit: 30}
    planner: {plugin: fast-downward, search: "astar(blind())", optimal: true}

``config`` is any FD alias or portfolio (the paper's ``seq-sat-fd-autotune-1``,
``seq-sat-fd-autotune-2``, ``seq-sat-lama-2011``; also ``lama-first``, ``seq-opt-lmcut``...),
or one of this plugin's own one-shot configurations (:data:`CONFIGS`: ``lama-cost-first``);
``search`` a raw search string instead.
"""

from __future__ import annotations

import functools
import re
import sys
import tempfile
import time
from importlib import metadata, resources
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from aa_framework import PlanningProblem, PlanResult, PlanStatus, hookimpl
from aa_framework.planning import compile_soft_goals, finish, limit_seconds, parse_plan, run_engine

ENGINE = "fast-downward"
DEFAULT_ALIAS = "seq-sat-lama-2011"
GRACE = 1.5  # seconds past the limit before the process group is killed

# One-shot configurations of this plugin, by name, beside FD's aliases. ``lama-cost-first`` is
# LAMA 2011's first cost-sensitive iteration run on its own: lazy weighted A* (w = 5) on the FF
# and landmark-sum heuristics with costs + 1 and preferred operators. ``lama-first`` (FD's
# alias) is LAMA's unit-cost first iteration, fast but blind to action costs; this one plans
# for cost and stops at its first plan (docs/performance.md has the figures).
_LAMA_PLUSONE = ("let(hlm, eval_modify_costs(landmark_sum(lm_reasonable_orders_hps(lm_rhw()),pref=true),"
                 "cost_type=plusone),let(hff, eval_modify_costs(ff(),cost_type=plusone),")
CONFIGS = {
    "lama-cost-first": _LAMA_PLUSONE + "lazy_wastar([hff,hlm],preferred=[hff,hlm],w=5)))",
}
# With ``fallback: auto``: the cost-aware search can get lost on very large goals (all 34
# household tasks at once) where the unit-cost one finds a plan in a second.
FALLBACKS = {"lama-cost-first": "lama-first"}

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
    path = Path(str(resources.files("up_fast_downward").joinpath("downward/fast-downward.py")))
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


class FastDownward:
    """Fast Downward (bundled by up-fast-downward): any alias, portfolio or search string."""

    FEATURES = {"STRIPS": True, "typing": True, "negative preconditions": True, "disjunctive preconditions": True,
                "conditional effects": True, "action costs": True, "soft goals": True, "numeric fluents": False}

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid")

        config: str | None = Field(
            None, description=f"An FD alias or portfolio (default {DEFAULT_ALIAS}); see `fast-downward.py --show-aliases`."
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

        @field_validator("config")
        @classmethod
        def _known_alias(cls, value: str | None) -> str | None:
            if value is not None and value not in aliases() and value not in CONFIGS:
                known = ", ".join(sorted([*aliases(), *CONFIGS]))
                raise ValueError(f"unknown Fast Downward alias {value!r} (known: {known})")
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

    def versions(self) -> dict:
        """What it runs on (recorded in the results folder's run.json and summary)."""
        return {"engines": {n: metadata.version(n) for n in ("unified-planning", "up-fast-downward")}}

    @property
    def configuration(self) -> str:
        o = self.options
        return o.search if o.search else (o.config or DEFAULT_ALIAS)

    @property
    def optimal(self) -> bool:
        if self.options.optimal is not None:
            return self.options.optimal
        return not self.options.search and self.configuration.startswith("seq-opt")

    def command(self, domain: str, problem: str, time_limit: float) -> list[str]:
        o = self.options
        # FD's driver floors the translator's share of the limit: below 2 s it would get none.
        # Short limits are enforced from outside (run_engine) instead.
        fd_limit = max(2, limit_seconds(time_limit))
        cmd = [sys.executable, str(downward()), "--overall-time-limit", f"{fd_limit}s"]
        if o.memory_limit:
            cmd += ["--overall-memory-limit", o.memory_limit]
        cmd += ["--plan-file", "sas_plan"]
        search = o.search or CONFIGS.get(self.configuration)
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
        start = time.monotonic()
        compiled = compile_soft_goals(problem, integer_costs=True)
        with tempfile.TemporaryDirectory(prefix="aa-fd-") as tmp:
            folder = Path(tmp)
            (folder / "domain.pddl").write_text(compiled.problem.domain)
            (folder / "problem.pddl").write_text(compiled.problem.problem)
            cmd = self.command("domain.pddl", "problem.pddl", time_limit)
            run = run_engine(cmd, folder, time_limit, grace=GRACE, watch="sas_plan*")
            self.last_run = run
            plans = [parse_plan(text) for text in _plan_texts(folder)]
        elapsed = lambda: time.monotonic() - start  # noqa: E731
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
            note = f"{name}: {why}: {_last_error(run.log)}"
        result = finish(compiled, plans, status, engine=ENGINE, configuration=self.configuration,
                        planning_time=0.0, log=run.log, command=shown, message=note)
        result.planning_time = elapsed()
        if result.solved:
            result.log = None
        return result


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


def _last_error(log: str) -> str:
    lines = [ln.strip() for ln in log.splitlines() if ln.strip()]
    for ln in reversed(lines):
        if any(k in ln.lower() for k in ("error", "exception", "unsupported", "not supported", "undefined")):
            return ln[:300]
    return lines[-1][:300] if lines else "no output"


@hookimpl
def register_planners(register):
    register("fast-downward", FastDownward)
