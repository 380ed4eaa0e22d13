"""Ito drift ``kT div(mu)`` of hydrodynamically interacting spheres confined to a plane (monolayer).

For spheres in unbounded fluid the 3D RPY tensor (with its overlap form) is divergence-free, so 3D Brownian
dynamics needs no drift. Confined to the plane z = const the motion samples only the in-plane block
``mu_ab = a(r) delta_ab + c(r) n_a n_b`` (a, b in the plane), whose 2D divergence is not zero:
``d_{R_j,b} mu_{ia,jb}(R_i - R_j) = -(a' + c' + c/r) n_a`` with
``a' + c' + c/r = -(1/r^2 - 2 b^2/r^4)/(8 pi eta)`` for r >= 2b and ``-1/(64 pi eta b^2)`` for r < 2b.
The drift on sphere i is ``kT sum_{j != i} (1/r^2 - 2b^2/r^4)/(8 pi eta) n_ij`` (r >= 2b): a repulsion, the
particle counterpart of the monolayer's Brownian pair term (docs/conventions.md, section 9). Rotational
blocks: ``div_2D mu^RT = 0``, no angular drift.
"""

from __future__ import annotations

import numpy as np

__all__ = ["monolayer_rpy_divergence"]


def monolayer_rpy_divergence(fluid, plane=(0.0, 0.0, 1.0)):
    """``divergence(positions (N, 3)) -> (6N,)``: in-plane ``div mu`` of RPY for
    :func:`particles.brownian.hydro.make_hydrodynamic_integrator` (``drift="analytic"``)."""
    b, eta = float(fluid.radius), float(fluid.viscosity)
    normal = np.asarray(plane, float)
    normal = normal / np.linalg.norm(normal)

    def divergence(positions):
        pos = np.asarray(positions, float)
        d = pos[:, None, :] - pos[None, :, :]
        d = d - np.einsum("ija,a->ij", d, normal)[..., None] * normal
        r = np.linalg.norm(d, axis=-1)
        np.fill_diagonal(r, np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            mag = np.where(r >= 2 * b, (1 / r**2 - 2 * b**2 / r**4) / (8 * np.pi * eta),
                           1 / (64 * np.pi * eta * b**2))
            n = np.where(r[..., None] > 0, d / r[..., None], 0.0)
        mag[~np.isfinite(r)] = 0.0
        out = np.zeros(6 * len(pos))
        out[: 3 * len(pos)] = (mag[..., None] * n).sum(axis=1).ravel()
        return out

    return divergence
