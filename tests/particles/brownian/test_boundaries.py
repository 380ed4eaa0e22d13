"""Brownian dynamics next to a plane boundary (issue 12), on the free surface (particles.FreeSurface), whose one-body
mobilities are known in closed form: mu_par/mu0 = 1 + 3/8 (b/h) + 1/16 (b/h)^3, mu_perp/mu0 = 1 - 3/4 (b/h) +
1/8 (b/h)^3 (typed here from the formula, not taken from the geometry).

Statistics: every tolerance is a number of standard errors of the compared estimator, stated at each check;
realizations are independent, so a standard error over realizations (of per-realization time averages where time
averaged) needs no correlation-time estimate.
"""

import numpy as np
import pytest

import particles
from particles import fields as F
from particles.brownian.hydro import make_hydrodynamic_integrator
from particles.brownian.ideal import rotate_vectors
from particles.brownian.integrators import SimulationError, make_ideal_integrator
from particles.modes import SlipModes

B = 1.0
ETA = 1 / (6 * np.pi)  # mu0 = 1/(6 pi eta b) = 1
MU0 = 1.0
FS = particles.FreeSurface(B, ETA)
P0 = [[1.0, 0.0, 0.0]]


def mu_par(h):
    return MU0 * (1 + 3 / 8 * (B / h) + 1 / 16 * (B / h) ** 3)


def mu_perp(h):
    return MU0 * (1 - 3 / 4 * (B / h) + 1 / 8 * (B / h) ** 3)


def dmu_perp(h):
    return MU0 * (3 / 4 * B / h**2 - 3 / 8 * B**3 / h**4)


def _mean_se(x):
    x = np.asarray(x, float)
    return x.mean(), x.std(ddof=1) / np.sqrt(len(x))


# --------------------------------------------------------------------------------------------- sedimentation
# weight 6 kT/b (gravitational length b/6) on a soft wall at 2 b: barrier U(b) - U_min = 24 kT, nothing crosses;
# slowest relaxation time 4/(w^2 mu_perp) ~ 0.17, wall rate mu_perp k dt = 0.075 at dt = 2e-3
W, H_WALL, K_WALL, DT = 6.0, 2.0, 60.0, 2e-3
SEDIMENT = F.Gravity(W) + F.HarmonicWall(K_WALL, H_WALL)


def _boltzmann_mean(density_factor=None):
    """<z> of exp(-(U_gravity + U_wall)/kT) (times ``density_factor(z)``) on z >= b, by quadrature."""
    z = np.linspace(B, H_WALL + 40 / W, 400_001)
    u = W * z + 0.5 * K_WALL * np.clip(H_WALL - z, 0.0, None) ** 2
    p = np.exp(-(u - u.min()))
    if density_factor is not None:
        p = p * density_factor(z)
    return np.trapezoid(z * p, z) / np.trapezoid(p, z)


WANT = _boltzmann_mean()  # 1.95471 b
WANT_NO_DRIFT = _boltzmann_mean(lambda z: 1 / mu_perp(z))  # the Ito stationary density without drift, 1.94556 b


def _time_averaged_height(init, step, m, t_avg, seed=4):
    """Per-realization time averages of z over ``t_avg`` after 1 time unit (6 relaxation times) from z = 2.2 b."""
    st = init([[0.0, 0.0, 2.2 * B]], P0, realizations=m, seed=seed)
    step(st, 500)
    n_avg = int(round(t_avg / DT)) // 10
    acc = np.zeros(m)
    for _ in range(n_avg):
        step(st, 10)
        acc += st.positions[:, 0, 2]
    return acc / n_avg


def _check_sedimentation(with_drift, without_drift, em_bias):
    """``with_drift``, ``without_drift``: per-realization time averages of the same realizations (the same seeds, so
    the same noise: the paired difference has a small standard error). Checks: each mean within 4 SE of its
    stationary mean (Boltzmann; exp(-U/kT)/mu_perp without the drift) plus ``em_bias`` (the O(dt) Euler-Maruyama
    bias of one run, measured ~0.001 b at dt = 2e-3 against dt = 1e-3, 4e-3); the paired difference within 4 SE of
    the predicted 0.00915 b plus 0.001 b, and > 10 SE away from 0 (the bias of drift-free dynamics)."""
    z_d, se_d = _mean_se(with_drift)
    z_n, se_n = _mean_se(without_drift)
    diff, se_diff = _mean_se(with_drift - without_drift)
    assert abs(z_d - WANT) < 4 * se_d + em_bias, (z_d, WANT, se_d)
    assert abs(z_n - WANT_NO_DRIFT) < 4 * se_n + em_bias, (z_n, WANT_NO_DRIFT, se_n)
    assert abs(diff - (WANT - WANT_NO_DRIFT)) < 4 * se_diff + 0.001, (diff, WANT - WANT_NO_DRIFT, se_diff)
    assert diff > 10 * se_diff, (diff, se_diff)
    return (z_d, se_d), (z_n, se_n), (diff, se_diff)


