"""Hardening (issue 13), through the real `aa` command: what a failed run exits with, one
writer per results folder, every sweep cell validated, bounded YAML and numbers, one
`error:` line and exit status 2 for every bad input, results files read defensively.

Every case checks its exit status and that nothing ran that should not have, nothing was
lost and nothing ran twice. Runs that must be caught in the middle stop at a point the
test controls (a step waiting for `--interactive` input), never at a moment picked by a
timer.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
import yaml

from conftest import ROOT, run_aa
from gate import wait_for

PDDL = ROOT / "tests" / "pddl"
WORLD = ROOT / "tests" / "episode_world"

TINY = {
    "domain": "household",
    "routine": {"tasks": ["get_vegetable"]},
    "history": {"days": 0},
    "anticipator": {"plugin": "oracle", "horizon": 0, "fallback": None},
    "planner": {"plugin": "fast-downward", "config": "lama-first", "time_limit": 20},
    "executor": {"plugin": "simulator"},
    "output": "out",
}


def write(folder: Path, data: dict | str, name: str = "c.yaml") -> Path:
    path = folder / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def one_error(out) -> str:
    assert out.returncode == 2, (out.returncode, out.stdout, out.stderr[-3000:])
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), out.stderr[-3000:]
    assert "Traceback" not in out.stderr
    return lines[0]


def lines_of(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


def keys(path: Path) -> list[str]:
    return [r["key"] for r in lines_of(path)]


# --------------------------------------------------------------------------- failed runs exit 1


@pytest.mark.slow
def test_a_trial_whose_episode_did_no_task_fails_the_run(tmp_path):
    cfg = write(tmp_path, {**TINY, "domain": {"domain": str(PDDL / "kitchen-domain.pddl"),
                                              "problem": str(PDDL / "kitchen-unsolvable.pddl")},
                           "routine": {"generator": "paper"}})
    out = tmp_path / "out"
    first = run_aa("run", str(cfg), "-q")
    assert first.returncode == 1, first.stderr
    assert "0 trial(s) finished, 0 already done, 1 failed" in first.stdout
    [line] = first.stderr.strip().splitlines()
    assert line.startswith("error: 1 trial(s) failed") and "did none of its 1 task(s)" in line
    assert lines_of(out / "results.jsonl") == []  # not a result: retried by the next run
    [err] = lines_of(out / "errors.jsonl")
    assert err["error_kind"] == "EpisodeFailed" and err["myopic"]["tasks_done"] == 0
    again = run_aa("run", str(cfg), "-q")
    assert again.returncode == 1 and "0 already done, 1 failed" in again.stdout
    assert len(lines_of(out / "errors.jsonl")) == 2 and lines_of(out / "results.jsonl") == []


@pytest.mark.slow
def test_an_episode_with_some_tasks_not_done_is_a_result(tmp_path):
    world = tmp_path / "world"
    shutil.copytree(WORLD, world)
    # no sink anywhere: the apple can be fetched but not cleaned
    (world / "scenes" / "nosink.yaml").write_text("extends: default\nremove: ['(has_sink kitchen)']\n")
    cfg = write(tmp_path, {**TINY, "domain": {"path": "world"}, "scene": "nosink",
                           "routine": ["get_apple", "clean_apple"]})
    out = run_aa("run", str(cfg), "-q")
    assert out.returncode == 0, out.stderr
    assert "1 trial(s) finished (1 with tasks not done), 0 already done, 0 failed" in out.stdout
    [rec] = lines_of(tmp_path / "out" / "results.jsonl")
    ep = rec["myopic"]
    assert rec["status"] == "failed" and ep["status"] == "failed" and (ep["tasks_done"], ep["tasks_total"]) == (1, 2)
    assert [t["status"] for t in ep["tasks"]] == ["done", "unplanned"]
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    [row] = summary["kinds"]["episodes"]["cells"]
    assert (row["trials"], row["ok"], row["failed"]) == (1, 0, 1)
    assert "1 episode(s) did some of their tasks and not others" in (tmp_path / "out" / "summary.md").read_text()
    assert not (tmp_path / "out" / "errors.jsonl").exists()


def test_a_trial_that_raised_fails_the_run(tmp_path):
    cfg = write(tmp_path, {**TINY, "anticipator": {"plugin": "markov", "fallback": None},
                           "experiment": {"kind": "anticipation", "repetitions": 2, "options": {"activitys": 3}}})
    out = run_aa("run", str(cfg), "-q")
    assert out.returncode == 1
    assert "0 trial(s) finished, 0 already done, 2 failed" in out.stdout
    assert "experiment.options.activitys: unknown key" in out.stderr
    assert len(lines_of(tmp_path / "out" / "errors.jsonl")) == 2


@pytest.mark.parametrize("value", [".inf", "-.inf", ".nan", "1.0e9", "0", "-5"])
def test_a_time_limit_that_is_no_limit_is_bad_input(tmp_path, value):
    cfg = write(tmp_path, TINY)
    for command in ("validate", "run"):
        line = one_error(run_aa(command, str(cfg), "--set", f"planner.time_limit={value}"))
        assert "planner.time_limit" in line
    assert not (tmp_path / "out").exists()  # nothing ran, nothing was written


# --------------------------------------------------------------------------- one writer per folder


def _interactive_run(cfg: Path) -> tuple[subprocess.Popen, list[str]]:
    """`aa run --interactive`, stopped at its first step: it holds the folder and waits
    for a line on standard input, which the test alone can give."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "aa_framework", "run", str(cfg), "--interactive"],
        cwd=ROOT, env={**os.environ, "CI": "1"}, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True, start_new_session=True,
    )
    err: list[str] = []
    reader = threading.Thread(target=lambda: err.extend(iter(proc.stderr.readline, "")), daemon=True)
    reader.start()
    wait_for(lambda: any(line.startswith("[") for line in err), "the first step's prompt",
             lambda: proc.poll() is None)
    return proc, err


