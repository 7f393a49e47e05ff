import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from videoloop.similarity import (
    banded_distances,
    binomial_weights,
    dense_to_lags,
    distance_matrix,
    filter_diagonals,
    filter_lags,
    future_cost,
    prune_transitions,
    transition_probabilities,
)


def _features(n=120, d=30, seed=0):
    return np.random.default_rng(seed).normal(size=(n, d)).astype(np.float32)


def test_distance_matrix_matches_broadcast():
    f = _features()
    ref = np.sqrt(((f[:, None].astype(np.float64) - f[None]) ** 2).sum(-1))
    np.testing.assert_allclose(distance_matrix(f), ref, rtol=1e-4, atol=1e-3)


@settings(derandomize=True, max_examples=25, deadline=None)
@given(n=st.integers(3, 80), lag=st.integers(0, 90), seed=st.integers(0, 5))
def test_banded_equals_dense_on_the_band(n, lag, seed):
    f = _features(n, 7, seed)
    valid = np.random.default_rng(seed).random(n) > 0.15
    dense = distance_matrix(f, valid=valid)
    band = banded_distances(f, max_lag=lag, valid=valid)
    ref = dense_to_lags(dense, max_lag=lag)
    assert band.shape == (n, lag + 1)
    np.testing.assert_array_equal(np.isnan(band), np.isnan(ref))
    np.testing.assert_allclose(band, ref, rtol=1e-4, atol=2e-3)


def test_banded_blocks_cover_long_clips():
    f = _features(2600, 5, 1)  # more than one block of rows
    band = banded_distances(f, max_lag=40)
    ref = dense_to_lags(distance_matrix(f), max_lag=40)
    np.testing.assert_allclose(band, ref, rtol=1e-4, atol=2e-3, equal_nan=True)


def test_binomial_weights():
    np.testing.assert_allclose(binomial_weights(1), [0.5, 0.5])
    np.testing.assert_allclose(binomial_weights(2), np.array([1, 3, 3, 1]) / 8)


def test_filter_is_a_weighted_diagonal_sum_and_ends_are_invalid():
    f = _features(40, 6)
    d = distance_matrix(f)
    dp = filter_diagonals(d, m=2)
    w = binomial_weights(2)
    i, j = 10, 25
    expect = sum(w[t] * d[i + k, j + k] for t, k in enumerate(range(-2, 2)))
    assert dp[i, j] == pytest.approx(expect, rel=1e-5)
    assert np.isnan(dp[0, 5]) and np.isnan(dp[1, 7]) and np.isnan(dp[39, 20])
    assert np.isfinite(dp[2, 7])
    # lag form gives the same numbers
    np.testing.assert_allclose(
        filter_lags(dense_to_lags(d, max_lag=15), m=2),
        dense_to_lags(dp, max_lag=15),
        rtol=1e-5,
        equal_nan=True,
    )


def test_filter_keeps_dynamics_of_a_pendulum():
    # a pendulum: position x = cos(phase); frames at the same x but swinging the
    # other way must not match once the filter sees neighbouring frames
    t = np.arange(120)
    x = np.cos(2 * np.pi * t / 40)
    f = np.stack([x], axis=1).astype(np.float32)
    d = distance_matrix(f)
    dp = filter_diagonals(d, m=2)
    # frame 10 (x=0, moving down) vs frame 30 (x=0, moving up): same picture
    assert d[10, 30] < 1e-3
    assert dp[10, 30] > 0.1
    assert dp[10, 50] < 1e-3  # one full period later: same motion


def test_transition_probabilities_prefer_the_matching_successor():
    t = np.arange(90)
    f = np.stack([np.cos(2 * np.pi * t / 30), np.sin(2 * np.pi * t / 30)], 1).astype(np.float32)
    dp = filter_diagonals(distance_matrix(f), m=1)
    p = transition_probabilities(dp)
    rows = p.sum(1)
    assert np.allclose(rows[np.isfinite(dp[1:]).any(1).nonzero()[0]], 1, atol=1e-5)
    # from frame 40 the best jump is to a frame like 41: 11 or 71 (period 30)
    j = int(np.argmax(p[40]))
    assert j % 30 == 41 % 30


def test_future_cost_penalises_dead_ends_and_converges():
    # a cycle that, from frame 60 on, drifts away into frames like no other:
    # once there, there is no cheap way back, so arriving there costs more
    t = np.arange(90)
    drift = np.where(t >= 60, (t - 60) * 0.4, 0.0)
    f = np.stack([np.cos(2 * np.pi * t / 20), np.sin(2 * np.pi * t / 20), drift], 1).astype(np.float32)
    dp = filter_diagonals(distance_matrix(f), m=1)
    dpp, iters = future_cost(dp, p=1.0, alpha=0.99)
    assert iters > 1
    future = dpp[10] - dp[11]  # the anticipated part (p=1), independent of the row
    assert np.isfinite(future[2:85]).all()
    assert future[75] > future[30] + 3.0  # escaping from 75 costs about its drift, 6


def test_prune_keeps_local_minima_below_threshold():
    dp = np.array([[3, 1, 3, 2, 5]], np.float32)
    keep = prune_transitions(dp, threshold=2.5)
    assert keep.tolist() == [[False, True, False, True, False]]
