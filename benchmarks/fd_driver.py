"""`aa plan` against Fast Downward's own driver on the same PDDL files and configuration.

    .venv/bin/python benchmarks/fd_driver.py                    # household + EAI sample + start-up + episode calls
    .venv/bin/python benchmarks/fd_driver.py --corpus           # the whole EAI VirtualHome corpus, once each
    .venv/bin/python benchmarks/fd_driver.py --quick            # a smoke run

What it measures (wall clock, medians of ``--repeat`` runs, the two commands interleaved so
that both see the same load):

- ``aa plan DOMAIN PROBLEM --config C --time-limit T --json`` as a user runs it (a new
  process: start-up, reading and checking the PDDL, FD, validating the plan), against
  ``python fast-downward.py --alias C --overall-time-limit T DOMAIN PROBLEM`` (the driver
  up-fast-downward bundles, the same FD build), on household problems (the current task
  alone, and with 6 anticipated tasks: ``Domain.routine(activities=3, seed=S)[0:k+1]``
  for seeds 0..4 from the default scene) and on a sample of the Embodied Agent
  Interface's VirtualHome problems (every 12th of the 338 files, sorted by path);
- ``aa --version`` (median of 10);
- in-process planner calls as an episode makes them (``FastDownward.solve`` on a
  single-task household problem, after two calls that start the warm translator and keep a
  translation), for one-shot configurations, with the plugin's ``reuse`` (the default) and
  without it;
- with ``--against BIN``: a second ``aa`` (``BIN/aa``, e.g. the venv of another checkout, the
  code before a change) on the same files, interleaved with the other two, so that a change's
  before and after are measured side by side in one run;
- with ``--corpus``: every EAI problem once through both, comparing the solved/unsolved
  verdict, and replaying each plan of ``aa plan`` in unified-planning's validator as well.

The machine's load (``os.getloadavg``) is recorded before and after each part. Writes every
run to ``--out`` (JSON) and prints Markdown tables.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
# As a user runs them: Python may cache compiled modules (a session that sets
# PYTHONDONTWRITEBYTECODE would make every `aa` call compile the project's modules anew).
ENV = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
ENV.update(LITELLM_LOCAL_MODEL_COST_MAP="True", OMP_WAIT_POLICY="PASSIVE")


def eai_folder() -> Path:
    import importlib.util

    spec = importlib.util.find_spec("virtualhome_eval")
    return Path(list(spec.submodule_search_locations)[0]) / "resources" / "virtualhome"


def eai_problems() -> list[Path]:
    return sorted((eai_folder() / "problem_pddl").glob("*/*.pddl"))


def household_files(folder: Path, ks=(0, 6), seeds=range(5), label: str = "household k={k}") -> list[tuple[str, Path, Path]]:
    """(label, domain, problem) for the household problems, written into ``folder``: from the
    default scene's initial state, the first k + 1 tasks of the routine of each seed
    (``Domain.routine(activities=3, seed=S)``) as one joint goal. ``label`` is formatted with
    ``k`` and ``seed``."""
    from aa_framework.registry import registry

    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    dfile = folder / "household-domain.pddl"
    dfile.write_text(domain.pddl())
    out = []
    for k in ks:
        for seed in seeds:
            tasks = domain.routine(activities=3, seed=seed)[: k + 1]
            p = folder / f"household-s{seed}-k{k}.pddl"
            p.write_text(domain.problem(scene, scene.state(), domain.goal_of(tasks)).problem)
            out.append((label.format(k=k, seed=seed), dfile, p))
    return out


def driver() -> Path:
    import importlib.util

    spec = importlib.util.find_spec("up_fast_downward")
    return Path(list(spec.submodule_search_locations)[0]) / "downward" / "fast-downward.py"


def load() -> list[float]:
    return [round(x, 2) for x in os.getloadavg()]


def timed(cmd: list[str], **kwargs) -> tuple[subprocess.CompletedProcess, float, float]:
    """Run ``cmd``; its wall clock, and the CPU seconds of it and every descendant it reaped."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.monotonic()
    p = subprocess.run(cmd, capture_output=True, text=True, env=ENV, **kwargs)
    wall = time.monotonic() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return p, wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def run_aa(domain: Path, problem: Path, config: str, limit: float, bin: Path = BIN) -> dict:
    cmd = [str(bin / "aa"), "plan", str(domain), str(problem), "--config", config, "--time-limit", f"{limit:g}", "--json"]
    p, wall, cpu = timed(cmd)
    try:
        out = json.loads(p.stdout)
    except json.JSONDecodeError:
        out = {"status": "error", "message": (p.stderr or p.stdout).strip()[-300:]}
    return {"wall": wall, "cpu": cpu, "rc": p.returncode, "solved": p.returncode == 0, "status": out.get("status"),
            "cost": out.get("cost"), "steps": out.get("steps"), "warned": "warning:" in p.stderr,
            "message": out.get("message") or (p.stderr.strip()[-300:] if p.returncode else None)}


