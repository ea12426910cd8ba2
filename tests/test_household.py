"""The household domain: its PDDL, task library, scenes and routine generator.

Plans come from Fast Downward: its own driver, the one up-fast-downward bundles (lama-first,
or greedy search on FF with unit costs where a test gives ``UNIT_FF``), and, for the whole
days of every scene, the fast-downward plugin with lama-first (it translates a scene once for
all its tasks). Every plan is validated with unified-planning's sequential simulator
(aa_framework.planning.validate), which also recomputes its cost.
"""

from __future__ import annotations

import importlib.resources
import shutil
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from aa_framework import BadInput, FolderDomain, PlanStep, State, Task, TaskLibrary, atom_terms
from aa_framework.planning import parse_plan, validate
from aa_framework.registry import registry
from aa_framework.routines import generate_routine
from aa_framework.simulation import StepError, World
from aa_framework.pddl import parse_sexpr

# greedy search on FF with unit costs: the first phase of the fast-downward plugin's default
# strategy (lama-first's landmarks lose their way on the six activities at once, laundry's
# placed-dirty goals among them: no plan in 60 s)
UNIT_FF = "let(hff, eval_modify_costs(ff(), cost_type=one), lazy_greedy([hff], preferred=[hff], cost_type=one))"
FD = str(importlib.resources.files("up_fast_downward").joinpath("downward/fast-downward.py"))


@pytest.fixture(scope="module")
def household():
    return registry().build("domain", "household", {})


def fd_plan(problem, search: str | None = None) -> list[PlanStep]:
    """Fast Downward's lama-first plan, or the first plan of the given search string (its own
    driver, in a subprocess)."""
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "domain.pddl").write_text(problem.domain)
        Path(tmp, "problem.pddl").write_text(problem.problem)
        run = subprocess.run(
            [sys.executable, FD, "--overall-time-limit", "60s", "--plan-file", "plan",
             *(["--alias", "lama-first"] if search is None else []), "domain.pddl", "problem.pddl",
             *(["--search", search] if search else [])],
            cwd=tmp, capture_output=True, text=True,
        )
        assert run.returncode == 0, f"no plan: exit {run.returncode}\n{run.stdout[-3000:]}"
        return parse_plan(Path(tmp, "plan").read_text())


def replay(domain, scene, facts, steps, goal) -> tuple[frozenset[str], float]:
    """Validate a plan with the simulator's PDDL interpreter: every step applicable (it
    raises otherwise), the goal true at the end. The final state and the plan's cost."""
    world = World(domain.pddl(), scene)
    for step in steps:
        facts = world.apply(facts, step)
    missing = [g for g in goal if g not in facts]
    assert not missing, f"the plan ends without {missing}"
    return facts, sum(world.cost(s) for s in steps)


def plans(domain, jobs, search: str | None = None) -> list[tuple[list[PlanStep], frozenset[str], float]]:
    """Plan ``jobs`` ((scene, facts, goal) triples) two at a time; validate each plan.
    Returns (steps, final state, cost) per job."""
    problems = [domain.problem(scene, State(facts=facts), goal) for scene, facts, goal in jobs]
    with ThreadPoolExecutor(max_workers=2) as pool:  # FD runs in subprocesses
        found = list(pool.map(lambda p: fd_plan(p, search), problems))
    return [(steps, *replay(domain, scene, facts, steps, goal)) for (scene, facts, goal), steps in zip(jobs, found)]


def plan(domain, scene, facts, goal: list[str]):
    return plans(domain, [(scene, facts, goal)])[0]


# ----------------------------------------------------------------------------- the model


def test_plugin_serves_the_packaged_data(household):
    assert household.name == "household"
    assert (household.folder / "domain.pddl").is_file()
    assert household.scenes()[0] == "default"
    assert {"default", "apartment", "moved", "capacity1", "unlimited"} <= set(household.scenes())
    assert household.check() == []


