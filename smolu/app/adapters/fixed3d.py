"""Adapter of :class:`smolu.models.fixed3d.ABPFixed3D`: active spheres with a fixed orientation on (x, y, z).

Study: ``physics.orientation`` (3,), ``[physics.trap]`` (centre (3,)), ``[physics.gravity]``; grid ``x``, ``y``,
``z``, ``periodic`` (3,), ``shape = (nx, ny, nz)``. Summary: the shifted gaussian of a trap, the sedimentation
length ``D_T/(mu_T w - v0 p_z)``. No particle ensemble (the orientation is fixed only in the limit T0 -> inf).
"""

from __future__ import annotations

import numpy as np

from .base import Adapter, field_sum, tail_fit
from ..schema import NotAvailableError

__all__ = ["Fixed3DAdapter"]


class Fixed3DAdapter(Adapter, model="fixed3d"):
    doc = "(x, y, z, fixed p)"
    tables = frozenset({"trap", "gravity"})
    grid_keys = ("x", "y", "z")
    shape_doc = "(nx, ny, nz)"
    shape_length = 3
    keys = {"physics.orientation": {"length": 3}, "physics.trap.centre": {"length": 3, "doc": "3"},
            "numerics.grid.x": {}, "numerics.grid.y": {}, "numerics.grid.z": {},
            "numerics.grid.periodic": {"length": 3, "default": [False, False, False]}}

    def rules(self, data, errors):
        super().rules(data, errors)
        ph = data["physics"]
        if ph.get("orientation") is not None and not any(ph["orientation"]):
            errors.append("physics.orientation must be a non-zero vector")

    def wall_edges(self, study):
        """Under gravity (along -z) the bottom of the grid is the wall the particles sediment onto."""
        return {(2, "low")} if study["physics"]["gravity"] else set()

    def fields(self, study):
        from particles import fields as F

        k, centre = self.trap(study)
        return field_sum([F.HarmonicTraps(k, list(centre or (0.0, 0.0, 0.0))) if k else None,
                          F.Gravity(self.weight(study)) if self.weight(study) else None])

    def model_kwargs(self, study):
        return {"orientation": tuple(study["physics"]["orientation"])}

    def summary(self, study, eq, field, vals, lines):
        ph = study["physics"]
        g = field.grid
        d_t, _, mu_t = self.diffusivities(study)
        v0 = ph["v0"]
        trap = ph["trap"]
        weight = self.weight(study)
        mean, var = eq.mean_and_variance(field)
        vals.update(mean=mean.tolist(), variance=var.tolist())
        lines.append(f"<R> = ({', '.join(f'{v:.5g}' for v in mean)}), variances ({', '.join(f'{v:.5g}' for v in var)})")
        if trap and not weight and not any(g.periodic):
            kappa = mu_t * trap["stiffness"]
            c = np.asarray(trap["centre"] or (0.0, 0.0, 0.0))
            want_mean = c + v0 * eq.p / kappa
            vals.update(exact_mean=want_mean.tolist(), exact_variance=d_t / kappa)
            lines.append(f"exact (shifted gaussian): <R> = ({', '.join(f'{v:.5g}' for v in want_mean)}), variance "
                         f"D_T/kappa = {d_t / kappa:.5g}")
        if weight and not trap and not g.periodic[2]:
            rate = mu_t * weight - v0 * eq.p[2]
            if rate > 0:
                lam = d_t / rate
                rho = field.data.sum(axis=(0, 1))
                decay, _ = tail_fit(g.axes_coords[2], rho, g.axes_bounds[2][0], lam, (0.5, 4.0))
                vals["exact_decay_length"] = lam
                if decay is not None:
                    vals.update(decay_length=decay, rel_error_decay_length=decay / lam - 1)
                    lines.append(f"sedimentation: decay length {decay:.5g} vs exact D_T/(v_s - v0 p_z) = {lam:.5g} "
                                 f"(rel. error {decay / lam - 1:+.2e})")

    def plot_continuum(self, study, times, fields, when):
        from .. import plots as P

        field = fields[-1]
        g = field.grid
        fig, ax = P.subplots(1, 3, figsize=(15, 4.2))
        for a, (name, coords) in enumerate(zip("xyz", g.axes_coords)):
            other = tuple(b for b in range(3) if b != a)
            marg = field.data.sum(axis=other) * float(np.prod([g.discretization[b] for b in other]))
            P.profile(ax[a], coords, marg, xlabel=f"{name} / b", ylabel=f"c({name})", title=f"marginal along {name}")
        return [("continuum.png", fig)]

    def particle_fields(self, study):
        raise NotAvailableError(f"particle ensembles of model {self.name!r} are not available (the orientation is "
                                "held fixed only in the continuum limit T0 -> inf)")

    def ensemble_centre(self, study):
        t = study["physics"]["trap"]
        return t["centre"] if t and t["centre"] else [0.0, 0.0, 0.0]
