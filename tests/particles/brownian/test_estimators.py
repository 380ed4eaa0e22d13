"""particles.brownian.estimators: the moments named in ``keys`` are those of the full call, to the bit."""

from __future__ import annotations

import numpy as np
import pytest

from particles.brownian import estimators


@pytest.mark.parametrize("m, n", [(1, 1), (2, 1), (257, 1), (64, 3)])
def test_moments_of_some_keys_are_the_full_calls_bits(m, n):
    rng = np.random.default_rng(m + n)
    pos = rng.normal(size=(m, n, 3)) * 3.0
    ori = rng.normal(size=(m, n, 3))
    ori /= np.linalg.norm(ori, axis=-1, keepdims=True)
    centre = [0.25, -0.5, 0.0]
    full = estimators.moments(pos, ori, centres=centre)
    assert set(full) == set(estimators.MOMENTS)
    keys = ("r2", "x4", "r_dot_p", "polar")
    part = estimators.moments(pos, ori, centres=centre, keys=keys)
    assert set(part) == set(keys)
    for key in keys:
        for a, b in zip(full[key], part[key]):
            np.testing.assert_array_equal(a, b)  # NaN where m = 1 on both sides
    r4 = estimators.moments(pos, ori, keys=("r4",))["r4"][0]
    np.testing.assert_allclose(r4, (np.einsum("mna,mna->mn", pos, pos) ** 2).mean(), rtol=1e-14)


def test_unknown_moment_names_the_allowed_keys():
    with pytest.raises(ValueError, match="keys must be names from"):
        estimators.moments(np.zeros((2, 1, 3)), np.ones((2, 1, 3)), keys=("r2", "r6"))
