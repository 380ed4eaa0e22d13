"""The suspension stress (particles.stress): the one-body stresslets, the interactions from the linear system
against Faxen's law for the stresslet, forced spheres, the dilute stress from the orientation tensor."""

from __future__ import annotations

import numpy as np
import pytest

import particles
from particles.brownian.estimators import moments
from particles.stress import dilute_stress, suspension_stress

B, ETA = 1.0, 1.0 / 6.0
FLUID = particles.Unbounded(radius=B, viscosity=ETA)


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_one_body_stress_is_minus_20_thirds_pi_eta_b2_V2s_per_volume(rng):
    """Sigma^P = (1/V) sum_i -(20/3) pi eta b^2 V2s (p_i p_i - I/3) for the one-body part (Landau-Batchelor; the
    paper's printed -(28/3) is corrected in docs/conventions.md section 3), whatever the other modes."""
    pos = rng.uniform(-20, 20, (5, 3)) + 9 * np.arange(5)[:, None]
    p = _unit(rng.normal(size=(5, 3)))
    v2s = rng.uniform(-1, 1, 5)
    m = particles.SlipModes.uniaxial(p, vs=1.0, V2s=v2s, V3t=0.4, V3a=0.2, V3s=0.1, V4a=0.3)
    s = suspension_stress(FLUID, pos, 4321.0, modes=m)
    want = sum(-(20 / 3) * np.pi * ETA * B**2 * a * (np.outer(q, q) - np.eye(3) / 3) for a, q in zip(v2s, p)) / 4321.0
    np.testing.assert_allclose(s.one_body, want, atol=1e-15)
    np.testing.assert_allclose(s.total, s.one_body + s.interactions, atol=1e-17)
    assert s.order == 1 and s.n_particles == 5 and s.volume == 4321.0
    np.testing.assert_allclose(s.interactions, 0.0, atol=1e-16)  # order 1: no induced stresslets


def test_forces_and_torques_alone_give_no_stress_at_any_order():
    """A Stokeslet and a rotlet have no stresslet: one forced, torqued sphere has zero particle stress; two such
    spheres only through the strain each induces on the other (so: not zero at order > 1)."""
    s = suspension_stress(FLUID, [[0.0, 0.0, 0.0]], 1.0, forces=[[1.0, 2.0, 3.0]], torques=[[0.0, 1.0, 0.5]], order=5)
    np.testing.assert_allclose(s.total, 0.0, atol=1e-15)
    two = suspension_stress(FLUID, [[0.0, 0.0, 0.0], [3.0, 0.5, 0.0]], 1.0, forces=[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
                            order=5)
    assert np.abs(two.total).max() > 1e-3
    np.testing.assert_allclose(two.one_body, 0.0, atol=1e-17)


def test_interactions_far_apart_are_faxen_stresslets():
    """Far apart, sphere i acquires the stresslet (20/3) pi eta b^3 e_j(R_i) of the strain of j's flow (Faxen; the
    b^2 lap/10 correction and the reflections are O(r^-5)): the interactions of two swimmers 30 b apart at order 4
    match it to 0.16 % of its size (b^2/r^2 relative; 0.04 % at twice the distance)."""
    pos = np.array([[0.0, 0.0, 0.0], [24.0, 12.0, 12.0]])
    p = _unit([[0.3, 0.2, 1.0], [1.0, -0.4, 0.2]])
    slip = dict(vs=1.0, V2s=0.8, V3t=0.3)
    m = particles.SlipModes.uniaxial(p, **slip)
    s = suspension_stress(FLUID, pos, 1.0, modes=m, order=4)
    h = 1e-3
    want = np.zeros((3, 3))
    for i, j in ((0, 1), (1, 0)):
        mj = particles.SlipModes.uniaxial(p[j:j + 1], **slip)
        grad = np.empty((3, 3))
        for a in range(3):
            d = np.zeros(3)
            d[a] = h
            up = FLUID.flow(pos[i:i + 1] + d, pos[j:j + 1], modes=mj)[0]
            dn = FLUID.flow(pos[i:i + 1] - d, pos[j:j + 1], modes=mj)[0]
            grad[:, a] = (up - dn) / (2 * h)  # d u_alpha / d x_a
        want += (20 / 3) * np.pi * ETA * B**3 * 0.5 * (grad + grad.T)
    assert np.abs(want).max() > 1e-5
    np.testing.assert_allclose(s.interactions, want, rtol=0, atol=4e-3 * np.abs(want).max())
    np.testing.assert_allclose(s.total, FLUID.particle_stresslets(pos, modes=m, order=4).sum(axis=0), atol=1e-17)


def test_dilute_stress_is_the_mean_one_body_stresslet(rng):
    """dilute_stress(n, <p p - I/3>, V2s) = n <S_one-body> of the same sample (linearity in V^(2s))."""
    p = _unit(rng.normal(size=(300, 3)) + [0.0, 0.0, 1.2])
    q = moments(np.zeros((1, 300, 3)), p[None])["nematic"][0]
    s = FLUID.stresslet(particles.SlipModes.uniaxial(p, V2s=-0.6)).mean(axis=0)
    np.testing.assert_allclose(dilute_stress(FLUID, 0.05, q, -0.6), 0.05 * s, atol=1e-16)
    aligned = dilute_stress(FLUID, 1.0, np.diag([-1 / 3, -1 / 3, 2 / 3]), 1.0)
    assert aligned[2, 2] == pytest.approx(-(20 / 3) * np.pi * ETA * (2 / 3), rel=1e-14)  # extensile: lower zz stress
    np.testing.assert_allclose(dilute_stress(FLUID, 1.0, np.zeros((3, 3)), 1.0), 0.0, atol=0)  # isotropic: none


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="volume"):
        suspension_stress(FLUID, [[0.0, 0.0, 0.0]], -1.0)
    with pytest.raises(ValueError, match="modes describe 2 particles"):
        suspension_stress(FLUID, [[0.0, 0.0, 0.0]], 1.0, modes=particles.SlipModes.uniaxial([[0, 0, 1.0]] * 2, V2s=1))
    with pytest.raises(ValueError, match="number_density"):
        dilute_stress(FLUID, -1.0, np.zeros((3, 3)), 1.0)
    with pytest.raises(ValueError, match="symmetric and traceless"):
        dilute_stress(FLUID, 1.0, np.eye(3), 1.0)
    with pytest.raises(ValueError, match="V2s"):
        dilute_stress(FLUID, 1.0, np.zeros((3, 3)), np.nan)
    with pytest.raises(TypeError, match="particle stresslets"):
        suspension_stress(particles.Wall(radius=B, viscosity=ETA), [[0.0, 0.0, 3.0]], 1.0)


