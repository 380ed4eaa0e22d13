"""Brownian noise sqrt(2 kT dt) M^(1/2) xi: Cholesky covariance against 2 kT dt M within its standard
error, Lanczos against the exact square root (eigh) of RPY grand mobilities, the matrix-free Lanczos at
N = 1024, non-convergence and bad input."""

import numpy as np
import pytest

from particles import Unbounded, configurations
from particles.brownian.noise import (
    NOISE_KINDS,
    CholeskyFactor,
    cholesky_factor,
    cholesky_noise,
    lanczos_sqrt,
    make_noise,
    mobility_operator,
)

B, ETA = 1.0, 0.35
FLUID = Unbounded(radius=B, viscosity=ETA)


def random_sequential(n, phi, rng, b=B):
    return configurations.random_sequential(n, phi, radius=b, rng=rng)


def exact_sqrt(M):
    w, v = np.linalg.eigh(M)
    assert w.min() > 0
    return (v * np.sqrt(w)) @ v.T


def rel(a, b):
    return np.linalg.norm(a - b) / np.linalg.norm(b)


# --------------------------------------------------------------------------- (a) Cholesky statistics
def _covariance_z(X, C):
    """Standardised deviation of the zero-mean sample covariance X^T X / S from C (upper triangle):
    for Gaussian x, Var(x_i x_j) = C_ii C_jj + C_ij^2, so se_ij = sqrt((C_ii C_jj + C_ij^2) / S)."""
    S = X.shape[0]
    C_hat = X.T @ X / S
    d = np.diag(C)
    se = np.sqrt((np.outer(d, d) + C**2) / S)
    iu = np.triu_indices(C.shape[0])
    return ((C_hat - C) / se)[iu]


def test_cholesky_noise_covariance_is_2kTdt_M(rng):
    """<dX dX^T> = 2 kT dt M entry by entry (max |z| < 5 of 300 entries: false alarm ~1e-4), and the
    trace to its own standard error sqrt(2 tr(C^2) / S) / tr(C); a wrong factor (L^T xi, covariance
    L^T L != M) and a 2 % amplitude error are rejected by the same statistics."""
    pos = np.array([[0.0, 0.0, 0.0], [2.3, 0.0, 0.0], [1.1, 2.2, 0.3], [0.4, 1.0, 2.4]])  # close: big pair terms
    M = FLUID.mobility_matrix(pos)
    kT, dt, S = 1.7, 0.03, 40000
    C = 2 * kT * dt * M
    factor = cholesky_factor(M)
    noise = make_noise("cholesky", kT=kT, dt=dt, rng=rng)
    X = np.stack([noise(factor) for _ in range(S)])
    assert X.shape == (S, 24)

    z = _covariance_z(X, C)
    assert np.max(np.abs(z)) < 5.0
    assert 0.5 < np.mean(z**2) < 2.0  # E z^2 = 1; entries are correlated, so loose

    tr_hat = np.mean(np.sum(X**2, axis=1))
    se_tr = np.sqrt(2 * np.trace(C @ C) / S)
    assert abs(tr_hat - np.trace(C)) < 5 * se_tr
    assert 1.02 * np.trace(C) - np.trace(C) > 10 * se_tr  # the trace test resolves a 2 % amplitude error

    # power of the entrywise test: L^T xi has covariance 2 kT dt L^T L
    xi = rng.standard_normal((24, S))
    wrong = noise.amplitude * (factor.lower.T @ xi).T
    assert np.max(np.abs(_covariance_z(wrong, C))) > 20.0


def test_cholesky_factor_and_shapes(rng):
    pos = random_sequential(10, 0.2, rng)
    M = FLUID.mobility_matrix(pos)
    f = cholesky_factor(M)
    assert isinstance(f, CholeskyFactor) and f.n == 60
    np.testing.assert_array_equal(np.triu(f.lower, 1), 0.0)
    np.testing.assert_allclose(f.lower @ f.lower.T, M, atol=1e-14 * np.abs(M).max())
    xi = rng.standard_normal(60)
    np.testing.assert_array_equal(cholesky_noise(M, xi), cholesky_noise(f, xi))
    np.testing.assert_allclose(cholesky_noise(f, xi), f.lower @ xi, rtol=1e-14)
    xis = rng.standard_normal((60, 7))
    out = cholesky_noise(f, xis)
    assert out.shape == (60, 7)
    np.testing.assert_allclose(out[:, 3], cholesky_noise(f, xis[:, 3]), rtol=1e-13)
    noise = make_noise("cholesky", kT=2.0, dt=0.5)
    np.testing.assert_allclose(noise(M, xi), np.sqrt(2 * 2.0 * 0.5) * f.lower @ xi, rtol=1e-13)


