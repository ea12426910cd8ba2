"""Experiments end to end: sweeps on the local and the ray runner, paired cells, the
anticipation and context kinds, kill-and-resume of `aa run`, and rebuilding a report.

Everything runs the real household domain, the real markov/oracle anticipators, the
real Fast Downward and the real simulator; only sizes are kept small.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
import yaml

from aa_framework import pipeline, report
from aa_framework.config import load_config
from aa_framework.metrics import anticipation_scores, mean_scores
from aa_framework.results import ResultStore
from conftest import group_alive
from gate import KEY_ENV, Gate, llm_episodes, wait_for
from llm_server import ScriptedServer

ROOT = Path(__file__).resolve().parent.parent

ANTICIPATION = {
    "domain": "household",
    "history": {"days": 2, "seed": 1},
    "anticipator": {"plugin": "markov", "fallback": None},
    "planner": {"plugin": "fast-downward"},
    "executor": {"plugin": "simulator"},
    "output": "out",
    "experiment": {
        "kind": "anticipation",
        "repetitions": 3,
        "options": {"per_trial": 2},
        "sweep": {
            "anticipator": [
                {"plugin": "markov", "fallback": None},
                {"plugin": "oracle", "fallback": None},
            ]
        },
    },
}

# a planning sweep small enough for tests: two tasks a day, horizons 0 and 1
PLANNING = {
    "domain": "household",
    "routine": {"tasks": ["get_vegetable", "clean_vegetable", "collect_dirty_dishes"]},
    "anticipator": {"plugin": "oracle", "horizon": 0, "fallback": None},
    "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 20},
    "executor": {"plugin": "simulator"},
    "output": "out",
    "experiment": {"kind": "episodes", "repetitions": 2, "sweep": {"anticipator.horizon": [0, 2]}},
}


def write(folder: Path, data: dict, name: str = "exp.yaml") -> Path:
    path = folder / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def records(folder: Path) -> list[dict]:
    return ResultStore(folder).records()


def check_anticipation_records(recs: list[dict], reps: int, per_trial: int) -> None:
    assert len(recs) == 2 * reps
    assert len({r["key"] for r in recs}) == len(recs)
    by_rep: dict[int, list[dict]] = {}
    for r in recs:
        assert "error" not in r
        assert len(r["experiments"]) == per_trial
        by_rep.setdefault(r["repetition"], []).append(r)
        for e in r["experiments"]:
            # the stored scores are the metric of the stored answer, nothing else
            assert e["scores"] == anticipation_scores(e["predicted"], e["truth"], _activities())
            assert len(e["observed"]) == 3 and set(e["observed"]).isdisjoint(e["truth"])
        assert r["scores"] == mean_scores(e["scores"] for e in r["experiments"])
    for rep, pair in by_rep.items():
        # paired: both cells of a repetition saw the same activities and histories
        a, b = pair
        assert [(e["activities"], e["history"]) for e in a["experiments"]] == [
            (e["activities"], e["history"]) for e in b["experiments"]
        ]
        oracle = next(r for r in pair if r["cell"]["anticipator"]["plugin"] == "oracle")
        assert all(e["scores"]["success"] == 1.0 for e in oracle["experiments"])
    # different repetitions ask different questions
    assert len({json.dumps(r["experiments"][0]["activities"]) + str(r["experiments"][0]["history"]) for r in recs}) > 1


_ACTS = None


def _activities():
    global _ACTS
    if _ACTS is None:
        from aa_framework.registry import registry

        _ACTS = registry().build("domain", "household").tasks().activities
    return _ACTS


# --------------------------------------------------------------------------- runners


@pytest.mark.slow
def test_anticipation_sweep_on_local_processes(tmp_path):
    cfg = load_config(write(tmp_path, ANTICIPATION))
    outcome = pipeline.run(cfg, tmp_path / "out", workers=2)
    assert outcome.finished == 6 and not outcome.failed
    check_anticipation_records(records(tmp_path / "out"), reps=3, per_trial=2)
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    cells = summary["kinds"]["anticipation"]["cells"]
    assert sorted(c["experiments"] for c in cells.values()) == [6, 6]


def nap(seconds: float) -> tuple[float, int]:
    time.sleep(seconds)
    return seconds, os.getpid()


@pytest.mark.slow
def test_local_runner_yields_as_trials_finish():
    from aa_plugins.local_runner import LocalRunner

    runner = LocalRunner(LocalRunner.Options(workers=2))
    got = list(runner.map(nap, [3.0, 0.1, 0.1, 0.1]))
    # the long one was submitted first but finishes last; two worker processes, not this one
    assert [s for s, _ in got] == [0.1, 0.1, 0.1, 3.0]
    pids = {pid for _, pid in got}
    assert len(pids) == 2 and os.getpid() not in pids


STOPPED_MAP = """
import os, signal, threading, time
from pathlib import Path
from aa_plugins.{module} import {runner}

