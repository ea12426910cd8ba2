"""The local scorer's own time on a day's real scoring steps, against another version of it.

    .venv/bin/python benchmarks/scorer_replay.py --record calls.pkl                  # the default day, Gemma
    git worktree add /tmp/before HEAD~1
    .venv/bin/python benchmarks/scorer_replay.py --replay calls.pkl --against /tmp/before/plugins/llm/local.py

``--record`` runs the day of ``benchmarks/anticipation.py --episode`` (17 tasks, horizon
3, examples, cache off) and keeps every call of ``Scorer.score`` (the prompt's tokens and
the candidates' tokens). ``--replay`` loads one model once and times those calls, after the
first three (which evaluate the day's prefix), with this checkout's ``Scorer.score`` and
with the one of the ``--against`` file on the same scorer, alternately (``--rounds``
rounds, each side first in every other round), so that both see the same machine at the
same time; it prints each side's median and every round.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import pickle
import runpy
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
ROOT = Path(__file__).resolve().parents[1]


def record(path: Path, model: str) -> None:
    from aa_plugins.llm import local

    calls = []
    score = local.Scorer.score

    def recording(self, prefix, candidates):
        calls.append((list(prefix), [list(c) for c in candidates]))
        return score(self, prefix, candidates)

    local.Scorer.score = recording
    sys.argv = ["anticipation.py", "--episode", "--model", model]
    try:
        runpy.run_path(str(ROOT / "benchmarks" / "anticipation.py"), run_name="__main__")
    except SystemExit:
        pass
    path.write_bytes(pickle.dumps({"model": model, "calls": calls}))
    print(f"{len(calls)} scoring calls -> {path}")


def replay(path: Path, against: Path, rounds: int) -> None:
    from aa_plugins.llm import local

    spec = importlib.util.spec_from_file_location("_aa_scorer_before", against)
    before = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(before)
    data = pickle.loads(path.read_bytes())
    calls = data["calls"]
    sc = local.scorer(data["model"].removeprefix("local/"))
    for prefix, cands in calls[:3]:
        sc.score(prefix, cands)
    sides = {"this checkout": local.Scorer.score, f"--against {against}": before.Scorer.score}
    times: dict[str, list[float]] = {name: [] for name in sides}
    for r in range(rounds):
        for name in (list(sides) if r % 2 == 0 else list(sides)[::-1]):
            t = time.perf_counter()
            for prefix, cands in calls[3:]:
                sides[name](sc, prefix, cands)
            times[name].append(time.perf_counter() - t)
    for name, ts in times.items():
        print(f"{name}: median {statistics.median(ts):.2f} s for {len(calls) - 3} steps; rounds {[round(t, 2) for t in ts]}")
    print(f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--record", type=Path, help="run the default day and keep its scoring calls here")
    ap.add_argument("--model", default="local/gemma3", help="with --record (default %(default)s)")
    ap.add_argument("--replay", type=Path, help="time the calls kept in this file")
    ap.add_argument("--against", type=Path, help="with --replay: another version's plugins/llm/local.py")
    ap.add_argument("--rounds", type=int, default=8)
    a = ap.parse_args()
    if a.record:
        record(a.record, a.model)
    elif a.replay and a.against:
        replay(a.replay, a.against, a.rounds)
    else:
        ap.error("--record FILE, or --replay FILE --against LOCAL_PY")


if __name__ == "__main__":
    main()
