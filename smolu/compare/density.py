"""Particle vs continuum: bin an ensemble on the cells of a continuum solution and compare them with
the ensemble's standard errors."""

from __future__ import annotations

import dataclasses

import numpy as np

from particles.brownian import estimators

__all__ = ["Comparison", "compare_density", "cell_averages"]


@dataclasses.dataclass
class Comparison:
    """Per-cell particle density, its standard error, the continuum density (both normalised to the
    number of particles per realization), the z-scores and summary statistics over cells with data.

    ``chi2_per_dof`` is ``mean(z^2)`` over the compared cells and the pooled bin (1 for agreement within
    statistics; discretisation error of the continuum shows up as a larger value); ``max_abs_z`` its worst term.
    The cells whose expected count is below ``min_counts`` are not dropped but pooled into one bin
    (``pooled_z``: observed minus expected particles over all of them, in Poisson standard deviations of the
    expectation; NaN when they expect less than one particle), so a disagreement in a low-density tail shows.
    ``cells`` counts the cells compared one by one, ``dof`` the terms of ``chi2_per_dof`` (the cells and the pooled
    bin where it expects at least one particle).
    """

    particles: np.ndarray
    standard_error: np.ndarray
    continuum: np.ndarray
    z: np.ndarray
    chi2_per_dof: float
    max_abs_z: float
    cells: int
    pooled_z: float = float("nan")
    pooled_expected: float = 0.0
    dof: int = 0


def cell_averages(data, grid) -> np.ndarray:
    """Cell averages ``c + sum_a (h_a^2/24) d^2c/dx_a^2`` of point values ``data`` at the cell centres of ``grid`` (the
    finite-volume solutions are point values to O(h^2): measured on a passive trap, their Richardson error estimate
    matches the error against the exact point values to 4 %, against the cell averages only to 33 %), with central
    second differences (one-sided at the edges of a non-periodic axis, wrapped on a periodic one)."""
    c = np.asarray(data, float)
    out = c.copy()
    for a, h in enumerate(grid.discretization):
        n = c.shape[a]
        if n < 3:
            continue
        if grid.periodic[a]:
            d2 = np.roll(c, -1, axis=a) - 2 * c + np.roll(c, 1, axis=a)
        else:
            d2 = np.empty_like(c)
            inner = [slice(None)] * c.ndim
            inner[a] = slice(1, -1)
            d2[tuple(inner)] = (np.take(c, np.arange(2, n), axis=a) - 2 * np.take(c, np.arange(1, n - 1), axis=a)
                                + np.take(c, np.arange(0, n - 2), axis=a))
            for edge, src in ((0, 1), (n - 1, n - 2)):
                idx_e = [slice(None)] * c.ndim
                idx_e[a] = edge
                idx_s = [slice(None)] * c.ndim
                idx_s[a] = src
                d2[tuple(idx_e)] = d2[tuple(idx_s)]
        out += d2 / 24.0  # (h^2/24) c'' with c'' = d2 / h^2
    return out


def compare_density(field, positions, orientations, names=("x", "y", "theta"), plane=(0.0, 0.0, 1.0),
                    marginal: tuple[int, ...] = (), min_counts: float = 25.0, continuum_error=None,
                    point_values: bool = True) -> Comparison:
    """Compare a continuum density ``field`` (py-pde ScalarField on a Cartesian grid over ``names``,
    normalised to unit mass) with an ensemble of M realizations of N particles binned on the same cells.

    Args:
        marginal: grid axes to sum over before comparing (e.g. ``(2,)`` for the (x, y) density).
        min_counts: cells whose expected particle count is below this are pooled into one bin (Gaussian errors
            per cell above it, Poisson for the pool).
        continuum_error: the continuum's signed error per cell (shape of ``field.data``, e.g. the Richardson estimate
            :func:`smolu.app.trust.error_field`), summed over the marginalised axes and added in quadrature to the
            particles' standard error: ``z = (c_p - c) / sqrt(SE^2 + err^2)``.
        point_values: the continuum's values are point values at the cell centres (finite volumes): they are turned
            into cell averages (:func:`cell_averages`), which is what the particles' histogram estimates.
    """
    grid = field.grid
    keep = [a for a in range(grid.num_axes) if a not in marginal]
    edges = estimators.edges_from_grid(grid)
    pos = np.asarray(positions, float)
    m, n_per = pos.shape[:2]
    c_p, se = estimators.density(pos, orientations, [edges[a] for a in keep], names=[names[a] for a in keep],
                                 plane=plane)
    vol = np.asarray(grid.discretization, float)
    cont = (cell_averages(field.data, grid) if point_values else np.asarray(field.data, float)) * n_per
    if marginal:
        cont = cont.sum(axis=tuple(marginal)) * float(np.prod(vol[list(marginal)]))
    err = np.zeros_like(cont)
    if continuum_error is not None:
        err = np.asarray(continuum_error, float) * n_per
        if err.shape != field.data.shape:
            raise ValueError(f"continuum_error must have the shape of field.data {field.data.shape}, got {err.shape}")
        if marginal:
            err = err.sum(axis=tuple(marginal)) * float(np.prod(vol[list(marginal)]))
    expected = cont * float(np.prod(vol[keep])) * m  # particles per cell over the ensemble
    ok = (se > 0) & (expected >= min_counts)
    z = np.full(c_p.shape, np.nan)
    z[ok] = (c_p[ok] - cont[ok]) / np.sqrt(se[ok] ** 2 + err[ok] ** 2)
    cell_volume = float(np.prod(vol[keep]))
    pool = ~ok
    pooled_expected = float(expected[pool].sum())
    pooled_z = np.nan
    if pooled_expected >= 1.0:
        observed = float(c_p[pool].sum()) * cell_volume * m
        err_pool = float(err[pool].sum()) * cell_volume * m
        pooled_z = (observed - pooled_expected) / np.sqrt(pooled_expected + err_pool**2)
    terms = np.concatenate([z[ok], [pooled_z] if np.isfinite(pooled_z) else []])
    return Comparison(c_p, se, cont, z, float(np.mean(terms**2)) if terms.size else np.nan,
                      float(np.max(np.abs(terms))) if terms.size else np.nan, int(ok.sum()), float(pooled_z),
                      pooled_expected, int(terms.size))