# --------------------------------------------------------------------------- (b) Lanczos against eigh
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_lanczos_equals_exact_sqrt_rpy_n50(seed, record_property):
    """6N = 300 RPY grand mobility at phi = 0.1 (condition number ~30): the Krylov iterate is within
    tol of eigh's M^(1/2) xi for tol 1e-2 ... 1e-8, and more iterations buy more digits."""
    rng = np.random.default_rng(seed)
    M = FLUID.mobility_matrix(random_sequential(50, 0.1, rng))
    S = exact_sqrt(M)
    counts = {}
    for _ in range(3):
        xi = rng.standard_normal(300)
        exact = S @ xi
        prev = 0
        for tol in (1e-2, 1e-3, 1e-4, 1e-6, 1e-8):
            y, info = lanczos_sqrt(M, xi, tol=tol)
            assert info.converged and info.error < tol and not info.breakdown
            assert rel(y, exact) < tol
            assert info.iterations >= prev and info.iterations == info.matvecs
            prev = info.iterations
            counts.setdefault(tol, []).append(info.iterations)
    record_property("lanczos_iterations", counts)
    print(f"\nN=50 phi=0.1 seed={seed} Lanczos iterations per tol: {counts}")
    assert max(counts[1e-3]) <= 15


def test_lanczos_dense_rpy_phi03_and_stopping_rule(record_property):
    """Denser phi = 0.3 (condition number ~60, slower convergence): the default rule (three successive
    estimates eps_k = |y_k - y_(k-1)|/|y_k| below tol) stays within tol. With consecutive=1 the returned
    k is the first k >= 2 with eps_k < tol (max_iter = k - 1 fails); that plain rule is reported, not
    asserted, since it overshoots tol (see lanczos_sqrt's docstring)."""
    rng = np.random.default_rng(7)
    M = FLUID.mobility_matrix(random_sequential(50, 0.3, rng))
    S = exact_sqrt(M)
    worst = {1: 0.0, 2: 0.0, 3: 0.0}
    for _ in range(5):
        xi = rng.standard_normal(300)
        exact = S @ xi
        for tol in (1e-2, 1e-3, 1e-5):
            y, info = lanczos_sqrt(M, xi, tol=tol)
            assert rel(y, exact) < tol
            for c in (1, 2, 3):
                yc, infoc = lanczos_sqrt(M, xi, tol=tol, consecutive=c)
                worst[c] = max(worst[c], rel(yc, exact) / tol)
                if c == 1:
                    assert infoc.error < tol and infoc.iterations >= 2
                    assert info.iterations >= infoc.iterations + 2  # three-in-a-row starts at or after k
                    with pytest.raises(RuntimeError):
                        lanczos_sqrt(M, xi, tol=tol, max_iter=infoc.iterations - 1, consecutive=1)
    record_property("worst_error_over_tol", worst)
    print("\nN=50 phi=0.3 worst true error / tol by consecutive: " + ", ".join(f"{c}: {w:.2f}" for c, w in worst.items()))


def test_lanczos_exact_on_invariant_subspace_and_zero():
    M = np.diag([1.0, 4.0, 9.0, 16.0])
    xi = np.array([1.0, 1.0, 1.0, 0.0])  # lies in a 3-dimensional invariant subspace
    y, info = lanczos_sqrt(M, xi, tol=1e-14)
    assert info.breakdown and info.iterations == 3 and info.error == 0.0
    np.testing.assert_allclose(y, [1.0, 2.0, 3.0, 0.0], atol=1e-14)
    y, info = lanczos_sqrt(M, np.zeros(4))
    assert info.iterations == 0 and np.all(y == 0.0)


