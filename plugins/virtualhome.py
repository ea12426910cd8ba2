"""The ``virtualhome`` executor: runs the plan as a VirtualHome program.

Each PDDL step becomes VirtualHome script lines (``[Walk] <freezer> (289)``, ``[Grab]
<carrot> (412)``...) through the domain's mapping file (``virtualhome.yaml`` in the
domain folder: see domains/household/virtualhome.yaml for its keys), and runs on an
environment graph with VirtualHome's own evolving-graph simulator (no Unity needed;
virtualhome-eval ships it with its TrimmedTestScene1 graphs). The graph is built from
the PDDL state: the agent's room, where each item is, what is held; rooms and objects
the graph lacks are added with VirtualHome's properties for their class (or the
mapping's), and the run's notes say which.

A step is checked against the PDDL state first (as the simulator does), then its
script lines run; a line VirtualHome refuses is an execution failure with
VirtualHome's reason. The PDDL state advances with the step's effects and durations
are the domain's costs. Graph conditions from the mapping are checked for the atoms a
step adds and, for the ``final`` predicates, on the final graph: ``details["checked"]``
maps each checked atom to whether the graph agrees, ``details["graph"]`` counts nodes
and edges, ``details["program"]`` is the VirtualHome program that ran.

An optional extra: ``pip install 'aa-framework[virtualhome]'``.
"""

from __future__ import annotations

import copy
import functools
import json
import re
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from aa_framework import BadInput, Environment, ExecutionResult, PlanStep, State, TraceStep, hookimpl
from aa_framework.simulation import StepError, World, step_done

INSTALL = "pip install 'aa-framework[virtualhome]'"
_LINE = re.compile(r"^\[(\w+)\]((?:\s*<[^>]+>)*)\s*(\?)?\s*$")
_PARAM = re.compile(r"<([^>]+)>")


def _vh():
    try:
        from virtualhome_eval.simulation.evolving_graph import environment, execution, scripts, utils
    except ImportError as exc:
        raise BadInput(f"the virtualhome executor needs virtualhome-eval ({exc}); install it with {INSTALL}") from None
    return environment, execution, scripts, utils


@functools.lru_cache(maxsize=4)
def _graph_files(scene: str) -> tuple[str, ...]:
    from importlib import resources

    root = Path(str(resources.files("virtualhome_eval"))) / "dataset"
    return tuple(sorted(str(p) for p in root.glob(f"*/init_and_final_graphs/{scene}_graph/*/*.json")))


@functools.lru_cache(maxsize=4)
def _base_graph(spec: str, folder: str | None) -> dict:
    path = Path(spec)
    if not path.is_absolute() and folder:
        path = Path(folder) / spec
    if path.suffix == ".json":
        if not path.is_file():
            raise BadInput(f"VirtualHome graph not found: {path}")
        data = json.loads(path.read_text())
    else:
        files = _graph_files(spec)
        if not files:
            raise BadInput(f"virtualhome-eval ships no graphs of scene {spec!r} (try TrimmedTestScene1)")
        data = json.loads(Path(files[0]).read_text())
    return data.get("init_graph", data)


@functools.lru_cache(maxsize=1)
def _resources() -> tuple[dict, dict]:
    _, _, _, utils = _vh()
    from importlib import resources

    res = Path(str(resources.files("virtualhome_eval"))) / "resources"
    equivalence = utils.load_name_equivalence(str(res / "class_name_equivalence.json"))
    properties = json.loads((res / "properties_data.json").read_text())
    return equivalence, properties


class Mapping:
    """The mapping file, read and checked once."""

    def __init__(self, path: Path):
        if not path.is_file():
            raise BadInput(f"the virtualhome executor needs a mapping file, and there is none at {path}")
        import yaml

        data = yaml.safe_load(path.read_text()) or {}
        self.path = path
        self.graph = str(data.get("graph", "TrimmedTestScene1"))
        self.state = {"agent": "agent-at", "room_of": "in-room", "at": "at", "holding": "holding",
                      **(data.get("state") or {})}
        self.hands = dict(data.get("hands") or {})
        self.rooms = {str(k): str(v) for k, v in (data.get("rooms") or {}).items()}
        self.objects: dict[str, tuple[str, list[str] | None]] = {}
        for name, spec in (data.get("objects") or {}).items():
            if isinstance(spec, dict):
                self.objects[str(name)] = (str(spec["class"]), list(spec.get("properties") or []))
            else:
                self.objects[str(name)] = (str(spec), None)
        self.actions: dict[str, list[tuple[str, list[str], bool]]] = {}
        for action, lines in (data.get("actions") or {}).items():
            parsed = []
            for line in lines or []:
                m = _LINE.match(line.strip())
                if not m:
                    raise BadInput(f"action {action}: cannot read script line {line!r}", str(path))
                parsed.append((m.group(1), _PARAM.findall(m.group(2)), bool(m.group(3))))
            self.actions[str(action)] = parsed
        self.conditions = {str(k): str(v) for k, v in (data.get("conditions") or {}).items()}
        self.final = set(data.get("final") or [])


