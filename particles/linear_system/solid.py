"""Real solid harmonics and exact projections on the sphere: the basis of the traction expansion.

Real orthonormal surface harmonics ``Y_k``, ``k = n^2 + n + m`` (``-n <= m <= n``), no Condon-Shortley phase:
``Y_n0 = N_n0 P_n(cos t)``, ``Y_nm = sqrt2 N_nm P_n^m cos(m phi)``, ``Y_n,-m = sqrt2 N_nm P_n^m sin(m phi)``, so
``Y_1,1 : Y_1,-1 : Y_1,0 = x : y : z``. Regular solid harmonics ``R_k(x) = |x|^n Y_k(x/|x|)`` are polynomials,
computed by the Cartesian recurrence ``q_n^m = a z q_{n-1}^m - b |x|^2 q_{n-2}^m`` times ``Re/Im (x + i y)^m``;
irregular ones are ``I_k(x) = R_k(x) / |x|^(2n+1)``. Laplace's addition theorem in this basis,

    1/|x - y| = sum_k 4 pi/(2n+1) R_k(y) I_k(x)        (|y| < |x|),

gives the single-layer potential of a density ``sum_k a_k Y_k`` on a sphere of radius b as
``sum_k 4 pi b^2 a_k/(2n+1) (b^n I_k(x)`` outside, ``R_k(x)/b^(n+1)`` inside). Gradients are exact to rounding
(complex step: every function here is real-analytic and written without ``abs`` or ``conj``).
"""

from __future__ import annotations

import numpy as np

from ..quadrature import sphere_quadrature

__all__ = ["n_harmonics", "degrees", "regular", "irregular", "gradient", "surface_rule", "project"]

_STEP = 1e-30


def n_harmonics(deg: int) -> int:
    """Number ``(deg + 1)^2`` of harmonics of degree <= deg."""
    return (int(deg) + 1) ** 2


def degrees(deg: int) -> np.ndarray:
    """Degree n (K,) of each index k <= (deg + 1)^2 - 1."""
    return np.concatenate([np.full(2 * n + 1, n) for n in range(int(deg) + 1)])


def regular(x: np.ndarray, deg: int) -> np.ndarray:
    """Regular solid harmonics ``R_k(x)`` (M, (deg+1)^2) at points x (M, 3) (real or complex dtype)."""
    x = np.asarray(x)
    X, Y, Z = x[:, 0], x[:, 1], x[:, 2]
    r2 = X * X + Y * Y + Z * Z
    out = np.zeros((x.shape[0], n_harmonics(deg)), dtype=np.result_type(x.dtype, float))
    c, s = np.ones_like(X), np.zeros_like(X)           # Re, Im (x + i y)^m
    qmm = np.full_like(X, 1.0 / np.sqrt(4 * np.pi))     # q_m^m
    for m in range(deg + 1):
        if m > 0:
            c, s = X * c - Y * s, X * s + Y * c
            qmm = qmm * np.sqrt((2 * m + 1) / (2 * m))
        q2, q1 = None, qmm
        for n in range(m, deg + 1):
            if n == m:
                q = qmm
            elif n == m + 1:
                q = np.sqrt(2 * m + 3) * Z * qmm
            else:
                a = np.sqrt((4 * n * n - 1) / (n * n - m * m))
                b = np.sqrt((2 * n + 1) * ((n - 1) ** 2 - m * m) / ((2 * n - 3) * (n * n - m * m)))
                q = a * Z * q1 - b * r2 * q2
            if n > m:
                q2, q1 = q1, q
            k = n * n + n
            if m == 0:
                out[:, k] = q
            else:
                out[:, k + m] = np.sqrt(2.0) * q * c
                out[:, k - m] = np.sqrt(2.0) * q * s
    return out


def irregular(x: np.ndarray, deg: int) -> np.ndarray:
    """Irregular solid harmonics ``I_k(x) = R_k(x)/|x|^(2n+1)`` (M, (deg+1)^2); x must avoid the origin."""
    x = np.asarray(x)
    r2 = (x * x).sum(axis=1)
    inv_r2 = 1.0 / r2
    scale = np.empty((x.shape[0], int(deg) + 1), dtype=inv_r2.dtype)       # |x|^-(2n+1), by products (no pow)
    scale[:, 0] = 1.0 / np.sqrt(r2)
    for n in range(1, int(deg) + 1):
        scale[:, n] = scale[:, n - 1] * inv_r2
    return regular(x, deg) * scale[:, degrees(deg)]


def gradient(fn, x: np.ndarray, deg: int) -> tuple[np.ndarray, np.ndarray]:
    """Values (M, K) and gradients (M, 3, K) of ``fn`` (:func:`regular` or :func:`irregular`) at real x (M, 3)."""
    x = np.asarray(x, dtype=float)
    val = fn(x, deg)
    grad = np.empty((x.shape[0], 3, val.shape[1]))
    for a in range(3):
        xc = x.astype(complex)
        xc[:, a] += 1j * _STEP
        grad[:, a, :] = fn(xc, deg).imag / _STEP
    return val, grad


def surface_rule(exact_degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Unit-sphere nodes (Q, 3) and weights (Q,) (sum 4 pi) exact for polynomials of degree <= exact_degree."""
    n_theta = int(exact_degree) // 2 + 1
    return sphere_quadrature(n_theta, 2 * n_theta)


def project(values: np.ndarray, nodes: np.ndarray, weights: np.ndarray, deg: int) -> np.ndarray:
    """Coefficients ``a_k = Int f Y_k dOmega`` (K, ...) of values (Q, ...) sampled at unit nodes (Q, 3)."""
    y = regular(nodes, deg) * weights[:, None]
    return np.tensordot(y.T, values, axes=1)
