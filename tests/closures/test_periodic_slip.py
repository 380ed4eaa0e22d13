"""Fourier slip kernels for periodic boxes and periodic monolayers (closures.periodic_slip): the derivative basis
reproduces the real-space kernels, the regularisers are exact outside r = 2b, periodic convolutions approach the
free-space direct sums, the quasi-2D transforms equal the k_z integrals of the 3D ones."""

import itertools
import math

import numpy as np
import pytest
from scipy import integrate

from closures import periodic_slip as ps
from closures.convolution import Convolution
from closures.pair import slip_fourier
from particles.greens import unbounded as gu
from particles.modes import SlipModes

MODES = ("2s", "3t", "3a", "3s", "4a")


def _tensor(mode, p):
    return SlipModes.uniaxial(np.asarray(p, float)[None, :], **{"V" + mode: 1.0}).full(mode)[0]


def _direct(mode, p, d, weights, b):
    """Free-space sum of the real-space kernels at offsets d (N, 3) with weights (N,): (u (3,), w (3,))."""
    t = _tensor(mode, p)
    u = (gu.propulsion_t(mode, d, t, b) * weights[:, None]).sum(0)
    w = (gu.propulsion_r(mode, d, t, b) * weights[:, None]).sum(0)
    return u, w


def _rel(got, want):
    scale = np.abs(want).max()
    return np.abs(got - want).max() / scale if scale > 0 else np.abs(got).max()


@pytest.fixture(scope="module")
def derivatives():
    """Exact derivative tensors of 1/r ('h') and r ('b') up to order 4, by sympy: (kind, n) -> fn(x (N, 3))."""
    sp = pytest.importorskip("sympy")
    xs = sp.symbols("x0:3", real=True)
    r = sp.sqrt(sum(v**2 for v in xs))
    out = {}
    for kind, f in (("h", 1 / r), ("b", r)):
        for n in range(1, 5):
            comp = {key: sp.lambdify(xs, sp.diff(f, *[xs[i] for i in key]), "numpy")
                    for key in itertools.combinations_with_replacement(range(3), n)}

            def ev(x, comp=comp, n=n):
                vals = {key: np.broadcast_to(fn(x[:, 0], x[:, 1], x[:, 2]), x.shape[:1]) for key, fn in comp.items()}
                t = np.empty(x.shape[:1] + (3,) * n)
                for idx in itertools.product(range(3), repeat=n):
                    t[(slice(None),) + idx] = vals[tuple(sorted(idx))]
                return t

            out[(kind, n)] = ev
    return out


def test_derivative_basis_reproduces_the_real_space_kernels(derivatives):
    """``sum C:d^n f_kind`` of slip_derivative_terms equals propulsion_t and propulsion_r of every mode for r > 0
    (measured max relative residual 1.8e-15), and slip_fourier_3d is ``sum C:(ik)^n f^_kind`` with the regularisers
    (7e-16)."""
    rng = np.random.default_rng(3)
    b = 0.8
    p = np.array([0.3, -0.5, 0.81])
    x = rng.normal(size=(40, 3))
    x *= (rng.uniform(0.3, 6.0, 40) / np.linalg.norm(x, axis=1))[:, None]
    k = rng.normal(size=(25, 3)) * 1.5
    kk = np.linalg.norm(k, axis=1)
    rad = {"h": 4 * np.pi * ps.regulariser("h", kk, b) / kk**2, "b": -8 * np.pi * ps.regulariser("b", kk, b) / kk**4}
    for mode in MODES:
        terms = ps.slip_derivative_terms(p, {"V" + mode: 1.0}, b)
        t = _tensor(mode, p)
        fourier = {"t": np.zeros((25, 3), complex), "r": np.zeros((25, 3), complex)}
        for out, fn in (("t", gu.propulsion_t), ("r", gu.propulsion_r)):
            want = fn(mode, x, t, b)
            got = np.zeros_like(want)
            for (o, kind, n), c in terms.items():
                if o != out:
                    continue
                sub = list(range(1, n + 1))
                got += np.einsum(c, [0] + sub, derivatives[(kind, n)](x), [40] + sub, [40, 0])
                kt = np.broadcast_to(c, (25,) + c.shape)
                for _ in range(n):  # C:k^n, contracting the last index
                    kt = np.einsum("N...i,Ni->N...", kt, k)
                fourier[o] += (1j**n) * kt * rad[kind][:, None]
            assert np.abs(got - want).max() <= 1e-13 * max(np.abs(want).max(), 1e-300), (mode, out)
        u, w = ps.slip_fourier_3d(k, p, {"V" + mode: 1.0}, b)
        assert np.abs(u - fourier["t"]).max() <= 1e-13 * np.abs(u).max()
        assert np.abs(w - fourier["r"]).max() <= 1e-13 * max(np.abs(w).max(), 1e-300)


