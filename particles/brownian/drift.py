"""Ito drift ``kT div(mu)`` of hydrodynamically interacting spheres confined to a plane (monolayer).

For spheres in unbounded fluid the 3D RPY tensor (with its overlap form) is divergence-free, so 3D Brownian
dynamics needs no drift. Confined to a plane the motion samples only the in-plane block of the mobility, whose
2D divergence is not zero: the geometry owns it, ``fluid.inplane(normal).divergence(positions)``
(:meth:`particles.Unbounded.inplane_divergence`: a repulsion, the particle counterpart of the monolayer's
Brownian pair term, docs/conventions.md section 9). This module only adapts it to the hydrodynamic integrator.
"""

from __future__ import annotations

__all__ = ["monolayer_rpy_divergence"]


def monolayer_rpy_divergence(fluid, plane=(0.0, 0.0, 1.0)):
    """``divergence(positions (N, 3)) -> (6N,)``: ``fluid.inplane(plane).divergence``, the in-plane ``div mu`` for
    :func:`particles.brownian.hydro.make_hydrodynamic_integrator` (``drift="analytic"``)."""
    return fluid.inplane(plane).divergence
