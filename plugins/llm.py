"""The ``llm`` anticipator: ask a language model, through litellm, which tasks come next.

Every call goes through ``litellm.completion``, so the model is one string:
``openai/gpt-4o``, ``anthropic/claude-...``, ``azure/DEPLOYMENT``, ``ollama/llama3``,
``hosted_vllm/...``, any OpenAI-compatible server (``openai/NAME`` + ``api_base``), or the
embedded offline model ``local/smollm2`` (see :mod:`aa_plugins.local_model`).

The prompt follows the paper: the task library as JSON, the routines of earlier days,
optionally two worked examples (``examples: true``, the paper's "with context") and the
person's own words (``request.context``), then the tasks seen so far today. The
templates are files in ``aa_plugins/prompts`` filled with :class:`string.Template`
(``$name``; a missing variable is an error); ``prompt_dir`` or ``*_template`` options
replace them.

The answer is untrusted text: it is parsed as JSON (never evaluated), names are matched
against the closed task set after normalising case and spacing; unknown names are dropped
and listed in ``Anticipation.hallucinated``, repeated or already observed tasks dropped
and counted in ``Anticipation.repeats``. Output that cannot be used is re-asked with the
error (``retries`` times); then :class:`aa_framework.AnticipationFailed` is raised and the
pipeline asks its fallback anticipator.

``constrain: order`` lets the model choose only tasks that can come next: each activity's
next task, given what was observed and what was already anticipated. Where the backend
takes a JSON schema (the local model, providers litellm knows to support it, or
``structured: schema``), the answer is chosen step by step among the allowed ids with an
enum schema (constrained decoding); otherwise the whole list is validated against the
order and re-asked. ``constrain: auto`` (the default) is ``order`` for ``local/`` models,
which otherwise loop and repeat names, and ``none`` for the rest.

Responses are cached on disk keyed by model, messages and parameters (never the key);
``anticipate_many`` answers many requests at once with up to ``concurrency`` calls in
flight. Rate limits (429), server errors and timeouts back off and retry. Token usage,
cost (where litellm knows the price), latency and retries go into ``Anticipation.usage``.
API keys are read from the environment only.
"""

from __future__ import annotations

import hashlib
import json
import os
import random
import re
import string
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from aa_framework import (
    Anticipation,
    AnticipationFailed,
    AnticipationRequest,
    BadInput,
    TaskLibrary,
    hookimpl,
)

TEMPLATES = ("system", "user", "example", "examples", "context", "question", "step", "retry")
LOCAL_PREFIX = "local/"
_setup_lock = threading.Lock()


def _litellm():
    """litellm, imported on first use (it is slow to import, and aborts at exit without this)."""
    os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")
    import litellm

    litellm.suppress_debug_info = True
    return litellm


# ---------------------------------------------------------------------------- prompts


class Prompts:
    """The prompt templates: package defaults, a folder of replacements, or single files."""

    def __init__(self, folder: str | None = None, files: dict[str, str | None] | None = None):
        self.text: dict[str, str] = {}
        for name in TEMPLATES:
            path = (files or {}).get(name)
            if path is None and folder is not None and (Path(folder) / f"{name}.txt").is_file():
                path = str(Path(folder) / f"{name}.txt")
            if path is not None:
                try:
                    self.text[name] = Path(path).read_text(encoding="utf-8")
                except OSError as exc:
                    raise BadInput(f"cannot read prompt template {name!r}: {exc.strerror}", path) from None
            else:
                self.text[name] = resources.files("aa_plugins.prompts").joinpath(f"{name}.txt").read_text("utf-8")
        if folder is not None and not Path(folder).is_dir():
            raise BadInput(f"prompt_dir is not a folder: {folder}")

    def fill(self, name: str, **values: Any) -> str:
        try:
            return string.Template(self.text[name]).substitute(values)
        except KeyError as exc:
            known = ", ".join(sorted(values))
            raise BadInput(f"prompt template {name!r} uses ${exc.args[0]}, which is not one of: {known}") from None
        except ValueError as exc:  # a lone "$"
            raise BadInput(f"prompt template {name!r}: {exc} (write $$ for a dollar sign)") from None