def test_library_is_the_papers(household):
    lib = household.tasks()
    paper = {
        "Cooking": ["Get a vegetable", "Clean the vegetable", "Cut the vegetable", "Cook the vegetable",
                    "Serve food", "Take out leftover food"],
        "Washing clothes": ["Collect dirty clothes", "Load dirty clothes in the washing machine",
                            "Run the washing machine", "Collect clean clothes", "Dry the clean clothes",
                            "Iron the dry clothes", "Fold the clothes", "Put away the clean clothes"],
        "Cleaning the house": ["Collect cleaning supplies", "Dust the surfaces", "Vacuum the floors",
                               "Put away the cleaning supplies", "Take out the trash"],
        "Washing dishes": ["Collect dirty dishes", "Load dirty dishes in the dishwasher", "Run the dishwasher",
                           "Put away the clean dishes"],
        "Gardening": ["Cut the grass", "Water the plants", "Put away the gardening tools"],
        "Baking": ["Preheat the oven", "Prepare baking ingredients", "Pour the batter into the baking pan",
                   "Bake in the oven", "Serve cake"],
    }
    assert {a: [lib.get(t).name for t in ids] for a, ids in lib.activities.items()} == paper
    free = {t.name for t in lib if not t.agent_busy}
    assert free == {"Run the washing machine", "Dry the clean clothes", "Preheat the oven", "Bake in the oven",
                    "Serve food", "Run the dishwasher", "Vacuum the floors"}
    assert lib.priorities == {"Cooking": 0.8, "Washing dishes": 0.7, "Cleaning the house": 0.5,
                              "Washing clothes": 0.4, "Gardening": 0.2, "Baking": 0.2}
    kinds = {t.id: t.kind for t in lib if t.activity is None}
    assert set(kinds.values()) == {"context", "undo"}
    assert lib.resolve("set up the laptop").kind == "context"
    assert lib.resolve("Put the vegetables back").kind == "undo"
    for act, ids in lib.activities.items():
        assert [lib.get(t).position for t in ids] == list(range(len(ids)))


def _actions(pddl: str) -> dict[str, dict]:
    expr = parse_sexpr(pddl)
    out = {}
    for item in expr:
        if isinstance(item, list) and item[:1] == [":action"]:
            body = dict(zip(item[2::2], item[3::2]))
            out[item[1]] = body
    return out


def _flatten(expr):
    if isinstance(expr, list):
        if expr and expr[0] == "not":
            return
        if expr and isinstance(expr[0], str) and expr[0] not in ("and",) and all(isinstance(e, str) for e in expr):
            yield expr
        for e in expr:
            if isinstance(e, list):
                yield from _flatten(e)


def _deleted(effect) -> set[str]:
    out = set()
    for e in effect[1:] if effect[:1] == ["and"] else [effect]:
        if isinstance(e, list) and e[:1] == ["not"]:
            out.add(e[1][0])
    return out


def test_every_action_needs_the_agent_and_costs_time(household):
    info = household.info
    actions = _actions(household.pddl())
    assert len(actions) == 34  # put-down-dirty: a put-down of a dirty item (docs/household.md)
    assert not set(actions) & set(info.predicates), "an action and a predicate share a name"
    for name, body in actions.items():
        pre = list(_flatten(body[":precondition"]))
        assert any(p[0] == "agent-at" for p in pre), f"{name} does not need the agent anywhere"
        eff = body[":effect"]
        costs = [e for e in eff[1:] if isinstance(e, list) and e[:1] == ["increase"]]
        assert len(costs) == 1 and costs[0][1] == ["total-cost"], name
        amount = costs[0][2]
        if isinstance(amount, str):
            assert float(amount) > 0, name
        else:
            assert amount[0] == "travel", name
    default = household.scene("default")
    assert all(v > 0 for k, v in default.numeric.items() if k.startswith("(travel"))
    # every action other than moving takes place where its receptacle (if any) is
    for name, body in actions.items():
        params = body[":parameters"]
        if "receptacle" in params or any(t in params for t in ("furniture", "clothes-washer", "clothes-dryer", "dish-washer", "machine")):
            pre = list(_flatten(body[":precondition"]))
            assert any(p[0] == "in-room" for p in pre), f"{name} acts on a receptacle in any room"


