"""The ``enhsp`` planner: ENHSP (the numeric planner), as bundled by up-enhsp. Needs Java.

The jar runs directly on the PDDL text in a temporary folder; the time limit is enforced
from outside (the process group is killed at the limit plus a grace period). Plans are
replayed by :mod:`aa_framework.planning`, which recomputes their cost; an invalid plan is an
error, never a result.

Options::

    planner: {plugin: enhsp}                                 # -h hadd -s gbfs, as up-enhsp
    planner: {plugin: enhsp, config: opt-hrmax}              # an ENHSP -planner preset
    planner: {plugin: enhsp, heuristic: hmrp, search: WAStar}
"""

from __future__ import annotations

import functools
import shutil
import tempfile
import time
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, model_validator

from aa_framework import PlanningProblem, PlanResult, PlanStatus, hookimpl
from aa_framework.planning import compile_soft_goals, error_line, finish, package_folder, parse_plan, run_engine

ENGINE = "enhsp"
GRACE = 1.0


@functools.lru_cache(maxsize=1)
def jar() -> Path:
    path = package_folder("up_enhsp") / "ENHSP" / "enhsp.jar"
    if not path.is_file():
        raise FileNotFoundError(f"up-enhsp ships no enhsp.jar at {path}")
    return path


class Enhsp:
    """ENHSP (bundled by up-enhsp), a numeric planner; needs Java 17."""

    FEATURES = {"STRIPS": True, "typing": True, "negative preconditions": True, "disjunctive preconditions": True,
                "conditional effects": True, "action costs": True, "soft goals": True, "numeric fluents": True}

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid", defer_build=True)

        config: str | None = Field(
            None, description="An ENHSP -planner preset, e.g. sat-hmrp, sat-hadd, opt-hrmax, opt-blind."
        )
        heuristic: str = Field("hadd", description="ENHSP -h (without a config).")
        search: str = Field("gbfs", description="ENHSP -s (without a config): gbfs, lazygbfs, WAStar...")
        params: list[str] = Field(default_factory=list, description="Extra ENHSP command-line arguments.")
        java: str = Field("java", description="The java executable (Java 17 or later).")
        java_options: list[str] = Field(default_factory=list, description="JVM options, e.g. ['-Xmx4g'].")
        optimal: bool | None = Field(None, description="Whether a plan is proven optimal (default: opt-* presets).")

        @model_validator(mode="after")
        def _preset_alone(self) -> "Enhsp.Options":
            if self.config and self.model_fields_set & {"heuristic", "search"}:
                raise ValueError("a config (an ENHSP -planner preset) overrides heuristic and search: give one or the other")
            return self

    def __init__(self, options: Options | None = None):
        self.options = options or self.Options()
        self.last_run = None

    def versions(self) -> dict:
        """What it runs on (recorded in the results folder's run.json and summary)."""
        from importlib import metadata  # not at import: `aa plan` never asks

        return {"engines": {n: metadata.version(n) for n in ("unified-planning", "up-enhsp")}}

    @property
    def configuration(self) -> str:
        o = self.options
        return o.config or f"-h {o.heuristic} -s {o.search}"

    @property
    def optimal(self) -> bool:
        if self.options.optimal is not None:
            return self.options.optimal
        return bool(self.options.config and self.options.config.startswith("opt-"))

    def command(self, java: str, domain: str, problem: str) -> list[str]:
        o = self.options
        cmd = [java, *o.java_options, "-jar", str(jar()), "-o", domain, "-f", problem, "-sp", "plan.txt", "-npm"]
        cmd += ["-planner", o.config] if o.config else ["-h", o.heuristic, "-s", o.search]
        return cmd + list(o.params)

    def solve(self, problem: PlanningProblem, time_limit: float) -> PlanResult:
        start = time.monotonic()
        java = shutil.which(self.options.java)
        if java is None:
            return PlanResult(
                status=PlanStatus.ERROR, engine=ENGINE, configuration=self.configuration,
                message=f"{ENGINE}: Java is missing: no {self.options.java!r} executable on PATH "
                        "(ENHSP needs Java 17 or later; install a JRE or set the planner's java option)",
            )
        compiled = compile_soft_goals(problem, integer_costs=False)
        with tempfile.TemporaryDirectory(prefix="aa-enhsp-") as tmp:
            folder = Path(tmp)
            (folder / "domain.pddl").write_text(compiled.problem.domain)
            (folder / "problem.pddl").write_text(compiled.problem.problem)
            cmd = self.command(java, "domain.pddl", "problem.pddl")
            run = run_engine(cmd, folder, time_limit, grace=GRACE)
            self.last_run = run
            plan_file = folder / "plan.txt"
            text = plan_file.read_text(errors="replace") if plan_file.is_file() else None
        shown = ["java", *cmd[1:]]
        rc = run.returncode
        found = "Problem Solved" in run.log or "Found Plan" in run.log
        plans = [parse_plan(text)] if text is not None and (found or text.strip()) else []
        if not plans and "Problem Solved" in run.log and "Plan-Length:0" in run.log.replace(" ", ""):
            plans = [[]]  # the goal holds already: ENHSP writes no plan file
        note = None
        if plans and not run.killed:
            status = PlanStatus.SOLVED_OPTIMALLY if self.optimal else PlanStatus.SOLVED
        elif run.killed:
            status, plans = PlanStatus.TIMEOUT, []
            note = f"{ENGINE} ({self.configuration}): no plan within {time_limit:g} s (killed at the limit)"
        elif "Problem unsolvable" in run.log or "Problem Detected as Unsolvable" in run.log:
            status = PlanStatus.UNSOLVABLE
            note = f"{ENGINE} ({self.configuration}): problem unsolvable"
        else:
            status = PlanStatus.ERROR
            note = f"{ENGINE} ({self.configuration}): exit status {rc}: {error_line(run.log, first=True)}"
        result = finish(compiled, plans, status, engine=ENGINE, configuration=self.configuration,
                        planning_time=0.0, log=run.log, command=shown, message=note)
        result.planning_time = time.monotonic() - start
        if result.solved:
            result.log = None
        return result


@hookimpl
def register_planners(register):
    register("enhsp", Enhsp)
