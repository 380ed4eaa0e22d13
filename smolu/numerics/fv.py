"""Conservative finite volumes on Cartesian cell grids: the sparse operator of face fluxes.

For every axis a, face ``f`` lies between cells ``f-1`` and ``f`` (faces 0 and n are walls with zero
flux unless the axis is periodic, where face n is face 0). The face flux is
``Phi = u c_face - D (c_R - c_L)/h`` with ``c_face`` upwinded (order 1, positivity-preserving) or
averaged (order 2); cell ``L`` loses ``Phi/h``, cell ``R`` gains it, so the total mass is conserved
exactly by construction. The solvers that use it are in :mod:`smolu.numerics.solvers`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["flux_matrix"]


def flux_matrix(shape, spacing, periodic, velocities, diffusivities, scheme: str = "upwind") -> sp.csr_matrix:
    """Sparse operator (C-ordered cells) of ``dc/dt = -sum_a (Phi_{a, f+1} - Phi_{a, f})/h_a``.

    Args:
        shape, spacing, periodic: per axis.
        velocities: per axis an array broadcastable to ``shape`` with ``n_a + 1`` entries along axis a
            (face-normal velocity at every face).
        diffusivities: per axis a scalar or an array like ``velocities`` (face diffusivity).
        scheme: ``"upwind"`` or ``"central"``.
    """
    if scheme not in ("upwind", "central"):
        raise ValueError(f"scheme must be 'upwind' or 'central', got {scheme!r}")
    shape = tuple(int(n) for n in shape)
    idx = np.arange(int(np.prod(shape))).reshape(shape)
    rows, cols, vals = [], [], []
    for axis, n in enumerate(shape):
        h = float(spacing[axis])
        face_shape = shape[:axis] + (n + 1,) + shape[axis + 1:]
        u = np.broadcast_to(np.asarray(velocities[axis], float), face_shape)
        d = np.broadcast_to(np.asarray(diffusivities[axis], float), face_shape)
        faces = np.arange(n) if periodic[axis] else np.arange(1, n)
        left = np.take(idx, (faces - 1) % n, axis=axis)
        right = np.take(idx, faces, axis=axis)
        uf = np.take(u, faces, axis=axis)
        df = np.take(d, faces, axis=axis)
        if scheme == "central":
            al, ar = 0.5 * uf, 0.5 * uf
        else:
            al, ar = np.maximum(uf, 0.0), np.minimum(uf, 0.0)
        al, ar = al + df / h, ar - df / h  # Phi = al c_L + ar c_R
        for cell, sign in ((left, -1.0 / h), (right, 1.0 / h)):
            rows += [cell.ravel(), cell.ravel()]
            cols += [left.ravel(), right.ravel()]
            vals += [sign * al.ravel(), sign * ar.ravel()]
    m = idx.size
    return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(m, m))