def test_task_goals_stay_true(household):
    """No action deletes a routine or context task's goal, so goals can be conjoined."""
    deleted = set()
    for body in _actions(household.pddl()).values():
        deleted |= _deleted(body[":effect"])
    for task in household.tasks():
        if task.kind == "undo":
            continue
        for a in task.goal:
            assert atom_terms(a)[0] not in deleted, f"{task.id}: {a} can be undone by an action"


def test_scene_scale_and_capacity(household):
    default = household.scene("default")
    types = default.objects
    rooms = [o for o, t in types.items() if t == "room"]
    assert sorted(rooms) == ["bedroom", "garden", "kitchen", "livingroom", "pantry"]
    hands = lambda s: [o for o, t in s.objects.items() if t == "hand"]  # noqa: E731
    assert len(hands(default)) == 2
    assert len(hands(household.scene("capacity1"))) == 1
    items = [o for o, t in types.items() if household.info.is_subtype(t, "item")]
    assert len(hands(household.scene("unlimited"))) >= len(items)
    receptacles = [o for o, t in types.items() if household.info.is_subtype(t, "receptacle")]
    assert 19 <= len(receptacles) <= 22 and 25 <= len(items) <= 35
    # the paper's travel times, both ways
    assert default.numeric["(travel bedroom pantry)"] == default.numeric["(travel pantry bedroom)"] == 140
    assert default.numeric["(travel pantry garden)"] == 20
    apartment = household.scene("apartment")
    assert apartment.numeric != default.numeric and "(path bedroom garden)" not in apartment.init
    moved = household.scene("moved")
    assert {a for a in moved.init if a.startswith("(at ")} != {a for a in default.init if a.startswith("(at ")}


# ----------------------------------------------------------------------------- planning


@pytest.mark.slow
def test_every_task_alone_from_the_default_scene(household):
    scene = household.scene("default")
    facts = scene.state().facts
    lib = list(household.tasks())
    for task, (steps, end, cost) in zip(lib, plans(household, [(scene, facts, t.goal) for t in lib])):
        if all(g in facts for g in task.goal):  # e.g. putting the vegetables back: nothing to undo
            assert steps == [], task.id
        else:  # 1 to a few dozen actions from the default state, the predecessors included
            assert 1 <= len(steps) <= 60 and cost > 0, task.id


@pytest.mark.slow
def test_every_task_from_the_states_routine_prefixes_leave(household):
    """Myopic days: each task planned alone from the state the earlier tasks' plans left;
    no plan undoes an earlier task."""
    scene = household.scene("default")
    lib = household.tasks()
    routines = [household.routine(activities=3, seed=seed) for seed in (3, 11)]

    def day(routine):
        facts = scene.state().facts
        for n, tid in enumerate(routine):
            problem = household.problem(scene, State(facts=facts), lib.get(tid).goal)
            facts, _ = replay(household, scene, facts, fd_plan(problem), household.goal_of(routine[: n + 1]))
        return facts

    with ThreadPoolExecutor(max_workers=2) as pool:
        ends = list(pool.map(day, routines))
    for routine, end in zip(routines, ends):
        assert all(g in end for g in household.goal_of(routine))


@pytest.mark.slow
def test_every_activity_in_one_plan(household):
    scene = household.scene("default")
    lib = household.tasks()
    facts = scene.state().facts
    results = plans(household, [(scene, facts, household.goal_of(ids)) for ids in lib.activities.values()], UNIT_FF)
    assert all(len(steps) > 0 for steps, _, _ in results)


