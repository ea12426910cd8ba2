"""The paper's routine generator: one day's tasks, interleaving activities.

Rules (Anticipate & Act, section "Prompting LLMs and Planning"):

1. choose ``activities`` of the library's activities at random (all of them when None);
2. take the activities in order of priority (higher first; ties in a seeded random order);
   the first activity that is not held and not finished gives the next task, in the
   activity's own fixed order;
3. after a task that runs without the agent (``agent_busy: false``, e.g. "Run the washing
   machine") its activity is held for ``pause`` tasks, i.e. the next ``pause`` tasks come
   from other activities;
4. when every unfinished activity is held, a random one of them is released.

Everything random comes from ``random.Random(seed)``: the same seed gives the same day.
"""

from __future__ import annotations

import random
from collections import deque

from .errors import BadInput
from .model import TaskLibrary


def generate_routine(
    library: TaskLibrary,
    activities: int | None = None,
    seed: int = 0,
    pause: int = 2,
) -> list[str]:
    """One day's task ids, in order, following the paper's rules (see the module docstring)."""
    names = [a for a, ids in library.activities.items() if ids]
    if not names:
        raise BadInput("the task library has no activities to make a routine from")
    if activities is not None and not 1 <= activities <= len(names):
        raise BadInput(f"a routine needs 1 to {len(names)} activities, not {activities}")
    if pause < 0:
        raise BadInput(f"the pause after a task without the agent must be >= 0, not {pause}")
    for act in names:
        for tid in library.activities[act]:
            library.get(tid)  # an activity naming an unknown task is a BadInput here

    rng = random.Random(seed)
    chosen = names if activities is None else rng.sample(names, activities)
    tie = {a: rng.random() for a in chosen}
    order = sorted(chosen, key=lambda a: (-library.priorities.get(a, 0.5), tie[a]))

    queues = {a: deque(library.activities[a]) for a in order}
    held = {a: 0 for a in order}
    routine: list[str] = []
    while any(queues.values()):
        pending = [a for a in order if queues[a]]
        free = [a for a in pending if held[a] == 0]
        if free:
            act = free[0]
        else:  # everything left is held: release one at random
            act = rng.choice(pending)
            held[act] = 0
        task_id = queues[act].popleft()
        routine.append(task_id)
        for other in order:
            if other != act and held[other] > 0:
                held[other] -= 1
        if not library.get(task_id).agent_busy:
            held[act] = pause
    return routine
