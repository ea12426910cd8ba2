"""The cheapest day on record: for each routine seed, the cheapest anticipating day that any
of the given runs found (any cell, any horizon, any strategy) and the whole-day plans of
benchmarks/ceiling.py, against the myopic day. How far a run's mean ratio is from what these
planners have made of the same days at all, with the whole day known in advance.

    .venv/bin/python benchmarks/best_known.py runs/anticipation-pays runs/receding \\
        --ceiling benchmarks/results/ceiling_guard.json --seeds 1-10

Results folders are episodes sweeps (results.jsonl, each trial with its ``anticipating`` and
``myopic`` episodes; only trials whose two episodes are ``ok``); ceiling files are the JSON
that benchmarks/ceiling.py writes (each day's ``whole_day`` cost, status ``ok``). The myopic
day is the cheapest on record for the seed too (the same in every run here but for
wall-clock noise). Prints a Markdown table and the mean ratio over the seeds.
"""

from __future__ import annotations

import argparse
import json
import statistics
from pathlib import Path

from pays import rows, seeds  # benchmarks/pays.py (this script's folder is on the path)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folders", nargs="*", type=Path, help="episodes results folders")
    ap.add_argument("--ceiling", action="append", default=[], type=Path, help="a benchmarks/ceiling.py JSON (repeatable)")
    ap.add_argument("--seeds", type=seeds, default=None,
                    help="the routine seeds, e.g. 1-10 or 11,13,18,20,21 (default: all found)")
    args = ap.parse_args(argv)
    best: dict[int, tuple[float, str]] = {}  # seed -> (cost, where)
    myopic: dict[int, float] = {}

    def offer(seed: int, cost: float | None, where: str) -> None:
        if cost is not None and (seed not in best or cost < best[seed][0]):
            best[seed] = (cost, where)

    for folder in args.folders:
        for r in rows(folder):
            a, m = r["anticipating"], r["myopic"]
            seed = r.get("cell", {}).get("routine.seed")
            if seed is None or a.get("status") != "ok" or m.get("status") != "ok":
                continue
            myopic[seed] = min(myopic.get(seed, m["execution_time"]), m["execution_time"])
            offer(seed, a["execution_time"], f"{folder.name}, k = {a.get('horizon')}, {a.get('strategy')}")
    for path in args.ceiling:
        for row in json.loads(path.read_text()):
            if row.get("status") == "ok":
                myopic[row["seed"]] = min(myopic.get(row["seed"], row["myopic"]), row["myopic"])
                offer(row["seed"], row.get("whole_day"), f"{path.name}, the whole day")
    days = sorted(args.seeds) if args.seeds else sorted(best)
    missing = [s for s in days if s not in best or s not in myopic]
    if missing:
        raise SystemExit(f"error: no day on record for routine seed(s) {missing}")
    print("| seed | myopic (s) | cheapest anticipating day (s) | ratio | found by |")
    print("|---|---|---|---|---|")
    ratios = []
    for s in days:
        cost, where = best[s]
        ratios.append(cost / myopic[s])
        print(f"| {s} | {myopic[s]:g} | {cost:g} | {ratios[-1]:.3f} | {where} |")
    print(f"\nmean ratio over {len(days)} seeds: {statistics.mean(ratios):.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
