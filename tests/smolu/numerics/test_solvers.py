"""smolu.numerics.solvers: exact end times, fixed points, the compiled sparse product, pinned null vectors."""

import numpy as np
import pytest
import scipy.sparse as sp

from smolu.numerics import solvers
from smolu.numerics.fv import flux_matrix


def test_step_count_reaches_the_end_time_exactly():
    for t_range, dt in ((1.0, 0.3), (1.0, 0.25), (2.5e-3, 1e-3), (0.7, 5.0)):
        n, h = solvers.step_count(t_range, dt)
        assert n == max(1, int(np.ceil(t_range / dt - 1e-9))) and h <= dt
        assert n * h == pytest.approx(t_range, rel=1e-15)
    assert solvers.step_count(1.0, 0.1)[0] == 10  # no extra step from round-off in 1.0/0.1
    for bad in ((0.0, 0.1), (1.0, -0.1), (np.inf, 0.1), (1.0, np.nan)):
        with pytest.raises(ValueError, match="must be a positive finite time"):
            solvers.step_count(*bad)


def test_step_to_passes_the_time_of_each_step_and_checks():
    seen, checked = [], []
    out = solvers.step_to(lambda d, t, h: (seen.append((t, h)), d + h)[1], 0.0, 2.0, 1.0, 0.3,
                          check=lambda d, t, h: checked.append(t), check_every=2)
    n, h = solvers.step_count(1.0, 0.3)
    assert [t for t, _ in seen] == [2.0 + i * h for i in range(n)]
    assert out == pytest.approx(1.0, rel=1e-15)
    assert checked == [2.0 + 2 * h]


def test_euler_decay_and_bound_recheck():
    rate = lambda c, t: -c  # noqa: E731
    c = solvers.euler(rate, np.ones(3), 0.0, 1.0, 0.01)
    np.testing.assert_allclose(c, (1 - 0.01) ** 100, rtol=1e-13)
    with pytest.raises(ValueError, match="grew past the explicit bound"):
        solvers.euler(lambda c, t: 50 * c, np.ones(2), 0.0, 1.0, 0.01, bound=lambda c, t: 1.0 / c.max(), check_every=10)


def test_imex_euler_is_backward_euler_for_a_zero_explicit_part():
    c = solvers.imex_euler(lambda c, t: 0 * c, lambda h: (lambda y: y / (1 + h)), np.ones(2), 0.0, 1.0, 0.1)
    np.testing.assert_allclose(c, (1 / 1.1) ** 10, rtol=1e-13)


@pytest.mark.parametrize("method", ["anderson", "picard"])
def test_fixed_point_of_a_linear_contraction(method, rng):
    a = 0.5 * rng.random((6, 6)) / 6
    b = rng.random(6)
    want = np.linalg.solve(np.eye(6) - a, b)
    c, it, change = solvers.fixed_point(lambda c: (a @ c + b - c) * (0.5 if method == "picard" else 1.0),
                                        np.zeros(6), method=method, tol=1e-12, max_iter=500)
    np.testing.assert_allclose(c, want, rtol=1e-10)
    assert it >= 1 and change < 1e-12
    with pytest.raises(RuntimeError, match="did not converge"):
        solvers.fixed_point(lambda c: 2 * c + 1, np.ones(2), method="picard", max_iter=3)
    with pytest.raises(ValueError, match="method must be"):
        solvers.fixed_point(lambda c: c, np.ones(2), method="newton")
    with pytest.raises(ValueError, match="mixing must be in"):
        solvers.fixed_point(lambda c: c, np.ones(2), mixing=1.5)


def test_csr_matvec_equals_scipy_and_null_vector_is_stationary(rng):
    m = flux_matrix((5, 4), (0.3, 0.5), (False, True), (rng.normal(size=(6, 4)), rng.normal(size=(5, 5))),
                    (1.0, 0.7), "upwind").tocsr()
    m.sort_indices()
    x = rng.random(20)
    out = np.empty(20)
    solvers.csr_matvec(m.indptr.astype(np.int64), m.indices.astype(np.int64), m.data, x, out)
    np.testing.assert_allclose(out, m @ x, rtol=0, atol=1e-14 * np.abs(m @ x).max())
    c = solvers.direct_steady_state(m, (5, 4), 0.15, mass=2.0)
    assert c.sum() * 0.15 == pytest.approx(2.0, rel=1e-13)
    assert solvers.relative_residual(m, c) < 1e-13
    assert c.min() > 0  # upwind: an M-matrix, positive null vector


def test_gmres_counts_iterations():
    a = sp.diags([4.0] * 10) + sp.diags([1.0] * 9, 1)
    b = np.ones(10)
    x, its = solvers.gmres(lambda v: a @ v, b, np.zeros(10), tol=1e-12, maxiter=50, restart=10)
    np.testing.assert_allclose(a @ x, b, atol=1e-10)
    assert its >= 1
