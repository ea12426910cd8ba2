"""Planning time and plan cost on the household domain: the current task plus 0..8
anticipated tasks as one joint goal, per Fast Downward configuration, against the optimum
where seq-opt-lmcut proves it within its limit.

    .venv/bin/python benchmarks/planning.py                  # the figures in docs/performance.md
    .venv/bin/python benchmarks/planning.py --quick          # a 1-minute smoke run

Each problem starts from the default scene's initial state; its tasks are a paper-style
routine (``Domain.routine(activities=3, seed=S)``) from position ``start`` on: the task at
``start`` is the current task, the next ``k`` are the anticipated ones. Runs are serial (one
engine at a time on this 2-core machine). Writes JSON (every run) and prints Markdown tables.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

from aa_framework.registry import registry

ANYTIME = ["seq-sat-fd-autotune-1", "seq-sat-fd-autotune-2", "seq-sat-lama-2011"]
# One-shot first-plan configurations, repeated for timing: FD's unit-cost ``lama-first`` and the
# plugin's cost-aware ``lama-cost-first`` (the default config's planner before wastar-restarts).
FIRST = ["lama-first", "lama-cost-first"]


def problems(domain, specs: list[tuple[int, int]], k: int):
    scene = domain.scene("default")
    for seed, start in specs:
        routine = domain.routine(activities=3, seed=seed)
        tasks = routine[start:start + k + 1]
        if len(tasks) < k + 1:
            continue
        yield (seed, start), tasks, domain.problem(scene, scene.state(), domain.goal_of(tasks))


def run(config: str, problem, limit: float) -> dict:
    planner = registry().build("planner", "fast-downward", {"config": config})
    t = time.monotonic()
    result = planner.solve(problem, limit)
    wall = time.monotonic() - t
    arrivals = sorted(planner.last_run.arrivals.values()) if planner.last_run else []
    return {
        "config": config, "limit": limit, "status": result.status.value, "cost": result.cost,
        "length": result.length, "wall": round(wall, 3), "planning_time": round(result.planning_time, 3),
        "first_plan_engine_s": round(arrivals[0], 3) if arrivals else None, "plans": len(arrivals),
        "message": result.message,
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--specs", default="0:0,1:5,2:3", help="seed:start pairs (default %(default)s)")
    ap.add_argument("--ks", default="0,1,2,3,4,5,6,7,8", help="numbers of anticipated tasks for the first-plan configurations and the optimum")
    ap.add_argument("--anytime-ks", default="1,3,6", help="numbers of anticipated tasks for the anytime configurations")
    ap.add_argument("--anytime-specs", type=int, default=2, help="how many of the specs the anytime runs use")
    ap.add_argument("--repeat", type=int, default=3, help="first-plan repetitions per problem and configuration (timing)")
    ap.add_argument("--limit", type=float, default=30.0, help="anytime and optimal time limit, seconds")
    ap.add_argument("--out", default="benchmarks/results/planning.json")
    ap.add_argument("--quick", action="store_true", help="tiny run: ks 0,6, 1 spec, 5 s limits")
    args = ap.parse_args(argv)
    specs = [tuple(int(x) for x in s.split(":")) for s in args.specs.split(",")]
    ks = [int(k) for k in args.ks.split(",")]
    anytime_ks = [int(k) for k in args.anytime_ks.split(",")]
    if args.quick:
        specs, ks, anytime_ks, args.limit, args.repeat, args.anytime_specs = specs[:1], [0, 6], [6], 5.0, 1, 1

    domain = registry().build("domain", "household")
    records: list[dict] = []
    started = time.monotonic()
    optimum: dict[tuple, float] = {}
    hopeless: set[tuple] = set()  # specs whose optimum timed out at a smaller k
    for k in ks:
        for spec, tasks, problem in problems(domain, specs, k):
            base = {"seed": spec[0], "start": spec[1], "k": k, "tasks": tasks}
            for config in FIRST:
                for _ in range(args.repeat):
                    records.append({**base, **run(config, problem, args.limit)})
            if spec not in hopeless:
                rec = {**base, **run("seq-opt-lmcut", problem, args.limit)}
                records.append(rec)
                if rec["status"] == "solved-optimally":
                    optimum[(spec, k)] = rec["cost"]
                else:
                    hopeless.add(spec)
            if k in anytime_ks and spec in specs[:args.anytime_specs]:
                for config in ANYTIME:
                    records.append({**base, **run(config, problem, args.limit)})
            print(f"[{time.monotonic() - started:6.0f} s] k={k} spec={spec} done", file=sys.stderr, flush=True)

    for r in records:
        opt = optimum.get(((r["seed"], r["start"]), r["k"]))
        r["optimum"] = opt
        r["gap_pct"] = round(100 * (r["cost"] - opt) / opt, 2) if opt and r["cost"] is not None else None
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"command": " ".join(["benchmarks/planning.py", *(argv if argv is not None else sys.argv[1:])]),
            "python": platform.python_version(), "machine": platform.machine(),
            "total_s": round(time.monotonic() - started, 1)}
    out.write_text(json.dumps({"meta": meta, "runs": records}, indent=1))
    print(report(records, ks, anytime_ks, args.limit))
    print(f"\n{len(records)} runs in {meta['total_s']} s; JSON: {out}")
    return 0


def report(records: list[dict], ks: list[int], anytime_ks: list[int], limit: float) -> str:
    def med(xs):
        xs = [x for x in xs if x is not None]
        return f"{statistics.median(xs):.2f}" if xs else "-"

    lines = [f"First plan, wall clock incl. translation and validation; optimum by seq-opt-lmcut within {limit:g} s", "",
             "| config | k anticipated | problems | median s | max s | cost / optimum | optimum proven | lmcut median s |",
             "|---|---|---|---|---|---|---|---|"]
    for config in FIRST:
        for k in ks:
            lf = [r for r in records if r["k"] == k and r["config"] == config]
            if not lf:
                continue
            opt = [r for r in records if r["k"] == k and r["config"] == "seq-opt-lmcut"]
            proven = [r for r in opt if r["status"] == "solved-optimally"]
            ratios = [r["cost"] / r["optimum"] for r in lf if r["optimum"] and r["cost"]]
            ratio = f"{statistics.mean(ratios):.3f}" if ratios else "-"
            n = len({(r["seed"], r["start"]) for r in lf})
            lines.append(f"| {config} | {k} | {n} | {med(r['wall'] for r in lf)} | {max(r['wall'] for r in lf):.2f} | "
                         f"{ratio} | {len(proven)}/{len(opt) or n} | {med(r['wall'] for r in proven)} |")
    lines += ["", "First-plan cost, lama-cost-first / lama-first (mean over problems; costs of one-shot runs do not vary)", "",
              "| k anticipated | problems | lama-first mean cost | lama-cost-first mean cost | ratio (mean of per-problem) |",
              "|---|---|---|---|---|"]
    for k in ks:
        cost = {}
        for r in records:
            if r["k"] == k and r["config"] in FIRST and r["cost"] is not None:
                cost.setdefault((r["seed"], r["start"]), {})[r["config"]] = r["cost"]
        both = [c for c in cost.values() if len(c) == len(FIRST)]
        if both:
            lines.append(f"| {k} | {len(both)} | {statistics.mean(c[FIRST[0]] for c in both):.1f} | "
                         f"{statistics.mean(c[FIRST[1]] for c in both):.1f} | "
                         f"{statistics.mean(c[FIRST[1]] / c[FIRST[0]] for c in both):.3f} |")
    lines += ["", f"Anytime configurations, {limit:g} s limit (best plan at the limit)", "",
              "| config | k | problem | status | cost | optimum | gap % | first plan s (engine) | plans | wall s |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        if r["config"] in ANYTIME:
            lines.append(f"| {r['config']} | {r['k']} | seed {r['seed']} @{r['start']} | {r['status']} | {r['cost']} | "
                         f"{r['optimum'] or '-'} | {'-' if r['gap_pct'] is None else r['gap_pct']} | "
                         f"{r['first_plan_engine_s']} | {r['plans']} | {r['wall']:.1f} |")
    return "\n".join(lines)


if __name__ == "__main__":
    raise SystemExit(main())
