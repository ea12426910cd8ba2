"""What executors and anticipators get besides their main argument."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

from .model import Scene, TraceStep


class AnticipationFailed(Exception):
    """Raised by an anticipator that could not answer (malformed output after its retries,
    an unreachable server). The pipeline then asks the configured fallback anticipator
    and records why in ``Anticipation.fallback``."""


@dataclass
class Environment:
    """What an executor needs to run a plan: the PDDL domain, the scene, where the domain's
    data files are, and the pipeline's hooks for progress and interruptions.

    ``stop(i, step)`` is called after each executed step (``i`` counts the steps of this
    call); when it returns True the executor stops there with status ``interrupted``.
    ``start`` is the domain time (seconds) at which this execution begins.
    """

    domain_pddl: str
    scene: Scene
    domain_folder: Path | None = None
    seed: int = 0
    start: float = 0.0
    stop: Callable[[int, TraceStep], bool] | None = None
    on_step: Callable[[int, TraceStep], None] | None = None
    options: dict = field(default_factory=dict)
