"""Exact ABP references (particles/exact.py): limits, independent numerics, simulation.

The trap's fourth moments are checked against an isotropy-free moment hierarchy (numerical linear
solve, below) and against a vectorised Euler-Maruyama ensemble (tolerance 5 standard errors); the
sedimentation tail against a Fourier eigenproblem (2D), the full quadratic eigenvalue problem in z
(2D and 3D, built here from quadrature) and a short Brownian-dynamics run above a wall.
"""

import math

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import eval_legendre, roots_legendre

from particles import exact

from particles.exact import (
    aligned_orientation,
    SedimentationTail,
    angular_ground_eigenvalue,
    msd_free,
    sedimentation_decay,
    sedimentation_decay_passive,
    trap_moments,
)


def d_eff(d, D_t, D_r, v0):
    return D_t + v0**2 / (d * (d - 1) * D_r)


# --------------------------------------------------------------------------------------------------
# free MSD
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("d", [2, 3])
def test_msd_is_the_double_integral_of_the_orientation_correlation(d):
    D_t, D_r, v0 = 0.3, 0.7, 1.9
    a = (d - 1) * D_r
    for t in [1e-6, 1e-3, 0.99e-2 / a, 1.01e-2 / a, 0.3, 2.0, 40.0]:
        active = quad(lambda u: (t - u) * math.exp(-a * u), 0, t, epsabs=0, epsrel=1e-13)[0]
        assert msd_free(t, d, D_t, D_r, v0) == pytest.approx(2 * d * D_t * t + 2 * v0**2 * active, rel=1e-11)


@pytest.mark.parametrize("d", [2, 3])
def test_msd_limits(d):
    D_t, D_r, v0 = 0.2, 1.3, 2.5
    t = np.array([1e-5, 1e-4, 1e-3])
    # short times: 2 d D_t t + v0^2 t^2 [1 - x/3 + x^2/12 + O(x^3)], x = (d-1) D_r t
    x = (d - 1) * D_r * t
    short = 2 * d * D_t * t + v0**2 * t**2 * (1 - x / 3 + x**2 / 12)
    np.testing.assert_allclose(msd_free(t, d, D_t, D_r, v0), short, rtol=1e-11)
    # long times: slope 2 d D_eff, offset -2 v0^2/((d-1) D_r)^2
    T = 1e3 / D_r
    asym = 2 * d * d_eff(d, D_t, D_r, v0) * T - 2 * v0**2 / ((d - 1) * D_r) ** 2
    assert msd_free(T, d, D_t, D_r, v0) == pytest.approx(asym, rel=1e-13)
    # D_r = 0: exactly ballistic; v0 = 0: pure diffusion; t = 0
    assert msd_free(3.0, d, D_t, 0.0, v0) == pytest.approx(2 * d * D_t * 3 + v0**2 * 9, rel=1e-15)
    assert msd_free(3.0, d, D_t, D_r, 0.0) == pytest.approx(2 * d * D_t * 3, rel=1e-15)
    assert msd_free(0.0, d, D_t, D_r, v0) == 0.0
    # huge lags (no overflow in the unused series branch): MSD -> 2 d D_eff t
    assert msd_free(1e80, d, D_t, D_r, v0) == pytest.approx(2 * d * d_eff(d, D_t, D_r, v0) * 1e80, rel=1e-14)
    out = msd_free(np.ones((2, 3)), d, D_t, D_r, v0)
    assert out.shape == (2, 3) and isinstance(msd_free(1, d, D_t, D_r, v0), float)


@pytest.mark.parametrize("d", [2, 3])
def test_msd_slope_is_twice_kappa_trap_variance_as_kappa_to_zero(d):
    D_t, D_r, v0 = 0.4, 0.8, 1.5
    T = 2e3 / D_r
    slope = (msd_free(T + 1.0, d, D_t, D_r, v0) - msd_free(T, d, D_t, D_r, v0)) / 1.0
    kappa = 1e-9
    assert 2 * kappa * trap_moments(d, D_t, D_r, v0, kappa)["r2"] == pytest.approx(slope, rel=1e-7)
    assert slope == pytest.approx(2 * d * d_eff(d, D_t, D_r, v0), rel=1e-9)


