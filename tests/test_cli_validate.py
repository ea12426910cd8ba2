"""`aa validate` checks a user's own domain folder against its PDDL and lists every problem."""

from __future__ import annotations

import textwrap

from conftest import run_aa

DOMAIN = """\
(define (domain corridor)
  (:requirements :strips :typing :action-costs)
  (:types room item)
  (:predicates (agent-in ?r - room) (item-in ?i - item ?r - room) (lit ?r - room))
  (:functions (total-cost) - number)
  (:action walk :parameters (?from ?to - room)
    :precondition (agent-in ?from)
    :effect (and (not (agent-in ?from)) (agent-in ?to) (increase (total-cost) 10)))
  (:action switch-on :parameters (?r - room)
    :precondition (and (agent-in ?r) (not (lit ?r)))
    :effect (and (lit ?r) (increase (total-cost) 2))))
"""


def make_world(root, tasks: str, scene: str):
    (root / "world" / "scenes").mkdir(parents=True)
    (root / "world" / "domain.pddl").write_text(DOMAIN)
    (root / "world" / "tasks.yaml").write_text(textwrap.dedent(tasks))
    (root / "world" / "scenes" / "default.yaml").write_text(textwrap.dedent(scene))
    config = root / "c.yaml"
    config.write_text("domain: {path: world}\nanticipator: oracle\nhistory: {days: 0}\nroutine: [light_a]\n")
    return config


def test_every_problem_of_a_domain_folder_is_listed_with_file_and_line(tmp_path):
    config = make_world(
        tmp_path,
        """\
        activities:
          Lights:
            tasks:
              - {id: light_a, name: Light room a, goal: ["(lit a)"]}
              - {id: light_x, name: Light room x, goal: ["(lit x)"]}
              - {id: carry, name: Carry, goal: ["(item-in a b)"]}
        """,
        """\
        objects: {room: [a, b]}
        init: ["(agent-in a)", "(glow a)"]
        """,
    )
    out = run_aa("validate", str(config))
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert all(l.startswith("error: ") for l in lines) and len(lines) == 3, out.stderr
    world = tmp_path / "world"
    assert any(f"{world}/scenes/default.yaml:2:" in l and "'glow'" in l for l in lines)
    assert any(f"{world}/tasks.yaml:5:" in l and "unknown object 'x'" in l for l in lines)
    assert any(f"{world}/tasks.yaml:6:" in l and "'a' is a room" in l for l in lines)


def test_a_sound_domain_folder_validates(tmp_path):
    config = make_world(
        tmp_path,
        """\
        activities:
          Lights:
            tasks:
              - {id: light_a, name: Light room a, goal: ["(lit a)"]}
        """,
        """\
        objects: {room: [a, b]}
        init: ["(agent-in a)"]
        """,
    )
    out = run_aa("validate", str(config))
    assert out.returncode == 0, out.stderr
    assert "domain world (1 tasks" in out.stdout
