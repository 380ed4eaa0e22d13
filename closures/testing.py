"""Closure testing: the exact two-body velocity measured in a particle ensemble against closure predictions.

For spheres in a monolayer with RPY hydrodynamics (:mod:`particles.brownian.monolayer`) the two-body part
of the velocity of particle i in one configuration is

.. math::  U_i = \\sum_{j \\ne i} [\\mu^{TT}_{ij} \\cdot F_j + \\mu^{TR}_{ij} \\cdot T_j + k_BT\\, \\nabla_j \\cdot \\mu_{ij}],
           \\qquad W_{z,i} = \\sum_{j \\ne i} [\\mu^{RT}_{ij} \\cdot F_j + \\mu^{RR}_{ij} T_j],

whose average conditional on ``R_1`` is exactly the pair term of the one-body equation
(``- kT mu_12 . grad_2 ln P`` integrated by parts). :func:`measure` bins it on the (x, y) cells of a grid
with standard errors from batches of realizations; :func:`predict` evaluates a closure
(:class:`closures.pair.MonolayerPair`) on the c1 measured in the same ensemble; :func:`evaluate_closures`
reports, per closure, ``chi2/dof`` of (measured - predicted)/SE over cells with data (1 for a closure
that is right within statistics) and the relative L2 error. ``tabulated`` uses the ensemble's own g(r)
(pair counts normalised by those of particles shuffled between realizations) and ``tabulated_oriented``
its g(r, cos), ``cos = p_1 . (R_2 - R_1)/r``, with the Boltzmann (potential of mean force) form of the
Brownian term; ``tabulated_none`` and ``tabulated_oriented_none`` the same g with ``steric="none"``, the exact
Brownian term of particles without pair forces (as these are) evaluated on the product closure. With ``theta_bins > 1`` the velocity is binned in (x, y, theta_1): an orientation-resolved closure
predicts a velocity that depends on p_1, averaged over each bin with the measured c1 as weight.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import prange

from particles._jit import jit

from .pair import MonolayerPair
from .registry import Tabulated, get

__all__ = ["pair_velocities", "measure", "predict", "measured_density", "evaluate_closures", "ClosureReport",
           "tabulated_from_ensemble"]


@jit(parallel=True)
def _pair_velocities(xy, fx, fy, tz, params, kernel, kT, out):
    """Parallel over configurations m: ``kernel`` is ``geometry.kernels.inplane_pair_velocity``."""
    for m in prange(xy.shape[0]):
        kernel(xy[m], fx[m], fy[m], tz[m], params, kT, out[m])


def pair_velocities(fluid, positions, *, kT: float, forces, torques=None) -> np.ndarray:
    """``(U_x, U_y, W_z)`` (M, N, 3) of every particle of (M, N, 3) monolayer configurations with in-plane
    forces (M, N, 2) (or (M, N, 3)) and torques about z (M, N) (module docstring)."""
    pos = np.asarray(positions, float)
    if pos.ndim != 3 or pos.shape[2] != 3:
        raise ValueError(f"positions must have shape (M, N, 3), got {pos.shape}")
    f = np.broadcast_to(np.asarray(forces, float), pos.shape[:2] + (np.shape(forces)[-1],))
    t = np.zeros(pos.shape[:2]) if torques is None else np.broadcast_to(np.asarray(torques, float), pos.shape[:2])
    out = np.empty(pos.shape)
    _pair_velocities(np.ascontiguousarray(pos[..., :2]), np.ascontiguousarray(f[..., 0]),
                     np.ascontiguousarray(f[..., 1]), np.ascontiguousarray(t), fluid.kernels.params,
                     fluid.kernels.inplane_pair_velocity, float(kT), out)
    return out


def _cells(grid, positions, theta=None, theta_bins: int = 1):
    """Flat (x, y[, theta bin]) cell index of every particle (-1 outside the grid)."""
    (x0, _), (y0, _), _ = grid.axes_bounds
    hx, hy, _ = grid.discretization
    nx, ny, _ = grid.shape
    i = np.floor((positions[..., 0] - x0) / hx).astype(int)
    j = np.floor((positions[..., 1] - y0) / hy).astype(int)
    ok = (i >= 0) & (i < nx) & (j >= 0) & (j < ny)
    flat = i * ny + j
    if theta is not None and theta_bins > 1:
        t = np.floor(np.mod(theta, 2 * np.pi) / (2 * np.pi / theta_bins)).astype(int) % theta_bins
        flat = flat * theta_bins + t
    return np.where(ok, flat, -1)


def measure(grid, positions, values, batches: int = 20, orientations=None, theta_bins: int = 1):
    """Average of per-particle ``values`` (M, N, K) conditional on the (x, y) cell of the particle:
    ``(mean (K, nx, ny), se (K, nx, ny), counts (nx, ny))``; SE from ``batches`` batches of realizations
    (NaN where a batch has no particle in the cell). With ``orientations`` (M, N, 3) and ``theta_bins > 1``
    conditional on (x, y, theta bin) as well: (K, nx, ny, theta_bins), bins ``[2 pi b/B, 2 pi (b+1)/B)``."""
    pos = np.asarray(positions, float)
    vals = np.asarray(values, float)
    m = pos.shape[0]
    if m < 2 * batches:
        raise ValueError(f"need at least 2 x batches = {2 * batches} realizations, got {m}")
    if not (isinstance(theta_bins, (int, np.integer)) and theta_bins >= 1):
        raise ValueError(f"theta_bins must be an int >= 1, got {theta_bins!r}")
    if theta_bins > 1 and orientations is None:
        raise ValueError("theta_bins > 1 needs the orientations")
    nx, ny, _ = grid.shape
    nb = int(theta_bins)
    cells = (nx, ny) if nb == 1 else (nx, ny, nb)
    ncell = int(np.prod(cells))
    k = vals.shape[-1]
    theta = None if orientations is None else np.arctan2(orientations[..., 1], orientations[..., 0])
    flat = _cells(grid, pos, theta, nb)
    sums = np.zeros((batches, k, ncell))
    cnt = np.zeros((batches, ncell))
    for bi, rows in enumerate(np.array_split(np.arange(m), batches)):
        idx = flat[rows].ravel()
        sel = idx >= 0
        cnt[bi] = np.bincount(idx[sel], minlength=ncell)
        for c in range(k):
            sums[bi, c] = np.bincount(idx[sel], weights=vals[rows].reshape(-1, k)[sel, c], minlength=ncell)
    total = cnt.sum(0)
    import warnings

    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # cells without data in some batch: NaN below
        mean = sums.sum(0) / total
        per = sums / cnt[:, None, :]
        se = np.nanstd(per, axis=0, ddof=1) / np.sqrt(batches) if batches > 1 else np.full_like(mean, np.nan)
        se = np.where((cnt > 0).all(0)[None, :], se, np.nan)
    return mean.reshape((k,) + cells), se.reshape((k,) + cells), total.reshape(cells)


def measured_density(grid, positions, orientations) -> np.ndarray:
    """c1 (nx, ny, ntheta) of the ensemble on the grid's cells, normalised to N particles (per realization)."""
    pos = np.asarray(positions, float)
    th = np.mod(np.arctan2(orientations[..., 1], orientations[..., 0]), 2 * np.pi)
    edges = [np.linspace(lo, hi, n + 1) for (lo, hi), n in zip(grid.axes_bounds, grid.shape)]
    h, _ = np.histogramdd(np.stack([pos[..., 0].ravel(), pos[..., 1].ravel(), th.ravel()], 1), bins=edges)
    return h / (pos.shape[0] * float(np.prod(grid.discretization)))


