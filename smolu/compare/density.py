"""Particle vs continuum: bin an ensemble on the cells of a continuum solution and compare them with
the ensemble's standard errors."""

from __future__ import annotations

import dataclasses

import numpy as np

from particles.brownian import estimators

__all__ = ["Comparison", "compare_density"]


@dataclasses.dataclass
class Comparison:
    """Per-cell particle density, its standard error, the continuum density (both normalised to the
    number of particles per realization), the z-scores and summary statistics over cells with data.

    ``chi2_per_dof`` is ``mean(z^2)`` over cells with a finite standard error (1 for agreement within
    statistics; discretisation error of the continuum shows up as a larger value); ``max_abs_z`` its worst cell.
    """

    particles: np.ndarray
    standard_error: np.ndarray
    continuum: np.ndarray
    z: np.ndarray
    chi2_per_dof: float
    max_abs_z: float
    cells: int


def compare_density(field, positions, orientations, names=("x", "y", "theta"), plane=(0.0, 0.0, 1.0),
                    marginal: tuple[int, ...] = (), min_counts: float = 25.0) -> Comparison:
    """Compare a continuum density ``field`` (py-pde ScalarField on a Cartesian grid over ``names``,
    normalised to unit mass) with an ensemble of M realizations of N particles binned on the same cells.

    Args:
        marginal: grid axes to sum over before comparing (e.g. ``(2,)`` for the (x, y) density).
        min_counts: cells whose expected particle count is below this are left out (Gaussian errors).
    """
    grid = field.grid
    keep = [a for a in range(grid.num_axes) if a not in marginal]
    edges = estimators.edges_from_grid(grid)
    pos = np.asarray(positions, float)
    m, n_per = pos.shape[:2]
    c_p, se = estimators.density(pos, orientations, [edges[a] for a in keep], names=[names[a] for a in keep],
                                 plane=plane)
    vol = np.asarray(grid.discretization, float)
    cont = field.data * n_per
    if marginal:
        cont = cont.sum(axis=tuple(marginal)) * float(np.prod(vol[list(marginal)]))
    expected = cont * float(np.prod(vol[keep])) * m  # particles per cell over the ensemble
    ok = (se > 0) & (expected >= min_counts)
    z = np.full(c_p.shape, np.nan)
    z[ok] = (c_p[ok] - cont[ok]) / se[ok]
    return Comparison(c_p, se, cont, z, float(np.mean(z[ok] ** 2)) if ok.any() else np.nan,
                      float(np.max(np.abs(z[ok]))) if ok.any() else np.nan, int(ok.sum()))