def library_json(library: TaskLibrary, include_extra: bool) -> str:
    """The task library as JSON, compact: activity -> its task ids in order (tasks outside
    any activity under "other", when ``include_extra``). Small models pay per token."""
    groups: dict[str, list[str]] = {name: list(ids) for name, ids in library.activities.items()}
    other = [t.id for t in library if t.activity is None]
    if include_extra and other:
        groups["other"] = other
    return json.dumps(groups)


def library_names_json(library: TaskLibrary, include_extra: bool) -> str:
    """The task library as JSON with the human names: a list of {id, name, activity}."""
    tasks = [
        {"id": t.id, "name": t.name, **({"activity": t.activity} if t.activity else {})}
        for t in library
        if t.activity is not None or include_extra
    ]
    return json.dumps(tasks)


def ids_json(ids: list[str]) -> str:
    return json.dumps(list(ids))


def allowed_next(library: TaskLibrary, done: list[str], include_extra: bool = False) -> list[str]:
    """The tasks that can come next: each activity's next task after its last done one
    (its first task if none is done), plus, with ``include_extra``, the tasks outside any
    activity that are not done yet."""
    seen = set(done)
    allowed = []
    for ids in library.activities.values():
        last = max((i for i, tid in enumerate(ids) if tid in seen), default=-1)
        if last + 1 < len(ids):
            allowed.append(ids[last + 1])
    if include_extra:
        allowed += [t.id for t in library if t.activity is None and t.id not in seen]
    return allowed


# ---------------------------------------------------------------------------- parsing

_FENCE = re.compile(r"```(?:json)?\s*(.*?)```", re.S)


class Malformed(ValueError):
    """The model's text is not JSON of the asked shape."""


def parse_json(text: str) -> Any:
    """The first JSON value in ``text`` (code fences and prose around it are tolerated)."""
    if text is None:
        raise Malformed("the answer was empty")
    fenced = _FENCE.search(text)
    body = fenced.group(1) if fenced else text
    try:
        return json.loads(body)
    except json.JSONDecodeError:
        pass
    decoder = json.JSONDecoder()
    starts = [m.start() for m in re.finditer(r"[\[{]", body)]
    for start in starts:
        try:
            value, _ = decoder.raw_decode(body, start)
            return value
        except json.JSONDecodeError:
            continue
    raise Malformed("the answer is not JSON" + (f": {body.strip()[:80]!r}" if body.strip() else " (it was empty)"))


def names_in(value: Any, key: str = "tasks") -> list[str]:
    """The list of names in ``{"tasks": [...]}`` (or a bare list, or ``{"task": x}``)."""
    if isinstance(value, dict):
        if key in value:
            value = value[key]
        elif "task" in value:
            value = [value["task"]]
        elif "tasks" in value:
            value = value["tasks"]
        else:
            raise Malformed(f'expected a JSON object with the key "{key}", got keys {sorted(value)[:5]}')
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list):
        raise Malformed(f"expected a list of task ids, got {type(value).__name__}")
    names = []
    for item in value:
        if isinstance(item, dict):
            item = item.get("id") or item.get("task") or item.get("name")
        if not isinstance(item, str):
            raise Malformed(f"expected task ids as strings, got {item!r}"[:120])
        names.append(item)
    return names


class Matched(BaseModel):
    tasks: list[str] = Field(default_factory=list)
    hallucinated: list[str] = Field(default_factory=list)
    repeats: int = 0
    out_of_order: list[str] = Field(default_factory=list)


def match(names: list[str], request: AnticipationRequest, order: bool, include_extra: bool,
          before: list[str] | None = None) -> Matched:
    """Map names onto the task library; drop and count what does not fit."""
    out = Matched()
    done = list(request.observed) + list(before or [])
    for name in names:
        task = request.tasks.find(name)
        if task is None:
            out.hallucinated.append(name)
            continue
        if task.id in done:
            out.repeats += 1
            continue
        if order and (out.out_of_order or task.id not in allowed_next(request.tasks, done, include_extra)):
            out.out_of_order.append(task.id)  # everything after the first violation is cut
            continue
        out.tasks.append(task.id)
        done.append(task.id)
    return out


# ---------------------------------------------------------------------------- the cache


