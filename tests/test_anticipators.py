"""The oracle and the Markov baseline on seeded routines of the household domain."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from aa_framework import AnticipationRequest, BadInput
from aa_framework.registry import registry
from aa_framework.routines import generate_routine
from aa_plugins.markov import END, Chain


@pytest.fixture(scope="module")
def library():
    return registry().build("domain", "household", {}).tasks()


def req(library, observed, horizon=5, seed=0, future=None):
    return AnticipationRequest(observed=observed, horizon=horizon, tasks=library, seed=seed, future=future)


def test_oracle_is_the_true_future_cut_to_the_horizon(library):
    oracle = registry().build("anticipator", "oracle", {})
    day = generate_routine(library, activities=3, seed=4)
    ans = oracle.anticipate(req(library, day[:2], horizon=3, future=day[2:]))
    assert ans.tasks == day[2:5]
    assert oracle.anticipate(req(library, day[:-1], horizon=3, future=day[-1:])).tasks == day[-1:]
    with pytest.raises(BadInput, match="true future"):
        oracle.anticipate(req(library, day[:2]))


def test_chain_counts_transitions_and_day_ends():
    days = [["a", "b", "c"], ["a", "c"], ["b", "c", "a"]]
    chain = Chain(days, ["a", "b", "c"])
    assert chain.pairs() == Counter({("a", "b"): 1, ("b", "c"): 2, ("a", "c"): 1, ("c", "a"): 1,
                                     ("c", END): 2, ("a", END): 1})
    p = chain.probabilities()
    np.testing.assert_allclose(p[0], [0, 1 / 3, 1 / 3, 1 / 3])  # P(. | a): b, c, or the day ends
    np.testing.assert_allclose(p.sum(axis=1), 1.0)


def test_markov_counts_match_the_sampled_routines(library):
    markov = registry().build("anticipator", "markov", {"routines": 100, "activities": 3, "seed": 7})
    chain = markov.chain(library)
    expected: Counter = Counter()
    for i in range(100):
        day = generate_routine(library, activities=3, seed=7 + i)
        expected.update(zip(day, day[1:]))
        expected[(day[-1], END)] += 1
    assert chain.pairs() == expected
    a, b = next(iter(expected))
    total = sum(n for (x, _), n in expected.items() if x == a)
    assert chain.probabilities()[chain.index[a], chain.index[b]] == pytest.approx(expected[(a, b)] / total)
    assert markov.chain(library) is chain  # counted once per library and options


def test_markov_is_deterministic_per_seed_and_follows_the_chain(library):
    markov = registry().build("anticipator", "markov", {})
    chain = markov.chain(library)
    observed = ["get_vegetable", "clean_vegetable"]
    answers = [markov.anticipate(req(library, observed, horizon=6, seed=s)).tasks for s in range(12)]
    assert answers == [markov.anticipate(req(library, observed, horizon=6, seed=s)).tasks for s in range(12)]
    assert len({tuple(a) for a in answers}) > 1  # the seed matters
    for tasks in answers:
        assert 1 <= len(tasks) <= 6
        for x, y in zip([observed[-1], *tasks], tasks):  # every step is a counted transition
            assert chain.count(x, y) > 0


def test_markov_without_observations_starts_where_days_start(library):
    markov = registry().build("anticipator", "markov", {})
    chain = markov.chain(library)
    firsts = {chain.ids[i] for i in np.nonzero(chain.starts)[0]}
    for s in range(5):
        tasks = markov.anticipate(req(library, [], horizon=2, seed=s)).tasks
        assert tasks[0] in firsts


def test_markov_drop_repeats_counts_what_it_dropped(library):
    keep = registry().build("anticipator", "markov", {})
    drop = registry().build("anticipator", "markov", {"drop_repeats": True})
    observed = ["get_vegetable", "clean_vegetable", "cut_vegetable"]
    repeated = dropped = 0
    for s in range(30):
        kept = keep.anticipate(req(library, observed, horizon=12, seed=s)).tasks
        repeated += len(kept) - len(set(kept) - set(observed))
        ans = drop.anticipate(req(library, observed, horizon=12, seed=s))
        assert len(set(ans.tasks)) == len(ans.tasks) and not set(ans.tasks) & set(observed)
        dropped += ans.repeats
    assert repeated > 0 and dropped > 0  # the paper's baseline repeats; drop_repeats removes and counts


def test_markov_rejects_unknown_options():
    with pytest.raises(BadInput, match="unknown option 'days'"):
        registry().build("anticipator", "markov", {"days": 3})


def test_chain_day_end_stops_or_starts_a_new_day():
    import random

    chain = Chain([["a", "b"], ["a", "b"], ["c", "a", "b"]], ["a", "b", "c"])
    rng = random.Random(0)
    # b only ever ended a day
    assert {chain.next("b", rng, "stop") for _ in range(20)} == {END}
    # continuing, a new day starts: a (2 of 3 days) or c (1 of 3)
    after = Counter(chain.next("b", rng, "continue") for _ in range(3000))
    assert set(after) == {"a", "c"}
    assert 0.6 < after["a"] / 3000 < 0.73
    # a's successors never include the day's end when continuing
    assert {chain.next("a", rng, "continue") for _ in range(50)} == {"b"}


def test_markov_fills_the_horizon_unless_told_to_stop_at_day_end(library):
    request = AnticipationRequest(observed=[library.activities["Gardening"][-1]], horizon=12, tasks=library, seed=3)
    going = registry().build("anticipator", "markov", {}).anticipate(request)
    assert len(going.tasks) == 12
    stopping = registry().build("anticipator", "markov", {"day_end": "stop"})
    lengths = {len(stopping.anticipate(request.model_copy(update={"seed": s})).tasks) for s in range(30)}
    assert min(lengths) < 12  # some answers end with the day


def test_oracle_is_certain(library):
    day = generate_routine(library, activities=3, seed=4)
    ans = registry().build("anticipator", "oracle", {}).anticipate(req(library, day[:2], horizon=3, future=day[2:]))
    assert ans.confidence == [1.0, 1.0, 1.0]


def test_markov_confidence_is_each_sampled_transitions_probability(library):
    markov = registry().build("anticipator", "markov", {})
    chain = markov.chain(library)
    p = chain.probabilities()
    starts = chain.starts / chain.starts.sum()
    for s in range(6):
        observed = [] if s % 3 == 0 else ["get_vegetable", "clean_vegetable"][: s % 3]
        ans = markov.anticipate(req(library, observed, horizon=5, seed=s))
        assert len(ans.confidence) == len(ans.tasks)
        prev = observed[-1] if observed else None
        for task, conf in zip(ans.tasks, ans.confidence):
            if prev is None:
                expected = starts[chain.index[task]]
            else:
                row = p[chain.index[prev], :-1]  # day_end: continue leaves the day's end out
                expected = row[chain.index[task]] / row.sum() if row.sum() else starts[chain.index[task]]
            assert conf == pytest.approx(expected)
            prev = task