@pytest.mark.slow
def test_a_second_run_on_a_folder_in_use_says_so_and_exits_2(tmp_path):
    cfg = write(tmp_path, {**TINY, "routine": {"tasks": ["get_vegetable", "clean_vegetable"]},
                           "experiment": {"repetitions": 2}})
    first, _ = _interactive_run(cfg)
    try:
        second = run_aa("run", str(cfg), "-q")
        line = one_error(second)
        assert f"{tmp_path / 'out'} is in use by another aa run (pid {first.pid}" in line
        assert not (tmp_path / "out" / "results.jsonl").exists()  # the second wrote nothing
        assert run_aa("validate", str(cfg)).returncode == 0  # reading is not writing
    finally:
        first.stdin.close()  # end of input: the first run goes on without asking
    stdout = first.stdout.read()
    assert first.wait(timeout=600) == 0
    assert "2 trial(s) finished, 0 already done, 0 failed" in stdout
    assert len(set(keys(tmp_path / "out" / "results.jsonl"))) == len(keys(tmp_path / "out" / "results.jsonl")) == 2
    third = run_aa("run", str(cfg), "-q")  # the lock went with the first run
    assert third.returncode == 0 and "0 trial(s) finished, 2 already done" in third.stdout
    assert len(keys(tmp_path / "out" / "results.jsonl")) == 2


@pytest.mark.slow
def test_the_lock_of_a_killed_run_does_not_block(tmp_path):
    cfg = write(tmp_path, TINY)
    first, _ = _interactive_run(cfg)
    os.killpg(first.pid, signal.SIGKILL)
    first.wait(timeout=60)
    assert (tmp_path / "out" / ".aa-run.lock").exists()  # the file stays; its lock went with the process
    again = run_aa("run", str(cfg), "-q")
    assert again.returncode == 0, again.stderr
    assert "1 trial(s) finished, 0 already done, 0 failed" in again.stdout
    assert len(keys(tmp_path / "out" / "results.jsonl")) == 1


# --------------------------------------------------------------------------- every sweep cell


@pytest.mark.slow
def test_every_sweep_cell_is_validated_before_anything_runs(tmp_path):
    cfg = write(tmp_path, TINY)
    sweep = "experiment.sweep={planner.config: [lama-first, bogus-alias, lama-sat-typo], anticipator.horizon: [0, 1]}"
    out = run_aa("validate", str(cfg), "--set", sweep)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 4 and all(line.startswith("error: ") for line in lines)  # 2 bad values x 2 horizons
    assert sum("experiment cell planner.config=bogus-alias" in line for line in lines) == 2
    assert all("unknown Fast Downward alias" in line for line in lines)
    line = one_error(run_aa("run", str(cfg), "--set", sweep))
    assert "experiment cell planner.config=bogus-alias, anticipator.horizon=0" in line
    assert not (tmp_path / "out").exists()  # the first, sound cell did not run either
    ok = run_aa("validate", str(cfg), "--set", "experiment.sweep={planner.config: [lama-first, lama]}")
    assert ok.returncode == 0 and "2 trial(s) in 2 sweep cells" in ok.stdout


