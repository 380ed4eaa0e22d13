"""3D active Brownian particles that depend on the height z and on ``u = cos theta = p . z_hat`` only
(axisymmetric about the vertical): sedimentation above a wall, with gravity and bottom heaviness.

.. math::
    \\partial_t c = -\\partial_z [(v_0 u + \\mu_T F_z) c - D_T \\partial_z c]
                    - \\partial_u [\\mu_R T_0 (1 - u^2) c - D_R (1 - u^2) \\partial_u c],

with ``c(z, u)`` the density per unit height and unit u (the axisymmetric Laplace-Beltrami operator is
``d_u (1 - u^2) d_u``; the bottom-heavy torque ``T0 p x z_hat`` turns p at ``du/dt = mu_R T0 (1 - u^2)``),
``F_z = -w`` (buoyant weight). The symmetry allows the fields :class:`particles.fields.Gravity` along -z (or a
:class:`~particles.fields.ConstantForce` along z) and :class:`~particles.fields.BottomHeavy`; others are refused.
z is closed by no-flux walls at the grid ends; the faces ``u = +-1`` carry no flux because ``1 - u^2 = 0``.
Finite volumes (:mod:`smolu.numerics.fv`), compiled sparse product, direct sparse steady state.
"""

from __future__ import annotations

import numpy as np
import pde

from ..numerics.fv import flux_matrix
from .base import SparseModel

__all__ = ["ABPHeight3D", "make_height_grid"]

_ACCEPTS = "static Gravity along -z (or ConstantForce along z) and BottomHeavy fields"


def make_height_grid(z_bounds, shape) -> pde.CartesianGrid:
    """Grid over (z, u in [-1, 1]); ``shape = (nz, nu)``; both axes closed (alias of :meth:`ABPHeight3D.make_grid`)."""
    if len(shape) != 2 or min(shape) < 3:
        raise ValueError(f"shape must be (nz, nu) with every entry >= 3, got {shape}")
    return ABPHeight3D.make_grid((z_bounds,), shape)


class ABPHeight3D(SparseModel, name="height3d"):
    """Axisymmetric 3D ABPs ``c(z, u)`` (module docstring).

    Args:
        geometry: the fluid (``mu_t``, ``mu_r``). kT > 0. v0: self-propulsion speed. fields: Gravity along -z
        (buoyant weight w, sedimentation speed ``v_s = mu_T w``) and/or BottomHeavy (T0). scheme:
        ``"central"`` (default) or ``"upwind"``.
    """

    default_scheme = "central"
    n_spatial = 1
    orientation_axes = (((-1.0, 1.0), False),)
    min_cells = 3
    rotates = False

    def __init__(self, geometry, *, kT: float, v0: float = 0.0, omega: float = 0.0, fields=None, closure=None,
                 scheme: str | None = None):
        super().__init__(geometry, kT=kT, v0=v0, omega=omega, fields=fields, closure=closure, scheme=scheme)
        from particles.fields import BottomHeavy, ConstantForce

        self.weight, self.T0 = 0.0, 0.0
        for f in self.field_parts():
            if isinstance(f, ConstantForce) and not f.time_dependent and f.force[0] == 0 and f.force[1] == 0:
                self.weight += -f.force[2]
            elif isinstance(f, BottomHeavy) and not f.time_dependent:
                self.T0 += f.T0
            else:
                self._refuse_fields(_ACCEPTS)

    def face_velocities(self, grid, t: float = 0.0):
        _, (u0, _) = grid.axes_bounds
        nz, nu = grid.shape
        hu = grid.discretization[1]
        uc = grid.axes_coords[1]
        uf = u0 + hu * np.arange(nu + 1)
        vz = np.broadcast_to(self.v0 * uc[None, :] - self.mu_t * self.weight, (nz + 1, nu))
        vu = np.broadcast_to(self.mu_r * self.T0 * (1 - uf**2), (nz, nu + 1))
        return vz, vu

    def diffusivities(self, grid):
        nz, nu = grid.shape
        uf = grid.axes_bounds[1][0] + grid.discretization[1] * np.arange(nu + 1)
        return self.D_t, np.broadcast_to(self.D_r * (1 - uf**2), (nz, nu + 1))

    def matrix(self, grid, t: float = 0.0):
        return flux_matrix(grid.shape, grid.discretization, (False, False), self.face_velocities(grid),
                           self.diffusivities(grid), self.scheme)

    def _particle_coords(self, positions, orientations):
        return np.stack([positions[:, 2], orientations[:, 2]], axis=1)

    @staticmethod
    def profiles(field):
        """Height density ``rho(z) = Int c du`` and polar order ``<u>(z)``."""
        hu = field.grid.discretization[1]
        u = field.grid.axes_coords[1]
        rho = field.data.sum(axis=1) * hu
        return rho, (field.data @ u) * hu / rho

    def moments(self, state) -> dict:
        """``mass``, mean height ``z``, ``z2`` = <z^2>, mean polar order ``polar_z`` = <u>."""
        z, u = np.meshgrid(*state.grid.axes_coords, indexing="ij")
        w = state.data * float(np.prod(state.grid.discretization))
        m = float(w.sum())
        return {"mass": m, "z": float((w * z).sum() / m), "z2": float((w * z**2).sum() / m),
                "polar_z": float((w * u).sum() / m)}

    def order_fields(self, state) -> dict:
        """On the z grid: ``density`` ``rho(z) = Int c du`` and ``polarisation`` ``P_z = Int u c du`` (1 component)."""
        g = pde.CartesianGrid([state.grid.axes_bounds[0]], [state.grid.shape[0]])
        hu = state.grid.discretization[1]
        u = state.grid.axes_coords[1]
        return {"density": pde.ScalarField(g, state.data.sum(axis=1) * hu),
                "polarisation": pde.VectorField(g, ((state.data @ u) * hu)[None])}

    @property
    def expressions(self):
        return {"c": "axisymmetric 3D ABPs in (z, cos theta) (see smolu.models.height3d)"}
