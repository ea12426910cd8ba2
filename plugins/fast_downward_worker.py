"""FD's translator in a warm worker process: the ``fast-downward`` plugin's execution path.

**The worker** (:func:`main`; run as ``python fast_downward_worker.py``, or forked from a
single-threaded caller) imports FD's translator (the ``fast-downward.translate`` package,
the one FD's own driver runs) once, says ``ready``, then reads one JSON job per line::

    {"cwd": "/tmp/aa-fd-x", "args": ["domain.pddl", "problem.pddl", "--sas-file", "output.sas"],
     "cpu": 30, "memory": null, "log": "/tmp/aa-fd-x/translate.log"}

For each job it forks a child that runs the translator in ``cwd`` (in its own session, so
the caller can kill its whole process group; CPU time limited to ``cpu`` seconds and memory
to ``memory`` bytes as FD's driver limits them; output to ``log``), answers ``{"pid": PID}``
at once and ``{"rc": CODE, "cpu": SECONDS}`` when the child is gone, with FD's exit codes
(0, 20 out of memory, 21 out of time, 30 critical error, 31 input error; a negative code:
killed by that signal). A fresh child per job keeps the translator's module state from
leaking between problems, and a job that overruns is killed without losing the warm
worker. The worker ends when its stdin closes.

**The caller's side** (:data:`POOL`, :func:`translate`) keeps idle workers per process and
enforces the deadline from outside. **A head start** (:func:`translate_ahead`,
:func:`take_ahead`): ``aa plan`` sends its two files to a worker before it imports the
framework, and the plugin collects that translation when it would translate exactly those
texts with exactly those arguments; one nobody collects is killed at exit. Module-level imports are the standard library's only:
the worker must start fast.
"""

from __future__ import annotations

import atexit
import gc
import json
import os
import resource
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, NoReturn

TRANSLATE_OUT_OF_MEMORY, TRANSLATE_OUT_OF_TIME = 20, 21
GRACE = 1.5  # seconds past the limit before a translation (or search) and its process group are killed
TRANSLATE_ARGS = ["domain.pddl", "problem.pddl", "--sas-file", "output.sas"]  # FD's own, as its driver runs it
TRANSLATE_CRITICAL_ERROR, TRANSLATE_INPUT_ERROR = 30, 31


def _child(body: Callable[[], int]) -> NoReturn:
    """End a forked child with ``body()``'s exit code; a crash prints its traceback (to
    the child's stderr) and exits with FD's critical-error code. Never returns."""
    code = TRANSLATE_CRITICAL_ERROR
    try:
        code = body()
    except BaseException:
        import traceback

        traceback.print_exc()
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)


