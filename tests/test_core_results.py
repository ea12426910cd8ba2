"""The results store: append-and-flush, repair after a kill, resume, no secrets."""

from __future__ import annotations

import json

from aa_framework.results import ResultStore, latest, scrub


def test_append_is_visible_at_once(tmp_path):
    store = ResultStore(tmp_path)
    store.append({"key": "a", "x": 1})
    # another reader sees the line without the store being closed
    assert json.loads((tmp_path / "results.jsonl").read_text()) == {"key": "a", "x": 1}
    store.append({"key": "b", "x": 2})
    assert store.done() == {"a", "b"}


def test_a_line_cut_by_a_kill_is_dropped_on_open(tmp_path):
    path = tmp_path / "results.jsonl"
    path.write_text('{"key": "a"}\n{"key": "b", "x": [1, 2')
    store = ResultStore(tmp_path)
    assert store.done() == {"a"}
    store.append({"key": "b"})
    assert [r["key"] for r in store.records()] == ["a", "b"]
    assert path.read_text().count("\n") == 2


def test_errors_go_apart_and_do_not_count_as_done(tmp_path):
    store = ResultStore(tmp_path)
    store.append_error({"key": "a", "error": "boom"})
    assert store.done() == set()
    assert "boom" in (tmp_path / "errors.jsonl").read_text()


def test_secrets_never_reach_results(tmp_path):
    rec = {"key": "a", "options": {"api_key": "sk-123", "api_key_env": "OPENAI_API_KEY", "max_tokens": 5},
           "headers": [{"Authorization": "Bearer x"}]}
    cleaned = scrub(rec)
    assert cleaned["options"] == {"api_key": "***", "api_key_env": "OPENAI_API_KEY", "max_tokens": 5}
    assert cleaned["headers"] == [{"Authorization": "***"}]
    store = ResultStore(tmp_path)
    store.append(rec)
    text = (tmp_path / "results.jsonl").read_text()
    assert "sk-123" not in text and "Bearer" not in text


def test_latest_keeps_one_record_per_key():
    assert latest([{"key": "a", "v": 1}, {"key": "b"}, {"key": "a", "v": 2}]) == [{"key": "a", "v": 2}, {"key": "b"}]