# --------------------------------------------------------------------------- (c) matrix free
def test_matrix_free_operator_matches_dense_and_sqrt_n256(rng):
    pos = random_sequential(256, 0.1, rng)
    M = FLUID.mobility_matrix(pos)
    op = mobility_operator(FLUID, pos)
    assert op.n == 1536
    v = rng.standard_normal(1536)
    np.testing.assert_allclose(op(v), M @ v, atol=1e-12 * np.abs(M @ v).max())
    xi = rng.standard_normal(1536)
    y, info = lanczos_sqrt(op, xi, tol=1e-3)
    assert rel(y, exact_sqrt(M) @ xi) < 1e-3
    assert info.iterations <= 30


def test_matrix_free_lanczos_n1024_phi01(rng, record_property):
    """6N = 6144 through apply_mobility only: tol 1e-3 in <= 30 products; checked against a tight
    (tol 1e-10) Krylov solution of the same xi, itself validated against eigh at N = 50, 256."""
    pos = random_sequential(1024, 0.1, rng)
    op = mobility_operator(FLUID, pos)
    xi = rng.standard_normal(6144)
    y, info = lanczos_sqrt(op, xi, tol=1e-3)
    ref, ref_info = lanczos_sqrt(op, xi, tol=1e-10, max_iter=100)
    record_property("lanczos_iterations", info.iterations)
    print(f"\nN=1024 phi=0.1: {info.iterations} iterations to tol 1e-3 (estimate {info.error:.2e}, "
          f"true {rel(y, ref):.2e}); {ref_info.iterations} to 1e-10")
    assert info.iterations <= 30
    assert rel(y, ref) < 1e-3
    noise = make_noise("lanczos", kT=0.8, dt=1e-2, rng=3)
    dX = noise(op, xi)
    np.testing.assert_allclose(dX, np.sqrt(2 * 0.8 * 1e-2) * y, rtol=1e-12)
    assert noise.last_info == info
    assert noise(op).shape == (6144,)  # xi drawn from the generator's rng


# --------------------------------------------------------------------------- (d) failure and bad input
def test_not_converging_raises_runtime_error(rng):
    M = FLUID.mobility_matrix(random_sequential(50, 0.1, rng))
    with pytest.raises(RuntimeError, match=r"(?=.*tol = 1e-12)(?=.*max_iter = 4)(?=.*error estimate)"):
        lanczos_sqrt(M, rng.standard_normal(300), tol=1e-12, max_iter=4)
    noise = make_noise("lanczos", kT=1.0, dt=1.0, tol=1e-12, max_iter=4)
    with pytest.raises(RuntimeError, match="did not converge"):
        noise(M, rng.standard_normal(300))


def test_bad_input_raises_value_error_naming_argument(rng):
    M = FLUID.mobility_matrix(random_sequential(4, 0.1, rng))
    xi = rng.standard_normal(24)
    with pytest.raises(ValueError, match="M must be a non-empty square"):
        cholesky_noise(np.ones((3, 4)), np.ones(3))
    with pytest.raises(ValueError, match="matvec must be a non-empty square"):
        lanczos_sqrt(np.ones((3, 4)), np.ones(3))
    with pytest.raises(ValueError, match="xi must have length n = 24"):
        cholesky_noise(M, np.ones(23))
    with pytest.raises(ValueError, match="xi must have length n = 24"):
        lanczos_sqrt(M, np.ones(25))
    with pytest.raises(ValueError, match=r"xi must have shape \(n,\)"):
        lanczos_sqrt(M, np.ones((24, 2)))
    with pytest.raises(ValueError, match="xi must be finite"):
        lanczos_sqrt(M, np.full(24, np.nan))
    for bad in (0.0, -1e-3, np.nan, "x"):
        with pytest.raises(ValueError, match="tol must be a positive"):
            lanczos_sqrt(M, xi, tol=bad)
    with pytest.raises(ValueError, match="max_iter must be a positive integer"):
        lanczos_sqrt(M, xi, max_iter=0)
    with pytest.raises(ValueError, match="consecutive must be a positive integer"):
        lanczos_sqrt(M, xi, consecutive=0)
    with pytest.raises(ValueError, match="matvec must return a vector of shape"):
        lanczos_sqrt(lambda v: v[:-1], xi)
    with pytest.raises(ValueError, match="v must have shape"):
        mobility_operator(FLUID, random_sequential(4, 0.1, rng))(np.ones(23))
    asym = M.copy()
    asym[0, 1] += 1e-3
    with pytest.raises(ValueError, match="M must be symmetric"):
        cholesky_factor(asym)
    indefinite = np.diag([1.0, -1.0, 2.0])
    with pytest.raises(ValueError, match="M must be positive definite"):
        cholesky_factor(indefinite)
    with pytest.raises(ValueError, match="positive definite"):
        lanczos_sqrt(indefinite, np.ones(3), tol=1e-12)


