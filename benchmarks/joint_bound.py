"""The guard's joint searches bounded by the cost below which a joint plan would pay.

For each guarded call of a results folder's anticipating episodes (the state replayed from
the trace, the call's tasks as one joint goal), the cost X below which a joint plan would
have had a higher expected gain than every other candidate of that call (c_0 + sum p_i c_i
minus the best other gain, from the call's record: aa_framework/guard.py),
then the shipped restarts twice: unbounded, and with every phase bounded by ceil(X) (FD's
``bound=``, cutoffs on the real cost). A bound that let FD give up quickly where nothing
pays would save the planning time of the calls whose joint plan loses:

    .venv/bin/python benchmarks/joint_bound.py runs/default [TIME_LIMIT]

Prints one line per call: the incumbent's cost, X, what the act loop's joint search found
(and in how long), the winner, then each search's status, cost and wall time.
"""

from __future__ import annotations

import itertools
import math
import operator
import re
import sys
import time
from pathlib import Path

from aa_framework.model import State
from aa_framework.registry import registry
from aa_plugins.fast_downward import restarts

from joint_search import guarded_calls  # benchmarks/joint_search.py (this script's folder is on the path)


def calls(folder: Path, domain, scene) -> list[dict]:
    out = []
    for r, i, p, facts in guarded_calls(folder, domain, scene):
        g = p["guard"]
        costs = g["sequential"]["costs"]
        p_ok = list(itertools.accumulate(g["confidence"], operator.mul))  # right up to task i
        saved = sum(p_ok[j - 1] * costs[j] for j in range(1, len(costs)))
        best_other = max([v for k, v in g["gain"].items() if k != "joint"] + [0.0])
        out.append({"label": f"{r['cell']} call {i} {p['task']}", "tasks": g["sequential"]["tasks"],
                    "facts": facts, "pays_below": costs[0] + saved - best_other,
                    "sequential": g["sequential"]["cost"], "joint": g["joint"], "winner": g.get("winner")})
    return out


def main(argv: list[str]) -> int:
    folder, limit = Path(argv[0]), float(argv[1]) if len(argv) > 1 else 15.0
    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    unbounded = registry().build("planner", "fast-downward", {"config": "wastar-restarts"})
    for c in calls(folder, domain, scene):
        bound = math.ceil(c["pays_below"])
        search = re.sub(r"\)(?=,lazy_|\],pass_bound)", f",bound={bound})", restarts(32, 1.0))
        bounded = registry().build("planner", "fast-downward", {"search": search})
        problem = domain.problem(scene, State(facts=c["facts"]), domain.goal_of(c["tasks"]))
        shown = []
        for name, planner in (("unbounded", unbounded), ("bounded", bounded)):
            t0 = time.monotonic()
            r = planner.solve(problem, limit)
            shown.append(f"{name} {r.status.value} {r.cost} {time.monotonic() - t0:.1f} s")
        j = c["joint"]
        print(f"{c['label']}: k={len(c['tasks'])} incumbent {c['sequential']:g} pays below {c['pays_below']:.0f}; "
              f"act loop's joint {j['cost']} ({j['planning_time']:.1f} s), winner {c['winner']} | " + " | ".join(shown),
              flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