@pytest.mark.slow
def test_whole_routines_and_all_tasks_in_every_scene(household):
    """The goals of any set of tasks are consistent: all 34 at once hold at the end of one
    plan in every scene (so every subset's goals can hold together), and so do whole sampled
    routines'. The plan is made task by task, each from the state the previous ones leave
    (no planner finds one for all 34 at once in 60 s since collecting laundry means
    collecting it dirty: washing first is a dead end the heuristics do not see), and
    unified-planning's validator checks it whole, against the goal of all the tasks, and
    agrees with the simulator on its cost. The tasks are planned by the fast-downward plugin
    with lama-first, FD's search as ``fd_plan`` runs it, since the plugin translates a scene
    once for all its tasks (option ``reuse``) where FD's own driver translates each problem
    afresh: 5 s a task in the ``unlimited`` scene's 30 hands (this machine, 2026-12-24, the
    five scenes' 34 tasks one after another: 24 s against 264 s)."""
    lib = household.tasks()
    jobs = [(household.scene(name), lib.ids()) for name in household.scenes()]
    jobs += [(household.scene("default"), household.routine(seed=s)) for s in (1, 2)]

    def day(job):
        scene, ids = job
        planner = registry().build("planner", "fast-downward", {"config": "lama-first"})  # one a day planned
        facts, steps, cost = scene.state().facts, [], 0.0
        for tid in ids:
            r = planner.solve(household.problem(scene, State(facts=facts), lib.get(tid).goal), 60)
            assert r.solved, f"{scene.name}, {tid}: {r.message}"
            part = list(r.steps)
            facts, c = replay(household, scene, facts, part, lib.get(tid).goal)
            steps, cost = steps + part, cost + c
        return steps, cost

    with ThreadPoolExecutor(max_workers=2) as pool:  # FD runs in subprocesses
        found = list(pool.map(day, jobs))
    for (scene, ids), (steps, cost) in zip(jobs, found):
        verdict = validate(household.problem(scene, scene.state(), household.goal_of(ids)), steps)
        assert verdict.valid, f"{scene.name}: {verdict.message}"
        assert verdict.cost == pytest.approx(cost), scene.name


def test_one_hand_means_one_thing_at_a_time(household):
    scene = household.scene("capacity1")
    goal = household.goal_of(["collect_dirty_clothes"])
    steps, _, _ = plan(household, scene, scene.state().facts, goal)
    world = World(household.pddl(), scene)
    facts = scene.state().facts
    for step in steps:
        facts = world.apply(facts, step)
        assert sum(1 for f in facts if f.startswith("(holding ")) <= 1


def _steps(text: str) -> list[PlanStep]:
    return parse_plan("\n".join(f"({line})" for line in text.strip().splitlines()))


def test_a_machine_run_counts_for_what_was_inside(household):
    """Run the washing machine means the collected clothes are washed: running it with the
    towel alone, then loading the rest, does not tick the task off; a full load does."""
    scene = household.scene("default")
    world = World(household.pddl(), scene)
    goal = household.goal_of(["run_washing_machine"])
    towel_only = _steps("""
        go bedroom kitchen
        pick-up towel counter left kitchen
        go kitchen pantry
        load-washer towel washing-machine left pantry
        run-machine washing-machine towel pantry
        unload-washer towel washing-machine left pantry
        reset-machine washing-machine pantry
        go pantry bedroom
        put-down towel laundry-basket left bedroom
        pick-up shirt bed right bedroom
        pick-up trousers bed left bedroom
        go bedroom pantry
        load-washer shirt washing-machine right pantry
        load-washer trousers washing-machine left pantry""")
    facts = scene.state().facts
    for step in towel_only:
        facts = world.apply(facts, step)
    assert household.goal_of(["load_washing_machine"])[0] in facts  # everything was put in...
    assert not State(facts=facts).holds(goal)  # ...but the shirt and trousers were not washed
    assert State(facts=facts).missing(goal) == ["(ran-with shirt washing-machine)", "(ran-with trousers washing-machine)"]
    # a full load, started once: each thing inside is confirmed in the running cycle
    facts = household.scene("default").state().facts
    _, cost = replay(household, scene, facts, [*_steps("""
        pick-up shirt bed right bedroom
        pick-up trousers bed left bedroom
        go bedroom kitchen
        go kitchen pantry
        load-washer shirt washing-machine right pantry
        load-washer trousers washing-machine left pantry
        go pantry kitchen
        pick-up towel counter left kitchen
        go kitchen pantry
        load-washer towel washing-machine left pantry
        run-machine washing-machine towel pantry
        run-machine washing-machine shirt pantry
        run-machine washing-machine trousers pantry""")], goal)
    assert cost == 60 + 80 + 80 + 80 + 3 * 5 + 3 * 10 + 3 * 5


