"""Finite-difference helpers for tests: 4th-order central differences of vector fields.

Independent of the code under test: they only evaluate the field. Truncation error O(h^4),
round-off O(eps/h^2); with h = 1e-3 |x| relative errors are ~1e-9 for the smooth fields used.
"""

import numpy as np

_STENCIL1 = ((-2, 1 / 12), (-1, -8 / 12), (1, 8 / 12), (2, -1 / 12))
_STENCIL2 = ((-2, -1 / 12), (-1, 16 / 12), (0, -30 / 12), (1, 16 / 12), (2, -1 / 12))


def jacobian(f, x, h):
    """J[..., a, b] = d f_a / d x_b at points x (P, 3); f maps (P, 3) -> (P, k)."""
    cols = []
    for b in range(3):
        e = np.zeros(3)
        e[b] = h
        cols.append(sum(c * f(x + k * e) for k, c in _STENCIL1) / h)
    return np.stack(cols, axis=-1)


def laplacian(f, x, h):
    out = 0.0
    for b in range(3):
        e = np.zeros(3)
        e[b] = h
        out = out + sum(c * f(x + k * e) for k, c in _STENCIL2) / h**2
    return out