# --------------------------------------------------------------------------------------------------
# trap: limits
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("d", [2, 3])
def test_trap_passive_limit_is_boltzmann_gaussian(d):
    D_t, kappa = 0.7, 2.3
    m = trap_moments(d, D_t, 1.1, 0.0, kappa)
    s2 = D_t / kappa  # variance of one component, k_B T / k
    assert m["r_dot_p"] == 0.0 and m["r2_r_dot_p"] == 0.0 and m["excess_kurtosis_x"] == 0.0
    assert m["x2"] == pytest.approx(s2, rel=1e-15)
    assert m["r2"] == pytest.approx(d * s2, rel=1e-15)
    assert m["r_dot_p2"] == pytest.approx(s2, rel=1e-15)
    assert m["x4"] == pytest.approx(3 * s2**2, rel=1e-15)
    assert m["r4"] == pytest.approx(d * (d + 2) * s2**2, rel=1e-15)


@pytest.mark.parametrize("d, kurt", [(2, 3 / 2), (3, 9 / 5)])
def test_trap_frozen_orientation_limit_is_a_shell(d, kurt):
    """D_t = 0, D_r -> 0: |r| = v0/kappa; x = a cos (2D circle) or x = a mu, mu uniform (3D)."""
    v0, kappa = 1.7, 0.9
    m = trap_moments(d, 0.0, 1e-10, v0, kappa)
    a = v0 / kappa
    assert m["r2"] == pytest.approx(a**2, rel=1e-9)
    assert m["r4"] == pytest.approx(a**4, rel=1e-9)
    assert m["r_dot_p"] == pytest.approx(a, rel=1e-9)
    assert m["x4"] / m["x2"] ** 2 == pytest.approx(kurt, rel=1e-9)
    assert m["excess_kurtosis_x"] == pytest.approx(kurt - 3, rel=1e-9)


@pytest.mark.parametrize("d", [2, 3])
def test_trap_fast_rotation_limit_is_gaussian_with_effective_diffusivity(d):
    D_t, kappa, D_a = 0.3, 1.4, 0.8  # D_a = v0^2/(d (d-1) D_r) held fixed
    D_r = 1e7
    v0 = math.sqrt(D_a * d * (d - 1) * D_r)
    m = trap_moments(d, D_t, D_r, v0, kappa)
    assert m["x2"] == pytest.approx((D_t + D_a) / kappa, rel=1e-6)
    assert m["x4"] == pytest.approx(3 * m["x2"] ** 2, rel=1e-6)
    assert abs(m["excess_kurtosis_x"]) < 1e-6


@pytest.mark.parametrize("d", [2, 3])
def test_trap_excess_kurtosis_closed_form_and_sign(d):
    rng = np.random.default_rng(5)
    for D_t, D_r, v0, kappa in rng.uniform(0.05, 3.0, size=(20, 4)):
        m = trap_moments(d, D_t, D_r, v0, kappa)
        assert m["excess_kurtosis_x"] == pytest.approx(m["x4"] / m["x2"] ** 2 - 3, rel=1e-10, abs=1e-13)
        assert -2 < m["excess_kurtosis_x"] < 0
        assert m["r_dot_p2"] <= m["r2"] and m["r_dot_p"] ** 2 <= m["r_dot_p2"]  # Cauchy-Schwarz


def mixed_moments(d, D_t, D_r, v0, kappa, order=4):
    """<x^n u^m>, u = p_x, n + m <= order, from L g = (v0 u - k x) g_x + D_t g_xx
    + D_r [(1 - u^2) g_uu - (d-1) u g_u] (no isotropy assumed)."""
    pairs = [(n, m) for n in range(order + 1) for m in range(order + 1) if n + m <= order]
    idx = {pm: i for i, pm in enumerate(pairs)}
    A = np.zeros((len(pairs), len(pairs)))
    rhs = np.zeros(len(pairs))
    for row, (n, m) in enumerate(pairs):
        if (n, m) == (0, 0):
            A[row, idx[(0, 0)]], rhs[row] = 1.0, 1.0
            continue
        if n >= 1:
            A[row, idx[(n - 1, m + 1)]] += n * v0
        A[row, idx[(n, m)]] -= n * kappa + D_r * (m * (m - 1) + (d - 1) * m)
        if n >= 2:
            A[row, idx[(n - 2, m)]] += D_t * n * (n - 1)
        if m >= 2:
            A[row, idx[(n, m - 2)]] += D_r * m * (m - 1)
    sol = np.linalg.solve(A, rhs)
    return {pm: sol[i] for pm, i in idx.items()}