HERE = os.getcwd()  # a path that a Ray worker, which runs elsewhere, reaches too

def hold(i):
    import tempfile
    from aa_framework.planning import run_engine
    Path(f"{{HERE}}/started-{{i}}").touch()
    with tempfile.TemporaryDirectory(prefix="work-", dir=HERE) as tmp:  # as a planner plugin's
        run_engine(["sh", "-c", f"echo $$ > {{HERE}}/engine-{{i}}.tmp && mv {{HERE}}/engine-{{i}}.tmp {{HERE}}/engine-{{i}}; "
                    "exec sleep 600"], tmp, 600)

if __name__ == "__main__":
    it = {runner}({runner}.Options({options})).map(hold, range({items}))
    def interrupt_once_both_run():
        while len(list(Path(".").glob("engine-*[0-9]"))) < 2:
            time.sleep(0.1)
        os.kill(os.getpid(), signal.{signal})
    threading.Thread(target=interrupt_once_both_run, daemon=True).start()
    signal.signal(signal.SIGTERM, lambda *a: signal.default_int_handler(*a))  # SIGTERM as Ctrl-C, as aa's is
    try:
        list(it)
    except KeyboardInterrupt:
        print("interrupted", flush=True)
"""


def _as_in_a_terminal() -> None:
    """In the child, before it runs: SIGINT back to its default action. A shell without job
    control starts background commands (`make test &` in a script) with SIGINT ignored, and
    Python then installs no KeyboardInterrupt handler: the Ctrl-C these tests send would be
    lost (seen 2026-12-22: both Ctrl-C tests timed out in a suite started that way)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.slow
def test_ctrl_c_stops_the_local_runners_workers_cleanly(tmp_path):
    """Ctrl-C while both workers run a trial (each an engine in its own process group, in a
    temporary folder) and four wait: the workers are stopped, the waiting trials never start,
    nothing is left to print a traceback or to hold the interpreter at exit (Python 3.11's
    pool raised InvalidStateError in its manager thread when the waiting futures had been
    cancelled first), and the stopped trials unwound: their engines killed, their temporary
    folders removed (a worker ended by SIGTERM's default action left both, 2026-12-25)."""
    (tmp_path / "stopped.py").write_text(STOPPED_MAP.format(module="local_runner", runner="LocalRunner",
                                                            options="workers=2", items=6, signal="SIGINT"))
    done = subprocess.run([sys.executable, "stopped.py"], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          preexec_fn=_as_in_a_terminal)
    assert done.returncode == 0 and done.stdout.strip() == "interrupted", done.stderr[-3000:]
    assert "Traceback" not in done.stderr and "InvalidStateError" not in done.stderr, done.stderr[-3000:]
    assert sorted(p.name for p in tmp_path.glob("started-*")) == ["started-0", "started-1"]
    assert not list(tmp_path.glob("work-*"))
    for pid in (int((tmp_path / f"engine-{i}").read_text()) for i in (0, 1)):  # each its own group's leader
        assert group_alive(pid) == [], f"engine {pid} still runs"


@pytest.mark.slow
def test_anticipation_sweep_on_ray(tmp_path):
    ray = pytest.importorskip("ray", reason="the ray runner needs the [ray] extra (pip install 'aa-framework[ray]')")
    data = json.loads(json.dumps(ANTICIPATION))
    data["experiment"]["runner"] = {"plugin": "ray", "num_cpus": 2}
    data["experiment"]["workers"] = 2
    cfg = load_config(write(tmp_path, data))
    try:
        outcome = pipeline.run(cfg, tmp_path / "out")
        assert ray.is_initialized()
    finally:
        ray.shutdown()
    assert outcome.finished == 6 and not outcome.failed
    check_anticipation_records(records(tmp_path / "out"), reps=3, per_trial=2)


