"""The ``fast-downward`` planner: Fast Downward as bundled by up-fast-downward.

FD's own driver runs on the PDDL text itself (so it plans any PDDL that FD accepts, also
what unified-planning's reader would refuse), in a temporary folder, with the time limit
given to FD (``--overall-time-limit``) and enforced from outside: the whole process group
is killed at the limit plus a grace period. Anytime configurations write ``sas_plan.1``,
``sas_plan.2``...; the best plan found when the time is up is the result. Every plan is
replayed by :mod:`aa_framework.planning`, which recomputes its cost; an invalid plan is an
error, never a result.

Options::

    planner: {plugin: fast-downward, config: seq-sat-fd-autotune-1, time_limit: 30}
    planner: {plugin: fast-downward, search: "astar(blind())", optimal: true}

``config`` is any FD alias or portfolio (the paper's ``seq-sat-fd-autotune-1``,
``seq-sat-fd-autotune-2``, ``seq-sat-lama-2011``; also ``lama-first``, ``seq-opt-lmcut``...),
or one of this plugin's own one-shot configurations (:data:`CONFIGS`: ``lama-cost-first``);
``search`` a raw search string instead.
"""

from __future__ import annotations

import atexit
import functools
import importlib.util
import json
import math
import os
import re
import select
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from aa_framework import PlanningProblem, PlanResult, PlanStatus, hookimpl
from aa_framework.planning import package_folder, EngineRun, compile_soft_goals, finish, kill_group, limit_seconds, parse_plan, run_engine

ENGINE = "fast-downward"
DEFAULT_ALIAS = "seq-sat-lama-2011"
GRACE = 1.5  # seconds past the limit before the process group is killed

# One-shot configurations of this plugin, by name, beside FD's aliases. ``lama-cost-first`` is
# LAMA 2011's first cost-sensitive iteration run on its own: lazy weighted A* (w = 5) on the FF
# and landmark-sum heuristics with costs + 1 and preferred operators. ``lama-first`` (FD's
# alias) is LAMA's unit-cost first iteration, fast but blind to action costs; this one plans
# for cost and stops at its first plan (docs/performance.md has the figures).
_LAMA_PLUSONE = ("let(hlm, eval_modify_costs(landmark_sum(lm_reasonable_orders_hps(lm_rhw()),pref=true),"
                 "cost_type=plusone),let(hff, eval_modify_costs(ff(),cost_type=plusone),")
CONFIGS = {
    "lama-cost-first": _LAMA_PLUSONE + "lazy_wastar([hff,hlm],preferred=[hff,hlm],w=5)))",
}
# With ``fallback: auto``: the cost-aware search can get lost on very large goals (all 34
# household tasks at once) where the unit-cost one finds a plan in a second.
FALLBACKS = {"lama-cost-first": "lama-first"}

# https://www.fast-downward.org/ExitCodes
_UNSOLVABLE = {10: "proven unsolvable (translator)", 11: "proven unsolvable (search)",
               12: "search space exhausted without a plan (incomplete search, not a proof)"}
_TIMEOUT = {21: "translator out of time", 23: "search out of time", 24: "search out of memory and time",
            232: "CPU time limit (SIGXCPU)", -24: "CPU time limit (SIGXCPU)"}
_ERRORS = {20: "translator out of memory", 22: "search out of memory", 30: "translator critical error",
           31: "translator input error (PDDL Fast Downward cannot read)", 32: "search critical error",
           33: "search input error", 34: "feature not supported by this configuration",
           35: "driver critical error", 36: "driver input error", 37: "driver: unsupported"}


@functools.lru_cache(maxsize=1)
def downward() -> Path:
    """The bundled ``fast-downward.py`` driver (as up_fast_downward locates it)."""
    path = package_folder("up_fast_downward") / "downward" / "fast-downward.py"
    if not path.is_file():
        raise FileNotFoundError(f"up-fast-downward ships no driver at {path}")
    return path


@functools.lru_cache(maxsize=1)
def aliases() -> list[str]:
    """FD's aliases and portfolios, read from the bundled driver."""
    driver = downward().parent / "driver"
    names = re.findall(r'ALIASES\["([^"]+)"\]', (driver / "aliases.py").read_text())
    names += [p.stem.replace("_", "-") for p in (driver / "portfolios").glob("*.py")]
    return sorted(set(names))


@functools.lru_cache(maxsize=1)
def _driver_aliases():
    """The bundled driver's ``aliases`` module (FD's own table of aliases and portfolios),
    loaded under a private package name so that nothing else of the driver is imported."""
    folder = downward().parent / "driver"
    name = "_aa_fd_driver"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, folder / "__init__.py", submodule_search_locations=[str(folder)])
        package = importlib.util.module_from_spec(spec)
        sys.modules[name] = package
        spec.loader.exec_module(package)
    return importlib.import_module(f"{name}.aliases")


