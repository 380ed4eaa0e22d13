"""Initial configurations of non-overlapping spheres."""

from __future__ import annotations

import numpy as np

from . import _validate as _v

__all__ = ["random_sequential", "jittered_lattice"]


def _side(n, phi, radius):
    phi = _v.positive_scalar(phi, "phi")
    if phi >= 0.38:
        raise ValueError(f"phi must be < 0.38 for random sequential addition (jamming at ~0.38), got {phi}")
    return (n * 4.0 / 3.0 * np.pi * radius**3 / phi) ** (1.0 / 3.0)


def random_sequential(n: int, phi: float, radius: float = 1.0, rng=None) -> np.ndarray:
    """``n`` centres (n, 3) placed one by one uniformly in a cube of volume ``n (4/3) pi b^3 / phi``,
    rejecting any closer than ``2b`` to those already placed (random sequential addition)."""
    b = _v.positive_scalar(radius, "radius")
    side = _side(n, phi, b)
    rng = np.random.default_rng(rng)
    pos = np.empty((int(n), 3))
    k = 0
    while k < n:
        p = rng.uniform(0.0, side, size=3)
        if k == 0 or np.min(np.sum((pos[:k] - p) ** 2, axis=1)) > (2.0 * b) ** 2:
            pos[k] = p
            k += 1
    return pos


def jittered_lattice(n: int, phi: float, radius: float = 1.0, rng=None) -> np.ndarray:
    """``n`` centres (n, 3) on a cubic lattice of the same volume fraction, each displaced at random by
    less than half the free gap (never closer than 2.1 b): fast for large n."""
    b = _v.positive_scalar(radius, "radius")
    side = _side(n, phi, b)
    rng = np.random.default_rng(rng)
    m = int(np.ceil(n ** (1 / 3)))
    grid = np.stack(np.meshgrid(*(np.arange(m),) * 3, indexing="ij"), -1).reshape(-1, 3)[: int(n)]
    spacing = side / m
    return (grid + 0.5) * spacing + rng.uniform(-1, 1, size=(int(n), 3)) * max(0.0, spacing / 2 - 1.05 * b)