@functools.lru_cache(maxsize=8)
def _mapping(path: str) -> Mapping:
    return Mapping(Path(path))


class Session:
    """A VirtualHome graph state kept in step with a PDDL state."""

    def __init__(self, mapping: Mapping, world: World, facts: frozenset[str], folder: str | None):
        self.env_mod, self.exe_mod, self.scripts, _ = _vh()
        self.mapping = mapping
        self.world = world
        self.notes: list[str] = []
        self.ids: dict[str, int] = {}
        equivalence, self.properties = _resources()
        graph = self._build(copy.deepcopy(_base_graph(mapping.graph, folder)), facts)
        self.graph = self.env_mod.EnvironmentGraph(graph)
        self.executor = self.exe_mod.ScriptExecutor(self.graph, equivalence)
        self.state = self.env_mod.EnvironmentState(self.graph, equivalence, instance_selection=True)
        self.size = {"nodes": len(graph["nodes"]), "edges": len(graph["edges"])}
        self.facts = facts

    # ---------------------------------------------------------------- building the graph
    def _build(self, g: dict, facts: frozenset[str]) -> dict:
        m = self.mapping
        nodes = {n["id"]: n for n in g["nodes"]}
        edges = {(e["from_id"], e["relation_type"], e["to_id"]) for e in g["edges"]}
        next_id = [max(nodes) + 1]
        char = min(n["id"] for n in nodes.values() if n["class_name"] == "character")
        atoms = [f[1:-1].split(" ") for f in facts]

        def add(cls: str, category: str, props: list[str] | None, why: str) -> int:
            props = props if props is not None else self.properties.get(cls)
            if props is None:
                raise BadInput(f"VirtualHome has no properties for class {cls!r}; give them in {m.path}")
            states = (["CLOSED"] if "CAN_OPEN" in props else []) + (["OFF"] if "HAS_SWITCH" in props else [])
            nid = next_id[0]
            next_id[0] += 1
            nodes[nid] = {"id": nid, "class_name": cls, "category": category, "properties": list(props),
                          "states": states + ["CLEAN"], "prefab_name": None, "bounding_box": None}
            self.notes.append(f"added {why} {cls} ({nid})")
            return nid

        def inside_room(nid: int) -> int | None:
            for f, r, t in edges:
                if f == nid and r == "INSIDE" and nodes[t]["category"] == "Rooms":
                    return t
            return None

        def detach(nid: int) -> None:
            for e in [e for e in edges if nid in (e[0], e[2]) and e[1] in ("ON", "INSIDE", "CLOSE", "HOLDS_LH", "HOLDS_RH")]:
                edges.discard(e)

        # rooms
        for room, cls in m.rooms.items():
            if room not in self.world.objects:
                continue
            found = [n["id"] for n in nodes.values() if n["category"] == "Rooms" and n["class_name"] == cls]
            self.ids[room] = found[0] if found else add(cls, "Rooms", [], f"room {room} as")
        # receptacles: a node of the class in the mapped room, else a new one there
        room_of = {a[1]: a[2] for a in atoms if a[0] == m.state["room_of"] and len(a) == 3}
        used: set[int] = set()
        for obj, room in sorted(room_of.items()):
            cls, props = self._class(obj)
            vroom = self.ids[room]
            found = [n["id"] for n in nodes.values() if n["class_name"] == cls and n["id"] not in used
                     and inside_room(n["id"]) == vroom]
            nid = found[0] if found else add(cls, "Furniture", props, f"{obj} in {room} as")
            if not found:
                edges.add((nid, "INSIDE", vroom))
            self.ids[obj] = nid
            used.add(nid)
        # items: reuse a node of the class anywhere, else add one; then place it as the state says
        items = sorted(o for o in self.world.objects if o not in self.ids and o in m.objects)
        for obj in items:
            cls, props = self._class(obj)
            found = [n["id"] for n in nodes.values() if n["class_name"] == cls and n["id"] not in used]
            nid = found[0] if found else add(cls, "Props", props, f"{obj} as")
            self.ids[obj] = nid
            used.add(nid)
            detach(nid)
        for a in atoms:
            if a[0] == m.state["at"] and len(a) == 3 and a[1] in self.ids and a[2] in self.ids:
                item, rec = self.ids[a[1]], self.ids[a[2]]
                rel = "INSIDE" if "CAN_OPEN" in nodes[rec]["properties"] or "CONTAINERS" in nodes[rec]["properties"] else "ON"
                edges.update({(item, rel, rec), (item, "CLOSE", rec), (rec, "CLOSE", item)})
                room = inside_room(rec)
                if room is not None:
                    edges.add((item, "INSIDE", room))
        # the agent and what it holds
        detach(char)
        for e in [e for e in edges if e[0] == char and e[1] == "FACING"]:
            edges.discard(e)
        here = next((self.ids[a[1]] for a in atoms if a[0] == m.state["agent"] and len(a) == 2), None)
        if here is not None:
            edges.add((char, "INSIDE", here))
        for a in atoms:
            if a[0] == m.state["holding"] and len(a) == 3 and a[2] in self.ids:
                hand = m.hands.get(a[1], "HOLDS_RH")
                item = self.ids[a[2]]
                edges.update({(char, hand, item), (char, "CLOSE", item), (item, "CLOSE", char)})
                if here is not None:
                    edges.add((item, "INSIDE", here))
        return {"nodes": list(nodes.values()),
                "edges": [{"from_id": f, "relation_type": r, "to_id": t} for f, r, t in sorted(edges)]}

    def _class(self, obj: str) -> tuple[str, list[str] | None]:
        if obj not in self.mapping.objects:
            raise BadInput(f"object {obj!r} has no VirtualHome class in {self.mapping.path}")
        return self.mapping.objects[obj]

    # ---------------------------------------------------------------- running
    def node(self, obj: str):
        return self.state.get_node(self.ids[obj])

    def lines(self, step: PlanStep, binding: dict[str, str]) -> list[str]:
        """The VirtualHome script lines of a step, as they run now (conditional ones resolved)."""
        if step.action not in self.mapping.actions:
            raise StepError(f"{step}: action {step.action!r} has no VirtualHome script in {self.mapping.path}",
                            "unknown-action")
        State_, Property = self.env_mod.State, self.env_mod.Property
        out = []
        for verb, params, optional in self.mapping.actions[step.action]:
            objs = []
            for p in params:
                obj = binding.get("?" + p.strip("{}"))
                if obj is None or obj not in self.ids:
                    raise StepError(f"{step}: script parameter <{p}> names nothing the graph knows", "bad-arguments")
                objs.append(obj)
            node = self.node(objs[0]) if objs else None
            if optional and node is not None:
                needs = {"open": (Property.CAN_OPEN, State_.CLOSED), "close": (Property.CAN_OPEN, State_.OPEN),
                         "switchon": (Property.HAS_SWITCH, State_.OFF), "switchoff": (Property.HAS_SWITCH, State_.ON)}
                prop, st = needs.get(verb.lower(), (None, None))
                if prop is not None and (prop not in node.properties or st not in node.states):
                    continue
            if verb.lower() == "place":
                dest = self.node(objs[1])
                verb = "PutIn" if Property.CAN_OPEN in dest.properties else "PutBack"
            out.append(f"[{verb}] " + " ".join(f"<{self.node(o).class_name}> ({self.ids[o]})" for o in objs))
        return out

    def run(self, line: str) -> str | None:
        """Run one script line; VirtualHome's reason when it refuses."""
        try:
            script = self.scripts.Script([self.scripts.parse_script_line(line, 0)])
        except Exception as exc:
            return f"VirtualHome cannot read {line!r}: {exc}"
        self.executor.info = self.exe_mod.ExecutionInfo()
        ok, new_state = self.executor.execute_one_step(script, self.state)
        if not ok:
            reason = self.executor.info.get_error_string() or "precondition failed"
            return f"VirtualHome refused {line}: {reason.strip().splitlines()[0]}"
        self.state = new_state
        return None

    def holds(self, fact: str) -> bool | None:
        """Whether the graph agrees with a PDDL atom (None: the mapping has no condition for it)."""
        terms = fact[1:-1].split(" ")
        cond = self.mapping.conditions.get(terms[0])
        if cond is None:
            return None
        args = terms[1:]
        text = cond.format(*args)
        Rel, State_ = self.env_mod.Relation, self.env_mod.State
        words = text.split()
        try:
            char = next(iter(self.state.get_char_node(0)))
            if words[0] == "held":
                n = self.node(words[1])
                return any(self.state.has_edge(char, r, n) for r in (Rel.HOLDS_LH, Rel.HOLDS_RH))
            if words[:2] == ["agent", "in"]:
                return self.state.has_edge(char, Rel.INSIDE, self.node(words[2]))
            if len(words) == 3 and words[1] == "is":
                return State_[words[2].upper()] in self.node(words[0]).states
            if len(words) == 3:
                a, b = self.node(words[0]), self.node(words[2])
                rels = [Rel[r.upper()] for r in words[1].split("|")]
                return any(self.state.has_edge(a, r, b) for r in rels)
        except KeyError:
            return None
        raise BadInput(f"cannot read graph condition {cond!r} for {terms[0]}", str(self.mapping.path))


