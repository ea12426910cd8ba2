"""A small scripted OpenAI-compatible chat server for the llm anticipator's tests.

``ScriptedServer(script)`` listens on 127.0.0.1 at a random port in a thread. ``script``
is a list of replies used in turn (the last one repeats) or a function of the request
body returning a reply. A reply is a dict: ``content`` (the assistant's text), ``status``
(HTTP status, default 200), ``delay`` (seconds before answering; a hanging server is a
long delay), ``trickle`` (seconds between the bytes of the answer: a server that keeps
the connection alive without ever finishing in time), ``headers``, ``body`` (a raw JSON
body instead of a completion) and ``raw`` (bytes sent as the body, as they are).

The server records every request (body, headers, start and end time), so tests can
count calls, see what was sent, and check that requests overlapped.
"""

from __future__ import annotations

import json
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any, Callable

from aa_framework import Task, TaskLibrary

Reply = dict[str, Any]


def completion(content: str, model: str = "scripted") -> dict:
    return {
        "id": "chatcmpl-test",
        "object": "chat.completion",
        "created": int(time.time()),
        "model": model,
        "choices": [{"index": 0, "message": {"role": "assistant", "content": content}, "finish_reason": "stop"}],
        "usage": {"prompt_tokens": 100, "completion_tokens": 10, "total_tokens": 110},
    }


class _Quiet(ThreadingHTTPServer):
    """A client that hung up (a test's timeout, a cancelled call) is part of the script, not
    an error to print in the middle of pytest's output."""

    def handle_error(self, request, client_address):
        if not isinstance(sys.exc_info()[1], ConnectionError):
            super().handle_error(request, client_address)


class ScriptedServer:
    def __init__(self, script: list[Reply] | Callable[[dict], Reply]):
        self.script = script
        self.requests: list[dict[str, Any]] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._active = 0
        self.max_active = 0
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.1"

            def log_message(self, *args):  # quiet
                pass

            def do_POST(self):
                length = int(self.headers.get("content-length") or 0)
                raw = self.rfile.read(length)
                try:
                    body = json.loads(raw or b"{}")
                except ValueError:
                    body = {}
                reply, record = server._reply(body, dict(self.headers))
                with server._lock:
                    server._active += 1
                    server.max_active = max(server.max_active, server._active)
                try:
                    if reply.get("delay"):
                        server._stop.wait(reply["delay"])
                    payload = reply.get("body") or (
                        completion(reply.get("content", "")) if reply.get("status", 200) == 200
                        else {"error": {"message": reply.get("message", "scripted error"), "type": "scripted"}}
                    )
                    data = reply["raw"] if "raw" in reply else json.dumps(payload).encode()
                    self.send_response(reply.get("status", 200))
                    self.send_header("content-type", "application/json")
                    self.send_header("content-length", str(len(data)))
                    for k, v in (reply.get("headers") or {}).items():
                        self.send_header(k, v)
                    self.end_headers()
                    if reply.get("trickle"):
                        for i in range(len(data)):
                            if server._stop.wait(reply["trickle"]):
                                break
                            self.wfile.write(data[i:i + 1])
                            self.wfile.flush()
                    else:
                        self.wfile.write(data)
                except (BrokenPipeError, ConnectionResetError):
                    pass
                finally:
                    record["end"] = time.perf_counter()
                    with server._lock:
                        server._active -= 1

        self.httpd = _Quiet(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.port = self.httpd.server_address[1]
        self.url = f"http://127.0.0.1:{self.port}/v1"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def _reply(self, body: dict, headers: dict) -> tuple[Reply, dict]:
        with self._lock:
            n = len(self.requests)
            record = {"body": body, "headers": headers, "start": time.perf_counter(), "end": None}
            self.requests.append(record)
        if callable(self.script):
            return self.script(body), record
        return self.script[min(n, len(self.script) - 1)], record

    @property
    def calls(self) -> int:
        return len(self.requests)

    def __enter__(self) -> "ScriptedServer":
        self.thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self.httpd.shutdown()
        self.httpd.server_close()


def echo_logprobs(prompt: str, logprob, model: str = "scripted") -> dict:
    """A completions answer that echoes ``prompt`` with a log-probability per "token" (here:
    each word with its leading space or line end), ``logprob(prompt_so_far, token)``, as
    llama.cpp's server and vLLM return it for ``echo: true, logprobs: N``."""
    import re

    tokens = re.findall(r"\s*\S+|\s+", prompt)
    offsets, values, at = [], [], 0
    for i, tok in enumerate(tokens):
        offsets.append(at)
        values.append(None if i == 0 else logprob(prompt[:at], tok))
        at += len(tok)
    tokens.append(" x")
    offsets.append(at)
    values.append(-1.0)
    return {
        "id": "cmpl-test", "object": "text_completion", "created": int(time.time()), "model": model,
        "choices": [{"index": 0, "text": prompt + " x", "finish_reason": "length",
                     "logprobs": {"tokens": tokens, "token_logprobs": values, "text_offset": offsets,
                                  "top_logprobs": None}}],
        "usage": {"prompt_tokens": len(tokens) - 1, "completion_tokens": 1, "total_tokens": len(tokens)},
    }


def user_text(body: dict) -> str:
    """The last user message of a chat request."""
    return [m["content"] for m in body.get("messages", []) if m.get("role") == "user"][-1]


def small_library() -> TaskLibrary:
    """Three activities of the paper's household (a library of the tests' own)."""
    acts = {
        "cooking": ["get_vegetable", "clean_vegetable", "cut_vegetable", "cook_vegetable", "serve_food"],
        "washing_dishes": ["collect_dirty_dishes", "load_dishwasher", "run_dishwasher", "put_away_dishes"],
        "gardening": ["cut_grass", "water_plants", "put_away_gardening_tools"],
    }
    tasks = [
        Task(id=tid, name=tid.replace("_", " ").capitalize(), activity=act, position=i, goal=[f"(done {tid})"])
        for act, ids in acts.items()
        for i, tid in enumerate(ids)
    ]
    tasks.append(Task(id="set_up_laptop", name="Set up the laptop", goal=["(done set_up_laptop)"], kind="context"))
    return TaskLibrary(tasks=tasks, activities=acts)