def test_a_cell_whose_routine_cannot_be_made_is_bad_input(tmp_path):
    cfg = write(tmp_path, {**TINY, "routine": {"activities": 2}})
    sweep = "experiment.sweep={routine.activities: [2, 50]}"
    for command in ("validate", "run"):
        line = one_error(run_aa(command, str(cfg), "--set", sweep))
        assert "experiment cell routine.activities=50" in line and "a routine needs 1 to 6 activities, not 50" in line
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------- bounded YAML and numbers

BOMB = "\n".join(
    ["a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    + [f"{c}: &{c} [" + ", ".join([f"*{p}"] * 9) + "]" for p, c in zip("abcdefgh", "bcdefghi")]
) + "\n"


@pytest.mark.parametrize("case", ["alias bomb", "recursive alias", "5000 deep", "2 MB", "deep --set"])
def test_yaml_past_its_limits_is_bad_input(tmp_path, case):
    text, args = {
        "alias bomb": (BOMB, ()),
        "recursive alias": ("seed: &s [*s]\n", ()),
        "5000 deep": ("context: " + "[" * 5000 + "]" * 5000 + "\n", ()),
        "2 MB": ("context: " + "x" * 2_000_000 + "\n", ()),
        "deep --set": ("seed: 1\n", ("--set", "anticipator.x=" + "[" * 200 + "]" * 200)),
    }[case]
    cfg = write(tmp_path, text)
    for command in ("validate", "run"):
        line = one_error(run_aa(command, str(cfg), *args, timeout=120))
        assert {"alias bomb": "expands (aliases included) to more than 100,000 values",
                "recursive alias": "a YAML alias that refers to itself",
                "5000 deep": "YAML nested deeper than 50 levels",
                "2 MB": "the limit is 1,000,000",
                "deep --set": "YAML nested deeper than 50 levels"}[case] in line
    assert not (tmp_path / "runs").exists()


@pytest.mark.parametrize("override, key", [
    ("history.days=100000000", "history.days"),
    ("routine.activities=100000000000", "routine.activities"),
    ("history.activities=100000", "history.activities"),
    ("anticipator.horizon=1000", "anticipator.horizon"),
    ("experiment.repetitions=10000000", "experiment.repetitions"),
    ("experiment.workers=100000", "experiment.workers"),
    ("episode.soft_utility=1.0e300", "episode.soft_utility"),
    ("anticipator.temperature=.nan", "anticipator.temperature"),  # a plugin's own option
])
def test_numbers_out_of_range_are_bad_input(tmp_path, override, key):
    line = one_error(run_aa("validate", str(write(tmp_path, TINY)), "--set", override))
    assert key in line


def test_a_sweep_of_too_many_trials_is_bad_input(tmp_path):
    values = "[" + ", ".join(str(i) for i in range(1000)) + "]"
    line = one_error(run_aa("validate", str(write(tmp_path, TINY)), "--set",
                            f"experiment.sweep={{seed: {values}, history.seed: {values}}}"))
    assert "1,000,000 trials (repetitions x sweep cells); the limit is 100,000" in line


# --------------------------------------------------------------------------- bad input: exit 2, one line


def test_bad_input_is_exit_2_with_one_error_line(tmp_path):
    cfg = write(tmp_path, TINY)
    (tmp_path / "latin1.yaml").write_bytes(b"domain: household\ncontext: caf\xe9\n")
    line = one_error(run_aa("validate", str(tmp_path / "latin1.yaml")))
    assert f"{tmp_path / 'latin1.yaml'}:2: config file is not UTF-8 text (byte 0xe9" in line

    line = one_error(run_aa("run", str(cfg), "--set", "experiment.sweep={planner.config: []}"))
    assert "'planner.config' has no values" in line

    for j in ("0", "-3"):
        assert "is not in the range 1<=x<=1024" in one_error(run_aa("run", str(cfg), "-j", j))
    assert not (tmp_path / "out").exists()


@pytest.mark.slow
def test_pddl_that_cannot_be_used_is_exit_2(tmp_path):
    domain = PDDL / "kitchen-domain.pddl"
    latin1 = tmp_path / "p.pddl"
    latin1.write_bytes((PDDL / "kitchen-easy.pddl").read_bytes().replace(b"kitchen-easy", b"k\xfcche"))
    line = one_error(run_aa("plan", str(domain), str(latin1)))
    assert "problem file is not UTF-8 text (byte 0xfc" in line
    other = tmp_path / "other.pddl"
    other.write_text((PDDL / "kitchen-easy.pddl").read_text().replace("(:domain kitchen)", "(:domain household)"))
    line = one_error(run_aa("plan", str(domain), str(other)))
    assert line == f"error: {other}: this problem is for domain 'household', but the domain file defines 'kitchen'"
    cfg = write(tmp_path, {**TINY, "domain": {"domain": str(domain), "problem": str(other)}, "routine": {}})
    assert "this problem is for domain 'household'" in one_error(run_aa("validate", str(cfg)))


def _working_in(folder: Path) -> list[int]:
    """Processes whose working directory is in ``folder`` (a planner runs in its own)."""
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and os.readlink(entry / "cwd").startswith(str(folder)):
                pids.append(int(entry.name))
        except OSError:
            pass
    return pids


@pytest.mark.slow
def test_aa_plan_stopped_by_sigterm_leaves_no_search_and_no_folder(tmp_path):
    """SIGTERM (`kill PID`, a scheduler) to `aa plan` in the middle of a search ends it as
    Ctrl-C does: `error: interrupted`, exit 1, and nothing left behind, no search running in a
    planner's folder and no folder (with SIGTERM's default action the search ran on to its
    limit and its folder stayed, 2026-12-25). A* on LM-cut does not finish kitchen-hard within
    60 s here; the signal is sent once the planner's folder holds the translation, a point the
    run reaches, not a moment picked by a timer."""
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    proc = subprocess.Popen(
        [sys.executable, "-m", "aa_framework", "plan", str(PDDL / "kitchen-domain.pddl"),
         str(PDDL / "kitchen-hard.pddl"), "--config", "seq-opt-lmcut", "--time-limit", "600"],
        cwd=ROOT, env={**os.environ, "CI": "1", "TMPDIR": str(tmp)}, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    try:
        wait_for(lambda: any(tmp.glob("aa-fd-*/output.sas")), "translation", alive=lambda: proc.poll() is None)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 1 and err.strip().splitlines()[-1] == "error: interrupted", err
    assert "Traceback" not in err, err
    assert not list(tmp.glob("aa-fd-*"))
    wait_for(lambda: not _working_in(tmp), "end of the processes in the planner's folder", timeout=10)


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "-5", "0", "1e9"])
def test_aa_plan_time_limit_must_be_a_limit(value):
    line = one_error(run_aa("plan", str(PDDL / "kitchen-domain.pddl"), str(PDDL / "kitchen-easy.pddl"),
                            f"--time-limit={value}"))
    assert "Invalid value for '--time-limit'" in line


