"""Solvers every continuum model shares, each written once; the models supply operators and rates only.

* :func:`step_count`, :func:`step_to`: stepping to an exact end time, ``n = ceil(t_range/dt - 1e-9)`` steps of
  ``t_range/n`` (so chained calls compose), the time of each step passed to the step;
* :func:`euler`: explicit Euler ``c <- c + h rate(c, t)`` with periodic re-checks of a stability bound;
* :func:`imex_euler`: ``c <- S_h(c + h A(c, t))`` (``S_h`` the implicit solve of the stiff part);
* :func:`fixed_point`: Picard or Anderson-accelerated fixed-point iteration ``c <- c + f(c)``
  (:class:`AndersonMixer`), the closure steady states;
* :func:`pinned_null_vector`, :func:`direct_steady_state`: the null vector of a conservative sparse operator
  (sparse LU with one value pinned);
* :func:`gmres`: GMRES on a (preconditioned) linear operator, counting iterations;
* :func:`csr_matvec`: the compiled sparse product, the numba right-hand side of the sparse-matrix models.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from particles._jit import jit

__all__ = ["AndersonMixer", "csr_matvec", "csr_rate", "direct_steady_state", "euler", "fixed_point", "gmres", "imex_euler",
           "pinned_null_vector", "step_count", "step_to"]


# ---------------------------------------------------------------------------------------------- stepping
def step_count(t_range: float, dt: float) -> tuple[int, float]:
    """``(n, h)``: ``n = max(1, ceil(t_range/dt - 1e-9))`` steps of ``h = t_range/n <= dt`` reach ``t_range``
    exactly. ValueError unless both are positive finite times."""
    if not (np.isfinite(t_range) and t_range > 0):
        raise ValueError(f"t_range must be a positive finite time, got {t_range!r}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be a positive finite time, got {dt!r}")
    n = max(1, int(math.ceil(t_range / dt - 1e-9)))
    return n, t_range / n


def step_to(step, data, t_start: float, t_range: float, dt: float, *, check=None, check_every: int = 50):
    """Apply ``data = step(data, t, h)`` for ``n`` steps (:func:`step_count`) at ``t = t_start + i h``.

    ``check(data, t, h)`` (optional) is called before the step every ``check_every`` steps from the second
    chunk on (it raises to stop, e.g. when a nonlinear velocity grew past an explicit bound)."""
    n, h = step_count(t_range, dt)
    for i in range(n):
        t = t_start + i * h
        if check is not None and i and i % check_every == 0:
            check(data, t, h)
        data = step(data, t, h)
    return data


def euler(rate, data: np.ndarray, t_start: float, t_range: float, dt: float, *, bound=None,
          check_every: int = 50) -> np.ndarray:
    """Explicit Euler ``c <- c + h rate(c, t)`` to exactly ``t_start + t_range`` (in place on a copy).

    Args:
        rate: ``rate(c, t) -> dc/dt`` of the shape of ``data``.
        data: initial values (copied).
        bound: optional ``bound(c, t) -> dt_max``: re-checked every ``check_every`` steps (ValueError when ``h``
            exceeds it: the velocities of a nonlinear or time-dependent equation grew).
    """
    c = np.array(data, float, copy=True)

    def step(c, t, h):
        c += h * rate(c, t)
        return c

    def check(c, t, h):
        b = bound(c, t)
        if h > b:
            raise ValueError(f"the velocities grew past the explicit bound at t = {t:g}: dt = {h:g} > {b:.4g}")

    return step_to(step, c, t_start, t_range, dt, check=None if bound is None else check, check_every=check_every)


def imex_euler(explicit, make_solve, data: np.ndarray, t_start: float, t_range: float, dt: float, *,
               check=None) -> np.ndarray:
    """IMEX Euler ``c <- S_h(c + h A(c, t))`` to exactly ``t_start + t_range``.

    Args:
        explicit: ``A(c, t)``, the explicit (advective) rate.
        make_solve: ``make_solve(h) -> S_h``, the solver of ``(I - h L_implicit) x = y`` (built once).
        check: optional ``check(c, t, h)`` before every step (raises to stop).
    """
    n, h = step_count(t_range, dt)
    solve = make_solve(h)

    def step(c, t, h):
        if check is not None:
            check(c, t, h)
        return solve(c + h * explicit(c, t))

    return step_to(step, np.array(data, float, copy=True), t_start, t_range, dt)


# ---------------------------------------------------------------------------------------------- fixed points
class AndersonMixer:
    """Anderson mixing for a fixed-point iteration ``c <- c + f(c)`` (``f`` a preconditioned residual):
    ``update(c, f)`` returns ``c + mixing f`` corrected by the least-squares combination of the last ``history``
    differences of iterates and residuals (``history = 0``: plain damped iteration)."""

    def __init__(self, history: int = 6, mixing: float = 1.0):
        if int(history) < 0:
            raise ValueError(f"history must be >= 0, got {history!r}")
        if not 0 < mixing <= 1:
            raise ValueError(f"mixing must be in (0, 1], got {mixing!r}")
        self.history, self.mixing = int(history), float(mixing)
        self._dc, self._df, self._c, self._f = [], [], None, None

    def update(self, c: np.ndarray, f: np.ndarray) -> np.ndarray:
        if self._c is not None and self.history:
            self._dc = (self._dc + [c - self._c])[-self.history:]
            self._df = (self._df + [f - self._f])[-self.history:]
        self._c, self._f = c.copy(), f.copy()
        step = self.mixing * f
        if self._df:
            d_f = np.stack(self._df, axis=1)
            gamma = np.linalg.lstsq(d_f, f, rcond=None)[0]
            step -= (np.stack(self._dc, axis=1) + self.mixing * d_f) @ gamma
        return c + step


def fixed_point(direction, c0: np.ndarray, *, method: str = "anderson", mixing: float | None = None,
                history: int = 6, tol: float = 1e-10, max_iter: int = 200):
    """Fixed point of ``c = c + f(c)`` from ``c0``.

    ``method="anderson"``: ``c <- Anderson(c, f(c))`` (:class:`AndersonMixer`, step ``mixing``, default 1), with
    ``f`` a preconditioned residual (e.g. ``-L0^+ L(c) c``); ``method="picard"``: ``c <- c + f(c)``, where ``f``
    already carries the damping (e.g. ``mixing (S[L(c)] - c)``; default ``mixing`` 0.5 is returned for the caller).
    Stops when the relative max-norm update ``|f|/|c|`` falls below ``tol``.

    Args:
        direction: ``f(c)`` (flat arrays).
    Returns:
        ``(c, iterations, change)``. RuntimeError on divergence or after ``max_iter`` iterations.
    """
    if method not in ("anderson", "picard"):
        raise ValueError(f"method must be 'anderson' or 'picard', got {method!r}")
    mixing = fixed_point_mixing(method, mixing)
    if int(history) < 0:
        raise ValueError(f"history must be >= 0, got {history!r}")
    mixer = AndersonMixer(history, mixing) if method == "anderson" else None
    c = np.array(c0, float, copy=True)
    change = np.inf
    for it in range(1, int(max_iter) + 1):
        f = direction(c)
        c = mixer.update(c, f) if mixer is not None else c + f
        change = np.abs(f).max() / np.abs(c).max()
        if not np.isfinite(change):
            raise RuntimeError(f"the steady-state iteration diverged at iteration {it}")
        if change < tol:
            return c, it, float(change)
    raise RuntimeError(f"steady state ({method}) did not converge: relative change {change:.3g} after {max_iter} "
                       f"iterations (tol = {tol:g}); try method='picard' with a smaller mixing")


def fixed_point_mixing(method: str, mixing: float | None) -> float:
    """The step of :func:`fixed_point`: ``mixing`` in (0, 1], default 1 (Anderson) or 0.5 (Picard)."""
    mixing = (1.0 if method == "anderson" else 0.5) if mixing is None else float(mixing)
    if not 0 < mixing <= 1:
        raise ValueError(f"mixing must be in (0, 1], got {mixing!r}")
    return mixing


# ---------------------------------------------------------------------------------------------- linear solves
def pinned_null_vector(matrix: sp.spmatrix, shape, cells: int | None = None) -> np.ndarray:
    """Unnormalised null vector of a conservative operator: sparse LU (SuperLU, ``MMD_AT_PLUS_A``) with one value
    pinned (its row replaced by the identity, which keeps the matrix sparse): the centre cell of ``shape`` first,
    re-pinned at the largest of the first ``cells`` entries (default all) if it was nearly empty."""
    a0 = matrix.tolil()
    j = int(np.ravel_multi_index(tuple(n // 2 for n in shape), shape))
    scope = slice(None) if cells is None else slice(0, int(cells))
    for _ in range(2):
        a = a0.copy()
        a[j, :] = 0.0
        a[j, j] = 1.0
        b = np.zeros(a.shape[0])
        b[j] = 1.0
        c = spla.spsolve(a.tocsc(), b, permc_spec="MMD_AT_PLUS_A")
        if abs(c[j]) >= 1e-3 * np.abs(c[scope]).max():
            break
        j = int(np.argmax(np.abs(c[scope])))
    return c


def direct_steady_state(matrix: sp.spmatrix, shape, cell_volume: float, mass: float = 1.0) -> np.ndarray:
    """Null vector of a conservative operator (:func:`pinned_null_vector`), normalised to ``mass``."""
    c = pinned_null_vector(matrix, shape)
    return (c * mass / (c.sum() * cell_volume)).reshape(shape)


def pinned_lu(matrix: sp.spmatrix, j: int, closed=None):
    """SuperLU of ``matrix`` with row ``j`` replaced by the identity (and the rows of the ``closed`` cells,
    a boolean mask, pinned to zero)."""
    if closed is None:
        a = matrix.tolil()
        a[j, :] = 0.0
        a[j, j] = 1.0
        return spla.splu(a.tocsc(), permc_spec="MMD_AT_PLUS_A")
    keep = (~closed).astype(float)
    keep[j] = 0.0
    pin = closed.astype(float)
    pin[j] = 1.0
    return spla.splu((sp.diags(keep) @ matrix + sp.diags(pin)).tocsc(), permc_spec="MMD_AT_PLUS_A")


def gmres(apply, b: np.ndarray, x0: np.ndarray, *, tol: float, maxiter: int, restart: int):
    """GMRES on the linear operator ``apply`` (a preconditioned system), relative residual ``tol``.

    Returns ``(x, iterations)``; RuntimeError if not converged."""
    size = b.size
    op = spla.LinearOperator((size, size), matvec=apply, dtype=float)
    count = [0]

    def cb(_):
        count[0] += 1

    x, info = spla.gmres(op, b, x0=x0, rtol=tol, atol=0.0, restart=restart, maxiter=maxiter, callback=cb,
                         callback_type="pr_norm")
    if info != 0:
        raise RuntimeError(f"GMRES did not reach the relative residual {tol:g} in {count[0]} iterations")
    return x, count[0]


def relative_residual(matrix: sp.spmatrix, c: np.ndarray) -> float:
    """``max|M c| / (max|M| max|c|)``: the residual of a stationary state relative to the operator's scale."""
    scale = abs(matrix).max() * np.abs(c).max()
    return float(np.abs(matrix @ np.ravel(c)).max() / scale) if scale > 0 else 0.0


def csr_rate(matrix):
    """``rate(data, t=0.0) -> M data`` (shape of data) with the compiled :func:`csr_matvec`: the numba-compilable
    right-hand side of the models whose operator is a fixed sparse matrix (py-pde's numba backend)."""
    m = matrix.tocsr()
    m.sort_indices()
    indptr, indices, values = m.indptr.astype(np.int64), m.indices.astype(np.int64), m.data.copy()
    matvec = csr_matvec

    def rate(data, t=0.0):
        out = np.empty_like(data)
        matvec(indptr, indices, values, data.ravel(), out.ravel())
        return out

    return rate


@jit
def csr_matvec(indptr, indices, values, x, out):
    """``out = M x`` for a CSR matrix ``(indptr, indices, values)`` (row sums in stored order, as scipy)."""
    for r in range(indptr.shape[0] - 1):
        acc = 0.0
        for q in range(indptr[r], indptr[r + 1]):
            acc += values[q] * x[indices[q]]
        out[r] = acc
