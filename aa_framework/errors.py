"""The two kinds of failure the CLI tells apart.

:class:`BadInput` (exit status 2) is the user's to fix: a config, a file, a task name.
:class:`RunError` (exit status 1) is a run that could not finish. Both carry one line
of message; ``where`` adds the file and line when known. :func:`read_utf8` reads an input
file, or says in those terms why it cannot. :func:`terminate_as_interrupt` makes a third way
of ending, SIGTERM, the same as Ctrl-C.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from pathlib import Path
from typing import Iterator


class AAError(Exception):
    exit_code = 1

    def __init__(self, message: str, where: str | None = None):
        super().__init__(message)
        self.message = message
        self.where = where

    def __str__(self) -> str:
        return f"{self.where}: {self.message}" if self.where else self.message


class BadInput(AAError):
    """Bad config, CLI argument, domain or task name: exit status 2."""

    exit_code = 2


class PluginError(BadInput):
    """A plugin that is unknown, registered twice, fails to import or rejects its options."""


class RunError(AAError):
    """The run itself failed: exit status 1."""


def read_utf8(path: str | Path, what: str = "file") -> str:
    """The text of a file; :class:`BadInput` when it is missing, too large or not UTF-8."""
    p = Path(path)
    if not p.is_file():
        raise BadInput(f"{what} not found: {p}")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise BadInput(f"cannot read {what} {p}: {exc.strerror or type(exc).__name__}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise BadInput(f"{what} is not UTF-8 text (byte 0x{data[exc.start]:02x} at offset {exc.start})",
                       f"{p}:{line}") from None


@contextlib.contextmanager
def terminate_as_interrupt() -> Iterator[None]:
    """Within it, SIGTERM (``kill PID``, a scheduler stopping the job) raises KeyboardInterrupt,
    as Ctrl-C does, so that what runs unwinds: a planner's process group killed and its
    temporary folder removed, a sweep's trials not started dropped and its running ones
    stopped (the runner's finally), what finished kept. With the default action the process
    ended at once: `aa plan`'s search ran on to its limit, a sweep's workers ran their trials
    to the end (both seen here). The ``aa`` command holds it for every command; a run through
    :func:`aa_framework.pipeline.run` holds it too. Outside the main thread, nothing changes
    (only the main thread can set a handler)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