@pytest.mark.slow  # (moved to the slow checks to keep the default run under 15 min)
def test_ideal_sedimentation_relaxes_to_boltzmann_only_with_the_drift(monkeypatch):
    """Gravity above the free surface with a soft steric wall: the ideal path with the kT div(mu) drift relaxes to
    exp(-(U_g + U_wall)/kT); without it (the geometry's one-body divergence patched to zero) to
    exp(-U/kT)/mu_perp(z), whose mean is lower by 0.00915 b. M = 2000 realizations over 3 time units: SE of each
    mean ~ 0.001 b (the Boltzmann check alone excludes the drift-free mean at 4 SE + 0.002), SE of the paired
    difference ~ 5e-5 b (the bias is ~ 100 SE)."""
    assert WANT - WANT_NO_DRIFT > 0.009
    no_drift = particles.FreeSurface(B, ETA)
    monkeypatch.setattr(no_drift, "self_mobility_divergence", lambda pos: np.zeros((len(pos), 6)))
    out = [_time_averaged_height(*make_ideal_integrator(g, kT=1.0, dt=DT, fields=SEDIMENT), 2000, 3.0)
           for g in (FS, no_drift)]
    _check_sedimentation(*out, em_bias=0.002)


@pytest.mark.slow
def test_hydrodynamic_sedimentation_relaxes_to_boltzmann_only_with_the_drift():
    """The hydrodynamic path (N = 1: grand mobility, Cholesky noise, the geometry's mobility_divergence as the
    default drift "auto") against the same densities; drift="none" gives the drift-free density. 16 realizations
    over 6 time units: SE of each mean ~ 0.006 b, of the paired difference ~ 4e-4 b (the bias is ~ 20 SE).
    17 minutes measured on a loaded 2-core machine (the per-realization Python loop of the hydrodynamic kind)."""
    out = [_time_averaged_height(*make_hydrodynamic_integrator(FS, kT=1.0, dt=DT, fields=SEDIMENT, drift=drift),
                                 16, 6.0) for drift in ("auto", "none")]
    _check_sedimentation(*out, em_bias=0.002)


def test_ideal_and_hydrodynamic_one_step_drift_is_kT_dmu_perp_dz():
    """The Ito drift itself: mean one-step dz of a force-free sphere is kT mu_perp'(h) dt. Ideal path: M = 4e5
    realizations at h = 2.5 b (a crossing is a 5.6 sigma step; SE of the mean: sqrt(2 kT mu_perp dt / M), the drift
    is ~ 13 SE); hydrodynamic path with noise switched off (a zero square root), exactly kT mu_perp'(h) dt for drift
    "auto", 0 for "none"."""
    h, dt, m = 2.5, 0.05, 400_000
    init, step = make_ideal_integrator(FS, kT=1.0, dt=dt, max_jump=5.0)
    st = step(init([[0.0, 0.0, h]], P0, realizations=m, seed=3), 1)
    dz, se = _mean_se(st.positions[:, 0, 2] - h)
    assert abs(dz - dmu_perp(h) * dt) < 4 * se and dz > 8 * se, (dz, dmu_perp(h) * dt, se)
    for drift, want in (("auto", dmu_perp(h) * dt), ("none", 0.0)):
        init, step = make_hydrodynamic_integrator(FS, kT=1.0, dt=dt, drift=drift, noise=lambda pos, xi: 0.0 * xi)
        assert step.drift == ("analytic" if drift == "auto" else "none")
        st = step(init([[0.3, -0.2, h]], P0), 1)
        np.testing.assert_allclose(st.positions[0, 0], [0.3, -0.2, h + want], rtol=0, atol=1e-14)


