"""Model calls: chat completions through litellm, and the prompt's own log-probabilities
from an OpenAI-compatible completions endpoint (``echo`` + ``logprobs``), both with
back-off, a deadline, capped answers and scrubbed errors.

- Rate limits (429), server errors (5xx), timeouts and lost connections back off
  (``backoff`` seconds, doubling, at most 30; a ``retry-after`` header wins) and retry
  ``transient_retries`` times; anything else fails at once.
- ``timeout`` is a deadline for the whole call, not only between bytes: a server that
  trickles its answer is cut off when the time is up. litellm's call runs in a helper
  thread that is given up at the deadline (for ``openai/`` models with ``api_base`` the
  HTTP client is closed too, so its socket does not linger); the direct HTTP call checks
  the deadline between the chunks it reads. The in-process model is stopped by
  llama.cpp's abort callback (:mod:`aa_plugins.llm.local`).
- Every message that leaves (an :class:`AnticipationFailed`, the answer's text) has the
  environment's secrets replaced by ``***`` (:func:`aa_framework.results.scrub_text`),
  whichever variable the key came from.
"""

from __future__ import annotations

import json
import os
import random
import threading
import time
import typing
from typing import Any, Callable

from pydantic import BaseModel, ConfigDict

from aa_framework import AnticipationFailed
from aa_framework.results import scrub_text

MAX_BODY = 4_000_000  # bytes of an HTTP answer that are read before it is given up as too large
MAX_TEXT = 32_000  # characters of an answer's text that are kept


def litellm_module():
    """litellm, imported on first use (it is slow to import, and aborts at exit without this)."""
    os.environ.setdefault("LITELLM_LOCAL_MODEL_COST_MAP", "True")
    import litellm

    litellm.suppress_debug_info = True
    return litellm


class CallTimeout(Exception):
    """The call's deadline passed."""


class Transient(Exception):
    """A failure worth retrying (429, 5xx, a lost connection)."""

    def __init__(self, kind: str, message: str, retry_after: float | None = None):
        super().__init__(message)
        self.kind = kind
        self.retry_after = retry_after


class Call(BaseModel):
    """What one model call returned (from the server or the cache)."""

    model_config = ConfigDict(defer_build=True)  # built on first use, not when the plugin loads

    text: str
    prompt_tokens: int = 0
    completion_tokens: int = 0
    cost: float | None = None
    cached: bool = False
    seconds: float = 0.0
    transient_retries: int = 0


def with_deadline(fn: Callable[[], Any], seconds: float, cancel: Callable[[], None] | None = None) -> Any:
    """``fn()``, or :class:`CallTimeout` once ``seconds`` passed (``cancel`` is called then,
    and the helper thread is left to end on its own)."""
    box: dict[str, Any] = {}
    done = threading.Event()

    def run() -> None:
        try:
            box["value"] = fn()
        except BaseException as exc:  # handed to the caller
            box["error"] = exc
        finally:
            done.set()

    threading.Thread(target=run, daemon=True, name="aa-llm-call").start()
    if not done.wait(seconds):
        if cancel is not None:
            try:
                cancel()
            except Exception:
                pass
        raise CallTimeout(f"no complete answer within the {seconds:g} s deadline")
    if "error" in box:
        raise box["error"]
    return box["value"]


