"""The two kinds of failure the CLI tells apart.

:class:`BadInput` (exit status 2) is the user's to fix: a config, a file, a task name.
:class:`RunError` (exit status 1) is a run that could not finish. Both carry one line
of message; ``where`` adds the file and line when known.
"""

from __future__ import annotations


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
