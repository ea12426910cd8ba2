"""The results folder: ``results.jsonl`` (one finished trial a line, flushed as it finishes),
``errors.jsonl`` (trials that failed, retried on resume), ``summary.json``, ``summary.md``.

A run in a folder that already holds results resumes: trials whose key is recorded are
skipped, so nothing is repeated or duplicated. A line cut short by a killed process is
dropped before the next append.

One run writes to a folder at a time: :meth:`ResultStore.lock` takes an exclusive
``fcntl.flock`` on ``DIR/.aa-run.lock``, which the kernel releases when the process ends,
however it ends; a second run meanwhile is a :class:`FolderInUse` (exit status 2).

Reading is checked line by line: a line that is not UTF-8, not JSON, not a JSON object or
not a trial's record (no string ``key``) is reported and skipped; under the lock it is
moved out of ``results.jsonl`` into ``results.rejected`` (the line as it was), so the
trial it was is run again. Something other than a file where ``results.jsonl`` or
``errors.jsonl`` belongs (a folder, say) is renamed aside (``results.jsonl.set-aside``).
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import subprocess
import time
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable, Iterator

from .errors import BadInput

_SECRET_WORDS = ("api_key", "apikey", "authorization", "secret", "password", "token")
_SECRET_VAR = re.compile(r"KEY|TOKEN|SECRET|PASSWORD|PASSWD|CREDENTIAL", re.I)
MIN_SECRET = 8  # shorter values are not treated as secrets (they would mangle ordinary text)


def secret_values(also: str | None = None) -> list[str]:
    """The values of the environment variables whose names say they hold a secret
    (``OPENAI_API_KEY``, ``*TOKEN*``, ...), plus the variable ``also`` names; longest first.
    A server's error text may repeat whichever key it was sent, so all of them are scrubbed."""
    found = {v for k, v in os.environ.items() if _SECRET_VAR.search(k) and len(v) >= MIN_SECRET}
    if also and len(os.environ.get(also, "")) >= MIN_SECRET:
        found.add(os.environ[also])
    return sorted(found, key=len, reverse=True)


def scrub_text(text: str, also: str | None = None) -> str:
    """``text`` with every secret of the environment (see :func:`secret_values`) as ``***``."""
    if not text:
        return text
    for secret in secret_values(also):
        if secret in text:
            text = text.replace(secret, "***")
    return text


def scrub(data: Any, _secrets: list[str] | None = None) -> Any:
    """A copy of ``data`` without values under key-like names, and with the environment's
    secret values replaced in every string (API keys never reach results)."""
    secrets = secret_values() if _secrets is None else _secrets
    if isinstance(data, dict):
        out = {}
        for k, v in data.items():
            lk = str(k).lower()
            if any(w in lk for w in _SECRET_WORDS) and not lk.endswith(("_env", "_tokens", "tokens")) and isinstance(v, str):
                out[k] = "***"
            else:
                out[k] = scrub(v, secrets)
        return out
    if isinstance(data, (list, tuple)):
        return [scrub(v, secrets) for v in data]
    if isinstance(data, str) and secrets:
        for secret in secrets:
            if secret in data:
                data = data.replace(secret, "***")
    return data


@lru_cache(maxsize=1)
def git_commit() -> str | None:
    """The commit of the aa-framework checkout, when it runs from one."""
    here = Path(__file__).resolve().parent.parent
    try:
        out = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


class FolderInUse(BadInput):
    """Another process holds the results folder's lock."""


LOCK_NAME = ".aa-run.lock"
REJECTED_NAME = "results.rejected"


def _shape_problem(obj: Any) -> str | None:
    """Why a parsed line is not a trial's record (None when it is one)."""
    if not isinstance(obj, dict):
        return f"not a JSON object (a {type(obj).__name__})"
    if not isinstance(obj.get("key"), str):
        return "a JSON object without a string 'key'"
    for name, typ in (("kind", str), ("cell", dict), ("repetition", int)):
        if name in obj and not isinstance(obj[name], typ):
            return f"'{name}' is not a {typ.__name__}"
    return None