def test_collecting_dirty_clothes_means_before_the_wash(household):
    """Collect dirty clothes means putting them in the basket dirty: a towel washed first and
    put in the basket afterwards does not count (a joint plan did that to save a trip, and
    left wet laundry in the bedroom), one put there dirty does."""
    scene = household.scene("default")
    world = World(household.pddl(), scene)
    goal = "(placed-dirty towel laundry-basket)"
    assert goal in household.goal_of(["collect_dirty_clothes"])
    washed_first = scene.state().facts
    for step in _steps("""
        go bedroom kitchen
        pick-up towel counter left kitchen
        go kitchen pantry
        load-washer towel washing-machine left pantry
        run-machine washing-machine towel pantry
        unload-washer towel washing-machine left pantry
        go pantry bedroom"""):
        washed_first = world.apply(washed_first, step)
    with pytest.raises(StepError, match="dirty"):  # no longer dirty: put-down-dirty does not apply
        world.apply(washed_first, PlanStep(action="put-down-dirty", args=["towel", "laundry-basket", "left", "bedroom"]))
    after = world.apply(washed_first, PlanStep(action="put-down", args=["towel", "laundry-basket", "left", "bedroom"]))
    assert "(placed towel laundry-basket)" in after and goal not in after
    dirty = scene.state().facts
    for step in _steps("""
        go bedroom kitchen
        pick-up towel counter left kitchen
        go kitchen bedroom
        put-down-dirty towel laundry-basket left bedroom"""):
        dirty = world.apply(dirty, step)
    assert goal in dirty and "(placed towel laundry-basket)" in dirty


def test_nothing_is_mixed_into_a_baked_cake(household):
    """Bake in the oven means the batter with its ingredients is baked: once the pan has been
    baked nothing more goes in, so a plan cannot bake a part of the batter and add the rest."""
    scene = household.scene("default")
    world = World(household.pddl(), scene)
    facts = scene.state().facts
    for step in _steps("""
        go bedroom kitchen
        pick-up eggs fridge left kitchen
        put-down eggs counter left kitchen
        pick-up baking-pan cupboard right kitchen
        put-down baking-pan counter right kitchen
        mix-in eggs baking-pan counter kitchen
        preheat-oven oven kitchen
        pick-up baking-pan counter right kitchen
        put-down baking-pan oven right kitchen
        bake baking-pan oven kitchen
        pick-up baking-pan oven right kitchen
        put-down baking-pan counter right kitchen
        go kitchen pantry
        pick-up sugar pantry-shelf left pantry
        go pantry kitchen
        put-down sugar counter left kitchen"""):
        facts = world.apply(facts, step)
    with pytest.raises(Exception, match="baked"):
        world.apply(facts, PlanStep(action="mix-in", args=["sugar", "baking-pan", "counter", "kitchen"]))
    goal = household.goal_of(["bake"])
    assert not State(facts=facts).holds(goal)
    for t in ("bake", "serve_cake"):  # both name the batter's ingredients
        assert set(household.goal_of(["pour_batter"])) <= set(household.goal_of([t]))


# ----------------------------------------------------------------------------- routines


def test_routines_keep_order_and_are_seeded(household):
    lib = household.tasks()
    for seed in range(20):
        r = generate_routine(lib, activities=3, seed=seed)
        acts = {lib.get(t).activity for t in r}
        assert len(acts) == 3 and len(r) == len(set(r))
        for act in acts:
            assert [t for t in r if lib.get(t).activity == act] == lib.activities[act]
        assert generate_routine(lib, activities=3, seed=seed) == r
    full = generate_routine(lib, seed=0)
    assert sorted(full) == sorted(t for ids in lib.activities.values() for t in ids)
    assert len({tuple(generate_routine(lib, activities=3, seed=s)) for s in range(20)}) > 5
    assert household.routine(activities=2, seed=4) == generate_routine(lib, activities=2, seed=4)
    days = household.history(3, seed=1, activities=3)
    assert len(days) == 3 and len({tuple(d) for d in days}) > 1


