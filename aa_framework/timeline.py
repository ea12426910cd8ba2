"""One episode over domain time, as a picture: where the agent is, and when tasks are done.

Drawn from episode records as ``results.jsonl`` holds them (``trace``: every executed
step with its start and duration; ``tasks``: each task's status, start and end). One row
per agent (anticipating, myopic): a bar per executed step, coloured by the room the agent
is in (grey while it walks from one room to another), and a mark where each task is
finished (hollow: it was already done when it came; ``×n``: n tasks finished at once).

The rooms come from replaying the trace on the domain's PDDL from the scene's initial
state (:func:`places`); when the domain or scene is not at hand, or the agent's place is
not a fact the replay can find, the bars are coloured by the task they served instead.
``aa show DIR``, ``aa run`` and ``aa report`` draw it; ``benchmarks/episode_timeline.py``
runs an episode pair and draws it for docs/.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

# predicates that say where the agent is (its last argument is the place)
AGENT_PREDICATES = ("agent-at", "agent-in", "robot-at", "robot-in", "at-agent", "at-robot")
WALKING = "#d9d9d9"


def _place(facts) -> str | None:
    for fact in facts:
        name, *args = fact.strip("()").split()
        if name in AGENT_PREDICATES and args:
            return args[-1]
    return None


def places(domain_pddl: str, scene: Any, trace: list[dict]) -> list[str | None] | None:
    """Per executed step, the agent's place during it (None while it moves between places),
    by replaying the trace from the scene's initial state; None when the replay fails (the
    trace is not of this domain and scene) or the agent's place is no fact of the state."""
    from .model import PlanStep
    from .simulation import StepError, World

    world = World(domain_pddl, scene)
    facts = scene.state().facts
    if _place(facts) is None:
        return None
    out: list[str | None] = []
    for step in trace:
        name, *args = step["action"].strip("()").split()
        before = _place(facts)
        if step.get("ok", True):
            try:
                facts = world.apply(facts, PlanStep(action=name, args=args))
            except (StepError, KeyError, ValueError):
                return None
        after = _place(facts)
        out.append(before if after == before else None)
    return out


def draw(rows: list[tuple[str, dict, list[str | None] | None]], path: str | Path, title: str | None = None) -> Path:
    """Draw ``[(label, episode record, places or None), ...]``, one row each, into ``path`` (PNG)."""
    from matplotlib import colormaps
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    by_room = all(p is not None for _, _, p in rows)
    if by_room:
        names = sorted({p for _, _, ps in rows for p in ps if p})
    else:
        names = list(dict.fromkeys(s.get("task", "?") for _, rec, _ in rows for s in rec.get("trace", [])))
    palette = colormaps["tab10" if len(names) <= 10 else "tab20"]
    colour = {n: palette(i % palette.N) for i, n in enumerate(names)}

    fig = Figure(figsize=(11, 1.6 + 0.9 * len(rows)), layout="constrained")
    ax = fig.subplots()
    longest = max([rec.get("execution_time") or 0.0 for _, rec, _ in rows] + [1.0])
    for row, (label, rec, ps) in enumerate(rows):
        y = len(rows) - 1 - row
        for i, step in enumerate(rec.get("trace", [])):
            key = ps[i] if by_room and ps is not None else step.get("task", "?")
            ax.broken_barh([(step["start"], step["duration"])], (y - 0.3, 0.6),
                           color=colour.get(key, WALKING) if key else WALKING, edgecolor="none")
        marks: dict[tuple[float, bool], int] = {}  # tasks finished at the same moment share one mark
        for t in rec.get("tasks", []):
            hollow = t.get("status") == "already-done"
            x = round(t.get("start", 0.0) if hollow else t.get("end", t.get("start", 0.0)), 1)
            marks[(x, hollow)] = marks.get((x, hollow), 0) + 1
        for (x, hollow), n in marks.items():
            my = y + (0.56 if hollow else 0.42)
            ax.plot(x, my, marker="v", markersize=6, color="black", markerfacecolor="white" if hollow else "black")
            if n > 1:
                ax.text(x, my, f"  ×{n}", va="center", ha="left", fontsize=8)
        ax.text(rec.get("execution_time") or 0.0, y,
                f"  {rec.get('execution_time') or 0:.0f} s, {rec.get('plan_length', 0)} steps, {rec.get('status', '')}",
                va="center", fontsize=9)
    ax.set_yticks(range(len(rows)), [label for label, _, _ in reversed(rows)])
    ax.set_ylim(-0.5, len(rows) - 0.2)
    ax.set_xlabel("domain time (s)")
    ax.set_xlim(0, longest * 1.22)
    handles = [Patch(color=colour[n], label=n) for n in names]
    if by_room:
        handles.append(Patch(color=WALKING, label="walking"))
    fig.legend(handles=handles, ncol=min(len(handles), 8), loc="outside lower center", frameon=False, fontsize=8,
               title=None if by_room else "bars: the task being worked on", title_fontsize=8)
    what = "rooms visited" if by_room else "steps by task"
    ax.set_title(f"{title + ': ' if title else ''}{what}; ▼ task done, ▽ already done when it came (×n: n at once)",
                 fontsize=10)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    return path