def test_explicit_2s_and_3t_transforms():
    """Closed forms: 3t ``-(4 pi b^3/45) gh k (k.V)/k^2``; 2s ``-(20 pi i b^2/3) gh E.k/k^2 + (20 pi i b^2/3) gb
    k (k.E.k)/k^4 - (16 pi i b^4/9) gh k (k.E.k)/k^2`` and ``w = (10 pi b^2/3) gh k x (E.k)/k^2``; 0 at k = 0."""
    rng = np.random.default_rng(4)
    b = 1.3
    p = np.array([0.2, 0.9, -0.4])
    k = np.concatenate([np.zeros((1, 3)), rng.normal(size=(30, 3)) * 2])
    kk = np.linalg.norm(k, axis=1)
    k2 = np.where(kk > 0, kk**2, np.inf)
    gh, gb = ps.regulariser("h", kk, b), ps.regulariser("b", kk, b)
    v = _tensor("3t", p)
    u, w = ps.slip_fourier_3d(k, p, {"V3t": 1.0}, b)
    assert np.allclose(u, (-(4 * np.pi * b**3 / 45) * gh * (k @ v) / k2)[:, None] * k, rtol=1e-13, atol=0)
    assert np.all(w == 0) and np.all(u[0] == 0)
    e = _tensor("2s", p)
    ek = k @ e
    kek = np.einsum("ia,ia->i", k, ek)
    want = (-(20j * np.pi * b**2 / 3) * (gh / k2)[:, None] * ek
            + (20j * np.pi * b**2 / 3) * (gb * kek / k2**2)[:, None] * k
            - (16j * np.pi * b**4 / 9) * (gh * kek / k2)[:, None] * k)
    u, w = ps.slip_fourier_3d(k, p, {"V2s": 1.0}, b)
    assert np.allclose(u, want, rtol=1e-13, atol=1e-15)
    assert np.allclose(w, (10 * np.pi * b**2 / 3) * (gh / k2)[:, None] * np.cross(k, ek), rtol=1e-13, atol=1e-15)


@pytest.mark.slow
def test_regularisers_are_exact_outside_2b():
    """``gh``, ``gb`` are the transforms of the polynomial profiles of bump_profiles (measured 6e-15), which are
    even polynomials inside ``a = 2b`` joining ``1/r`` (C^5) and ``r`` (C^7) at a; ``gb = 1 + O(k^4)``; the radial
    inverse transforms (adaptive quad) equal ``Phi/a`` and ``a (X - s)`` inside a and ``1/r``, 0 outside (measured
    5e-10 and 2e-8, limited by the truncated oscillatory tail)."""
    b, a = 0.9, 1.8
    s, w = np.polynomial.legendre.leggauss(120)
    s, w = (s + 1) / 2, w / 2
    for kind in ("h", "b"):
        G, lap, phi, X = ps.bump_profiles(kind)
        assert abs(4 * np.pi * np.sum(w * G(s) * s**2) - 1) < 1e-13
        for k in (1e-3, 0.4, 2.0, 7.0, 25.0):
            num = 4 * np.pi * np.sum(w * G(s) * np.sinc(k * a * s / np.pi) * s**2)
            assert abs(ps.regulariser(kind, k, b) - num) < 2e-14
        # regular inside (even polynomials of s) and C^5 with the exterior 1/s at s = 1, so that the kernels
        # (<= 4 derivatives) are C^1 everywhere
        assert np.all(phi.coef[1::2] == 0) and np.all(X.coef[1::2] == 0)
        for j in range(6):
            assert abs(phi.deriv(j)(1.0) - (-1) ** j * math.factorial(j)) < 1e-10 * math.factorial(j + 1)
    _, _, _, X = ps.bump_profiles("b")
    for j in range(8):  # X = s outside: C^7 at s = 1
        assert abs(X.deriv(j)(1.0) - (1.0 if j <= 1 else 0.0)) < 1e-10 * math.factorial(j + 1)
    k = np.array([1e-2, 2e-2])
    q4 = (ps.regulariser("b", k, b) - 1) / k**4  # finite: no k^2 term
    assert abs(q4[0] / q4[1] - 1) < 1e-3
    _, _, phi_h, _ = ps.bump_profiles("h")
    _, _, _, x_b = ps.bump_profiles("b")
    for r in (0.6, 1.5, 1.9, 3.0):
        fh = 2 / (np.pi * r) * integrate.quad(lambda q: ps.regulariser("h", q, b) * np.sin(q * r) / q, 0, 400,
                                              limit=2000)[0]
        assert abs(fh - (phi_h(r / a) / a if r < a else 1 / r)) < 2e-9
        fb = integrate.quad(lambda q: (ps.regulariser("b", q, b) - 1) * (-8 * np.pi) / q**3 * np.sin(q * r), 1e-3, 400,
                            limit=4000)[0] / (2 * np.pi**2 * r)
        assert abs(fb - (a * (x_b(r / a) - r / a) if r < a else 0.0)) < 2e-7


