"""3D positions with the orientation held fixed (the bottom-heavy limit ``T0 -> inf``: ``p = z_hat``):

.. math::
    \\partial_t c = -\\nabla \\cdot [(v_0 p + \\mu_T F(R, t)) c - D_T \\nabla c],

``F`` the force of the external ``fields`` (:mod:`particles.fields`: traps, gravity, walls, user potentials,
time protocols) at the orientation p, evaluated at the cell faces (any potential, separable or not); torques
do not act (p is fixed). A Cartesian (x, y, z) grid, each axis periodic or closed by hard walls. Finite volumes
(:mod:`smolu.numerics.fv`), compiled sparse product, direct sparse steady state.
"""

from __future__ import annotations

import numpy as np
import pde

from ..numerics.fv import flux_matrix
from .base import SparseModel

__all__ = ["ABPFixed3D"]


class ABPFixed3D(SparseModel, name="fixed3d"):
    """Active spheres with a fixed orientation p in 3D (module docstring).

    Args:
        geometry: the fluid (``mu_t``); kT > 0; v0: speed along ``orientation``; fields: external field;
        scheme: ``"central"`` (default) or ``"upwind"`` (:mod:`smolu.numerics.fv`); orientation: p (3,),
        normalised here.
    """

    default_scheme = "central"
    n_spatial = 3
    rotates = False

    def __init__(self, geometry, *, kT: float, v0: float = 0.0, omega: float = 0.0, fields=None, closure=None,
                 scheme: str | None = None, orientation=(0.0, 0.0, 1.0)):
        super().__init__(geometry, kT=kT, v0=v0, omega=omega, fields=fields, closure=closure, scheme=scheme)
        p = np.asarray(orientation, float)
        if p.shape != (3,) or not np.all(np.isfinite(p)) or not np.linalg.norm(p) > 0:
            raise ValueError(f"orientation must be a non-zero finite 3-vector, got {orientation!r}")
        self.p = p / np.linalg.norm(p)

    def _check(self, grid):
        if not isinstance(grid, pde.CartesianGrid) or grid.num_axes != 3:
            raise ValueError("grid must be a 3-axis pde.CartesianGrid over (x, y, z) (ABPFixed3D.make_grid)")

    def face_velocities(self, grid, t: float = 0.0) -> list:
        """Face-normal velocities ``v0 p_a + mu_T F_a`` at the faces of every axis a, (n_a + 1) along a."""
        self._check(grid)
        vel = []
        for a, ((lo, _), n, h) in enumerate(zip(grid.axes_bounds, grid.shape, grid.discretization)):
            ax = list(grid.axes_coords)
            ax[a] = lo + h * np.arange(n + 1)
            faces = np.stack(np.meshgrid(*ax, indexing="ij"), axis=-1)
            f = self.forces_torques(faces, self.p, t)[0][..., a]
            vel.append(self.v0 * self.p[a] + self.mu_t * f)
        return vel

    def diffusivities(self, grid):
        return (self.D_t,) * 3

    def matrix(self, grid, t: float = 0.0):
        """Sparse finite-volume operator at time t (C-ordered cells)."""
        return flux_matrix(grid.shape, grid.discretization, grid.periodic, self.face_velocities(grid, t),
                           self.diffusivities(grid), self.scheme)

    def _particle_coords(self, positions, orientations):
        return positions

    def moments(self, state) -> dict:
        """``mass``, the mean position ``mean_x, mean_y, mean_z``, the variances ``var_x, var_y, var_z`` and the
        orientation tensor ``nematic`` ``p p - I/3`` (3, 3; the orientation is fixed)."""
        mean, var = self.mean_and_variance(state)
        mass = float(state.data.sum() * np.prod(state.grid.discretization))
        out = {"mass": mass}
        out.update({f"mean_{q}": float(m) for q, m in zip("xyz", mean)})
        out.update({f"var_{q}": float(v) for q, v in zip("xyz", var)})
        out["nematic"] = np.outer(self.p, self.p) - np.eye(3) / 3
        return out

    @staticmethod
    def mean_and_variance(field):
        """``<R>`` (3,) and the per-axis variances (3,) of a density field."""
        coords = np.meshgrid(*field.grid.axes_coords, indexing="ij")
        w = field.data / field.data.sum()
        mean = np.array([(w * x).sum() for x in coords])
        var = np.array([(w * (x - m) ** 2).sum() for x, m in zip(coords, mean)])
        return mean, var

    def order_fields(self, state) -> dict:
        """``density`` (ScalarField) and ``polarisation`` ``p rho`` (VectorField) on the (x, y, z) grid."""
        rho = state.data
        return {"density": pde.ScalarField(state.grid, rho),
                "polarisation": pde.VectorField(state.grid, self.p[:, None, None, None] * rho[None])}

    @property
    def expressions(self):
        return {"c": "fixed-orientation ABPs in 3D (see smolu.models.fixed3d)"}
