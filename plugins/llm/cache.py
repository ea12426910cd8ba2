"""The response cache: one JSON file per answer, named by the hash of what determines it
(model, server, messages or prompt, parameters, decoding mode; never the key).

An entry is written only once the answer was usable (it parsed into the asked shape), so
an empty, oversized or garbage answer, or a call that failed, is asked again next time.
On read, an entry is checked against the shape its reader expects (``check``); one that
does not fit (hand-edited, truncated, from another version) is treated as absent, so the
answer is fetched again and the entry replaced.

:class:`Memo` keeps the last values in memory as well: the scoring mode's steps (option
``memo``), which the next anticipation of a day often asks again, and which another trial of
a sweep asks again when it holds the same prompt (:data:`SHARED`, one memory for the
process: a sweep builds an anticipator per trial, and the key says all that determines
the value)."""

from __future__ import annotations

import hashlib
import json
import os
import threading
from collections import OrderedDict
from pathlib import Path
from typing import Any, Callable


class Cache:
    def __init__(self, folder: str | Path | None):
        self.folder = Path(folder) if folder else None

    @staticmethod
    def key(payload: dict) -> str:
        return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()

    def _path(self, key: str) -> Path:
        assert self.folder is not None
        return self.folder / key[:2] / f"{key}.json"

    def get(self, key: str, check: Callable[[Any], bool] = lambda v: isinstance(v, dict)) -> Any | None:
        """The entry under ``key`` when there is one and ``check`` accepts it, else None."""
        if self.folder is None:
            return None
        try:
            value = json.loads(self._path(key).read_text("utf-8"))
        except (OSError, ValueError, RecursionError):
            return None
        try:
            return value if check(value) else None
        except Exception:
            return None

    def put(self, key: str, value: Any) -> None:
        if self.folder is None:
            return
        path = self._path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.{threading.get_ident()}.tmp")
        tmp.write_text(json.dumps(value), "utf-8")
        os.replace(tmp, path)


class Memo:
    """The last ``size`` values in this process's memory, by key (0: none kept); the
    threads of ``anticipate_many`` share it."""

    def __init__(self, size: int):
        self.size = size
        self._values: OrderedDict[str, Any] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: str) -> Any | None:
        with self._lock:
            if key not in self._values:
                return None
            self._values.move_to_end(key)
            return self._values[key]

    def put(self, key: str, value: Any) -> None:
        if not self.size:
            return
        with self._lock:
            self._values[key] = value
            if len(self._values) > self.size:
                self._values.popitem(last=False)

    def clear(self) -> None:
        with self._lock:
            self._values.clear()


SHARED = Memo(4096)
"""The process's memory of scoring steps (``memo``): the last 4096, for every anticipator."""


def default_cache_dir() -> str:
    base = os.environ.get("AA_FRAMEWORK_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "aa-framework"
    )
    return os.path.join(base, "llm")
