"""``aa show``: one trial of a results folder, as a person reads it."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import click

from ..errors import BadInput

# the plan entry's keys this command prints itself; any other key (what a newer episode
# loop adds) is printed as key=value
_PLAN_KEYS = {"task", "index", "tasks", "soft", "from_step", "from_time", "status", "cost", "length",
              "planning_time", "steps", "dropped", "message"}


def _records(folder: Path) -> list[dict]:
    from ..results import latest
    from ..runfolder import read

    if not (folder / "results.jsonl").is_file():
        raise BadInput(f"no results.jsonl in {folder}")
    records = latest(read(folder))
    if not records:
        raise BadInput(f"{folder}/results.jsonl holds no finished trial yet")
    return records


def _cell(record: dict) -> str:
    from ..experiments import cell_name

    return cell_name(record.get("cell") or {})


def _s(value: Any, digits: int = 0) -> str:
    return "–" if value is None else (f"{value:.{digits}f}" if isinstance(value, float) else str(value))


def _short(items: list[str], limit: int = 12) -> str:
    return ", ".join(items[:limit]) + (f", ... ({len(items)} in all)" if len(items) > limit else "")


def guard_line(g: dict) -> str:
    """A guarded plan's record (``plans[i].guard``, docs/episodes.md, "The guarded joint plan")
    in one line: which candidate ran, every candidate's expected gain over the current task
    alone (the saving against the tasks one by one when the anticipation is sure), what the
    tasks one by one cost, the joint search's outcome, and the tasks left out."""
    gains = ", ".join(f"{k} {v:.0f}" for k, v in sorted((g.get("gain") or {}).items(), key=lambda kv: -kv[1]))
    parts = [f"guard: {g.get('winner') or 'no plan'} ran" + (f" (gains over the current task alone: {gains} s)"
                                                            if gains else "")]
    seq = g.get("sequential") or {}
    if seq.get("cost") is not None:
        parts.append(f"the tasks one by one {seq['cost']:.0f} s")
    joint = g.get("joint") or {}
    if joint:
        cost = f", {joint['cost']:.0f} s" if joint.get("cost") is not None else ""
        parts.append(f"joint search {joint.get('status')}{cost}, in {_s(joint.get('planning_time'), 2)} s")
    if g.get("left_out"):
        parts.append(f"left out (below min_confidence): {', '.join(g['left_out'])}")
    return "; ".join(parts)


def episode_lines(label: str, e: dict, steps: bool = False) -> list[str]:
    """One episode record as text: the headline, then per task its status and times, the
    anticipation made there and the plans made for it (goals, status, cost; for a guarded
    plan, :func:`guard_line`)."""
    head = (f"{label}: {e.get('status')}, {e.get('tasks_done')}/{e.get('tasks_total')} tasks, execution time "
            f"{_s(e.get('execution_time'))} s, plan length {_s(e.get('plan_length'))}, planning "
            f"{_s(e.get('planning_time'), 2)} s in {e.get('planner_calls')} planner call(s)")
    lines = [head]
    if e.get("error"):
        lines.append(f"  error: {e['error']}")
    plans = e.get("plans") or []
    antic = {a.get("at_task"): a for a in e.get("anticipations") or []}
    trace = e.get("trace") or []
    for i, t in enumerate(e.get("tasks") or []):
        when = f"{_s(t.get('start'))} s" if t.get("status") == "already-done" else \
            f"{_s(t.get('start'))} -> {_s(t.get('end', t.get('start')))} s"
        lines.append(f"  {i + 1:>2}. {t.get('task')} ({t.get('name')}): {t.get('status')}, {when}, "
                     f"{t.get('steps', 0)} step(s)" + (f"; error: {t['error']}" if t.get("error") else ""))
        a = antic.get(i)
        if a is not None:
            marks = [f"{x}{' (right)' if ok else ''}" for x, ok in zip(a.get("anticipated") or [], a.get("correct") or [])]
            extra = f"; fell back to {a['fallback']}" if a.get("fallback") else ""
            extra += f"; {a['error']}" if a.get("error") else ""
            lines.append(f"      anticipated: {', '.join(marks) or 'nothing'} (true next: "
                         f"{', '.join(a.get('true_next') or []) or 'none'}){extra}")
        for j in t.get("plans") or []:
            if not isinstance(j, int) or j >= len(plans):
                continue
            p = plans[j]
            more = ", ".join(f"{k}={json.dumps(v) if not isinstance(v, str) else v}" for k, v in p.items()
                             if k not in _PLAN_KEYS and not isinstance(v, (dict, list)) and v is not None)
            lines.append(f"      plan {j + 1}: {' + '.join(p.get('tasks') or [])}: {p.get('status')}, cost "
                         f"{_s(p.get('cost'))}, {p.get('length')} step(s), {_s(p.get('planning_time'), 2)} s"
                         + (f", soft: {', '.join(p['soft'])}" if p.get("soft") else "")
                         + (f", dropped: {', '.join(p['dropped'])}" if p.get("dropped") else "")
                         + (f"; {more}" if more else "") + (f"; {p['message']}" if p.get("message") else ""))
            if isinstance(p.get("guard"), dict):
                lines.append(f"         {guard_line(p['guard'])}")
        if steps:
            for s in trace:
                if s.get("task") == t.get("task") and t.get("start", 0) <= s.get("start", 0) <= t.get("end", t.get("start", 0)):
                    lines.append(f"         {_s(s.get('start')):>5} s  {s.get('action')}  ({_s(s.get('duration'))} s)"
                                 + ("" if s.get("ok", True) else f"  FAILED: {s.get('error', '')}"))
    for x in e.get("interruptions") or []:
        at_task = "requested_after_task" in x
        if x.get("reached") is False:
            when = f"task {x['requested_after_task']}" if at_task else f"step {x.get('requested_after_step')}"
            lines.append(f"  interruption after {when} never came: {x.get('prompt')!r}")
            continue
        when = f"task {x.get('after_task')}, step {x.get('after_step')}" if at_task else f"step {x.get('after_step')}"
        lines.append(f"  interrupted after {when} (t={_s(x.get('time'))} s): {x.get('prompt')!r}")
        lines.append(f"      tasks before: {_short(x.get('tasks_before') or [])}")
        lines.append(f"      revised ({x.get('source')}): {_short(x.get('revised') or [])}; dropped: "
                     f"{', '.join(x.get('dropped') or []) or 'none'}")
    for note in e.get("notes") or []:
        lines.append(f"  note: {note}")
    return lines


