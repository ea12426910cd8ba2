"""The results folder: ``results.jsonl`` (one finished trial a line, flushed as it finishes),
``errors.jsonl`` (trials that failed, retried on resume), ``summary.json``, ``summary.md``.

A run in a folder that already holds results resumes: trials whose key is recorded are
skipped, so nothing is repeated or duplicated. A line cut short by a killed process is
dropped on open.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable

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


class ResultStore:
    def __init__(self, folder: str | Path):
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.path = self.folder / "results.jsonl"
        self.errors_path = self.folder / "errors.jsonl"
        self._repair(self.path)
        self._repair(self.errors_path)

    @staticmethod
    def _repair(path: Path) -> None:
        """Drop a last line that a killed process left without its newline."""
        if not path.exists() or path.stat().st_size == 0:
            return
        with path.open("rb+") as fh:
            fh.seek(-1, os.SEEK_END)
            if fh.read(1) == b"\n":
                return
            data = path.read_bytes()
            cut = data.rfind(b"\n") + 1
            fh.truncate(cut)

    def records(self) -> list[dict]:
        if not self.path.exists():
            return []
        out = []
        for line in self.path.read_text().splitlines():
            line = line.strip()
            if not line:
                continue
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                continue
        return out

    def done(self) -> set[str]:
        return {r["key"] for r in self.records() if "key" in r}

    def _append(self, path: Path, record: dict) -> None:
        line = json.dumps(scrub(record), sort_keys=False, default=str)
        with path.open("a") as fh:
            fh.write(line + "\n")
            fh.flush()
            os.fsync(fh.fileno())

    def append(self, record: dict) -> None:
        self._append(self.path, record)

    def append_error(self, record: dict) -> None:
        self._append(self.errors_path, record)

    def write_summary(self, summary: dict, markdown: str) -> None:
        (self.folder / "summary.json").write_text(json.dumps(scrub(summary), indent=2, default=str) + "\n")
        (self.folder / "summary.md").write_text(markdown)


def latest(records: Iterable[dict]) -> list[dict]:
    """One record per key (the last one), in first-seen order."""
    by_key: dict[str, dict] = {}
    for r in records:
        by_key[r.get("key", str(len(by_key)))] = r
    return list(by_key.values())