def test_active_pressure_on_an_enclosing_sphere_averages_to_zero(rng):
    """The pressure of Stokes singularities is harmonic outside the spheres and decays at least as r^-2, so its mean
    over any sphere enclosing them vanishes (shell theorem: the mean of 1/|y - x| is 1/a for |x| < a, independent
    of x, and every pressure is a derivative in x of it): trapped swimmers push on an enclosing surface only through
    its angular pattern (p_mean = 0 to quadrature accuracy, against the pattern's size), here with trap forces and
    every slip mode; the pattern's cos(theta) part is exactly the net force's F_z/(4 pi a^2)."""
    n = 4
    pos = rng.uniform(-2.5, 2.5, (n, 3)) + np.array([[0, 0, 0], [0, 0, 5.2], [5.2, 0, 0], [0, 5.2, 0]]) / 2.2
    p = _unit(rng.normal(size=(n, 3)))
    f = -0.7 * pos + np.array([0.0, 0.0, 0.4])
    m = particles.SlipModes.uniaxial(p, vs=1.0, V2s=0.8, V3t=0.4, V3a=0.3, V3s=0.5, V4a=0.6)
    a = 9.0
    x, wx = np.polynomial.legendre.leggauss(48)
    ph = 2 * np.pi * np.arange(96) / 96
    T, P = np.meshgrid(np.arccos(x), ph, indexing="ij")
    y = a * np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3)
    pr = FLUID.pressure(y, pos, forces=f, modes=m).reshape(T.shape)
    w = wx[:, None] * np.full(ph.shape, 1 / (2 * ph.size))  # sums to 1 over the sphere
    mean = (w * pr).sum()
    assert np.abs(pr).max() > 1e-3
    assert abs(mean) < 1e-12 * np.abs(pr).max()
    # degree 1 of the pattern: a Stokeslet at x is -F.grad_y of 1/(4 pi |y - x|) = sum_l |x|^l |y|^-(l+1) P_l, and the
    # gradient of a degree-l exterior harmonic has degree l + 1, so only l = 0 (independent of x) gives degree 1;
    # the slip modes' pressures are derivatives of order >= 2 (degree >= 2): 3 <p cos theta> = F_z/(4 pi a^2) exactly
    c1 = 3 * (w * pr * np.cos(T)).sum()
    want = f.sum(axis=0)[2] / (4 * np.pi * a**2)
    assert c1 == pytest.approx(want, rel=1e-10)