@pytest.mark.parametrize("d", [2, 3])
def test_trap_moments_against_isotropy_free_hierarchy(d):
    rng = np.random.default_rng(11)
    for D_t, D_r, v0, kappa in rng.uniform(0.05, 3.0, size=(10, 4)):
        M = mixed_moments(d, D_t, D_r, v0, kappa)
        m = trap_moments(d, D_t, D_r, v0, kappa)
        assert M[(0, 2)] == pytest.approx(1 / d, rel=1e-12)
        assert M[(0, 4)] == pytest.approx(3 / (d * (d + 2)), rel=1e-12)
        assert M[(1, 1)] == pytest.approx(m["r_dot_p"] / d, rel=1e-12)
        assert M[(2, 0)] == pytest.approx(m["x2"], rel=1e-12)
        assert M[(4, 0)] == pytest.approx(m["x4"], rel=1e-12)


# --------------------------------------------------------------------------------------------------
# trap: simulation
# --------------------------------------------------------------------------------------------------
def simulate_trap(d, D_t, D_r, v0, kappa, rng, n=20_000, dt=0.01, t_burn=6.0, t_avg=8.0, every=20):
    """Per-particle time averages of (r.p, r^2, (r.p)^2, r^2 r.p, r^4, x^4) in the steady state.

    Exact OU step for r with the orientation frozen at the mean of its end points (bias O(dt^2));
    2D: exact angle increments; 3D: geodesic step of angle sigma |eta_perp| (eta_perp Gaussian in the
    tangent plane), sigma^2 = 2 D_r dt (1 - D_r dt/3), so that <P_l(p(t+dt).p(t))> = exp(-l(l+1) D_r dt)
    to O(dt^2) for l = 1, 2 (without the correction the rates are D_r dt/3 too fast)."""
    r = np.zeros((d, n))
    if d == 2:
        th = rng.uniform(0, 2 * np.pi, n)
        p = np.array([np.cos(th), np.sin(th)])
    else:
        p = rng.standard_normal((3, n))
        p /= np.sqrt(np.einsum("in,in->n", p, p))
    decay = math.exp(-kappa * dt)
    push = 0.5 * v0 * -math.expm1(-kappa * dt) / kappa
    kick = math.sqrt(-D_t * math.expm1(-2 * kappa * dt) / kappa)
    sr = math.sqrt(2 * D_r * dt * (1 - D_r * dt / 3)) if d == 3 else math.sqrt(2 * D_r * dt)
    n_burn, n_avg = round(t_burn / dt), round(t_avg / dt)
    acc = np.zeros((6, n))
    samples = 0
    for step in range(n_burn + n_avg):
        if d == 2:
            th += sr * rng.standard_normal(n)
            pn = np.array([np.cos(th), np.sin(th)])
        else:
            eta = rng.standard_normal((3, n))
            eta -= p * np.einsum("in,in->n", p, eta)
            ang = np.sqrt(np.einsum("in,in->n", eta, eta))
            pn = p * np.cos(sr * ang) + eta * (np.sin(sr * ang) / ang)
            pn /= np.sqrt(np.einsum("in,in->n", pn, pn))
        r = decay * r + push * (p + pn) + kick * rng.standard_normal((d, n))
        p = pn
        if step >= n_burn and (step - n_burn) % every == 0:
            R = np.einsum("in,in->n", r, r)
            s = np.einsum("in,in->n", r, p)
            acc += np.array([s, R, s * s, R * s, R * R, (r**4).mean(axis=0)])
            samples += 1
    acc /= samples
    return acc.mean(axis=1), acc.std(axis=1, ddof=1) / math.sqrt(n)