def search_options(alias: str) -> list[str] | None:
    """The search binary's options of an FD alias, as FD's driver passes them; None for a
    portfolio (which FD's driver runs itself)."""
    table = _driver_aliases()
    if alias in table.ALIASES:
        return [x.replace(" ", "").replace("\n", "") for x in table.ALIASES[alias]]
    if alias in table.PORTFOLIOS:
        return None
    raise KeyError(alias)


@functools.lru_cache(maxsize=1)
def search_binary() -> Path:
    path = downward().parent / "builds" / "release" / "bin" / "downward"
    if not path.is_file():
        raise FileNotFoundError(f"up-fast-downward ships no search binary at {path}")
    return path


def _memory_bytes(text: str | None) -> int | None:
    """FD's memory limit syntax: a number of bytes with an optional K, M or G suffix (binary)."""
    if not text:
        return None
    m = re.fullmatch(r"\s*(\d+)\s*([KMG]?)B?\s*", text, re.IGNORECASE)
    if not m:
        raise ValueError(f"memory limit {text!r}: want e.g. 4G, 512M")
    return int(m.group(1)) * 1024 ** " KMG".index((m.group(2) or " ").upper())


# ----------------------------------------------------------------------------- the warm translator

WORKER = Path(__file__).with_name("fast_downward_worker.py")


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
            code = 1
            try:
                os.dup2(to_child, 0)
                os.dup2(from_child, 1)
                os.dup2(errors.fileno(), 2)
                os.closerange(3, 65536)
                sys.stdin = open(0, "r", closefd=False)
                sys.stdout = open(1, "w", closefd=False)
                sys.stderr = open(2, "w", closefd=False)
                import importlib.util as iu

                spec = iu.spec_from_file_location("_aa_fd_worker", WORKER)
                module = iu.module_from_spec(spec)
                spec.loader.exec_module(module)
                module.main()
                code = 0
            except BaseException:
                import traceback

                traceback.print_exc()
            finally:
                os._exit(code)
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
            if not self._idle:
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


def translate(folder: Path, args: list[str], deadline: float, cpu_limit: int | None = None,
              memory_limit: int | None = None) -> Translation:
    """Run FD's translator on ``args`` in ``folder`` in a warm worker; its process group is
    killed when ``deadline`` (monotonic) passes."""
    start = time.monotonic()
    log = folder / "translate.log"
    worker = POOL.take()
    pid = pgid = None
    rc: int | None = None
    cpu = None
    try:
        # The job goes into the pipe at once: a worker still starting reads it when ready.
        worker.send({"cwd": str(folder), "args": args, "cpu": cpu_limit, "memory": memory_limit, "log": str(log)})
        if worker.start(deadline):
            msg = worker.read(deadline + 5.0)
            if msg is None or "pid" not in msg:
                raise WorkerGone(f"the translator worker did not start the job ({msg!r})")
            pid = pgid = msg["pid"]
            msg = worker.read(deadline)
            if msg is None:  # out of time: kill the job's whole group, the worker stays warm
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
            kill_group(pid)
        worker.proc.kill()
        worker.proc.wait()
        raise
    finally:
        if worker.proc.poll() is None:
            POOL.give(worker)
        else:
            worker.close()
    text = log.read_text(errors="replace") if log.is_file() else ""
    return Translation(rc, text, time.monotonic() - start, cpu, pgid)


