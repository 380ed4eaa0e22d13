"""The periodic box: Hasimoto's self mobility, the Ewald split's independence of xi, the fast split Ewald action and
the positively split Brownian noise against the dense reference (particles/periodic.py, particles/_periodic_ewald.py).
The generic geometry checks (symmetry, positivity, divergences, in-plane restriction) run in test_geometry.py."""

from __future__ import annotations

import numpy as np
import pytest

import particles
from particles import _periodic_ewald as E
from particles.periodic import Periodic

B, ETA = 1.0, 1.0
MU0 = 1 / (6 * np.pi * ETA * B)
MUR0 = 1 / (8 * np.pi * ETA * B**3)
#: Hasimoto's constant of the simple cubic lattice (Hasimoto 1959; Beenakker 1986: 2.837297)
HASIMOTO = 2.8372974794806


def _spheres(rng, n, box, min_gap=2.05, overlap=None):
    """n centres in the box with centre distances (minimum images) > min_gap b; ``overlap``: put sphere 1 at this
    offset from sphere 0 (r < 2b: the RPY overlap form)."""
    box = np.asarray(box, float)
    pos = []
    while len(pos) < n:
        x = rng.uniform(0, 1, 3) * box
        if all(np.linalg.norm((x - p) - box * np.round((x - p) / box)) > min_gap * B for p in pos):
            pos.append(x)
    pos = np.array(pos)
    if overlap is not None:
        pos[1] = pos[0] + np.asarray(overlap, float)
    return pos


@pytest.mark.parametrize("L", [4.5, 10.0, 25.0])
def test_self_mobility_is_hasimotos(L):
    """A sphere and its images in a cube: ``mu_T (1 - 2.837297 b/L + (4 pi/3) b^3/L^3)`` exactly for RPY
    (the images are farther than 2b, where RPY is ``(1 + b^2 lap/3)`` Oseen; Hasimoto's series has nothing more), and
    ``mu_R (1 - (4 pi/3) b^3/L^3)`` (docs/conventions.md section 15: the rotlet lattice sum is zero by cubic
    symmetry, the dropped k = 0 mode gives ``-1/(6 eta V)``)."""
    g = Periodic(B, ETA, L)
    s = g.self_mobility(np.zeros((1, 3)))[0]
    x = B / L
    assert np.allclose(np.diag(s)[:3], MU0 * (1 - HASIMOTO * x + 4 * np.pi / 3 * x**3), rtol=1e-13, atol=0)
    assert np.allclose(np.diag(s)[3:], MUR0 * (1 - 4 * np.pi / 3 * x**3), rtol=1e-13, atol=0)
    assert np.count_nonzero(s - np.diag(np.diag(s))) == 0


def test_dense_sum_does_not_depend_on_the_splitting():
    """The explicit sums at three splitting parameters agree to round-off, in a non-cubic box, with an overlapping
    pair (r < 2b, inside the reach of the real-space part) and pairs across the boundary."""
    rng = np.random.default_rng(1)
    box = (7.0, 8.0, 9.5)
    pos = _spheres(rng, 6, box, overlap=(1.4, 0.3, -0.2))
    pos[2] = pos[3] - (box[0] - 0.6, 0.0, 0.0)  # its minimum image is 2.1 b... away across x
    m = [E.dense_mobility(pos, B, ETA, box, xi=xi) for xi in (0.45, 1.2, 3.0)]
    scale = np.abs(m[0]).max()
    assert np.abs(m[1] - m[0]).max() < 1e-13 * scale
    assert np.abs(m[2] - m[0]).max() < 1e-13 * scale
    assert np.linalg.eigvalsh(m[1]).min() > 0


