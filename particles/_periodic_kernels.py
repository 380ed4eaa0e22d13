"""Compiled real-space part of the split Ewald mobility of :mod:`particles.periodic` (numba).

The real-space pair mobility ``mu_r(x) = mu_RPY(x) - w(x)`` (:mod:`particles._periodic_ewald`) is tabulated as five
radial functions ``(A, B, C, A_R, B_R)`` on a uniform grid ``r_m = m dr`` with ``2b`` a node; it is interpolated
by 4-point Lagrange stencils that never straddle the node at ``2b`` (the RPY overlap form has a kink there), and
assembled as ``TT = A I + B n n``, ``TR = RT = -C [n]_x`` (``mu F = C F x n``), ``RR = A_R I + B_R n n``.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import jit

__all__ = ["real_space_apply"]


@jit(inline="always")
def _lagrange(table, q, m, lo, hi):
    """Interpolate column ``q`` of ``table`` (M, 5) at fractional index ``m`` with a 4-point stencil in [lo, hi]."""
    i = int(math.floor(m)) - 1
    if i < lo:
        i = lo
    if i > hi - 3:
        i = hi - 3
    t = m - i
    f0, f1, f2, f3 = table[i, q], table[i + 1, q], table[i + 2, q], table[i + 3, q]
    # nodes at t = 0, 1, 2, 3
    return (-f0 * (t - 1) * (t - 2) * (t - 3) / 6 + f1 * t * (t - 2) * (t - 3) / 2
            - f2 * t * (t - 1) * (t - 3) / 2 + f3 * t * (t - 1) * (t - 2) / 6)


@jit
def real_space_apply(pos, box, pairs, table, dr, i2b, self_t, self_r, f, t, v, w):
    """``(v, w) += mu_r . (f, t)`` over the neighbour ``pairs`` (P, 2) (each once, minimum images) plus the
    self terms ``self_t f``, ``self_r t``; pos (N, 3) wrapped, f, t, v, w (N, 3); ``table`` (M, 5) the radial
    functions at ``m dr``, ``i2b`` the node index of r = 2b."""
    n = pos.shape[0]
    last = table.shape[0] - 1
    for i in range(n):
        for a in range(3):
            v[i, a] += self_t * f[i, a]
            w[i, a] += self_r * t[i, a]
    for p in range(pairs.shape[0]):
        i, j = pairs[p, 0], pairs[p, 1]
        x0 = pos[i, 0] - pos[j, 0]
        x1 = pos[i, 1] - pos[j, 1]
        x2 = pos[i, 2] - pos[j, 2]
        x0 -= box[0] * round(x0 / box[0])
        x1 -= box[1] * round(x1 / box[1])
        x2 -= box[2] * round(x2 / box[2])
        r = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
        m = r / dr
        if m >= last:
            continue
        if m < i2b:
            lo, hi = 0, i2b
        else:
            lo, hi = i2b, last
        ca = _lagrange(table, 0, m, lo, hi)
        cb = _lagrange(table, 1, m, lo, hi)
        cc = _lagrange(table, 2, m, lo, hi)
        cra = _lagrange(table, 3, m, lo, hi)
        crb = _lagrange(table, 4, m, lo, hi)
        if r > 0:
            n0, n1, n2 = x0 / r, x1 / r, x2 / r
        else:
            n0 = n1 = n2 = 0.0
        # i <- j
        fn = f[j, 0] * n0 + f[j, 1] * n1 + f[j, 2] * n2
        tn = t[j, 0] * n0 + t[j, 1] * n1 + t[j, 2] * n2
        v[i, 0] += ca * f[j, 0] + cb * fn * n0 + cc * (t[j, 1] * n2 - t[j, 2] * n1)
        v[i, 1] += ca * f[j, 1] + cb * fn * n1 + cc * (t[j, 2] * n0 - t[j, 0] * n2)
        v[i, 2] += ca * f[j, 2] + cb * fn * n2 + cc * (t[j, 0] * n1 - t[j, 1] * n0)
        w[i, 0] += cra * t[j, 0] + crb * tn * n0 + cc * (f[j, 1] * n2 - f[j, 2] * n1)
        w[i, 1] += cra * t[j, 1] + crb * tn * n1 + cc * (f[j, 2] * n0 - f[j, 0] * n2)
        w[i, 2] += cra * t[j, 2] + crb * tn * n2 + cc * (f[j, 0] * n1 - f[j, 1] * n0)
        # j <- i: n -> -n (TT, RR even; the cross terms odd)
        fn = f[i, 0] * n0 + f[i, 1] * n1 + f[i, 2] * n2
        tn = t[i, 0] * n0 + t[i, 1] * n1 + t[i, 2] * n2
        v[j, 0] += ca * f[i, 0] + cb * fn * n0 - cc * (t[i, 1] * n2 - t[i, 2] * n1)
        v[j, 1] += ca * f[i, 1] + cb * fn * n1 - cc * (t[i, 2] * n0 - t[i, 0] * n2)
        v[j, 2] += ca * f[i, 2] + cb * fn * n2 - cc * (t[i, 0] * n1 - t[i, 1] * n0)
        w[j, 0] += cra * t[i, 0] + crb * tn * n0 - cc * (f[i, 1] * n2 - f[i, 2] * n1)
        w[j, 1] += cra * t[i, 1] + crb * tn * n1 - cc * (f[i, 2] * n0 - f[i, 0] * n2)
        w[j, 2] += cra * t[i, 2] + crb * tn * n2 - cc * (f[i, 0] * n1 - f[i, 1] * n0)