def run_fd(domain: Path, problem: Path, config: str, limit: float) -> dict:
    with tempfile.TemporaryDirectory(prefix="fd-driver-") as tmp:
        cmd = [sys.executable, str(driver()), "--overall-time-limit", f"{int(limit)}s", "--alias", config,
               str(domain), str(problem)]
        p, wall, cpu = timed(cmd, cwd=tmp)
        plans = sorted(Path(tmp).glob("sas_plan*"))
        text = plans[-1].read_text() if plans else ""
    cost = None
    for line in text.splitlines():
        if line.startswith("; cost ="):
            cost = float(line.split("=")[1].split()[0])
    return {"wall": wall, "cpu": cpu, "rc": p.returncode, "solved": bool(plans) and p.returncode == 0, "cost": cost}


def compare(files: list[tuple[str, Path, Path]], config: str, limit: float, repeat: int,
            against: Path | None = None) -> list[dict]:
    records = []
    for label, dom, prob in files:
        aa, fd, other = [], [], []
        for _ in range(repeat):
            aa.append(run_aa(dom, prob, config, limit))
            if against is not None:
                other.append(run_aa(dom, prob, config, limit, against))
            fd.append(run_fd(dom, prob, config, limit))
        rec = {"set": label, "problem": str(prob), "config": config, "limit": limit,
               "aa_wall": [round(r["wall"], 3) for r in aa], "fd_wall": [round(r["wall"], 3) for r in fd],
               "aa_cpu": [round(r["cpu"], 3) for r in aa], "fd_cpu": [round(r["cpu"], 3) for r in fd],
               "aa_solved": aa[0]["solved"], "fd_solved": fd[0]["solved"], "aa_cost": aa[0]["cost"],
               "fd_cost": fd[0]["cost"], "warned": aa[0]["warned"], "message": aa[0]["message"], "load": load()}
        if other:
            rec.update(against_wall=[round(r["wall"], 3) for r in other], against_cpu=[round(r["cpu"], 3) for r in other],
                       against_solved=other[0]["solved"], against_cost=other[0]["cost"])
        records.append(rec)
        print(f"  {Path(prob).name}: aa {statistics.median(rec['aa_wall']):.2f} s, fd {statistics.median(rec['fd_wall']):.2f} s,"
              f" solved {rec['aa_solved']}/{rec['fd_solved']}", file=sys.stderr)
    return records


def version_times(n: int = 10) -> list[tuple[float, float]]:
    """(wall, CPU) seconds of ``aa --version``, ``n`` times."""
    out = []
    for _ in range(n):
        p, wall, cpu = timed([str(BIN / "aa"), "--version"])
        assert p.returncode == 0, p.stderr
        out.append((round(wall, 4), round(cpu, 4)))
    return out


def print_versions(versions: list[tuple[float, float]]) -> None:
    walls, cpus = [w for w, _ in versions], [c for _, c in versions]
    print(f"`aa --version`: median {median(walls):.3f} s wall of {len(walls)} (min {min(walls):.3f}, max {max(walls):.3f});"
          f" median CPU {median(cpus):.3f} s\n")


def episode_calls(configs: list[str], repeat: int) -> list[dict]:
    """In-process single-task household calls, as an episode makes them: each configuration
    with the plugin's defaults (``reuse``: the calls after the first two write their problem
    into a kept translation) and with ``reuse: false`` (FD's translator every call)."""
    from aa_framework.registry import registry
    from aa_plugins.fast_downward_sas import KEPT

    domain = registry().build("domain", "household")
    scene = domain.scene("default")
    records = []
    for config in configs:
        for reuse in (True, False):
            KEPT.clear()
            label = config if reuse else f"{config}, reuse: false"
            planner = registry().build("planner", "fast-downward", {"config": config, "reuse": reuse})
            for warm in (98, 99):  # the worker started, and (with reuse) the translation kept
                task = domain.routine(activities=3, seed=warm)[:1]
                planner.solve(domain.problem(scene, scene.state(), domain.goal_of(task)), 10)
            for seed in range(5):
                problem = domain.problem(scene, scene.state(), domain.goal_of(domain.routine(activities=3, seed=seed)[:1]))
                walls, cpus = [], []
                for _ in range(repeat):
                    t = time.monotonic()
                    r = planner.solve(problem, 10)
                    walls.append(round(time.monotonic() - t, 4))
                    cpus.append(round(planner.last_run.cpu or 0.0, 4))  # translator + search processes
                records.append({"config": label, "seed": seed, "walls": walls, "cpus": cpus, "status": r.status.value,
                                "cost": r.cost, "load": load()})
    return records