@pytest.mark.slow
def test_periodic_3d_kernels_converge_to_the_free_space_sums():
    """Periodic box, spacing b = 1, Gaussian blob (sigma = 2 b, resolved to 3e-9) 14 b from the target: the periodic
    convolution (Convolution, k = 0 dropped) of every mode equals the free-space direct sum of propulsion_t and
    propulsion_r (cut at r < 2b) up to the periodic images. Measured relative errors, L = 64 -> 128 b, translation:
    2s 7.5e-2 -> 1.0e-2 (L^-2.9), 3t 2.7e-2 -> 3.7e-3 (L^-2.9), 3s 1.1e-1 -> 1.7e-2 (L^-2.7) (the lattice sum of
    1/r adds ``(2 pi/3) r^2/L^3``, felt by ``E_ac d_c(1/r)`` and ``V_c d_a d_c(1/r)``; that of r adds quartics
    ``~ x^4/L^3``, felt by the ``d^3 r``, ``d^4 r`` parts of 2s and 3s); all other parts see only O(L^-5):
    3a 4.1e-3 -> 1.4e-4 and 4a 5.1e-3 -> 1.6e-4 (L^-4.9); rotation:
    2s 4.1e-3 -> 1.4e-4, 3a 5.3e-3 -> 1.8e-4, 3s 5.1e-3 -> 1.7e-4, 4a 2.3e-3 -> 7.4e-5. The new 2s and 3t transforms
    agree with pair.slip_fourier (another regularisation inside 2b) to 1.4e-9 and 2.4e-8 at 14 b (the blob's tail
    within 2b of the target, exp(-12^2/8) = 1.5e-8) and to 9e-15 and 1.7e-13 at 17.5 b."""
    b, h = 1.0, 1.0
    p = np.array([0.3, -0.2, 0.93])
    p /= np.linalg.norm(p)
    off = np.array([10, -7, 7])
    errs = {}
    for n in (64, 128):
        x = np.arange(n) * h
        X = np.meshgrid(x, x, x, indexing="ij")
        r2 = sum((xi - n // 2 * h) ** 2 for xi in X)
        rho = np.exp(-r2 / (2 * 2.0**2))
        rho[rho < 1e-16] = 0.0
        idx = tuple(int(i) for i in n // 2 + off)
        target = np.array([xi[idx] for xi in X])
        sel = rho > 0
        d = target - np.stack([xi[sel] for xi in X], -1)
        far = np.linalg.norm(d, axis=1) >= 2 * b
        d, wgt = d[far], rho[sel][far] * h**3
        for mode in MODES:
            slip = {"V" + mode: 1.0}

            def kern(k, slip=slip):
                u, w = ps.slip_fourier_3d(k, p, slip, b)
                return np.concatenate([u, w], -1)[..., None]

            field = Convolution(kern, (n,) * 3, (h,) * 3, periodic=True)(rho[None])
            got = field[(slice(None),) + idx]
            u, w = _direct(mode, p, d, wgt, b)
            errs.setdefault(mode, []).append((_rel(got[:3], u), _rel(got[3:], w) if np.any(w) else 0.0))
            if mode in ("2s", "3t"):
                old = Convolution(lambda k, slip=slip: slip_fourier(k, p, slip, b)[..., None], (n,) * 3, (h,) * 3,
                                  periodic=True)(rho[None])
                assert _rel(old[(slice(None),) + idx], got[:3]) < 1e-7, mode
                idx2 = tuple(int(i) for i in n // 2 + np.array([12, -9, 9]))  # 17.5 b: no blob within 2b
                assert _rel(old[(slice(None),) + idx2], field[(slice(0, 3),) + idx2]) < 1e-12, mode
    for mode, ((t64, r64), (t128, r128)) in errs.items():
        fast = mode in ("3a", "4a")  # no k^2/k^2 part: images fall as L^-5
        assert t128 < (3e-4 if fast else 2e-2), (mode, t128)
        assert t64 / t128 > (20 if fast else 5.5), (mode, t64, t128)
        if mode != "3t":
            assert r128 < 3e-4 and r64 / r128 > 20, (mode, r64, r128)


@pytest.mark.slow  # (moved to the slow checks to keep the default run under 15 min)
def test_monolayer_equals_the_kz_integral_of_the_3d_transforms():
    """``slip_fourier_monolayer`` = ``(1/2 pi) Int dk_z slip_fourier_3d(q, k_z)`` by adaptive quad_vec (to 1e-12,
    k_z < 400, the integrand falls as k_z^-4 and oscillates): measured <= 1e-13 for 2s, 3t, 3s at b = 0.7; 3a and 4a
    vanish in the plane (mirror symmetry z -> -z with p in the plane), both ways."""
    b, th = 0.7, 0.7
    p = np.array([np.cos(th), np.sin(th), 0.0])

    def integrand(kz, q, slip):
        k = np.array([[q[0], q[1], kz], [q[0], q[1], -kz]])
        u, w = ps.slip_fourier_3d(k, p, slip, b)
        v = np.concatenate([u[:, :2], w[:, 2:]], 1).sum(0) / (2 * np.pi)
        return np.concatenate([v.real, v.imag])

    for mode, qs in (("2s", [(0.3, -0.1), (-1.7, 1.3)]), ("3t", [(0.9, 0.4)]), ("3s", [(0.3, -0.1), (-1.7, 1.3)]),
                     ("3a", [(0.9, 0.4)]), ("4a", [(0.9, 0.4)])):
        for q in qs:
            q = np.array(q)
            res = integrate.quad_vec(lambda kz: integrand(kz, q, {"V" + mode: 1.0}), 0, 400, epsabs=1e-15, epsrel=1e-12,
                                     limit=20000)[0]
            u, w = ps.slip_fourier_monolayer(q, th, {"V" + mode: 1.0}, b)
            got = np.concatenate([u, [w]])
            got = np.concatenate([got.real, got.imag])
            if mode in ("3a", "4a"):
                assert np.abs(got).max() < 1e-16 and np.abs(res).max() < 1e-15
            else:
                assert np.abs(got - res).max() < 1e-10 * np.abs(res).max(), (mode, q)


def test_monolayer_symmetries():
    """Zero at q = 0; q given as (..., 3) ignores q_z; rotating q and theta by alpha rotates U by alpha and leaves
    W_z unchanged (measured 7e-16); ``U(-q) = conj U(q)`` (real kernels); 2s is imaginary, 3t real."""
    rng = np.random.default_rng(5)
    b = 1.0
    slip = {"V2s": -0.7, "V3t": 1.3, "V3a": 0.4, "V3s": 0.9, "V4a": -0.5}
    q = rng.normal(size=(6, 5, 2)) * 1.5
    q[0, 0] = 0.0
    th = 0.4
    u, w = ps.slip_fourier_monolayer(q, th, slip, b)
    assert u.shape == (6, 5, 2) and w.shape == (6, 5)
    assert np.all(u[0, 0] == 0) and w[0, 0] == 0
    q3 = np.concatenate([q, rng.normal(size=(6, 5, 1))], -1)
    u3, w3 = ps.slip_fourier_monolayer(q3, th, slip, b)
    assert np.array_equal(u3, u) and np.array_equal(w3, w)
    for alpha in (0.9, -2.2):
        rot = np.array([[np.cos(alpha), -np.sin(alpha)], [np.sin(alpha), np.cos(alpha)]])
        ur, wr = ps.slip_fourier_monolayer(q @ rot.T, th + alpha, slip, b)
        assert np.abs(ur - u @ rot.T).max() < 1e-13 * np.abs(u).max()
        assert np.abs(wr - w).max() < 1e-13 * np.abs(w).max()
    um, wm = ps.slip_fourier_monolayer(-q, th, slip, b)
    assert np.allclose(um, np.conj(u), rtol=0, atol=1e-14) and np.allclose(wm, np.conj(w), rtol=0, atol=1e-14)
    u2, _ = ps.slip_fourier_monolayer(q, th, {"V2s": 1.0}, b)
    u3t, _ = ps.slip_fourier_monolayer(q, th, {"V3t": 1.0}, b)
    assert np.all(u2.real == 0) and np.all(u3t.imag == 0)


def test_monolayer_harmonics_reconstruct_the_kernel():
    """``a_h(q)`` of monolayer_slip_harmonics_fourier equal an independent 9-point trapezoid over theta of
    slip_fourier_monolayer (exact for the degree <= 6 integrand), and ``sum_h a_h phi_h(theta)`` reproduces the kernel
    at any theta (measured 1e-15 for both)."""
    rng = np.random.default_rng(6)
    b = 0.8
    slip = {"V2s": -0.7, "V3t": 1.3, "V3a": 0.4, "V3s": 0.9, "V4a": -0.5}
    q = rng.normal(size=(40, 2)) * 2
    ut, wz = ps.monolayer_slip_harmonics_fourier(q, slip, b, 3)
    assert ut.shape == (40, 2, 7) and wz.shape == (40, 7)

    def phi(t):
        return np.array([1.0] + sum(([np.cos(m * t), np.sin(m * t)] for m in (1, 2, 3)), []))

    nt = 9
    acc_u = np.zeros_like(ut)
    acc_w = np.zeros_like(wz)
    for t in 2 * np.pi * np.arange(nt) / nt + 0.3:
        u, w = ps.slip_fourier_monolayer(q, t, slip, b)
        f = phi(t) * (2 * np.pi / nt) / np.array([2 * np.pi] + [np.pi] * 6)
        acc_u += u[:, :, None] * f
        acc_w += w[:, None] * f
    assert np.abs(acc_u - ut).max() < 1e-13 * np.abs(ut).max()
    assert np.abs(acc_w - wz).max() < 1e-13 * np.abs(wz).max()
    for t in (0.0, 1.234, 4.0):
        u, w = ps.slip_fourier_monolayer(q, t, slip, b)
        assert np.abs(ut @ phi(t) - u).max() < 1e-13 * np.abs(u).max()
        assert np.abs(wz @ phi(t) - w).max() < 1e-13 * np.abs(w).max()
    u1, w1 = ps.monolayer_slip_harmonics_fourier(q, {"V3t": 1.0}, b, 1)  # 3t: degree 1 only
    assert u1.shape == (40, 2, 3) and np.abs(w1).max() == 0


def test_periodic_monolayer_converges_to_the_free_space_sum():
    """Periodic monolayer, spacing b/2, Gaussian blob (sigma = b) 9.6 b from the target: the periodic convolution
    (q = 0 dropped) approaches the in-plane direct sum of the real-space kernels. Measured relative errors,
    L = 32, 64, 128 b: 2s 1.6e-1, 2.1e-2, 2.7e-3 (L^-3); 3t 1.4e-1, 1.3e-2, 1.5e-3 (L^-3); 3s 1.9, 5.2e-1, 1.3e-1
    (L^-2): the 3s kernel restricted to the plane has a non-zero mean, ``lim_{q->0} U^(q) = (539 pi/10240) b^2 p
    = 0.1654 b^2 p`` (= (7/72)(4 pi/5)(3465/5120) b^2 p, from ``S_azz d_z^2(1/r)`` regularised: it depends on the
    inner profile), which the q = 0 convention subtracts as a uniform ``-U^(0+) M/L^2``; adding it back gives
    1.9e-1, 1.2e-2, 1.3e-3 (L^-3)."""
    b, h, th = 1.0, 0.5, 0.7
    p = np.array([np.cos(th), np.sin(th), 0.0])
    off = np.array([15, -12])
    keys = ("2s", "3t", "3s")
    u0, _ = ps.slip_fourier_monolayer(np.array([[1e-7, 0.0], [0.0, 1e-7], [-7e-8, 7e-8]]), th, {"V3s": 1.0}, b)
    assert np.allclose(u0, (539 * np.pi / 10240) * b**2 * p[:2], rtol=1e-6, atol=0)
    errs = []
    for n in (64, 128, 256):
        L = n * h
        x = np.arange(n) * h
        X = np.meshgrid(x, x, indexing="ij")
        rho = np.exp(-sum((xi - n // 2 * h) ** 2 for xi in X) / 2.0)
        idx = tuple(int(i) for i in n // 2 + off)
        target = np.array([xi[idx] for xi in X] + [0.0])
        sel = rho > 1e-300
        d = target - np.stack([xi[sel] for xi in X] + [np.zeros(sel.sum())], -1)
        far = np.linalg.norm(d, axis=1) >= 2 * b
        d, wgt = d[far], rho[sel][far] * h * h

        def kern(q):
            cols = []
            for mode in keys:
                u, w = ps.slip_fourier_monolayer(q, th, {"V" + mode: 1.0}, b)
                cols.append(np.concatenate([u, w[..., None]], -1))
            return np.concatenate(cols, -1)[..., None]

        got = Convolution(kern, (n, n), (h, h), periodic=True)(rho[None])[(slice(None),) + idx].reshape(3, 3)
        row = []
        for i, mode in enumerate(keys):
            u, w = _direct(mode, p, d, wgt, b)
            want = np.array([u[0], u[1], w[2]])
            row.append(_rel(got[i], want))
            if mode == "3s":
                row.append(_rel(got[i] + np.array([u0[0, 0], u0[0, 1], 0.0]) * rho.sum() * h * h / L**2, want))
        errs.append(row)
    e = np.array(errs)  # (L, [2s, 3t, 3s, 3s corrected])
    assert np.all(e[-1, [0, 1, 3]] < 3e-3), e
    assert np.all(e[1:, [0, 1, 3]] * 6 < e[:-1, [0, 1, 3]]), e
    assert np.all(e[1:, 2] * 3 < e[:-1, 2]) and e[-1, 2] > 0.05, e  # only L^-2 without the mean


# ------------------------------------------------------------------ periodic monolayers above a plane boundary
def _periodic_vs_free(geometry, slip, force, L_values, h=0.5, nt=8):
    """Pair velocity (U_x, U_y, W_z) of a mean-field monolayer at a probe 9 b from a blob, periodic and free."""
    from closures.pair import MonolayerPair
    from smolu.models.abp2d import make_grid

    errs = []
    for L in L_values:
        n = int(L / h)
        out = []
        for per in (True, False):
            grid = make_grid((-L / 2, L / 2), (-L / 2, L / 2), (n, n, nt), periodic=(per, per))
            x, y, th = np.meshgrid(*grid.axes_coords, indexing="ij")
            c = np.exp(-(x**2 + y**2) / 2) * (1 + 0.6 * np.cos(th - 0.5) + 0.3 * np.cos(2 * th))
            f = None if force is None else np.broadcast_to(np.asarray(force, float)[:, None, None], (2, n, n))
            u, w = MonolayerPair(geometry, kT=1e-12, grid=grid, closure="mean_field", slip=slip,
                                 supersample=1).velocities(c, force=f)
            i, j = n // 2 + int(9 / h), n // 2 + int(2 / h)
            out.append(np.array([u[0, i, j], u[1, i, j], w[i, j]]))
        errs.append(np.abs(out[0] - out[1]).max() / np.abs(out[1]).max())
    return errs


def test_periodic_wall_monolayer_keeps_the_mean_mobility():
    """A blob pushed by a uniform force in a periodic monolayer at h = 1.5 b above a wall: the pair mobility falls as
    r^-3, so with the wall's finite mean mobility (h - b/3)/eta at q = 0 the periodic sum approaches the free-space
    one as L^-3 at a probe 9 b away (measured 48 %, 4.5 %, 0.55 % at L = 24, 48, 96 b); the zero-mean convention
    would leave the uniform -(h - b/3) F_net/(eta L^2): 140 %, 42 %, 11 % (L^-2)."""
    import particles

    wall = particles.Wall(1.0, 1 / (6 * np.pi)).monolayer(1.5)
    errs = _periodic_vs_free(wall, None, (1.0, 0.4), (24.0, 48.0))
    assert errs[1] < 0.06 and errs[0] / errs[1] > 6, errs


@pytest.mark.slow  # (moved to the slow checks to keep the default run under 15 min)
@pytest.mark.parametrize("boundary, h, L, ratio", [("wall", 1.0, (20.0, 40.0), 20), ("free_surface", 0.5, (24.0, 48.0), 6)])
def test_periodic_monolayer_slip_above_a_boundary_converges_to_free_space(boundary, h, L, ratio):
    """Mean field with 2s + 3t slip (unbounded Fourier kernels plus the image ones of particles.greens.plane_fourier on
    the theta harmonics) at height 1.5 b: far from a blob (9 b) the periodic pair velocity approaches the free-space
    one as the box grows. Measured: wall 73 % -> 1.3 % from L = 20 to 40 b (cells of b; with cells of b/2 20 %, 0.42 %,
    0.012 % at L = 24, 48, 96 b: the wall screens the slip flows, the periodic images fall faster than L^-3); free
    surface 44 %, 5.0 %, 0.61 % at L = 24, 48, 96 b (L^-3, as in unbounded fluid). A wrong image transform would
    leave the image's own size (tens of %) at every L."""
    import particles

    geom = {"wall": particles.Wall, "free_surface": particles.FreeSurface}[boundary](1.0, 1 / (6 * np.pi))
    errs = _periodic_vs_free(geom.monolayer(1.5), {"V2s": 0.8, "V3t": -0.6}, None, L, h=h)
    assert errs[1] < 0.08 and errs[0] / errs[1] > ratio, errs


def test_image_slip_harmonics_reconstruct_the_image_kernel():
    """sum_h a_h(q) phi_h(theta) of the image harmonics equals the image transform of the tensors at theta."""
    import particles

    mono = particles.Wall(1.0, 0.5).monolayer(1.3)
    slip = {"V2s": 0.7, "V3t": -0.4, "V3s": 0.3}
    q = np.array([[0.3, -0.2, 0.0], [1.1, 0.4, 0.0], [0.0, 2.0, 0.0]])
    ut, wz = ps.image_slip_harmonics_fourier(q, slip, 1.0, 3, mono.greens.image_slip_fourier_monolayer)
    for theta in (0.0, 0.7, 2.9):
        phis = [1.0] + sum(([np.cos(m * theta), np.sin(m * theta)] for m in range(1, 4)), [])
        p = np.array([[np.cos(theta), np.sin(theta), 0.0]])
        modes = SlipModes.uniaxial(p, **slip)
        ref_u, ref_w = 0.0, 0.0
        for key in slip:
            v, w = mono.greens.image_slip_fourier_monolayer(key[1:], q, modes.full(key[1:])[0], 1.0)
            ref_u, ref_w = ref_u + v, ref_w + w
        assert np.allclose(ut @ np.array(phis), ref_u, rtol=1e-12, atol=1e-15)
        assert np.allclose(wz @ np.array(phis), ref_w, rtol=1e-12, atol=1e-15)


def test_uniform_periodic_monolayer_pushed_along_a_wall_drags_a_couette_flow():
    """A uniform monolayer (density rho) at height h above a wall, every sphere pushed by F: the pair term is the
    mean mobility alone, U = rho (h - b/3) F/eta (the Couette flow f h/eta of the force density f = rho F, less the
    spheres' size); in unbounded fluid the periodic convention gives 0 (no momentum sink)."""
    import particles
    from closures.pair import MonolayerPair
    from smolu.models.abp2d import make_grid

    b, eta, h, rho = 1.0, 0.3, 1.7, 0.05
    grid = make_grid((0, 16), (0, 16), (16, 16, 4), periodic=(True, True))
    c = np.full(grid.shape, rho / (2 * np.pi))
    F = np.array([0.8, -0.3])
    force = np.broadcast_to(F[:, None, None], (2, 16, 16))
    for geom, want in ((particles.Wall(b, eta).monolayer(h), rho * (h - b / 3) / eta * F),
                       (particles.Unbounded(b, eta), np.zeros(2))):
        u, w = MonolayerPair(geom, kT=1.0, grid=grid, closure="mean_field").velocities(c, force=force)
        assert np.allclose(u, want[:, None, None], rtol=1e-12, atol=1e-14) and np.abs(w).max() < 1e-14
