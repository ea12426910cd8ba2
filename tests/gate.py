"""Runs that stop where a test says, not when a timer says.

``Gate(answered=n)`` is a script for :class:`llm_server.ScriptedServer`: it answers the
first ``n`` chat requests at once and holds every later one until :meth:`Gate.release`.
An ``aa run`` whose anticipator asks that server can therefore finish exactly ``n``
anticipations and no more, however busy the machine is: a test waits for what it
expects (``wait_for``), then kills or interrupts the run at that point.

:func:`llm_episodes` is a sweep of episodes of one task each, one anticipation (one
request) per trial, planned and executed with the real Fast Downward and simulator.
"""

from __future__ import annotations

import json
import threading
import time
from typing import Any, Callable

KEY_ENV = "AA_TEST_LLM_KEY"


class Gate:
    def __init__(self, answered: int, tasks: tuple[str, ...] = ("clean_vegetable",)):
        self.answered = answered
        self.content = json.dumps({"tasks": list(tasks)})
        self.seen = 0
        self._lock = threading.Lock()
        self._open = threading.Event()

    def __call__(self, body: dict) -> dict:
        with self._lock:
            self.seen += 1
            n = self.seen
        if n > self.answered:
            self._open.wait(900)  # held in the server's handler thread
        return {"content": self.content}

    def release(self) -> None:
        self._open.set()


def wait_for(condition: Callable[[], bool], what: str, alive: Callable[[], bool] = lambda: True,
              timeout: float = 300) -> None:
    """Poll ``condition`` until it holds; fail if ``alive()`` turns false or time runs out
    (the timeout only guards against a hang: nothing here races a timer)."""
    deadline = time.monotonic() + timeout
    while not condition():
        if not alive():
            raise AssertionError(f"the run ended before {what}")
        if time.monotonic() > deadline:
            raise AssertionError(f"no {what} after {timeout} s")
        time.sleep(0.05)


def llm_episodes(url: str, repetitions: int = 3) -> dict[str, Any]:
    """Two cells x ``repetitions``: episodes of one task whose one anticipation asks ``url``."""
    return {
        "domain": "household",
        "routine": {"tasks": ["get_vegetable"]},
        "history": {"days": 1, "seed": 1},
        "anticipator": {
            "plugin": "llm", "horizon": 1, "fallback": None, "model": "openai/scripted", "api_base": url,
            "api_key_env": KEY_ENV, "cache": False, "timeout": 600, "retries": 0, "transient_retries": 0,
        },
        "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 20},
        "executor": {"plugin": "simulator"},
        "output": "out",
        "experiment": {"kind": "episodes", "repetitions": repetitions, "sweep": {"anticipator.horizon": [1, 2]}},
    }
