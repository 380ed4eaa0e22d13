"""In-plane divergence of the RPY mobility (monolayer drift) against finite differences of mobility_matrix."""

import numpy as np

import particles
from particles.brownian.drift import monolayer_rpy_divergence


def test_monolayer_divergence_equals_finite_differences():
    fluid = particles.Unbounded(radius=1.0, viscosity=0.3)
    rng = np.random.default_rng(5)
    pos = np.zeros((6, 3))
    pos[:, :2] = rng.uniform(-4, 4, size=(6, 2))
    pos[1, :2] = pos[0, :2] + [1.2, 0.5]  # one overlapping pair (r < 2b)
    div = monolayer_rpy_divergence(fluid)(pos)
    n, h = len(pos), 1e-5
    want = np.zeros(3 * n)
    for j in range(n):
        for b in range(2):  # in-plane derivatives only
            e = np.zeros_like(pos)
            e[j, b] = h
            dm = (fluid.mobility_matrix(pos + e) - fluid.mobility_matrix(pos - e)) / (2 * h)
            want += dm[: 3 * n, 3 * j + b]
    assert np.allclose(div[: 3 * n], want, atol=1e-7 * np.abs(want).max())
    assert np.abs(want).max() > 1e-3
    assert np.all(div[3 * n:] == 0)
    # 3D: the full divergence vanishes (RPY is divergence-free), the in-plane one does not
    full = np.zeros(3 * n)
    for j in range(n):
        for b in range(3):
            e = np.zeros_like(pos)
            e[j, b] = h
            full += ((fluid.mobility_matrix(pos + e) - fluid.mobility_matrix(pos - e)) / (2 * h))[: 3 * n, 3 * j + b]
    assert np.abs(full).max() < 1e-6 * np.abs(want).max()