class ResultStore:
    """A results folder. ``warnings`` collects what reading it found wrong, one line each."""

    def __init__(self, folder: str | Path, create: bool = True):
        self.folder = Path(folder)
        self.path = self.folder / "results.jsonl"
        self.errors_path = self.folder / "errors.jsonl"
        self.warnings: list[str] = []
        self._repaired: set[Path] = set()
        if create:
            if self.folder.exists() and not self.folder.is_dir():
                raise BadInput(f"cannot create the results folder {self.folder}: a file is in its place")
            try:
                self.folder.mkdir(parents=True, exist_ok=True)
            except OSError as exc:
                raise BadInput(f"cannot create the results folder {self.folder}: {_why(exc)}") from None

    # ------------------------------------------------------------------ one writer
    @contextlib.contextmanager
    def lock(self) -> Iterator["ResultStore"]:
        """Hold the folder's exclusive lock while the block runs, then tidy the folder
        (see the module docstring). :class:`FolderInUse` when another process holds it."""
        path = self.folder / LOCK_NAME
        try:
            fh = open(path, "a+")
        except OSError as exc:
            raise BadInput(f"cannot write to the results folder {self.folder}: {_why(exc)}") from None
        try:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                fh.seek(0)
                holder = fh.read().strip() or "another process"
                raise FolderInUse(
                    f"{self.folder} is in use by another aa run ({holder}); wait for it to end or use another "
                    "folder (-o DIR)"
                ) from None
            fh.seek(0)
            fh.truncate()
            fh.write(f"pid {os.getpid()}, since {time.strftime('%Y-%m-%d %H:%M:%S')}\n")
            fh.flush()
            for p in (self.path, self.errors_path):
                self._set_aside_if_not_file(p)
            self._reject_bad_lines()
            yield self
        finally:
            fh.close()  # closing the descriptor releases the lock

    def _set_aside_if_not_file(self, path: Path) -> None:
        if (path.exists() or path.is_symlink()) and not path.is_file():
            n, target = 1, path.with_name(path.name + ".set-aside")
            while target.exists() or target.is_symlink():
                n += 1
                target = path.with_name(f"{path.name}.set-aside-{n}")
            path.rename(target)
            self._warn(f"{path} is not a file; renamed to {target.name}, a new {path.name} begins")

    def _warn(self, message: str) -> None:
        if message not in self.warnings:
            self.warnings.append(message)

    def _reject_bad_lines(self) -> None:
        """Move the lines :meth:`records` skips into ``results.rejected`` (under the lock)."""
        lines, bad = self._read(self.path)
        if not bad:
            return
        for number, _, why in bad:
            self._warn(f"{self.path}:{number}: {why}; moved to {REJECTED_NAME}")
        with open(self.folder / REJECTED_NAME, "ab") as fh:
            for _, raw, _ in bad:
                fh.write(raw + b"\n")
            fh.flush()
            os.fsync(fh.fileno())
        keep = b"".join(raw + b"\n" for raw, _ in lines)
        self._replace(self.path, keep)

    # ------------------------------------------------------------------ reading
    def _read(self, path: Path) -> tuple[list[tuple[bytes, dict]], list[tuple[int, bytes, str]]]:
        """``(good lines as (raw, record), bad lines as (number, raw, why))``. A last line
        without its newline is a write in progress or cut by a kill: neither."""
        if not (path.exists() or path.is_symlink()):
            return [], []
        if not path.is_file():
            self._warn(f"{path} is not a file; no results read from it")
            return [], []
        data = path.read_bytes()
        good: list[tuple[bytes, dict]] = []
        bad: list[tuple[int, bytes, str]] = []
        lines = data.split(b"\n")
        for number, raw in enumerate(lines[:-1], 1):  # lines[-1]: after the last newline
            if not raw.strip():
                continue
            try:
                obj = json.loads(raw.decode("utf-8"))
                why = _shape_problem(obj)
            except UnicodeDecodeError:
                why = "not UTF-8 text"
            except (json.JSONDecodeError, RecursionError):
                why = "not JSON"
            if why is None:
                good.append((raw, obj))
            else:
                bad.append((number, raw, why))
        return good, bad

    def records(self) -> list[dict]:
        """Every well-formed record of ``results.jsonl``, in order."""
        good, bad = self._read(self.path)
        for number, _, why in bad:
            self._warn(f"{self.path}:{number}: {why}; skipped")
        return [obj for _, obj in good]

    def done(self) -> set[str]:
        return {r["key"] for r in self.records()}

    # ------------------------------------------------------------------ writing
    def _repair(self, path: Path) -> None:
        """Drop a last line that a killed process left without its newline."""
        if path in self._repaired:
            return
        self._repaired.add(path)
        if not path.is_file() or path.stat().st_size == 0:
            return
        with path.open("rb+") as fh:
            fh.seek(-1, os.SEEK_END)
            if fh.read(1) == b"\n":
                return
            data = path.read_bytes()
            fh.truncate(data.rfind(b"\n") + 1)

    def _append(self, path: Path, record: dict) -> None:
        self._repair(path)
        line = json.dumps(scrub(record), sort_keys=False, default=str)
        with path.open("a") as fh:
            fh.write(line + "\n")
            fh.flush()
            os.fsync(fh.fileno())

    def append(self, record: dict) -> None:
        self._append(self.path, record)

    def append_error(self, record: dict) -> None:
        self._append(self.errors_path, record)

    def _replace(self, path: Path, data: bytes) -> None:
        """Write ``path`` whole, atomically (a reader sees the old file or the new one)."""
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")  # the umask's mode, unlike mkstemp
        try:
            with open(tmp, "wb") as fh:
                fh.write(data)
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise

    def output(self, name: str) -> Path:
        """``DIR/name`` made ready to be written: something other than a file there (a
        folder) is renamed aside with a warning."""
        path = self.folder / name
        self._set_aside_if_not_file(path)
        return path

    def write_summary(self, summary: dict, markdown: str) -> None:
        text = json.dumps(scrub(summary), indent=2, default=str) + "\n"
        self._replace(self.output("summary.json"), text.encode())
        self._replace(self.output("summary.md"), markdown.encode())


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def latest(records: Iterable[dict]) -> list[dict]:
    """One record per key (the last one), in first-seen order."""
    by_key: dict[str, dict] = {}
    for r in records:
        by_key[r.get("key", str(len(by_key)))] = r
    return list(by_key.values())
