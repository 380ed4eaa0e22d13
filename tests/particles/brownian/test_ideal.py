"""Compiled ideal-particle Brownian dynamics against exact results. Tolerances: 5 standard errors of
the ensemble mean (realizations are independent), plus the O(dt) Euler-Maruyama bias where stated."""

import numba
import numpy as np
import pytest

import particles
from particles import fields as F
from particles.brownian.integrators import SimulationError, make_ideal_integrator

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))  # mu_R = 1, mu_T = 4/3
MU_T, MU_R = FLUID.mu_t, FLUID.mu_r
KT = 1.0
DT_, DR_ = KT * MU_T, KT * MU_R


def _msd_exact(t, d, v0):
    dr = (d - 1) * DR_
    return 2 * d * DT_ * t + 2 * v0**2 / dr * (t - (1 - np.exp(-dr * t)) / dr)


def _mean_se(x):
    return x.mean(), x.std(ddof=1) / np.sqrt(len(x))


@pytest.mark.parametrize("plane", [(0.0, 0.0, 1.0), None])
def test_free_abp_mean_square_displacement(plane):
    d = 2 if plane else 3
    v0 = 2.0
    p0 = np.array([[1.0, 0.0, 0.0]])
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=2e-3, v0=v0, plane=plane)
    st = init(np.zeros((1, 3)), p0, realizations=40_000, seed=11)
    t = 0.0
    for n in (100, 400, 1500):
        step(st, n - round(t / st.dt))
        t = st.time
        disp2 = np.einsum("ma,ma->m", st.positions[:, 0], st.positions[:, 0])
        mean, se = _mean_se(disp2)
        assert abs(mean - _msd_exact(t, d, v0)) < 5 * se, (t, mean, _msd_exact(t, d, v0), se)
    if plane:
        np.testing.assert_allclose(st.positions[:, 0, 2], 0.0, atol=1e-12)  # stays in the plane
        np.testing.assert_allclose(st.orientations[:, 0, 2], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(st.orientations, axis=-1), 1.0, atol=1e-14)


@pytest.mark.parametrize("plane", [(0.0, 0.0, 1.0), None])
def test_abp_in_harmonic_trap_stationary_moments(plane):
    """<r.p> = v0/(kappa + (d-1) D_r), <r^2> = d D_t/kappa + v0^2/(kappa(kappa + (d-1) D_r)), kappa = mu k."""
    d = 2 if plane else 3
    v0, k = 1.5, 0.9  # kappa = mu_T k = 1.2, D_r = 1
    kappa = MU_T * k
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=2e-3, v0=v0, fields=F.HarmonicTraps(k), plane=plane)
    st = init(np.zeros((1, 3)), [[0.0, 1.0, 0.0]], realizations=20_000, seed=5)
    step(st, int(12 / min(kappa, DR_) / st.dt))  # many relaxation times
    r = st.positions[:, 0]
    p = st.orientations[:, 0]
    rp, se_rp = _mean_se(np.einsum("ma,ma->m", r, p))
    r2, se_r2 = _mean_se(np.einsum("ma,ma->m", r, r))
    bias = 0.02  # Euler-Maruyama O(kappa dt) relative bias is ~ 1e-3 here; allow 2 %
    want_rp = v0 / (kappa + (d - 1) * DR_)
    want_r2 = d * DT_ / kappa + v0**2 / (kappa * (kappa + (d - 1) * DR_))
    assert abs(rp - want_rp) < 5 * se_rp + bias * want_rp
    assert abs(r2 - want_r2) < 5 * se_r2 + bias * want_r2


@pytest.mark.slow
def test_passive_boltzmann_in_trap_and_under_gravity():
    k = 3.0
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=5e-3, fields=F.HarmonicTraps(k, centres=[[1.0, -2.0, 0.5]]))
    st = init(np.zeros((1, 3)), [[0, 0, 1.0]], realizations=20_000, seed=2)
    step(st, int(10 / (MU_T * k) / st.dt))
    x = st.positions[:, 0] - [1.0, -2.0, 0.5]
    for a in range(3):
        mean, se = _mean_se(x[:, a] ** 2)
        assert abs(mean - KT / k) < 5 * se + 0.01 * KT / k
    # gravity above a soft wall: rho(z) ~ exp(-U(z)/kT), U = w z + (k_w/2) z^2 for z < 0
    w, kw = 2.0, 100.0
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=1e-3, fields=F.Gravity(w) + F.HarmonicWall(kw))
    st = init(np.zeros((1, 3)), [[0, 0, 1.0]], realizations=40_000, seed=3)
    step(st, 5000)  # 20 relaxation times (kT/w)^2/D_t
    z = st.positions[:, 0, 2]
    edges = np.linspace(-0.3, 2.5, 29)
    hist, _ = np.histogram(z, edges)
    zz = np.linspace(-1, 8, 200001)
    u = w * zz + 0.5 * kw * np.clip(-zz, 0, None) ** 2
    boltz = np.exp(-u / KT)
    cdf = np.concatenate([[0], np.cumsum(0.5 * (boltz[1:] + boltz[:-1]) * np.diff(zz))])
    prob = np.diff(np.interp(edges, zz, cdf)) / cdf[-1]
    expected = prob * len(z)
    assert np.all(np.abs(hist - expected) < 5 * np.sqrt(expected) + 0.03 * expected)


