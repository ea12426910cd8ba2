"""The project's PDDL reader: s-expressions in, text out, and the checks Fast Downward makes.

It is the one reader on the planning path: :func:`check_pair` reads a domain and problem
once and checks them as FD reads them (what FD rejects is a :class:`BadInput` with the file
and line; initial facts that do not fit their predicate's types are left out, see
:class:`CheckedPair`), :mod:`aa_framework.simulation` replays plans on what it read, and
:func:`write_problem` writes the joint-goal problems the pipeline asks for. Engines get the
PDDL text itself.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from .errors import BadInput, read_utf8
from .model import atom



def parse_sexpr(text: str, where: str = "<pddl>") -> list:
    """One s-expression (nested lists of lower-case strings), comments removed. Unbalanced
    parentheses are a :class:`BadInput` naming the line."""
    text = re.sub(r";[^\n]*", "", text)
    stack: list[list] = [[]]
    opened: list[int] = []  # the line of each open '('
    line = 1
    for match in _TOKEN.finditer(text):
        tok = match.group(0)
        if tok == "\n":
            line += 1
        elif tok == "(":
            stack.append([])
            opened.append(line)
        elif tok == ")":
            if len(stack) == 1:
                raise BadInput(f"unbalanced ')' at line {line}", f"{where}:{line}")
            done = stack.pop()
            opened.pop()
            stack[-1].append(done)
        else:
            stack[-1].append(tok.lower())
    if len(stack) != 1:
        at = opened[-1]
        raise BadInput(f"unbalanced '(': the expression opened at line {at} is never closed", f"{where}:{at}")
    exprs = [e for e in stack[0] if isinstance(e, list)]
    if not exprs:
        raise BadInput("no PDDL expression found", where)
    return exprs[0]


_TOKEN = re.compile(r"\(|\)|[^\s()]+|\n")


def line_of(text: str, terms: list[str] | tuple[str, ...]) -> int | None:
    """The first line of ``text`` where the atom ``(terms...)`` is written (any spacing, any case)."""
    pattern = r"\(\s*" + r"\s+".join(re.escape(t) for t in terms) + r"\s*\)"
    m = re.search(pattern, re.sub(r";[^\n]*", "", text), re.IGNORECASE)
    return text.count("\n", 0, m.start()) + 1 if m else None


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
    goal_expr: list = field(default_factory=list)  # the goal formula as an s-expression
    metric: list | None = None  # e.g. ["minimize", ["total-cost"]]
    expr: list = field(default_factory=list, repr=False)  # the whole problem, as read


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
        elif isinstance(item, list) and item[:1] == ["not"]:
            continue  # a negative initial literal: false anyway in the closed world (FD accepts it too)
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
        goal_expr=goal_body,
        metric=(_section(expr, ":metric") or [None])[1:] or None,
        expr=expr,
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
    """A PDDL file's text; :class:`BadInput` when it is missing, unreadable or not UTF-8."""
    return read_utf8(path, what)


def same_domain(domain: DomainInfo, problem: ProblemInfo, where: str = "problem.pddl") -> None:
    """:class:`BadInput` when the problem is for another domain than the one given (Fast
    Downward's translator would fail on it with a log that does not say so)."""
    if problem.domain != domain.name and "unknown" not in (problem.domain, domain.name):  # unknown: not given
        raise BadInput(f"this problem is for domain {problem.domain!r}, but the domain file defines {domain.name!r}",
                       where)


# ----------------------------------------------------------------------------- checking a pair

_LOGIC = {"and", "or", "not", "imply", "when"}
_QUANT = {"forall", "exists"}
_NUMERIC = {"=", "<", ">", "<=", ">=", "increase", "decrease", "assign", "scale-up", "scale-down"}


@dataclass
class CheckedPair:
    """A domain and problem read once and checked the way Fast Downward reads them.

    ``left_out`` are initial facts whose arguments do not fit their predicate's types
    (``(facing floor computer)`` where ``facing`` wants a character first): Fast Downward
    reads them and no action can ever use them, unified-planning refuses the file. They
    are left out of ``problem.init``; each comes with the reason."""

    domain: DomainInfo
    problem: ProblemInfo
    left_out: list[tuple[str, str]] = field(default_factory=list)

    def warning(self, where: str | None = None) -> str | None:
        """One line naming the left-out facts and why, or None."""
        if not self.left_out:
            return None
        shown = "; ".join(f"{a}: {why}" for a, why in self.left_out[:8])
        more = f"; and {len(self.left_out) - 8} more" if len(self.left_out) > 8 else ""
        n = len(self.left_out)
        return (f"{where + ': ' if where else ''}{n} initial fact{'s' if n > 1 else ''} left out: "
                f"{'their arguments do not' if n > 1 else 'its arguments do not'} fit the predicate's types, "
                f"so no action can use {'them' if n > 1 else 'it'} (Fast Downward ignores such facts): {shown}{more}")

    def problem_text(self) -> str:
        """The problem without the left-out facts (for readers that type-check, e.g. unified-planning)."""
        if not self.left_out:
            return unparse(self.problem.expr) + "\n"
        drop = {a for a, _ in self.left_out}
        expr = [item if not (isinstance(item, list) and item[:1] == [":init"])
                else [":init", *(x for x in item[1:] if not (isinstance(x, list) and _plain(x) and atom(x) in drop))]
                for item in self.problem.expr]
        return unparse(expr) + "\n"


