"""The fast planning path: PDDL read and checked once as Fast Downward reads it, the project's
own validator against unified-planning's, the warm translator worker, and the import budget.

Real PDDL throughout: the household domain, tests/pddl, and the Embodied Agent Interface's
VirtualHome corpus (shipped in virtualhome-eval), whose problems include initial facts that
do not fit their predicate's types."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from aa_framework import BadInput, PlanStatus, PlanStep
from aa_framework import planning
from aa_framework.registry import registry

from conftest import ROOT, run_aa

PDDL = Path(__file__).parent / "pddl"
ODD = [("kitchen-domain", "kitchen-easy"), ("kitchen-domain", "kitchen-hard"), ("samename-domain", "samename-problem"),
       ("disjunctive-domain", "disjunctive-problem"), ("constants-domain", "constants-problem")]


def eai_folder() -> Path | None:
    spec = importlib.util.find_spec("virtualhome_eval")
    if spec is None:
        return None
    return Path(list(spec.submodule_search_locations)[0]) / "resources" / "virtualhome"


EAI = eai_folder()
needs_eai = pytest.mark.skipif(EAI is None, reason="the virtualhome extra (virtualhome-eval) is not installed")
ILL_TYPED = "problem_pddl/Browse_internet/384_1.pddl"  # (facing floor computer): floor is no character


def eai(problem: str):
    return planning.load_problem(EAI / "virtualhome.pddl", EAI / problem)


def eai_sample(n: int = 8) -> list[str]:
    files = sorted((EAI / "problem_pddl").glob("*/*.pddl"))
    return [str(p.relative_to(EAI)) for p in files[:: max(1, len(files) // n)]][:n]


def fd(**options):
    return registry().build("planner", "fast-downward", options)


# --------------------------------------------------------------------------- ill-typed facts


@pytest.mark.slow
@needs_eai
def test_ill_typed_initial_facts_are_left_out_with_one_warning_and_planned():
    problem = eai(ILL_TYPED)
    # unified-planning refuses the file as it is ...
    from unified_planning.io import PDDLReader

    with pytest.raises(Exception, match="facing"):
        PDDLReader(environment=planning.up_environment()).parse_problem_string(problem.domain, problem.problem)
    # ... the check leaves the facts out, says why, and keeps every other fact
    pair = planning.checked(problem)
    assert "(facing floor computer)" in [a for a, _ in pair.left_out]
    assert all("wants a character" in why for _, why in pair.left_out)
    assert "(obj_next_to keyboard computer)" in pair.problem.init and len(pair.problem.init) == len(set(pair.problem.init))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = planning.plan_files(EAI / "virtualhome.pddl", EAI / ILL_TYPED, "fast-downward", "lama-first", 30)
    ours = [w for w in caught if issubclass(w.category, planning.IllTypedFacts)]
    assert len(ours) == 1 and "(facing floor computer)" in str(ours[0].message)
    assert result.solved, result.message
    steps = [s.model_copy(update={"cost": 0.0}) for s in result.steps]
    for validator in planning.VALIDATORS:
        v = planning.validate(problem, steps, validator=validator)
        assert v.valid and v.cost == result.cost, (validator, v.message)


@needs_eai
def test_aa_plan_warns_once_on_stderr_and_plans():
    out = run_aa("plan", str(EAI / "virtualhome.pddl"), str(EAI / ILL_TYPED), "--config", "lama-first", "--json")
    assert out.returncode == 0, out.stderr
    warned = [ln for ln in out.stderr.splitlines() if ln.startswith("warning:")]
    assert len(warned) == 1 and "(facing floor computer)" in warned[0] and "left out" in warned[0]
    assert json.loads(out.stdout)["status"] == "solved"


def test_a_negative_initial_literal_is_accepted_as_fast_downward_does(tmp_path):
    # the paper's own problem file has (not (open WashingMachine Pantry)) in its :init
    text = (PDDL / "kitchen-easy.pddl").read_text().replace("(hand-free)", "(hand-free)\n    (not (at apple kitchen))")
    (tmp_path / "p.pddl").write_text(text)
    out = run_aa("plan", str(PDDL / "kitchen-domain.pddl"), str(tmp_path / "p.pddl"), "--config", "lama-first", "--json")
    assert out.returncode == 0, out.stderr
    plain = run_aa("plan", str(PDDL / "kitchen-domain.pddl"), str(PDDL / "kitchen-easy.pddl"), "--config", "lama-first", "--json")
    assert json.loads(out.stdout)["cost"] == json.loads(plain.stdout)["cost"]


def test_what_fast_downward_rejects_is_bad_input_with_file_and_line(tmp_path):
    text = (PDDL / "kitchen-easy.pddl").read_text()
    cases = {
        "undefined predicate": "(nosuch apple)",
        "undefined object": "(at ghost kitchen)",
        "takes 2 arguments": "(at apple)",
    }
    for why, fact in cases.items():
        bad = tmp_path / "bad.pddl"
        bad.write_text(text.replace("(hand-free)", f"(hand-free)\n    {fact}"))
        line = bad.read_text().splitlines().index(f"    {fact}") + 1
        with pytest.raises(BadInput, match=why) as err:
            planning.plan_files(PDDL / "kitchen-domain.pddl", bad, "fast-downward", "lama-first", 10)
        assert err.value.where == f"{bad}:{line}"
    # the same fact with its arguments swapped is only ill-typed: FD reads it, so do we
    swapped = tmp_path / "swapped.pddl"
    swapped.write_text(text.replace("(hand-free)", "(hand-free)\n    (at kitchen apple)"))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert planning.plan_files(PDDL / "kitchen-domain.pddl", swapped, "fast-downward", "lama-first", 10).solved
    assert any("(at kitchen apple)" in str(w.message) for w in caught)


# --------------------------------------------------------------------------- own validator vs unified-planning's


def mutations(steps: list[PlanStep]) -> list[list[PlanStep]]:
    """Plans that are (mostly) invalid: truncated, a step dropped, two steps swapped, an unknown action."""
    out = [steps[:-1], steps[1:], [PlanStep(action="fly", args=["nowhere"])] + steps]
    if len(steps) > 2:
        out.append([steps[1], steps[0], *steps[2:]])
        out.append(steps[: len(steps) // 2] + steps[len(steps) // 2 + 1:])
    return [m for m in out if m != steps]


def cross_check(problem, steps: list[PlanStep]) -> None:
    """Both validators agree on validity, on the cost and on where a plan breaks."""
    own = planning.validate(problem, steps)
    up = planning.validate(problem, steps, validator="unified-planning")
    assert own.valid == up.valid, (own.message, up.message)
    if own.valid:
        assert own.cost == pytest.approx(up.cost) and own.step_costs == pytest.approx(up.step_costs)
    else:
        assert own.failed_step == up.failed_step, (own.message, up.message)


def plans_of(problem, configs=("lama-first", "lama-cost-first")) -> list[list[PlanStep]]:
    plans = []
    for config in configs:
        r = fd(config=config).solve(problem, 20)
        assert r.solved, r.message
        plans.append([PlanStep(action=s.action, args=s.args) for s in r.steps])
    return plans


@pytest.mark.parametrize("case", ODD, ids=[p for _, p in ODD])
def test_own_validator_agrees_with_unified_planning_on_test_pddl(case):
    problem = planning.load_problem(PDDL / f"{case[0]}.pddl", PDDL / f"{case[1]}.pddl")
    for plan in plans_of(problem):
        cross_check(problem, plan)
        for bad in mutations(plan):
            cross_check(problem, bad)


@pytest.mark.slow
def test_own_validator_agrees_with_unified_planning_on_household():
    household = registry().build("domain", "household")
    scene = household.scene("default")
    lib = household.tasks()
    for tasks in (list(lib.activities.values())[0][:3], household.routine(activities=3, seed=1)[:4]):
        problem = household.problem(scene, scene.state(), household.goal_of(tasks))
        for plan in plans_of(problem, configs=("lama-first", "lama-cost-first")):
            assert plan
            cross_check(problem, plan)
            for bad in mutations(plan):
                cross_check(problem, bad)


@pytest.mark.slow
@needs_eai
def test_own_validator_agrees_with_unified_planning_on_the_eai_corpus():
    checked = 0
    for name in eai_sample(8):
        problem = eai(name)
        r = fd(config="lama-first").solve(problem, 30)
        if not r.solved:
            continue
        plan = [PlanStep(action=s.action, args=s.args) for s in r.steps]
        cross_check(problem, plan)
        for bad in mutations(plan):
            cross_check(problem, bad)
        checked += 1
    assert checked >= 4


def test_numeric_domains_are_validated_by_unified_planning():
    """The own simulator models action costs, not other numeric fluents: such domains go to
    unified-planning's validator, and a wrong plan is still caught."""
    problem = planning.load_problem(PDDL / "numeric-domain.pddl", PDDL / "numeric-problem.pddl")
    good = planning.parse_plan("(refill)\n(pour fern)\n(refill)\n(pour basil)\n")
    assert planning.validate(problem, good).valid
    assert not planning.validate(problem, good[1:]).valid


