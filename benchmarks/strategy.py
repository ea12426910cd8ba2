"""The fast-downward plugin's default strategy (``wastar-restarts``) against FD's own
configurations, on PDDL it was tuned on and on PDDL it was not.

    .venv/bin/python benchmarks/strategy.py                       # household + EAI sample
    .venv/bin/python benchmarks/strategy.py --paper DIR           # + the paper's domain_wog/problem_wog
    .venv/bin/python benchmarks/strategy.py --eai-every 1 -j 2    # the whole EAI corpus
    .venv/bin/python benchmarks/strategy.py --configs wastar-restarts,lama-first,seq-sat-lama-2011,lpg \
        --time-limit 10 -j 2 --out benchmarks/results/strategy_lpg.json   # LPG beside them

Problem sets:
- ``household``: from the default scene's initial state, the first k + 1 tasks of the routine
  of seeds 1 to 5 (``Domain.routine(activities=3, seed=S)``), k = 3 and 6, as one joint goal
  (the tuning set's kind of problem);
- ``EAI``: every ``--eai-every``-th problem of the Embodied Agent Interface's VirtualHome
  corpus shipped in virtualhome-eval (not tuned on);
- ``paper``: the paper's public domain and 17-goal problem (``--paper DIR`` holding
  ``domain_wog.pddl`` and ``problem_wog.pddl`` from the authors' repository
  AnticipateAndAct/AnticipateAndAct; not shipped here).

Each configuration plans each problem once through ``FastDownward.solve`` with ``--time-limit``
(default 60 s); the plans are validated and their costs recomputed by the plugin. Prints a
Markdown table per set and writes every run to benchmarks/results/strategy.json. Wall times
depend on the machine's load (printed); the default strategy's phases are CPU-time limited.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from aa_framework.planning import load_problem
from aa_framework.registry import registry
from fd_driver import household_files  # benchmarks/, beside this script

CONFIGS = ["wastar-restarts", "lama-first", "lama-cost-first", "seq-sat-lama-2011"]
REFERENCE = "seq-sat-lama-2011"


def household(folder: Path) -> list[tuple[str, Path, Path]]:
    return household_files(folder, ks=(3, 6), seeds=range(1, 6), label="s{seed} k={k}")


def eai(every: int) -> list[tuple[str, Path, Path]]:
    import importlib.util

    spec = importlib.util.find_spec("virtualhome_eval")
    if spec is None:
        return []
    root = Path(list(spec.submodule_search_locations)[0]) / "resources" / "virtualhome"
    problems = sorted((root / "problem_pddl").glob("*/*.pddl"))[::every]
    return [(f"{p.parent.name}/{p.name}", root / "virtualhome.pddl", p) for p in problems]


def run(config: str, label: str, domain: Path, problem: Path, limit: float) -> dict:
    reg = registry()
    planner = (reg.build("planner", config, {}) if config in reg.names("planner")  # another planner, e.g. lpg
               else reg.build("planner", "fast-downward", {"config": config}))
    t0 = time.monotonic()
    r = planner.solve(load_problem(domain, problem), limit)
    return {"config": config, "problem": label, "status": r.status.value, "cost": r.cost, "length": r.length,
            "wall": round(time.monotonic() - t0, 2)}


def table(name: str, rows: list[dict], configs: list[str]) -> None:
    problems = sorted({r["problem"] for r in rows})
    cost = {(r["config"], r["problem"]): r["cost"] for r in rows}
    print(f"\n### {name} ({len(problems)} problems)\n")
    print(f"| config | solved | cost / {REFERENCE} (both solved) | costlier than {REFERENCE} | "
          "unsolved where lama-first solved | median wall s | max wall s |")
    print("|---|---|---|---|---|---|---|")
    for c in configs:
        mine = [r for r in rows if r["config"] == c]
        solved = [r for r in mine if r["cost"] is not None]
        pairs = [(cost[(c, p)], cost[(REFERENCE, p)]) for p in problems
                 if cost.get((c, p)) is not None and cost.get((REFERENCE, p)) is not None]
        ratio = sum(a for a, _ in pairs) / sum(b for _, b in pairs) if pairs and sum(b for _, b in pairs) else float("nan")
        worse = sum(1 for a, b in pairs if a > b)
        missed = sum(1 for p in problems if cost.get(("lama-first", p)) is not None and cost.get((c, p)) is None)
        walls = [r["wall"] for r in mine]
        print(f"| {c} | {len(solved)}/{len(mine)} | {ratio:.3f} | {worse} | {missed} | "
              f"{statistics.median(walls):.2f} | {max(walls):.2f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--time-limit", type=float, default=60.0)
    ap.add_argument("--eai-every", type=int, default=10, help="every n-th EAI problem (default %(default)s)")
    ap.add_argument("--paper", type=Path, default=None, help="folder with domain_wog.pddl and problem_wog.pddl")
    ap.add_argument("--no-household", action="store_true")
    ap.add_argument("-j", "--jobs", type=int, default=1, help="runs at once (default %(default)s)")
    ap.add_argument("--configs", default=",".join(CONFIGS),
                    help="FD configurations, or other planners by name (lpg); default %(default)s")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/strategy.json"))
    args = ap.parse_args(argv)
    configs = args.configs.split(",")
    print(f"load average before: {os.getloadavg()}")
    with tempfile.TemporaryDirectory() as tmp:
        sets = {}
        if not args.no_household:
            sets["household"] = household(Path(tmp))
        if args.eai_every > 0:
            sets["EAI"] = eai(args.eai_every)
        if args.paper:
            sets["paper"] = [("problem_wog", args.paper / "domain_wog.pddl", args.paper / "problem_wog.pddl")]
        jobs = [(name, c, *spec) for name, specs in sets.items() for spec in specs for c in configs]
        with ThreadPoolExecutor(args.jobs) as pool:
            results = list(pool.map(lambda j: {"set": j[0], **run(j[1], j[2], j[3], j[4], args.time_limit)}, jobs))
    for r in results:
        print(json.dumps(r))
    for name in sets:
        table(name, [r for r in results if r["set"] == name], configs)
    print(f"\nload average after: {os.getloadavg()}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
