"""Joint search strategies on the joint problems that the act loop really met.

Replays the guarded calls of an anticipation-pays results folder (the shipped cell:
``planner.config: wastar-restarts, episode.guard: true``): for each call, the state the agent
was in (the anticipating episode's trace replayed up to the call) and the call's tasks as one
joint goal. Each strategy plans each problem once with ``--time-limit`` (default 30 s, the
default config's per-call limit) through the fast-downward plugin; the table gives the joint
plans' costs against the same tasks one by one (the guard's incumbent, from the record).

    .venv/bin/python benchmarks/joint_search.py runs/anticipation-pays -j 2
    .venv/bin/python benchmarks/joint_search.py runs/anticipation-pays --k 6 --strategies restarts,bounded
    .venv/bin/python benchmarks/joint_search.py runs/anticipation-pays --k 3 --strategies optimal --time-limit 60
    .venv/bin/python benchmarks/joint_search.py runs/anticipation-pays --k 3 --strategies optimal --time-limit 240 \
        --again benchmarks/results/joint_search.json --out benchmarks/results/joint_search_240.json

``optimal`` is A* on LM-cut (``seq-opt-lmcut``): the optimal cost of each call's tasks as one
joint goal when it finishes, else the lower bound it had reached (the last ``f = ...`` of FD's
log); the table then sets it beside the plan the act loop really ran for those tasks (the
guard's winner, ``chosen``): how much cheaper any chunk planner could have made that call.

Other search families than the restarts' (FF and landmarks), for comparison: ``wlmcut-2``
(weighted A* on LM-cut, w = 2), ``typed`` (type-based exploration on FF), ``eager-ff``, ``add``,
``cg``, ``cea`` (weighted A* w = 5, 3, 2 on that heuristic, costs + 1):

    .venv/bin/python benchmarks/joint_search.py DIR --k 6 --strategies restarts,typed,eager-ff,add,cg,cea \
        --time-limit 15 -j 2 --out benchmarks/results/joint_search_heuristics.json

The restarts' second try on every problem (``restarts-cost``: the same phases after a
cost-aware first phase, what the plugin runs when the greedy first phase is lost) and that
first phase alone (``cost-first``, lama-cost-first's one plan):

    .venv/bin/python benchmarks/joint_search.py DIR --k 6 --strategies restarts,restarts-cost,cost-first --time-limit 20 -j 2

A strategy of your own, named on the command line: ``--strategy NAME=OPTIONS``, OPTIONS a YAML
mapping of the fast-downward plugin's options (or another planner's, with ``plugin``),
repeatable; each NAME is then run as if it were in ``--strategies``:

    .venv/bin/python benchmarks/joint_search.py DIR --k 6 --strategies restarts \
        --strategy 'w3={search: "let(h,ff(),lazy_wastar([h],preferred=[h],w=3))"}' --strategy 'lpg-4={plugin: lpg, seed: 4}'

LPG (the ``lpg`` planner, local search on planning graphs; seeds 1, 2, 3) beside the restarts:

    .venv/bin/python benchmarks/joint_search.py DIR --k 6 --strategies restarts,lpg,lpg-2,lpg-3 --time-limit 10 \
        --out benchmarks/results/joint_search_lpg.json

Writes every run to benchmarks/results/joint_search.json (or ``--out``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from aa_framework.errors import PluginError
from aa_framework.model import PlanStep, State
from aa_framework.registry import registry
from aa_framework.simulation import World

from aa_plugins.fast_downward import restarts
from joint_optimal import lower_bound  # benchmarks/joint_optimal.py (this script's folder is on the path)


def _phases(h: str, kind: str = "lazy_wastar") -> str:
    """Weighted A* w = 5, 3, 2 (2 s each, FD's iterated search) on one heuristic, costs + 1."""
    ph = ",".join(f"{kind}([h],preferred=[h],w={w},max_time=2)" for w in (5, 3, 2))
    return f"let(h,eval_modify_costs({h}(),cost_type=plusone),iterated([{ph}],pass_bound=false,repeat_last=false))"


# greedy search with type-based exploration (Xie et al.), then wA* w = 3 with it, on FF, costs + 1
_TYPED = ("let(h,eval_modify_costs(ff(),cost_type=plusone),iterated(["
          "eager(alt([single(h),single(h,pref_only=true),type_based([h,g()])]),preferred=[h],max_time=3),"
          "eager(alt([tiebreaking([sum([g(),weight(h,3)]),h]),type_based([h,g()])]),preferred=[h],reopen_closed=true,max_time=3)"
          "],pass_bound=false,repeat_last=false))")

# name -> fast-downward plugin options (or another planner's: ``plugin``)
STRATEGIES: dict[str, dict] = {
    "restarts": {"config": "wastar-restarts"},
    "bounded": {"config": "wastar-restarts", "bounded": True},
    "bounded-100": {"config": "wastar-restarts", "bounded": True, "phases": 100},
    "phase-2s": {"config": "wastar-restarts", "phase_time": 2},
    "phase-3s": {"config": "wastar-restarts", "phase_time": 3},
    "restarts-300": {"config": "wastar-restarts", "phases": 300},
    # the restarts' second try on every problem (the plugin runs it only when the greedy first phase is lost)
    "restarts-cost": {"search": restarts(32, 1.0, first="cost")},
    "cost-first": {"config": "lama-cost-first", "fallback": None},  # its first phase alone: one plan
    "wlmcut-2": {"search": "eager_wastar([lmcut()],w=2)"},
    "typed": {"search": _TYPED},
    "eager-ff": {"search": _phases("ff", "eager_wastar")},
    "add": {"search": _phases("add")},
    "cg": {"search": _phases("cg")},
    "cea": {"search": _phases("cea")},
    "lpg": {"plugin": "lpg"},  # LPG-td (local search on planning graphs), seed 1
    "lpg-2": {"plugin": "lpg", "seed": 2},
    "lpg-3": {"plugin": "lpg", "seed": 3},
    "optimal": {"config": "seq-opt-lmcut"},
    "optimal-bjolp": {"config": "seq-opt-bjolp"},
    "optimal-ms": {"config": "seq-opt-merge-and-shrink"},
}


def parse_step(text: str) -> PlanStep:
    action, *args = text.strip("()").split()
    return PlanStep(action=action, args=args)


def guarded_calls(folder: Path, domain, scene, keep=lambda row: True):
    """The guarded calls of a results folder's anticipating episodes whose tasks one by one
    (the incumbent) planned at least two tasks: ``(row, call index, plan record, the state the
    agent was in)``, that state replayed from the episode's trace; ``keep`` picks the rows."""
    world = World(domain.pddl(), scene)
    for line in (folder / "results.jsonl").open():
        r = json.loads(line)
        a = r.get("anticipating") or {}
        if not a or not keep(r):
            continue
        ok = [parse_step(t["action"]) for t in a.get("trace", []) if t["ok"]]
        for i, p in enumerate(a.get("plans", [])):
            g = p.get("guard")
            if not g or g["sequential"]["cost"] is None or len(g["sequential"]["costs"]) < 2:
                continue
            facts = scene.state().facts
            if p["from_step"]:
                facts = world.run(facts, ok[: p["from_step"]])[-1]
            yield r, i, p, facts


def problems(folder: Path, ks: set[int]) -> list[dict]:
    """The distinct joint problems of the shipped cell's guarded calls at the horizons ``ks``."""
    domain = registry().build("domain", "household")
    shipped = lambda r: (r["cell"].get("planner.config") == "wastar-restarts" and r["cell"].get("episode.guard")  # noqa: E731
                         and r["anticipating"]["horizon"] in ks)
    out, seen = [], set()
    for r, i, p, facts in guarded_calls(folder, domain, domain.scene("default"), keep=shipped):
        c, a, g = r["cell"], r["anticipating"], p["guard"]
        tasks = g["sequential"]["tasks"]
        key = (facts, tuple(tasks))
        if key in seen:
            continue
        seen.add(key)
        grouped = g["grouped"].get(str(len(tasks)))
        chosen = p["cost"] if p["tasks"] == tasks and p["status"].startswith("solved") else None
        out.append({"label": f"seed {c['routine.seed']} k={a['horizon']} call {i}", "k": a["horizon"],
                    "tasks": tasks, "facts": facts, "sequential": g["sequential"]["cost"],
                    "grouped": grouped["cost"] if grouped else None, "shipped_joint": g["joint"]["cost"],
                    "chosen": chosen, "winner": g.get("winner")})
    return out


def planner_of(name: str):
    """The planner of strategy ``name``: its options, to the fast-downward plugin or the one
    its ``plugin`` names."""
    options = dict(STRATEGIES[name])
    return registry().build("planner", options.pop("plugin", "fast-downward"), options)


def run(name: str, prob: dict, limit: float) -> dict:
    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    planner = planner_of(name)
    pp = domain.problem(scene, State(facts=prob["facts"]), domain.goal_of(prob["tasks"]))
    t0 = time.monotonic()
    r = planner.solve(pp, limit)
    proven = r.status.value == "solved-optimally"
    return {"strategy": name, "problem": prob["label"], "k": prob["k"], "status": r.status.value, "cost": r.cost,
            "sequential": prob["sequential"], "grouped": prob["grouped"], "chosen": prob["chosen"],
            "winner": prob["winner"], "proven": proven,
            "bound": (r.cost if proven else lower_bound(r.log)) if name.startswith("optimal") else None,
            "wall": round(time.monotonic() - t0, 2)}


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
    fewer = [r for r in rows if r["strategy"].startswith("optimal") and r["chosen"] is None and r["proven"]]
    if fewer:
        missed = [r for r in fewer if r["bound"] < r["sequential"]]
        print(f"\nCalls where the act loop ran fewer than all the tasks (nothing joint paid), optimum proven: "
              f"{len(fewer)}; where a joint plan cheaper than the tasks one by one exists: {len(missed)} "
              f"({sum(r['sequential'] - r['bound'] for r in missed):g} s of saving missed)")
    opt = [r for r in rows if r["strategy"].startswith("optimal") and r["chosen"] is not None]
    if opt:
        print("\nThe plans the act loop ran (chosen) against an optimal planner (the optimum, or its lower bound):\n")
        print("| strategy | k | calls | proven optimal | chosen (sum) | optimum or bound (sum) | chosen / bound | "
              "chosen = optimum | sequential / chosen |")
        print("|---|---|---|---|---|---|---|---|---|")
        for name, k in sorted({(r["strategy"], r["k"]) for r in opt}):
            mine = [r for r in opt if r["strategy"] == name and r["k"] == k]
            proven = [r for r in mine if r["proven"]]
            ch = sum(r["chosen"] for r in mine)
            bd = sum(r["bound"] or 0 for r in mine)
            same = sum(1 for r in proven if r["chosen"] <= r["bound"] + 1e-6)
            print(f"| {name} | {k} | {len(mine)} | {len(proven)} | {ch:g} | {bd:g} | "
                  f"{ch / bd if bd else float('nan'):.3f} | {same} of {len(proven)} | "
                  f"{sum(r['sequential'] for r in mine) / ch:.3f} |")


def parse_strategy(given: str, ap: argparse.ArgumentParser) -> tuple[str, dict]:
    """``NAME=OPTIONS`` (``--strategy``): the name and the planner options, a YAML mapping."""
    import yaml

    name, sep, text = given.partition("=")
    if not sep or not name.strip():
        ap.error(f"--strategy {given!r}: expected NAME=OPTIONS, e.g. 'w3={{search: \"...\"}}'")
    try:
        options = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        ap.error(f"--strategy {name}: OPTIONS is not YAML: {exc}")
    if not isinstance(options, dict):
        ap.error(f"--strategy {name}: OPTIONS must be a mapping of planner options, got {text!r}")
    return name.strip(), options


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", type=Path, help="an anticipation-pays results folder")
    ap.add_argument("--k", default="3,6", help="horizons (default %(default)s)")
    ap.add_argument("--strategies", default="restarts,bounded,bounded-100", help="of: " + ", ".join(STRATEGIES) + " (default: %(default)s)")
    ap.add_argument("--strategy", action="append", default=[], metavar="NAME=OPTIONS",
                    help="a strategy of your own: NAME=a YAML mapping of planner options (repeatable; run beside --strategies)")
    ap.add_argument("--time-limit", type=float, default=30.0)
    ap.add_argument("-j", "--jobs", type=int, default=1)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/joint_search.json"))
    ap.add_argument("--again", type=Path, default=None,
                    help="an earlier run's JSON: keep its proven-optimal runs, run only the others again")
    args = ap.parse_args(argv)
    names = args.strategies.split(",")
    for given in args.strategy:
        name, options = parse_strategy(given, ap)
        STRATEGIES[name] = options
        names += [name] if name not in names else []
    unknown = [n for n in names if n not in STRATEGIES]
    if unknown:
        ap.error(f"unknown strategies {', '.join(unknown)}; known: {', '.join(STRATEGIES)} (or --strategy NAME=OPTIONS)")
    for n in names:  # a planner or an option that does not exist: said before anything is planned
        try:
            planner_of(n)
        except PluginError as exc:
            ap.error(f"strategy {n}: {exc}")
    probs = problems(args.folder, {int(k) for k in args.k.split(",")})
    rows = []
    if args.again:  # keep what an earlier run proved optimal, run the rest again
        earlier = json.loads(args.again.read_text())
        rows = [r for r in earlier if r.get("proven")]
        done = {(r["strategy"], r["problem"]) for r in rows}
        print(f"{len(rows)} runs kept from {args.again} (proven optimal)")
    else:
        done = set()
    print(f"{len(probs)} problems; load average before: {os.getloadavg()}")
    jobs = [(n, p) for p in probs for n in names if (n, p["label"]) not in done]
    with ThreadPoolExecutor(args.jobs) as pool:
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
