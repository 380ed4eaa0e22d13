"""Quadrature on the unit sphere: Gauss-Legendre in cos(theta) times the trapezoid rule in phi.

With ``n_theta`` Legendre nodes and ``n_phi`` equispaced azimuths the rule integrates exactly every
polynomial in the Cartesian components of ``n`` of total degree ``< min(2 n_theta, n_phi)``; for
smooth (analytic) integrands it converges exponentially.
"""

from __future__ import annotations

import numpy as np

__all__ = ["sphere_quadrature", "surface_average"]


def sphere_quadrature(n_theta: int = 16, n_phi: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights on the unit sphere.

    Args:
        n_theta: number of Gauss-Legendre nodes in ``cos(theta)`` (>= 1).
        n_phi: number of azimuths (default ``2 n_theta``).

    Returns:
        nodes ((Q, 3) ndarray): unit vectors; weights ((Q,) ndarray): sum to ``4 pi``.
    """
    if int(n_theta) != n_theta or n_theta < 1:
        raise ValueError(f"n_theta must be a positive integer, got {n_theta!r}")
    n_phi = 2 * int(n_theta) if n_phi is None else n_phi
    if int(n_phi) != n_phi or n_phi < 1:
        raise ValueError(f"n_phi must be a positive integer, got {n_phi!r}")
    x, w = np.polynomial.legendre.leggauss(int(n_theta))
    phi = 2 * np.pi * np.arange(int(n_phi)) / n_phi
    s = np.sqrt(1 - x**2)
    nodes = np.stack(
        [np.outer(s, np.cos(phi)), np.outer(s, np.sin(phi)), np.outer(x, np.ones_like(phi))], axis=-1
    ).reshape(-1, 3)
    weights = np.outer(w, np.full(int(n_phi), 2 * np.pi / n_phi)).ravel()
    return nodes, weights


def surface_average(values: np.ndarray, weights: np.ndarray, axis: int = 0) -> np.ndarray:
    """``(1/4pi) Int f dOmega`` of ``values`` sampled on the nodes along ``axis``."""
    values = np.moveaxis(np.asarray(values, dtype=float), axis, 0)
    return np.tensordot(weights, values, axes=1) / (4 * np.pi)