def test_unified_planning_public_api_the_validator_relies_on():
    """The unified-planning validator uses only public API (PDDLReader.parse_problem_string,
    the sequential simulator, quality metrics). This fails loudly when a release moves any."""
    import unified_planning
    from unified_planning.engines.sequential_simulator import (  # noqa: F401
        UPSequentialSimulator,
        evaluate_quality_metric,
        evaluate_quality_metric_in_initial_state,
    )
    from unified_planning.io import PDDLReader

    assert hasattr(PDDLReader, "parse_problem_string"), unified_planning.__version__
    source = (ROOT / "aa_framework" / "planning.py").read_text()
    assert "_pp_domain" not in source and "_parse_problem(" not in source
    problem = planning.load_problem(PDDL / "samename-domain.pddl", PDDL / "samename-problem.pddl")
    steps = planning.parse_plan("(unlock front brass)\n(open front)\n(open back)\n")
    assert planning.validate(problem, steps, validator="unified-planning").cost == 3


# --------------------------------------------------------------------------- the warm translator


def test_the_worker_is_reused_and_driver_mode_gives_the_same_plans():
    from aa_plugins import fast_downward

    problem = planning.load_problem(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-easy.pddl")
    first = fd(config="seq-opt-lmcut").solve(problem, 10)
    workers = {w.proc.pid for w in fast_downward.POOL._idle}
    again = fd(config="seq-opt-lmcut").solve(problem, 10)
    assert {w.proc.pid for w in fast_downward.POOL._idle} == workers  # the same warm worker
    by_driver = fd(config="seq-opt-lmcut", driver=True).solve(problem, 10)
    assert first.status == again.status == by_driver.status == PlanStatus.SOLVED_OPTIMALLY
    assert first.cost == again.cost == by_driver.cost


def wide_problem(folder: Path):
    """A problem whose grounding takes minutes: 70 objects, a 4-parameter action."""
    objects = " ".join(f"o{i}" for i in range(70))
    (folder / "d.pddl").write_text(
        "(define (domain wide) (:predicates (p ?a ?b ?c ?d) (q ?a))\n"
        " (:action a :parameters (?a ?b ?c ?d) :precondition (and (q ?a) (q ?b) (q ?c) (q ?d))"
        " :effect (p ?a ?b ?c ?d)))\n")
    (folder / "p.pddl").write_text(
        f"(define (problem wide) (:domain wide) (:objects {objects})\n"
        f" (:init {' '.join(f'(q o{i})' for i in range(70))}) (:goal (p o1 o2 o3 o4)))\n")
    return planning.load_problem(folder / "d.pddl", folder / "p.pddl")


def test_a_translation_that_overruns_is_killed_from_outside_and_the_worker_survives(tmp_path):
    """Without a CPU limit of its own, a translation still running at its deadline is killed
    with its whole process group; the warm worker stays and takes the next job."""
    import time

    from aa_plugins import fast_downward
    from conftest import group_alive

    wide_problem(tmp_path)
    start = time.monotonic()
    tr = fast_downward.translate(tmp_path, ["d.pddl", "p.pddl", "--sas-file", "output.sas"], start + 1.0)
    assert tr.returncode is None and tr.pgid is not None  # killed, not finished
    assert time.monotonic() - start < 1.0 + 5.0  # the kill, and the worker reaping it
    assert group_alive(tr.pgid) == []
    assert fast_downward.POOL._idle and all(w.alive() for w in fast_downward.POOL._idle)
    easy = fd(config="lama-first").solve(planning.load_problem(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-easy.pddl"), 10)
    assert easy.solved


def test_aa_plans_head_start_is_taken_for_the_same_texts_and_plans_the_same():
    """``aa plan`` starts FD's translator on its files before it imports the framework; the
    plugin takes that translation for exactly those texts and arguments, with the same plan."""
    from aa_plugins import fast_downward_worker as worker

    problem = planning.load_problem(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-easy.pddl")
    plain = fd(config="lama-first").solve(problem, 10)
    worker.translate_ahead(problem.domain, problem.problem, 10)
    (ahead,) = worker._AHEAD.values()
    planner = fd(config="lama-first")
    result = planner.solve(problem, 10)
    assert planner.last_run.log.startswith("[aa] translated while aa plan started")
    assert not worker._AHEAD and not ahead.folder.exists()
    assert result.solved and (result.cost, result.steps) == (plain.cost, plain.steps)
    again = fd(config="lama-first")
    assert again.solve(problem, 10).solved and "head start" not in again.last_run.log  # taken once


def test_aa_plans_head_start_asks_for_what_the_plugin_translates():
    """What ``aa plan`` starts ahead (its files' texts, FD's own options, the time limit) is
    what the plugin's first translation asks for: a change on either side that parts them
    would silently lose the head start."""
    from aa_framework.cli import plan as plan_command
    from aa_plugins import fast_downward_worker as worker

    plan_command._head_start(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-hard.pddl", 10.0)
    assert len(worker._AHEAD) == 1
    planner = fd(config="lama-first")
    result = planner.solve(planning.load_problem(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-hard.pddl"), 10.0)
    assert result.solved and planner.last_run.log.startswith("[aa] translated while aa plan started")
    assert not worker._AHEAD


def test_a_head_start_nobody_takes_is_killed_at_exit(tmp_path):
    """A translation started ahead for other texts is not used (the plugin translates its
    own), and the exit handler kills it with its whole process group."""
    from aa_plugins import fast_downward_worker as worker
    from conftest import group_alive

    wide = wide_problem(tmp_path)  # its grounding takes minutes
    worker.translate_ahead(wide.domain, wide.problem, 600)
    (ahead,) = worker._AHEAD.values()
    planner = fd(config="lama-first")
    assert planner.solve(planning.load_problem(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-easy.pddl"), 10).solved
    assert "head start" not in planner.last_run.log and len(worker._AHEAD) == 1
    killed = worker._drop_ahead()
    assert len(killed) == 1 and group_alive(killed[0]) == []
    assert not worker._AHEAD and not ahead.folder.exists()


def test_fast_downwards_driver_takes_over_when_no_worker_starts(monkeypatch):
    from aa_plugins import fast_downward_worker

    monkeypatch.setattr(fast_downward_worker, "WORKER", fast_downward_worker.WORKER.with_name("no-such-worker.py"))
    monkeypatch.setattr(fast_downward_worker, "_one_thread", lambda: False)  # a new interpreter, which fails
    fast_downward_worker.POOL.close()
    problem = planning.load_problem(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-easy.pddl")
    with pytest.warns(RuntimeWarning, match="running FD's driver instead"):
        result = fd(config="seq-opt-lmcut", reuse=False).solve(problem, 10)  # a translation, not a kept one
    assert result.status == PlanStatus.SOLVED_OPTIMALLY and result.cost == 44
    assert not [w for w in fast_downward_worker.POOL._idle if not w.alive()]


def test_a_translation_out_of_time_is_a_timeout(tmp_path):
    result = fd(config="lama-first").solve(wide_problem(tmp_path), 1)
    assert result.status == PlanStatus.TIMEOUT, result.message  # FD's own CPU limit, or the kill
    assert "fast-downward" in result.message and result.log


def test_a_one_shot_call_is_not_padded_to_a_minimum_limit():
    """FD's driver needs 2 s to give its translator any time; the worker path does not: a
    0.5 s limit plans a small problem (and the search gets FD's whole-second CPU limit)."""
    problem = planning.load_problem(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-easy.pddl")
    result = fd(config="lama-first").solve(problem, 0.5)
    assert result.solved, result.message


def test_an_anytime_search_is_stopped_at_its_limit_with_its_plans():
    """seq-sat-lama-2011 writes sas_plan.1, .2 ...; at the limit it is stopped (it had its
    time) and the best complete plan is the result."""
    planner = fd(config="seq-sat-lama-2011")
    problem = planning.load_problem(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-hard.pddl")
    result = planner.solve(problem, 2)
    # stopped from outside at the limit, or by FD itself at the same CPU limit (its exit
    # code 23, search out of time) when its CPU time reaches 2 s first: a race either may win
    assert result.status == PlanStatus.SOLVED and (planner.last_run.killed or planner.last_run.returncode == 23)
    assert len(planner.last_run.arrivals) >= 2 and all(n.startswith("sas_plan.") for n in planner.last_run.arrivals)
    assert result.planning_time >= 2
    v = planning.validate(problem, [PlanStep(action=s.action, args=s.args) for s in result.steps])
    assert v.valid and v.cost == result.cost


def test_a_portfolio_runs_through_fast_downwards_driver_on_our_translation():
    problem = planning.load_problem(PDDL / "kitchen-domain.pddl", PDDL / "kitchen-easy.pddl")
    result = fd(config="seq-opt-fdss-1").solve(problem, 30)
    assert result.status == PlanStatus.SOLVED_OPTIMALLY, result.message
    assert result.cost == fd(config="seq-opt-lmcut").solve(problem, 10).cost


# --------------------------------------------------------------------------- import budget

HEAVY = ["litellm", "scipy", "unified_planning", "matplotlib", "ray", "ConfigSpace", "numpy", "tarski", "llama_cpp"]


def modules_after(*args: str, full: bool = False) -> set[str]:
    """The top-level modules imported by ``aa ARGS`` (run in a fresh interpreter); with
    ``full``, every module's whole name."""
    name = "m" if full else "m.split('.')[0]"
    code = ("import sys, atexit\n"
            f"atexit.register(lambda: print('MODULES', ' '.join(sorted({{{name} for m in sys.modules}})),"
            " file=sys.stderr))\n"
            "from aa_framework.cli import main\n"
            f"main({list(args)!r})\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, timeout=300)
    line = [ln for ln in out.stderr.splitlines() if ln.startswith("MODULES ")]
    assert line, out.stderr
    return set(line[-1].split()[1:])


def test_aa_version_imports_nothing_heavy():
    from importlib import metadata

    out = run_aa("--version")
    assert out.returncode == 0 and out.stdout.split()[-1] == metadata.version("aa-framework")
    loaded = modules_after("--version")
    light = {*HEAVY, "pydantic", "yaml", "pluggy", "importlib_metadata"}
    assert not loaded & light, loaded & light


def test_aa_plan_imports_only_what_it_runs():
    loaded = modules_after("plan", str(PDDL / "kitchen-domain.pddl"), str(PDDL / "kitchen-easy.pddl"), "--config", "lama-first",
                           full=True)
    top = {m.split(".")[0] for m in loaded}
    assert not top & set(HEAVY), top & set(HEAVY)
    # nor the run config's models (checking --time-limit needs one constant: aa_framework.limits)
    assert "aa_framework.config" not in loaded and "aa_framework.limits" in loaded
