"""Image parts of the pair kernels of two spheres at any heights above a plane boundary z = 0 (fluid z > 0).

For a receiver at ``ri`` and a source at ``rj`` (both (..., 3), heights >= b) the pair kernel of a plane boundary
is the unbounded one of ``ri - rj`` plus an image part, computed here:

* mobility blocks ``tt, tr, rt, rr`` (..., 3, 3): free surface = the mirror sphere's RPY blocks at
  ``ri - M rj`` (``M = diag(1, 1, -1)``; a force F has the image M F, a torque T the image -M T), no-slip wall =
  Swan & Brady's RPB wall parts (:mod:`particles.greens.wall`), fluid-fluid interface =
  ``(w_fs fs + w_wall wall)`` with the weights ``(1, lam)/(1 + lam)`` of :attr:`particles.FluidInterface.weights`;
* the image propulsion ``pi^(T, l sigma) . V`` and ``pi^(R, l sigma) . V`` (..., 3) of a slip mode of the source
  (closed-form Faxen laws on the reflected flow, :func:`particles.greens.reflection.image_propulsion_faxen`).

Every image part depends on the source height ``h = rj_z`` only through ``R = ri - M rj`` and polynomially in h
(degree <= 2: Blake's image system is a stokeslet, an h-weighted doublet and an h^2-weighted source dipole, and
derivatives with respect to the source keep the degree); :mod:`closures.images` uses this to turn the
half-space pair integral into FFT convolutions.
"""

from __future__ import annotations

import numpy as np

from . import reflection as _rf
from . import unbounded as _g
from . import wall as _gw

__all__ = ["MIRROR", "boundary_parts", "image_block", "image_propulsion"]

#: the mirror M = diag(1, 1, -1) through the plane z = 0
MIRROR = np.diag([1.0, 1.0, -1.0])
_M = np.array([1.0, 1.0, -1.0])
#: receiver points per call of the image propulsion (memory of the rank-3 modes' derivative tensors)
_CHUNK = 2048


def boundary_parts(boundary):
    """``(w_fs, w_wall, spec)`` of a plane boundary geometry: the image weights and the reflection spec
    (``'free_surface'``, ``'wall'`` or ``('interface', lam)``) of :mod:`particles.greens.reflection`."""
    from ..plane import FluidInterface, FreeSurface, Wall

    if isinstance(boundary, FreeSurface):
        return 1.0, 0.0, "free_surface"
    if isinstance(boundary, Wall):
        return 0.0, 1.0, "wall"
    if isinstance(boundary, FluidInterface):
        w_fs, w_w = boundary.weights
        return float(w_fs), float(w_w), ("interface", boundary.viscosity_ratio)
    raise ValueError(f"boundary must be a particles.FreeSurface, Wall or FluidInterface, got {type(boundary).__name__}")


def image_block(block: str, ri, rj, b, eta, w_fs: float, w_wall: float):
    """Image part (..., 3, 3) of the mobility block ``block`` ('tt', 'tr', 'rt', 'rr') from the source ``rj`` to
    the receiver ``ri`` (module docstring); ``ri == rj`` gives the self image of a lone sphere."""
    ri = np.asarray(ri, float)
    rj = np.asarray(rj, float)
    out = 0.0
    if w_fs:
        xs = ri - rj * _M  # receiver minus mirror source
        fs = {"tt": lambda: _g.mu_tt(xs, b, eta) @ MIRROR, "tr": lambda: -_g.mu_tr(xs, b, eta) @ MIRROR,
              "rt": lambda: _g.mu_rt(xs, b, eta) @ MIRROR, "rr": lambda: -_g.mu_rr(xs, b, eta) @ MIRROR}[block]()
        out = out + w_fs * fs
    if w_wall:
        fn = {"tt": _gw.image_tt, "tr": _gw.image_tr, "rt": _gw.image_rt, "rr": _gw.image_rr}[block]
        out = out + w_wall * fn(ri, np.broadcast_to(rj, np.broadcast_shapes(ri.shape, rj.shape)), b, eta)
    return out


def image_propulsion(mode: str, ri, rj, tensor, b, eta, spec, rank: int):
    """Image propulsion ``(V, Omega)`` (..., 3) each of the receivers ``ri`` from sources ``rj`` (broadcast) with
    the slip-mode tensor ``tensor`` (rank ``rank``, or per point (..., 3, ..., 3)) of ``mode``; ``spec`` the
    reflection spec of :func:`boundary_parts`."""
    ri = np.asarray(ri, float)
    rj = np.asarray(rj, float)
    t = np.asarray(tensor, float)
    lead = np.broadcast_shapes(ri.shape[:-1], rj.shape[:-1], t.shape[:t.ndim - rank])
    R = np.broadcast_to(ri, lead + (3,)).reshape(-1, 3)
    S = np.broadcast_to(rj, lead + (3,)).reshape(-1, 3)
    per_point = t.ndim > rank
    if per_point:
        t = np.broadcast_to(t, lead + (3,) * rank).reshape((-1,) + (3,) * rank)
    V = np.empty(R.shape)
    W = np.empty(R.shape)
    for a in range(0, R.shape[0], _CHUNK):
        sl = slice(a, a + _CHUNK)
        v, w = _rf.image_propulsion_faxen(R[sl], S[sl], mode, t[sl] if per_point else t, b, eta, spec)
        V[sl], W[sl] = v, w
    return V.reshape(lead + (3,)), W.reshape(lead + (3,))
