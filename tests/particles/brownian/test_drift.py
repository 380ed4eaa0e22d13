"""In-plane divergence of the RPY mobility (monolayer drift) against finite differences of mobility_matrix."""

import numpy as np
import pytest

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


@pytest.mark.slow
def test_rfd_drift_in_a_plane_estimates_the_in_plane_divergence():
    """The Python hydro path with drift="rfd" in a plane: the mean one-step displacement of force-free spheres is
    kT dt div_2D(M) (random finite differences drawn in the plane; drawn in 3D they would estimate div_3D = 0)."""
    from particles.brownian.hydro import make_hydrodynamic_integrator

    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    pos = np.array([[0.0, 0, 0], [2.2, 0.4, 0], [0.5, 2.5, 0]])
    ori = np.tile([1.0, 0, 0], (3, 1))
    dt, m = 0.2, 1500
    out = {}
    for drift in ("rfd", "none"):  # same seed: the same Brownian displacements (drawn before the RFD's numbers)
        init, step = make_hydrodynamic_integrator(fluid, kT=1.0, dt=dt, plane=(0, 0, 1), drift=drift, max_jump=50.0)
        out[drift] = step(init(pos, ori, realizations=m, seed=9), 1).positions
    disp = (out["rfd"] - out["none"])[..., :2]  # = kT dt x (one RFD estimate) per realization
    mean = disp.mean(axis=0)
    se = disp.std(axis=0, ddof=1) / np.sqrt(m)
    want = dt * monolayer_rpy_divergence(fluid)(pos)[:9].reshape(3, 3)[:, :2]
    assert np.all(np.abs(mean - want) < 4.5 * se)
    assert np.abs(want).max() > 6 * se.max()  # the drift is resolved, so a zero estimate would fail
