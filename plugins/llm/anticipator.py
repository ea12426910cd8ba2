"""The :class:`LLM` anticipator: its options, and how a request becomes an answer.

``mode: score`` (the default for ``local/`` models) ranks the candidates by the model's
likelihood (:mod:`.scoring`); ``mode: generate`` (the default for the rest) has the model
write JSON (:mod:`.generation`). Both cache what they get (:mod:`.cache`) and make their
calls through :mod:`.calls` (or :mod:`.local` in process).
"""

from __future__ import annotations

import os
import threading
import time
from typing import Any, Callable, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from aa_framework import Anticipation, AnticipationFailed, AnticipationRequest, BadInput

from . import generation, scoring
from .cache import SHARED, Cache, Memo, default_cache_dir
from .calls import MAX_TEXT, Call, Caller, litellm_module
from .parsing import Matched
from .prompts import EXAMPLE_SEEDS, TEMPLATES, LLMPrompts

LOCAL_PREFIX = "local/"
SCORE_VERSION = "score/1"  # part of the scoring cache key: change it when scoring changes
MAX_RAW = 4000  # characters of the model's text kept in Anticipation.raw
_setup_lock = threading.Lock()


class LLM:
    """Anticipate with a language model. See the package docstring and docs/anticipators.md."""

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid", defer_build=True)

        model: str = Field("local/gemma3", description="A litellm model string.")
        api_base: str | None = Field(None, description="Server URL, e.g. http://localhost:8000/v1.")
        api_version: str | None = Field(None, description="Azure's API version.")
        api_key_env: str | None = Field(
            None, description="Environment variable holding the key (default: the provider's own)."
        )
        mode: Literal["auto", "score", "generate"] = Field(
            "auto", description="score: rank the candidates by likelihood; generate: the model writes JSON; "
            "auto: score for local/ models, generate for the rest.",
        )
        normalise: Literal["mean", "sum"] = Field(
            "mean", description="Scoring: a candidate's log-probability per token (mean) or in total (sum)."
        )
        beam: int = Field(1, ge=1, le=16, description="Scoring: partial answers kept per step (1: greedy).")
        line_end: bool = Field(
            False, description="Scoring: score each candidate's line end (the newline after its name) as well as "
            "its name.",
        )
        day_end: bool = Field(
            True, description="Scoring: after each anticipated task, ask the model whether today's list ends "
            "there (a blank line) or goes on; where it ends, anticipate no further (fewer than horizon tasks).",
        )
        sharpness: float = Field(
            1.3, gt=0, le=20, description="Scoring: the candidates' scores are multiplied by this before the "
            "softmax that gives the confidences (1: the raw scores; 1.3 fits Gemma 3 270M's, docs/anticipators.md).",
        )
        score_start: str = Field(
            "", description="Scoring: text that starts the prompt, read with the model's special tokens (e.g. "
            "SmolLM2's BOS <|im_start|>, which llama.cpp's server needs to align the echoed log-probabilities).",
        )
        temperature: float = Field(0.0, ge=0)
        max_tokens: int | None = Field(None, ge=1, description="Default: enough for `horizon` ids.")
        timeout: float = Field(60.0, gt=0, description="Seconds per call: a deadline (docs/anticipators.md).")
        examples: bool = Field(False, description="Add worked examples (the paper's 'with context'; three, see example_seeds).")
        example_seeds: list[int] = Field(
            list(EXAMPLE_SEEDS), min_length=1, max_length=8,
            description="With examples: the routine generator's seeds of the worked example days, one day per "
            "seed (the paper's prompts: the first draws of activities). The generator makes one day per set of "
            "activities, so an example day can be a configured day; other seeds move them (docs/anticipators.md).",
        )
        day_activities: bool = Field(
            False, description="Scoring: each earlier day's and example day's header names the activities it holds "
            "(\"Day 2 (Cooking, Gardening):\"); today's header does not.",
        )
        examples_at: Literal["end", "start"] = Field(
            "end", description="Scoring: where the example days go among the prompt's days: end (after the "
            "earlier days, nearest to today) or start (before them).",
        )
        constrain: Literal["auto", "none", "order"] = Field(
            "auto", description="order: only tasks that can come next; auto: order for local/ models."
        )
        structured: Literal["auto", "schema", "json-object-schema", "json", "none"] = Field(
            "auto",
            description="How to ask for JSON: a JSON schema (OpenAI's json_schema), a schema inside JSON "
            "mode (llama.cpp's server: json_object with schema), JSON mode, or the prompt only.",
        )
        retries: int = Field(2, ge=0, description="Re-asks after unusable output, with the error fed back.")
        transient_retries: int = Field(4, ge=0, description="Retries after 429, 5xx, timeouts, lost connections.")
        backoff: float = Field(1.0, ge=0, description="First back-off in seconds; doubles each retry (max 30).")
        cache: bool = True
        memo: bool = Field(
            True, description="Scoring: a step asked again in this process (the next anticipation's first "
            "steps are often the last one's later steps; another trial's same prompt) is answered from memory, "
            "with cache: false too.",
        )
        cache_dir: str | None = Field(None, description="Default: $AA_FRAMEWORK_CACHE/llm or ~/.cache/aa-framework/llm.")
        concurrency: int = Field(4, ge=1, description="Calls in flight in anticipate_many.")
        prompt_dir: str | None = Field(None, description="A folder of replacement templates (NAME.txt).")
        system_template: str | None = None
        user_template: str | None = None
        example_template: str | None = None
        examples_template: str | None = None
        context_template: str | None = None
        question_template: str | None = None
        step_template: str | None = None
        retry_template: str | None = None
        score_template: str | None = None
        score_day_template: str | None = None
        score_context_template: str | None = None

        @field_validator("example_seeds")
        @classmethod
        def _distinct(cls, seeds: list[int]) -> list[int]:
            if len(set(seeds)) != len(seeds):
                raise ValueError(f"the seeds must differ (the same seed makes the same day): {seeds}")
            return seeds

    def __init__(self, options: Options | None = None):
        self.options = o = options or self.Options()
        self.local = o.model.startswith(LOCAL_PREFIX)
        if self.local:
            from . import local

            local.model_path(o.model[len(LOCAL_PREFIX):])  # BadInput now, not at the first call
        self.order = o.constrain == "order" or (o.constrain == "auto" and self.local)
        self.scoring = o.mode == "score" or (o.mode == "auto" and self.local)
        if self.scoring and not self.local and not o.api_base:
            raise BadInput("mode: score over a server needs api_base (an OpenAI-compatible /completions endpoint "
                           "that returns the prompt's log-probabilities); use mode: generate otherwise")
        self.prompts = LLMPrompts(o.prompt_dir, {n: getattr(o, f"{n}_template") for n in TEMPLATES}, o.examples,
                                  examples_at=o.examples_at, example_seeds=tuple(o.example_seeds),
                                  day_activities=o.day_activities)
        self._day_end = self.prompts.day_end() if o.day_end else None  # the templates do not change
        self.cache = Cache((o.cache_dir or default_cache_dir()) if o.cache else None)
        # scoring: key -> the candidates' log-probabilities, one memory for every anticipator of the process
        self.memo = SHARED if o.memo else Memo(0)
        if o.api_key_env and not os.environ.get(o.api_key_env):
            raise BadInput(f"api_key_env names {o.api_key_env}, which is not set in the environment")
        self.caller = Caller(o)
        self._setup_done = False
        self._schema: bool | None = None

    def versions(self) -> dict[str, Any]:
        """What it runs on (recorded in the results folder's run.json and summary): litellm,
        and for a local model its file with the file's SHA-256."""
        from importlib import metadata

        about: dict[str, Any] = {"engines": {"litellm": metadata.version("litellm")}, "models": [{"model": self.options.model}]}
        if self.local:
            from . import local

            described = local.describe(self.options.model[len(LOCAL_PREFIX):])
            about["engines"].update(described["engines"])
            about["models"] = described["models"]
        return about

    # --- what the pipeline calls

    @staticmethod
    def _nothing_to_anticipate(request: AnticipationRequest) -> bool:
        return request.horizon == 0 or not [t for t in request.tasks.ids() if t not in set(request.observed)]

    def anticipate(self, request: AnticipationRequest) -> Anticipation:
        if self._nothing_to_anticipate(request):
            return Anticipation(tasks=[], confidence=[] if self.scoring else None)
        self._setup()
        stats = generation.Stats(self.options.model)
        if self.scoring:
            return self._score(request, stats)
        messages = self.prompts.messages(request)
        if self.order and self._schema_ok():
            tasks, rejected = generation.stepwise(self, request, messages, stats)
            matched = Matched(tasks=tasks, **rejected)  # each step chose among the allowed: answered as tasks
        else:
            matched = generation.whole(self, request, messages, stats)
        usage = stats.usage()
        if matched.out_of_order:
            usage["out_of_order"] = len(matched.out_of_order)
        raw = "\n".join(stats.raw)
        answered = matched.answered if matched.answered != matched.tasks else None
        return Anticipation(tasks=matched.tasks, hallucinated=matched.hallucinated, repeats=matched.repeats,
                            answered=answered, usage=usage, raw=raw[:MAX_RAW] or None)

    def anticipate_many(self, requests: list[AnticipationRequest]) -> list[Anticipation | AnticipationFailed]:
        """Answer many requests with up to ``concurrency`` calls in flight, in order; a
        request that fails gives its :class:`AnticipationFailed` in its place."""

        def one(req: AnticipationRequest) -> Anticipation | AnticipationFailed:
            try:
                return self.anticipate(req)
            except AnticipationFailed as exc:
                return exc

        self._setup()
        if self.local and self.scoring:  # one llama.cpp context: the requests' steps scored together
            return self._score_many(requests)
        if self.local:  # one llama.cpp context: in order, so each request reuses the last one's prefix
            return [one(r) for r in requests]
        from concurrent.futures import ThreadPoolExecutor  # here: every command loads the plugin

        pool = ThreadPoolExecutor(max_workers=self.options.concurrency)
        try:
            return list(pool.map(one, requests))
        except KeyboardInterrupt:
            # Ctrl-C: start no more calls; only those already in flight finish
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        finally:
            pool.shutdown(wait=False)

    def messages(self, request: AnticipationRequest) -> list[dict[str, str]]:
        """The chat messages of the generate mode (without the final question)."""
        return self.prompts.messages(request)

    # --- scoring

    def rank(self, request: AnticipationRequest) -> list[tuple[str, float]]:
        """Scoring: the candidates for the next task with their probabilities, best first."""
        self._setup()
        ranked = scoring.step(request, [], **self._how(request, {"steps": 0, "cached": 0, "prompt_tokens": 0}))
        return [(task, p) for task, _, p in ranked]

    def _how(self, request: AnticipationRequest, counts: dict) -> dict[str, Any]:
        prefix, today = self.prompts.scoring(request)
        return {"prefix": prefix, "today": today, "line": lambda t: self.prompts.line(request.tasks, t),
                "backend": self._scorer(counts), "order": self.order, "extra": request.context is not None,
                "normalise": self.options.normalise, "sharpness": self.options.sharpness,
                "line_end": self.options.line_end,
                "day_end": self._day_end}

    def _score(self, request: AnticipationRequest, stats: generation.Stats) -> Anticipation:
        counts = {"steps": 0, "cached": 0, "prompt_tokens": 0}
        result = scoring.search(request, beam=self.options.beam, **self._how(request, counts))
        return self._scored(result, counts, time.perf_counter() - stats.started)

    def _scored(self, result: scoring.Result, counts: dict, seconds: float) -> Anticipation:
        tasks, confidence, scored = result
        usage = {"model": self.options.model, "mode": "score", "calls": counts["steps"],
                 "cached_calls": counts["cached"], "candidates": scored, "prompt_tokens": counts["prompt_tokens"],
                 "completion_tokens": 0, "cost": None if not self.local else 0.0, "seconds": round(seconds, 4)}
        return Anticipation(tasks=tasks, confidence=[round(c, 6) for c in confidence], usage=usage)

    def _score_many(self, requests: list[AnticipationRequest]) -> list[Anticipation | AnticipationFailed]:
        """The local model's :meth:`anticipate_many`: the requests' searches in lockstep,
        each round's steps scored in one batch (:meth:`.local.Scorer.score_many`). A
        request's ``usage.seconds`` is its share of the rounds it took part in."""
        answers: list[Any] = [None] * len(requests)
        items, where, counts = [], [], []
        for i, req in enumerate(requests):
            if self._nothing_to_anticipate(req):
                answers[i] = Anticipation(tasks=[], confidence=[])
                continue
            c = {"steps": 0, "cached": 0, "prompt_tokens": 0, "seconds": 0.0}
            items.append((req, self._how(req, c)))
            where.append(i)
            counts.append(c)

        def backend(asked: list[tuple[int, scoring.Question]]) -> list[Any]:
            started = time.perf_counter()
            out = self._answers(asked, counts)
            share = (time.perf_counter() - started) / len(asked)
            for i, _ in asked:
                counts[i]["seconds"] += share
            return out

        for i, c, result in zip(where, counts, scoring.search_many(items, backend, beam=self.options.beam)):
            answers[i] = result if isinstance(result, AnticipationFailed) else self._scored(result, c, c["seconds"])
        return answers

    def _score_key(self, prefix: str, text: str, continuations: list[str]) -> str:
        o = self.options
        return Cache.key({"mode": SCORE_VERSION, "model": o.model, "api_base": o.api_base,
                          "start": o.score_start, "prefix": prefix, "text": text, "continuations": continuations})

    @staticmethod
    def _fits(n: int) -> Callable[[Any], bool]:
        """Whether a cached value is the log-probabilities of ``n`` continuations."""

        def fits(v: Any) -> bool:
            lps = v.get("logprobs") if isinstance(v, dict) else None
            return (isinstance(lps, list) and len(lps) == n
                    and all(isinstance(lp, list) and lp and all(isinstance(x, (int, float)) and x <= 0 for x in lp)
                            for lp in lps))

        return fits

    def _scorer(self, counts: dict) -> scoring.Backend:
        """The backend of one request's search (its counts in ``counts``)."""

        def backend(prefix: str, text: str, continuations: list[str]) -> list[list[float]]:
            [answer] = self._answers([(0, (prefix, text, continuations))], [counts])
            if isinstance(answer, AnticipationFailed):
                raise answer
            return answer

        return backend

    def _answers(self, asked: list[tuple[int, scoring.Question]], counts: list[dict]) -> list[Any]:
        """Per (request's index, question): the continuations' token log-probabilities, from
        the cache or else from the model (in process all the questions it lacks in one batch,
        over HTTP one call per continuation), or the :class:`AnticipationFailed` of the call;
        ``counts[i]`` counts request i's steps, cache hits and prompt tokens."""
        out: list[Any] = [None] * len(asked)
        keys = [self._score_key(*question) for _, question in asked]
        misses = []
        for j, (i, question) in enumerate(asked):
            counts[i]["steps"] += 1
            hit = self.memo.get(keys[j])
            if hit is None and (cached := self.cache.get(keys[j], self._fits(len(question[2])))) is not None:
                hit = cached["logprobs"]
                self.memo.put(keys[j], hit)
            if hit is not None:
                counts[i]["cached"] += 1
                out[j] = hit
            else:
                misses.append(j)
        if not misses:
            return out
        try:
            questions = [asked[j][1] for j in misses]
            scored = self._score_local_many(questions) if self.local else [self._score_remote(*q) for q in questions]
        except AnticipationFailed as exc:
            scored = [(exc, 0)] * len(misses)
        for j, (lps, tokens) in zip(misses, scored):
            i, question = asked[j]
            counts[i]["prompt_tokens"] += tokens
            out[j] = lps
            if self._fits(len(question[2]))({"logprobs": lps}):
                self.cache.put(keys[j], {"logprobs": lps})
                self.memo.put(keys[j], lps)
        return out

    def _score_remote(self, prefix: str, text: str, continuations: list[str]) -> tuple[list[list[float]], int]:
        """One question over HTTP: each continuation's log-probabilities echoed by the server."""
        out, tokens = [], 0
        for c in continuations:
            lp, n = self.caller.logprobs(self.options.score_start + prefix + text + c, len(c))
            out.append(lp)
            tokens += n
        return out, tokens

    def _score_local_many(self, questions: list[scoring.Question]) -> list[tuple[list[list[float]], int]]:
        """The questions scored by the in-process model in one go: per question, the
        candidates' token log-probabilities and the prompt tokens that were evaluated."""
        from . import local

        with local.deadline(self.options.timeout):
            sc = local.scorer(self.options.model[len(LOCAL_PREFIX):])
            try:
                start = sc.tokenize(self.options.score_start, special=True) if self.options.score_start else []
                return sc.score_many([(start + sc.tokenize(prefix) + sc.tokenize(text), [sc.tokenize(c) for c in conts])
                                      for prefix, text, conts in questions])
            except local.Deadline:
                raise AnticipationFailed(f"{self.options.model}: the {self.options.timeout:g} s deadline passed "
                                         "while the local model was scoring") from None

    # --- one chat call of the generate mode: cache, structured output

    def _schema_ok(self) -> bool:
        if self._schema is None:
            self._schema = self._supports_schema()
        return self._schema

    def _supports_schema(self) -> bool:
        s = self.options.structured
        if s in ("schema", "json-object-schema") or self.local:
            return True
        if s != "auto":
            return False
        try:
            return bool(litellm_module().supports_response_schema(self.options.model))
        except Exception:
            return False

    def _response_format(self, schema: dict) -> dict | None:
        s = self.options.structured
        if s == "json-object-schema":
            return {"type": "json_object", "schema": schema}
        if self._schema_ok():
            return {"type": "json_schema", "json_schema": {"name": "anticipation", "schema": schema, "strict": False}}
        if s == "none":
            return None
        return {"type": "json_object"}

    def _setup(self) -> None:
        if self._setup_done:
            return
        with _setup_lock:
            litellm_module()
            if self.local:
                from . import local

                local.register()
            self._setup_done = True

    def call(self, messages: list[dict], schema: dict, max_tokens: int, seed: int, stats: generation.Stats,
             usable: Callable[[str], bool] = lambda text: bool(text.strip())) -> str:
        """The model's text for ``messages``: from the cache when an entry is there and
        ``usable``, else asked (and cached only when ``usable``)."""
        o = self.options
        params: dict[str, Any] = {"temperature": o.temperature, "max_tokens": max_tokens, "seed": seed}
        fmt = self._response_format(schema)
        if fmt is not None:
            params["response_format"] = fmt
        backend = None
        if self.local:
            from . import local

            backend = local.DECODER
        key = Cache.key({"model": o.model, "api_base": o.api_base, "api_version": o.api_version,
                         "backend": backend, "messages": messages, "params": params})

        def fits(v: Any) -> bool:
            return isinstance(v, dict) and isinstance(v.get("text"), str) and len(v["text"]) <= MAX_TEXT \
                and usable(v["text"]) and Call.model_validate(v) is not None

        hit = self.cache.get(key, fits)
        if hit is not None:
            call = Call(**{**hit, "cached": True, "seconds": 0.0, "cost": 0.0, "transient_retries": 0})
        else:
            if self.local:
                from . import local

                with local.deadline(o.timeout):
                    call = self.caller.chat(messages, params, local=True)
            else:
                call = self.caller.chat(messages, params)
            if usable(call.text):
                self.cache.put(key, call.model_dump(exclude={"cached", "seconds", "transient_retries"}))
        stats.add(call)
        return call.text