def predict(closure, fluid, grid, c1, *, kT: float, force_cells=None, torque_density=None, supersample: int = 2,
            theta_bins: int = 1, angular_order: int = 3):
    """``(U_x, U_y, W_z)`` (3, nx, ny) of a closure from a density c1 (nx, ny, ntheta) and the external force at
    the cell centres (2, nx, ny); with ``theta_bins > 1`` (3, nx, ny, theta_bins), the prediction at the grid's
    theta cells averaged over each bin with weight c1 (``ntheta`` a multiple of ``theta_bins``)."""
    pair = MonolayerPair(fluid, kT=kT, grid=grid, closure=closure, supersample=supersample,
                         angular_order=angular_order)
    u, w = pair.velocities(c1, force_cells, torque_density)
    out = np.concatenate([u, w[None]], axis=0)
    if theta_bins == 1:
        if out.ndim == 4:  # orientation-resolved: the c1-weighted average over theta_1
            wsum = np.maximum(c1.sum(-1), 1e-300)
            out = (out * c1[None]).sum(-1) / wsum
        return out
    nt = grid.shape[2]
    if nt % theta_bins:
        raise ValueError(f"the grid's ntheta = {nt} must be a multiple of theta_bins = {theta_bins}")
    if out.ndim == 3:
        out = np.repeat(out[..., None], nt, axis=-1)
    shape = out.shape[:3] + (theta_bins, nt // theta_bins)
    wts = c1.reshape(c1.shape[:2] + (theta_bins, nt // theta_bins))
    with np.errstate(invalid="ignore", divide="ignore"):
        return (out.reshape(shape) * wts[None]).sum(-1) / wts.sum(-1)[None]


def tabulated_from_ensemble(positions, orientations, fluid, *, n_particles: int, oriented: bool = False,
                            r_edges=None, cos_edges=None, steric: str = "boltzmann", dim: int = 2):
    """The ``tabulated`` closure of an ensemble's pair correlation: g(r) or, with ``oriented``, g(r, cos) on
    ``cos_edges`` (default 8 bins), (:func:`particles.brownian.estimators.pair_correlation`; ``dim = 2`` in the
    plane, 3 in space); r bins without pairs are left out of the table (the first one with pairs extends to
    r = 0), (r, cos) bins without reference pairs take the isotropic g of their r (1 where that is missing too)."""
    from particles.brownian.estimators import pair_correlation

    pos = np.asarray(positions, float)
    b = float(fluid.radius)
    r_edges = np.linspace(0.0, 8.0 * b, 33) if r_edges is None else np.asarray(r_edges, float)
    rc = 0.5 * (r_edges[1:] + r_edges[:-1])
    g = pair_correlation(pos, r_edges, dim=dim)
    good = np.isfinite(g)
    if not good.any():
        raise ValueError("no pairs within the r bins: cannot tabulate g")
    if not oriented:
        return Tabulated(np.concatenate([[0.0], rc[good]]), np.concatenate([[g[good][0]], g[good]]),
                         n_particles=n_particles, steric=steric)
    cos_edges = np.linspace(-1.0, 1.0, 9) if cos_edges is None else np.asarray(cos_edges, float)
    g2 = pair_correlation(pos, r_edges, orientations=orientations, cos_edges=cos_edges, dim=dim)
    fill = np.where(np.isfinite(g), g, 1.0)
    g2 = np.where(np.isfinite(g2), g2, fill[:, None])
    first = int(np.argmax(good))
    table = np.concatenate([g2[first:first + 1], g2[first:]], axis=0)
    return Tabulated(np.concatenate([[0.0], rc[first:]]), table, n_particles=n_particles, steric=steric,
                     cos=0.5 * (cos_edges[1:] + cos_edges[:-1]))


@dataclasses.dataclass
class ClosureReport:
    """Per closure: ``chi2_per_dof`` over ``cells`` (components U_x, U_y, W_z pooled), ``relative_error``
    (L2 of predicted - measured over L2 of measured, same cells); the measurement itself and ``g`` (r, g)."""

    chi2_per_dof: dict
    relative_error: dict
    cells: int
    measured: np.ndarray
    standard_error: np.ndarray
    counts: np.ndarray
    predictions: dict
    g: tuple

    def lines(self) -> list[str]:
        out = [f"two-body velocity measured in {self.cells} cells; chi2/dof = 1 +- {math.sqrt(2 / max(3 * self.cells, 1)):.3f}"
               " for a closure that is right within statistics"]
        for name in self.chi2_per_dof:
            out.append(f"{name:>16}: chi2/dof = {self.chi2_per_dof[name]:9.3f}, relative error "
                       f"{self.relative_error[name]:.3f}")
        return out


def evaluate_closures(fluid, grid, positions, orientations, *, kT: float, forces, force_cells, torques=None,
                      torque_density=None, closures=("mean_field", "excluded_volume", "tabulated"), n_particles=None,
                      min_counts: float = 200.0, batches: int = 20, r_edges=None, theta_bins: int = 1,
                      cos_edges=None, angular_order: int = 3) -> ClosureReport:
    """Measure the two-body velocity in the ensemble and compare every closure's prediction from the measured
    c1 (module docstring). ``forces`` (M, N, 2) act on the particles, ``force_cells`` (2, nx, ny) is the same
    force field at the cell centres; ``n_particles`` sets the closed-system factor (default: N of the ensemble).
    ``closures``: registry names, ``"tabulated"`` / ``"tabulated_oriented"`` (the ensemble's g(r) / g(r, cos);
    a ``_none`` suffix for ``steric="none"``), or ``(label, Closure)`` pairs. ``theta_bins``: bins of theta_1 for the measurement (module docstring)."""
    pos = np.asarray(positions, float)
    n = pos.shape[1] if n_particles is None else int(n_particles)
    vel = pair_velocities(fluid, pos, kT=kT, forces=forces, torques=torques)
    mean, se, counts = measure(grid, pos, vel, batches=batches, orientations=orientations, theta_bins=theta_bins)
    c1 = measured_density(grid, pos, orientations)
    from particles.brownian.estimators import pair_correlation

    b = float(fluid.radius)
    r_edges = np.linspace(0.0, 8.0 * b, 33) if r_edges is None else np.asarray(r_edges, float)
    g = pair_correlation(pos, r_edges, dim=2)
    rc = 0.5 * (r_edges[1:] + r_edges[:-1])
    use = (counts >= min_counts) & np.all(np.isfinite(se), axis=0) & np.all(se > 0, axis=0)
    chi2, rel, preds = {}, {}, {}
    for entry in closures:
        name, cl = entry if isinstance(entry, tuple) else (entry, None)
        if cl is None and name in ("tabulated", "tabulated_oriented", "tabulated_none", "tabulated_oriented_none"):
            cl = tabulated_from_ensemble(pos, orientations, fluid, n_particles=n, r_edges=r_edges,
                                         oriented="oriented" in name, cos_edges=cos_edges,
                                         steric="none" if name.endswith("_none") else "boltzmann")
        elif cl is None:
            cl = get(name, n_particles=n)
        p = predict(cl, fluid, grid, c1, kT=kT, force_cells=force_cells, torque_density=torque_density,
                    theta_bins=theta_bins, angular_order=angular_order)
        preds[name] = p
        z = (p - mean) / se
        chi2[name] = float(np.mean(z[:, use] ** 2)) if use.any() else float("nan")
        rel[name] = float(np.linalg.norm((p - mean)[:, use]) / np.linalg.norm(mean[:, use])) if use.any() else \
            float("nan")
    return ClosureReport(chi2, rel, int(use.sum()), mean, se, counts, preds, (rc, g))
