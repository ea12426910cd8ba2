"""What runner plugins share: the contract of ``map`` and the record of a lost trial.

A runner (hook ``register_runners``) is a class with ``map(fn, items)`` that yields
``fn(item)`` for every item as each finishes, in any order. Items are trials as plain
dicts (``Trial.as_dict()``) and ``fn`` is :func:`aa_framework.pipeline.run_trial`, which
never raises for a failing trial; a worker that dies under it (a crash, a killed node)
is reported with :func:`lost_record` so the sweep goes on and a rerun retries the trial.
"""

from __future__ import annotations

from typing import Any

_KEEP = ("key", "kind", "cell", "repetition", "seed")


def lost_record(item: Any, exc: BaseException) -> dict[str, Any]:
    """The error record of a trial whose worker died; re-raises when ``item`` is no trial."""
    if isinstance(item, dict) and "key" in item:
        return {
            **{k: item[k] for k in _KEEP if k in item},
            "error": f"worker lost: {type(exc).__name__}: {exc}",
            "error_kind": "WorkerLost",
        }
    raise exc