def _unwritable(tmp_path: Path) -> Path:
    if os.geteuid() != 0:
        folder = tmp_path / "read-only"
        folder.mkdir()
        folder.chmod(0o500)
        return folder
    if not Path("/sys/fs").is_dir():
        pytest.skip("no folder root cannot write to (running as root without /sys)")
    return Path("/sys/fs")  # root may not create files in sysfs either


@pytest.mark.slow
def test_an_output_folder_that_cannot_be_used_is_exit_2(tmp_path):
    cfg = write(tmp_path, TINY)
    (tmp_path / "a-file").write_text("x")
    line = one_error(run_aa("run", str(cfg), "-o", str(tmp_path / "a-file" / "out")))
    assert f"cannot create the results folder {tmp_path / 'a-file' / 'out'}: Not a directory" in line
    assert "is a file" in one_error(run_aa("run", str(cfg), "-o", str(tmp_path / "a-file")))  # click's check
    line = one_error(run_aa("run", str(cfg), "--set", "output=a-file"))
    assert f"cannot create the results folder {tmp_path / 'a-file'}: a file is in its place" in line
    line = one_error(run_aa("run", str(cfg), "-o", "/proc/aa-results"))
    assert "cannot create the results folder /proc/aa-results" in line
    folder = _unwritable(tmp_path)
    line = one_error(run_aa("run", str(cfg), "-o", str(folder)))
    assert f"cannot write to the results folder {folder}" in line