class VirtualHome:
    """Runs plans as VirtualHome programs on its evolving-graph simulator (extra: virtualhome)."""

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid", defer_build=True)
        mapping: str = Field("virtualhome.yaml", description="The mapping file, relative to the domain folder.")
        graph: str | None = Field(None, description="Override the mapping's graph: a scene name or a graph JSON.")

    def __init__(self, options: Options | None = None):
        self.options = options or self.Options()
        _vh()  # a missing extra is a clear error when the executor is built
        self._session: Session | None = None

    def versions(self) -> dict[str, Any]:
        """What it runs on (recorded in the results folder's run.json and summary)."""
        from importlib import metadata

        return {"engines": {"virtualhome-eval": metadata.version("virtualhome-eval")}}

    def session(self, env: Environment, world: World, facts: frozenset[str]) -> tuple[Session, bool]:
        if env.domain_folder is None:
            raise BadInput("the virtualhome executor needs a domain folder with a mapping file")
        mapping = _mapping(str(Path(env.domain_folder) / self.options.mapping))
        if self.options.graph:
            mapping.graph = self.options.graph
        s = self._session
        if s is not None and s.facts == facts and s.mapping is mapping:
            return s, False
        self._session = Session(mapping, world, facts, str(env.domain_folder))
        return self._session, True

    def execute(self, plan: list[PlanStep], state: State, env: Environment) -> ExecutionResult:
        world = World(env.domain_pddl, env.scene)
        facts = frozenset(state.facts)
        session, fresh = self.session(env, world, facts)
        notes = list(session.notes) if fresh else []
        trace: list[TraceStep] = []
        program: list[str] = []
        checked: dict[str, bool] = {}
        elapsed = 0.0

        def result(status: str, **kw: Any) -> ExecutionResult:
            session.facts = facts
            for fact in sorted(facts):
                if fact[1:-1].split(" ")[0] in session.mapping.final:
                    ok = session.holds(fact)
                    if ok is not None:
                        checked[fact] = ok
            wrong = sorted(f for f, ok in checked.items() if not ok)
            if wrong:
                notes.append(f"the graph disagrees with {len(wrong)} atom(s): {', '.join(wrong[:5])}")
            details = {"program": program, "checked": checked, "graph": session.size, **kw.pop("details", {})}
            return ExecutionResult(status=status, trace=trace, state=State.model_construct(facts=facts),
                                   elapsed=elapsed, notes=notes, details=details, **kw)

        for i, step in enumerate(plan):
            start = env.start + elapsed
            try:
                action, binding = world.check(step, facts)
                duration = sum(world.value(c, binding) for c in action.cost_terms)
                lines = session.lines(step, binding)
            except StepError as exc:
                trace.append(TraceStep(step=step, start=start, duration=0.0, ok=False, error=str(exc)))
                details = {} if exc.kind == "precondition" else {"fault": exc.kind}
                return result("failed", failed_step=i, error=str(exc), details=details)
            for line in lines:
                why = session.run(line)
                if why is not None:
                    error = f"{step}: {why}"
                    trace.append(TraceStep(step=step, start=start, duration=0.0, ok=False, error=error))
                    return result("failed", failed_step=i, error=error)
                program.append(line)
            before = facts
            facts = world.apply(facts, step, check=False)
            for fact in sorted(facts - before):
                ok = session.holds(fact)
                if ok is not None:
                    checked[fact] = ok
            elapsed += duration
            ts = TraceStep(step=step.model_copy(update={"cost": duration}), start=start, duration=duration)
            if step_done(env, trace, i, ts):
                return result("interrupted")
        return result("completed")


@hookimpl
def register_executors(register):
    register("virtualhome", VirtualHome)
