"""Shared fixtures: running the real `aa` command, fresh virtual environments, and the
processes of a process group that are still alive."""

from __future__ import annotations

import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")


def run_aa(*args: str, cwd: Path | None = None, env: dict | None = None, python: str | None = None,
           timeout: float = 600, input: str | None = None) -> subprocess.CompletedProcess:
    """`python -m aa_framework ARGS` in a subprocess, as a user would run `aa`."""
    full_env = {**os.environ, "CI": "1", **(env or {})}
    return subprocess.run(
        [python or sys.executable, "-m", "aa_framework", *args],
        cwd=cwd or ROOT, env=full_env, capture_output=True, text=True, timeout=timeout, input=input,
    )


# a household day that runs in seconds: three tasks, the oracle, lama-first, the simulator
SMALL_DAY = """\
domain: household
routine: [get_vegetable, clean_vegetable, collect_dirty_dishes]
history: {days: 0}
anticipator: {plugin: oracle, horizon: 2, fallback: null}
planner: {plugin: fast-downward, config: lama-first, time_limit: 20}
executor: {plugin: simulator}
compare: [myopic]
output: out
"""


@pytest.fixture
def aa():
    return run_aa


def group_alive(pgid: int) -> list[int]:
    """Processes still in the process group ``pgid`` (zombies not counted), read from /proc
    here, not with the code under test."""
    alive = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[2]) == pgid and fields[0] != "Z":
                alive.append(int(entry))
    return alive


def make_venv(folder: Path) -> Path:
    """A fresh virtual environment that sees this one's packages (so nothing is downloaded)
    but has its own site-packages, where tests install their own distributions."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(folder)], check=True)
    python = folder / "bin" / "python"
    child_site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True, text=True, check=True,
    ).stdout.strip()
    parent_site = sysconfig.get_paths()["purelib"]
    # addsitedir (unlike a bare path line) also runs the parent's .pth files: editable installs
    Path(child_site, "_aa_parent.pth").write_text(f"import site; site.addsitedir({parent_site!r})\n")
    return python


def pip_install(python: Path, package: Path) -> None:
    out = subprocess.run(
        [str(python), "-m", "pip", "install", "--no-deps", "--no-build-isolation", "--no-index", "-q", str(package)],
        capture_output=True, text=True,
    )
    assert out.returncode == 0, out.stderr


@pytest.fixture(autouse=True)
def _forget_scored_steps():
    """Each test starts with the llm anticipator's process-wide memory of scored steps
    empty (``memo``), as a fresh `aa run` does: what a test counts is its own model calls."""
    cache = sys.modules.get("aa_plugins.llm.cache")  # not loaded: nothing remembered
    if cache is not None:
        cache.SHARED.clear()
    yield