@pytest.mark.parametrize("d", [2, 3])
def test_trap_moments_against_euler_maruyama(d, rng):
    D_t, D_r, v0, kappa = 0.1, 0.5, 2.0, 1.0  # strongly active: excess kurtosis ~ -1.2 (2D), -0.9 (3D)
    m = trap_moments(d, D_t, D_r, v0, kappa)
    mean, se = simulate_trap(d, D_t, D_r, v0, kappa, rng)
    exact = np.array([m[k] for k in ("r_dot_p", "r2", "r_dot_p2", "r2_r_dot_p", "r4", "x4")])
    z = (mean - exact) / se
    assert np.all(np.abs(z) < 5), z
    assert np.all(se / exact < 5e-3)  # the check resolves per-mille deviations
    # the Gaussian with the same variance is excluded by far
    assert abs(3 * m["x2"] ** 2 - mean[5]) > 30 * se[5]


# --------------------------------------------------------------------------------------------------
# sedimentation: angular eigenproblem
# --------------------------------------------------------------------------------------------------
def test_mathieu_ground_eigenvalue_equals_fourier_galerkin():
    for beta in [1e-6, 1e-3, 0.1, 0.5, 1.0, 3.0, 10.0, 100.0, 1e3, 1e4]:
        em = angular_ground_eigenvalue(beta, 2, method="mathieu")
        ef = angular_ground_eigenvalue(beta, 2, method="fourier")
        assert em == pytest.approx(ef, rel=1e-12)
        assert angular_ground_eigenvalue(-beta, 2) == em
        assert -beta <= em < 0


SERIES = {2: (-1 / 2, 7 / 32, -29 / 144, 68687 / 294912), 3: (-1 / 6, 11 / 1080, -47 / 34020, 58213 / 244944000)}


@pytest.mark.parametrize("d", [2, 3])
def test_ground_eigenvalue_small_beta_series(d):
    """Series from docs/derivations/abp_trap_moments.py (2D: = a_0(2 beta)/4, DLMF 28.6.1)."""
    c = SERIES[d]
    methods = ("mathieu", "fourier") if d == 2 else ("legendre",)
    for method in methods:
        for beta in (1e-4, 1e-2, 3e-2):
            series = c[0] * beta**2 + c[1] * beta**4 + c[2] * beta**6 + c[3] * beta**8
            assert angular_ground_eigenvalue(beta, d, method=method) == pytest.approx(series, rel=1e-10)
    assert angular_ground_eigenvalue(0.0, d) == 0.0


@pytest.mark.parametrize("d", [2, 3])
def test_ground_eigenvalue_large_beta_asymptotics(d):
    """Harmonic well about theta = 0: 2D from a_0(h) ~ -2h + 2 sqrt(h) - 1/4 - 1/(32 sqrt(h)) (DLMF 28.8.1)."""
    for beta in (1e4, 1e5, 1e6, 1e7):
        if d == 2:
            asym = -beta + math.sqrt(beta / 2) - 1 / 16 - 1 / (128 * math.sqrt(2 * beta))
            for method in ("mathieu", "fourier"):
                assert angular_ground_eigenvalue(beta, 2, method=method) == pytest.approx(asym, abs=1e-6)
        else:
            asym = -beta + math.sqrt(2 * beta) - 1 / 2
            assert angular_ground_eigenvalue(beta, 3) == pytest.approx(asym, abs=1e-3)


def test_legendre_galerkin_is_converged():
    for beta in (0.3, 7.0, 300.0):
        adaptive = angular_ground_eigenvalue(beta, 3)
        assert angular_ground_eigenvalue(beta, 3, n_modes=800) == pytest.approx(adaptive, rel=1e-13)
    # and a too-small truncation is visibly wrong at large beta
    assert abs(angular_ground_eigenvalue(300.0, 3, n_modes=4) / angular_ground_eigenvalue(300.0, 3) - 1) > 1e-2


@pytest.mark.parametrize("D_t, D_r, v0, v_s", [(0.1, 1.0, 1.0, 0.5), (1.0, 0.3, 5.0, 0.2), (0.01, 2.0, 30.0, 3.0),
                                               (2.0, 1.0, 0.2, 4.0), (0.0, 1.0, 1.0, 0.4)])