class Cache:
    """One JSON file per response, named by the hash of what determines it."""

    def __init__(self, folder: str | Path | None):
        self.folder = Path(folder) if folder else None

    @staticmethod
    def key(payload: dict) -> str:
        return hashlib.sha256(json.dumps(payload, sort_keys=True, default=str).encode()).hexdigest()

    def _path(self, key: str) -> Path:
        assert self.folder is not None
        return self.folder / key[:2] / f"{key}.json"

    def get(self, key: str) -> dict | None:
        if self.folder is None:
            return None
        try:
            return json.loads(self._path(key).read_text("utf-8"))
        except (OSError, ValueError):
            return None

    def put(self, key: str, value: dict) -> None:
        if self.folder is None:
            return
        path = self._path(key)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.{threading.get_ident()}.tmp")
        tmp.write_text(json.dumps(value), "utf-8")
        os.replace(tmp, path)


def default_cache_dir() -> str:
    base = os.environ.get("AA_FRAMEWORK_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "aa-framework"
    )
    return os.path.join(base, "llm")


# ---------------------------------------------------------------------------- the plugin


class Call(BaseModel):
    """What one model call returned (from the server or the cache)."""

    text: str
    prompt_tokens: int = 0
    completion_tokens: int = 0
    cost: float | None = None
    cached: bool = False
    seconds: float = 0.0
    transient_retries: int = 0


