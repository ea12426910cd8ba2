"""Joint search strategies on the joint problems that the act loop really met.

Replays the guarded calls of an anticipation-pays results folder (the shipped cell:
``planner.config: wastar-restarts, episode.guard: true``): for each call, the state the agent
was in (the anticipating episode's trace replayed up to the call) and the call's tasks as one
joint goal. Each strategy plans each problem once with ``--time-limit`` (default 30 s, the
default config's per-call limit) through the fast-downward plugin; the table gives the joint
plans' costs against the same tasks one by one (the guard's incumbent, from the record).

    .venv/bin/python benchmarks/joint_search.py runs/anticipation-pays -j 2
    .venv/bin/python benchmarks/joint_search.py runs/anticipation-pays --k 6 --strategies restarts,bounded

Writes every run to benchmarks/results/joint_search.json.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from aa_framework.model import PlanStep, State
from aa_framework.registry import registry
from aa_framework.simulation import World

# name -> fast-downward plugin options
STRATEGIES: dict[str, dict] = {
    "restarts": {"config": "wastar-restarts"},
    "bounded": {"config": "wastar-restarts", "bounded": True},
    "bounded-100": {"config": "wastar-restarts", "bounded": True, "phases": 100},
}


def parse_step(text: str) -> PlanStep:
    action, *args = text.strip("()").split()
    return PlanStep(action=action, args=args)


def problems(folder: Path, ks: set[int]) -> list[dict]:
    domain = registry().build("domain", "household")
    rows = [json.loads(line) for line in (folder / "results.jsonl").open()]
    out, seen = [], set()
    for r in rows:
        c = r["cell"]
        if c.get("planner.config") != "wastar-restarts" or not c.get("episode.guard"):
            continue
        a = r["anticipating"]
        if a["horizon"] not in ks:
            continue
        scene = domain.scene("default")
        world = World(domain.pddl(), scene)
        ok = [parse_step(t["action"]) for t in a["trace"] if t["ok"]]
        for i, p in enumerate(a["plans"]):
            g = p.get("guard")
            if not g or g["sequential"]["cost"] is None or len(g["sequential"]["costs"]) < 2:
                continue
            tasks = g["sequential"]["tasks"]
            facts = scene.state().facts
            if p["from_step"]:
                facts = world.run(facts, ok[: p["from_step"]])[-1]
            key = (facts, tuple(tasks))
            if key in seen:
                continue
            seen.add(key)
            grouped = g["grouped"].get(str(len(tasks)))
            out.append({"label": f"seed {c['routine.seed']} k={a['horizon']} call {i}", "k": a["horizon"],
                        "tasks": tasks, "facts": facts, "sequential": g["sequential"]["cost"],
                        "grouped": grouped["cost"] if grouped else None, "shipped_joint": g["joint"]["cost"]})
    return out


def run(name: str, prob: dict, limit: float) -> dict:
    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    planner = registry().build("planner", "fast-downward", STRATEGIES[name])
    pp = domain.problem(scene, State(facts=prob["facts"]), domain.goal_of(prob["tasks"]))
    t0 = time.monotonic()
    r = planner.solve(pp, limit)
    return {"strategy": name, "problem": prob["label"], "k": prob["k"], "status": r.status.value, "cost": r.cost,
            "sequential": prob["sequential"], "grouped": prob["grouped"], "wall": round(time.monotonic() - t0, 2)}


def table(rows: list[dict], names: list[str]) -> None:
    print("| strategy | k | problems | solved | joint / sequential (sum) | cheaper than sequential | "
          "min(joint, grouped) / sequential | median wall s |")
    print("|---|---|---|---|---|---|---|---|")
    for k in sorted({r["k"] for r in rows}):
        for name in names:
            mine = [r for r in rows if r["strategy"] == name and r["k"] == k]
            solved = [r for r in mine if r["cost"] is not None]
            seq = sum(r["sequential"] for r in mine)
            joint = sum(min(r["cost"], r["sequential"]) if r["cost"] is not None else r["sequential"] for r in mine)
            best = sum(min(x for x in (r["cost"], r["grouped"], r["sequential"]) if x is not None) for r in mine)
            cheaper = sum(1 for r in solved if r["cost"] < r["sequential"])
            print(f"| {name} | {k} | {len(mine)} | {len(solved)} | {joint / seq:.3f} | {cheaper} | {best / seq:.3f} | "
                  f"{statistics.median(r['wall'] for r in mine):.1f} |")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", type=Path, help="an anticipation-pays results folder")
    ap.add_argument("--k", default="3,6", help="horizons (default %(default)s)")
    ap.add_argument("--strategies", default=",".join(STRATEGIES), help="default: %(default)s")
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("-j", "--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/joint_search.json"))
    args = ap.parse_args(argv)
    names = args.strategies.split(",")
    probs = problems(args.folder, {int(k) for k in args.k.split(",")})
    print(f"{len(probs)} problems; load average before: {os.getloadavg()}")
    jobs = [(n, p) for p in probs for n in names]
    with ThreadPoolExecutor(args.jobs) as pool:
        rows = []
        for r in pool.map(lambda j: run(j[0], j[1], args.time_limit), jobs):
            print(json.dumps(r), flush=True)
            rows.append(r)
    table(rows, names)
    print(f"\nload average after: {os.getloadavg()}")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
