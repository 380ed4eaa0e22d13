"""kT = 0 trap lattices (section `sec:Dynamics-optical`)."""

import numpy as np
import pytest

import particles
from particles import fields as F
from particles.brownian.deterministic import integrate_deterministic, limit_cycle, linearization, rest_state

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / 6)


def test_single_swimmer_settles_at_R_star():
    k, vs = 2.0, 0.5
    p0 = np.array([[0.48, 0.6, 0.64]])
    tr = integrate_deterministic(FLUID, np.zeros((1, 3)), p0, (0, 60), fields=F.HarmonicTraps(k), v0=vs)
    r_star = 6 * np.pi * FLUID.viscosity * FLUID.radius * vs / k
    np.testing.assert_allclose(tr.positions[-1, 0], r_star * p0[0], rtol=1e-6)


def test_collinear_traps_facing_along_the_line_reach_a_stationary_state():
    """Swimmers in collinear traps with p along the line: the hydrodynamic torque vanishes by symmetry
    and they come to rest at a radius altered from R* by the interactions."""
    k, vs = 1.0, 0.4
    traps = F.HarmonicTraps.line(k, 3, spacing=8.0)
    p0 = np.tile([1.0, 0.0, 0.0], (3, 1))
    tr = integrate_deterministic(FLUID, traps.centres.copy(), p0, (0, 200), fields=traps,
                                 v0=vs, slip=dict(V2s=0.3, V3t=0.5), t_eval=[150, 200])
    np.testing.assert_allclose(tr.positions[-1], tr.positions[-2], atol=1e-7)  # at rest
    np.testing.assert_allclose(tr.orientations[-1], p0, atol=1e-10)  # still along the line
    from particles import SlipModes

    pos, ori = tr.positions[-1], tr.orientations[-1]
    V, W = FLUID.rigid_body_motion(pos, *traps.forces_torques(pos, ori),
                                   modes=SlipModes.uniaxial(ori, vs=vs, V2s=0.3, V3t=0.5))
    np.testing.assert_allclose(V, 0, atol=1e-8)
    np.testing.assert_allclose(W, 0, atol=1e-10)
    r_star = 6 * np.pi * FLUID.viscosity * FLUID.radius * vs / k
    offset = pos[:, 0] - traps.centres[:, 0]
    assert np.all(np.abs(offset - r_star) > 1e-3 * r_star)  # hydrodynamic interactions shift the rest point
    with pytest.raises(ValueError, match="orientations must have shape"):
        integrate_deterministic(FLUID, np.zeros((2, 3)), np.zeros((1, 3)), (0, 1))


SLIP_ALL = dict(V2s=0.3, V3t=0.5, V3a=0.2, V3s=0.1, V4a=0.05)


def _square_3x3(k=2.0, vs=1.0, spacing=8.0):
    traps = F.HarmonicTraps.square(k, 3, 3, spacing=spacing)
    r_star = 6 * np.pi * FLUID.viscosity * FLUID.radius * vs / k
    p0 = np.tile([1.0, 0.0, 0.0], (9, 1))  # the paper's initial state: at rest without hydrodynamics
    return traps, traps.centres + r_star * p0, p0


def test_compiled_right_hand_side_is_rigid_body_motion():
    """The compiled right-hand side (unbounded fluid) equals rigid_body_motion with every mode, forces and torques
    to round-off; a pair closer than 2b takes the overlap form of rigid_body_motion."""
    from particles.brownian.deterministic import _compiled_rhs
    from particles.brownian.integrators import _field_evaluator

    rng = np.random.default_rng(3)
    fields = F.HarmonicTraps.square(2.0, 3, 3, spacing=8.0) + F.ConstantTorque([0.1, -0.2, 0.3]) + F.Gravity(0.4)
    slip = dict(SLIP_ALL, vs=1.0, ws=0.2)
    def reference(y):
        pos, p = y[:27].reshape(9, 3), y[27:].reshape(9, 3)
        p = p / np.linalg.norm(p, axis=1, keepdims=True)
        V, W = FLUID.rigid_body_motion(pos, *fields.forces_torques(pos, p),
                                       modes=particles.SlipModes.uniaxial(p, radius=1.0, **slip))
        return np.concatenate([V.ravel(), np.cross(W, p).ravel()])

    rhs = _compiled_rhs(FLUID, 9, slip, _field_evaluator(fields), lambda t, y: np.full(y.shape, 7.0))
    traps, pos0, _ = _square_3x3()
    for trial in range(3):
        pos = pos0 + 0.5 * rng.normal(size=(9, 3))
        p = rng.normal(size=(9, 3))
        y = np.concatenate([pos.ravel(), p.ravel()])
        want = reference(y)
        assert np.abs(rhs(0.0, y) - want).max() < 1e-13 * np.abs(want).max()
    pos[1] = pos[0] + [1.2, 0.5, 0.0]  # overlapping pair: the fallback (overlap form) is used
    y = np.concatenate([pos.ravel(), p.ravel()])
    assert np.all(rhs(0.0, y) == 7.0)


