"""Cost-aware first plans on joint household problems: which Fast Downward configuration
gives a good plan fast, against seq-opt-lmcut's optimum where it proves one.

    .venv/bin/python benchmarks/planning_cost.py                # the figures in docs/performance.md
    .venv/bin/python benchmarks/planning_cost.py --quick        # a smoke run

Problems as in benchmarks/planning.py: from the default scene's initial state, the task at
``start`` of ``Domain.routine(activities=3, seed=S)`` plus the next ``k`` as one joint goal.
Each configuration runs once per problem (serially, one engine at a time); wall clock is around
``FastDownward.solve`` (PDDL writing, translator, search, plan replay). Writes every run to
benchmarks/results/planning_cost.json and prints a Markdown table.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

from aa_framework.registry import registry

PLUSONE = ("let(hlm, eval_modify_costs(landmark_sum(lm_reasonable_orders_hps(lm_rhw()),pref=true),cost_type=plusone),"
           "let(hff, eval_modify_costs(ff(),cost_type=plusone),")
CANDIDATES = {  # label -> (planner options, time limit)
    "lama-first": ({"config": "lama-first"}, 30),
    "lama-cost-first (wastar w=5)": ({"config": "lama-cost-first"}, 30),
    "lazy_wastar w=3 plusone": ({"search": PLUSONE + "lazy_wastar([hff,hlm],preferred=[hff,hlm],w=3)))"}, 30),
    "lazy_greedy plusone": ({"search": PLUSONE + "lazy_greedy([hff,hlm],preferred=[hff,hlm],reopen_closed=false)))"}, 30),
    "seq-sat-lama-2011 @5 s": ({"config": "seq-sat-lama-2011"}, 5),
}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--specs", default="0:0,1:5,2:3,3:0,4:2", help="seed:start pairs (default %(default)s)")
    ap.add_argument("--ks", default="1,3,6", help="numbers of anticipated tasks (default %(default)s)")
    ap.add_argument("--opt-limit", type=float, default=20.0, help="seq-opt-lmcut time limit, seconds")
    ap.add_argument("--quick", action="store_true", help="one spec, k = 1")
    ap.add_argument("--out", default="benchmarks/results/planning_cost.json")
    args = ap.parse_args(argv)
    specs = [tuple(int(x) for x in s.split(":")) for s in args.specs.split(",")]
    ks = [int(k) for k in args.ks.split(",")]
    if args.quick:
        specs, ks = specs[:1], [1]
    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    records = []
    for k in ks:
        for seed, start in specs:
            tasks = domain.routine(activities=3, seed=seed)[start:start + k + 1]
            problem = domain.problem(scene, scene.state(), domain.goal_of(tasks))
            runs = {"seq-opt-lmcut": ({"config": "seq-opt-lmcut"}, args.opt_limit), **CANDIDATES}
            for label, (options, limit) in runs.items():
                planner = registry().build("planner", "fast-downward", options)
                t = time.monotonic()
                r = planner.solve(problem, limit)
                rec = {"k": k, "seed": seed, "start": start, "tasks": tasks, "config": label, "limit": limit,
                       "status": r.status.value, "cost": r.cost, "length": r.length,
                       "wall": round(time.monotonic() - t, 3)}
                records.append(rec)
                print(json.dumps(rec), flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(records, indent=1))
    print()
    print("| config | k | problems | solved | median wall s | max wall s | mean cost / optimum (where proven) | proven | mean cost / lama-first |")
    print("|---|---|---|---|---|---|---|---|---|")
    for label in CANDIDATES:
        for k in ks:
            rs = [r for r in records if r["config"] == label and r["k"] == k]
            ok = [r for r in rs if r["cost"] is not None]
            ratios, vs_first = [], []
            for r in ok:
                same = [o for o in records if o["k"] == k and o["seed"] == r["seed"] and o["start"] == r["start"]]
                opt = next((o for o in same if o["config"] == "seq-opt-lmcut" and o["status"] == "solved-optimally"), None)
                first = next((o for o in same if o["config"] == "lama-first" and o["cost"]), None)
                if opt and opt["cost"]:
                    ratios.append(r["cost"] / opt["cost"])
                if first:
                    vs_first.append(r["cost"] / first["cost"])
            walls = [r["wall"] for r in ok]
            print(f"| {label} | {k} | {len(rs)} | {len(ok)} | {statistics.median(walls):.2f} | {max(walls):.2f} | "
                  f"{statistics.mean(ratios) if ratios else float('nan'):.3f} | {len(ratios)} | "
                  f"{statistics.mean(vs_first) if vs_first else float('nan'):.3f} |" if ok else
                  f"| {label} | {k} | {len(rs)} | 0 | - | - | - | 0 | - |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
