"""3D active Brownian particles that depend on the height z and on ``u = cos theta = p . z_hat`` only
(axisymmetric about the vertical): sedimentation above a wall, with gravity and bottom heaviness.

.. math::
    \\partial_t c = -\\partial_z [(v_0 u + \\mu_T F_z(z)) c - D_T \\partial_z c]
                    - \\partial_u [\\mu_R T_0 (1 - u^2) c - D_R (1 - u^2) \\partial_u c],

with ``c(z, u)`` the density per unit height and unit u (the axisymmetric Laplace-Beltrami operator is
``d_u (1 - u^2) d_u``; the bottom-heavy torque ``T0 p x z_hat`` turns p at ``du/dt = mu_R T0 (1 - u^2)``),
``F_z = -w`` (buoyant weight) plus an optional soft wall. z is closed by no-flux walls at the grid ends;
the faces ``u = +-1`` carry no flux because ``1 - u^2 = 0``. Finite volumes (:mod:`smolu.numerics.fv`), numpy
backend (the operator is a sparse matrix; the problem is two-dimensional).
"""

from __future__ import annotations

import numpy as np
import pde

from ..numerics.fv import LinearFV, flux_matrix

__all__ = ["ABPHeight3D", "make_height_grid"]


def make_height_grid(z_bounds, shape) -> pde.CartesianGrid:
    """Grid over (z, u in [-1, 1]); ``shape = (nz, nu)``; both axes closed."""
    if len(shape) != 2 or min(shape) < 3:
        raise ValueError(f"shape must be (nz, nu) with every entry >= 3, got {shape}")
    return pde.CartesianGrid([tuple(z_bounds), (-1.0, 1.0)], list(shape), periodic=[False, False])


class ABPHeight3D(LinearFV, pde.PDEBase):
    """Axisymmetric 3D ABPs ``c(z, u)`` (module docstring).

    Args:
        fluid: geometry with ``mu_t``, ``mu_r``. kT > 0. v0: self-propulsion speed. weight: buoyant
        weight w >= 0 (sedimentation speed ``v_s = mu_T w``). T0: bottom-heavy torque >= 0.
        scheme: ``"upwind"`` or ``"central"``.
    """

    check_implementation = False

    def __init__(self, fluid, *, kT: float, v0: float = 0.0, weight: float = 0.0, T0: float = 0.0,
                 scheme: str = "central"):
        super().__init__()
        if not (np.isfinite(kT) and kT > 0):
            raise ValueError(f"kT must be a positive finite number, got {kT!r}")
        if weight < 0 or T0 < 0:
            raise ValueError(f"weight and T0 must be >= 0, got weight={weight!r}, T0={T0!r}")
        self.mu_t, self.mu_r = float(fluid.mu_t), float(fluid.mu_r)
        self.kT, self.v0, self.weight, self.T0 = float(kT), float(v0), float(weight), float(T0)
        self.D_t, self.D_r = self.kT * self.mu_t, self.kT * self.mu_r
        self.scheme = scheme
        if scheme not in ("upwind", "central"):
            raise ValueError(f"scheme must be 'upwind' or 'central', got {scheme!r}")

    def matrix(self, grid):
        _, (u0, _) = grid.axes_bounds
        nz, nu = grid.shape
        hz, hu = grid.discretization
        _, uc = grid.axes_coords
        uf = u0 + hu * np.arange(nu + 1)
        vz = np.broadcast_to(self.v0 * uc[None, :] - self.mu_t * self.weight, (nz + 1, nu))
        vu = np.broadcast_to(self.mu_r * self.T0 * (1 - uf**2), (nz, nu + 1))
        du = np.broadcast_to(self.D_r * (1 - uf**2), (nz, nu + 1))
        return flux_matrix(grid.shape, (hz, hu), (False, False), (vz, vu), (self.D_t, du), self.scheme)

    @staticmethod
    def profiles(field):
        """Height density ``rho(z) = Int c du`` and polar order ``<u>(z)``."""
        hu = field.grid.discretization[1]
        u = field.grid.axes_coords[1]
        rho = field.data.sum(axis=1) * hu
        return rho, (field.data @ u) * hu / rho
