"""How far the default strategy's joint plans are from optimal (issue 10).

For the joint problems of ``benchmarks/hand_symmetry.py`` (the default scene's initial
state, the current task + k anticipated tasks of ``Domain.routine(activities=3, seed=S)``),
plans each with the default strategy (``wastar-restarts``, 30 s) and with A* on LM-cut
(``seq-opt-lmcut``, ``--optimal-limit`` seconds): the optimal cost when A* finishes, else the
lower bound it had reached (the last ``f = ...`` of FD's log). Beside them, the same tasks
one by one (each planned alone with the default strategy from the state the previous plan
leaves: the guard's incumbent).

    .venv/bin/python benchmarks/joint_optimal.py                          # k = 6, seeds 0-7, A* 120 s
    .venv/bin/python benchmarks/joint_optimal.py --k 3 --seeds 0 1 2 --optimal-limit 60

Writes every run to benchmarks/results/joint_optimal.json.
"""

from __future__ import annotations

import argparse
import os
import re
import time

from aa_framework.registry import registry
from aa_framework.simulation import World

import rows as rows_file  # benchmarks/rows.py (this script's folder is on the path)


def lower_bound(log: str | None) -> float | None:
    values = [float(v) for v in re.findall(r"f = (\d+(?:\.\d+)?)", log or "")]
    return max(values) if values else None


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--k", type=int, default=6)
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(8)))
    ap.add_argument("--time-limit", type=float, default=30.0, help="the default strategy's limit (default 30)")
    ap.add_argument("--optimal-limit", type=float, default=120.0, help="A*'s limit (default 120)")
    ap.add_argument("--out", default=str(rows_file.RESULTS / "joint_optimal.json"))
    a = ap.parse_args()

    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    world = World(domain.pddl(), scene)
    default = registry().build("planner", "fast-downward", {})
    optimal = registry().build("planner", "fast-downward", {"config": "seq-opt-lmcut"})
    rows = []
    print("| seed | tasks | one by one | default strategy | optimal (or >= bound) | default / optimal |")
    print("|---|---|---|---|---|---|")
    for seed in a.seeds:
        tasks = domain.routine(activities=3, seed=seed)[: a.k + 1]
        facts, seq = scene.state().facts, 0.0
        for t in tasks:  # the incumbent: one task after another
            r = default.solve(domain.problem(scene, type(scene.state())(facts=facts), domain.goal_of([t])), a.time_limit)
            seq += r.cost
            facts = world.run(facts, list(r.steps))[-1] if r.steps else facts
        p = domain.problem(scene, scene.state(), domain.goal_of(tasks))
        t0 = time.monotonic()
        d = default.solve(p, a.time_limit)
        d_wall = time.monotonic() - t0
        t0 = time.monotonic()
        o = optimal.solve(p, a.optimal_limit)
        o_wall = time.monotonic() - t0
        proven = o.status.value == "solved-optimally"
        bound = o.cost if proven else lower_bound(o.log)
        row = {"seed": seed, "k": a.k, "tasks": tasks, "sequential": seq, "default": d.cost, "default_wall": round(d_wall, 2),
               "optimal": o.cost if proven else None, "bound": bound, "optimal_wall": round(o_wall, 2),
               "status": o.status.value, "load": os.getloadavg()[0]}
        rows.append(row)
        shown = f"{bound:g}" if proven else (f">= {bound:g}" if bound is not None else "-")
        ratio = f"{d.cost / bound:.3f}" if d.cost and bound else "-"
        print(f"| {seed} | {len(tasks)} | {seq:g} | {d.cost:g} | {shown} | {'' if proven else '<= '}{ratio} |", flush=True)
    rows_file.append(a.out, rows)


if __name__ == "__main__":
    main()
