"""The scoring mode: rank the closed task set by the model's likelihood.

A small model cannot be asked to *write* the answer, but it can say how likely each
allowed answer is. The prompt is plain text (:meth:`Prompts.scoring`): the earlier days as
lists of task names, the worked examples as more such days, then today's tasks so far.
Each candidate (the tasks that can come next, see :func:`candidates`) is scored by the
log-probability of its name (with ``line_end``, and the line's end) as the continuation of that text, per
token on average (``normalise: mean``) or in total (``sum``). The best candidate is the
next anticipated task; its name is appended to today's list and the next step is scored
the same way, ``horizon`` times (greedy), or with ``beam`` partial answers kept at each
step. With ``day_end``, each step after the first also asks whether the day ends there (a
blank line after today's list likelier than the next line): then the answer stops short of
``horizon``, as answers do at the end of a real day. ``Anticipation.confidence`` holds, per
position, the softmax of that step's candidate scores (times ``sharpness``) at the chosen
task: the probability of that task given the earlier ones. A mean log-probability per token is flatter than a probability, so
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
from typing import Any, Callable, Generator

from aa_framework import AnticipationFailed, AnticipationRequest

from .parsing import allowed_next

#: backend(prefix, text, continuations) -> per continuation, its tokens' log-probabilities
Backend = Callable[[str, str, list[str]], list[list[float]]]
#: the search's question to the backend: (prefix, text, continuations)
Question = tuple[str, str, list[str]]
#: the anticipated tasks, their confidences, and the number of candidates scored
Result = tuple[list[str], list[float], int]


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
    ended: bool = False  # the model took the day to end here


def _query(request: AnticipationRequest, chosen: list[str], *, prefix: str, today: str, line: Callable[[str], str],
           order: bool, extra: bool, line_end: bool = False, **_) -> tuple[list[str], Question] | None:
    """The candidates after ``chosen`` and the backend's question for them (prefix, text,
    continuations); None when nothing can come next."""
    options = candidates(request, chosen, order, extra)
    if not options:
        return None
    text = today + "".join(line(t) for t in chosen)
    continuations = [line(t) for t in options]
    if not line_end:  # the names alone: their line end is one more token to evaluate for each
        continuations = [c.rstrip("\n") or c for c in continuations]
    return options, (prefix, text, continuations)


def _ranked(options: list[str], logprobs: list[list[float]], normalise: str = "mean", sharpness: float = 1.0,
            **_) -> list[tuple[str, float, float]]:
    if len(logprobs) != len(options):
        raise AnticipationFailed(f"the backend scored {len(logprobs)} of {len(options)} candidates")
    scores = [normalised(lp, normalise) for lp in logprobs]
    probs = softmax(scores, sharpness)
    return sorted(zip(options, scores, probs), key=lambda x: -x[1])


def step(request: AnticipationRequest, chosen: list[str], *, backend: Backend, **how) -> list[tuple[str, float, float]]:
    """The candidates after ``chosen``, each with its score and probability (the softmax of
    the scores times ``sharpness`` over the candidates), best first; empty when nothing can
    come next."""
    q = _query(request, chosen, **how)
    if q is None:
        return []
    options, question = q
    return _ranked(options, backend(*question), **how)


def _end_question(question: Question, chosen: list[str], day_end: tuple[str, str] | None) -> Question | None:
    """Whether the day ends after ``chosen`` (at least one anticipated task: an empty
    anticipation says nothing): today's text without its last line's end, continued by the
    day's end or by the line's end alone (:meth:`Prompts.day_end`); None when not asked."""
    prefix, text, _ = question
    if day_end is None or not chosen or not text.endswith(day_end[1]):
        return None
    return prefix, text[:-len(day_end[1])], list(day_end)


def searching(request: AnticipationRequest, *, beam: int = 1, day_end: tuple[str, str] | None = None,
              **how) -> Generator[Question, list[list[float]], Result]:
    """The search as a generator: it yields each question for the backend and is sent the
    answer (the continuations' token log-probabilities; a step that asks whether the day ends
    asks that first); it returns what :func:`search` returns. So several searches can be
    driven in lockstep and their questions scored together (:func:`search_many`)."""
    beams = [_Hypothesis()]
    scored = 0
    for _ in range(request.horizon):
        grown: list[_Hypothesis] = []
        for h in beams:
            q = None if h.ended else _query(request, h.tasks, **how)
            if q is None:
                grown.append(h)  # nothing can come next: this answer is complete
                continue
            options, question = q
            score = h.score
            asked = _end_question(question, h.tasks, day_end)
            if asked is not None:
                end, go_on = (sum(lp) for lp in (yield asked))
                p_end = 1.0 / (1.0 + math.exp(min(go_on - end, 700.0)))  # of the two, for beam's scores
                if end > go_on:  # the model's day ends after the tasks so far
                    grown.append(_Hypothesis(h.tasks, h.confidence, score + math.log(max(p_end, 1e-300)), ended=True))
                    continue
                score += math.log(max(1.0 - p_end, 1e-300))
            ranked = _ranked(options, (yield question), **how)
            scored += len(ranked)
            for task, _, p in ranked[:beam]:
                grown.append(_Hypothesis(h.tasks + [task], h.confidence + [p], score + math.log(max(p, 1e-300))))
        if grown == beams:
            break
        beams = sorted(grown, key=lambda h: -h.score)[:beam]
    best = beams[0]
    if not best.tasks and request.horizon > 0:
        raise AnticipationFailed("no task can come next (the candidate list is empty)")
    return best.tasks, best.confidence, scored


def search(request: AnticipationRequest, *, backend: Backend, beam: int = 1, **how) -> Result:
    """The anticipated tasks, their confidences, and the number of candidates scored.

    ``how`` is :func:`step`'s: ``prefix`` the text that stays the same during a day,
    ``today`` today's part so far, ``line(task_id)`` the text of one task in the list (its
    continuation), the ``backend``, ``order``, ``extra``, ``normalise``, ``sharpness`` and
    ``line_end``; and ``day_end`` (:meth:`Prompts.day_end`, or None), with which each step
    after the first asks whether the day ends after the tasks chosen so far."""
    [result] = search_many([(request, how)], lambda asked: [backend(*q) for _, q in asked], beam=beam)
    if isinstance(result, AnticipationFailed):
        raise result
    return result


def search_many(items: list[tuple[AnticipationRequest, dict]],
                backend: Callable[[list[tuple[int, Question]]], list], beam: int = 1) -> list[Result | AnticipationFailed]:
    """Several searches in lockstep: at each round every search still going asks one
    question, and ``backend`` answers them together (given (item's index, question) pairs,
    it returns per question a list of log-probabilities or an :class:`AnticipationFailed`).
    A search that fails gives its :class:`AnticipationFailed` in its place."""
    gens = [searching(request, beam=beam, **how) for request, how in items]
    results: list[Any] = [None] * len(gens)
    asking: dict[int, Question] = {}

    def advance(i: int, answer: Any = None) -> None:
        try:
            if isinstance(answer, AnticipationFailed):
                raise answer
            asking[i] = gens[i].send(answer)  # the first send (None) starts it
        except StopIteration as done:
            results[i] = done.value
        except AnticipationFailed as exc:
            results[i] = exc

    for i in range(len(gens)):
        advance(i)
    while asking:
        asked = [(i, asking.pop(i)) for i in list(asking)]
        for (i, _), answer in zip(asked, backend(asked)):
            advance(i, answer)
    return results