@pytest.mark.slow
def test_stopping_the_ray_runner_leaves_no_engine_and_no_folder(tmp_path):
    """SIGTERM (aa's Ctrl-C) while two Ray workers run a trial each: the driver is not
    aborted by Ray's own SIGTERM handler (it was, 2026-12-25: exit -6, trials left running),
    and the stopped trials unwind: their engines killed, their temporary folders removed
    (a force-cancelled worker left both)."""
    pytest.importorskip("ray", reason="the ray runner needs the [ray] extra (pip install 'aa-framework[ray]')")
    (tmp_path / "stopped.py").write_text(STOPPED_MAP.format(module="ray_runner", runner="RayRunner",
                                                            options="workers=2, num_cpus=2", items=4, signal="SIGTERM"))
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    done = subprocess.run([sys.executable, "stopped.py"], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env=env)
    assert done.returncode == 0 and done.stdout.strip() == "interrupted", (done.returncode, done.stderr[-3000:])
    assert sorted(p.name for p in tmp_path.glob("started-*")) == ["started-0", "started-1"]
    engines = [int((tmp_path / f"engine-{i}").read_text()) for i in (0, 1)]  # each its own group's leader
    deadline = time.monotonic() + 60  # Ray ends its workers after the driver: wait for that, not for a time
    while (list(tmp_path.glob("work-*")) or any(group_alive(pid) for pid in engines)) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not list(tmp_path.glob("work-*"))
    for pid in engines:
        assert group_alive(pid) == [], f"engine {pid} still runs"


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


@pytest.mark.slow
def test_ray_runner_joins_a_running_cluster(tmp_path):
    pytest.importorskip("ray", reason="the ray runner needs the [ray] extra (pip install 'aa-framework[ray]')")
    ray_bin = Path(sys.executable).parent / "ray"
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0", "CI": "1"}
    # free ports, not Ray's defaults: another test session on this machine may run a head too
    port, agent_port = (str(_free_port()) for _ in range(2))
    temp = tempfile.mkdtemp(prefix="aaray", dir="/tmp")  # Ray's socket paths must stay short
    # a head node of our own, in its own process group, stopped by that group's id
    head = subprocess.Popen(
        [str(ray_bin), "start", "--head", "--block", f"--port={port}", "--num-cpus=2",
         f"--dashboard-agent-listen-port={agent_port}",
         "--include-dashboard=false", f"--temp-dir={temp}"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, start_new_session=True,
    )
    try:
        data = json.loads(json.dumps(ANTICIPATION))
        data["experiment"]["repetitions"] = 1
        data["experiment"]["runner"] = {"plugin": "ray", "address": f"127.0.0.1:{port}"}
        data["experiment"]["workers"] = 2
        cfg = write(tmp_path, data)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:  # the head takes a few seconds to come up
            assert head.poll() is None, "ray start --head exited"
            with socket.socket() as sock:
                if sock.connect_ex(("127.0.0.1", int(port))) == 0:
                    break
            time.sleep(0.5)
        out = subprocess.run([sys.executable, "-m", "aa_framework", "run", str(cfg), "-q"],
                             capture_output=True, text=True, env=env, timeout=300)
        assert out.returncode == 0, out.stderr[-2000:]
        assert len(records(tmp_path / "out")) == 2
    finally:
        for sig, wait in ((signal.SIGTERM, 10), (signal.SIGKILL, 30)):  # Ray drains up to 30 s on SIGTERM
            try:
                os.killpg(head.pid, sig)
            except ProcessLookupError:
                break
            try:
                head.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                pass
        shutil.rmtree(temp, ignore_errors=True)


# --------------------------------------------------------------------------- kinds


def test_context_experiment(tmp_path):
    data = {
        **{k: v for k, v in ANTICIPATION.items() if k != "experiment"},
        "experiment": {
            "kind": "context",
            "repetitions": 2,
            "options": {"extra": ["set_up_laptop", "prepare_clean_clothes"], "observed": 1},
            "sweep": {"anticipator": [{"plugin": "oracle", "fallback": None}, {"plugin": "markov", "fallback": None}]},
        },
    }
    cfg = load_config(write(tmp_path, data))
    outcome = pipeline.run(cfg, tmp_path / "out")
    assert outcome.finished == 4 and not outcome.failed
    for r in records(tmp_path / "out"):
        e = r["experiments"][0]
        assert len(e["week"]) == 7 and e["observed"] + e["expected"] == e["week"][0]  # Monday
        assert "Day 1 is Monday" in e["context"] and "urgent meeting" in e["context"]
        got = set(e["predicted"])
        assert e["kept"] == sum(t in got for t in e["expected"]) / len(e["expected"])
        assert e["success"] == float(e["added"] == 1.0 and e["kept"] == 1.0)
        if r["cell"]["anticipator"]["plugin"] == "oracle":
            assert e["success"] == 1.0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())["kinds"]["context"]
    assert summary["cells"]["anticipator=oracle(fallback=None)"]["success"] == 1.0