# --------------------------------------------------------------------------------------------- diffusion
@pytest.mark.parametrize("h", [1.5, 3.0])
def test_short_time_diffusion_is_kT_mu_par_and_kT_mu_perp(h):
    """<dx^2>/(2t), <dy^2>/(2t), <dz^2>/(2t) over t = 2e-3 (displacement ~ 0.05 b: mu changes by < 1 %) equal
    kT mu_par(h), kT mu_par(h), kT mu_perp(h). Standard error of a Gaussian sample variance: sqrt(2/M) times it;
    tolerance 4 SE (ideal: M = 20000, SE 1 %; hydrodynamic at 1.5 b only: M = 1500, SE 3.7 %); mu_par, mu_perp
    differ from mu0 by 27 % and 46 % at h = 1.5 b, 13 % and 24 % at 3 b."""
    want = np.array([mu_par(h), mu_par(h), mu_perp(h)])
    for kind, m, n, dt in (("ideal", 20_000, 20, 1e-4), ("hydrodynamic", 1500, 1, 2e-3)):
        if kind == "hydrodynamic" and h != 1.5:
            continue
        make = make_ideal_integrator if kind == "ideal" else make_hydrodynamic_integrator
        init, step = make(FS, kT=1.0, dt=dt)
        st = step(init([[0.0, 0.0, h]], P0, realizations=m, seed=21), n)
        d = st.positions[:, 0] - [0.0, 0.0, h]
        d = d - d.mean(axis=0)
        got = np.mean(d**2, axis=0) / (2 * n * dt)
        se = np.sqrt(2 / m) * want
        assert np.all(np.abs(got - want) < 4 * se), (kind, h, got, want, se)


# --------------------------------------------------------------------------------------------- crossing
@pytest.mark.parametrize("kind", ["ideal", "hydrodynamic"])
@pytest.mark.parametrize("wall", [False, True])
def test_crossing_the_boundary_raises_with_the_state_semantics(kind, wall):
    """kT = 0, strong gravity: realization 0 (starting at 1.3 b) crosses h = b after a few steps, realization 1
    (5 b) does not; the error names realization, particle, height and the allowed range, the failing realization
    holds its state after .step steps (bitwise that of a run of .step steps), the other completes the chunk."""
    make = make_ideal_integrator if kind == "ideal" else make_hydrodynamic_integrator
    steric = F.SoftWalls(1.0, low=1.05 * B, high=100.0, axis=2)  # too weak to hold back the weight
    fields = F.Gravity(2.0) + (steric if wall else F.ConstantForce([0, 0, 0]))
    kw = dict(kT=0.0, dt=0.1, fields=fields)
    init, step = make(FS, **kw)
    start = np.array([[[0.0, 0.0, 1.3]], [[0.5, 0.0, 5.0]]])
    st = init(start, [[1.0, 0.0, 0.0]], seed=1)
    with pytest.raises(SimulationError, match=r"boundary crossing at step \d+, particle 0, realization 0") as exc:
        step(st, 12)
    e = exc.value
    assert e.reason == "boundary" and e.realization == 0 and e.particle == 0 and 0 < e.step < 12
    msg = str(e)
    assert "height z = " in msg and "h >= b = 1" in msg and "clearance" in msg
    assert ("did not keep it out" in msg) == wall and ("declare a steric wall" in msg) == (not wall)
    assert e.state is st and st.step == 12
    ref = init(start, [[1.0, 0.0, 0.0]], seed=1)
    step(ref, e.step)
    np.testing.assert_array_equal(st.positions[0], ref.positions[0])  # nothing of the failing step applied
    ref1 = init(start[1:], [[1.0, 0.0, 0.0]], seed=1)
    np.testing.assert_array_equal(st.positions[1], step(ref1, 12).positions[0])
    with pytest.raises(SimulationError) as again:  # the next step from the held state is the failing one
        step(ref, 1)
    assert again.value.step == e.step and again.value.reason == "boundary"
    with pytest.raises(ValueError, match=r"realization 0, particle 0 starts at height z = 0.9"):
        init([[0.0, 0.0, 0.9]], P0)