def test_square_lattice_rotates_mirror_symmetrically():
    """3x3 lattice from the state at rest without hydrodynamics (all p along x, at R* from the trap centres): with
    hydrodynamics the colloids on the symmetry axis (y = 0) do not turn, mirror pairs (y -> -y) turn in opposite
    senses at every time, and they do turn (the rest state is destroyed off the axis; paper fig. 3x3-traps)."""
    traps, pos0, p0 = _square_3x3()
    t = np.linspace(0, 100, 51)
    tr = integrate_deterministic(FLUID, pos0, p0, (0, 100), fields=traps, v0=1.0, slip=dict(V2s=0.3, V3t=0.5),
                                 t_eval=t, rtol=1e-10, atol=1e-12)
    y = traps.centres[:, 1]
    axis, lower, upper = np.flatnonzero(y == 0), np.flatnonzero(y < 0), np.flatnonzero(y > 0)
    lower, upper = lower[np.argsort(traps.centres[lower, 0])], upper[np.argsort(traps.centres[upper, 0])]
    mirror = np.array([1.0, -1.0, 1.0])
    w_max = 0.0
    for pos, ori in zip(tr.positions, tr.orientations):
        _, W = FLUID.rigid_body_motion(pos, *traps.forces_torques(pos, ori),
                                       modes=particles.SlipModes.uniaxial(ori, vs=1.0, V2s=0.3, V3t=0.5))
        assert np.abs(W[axis]).max() < 1e-12
        # the mirror image of the angular velocity (a pseudovector) under y -> -y is (-W_x, W_y, -W_z)
        np.testing.assert_allclose(W[upper], -mirror * W[lower], atol=1e-10)
        np.testing.assert_allclose(pos[upper], mirror * pos[lower], atol=1e-8)
        w_max = max(w_max, np.abs(W[upper, 2]).max())
    assert w_max > 1e-3  # the off-axis colloids turn


def test_collinear_rest_state_is_linearly_stable():
    """The stationary state of collinear traps (p along the line) is stable: every eigenvalue of the Jacobian on the
    tangent space (positions; orientations perpendicular to p) has a negative real part. Measured: the positional
    modes -0.25 to -0.42 (about -k mu_t = -0.318, split by the interactions), the orientational ones weak, -5.3e-4
    and -1.0e-3 +- 6.4e-3 i (the hydrodynamic torques at 8 b spacing)."""
    from particles.brownian.deterministic import _compiled_rhs
    from particles.brownian.integrators import _field_evaluator

    k, vs, slip = 1.0, 0.4, dict(V2s=0.3, V3t=0.5)
    traps = F.HarmonicTraps.line(k, 3, spacing=8.0)
    p0 = np.tile([1.0, 0.0, 0.0], (3, 1))
    tr = integrate_deterministic(FLUID, traps.centres.copy(), p0, (0, 300), fields=traps, v0=vs, slip=slip,
                                 rtol=1e-11, atol=1e-13)
    y0 = np.concatenate([tr.positions[-1].ravel(), tr.orientations[-1].ravel()])
    rhs = _compiled_rhs(FLUID, 3, dict(slip, vs=vs), _field_evaluator(traps), None)
    assert np.abs(rhs(0.0, y0)).max() < 1e-9  # stationary
    # tangent basis: 9 position directions, 2 per orientation perpendicular to p = x: y and z
    basis = [np.eye(18)[a] for a in range(9)] + [np.eye(18)[9 + 3 * i + c] for i in range(3) for c in (1, 2)]
    B = np.array(basis).T
    eps = 1e-6
    J = np.column_stack([(rhs(0.0, y0 + eps * v) - rhs(0.0, y0 - eps * v)) / (2 * eps) for v in B.T])
    eig = np.linalg.eigvals(B.T @ J)
    assert np.all(eig.real < -1e-4), np.sort(eig.real)


def test_lone_trapped_swimmer_rest_state_and_spectrum_are_exact():
    """Rest at R* p (R* = 6 pi eta b v0/k) with p anywhere: eigenvalues -k mu_T (three position directions) and two
    zeros (the orientation is neutral without neighbours)."""
    k, vs = 2.0, 1.0
    traps = F.HarmonicTraps(k, [0.0, 0.0, 0.0])
    p = np.array([[0.6, 0.0, 0.8]])
    pos, ori, res = rest_state(FLUID, 0.9 * p + 0.05, p + 0.1, v0=vs, slip=dict(V2s=0.3), fields=traps)
    r_star = 6 * np.pi * FLUID.viscosity * FLUID.radius * vs / k
    assert res < 1e-11
    np.testing.assert_allclose(pos, r_star * ori, atol=1e-11)
    _, ev = linearization(FLUID, pos, ori, v0=vs, slip=dict(V2s=0.3), fields=traps)
    ev = np.sort(ev.real)
    np.testing.assert_allclose(ev[:3], -k * FLUID.mu_t, rtol=1e-6)
    np.testing.assert_allclose(ev[3:], 0.0, atol=1e-7)


