"""The ``markov`` anticipator: the paper's first-order Markov baseline.

It samples ``routines`` days (the paper: 100) from the domain's routine generator
(:func:`aa_framework.routines.generate_routine`) for the request's task library, counts
transitions, P(j | i) = Count(i, j) / Count(i), and anticipates by sampling the chain from
the last observed task (from the days' first tasks when nothing was observed yet),
seeded with ``request.seed``. The paper samples "repeatedly", so by default
(``day_end: continue``) the chain goes on past a day's end: transitions to a day's end are
left out, and a task that only ever ended a day is followed by a new day's first task.
``day_end: stop`` counts the day's end as a state, so an answer may be shorter than
``horizon``.

Like the paper's, it cannot recover from a wrong step: it may repeat tasks and drift away
from the routine (its table 4: miss 0.413, 6.28 incorrect, 1.49 repeats per prompt). It
keeps those repeats, unless ``drop_repeats: true``, which resamples (up to a bound) and
counts what it dropped in ``Anticipation.repeats``. ``Anticipation.confidence`` holds the
probability of each sampled transition. The matrix is counted once per task library and
options, and cached in the process.
"""

from __future__ import annotations

import hashlib
import random
import threading
from collections import Counter
from typing import TYPE_CHECKING, Literal

from pydantic import BaseModel, ConfigDict, Field

from aa_framework import Anticipation, AnticipationRequest, TaskLibrary, hookimpl

if TYPE_CHECKING:
    import numpy as np  # imported where used: the plugin registry imports this module on every `aa` call

END = "<end>"


class Chain:
    """Transition counts between task ids (and ``END``), and their probabilities."""

    def __init__(self, routines: list[list[str]], ids: list[str]):
        self.ids = list(ids)
        self.index = {t: i for i, t in enumerate(self.ids)}
        import numpy as np

        n = len(self.ids)
        self.counts = np.zeros((n, n + 1), dtype=np.int64)  # last column: the day ended here
        self.starts = np.zeros(n, dtype=np.int64)
        for day in routines:
            if not day:
                continue
            self.starts[self.index[day[0]]] += 1
            for a, b in zip(day, day[1:]):
                self.counts[self.index[a], self.index[b]] += 1
            self.counts[self.index[day[-1]], n] += 1

    def count(self, a: str, b: str) -> int:
        return int(self.counts[self.index[a], len(self.ids) if b == END else self.index[b]])

    def pairs(self) -> Counter:
        """Count(i, j) for every observed transition (``END`` included)."""
        import numpy as np

        out: Counter = Counter()
        for i, j in zip(*np.nonzero(self.counts)):
            out[(self.ids[i], END if j == len(self.ids) else self.ids[j])] = int(self.counts[i, j])
        return out

    def probabilities(self) -> np.ndarray:
        """P(j | i): rows sum to 1 for every task seen at least once, 0 otherwise."""
        import numpy as np

        totals = self.counts.sum(axis=1, keepdims=True)
        return np.divide(self.counts, totals, out=np.zeros(self.counts.shape), where=totals > 0)

    def next(self, task: str | None, rng: random.Random, day_end: str = "stop") -> str:
        """The next task sampled after ``task``. ``day_end="stop"`` may return ``END`` (days
        that ended with ``task``); ``"continue"`` leaves day ends out and, after a task that
        only ever ended a day, starts a new day (a task sampled from the days' first tasks)."""
        return self.step(task, rng, day_end)[0]

    def step(self, task: str | None, rng: random.Random, day_end: str = "stop") -> tuple[str, float]:
        """:meth:`next`, with the probability of the transition it sampled."""
        row = self.counts[self.index[task]].tolist() if task in self.index else [0] * (len(self.ids) + 1)
        if day_end == "continue":
            row = row[:-1] + [0]
        if task is None or not any(row):
            weights = self.starts if (task is None or day_end == "continue") else None
            if weights is None or not weights.any():
                return END, 1.0
            w = weights.tolist()
            choice = rng.choices(range(len(self.ids)), weights=w)[0]
            return self.ids[choice], w[choice] / sum(w)
        choice = rng.choices(range(len(row)), weights=row)[0]
        return ([*self.ids, END])[choice], row[choice] / sum(row)


_chains: dict[str, Chain] = {}
_lock = threading.Lock()


class Markov:
    """Sample the first-order chain counted over generated routines."""

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid", defer_build=True)

        routines: int = Field(100, ge=1, description="Days sampled to count transitions (the paper: 100).")
        activities: int | None = Field(3, ge=1, description="Activities per sampled day (None: all).")
        seed: int = Field(0, description="Seed of the sampled days (not of the anticipation).")
        drop_repeats: bool = Field(False, description="Resample repeated tasks instead of returning them.")
        day_end: Literal["stop", "continue"] = Field(
            "continue",
            description="continue: keep sampling past a day's end, as the paper's chain did; stop: a day's end ends the answer.",
        )

    def __init__(self, options: Options | None = None):
        self.options = options or self.Options()

    def chain(self, library: TaskLibrary) -> Chain:
        o = self.options
        key = hashlib.sha256(
            (library.model_dump_json() + f"|{o.routines}|{o.activities}|{o.seed}").encode()
        ).hexdigest()
        with _lock:
            if key not in _chains:
                from aa_framework.routines import generate_routine

                days = [generate_routine(library, activities=o.activities, seed=o.seed + i) for i in range(o.routines)]
                _chains[key] = Chain(days, library.ids())
            return _chains[key]

    def anticipate(self, request: AnticipationRequest) -> Anticipation:
        chain = self.chain(request.tasks)
        rng = random.Random(f"markov|{request.seed}|{','.join(request.observed)}")
        current = request.observed[-1] if request.observed else None
        seen = set(request.observed)
        out: list[str] = []
        confidence: list[float] = []
        dropped = 0
        tries = 0
        while len(out) < request.horizon and tries < 20 * (request.horizon + 1):
            tries += 1
            nxt, p = chain.step(current, rng, self.options.day_end)
            if nxt == END:
                break
            if self.options.drop_repeats and nxt in seen:
                dropped += 1
                continue
            out.append(nxt)
            confidence.append(p)
            seen.add(nxt)
            current = nxt
        return Anticipation(tasks=out, confidence=confidence, repeats=dropped, usage={"routines": self.options.routines})


@hookimpl
def register_anticipators(register):
    register("markov", Markov)
