"""3D positions with the orientation held fixed (the bottom-heavy limit ``T0 -> inf``: ``p = z_hat``):

.. math::
    \\partial_t c = -\\nabla \\cdot [(v_0 p + \\mu_T F) c - D_T \\nabla c],
    \\qquad F = -k (R - R_0) - w \\hat z,

on a Cartesian (x, y, z) grid, each axis periodic or closed by hard walls. Finite volumes
(:mod:`smolu.numerics.fv`), numpy backend, direct sparse steady state.
"""

from __future__ import annotations

import numpy as np
import pde

from ..numerics.fv import LinearFV, flux_matrix

__all__ = ["ABPFixed3D"]


class ABPFixed3D(LinearFV, pde.PDEBase):
    """Active spheres with a fixed orientation p in 3D (module docstring).

    Args:
        fluid: geometry with ``mu_t``; kT > 0; v0: speed along ``orientation``; trap_stiffness k >= 0
        about ``trap_centre``; weight: buoyant weight w >= 0 (force ``-w z_hat``); scheme as in :mod:`smolu.numerics.fv`.
    """

    check_implementation = False

    def __init__(self, fluid, *, kT: float, v0: float = 0.0, orientation=(0.0, 0.0, 1.0), trap_stiffness: float = 0.0,
                 trap_centre=(0.0, 0.0, 0.0), weight: float = 0.0, scheme: str = "central"):
        super().__init__()
        if not (np.isfinite(kT) and kT > 0):
            raise ValueError(f"kT must be a positive finite number, got {kT!r}")
        if trap_stiffness < 0 or weight < 0:
            raise ValueError(f"trap_stiffness and weight must be >= 0, got {trap_stiffness!r}, {weight!r}")
        if scheme not in ("upwind", "central"):
            raise ValueError(f"scheme must be 'upwind' or 'central', got {scheme!r}")
        p = np.asarray(orientation, float)
        if p.shape != (3,) or not np.linalg.norm(p) > 0:
            raise ValueError(f"orientation must be a non-zero 3-vector, got {orientation!r}")
        self.p = p / np.linalg.norm(p)
        self.mu_t = float(fluid.mu_t)
        self.D_t = float(kT) * self.mu_t
        self.v0, self.k, self.weight = float(v0), float(trap_stiffness), float(weight)
        self.centre = np.asarray(trap_centre, float)
        self.scheme = scheme

    def matrix(self, grid):
        if grid.num_axes != 3:
            raise ValueError("grid must be a 3-axis pde.CartesianGrid over (x, y, z)")
        vel = []
        for a, ((lo, _), n, h) in enumerate(zip(grid.axes_bounds, grid.shape, grid.discretization)):
            xf = lo + h * np.arange(n + 1)
            f = -self.k * (xf - self.centre[a]) - (self.weight if a == 2 else 0.0)
            shape = [1, 1, 1]
            shape[a] = n + 1
            vel.append((self.v0 * self.p[a] + self.mu_t * f).reshape(shape))
        return flux_matrix(grid.shape, grid.discretization, grid.periodic, vel, (self.D_t,) * 3, self.scheme)

    @staticmethod
    def mean_and_variance(field):
        """``<R>`` (3,) and the per-axis variances (3,) of a density field."""
        coords = np.meshgrid(*field.grid.axes_coords, indexing="ij")
        w = field.data / field.data.sum()
        mean = np.array([(w * x).sum() for x in coords])
        var = np.array([(w * (x - m) ** 2).sum() for x, m in zip(coords, mean)])
        return mean, var
