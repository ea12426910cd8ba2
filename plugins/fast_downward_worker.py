"""A warm Fast Downward translator, for the ``fast-downward`` planner plugin.

Run as ``python fast_downward_worker.py``: it imports FD's translator (the
``fast-downward.translate`` package, the one FD's own driver runs) once, says ``ready``, then
reads one JSON job per line on stdin::

    {"cwd": "/tmp/aa-fd-x", "args": ["domain.pddl", "problem.pddl", "--sas-file", "output.sas"],
     "cpu": 30, "memory": null, "log": "/tmp/aa-fd-x/translate.log"}

For each job it forks a child that runs the translator in ``cwd`` (its own session, so the
caller can kill its whole process group; CPU time limited to ``cpu`` seconds and memory to
``memory`` bytes as FD's driver limits them; output to ``log``), answers ``{"pid": PID}`` at once and ``{"rc": CODE, "cpu": SECONDS}`` when
the child is gone, with FD's exit codes (0, 20 out of memory, 21 out of time, 30 critical
error, 31 input error; a negative code: killed by that signal). A fresh child per job keeps
the translator's module state from leaking between problems, and a job that overruns is
killed without losing the warm worker. The worker ends when its stdin closes.

Standard library only (besides the translator): it must start fast.
"""

from __future__ import annotations

import gc
import json
import os
import resource
import signal
import sys

TRANSLATE_OUT_OF_MEMORY, TRANSLATE_OUT_OF_TIME = 20, 21
TRANSLATE_CRITICAL_ERROR, TRANSLATE_INPUT_ERROR = 30, 31


def _translate(job: dict) -> int:
    """The forked child: translate, then leave with FD's exit code (never returns)."""
    os.setsid()
    log = os.open(job["log"], os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    null = os.open(os.devnull, os.O_RDONLY)
    os.dup2(null, 0)
    os.dup2(log, 1)
    os.dup2(log, 2)
    code = TRANSLATE_CRITICAL_ERROR
    try:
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
        from fast_downward.translate.main import main
        from fast_downward.translate.options import set_options

        try:
            set_options(list(job["args"]))
            emergency = b"x" * 10**7  # as FD's translator: room to report running out of memory
            main()
            code = 0
        except MemoryError:
            del emergency
            print("Translator ran out of memory")
            code = TRANSLATE_OUT_OF_MEMORY
        except pddl_parser.ParseError as exc:
            print(exc)
            code = TRANSLATE_INPUT_ERROR
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else TRANSLATE_CRITICAL_ERROR)
            if exc.code not in (None, 0) and not isinstance(exc.code, int):
                print(exc.code)
    except BaseException:  # a translator crash: its traceback goes to the log
        import traceback

        traceback.print_exc()
        code = TRANSLATE_CRITICAL_ERROR
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)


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
            _translate(job)
        _say({"pid": pid})
        _, status, usage = os.wait4(pid, 0)
        _say({"rc": os.waitstatus_to_exitcode(status), "cpu": round(usage.ru_utime + usage.ru_stime, 4)})


if __name__ == "__main__":
    main()
