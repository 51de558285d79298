"""Damage-equivalent track selection (thesis Section 3.2.3, Eq. 3.4-3.13)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from testsupport.equivalent_enumeration import enumerate_selection

from replay.equivalent import EquivalentTrackError, select_equivalent


def test_single_load_hand_example() -> None:
    # One load, five segments with damages 5, 1, 3, 0.5, 0.5 (total 10):
    # p = 0.8 needs 8 -> segments {0, 2} (5 + 3), two segments.
    s = select_equivalent(np.array([5.0, 1.0, 3.0, 0.5, 0.5]), 0.8)
    assert s.selected == (0, 2) and s.optimal
    assert s.d_res.tolist() == [8.0] and s.share.tolist() == [0.8]


def test_tie_on_count_goes_to_the_highest_d_comp() -> None:
    # Two loads, totals 10 and 9.5, p = 0.5: with two segments only {0, 2}
    # (5, 6; d_comp 11) and {2, 3} (5, 5.5; d_comp 10.5) reach both shares;
    # the higher d_comp wins (Eq. 3.13).
    d = np.array([[4.0, 1.0], [1.0, 3.0], [1.0, 5.0], [4.0, 0.5]])
    s = select_equivalent(d, 0.5)
    assert s.segments == 2
    assert s.selected == enumerate_selection(d, 0.5)[0] == (0, 2)
    assert s.d_comp == pytest.approx(11.0)


def test_p_per_load_and_p_one() -> None:
    d = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 1.0]])
    assert select_equivalent(d, [1.0, 0.5]).selected in ((0, 1, 2), (0, 1, 3))
    assert select_equivalent(d, 1.0).selected == (0, 1, 2, 3)


@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 10_000), h=st.integers(2, 11), n=st.integers(1, 4),
       p=st.floats(0.05, 1.0))
def test_equals_the_thesis_enumeration(seed: int, h: int, n: int, p: float) -> None:
    # The thesis' combinatorial algorithm is the oracle on small instances.
    d = np.random.default_rng(seed).lognormal(0.0, 1.5, (h, n))
    s = select_equivalent(d, p)
    best, best_comp = enumerate_selection(d, p)
    assert s.segments == len(best)
    assert s.d_comp == pytest.approx(best_comp, rel=1e-12)
    assert np.all(d[list(s.selected)].sum(axis=0) >= p * d.sum(axis=0))  # float64 feasible


def test_feasibility_holds_in_float64_at_the_edge() -> None:
    # Shares that sit exactly on p after normalisation: the result must reach
    # p of the raw totals, not just within the solver's tolerance.
    d = np.array([[1e-9, 3.0], [3e-9, 1.0], [1e-9, 1e12], [5e-9, 2.0]])
    for p in (0.2, 0.5, 0.8, 0.999999):
        s = select_equivalent(d, p)
        assert np.all(d[list(s.selected)].sum(axis=0) >= p * d.sum(axis=0))


@pytest.mark.parametrize(("damage", "p", "message"), [
    (np.array([[1.0], [-1.0]]), 0.5, "negative"),
    (np.array([[1.0], [np.nan]]), 0.5, "missing or not finite"),
    (np.array([[1.0, 0.0], [2.0, 0.0]]), 0.5, "zero total damage"),
    (np.array([[1.0], [2.0]]), 0.0, r"\(0, 1\]"),
    (np.array([[1.0], [2.0]]), 1.5, r"\(0, 1\]"),
    (np.zeros((0, 2)), 0.5, "at least one segment"),
])
def test_bad_input(damage: np.ndarray, p: float, message: str) -> None:
    with pytest.raises(EquivalentTrackError, match=message):
        select_equivalent(damage, p)


def test_enumeration_refuses_large_tables() -> None:
    with pytest.raises(EquivalentTrackError, match="too slow"):
        enumerate_selection(np.ones((30, 1)), 0.5)


def _written_oracle(d: np.ndarray, p: float, lengths: np.ndarray, follows: np.ndarray,
                    join_m: float) -> tuple[float, float]:
    """Brute force over every subset: the least written length, then the most d_comp."""
    import itertools

    h = d.shape[0]
    target = p * d.sum(axis=0)
    best = (np.inf, -np.inf)
    for k in range(1, h + 1):
        for combo in itertools.combinations(range(h), k):
            idx = list(combo)
            if not np.all(d[idx].sum(axis=0) >= target):
                continue
            pieces = sum(1 for j, i in enumerate(combo)
                         if j == 0 or not (follows[i] and combo[j - 1] == i - 1))
            written = float(lengths[idx].sum() + join_m * pieces)
            comp = float(d[idx].sum())
            if written < best[0] - 1e-9 or (abs(written - best[0]) <= 1e-9 and comp > best[1]):
                best = (written, comp)
    return best


def test_a_join_aware_selection_takes_one_more_segment_to_save_a_join() -> None:
    # Damages 5, 0.9, 5 and 4 of 15 m segments on one road, p = 10/14.9:
    # the thesis takes {0, 2} (two segments, 10 of damage) in two pieces, one
    # join; with a join of 20 m, {0, 1, 2} (one piece of 45 m) is shorter to
    # write than 30 m of segments + 20 m of join.
    d = np.array([5.0, 0.9, 5.0, 4.0])
    lengths = np.full(4, 15.0)
    follows = np.array([False, True, True, True])
    p = 10.0 / d.sum()
    assert select_equivalent(d, p).selected == (0, 2)
    s = select_equivalent(d, p, lengths_m=lengths, follows=follows, join_m=20.0)
    assert s.selected == (0, 1, 2) and s.optimal
    # A short join is not worth a segment: back to the thesis' choice.
    assert select_equivalent(d, p, lengths_m=lengths, follows=follows,
                             join_m=5.0).selected == (0, 2)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10_000), h=st.integers(2, 10), n=st.integers(1, 3),
       p=st.floats(0.05, 1.0), join_m=st.floats(0.5, 40.0))
def test_join_aware_equals_the_brute_force_written_length(seed: int, h: int, n: int, p: float,
                                                           join_m: float) -> None:
    rng = np.random.default_rng(seed)
    d = rng.lognormal(0.0, 1.5, (h, n))
    lengths = rng.choice([5.0, 15.0], h)
    follows = rng.random(h) < 0.7  # some segments start a new track
    follows[0] = False
    s = select_equivalent(d, p, lengths_m=lengths, follows=follows, join_m=join_m)
    x = list(s.selected)
    pieces = sum(1 for j, i in enumerate(x) if j == 0 or not (follows[i] and x[j - 1] == i - 1))
    written = float(lengths[x].sum() + join_m * pieces)
    best_written, _ = _written_oracle(d, p, lengths, follows, join_m)
    assert written == pytest.approx(best_written, abs=1e-9)
    assert np.all(d[x].sum(axis=0) >= p * d.sum(axis=0))


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"join_m": -1.0}, ">= 0 m"),
    ({"join_m": 5.0}, "lengths"),
    ({"join_m": 5.0, "lengths_m": np.ones(2), "follows": np.zeros(3, bool)}, "one entry"),
])
def test_join_aware_bad_input(kwargs: dict, message: str) -> None:
    with pytest.raises(EquivalentTrackError, match=message):
        select_equivalent(np.array([1.0, 2.0, 3.0]), 0.5, **kwargs)