class FastDownward:
    """Fast Downward (bundled by up-fast-downward): any alias, portfolio or search string."""

    FEATURES = {"STRIPS": True, "typing": True, "negative preconditions": True, "disjunctive preconditions": True,
                "conditional effects": True, "action costs": True, "soft goals": True, "numeric fluents": False}

    class Options(BaseModel):
        model_config = ConfigDict(extra="forbid")

        config: str | None = Field(
            None, description=f"An FD alias or portfolio (default {DEFAULT_ALIAS}); see `fast-downward.py --show-aliases`."
        )
        search: str | None = Field(None, description="A raw FD search string, instead of an alias.")
        translate_options: list[str] = Field(default_factory=list, description="Extra options for FD's translator.")
        memory_limit: str | None = Field(None, description="FD's --overall-memory-limit, e.g. '4G'.")
        optimal: bool | None = Field(
            None, description="Whether a completed search proves optimality (default: aliases named seq-opt-*)."
        )
        fallback: str | None = Field(
            "auto",
            description="A configuration that gets the rest of the time limit when this one finds no plan "
            "within `fallback_after` of it ('auto': lama-first after lama-cost-first, none otherwise; null: none).",
        )
        fallback_after: float = Field(0.5, gt=0, lt=1, description="Share of the time limit before the fallback.")
        driver: bool = Field(
            False, description="Run FD's own driver (fast-downward.py) for every call, instead of its translator "
            "in a warm worker process and the search binary directly (same results; slower by the driver's start-up).",
        )

        @field_validator("config")
        @classmethod
        def _known_alias(cls, value: str | None) -> str | None:
            if value is not None and value not in aliases() and value not in CONFIGS:
                known = ", ".join(sorted([*aliases(), *CONFIGS]))
                raise ValueError(f"unknown Fast Downward alias {value!r} (known: {known})")
            return value

        @field_validator("memory_limit")
        @classmethod
        def _memory(cls, value: str | None) -> str | None:
            _memory_bytes(value)
            return value

        @field_validator("fallback")
        @classmethod
        def _known_fallback(cls, value: str | None) -> str | None:
            if value not in (None, "auto") and value not in aliases() and value not in CONFIGS:
                raise ValueError(f"unknown Fast Downward alias {value!r} for fallback")
            return value

        @model_validator(mode="after")
        def _one_of(self) -> "FastDownward.Options":
            if self.config and self.search:
                raise ValueError("give either config (an alias) or search (a search string), not both")
            return self

    @property
    def fallback(self) -> "FastDownward | None":
        """The planner that gets the rest of the time when this configuration finds nothing."""
        o = self.options
        name = FALLBACKS.get(self.configuration) if o.fallback == "auto" and not o.search else o.fallback
        if not name or name == "auto" or name == self.configuration:
            return None
        return FastDownward(o.model_copy(update={"config": name, "search": None, "fallback": None}))

    def __init__(self, options: Options | None = None):
        self.options = options or self.Options()
        self.last_run = None  # the last EngineRun (with plan arrival times), for benchmarks
        if not self.options.driver:
            POOL.warm()  # the translator worker starts while the caller prepares the problem

    def versions(self) -> dict:
        """What it runs on (recorded in the results folder's run.json and summary)."""
        return {"engines": {n: metadata.version(n) for n in ("unified-planning", "up-fast-downward")}}

    @property
    def configuration(self) -> str:
        o = self.options
        return o.search if o.search else (o.config or DEFAULT_ALIAS)

    @property
    def optimal(self) -> bool:
        if self.options.optimal is not None:
            return self.options.optimal
        return not self.options.search and self.configuration.startswith("seq-opt")

    def command(self, domain: str, problem: str, time_limit: float) -> list[str]:
        o = self.options
        # FD's driver floors the translator's share of the limit: below 2 s it would get none.
        # Short limits are enforced from outside (run_engine) instead.
        fd_limit = max(2, limit_seconds(time_limit))
        cmd = [sys.executable, str(downward()), "--overall-time-limit", f"{fd_limit}s"]
        if o.memory_limit:
            cmd += ["--overall-memory-limit", o.memory_limit]
        cmd += ["--plan-file", "sas_plan"]
        search = o.search or CONFIGS.get(self.configuration)
        if not search:
            cmd += ["--alias", self.configuration]
        cmd += [domain, problem]
        if o.translate_options:
            cmd += ["--translate-options", *o.translate_options]
        if search:
            cmd += (["--search-options"] if o.translate_options else []) + ["--search", search]
        return cmd

    def solve(self, problem: PlanningProblem, time_limit: float) -> PlanResult:
        """Plan ``problem`` within ``time_limit`` seconds; with a fallback configuration, this
        one gets ``fallback_after`` of the limit and, if it finds no plan, the fallback the rest."""
        backup = self.fallback
        if backup is None:
            return self._solve(problem, time_limit)
        start = time.monotonic()
        first = self._solve(problem, time_limit * self.options.fallback_after)
        if first.status != PlanStatus.TIMEOUT:
            return first
        rest = max(time_limit - (time.monotonic() - start), 1.0)
        result = backup._solve(problem, rest)
        self.last_run = backup.last_run
        result.planning_time = time.monotonic() - start
        result.message = "; ".join(m for m in (first.message, f"fell back to {backup.configuration}", result.message) if m)
        return result

    def _solve(self, problem: PlanningProblem, time_limit: float) -> PlanResult:
        start = time.monotonic()
        compiled = compile_soft_goals(problem, integer_costs=True)
        cmd = self.command("domain.pddl", "problem.pddl", time_limit)
        with tempfile.TemporaryDirectory(prefix="aa-fd-") as tmp:
            folder = Path(tmp)
            (folder / "domain.pddl").write_text(compiled.problem.domain)
            (folder / "problem.pddl").write_text(compiled.problem.problem)
            if self.options.driver:
                run = run_engine(cmd, folder, time_limit, grace=GRACE, watch="sas_plan*", enough=_has_plan(folder))
            else:
                run = self._run(folder, start, time_limit)
            self.last_run = run
            plans = [parse_plan(text) for text in _plan_texts(folder)]
        shown = ["fast-downward.py", *cmd[2:]]  # as a user would type it (files: the problem's PDDL)
        rc = run.returncode
        name = f"{ENGINE} ({self.configuration})" if not self.options.search else ENGINE
        if plans:
            proven = self.optimal and rc == 0
            note = None
            if run.killed:
                note = f"{name}: stopped at the time limit ({time_limit:g} s); best of {len(plans)} plan(s)"
            status = PlanStatus.SOLVED_OPTIMALLY if proven else PlanStatus.SOLVED
        elif run.killed or rc in _TIMEOUT:
            status = PlanStatus.TIMEOUT
            why = _TIMEOUT.get(rc, "killed at the time limit") if rc is not None else "killed at the time limit"
            note = f"{name}: no plan within {time_limit:g} s ({why})"
        elif rc in _UNSOLVABLE:
            status = PlanStatus.UNSOLVABLE
            note = f"{name}: {_UNSOLVABLE[rc]}"
        else:
            status = PlanStatus.ERROR
            why = _ERRORS.get(rc, f"exit status {rc}")
            note = f"{name}: {why}: {_last_error(run.log)}"
        result = finish(compiled, plans, status, engine=ENGINE, configuration=self.configuration,
                        planning_time=0.0, log=run.log, command=shown, message=note)
        result.planning_time = time.monotonic() - start
        if result.solved:
            result.log = None
        return result

    def _run(self, folder: Path, start: float, time_limit: float) -> EngineRun:
        """Translate in a warm worker, then run the search binary on ``output.sas`` (FD's
        driver for a portfolio), as FD's driver would: the CPU limit the driver would set,
        and the whole time limit plus :data:`GRACE` enforced from outside on each part."""
        o = self.options
        memory = _memory_bytes(o.memory_limit)
        deadline = start + time_limit + GRACE
        args = ["domain.pddl", "problem.pddl", "--sas-file", "output.sas", *o.translate_options]
        tr = translate(folder, args, deadline, cpu_limit=limit_seconds(time_limit), memory_limit=memory)
        if tr.returncode != 0:
            return EngineRun(tr.returncode, tr.log, tr.wall, tr.returncode is None, cpu=tr.cpu)
        left = time_limit - (time.monotonic() - start)
        search = o.search or CONFIGS.get(self.configuration)
        options = ["--search", search] if search else search_options(self.configuration)
        if options is None:  # a portfolio: FD's driver runs its parts, on our translation
            fd_limit = max(1, math.ceil(left))
            cmd = [sys.executable, str(downward()), "--overall-time-limit", f"{fd_limit}s", "--plan-file", "sas_plan",
                   "--alias", self.configuration, "output.sas"]
            cpu = None
        else:
            cmd = [str(search_binary()), *options, "--internal-plan-file", "sas_plan"]
            cpu = max(1, math.ceil(left))
        run = run_engine(cmd, folder, max(left, 0.0), grace=GRACE, watch="sas_plan*", stdin=None if cpu is None else "output.sas",
                         cpu_limit=cpu, memory_limit=memory, enough=_has_plan(folder))
        run.log = tr.log + run.log
        run.wall = time.monotonic() - start
        run.cpu = (run.cpu or 0.0) + (tr.cpu or 0.0)
        run.arrivals = {k: v + tr.wall for k, v in run.arrivals.items()}
        return run


def _has_plan(folder: Path):
    return lambda: bool(_plan_texts(folder))


def _plan_texts(folder: Path) -> list[str]:
    """The complete plan files, oldest first (``sas_plan`` or ``sas_plan.1``, ``.2``...)."""
    files = [p for p in folder.glob("sas_plan*")]
    files.sort(key=lambda p: int(p.suffix[1:]) if p.suffix[1:].isdigit() else 0)
    texts = []
    for p in files:
        text = p.read_text(errors="replace")
        if "; cost =" in text:  # FD writes this trailer last: a plan cut off by a kill has none
            texts.append(text)
    return texts


def _last_error(log: str) -> str:
    lines = [ln.strip() for ln in log.splitlines() if ln.strip()]
    for ln in reversed(lines):
        if any(k in ln.lower() for k in ("error", "exception", "unsupported", "not supported", "undefined")):
            return ln[:300]
    return lines[-1][:300] if lines else "no output"


@hookimpl
def register_planners(register):
    register("fast-downward", FastDownward)