class Caller:
    """Makes the calls of one anticipator (``options`` is the llm plugin's ``Options``)."""

    def __init__(self, options):
        self.o = options

    def secret(self) -> str | None:
        return os.environ.get(self.o.api_key_env) if self.o.api_key_env else None

    def scrub(self, text: str) -> str:
        return scrub_text(text, self.o.api_key_env)

    def fail(self, what: str) -> AnticipationFailed:
        return AnticipationFailed(self.scrub(f"{self.o.model}: {what}")[:400])

    def retrying(self, attempt: Callable[[], Call]) -> Call:
        """``attempt()`` with back-off after transient failures."""
        o = self.o
        delay = o.backoff
        for n in range(o.transient_retries + 1):
            try:
                call = attempt()
            except (Transient, CallTimeout) as exc:
                if n == o.transient_retries:
                    kind = "Timeout" if isinstance(exc, CallTimeout) else exc.kind
                    raise self.fail(f"{kind} after {n + 1} tries: {exc}") from None
                wait = getattr(exc, "retry_after", None)
                time.sleep(min(30.0, wait if wait is not None else delay * (0.5 + random.random())))
                delay *= 2
                continue
            call.transient_retries = n
            return call
        raise AssertionError("unreachable")

    # --- chat completions through litellm

    def chat(self, messages: list[dict], params: dict, local: bool = False) -> Call:
        return self.retrying(lambda: self._chat_once(messages, params, local))

    def _chat_once(self, messages: list[dict], params: dict, local: bool) -> Call:
        litellm = litellm_module()
        o = self.o
        kwargs: dict[str, Any] = dict(params, model=o.model, messages=messages, timeout=o.timeout,
                                      drop_params=True, num_retries=0, max_retries=0)
        if o.api_base:
            kwargs["api_base"] = o.api_base
        if o.api_version:
            kwargs["api_version"] = o.api_version
        secret = self.secret()
        if secret:
            kwargs["api_key"] = secret
        cancel = None
        if o.model.startswith("openai/") and o.api_base:
            import httpx
            import openai

            http = httpx.Client(timeout=o.timeout)
            kwargs["client"] = openai.OpenAI(api_key=secret or os.environ.get("OPENAI_API_KEY") or "none",
                                             base_url=o.api_base, http_client=http, max_retries=0)
            cancel = http.close
        transient = (litellm.RateLimitError, litellm.Timeout, litellm.APIConnectionError,
                     litellm.InternalServerError, litellm.ServiceUnavailableError, litellm.BadGatewayError)
        started = time.perf_counter()
        try:
            if local:  # in process: llama.cpp's abort callback holds the deadline (local.py)
                response = litellm.completion(**kwargs)
            else:
                response = with_deadline(lambda: litellm.completion(**kwargs), o.timeout, cancel)
        except CallTimeout:
            raise
        except Exception as exc:
            if local and "stopped at the deadline" in str(exc):
                raise CallTimeout(f"the local model was stopped at the {o.timeout:g} s deadline") from None
            self._raise(exc, litellm, transient)
        finally:
            if cancel is not None:
                cancel()
        seconds = time.perf_counter() - started
        text = response.choices[0].message.content or ""
        usage = getattr(response, "usage", None)
        try:
            cost = float(litellm.completion_cost(completion_response=response))
        except Exception:
            cost = None
        return Call(
            text=self.scrub(text[: MAX_TEXT + 1]),
            prompt_tokens=getattr(usage, "prompt_tokens", 0) or 0,
            completion_tokens=getattr(usage, "completion_tokens", 0) or 0,
            cost=cost,
            seconds=seconds,
        )

    def _raise(self, exc: Exception, litellm, transient: tuple) -> typing.NoReturn:
        if isinstance(exc, transient):
            raise Transient(type(exc).__name__, self.scrub(str(exc))[:300], _retry_after(exc)) from None
        if isinstance(exc, litellm.AuthenticationError):
            raise self.fail(f"authentication failed (check the key variable): {exc}") from None
        raise self.fail(f"{type(exc).__name__}: {exc}") from None  # BadRequestError, NotFoundError, ...

    # --- the prompt's log-probabilities from a completions endpoint

    def logprobs(self, prompt: str, scored: int) -> tuple[list[float], int]:
        """The log-probabilities of the tokens of the last ``scored`` characters of ``prompt``
        given what comes before, and the prompt's token count, from ``api_base``/completions
        (``echo`` + ``logprobs``)."""
        box: dict[str, Any] = {}

        def attempt() -> Call:
            box["out"] = self._logprobs_once(prompt, scored)
            return Call(text="")

        self.retrying(attempt)
        return box["out"]

    def _logprobs_once(self, prompt: str, scored: int) -> tuple[list[float], int]:
        import httpx

        o = self.o
        if not o.api_base:
            raise self.fail("scoring over HTTP needs api_base (an OpenAI-compatible server with /completions)")
        name = o.model.split("/", 1)[1] if "/" in o.model else o.model
        body = {"model": name, "prompt": prompt, "max_tokens": 1, "temperature": 0.0, "echo": True, "logprobs": 1}
        headers = {"content-type": "application/json"}
        secret = self.secret() or os.environ.get("OPENAI_API_KEY")
        if secret:
            headers["authorization"] = f"Bearer {secret}"
        deadline = time.monotonic() + o.timeout
        url = o.api_base.rstrip("/") + "/completions"
        try:
            with httpx.Client(timeout=o.timeout) as client:
                with client.stream("POST", url, json=body, headers=headers) as response:
                    data = bytearray()
                    for chunk in response.iter_bytes():
                        data += chunk
                        if time.monotonic() > deadline:
                            raise CallTimeout(f"no complete answer within the {o.timeout:g} s deadline")
                        if len(data) > MAX_BODY:
                            raise self.fail(f"the server's answer is larger than {MAX_BODY} bytes")
                    status = response.status_code
                    retry_after = response.headers.get("retry-after")
        except httpx.TimeoutException as exc:
            raise CallTimeout(f"{type(exc).__name__}: no answer within {o.timeout:g} s") from None
        except httpx.HTTPError as exc:
            raise Transient(type(exc).__name__, self.scrub(str(exc))[:300]) from None
        text = self.scrub(data.decode("utf-8", "replace"))
        if status == 429 or status >= 500:
            raise Transient(f"HTTP {status}", text[:200], _float(retry_after))
        if status != 200:
            raise self.fail(f"HTTP {status} from {url}: {text[:200]}")
        try:
            choice = json.loads(text)["choices"][0]
            return _prompt_logprobs(choice, prompt, scored)
        except (ValueError, KeyError, IndexError, TypeError, AttributeError) as exc:
            raise self.fail(f"the server returned no log-probabilities of the prompt (completions with echo "
                            f"and logprobs: {exc}); use mode: generate with this server") from None