def test_wave_part_tends_to_rpy_with_its_overlap_forms():
    """As xi grows the wave-space part is the whole transform: its inverse transform converges (as 1/xi) to the RPY
    tensors of greens.unbounded, including the overlap forms of Wajnryb et al. (r < 2b) -- a wrong overlap form
    would leave a finite difference."""
    r = np.array([0.4, 1.2, 1.9, 2.0, 2.6, 4.0])
    rpy = np.array(E._rpy_radial(r, B, ETA))
    err = [np.abs(np.array(E.wave_radial(r, B, ETA, xi)) - rpy).max() / MU0 for xi in (20.0, 40.0, 80.0)]
    assert err[2] < 2e-5
    assert err[1] < 0.6 * err[0] and err[2] < 0.6 * err[1]


@pytest.mark.parametrize("tol", [1e-4, 1e-8])
def test_fast_action_is_the_dense_sum_within_tol(tol):
    """Real space on a neighbour list + wave space by NUFFT: max error <= tol * max|result| for forces and torques,
    positions anywhere (wrapped), a non-cubic box, an overlapping pair."""
    rng = np.random.default_rng(2)
    box = (13.0, 14.0, 15.0)
    g = Periodic(B, ETA, box, tol=tol)
    assert g.ewald_parameters(25)["fast"]
    pos = _spheres(rng, 25, box, overlap=(1.5, 0.2, 0.1)) + rng.integers(-2, 3, (25, 3)) * np.array(box)
    f, t = rng.standard_normal((25, 3)), rng.standard_normal((25, 3))
    want = g.mobility_matrix(pos) @ np.concatenate([f.ravel(), t.ravel()])
    V, W = g.apply_mobility(pos, forces=f, torques=t)
    err = np.abs(np.concatenate([V.ravel(), W.ravel()]) - want).max() / np.abs(want).max()
    assert err < tol
    # the splitting parameter changes nothing beyond tol
    g2 = Periodic(B, ETA, box, tol=tol, xi=1.25 * g.xi)
    assert g2.ewald_parameters(25)["fast"] and g2.r_cut < g.r_cut
    V2, W2 = g2.apply_mobility(pos, forces=f, torques=t)
    assert np.abs(np.concatenate([V2.ravel(), W2.ravel()]) - want).max() < tol * np.abs(want).max()


def test_small_box_falls_back_to_the_dense_sum():
    g = Periodic(B, ETA, 4.5, tol=1e-6)
    assert not g.ewald_parameters(2)["fast"]
    pos = np.array([[0.5, 0.5, 0.5], [2.9, 1.0, 0.2]])
    f = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.5]])
    V, _ = g.apply_mobility(pos, forces=f)
    assert np.allclose(V.ravel(), (g.mobility_matrix(pos) @ np.r_[f.ravel(), np.zeros(6)])[:6], rtol=1e-14, atol=0)


@pytest.mark.slow
def test_brownian_sample_has_the_mobility_as_covariance():
    """Wave space by random fluctuating stresses + real space by Lanczos: the sample covariance of 600 samples equals
    the dense mobility within 5 standard errors per entry (sqrt((M_aa M_bb + M_ab^2)/S)); the wave part alone (the
    real part carries 2/3 of the rotational self mobility here) misses it by ~11 standard errors."""
    rng = np.random.default_rng(3)
    g = Periodic(B, ETA, 10.0, tol=1e-2)
    assert g.ewald_parameters(2)["fast"]
    pos = np.array([[1.0, 1.0, 1.0], [3.1, 1.5, 0.9]])
    m = g.mobility_matrix(pos)
    s = 600
    x = g.brownian_sample(pos, rng, size=s)
    c = x.T @ x / s
    se = np.sqrt((np.outer(np.diag(m), np.diag(m)) + m**2) / s)
    assert np.abs((c - m) / se).max() < 5
    wave = g._wave_noise(np.mod(pos, g.box), rng, s)
    cw = wave.T @ wave / s
    assert np.abs(np.diag(cw) - np.diag(m)).max() / np.diag(se).max() > 6  # the test sees a missing part


