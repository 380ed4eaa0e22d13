"""Adapter of :class:`smolu.models.harmonic3d.ABPHarmonic3D`: 3D ABPs on (x, y, z) with the orientation in real
spherical harmonics up to order ``numerics.L``.

Study: ``[physics.trap]`` (centre (3,)), ``[physics.gravity]`` (along -z), ``[physics.bottom_heavy]``; grid ``x``,
``y``, ``z``, ``periodic`` (3,), ``shape = (nx, ny, nz)``; the steady solver. Summary: moments, against the exact
stationary trap moments (:func:`particles.exact.trap_moments`, d = 3) for a trap alone (the Galerkin truncation
at L and the grid set the error).
"""

from __future__ import annotations

import numpy as np

from .base import Adapter, exact_moments_line, field_sum
from ..schema import key

__all__ = ["Harmonic3DAdapter"]


class Harmonic3DAdapter(Adapter, model="harmonic3d"):
    doc = "(x, y, z, spherical harmonics of p up to order L)"
    tables = frozenset({"trap", "gravity", "bottom_heavy"})
    grid_keys = ("x", "y", "z")
    shape_doc = "(nx, ny, nz)"
    shape_length = 3
    keys = {"physics.trap.centre": {"length": 3, "doc": "3"},
            "numerics.grid.x": {}, "numerics.grid.y": {}, "numerics.grid.z": {},
            "numerics.grid.periodic": {"length": 3, "default": [False, False, False]}}
    new_keys = {"numerics.L": key("int", "truncation order L of the expansion of the orientation in spherical "
                                         "harmonics ((L+1)^2 coefficient fields)", 2, ge=1)}

    def fields(self, study):
        from particles import fields as F

        ph = study["physics"]
        k, centre = self.trap(study)
        return field_sum([F.HarmonicTraps(k, list(centre or (0.0, 0.0, 0.0))) if k else None,
                          F.Gravity(ph["gravity"]["weight"]) if ph["gravity"] else None,
                          F.BottomHeavy(ph["bottom_heavy"]["T0"]) if ph["bottom_heavy"] else None])

    def model_kwargs(self, study):
        return {"L": study["numerics"]["L"]}

    def _centre(self, study):
        _, centre = self.trap(study)
        return tuple(centre or (0.0, 0.0, 0.0))

    def exact_trap_moments(self, study):
        from particles import exact

        ph = study["physics"]
        if not ph["trap"] or ph["gravity"] or ph["bottom_heavy"] or any(study["numerics"]["grid"]["periodic"]):
            return None
        d_t, d_r, mu_t = self.diffusivities(study)
        return exact.trap_moments(3, d_t, d_r, ph["v0"], mu_t * ph["trap"]["stiffness"])

    def summary(self, study, eq, field, vals, lines):
        mo = eq.moments(field, self._centre(study))
        vals.update({k: mo[k] for k in ("mass", "x2", "y2", "z2", "r2", "x4", "r4", "r_dot_p")},
                    polar=[float(v) for v in mo["polar"]], L=eq.L)
        lines.append(f"L = {eq.L}: mass {mo['mass']:.12g}; <r^2> = {mo['r2']:.5g}, <r^4> = {mo['r4']:.5g}, "
                     f"<r.p> = {mo['r_dot_p']:.5g}, <p> = ({', '.join(f'{v:.3g}' for v in mo['polar'])})")
        want = self.exact_trap_moments(study)
        if want is not None:
            lines.append(exact_moments_line(vals, mo, want, ("r2", "r4", "r_dot_p")))

    def plot_continuum(self, study, times, fields, when):
        from .. import plots as P

        state = fields[-1]
        g = state.grid
        of = self.build_model(study).order_fields(state)
        rho, pol = of["density"].data, of["polarisation"].data
        h = g.discretization
        (x0, x1), _, (z0, z1) = g.axes_bounds
        fig, ax = P.subplots(1, 3, figsize=(15, 4.4))
        P.density_map(ax[0], rho.sum(axis=1) * h[1], [x0, x1, z0, z1], title=f"rho(x, z) (y-integrated), {when}",
                      xlabel="x / b", ylabel="z / b")
        for a, name in enumerate("xyz"):
            other = tuple(b for b in range(3) if b != a)
            P.profile(ax[1], g.axes_coords[a], rho.sum(axis=other) * float(np.prod([h[b] for b in other])),
                      xlabel="position / b", ylabel="marginal density", title="marginals along x, y, z")
        ax[1].legend(["x", "y", "z"])
        with np.errstate(invalid="ignore", divide="ignore"):
            pz = np.where(rho.sum(axis=(0, 1)) != 0, pol[2].sum(axis=(0, 1)) / rho.sum(axis=(0, 1)), np.nan)
        P.profile(ax[2], g.axes_coords[2], pz, xlabel="z / b", ylabel="<p_z>(z)", title="polar order along z")
        return [("continuum.png", fig)]

    def movie_map(self, field):
        return np.asarray(field.data)[0].sum(axis=1)