def test_one_step_noise_covariance():
    dt = 1e-2
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=dt)
    st = init(np.zeros((1, 3)), [[0, 0, 1.0]], realizations=200_000, seed=9)
    step(st, 1)
    cov = np.cov(st.positions[:, 0].T)
    se = 2 * KT * MU_T * dt * np.sqrt(2 / 200_000)
    np.testing.assert_allclose(cov, 2 * KT * MU_T * dt * np.eye(3), atol=5 * se)


def test_result_does_not_depend_on_thread_count():
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=1e-3, v0=1.0, fields=F.HarmonicTraps(2.0))
    out = []
    for threads in (1, numba.config.NUMBA_NUM_THREADS):
        numba.set_num_threads(threads)
        st = init(np.zeros((3, 3)), np.tile([1.0, 0, 0], (3, 1)), realizations=64, seed=123)
        step(st, 200)
        out.append(st.positions.copy())
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    np.testing.assert_array_equal(out[0], out[1])
    # and a realization's stream depends only on (seed, index): the first 10 alone give the same
    st = init(np.zeros((3, 3)), np.tile([1.0, 0, 0], (3, 1)), realizations=10, seed=123)
    step(st, 200)
    np.testing.assert_array_equal(st.positions, out[0][:10])


def test_bad_input_and_failures():
    with pytest.raises(ValueError, match="too large for the trap"):
        make_ideal_integrator(FLUID, kT=KT, dt=1.0, fields=F.HarmonicTraps(100.0))[0](np.zeros((1, 3)), [[0, 0, 1.0]])
    with pytest.raises(ValueError, match="kT must be finite"):
        make_ideal_integrator(FLUID, kT=-1.0, dt=1e-3)
    with pytest.raises(ValueError, match="dt must be a positive"):
        make_ideal_integrator(FLUID, kT=1.0, dt=0.0)
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=1e-3, plane=(0, 0, 1))
    with pytest.raises(ValueError, match="lie in the plane"):
        init(np.zeros((1, 3)), [[0, 0, 1.0]])
    with pytest.raises(ValueError, match="positions must be finite"):
        init([[0, np.nan, 0]], [[1.0, 0, 0]])
    with pytest.raises(ValueError, match="not a one-body field"):
        make_ideal_integrator(FLUID, kT=KT, dt=1e-3, fields=F.WCA(1.0, 2.0))[0](np.zeros((1, 3)), [[1.0, 0, 0]])
    # a huge self-propulsion makes a step longer than max_jump: the run stops with a readable state
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=1e-3, v0=1e4)
    st = init(np.zeros((2, 3)), [[1.0, 0, 0]] * 2, realizations=3, seed=1)
    with pytest.raises(SimulationError, match=r"displacement larger than max_jump = 1 at step 0 .*particle 0"):
        step(st, 10)
    assert np.all(np.isfinite(st.positions))  # the state computed so far stays readable


@pytest.mark.slow
@pytest.mark.parametrize("plane", [(0.0, 0.0, 1.0), None])
def test_trap_fourth_moment(plane):
    """<x^4> of a trapped ABP against the closed moment hierarchy (particles.exact)."""
    from particles.exact import trap_moments

    d = 2 if plane else 3
    v0, k = 6.0, 0.9  # strongly non-Gaussian: excess kurtosis -0.49 (3D), -0.96 (2D)
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=2e-3, v0=v0, fields=F.HarmonicTraps(k), plane=plane)
    st = init(np.zeros((1, 3)), [[0.0, 1.0, 0.0]], realizations=30_000, seed=21)
    step(st, 6000)
    want = trap_moments(d, DT_, DR_, v0, MU_T * k)
    x = st.positions[:, 0, :2]  # in-plane components (isotropic)
    x4 = np.concatenate([x[:, 0] ** 4, x[:, 1] ** 4])
    # the two components of one particle are correlated: SE from per-realization means
    per = 0.5 * (x[:, 0] ** 4 + x[:, 1] ** 4)
    mean, se = _mean_se(per)
    assert abs(mean - want["x4"]) < 5 * se + 0.02 * want["x4"]
    assert x4.mean() == pytest.approx(mean)
    # the measurement resolves the non-Gaussian value: the Gaussian 3 <x^2>^2 is excluded
    assert abs(mean - 3 * want["x2"] ** 2) > 5 * se


