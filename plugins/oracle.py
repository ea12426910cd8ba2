"""The ``oracle`` anticipator: the routine's true next tasks.

It reads ``request.future`` (which only the pipeline fills, from the routine it is
playing) and returns its first ``horizon`` tasks. It is the upper bound of anticipation
and what the paper's planning experiments (H3) assume: the anticipated tasks are right
(each with confidence 1).
"""

from __future__ import annotations

from aa_framework import Anticipation, AnticipationRequest, BadInput, hookimpl


class Oracle:
    """The true future, cut to the horizon."""

    def anticipate(self, request: AnticipationRequest) -> Anticipation:
        if request.future is None:
            raise BadInput("the oracle anticipator needs the routine's true future, and this request has none")
        tasks = list(request.future[: request.horizon])
        return Anticipation(tasks=tasks, confidence=[1.0] * len(tasks))


@hookimpl
def register_anticipators(register):
    register("oracle", Oracle)
