"""How good an anticipation is: the paper's measures (Table I and the Markov comparison).

:func:`anticipation_scores` compares the anticipated task ids with the true remaining
tasks, activity by activity. Every experiment kind and every report uses it, so the
measures mean the same everywhere:

``miss_ratio``
    true tasks that were not anticipated / true tasks (0 when there is no true task).
``poc``
    1 when, within every activity, the anticipated tasks keep the true relative order
    (the paper's partial ordering count, a fraction once averaged over experiments), else 0.
``krcc``
    per activity, Kendall's tau (``scipy.stats.kendalltau``) between the anticipated and the
    true order of the tasks present in both; 1 when one or none is (so an empty answer has
    ``poc`` and ``krcc`` 1: read them beside ``miss_ratio``); averaged over the activities
    that have a true task.
``incorrect``
    how many distinct anticipated tasks are not true tasks (names outside the library, tasks
    of other activities, tasks already done today). Experiments score the answer as the
    anticipator gave it (``Anticipation.answered`` when it has one), not the cleaned one.
``repeats``
    how many distinct tasks were anticipated twice or more.
``success``
    1 when nothing is missed, incorrect, repeated or out of order, else 0.

Order is judged on each task's first anticipated position, so a repeat is counted once
under ``repeats`` and does not also break the order.
"""

from __future__ import annotations

from collections import Counter
from typing import Iterable, Mapping, Sequence

from scipy.stats import kendalltau

KEYS = ("miss_ratio", "poc", "krcc", "incorrect", "repeats", "success")


def _groups(truth: Sequence[str], activities: Mapping[str, Sequence[str]]) -> list[list[str]]:
    """The true tasks grouped by activity, each group in its true order.

    Order within an activity comes from ``activities``; true tasks that belong to no
    activity (extra tasks) form one more group, in the order of ``truth``.
    """
    true_set = set(truth)
    groups: list[list[str]] = []
    placed: set[str] = set()
    for ordered in activities.values():
        group = [t for t in ordered if t in true_set and t not in placed]
        placed.update(group)
        if group:
            groups.append(group)
    rest = [t for t in dict.fromkeys(truth) if t not in placed]
    if rest:
        groups.append(rest)
    return groups


def _first_positions(predicted: Iterable[str]) -> dict[str, int]:
    pos: dict[str, int] = {}
    for i, t in enumerate(predicted):
        pos.setdefault(t, i)
    return pos


def anticipation_scores(
    predicted: Sequence[str], truth: Sequence[str], activities: Mapping[str, Sequence[str]]
) -> dict[str, float]:
    """The measures of one anticipation (see the module docstring).

    ``predicted``: anticipated task ids, in order; ``truth``: the true remaining task ids;
    ``activities``: activity name -> its task ids in their fixed order.
    """
    predicted = list(predicted)
    true_set = set(truth)
    first = _first_positions(predicted)
    counts = Counter(predicted)

    missed = [t for t in true_set if t not in first]
    miss_ratio = len(missed) / len(true_set) if true_set else 0.0
    incorrect = sum(1 for t in first if t not in true_set)
    repeats = sum(1 for n in counts.values() if n >= 2)

    in_order = True
    taus: list[float] = []
    for group in _groups(list(truth), activities):
        both = [t for t in group if t in first]  # true order
        if len(both) <= 1:
            taus.append(1.0)
            continue
        anticipated_rank = [first[t] for t in both]
        if anticipated_rank != sorted(anticipated_rank):
            in_order = False
        tau = kendalltau(list(range(len(both))), anticipated_rank).statistic
        taus.append(float(tau))
    krcc = sum(taus) / len(taus) if taus else 1.0
    poc = 1.0 if in_order else 0.0
    success = 1.0 if (not missed and incorrect == 0 and repeats == 0 and in_order) else 0.0
    return {
        "miss_ratio": miss_ratio,
        "poc": poc,
        "krcc": krcc,
        "incorrect": float(incorrect),
        "repeats": float(repeats),
        "success": success,
    }


def mean_scores(scores: Iterable[Mapping[str, float]]) -> dict[str, float | None]:
    """The average of each measure over experiments (None for a measure never scored)."""
    rows = list(scores)
    out: dict[str, float | None] = {}
    for k in KEYS:
        vals = [r[k] for r in rows if r.get(k) is not None]
        out[k] = sum(vals) / len(vals) if vals else None
    return out
