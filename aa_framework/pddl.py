"""Just enough PDDL to read problem files and write problems: s-expressions in, text out.

Planners get the PDDL text itself and parse it with their own engines; this module
lets the core read a problem's objects, initial state and goal (for bare
``domain.pddl`` + ``problem.pddl`` runs) and write the joint-goal problems the
pipeline asks for.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from .errors import BadInput
from .model import atom



def parse_sexpr(text: str, where: str = "<pddl>") -> list:
    """One s-expression (nested lists of lower-case strings), comments removed."""
    text = re.sub(r";[^\n]*", "", text)
    stack: list[list] = [[]]
    line = 1
    for match in re.finditer(r"\(|\)|[^\s()]+|\n", text):
        tok = match.group(0)
        if tok == "\n":
            line += 1
        elif tok == "(":
            stack.append([])
        elif tok == ")":
            if len(stack) == 1:
                raise BadInput(f"unbalanced ')' at line {line}", where)
            done = stack.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok.lower())
    if len(stack) != 1:
        raise BadInput("unbalanced '(': the file ends inside an expression", where)
    exprs = [e for e in stack[0] if isinstance(e, list)]
    if not exprs:
        raise BadInput("no PDDL expression found", where)
    return exprs[0]


def _section(expr: list, key: str) -> list | None:
    for item in expr:
        if isinstance(item, list) and item and item[0] == key:
            return item
    return None


def typed_list(items: list[str]) -> list[tuple[str, str]]:
    """``[a, b, -, t, c]`` -> ``[(a, t), (b, t), (c, object)]``."""
    out: list[tuple[str, str]] = []
    pending: list[str] = []
    i = 0
    while i < len(items):
        if items[i] == "-" and i + 1 < len(items):
            typ = items[i + 1]
            if isinstance(typ, list):  # (either a b)
                typ = "object"
            out += [(p, typ) for p in pending]
            pending = []
            i += 2
        else:
            pending.append(items[i])
            i += 1
    return out + [(p, "object") for p in pending]


def unparse(expr) -> str:
    if isinstance(expr, list):
        return "(" + " ".join(unparse(e) for e in expr) + ")"
    return expr


@dataclass
class DomainInfo:
    name: str
    types: dict[str, str] = field(default_factory=dict)  # type -> parent
    constants: dict[str, str] = field(default_factory=dict)
    predicates: dict[str, list[str]] = field(default_factory=dict)  # name -> argument types
    functions: dict[str, list[str]] = field(default_factory=dict)
    actions: list[str] = field(default_factory=list)

    def is_subtype(self, typ: str, ancestor: str) -> bool:
        seen = set()
        while typ not in seen:
            if typ == ancestor or ancestor == "object":
                return True
            seen.add(typ)
            typ = self.types.get(typ, "object")
        return False


def read_domain(text: str, where: str = "domain.pddl") -> DomainInfo:
    expr = parse_sexpr(text, where)
    if expr[:1] != ["define"]:
        raise BadInput("a PDDL domain starts with (define (domain NAME) ...)", where)
    head = _section(expr, "domain")
    info = DomainInfo(name=head[1] if head and len(head) > 1 else "unknown")
    if (types := _section(expr, ":types")) is not None:
        info.types = dict(typed_list(types[1:]))
    if (consts := _section(expr, ":constants")) is not None:
        info.constants = dict(typed_list(consts[1:]))
    if (preds := _section(expr, ":predicates")) is not None:
        for p in preds[1:]:
            if isinstance(p, list) and p:
                info.predicates[p[0]] = [t for _, t in typed_list(p[1:])]
    if (funcs := _section(expr, ":functions")) is not None:
        for f in funcs[1:]:
            if isinstance(f, list) and f:
                info.functions[f[0]] = [t for _, t in typed_list(f[1:])]
    info.actions = [item[1] for item in expr if isinstance(item, list) and item[:1] == [":action"]]
    return info


@dataclass
class ProblemInfo:
    name: str
    domain: str
    objects: dict[str, str]
    init: list[str]
    numeric: dict[str, float]
    goal: list[str] | None  # a conjunction of positive atoms, or None when it is more complex
    goal_text: str


def read_problem(text: str, where: str = "problem.pddl") -> ProblemInfo:
    expr = parse_sexpr(text, where)
    if expr[:1] != ["define"]:
        raise BadInput("a PDDL problem starts with (define (problem NAME) ...)", where)
    head = _section(expr, "problem")
    dom = _section(expr, ":domain")
    objects = dict(typed_list((_section(expr, ":objects") or [None])[1:]))
    init: list[str] = []
    numeric: dict[str, float] = {}
    for item in (_section(expr, ":init") or [None])[1:]:
        if isinstance(item, list) and item[:1] == ["="] and len(item) == 3:
            key = item[1] if isinstance(item[1], list) else [item[1]]
            numeric[atom(key)] = float(item[2])
        elif isinstance(item, list) and item:
            init.append(atom([str(x) for x in item]))
    goal_expr = _section(expr, ":goal")
    goal_body = goal_expr[1] if goal_expr and len(goal_expr) > 1 else ["and"]
    conj = goal_body[1:] if goal_body[:1] == ["and"] else [goal_body]
    goal: list[str] | None = []
    for g in conj:
        if isinstance(g, list) and g and all(isinstance(x, str) for x in g) and g[0] not in ("not", "or", "imply", "forall", "exists", "when"):
            goal.append(atom(g))
        else:
            goal = None
            break
    return ProblemInfo(
        name=head[1] if head and len(head) > 1 else "problem",
        domain=dom[1] if dom and len(dom) > 1 else "unknown",
        objects=objects,
        init=init,
        numeric=numeric,
        goal=goal,
        goal_text=unparse(goal_body),
    )


def write_problem(
    domain_name: str,
    objects: dict[str, str],
    facts: list[str] | frozenset[str],
    goal: list[str],
    numeric: dict[str, float] | None = None,
    name: str = "joint",
    goal_text: str | None = None,
    metric: bool = True,
) -> str:
    """A PDDL problem: the objects, the state as :init, the goal as a conjunction."""
    by_type: dict[str, list[str]] = {}
    for obj, typ in sorted(objects.items()):
        by_type.setdefault(typ, []).append(obj)
    objs = "\n    ".join(f"{' '.join(names)} - {typ}" for typ, names in sorted(by_type.items()))
    init = [*sorted(facts)]
    nums = dict(numeric or {})
    if metric:
        nums.setdefault("(total-cost)", 0.0)
    init += [f"(= {k} {v:g})" for k, v in sorted(nums.items())]
    init_text = "\n    ".join(init)
    goal_body = goal_text or ("(and " + " ".join(goal) + ")" if goal else "(and)")
    text = (
        f"(define (problem {name})\n  (:domain {domain_name})\n"
        f"  (:objects\n    {objs})\n  (:init\n    {init_text})\n  (:goal {goal_body})\n"
    )
    if metric:
        text += "  (:metric minimize (total-cost))\n"
    return text + ")\n"


def read_text(path: str | Path, what: str = "file") -> str:
    p = Path(path)
    if not p.is_file():
        raise BadInput(f"{what} not found: {p}")
    return p.read_text()
