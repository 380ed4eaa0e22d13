"""Conservative finite volumes on Cartesian cell grids: the sparse operator of face fluxes.

For every axis a, face ``f`` lies between cells ``f-1`` and ``f`` (faces 0 and n are walls with zero
flux unless the axis is periodic, where face n is face 0). The face flux is
``Phi = u c_face - D (c_R - c_L)/h`` with ``c_face`` upwinded (order 1, positivity-preserving) or
averaged (order 2); cell ``L`` loses ``Phi/h``, cell ``R`` gains it, so the total mass is conserved
exactly by construction.
"""

from __future__ import annotations

import numpy as np
import pde
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = ["flux_matrix", "pinned_null_vector", "steady_state", "LinearFV", "AndersonMixer"]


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


def steady_state(matrix: sp.spmatrix, shape, cell_volume: float, mass: float = 1.0) -> np.ndarray:
    """Null vector of a conservative operator (:func:`pinned_null_vector`), normalised to ``mass``."""
    c = pinned_null_vector(matrix, shape)
    return (c * mass / (c.sum() * cell_volume)).reshape(shape)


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


class LinearFV:
    """Mixin for py-pde PDEs whose right-hand side is a sparse finite-volume operator ``matrix(grid)``:
    the numpy ``evolution_rate`` and the direct ``steady_state``."""

    def matrix(self, grid) -> sp.csr_matrix:  # pragma: no cover - provided by subclasses
        raise NotImplementedError

    def evolution_rate(self, state, t: float = 0):
        """numpy reference: the sparse operator times the state."""
        out = state.copy()
        out.data = (self.matrix(state.grid) @ state.data.ravel()).reshape(state.data.shape)
        return out

    def steady_state(self, grid, mass: float = 1.0):
        """The stationary density of total ``mass`` (:func:`steady_state`)."""
        return pde.ScalarField(grid, steady_state(self.matrix(grid), grid.shape,
                                                  float(np.prod(grid.discretization)), mass))
