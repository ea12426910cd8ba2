"""Progress on a terminal (rich), silence elsewhere (logs, CI)."""

from __future__ import annotations

import sys
from typing import Any

import click


class Progress:
    """Trials done with an ETA; within a trial, task i of n, the current action and the time so far."""

    def __init__(self, enabled: bool):
        self.enabled = enabled
        self._bar = None
        self._task = None
        self._step = None

    def __enter__(self) -> "Progress":
        if self.enabled:
            from rich.progress import BarColumn, MofNCompleteColumn, Progress as Bar, TextColumn, TimeRemainingColumn

            self._bar = Bar(
                TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                TimeRemainingColumn(), TextColumn("{task.fields[status]}"),
                console=__import__("rich.console", fromlist=["Console"]).Console(stderr=True),
                transient=True,
            )
            self._bar.__enter__()
            self._task = self._bar.add_task("trials", total=None, status="")
        return self

    def __exit__(self, *exc: Any) -> None:
        if self._bar is not None:
            self._bar.__exit__(*exc)

    def trial(self, record: dict, done: int, total: int) -> None:
        if self._bar is not None:
            self._bar.update(self._task, completed=done, total=total,
                             status="failed: " + record["error"][:60] if "error" in record else "")

    def step(self, info: dict) -> None:
        """Called by the episode: ``{"task": i, "tasks": n, "action": str, "time": s, "mode": m}``."""
        if self._bar is not None:
            text = f"{info.get('mode', '')} task {info.get('task', '?')}/{info.get('tasks', '?')} " \
                   f"{info.get('action', '')} t={info.get('time', 0):.0f}s"
            self._bar.update(self._task, status=text[:80])

    def interactive_step(self, cfg: Any):
        """A step callback that, after each executed step, asks whether to interrupt.

        Reads from standard input (a terminal or a pipe); an empty line goes on, any other
        line is the interruption prompt; at the end of input it stops asking."""
        state = {"open": True}

        def ask(info: dict) -> str | None:
            self.step(info)
            if not state["open"] or info.get("event") != "step":
                return None
            click.echo(
                f"[{info.get('mode', '')} task {info.get('task', '?')}/{info.get('tasks', '?')}, "
                f"t={info.get('time', 0):.0f}s] {info.get('action', '')}", err=True,
            )
            line = sys.stdin.readline()
            if not line:
                state["open"] = False
                return None
            return line.strip() or None

        return ask
