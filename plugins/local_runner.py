"""The ``local`` runner: trials in parallel on this machine's processes.

``experiment: {workers: 4}`` (or ``runner: {plugin: local, workers: 4}``) runs four
trials at once. Results come back as trials finish, not in submission order, so the
pipeline appends each to ``results.jsonl`` at once. Each worker process builds a
config's plugins once and reuses them for the trials it gets.

Workers start with ``forkserver`` (``spawn`` where that does not exist): forking a
process that runs threads (planner watchdogs, llama.cpp, HTTP clients) is not safe.
Ctrl-C (or SIGTERM, aa_framework.pipeline) in the parent cancels the trials not started yet and stops the running ones; a
rerun in the same folder redoes only those. A worker is stopped by SIGTERM, which unwinds the
trial it runs before the process ends: its planner's process group is killed and its
temporary folders are removed, as on Ctrl-C in a run without workers.
"""

from __future__ import annotations

import os
import signal
from typing import TYPE_CHECKING, Any, Callable, Iterable, Iterator, Literal

from pydantic import BaseModel, ConfigDict, Field

from aa_framework import hookimpl
from aa_framework.runners import lost_record

if TYPE_CHECKING:
    from concurrent.futures import Future


class _Stopped(BaseException):
    """SIGTERM in a worker that runs a trial (raised there, so that its ``finally`` clauses run)."""


_running = False  # whether this worker is inside a trial


def _stop(signum: int, frame: Any) -> None:
    if _running:
        raise _Stopped
    os._exit(128 + signum)  # idle: nothing to clean up


def _init_worker() -> None:
    # Ctrl-C goes to the whole process group: the parent alone decides what stops.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _stop)


def _call(fn: Callable[[Any], Any], item: Any) -> Any:
    """``fn(item)`` in a worker; stopped by SIGTERM, the trial unwinds (planners killed,
    temporary folders removed) and the worker ends. (The pool would report the exception
    and wait for the next trial.)"""
    global _running
    _running = True
    try:
        return fn(item)
    except _Stopped:
        os._exit(128 + signal.SIGTERM)
    finally:
        _running = False


def _default_method() -> str:
    import multiprocessing

    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


class LocalRunner:
    """Trials in parallel on local processes (`workers`)."""

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid", defer_build=True)
        workers: int = Field(1, ge=1, description="Trials run at once (processes).")
        start_method: Literal["forkserver", "spawn", "fork"] | None = Field(
            None, description="How worker processes start (default: forkserver, else spawn)."
        )

    def __init__(self, options: Options | None = None):
        self.options = options or self.Options()

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        """``fn(item)`` for every item, yielded as each finishes (any order)."""
        items = list(items)
        if not items:
            return
        if self.options.workers <= 1:
            for item in items:
                yield fn(item)
            return
        import multiprocessing  # here, not at load: `aa plan` loads every plugin
        from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

        ctx = multiprocessing.get_context(self.options.start_method or _default_method())
        pool = ProcessPoolExecutor(
            max_workers=min(self.options.workers, len(items)), mp_context=ctx, initializer=_init_worker
        )
        pending: set[Future] = set()
        try:
            futures = {pool.submit(_call, fn, item): item for item in items}
            pending = set(futures)
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in done:
                    try:
                        result = fut.result()
                    except Exception as exc:  # the worker process died (crash, out of memory)
                        result = lost_record(futures[fut], exc)
                    yield result
        finally:
            # normal end: nothing pending. Ctrl-C, a consumer that stops early or a
            # worker that died: stop what is running; the pool then fails what has not
            # started. (Not Future.cancel() here: Python 3.11's pool, finding its workers
            # gone, sets an exception on every pending future, a cancelled one raises
            # InvalidStateError in its manager thread, and the pool's queues are then never
            # closed, which can leave the interpreter waiting at exit.)
            if pending:
                procs = [p for p in list((getattr(pool, "_processes", None) or {}).values()) if p.is_alive()]
                for proc in procs:
                    proc.terminate()
                for proc in procs:  # SIGTERM, then SIGKILL for a worker that has not ended in 10 s
                    proc.join(10)
                    if proc.is_alive():
                        proc.kill()
                        proc.join(5)
            pool.shutdown(wait=True, cancel_futures=True)


@hookimpl
def register_runners(register):
    register("local", LocalRunner)
