"""3D active Brownian particles in an isotropic harmonic trap, in the reduced variables of the
stationary problem: the distance ``r = |R|`` and ``u = R_hat . p`` (the density is invariant under joint
rotations of R and p).

With ``rho(r, u)`` the density per unit r and unit u (``rho = r^2 f`` for f per volume and solid angle),
the generator of ``dR = (v0 p - kappa R) dt + sqrt(2 D_T) dW``, p diffusing with D_R, gives

.. math::
    \\partial_t \\rho = -\\partial_r J_r - \\partial_u J_u,\\quad
    J_r = (v_0 u - \\kappa r + 2 D_T/r) \\rho - D_T \\partial_r \\rho,\\quad
    J_u = \\frac{v_0 (1 - u^2)}{r} \\rho - (D_R + D_T/r^2)(1 - u^2) \\partial_u \\rho,

``kappa = mu_T k``. The symmetry allows one field: a static isotropic
:class:`particles.fields.HarmonicTraps` with one centre at the origin. No flux through r = 0 (rho ~ r^2 there),
r = r_max and u = +-1. Finite volumes (:mod:`smolu.numerics.fv`), direct sparse steady state.
"""

from __future__ import annotations

import numpy as np
import pde

from ..numerics.fv import flux_matrix
from .base import SparseModel

__all__ = ["ABPTrap3D", "make_trap_grid"]


def make_trap_grid(r_max: float, shape) -> pde.CartesianGrid:
    """Grid over (r in [0, r_max], u in [-1, 1]), both closed; ``shape = (nr, nu)`` (alias of
    :meth:`ABPTrap3D.make_grid` with ``bounds = ((0, r_max),)``)."""
    if len(shape) != 2 or min(shape) < 3:
        raise ValueError(f"shape must be (nr, nu) with every entry >= 3, got {shape}")
    if not r_max > 0:
        raise ValueError(f"r_max must be > 0, got {r_max!r}")
    return ABPTrap3D.make_grid(((0.0, float(r_max)),), shape)


