"""One translation for many calls: the ``fast-downward`` plugin's ``reuse`` option.

An episode plans again and again on one domain and one set of objects, from states that
follow one another, towards other goals; FD's translator (most of a single-task household
call) would ground the same task each time. With ``reuse`` (on by default), from the second
time a process translates for the same domain, the plugin translates with
``--keep-unimportant-variables`` (nothing pruned for the goal's sake) and keeps the SAS task
(:data:`KEPT`); a later problem that differs from it only in its initial atoms and its goal
gets that task with its own initial state and goal written in, pruned to what that goal
needs as FD's translator prunes it (:meth:`Translation.task_for`), and goes straight to the
search. A first translation is FD's own: a single ``aa plan`` plans as FD's driver does.

When that is sound. Given the domain, the objects, the numeric initial values and the
metric, the translator's task depends on the initial atoms through what is reachable from
them (which atoms and operators exist), the invariants that hold in them (the variables,
as mutex groups), and the atoms that no variable represents (static atoms, atoms constant
in every reachable state, atoms unreachable: the task takes them as they were). A new
initial state ``s`` is written in only when

- each variable has exactly one of its values true in ``s`` (none true: its "none of those"
  or negated value), so ``s`` is a state of the task and the invariants hold in it, and in
  every state reached from it (they are inductive);
- the atoms of ``s`` that no variable represents are exactly those of the state it was
  translated from, so what the task takes as fixed is as it was;

then every atom of ``s`` is one the translation reached, so whatever can be reached from
``s`` could be reached from the first state, and its operators are in the task. The goal
must be a conjunction of atoms, each a variable's value or a fixed atom that holds. Anything
else (derived variables, other objects or numeric values, a negative goal, a state the check
refuses) is translated afresh, and that translation is kept beside the others (up to
:data:`MAX_PER_KEY`). A kept task that the search finds unsolvable is translated again by
the plugin, so that the verdict is FD's. The plan is still validated against the problem
as given, like every plan.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from dataclasses import dataclass

from aa_framework.model import atom

KEEP_OPTION = "--keep-unimportant-variables"
TRIVIAL = "Atom dummy(val1)"  # FD's trivial task, for a goal found true or false while translating
MAX_KEYS = 8  # domains (with objects and numeric values) whose translations a process keeps
MAX_PER_KEY = 4  # translations kept for one of them (from states that do not follow from one another)


@dataclass
class Operator:
    name: str
    prevail: list[tuple[int, int]]
    effects: list[tuple[list[tuple[int, int]], int, int, int]]  # (conditions, variable, pre, post)
    cost: str


@dataclass
class Translation:
    """A SAS task parsed for writing in other initial states and goals."""

    head: str  # version and metric
    blocks: list[str]  # each variable's text, ``begin_variable`` to ``end_variable``
    variables: list[list[str | None]]  # each variable's values, as canonical atoms; None: none of them / negated
    where: dict[str, tuple[int, int]]  # atom -> (variable, value)
    hidden: frozenset[str]  # the translated state's atoms that no variable represents
    mutexes: list[list[tuple[int, int]]]
    operators: list[Operator]
    sources: list[list[int]]  # each variable's causal-graph predecessors (FD's variable_order.py)

    def task_for(self, facts: frozenset[str], goal: list[str]) -> str | None:
        """The SAS task for initial atoms ``facts`` and goal atoms ``goal``, or None when this
        translation does not serve them (see the module docstring). As FD's translator
        would, it keeps only the variables the goal needs (the goal's and, through the
        operators, their causal-graph predecessors) and the operators that change one."""
        values = [-1] * len(self.variables)
        hidden = set()
        for fact in facts:
            at = self.where.get(fact)
            if at is None:
                hidden.add(fact)
                continue
            var, val = at
            if values[var] != -1:
                return None  # two values of one variable: not a state of this task
            values[var] = val
        if hidden != self.hidden:
            return None
        for var, vals in enumerate(self.variables):
            if values[var] == -1:
                if None not in vals:
                    return None  # none of its atoms holds, and it has no value for that
                values[var] = vals.index(None)
        pairs: dict[int, int] = {}
        for g in goal:
            at = self.where.get(g)
            if at is None:
                if g in self.hidden:
                    continue  # fixed, and it holds
                return None
            if pairs.setdefault(at[0], at[1]) != at[1]:
                return None  # two values of one variable: FD's translator says so (an unsolvable task)
        if not pairs:
            return None  # FD writes a trivial task for an empty goal: let it
        return self._write(values, pairs)

    def _write(self, values: list[int], goal: dict[int, int]) -> str:
        needed = set(goal)
        stack = list(goal)
        while stack:
            for v in self.sources[stack.pop()]:
                if v not in needed:
                    needed.add(v)
                    stack.append(v)
        order = [v for v in range(len(self.blocks)) if v in needed]
        new = {v: i for i, v in enumerate(order)}
        out = [self.head, f"{len(order)}\n", *(self.blocks[v] for v in order)]
        groups = []
        for group in self.mutexes:
            facts = [(new[v], x) for v, x in group if v in new]
            if len({v for v, _ in facts}) > 1:
                groups.append(f"begin_mutex_group\n{len(facts)}\n" + "".join(f"{v} {x}\n" for v, x in facts)
                              + "end_mutex_group\n")
        out += [f"{len(groups)}\n", *groups]
        out.append("begin_state\n" + "".join(f"{values[v]}\n" for v in order) + "end_state\n")
        out.append(f"begin_goal\n{len(goal)}\n" + "".join(f"{new[v]} {x}\n" for v, x in sorted(goal.items()))
                   + "end_goal\n")
        ops = []
        for op in self.operators:
            effects = [(c, v, pre, post) for c, v, pre, post in op.effects if v in new]
            if not effects:
                continue  # it changes nothing the goal needs (FD drops it too)
            lines = [f"begin_operator\n{op.name}\n{len(op.prevail)}\n"]
            lines += [f"{new[v]} {x}\n" for v, x in op.prevail]
            lines.append(f"{len(effects)}\n")
            for cond, v, pre, post in effects:
                c = [(new[cv], cx) for cv, cx in cond]
                lines.append(" ".join([str(len(c)), *(f"{cv} {cx}" for cv, cx in c), str(new[v]), str(pre), str(post)])
                             + "\n")
            lines.append(f"{op.cost}\nend_operator\n")
            ops.append("".join(lines))
        out += [f"{len(ops)}\n", *ops, "0\n"]  # no axioms (a task with them is not kept)
        return "".join(out)


def _atom(name: str) -> str | None:
    """``"(at apple fridge)"`` for FD's ``"Atom at(apple, fridge)"``; None for a negated atom or
    ``<none of those>``."""
    if not name.startswith("Atom "):
        return None
    pred, _, args = name[5:].partition("(")
    return atom([pred, *(a.strip() for a in args.rstrip(")").split(","))])


def read(sas: str, facts: frozenset[str]) -> Translation | None:
    """The reusable form of SAS task ``sas`` (FD's output format 3), translated from initial
    atoms ``facts``; None when it is not reusable (derived variables or axioms, a trivial
    task, an atom in two variables)."""
    lines = sas.split("\n")
    pos = 0

    def take() -> str:
        nonlocal pos
        pos += 1
        return lines[pos - 1]

    try:
        if [take() for _ in range(3)] != ["begin_version", "3", "end_version"]:
            return None
        head_metric = [take() for _ in range(3)]
        head = "begin_version\n3\nend_version\n" + "\n".join(head_metric) + "\n"
        blocks: list[str] = []
        variables: list[list[str | None]] = []
        where: dict[str, tuple[int, int]] = {}
        for _ in range(int(take())):
            block = [take(), take(), take()]  # begin_variable, name, axiom layer
            if block[2] != "-1":
                return None  # a derived variable: its initial value is the axioms' to compute
            count = int(take())
            names = [take() for _ in range(count)]
            block += [str(count), *names, take()]
            vals = [_atom(n) for n in names]
            for i, a in enumerate(vals):
                if a is not None:
                    if a in where:
                        return None  # an atom in two variables (not FD's partial encoding)
                    where[a] = (len(variables), i)
            variables.append(vals)
            blocks.append("\n".join(block) + "\n")
        mutexes = []
        for _ in range(int(take())):
            take()
            mutexes.append([tuple(map(int, take().split())) for _ in range(int(take()))])
            take()
        take()  # begin_state
        for _ in variables:
            take()
        take()  # end_state
        take()  # begin_goal
        for _ in range(int(take())):
            take()
        take()  # end_goal
        operators = []
        sources: list[set[int]] = [set() for _ in variables]
        for _ in range(int(take())):
            take()  # begin_operator
            name = take()
            prevail = [tuple(map(int, take().split())) for _ in range(int(take()))]
            effects = []
            for _ in range(int(take())):
                nums = list(map(int, take().split()))
                n = nums[0]
                cond = [(nums[1 + 2 * i], nums[2 + 2 * i]) for i in range(n)]
                var, pre, post = nums[1 + 2 * n:]
                effects.append((cond, var, pre, post))
            cost = take()
            take()  # end_operator
            operators.append(Operator(name, prevail, effects, cost))
            pres = [v for v, _ in prevail] + [v for _, v, pre, _ in effects if pre != -1]
            for cond, target, _, _ in effects:
                for v in (*pres, *(cv for cv, _ in cond)):
                    if v != target:
                        sources[target].add(v)
        if int(take()) != 0:
            return None  # axioms
    except (ValueError, IndexError):
        return None  # not a task this reader knows: translate each time
    if not variables or TRIVIAL in sas:
        return None  # FD's trivial task (a goal found true or false while translating)
    hidden = frozenset(f for f in facts if f not in where)
    return Translation(head, blocks, variables, where, hidden, mutexes, operators, [sorted(s) for s in sources])


def key(domain: str, problem, options: list[str] | tuple[str, ...] = ()) -> tuple:
    """What a translation depends on besides the initial atoms and the goal: the domain,
    the objects, the numeric initial values, the metric (``problem``: a
    :class:`aa_framework.pddl.ProblemInfo`) and the translator's options."""
    return (domain, tuple(sorted(problem.objects.items())), tuple(sorted(problem.numeric.items())),
            repr(problem.metric), tuple(options))


class Translations:
    """The translations kept in this process, most recently used first."""

    def __init__(self):
        # key -> its translations, most recent first; None: a task this reader cannot write in (axioms...)
        self._kept: OrderedDict[tuple, list[Translation] | None] = OrderedDict()
        self._domains: OrderedDict[int, None] = OrderedDict()  # hashes of domains translated (a first call is not parsed)
        self._lock = threading.Lock()
        self.hits = self.misses = 0

    def task_for(self, domain: str, problem_text: str,
                 options: list[str] | tuple[str, ...] = ()) -> tuple[str | None, tuple | None, object]:
        """(SAS task, key, problem info) for this problem from a kept translation. The task is
        None when none serves it. The key is None when none could (a goal that is not a
        conjunction of atoms, a task this reader refused) and for the first problem of its
        domain text (then FD translates as it would, and nothing is kept: a single ``aa
        plan`` does not even parse it here); otherwise FD's translation is to be kept under
        it (:meth:`keep`)."""
        with self._lock:
            first = _remember(self._domains, hash(domain), None, MAX_KEYS * 8)
        if first:
            return None, None, None
        from aa_framework.pddl import read_problem

        info = read_problem(problem_text)
        if info.goal is None:
            return None, None, info
        k = key(domain, info, options)
        with self._lock:
            _remember(self._kept, k, [], MAX_KEYS)
            kept = self._kept[k]
            if kept is None:
                return None, None, info
            kept = list(kept)
        facts = frozenset(info.init)
        for i, t in enumerate(kept):
            task = t.task_for(facts, info.goal)
            if task is not None:
                with self._lock:
                    self.hits += 1
                    now = self._kept.get(k)
                    if i and now and t in now:  # the one that serves goes first
                        now.remove(t)
                        now.insert(0, t)
                return task, k, info
        with self._lock:
            self.misses += 1
        return None, k, info

    def keep(self, k: tuple, sas: str, info) -> bool:
        """Keep the SAS task translated for ``info`` (with :data:`KEEP_OPTION`) under key
        ``k``; False when it cannot be reused (then, unless it was FD's trivial task for a goal
        found true or false, the key is not tried again)."""
        t = read(sas, frozenset(info.init))
        with self._lock:
            _remember(self._kept, k, [], MAX_KEYS)
            if t is None:
                if TRIVIAL not in sas:
                    self._kept[k] = None
                return False
            kept = self._kept[k]
            if kept is not None:
                kept.insert(0, t)
                del kept[MAX_PER_KEY:]
        return True

    def clear(self) -> None:
        with self._lock:
            self._kept.clear()
            self._domains.clear()


def _remember(table: OrderedDict, k, default, limit: int) -> bool:
    """Put ``k`` first in ``table`` (with ``default`` when new), dropping the oldest beyond
    ``limit`` entries; True when it was new."""
    new = k not in table
    if new:
        table[k] = default
    table.move_to_end(k, last=False)
    while len(table) > limit:
        table.popitem()
    return new


KEPT = Translations()