def _lib(spec: dict[str, list[tuple[str, bool]]], priorities: dict[str, float]) -> TaskLibrary:
    tasks, acts = [], {}
    for act, items in spec.items():
        acts[act] = [tid for tid, _ in items]
        for pos, (tid, busy) in enumerate(items):
            tasks.append(Task(id=tid, name=tid, goal=["(done)"], activity=act, position=pos, agent_busy=busy))
    return TaskLibrary(tasks=tasks, activities=acts, priorities=priorities)


def test_pause_after_a_task_without_the_agent():
    lib = _lib({"A": [("a1", True), ("a2", False), ("a3", True), ("a4", True)],
                "B": [("b1", True), ("b2", True), ("b3", True), ("b4", True)]}, {"A": 0.9, "B": 0.5})
    assert generate_routine(lib, pause=2) == ["a1", "a2", "b1", "b2", "a3", "a4", "b3", "b4"]
    assert generate_routine(lib, pause=3) == ["a1", "a2", "b1", "b2", "b3", "a3", "a4", "b4"]
    assert generate_routine(lib, pause=0) == ["a1", "a2", "a3", "a4", "b1", "b2", "b3", "b4"]


def test_when_every_activity_is_held_a_random_one_is_released():
    lib = _lib({"A": [("a1", False), ("a2", True)], "B": [("b1", False), ("b2", True)]}, {"A": 0.9, "B": 0.5})
    seen = {tuple(generate_routine(lib, seed=s)) for s in range(30)}
    assert seen == {("a1", "b1", "a2", "b2"), ("a1", "b1", "b2", "a2")}


def test_household_routines_honour_the_pause(household):
    """After a task without the agent, its activity's next task comes only after ``pause``
    other tasks, unless every other unfinished activity was held at that point."""
    lib = household.tasks()
    pause = 2

    def held(r, act, j):
        ks = [k for k in range(j) if lib.get(r[k]).activity == act]
        return bool(ks) and not lib.get(r[ks[-1]]).agent_busy and j - 1 - ks[-1] < pause

    early = 0
    for seed in range(40):
        r = generate_routine(lib, activities=4, seed=seed, pause=pause)
        for j, tid in enumerate(r):
            act = lib.get(tid).activity
            if held(r, act, j):  # taken while held: only as a release
                early += 1
                unfinished = {lib.get(t).activity for t in r[j + 1:]} - {act}
                assert all(held(r, b, j) for b in unfinished), (seed, j, r)
    assert early > 0  # releases do happen in these routines


def test_bad_routine_requests(household):
    lib = household.tasks()
    with pytest.raises(BadInput, match="1 to 6 activities"):
        generate_routine(lib, activities=7)
    with pytest.raises(BadInput, match="pause"):
        generate_routine(lib, pause=-1)
    with pytest.raises(BadInput, match="unknown task 'cut_vegetabel'.*cut_vegetable"):
        lib.get("cut_vegetabel")
    with pytest.raises(BadInput, match="unknown routine generator"):
        household.routine(generator="markov")


# ----------------------------------------------------------------------------- bad input


@pytest.fixture
def copy(tmp_path, household):
    folder = tmp_path / "house"
    shutil.copytree(household.folder, folder, ignore=shutil.ignore_patterns("__pycache__", "*.py"))
    return folder


def _edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text, old
    path.write_text(text.replace(old, new, 1))


def _line(path: Path, needle: str) -> int:
    return next(i for i, line in enumerate(path.read_text().splitlines(), 1) if needle in line)


