"""The ``ray`` runner: trials on a Ray cluster (or a Ray started on this machine).

``runner: {plugin: ray, address: auto}`` joins the running cluster (``ray start --head``
on one machine, ``ray start --address=HEAD:6379`` on the others); without ``address`` a
private Ray is started here with ``num_cpus`` (default: ``workers``) CPUs. ``workers``
bounds the trials in flight at once. Every node needs aa-framework and the plugins the
config names installed, and the config's files at the same paths (or a
``runtime_env``). Results come back as trials finish; Ctrl-C (or SIGTERM) cancels the rest:
the running trials are interrupted so that they unwind (their planners killed, their temporary
folders removed), and those still running ``STOP_GRACE`` seconds later are killed.

Ray is the optional extra ``ray``: ``pip install 'aa-framework[ray]'``.
"""

from __future__ import annotations

import signal
import threading
from typing import Any, Callable, Iterable, Iterator

from pydantic import BaseModel, ConfigDict, Field

from aa_framework import BadInput, hookimpl
from aa_framework.runners import lost_record


STOP_GRACE = 10.0  # seconds the interrupted trials get to unwind before they are killed


def _apply(fn: Callable[[Any], Any], item: Any) -> Any:
    return fn(item)


class RayRunner:
    """Trials on a Ray cluster (extra: ray)."""

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid", defer_build=True)
        address: str | None = Field(
            None, description="'auto', 'HOST:6379' or 'ray://HOST:10001'; None starts a private Ray here."
        )
        workers: int = Field(1, ge=1, description="Trials in flight at once.")
        num_cpus: int | None = Field(None, ge=1, description="CPUs of a private Ray (default: workers).")
        cpus_per_trial: float = Field(1.0, gt=0, description="CPUs Ray reserves for each trial.")
        runtime_env: dict[str, Any] | None = Field(None, description="Ray's runtime_env for the workers.")

    def __init__(self, options: Options | None = None):
        self.options = options or self.Options()

    def _connect(self):
        try:
            import ray
        except ImportError:
            raise BadInput("the ray runner needs Ray: pip install 'aa-framework[ray]'") from None
        if not ray.is_initialized():
            o = self.options
            kwargs: dict[str, Any] = dict(
                include_dashboard=False, log_to_driver=False, ignore_reinit_error=True
            )
            if o.runtime_env:
                kwargs["runtime_env"] = o.runtime_env
            if o.address:
                kwargs["address"] = o.address
            else:
                kwargs["num_cpus"] = o.num_cpus or o.workers
            # Ray's core worker puts a handler of its own on SIGTERM that aborts the process
            # (seen: `aa run` stopped with SIGTERM ended by SIGABRT, trials left running);
            # the one the caller had (aa's: SIGTERM as Ctrl-C) is put back
            main = threading.current_thread() is threading.main_thread()
            saved = signal.getsignal(signal.SIGTERM) if main else None
            try:
                ray.init(**kwargs)
            except ConnectionError as exc:
                raise BadInput(f"cannot reach the Ray cluster at {o.address!r}: {exc}") from None
            finally:
                if saved is not None:
                    signal.signal(signal.SIGTERM, saved)
        return ray

    def map(self, fn: Callable[[Any], Any], items: Iterable[Any]) -> Iterator[Any]:
        """``fn(item)`` for every item on Ray workers, yielded as each finishes."""
        items = list(items)
        if not items:
            return
        ray = self._connect()
        remote = ray.remote(num_cpus=self.options.cpus_per_trial, max_retries=0)(_apply)
        queue = list(reversed(items))
        running: dict[Any, Any] = {}
        try:
            while queue or running:
                while queue and len(running) < self.options.workers:
                    item = queue.pop()
                    running[remote.remote(fn, item)] = item
                ready, _ = ray.wait(list(running), num_returns=1)
                for ref in ready:
                    item = running.pop(ref)
                    try:
                        result = ray.get(ref)
                    except Exception as exc:  # the worker or node died under the trial
                        result = lost_record(item, exc)
                    yield result
        finally:
            if running:  # stopped: interrupt the running trials, then kill what has not unwound
                for ref in running:
                    ray.cancel(ref)
                _, late = ray.wait(list(running), num_returns=len(running), timeout=STOP_GRACE)
                for ref in late:
                    ray.cancel(ref, force=True)


@hookimpl
def register_runners(register):
    register("ray", RayRunner)