def _a(word: str) -> str:
    return f"{'an' if word[:1] in 'aeiou' else 'a'} {word}"


def _plain(expr: list) -> bool:
    return all(isinstance(x, str) for x in expr)


def _fail(message: str, text: str, where: str, terms=None) -> BadInput:
    line = line_of(text, terms) if terms else None
    return BadInput(message, f"{where}:{line}" if line else where)


def _check_formula(expr, info: DomainInfo, known: set[str], text: str, where: str, context: str) -> None:
    """Every atom of an action's or goal's formula names a declared predicate with its arity,
    and every constant in it is declared (variables: those in scope)."""
    if not isinstance(expr, list) or not expr:
        return
    head = expr[0]
    if not isinstance(head, str):
        return
    if head in _LOGIC:
        for e in expr[1:]:
            _check_formula(e, info, known, text, where, context)
        return
    if head in _QUANT and len(expr) > 2:
        names = {v for v, _ in typed_list(expr[1])} if isinstance(expr[1], list) else set()
        for e in expr[2:]:
            _check_formula(e, info, known | names, text, where, context)
        return
    if head in _NUMERIC:
        return  # comparisons and numeric effects: not predicates
    if not _plain(expr):
        raise _fail(f"{context}: {unparse(expr)} is not an atom", text, where, None)
    if head not in info.predicates:
        raise _fail(f"{context}: undefined predicate {head!r} in {unparse(expr)}", text, where, expr)
    want = len(info.predicates[head])
    if len(expr) - 1 != want:
        raise _fail(f"{context}: predicate {head!r} takes {want} arguments, {unparse(expr)} has {len(expr) - 1}",
                    text, where, expr)
    for t in expr[1:]:
        if t not in known and not t.startswith("?"):
            raise _fail(f"{context}: undefined object {t!r} in {unparse(expr)}", text, where, expr)


def check_pair(domain_text: str, problem_text: str, domain_where: str = "domain.pddl",
               problem_where: str = "problem.pddl") -> CheckedPair:
    """Read and check a PDDL pair as Fast Downward would: what FD rejects (an undefined
    predicate, object or constant, a wrong number of arguments, unbalanced parentheses) is a
    :class:`BadInput` with the file and line; initial facts that do not fit their
    predicate's types are left out (see :class:`CheckedPair`)."""
    info = read_domain(domain_text, domain_where)
    dom = parse_sexpr(domain_text, domain_where)
    for item in dom:
        if isinstance(item, list) and item[:1] == [":action"] and len(item) > 1:
            params = {v for v, _ in typed_list(keyed(item, ":parameters") or [])}
            known = params | set(info.constants)
            for key in (":precondition", ":effect"):
                _check_formula(keyed(item, key), info, known, domain_text, domain_where, f"action {item[1]}")
    prob = read_problem(problem_text, problem_where)
    same_domain(info, prob, problem_where)
    objects = {**info.constants, **prob.objects}
    left_out: list[tuple[str, str]] = []
    kept: list[str] = []
    for fact in prob.init:
        terms = fact[1:-1].split(" ")
        name, args = terms[0], terms[1:]
        types = info.predicates.get(name)
        if types is None:
            raise _fail(f"initial fact {fact}: undefined predicate {name!r}", problem_text, problem_where, terms)
        if len(args) != len(types):
            raise _fail(f"initial fact {fact}: predicate {name!r} takes {len(types)} arguments, not {len(args)}",
                        problem_text, problem_where, terms)
        why = None
        for arg, want in zip(args, types):
            have = objects.get(arg)
            if have is None:
                raise _fail(f"initial fact {fact}: undefined object {arg!r}", problem_text, problem_where, terms)
            if why is None and not info.is_subtype(have, want):
                why = f"{arg} is {_a(have)}, {name} wants {_a(want)} there"
        if why is None:
            kept.append(fact)
        else:
            left_out.append((fact, why))
    _check_formula(prob.goal_expr, info, set(objects), problem_text, problem_where, "goal")
    if left_out:
        in_goal = set(re.findall(r"\([^()]*\)", unparse(prob.goal_expr)))
        kept += [a for a, _ in left_out if a in in_goal]  # FD plans such a goal atom as written
        left_out = [(a, why) for a, why in left_out if a not in in_goal]
        prob.init = kept
    return CheckedPair(info, prob, left_out)


def keyed(expr: list, key: str):
    """The item after ``key`` in an action's list (``:parameters``, ``:precondition``...)."""
    for i, item in enumerate(expr):
        if item == key and i + 1 < len(expr):
            return expr[i + 1]
    return None