class LLM:
    """Anticipate with a language model. See the module docstring and docs/anticipators.md."""

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid")

        model: str = Field("local/smollm2", description="A litellm model string.")
        api_base: str | None = Field(None, description="Server URL, e.g. http://localhost:8000/v1.")
        api_version: str | None = Field(None, description="Azure's API version.")
        api_key_env: str | None = Field(
            None, description="Environment variable holding the key (default: the provider's own)."
        )
        temperature: float = Field(0.0, ge=0)
        max_tokens: int | None = Field(None, ge=1, description="Default: enough for `horizon` ids.")
        timeout: float = Field(60.0, gt=0, description="Seconds per call.")
        examples: bool = Field(False, description="Add two worked examples (the paper's 'with context').")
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

    def __init__(self, options: Options | None = None):
        self.options = o = options or self.Options()
        self.local = o.model.startswith(LOCAL_PREFIX)
        if self.local:
            from . import local_model

            local_model.model_path(o.model[len(LOCAL_PREFIX):])  # BadInput now, not at the first call
        self.order = o.constrain == "order" or (o.constrain == "auto" and self.local)
        self.prompts = Prompts(o.prompt_dir, {n: getattr(o, f"{n}_template") for n in TEMPLATES})
        self.cache = Cache((o.cache_dir or default_cache_dir()) if o.cache else None)
        if o.api_key_env and not os.environ.get(o.api_key_env):
            raise BadInput(f"api_key_env names {o.api_key_env}, which is not set in the environment")
        self._setup_done = False
        self._schema: bool | None = None

    def versions(self) -> dict[str, Any]:
        """What it runs on (recorded in the results folder's run.json and summary): litellm,
        and for a local model its file with the file's SHA-256."""
        from importlib import metadata

        about: dict[str, Any] = {"engines": {"litellm": metadata.version("litellm")}, "models": [{"model": self.options.model}]}
        if self.local:
            from . import local_model

            local = local_model.describe(self.options.model[len(LOCAL_PREFIX):])
            about["engines"].update(local["engines"])
            about["models"] = local["models"]
        return about

    # --- what the pipeline calls

    def anticipate(self, request: AnticipationRequest) -> Anticipation:
        if request.horizon == 0 or not self._remaining(request):
            return Anticipation(tasks=[])
        self._setup()
        messages = self.messages(request)
        stats = _Stats(self.options.model)
        if self.order and self._schema_ok():
            tasks, rejected = self._stepwise(request, messages, stats)
            matched = Matched(tasks=tasks, **rejected)
        else:
            matched = self._whole(request, messages, stats)
        usage = stats.usage()
        if matched.out_of_order:
            usage["out_of_order"] = len(matched.out_of_order)
        return Anticipation(
            tasks=matched.tasks,
            hallucinated=matched.hallucinated,
            repeats=matched.repeats,
            usage=usage,
            raw="\n".join(stats.raw) or None,
        )

    def anticipate_many(self, requests: list[AnticipationRequest]) -> list[Anticipation | AnticipationFailed]:
        """Answer many requests with up to ``concurrency`` calls in flight, in order; a
        request that fails gives its :class:`AnticipationFailed` in its place."""

        def one(req: AnticipationRequest) -> Anticipation | AnticipationFailed:
            try:
                return self.anticipate(req)
            except AnticipationFailed as exc:
                return exc

        self._setup()
        pool = ThreadPoolExecutor(max_workers=self.options.concurrency)
        try:
            return list(pool.map(one, requests))
        except KeyboardInterrupt:
            # Ctrl-C: start no more calls; only those already in flight finish
            pool.shutdown(wait=False, cancel_futures=True)
            raise
        finally:
            pool.shutdown(wait=False)

    # --- prompts

    def messages(self, request: AnticipationRequest) -> list[dict[str, str]]:
        """The system and user messages for ``request`` (without the final question)."""
        extra = request.context is not None
        p = self.prompts
        history = "\n".join(f"Day {i + 1}: {ids_json(day)}" for i, day in enumerate(request.history)) or "(none)"
        examples = ""
        if self.options.examples:
            shown = [
                p.fill("example", number=i + 1, observed=ids_json(obs), answer=json.dumps({"tasks": ans}))
                for i, (obs, ans) in enumerate(worked_examples(request))
            ]
            examples = p.fill("examples", examples="\n".join(shown)) if shown else ""
        context = p.fill("context", context=request.context) if request.context else ""
        user = p.fill(
            "user",
            tasks=library_json(request.tasks, extra),
            tasks_with_names=library_names_json(request.tasks, extra),
            history=history,
            examples=examples,
            context=context,
            observed=ids_json(request.observed) if request.observed else "[] (none yet)",
            horizon=request.horizon,
        )
        return [{"role": "system", "content": p.fill("system")}, {"role": "user", "content": user}]

    def _remaining(self, request: AnticipationRequest) -> list[str]:
        return [t for t in request.tasks.ids() if t not in set(request.observed)]

    # --- asking for the whole list at once

    def _whole(self, request: AnticipationRequest, base: list[dict], stats: "_Stats") -> Matched:
        o = self.options
        extra = request.context is not None
        question = self.prompts.fill("question", horizon=request.horizon)
        longest = max(len(s) for t in request.tasks for s in (t.id, t.name))
        messages = [base[0], {"role": "user", "content": base[1]["content"] + question}]
        schema = {
            "type": "object",
            "properties": {"tasks": {"type": "array", "items": {"type": "string", "maxLength": longest + 8},
                                     "minItems": 1, "maxItems": request.horizon}},
            "required": ["tasks"],
        }
        max_tokens = o.max_tokens or 16 * request.horizon + 32
        error = ""
        for attempt in range(o.retries + 1):
            text = self._call(messages, schema, max_tokens, request.seed, stats)
            try:
                names = names_in(parse_json(text))
            except Malformed as exc:
                error = str(exc)
            else:
                m = match(names, request, self.order, extra)
                m.tasks = m.tasks[: request.horizon]
                if m.tasks and not (self.order and m.out_of_order and attempt < o.retries):
                    return m
                if m.tasks:
                    allowed = allowed_next(request.tasks, request.observed + m.tasks, extra)
                    error = (f"{m.out_of_order[0]!r} cannot come next after {ids_json(m.tasks)}; "
                             f"the tasks that can come next are {ids_json(allowed)}")
                elif m.hallucinated:
                    error = f"none of {ids_json(m.hallucinated[:5])} is a known task id"
                elif m.out_of_order:
                    allowed = allowed_next(request.tasks, list(request.observed), extra)
                    error = f"{m.out_of_order[0]!r} cannot come next; the tasks that can come next are {ids_json(allowed)}"
                else:
                    error = "it named no task that was not already seen"
                if attempt == o.retries and m.tasks:
                    return m
            stats.retries += attempt < o.retries
            messages = messages + [
                {"role": "assistant", "content": text},
                {"role": "user", "content": self.prompts.fill("retry", error=error)},
            ]
        raise AnticipationFailed(f"{o.model}: no usable answer after {o.retries + 1} tries: {error}")

    # --- constrained: choose among the allowed next tasks, one at a time

    def _stepwise(self, request: AnticipationRequest, base: list[dict], stats: "_Stats") -> tuple[list[str], dict]:
        o = self.options
        extra = request.context is not None
        chosen: list[str] = []
        rejected: dict[str, Any] = {"hallucinated": [], "repeats": 0, "out_of_order": []}
        max_tokens = o.max_tokens or 32
        while len(chosen) < request.horizon:
            allowed = allowed_next(request.tasks, list(request.observed) + chosen, extra)
            if not allowed:
                break
            step = self.prompts.fill("step", anticipated=ids_json(chosen) if chosen else "(none yet)",
                                     allowed=ids_json(allowed))
            messages = [base[0], {"role": "user", "content": base[1]["content"] + step}]
            schema: dict[str, Any] = {"type": "string", "enum": allowed}  # a bare string: fewest tokens
            if not self.local:  # providers' structured output wants an object at the root
                schema = {"type": "object", "properties": {"task": schema}, "required": ["task"]}
            for attempt in range(o.retries + 1):
                text = self._call(messages, schema, max_tokens, request.seed, stats)
                try:
                    names = names_in(parse_json(text), key="task")[:1]
                    if not names:
                        raise Malformed("it named no task")
                except Malformed as exc:
                    error = str(exc)
                else:
                    m = match(names, request, True, extra, before=chosen)
                    if m.tasks:
                        chosen.append(m.tasks[0])
                        break
                    rejected["hallucinated"] += m.hallucinated
                    rejected["repeats"] += m.repeats
                    rejected["out_of_order"] += m.out_of_order
                    error = f"{names[0]!r} is not one of {ids_json(allowed)}"
                if attempt == o.retries:
                    if chosen:
                        return chosen, rejected
                    raise AnticipationFailed(f"{o.model}: no usable answer after {o.retries + 1} tries: {error}")
                stats.retries += 1
                messages = messages + [
                    {"role": "assistant", "content": text},
                    {"role": "user", "content": self.prompts.fill("retry", error=error)},
                ]
        return chosen, rejected

    # --- one model call: cache, structured output, back-off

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
            return bool(_litellm().supports_response_schema(self.options.model))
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
            _litellm()
            if self.local:
                from . import local_model

                local_model.register()
            self._setup_done = True

    def _call(self, messages: list[dict], schema: dict, max_tokens: int, seed: int, stats: "_Stats") -> str:
        o = self.options
        params: dict[str, Any] = {
            "temperature": o.temperature,
            "max_tokens": max_tokens,
            "seed": seed,
        }
        fmt = self._response_format(schema)
        if fmt is not None:
            params["response_format"] = fmt
        backend = None
        if self.local:
            from . import local_model

            backend = local_model.DECODER
        key = Cache.key({"model": o.model, "api_base": o.api_base, "api_version": o.api_version,
                         "backend": backend, "messages": messages, "params": params})
        hit = self.cache.get(key)
        if hit is not None:
            call = Call(**{**hit, "cached": True, "seconds": 0.0, "cost": 0.0, "transient_retries": 0})
        else:
            call = self._request(messages, params)
            self.cache.put(key, call.model_dump(exclude={"cached", "seconds", "transient_retries"}))
        stats.add(call)
        return call.text

    def _request(self, messages: list[dict], params: dict) -> Call:
        litellm = _litellm()
        o = self.options
        kwargs: dict[str, Any] = dict(params, model=o.model, messages=messages, timeout=o.timeout,
                                      drop_params=True, num_retries=0, max_retries=0)
        if o.api_base:
            kwargs["api_base"] = o.api_base
        if o.api_version:
            kwargs["api_version"] = o.api_version
        secret = os.environ.get(o.api_key_env) if o.api_key_env else None
        if secret:
            kwargs["api_key"] = secret
        transient = (
            litellm.RateLimitError,
            litellm.Timeout,
            litellm.APIConnectionError,
            litellm.InternalServerError,
            litellm.ServiceUnavailableError,
            litellm.BadGatewayError,
        )
        delay = o.backoff
        for attempt in range(o.transient_retries + 1):
            started = time.perf_counter()
            try:
                response = litellm.completion(**kwargs)
            except transient as exc:
                if attempt == o.transient_retries:
                    raise AnticipationFailed(
                        f"{o.model}: {type(exc).__name__} after {attempt + 1} tries: {_scrub(str(exc), secret)}"[:300]
                    ) from None
                wait = _retry_after(exc)
                time.sleep(min(30.0, wait if wait is not None else delay * (0.5 + random.random())))
                delay *= 2
                continue
            except litellm.AuthenticationError as exc:
                raise AnticipationFailed(f"{o.model}: authentication failed (check the key variable): "
                                         f"{_scrub(str(exc), secret)}"[:300]) from None
            except litellm.APIError as exc:
                raise AnticipationFailed(f"{o.model}: {type(exc).__name__}: {_scrub(str(exc), secret)}"[:300]) from None
            seconds = time.perf_counter() - started
            text = response.choices[0].message.content or ""
            usage = getattr(response, "usage", None)
            try:
                cost = float(litellm.completion_cost(completion_response=response))
            except Exception:
                cost = None
            return Call(
                text=text,
                prompt_tokens=getattr(usage, "prompt_tokens", 0) or 0,
                completion_tokens=getattr(usage, "completion_tokens", 0) or 0,
                cost=cost,
                seconds=seconds,
                transient_retries=attempt,
            )
        raise AssertionError("unreachable")


