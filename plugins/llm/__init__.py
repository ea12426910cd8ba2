"""The ``llm`` anticipator: ask a language model which tasks come next.

The whole story, one module per part:

1. **The model** is one litellm string (:mod:`.calls`): ``openai/gpt-4o``,
   ``anthropic/claude-...``, ``azure/DEPLOYMENT``, ``ollama/llama3``, ``hosted_vllm/...``,
   any OpenAI-compatible server (``openai/NAME`` + ``api_base``), or the embedded offline
   models ``local/gemma3`` (the default) and ``local/smollm2`` (:mod:`.local`, llama.cpp in
   this process).
2. **The prompt** (:mod:`.prompts`) holds the task library, the earlier days' routines,
   optionally worked examples (``examples: true``, the paper's "with context"; the days of
   ``example_seeds``) and the person's own words, then today's tasks so far; in the scoring
   prompt the example days come after the earlier days, nearest to today (``examples_at``),
   and ``day_activities`` names each whole day's activities in its header. What stays the same
   during a day comes first, so a server or llama.cpp reuses its evaluation.
3. **The candidates** are the closed task set: with ``constrain: order`` (the default for
   ``local/`` models) each activity's next task, started or not; otherwise every task not
   yet seen (:func:`.scoring.candidates`).
4. **Scoring** (``mode: score``, the default for ``local/`` models; :mod:`.scoring`): each
   candidate's name (``line_end``: and its newline) is scored by its log-likelihood as the
   continuation of a plain-text prompt, the best taken, ``horizon`` times (greedy, or ``beam``);
   after each task taken, the model says whether today's list ends there (``day_end``: a blank
   line likelier than the line's end alone), and the answer stops where it does. In process
   the day's evaluated prefix is kept and the candidates share it, and ``anticipate_many`` scores its
   requests' steps together, one llama.cpp batch a round; over HTTP the completions
   endpoint returns the prompt's own log-probabilities (``echo`` + ``logprobs``, as
   llama.cpp's server and vLLM serve it). ``Anticipation.confidence`` is, per position, the
   softmax over that step's candidates of their scores times ``sharpness`` (calibrated).
5. **Generation** (``mode: generate``, the default for providers; :mod:`.generation`): the
   model writes JSON; with ``constrain: order`` and a backend that takes a schema it picks
   step by step from an enum of the allowed ids, otherwise the whole list is validated and
   re-asked with the error (``retries``).
6. **The answer** is untrusted text (:mod:`.parsing`): capped in size, parsed as JSON in
   linear time (never evaluated), matched against the task set; unknown names are listed
   in ``Anticipation.hallucinated``, repeats counted. Output that cannot be used raises
   :class:`aa_framework.AnticipationFailed` and the pipeline asks its fallback.
7. **The cache** (:mod:`.cache`) keeps every usable answer or score on disk, keyed by what
   determines it (never the key); an entry of the wrong shape is fetched again. Scores are
   kept in the process's memory too (``memo``), for every anticipator of the process: the
   next anticipation's first steps are often the last one's later steps, and a sweep's
   trials often ask the same prompt again.
8. **Calls** (:mod:`.calls`) back off and retry after 429, 5xx and lost connections, and
   ``timeout`` is a deadline for each call. Keys come from the environment only and are
   scrubbed from every error and answer.
"""

from __future__ import annotations

from aa_framework import hookimpl

from .anticipator import LLM
from .parsing import allowed_next, match, names_in, parse_json
from .prompts import worked_examples
from .scoring import candidates

__all__ = ["LLM", "allowed_next", "candidates", "match", "names_in", "parse_json", "worked_examples"]


@hookimpl
def register_anticipators(register):
    register("llm", LLM)