def test_2d_mathieu_root_matches_fourier_root(D_t, D_r, v0, v_s):
    a = sedimentation_decay(2, D_t, D_r, v0, v_s, method="mathieu")
    b = sedimentation_decay(2, D_t, D_r, v0, v_s, method="fourier")
    assert a.decay_length == pytest.approx(b.decay_length, rel=1e-8)
    assert a.polar_order == pytest.approx(b.polar_order, rel=1e-8)
    # the root solves 4 (D_t q^2 - q v_s)/D_r = a_0(2 q v0/D_r), written with the Fourier eigenvalue
    q = a.decay_rate
    assert 4 * (D_t * q**2 - q * v_s) / D_r == pytest.approx(
        4 * angular_ground_eigenvalue(q * v0 / D_r, 2, method="fourier"), rel=1e-9)


def qep_fourier(n=48):
    """Modes exp(-q z) sum_k c_k exp(i k theta), k = -n..n: D_t q^2 c + q (v0 C - v_s) c - D_r K c = 0."""
    k = np.arange(-n, n + 1)
    C = 0.5 * (np.eye(k.size, k=1) + np.eye(k.size, k=-1))  # cos theta
    cos_weights = np.zeros(k.size)
    cos_weights[[n - 1, n + 1]] = 0.5
    mean_weights = np.zeros(k.size)
    mean_weights[n] = 1.0
    return np.diag(k**2.0), C, mean_weights, cos_weights


