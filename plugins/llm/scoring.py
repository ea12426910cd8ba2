"""The scoring mode: rank the closed task set by the model's likelihood.

A small model cannot be asked to *write* the answer, but it can say how likely each
allowed answer is. The prompt is plain text (:meth:`Prompts.scoring`): the earlier days as
lists of task names, the worked examples as more such days, then today's tasks so far.
Each candidate (the tasks that can come next, see :func:`candidates`) is scored by the
log-probability of its name (with ``line_end``, and the line's end) as the continuation of that text, per
token on average (``normalise: mean``) or in total (``sum``). The best candidate is the
next anticipated task; its name is appended to today's list and the next step is scored
the same way, ``horizon`` times (greedy), or with ``beam`` partial answers kept at each
step. ``Anticipation.confidence`` holds, per position, the softmax of that step's
candidate scores (times ``sharpness``) at the chosen task: the probability of that task
given the earlier ones. A mean log-probability per token is flatter than a probability, so
the softmax of the raw scores is underconfident; ``sharpness`` (a temperature's inverse,
fitted on the log-loss of the true next task over seeded days) makes it calibrated.

A backend gives the token log-probabilities: the in-process model
(:class:`aa_plugins.llm.local.Scorer`, which keeps the day's evaluated prefix) or an
OpenAI-compatible server's completions endpoint with ``echo`` and ``logprobs``
(:func:`aa_plugins.llm.calls.completion_logprobs`). Scores are cached per step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable

from aa_framework import AnticipationFailed, AnticipationRequest

from .parsing import allowed_next

#: backend(prefix, text, continuations) -> per continuation, its tokens' log-probabilities
Backend = Callable[[str, str, list[str]], list[list[float]]]


def candidates(request: AnticipationRequest, chosen: list[str], order: bool, extra: bool) -> list[str]:
    """What may come next: with ``order``, each activity's next task (started or not);
    otherwise every task of the library not yet observed or chosen (the tasks outside any
    activity only when the request has a context)."""
    done = list(request.observed) + chosen
    if order:
        return allowed_next(request.tasks, done, extra)
    seen = set(done)
    return [t.id for t in request.tasks if t.id not in seen and (t.activity is not None or extra)]


def softmax(scores: list[float], sharpness: float = 1.0) -> list[float]:
    top = max(scores)
    exps = [math.exp(sharpness * (s - top)) for s in scores]
    total = sum(exps)
    return [e / total for e in exps]


def normalised(logprobs: list[float], how: str) -> float:
    if not logprobs:
        return float("-inf")
    return sum(logprobs) / len(logprobs) if how == "mean" else sum(logprobs)


@dataclass
class _Hypothesis:
    tasks: list[str] = field(default_factory=list)
    confidence: list[float] = field(default_factory=list)
    score: float = 0.0


def step(request: AnticipationRequest, chosen: list[str], *, prefix: str, today: str, line: Callable[[str], str],
         backend: Backend, order: bool, extra: bool, normalise: str = "mean",
         sharpness: float = 1.0, line_end: bool = False) -> list[tuple[str, float, float]]:
    """The candidates after ``chosen``, each with its score and probability (the softmax of
    the scores times ``sharpness`` over the candidates), best first; empty when nothing can
    come next."""
    options = candidates(request, chosen, order, extra)
    if not options:
        return []
    text = today + "".join(line(t) for t in chosen)
    continuations = [line(t) for t in options]
    if not line_end:  # the names alone: their line end is one more token to evaluate for each
        continuations = [c.rstrip("\n") or c for c in continuations]
    logprobs = backend(prefix, text, continuations)
    if len(logprobs) != len(options):
        raise AnticipationFailed(f"the backend scored {len(logprobs)} of {len(options)} candidates")
    scores = [normalised(lp, normalise) for lp in logprobs]
    probs = softmax(scores, sharpness)
    return sorted(zip(options, scores, probs), key=lambda x: -x[1])


def search(request: AnticipationRequest, *, beam: int = 1, **how) -> tuple[list[str], list[float], int]:
    """The anticipated tasks, their confidences, and the number of candidates scored.

    ``how`` is :func:`step`'s: ``prefix`` the text that stays the same during a day,
    ``today`` today's part so far, ``line(task_id)`` the text of one task in the list (its
    continuation), the ``backend``, ``order``, ``extra``, ``normalise``, ``sharpness`` and
    ``line_end``."""
    beams = [_Hypothesis()]
    scored = 0
    for _ in range(request.horizon):
        grown: list[_Hypothesis] = []
        for h in beams:
            ranked = step(request, h.tasks, **how)
            if not ranked:
                grown.append(h)  # nothing can come next: this answer is complete
                continue
            scored += len(ranked)
            for task, _, p in ranked[:beam]:
                grown.append(_Hypothesis(h.tasks + [task], h.confidence + [p], h.score + math.log(max(p, 1e-300))))
        if grown == beams:
            break
        beams = sorted(grown, key=lambda h: -h.score)[:beam]
    best = beams[0]
    if not best.tasks and request.horizon > 0:
        raise AnticipationFailed("no task can come next (the candidate list is empty)")
    return best.tasks, best.confidence, scored
