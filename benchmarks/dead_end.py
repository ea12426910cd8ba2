"""Is the laundry's dead end what the joint search is short of? (Measured, not kept.)

Washing a garment before it is collected is a dead end for a goal that collects it
(``(placed-dirty ?g laundry-basket)`` needs it dirty, and nothing makes a garment dirty
again), and the delete-relaxed heuristics do not see it (docs/household.md). This plans the
same problems with the household domain and with a variant in which a dirty garment goes
into the washer only once it has been put down dirty (``collected``, added by
``put-down-dirty``). On problems whose goal collects every garment (``collect_dirty_clothes``)
the variant keeps every plan and removes only branches that cannot reach the goal; elsewhere
it would forbid plans, so only those problems are planned.

Two sets, from an anticipation-pays results folder of the shipped cell:

- ``--calls``: the guarded k = 6 calls that hold ``collect_dirty_clothes`` (the state the
  agent was in, the call's tasks as one joint goal; benchmarks/joint_search.py's problems);
- ``--days``: each day's whole routine from the initial state, as benchmarks/ceiling.py
  plans it.

    .venv/bin/python benchmarks/dead_end.py runs/anticipation-pays --calls --time-limit 30
    .venv/bin/python benchmarks/dead_end.py runs/anticipation-pays --days --time-limit 60 -j 2
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from aa_framework.model import State
from aa_framework.registry import registry

from joint_search import problems  # benchmarks/joint_search.py (this script's folder is on the path)


def variant(domain: str) -> str:
    """The household domain with ``collected`` (put down dirty) needed to load a dirty garment."""
    out = domain.replace("(placed-dirty ?o - item ?r - receptacle)",
                         "(placed-dirty ?o - item ?r - receptacle) (collected ?o - item)", 1)
    out = out.replace("(placed ?o ?r) (placed-dirty ?o ?r)", "(placed ?o ?r) (placed-dirty ?o ?r) (collected ?o)", 1)
    out = out.replace(":precondition (and (agent-at ?l) (in-room ?m ?l) (holding ?h ?g) (idle ?m))",
                      ":precondition (and (agent-at ?l) (in-room ?m ?l) (holding ?h ?g) (idle ?m)"
                      " (or (collected ?g) (not (dirty ?g))))", 1)
    if out.count("collected") != 3:
        raise SystemExit("error: the household domain changed; benchmarks/dead_end.py's variant no longer applies")
    return out


def plan(job: tuple[str, frozenset[str], list[str], float]) -> dict:
    label, facts, tasks, limit = job
    domain = registry().build("domain", "household")
    planner = registry().build("planner", "fast-downward", {"config": "wastar-restarts"})
    pp = domain.problem(domain.scene("default"), State(facts=facts), domain.goal_of(tasks))
    row = {"problem": label, "tasks": len(tasks)}
    for name, p in (("household", pp), ("collected first", pp.model_copy(update={"domain": variant(pp.domain)}))):
        t0 = time.monotonic()
        r = planner.solve(p, limit)
        row[name] = {"cost": r.cost, "wall": round(time.monotonic() - t0, 1)}
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", type=Path, help="an anticipation-pays results folder (the shipped cell)")
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--calls", action="store_true", help="the k = 6 calls that collect the dirty clothes")
    mode.add_argument("--days", action="store_true", help="each day's whole routine from the initial state")
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("-j", "--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/dead_end.json"))
    args = ap.parse_args(argv)

    jobs = []
    if args.calls:
        for p in problems(args.folder, {6}):
            if "collect_dirty_clothes" in p["tasks"]:
                jobs.append((p["label"], p["facts"], p["tasks"], args.time_limit))
    else:
        domain = registry().build("domain", "household")
        start = domain.scene("default").state().facts
        seen = set()
        for line in (args.folder / "results.jsonl").open():
            r = json.loads(line)
            day = tuple(r["anticipating"]["routine"])
            if day not in seen and "collect_dirty_clothes" in day:
                seen.add(day)
                jobs.append((f"seed {r['cell']['routine.seed']} whole day", start, list(day), args.time_limit))
    with ProcessPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(plan, jobs))
    print("| problem | tasks | household: cost (wall s) | collected first: cost (wall s) |")
    print("|---|---|---|---|")
    for r in rows:
        a, b = r["household"], r["collected first"]
        print(f"| {r['problem']} | {r['tasks']} | {a['cost']} ({a['wall']}) | {b['cost']} ({b['wall']}) |")
    both = [r for r in rows if r["household"]["cost"] is not None and r["collected first"]["cost"] is not None]
    if both:
        print(f"\nboth planned: {len(both)} of {len(rows)}; cost {sum(r['household']['cost'] for r in both):g} -> "
              f"{sum(r['collected first']['cost'] for r in both):g}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