@pytest.mark.slow  # (moved to the slow checks to keep the default run under 15 min)
def test_sedimentation_tail_2d():
    """ABPs sedimenting onto a wall in the vertical xz-plane: decay length of the exponential tail and
    its polar order <p_z> against the exact Mathieu condition (particles.exact). Start from the
    predicted profile so that only fast modes have to relax."""
    from particles.exact import sedimentation_decay

    v0, w = 2.0, 0.75
    vsed = MU_T * w
    tail = sedimentation_decay(2, DT_, DR_, v0, vsed)
    lam = tail.decay_length
    m = 30_000
    rng = np.random.default_rng(8)
    th = rng.uniform(0, 2 * np.pi, m)
    ori = np.stack([np.sin(th), np.zeros(m), np.cos(th)], 1)[:, None, :]
    pos = np.zeros((m, 1, 3))
    pos[:, 0, 2] = rng.exponential(lam, m)
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=2e-3, v0=v0, fields=F.Gravity(w) + F.HarmonicWall(50.0),
                                       plane=(0.0, 1.0, 0.0))
    st = init(pos, ori, seed=4)
    step(st, 15000)
    z = st.positions[:, 0, 2]
    edges = np.linspace(1.5 * lam, 5 * lam, 15)
    counts, _ = np.histogram(z, edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    wts = counts.astype(float)  # weighted least squares of log counts, var(log n) = 1/n
    a = np.vstack([np.ones_like(mid), mid]).T
    cov = np.linalg.inv(a.T @ (wts[:, None] * a))
    slope = (cov @ a.T @ (wts * np.log(counts)))[1]
    se_slope = np.sqrt(cov[1, 1])
    assert abs(-1 / slope - lam) < 5 * se_slope * lam**2 + 0.03 * lam
    sel = z > 1.5 * lam
    pz = st.orientations[sel, 0, 2]
    assert abs(pz.mean() - tail.polar_order) < 5 * pz.std() / np.sqrt(sel.sum()) + 0.01


@pytest.mark.slow  # (moved to the slow checks to keep the default run under 15 min)
def test_sedimentation_tail_3d():
    """3D ABPs sedimenting onto a wall: tail decay length and <p_z> against the exact 3D condition
    (Legendre-Galerkin eigenvalue, particles.exact). Started from the predicted profile."""
    from particles.exact import sedimentation_decay

    v0, w = 2.0, 0.75
    tail = sedimentation_decay(3, DT_, DR_, v0, MU_T * w)
    lam = tail.decay_length
    m = 30_000
    rng = np.random.default_rng(18)
    ori = rng.normal(size=(m, 3))
    ori = (ori / np.linalg.norm(ori, axis=1, keepdims=True))[:, None, :]
    pos = np.zeros((m, 1, 3))
    pos[:, 0, 2] = rng.exponential(lam, m)
    init, step = make_ideal_integrator(FLUID, kT=KT, dt=2e-3, v0=v0, fields=F.Gravity(w) + F.HarmonicWall(50.0))
    st = step(init(pos, ori, seed=6), 12000)
    z = st.positions[:, 0, 2]
    edges = np.linspace(1.5 * lam, 5 * lam, 15)
    counts, _ = np.histogram(z, edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    a = np.vstack([np.ones_like(mid), mid]).T
    cov = np.linalg.inv(a.T @ (counts[:, None] * a))
    slope = (cov @ a.T @ (counts * np.log(counts)))[1]
    assert abs(-1 / slope - lam) < 5 * np.sqrt(cov[1, 1]) * lam**2 + 0.03 * lam
    pz = st.orientations[z > 1.5 * lam, 0, 2]
    assert abs(pz.mean() - tail.polar_order) < 5 * pz.std() / np.sqrt(len(pz)) + 0.01
