"""Where a day's execution time goes: travel, picking up and putting down, the rest.

Reads an episodes results folder (configs/anticipation-pays.yaml's shipped cell, or any
household folder of episodes with `compare: [myopic]`) and splits each agent's executed
steps by action: `go` (travel between rooms), `pick-up`/`put-*` (hands), and every other
action (cooking, washing, mowing...: mostly the work itself, which a joint plan saves on only
where it avoids a second machine cycle or the like). The table says how much of each the
anticipating agent saved, day by day; a last line sets the anticipating agent's calls beside
the same tasks one by one from the state each call began in (the guard's incumbents).

    .venv/bin/python benchmarks/travel.py runs/anticipation-pays-default
    .venv/bin/python benchmarks/travel.py DIR --k 6
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from pays import rows as trials  # benchmarks/pays.py (this script's folder is on the path)


def kind(action: str) -> str:
    name = action.strip("()").split()[0]
    if name == "go":
        return "travel"
    if name.startswith(("pick", "put")):
        return "hands"
    return "work"


def split(trace: list[dict]) -> Counter:
    out: Counter = Counter()
    for t in trace:
        if t["ok"]:
            out[kind(t["action"])] += t["duration"]
    return out


def incumbents(plans: list[dict]) -> tuple[float, float]:
    """The anticipating agent's calls: the tasks each plan ran, one by one from the state the
    call began in (the guard's incumbent, its first costs), and what the plans that ran cost."""
    one_by_one = ran = 0.0
    for p in plans:
        costs = ((p.get("guard") or {}).get("sequential") or {}).get("costs")
        one_by_one += sum(costs[:len(p["tasks"])]) if costs else (p["cost"] or 0.0)
        ran += p["cost"] or 0.0
    return one_by_one, ran


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("folder", type=Path, help="an episodes results folder (with the myopic agent beside)")
    ap.add_argument("--k", type=int, default=None, help="only the trials of this horizon")
    args = ap.parse_args(argv)

    results = args.folder / "results.jsonl"
    if not results.is_file():
        raise SystemExit(f"error: no results.jsonl in {args.folder} (an `aa run` output folder of episodes)")
    rows = [r for r in trials(args.folder) if args.k is None or r["anticipating"]["horizon"] == args.k]
    if not rows:
        raise SystemExit(f"error: no trials with both agents in {results}")
    head = "| seed | k | myopic: travel / hands / work (s) | anticipating: travel / hands / work (s) | travel saved | ratio |"
    print(head)
    print("|" + "---|" * (head.count("|") - 1))
    total = {"myopic": Counter(), "anticipating": Counter()}
    one_by_one = ran = 0.0
    for r in sorted(rows, key=lambda r: (r["anticipating"]["horizon"], r["cell"].get("routine.seed", 0))):
        m, a = split(r["myopic"]["trace"]), split(r["anticipating"]["trace"])
        total["myopic"].update(m)
        total["anticipating"].update(a)
        i, c = incumbents(r["anticipating"]["plans"])
        one_by_one, ran = one_by_one + i, ran + c
        saved = 1 - a["travel"] / m["travel"] if m["travel"] else 0.0
        ratio = r["anticipating"]["execution_time"] / r["myopic"]["execution_time"]
        print(f"| {r['cell'].get('routine.seed', '-')} | {r['anticipating']['horizon']} | "
              f"{m['travel']:g} / {m['hands']:g} / {m['work']:g} | {a['travel']:g} / {a['hands']:g} / {a['work']:g} | "
              f"{saved:.0%} | {ratio:.3f} |")
    m, a = total["myopic"], total["anticipating"]
    whole = m["travel"] + m["hands"] + m["work"]
    print(f"\nall trials: myopic {whole:g} s, of which travel {m['travel'] / whole:.1%}, hands {m['hands'] / whole:.1%}, "
          f"work {m['work'] / whole:.1%}; anticipating travel {a['travel'] / m['travel']:.3f}, "
          f"hands {a['hands'] / m['hands']:.3f}, work {a['work'] / m['work']:.3f} of the myopic agent's")
    print(f"the anticipating agent's calls: their tasks one by one from the state each call began in {one_by_one:g} s "
          f"({one_by_one / whole:.3f} of the myopic days: what the states the chunks left cost), the plans that ran "
          f"{ran:g} s ({ran / one_by_one:.3f} of that)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