class ABPTrap3D(SparseModel, name="trap3d"):
    """Stationary 3D ABPs in a harmonic trap in (r, u) (module docstring).

    Args:
        geometry: the fluid (``mu_t``, ``mu_r``); kT > 0; v0 >= 0; fields: ``HarmonicTraps(k)`` centred at the
        origin (required); scheme ``"central"`` (default) or ``"upwind"``.
    """

    default_scheme = "central"
    n_spatial = 1
    orientation_axes = (((-1.0, 1.0), False),)
    min_cells = 3
    rotates = False

    def __init__(self, geometry, *, kT: float, v0: float = 0.0, omega: float = 0.0, fields=None, closure=None,
                 scheme: str | None = None):
        super().__init__(geometry, kT=kT, v0=v0, omega=omega, fields=fields, closure=closure, scheme=scheme)
        from particles.fields import HarmonicTraps

        parts = self.field_parts()
        trap = parts[0] if len(parts) == 1 else None
        if not (isinstance(trap, HarmonicTraps) and not trap.time_dependent
                and np.shape(trap.centres) in ((3,), (1, 3)) and not np.any(trap.centres)):
            self._refuse_fields("exactly one static HarmonicTraps(k) centred at the origin")
        self.k = float(trap.k)
        self.kappa = self.mu_t * self.k

    @classmethod
    def _check_bounds(cls, bounds):
        if bounds[0][0] != 0:
            raise ValueError(f"the r axis must start at 0, got bounds {bounds[0]!r}")

    def face_velocities(self, grid, t: float = 0.0):
        nr, nu = grid.shape
        hr, hu = grid.discretization
        rc, uc = grid.axes_coords
        rf = hr * np.arange(nr + 1)
        uf = -1.0 + hu * np.arange(nu + 1)
        with np.errstate(divide="ignore"):
            inv_r = np.where(rf > 0, 1.0 / np.where(rf > 0, rf, 1.0), 0.0)  # face 0 is a wall: value unused
        vr = self.v0 * uc[None, :] - self.kappa * rf[:, None] + 2 * self.D_t * inv_r[:, None]
        vu = self.v0 * (1 - uf[None, :] ** 2) / rc[:, None]
        return vr, vu

    def diffusivities(self, grid):
        rc = grid.axes_coords[0]
        uf = -1.0 + grid.discretization[1] * np.arange(grid.shape[1] + 1)
        return self.D_t, (self.D_r + self.D_t / rc[:, None] ** 2) * (1 - uf[None, :] ** 2)

    def stable_dt(self, grid, state=None) -> float:
        """Explicit bound as :meth:`SparseModel.stable_dt` without the wall face r = 0 (its 2 D_T/r is unused)."""
        vr, vu = self.face_velocities(grid)
        dr, du = self.diffusivities(grid)
        hr, hu = grid.discretization
        rate = (np.abs(vr[1:]).max() / hr + np.abs(vu).max() / hu + 2 * dr / hr**2 + 2 * np.max(du) / hu**2)
        return 1.0 / rate

    def advection_dt(self, grid, state=None) -> float:
        vr, vu = self.face_velocities(grid)
        hr, hu = grid.discretization
        return 1.0 / (np.abs(vr[1:]).max() / hr + np.abs(vu).max() / hu + 1e-300)

    def matrix(self, grid, t: float = 0.0):
        return flux_matrix(grid.shape, grid.discretization, (False, False), self.face_velocities(grid),
                           self.diffusivities(grid), self.scheme)

    def _particle_coords(self, positions, orientations):
        r = np.linalg.norm(positions, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            u = np.where(r > 0, np.einsum("na,na->n", positions, orientations) / np.where(r > 0, r, 1.0), 0.0)
        return np.stack([r, u], axis=1)

    def _gaussian(self, grid, centre, width):
        """An isotropic 3D Gaussian of standard deviation ``width`` about the trap centre: ``r^2 exp(-r^2/2w^2)``
        per unit r and u (``centre`` is ignored: the reduced variables are about the origin)."""
        r, _ = np.meshgrid(*grid.axes_coords, indexing="ij")
        return r**2 * np.exp(-r**2 / (2 * width**2))

    def moments(self, state) -> dict:
        """``<r^2>``, ``<r^4>``, ``<x^2> = <r^2>/3``, ``<x^4> = <r^4>/5``, ``<r.p> = <r u>``, ``mass``, the
        orientation tensor ``nematic`` ``<p p - I/3>`` (3, 3) in the lab frame (zero: the reduced density is the
        average over the joint rotations of R and p) and ``nematic_radial`` ``<u^2 - 1/3>``
        (``= <R_hat . (p p - I/3) . R_hat>``, the radial part that is not zero: swimmers at the rim point out)."""
        r, u = np.meshgrid(*state.grid.axes_coords, indexing="ij")
        w = state.data * float(np.prod(state.grid.discretization))
        m = w.sum()
        r2 = float((w * r**2).sum() / m)
        r4 = float((w * r**4).sum() / m)
        return {"mass": float(m), "r2": r2, "r4": r4, "x2": r2 / 3, "x4": r4 / 5, "r_dot_p": float((w * r * u).sum() / m),
                "nematic": np.zeros((3, 3)), "nematic_radial": float((w * (u * u - 1.0 / 3.0)).sum() / m)}

    def order_fields(self, state) -> dict:
        """On the r grid: ``density`` ``rho(r) = Int rho du`` (per unit r), the radial ``polarisation``
        ``Int u rho du`` (1 component) and ``nematic_radial`` ``Int (u^2 - 1/3) rho du`` (the radial part
        ``R_hat . Q . R_hat`` of the orientation tensor ``Q = Int (p p - I/3) c dp`` per unit r)."""
        g = pde.CartesianGrid([state.grid.axes_bounds[0]], [state.grid.shape[0]])
        hu = state.grid.discretization[1]
        u = state.grid.axes_coords[1]
        return {"density": pde.ScalarField(g, state.data.sum(axis=1) * hu),
                "polarisation": pde.VectorField(g, ((state.data @ u) * hu)[None]),
                "nematic_radial": pde.ScalarField(g, (state.data @ (u * u - 1.0 / 3.0)) * hu)}

    @property
    def expressions(self):
        return {"c": "3D ABPs in a harmonic trap in (r, R.p) (see smolu.models.trap3d)"}
