"""The scoring prompt's task lines in another form: benchmarks/anticipation.py with each task
of a day's list (and each candidate) written another way.

    .venv/bin/python benchmarks/line_format.py --line activity --routines --days 1-10 --model local/gemma3 --no-markov
    .venv/bin/python benchmarks/line_format.py --line after --routines --days 1-10 --model local/gemma3 --no-markov

``--line``: ``name`` (the shipped form, ``Cut the grass``), ``activity`` (``Gardening: Cut the
grass``), ``after`` (``Cut the grass (gardening)``). The rest of the arguments go to
benchmarks/anticipation.py. The form replaces :meth:`LLMPrompts.line` for this process only;
the figures are in docs/anticipators.md ("The task's activity in the line").
"""

from __future__ import annotations

import argparse
import runpy
import sys
from pathlib import Path

FORMS = {
    "name": lambda t: t.name,
    "activity": lambda t: f"{t.activity}: {t.name}" if t.activity else t.name,
    "after": lambda t: f"{t.name} ({t.activity.lower()})" if t.activity else t.name,
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], add_help=False)
    ap.add_argument("--line", choices=sorted(FORMS), default="name")
    args, rest = ap.parse_known_args()
    from aa_plugins.llm.prompts import LLMPrompts

    form = FORMS[args.line]
    LLMPrompts.line = staticmethod(lambda library, task_id: form(library[task_id]) + "\n")
    here = Path(__file__).resolve().parent
    sys.path.insert(0, str(here))
    sys.argv = [str(here / "anticipation.py"), *rest]
    runpy.run_path(str(here / "anticipation.py"), run_name="__main__")


if __name__ == "__main__":
    main()