def corpus(config: str, limit: float) -> list[dict]:
    from aa_framework import planning

    dom = eai_folder() / "virtualhome.pddl"
    records = []
    for i, prob in enumerate(eai_problems()):
        aa = run_aa(dom, prob, config, limit)
        fd = run_fd(dom, prob, config, limit)
        up = None
        if aa["solved"]:
            from aa_framework import PlanStep

            steps = [PlanStep(action=s[1:-1].split()[0], args=s[1:-1].split()[1:]) for s in aa["steps"]]
            v = planning.validate(planning.load_problem(dom, prob), steps, validator="unified-planning")
            up = {"valid": v.valid, "cost": v.cost, "message": v.message}
        rec = {"problem": str(prob.relative_to(eai_folder())), "aa_wall": round(aa["wall"], 3), "fd_wall": round(fd["wall"], 3),
               "aa_cpu": round(aa["cpu"], 3), "fd_cpu": round(fd["cpu"], 3),
               "aa_solved": aa["solved"], "fd_solved": fd["solved"], "aa_status": aa["status"], "aa_cost": aa["cost"],
               "fd_cost": fd["cost"], "up": up, "warned": aa["warned"], "message": aa["message"], "load": load()}
        records.append(rec)
        print(f"  [{i + 1}] {rec['problem']}: aa {rec['aa_solved']} {aa['wall']:.2f} s, fd {rec['fd_solved']} {fd['wall']:.2f} s"
              f"{'' if up is None else ', UP valid ' + str(up['valid'])}", file=sys.stderr)
    return records


