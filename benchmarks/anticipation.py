"""Anticipation benchmark: the paper's Table I prompts, per anticipator setting.

Each prompt is one case of the paper's anticipation experiment (aa_framework.experiments.
anticipation_case: three activities picked at random, their first tasks observed, their
remaining tasks the truth) with two earlier days in the prompt. Every setting sees the
same cases. It reports the paper's measures (aa_framework.metrics.anticipation_scores),
what the llm anticipator dropped (hallucinated names, repeats), how often it gave up
(the pipeline would then ask markov), and the wall-clock seconds per anticipation.

    .venv/bin/python benchmarks/anticipation.py                       # local/smollm2, 30 prompts
    .venv/bin/python benchmarks/anticipation.py --episode                # latency per anticipation, one day
    .venv/bin/python benchmarks/anticipation.py --routines --model local/gemma3   # accuracy over seeded days
    .venv/bin/python benchmarks/anticipation.py --model openai/gpt-4o --settings plain,order
    .venv/bin/python benchmarks/anticipation.py --replay 500 --scripted   # the cache-replay target

Latency runs with the response cache off (``--cache`` turns it on); ``--replay N`` runs N
prompts twice with the cache on and times the second pass. Results go to stdout as a
Markdown table and, with ``--json FILE``, as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from collections import Counter

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")
os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")

from aa_framework import Anticipation, AnticipationFailed, AnticipationRequest  # noqa: E402
from aa_framework.experiments import anticipation_case  # noqa: E402
from aa_framework.metrics import anticipation_scores, mean_scores  # noqa: E402
from aa_framework.registry import registry  # noqa: E402
from aa_framework.routines import generate_routine  # noqa: E402

SETTINGS = {
    "plain": {"constrain": "none", "examples": False},
    "plain+examples": {"constrain": "none", "examples": True},
    "order": {"constrain": "order", "examples": False},
    "order+examples": {"constrain": "order", "examples": True},
}


def cases(domain, n: int, seed: int, horizon: int | None) -> list[tuple[dict, AnticipationRequest]]:
    lib = domain.tasks()
    out = []
    for i in range(n):
        case = anticipation_case(lib, 3, seed + i)
        history = domain.history(2, seed + i)
        truth = case["truth"] if horizon is None else case["truth"][:horizon]
        req = AnticipationRequest(observed=case["observed"], horizon=len(truth), tasks=lib,
                                  history=history, seed=seed + i, future=truth)
        out.append((case | {"truth": truth}, req))
    return out


def run(anticipator, items, activities, label: str = "") -> dict:
    rows, seconds, failed, hallucinated, dropped, calls, prompt_tokens = [], [], 0, 0, 0, 0, 0
    for case, req in items:
        started = time.perf_counter()
        try:
            ans = anticipator.anticipate(req)
            predicted = ans.tasks
            hallucinated += len(ans.hallucinated)
            dropped += ans.repeats
            calls += ans.usage.get("calls", 0)
            prompt_tokens += ans.usage.get("prompt_tokens", 0)
        except AnticipationFailed:
            failed += 1
            predicted = []  # scored as anticipating nothing (the pipeline would ask markov)
        seconds.append(time.perf_counter() - started)
        rows.append(anticipation_scores(predicted, case["truth"], activities))
        if label:
            print(f"{label} {len(rows)}/{len(items)}: {seconds[-1]:.1f} s, miss {rows[-1]['miss_ratio']:.2f}",
                  file=sys.stderr, flush=True)
    n = len(items)
    return {
        **mean_scores(rows),
        "gave_up": failed / n,
        "hallucinated": hallucinated / n,
        "dropped_repeats": dropped / n,
        "calls": calls / n,
        "prompt_tokens": prompt_tokens / n,
        "seconds_mean": statistics.mean(seconds),
        "seconds_median": statistics.median(seconds),
        "seconds_max": max(seconds),
    }


def table(results: dict[str, dict]) -> str:
    cols = ["miss_ratio", "poc", "krcc", "incorrect", "repeats", "success", "gave_up", "hallucinated",
            "dropped_repeats", "calls", "seconds_median", "seconds_max"]
    lines = ["| setting | " + " | ".join(cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for name, r in results.items():
        cells = [("-" if r.get(c) is None else f"{r[c]:.3f}") for c in cols]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def replay(reg, domain, args) -> int:
    """Answer N prompts, then answer them again from the response cache, and time both.
    ``--scripted`` answers the first pass with the tests' scripted HTTP server (a model that
    always takes the first allowed task) instead of a real model, since only the replay is timed."""
    items = cases(domain, args.replay, args.seed, args.horizon)
    requests = [r for _, r in items]
    server = None
    # memo off: the second pass is timed reading the disk, not the process's memory of scored steps
    opts: dict = {"model": args.model, "concurrency": 8, "memo": False, **SETTINGS["order+examples"]}
    if args.scripted:
        sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests"))
        from llm_server import ScriptedServer

        def first_allowed(body):
            enum = body["response_format"]["json_schema"]["schema"]["properties"]["task"]["enum"]
            return {"content": json.dumps({"task": enum[0]})}

        server = ScriptedServer(first_allowed).__enter__()
        os.environ["AA_BENCH_KEY"] = "sk-benchmark"
        opts.update(model="openai/scripted", api_base=server.url, api_key_env="AA_BENCH_KEY", structured="schema")
    try:
        with tempfile.TemporaryDirectory() as cache_dir:
            opts.update(cache=True, cache_dir=cache_dir)
            t0 = time.perf_counter()
            first = reg.build("anticipator", "llm", opts).anticipate_many(requests)
            t1 = time.perf_counter()
            calls = server.calls if server else None
            again = reg.build("anticipator", "llm", opts).anticipate_many(requests)
            t2 = time.perf_counter()
            files = sum(len(os.listdir(os.path.join(cache_dir, d))) for d in os.listdir(cache_dir))
    finally:
        if server:
            server.__exit__(None, None, None)
    same = all(getattr(a, "tasks", None) == getattr(b, "tasks", None) for a, b in zip(first, again))
    new_calls = (server.calls - calls) if server else "?"
    print(f"{args.replay} prompts ({opts['model']}, constrain order): first pass {t1 - t0:.1f} s, "
          f"{files} cached responses; replay from the cache {t2 - t1:.2f} s, {new_calls} new calls, "
          f"same answers: {same}")
    return 0


def episode(reg, domain, args) -> int:
    """Latency as the pipeline sees it: one day (3 activities), the same two earlier days,
    an anticipation of ``--horizon`` (default 3) tasks after each observed prefix."""
    lib = domain.tasks()
    day = domain.routine(activities=3, seed=args.seed)
    history = domain.history(2, args.seed)
    horizon = args.horizon or 3
    llm = reg.build("anticipator", "llm", {"model": args.model, "cache": False, "examples": True,
                                            "constrain": "order", "retries": args.retries, **parse_sets(args.set)})
    seconds, calls = [], []
    for k in range(1, len(day)):
        req = AnticipationRequest(observed=day[:k], horizon=horizon, tasks=lib, history=history, seed=args.seed)
        started = time.perf_counter()
        ans = llm.anticipate(req)
        seconds.append(time.perf_counter() - started)
        calls.append(ans.usage.get("calls", 0))
        print(f"{k} observed: {seconds[-1]:.2f} s, {ans.usage.get('prompt_tokens')} prompt tokens, {ans.tasks}",
              file=sys.stderr, flush=True)
    print(f"{args.model}, one day of {len(day)} tasks, horizon {horizon}, {len(seconds)} anticipations: "
          f"first {seconds[0]:.2f} s (cold prompt), median {statistics.median(seconds):.2f} s, "
          f"max {max(seconds):.2f} s, {statistics.mean(calls):.1f} calls each; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    return 0


def parse_sets(items: list[str]) -> dict:
    import yaml

    out = {}
    for item in items:
        key, _, value = item.partition("=")
        out[key] = yaml.safe_load(value)
    return out


class Generator:
    """The references of the routines mode: the best any anticipator can do in expectation,
    knowing the paper's routine generator (not an anticipator a home has). The days it makes
    (``samples`` seeds for each number of activities in ``activities``, far from the
    benchmark's seeds; the real generator) are its prior; after today's tasks so far it
    anticipates, at each position, the task most often there among the days that begin the
    same way (the mode: what maximises the expected matches of ``next`` and ``all k``).
    ``activities=[3]`` knows that today has three activities, as the benchmark's days do;
    ``1..6`` does not."""

    def __init__(self, library, activities: list[int], samples: int = 20_000):
        self.days = Counter(tuple(generate_routine(library, activities=a, seed=10**6 + s))
                            for a in activities for s in range(samples))

    def anticipate(self, request: AnticipationRequest) -> Anticipation:
        k, prefix, out = len(request.observed), tuple(request.observed), []
        alike = [(day, n) for day, n in self.days.items() if day[:k] == prefix]
        for i in range(request.horizon):
            there = Counter()
            for day, n in alike:
                if k + i < len(day) and day[k + i] not in out:
                    there[day[k + i]] += n
            if not there:
                break
            out.append(there.most_common(1)[0][0])
        return Anticipation(tasks=out)


def routines(reg, domain, args) -> int:
    """Next-task accuracy over seeded days, as an episode asks: after each task of the day
    (routine {generator: paper, activities: 3}, seed s; two earlier days with history seed
    s, as a sweep's repetition s-1 of configs/default.yaml has them), anticipate
    ``--horizon`` (3) tasks and compare with what really comes next. ``next`` is the
    share of anticipations whose first task is the true next one; ``all k`` the share of
    positions i where the i-th anticipated task is the i-th true one (the episode's
    ``anticipation_accuracy``). Beside the llm and markov, ``generator`` and ``generator-3``
    (:class:`Generator`): what the days' information allows, knowing how they are made.
    For each anticipator that gives confidences, a second table sets, per position, the
    product of the confidences up to it (what the act loop weighs a joint plan's saving by)
    beside how often the anticipation is right up to there: calibrated, they are equal."""
    lib = domain.tasks()
    horizon = args.horizon or 3
    first, last = (int(x) for x in args.days.split("-"))
    llm = {"model": args.model, "cache": args.cache, "examples": True, **parse_sets(args.set)}
    setups = {"llm": lambda: reg.build("anticipator", "llm", llm)}  # name -> how to build it
    if not args.no_markov:
        setups["markov"] = lambda: reg.build("anticipator", "markov", {})
    # knows the generator, not how many activities today has; and that today has three
    setups["generator"] = lambda: Generator(lib, list(range(1, len(lib.activities) + 1)))
    setups["generator-3"] = lambda: Generator(lib, [3])
    print(f"days {args.days}, horizon {horizon}, llm options {llm}", file=sys.stderr)
    if llm.get("examples"):  # the generator makes one day per set of activities: an example day may be a real one
        from aa_plugins.llm.prompts import EXAMPLE_SEEDS, shows_day

        shown = tuple(llm.get("example_seeds", EXAMPLE_SEEDS))
        for seed in range(first, last + 1):
            if shows_day(lib, domain.routine(activities=3, seed=seed), shown):
                print(f"warning: day {seed} is one of the prompt's example days (its answers are in the prompt; "
                      "docs/anticipators.md, \"The prompt\")", file=sys.stderr)
    rows: dict[str, list] = {name: [] for name in setups}
    seconds: list[float] = []
    # name -> position -> [sum of the products of the confidences up to it, anticipations, right up to it]
    calibration: dict[str, dict[int, list]] = {name: {} for name in setups}
    for name, build in setups.items():
        a = build()
        for seed in range(first, last + 1):
            day = domain.routine(activities=3, seed=seed)
            history = domain.history(2, seed)
            nxt = pos = pos_ok = 0
            for k in range(1, len(day)):
                req = AnticipationRequest(observed=day[:k], horizon=horizon, tasks=lib, history=history, seed=seed * 1000 + k)
                started = time.perf_counter()
                answer = a.anticipate(req)
                got = answer.tasks
                if name == "llm":
                    seconds.append(time.perf_counter() - started)
                truth = day[k:k + horizon]
                said, right = 1.0, True
                for i, c in enumerate(answer.confidence or []):
                    said *= c
                    right = right and i < len(truth) and got[i] == truth[i]  # right up to position i + 1
                    cell = calibration[name].setdefault(i + 1, [0.0, 0, 0])
                    cell[0] += said
                    cell[1] += 1
                    cell[2] += right
                nxt += bool(got) and got[0] == truth[0]
                pos += len(got)
                pos_ok += sum(1 for i, t in enumerate(got) if i < len(truth) and truth[i] == t)
            rows[name].append({"seed": seed, "anticipations": len(day) - 1, "next": nxt, "positions": pos, "correct": pos_ok})
    lines = ["| day (seed) | anticipations | " + " | ".join(f"{n} next | {n} all k" for n in setups) + " |",
             "|---|---|" + "---|---|" * len(setups)]
    for i in range(last - first + 1):
        cells = []
        for n in setups:
            r = rows[n][i]
            cells += [f"{r['next'] / r['anticipations']:.2f}", f"{r['correct'] / max(1, r['positions']):.2f}"]
        lines.append(f"| {first + i} | {rows[next(iter(setups))][i]['anticipations']} | " + " | ".join(cells) + " |")
    total = []
    for n in setups:
        a_ = sum(r["anticipations"] for r in rows[n])
        total += [f"**{sum(r['next'] for r in rows[n]) / a_:.3f}**",
                  f"{sum(r['correct'] for r in rows[n]) / max(1, sum(r['positions'] for r in rows[n])):.3f}"]
    lines.append(f"| all | {sum(r['anticipations'] for r in rows[next(iter(setups))])} | " + " | ".join(total) + " |")
    print("\n".join(lines))
    if any(calibration.values()):  # what the act loop weighs a joint plan by, against what happened
        print("\n| anticipator | position | said: the product of the confidences up to it | right up to it | anticipations |")
        print("|---|---|---|---|---|")
        for n, where in calibration.items():
            for i, (said, count, right) in sorted(where.items()):
                print(f"| {n} | {i} | {said / count:.3f} | {right / count:.3f} | {count} |")
    print(f"\nllm seconds per anticipation: median {statistics.median(seconds):.3f}, max {max(seconds):.3f} "
          f"(the first of a day evaluates its prefix); load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "rows": rows, "seconds": seconds, "calibration": calibration}, f, indent=2)
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", default="local/smollm2")
    ap.add_argument("--prompts", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--horizon", type=int, default=None, help="cut the truth to this many tasks (default: all)")
    ap.add_argument("--settings", default="plain,plain+examples,order,order+examples")
    ap.add_argument("--no-markov", action="store_true", help="skip the markov reference row")
    ap.add_argument("--cache", action="store_true", help="use the response cache (latency then measures it)")
    ap.add_argument("--replay", type=int, default=0, help="time a cached replay of N prompts instead")
    ap.add_argument("--retries", type=int, default=2, help="the llm anticipator's re-asks (its default: 2)")
    ap.add_argument("--episode", action="store_true", help="latency over one day, as the pipeline asks")
    ap.add_argument("--scripted", action="store_true", help="with --replay: a scripted HTTP server as the model")
    ap.add_argument("--routines", action="store_true", help="next-task accuracy over seeded days (--days)")
    ap.add_argument("--days", default="1-10", help="with --routines: the seeds of the days, FIRST-LAST")
    ap.add_argument("--set", action="append", default=[], help="an llm option, KEY=VALUE (YAML), repeatable")
    ap.add_argument("--json", default=None)
    args = ap.parse_args()

    reg = registry()
    domain = reg.build("domain", "household", {})
    acts = domain.tasks().activities

    if args.replay:
        return replay(reg, domain, args)
    if args.episode:
        return episode(reg, domain, args)
    if args.routines:
        return routines(reg, domain, args)

    items = cases(domain, args.prompts, args.seed, args.horizon)
    results: dict[str, dict] = {}
    for name in [s for s in args.settings.split(",") if s]:
        opts = {"model": args.model, "cache": args.cache, "retries": args.retries, **SETTINGS[name], **parse_sets(args.set)}
        llm = reg.build("anticipator", "llm", opts)
        results[f"{args.model} {name}"] = run(llm, items, acts, label=name)
    if not args.no_markov:
        results["markov (100 routines)"] = run(reg.build("anticipator", "markov", {}), items, acts)
    horizon = "all remaining tasks" if args.horizon is None else f"at most {args.horizon} tasks"
    print(f"{args.prompts} prompts, seed {args.seed}, horizon: {horizon}, retries {args.retries}, "
          f"load average {os.getloadavg()[0]:.1f}\n")
    print(table(results))
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"args": vars(args), "results": results}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