def qep_legendre(n=48):
    """Modes exp(-q z) sum_l c_l P_l(cos theta), Galerkin matrices by Gauss-Legendre quadrature."""
    mu, w = roots_legendre(2 * n + 4)
    l = np.arange(n)
    P = eval_legendre(l[:, None], mu[None, :])
    G = (P * w) @ P.T  # Gram matrix 2/(2l+1) delta
    C = np.linalg.solve(G, (P * w * mu) @ P.T)  # mu f in the P_l basis
    return np.diag(l * (l + 1.0)), C, (P * w).sum(axis=1), (P * w * mu).sum(axis=1)


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("D_t, D_r, v0, v_s", [(0.1, 1.0, 1.0, 0.5), (0.5, 0.4, 3.0, 0.3), (2.0, 1.0, 0.5, 2.0)])
def test_tail_is_the_slowest_mode_of_the_full_z_eigenproblem(d, D_t, D_r, v0, v_s):
    """All modes of the stationary FP equation in z: a quadratic eigenvalue problem in q (hyperbolic,
    hence real spectrum); the tail is its smallest positive q, with a positive angular profile."""
    K, C, mean_w, cos_w = (qep_fourier if d == 2 else qep_legendre)()
    m = K.shape[0]
    A = np.block([[np.zeros((m, m)), np.eye(m)], [D_r * K / D_t, -(v0 * C - v_s * np.eye(m)) / D_t]])
    ev, vec = np.linalg.eig(A)
    assert np.max(np.abs(ev.imag)) < 1e-8 * np.max(np.abs(ev))
    pos = np.flatnonzero(ev.real > 0)
    i = pos[np.argmin(ev.real[pos])]
    tail = sedimentation_decay(d, D_t, D_r, v0, v_s)
    assert isinstance(tail, SedimentationTail)
    assert ev.real[i] == pytest.approx(tail.decay_rate, rel=1e-8)
    c = np.real(vec[:m, i] / vec[0, i]) if d == 3 else np.real(vec[:m, i] / vec[m // 2, i])
    assert (cos_w @ c) / (mean_w @ c) == pytest.approx(tail.polar_order, rel=1e-8)
    # positive profile f(theta)
    th = np.linspace(0, np.pi, 181)
    if d == 2:
        k = np.arange(-(m // 2), m // 2 + 1)
        f = np.real(np.exp(1j * np.outer(th, k)) @ c)
    else:
        f = eval_legendre(np.arange(m)[None, :], np.cos(th)[:, None]) @ c
    assert np.all(f / (mean_w @ c) > 0)


# --------------------------------------------------------------------------------------------------
# sedimentation: limits and consistency
# --------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("d", [2, 3])
def test_sedimentation_limits(d):
    D_t, D_r, v0, v_s = 0.3, 0.8, 1.2, 0.4
    # v0 -> 0: the barometric length D_t/v_s
    assert sedimentation_decay_passive(D_t, v_s) == pytest.approx(D_t / v_s, rel=1e-15)
    tail0 = sedimentation_decay(d, D_t, D_r, 0.0, v_s)
    assert tail0.decay_length == pytest.approx(D_t / v_s, rel=1e-15) and tail0.polar_order == 0.0
    tail = sedimentation_decay(d, D_t, D_r, 1e-5, v_s)
    assert tail.decay_length == pytest.approx(D_t / v_s, rel=1e-8)
    # weak sedimentation: lambda v_s -> D_eff, polar order -> v0 v_s/(d (d-1) D_r D_eff)
    De = d_eff(d, D_t, D_r, v0)
    tail = sedimentation_decay(d, D_t, D_r, v0, 1e-4)
    assert tail.decay_length * 1e-4 == pytest.approx(De, rel=1e-6)
    assert tail.polar_order == pytest.approx(v0 * 1e-4 / (d * (d - 1) * D_r * De), rel=1e-6)
    # strong sedimentation: passive-like, lambda v_s/D_t -> 1
    tail = sedimentation_decay(d, D_t, D_r, v0, 1e5)
    assert tail.decay_length * 1e5 / D_t == pytest.approx(1.0, rel=1e-4)
    # D_t -> 0 is continuous; there zero flux forces <p_z> = v_s/v0
    t_small = sedimentation_decay(d, 1e-10, D_r, v0, v_s)
    t_zero = sedimentation_decay(d, 0.0, D_r, v0, v_s)
    assert t_small.decay_length == pytest.approx(t_zero.decay_length, rel=1e-8)
    assert t_zero.polar_order == pytest.approx(v_s / v0, rel=1e-12)
    # activity lengthens the tail, but less than the weak-sedimentation estimate D_eff/v_s
    tail = sedimentation_decay(d, D_t, D_r, v0, v_s)
    assert D_t / v_s < tail.decay_length < De / v_s


@pytest.mark.parametrize("d", [2, 3])
def test_polar_order_is_the_zero_flux_value(d):
    for D_t, D_r, v0, v_s in [(0.1, 1.0, 1.0, 0.5), (1.0, 0.3, 5.0, 0.2), (0.05, 2.0, 10.0, 0.5)]:
        tail = sedimentation_decay(d, D_t, D_r, v0, v_s)
        assert tail.decay_length == pytest.approx(1 / tail.decay_rate, rel=1e-15)
        assert tail.polar_order == pytest.approx((v_s - D_t * tail.decay_rate) / v0, rel=1e-10)
        assert 0 < tail.polar_order < 1


def test_2d_tail_against_brownian_dynamics(rng):
    """ABPs above a reflecting wall. Tail z > 2 (the next mode decays ~ exp(-4.4 z)): mean excess
    height = lambda (exponential), mean cos(theta) = <p_z>. Started from the predicted exponential
    profile with random orientations (the profile itself relaxes slowly, ~v_s^2/(4 D_eff)); a 28 %
    error in lambda leaves a ~8 % deviation after this run, resolved at ~1.5 %."""
    D_t, D_r, v0, v_s = 0.1, 1.0, 1.0, 0.5
    tail = sedimentation_decay(2, D_t, D_r, v0, v_s)
    n, dt, z0 = 20_000, 0.01, 2.0
    z = rng.exponential(tail.decay_length, n)
    th = rng.uniform(0, 2 * np.pi, n)
    c = np.cos(th)  # theta from +z: p_z = cos(theta)
    S, P, N = np.zeros(n), np.zeros(n), np.zeros(n)
    n_burn, n_avg = round(10 / dt), round(20 / dt)
    for step in range(n_burn + n_avg):
        th += math.sqrt(2 * D_r * dt) * rng.standard_normal(n)
        cn = np.cos(th)
        z += (0.5 * v0 * (c + cn) - v_s) * dt + math.sqrt(2 * D_t * dt) * rng.standard_normal(n)
        np.abs(z, out=z)
        c = cn
        if step >= n_burn and (step - n_burn) % 10 == 0:
            above = z > z0
            S += np.where(above, z - z0, 0.0)
            P += np.where(above, c, 0.0)
            N += above
    lam, pz = S.sum() / N.sum(), P.sum() / N.sum()
    se_lam = np.std(S - lam * N, ddof=1) / N.mean() / math.sqrt(n)  # ratio estimator over independent particles
    se_pz = np.std(P - pz * N, ddof=1) / N.mean() / math.sqrt(n)
    assert abs(lam - tail.decay_length) < 5 * se_lam, (lam, se_lam, tail.decay_length)
    assert abs(pz - tail.polar_order) < 5 * se_pz, (pz, se_pz, tail.polar_order)
    assert se_pz < 0.01 and se_lam / lam < 0.03


# --------------------------------------------------------------------------------------------------
# bad input
# --------------------------------------------------------------------------------------------------
GOOD = dict(D_t=0.1, D_r=1.0, v0=1.0)


@pytest.mark.parametrize("name", ["D_t", "D_r", "v0"])
@pytest.mark.parametrize("value", [-1e-3, math.nan, math.inf, "x"])
def test_negative_or_non_finite_parameters_raise(name, value):
    kw = dict(GOOD, **{name: value})
    with pytest.raises(ValueError, match=name):
        msd_free(1.0, 2, **kw)
    with pytest.raises(ValueError, match=name):
        trap_moments(3, kappa=1.0, **kw)
    with pytest.raises(ValueError, match=name):
        sedimentation_decay(2, v_s=0.5, **kw)


@pytest.mark.parametrize("d", [1, 4, 2.5, True, "2", None])
def test_bad_dimension_raises(d):
    with pytest.raises(ValueError, match="d must be 2 or 3"):
        msd_free(1.0, d, **GOOD)
    with pytest.raises(ValueError, match="d must be 2 or 3"):
        trap_moments(d, kappa=1.0, **GOOD)
    with pytest.raises(ValueError, match="d must be 2 or 3"):
        sedimentation_decay(d, v_s=0.5, **GOOD)
    with pytest.raises(ValueError, match="d must be 2 or 3"):
        angular_ground_eigenvalue(1.0, d)


def test_other_bad_input_raises():
    with pytest.raises(ValueError, match="kappa"):
        trap_moments(2, kappa=0.0, **GOOD)
    with pytest.raises(ValueError, match="kappa"):
        trap_moments(2, kappa=-1.0, **GOOD)
    with pytest.raises(ValueError, match="t must be"):
        msd_free([1.0, -1.0], 2, **GOOD)
    with pytest.raises(ValueError, match="v_s"):
        sedimentation_decay(2, v_s=0.0, **GOOD)
    with pytest.raises(ValueError, match="v_s"):
        sedimentation_decay_passive(0.1, -1.0)
    with pytest.raises(ValueError, match="D_t"):
        sedimentation_decay_passive(-0.1, 1.0)
    with pytest.raises(ValueError, match="no sedimentation tail"):
        sedimentation_decay(3, 0.0, 1.0, 0.5, 0.5)
    with pytest.raises(ValueError, match="D_r must be positive"):
        sedimentation_decay(2, 0.1, 0.0, 1.0, 0.5)
    with pytest.raises(ValueError, match="method"):
        angular_ground_eigenvalue(1.0, 3, method="mathieu")
    for bad in (1, 2.5, "8", True):
        with pytest.raises(ValueError, match="n_modes"):
            angular_ground_eigenvalue(1.0, 3, n_modes=bad)
    with pytest.raises(ValueError, match="beta"):
        angular_ground_eigenvalue(math.nan, 2)


@pytest.mark.parametrize("x", [-7.0, -1.5, -0.05, 1e-3, 0.0999, 0.1001, 0.5, 2.0, 30.0])
def test_aligned_orientation_is_the_boltzmann_average_of_exp_x_pz(x):
    """<p_z> and <p_z^2> - 1/3 in exp(x p_z) by 30-digit quadrature over u = p_z (mpmath; the measure on the sphere
    is du dphi); the small-|x| series and the closed form meet at |x| = 0.1."""
    import mpmath

    def w(f):
        with mpmath.workdps(30):
            return float(mpmath.quad(lambda u: f(u) * mpmath.exp(x * u), [-1, 0, 1]))

    z = w(lambda u: 1)
    polar, q = aligned_orientation(x)
    assert polar == pytest.approx(w(lambda u: u) / z, rel=1e-10)
    assert q == pytest.approx(w(lambda u: u * u - mpmath.mpf(1) / 3) / z, rel=1e-9)
    assert aligned_orientation(-x) == pytest.approx((-polar, q), rel=1e-15)
    with pytest.raises(ValueError, match="x = T0/kT"):
        aligned_orientation(np.inf)


@pytest.mark.parametrize("d, D_r", [(2, 1.0), (3, 0.7), (2, 1.5)])  # (2, 1.5): gamma = 2 kappa, the degenerate case
def test_trap_moments_time_solves_the_closed_hierarchy(d, D_r):
    """<r.p>(t), <r^2>(t) from the closed-form solution against a numerical integration of the first two hierarchy
    equations (scipy solve_ivp, rtol 1e-11), the initial values at t = 0 and the stationary moments at t -> inf."""
    from scipy.integrate import solve_ivp

    D_t, v0, kappa = 0.8, 2.0, 1.5 if (d, D_r) == (2, 1.5) else 0.9
    r2_0, s_0 = 0.3, 0.4
    gamma = kappa + (d - 1) * D_r

    def rhs(t, y):
        s, r = y
        return [v0 - gamma * s, 2 * d * D_t + 2 * v0 * s - 2 * kappa * r]

    t = np.linspace(0, 6, 25)
    num = solve_ivp(rhs, (0, 6), [s_0, r2_0], t_eval=t, rtol=1e-11, atol=1e-13)
    got = exact.trap_moments_time(t, d, D_t, D_r, v0, kappa, r2_0=r2_0, r_dot_p_0=s_0)
    np.testing.assert_allclose(got["r_dot_p"], num.y[0], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(got["r2"], num.y[1], rtol=1e-8, atol=1e-10)
    assert exact.trap_moments_time(0.0, d, D_t, D_r, v0, kappa, r2_0=r2_0, r_dot_p_0=s_0)["r2"] == pytest.approx(r2_0)
    late = exact.trap_moments_time(200.0, d, D_t, D_r, v0, kappa, r2_0=r2_0)
    ss = exact.trap_moments(d, D_t, D_r, v0, kappa)
    assert late["r2"] == pytest.approx(ss["r2"], rel=1e-12) and late["r_dot_p"] == pytest.approx(ss["r_dot_p"])
    with pytest.raises(ValueError, match="t must be finite and non-negative"):
        exact.trap_moments_time(-1.0, d, D_t, D_r, v0, kappa, r2_0=r2_0)


@pytest.mark.parametrize("d", [2, 3])
def test_free_moments_time_solve_the_free_hierarchy(d):
    """kappa = 0 in the first two hierarchy equations, integrated numerically from <r.p>(0) = 0: the closed forms of
    free_moments_time (r2_0 + msd_free and the relaxing <r.p>) to 1e-8; D_r = 0 is ballistic."""
    from scipy.integrate import solve_ivp

    D_t, D_r, v0, r2_0 = 0.7, 1.3, 2.0, 0.4
    g = (d - 1) * D_r
    t = np.linspace(0, 5, 21)
    num = solve_ivp(lambda _, y: [v0 - g * y[0], 2 * d * D_t + 2 * v0 * y[0]], (0, 5), [0.0, r2_0], t_eval=t,
                    rtol=1e-11, atol=1e-13)
    got = exact.free_moments_time(t, d, D_t, D_r, v0, r2_0=r2_0)
    np.testing.assert_allclose(got["r_dot_p"], num.y[0], rtol=1e-8, atol=1e-10)
    np.testing.assert_allclose(got["r2"], num.y[1], rtol=1e-8, atol=1e-10)
    assert exact.free_moments_time(2.0, d, 0.0, 0.0, v0, r2_0=0.0) == pytest.approx({"r2": 16.0, "r_dot_p": 4.0})
