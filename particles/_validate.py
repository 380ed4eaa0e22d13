"""Checks at the public boundary: shapes, finiteness, positivity. Raise ValueError naming the argument."""

from __future__ import annotations

import numpy as np

from .errors import OverlapError


def positive_scalar(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise ValueError(f"{name} must be a positive finite number (0 < {name} < inf), got {value!r}")
    return v


def nonnegative_scalar(value, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number >= 0, got {value!r}") from None
    if not np.isfinite(v) or v < 0:
        raise ValueError(f"{name} must be a finite number >= 0 (0 <= {name} < inf), got {value!r}")
    return v


def array(value, name: str, shape: tuple, dtype=float) -> np.ndarray:
    """Convert to a finite float array of the given shape (``None`` entries match any length)."""
    try:
        a = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a numeric array of shape {_fmt(shape)}") from None
    if a.ndim != len(shape) or any(s is not None and s != d for s, d in zip(shape, a.shape)):
        raise ValueError(f"{name} must have shape {_fmt(shape)}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        bad = np.argwhere(~np.isfinite(a))[0]
        raise ValueError(f"{name} must be finite; entry {tuple(int(i) for i in bad)} is {a[tuple(bad)]}")
    return np.ascontiguousarray(a)


def positions(value, name: str = "positions") -> np.ndarray:
    a = array(value, name, (None, 3))
    if a.shape[0] == 0:
        raise ValueError(f"{name} must hold at least one particle, got shape {a.shape}")
    return a


def per_particle(value, name: str, n: int, trailing: tuple = (3,)) -> np.ndarray:
    """``None`` -> zeros; otherwise an array of shape (n, *trailing)."""
    if value is None:
        return np.zeros((n,) + trailing)
    return array(value, name, (n,) + trailing)


def no_coincident(pos: np.ndarray, name: str = "positions", tol: float = 0.0) -> None:
    """Raise OverlapError if two centres are closer than ``tol`` (exactly coincident for tol=0)."""
    n = pos.shape[0]
    if n < 2:
        return
    if n <= 256:
        d = pos[:, None, :] - pos[None, :, :]
        r2 = np.einsum("ijk,ijk->ij", d, d)
        np.fill_diagonal(r2, np.inf)
        i, j = np.unravel_index(np.argmin(r2), r2.shape)
        if r2[i, j] <= tol**2:
            raise OverlapError(f"{name}: particles {min(i, j)} and {max(i, j)} coincide (distance {np.sqrt(r2[i, j]):.3g})")
        return
    from scipy.spatial import cKDTree

    pairs = cKDTree(pos).query_pairs(max(tol, 1e-300), output_type="ndarray")
    if len(pairs):
        i, j = pairs[0]
        raise OverlapError(f"{name}: particles {i} and {j} coincide")


def _fmt(shape) -> str:
    return "(" + ", ".join("N" if s is None else str(s) for s in shape) + ("," if len(shape) == 1 else "") + ")"
