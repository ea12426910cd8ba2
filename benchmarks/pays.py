"""Does anticipation pay? The anticipating / myopic execution-time ratios of an episodes sweep
over routine seeds, per sweep cell without the seed: mean, the worst day, the days above 1.

    .venv/bin/aa run configs/anticipation-pays.yaml -j 2
    .venv/bin/python benchmarks/pays.py runs/anticipation-pays [--per-day] [--seeds 1-10]

Each trial's ratio is against its own myopic run (same day, same planner); pairs where
either agent failed a task are left out and counted. Distinct days: the paper's generator
gives some seeds the same routine (seeds 6 and 10, 7 and 8 with three activities), so the
mean over distinct routines is printed beside the mean over seeds.
"""

from __future__ import annotations

import argparse
import json
import statistics
from collections import defaultdict
from pathlib import Path


def rows(folder: Path) -> list[dict]:
    out = []
    for line in (folder / "results.jsonl").read_text().splitlines():
        try:
            r = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(r, dict) and r.get("anticipating") and r.get("myopic"):
            out.append(r)
    return out


def seeds(text: str) -> set[int]:
    """``1-10`` or ``11,13,18`` (or both: ``1-3,7``) as a set of seeds."""
    out: set[int] = set()
    try:
        for part in text.split(","):
            lo, _, hi = part.strip().partition("-")
            out.update(range(int(lo), int(hi or lo) + 1))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: seeds are like 1-10 or 11,13,18") from None
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("results", type=Path, help="a results folder of an episodes sweep with compare: [myopic]")
    ap.add_argument("--per-day", action="store_true", help="also print every day's ratio")
    ap.add_argument("--seeds", type=seeds, help="only these routine seeds: 1-10, or 11,13,18 (a sweep over "
                    "the tuning and the fresh days, read one set at a time)")
    args = ap.parse_args(argv)
    cells: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows(args.results):
        if args.seeds is not None and r["cell"].get("routine.seed") not in args.seeds:
            continue
        key = tuple(sorted((k, v if not isinstance(v, (dict, list)) else json.dumps(v, sort_keys=True))
                           for k, v in r["cell"].items() if k != "routine.seed"))
        cells[key].append(r)
    print("| cell | k | days | mean ratio | mean over distinct days | worst day | days > 1.00 | not ok | "
          "mean plan length ratio | execution s, all days (anticipating / myopic) | planning s per day (anticipating / myopic) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for key in sorted(cells, key=lambda k: [str(v) for _, v in k]):
        trials = cells[key]
        k = trials[0]["anticipating"]["horizon"]
        name = ", ".join(f"{a}={b}" for a, b in key if a != "anticipator.horizon") or "-"
        ok = [t for t in trials if t["anticipating"]["status"] == t["myopic"]["status"] == "ok"]
        ratios = [(t["cell"].get("routine.seed"), t["anticipating"]["execution_time"] / t["myopic"]["execution_time"],
                   t["anticipating"]["plan_length"] / t["myopic"]["plan_length"], tuple(t["routine"]), t) for t in ok]
        if not ratios:
            print(f"| {name} | {k} | {len(trials)} | - | - | - | - | {len(trials)} | - | - | - |")
            continue
        distinct = {day: ratio for _, ratio, _, day, _ in ratios}
        worst = max(ratios, key=lambda x: x[1])
        plan_a = statistics.mean(t["anticipating"]["planning_time"] for *_, t in ratios)
        plan_m = statistics.mean(t["myopic"]["planning_time"] for *_, t in ratios)
        exe_a = sum(t["anticipating"]["execution_time"] for *_, t in ratios)
        exe_m = sum(t["myopic"]["execution_time"] for *_, t in ratios)
        print(f"| {name} | {k} | {len(trials)} | {statistics.mean(r for _, r, _, _, _ in ratios):.3f} | "
              f"{statistics.mean(distinct.values()):.3f} ({len(distinct)}) | {worst[1]:.3f} (seed {worst[0]}) | "
              f"{sum(1 for _, r, _, _, _ in ratios if r > 1.0)} | {len(trials) - len(ok)} | "
              f"{statistics.mean(p for _, _, p, _, _ in ratios):.3f} | {exe_a:g} / {exe_m:g} | {plan_a:.0f} / {plan_m:.0f} |")
        if args.per_day:
            for seed, ratio, plen, _, t in sorted(ratios, key=lambda x: x[0] or 0):
                print(f"|   seed {seed} | {k} | | {ratio:.3f} | {t['anticipating']['execution_time']:g} / "
                      f"{t['myopic']['execution_time']:g} s | | | | {plen:.3f} | | |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