def test_real_operator_with_stored_pair_coefficients_equals_the_real_space_apply(rng):
    """The Lanczos operator (pair coefficients evaluated once) is the real-space action of apply_mobility (1e-14)."""
    g = Periodic(B, ETA, 14.0, tol=1e-4)
    n = 300
    pos = rng.uniform(0, 14.0, (n, 3))
    g._configure(n, g.NOISE_NEIGHBOURS)
    f, t = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    v, w = g._real_apply(pos, f, t)
    got = g._real_operator(pos)(np.concatenate([f.ravel(), t.ravel()]))
    want = np.concatenate([v.ravel(), w.ravel()])
    assert np.abs(got - want).max() <= 1e-14 * np.abs(want).max()
    assert g._pairs(pos)[0].sum() > 10 * n  # neighbours do interact


def test_registered_and_validated():
    assert particles.geometry.get("periodic") is Periodic
    g = Periodic(B, ETA, (10, 11, 12))
    assert g.volume == pytest.approx(1320.0) and "box=(10.0, 11.0, 12.0)" in repr(g)
    assert np.allclose(g.wrap([[-1.0, 23.0, 5.0]]), [[9.0, 1.0, 5.0]])
    for bad in (2.0, (10, 10), (10, -1, 10), np.nan, "x"):
        with pytest.raises(ValueError, match="box"):
            Periodic(B, ETA, bad)
    for bad in (0.0, 1e-13, 0.1):
        with pytest.raises(ValueError, match="tol"):
            Periodic(B, ETA, 10, tol=bad)
    modes = particles.SlipModes.uniaxial([[1.0, 0, 0]], radius=B, vs=1.0, V2s=0.5)
    with pytest.raises(NotImplementedError, match="2s"):
        g.apply_propulsion(np.zeros((1, 3)), modes)
    vs = particles.SlipModes.uniaxial([[0.0, 1.0, 0]], radius=B, vs=2.0)
    V, _ = g.rigid_body_motion(np.zeros((1, 3)), modes=vs)
    assert np.allclose(V, [[0.0, 2.0, 0.0]])


def test_hydrodynamic_kind_in_the_box():
    """One Euler step at kT = 0 with a periodic WCA repulsion is ``mu . F_WCA dt`` (minimum images, a pair across
    the boundary); with noise='split' and kT > 0 the step's covariance is the geometry's sampler's (reproducible per
    seed); a WCA without the box and noise='split' on a geometry without a sampler are refused."""
    from particles import fields
    from particles.brownian.hydro import make_hydrodynamic_integrator

    box = 12.0
    g = Periodic(B, ETA, box, tol=1e-8)
    pos = np.array([[0.3, 5.0, 5.0], [10.4, 5.2, 5.1], [6.0, 6.0, 6.0], [8.1, 6.2, 5.9]])  # 0-1 across x
    wca = fields.WCA(1.0, 2.2 * B, box=box)
    F, _ = wca.forces_torques(pos, None)
    assert np.abs(F[0]).max() > 0.1 and np.allclose(F.sum(0), 0, atol=1e-12)
    init, step = make_hydrodynamic_integrator(g, kT=0.0, dt=1e-3, fields=wca)
    st = init(pos, np.tile([1.0, 0, 0], (4, 1)), seed=1)
    step(st, 1)
    V, _ = g.apply_mobility(pos, forces=F)
    assert np.allclose(st.positions[0] - pos, V * 1e-3, rtol=0, atol=1e-14)  # round-off of pos + dx
    init, step = make_hydrodynamic_integrator(g, kT=1.0, dt=1e-3, fields=wca, noise="split")
    a, c = init(pos, np.tile([1.0, 0, 0], (4, 1)), seed=7), init(pos, np.tile([1.0, 0, 0], (4, 1)), seed=7)
    step(a, 2)
    step(c, 2)
    assert np.array_equal(a.positions, c.positions) and not np.allclose(a.positions, pos)
    with pytest.raises(ValueError, match="box"):
        make_hydrodynamic_integrator(g, kT=0.0, dt=1e-3, fields=fields.WCA(1.0, 2.2 * B))
    with pytest.raises(ValueError, match="split"):
        make_hydrodynamic_integrator(particles.Unbounded(B, ETA), kT=1.0, dt=1e-3, noise="split")
