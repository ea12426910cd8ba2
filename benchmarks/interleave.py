"""Other task orders for the guard's calls: what a call's plan could gain from doing its tasks
in another interleaving of their activities (each activity's tasks kept in their order).

Replays the guarded calls of an anticipation-pays results folder's shipped cell (as
benchmarks/joint_search.py does: the state the agent was in, the call's tasks). For each call,
a beam search over the interleavings of the call's activities, scored by the tasks planned one
by one from the state the earlier ones leave (``--width`` orders kept at each step; the
arrival order is one interleaving); then, for the ``--top`` cheapest complete orders, the
guard's two order-bound candidates over that order: consecutive groups of at most 3, the
cheapest per prefix (dynamic programming), and rolling windows of 3 (each task planned with the
next two, carried out up to its goal). The table sets the cheapest of them beside the plan the
act loop ran (``chosen``) on the calls where it ran all the call's tasks.

    .venv/bin/python benchmarks/interleave.py runs/anticipation-pays --k 6 -j 2

Each plan is a fast-downward ``wastar-restarts`` call of ``--time-limit`` seconds (10); a plan
of a group from a state is made once per call. This is an upper bound on what a guard
candidate over other orders would find in a call, not an episode: a cheaper chunk may leave
the agent where the next one costs more.
"""

from __future__ import annotations

import argparse
import json
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from aa_framework.guard import activity_groups
from aa_framework.model import State
from aa_framework.registry import registry
from aa_framework.simulation import World

from joint_search import problems  # benchmarks/joint_search.py (this script's folder is on the path)


class Orders:
    """One call's plans: groups of its tasks from states, each planned once."""

    def __init__(self, limit: float):
        reg = registry()
        self.domain = reg.build("domain", "household")
        self.scene = self.domain.scene("default")
        self.planner = reg.build("planner", "fast-downward", {"config": "wastar-restarts"})
        self.world = World(self.domain.pddl(), self.scene)
        self.limit, self.made = limit, {}

    def holds(self, tasks, facts) -> bool:
        return set(self.domain.goal_of(list(tasks))) <= facts

    def plan(self, facts, group):
        """(cost, the state it leaves, steps) for ``group`` from ``facts``, or None."""
        key = (facts, tuple(group))
        if key not in self.made:
            if self.holds(group, facts):
                self.made[key] = (0.0, facts, [])
            else:
                pp = self.domain.problem(self.scene, State(facts=facts), self.domain.goal_of(list(group)))
                r = self.planner.solve(pp, self.limit)
                steps = list(r.steps) if r.solved else []
                self.made[key] = ((r.cost, self.world.run(facts, steps)[-1] if steps else facts, steps)
                                  if r.solved else None)
        return self.made[key]

    def beam(self, facts, queues: list[list[str]], width: int) -> list[tuple[float, list[str]]]:
        """The cheapest interleavings of ``queues`` by their tasks one by one: (cost, order)."""
        beam = [(0.0, facts, tuple(0 for _ in queues), [])]
        for _ in range(sum(len(q) for q in queues)):
            grown = []
            for cost, f, pos, order in beam:
                for qi, q in enumerate(queues):
                    if pos[qi] < len(q) and (res := self.plan(f, [q[pos[qi]]])) is not None:
                        at = tuple(p + (i == qi) for i, p in enumerate(pos))
                        grown.append((cost + res[0], res[1], at, order + [q[pos[qi]]]))
            grown.sort(key=lambda x: x[0])
            seen, beam = set(), []
            for x in grown:
                if (x[1], x[2]) not in seen and len(beam) < width:
                    seen.add((x[1], x[2]))
                    beam.append(x)
        tasks = [t for q in queues for t in q]
        return [(c, o) for c, f, _, o in beam if self.holds(tasks, f)]

    def groups(self, facts, order: list[str], most: int = 3) -> float | None:
        """The cheapest plan of ``order`` in consecutive groups of at most ``most``."""
        best: list = [None] * (len(order) + 1)
        best[0] = (0.0, facts)
        for j in range(1, len(order) + 1):
            for g in range(1, min(most, j) + 1):
                if best[j - g] is None or (res := self.plan(best[j - g][1], order[j - g:j])) is None:
                    continue
                if self.holds(order[:j], res[1]) and (best[j] is None or best[j - g][0] + res[0] < best[j][0]):
                    best[j] = (best[j - g][0] + res[0], res[1])
        return best[-1][0] if best[-1] else None

    def rolling(self, facts, order: list[str], window: int = 3) -> float | None:
        """Each task planned with the next ``window - 1``, carried out up to its goal."""
        cost = 0.0
        for i, t in enumerate(order):
            if self.holds(order[:i + 1], facts):
                continue
            res = self.plan(facts, order[i:i + window]) or self.plan(facts, [t])
            cut = None if res is None else self.world.first_achieving(facts, res[2], self.domain.goal_of([t]))
            if cut is None:
                return None
            if cut:
                facts = self.world.run(facts, res[2][:cut])[-1]
                cost += sum(s.cost for s in res[2][:cut])
        return cost if self.holds(order, facts) else None


def one(prob: dict, width: int, top: int, limit: float) -> dict:
    o, t0 = Orders(limit), time.monotonic()
    orders = o.beam(prob["facts"], activity_groups(o.domain.tasks(), prob["tasks"]), width)[:top]
    found = [x for _, order in orders for x in (o.groups(prob["facts"], order), o.rolling(prob["facts"], order))
             if x is not None]
    return {"problem": prob["label"], "tasks": len(prob["tasks"]), "sequential": prob["sequential"],
            "chosen": prob["chosen"], "winner": prob["winner"], "best_one_by_one": orders[0][0] if orders else None,
            "reordered": min(found, default=None), "orders": [order for _, order in orders],
            "wall": round(time.monotonic() - t0, 1)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", type=Path, help="an anticipation-pays results folder (the shipped cell)")
    ap.add_argument("--k", default="6", help="horizons (default %(default)s)")
    ap.add_argument("--width", type=int, default=4, help="orders kept at each step of the beam (%(default)s)")
    ap.add_argument("--top", type=int, default=3, help="orders planned in groups and rolling windows (%(default)s)")
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("-j", "--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/interleave.json"))
    args = ap.parse_args(argv)
    probs = [p for p in problems(args.folder, {int(k) for k in args.k.split(",")}) if len(p["tasks"]) >= 4]
    with ThreadPoolExecutor(args.jobs) as pool:
        rows = list(pool.map(lambda p: one(p, args.width, args.top, args.time_limit), probs))
    print("| call | tasks | one by one | chosen (winner) | best order one by one | reordered: groups, rolling | saves |")
    print("|---|---|---|---|---|---|---|")
    ran = saved = 0.0
    for r in rows:
        full = r["chosen"] is not None
        gain = max(0.0, r["chosen"] - r["reordered"]) if full and r["reordered"] is not None else 0.0
        ran, saved = ran + (r["chosen"] or 0.0), saved + gain
        print(f"| {r['problem']} | {r['tasks']} | {r['sequential']:g} | "
              f"{r['chosen'] if full else 'a prefix'} ({r['winner']}) | {r['best_one_by_one']} | {r['reordered']} | "
              f"{gain:g} |")
    print(f"\n{len(rows)} calls; on those that ran all their tasks, {saved:g} of {ran:g} s saved "
          f"({saved / ran if ran else 0:.3f}); median {sorted(r['wall'] for r in rows)[len(rows) // 2]} s of planning a call")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(rows, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
