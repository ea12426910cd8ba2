"""Does breaking the two hands' symmetry help the joint search? (issue 10, measured: no)

The household's two hands are interchangeable, so every pick-up can be made with either and
the search meets each holding state twice. This benchmark writes a reformulation of the
domain that removes that choice without changing what a plan can achieve or cost: a free
hand may take an item only when it is the first hand or the hand before it is busy (a
static order ``(first-hand left) (hand-next left right)``, and a fluent ``(busy ?h)`` kept
beside ``(free ?h)``, since FD would split ``(not (free ?g))`` into one operator per thing
the hand could hold). Any plan of the original domain becomes one of the reformulation by
swapping the two hands' names from the step where it takes the second hand while the
first is free (both are free there, so the state is symmetric), at the same cost.

It then plans the same joint problems (the default scene's initial state, the first k + 1
tasks of ``Domain.routine(activities=3, seed=S)``) with the fast-downward plugin in both
forms, one after the other, and prints the plans' costs and wall-clock seconds (each plan
is validated by the plugin in the domain it was planned in; a plan of the ordered domain is
a plan of the original one, since the order only adds preconditions).

    .venv/bin/python benchmarks/hand_symmetry.py                          # wastar-restarts, k = 6, seeds 0-4, 30 s
    .venv/bin/python benchmarks/hand_symmetry.py --config lama-first --seeds 0 1 2 3 4 5 6 7 8 9

Writes every run to benchmarks/results/hand_symmetry.json.
"""

from __future__ import annotations

import argparse
import os
import time

from aa_framework.model import PlanningProblem
from aa_framework.registry import registry

import rows as rows_file  # benchmarks/rows.py (this script's folder is on the path)

# the actions that take an item into a free hand
TAKING = ("pick-up", "unload-washer", "unload-dryer", "unload-dishwasher")
ORDER = "(or (first-hand ?h) (exists (?g - hand) (and (hand-next ?g ?h) (busy ?g))))"


def reformulate_domain(text: str) -> str:
    """The household domain with the hands ordered (see the module's docstring)."""
    text = text.replace(":negative-preconditions", ":negative-preconditions :disjunctive-preconditions :existential-preconditions", 1)
    text = text.replace("(free ?h - hand)", "(free ?h - hand)\n    (busy ?h - hand)\n    (first-hand ?h - hand)\n    (hand-next ?g - hand ?h - hand)", 1)
    out, action = [], None
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("(:action"):
            action = s.split()[1]
        if s.startswith(":precondition") and action in TAKING:
            line = line.replace("(free ?h)", f"(free ?h) {ORDER}", 1)
        if s.startswith(":effect"):
            line = line.replace("(not (free ?h))", "(not (free ?h)) (busy ?h)").replace("(free ?h) (at", "(free ?h) (not (busy ?h)) (at")
        out.append(line)
    text = "\n".join(out)
    if text.count(ORDER) != len(TAKING) or text.count("(busy ?h)") != 4 + 9:
        raise SystemExit("the household domain changed: this reformulation no longer fits it")
    return text


def reformulate_problem(text: str, hands: list[str]) -> str:
    facts = [f"(first-hand {hands[0]})"] + [f"(hand-next {a} {b})" for a, b in zip(hands, hands[1:])]
    return text.replace("(:init", "(:init " + " ".join(facts), 1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="wastar-restarts")
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("--k", type=int, default=6, help="anticipated tasks beside the current one (default 6)")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--out", default=str(rows_file.RESULTS / "hand_symmetry.json"))
    a = ap.parse_args()

    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    hands = [o for o, kind in scene.objects.items() if kind == "hand"]
    planner = registry().build("planner", "fast-downward", {"config": a.config})
    rows = []
    print("| seed | tasks | hands free to choose: cost | s | hands ordered: cost | s |")
    print("|---|---|---|---|---|---|")
    for seed in a.seeds:
        tasks = domain.routine(activities=3, seed=seed)[: a.k + 1]
        p = domain.problem(scene, scene.state(), domain.goal_of(tasks))
        q = PlanningProblem(name=p.name, domain=reformulate_domain(p.domain), problem=reformulate_problem(p.problem, hands))
        row = {"seed": seed, "k": a.k, "config": a.config, "time_limit": a.time_limit, "load": os.getloadavg()[0]}
        for label, prob in (("original", p), ("ordered", q)):
            t = time.monotonic()
            r = planner.solve(prob, a.time_limit)
            row[label] = {"status": r.status.value, "cost": r.cost, "wall": round(time.monotonic() - t, 2), "steps": len(r.steps)}
        rows.append(row)
        o, s = row["original"], row["ordered"]
        print(f"| {seed} | {len(tasks)} | {o['cost']} | {o['wall']} | {s['cost']} | {s['wall']} |", flush=True)
    rows_file.append(a.out, rows)


if __name__ == "__main__":
    main()
