"""The ``lpg`` planner: LPG-td, local search on planning graphs, as bundled by up-lpg.

LPG searches by local moves on a plan (adding and removing actions in a planning graph)
rather than by heuristic search over states, so it is good where Fast Downward's searches
get lost on large conjunctive goals (many household tasks at once), and it keeps improving:
with ``solutions: N`` it looks for up to N plans, each cheaper than the last, until the time
limit (docs/performance.md, "LPG"). It minimises the problem's metric (the household's
``total-cost``).

The static binary runs on the PDDL text in a temporary folder, with the time limit as LPG's
own CPU-time limit (rounded up to a whole second), and enforced from outside too: the process
group is killed at the limit plus a grace period. LPG's search is randomised; ``seed`` fixes
it, so the same problem gets the same plans on the same machine whenever LPG gets its CPU
seconds before the kill (how far it gets within them depends on the machine's speed). Every
plan is replayed by :mod:`aa_framework.planning`, which recomputes its cost; an invalid plan is
never a result (the next cheapest that is valid is taken, else an error).

Options::

    planner: {plugin: lpg}                          # up to 1000 improving plans, seed 1
    planner: {plugin: lpg, solutions: 1}            # LPG's first plan
    planner: {plugin: lpg, seed: 7, params: [-restarts, "20"]}

The guard of the act loop can run it beside the main planner on each joint goal
(``episode.portfolio``, docs/episodes.md).
"""

from __future__ import annotations

import functools
import math
import os
import re
import tempfile
import time
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field

from aa_framework import PlanningProblem, PlanResult, PlanStatus, hookimpl
from aa_framework.model import PlanStep
from aa_framework.planning import compile_soft_goals, error_line, finish, package_folder, run_engine

ENGINE = "lpg"
GRACE = 1.0


@functools.lru_cache(maxsize=1)
def binary() -> Path:
    """The bundled ``lpg`` executable (up-lpg installs it inside its package)."""
    path = package_folder("up_lpg") / "lpg"
    if not path.is_file():
        raise FileNotFoundError(f"up-lpg ships no lpg binary at {path}")
    return path


def parse_lpg_plan(text: str) -> list[PlanStep]:
    """Steps of an LPG plan file: ``T:   (ACTION ARG...) [D]`` lines in time order (steps of one
    time point are independent, so their order is LPG's); ``;`` starts a comment. LPG writes
    names in upper case; PDDL names are case-insensitive and the household's are lower case."""
    steps = []
    for raw in text.splitlines():
        line = raw.split(";", 1)[0].strip()
        m = re.match(r"^[\d.]+:\s*\(([^()]*)\)", line)
        if m:
            action, *args = m.group(1).lower().split()
            steps.append(PlanStep(action=action, args=args))
    return steps


def _number(name: str) -> int:
    m = re.search(r"_(\d+)\.SOL$", name)
    return int(m.group(1)) if m else 0


class Lpg:
    """LPG-td (bundled by up-lpg): local search on planning graphs, anytime on plan cost."""

    FEATURES = {"STRIPS": True, "typing": True, "negative preconditions": True, "disjunctive preconditions": True,
                "conditional effects": False, "action costs": True, "soft goals": True, "numeric fluents": True}

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid", defer_build=True)

        solutions: int = Field(
            1000, ge=1, le=100000,
            description="LPG's -n: look for up to this many plans, each cheaper than the last (1: its first plan).",
        )
        seed: int = Field(1, ge=0, description="LPG's -seed: its random choices (the same seed, the same plans).")
        params: list[str] = Field(default_factory=list, description="Extra LPG command-line arguments.")

    def __init__(self, options: Options | None = None):
        self.options = options or self.Options()
        self.last_run = None

    def versions(self) -> dict:
        """What it runs on (recorded in the results folder's run.json and summary)."""
        from importlib import metadata  # not at import: `aa plan` never asks

        return {"engines": {"up-lpg": metadata.version("up-lpg")}}

    @property
    def configuration(self) -> str:
        o = self.options
        return " ".join([f"-n {o.solutions} -seed {o.seed}", *o.params])

    optimal = False

    def command(self, time_limit: float) -> list[str]:
        o = self.options
        return [str(binary()), "-o", "domain.pddl", "-f", "problem.pddl", "-n", str(o.solutions),
                "-seed", str(o.seed), "-cputime", str(max(1, math.ceil(time_limit))), "-out", "plan", *o.params]

    def solve(self, problem: PlanningProblem, time_limit: float) -> PlanResult:
        start = time.monotonic()
        try:
            exe = binary()
        except FileNotFoundError as exc:
            return PlanResult(status=PlanStatus.ERROR, engine=ENGINE, configuration=self.configuration,
                              message=f"{ENGINE}: {exc} (pip install up-lpg)")
        if not os.access(exe, os.X_OK):
            return PlanResult(status=PlanStatus.ERROR, engine=ENGINE, configuration=self.configuration,
                              message=f"{ENGINE}: {exe} is not executable")
        compiled = compile_soft_goals(problem, integer_costs=False)
        with tempfile.TemporaryDirectory(prefix="aa-lpg-") as tmp:
            folder = Path(tmp)
            (folder / "domain.pddl").write_text(compiled.problem.domain)
            (folder / "problem.pddl").write_text(compiled.problem.problem)
            cmd = self.command(time_limit)
            run = run_engine(cmd, folder, time_limit, grace=GRACE, watch="plan*.SOL")
            self.last_run = run
            files = sorted(folder.glob("plan*.SOL"), key=lambda p: _number(p.name), reverse=True)
            texts = [p.read_text(errors="replace") for p in files]  # the best (the last written) first
        shown = ["lpg", *cmd[1:]]
        found = bool(texts)
        if "problem is unsolvable" in run.log or "can not be reached" in run.log:
            # LPG's reachability analysis (it still writes an empty plan file)
            status, note, texts = PlanStatus.UNSOLVABLE, f"{ENGINE}: problem unsolvable (goals unreachable or mutex)", []
        elif not found and (run.killed or run.returncode == 0):
            status = PlanStatus.TIMEOUT
            note = f"{ENGINE} ({self.configuration}): no plan within {time_limit:g} s"
        elif not found:
            status = PlanStatus.ERROR
            note = f"{ENGINE} ({self.configuration}): exit status {run.returncode}: {error_line(run.log, first=True)}"
        else:
            status, note = PlanStatus.SOLVED, None
        for plans in [[parse_lpg_plan(text)] for text in texts] or [[]]:
            # the cheapest plan that replays (one cut short by the kill does not)
            result = finish(compiled, plans, status, engine=ENGINE, configuration=self.configuration,
                            planning_time=0.0, log=run.log, command=shown, message=note)
            if result.solved:
                break
        return result.model_copy(update={"planning_time": time.monotonic() - start,
                                         "log": None if result.solved else result.log})


@hookimpl
def register_planners(register):
    register("lpg", Lpg)
