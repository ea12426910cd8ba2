"""The household domain: the paper's five-room home, 31 tasks in six activities.

Its data (``domain.pddl``, ``tasks.yaml``, ``scenes/*.yaml``) is package data of
``aa_domains.household``, found through :mod:`importlib.resources`, so the domain
works from an installed wheel as well as from the checkout. See docs/household.md.

Besides the core's checks (tarski's typing of every task goal and scene atom), a
household scene must be physically possible: the agent in one room, every item in
one place, every hand either free or holding one thing, every receptacle in one room,
a travel time for every path.
"""

from __future__ import annotations

from collections import Counter
from importlib import resources
from pathlib import Path

from aa_framework import FolderDomain, Scene, atom_terms, hookimpl
from aa_framework.checks import Places


def data_folder() -> Path:
    """The folder that holds the household domain's files."""
    return Path(str(resources.files("aa_domains.household")))


def scene_contradictions(scene: Scene) -> list[tuple[list[str], str]]:
    """``(atoms or objects at fault, what is wrong)`` for each physical impossibility in ``scene``."""
    facts = [atom_terms(a) for a in scene.init]
    by_pred: dict[str, list[tuple[str, ...]]] = {}
    for t in facts:
        by_pred.setdefault(t[0], []).append(t[1:])
    out: list[tuple[str, str]] = []
    rooms = [args[0] for args in by_pred.get("agent-at", [])]
    if len(rooms) != 1:
        out.append(([f"(agent-at {r})" for r in rooms] or ["agent-at"],
                    f"the agent must be in exactly one room, not {len(rooms)} ({', '.join(rooms) or 'none'})"))
    places: dict[str, list[str]] = {}
    for o, r in by_pred.get("at", []):
        places.setdefault(o, []).append(f"(at {o} {r})")
    for h, o in by_pred.get("holding", []):
        places.setdefault(o, []).append(f"(holding {h} {o})")
    for v, d in by_pred.get("on-plate", []):
        places.setdefault(v, []).append(f"(on-plate {v} {d})")
    for o, where in places.items():
        if len(where) > 1:
            out.append((where, f"{o!r} is in {len(where)} places: {', '.join(where)}"))
    item_types = {"item", "vegetable", "ingredient", "garment", "dish", "tool", "cookware", "gadget"}
    for o, typ in scene.objects.items():
        if typ in item_types and o not in places:
            out.append(([o], f"item {o!r} is nowhere (no at, holding or on-plate fact)"))
    held = Counter(h for h, _ in by_pred.get("holding", []))
    free = {args[0] for args in by_pred.get("free", [])}
    for h, typ in scene.objects.items():
        if typ != "hand":
            continue
        if held[h] > 1:
            out.append(([h], f"hand {h!r} holds {held[h]} things"))
        if held[h] and h in free:
            out.append(([f"(free {h})"], f"hand {h!r} is free and holding something"))
        if not held[h] and h not in free:
            out.append(([h], f"hand {h!r} is neither free nor holding anything"))
    located = Counter(r for r, _ in by_pred.get("in-room", []))
    receptacle_types = {"receptacle", "furniture", "machine", "clothes-washer", "clothes-dryer", "dish-washer"}
    for r, typ in scene.objects.items():
        if typ in receptacle_types and located[r] != 1:
            out.append(([r], f"receptacle {r!r} is in {located[r]} rooms, not 1"))
    for a, b in by_pred.get("path", []):
        if a == b:
            out.append(([f"(path {a} {b})"], "a path leads from a room to itself"))
        elif f"(travel {a} {b})" not in scene.numeric:
            out.append(([f"(path {a} {b})"], f"no travel time (travel {a} {b}) for this path"))
    return out


class Household(FolderDomain):
    """The household domain (a :class:`FolderDomain` over the packaged data)."""

    def __init__(self, folder: str | Path | None = None) -> None:
        super().__init__(folder or data_folder(), name="household")

    def check(self) -> list[str]:
        problems = super().check()
        if problems:  # contradictions only make sense in a well-typed scene
            return problems
        places = Places(self)
        found: dict[tuple[str | None, str], list[str]] = {}
        for name in self.scenes():
            own = str(places.scene_files(name)[0]) if places.scene_files(name) else None
            for things, why in scene_contradictions(self.scene(name)):
                spots = [places.scene_atom(name, t) if t.startswith("(") else places.scene_object(name, t) for t in things]
                # point at the scene's own file when one of the culprits is written there
                where = next((s for s in spots if s and own and s.startswith(own + ":")), spots[0])
                found.setdefault((where, why), []).append(name)
        for (where, why), names in found.items():
            also = f" (and {', '.join(map(repr, names[1:]))})" if len(names) > 1 else ""
            problems.append(f"{where + ': ' if where else ''}scene {names[0]!r}{also}: {why}")
        return problems


@hookimpl
def register_domains(register):
    register("household", Household)