# --------------------------------------------------------------------------------------------- active
def test_lone_active_particle_moves_with_the_geometry_self_propulsion():
    """kT = 0: one Euler step of a lone swimmer (v0, omega, slip modes) is (V, Omega) dt of
    geometry.self_propulsion, which differs from the bulk (v0 p, omega p) by the image flow; p is rotated exactly.
    The hydrodynamic path gives the same step (rigid_body_motion of N = 1)."""
    h, dt, v0, omega, slip = 1.4, 1e-3, 1.0, 0.5, {"V2s": 0.7, "V3t": 0.3, "V3a": 0.4}
    p = np.array([[0.6, 0.0, 0.8]])
    pos = np.array([[0.2, -0.1, h]])
    V, Wg = FS.self_propulsion(pos, SlipModes.uniaxial(p, radius=B, vs=v0, ws=omega, **slip))
    assert np.linalg.norm(V - v0 * p) > 0.02 and np.linalg.norm(Wg - omega * p) > 0.02  # the image matters here
    for make in (make_ideal_integrator, make_hydrodynamic_integrator):
        init, step = make(FS, kT=0.0, dt=dt, v0=v0, omega=omega, slip=slip)
        st = step(init(pos, p, realizations=3), 1)  # three identical realizations (coincident lone spheres)
        for r in range(3):
            np.testing.assert_allclose(st.positions[r], pos + V * dt, rtol=0, atol=1e-14)
            np.testing.assert_allclose(st.orientations[r], rotate_vectors(p, Wg * dt), rtol=0, atol=1e-14)


def test_planar_motion_next_to_the_boundary():
    """plane=n on the ideal path: n normal to the boundary (vertical plane y = const) or along it; other normals
    are refused (the projected one-body drift is exact only for those)."""
    init, step = make_ideal_integrator(FS, kT=1.0, dt=1e-3, plane=(0, 1, 0), fields=SEDIMENT)
    st = step(init([[0.0, 0.0, 2.0]], P0, realizations=50, seed=2), 20)
    assert np.all(st.positions[:, 0, 1] == 0.0) and np.all(st.orientations[:, 0, 1] == 0.0)
    assert np.std(st.positions[:, 0, 2]) > 0
    init, step = make_ideal_integrator(FS, kT=1.0, dt=1e-3, plane=(0, 0, 1))
    st = step(init([[0.0, 0.0, 2.0]], P0, realizations=50, seed=2), 20)
    assert np.all(st.positions[:, 0, 2] == 2.0)
    with pytest.raises(ValueError, match="parallel or perpendicular"):
        make_ideal_integrator(FS, kT=1.0, dt=1e-3, plane=(0, 1, 1))


def test_unbounded_defaults_are_unchanged():
    """Unbounded is uniform: the hydrodynamic drift "auto" is "none", the ideal kind keeps refusing slip modes."""
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    assert make_hydrodynamic_integrator(fluid, kT=1.0, dt=1e-3)[1].drift == "none"
    assert make_hydrodynamic_integrator(FS, kT=1.0, dt=1e-3)[1].drift == "analytic"
    with pytest.raises(ValueError, match="cannot carry mode 'V2s'"):
        make_ideal_integrator(fluid, kT=1.0, dt=1e-3, slip={"V2s": 1.0})


def _mu_perp_wall(h):
    """Swan & Brady's normal one-body mobility above a no-slip wall, typed from the formula."""
    s = B / h
    return MU0 * (1 - 9 / 8 * s + s**3 / 2 - s**5 / 8)


@pytest.mark.slow
def test_ideal_sedimentation_above_a_wall_relaxes_to_boltzmann_only_with_the_drift(monkeypatch):
    """The same check above the no-slip wall, whose mu_perp varies more (0.25 mu0 at contact): with the drift the
    mean height is the Boltzmann one; without it, that of exp(-U/kT)/mu_perp(z). M = 2000 realizations, 3 time units;
    tolerances as in _check_sedimentation (4 SE + the measured Euler-Maruyama bias allowance 0.002 b)."""
    wall = particles.Wall(B, ETA)
    no_drift = particles.Wall(B, ETA)
    monkeypatch.setattr(no_drift, "self_mobility_divergence", lambda pos: np.zeros((len(pos), 6)))
    want_no = _boltzmann_mean(lambda z: 1 / _mu_perp_wall(z))
    assert WANT - want_no > 0.01
    out = [_time_averaged_height(*make_ideal_integrator(g, kT=1.0, dt=DT, fields=SEDIMENT), 2000, 3.0)
           for g in (wall, no_drift)]
    (z_d, se_d), (z_n, se_n) = _mean_se(out[0]), _mean_se(out[1])
    diff, se_diff = _mean_se(out[0] - out[1])
    assert abs(z_d - WANT) < 4 * se_d + 0.002, (z_d, WANT, se_d)
    assert abs(z_n - want_no) < 4 * se_n + 0.002, (z_n, want_no, se_n)
    assert diff > 10 * se_diff, (diff, se_diff)
