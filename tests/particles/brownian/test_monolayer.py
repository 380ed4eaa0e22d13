"""Compiled monolayer with hydrodynamic interactions: the mobility, one deterministic step against
particles.Unbounded, and equilibrium (which needs the in-plane drift)."""

import numpy as np
import pytest

import particles
import particles.fields as Fl
from particles.brownian.integrators import SimulationError
from particles.brownian.monolayer import make_monolayer_integrator, monolayer_mobility

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))


def _config(n, seed=0, spread=3.0):
    rng = np.random.default_rng(seed)
    pos = np.zeros((n, 3))
    pos[:, :2] = rng.uniform(-spread, spread, size=(n, 2))
    pos[1, :2] = pos[0, :2] + [1.1, 0.6]  # an overlapping pair
    th = rng.uniform(0, 2 * np.pi, n)
    return pos, np.stack([np.cos(th), np.sin(th), np.zeros(n)], 1)


def test_mobility_is_the_in_plane_block_of_rpy():
    pos, _ = _config(7)
    n = len(pos)
    mob, drift = np.empty((3 * n, 3 * n)), np.empty(2 * n)
    monolayer_mobility(FLUID, np.ascontiguousarray(pos[:, :2]), mob, drift)
    full = FLUID.mobility_matrix(pos)  # (6N, 6N): translations then rotations
    dofs = [3 * i + a for i in range(n) for a in range(2)] + [3 * n + 3 * i + 2 for i in range(n)]
    assert np.allclose(mob, full[np.ix_(dofs, dofs)], rtol=1e-13, atol=1e-15)
    from particles.brownian.drift import monolayer_rpy_divergence

    want = monolayer_rpy_divergence(FLUID)(pos)[: 3 * n].reshape(n, 3)[:, :2].ravel()
    assert np.allclose(drift, want, rtol=1e-13)


def test_deterministic_step_equals_rigid_body_motion():
    pos, ori = _config(6, seed=1)
    k, F0, T0, vs, dt = 0.6, np.array([0.3, -0.2]), 0.4, 1.5, 1e-3
    init, step = make_monolayer_integrator(FLUID, kT=0.0, dt=dt, v0=vs, fields=Fl.HarmonicTraps(k) + Fl.ConstantForce([*F0, 0.0])
                                           + Fl.ConstantTorque([0.0, 0.0, T0]))
    st = step(init(pos, ori, realizations=2, seed=3), 1)
    forces = np.zeros((6, 3))
    forces[:, :2] = -k * pos[:, :2] + F0
    torques = np.zeros((6, 3))
    torques[:, 2] = T0
    V, W = FLUID.rigid_body_motion(pos, forces=forces, torques=torques)
    want = pos[:, :2] + dt * (V[:, :2] + vs * ori[:, :2])
    assert np.allclose(st.positions[0, :, :2], want, rtol=0, atol=1e-14)
    th = np.arctan2(ori[:, 1], ori[:, 0]) + dt * W[:, 2]
    assert np.allclose(st.orientations[0, :, :2], np.stack([np.cos(th), np.sin(th)], 1), atol=1e-14)
    assert np.array_equal(st.positions[0], st.positions[1])


def _equilibrium_x2(drift, seed=11):
    n, k, kT = 4, 1.0, 1.0
    pos = np.zeros((n, 3))
    pos[:, 0] = [-1.0, 0.0, 1.0, 0.5]
    pos[:, 1] = [0.0, 1.0, -0.5, 0.0]
    ori = np.tile([1.0, 0, 0], (n, 1))
    init, step = make_monolayer_integrator(FLUID, kT=kT, dt=5e-3, fields=Fl.HarmonicTraps(k), drift=drift, max_jump=3.0)
    st = step(init(pos, ori, realizations=1200, seed=seed), 600)  # 4 relaxation times 1/(mu_T k)
    acc = []
    for _ in range(6):
        step(st, 100)
        acc.append((st.positions[..., :2] ** 2).mean())
    x2 = np.array(acc)
    return x2.mean(), x2.std(ddof=1) / np.sqrt(len(x2)), kT / k


def test_equilibrium_in_a_trap_needs_the_in_plane_drift():
    """Passive spheres with HI in a harmonic trap relax to the Boltzmann density, <x^2> = kT/k per axis, whatever
    the mobility -- but only with the kT div_2D(M) drift (without it the cloud is compressed)."""
    x2, se, want = _equilibrium_x2(True)
    # statistical error: 1200 x 4 particles x 2 axes per sample, samples 100 steps apart (correlated): ~1 %
    assert abs(x2 / want - 1) < 0.03
    x2_nodrift, _, _ = _equilibrium_x2(False)
    assert x2_nodrift < 0.95 * want


def test_bad_input():
    with pytest.raises(ValueError, match="kT"):
        make_monolayer_integrator(FLUID, kT=-1.0, dt=1e-3)
    with pytest.raises(ValueError, match="dt"):
        make_monolayer_integrator(FLUID, kT=1.0, dt=0.0)
    with pytest.raises(ValueError, match="trap"):
        make_monolayer_integrator(FLUID, kT=1.0, dt=1.0, fields=Fl.HarmonicTraps(10.0))
    init, step = make_monolayer_integrator(FLUID, kT=1.0, dt=1e-3)
    pos, ori = _config(3)
    bad = pos.copy()
    bad[0, 2] = 1.0
    with pytest.raises(ValueError, match="z = 0"):
        init(bad, ori, realizations=2)
    with pytest.raises(ValueError, match="realizations"):
        init(pos, ori)
    init, step = make_monolayer_integrator(FLUID, kT=0.0, dt=1.0, fields=Fl.ConstantForce([50.0, 0.0, 0.0]))
    st = init(pos, ori, realizations=2, seed=0)
    before = st.positions.copy()
    with pytest.raises(SimulationError, match="max_jump"):
        step(st, 1)
    assert np.array_equal(st.positions, before)  # nothing of the failing step applied
