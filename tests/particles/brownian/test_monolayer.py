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


# ---------------------------------------------------------------------------------------------- trap lattices
ETA6 = particles.Unbounded(radius=1.0, viscosity=1 / 6)
LATTICE = Fl.HarmonicTraps.square(2.0, 3, 3, spacing=8.0)
SLIP = dict(V2s=0.3, V3t=0.5)


def _lattice_start(seed=0, spread=np.pi):
    th = np.random.default_rng(seed).uniform(-spread, spread, 9)
    p = np.stack([np.cos(th), np.sin(th), np.zeros(9)], 1)
    return LATTICE.centres + (np.pi / 2) * p, p  # R* = 6 pi eta b vs/k = pi/2


def test_trap_lattice_step_is_the_deterministic_right_hand_side():
    """kT = 0, one Euler step of the 3x3 lattice with slip: R + dt V and theta + dt Omega_z of rigid_body_motion."""
    pos, ori = _lattice_start()
    dt = 0.01
    init, step = make_monolayer_integrator(ETA6, kT=0.0, dt=dt, v0=1.0, slip=SLIP, fields=LATTICE)
    st = step(init(pos, ori, realizations=2, seed=1), 1)
    f, t = LATTICE.forces_torques(pos, ori)
    V, W = ETA6.rigid_body_motion(pos, f, t, particles.SlipModes.uniaxial(ori, vs=1.0, **SLIP))
    np.testing.assert_allclose(st.positions[1], pos + dt * V, rtol=0, atol=1e-14)
    dth = np.angle(np.exp(1j * (np.arctan2(st.orientations[1, :, 1], st.orientations[1, :, 0])
                                - np.arctan2(ori[:, 1], ori[:, 0]))))
    np.testing.assert_allclose(dth, dt * W[:, 2], rtol=0, atol=1e-14)
    assert np.abs(W[:, 2]).max() > 1e-3  # the slip modes' pair torques turn them


def test_trap_lattice_step_with_the_wca_repulsion_is_the_field_s_force():
    """The kernel's compiled WCA (a twin of particles.fields.WCA) gives the field's forces: one Euler step of two
    swimmers 2.1 b apart (inside r_min = 2.2 b) is R + dt V of rigid_body_motion with the traps' and WCA's forces."""
    traps = Fl.HarmonicTraps(1.0, [[0.0, 0, 0], [2.1, 0, 0]])
    wca = Fl.WCA(1.0, 2.2)
    pos = np.array([[0.0, 0, 0], [2.1, 0, 0]])
    ori = np.array([[0.6, 0.8, 0], [-1.0, 0, 0]])
    dt = 1e-3
    init, step = make_monolayer_integrator(ETA6, kT=0.0, dt=dt, v0=1.0, slip=SLIP, fields=traps + wca)
    st = step(init(pos, ori, realizations=1, seed=1), 1)
    f = traps.forces_torques(pos, ori)[0] + wca.forces_torques(pos, ori)[0]
    assert np.abs(wca.forces_torques(pos, ori)[0]).max() > 0.5
    V, _ = ETA6.rigid_body_motion(pos, f, None, particles.SlipModes.uniaxial(ori, vs=1.0, **SLIP))
    np.testing.assert_allclose(st.positions[0], pos + dt * V, rtol=0, atol=1e-14)


def test_trap_lattice_at_vanishing_noise_follows_the_deterministic_orbit():
    """kT -> 0: the ensemble follows integrate_deterministic's orbit of the 3x3 lattice, with the Euler error of
    first order in dt (halving dt halves it)."""
    from particles.brownian.deterministic import integrate_deterministic

    pos, ori = _lattice_start(3, spread=0.5)  # near the paper's start (every p along x): no collisions
    t_end = 40.0
    ref = integrate_deterministic(ETA6, pos, ori, (0, t_end), fields=LATTICE, v0=1.0, slip=SLIP, rtol=1e-11,
                                  atol=1e-13)
    errs = []
    for dt in (0.02, 0.01):
        init, step = make_monolayer_integrator(ETA6, kT=1e-14, dt=dt, v0=1.0, slip=SLIP, fields=LATTICE)
        st = step(init(pos, ori, realizations=2, seed=2), int(round(t_end / dt)))
        errs.append(np.abs(st.positions - ref.positions[-1]).max())
    assert errs[1] < 1e-4 and 1.7 < errs[0] / errs[1] < 2.3  # 3.7e-5 at dt = 0.01, the orbit moving 1.1 b


def test_one_swimmer_through_the_lattice_path_has_the_exact_trap_moments():
    """A lone swimmer (its V2s has no one-body effect, but takes the lattice path): <r^2> of the 2D ABP in a trap
    (particles.exact.trap_moments) within 4 SE -- the lattice path's noise and drift."""
    from particles.exact import trap_moments

    kT, k, v0 = 0.5, 1.0, 1.0
    init, step = make_monolayer_integrator(ETA6, kT=kT, dt=0.01, v0=v0, slip={"V2s": 0.3},
                                           fields=Fl.HarmonicTraps(k, [[0.0, 0.0, 0.0]]))
    st = step(init(np.zeros((1, 3)), np.array([[1.0, 0, 0]]), realizations=2000, seed=5), 1500)
    r2s = []
    for _ in range(4):
        st = step(st, 250)
        r2s.append((st.positions[:, 0, :2] ** 2).sum(axis=1))
    r2 = np.array(r2s).mean(axis=0)
    want = trap_moments(2, kT * ETA6.mu_t, kT * ETA6.mu_r, v0, ETA6.mu_t * k)["r2"]
    assert abs(r2.mean() - want) < 4 * r2.std(ddof=1) / np.sqrt(len(r2))


def test_trap_lattice_overlap_is_a_named_failure():
    traps = Fl.HarmonicTraps(1.0, [[0.0, 0, 0], [1.8, 0, 0]])
    init, step = make_monolayer_integrator(ETA6, kT=0.0, dt=0.01, v0=1.0, slip=SLIP, fields=traps)
    st = init(np.array([[0.0, 0, 0], [1.8, 0, 0]]), np.tile([1.0, 0, 0], (2, 1)), realizations=2)
    with pytest.raises(SimulationError, match="closer than 2b") as err:
        step(st, 3)
    assert err.value.reason == "overlap"