# --------------------------------------------------------------------------- results read defensively


BAD_LINES = [b"[1, 2, 3]", b'{"key": "x\xff"}', b"not json at all", b'{"no": "key"}', b'"a string"']


@pytest.mark.slow
def test_bad_results_lines_are_set_aside_on_resume_and_skipped_by_report(tmp_path):
    cfg = write(tmp_path, {**TINY, "experiment": {"repetitions": 2}})
    out = tmp_path / "out"
    assert run_aa("run", str(cfg), "-q").returncode == 0
    good = (out / "results.jsonl").read_bytes().splitlines()
    assert len(good) == 2
    bad = BAD_LINES
    # the first trial's record is kept, the second's is lost among bad lines
    (out / "results.jsonl").write_bytes(b"\n".join([good[0], *bad]) + b"\n")

    report = run_aa("report", str(out))
    assert report.returncode == 0, report.stderr
    warnings = report.stderr.strip().splitlines()
    assert len(warnings) == len(bad) and all(w.startswith("warning: ") and "skipped" in w for w in warnings)
    assert "results.jsonl:2: not a JSON object (a list)" in warnings[0]
    assert "results.jsonl:3: not UTF-8 text" in warnings[1]
    assert json.loads((out / "summary.json").read_text())["trials"] == 1
    assert (out / "results.jsonl").read_bytes().count(b"\n") == 1 + len(bad)  # the report only reads

    again = run_aa("run", str(cfg), "-q")
    assert again.returncode == 0, again.stderr
    assert "1 trial(s) finished, 1 already done, 0 failed" in again.stdout  # the lost trial, once
    assert sum("moved to results.rejected" in w for w in again.stderr.splitlines()) == len(bad)
    assert (out / "results.rejected").read_bytes() == b"\n".join(bad) + b"\n"  # kept as they were
    assert len(set(keys(out / "results.jsonl"))) == len(keys(out / "results.jsonl")) == 2
    quiet = run_aa("run", str(cfg), "-q")
    assert quiet.returncode == 0 and "warning:" not in quiet.stderr and "2 already done" in quiet.stdout


@pytest.mark.slow
def test_a_folder_in_a_results_file_place(tmp_path):
    cfg = write(tmp_path, TINY)
    out = tmp_path / "out"
    (out / "results.jsonl").mkdir(parents=True)
    (out / "results.jsonl" / "inside").write_text("kept")
    (out / "summary.json").mkdir()
    (out / "run.json").mkdir()
    line = one_error(run_aa("report", str(out)))
    assert "results.jsonl is not a file" in line
    run = run_aa("run", str(cfg), "-q")
    assert run.returncode == 0, run.stderr
    assert "results.jsonl is not a file; renamed to results.jsonl.set-aside" in run.stderr
    assert "summary.json is not a file; renamed to summary.json.set-aside" in run.stderr
    assert "run.json is not a file; renamed to run.json.set-aside" in run.stderr
    assert (out / "results.jsonl.set-aside" / "inside").read_text() == "kept"
    assert len(keys(out / "results.jsonl")) == 1 and (out / "summary.json").is_file()
    assert run_aa("report", str(out)).returncode == 0


@pytest.mark.slow
def test_a_record_a_summary_cannot_read_is_left_out_of_the_report(tmp_path):
    cfg = write(tmp_path, TINY)
    out = tmp_path / "out"
    assert run_aa("run", str(cfg), "-q").returncode == 0
    odd = {"key": "episodes:odd:0", "kind": "episodes", "cell": {}, "myopic": "not an episode"}
    with (out / "results.jsonl").open("a") as fh:
        fh.write(json.dumps(odd) + "\n")
    report = run_aa("report", str(out))
    assert report.returncode == 0, report.stderr
    assert "record 'episodes:odd:0' left out of the episodes summary" in report.stderr
    [row] = json.loads((out / "summary.json").read_text())["kinds"]["episodes"]["cells"]
    assert row["trials"] == 1