def test_make_noise_kinds_and_parameters():
    assert NOISE_KINDS == ("cholesky", "lanczos")
    with pytest.raises(ValueError, match=r"kind must be one of \['cholesky', 'lanczos'\], got 'svd'"):
        make_noise("svd", kT=1.0, dt=1.0)
    with pytest.raises(ValueError, match="kT must be a positive"):
        make_noise("cholesky", kT=0.0, dt=1.0)
    with pytest.raises(ValueError, match="dt must be a positive"):
        make_noise("lanczos", kT=1.0, dt=-1.0)
    with pytest.raises(ValueError, match="tol must be a positive"):
        make_noise("lanczos", kT=1.0, dt=1.0, tol=0.0)
    noise = make_noise("cholesky", kT=1.0, dt=1.0)
    with pytest.raises(ValueError, match="kind='lanczos'"):
        noise(lambda v: v)
    with pytest.raises(ValueError, match="xi is required"):
        make_noise("lanczos", kT=1.0, dt=1.0)(lambda v: v)
    # seeded generators reproduce
    M = np.diag([1.0, 2.0, 3.0])
    a = make_noise("cholesky", kT=1.0, dt=1.0, rng=5)(M)
    b = make_noise("cholesky", kT=1.0, dt=1.0, rng=5)(M)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(a, np.sqrt(2.0) * np.sqrt([1.0, 2.0, 3.0]) * np.random.default_rng(5).standard_normal(3))


# --------------------------------------------------------------------------- the factorisation and its checks
@pytest.mark.parametrize("order", ["C", "F"])
def test_cholesky_factor_equals_scipy_and_leaves_M_untouched(order, rng):
    import scipy.linalg

    M = np.asarray(FLUID.mobility_matrix(random_sequential(60, 0.1, rng)), order=order)
    keep = M.copy()
    f = cholesky_factor(M)
    ref = scipy.linalg.cholesky(np.ascontiguousarray(M), lower=True)
    np.testing.assert_allclose(f.lower, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    np.testing.assert_array_equal(np.triu(f.lower, 1), 0.0)
    np.testing.assert_allclose(f.lower @ f.lower.T, M, rtol=0, atol=1e-13 * np.abs(M).max())
    np.testing.assert_array_equal(M, keep)  # the input is copied, not factored in place
    xi = rng.standard_normal((M.shape[0], 3))
    np.testing.assert_allclose(cholesky_noise(M, xi), ref @ xi, rtol=0, atol=1e-12)


def test_cholesky_factor_rejects_bad_matrices_anywhere(rng):
    """The checks are two matrix-vector products: an asymmetry, a NaN or an inf in either triangle (the upper
    one is not read by the factorisation) is still caught, with the message naming the problem."""
    M = FLUID.mobility_matrix(random_sequential(40, 0.1, rng))
    n = M.shape[0]
    for i, j in ((0, n - 1), (n - 1, 0), (n // 2, n // 3), (n // 3, n // 2)):
        for delta in (1e-3, 1e-7 * np.abs(M).max()):
            bad = M.copy()
            bad[i, j] += delta
            with pytest.raises(ValueError, match="M must be symmetric"):
                cholesky_factor(bad)
        for value in (np.nan, np.inf, -np.inf):
            bad = M.copy()
            bad[i, j] = value
            with pytest.raises(ValueError, match="M must be finite"):
                cholesky_factor(bad)
    bad = M.copy()
    bad[3, 3] = -1.0  # symmetric, not positive definite
    with pytest.raises(ValueError, match="M must be positive definite"):
        cholesky_factor(bad)
    rounding = M.copy()
    rounding[0, 1] *= 1 + 4e-16  # asymmetric in the last bit: a mobility assembled in floating point
    cholesky_factor(rounding)
