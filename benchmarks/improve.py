"""Replanning windows of a plan (aa_framework/improve.py): how much cheaper, at what time.

    .venv/bin/python benchmarks/improve.py                       # household joint problems, k = 6, seeds 0..4
    .venv/bin/python benchmarks/improve.py --config lama-first   # the same from lama-first's plans
    .venv/bin/python benchmarks/improve.py --windows 10 20 --window-search astar-lmcut wastar-2
    .venv/bin/python benchmarks/improve.py --start sequential   # improve the tasks one by one instead

For each household problem (the default scene's initial state, the first k + 1 tasks of
``Domain.routine(activities=3, seed=S)`` as one joint goal; the same files as
benchmarks/fd_driver.py) and, for comparison, the same tasks planned one after another (what
the myopic agent would do): the fast-downward plugin's default search (wastar-restarts, no
improvement; ``--config`` another), then :func:`aa_framework.improve.improve` on its plan with each window size and
window search; with ``--start sequential``, on the plan of the tasks one after another instead
(the guard's incumbent: windows that cross a task's end may merge the two tasks' trips).
Prints a Markdown table and writes every run to ``--out`` (JSON).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

import rows as rows_file  # noqa: E402  benchmarks/rows.py

WINDOW_SEARCHES = {
    "astar-lmcut": "astar(lmcut(),bound={bound})",
    "wastar-2": "lazy_wastar([ff()],w=2,bound={bound})",
    "restarts": None,  # the plugin's default configuration (wastar-restarts), the bound noted only
}


def window_solver(kind: str):
    from aa_plugins.fast_downward import FastDownward

    def solve(problem, seconds):
        template = WINDOW_SEARCHES[kind]
        if template is None:
            fd = FastDownward(FastDownward.Options(switch_after=0))
        else:
            bound = int(round(problem.bound)) if problem.bound is not None else "infinity"
            fd = FastDownward(FastDownward.Options(search=template.format(bound=bound), fallback=None))
        return fd.solve(problem, seconds)

    return solve


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ks", type=int, nargs="+", default=[6])
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--config", default=None, help="the joint search's fast-downward configuration (default: its default)")
    ap.add_argument("--windows", type=int, nargs="+", default=[24])
    ap.add_argument("--window-search", nargs="+", default=["restarts"], choices=sorted(WINDOW_SEARCHES))
    ap.add_argument("--time-limit", type=float, default=30.0, help="the joint search's limit, x (k + 1)")
    ap.add_argument("--improve-limit", type=float, default=120.0, help="seconds for the improvement")
    ap.add_argument("--window-limit", type=float, default=10.0)
    ap.add_argument("--start", choices=["joint", "sequential"], default="joint",
                    help="the plan whose windows are replanned (default: the joint search's)")
    ap.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results" / "improve.json")
    args = ap.parse_args()
    os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")

    from aa_framework.improve import improve
    from aa_framework.model import PlanningProblem, State
    from aa_framework.registry import registry
    from aa_plugins.fast_downward import FastDownward
    from fd_driver import household_files

    domain = registry().build("domain", "household")
    planner = FastDownward()
    joint_planner = FastDownward(FastDownward.Options(config=args.config)) if args.config else planner
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        files = household_files(Path(tmp), ks=args.ks, seeds=args.seeds, label="k={k} seed={seed}")
        for label, dfile, pfile in files:
            k = int(label.split()[0][2:])
            seed = int(label.split()[1][5:])
            problem = PlanningProblem(name=pfile.stem, domain=dfile.read_text(), problem=pfile.read_text())
            # the myopic agent's cost for the same tasks: one after another from the state each leaves
            scene = domain.scene("default")
            from aa_framework.simulation import World

            world = World(problem.domain, scene)
            state = scene.state().facts
            seq, seq_steps = 0.0, []
            for task in domain.routine(activities=3, seed=seed)[: k + 1]:
                one = domain.problem(scene, State(facts=state), domain.goal_of([task]))
                r = planner.solve(one, args.time_limit)
                seq += r.cost or 0.0
                seq_steps += list(r.steps)
                for s in r.steps:
                    state = world.apply(frozenset(state), s)
            t0 = time.monotonic()
            joint = joint_planner.solve(problem, args.time_limit * (k + 1))
            t_joint = time.monotonic() - t0
            row = {"problem": label, "k": k, "seed": seed, "sequential": seq, "joint": joint.cost,
                   "joint_seconds": round(t_joint, 2), "length": joint.length, "start": args.start, "improved": {}}
            print(f"{label}: sequential {seq:g}, joint {joint.cost:g} ({joint.length} steps, {t_joint:.1f} s)", flush=True)
            for kind in args.window_search:
                for w in args.windows:
                    start = joint.steps if args.start == "joint" else seq_steps
                    steps, rep = improve(problem, start, window_solver(kind), args.improve_limit,
                                         window=w, window_limit=args.window_limit)
                    row["improved"][f"{kind}/w{w}"] = rep.as_dict()
                    print(f"  {kind} window {w}: {rep.before:g} -> {rep.after:g} in {rep.seconds:.1f} s "
                          f"({rep.improved} of {rep.windows} windows, {rep.passes} passes)", flush=True)
            rows.append(row)
    print()
    keys = [f"{kind}/w{w}" for kind in args.window_search for w in args.windows]
    print("| k | problems | joint / sequential | " + " | ".join(f"{args.start} {x} / sequential (s)" for x in keys) + " |")
    print("|---|---|---|" + "---|" * len(keys))
    for k in args.ks:
        rs = [r for r in rows if r["k"] == k]
        base = statistics.mean(r["joint"] / r["sequential"] for r in rs)
        cells = []
        for key in keys:
            ratio = statistics.mean(r["improved"][key]["after"] / r["sequential"] for r in rs)
            secs = statistics.median(r["improved"][key]["seconds"] for r in rs)
            both = statistics.mean(min(r["joint"], r["improved"][key]["after"]) / r["sequential"] for r in rs)
            cells.append(f"{ratio:.3f} ({secs:.1f}; the cheaper of it and joint {both:.3f})")
        print(f"| {k} | {len(rs)} | {base:.3f} | " + " | ".join(cells) + " |")
    rows_file.append(args.out, [{"when": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
                                 "args": {k: str(v) for k, v in vars(args).items()},
                                 "load": [round(x, 2) for x in os.getloadavg()], "rows": rows}])


if __name__ == "__main__":
    main()