def experiment_lines(record: dict) -> list[str]:
    """Anticipation or context experiments: what was seen, what came next, what was answered."""
    lines = []
    for i, x in enumerate(record.get("experiments") or []):
        scores = ", ".join(f"{k} {_s(v, 3)}" for k, v in (x.get("scores") or {}).items())
        lines.append(f"  experiment {i + 1} (seed {x.get('seed')}): seen {', '.join(x.get('observed') or []) or 'nothing'}")
        if x.get("context"):
            lines.append(f"      context: {x['context']}")
        lines.append(f"      truth:     {_short(x.get('truth') or [], 20)}")
        lines.append(f"      predicted: {_short(x.get('predicted') or [], 20)}"
                     + (f" (fell back to {x['fallback']})" if x.get("fallback") else ""))
        if x.get("answered") is not None:  # what the model said, before it was cleaned: what was scored
            lines.append(f"      answered:  {_short(x['answered'], 20)} (scored)")
        lines.append(f"      scores: {scores}" + (f"; success {x['success']}" if "success" in x else ""))
    return lines


def trial_list(records: list[dict]) -> list[str]:
    from ..report import text_table

    rows = []
    for i, r in enumerate(records):
        a, m = r.get("anticipating") or {}, r.get("myopic") or {}
        rows.append([str(i + 1), r.get("kind", "episodes"), _cell(r), str(r.get("repetition")), str(r.get("seed")),
                     str(r.get("status", "")), _s(a.get("execution_time")), _s(m.get("execution_time"))])
    return text_table(["trial", "kind", "cell", "repetition", "seed", "status", "anticipating (s)", "myopic (s)"],
                      rows).splitlines()


@click.command("show")
@click.argument("folder", type=click.Path(file_okay=False, path_type=Path))
@click.option("-t", "--trial", "number", type=int, default=1, show_default=True,
              help="Which trial: its number in `aa show DIR --list` (the order of results.jsonl).")
@click.option("--list", "as_list", is_flag=True, help="List the folder's trials, one a line.")
@click.option("--steps", is_flag=True, help="Also every executed step, with its start and duration.")
@click.option("--picture", type=click.Path(dir_okay=False, path_type=Path), default=None,
              help="Where to draw the timeline (default: DIR/timeline-K.png).")
@click.option("--no-picture", is_flag=True, help="Draw no timeline.")
@click.option("--json", "as_json", is_flag=True, help="Print the trial's record from results.jsonl as JSON.")
def command(folder: Path, number: int, as_list: bool, steps: bool, picture: Path | None, no_picture: bool,
            as_json: bool) -> None:
    """Look inside one trial of the results folder FOLDER: today's tasks, what was
    anticipated at each and whether it was right, every plan made (its tasks, status and
    cost), the interruptions; and its timeline picture (where the agent was, when each
    task was done), drawn from results.jsonl into FOLDER/timeline-K.png."""
    records = _records(folder)
    if as_list:
        for line in trial_list(records):
            click.echo(line)
        return
    if not 1 <= number <= len(records):
        raise BadInput(f"--trial {number}: {folder} has trials 1 to {len(records)} (`aa show {folder} --list`)")
    record = records[number - 1]
    if as_json:
        click.echo(json.dumps(record, indent=2))
        return
    click.echo(f"trial {number} of {len(records)}: {record.get('kind', 'episodes')}, cell {_cell(record)}, "
               f"repetition {record.get('repetition')}, seed {record.get('seed')} (key {record.get('key')})")
    if record.get("routine"):
        click.echo(f"routine ({len(record['routine'])} tasks): {', '.join(record['routine'])}")
    episodes = [(m, record[m]) for m in ("anticipating", "myopic") if isinstance(record.get(m), dict)]
    for mode, e in episodes:
        label = f"anticipating, k={e.get('horizon')}" if mode == "anticipating" else "myopic"
        click.echo("")
        for line in episode_lines(label, e, steps):
            click.echo(line)
    if record.get("ratios"):
        r = record["ratios"]
        click.echo(f"\nanticipating / myopic: execution time {_s(r.get('execution_time'), 3)}, "
                   f"plan length {_s(r.get('plan_length'), 3)}")
    if record.get("ratios_note"):
        click.echo(f"\n{record['ratios_note']}")
    if record.get("experiments"):
        click.echo("")
        for line in experiment_lines(record):
            click.echo(line)
    if episodes and not no_picture:
        from ..report import draw_timeline
        from ..runfolder import load

        path = draw_timeline(record, load(folder), picture or folder / f"timeline-{number}.png")
        click.echo(f"\ntimeline: {path}")
    if len(records) > 1:
        click.echo(f"({len(records)} trials in {folder}: `aa show {folder} --list`, `--trial K`)")