def test_bad_experiment_options_are_one_line_errors(tmp_path):
    data = json.loads(json.dumps(ANTICIPATION))
    data["experiment"]["options"] = {"activitys": 3}
    cfg = load_config(write(tmp_path, data))
    outcome = pipeline.run(cfg, tmp_path / "out")
    assert outcome.failed and "experiment.options.activitys: unknown key" in outcome.failed[0]["error"]
    data["experiment"] = {"kind": "context", "options": {"extra": ["set_up_laptopp"]}}
    cfg = load_config(write(tmp_path, data))
    failed = pipeline.run(cfg, tmp_path / "out2").failed
    assert "unknown task 'set_up_laptopp'" in failed[0]["error"] and "set_up_laptop" in failed[0]["error"]


@pytest.mark.slow
def test_planning_sweep_pairs_ratios_with_the_myopic_cell(tmp_path):
    cfg = load_config(write(tmp_path, PLANNING))
    outcome = pipeline.run(cfg, tmp_path / "out")
    assert outcome.finished == 4 and not outcome.failed
    recs = records(tmp_path / "out")
    myopic = {r["repetition"]: r["myopic"] for r in recs if r["cell"]["anticipator.horizon"] == 0}
    expected = []
    for r in recs:
        if r["cell"]["anticipator.horizon"] == 2:
            a, m = r["anticipating"], myopic[r["repetition"]]
            expected.append(a["execution_time"] / m["execution_time"])
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())["kinds"]["episodes"]
    row = next(c for c in summary["cells"] if c["horizon"] == 2)
    assert row["paired"] == 2
    assert row["ratio_execution_time"] == pytest.approx(sum(expected) / len(expected))


# --------------------------------------------------------------------------- kill and resume


def _start(cfg: Path, *args: str, env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "aa_framework", "run", str(cfg), "-q", *args],
        cwd=ROOT, env={**os.environ, "CI": "1", "PYTHONFAULTHANDLER": "1", **(env or {})}, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, start_new_session=True, preexec_fn=_as_in_a_terminal,
    )


def _stuck(proc: subprocess.Popen) -> str:
    """What a run that did not stop is doing: its processes, the parent's signal masks, and
    the parent's threads (SIGABRT with PYTHONFAULTHANDLER set dumps them to stderr)."""
    status = Path(f"/proc/{proc.pid}/status")
    masks = [ln for ln in status.read_text().splitlines() if ln.startswith("Sig")] if status.exists() else []
    tree = subprocess.run(["ps", "-o", "pid,ppid,stat,args", "-g", str(proc.pid)], capture_output=True, text=True).stdout
    proc.send_signal(signal.SIGABRT)
    try:
        _, err = proc.communicate(timeout=30)
    except subprocess.TimeoutExpired as exc:  # a child still holds the pipes
        err = exc.stderr.decode(errors="replace") if isinstance(exc.stderr, bytes) else (exc.stderr or "")
    os.killpg(proc.pid, signal.SIGKILL)
    text = f"the run did not stop within 120 s of the signal\n{masks}\n{tree}\n{err[-8000:]}"
    if os.environ.get("AA_STUCK_DUMP"):
        Path(os.environ["AA_STUCK_DUMP"]).write_text(text)
    return text


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def _lines(path: Path) -> int:
    return len(path.read_text().splitlines()) if path.exists() else 0