def _translate(job: dict) -> int:
    """In the forked child: run the translator on ``job``; FD's exit code."""
    os.setsid()
    log = os.open(job["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.dup2(log, 1)
    os.dup2(log, 2)
    os.chdir(job["cwd"])
    cpu = job.get("cpu")
    if cpu:
        resource.setrlimit(resource.RLIMIT_CPU, (int(cpu), int(cpu) + 1))
    if job.get("memory"):
        resource.setrlimit(resource.RLIMIT_AS, (int(job["memory"]), int(job["memory"])))
    signal.signal(signal.SIGXCPU, lambda *_: os._exit(TRANSLATE_OUT_OF_TIME))
    # The translator makes many objects and few cycles: collecting less often takes
    # about a tenth off its time (gc.freeze: the worker's imports are never scanned).
    gc.freeze()
    gc.set_threshold(50_000, 20, 20)
    from fast_downward.translate import pddl_parser
    from fast_downward.translate.main import main as translator
    from fast_downward.translate.options import set_options

    emergency = b"x" * 10**7  # as FD's translator: room to report running out of memory
    try:
        set_options(list(job["args"]))
        translator()
        return 0
    except MemoryError:
        del emergency
        print("Translator ran out of memory")
        return TRANSLATE_OUT_OF_MEMORY
    except pddl_parser.ParseError as exc:
        print(exc)
        return TRANSLATE_INPUT_ERROR
    except SystemExit as exc:
        if isinstance(exc.code, int):
            return exc.code
        if exc.code is not None:
            print(exc.code)
        return 0 if exc.code is None else TRANSLATE_CRITICAL_ERROR


def _say(message: dict) -> None:
    sys.stdout.write(json.dumps(message) + "\n")
    sys.stdout.flush()


def main() -> None:
    # Import everything the translator needs now, once: that is the point of the worker.
    from fast_downward.translate import main as _translator  # noqa: F401
    from fast_downward.translate import options as _options  # noqa: F401

    gc.collect()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the caller's to handle; it closes our stdin
    _say({"ready": os.getpid()})
    for line in sys.stdin:
        if not line.strip():
            continue
        job = json.loads(line)
        sys.stdout.flush()
        pid = os.fork()
        if pid == 0:
            signal.signal(signal.SIGINT, signal.SIG_DFL)
            _child(lambda: _translate(job))
        _say({"pid": pid})
        _, status, usage = os.wait4(pid, 0)
        _say({"rc": os.waitstatus_to_exitcode(status), "cpu": round(usage.ru_utime + usage.ru_stime, 4)})


# ----------------------------------------------------------------------------- the caller's side

WORKER = Path(__file__)


class WorkerGone(Exception):
    """The translator worker ended or broke its protocol."""


class _Worker:
    """One warm translator process (plugins/fast_downward_worker.py) and its JSON-lines pipe."""

    def __init__(self):
        self.errors = tempfile.TemporaryFile()
        if _one_thread():
            self.proc = _Forked(self.errors)
        else:
            self.proc = subprocess.Popen([sys.executable, "-S", "-P", str(WORKER)], stdin=subprocess.PIPE,
                                         stdout=subprocess.PIPE, stderr=self.errors, env=_worker_env())
        self.owner = os.getpid()
        self.ready = False
        self._buffer = b""

    def read(self, deadline: float) -> dict | None:
        """The next message, or None when ``deadline`` (monotonic) passes first."""
        fd = self.proc.stdout.fileno()
        while b"\n" not in self._buffer:
            left = deadline - time.monotonic()
            if left <= 0:
                return None
            if not select.select([fd], [], [], left)[0]:
                return None
            chunk = os.read(fd, 65536)
            if not chunk:
                self.errors.seek(0)
                why = self.errors.read().decode(errors="replace").strip().splitlines()[-1:] or ["no output"]
                raise WorkerGone(f"the translator worker ended ({why[0][:300]})")
            self._buffer += chunk
        line, self._buffer = self._buffer.split(b"\n", 1)
        return json.loads(line)

    def start(self, deadline: float) -> bool:
        if not self.ready:
            msg = self.read(deadline)
            if msg is None:
                return False
            self.ready = "ready" in msg
            if not self.ready:
                raise WorkerGone(f"the translator worker said {msg!r} instead of ready")
        return True

    def send(self, job: dict) -> None:
        try:
            self.proc.stdin.write((json.dumps(job) + "\n").encode())
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError) as exc:
            raise WorkerGone(f"the translator worker is gone ({exc})") from None

    def alive(self) -> bool:
        return self.owner == os.getpid() and self.proc.poll() is None

    def close(self) -> None:
        """End the worker (idle: it has no job, nothing is lost) and reap it."""
        if self.owner != os.getpid():
            return  # inherited through fork: the parent's to close
        self.proc.kill()
        self.proc.wait()
        for f in (self.proc.stdin, self.proc.stdout, self.errors):
            try:
                f.close()
            except OSError:
                pass


def _one_thread() -> bool:
    """Whether this process runs one thread (native ones counted): then it may fork."""
    try:
        return len(os.listdir("/proc/self/task")) == 1
    except OSError:
        return False


class _Forked:
    """The worker as a fork of this process, when it runs a single thread (``aa plan``, an
    episode before its language model starts threads): it has Python and the standard
    library loaded already, so it is ready in the time the translator's import takes,
    against a new interpreter's start-up besides. It offers what :class:`_Worker` uses of a
    ``Popen``."""

    def __init__(self, errors):
        to_child, self._in = os.pipe()
        self._out, from_child = os.pipe()
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:  # the worker: never returns into the caller's code
            def serve() -> int:
                os.dup2(to_child, 0)
                os.dup2(from_child, 1)
                os.dup2(errors.fileno(), 2)
                os.closerange(3, 65536)
                sys.stdin = open(0, "r", closefd=False)
                sys.stdout = open(1, "w", closefd=False)
                sys.stderr = open(2, "w", closefd=False)
                main()
                return 0

            _child(serve)
        os.close(to_child)
        os.close(from_child)
        self.pid = pid
        self.stdin = open(self._in, "wb", buffering=0)
        self.stdout = open(self._out, "rb", buffering=0)
        self.returncode: int | None = None

    def poll(self) -> int | None:
        if self.returncode is None:
            done, status = os.waitpid(self.pid, os.WNOHANG)
            if done:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        if self.returncode is None:
            _, status = os.waitpid(self.pid, 0)
            self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def kill(self) -> None:
        if self.returncode is None:
            try:
                os.kill(self.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def _worker_env() -> dict[str, str]:
    """The worker's environment: ours, with the folder of the ``fast_downward`` package on
    the path (``-S`` skips site-packages for a faster start; ``-P`` keeps this plugin folder, whose
    fast_downward.py would shadow the package, off the path)."""
    from aa_framework.planning import package_folder

    env = dict(os.environ)
    top = str(package_folder("fast_downward.translate").parents[1])
    env["PYTHONPATH"] = os.pathsep.join(p for p in (top, env.get("PYTHONPATH")) if p)
    return env


class TranslatorPool:
    """Warm translator workers of this process, reused across calls (one per concurrent call)."""

    def __init__(self):
        self._idle: list[_Worker] = []
        self._lock = threading.Lock()

    def _mine(self) -> None:
        self._idle = [w for w in self._idle if w.alive()]  # after a fork: start afresh

    def warm(self) -> None:
        """Start a worker now (if none is idle), so it is ready by the first call."""
        with self._lock:
            self._mine()
            if not self._idle and not _AHEAD:  # a worker translating ahead comes back when taken
                self._idle.append(_Worker())

    def take(self) -> _Worker:
        with self._lock:
            self._mine()
            return self._idle.pop() if self._idle else _Worker()

    def give(self, worker: _Worker) -> None:
        with self._lock:
            if worker.alive():
                self._idle.append(worker)
            else:
                worker.close()

    def close(self) -> None:
        with self._lock:
            workers, self._idle = self._idle, []
        for w in workers:
            w.close()


POOL = TranslatorPool()
atexit.register(POOL.close)


@dataclass
class Translation:
    returncode: int | None  # None: killed at the limit
    log: str
    wall: float
    cpu: float | None = None  # the translator's CPU seconds
    pgid: int | None = None  # the translator's process group (gone when translate returns)
    reused: bool = False  # written from a kept translation (plugins/fast_downward_sas.py), not translated


def _send(folder: Path, args: list[str], cpu_limit: int | None, memory_limit: int | None) -> _Worker:
    """A worker with the job of translating ``args`` in ``folder`` in its pipe (a worker still
    starting reads it when ready)."""
    worker = POOL.take()
    try:
        worker.send({"cwd": str(folder), "args": args, "cpu": cpu_limit, "memory": memory_limit,
                     "log": str(folder / "translate.log")})
    except BaseException:
        worker.close()
        raise
    return worker


def _wait(worker: _Worker, folder: Path, deadline: float, start: float) -> Translation:
    """The job sent to ``worker`` (:func:`_send`), seen to its end; its process group is
    killed when ``deadline`` (monotonic) passes."""
    pid = pgid = None
    rc: int | None = None
    cpu = None
    try:
        if worker.start(deadline):
            msg = worker.read(deadline + 5.0)
            if msg is None or "pid" not in msg:
                raise WorkerGone(f"the translator worker did not start the job ({msg!r})")
            pid = pgid = msg["pid"]
            msg = worker.read(deadline)
            if msg is None:  # out of time: kill the job's whole group, the worker stays warm
                from aa_framework.planning import kill_group

                kill_group(pid)
                msg = worker.read(time.monotonic() + 5.0)
                pid = None
                if msg is None:
                    raise WorkerGone("the translator worker did not reap a killed job")
            else:
                rc, cpu = msg["rc"], msg.get("cpu")
                pid = None
        else:  # the worker did not even start in time
            worker.proc.kill()
    except BaseException:
        if pid is not None:
            from aa_framework.planning import kill_group

            kill_group(pid)
        worker.proc.kill()
        worker.proc.wait()
        raise
    finally:
        if worker.proc.poll() is None:
            POOL.give(worker)
        else:
            worker.close()
    log = folder / "translate.log"
    text = log.read_text(errors="replace") if log.is_file() else ""
    return Translation(rc, text, time.monotonic() - start, cpu, pgid)


def translate(folder: Path, args: list[str], deadline: float, cpu_limit: int | None = None,
              memory_limit: int | None = None) -> Translation:
    """Run FD's translator on ``args`` in ``folder`` in a warm worker; its process group is
    killed when ``deadline`` (monotonic) passes."""
    start = time.monotonic()
    return _wait(_send(folder, args, cpu_limit, memory_limit), folder, deadline, start)


# ----------------------------------------------------------------------------- a head start

# ``aa plan`` starts the translation of its two files before it imports the framework (about
# 0.2 s of imports, in which FD's translator runs on the other core); the plugin takes it
# when it is asked to translate exactly those texts with exactly those arguments, and any
# translation not taken is killed at exit.


@dataclass
class _Ahead:
    worker: _Worker
    folder: Path
    start: float
    deadline: float


_AHEAD: dict[tuple, _Ahead] = {}


def translate_ahead(domain: str, problem: str, time_limit: float) -> None:
    """Start FD's translator now on ``domain`` and ``problem`` (PDDL texts, written as
    ``domain.pddl`` and ``problem.pddl`` in a folder of its own) with FD's own options
    (:data:`TRANSLATE_ARGS`), the CPU limit FD's driver would set for ``time_limit`` and a
    deadline of ``time_limit`` + :data:`GRACE` from now, for :func:`take_ahead` to collect."""
    from aa_framework.limits import limit_seconds

    start = time.monotonic()
    folder = None
    try:  # only a head start: whatever fails here (no fork, no disk), the call translates as usual
        folder = Path(tempfile.mkdtemp(prefix="aa-fd-ahead-"))
        (folder / "domain.pddl").write_text(domain)
        (folder / "problem.pddl").write_text(problem)
        worker = _send(folder, TRANSLATE_ARGS, limit_seconds(time_limit), None)
    except Exception:
        if folder is not None:
            _remove(folder)
        return
    _AHEAD[(domain, problem, tuple(TRANSLATE_ARGS))] = _Ahead(worker, folder, start, start + time_limit + GRACE)


def take_ahead(domain: str, problem: str, args: list[str], into: Path, deadline: float,
               memory_limit: int | None = None) -> Translation | None:
    """The translation started by :func:`translate_ahead` for these texts and arguments, seen
    to its end (by ``deadline`` at the latest) with ``output.sas`` copied into ``into``; None
    when there is none (or its worker is gone: translate as usual)."""
    ahead = _AHEAD.pop((domain, problem, tuple(args)), None) if memory_limit is None else None
    if ahead is None:
        return None
    try:
        tr = _wait(ahead.worker, ahead.folder, min(deadline, ahead.deadline), ahead.start)
        if tr.returncode == 0:
            (into / "output.sas").write_bytes((ahead.folder / "output.sas").read_bytes())
        tr.log = "[aa] translated while aa plan started (a head start)\n" + tr.log
        return tr
    except (WorkerGone, OSError):
        return None
    finally:
        _remove(ahead.folder)


def _remove(folder: Path) -> None:
    import shutil

    shutil.rmtree(folder, ignore_errors=True)


def _drop_ahead() -> list[int]:
    """Kill the translations started ahead that nobody took (bad input, another planner path);
    the process groups killed."""
    killed = []
    while _AHEAD:
        _, ahead = _AHEAD.popitem()
        try:
            if ahead.worker.start(time.monotonic() + 2.0):
                msg = ahead.worker.read(time.monotonic() + 2.0)
                if msg and "pid" in msg:
                    from aa_framework.planning import kill_group  # loaded already: aa plan imported it

                    kill_group(msg["pid"])
                    killed.append(msg["pid"])
        except (WorkerGone, OSError, ValueError):
            pass
        ahead.worker.close()
        _remove(ahead.folder)
    return killed


atexit.register(_drop_ahead)


if __name__ == "__main__":
    main()
