"""One household episode, myopic against anticipating, as a timeline picture.

    .venv/bin/python benchmarks/episode_timeline.py [--out docs/img/episode_timeline.png]
        [--activities 2] [--seed 1] [--horizon 3] [--config wastar-restarts] [--time-limit 30]
        [--strategy chunk]

Runs the same routine (the paper's generator) twice with the oracle anticipator, Fast
Downward and the simulator, then draws, per agent, the room it is in over domain time
(walking in grey) and a mark where each task is finished (hollow: it was already done
when it came; ×n when n tasks finish at once), with :mod:`aa_framework.timeline`, which
`aa show DIR` uses on a results folder too. Prints the figures the picture shows and each
planner call's tasks and plan cost.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from aa_framework import timeline
from aa_framework.config import validate_config
from aa_framework.episode import run_episode
from aa_framework.setup import build


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/img/episode_timeline.png")
    ap.add_argument("--activities", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--horizon", type=int, default=3)
    ap.add_argument("--config", default="wastar-restarts", help="Fast Downward config (default %(default)s, as configs/default.yaml)")
    ap.add_argument("--time-limit", type=float, default=30)
    ap.add_argument("--strategy", default="chunk", choices=["chunk", "receding"])
    a = ap.parse_args()
    setup = build(validate_config({
        "domain": "household",
        "anticipator": {"plugin": "oracle", "horizon": a.horizon, "fallback": None},
        "planner": {"plugin": "fast-downward", "config": a.config, "time_limit": a.time_limit},
        "episode": {"strategy": a.strategy},
    }))
    routine = setup.domain.routine(activities=a.activities, seed=a.seed)
    records = {
        f"anticipating, k={a.horizon} ({a.strategy})": run_episode(setup, routine, [], anticipate=True, seed=a.seed),
        "myopic": run_episode(setup, routine, [], anticipate=False, seed=a.seed),
    }
    print("routine:", " ".join(routine))
    for label, r in records.items():
        free = sum(1 for t in r["tasks"] if t["status"] == "already-done")
        print(f"{label}: status {r['status']}, execution {r['execution_time']:.0f} s, plan length {r['plan_length']}, "
              f"planning {r['planning_time']:.1f} s in {r['planner_calls']} calls, {free} tasks already done")
        for plan in r["plans"]:
            print(f"  plan for {', '.join(plan['tasks'])}: {plan['status']}, cost {plan['cost']}")
    rows = [(label, r, timeline.places(setup.domain.pddl(), setup.scene, r["trace"])) for label, r in records.items()]
    timeline.draw(rows, Path(a.out))
    print("wrote", a.out)


if __name__ == "__main__":
    main()