@pytest.mark.slow
@pytest.mark.parametrize("how", [
    "kill -9 the whole run",
    # in the whole suite (twice on 2026-12-18, fresh clones) the run once did not stop within
    # 300 s of SIGINT: the local runner cancelled the waiting futures before stopping the
    # workers, and Python 3.11's pool then left its queues open (fixed 2026-12-21, see
    # test_ctrl_c_stops_the_local_runners_workers_cleanly)
    "ctrl-c with two workers",
    "sigterm with two workers",
])
def test_a_killed_sweep_resumes_without_losing_or_repeating(tmp_path, how):
    """The run is stopped at a point the test controls: the scripted server answers two
    anticipations and holds the next ones, so exactly two trials can finish and the run
    is blocked (each worker in a request) when the signal comes."""
    workers = 2 if "two" in how else 1
    env = {KEY_ENV: "sk-test"}
    results = tmp_path / "out" / "results.jsonl"
    gate = Gate(answered=2)
    with ScriptedServer(gate) as srv:
        try:
            cfg = write(tmp_path, llm_episodes(srv.url))
            proc = _start(cfg, "-j", str(workers), env=env)
            alive = lambda: proc.poll() is None  # noqa: E731
            wait_for(lambda: _lines(results) == 2, "two records", alive)
            wait_for(lambda: gate.seen == 2 + workers, "every worker waiting on the server", alive)
            if "kill" in how:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=60)
            else:  # to the parent alone, as `kill PID` or a job scheduler does (not the group)
                proc.send_signal(signal.SIGINT if "ctrl-c" in how else signal.SIGTERM)
                try:
                    _, err = proc.communicate(timeout=120)
                except subprocess.TimeoutExpired:  # where is it stuck?
                    pytest.fail(_stuck(proc))
                assert proc.returncode == 1 and "interrupted" in err, err
                # and no worker of the run is left running its trial
                deadline = time.monotonic() + 60
                while _group_alive(proc.pid) and time.monotonic() < deadline:
                    time.sleep(0.2)
                assert not _group_alive(proc.pid), "processes of the stopped run are still running"
            before = records(tmp_path / "out")
            assert len(before) == 2 and not (tmp_path / "out" / "errors.jsonl").exists()
        finally:
            gate.release()
        again = subprocess.run(
            [sys.executable, "-m", "aa_framework", "run", str(cfg), "-q", "-j", str(workers)],
            cwd=ROOT, env={**os.environ, "CI": "1", **env}, capture_output=True, text=True, timeout=600,
        )
    assert again.returncode == 0, again.stderr[-2000:]
    assert "4 trial(s) finished, 2 already done, 0 failed" in again.stdout
    after = records(tmp_path / "out")
    keys = [r["key"] for r in after]
    assert len(keys) == 6 and set(keys) == {t.key for t in pipeline.expand(load_config(cfg))}
    assert after[:2] == before  # what was there is kept as it was
    assert all(r["anticipating"]["status"] == "ok" for r in after)


# --------------------------------------------------------------------------- reports


@pytest.mark.slow
def test_rebuild_report_from_results(tmp_path):
    cfg = load_config(write(tmp_path, PLANNING))
    pipeline.run(cfg, tmp_path / "out")
    out = tmp_path / "out"
    # merge an anticipation sweep's results into the folder (a run of another config there
    # is refused), then rebuild from results.jsonl
    acfg = load_config(write(tmp_path, ANTICIPATION, "a.yaml"))
    pipeline.run(acfg, tmp_path / "a")
    with (out / "results.jsonl").open("a") as fh:
        fh.write((tmp_path / "a" / "results.jsonl").read_text())
    for f in ("summary.json", "summary.md"):
        (out / f).unlink()
    written = report.rebuild(out)
    names = {p.name for p in written}
    assert {"summary.json", "summary.md", "ratio_to_myopic.png", "execution_time.png", "anticipation.png"} <= names
    for p in written:
        assert p.exists() and p.stat().st_size > 0
        if p.suffix == ".png":
            assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["trials"] == 4 + 6
    recs = [r for r in records(out) if r["kind"] == "anticipation"]
    oracle = [e["scores"] for r in recs if r["cell"]["anticipator"]["plugin"] == "oracle" for e in r["experiments"]]
    assert summary["kinds"]["anticipation"]["cells"]["anticipator=oracle(fallback=None)"]["miss_ratio"] == mean_scores(oracle)["miss_ratio"]
    md = (out / "summary.md").read_text()
    assert "## episodes" in md and "## anticipation" in md and "Markovian | 0.413" in md
    assert "![ratio_to_myopic.png](ratio_to_myopic.png)" in md


@pytest.mark.slow
def test_aa_report_command(tmp_path, aa):
    cfg = load_config(write(tmp_path, ANTICIPATION))
    pipeline.run(cfg, tmp_path / "out")
    (tmp_path / "out" / "anticipation.png").unlink(missing_ok=True)
    out = aa("report", str(tmp_path / "out"))
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "out" / "anticipation.png").exists()
    bad = aa("report", str(tmp_path / "nothing"))
    assert bad.returncode == 2 and "no results.jsonl" in bad.stderr
