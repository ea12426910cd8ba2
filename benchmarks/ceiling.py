"""The ceiling: each day's whole routine planned as one problem, beside the myopic and the
anticipating runs of that day. The whole day's plan is the most that anticipation could
save on that day (perfect anticipations of every task, one plan for all of them).

    .venv/bin/aa run configs/anticipation-pays.yaml -j 2          # the episodes
    .venv/bin/python benchmarks/ceiling.py runs/anticipation-pays  # this table

For each routine seed found in the results folder, the whole routine's goals become one
joint goal from the scene's initial state, planned by the fast-downward plugin with the
given configuration (default: its default strategy) and time limit (default 300 s). Writes
every run to benchmarks/results/ceiling.json and prints a Markdown table: per seed, the myopic
day, the anticipating days (one column per horizon), the whole-day plan, and their ratios to
the myopic day.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from aa_framework.config import load_config
from aa_framework.registry import registry


SHIPPED = {"planner.config": "wastar-restarts", "episode.guard": True}  # configs/default.yaml's


def episodes(folder: Path) -> tuple[dict, dict, dict]:
    """(myopic seconds per seed, anticipating seconds per (horizon, seed), the routine per seed),
    of the results whose sweep cell agrees with :data:`SHIPPED` where it sets those keys."""
    myopic, anticipating, routines = {}, defaultdict(dict), {}
    for line in (folder / "results.jsonl").read_text().splitlines():
        try:
            r = json.loads(line)
        except json.JSONDecodeError:
            continue
        if not isinstance(r, dict) or "anticipating" not in r:
            continue
        if any(key in r["cell"] and r["cell"][key] != value for key, value in SHIPPED.items()):
            continue
        seed = r["cell"].get("routine.seed", r.get("seed"))
        k = r["anticipating"]["horizon"]
        routines[seed] = r["routine"]
        anticipating[k][seed] = r["anticipating"]["execution_time"]
        if r.get("myopic"):
            myopic[seed] = r["myopic"]["execution_time"]
    return myopic, dict(anticipating), routines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", type=Path, help="a results folder of an episodes sweep over routine.seed")
    ap.add_argument("--config", default=None, help="fast-downward configuration (default: the plugin's default)")
    ap.add_argument("--time-limit", type=float, default=300.0)
    ap.add_argument("--phases", type=int, default=200, help="strategy phases (default %(default)s)")
    ap.add_argument("--phase-time", type=float, default=1.0, help="strategy CPU seconds per phase (default %(default)s)")
    ap.add_argument("-j", "--jobs", type=int, default=1, help="days planned at once (default %(default)s)")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/ceiling.json"))
    args = ap.parse_args(argv)
    cfg = load_config(args.results / "config.yaml") if (args.results / "config.yaml").is_file() else None
    reg = registry()
    domain = reg.build("domain", "household")
    scene = domain.scene(cfg.scene if cfg else "default")
    myopic, anticipating, routines = episodes(args.results)
    options = {"config": args.config} if args.config else {"phases": args.phases, "phase_time": args.phase_time}

    def whole_day(seed):
        planner = reg.build("planner", "fast-downward", options)
        problem = domain.problem(scene, scene.state(), domain.goal_of(routines[seed]), name=f"day-{seed}")
        t0 = time.monotonic()
        result = planner.solve(problem, args.time_limit)
        row = {"seed": seed, "tasks": len(routines[seed]), "myopic": myopic.get(seed),
               "anticipating": {k: v.get(seed) for k, v in sorted(anticipating.items())},
               "whole_day": result.cost, "status": result.status.value, "wall": round(time.monotonic() - t0, 1),
               "message": result.message, "configuration": planner.configuration, "options": options}
        print(json.dumps(row), flush=True)
        return row

    with ThreadPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(whole_day, sorted(routines)))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1))
    ks = sorted(anticipating)
    print()
    print("| seed | tasks | myopic (s) | " + " | ".join(f"k = {k} (s)" for k in ks) + " | whole day (s) | "
          + " | ".join(f"ratio k = {k}" for k in ks) + " | ratio whole day |")
    print("|" + "---|" * (4 + 2 * len(ks) + 1))
    ratios: dict = defaultdict(list)
    for r in rows:
        m = r["myopic"]
        cells = [r["anticipating"].get(k) for k in ks]
        line = [str(r["seed"]), str(r["tasks"]), f"{m:g}" if m else "-", *(f"{c:g}" if c else "-" for c in cells),
                f"{r['whole_day']:g}" if r["whole_day"] else "-"]
        for k, c in zip(ks, cells):
            line.append(f"{c / m:.3f}" if c and m else "-")
            if c and m:
                ratios[k].append(c / m)
        line.append(f"{r['whole_day'] / m:.3f}" if r["whole_day"] and m else "-")
        if r["whole_day"] and m:
            ratios["day"].append(r["whole_day"] / m)
        print("| " + " | ".join(line) + " |")
    means = [f"{statistics.mean(ratios[k]):.3f}" if ratios[k] else "-" for k in [*ks, "day"]]
    print("| **mean** | | | " + " | ".join("" for _ in ks) + " | | " + " | ".join(f"**{m}**" for m in means) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
