"""The particle contribution to the suspension stress (section `sec:Suspension-stress`, Landau-Lifshitz and
Batchelor): for force-free or forced spheres in a volume V,

.. math::
    \\Sigma^P = \\frac{1}{V} \\sum_i \\mathbf{S}_i,\\qquad
    \\mathbf{S}_i = \\int [\\mathbf f(\\mathbf R_i + \\boldsymbol\\rho_i)\\,\\boldsymbol\\rho_i
                     - \\eta(\\mathbf u \\hat{\\boldsymbol\\rho}_i + \\hat{\\boldsymbol\\rho}_i \\mathbf u)]_{\\rm STF}\\, dS_i,

the particle stresslets (symmetric, traceless; the antisymmetric part is ``-(1/2V) eps . sum T_i``, zero for
torque-free swimmers and left out). An external force on a sphere (a trap, gravity) adds no term: moved to a
common origin, its moment ``R_i F_i`` cancels against that of the hydrodynamic force ``-F_i`` (inertialess
balance), so the stresslet about each centre is the whole particle stress.

Every stresslet is the geometry's (:meth:`particles.Unbounded.stresslet` one-body, exact;
:meth:`particles.Unbounded.particle_stresslets` from the linear system at ``order``). The split
:attr:`SuspensionStress.one_body` (each sphere alone: the O(phi) term, ``-(20/3) pi eta b^2 V^(2s)`` per sphere;
only the 2s mode has a one-body stresslet) + :attr:`SuspensionStress.interactions` (the stresslets the spheres
induce in one another: O(phi^2) and beyond) is exact at any order.

For a dilute suspension of uniaxial swimmers (``V^(2s) = V2s (p p - I/3)``) the O(phi) stress is linear in the
orientation tensor: :func:`dilute_stress` ``= n V2s S^(2s)[Q]``, ``Q = <p p - I/3>``, the same for particles
(:func:`particles.brownian.estimators.moments` ``"nematic"``) and continuum models (``model.moments(state)
["nematic"]``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from . import _validate as _v
from .modes import SlipModes

__all__ = ["SuspensionStress", "suspension_stress", "dilute_stress"]


@dataclasses.dataclass(frozen=True)
class SuspensionStress:
    """Particle stress of a configuration [force/area] ((3, 3) each, symmetric traceless): ``total`` =
    ``one_body`` + ``interactions``; ``volume`` V, ``order`` of the solve, ``n_particles``."""

    total: np.ndarray
    one_body: np.ndarray
    interactions: np.ndarray
    volume: float
    order: int
    n_particles: int


def _check_geometry(geometry):
    for attr in ("stresslet", "particle_stresslets"):
        if not callable(getattr(geometry, attr, None)):
            raise TypeError(f"the suspension stress needs a geometry with one-body and particle stresslets "
                            f"(stresslet, particle_stresslets: particles.Unbounded); {type(geometry).__name__} "
                            f"has no {attr}")


def suspension_stress(geometry, positions, volume: float, *, forces=None, torques=None, modes: SlipModes | None = None,
                      order: int = 1) -> SuspensionStress:
    """Particle stress ``(1/V) sum_i S_i`` of spheres at ``positions`` (N, 3) in a volume ``volume`` [length^3].

    Args:
        forces, torques ((N, 3)): external forces and torques on the spheres [force, force length].
        modes: their slip (:class:`particles.SlipModes`).
        order: truncation l_max of the linear system for the stresslets (1: each sphere's one-body stresslet and the
            first reflection; larger: converged interactions, see :meth:`particles.Unbounded.particle_stresslets`).

    Raises:
        ValueError: volume not positive and finite, or bad positions, forces, modes (from the geometry).
        TypeError: the geometry has no stresslets.
    """
    _check_geometry(geometry)
    vol = _v.positive_scalar(volume, "volume")
    pos = _v.positions(positions)
    n = pos.shape[0]
    total = geometry.particle_stresslets(pos, forces=forces, torques=torques, modes=modes, order=order).sum(axis=0)
    if modes is None:
        one = np.zeros((3, 3))
    else:
        if modes.n != n:
            raise ValueError(f"modes describe {modes.n} particles, positions {n}")
        one = geometry.stresslet(modes).sum(axis=0)
    total, one = total / vol, one / vol
    return SuspensionStress(total=total, one_body=one, interactions=total - one, volume=vol, order=int(order),
                            n_particles=n)


def dilute_stress(geometry, number_density: float, nematic, V2s: float) -> np.ndarray:
    """O(phi) active stress (3, 3) [force/area] of uniaxial swimmers at number density n [1/length^3] with mean
    orientation tensor ``nematic`` ``Q = <p p - I/3>`` (3, 3) and 2s amplitude ``V2s`` [velocity]:
    ``n * geometry.stresslet(V^(2s) = V2s Q)`` (the one-body stresslet is linear in V^(2s);
    ``-(20/3) pi eta b^2 n V2s Q`` in unbounded fluid).

    Raises:
        ValueError: number_density negative or not finite, nematic not a symmetric traceless (3, 3) array, V2s not
            finite.
    """
    _check_geometry(geometry)
    n = float(number_density)
    if not (np.isfinite(n) and n >= 0):
        raise ValueError(f"number_density must be finite and >= 0, got {number_density!r}")
    a = float(V2s)
    if not np.isfinite(a):
        raise ValueError(f"V2s must be a finite number, got {V2s!r}")
    q = _v.array(nematic, "nematic", (3, 3))
    scale = max(1.0, float(np.abs(q).max()))
    if not (np.allclose(q, q.T, atol=1e-12 * scale) and abs(np.trace(q)) <= 1e-12 * scale):
        raise ValueError(f"nematic must be symmetric and traceless (<p p - I/3>), got trace {np.trace(q):.3g} and "
                         f"asymmetry {np.abs(q - q.T).max():.3g}")
    q = 0.5 * (q + q.T)
    q -= np.trace(q) * np.eye(3) / 3
    return n * geometry.stresslet(SlipModes(V2s=a * q[None]))[0]
