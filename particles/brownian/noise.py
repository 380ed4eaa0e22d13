"""Brownian displacements for the Ermak-McCammon scheme.

Over one step ``dt`` the fluctuation-dissipation theorem fixes the Brownian displacement (and
rotation) of the spheres as a Gaussian vector of zero mean and covariance ``2 kT dt M``,

    dX = sqrt(2 kT dt) M^(1/2) xi,        <xi xi^T> = I,        <dX dX^T> = 2 kT dt M,

with ``M`` the (6N, 6N) symmetric positive definite grand mobility ``[[mu^TT, mu^TR], [mu^RT, mu^RR]]``
of :meth:`particles.Unbounded.mobility_matrix` (rows ``3 i + alpha``, then ``3 N + 3 i + alpha``).
Any ``S`` with ``S S^T = M`` gives the right statistics; two are provided:

* :func:`cholesky_noise`: ``S = L`` the lower Cholesky factor of the dense ``M`` (``O(n^3)`` to factor,
  ``O(n^2)`` per sample; exact);
* :func:`lanczos_sqrt`: ``S = M^(1/2)`` applied by a Krylov method that only needs products
  ``v -> M v`` (the matrix-free ``O(N^2)`` :meth:`particles.Unbounded.apply_mobility`), stopped when
  successive iterates agree to ``tol`` (Chow & Saad, SIAM J. Sci. Comput. 36, A1 (2014); Ando, Chow,
  Saad & Skolnick, J. Chem. Phys. 137, 064106 (2012)).

:func:`make_noise` bundles either with ``kT`` and ``dt`` into the callable that an integrator calls once
per step. Units: ``M`` in [time/mass] (translation: length/(force time)), ``kT`` [energy], ``dt``
[time]; the translational part of ``dX`` is in [length], the rotational part in [radian].
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np
import scipy.linalg

from .._validate import positive_scalar as _positive

__all__ = [
    "CholeskyFactor",
    "LanczosInfo",
    "BrownianNoise",
    "NOISE_KINDS",
    "cholesky_factor",
    "cholesky_noise",
    "lanczos_sqrt",
    "mobility_operator",
    "make_noise",
]

#: valid ``kind`` arguments of :func:`make_noise`
NOISE_KINDS = ("cholesky", "lanczos")

Matvec = Callable[[np.ndarray], np.ndarray]

# relative asymmetry accepted in a dense mobility (RPY matrices are symmetric to rounding)
_SYMMETRY_RTOL = 1e-10


# --------------------------------------------------------------------------- validation helpers
def _positive_int(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise ValueError(f"{name} must be a positive integer, got {value!r}")
    return int(value)


def _square_matrix_shape(M, name: str = "M") -> np.ndarray:
    try:
        a = np.asarray(M, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric square matrix (n, n)") from None
    if a.ndim != 2 or a.shape[0] != a.shape[1] or a.shape[0] == 0:
        raise ValueError(f"{name} must be a non-empty square matrix (n, n), got shape {a.shape}")
    return a


def _square_matrix(M, name: str = "M") -> np.ndarray:
    a = _square_matrix_shape(M, name)
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def _symmetric_matrix(M, name: str = "M") -> np.ndarray:
    a = _square_matrix(M, name)
    scale = np.abs(a).max()
    asym = np.abs(a - a.T).max()
    if asym > _SYMMETRY_RTOL * scale:
        raise ValueError(f"{name} must be symmetric; max |{name} - {name}^T| = {asym:.3g} (max |{name}| = {scale:.3g})")
    return a


def _checked_spd_candidate(M, name: str = "M") -> np.ndarray:
    """``M`` as a float64 square matrix, checked finite and symmetric in two matrix-vector products.

    The full checks of :func:`_symmetric_matrix` (``isfinite`` and ``|M - M^T|`` over every entry, with
    temporaries and a transposed pass) cost about half a factorisation of a large mobility (measured 1.6x
    ``scipy.linalg.cholesky``). Here ``M v`` and ``M^T v`` for one random ``v`` (two passes over ``M``,
    no temporary) decide both: every entry of ``M`` enters both products, so a NaN or inf anywhere makes them
    non-finite (then the exact ``isfinite`` check names it), and ``|(M - M^T) v|`` is zero to rounding only
    for a symmetric ``M`` (a random ``v`` is almost surely in no null space of ``M - M^T``). Accepted:
    ``max |(M - M^T) v| <= _SYMMETRY_RTOL sqrt(n) max|diag M| max|v|`` (rounding of the two products is
    ``~eps sqrt(n)`` of that); the Cholesky factorisation itself then rejects what is not positive definite.
    """
    a = _square_matrix_shape(M, name)
    n = a.shape[0]
    v = np.random.default_rng(0x5EED).standard_normal(n)
    mv = a @ v
    mtv = v @ a
    if not (np.all(np.isfinite(mv)) and np.all(np.isfinite(mtv))):
        if not np.all(np.isfinite(a)):
            raise ValueError(f"{name} must be finite")
    scale = max(float(np.abs(np.diagonal(a)).max()), float(np.abs(a[0]).max()))
    asym = float(np.abs(mv - mtv).max())
    limit = _SYMMETRY_RTOL * np.sqrt(n) * scale * float(np.abs(v).max())
    if not asym <= limit:
        raise ValueError(f"{name} must be symmetric; max |({name} - {name}^T) v| = {asym:.3g} for a random "
                         f"standard normal v, above {limit:.3g} (max |diag {name}| = {scale:.3g})")
    return a


def _noise_vector(xi, n: int | None, name: str = "xi", allow_2d: bool = False) -> np.ndarray:
    try:
        a = np.asarray(xi, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric vector") from None
    ok_ndim = a.ndim == 1 or (allow_2d and a.ndim == 2)
    if not ok_ndim:
        want = "(n,) or (n, m)" if allow_2d else "(n,)"
        raise ValueError(f"{name} must have shape {want}, got {a.shape}")
    if n is not None and a.shape[0] != n:
        raise ValueError(f"{name} must have length n = {n} (the size of the mobility), got shape {a.shape}")
    if a.shape[0] == 0:
        raise ValueError(f"{name} must not be empty")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


# --------------------------------------------------------------------------- Cholesky
@dataclass(frozen=True)
class CholeskyFactor:
    """Lower Cholesky factor ``L`` of an SPD mobility, ``M = L L^T``.

    Attributes:
        lower ((n, n) ndarray): lower-triangular ``L`` [sqrt(time/mass)], positive diagonal.
    """

    lower: np.ndarray

    @property
    def n(self) -> int:
        """Size n of the factored matrix."""
        return self.lower.shape[0]


def cholesky_factor(M) -> CholeskyFactor:
    """Factor a dense SPD mobility, ``M = L L^T`` (LAPACK ``potrf``, ``O(n^3)``).

    Args:
        M ((n, n) array_like): symmetric positive definite mobility [time/mass].

    Returns:
        CholeskyFactor: holds the lower-triangular ``L`` (n, n).

    Raises:
        ValueError: ``M`` not square, not finite, not symmetric (checked through ``M v = M^T v`` for a random
            ``v``, :func:`_checked_spd_candidate`), or not positive definite.
    """
    a = _checked_spd_candidate(M, "M")
    # M is symmetric: its C-ordered memory is the Fortran-ordered M^T = M, so LAPACK gets it without the
    # transposing copy that a C-ordered array costs (one plain copy; M itself is not overwritten), and the
    # upper factor U of that Fortran array, M = U^T U, read back C-ordered is the lower L = U^T
    src = a.T if a.flags.c_contiguous else a
    try:
        up = scipy.linalg.cholesky(src, lower=False, check_finite=False, overwrite_a=False)
    except np.linalg.LinAlgError as exc:
        raise ValueError(f"M must be positive definite; Cholesky factorisation failed ({exc})") from None
    low = up.T if a.flags.c_contiguous else up.T.copy()
    return CholeskyFactor(lower=low)


def cholesky_noise(M, xi) -> np.ndarray:
    """Correlated Gaussian vector ``L xi`` with ``M = L L^T``: covariance ``M`` for standard normal ``xi``.

    ``<(L xi)(L xi)^T> = L <xi xi^T> L^T = M``. Multiply by ``sqrt(2 kT dt)`` for the Ermak-McCammon
    displacement (or use :func:`make_noise`).

    Args:
        M ((n, n) array_like or CholeskyFactor): SPD mobility [time/mass], or its precomputed factor
            (reuse it while the configuration, hence ``M``, does not change).
        xi ((n,) or (n, m) array_like): standard normal vector(s), one sample per column [dimensionless].

    Returns:
        ndarray of the shape of ``xi``: ``L xi`` [sqrt(time/mass)].

    Raises:
        ValueError: bad ``M`` (see :func:`cholesky_factor`) or ``xi`` of the wrong shape.
    """
    factor = M if isinstance(M, CholeskyFactor) else cholesky_factor(M)
    x = _noise_vector(xi, factor.n, "xi", allow_2d=True)
    # L is triangular: a plain (BLAS) product is as fast as trmv here and keeps 2-D xi simple
    return factor.lower @ x


# --------------------------------------------------------------------------- Lanczos
@dataclass(frozen=True)
class LanczosInfo:
    """Convergence record of one :func:`lanczos_sqrt` call.

    Attributes:
        iterations: Krylov dimension k of the returned iterate (= number of products ``M v``).
        error: final error estimate, the largest of the last ``consecutive`` values of
            ``|y_k - y_(k-1)| / |y_k|`` (the quantity compared with tol); 0.0 when the Krylov space
            became invariant (``y_k`` exact to rounding) or for ``xi = 0``.
        converged: ``error < tol`` (or invariant subspace reached).
        breakdown: the Lanczos recurrence terminated early on an invariant subspace.
    """

    iterations: int
    error: float
    converged: bool
    breakdown: bool = False

    @property
    def matvecs(self) -> int:
        """Number of mobility applications used (one per iteration)."""
        return self.iterations


def _as_matvec(matvec) -> tuple[Matvec, int | None]:
    """Callable ``v -> M v`` and, for a dense matrix, its size."""
    if callable(matvec):
        return matvec, None
    a = _symmetric_matrix(matvec, "matvec")
    return (lambda v: a @ v), a.shape[0]


def _sqrt_e1(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """``T^(1/2) e_1`` of the symmetric tridiagonal ``T`` (diagonal alpha, off-diagonal beta), by eigh."""
    if alpha.size == 1:
        if alpha[0] <= 0:
            raise ValueError(f"matvec must be positive definite: Rayleigh quotient {alpha[0]:.3g} <= 0")
        return np.sqrt(alpha)
    theta, s = scipy.linalg.eigh_tridiagonal(alpha, beta, check_finite=False)
    # Ritz values lie in the spectrum of M: a clearly negative one means M is not SPD
    if theta[0] < -1e-10 * abs(theta[-1]):
        raise ValueError(f"matvec must be positive definite: Ritz value {theta[0]:.3g} < 0")
    return s @ (np.sqrt(np.clip(theta, 0.0, None)) * s[0])


def lanczos_sqrt(matvec, xi, tol: float = 1e-3, max_iter: int = 100,
                 consecutive: int = 3) -> tuple[np.ndarray, LanczosInfo]:
    """Krylov approximation ``y_k ~ M^(1/2) xi`` from products ``v -> M v`` only.

    Lanczos on ``M`` with start ``v_1 = xi / |xi|`` builds the orthonormal basis ``V_k`` (n, k) and the
    tridiagonal ``T_k = V_k^T M V_k`` (k, k); then

        y_k = |xi| V_k T_k^(1/2) e_1,

    with ``T_k^(1/2)`` from the eigendecomposition of ``T_k``. Every new ``v_(k+1)`` is fully
    re-orthogonalised against ``V_k`` (twice, classical Gram-Schmidt; cheap for k <= ~100), so ``V_k`` stays
    orthonormal to rounding and ``|y_k - y_(k-1)| = |xi| |c_k - (c_(k-1), 0)|`` with ``c_k = T_k^(1/2) e_1``
    is evaluated in the small space. The error estimate is

        eps_k = |y_k - y_(k-1)| / |y_k|        (k >= 2),

    the Chow-Saad / Ando et al. estimate of the relative error of ``y_(k-1)``. Iteration stops at the
    first k where the last ``consecutive`` estimates are all below ``tol``; ``consecutive=1`` is the
    plain rule ``eps_k < tol``. The plain rule is optimistic for RPY mobilities: the error shrinks by
    a factor of only ~0.47 (N = 50, phi = 0.1) to ~0.68 (N = 256, phi = 0.3) per iteration, so the error
    of ``y_k`` is comparable to ``eps_k`` rather than much smaller, and ``y_k`` and ``y_(k-1)`` sometimes
    agree by accident. In a survey on RPY mobilities (150 xi on 30 configurations with N = 50 and 256,
    phi = 0.1 and 0.3, each at tol = 1e-2, 1e-3, 1e-4, 1e-6: 600 cases) the true relative error of the
    returned vector exceeded tol in 35 % of cases with ``consecutive=1`` (up to 3.0 tol), in 2.5 % with
    ``consecutive=2`` (up to 1.3 tol) and never with the default ``consecutive=3`` (at most 0.93 tol),
    which costs two products more than the plain rule.

    Args:
        matvec (callable or (n, n) array_like): ``v (n,) -> M v (n,)`` for a symmetric positive definite
            ``M`` [time/mass], e.g. :func:`mobility_operator`; a dense matrix is accepted too.
        xi ((n,) array_like): vector to multiply, typically standard normal [dimensionless].
        tol: relative tolerance of the stopping rule, > 0.
        max_iter: largest Krylov dimension (products ``M v``) allowed, >= 1.
        consecutive: number of successive estimates that must be below ``tol``, >= 1.

    Returns:
        (y, info): ``y`` (n,) ndarray ~ ``M^(1/2) xi`` [sqrt(time/mass)]; ``info`` a :class:`LanczosInfo`
        with the iteration count and the final error estimate.

    Raises:
        ValueError: ``tol`` <= 0, ``max_iter`` < 1, ``consecutive`` < 1, ``xi`` not a finite vector of
            length n, ``matvec`` returning the wrong shape or non-finite values, or a non-positive-definite ``M``.
        RuntimeError: the estimate did not drop below ``tol`` within ``max_iter`` iterations.
    """
    tol = _positive(tol, "tol")
    max_iter = _positive_int(max_iter, "max_iter")
    consecutive = _positive_int(consecutive, "consecutive")
    op, n = _as_matvec(matvec)
    x = _noise_vector(xi, n, "xi")
    n = x.shape[0]
    norm_xi = float(np.linalg.norm(x))
    if norm_xi == 0.0:
        return np.zeros(n), LanczosInfo(iterations=0, error=0.0, converged=True)

    kmax = min(max_iter, n)  # the Krylov space cannot exceed n dimensions
    basis = np.empty((min(kmax, 32) + 1, n))  # rows v_1 ... v_(k+1); grown by doubling
    alpha = np.empty(kmax)
    beta = np.empty(kmax)
    basis[0] = x / norm_xi
    c_prev = None
    estimates: list[float] = []
    breakdown = False
    k = 0
    for k in range(1, kmax + 1):
        v = basis[k - 1]
        w = np.asarray(op(v), dtype=float)
        if w.shape != (n,):
            raise ValueError(f"matvec must return a vector of shape ({n},), got {w.shape}")
        if not np.all(np.isfinite(w)):
            raise ValueError(f"matvec returned non-finite values at iteration {k}")
        alpha[k - 1] = float(v @ w)
        for _ in range(2):  # full re-orthogonalisation ("twice is enough")
            w = w - basis[:k].T @ (basis[:k] @ w)
        beta[k - 1] = float(np.linalg.norm(w))

        c = _sqrt_e1(alpha[:k], beta[:k - 1])
        if c_prev is not None:
            diff = c.copy()
            diff[:-1] -= c_prev
            estimates.append(float(np.linalg.norm(diff) / np.linalg.norm(c)))
        c_prev = c

        # invariant subspace: T_k is the exact restriction of M, y_k = M^(1/2) xi to rounding
        scale = max(abs(alpha[k - 1]), beta[k - 2] if k > 1 else 0.0)
        if beta[k - 1] <= 1e-12 * scale:
            breakdown = True
            break
        if len(estimates) >= consecutive and max(estimates[-consecutive:]) < tol:
            break
        if k < kmax:
            if k == basis.shape[0]:
                basis = np.concatenate([basis, np.empty((min(2 * k, kmax + 1) - k, n))])
            basis[k] = w / beta[k - 1]

    error = 0.0 if breakdown else (max(estimates[-consecutive:]) if estimates else np.inf)
    converged = breakdown or (len(estimates) >= consecutive and error < tol)
    if not converged:
        window = "" if consecutive == 1 else f" (largest of the last {consecutive}; {len(estimates)} available)"
        raise RuntimeError(
            f"lanczos_sqrt did not converge: error estimate |y_k - y_(k-1)|/|y_k| = {error:.3g}{window} after "
            f"max_iter = {max_iter} iterations (k = {k}), requested tol = {tol:g}; raise max_iter or tol")
    y = norm_xi * (basis[:k].T @ c_prev)
    return y, LanczosInfo(iterations=k, error=error, converged=True, breakdown=breakdown)


# --------------------------------------------------------------------------- operators and the step noise
def mobility_operator(fluid, positions) -> Matvec:
    """Matrix-free grand mobility ``v (6N,) -> M v (6N,)`` of a configuration, ordered as ``mobility_matrix``.

    ``v = (F_1, ..., F_N, T_1, ..., T_N)`` flattened (forces [force], then torques [force length]);
    returns ``(V_1, ..., V_N, Omega_1, ..., Omega_N)`` flattened, from the compiled ``O(N^2)``
    :meth:`particles.Unbounded.apply_mobility`.

    Args:
        fluid: a geometry with ``apply_mobility(positions, forces=, torques=) -> (V, Omega)``, e.g.
            :class:`particles.Unbounded`.
        positions ((N, 3) array_like): sphere centres [length].

    Returns:
        callable: ``matvec(v)`` with ``v`` of shape (6N,); attribute ``n = 6N``.
    """
    pos = np.ascontiguousarray(positions, dtype=float)
    if pos.ndim != 2 or pos.shape[1] != 3 or pos.shape[0] == 0:
        raise ValueError(f"positions must have shape (N, 3), got {pos.shape}")
    N = pos.shape[0]

    def matvec(v: np.ndarray) -> np.ndarray:
        v = np.asarray(v, dtype=float)
        if v.shape != (6 * N,):
            raise ValueError(f"v must have shape ({6 * N},), got {v.shape}")
        V, W = fluid.apply_mobility(pos, forces=v[:3 * N].reshape(N, 3), torques=v[3 * N:].reshape(N, 3))
        return np.concatenate([V.ravel(), W.ravel()])

    matvec.n = 6 * N
    return matvec


class BrownianNoise:
    """Per-step Brownian displacement ``dX = sqrt(2 kT dt) S xi`` with ``S S^T = M``; build with :func:`make_noise`.

    Call ``noise(mobility)`` (or ``noise(mobility, xi)``) once per step with the mobility of the current
    configuration. Accepted ``mobility``: for ``kind='cholesky'`` a dense (n, n) SPD array or a
    :class:`CholeskyFactor`; for ``kind='lanczos'`` a callable ``v -> M v`` (e.g. :func:`mobility_operator`)
    or a dense array.

    Attributes:
        kind: ``'cholesky'`` or ``'lanczos'``.
        kT: thermal energy [energy]. dt: time step [time].
        tol, max_iter, consecutive: Lanczos stopping parameters (unused for Cholesky).
        rng: ``numpy.random.Generator`` drawing ``xi`` when none is passed.
        last_info: :class:`LanczosInfo` of the latest Lanczos call (None otherwise).
    """

    def __init__(self, kind: str, kT: float, dt: float, tol: float = 1e-3, max_iter: int = 100,
                 consecutive: int = 3, rng=None):
        if kind not in NOISE_KINDS:
            raise ValueError(f"kind must be one of {list(NOISE_KINDS)}, got {kind!r}")
        self.kind = kind
        self.kT = _positive(kT, "kT")
        self.dt = _positive(dt, "dt")
        self.tol = _positive(tol, "tol")
        self.max_iter = _positive_int(max_iter, "max_iter")
        self.consecutive = _positive_int(consecutive, "consecutive")
        self.rng = np.random.default_rng(rng)
        self.last_info: LanczosInfo | None = None

    def __repr__(self) -> str:
        extra = f", tol={self.tol!r}, max_iter={self.max_iter!r}" if self.kind == "lanczos" else ""
        return f"BrownianNoise(kind={self.kind!r}, kT={self.kT!r}, dt={self.dt!r}{extra})"

    @property
    def amplitude(self) -> float:
        """``sqrt(2 kT dt)`` [sqrt(energy time)]."""
        return float(np.sqrt(2.0 * self.kT * self.dt))

    def __call__(self, mobility, xi=None) -> np.ndarray:
        """Brownian displacement of one step.

        Args:
            mobility: SPD mobility of the current configuration (see the class docstring) [time/mass].
            xi ((n,) array_like, optional): standard normal vector; drawn from ``self.rng`` if omitted.

        Returns:
            (n,) ndarray: ``sqrt(2 kT dt) S xi``, covariance ``2 kT dt M`` [length; radian for rotations].
        """
        if self.kind == "cholesky":
            if callable(mobility) and not isinstance(mobility, CholeskyFactor):
                raise ValueError("mobility must be a dense (n, n) array or a CholeskyFactor for kind='cholesky' "
                                 "(a matrix-free operator needs kind='lanczos')")
            factor = mobility if isinstance(mobility, CholeskyFactor) else cholesky_factor(mobility)
            n = factor.n
            xi = self.rng.standard_normal(n) if xi is None else _noise_vector(xi, n, "xi")
            return self.amplitude * cholesky_noise(factor, xi)
        op, n = _as_matvec(mobility)
        if n is None:
            n = getattr(mobility, "n", None)
        if xi is None:
            if n is None:
                raise ValueError("xi is required with a matrix-free mobility that has no attribute n")
            xi = self.rng.standard_normal(n)
        y, self.last_info = lanczos_sqrt(op, xi, tol=self.tol, max_iter=self.max_iter, consecutive=self.consecutive)
        return self.amplitude * y


def make_noise(kind: str, *, kT: float, dt: float, tol: float = 1e-3, max_iter: int = 100, consecutive: int = 3,
               rng=None) -> BrownianNoise:
    """Brownian-noise generator for the Ermak-McCammon step, ``dX = sqrt(2 kT dt) M^(1/2) xi``.

    Args:
        kind: ``'cholesky'`` (dense, exact) or ``'lanczos'`` (Krylov, matrix-free).
        kT: thermal energy > 0 [energy].
        dt: time step > 0 [time].
        tol: Lanczos relative tolerance > 0 (ignored for Cholesky).
        max_iter: Lanczos iteration limit >= 1 (ignored for Cholesky).
        consecutive: successive Lanczos estimates required below tol (see :func:`lanczos_sqrt`).
        rng: seed or ``numpy.random.Generator`` for ``xi``.

    Returns:
        BrownianNoise: callable ``noise(mobility, xi=None) -> dX`` (n,).

    Raises:
        ValueError: unknown ``kind`` (the message lists the valid ones) or bad kT, dt, tol, max_iter.
    """
    return BrownianNoise(kind, kT=kT, dt=dt, tol=tol, max_iter=max_iter, consecutive=consecutive, rng=rng)
