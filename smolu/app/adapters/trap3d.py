"""Adapter of :class:`smolu.models.trap3d.ABPTrap3D`: 3D ABPs in an isotropic harmonic trap in the reduced
variables (r, R_hat.p).

Study: ``[physics.trap]`` (required; centred at the origin), grid ``r_max``, ``shape = (nr, nu)``. Summary:
moments against the exact closed hierarchy. Particles: 3D in the same trap (moments, radial density).
"""

from __future__ import annotations

import numpy as np

from .base import Adapter

__all__ = ["Trap3DAdapter"]


class Trap3DAdapter(Adapter, model="trap3d"):
    doc = "(r, R_hat.p)"
    tables = frozenset({"trap"})
    required_tables = {"trap": "stiffness > 0"}
    grid_keys = ("r_max",)
    shape_doc = "(nr, nu)"
    shape_length = 2
    keys = {"numerics.grid.r_max": {}}
    density_names = ("r",)

    def bounds(self, study):
        return [(0.0, study["numerics"]["grid"]["r_max"])]

    def wall_edges(self, study):
        """r = 0 is the trap centre, not a box edge."""
        return {(0, "low")}

    def fields(self, study):
        from particles import fields as F

        return F.HarmonicTraps(self.trap(study)[0])

    def exact_trap_moments(self, study):
        from particles import exact

        ph = study["physics"]
        if not ph["trap"]:
            return None
        d_t, d_r, mu_t = self.diffusivities(study)
        return exact.trap_moments(3, d_t, d_r, ph["v0"], mu_t * ph["trap"]["stiffness"])

    def summary(self, study, eq, field, vals, lines):
        mo = eq.moments(field)
        vals.update(mo)
        want = self.exact_trap_moments(study)
        for k in ("r2", "r4", "r_dot_p"):
            vals[f"exact_{k}"] = want[k]
            vals[f"rel_error_{k}"] = mo[k] / want[k] - 1 if want[k] else mo[k]
        lines.append(f"mass {mo['mass']:.12g}; <r^2> = {mo['r2']:.5g} vs exact {want['r2']:.5g} (rel. error "
                     f"{vals['rel_error_r2']:+.2e}); <r^4> = {mo['r4']:.5g} vs {want['r4']:.5g} "
                     f"({vals['rel_error_r4']:+.2e}); <r.p> = {mo['r_dot_p']:.5g} vs {want['r_dot_p']:.5g}")

    def plot_continuum(self, study, times, fields, when):
        from .. import plots as P

        field = fields[-1]
        g = field.grid
        r, u = g.axes_coords
        (r0, r1), (u0, u1) = g.axes_bounds
        rho_r = field.data.sum(axis=1) * g.discretization[1]
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_u = np.where(rho_r > 0, (field.data @ u) * g.discretization[1] / rho_r, np.nan)
        fig, ax = P.subplots(1, 3, figsize=(15, 4.4))
        P.density_map(ax[0], field.data, [r0, r1, u0, u1], title="rho(r, R_hat.p)", xlabel="r / b",
                      ylabel="R_hat . p")
        P.profile(ax[1], r, rho_r, xlabel="r / b", ylabel="rho(r) (per unit r)", title="radial density")
        P.profile(ax[2], r, mean_u, xlabel="r / b", ylabel="<R_hat.p>(r)", title="radial polar order")
        return [("continuum.png", fig)]

    def check_compare(self, study):
        pass  # moments only: the (r, R_hat.p) cells are not binned per cell

    def compare(self, study, field, state, min_counts, error=None):
        return {}, [], {}

    def particle_fields(self, study):
        from particles import fields as F

        k, _ = self.trap(study)
        return F.HarmonicTraps(k), None
