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

``--guard`` plans each whole day through the act loop instead: the anticipating episode of
the results folder's config with the oracle anticipating the whole rest of the day at the
first call (a horizon as long as the day), the guarded joint plan (``episode.guard``: the
tasks one by one, in groups, by activity, and the joint search, the cheapest of them runs)
and ``--time-limit`` for the call. The planner alone is often lost on 12 to 19 tasks; the
guard's other candidates stand in for it (docs/episodes.md, "the whole day anticipated").

    .venv/bin/python benchmarks/ceiling.py runs/anticipation-pays --guard -j 2   # 300 s a call, 20 minutes for ten days
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from collections import defaultdict
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor, as_completed
from pathlib import Path

from aa_framework.config import load_config
from aa_framework.registry import registry


SHIPPED = {"planner.config": "wastar-restarts", "episode.guard": True}  # configs/default.yaml's


def episodes(folder: Path) -> tuple[dict, dict, dict]:
    """(myopic seconds per seed, anticipating seconds per (horizon, seed), the day per seed: its
    routine, history and episode seed), of the results whose sweep cell agrees with
    :data:`SHIPPED` where it sets those keys."""
    myopic, anticipating, days = {}, defaultdict(dict), {}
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
        days[seed] = {"routine": r["routine"], "history": r["history"], "seed": r.get("seed", 0)}
        anticipating[k][seed] = r["anticipating"]["execution_time"]
        if r.get("myopic"):
            myopic[seed] = r["myopic"]["execution_time"]
    return myopic, dict(anticipating), days


def guarded_day(config_file: str, day: dict, time_limit: float) -> dict:
    """The anticipating episode of ``day`` with the oracle anticipating all of it at the first
    call, guarded, ``time_limit`` seconds for a call (run in a process of its own)."""
    from aa_framework.api import config
    from aa_framework.episode import run_episode
    from aa_framework.setup import setup_of

    t0 = time.monotonic()
    overrides = [f"anticipator.horizon={len(day['routine'])}", f"planner.time_limit={time_limit:g}",
                 "anticipator.plugin=oracle", "episode.guard=true", "episode.strategy=chunk",
                 "planner.config=wastar-restarts", "planner.time_limit_per_task=false"]
    setup = setup_of(config(config_file, overrides))
    out = run_episode(setup, day["routine"], day["history"], anticipate=True, seed=day["seed"])
    first = out["plans"][0] if out["plans"] else {}
    guard = first.get("guard") or {}
    return {"whole_day": out["execution_time"] if out["status"] == "ok" else None, "status": out["status"],
            "winner": guard.get("winner"), "joint": (guard.get("joint") or {}).get("cost"),
            "planning": round(out["planning_time"], 1), "wall": round(time.monotonic() - t0, 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", type=Path, help="a results folder of an episodes sweep over routine.seed")
    ap.add_argument("--config", default=None, help="fast-downward configuration (default: the plugin's default)")
    ap.add_argument("--time-limit", type=float, default=300.0, help="seconds for a day's call (default %(default)s)")
    ap.add_argument("--phases", type=int, default=200, help="strategy phases (default %(default)s)")
    ap.add_argument("--phase-time", type=float, default=1.0, help="strategy CPU seconds per phase (default %(default)s)")
    ap.add_argument("-j", "--jobs", type=int, default=1, help="days planned at once (default %(default)s)")
    ap.add_argument("--guard", action="store_true",
                    help="plan each whole day through the act loop: the oracle anticipates all of it at the "
                         "first call, and the guarded joint plan's cheapest candidate runs")
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/ceiling.json"))
    args = ap.parse_args(argv)
    cfg = load_config(args.results / "config.yaml") if (args.results / "config.yaml").is_file() else None
    reg = registry()
    domain = reg.build("domain", "household")
    scene = domain.scene(cfg.scene if cfg else "default")
    myopic, anticipating, days = episodes(args.results)
    options = {"config": args.config} if args.config else {"phases": args.phases, "phase_time": args.phase_time}
    if args.guard:
        if cfg is None:
            ap.error(f"--guard needs the results folder's config.yaml ({args.results / 'config.yaml'} is missing)")
        options = {"guard": True, "time_limit": args.time_limit}

    def row(seed, planned: dict) -> dict:
        out = {"seed": seed, "tasks": len(days[seed]["routine"]), "myopic": myopic.get(seed),
               "anticipating": {k: v.get(seed) for k, v in sorted(anticipating.items())}, **planned, "options": options}
        print(json.dumps(out), flush=True)
        return out

    def whole_day(seed):
        planner = reg.build("planner", "fast-downward", options)
        problem = domain.problem(scene, scene.state(), domain.goal_of(days[seed]["routine"]), name=f"day-{seed}")
        t0 = time.monotonic()
        result = planner.solve(problem, args.time_limit)
        return row(seed, {"whole_day": result.cost, "status": result.status.value,
                          "wall": round(time.monotonic() - t0, 1), "message": result.message,
                          "configuration": planner.configuration})

    if args.guard:
        with ProcessPoolExecutor(args.jobs) as procs:
            running = {procs.submit(guarded_day, str(args.results / "config.yaml"), days[seed], args.time_limit): seed
                       for seed in sorted(days)}
            rows = sorted((row(running[f], f.result()) for f in as_completed(running)), key=lambda r: r["seed"])
    else:
        with ThreadPoolExecutor(args.jobs) as pool:
            rows = list(pool.map(whole_day, sorted(days)))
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
