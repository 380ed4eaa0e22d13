"""3D active Brownian particles in an isotropic harmonic trap, in the reduced variables of the
stationary problem: the distance ``r = |R|`` and ``u = R_hat . p`` (the density is invariant under joint
rotations of R and p).

With ``rho(r, u)`` the density per unit r and unit u (``rho = r^2 f`` for f per volume and solid angle),
the generator of ``dR = (v0 p - kappa R) dt + sqrt(2 D_T) dW``, p diffusing with D_R, gives

.. math::
    \\partial_t \\rho = -\\partial_r J_r - \\partial_u J_u,\\quad
    J_r = (v_0 u - \\kappa r + 2 D_T/r) \\rho - D_T \\partial_r \\rho,\\quad
    J_u = \\frac{v_0 (1 - u^2)}{r} \\rho - (D_R + D_T/r^2)(1 - u^2) \\partial_u \\rho,

``kappa = mu_T k``. No flux through r = 0 (rho ~ r^2 there), r = r_max and u = +-1. Finite volumes
(:mod:`smolu.numerics.fv`), direct sparse steady state.
"""

from __future__ import annotations

import numpy as np
import pde

from ..numerics.fv import LinearFV, flux_matrix

__all__ = ["ABPTrap3D", "make_trap_grid"]


def make_trap_grid(r_max: float, shape) -> pde.CartesianGrid:
    """Grid over (r in [0, r_max], u in [-1, 1]), both closed; ``shape = (nr, nu)``."""
    if len(shape) != 2 or min(shape) < 3:
        raise ValueError(f"shape must be (nr, nu) with every entry >= 3, got {shape}")
    if not r_max > 0:
        raise ValueError(f"r_max must be > 0, got {r_max!r}")
    return pde.CartesianGrid([(0.0, float(r_max)), (-1.0, 1.0)], list(shape), periodic=[False, False])


class ABPTrap3D(LinearFV, pde.PDEBase):
    """Stationary 3D ABPs in a harmonic trap in (r, u) (module docstring).

    Args:
        fluid: geometry with ``mu_t``, ``mu_r``; kT > 0; v0 >= 0; trap_stiffness k > 0.
    """

    check_implementation = False

    def __init__(self, fluid, *, kT: float, v0: float, trap_stiffness: float, scheme: str = "central"):
        super().__init__()
        if not (np.isfinite(kT) and kT > 0):
            raise ValueError(f"kT must be a positive finite number, got {kT!r}")
        if not trap_stiffness > 0:
            raise ValueError(f"trap_stiffness must be > 0, got {trap_stiffness!r}")
        if scheme not in ("upwind", "central"):
            raise ValueError(f"scheme must be 'upwind' or 'central', got {scheme!r}")
        self.D_t, self.D_r = kT * float(fluid.mu_t), kT * float(fluid.mu_r)
        self.kappa = float(fluid.mu_t) * float(trap_stiffness)
        self.v0 = float(v0)
        self.scheme = scheme

    def matrix(self, grid):
        nr, nu = grid.shape
        hr, hu = grid.discretization
        rc, uc = grid.axes_coords
        rf = hr * np.arange(nr + 1)
        uf = -1.0 + hu * np.arange(nu + 1)
        with np.errstate(divide="ignore"):
            inv_r = np.where(rf > 0, 1.0 / np.where(rf > 0, rf, 1.0), 0.0)  # face 0 is a wall: value unused
        vr = self.v0 * uc[None, :] - self.kappa * rf[:, None] + 2 * self.D_t * inv_r[:, None]
        vu = self.v0 * (1 - uf[None, :] ** 2) / rc[:, None]
        du = (self.D_r + self.D_t / rc[:, None] ** 2) * (1 - uf[None, :] ** 2)
        return flux_matrix(grid.shape, (hr, hu), (False, False), (vr, vu), (self.D_t, du), self.scheme)

    @staticmethod
    def moments(field) -> dict:
        """``<r^2>``, ``<r^4>``, ``<x^2> = <r^2>/3``, ``<x^4> = <r^4>/5``, ``<r.p> = <r u>``, ``mass``."""
        r, u = np.meshgrid(*field.grid.axes_coords, indexing="ij")
        w = field.data * float(np.prod(field.grid.discretization))
        m = w.sum()
        r2 = float((w * r**2).sum() / m)
        r4 = float((w * r**4).sum() / m)
        return {"mass": float(m), "r2": r2, "r4": r4, "x2": r2 / 3, "x4": r4 / 5, "r_dot_p": float((w * r * u).sum() / m)}
