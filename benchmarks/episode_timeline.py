"""One household episode, myopic against anticipating, as a timeline picture.

    .venv/bin/python benchmarks/episode_timeline.py [--out docs/img/episode_timeline.png]
        [--activities 2] [--seed 1] [--horizon 3] [--config lama-cost-first] [--time-limit 30]
        [--strategy chunk]

Runs the same routine (the paper's generator) twice with the oracle anticipator, Fast
Downward and the simulator, then draws, per agent, the room it is in over domain time
(walking in grey) and a mark where each task is finished (hollow: it was already done
when it came; ×n when n tasks finish at once). Prints the figures the picture shows and each planner call's tasks and plan cost.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from aa_framework import PlanStep  # noqa: E402
from aa_framework.config import validate_config  # noqa: E402
from aa_framework.episode import run_episode  # noqa: E402
from aa_framework.setup import build  # noqa: E402
from aa_framework.simulation import World  # noqa: E402

COLOURS = {"kitchen": "#e4572e", "livingroom": "#29335c", "bedroom": "#a8c686", "pantry": "#f3a712",
           "garden": "#669bbc"}


def rooms_over_time(setup, record, agent_pred: str = "agent-at"):
    """(start, duration, room or None for walking) per executed step."""
    world = World(setup.domain.pddl(), setup.scene)
    facts = setup.scene.state().facts

    def room(state):
        return next((a[1:-1].split(" ")[1] for a in state if a.startswith(f"({agent_pred} ")), None)

    out = []
    for s in record["trace"]:
        name, *args = s["action"].strip("()").split()
        before = room(facts)
        if s["ok"]:
            facts = world.apply(facts, PlanStep(action=name, args=args))
        after = room(facts)
        out.append((s["start"], s["duration"], None if after != before else after))
    return out


def draw(setup, records: dict[str, dict], out: Path) -> None:
    fig, ax = plt.subplots(figsize=(11, 3.2))
    for row, (label, rec) in enumerate(records.items()):
        y = len(records) - 1 - row
        for start, dur, room in rooms_over_time(setup, rec):
            ax.broken_barh([(start, dur)], (y - 0.3, 0.6), color=COLOURS.get(room, "#bbbbbb") if room else "#d9d9d9",
                           edgecolor="none")
        marks: dict[tuple[float, bool], int] = {}  # tasks finished at the same moment share one mark
        for t in rec["tasks"]:
            hollow = t["status"] == "already-done"
            x = round(t["start"] if hollow else t.get("end", t["start"]), 1)
            marks[(x, hollow)] = marks.get((x, hollow), 0) + 1
        for (x, hollow), n in marks.items():
            my = y + (0.56 if hollow else 0.42)
            ax.plot(x, my, marker="v", markersize=6, color="black", markerfacecolor="white" if hollow else "black")
            if n > 1:
                ax.text(x, my, f"  ×{n}", va="center", ha="left", fontsize=8)
        ax.text(rec["execution_time"], y, f"  {rec['execution_time']:.0f} s, {rec['plan_length']} steps",
                va="center", fontsize=9)
    ax.set_yticks(range(len(records)), list(reversed(list(records))))
    ax.set_ylim(-0.5, len(records) - 0.2)
    ax.set_xlabel("domain time (s)")
    ax.set_xlim(0, max(r["execution_time"] for r in records.values()) * 1.18)
    handles = [Patch(color=c, label=r) for r, c in COLOURS.items()] + [Patch(color="#d9d9d9", label="walking")]
    ax.legend(handles=handles, ncol=6, loc="upper center", bbox_to_anchor=(0.5, -0.28), frameon=False, fontsize=9)
    ax.set_title("rooms visited; ▼ task done, ▽ task already done when it came (×n: n tasks at once)", fontsize=10)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=130)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/img/episode_timeline.png")
    ap.add_argument("--activities", type=int, default=2)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--horizon", type=int, default=3)
    ap.add_argument("--config", default="lama-cost-first", help="Fast Downward config (default %(default)s, as configs/default.yaml)")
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
        f"anticipating (k={a.horizon}, {a.strategy})": run_episode(setup, routine, [], anticipate=True, seed=a.seed),
        "myopic": run_episode(setup, routine, [], anticipate=False, seed=a.seed),
    }
    print("routine:", " ".join(routine))
    for label, r in records.items():
        free = sum(1 for t in r["tasks"] if t["status"] == "already-done")
        print(f"{label}: status {r['status']}, execution {r['execution_time']:.0f} s, plan length {r['plan_length']}, "
              f"planning {r['planning_time']:.1f} s in {r['planner_calls']} calls, {free} tasks already done")
        for plan in r["plans"]:
            print(f"  plan for {', '.join(plan['tasks'])}: {plan['status']}, cost {plan['cost']}")
    draw(setup, records, Path(a.out))
    print("wrote", a.out)


if __name__ == "__main__":
    main()