def test_check_names_file_line_and_thing(copy):
    tasks = copy / "tasks.yaml"
    _edit(tasks, '["(rinsed carrot)"]', '["(rinsed fridge)"]')
    _edit(tasks, '["(chopped carrot)"]', '["(choped carrot)"]')
    _edit(tasks, '["(cooked carrot)"]', '["(cooked carot)"]')
    _edit(tasks, '["(served carrot)"]', '["(in-room fridge garden)"]')
    scene = copy / "scenes" / "default.yaml"
    _edit(scene, "  - (at suit wardrobe)\n", "  - (at suit wardrobe)\n  - (holding carrot left)\n  - (at book)\n")
    _edit(scene, "  item: [trash-bag, book]\n", "  item: [trash-bag, book]\n  gizmo: [widget]\n")
    _edit(scene, "(travel pantry garden): 20", "(travel pantry garden): 20.5")
    problems = FolderDomain(copy, name="house").check()
    text = "\n".join(problems)

    def has(file: Path, needle: str, *words: str) -> None:
        line = f"{file}:{_line(file, needle)}:"
        assert any(p.startswith(line) and all(w in p for w in words) for p in problems), (line, words, text)

    has(tasks, "(rinsed fridge)", "clean_vegetable", "'fridge' is a furniture", "vegetable")
    has(tasks, "(choped carrot)", "cut_vegetable", "unknown predicate 'choped'")
    has(tasks, "(cooked carot)", "cook_vegetable", "unknown object 'carot'")
    has(tasks, "(in-room fridge garden)", "serve_food", "never become true")
    has(scene, "(holding carrot left)", "'default'", "'carrot' is a vegetable", "hand")
    has(scene, "(at book)\n".strip(), "at takes 2 arguments")
    has(scene, "gizmo", "unknown type 'gizmo'")
    has(scene, "(travel pantry garden)", "whole numbers")
    # problems inherited by the scenes that extend default are reported once
    assert sum("choped" in p for p in problems) == 1
    assert sum("(holding carrot left)" in p for p in problems) == 1
    assert all("\n" not in p for p in problems)


def test_check_finds_scene_contradictions(copy, household):
    scene = copy / "scenes" / "moved.yaml"
    _edit(scene, "  - (agent-at kitchen)\n", "  - (agent-at kitchen)\n  - (agent-at garden)\n  - (at book bed)\n")
    problems = type(household)(copy).check()
    assert any(p.startswith(f"{scene}:") and "'moved'" in p and "exactly one room" in p for p in problems), problems
    assert any(f"{scene}:{_line(scene, '(at book bed)')}:" in p and "'book' is in 2 places" in p for p in problems)
    assert not any("'default'" in p for p in problems)


@pytest.mark.parametrize(
    "edit, message",
    [
        (("tasks.yaml", "      - id: clean_vegetable\n", "      - clean_vegetable\n      - id: x\n"),
         r"tasks.yaml:\d+: a task is a mapping"),
        (("tasks.yaml", "        name: Clean the vegetable\n", ""), r"tasks.yaml:\d+: task 'clean_vegetable': name"),
        (("tasks.yaml", "      - id: cut_vegetable\n", "      - id: get_vegetable\n"),
         r"tasks.yaml: task id 'get_vegetable' is defined twice"),
        (("tasks.yaml", "  Cooking:\n", "  Cooking: [\n"), r"tasks.yaml:\d+: YAML syntax error"),
        (("tasks.yaml", "        goal: [\"(rinsed carrot)\"]\n", "        goal: [\"()\"]\n"),
         r"tasks.yaml:\d+: task 'clean_vegetable'"),
    ],
)
def test_bad_task_library(copy, edit, message):
    file, old, new = edit
    _edit(copy / file, old, new)
    with pytest.raises(BadInput, match=message):
        FolderDomain(copy, name="house").tasks()


def test_bad_scenes(copy):
    scenes = copy / "scenes"
    _edit(scenes / "moved.yaml", "extends: default", "extends: nowhere")
    d = FolderDomain(copy, name="house")
    with pytest.raises(BadInput, match=r"moved.yaml:\d+: scene 'moved' extends unknown scene 'nowhere'"):
        d.scene("moved")
    (scenes / "a.yaml").write_text("extends: b\n")
    (scenes / "b.yaml").write_text("extends: a\n")
    with pytest.raises(BadInput, match=r"b.yaml:1: scene 'b' extends itself \(through a -> b -> a\)"):
        d.scene("a")
    with pytest.raises(BadInput, match="unknown scene 'attic'.*known: default"):
        d.scene("attic")
    problems = d.check()
    assert any("extends unknown scene 'nowhere'" in p for p in problems)
    assert any("extends itself" in p for p in problems)
