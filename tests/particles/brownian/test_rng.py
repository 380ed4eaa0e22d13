"""Per-realization streams: normal variates have the standard normal law; streams are independent."""

import numpy as np
from numba import njit
from scipy import stats

from particles.brownian.rng import normal, stream_states, uniform


@njit
def _draw(s, n, out):
    for k in range(n):
        out[k] = normal(s)


@njit
def _draw_u(s, n, out):
    for k in range(n):
        out[k] = uniform(s)


def test_ziggurat_normal_law():
    x = np.empty(2_000_000)
    _draw(stream_states(5, 1)[0], len(x), x)
    n = len(x)
    assert abs(x.mean()) < 5 / np.sqrt(n)
    assert abs(x.var() - 1) < 5 * np.sqrt(2 / n)
    assert abs(stats.kurtosis(x)) < 5 * np.sqrt(24 / n)
    for a in (1.0, 2.5, 3.5, 4.0):  # tails, including beyond the ziggurat base R = 3.44
        p = 2 * stats.norm.sf(a)
        assert abs(np.mean(np.abs(x) > a) - p) < 5 * np.sqrt(p * (1 - p) / n)
    assert stats.kstest(x, "norm").pvalue > 1e-4


def test_streams_are_uncorrelated_and_reproducible():
    states = stream_states(42, 4)
    draws = []
    for s in states:
        u = np.empty(100_000)
        _draw_u(s, len(u), u)
        draws.append(u)
    c = np.corrcoef(draws)
    assert np.all(np.abs(c[~np.eye(4, dtype=bool)]) < 5 / np.sqrt(100_000))
    np.testing.assert_array_equal(stream_states(42, 4), stream_states(42, 4))
    np.testing.assert_array_equal(stream_states(42, 2, first=2), stream_states(42, 4)[2:])
    assert not np.array_equal(stream_states(42, 1), stream_states(43, 1))