def median(xs):
    return statistics.median(xs) if xs else float("nan")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="lama-first", help="the FD alias for both (default %(default)s)")
    ap.add_argument("--time-limit", type=float, default=60.0, help="seconds, both (default %(default)s)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per problem and command (default %(default)s)")
    ap.add_argument("--corpus", action="store_true", help="the whole EAI corpus once instead")
    ap.add_argument("--quick", action="store_true", help="2 problems per set, 1 run each")
    ap.add_argument("--version-only", action="store_true", help="only `aa --version`, 10 times")
    ap.add_argument("--against", type=Path, default=None, metavar="BIN",
                    help="also run BIN/aa (another checkout's venv) on the same files, interleaved")
    ap.add_argument("--out", default=None, help="JSON output (default benchmarks/results/fd_driver[_corpus].json)")
    args = ap.parse_args(argv)
    out = Path(args.out or ROOT / "benchmarks" / "results" / ("fd_driver_corpus.json" if args.corpus else "fd_driver.json"))
    meta = {"command": " ".join(["benchmarks/fd_driver.py", *(argv if argv is not None else sys.argv[1:])]),
            "load_before": load(), "started": time.strftime("%Y-%m-%d %H:%M:%S"), "cpus": os.cpu_count()}
    started = time.monotonic()
    if args.version_only:
        print_versions(version_times(10))
        print(f"load before {meta['load_before']}, after {load()}")
        return 0
    if args.corpus:
        records = corpus(args.config, args.time_limit)
        meta.update(load_after=load(), seconds=round(time.monotonic() - started, 1))
        out.write_text(json.dumps({"meta": meta, "records": records}, indent=1) + "\n")
        same = sum(r["aa_solved"] == r["fd_solved"] for r in records)
        solved = [r for r in records if r["aa_solved"]]
        up_ok = sum(bool(r["up"] and r["up"]["valid"]) for r in solved)
        cost_same = sum(r["up"] is not None and r["up"]["cost"] == r["aa_cost"] for r in solved)
        print(f"| problems | same verdict | solved (aa / FD) | aa plans valid in UP | UP cost = aa cost | warned (ill-typed facts) |"
              f" aa total s | FD total s | total s |")
        print("|---|---|---|---|---|---|---|---|---|")
        print(f"| {len(records)} | {same} | {len(solved)} / {sum(r['fd_solved'] for r in records)} | {up_ok} / {len(solved)} |"
              f" {cost_same} / {len(solved)} | {sum(r['warned'] for r in records)} | {sum(r['aa_wall'] for r in records):.0f} |"
              f" {sum(r['fd_wall'] for r in records):.0f} | {meta['seconds']:.0f} |")
        print(f"\nload before {meta['load_before']}, after {meta['load_after']}")
        return 0 if same == len(records) and up_ok == len(solved) else 1

    repeat = 1 if args.quick else args.repeat
    with tempfile.TemporaryDirectory(prefix="aa-bench-") as tmp:
        hh = household_files(Path(tmp))
        eai = [("EAI sample", eai_folder() / "virtualhome.pddl", p) for p in eai_problems()[::12]]
        if args.quick:
            hh, eai = hh[:1] + hh[5:6], eai[:2]
        records = compare(hh + eai, args.config, args.time_limit, repeat, args.against)
    versions = version_times(3 if args.quick else 10)
    calls = episode_calls(["lama-first", "lama-cost-first"], repeat)
    meta.update(load_after=load(), seconds=round(time.monotonic() - started, 1))
    out.write_text(json.dumps({"meta": meta, "plan": records, "version": versions, "episode_calls": calls}, indent=1) + "\n")

    print(f"`aa plan` against FD's driver, --config/--alias {args.config}, time limit {args.time_limit:g} s, "
          f"median of {repeat} per problem\n")
    print("| problems | n | aa plan median s | FD driver median s | wall ratio (median of per-problem) | max |"
          " aa CPU s | FD CPU s | CPU ratio | same verdict |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label in dict.fromkeys(r["set"] for r in records):
        rs = [r for r in records if r["set"] == label]
        ratios = [median(r["aa_wall"]) / median(r["fd_wall"]) for r in rs]
        cpu_ratios = [median(r["aa_cpu"]) / median(r["fd_cpu"]) for r in rs]
        print(f"| {label} | {len(rs)} | {median([median(r['aa_wall']) for r in rs]):.2f} | "
              f"{median([median(r['fd_wall']) for r in rs]):.2f} | {median(ratios):.2f} | {max(ratios):.2f} | "
              f"{median([median(r['aa_cpu']) for r in rs]):.2f} | {median([median(r['fd_cpu']) for r in rs]):.2f} | "
              f"{median(cpu_ratios):.2f} | {sum(r['aa_solved'] == r['fd_solved'] for r in rs)}/{len(rs)} |")
    if args.against is not None:
        print(f"\nThe same files with {args.against / 'aa'} (`against`), interleaved:\n")
        print("| problems | n | against median s | aa plan median s | against CPU s | aa plan CPU s | against / FD wall |"
              " aa plan / FD wall | same cost |")
        print("|---|---|---|---|---|---|---|---|---|")
        for label in dict.fromkeys(r["set"] for r in records):
            rs = [r for r in records if r["set"] == label]
            print(f"| {label} | {len(rs)} | {median([median(r['against_wall']) for r in rs]):.2f} | "
                  f"{median([median(r['aa_wall']) for r in rs]):.2f} | {median([median(r['against_cpu']) for r in rs]):.2f} | "
                  f"{median([median(r['aa_cpu']) for r in rs]):.2f} | "
                  f"{median([median(r['against_wall']) / median(r['fd_wall']) for r in rs]):.2f} | "
                  f"{median([median(r['aa_wall']) / median(r['fd_wall']) for r in rs]):.2f} | "
                  f"{sum(r['against_cost'] == r['aa_cost'] for r in rs)}/{len(rs)} |")
    print()
    print_versions(versions)
    print("| episode call, single task | calls | median wall s | max wall s | median CPU s (FD's processes) |")
    print("|---|---|---|---|---|")
    for config in dict.fromkeys(c["config"] for c in calls):
        walls = [w for c in calls if c["config"] == config for w in c["walls"]]
        cpus = [w for c in calls if c["config"] == config for w in c["cpus"]]
        print(f"| {config} | {len(walls)} | {median(walls):.3f} | {max(walls):.3f} | {median(cpus):.3f} |")
    print(f"\nload before {meta['load_before']}, after {meta['load_after']}; {meta['seconds']:.0f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
