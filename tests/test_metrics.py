"""anticipation_scores against cases worked out by hand."""

import pytest

from aa_framework.metrics import KEYS, anticipation_scores, mean_scores

ACTIVITIES = {
    "A": ["a1", "a2", "a3", "a4"],
    "B": ["b1", "b2", "b3"],
    "C": ["c1", "c2"],
    "D": ["d1", "d2"],  # not chosen: must not count in the KRCC average
}
# observed today: a1, b1, c1; the truth is the rest of those activities
TRUTH = ["a2", "a3", "a4", "b2", "b3", "c2"]


def test_keys_are_the_papers_measures():
    assert tuple(anticipation_scores(TRUTH, TRUTH, ACTIVITIES)) == KEYS


def test_interleaved_but_in_order_is_a_success():
    s = anticipation_scores(["b2", "a2", "c2", "a3", "b3", "a4"], TRUTH, ACTIVITIES)
    assert s == {"miss_ratio": 0.0, "poc": 1.0, "krcc": 1.0, "incorrect": 0.0, "repeats": 0.0, "success": 1.0}


def test_swap_and_miss():
    # c2 missed (1 of 6); in A, a3 comes before a2: pairs (a2,a3) discordant,
    # (a2,a4) and (a3,a4) concordant -> tau = (2 - 1) / 3; B in order -> 1; C has no
    # anticipated task -> 1. KRCC = (1/3 + 1 + 1) / 3 = 7/9
    s = anticipation_scores(["a3", "a2", "a4", "b2", "b3"], TRUTH, ACTIVITIES)
    assert s["miss_ratio"] == pytest.approx(1 / 6)
    assert s["poc"] == 0.0
    assert s["krcc"] == pytest.approx(7 / 9)
    assert s["incorrect"] == 0 and s["repeats"] == 0
    assert s["success"] == 0.0


def test_incorrect_repeats_and_reversed_activity():
    # x is unknown, b1 was already observed: 2 incorrect. a2 twice: 1 repeat (its first
    # position counts for order). B reversed: tau -1; A in order: 1; C: one task -> 1.
    predicted = ["a2", "x", "a2", "b1", "b3", "b2", "c2", "a3", "a4"]
    s = anticipation_scores(predicted, TRUTH, ACTIVITIES)
    assert s["miss_ratio"] == 0.0
    assert s["incorrect"] == 2.0
    assert s["repeats"] == 1.0
    assert s["poc"] == 0.0
    assert s["krcc"] == pytest.approx(1 / 3)
    assert s["success"] == 0.0


def test_repeat_alone_spoils_success_but_not_order():
    s = anticipation_scores(["a2", "a3", "a3", "a4", "b2", "b3", "c2"], TRUTH, ACTIVITIES)
    assert (s["miss_ratio"], s["poc"], s["krcc"], s["repeats"], s["success"]) == (0.0, 1.0, 1.0, 1.0, 0.0)


def test_nothing_anticipated():
    s = anticipation_scores([], TRUTH, ACTIVITIES)
    assert s == {"miss_ratio": 1.0, "poc": 1.0, "krcc": 1.0, "incorrect": 0.0, "repeats": 0.0, "success": 0.0}


def test_four_tasks_fully_reversed():
    acts = {"W": ["w0", "w1", "w2", "w3", "w4"]}
    s = anticipation_scores(["w4", "w3", "w2", "w1"], ["w1", "w2", "w3", "w4"], acts)
    assert s["krcc"] == pytest.approx(-1.0)
    assert s["poc"] == 0.0 and s["miss_ratio"] == 0.0


def test_one_transposition_in_four():
    # true w1 w2 w3 w4, anticipated w1 w3 w2 w4: 5 concordant, 1 discordant of 6 -> 4/6
    acts = {"W": ["w1", "w2", "w3", "w4"]}
    s = anticipation_scores(["w1", "w3", "w2", "w4"], ["w1", "w2", "w3", "w4"], acts)
    assert s["krcc"] == pytest.approx(4 / 6)


def test_extra_tasks_outside_activities_form_their_own_group():
    truth = ["a2", "set_up_laptop", "prepare_clothes"]
    ok = anticipation_scores(["set_up_laptop", "a2", "prepare_clothes"], truth, ACTIVITIES)
    assert ok["success"] == 1.0
    swapped = anticipation_scores(["prepare_clothes", "a2", "set_up_laptop"], truth, ACTIVITIES)
    assert swapped["poc"] == 0.0
    # groups: A [a2] -> 1, extras reversed -> -1: mean 0
    assert swapped["krcc"] == pytest.approx(0.0)


def test_mean_scores():
    rows = [
        anticipation_scores(TRUTH, TRUTH, ACTIVITIES),
        anticipation_scores([], TRUTH, ACTIVITIES),
    ]
    m = mean_scores(rows)
    assert m["miss_ratio"] == 0.5 and m["success"] == 0.5 and m["poc"] == 1.0
    assert mean_scores([])["krcc"] is None