def _scrub(text: str, secret: str | None) -> str:
    return text.replace(secret, "***") if secret else text


def _retry_after(exc: Exception) -> float | None:
    response = getattr(exc, "response", None)
    headers = getattr(response, "headers", None) or {}
    try:
        value = headers.get("retry-after")
        return float(value) if value is not None else None
    except (TypeError, ValueError):
        return None


class _Stats:
    def __init__(self, model: str):
        self.model = model
        self.calls: list[Call] = []
        self.raw: list[str] = []
        self.retries = 0
        self.started = time.perf_counter()

    def add(self, call: Call) -> None:
        self.calls.append(call)
        self.raw.append(call.text)

    def usage(self) -> dict[str, Any]:
        costs = [c.cost for c in self.calls]
        return {
            "model": self.model,
            "calls": len(self.calls),
            "cached_calls": sum(c.cached for c in self.calls),
            "prompt_tokens": sum(c.prompt_tokens for c in self.calls),
            "completion_tokens": sum(c.completion_tokens for c in self.calls),
            "cost": None if any(c is None for c in costs) else round(sum(costs), 8),
            "retries": self.retries,
            "transient_retries": sum(c.transient_retries for c in self.calls),
            "seconds": round(time.perf_counter() - self.started, 4),
        }


def worked_examples(request: AnticipationRequest, count: int = 2) -> list[tuple[list[str], list[str]]]:
    """Two partial days and their expected continuations, shaped like ``request`` and
    seeded apart from any real day. When today's tasks are each the first task of its
    activity (the paper's anticipation prompts), an example does the same for other
    activities and expects their remaining tasks; otherwise it cuts a routine of the
    domain's generator after as many tasks as were observed (falling back to the earlier
    days). Answers are cut to the horizon."""
    lib = request.tasks
    firsts = {ids[0]: name for name, ids in lib.activities.items() if ids}
    observed = list(request.observed)
    out: list[tuple[list[str], list[str]]] = []
    if observed and all(t in firsts for t in observed) and len(set(observed)) == len(observed):
        names = list(lib.activities)
        k = min(len(observed), len(names))
        for i in range(count):
            chosen = random.Random(900_001 + i).sample(names, k)
            chosen.sort(key=lambda a: (-lib.priorities.get(a, 0.0), names.index(a)))
            rest = [t for a in chosen for t in lib.activities[a][1:]]
            out.append(([lib.activities[a][0] for a in chosen], rest[: request.horizon]))
        return out
    try:
        from aa_framework.routines import generate_routine

        routines = [generate_routine(lib, activities=min(3, len(lib.activities)) or None, seed=900_001 + i)
                    for i in range(count)]
    except Exception:  # no generator for this library: use earlier days
        routines = [list(day) for day in request.history[:count]]
    cut = max(1, len(observed))
    for r in routines:
        if len(r) > cut:
            out.append((r[:cut], r[cut: cut + request.horizon]))
    return out


@hookimpl
def register_anticipators(register):
    register("llm", LLM)
