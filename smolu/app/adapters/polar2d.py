"""Adapter of :class:`smolu.models.polar2d.Polar2D`: the (rho, m) moment model of 2D active Brownian particles on
(x, y).

Study: the physics of model ``abp2d`` without soft walls (``[physics.trap]``, ``[physics.gravity]``, a constant
force (2,), a constant torque, ``omega``); grid ``x``, ``y``, ``periodic`` (2,), ``shape = (nx, ny)``; solvers
``steady`` and ``euler``; the central scheme only. Summary: ``<r^2>`` and ``<r.p>`` in a trap against the exact
closed hierarchy (exact for this model too: neither involves the nematic tensor its closure sets to zero; ``<x^4>``
does, and is reported without a reference). Particles: the ensembles of model ``abp2d`` (the same particles);
compared per cell on rho(x, y) and its marginals, and by moments (the model has no orientation cells).
"""

from __future__ import annotations

from ..schema import NotAvailableError
from .abp2d import ABP2DAdapter
from .base import Adapter, exact_moments_line

__all__ = ["Polar2DAdapter"]


class Polar2DAdapter(ABP2DAdapter, model="polar2d"):
    doc = "(x, y): density rho and polarisation m, closure Q = 0"
    tables = frozenset({"trap", "gravity"})
    shape_doc = "(nx, ny)"
    shape_length = 2
    keys = {k: v for k, v in ABP2DAdapter.keys.items() if k != "physics.walls.torque"}
    solvers = ("steady", "euler")
    density_names = ("x", "y")

    def initial_state(self, study, grid):
        """Uniform, or a gaussian of ``width`` about the trap centre (or the grid centre); m = 0."""
        ini = study["numerics"]["initial"]
        model = self.build_model(study)
        if ini["kind"] == "uniform":
            return model.initial_state(grid, "uniform")
        _, centre = self.trap(study)
        return model.initial_state(grid, "gaussian", centre=centre, width=ini["width"])

    def summary(self, study, eq, field, vals, lines):
        mo = eq.moments(field, self._centre(study))
        vals.update({k: mo[k] for k in ("mass", "r2", "x2", "y2", "x4", "r_dot_p")}, polar=list(mo["polar"]))
        lines.append(f"mass {mo['mass']:.12g}; <r^2> = {mo['r2']:.5g}, <x^4> = {mo['x4']:.5g} (closure Q = 0), "
                     f"<r.p> = {mo['r_dot_p']:.5g}, <p> = ({mo['polar'][0]:.3g}, {mo['polar'][1]:.3g})")
        want = self.exact_trap_moments(study)
        if want is not None:
            lines.append(exact_moments_line(vals, mo, want, ("r2", "r_dot_p")))

    def plot_continuum(self, study, times, fields, when):
        import numpy as np

        from .. import plots as P

        model = self.build_model(study)
        field = fields[-1]
        g = field.grid
        of = model.order_fields(field)
        rho, pol = of["density"].data, of["polarisation"].data
        (x0, x1), (y0, y1) = g.axes_bounds
        fig, ax = P.subplots(1, 3, figsize=(15, 4.6))
        P.density_map(ax[0], rho, [x0, x1, y0, y1], title=f"rho(x, y), {when}")
        P.density_map(ax[1], np.hypot(pol[0], pol[1]), [x0, x1, y0, y1], title="|m(x, y)|", cmap="viridis")
        step = max(1, g.shape[0] // 16)
        xc, yc = g.axes_coords
        ax[1].quiver(xc[::step], yc[::step], pol[0][::step, ::step].T, pol[1][::step, ::step].T, color="w")
        P.profile(ax[2], yc, rho.sum(axis=0) * g.discretization[0] / (x1 - x0), xlabel="y / b",
                  ylabel="rho(y) (x-averaged)", title="profile along y")
        out = [("continuum.png", fig)]
        if len(times) > 1:
            out.append(("continuum_moments.png", self._moment_figure(study, model, times, fields)))
        return out

    def movie_map(self, field):
        return field.data[0]  # rho(x, y)

    def compare(self, study, field, state, min_counts, error=None):
        """The particles' rho(x, y), rho(x) and rho(y) against the model's density (its first component), with the
        continuum's per-cell Richardson error of that component (no orientation cells: the model has none)."""
        import math

        import pde

        from ...compare.density import compare_density
        from .abp2d import _cmp_arrays

        rho = pde.ScalarField(field.grid, field.data[0])
        err = None if error is None else error[0]
        groups, lines, vals = {}, [], {}
        for name, marg, label in (("xy", (), "rho(x, y)"), ("x", (1,), "rho(x)"), ("y", (0,), "rho(y)")):
            c = compare_density(rho, state.positions, state.orientations, names=("x", "y"), marginal=marg,
                                min_counts=min_counts, continuum_error=err)
            groups[name] = (_cmp_arrays(c), {"marginal": list(marg), "chi2_per_dof": c.chi2_per_dof,
                                             "max_abs_z": c.max_abs_z, "cells": c.cells})
            vals[name] = {"chi2_per_dof": c.chi2_per_dof, "max_abs_z": c.max_abs_z, "cells": c.cells, "dof": c.dof,
                          "pooled_z": c.pooled_z}
            lines.append(f"{label}: chi2/dof = {c.chi2_per_dof:.3f} over {c.dof} terms (1 +- "
                         f"{math.sqrt(2 / max(c.dof, 1)):.3f} for agreement), max |z| = {c.max_abs_z:.2f}")
        return groups, lines, vals

    def plot_compare(self, study, folder, grid):
        return []

    hydro_compare_kwargs = Adapter.hydro_compare_kwargs  # no hydrodynamic closure in this model

    def particle_fields(self, study):
        if study["physics"]["gravity"] is not None:
            raise NotAvailableError(f"particle ensembles of 2D sedimentation (model {self.name!r} with gravity) are "
                                    "not available yet; use model 'height3d'")
        return super().particle_fields(study)