def test_linear_trap_lattice_rest_states_and_their_stability():
    """Three traps on a line (paper sec. Dynamics-optical): with every p along the line the swimmers rest at radii
    altered from R* (measured 1.2283, 1.1095, 1.2689 against R* = 1.5708 b) and the state is stable (every
    eigenvalue has a negative real part; the slowest -0.00226: a relaxation time of ~440 b/v0); two swimmers
    pointing away from each other along the line also rest, but that state is unstable."""
    fluid = particles.Unbounded(1.0, 1 / 6)
    k, vs, slip = 2.0, 1.0, dict(V2s=0.3, V3t=0.5)
    r_star = 6 * np.pi * fluid.viscosity * vs / k
    traps = F.HarmonicTraps.line(k, 3, spacing=8.0)
    p0 = np.tile([1.0, 0.0, 0.0], (3, 1))
    pos, ori, res = rest_state(fluid, traps.centres + r_star * p0, p0, v0=vs, slip=slip, fields=traps)
    assert res < 1e-11
    V, W = fluid.rigid_body_motion(pos, *traps.forces_torques(pos, ori),
                                   modes=particles.SlipModes.uniaxial(ori, vs=vs, **slip))
    assert np.abs(V).max() < 1e-10 and np.abs(np.cross(W, ori)).max() < 1e-10
    radii = np.linalg.norm(pos - traps.centres, axis=1)
    assert np.all(radii < 0.9 * r_star) and np.abs(ori - p0).max() < 1e-12
    _, ev = linearization(fluid, pos, ori, v0=vs, slip=slip, fields=traps)
    assert ev.real.max() < -1e-3
    two = F.HarmonicTraps.line(k, 2, spacing=8.0)
    away = np.array([[-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    pos2, ori2, res2 = rest_state(fluid, two.centres + r_star * away, away, v0=vs, slip=slip, fields=two)
    assert res2 < 1e-11 and np.abs(ori2 - away).max() < 1e-10
    _, ev2 = linearization(fluid, pos2, ori2, v0=vs, slip=slip, fields=two)
    assert ev2.real.max() > 1e-3


def test_rest_state_reports_a_failed_newton():
    traps = F.HarmonicTraps(2.0, [0.0, 0.0, 0.0])
    with pytest.raises(RuntimeError, match="residual"):
        rest_state(FLUID, [[3.0, 0.0, 0.0]], [[0.0, 1.0, 0.0]], v0=1.0, fields=traps, maxiter=0)
    moving = F.HarmonicTraps(2.0, lambda t: np.array([t, 0.0, 0.0]))
    with pytest.raises(ValueError, match="time-independent"):
        rest_state(FLUID, [[1.0, 0.0, 0.0]], [[1.0, 0.0, 0.0]], v0=1.0, fields=moving)


def test_limit_cycle_of_a_torqued_swimmer_in_a_trap_is_the_exact_circle():
    """A lone swimmer in a trap (kappa = mu_T k) under a constant torque T about z: p turns at w = mu_R T and the
    centre runs on the circle R = v0 p/(kappa + i w) (complex in-plane notation): period 2 pi/w, radius
    v0/sqrt(kappa^2 + w^2), the position lagging p by atan(w/kappa)."""
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / 6)
    k, tz, v0 = 0.8, 0.6, 1.0
    fields = F.HarmonicTraps(k) + F.ConstantTorque((0.0, 0.0, tz))
    kappa, w = fluid.mu_t * k, fluid.mu_r * tz
    lc = limit_cycle(fluid, [[0.3, 0.0, 0.0]], [[1.0, 0.0, 0.0]], particle=0, t_transient=20 / kappa, v0=v0,
                     fields=fields, returns=2, n_samples=50)
    assert lc.period == pytest.approx(2 * np.pi / w, rel=1e-9)
    r = lc.trajectory.positions[:, 0]
    np.testing.assert_allclose(np.linalg.norm(r, axis=1), v0 / np.hypot(kappa, w), rtol=1e-8)
    np.testing.assert_allclose(r[:, 2], 0.0, atol=1e-12)
    p = lc.trajectory.orientations[:, 0]
    lag = np.arctan2(p[:, 1], p[:, 0]) - np.arctan2(r[:, 1], r[:, 0])
    np.testing.assert_allclose(np.mod(lag, 2 * np.pi), np.arctan2(w, kappa), atol=1e-8)
    assert lc.return_error < 1e-9 and len(lc.periods) == 2
    np.testing.assert_allclose(lc.positions[0], r[0], atol=1e-12)
    with pytest.raises(RuntimeError, match="turned by"):  # without the torque it comes to rest: no cycle
        limit_cycle(fluid, [[0.3, 0.0, 0.0]], [[1.0, 0.0, 0.0]], particle=0, t_transient=20 / kappa, v0=v0,
                    fields=F.HarmonicTraps(k))
    with pytest.raises(ValueError, match="particle must be an index in 0..0"):
        limit_cycle(fluid, [[0.3, 0.0, 0.0]], [[1.0, 0.0, 0.0]], particle=1, t_transient=1.0, fields=fields)
    with pytest.raises(ValueError, match="t_transient must be positive"):
        limit_cycle(fluid, [[0.3, 0.0, 0.0]], [[1.0, 0.0, 0.0]], particle=0, t_transient=0.0, fields=fields)