def _prompt_logprobs(choice: dict, prompt: str, scored: int) -> tuple[list[float], int]:
    """The echoed log-probabilities of the prompt's last ``scored`` characters. Offsets are
    counted back from the prompt's end, where the completion starts: servers count them in
    their own detokenised text, which may lack a leading special token."""
    lp = choice["logprobs"]
    values, offsets, tokens = lp["token_logprobs"], lp["text_offset"], lp.get("tokens")
    if not isinstance(values, list) or not isinstance(offsets, list) or len(values) != len(offsets) or not values:
        raise TypeError("token_logprobs and text_offset are missing or differ")
    full = choice.get("text")
    completion = len(full) - len(prompt) if isinstance(full, str) and full.startswith(prompt) else 0
    if isinstance(tokens, list) and len(tokens) == len(offsets) and all(isinstance(t, str) for t in tokens):
        end = offsets[-1] + len(tokens[-1]) - completion  # the prompt's end, in the server's offsets
    else:
        end = len(prompt)
    start = end - scored
    out = []
    for value, offset in zip(values, offsets):
        if start <= offset < end:
            if not isinstance(value, (int, float)):
                raise TypeError(f"no log-probability for the prompt token at offset {offset}")
            out.append(float(value))
    if not out:
        raise ValueError("the log-probabilities do not cover the scored text (was echo ignored?)")
    return out, sum(1 for offset in offsets if offset < end)


def _float(value: Any) -> float | None:
    try:
        return float(value) if value is not None else None
    except (TypeError, ValueError):
        return None


def _retry_after(exc: Exception) -> float | None:
    response = getattr(exc, "response", None)
    headers = getattr(response, "headers", None) or {}
    try:
        return _float(headers.get("retry-after"))
    except Exception:
        return None
