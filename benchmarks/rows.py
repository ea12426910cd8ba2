"""Benchmark results kept across runs: each run's rows appended to a JSON list in benchmarks/results/."""

from __future__ import annotations

import json
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def append(out: str | Path, rows: list[dict]) -> None:
    """Add ``rows`` to the JSON list in ``out`` (made, with its folder, when missing)."""
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    old = json.loads(out.read_text()) if out.exists() else []
    out.write_text(json.dumps(old + rows, indent=1) + "\n")
