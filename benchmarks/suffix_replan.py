"""Replanning the rest of a joint plan after each task's goal (issue 10): does it get cheaper?

    .venv/bin/python benchmarks/suffix_replan.py                     # k = 6, seeds 0-7, 2 passes
    .venv/bin/python benchmarks/suffix_replan.py --k 3 --seeds 0 1 2 --passes 1

A receding agent plans every task with its k next ones from where the previous plan left
it, and keeps the old plan when the new one is no cheaper: many joint searches from the
states along one plan. This measures that search inside one chunk. For the joint problems
of benchmarks/hand_symmetry.py (the default scene's initial state, the current task + k
anticipated tasks of ``Domain.routine(activities=3, seed=S)``), the default strategy's joint
plan (30 s x (k + 1)) is cut after the first state where tasks 1..i all hold, and the rest
is planned again from there (all k + 1 goals, the default strategy, ``--limit`` seconds,
bounded by the rest's cost); a cheaper rest is spliced in. i runs from 1 to k, and the
passes repeat while one splice was made. Writes every run to
benchmarks/results/suffix_replan.json.
"""

from __future__ import annotations

import argparse
import os
import time

from aa_framework.model import State
from aa_framework.registry import registry
from aa_framework.simulation import World

import rows as rows_file  # benchmarks/rows.py (this script's folder is on the path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--k", type=int, default=6)
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(8)))
    ap.add_argument("--passes", type=int, default=2)
    ap.add_argument("--limit", type=float, default=30.0, help="seconds for each replanned rest (default 30)")
    ap.add_argument("--out", default=str(rows_file.RESULTS / "suffix_replan.json"))
    a = ap.parse_args()

    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    world = World(domain.pddl(), scene)
    planner = registry().build("planner", "fast-downward", {})
    rows = []
    print("| seed | joint plan | rests replanned | after | splices (i: rest before -> after) | seconds |")
    print("|---|---|---|---|---|---|")
    for seed in a.seeds:
        tasks = domain.routine(activities=3, seed=seed)[: a.k + 1]
        init = scene.state().facts
        goal = domain.goal_of(tasks)
        joint = planner.solve(domain.problem(scene, scene.state(), goal), 30.0 * (a.k + 1))
        steps, cost = list(joint.steps), joint.cost
        t0, calls, splices = time.monotonic(), 0, []
        for _ in range(a.passes):
            spliced = False
            for i in range(1, len(tasks)):
                states = [init] + world.run(init, steps)
                done = [domain.goal_of([t]) for t in tasks[:i]]
                cut = next((n for n, f in enumerate(states) if all(State(facts=f).holds(g) for g in done)), None)
                if cut is None or cut >= len(steps):
                    continue
                before = sum(s.cost for s in steps[:cut])
                rest = cost - before
                problem = domain.problem(scene, State(facts=states[cut]), goal).model_copy(update={"bound": rest})
                r = planner.solve(problem, a.limit)
                calls += 1
                if r.solved and r.cost < rest - 1e-6:
                    steps, cost, spliced = steps[:cut] + list(r.steps), before + r.cost, True
                    splices.append((i, rest, r.cost))
            if not spliced:
                break
        seconds = time.monotonic() - t0
        rows.append({"seed": seed, "k": a.k, "tasks": tasks, "joint": joint.cost, "after": cost, "calls": calls,
                     "splices": splices, "seconds": round(seconds, 1), "load": os.getloadavg()[0]})
        shown = ", ".join(f"{i}: {x:g} -> {y:g}" for i, x, y in splices) or "-"
        print(f"| {seed} | {joint.cost:g} | {calls} | {cost:g} | {shown} | {seconds:.1f} |", flush=True)
    rows_file.append(a.out, rows)


if __name__ == "__main__":
    main()
