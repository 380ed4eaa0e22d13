"""Adapter of :class:`smolu.models.dipoles3d.ConfinedDipoles3D`: N active dipoles with a fixed orientation in a
spherical confinement, with the pair closure of ``[closure]`` (section `sec:Active-pressure`).

Study: ``[physics.confinement]`` (required: ``radius`` R, ``strength``, ``form``, ``r_max``, ``centre``),
``physics.geometry`` (unbounded or a plane boundary z = 0 below the grid: mu(z), the lone swimmer's image
propulsion and the image pair kernels, mean field only), ``physics.orientation``
(3,), ``[physics.gravity]``, ``[physics.slip]`` (V2s, ... through the hydrodynamic closure), ``[closure]``
(``name``, ``n_particles`` N: the mass of the density); closed grid ``x``, ``y``, ``z``,
``shape = (nx, ny, nz)``; the steady solver (Anderson fixed point). Summary: the second moments and the
anisotropy ``<z^2>/<x^2>`` (1 for an isotropic cloud; below 1 oblate, above prolate).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .base import Adapter, field_sum
from ..schema import INF, REQUIRED, NotAvailableError, key

__all__ = ["Dipoles3DAdapter"]


class Dipoles3DAdapter(Adapter, model="dipoles3d"):
    #: the continuum's pair term takes any registered closure (closure.name, closure.plugin)
    continuum_closures = True
    doc = "(x, y, z, fixed p, N confined dipoles with a pair closure)"
    tables = frozenset({"gravity", "confinement", "slip"})
    required_tables = {"confinement": "radius > 0, strength > 0"}
    grid_keys = ("x", "y", "z")
    shape_doc = "(nx, ny, nz)"
    shape_length = 3
    keys = {"physics.orientation": {"length": 3}, "numerics.grid.x": {}, "numerics.grid.y": {},
            "numerics.grid.z": {}}
    new_tables = ("physics.confinement",)
    new_keys = {
        "physics.confinement.radius": key("float", "radius R of the spherical confinement [length]", REQUIRED,
                                          gt=0, lt=INF),
        "physics.confinement.strength": key("float", "strength k_c of the confinement (smooth: U = (k_c/2)(r - R)^2 "
                                                     "for r > R [force/length]; paper: k_c exp(1/(R - r))/(R_max - r))",
                                            REQUIRED, gt=0, lt=INF),
        "physics.confinement.form": key("str", "smooth or paper (the printed potential, diverging at r_max)",
                                        "smooth", choices=("smooth", "paper")),
        "physics.confinement.r_max": key("float", "outer radius R_max > R of the paper's form [length]", None, gt=0,
                                         lt=INF),
        "physics.confinement.centre": key("floats", "centre of the confining sphere [length]; above a plane boundary "
                                                    "(physics.geometry) it must lie above it", [0.0, 0.0, 0.0],
                                          gt=-INF, lt=INF, length=3),
    }

    def rules(self, data, errors):
        ph = data["physics"]
        conf = ph.get("confinement")
        if conf is not None and conf.get("form") == "paper" and conf.get("r_max") is None:
            errors.append("physics.confinement.form = 'paper' needs physics.confinement.r_max > radius")
        slip = ph.get("slip")
        if slip is not None and any(slip.values()) and data["closure"]["name"] == "ideal":
            errors.append(f"[physics.slip] modes of model {self.name!r} act through the pair closure: set "
                          "closure.name = \"mean_field\" or remove them")
        if ph.get("orientation") is not None and not any(ph["orientation"]):
            errors.append("physics.orientation must be a non-zero vector")
        z = data["numerics"]["grid"].get("z")
        if ph.get("geometry", "unbounded") != "unbounded" and z is not None and z[0] < ph["radius"]:
            errors.append(f"numerics.grid.z[0] = {z[0]!r} is below the sphere radius: above a plane boundary "
                          f"(physics.geometry = {ph['geometry']!r}) the grid must start at z >= physics.radius = "
                          f"{ph['radius']!r}")

    #: the summary values whose discretisation error is estimated (smolu.trust.richardson)
    accuracy_keys = ("anisotropy", "x2", "z2")

    def wall_edges(self, study):
        """Above a plane boundary the bottom of the z grid is sphere-wall contact (z = b), not a box edge."""
        return {(2, "low")} if study["physics"]["geometry"] != "unbounded" else set()

    def trust_lengths(self, study):
        """The base lengths and the width ``sqrt(kT/k_c)`` of the confinement's soft edge."""
        out = super().trust_lengths(study)
        conf = study["physics"]["confinement"]
        if conf is not None:
            out["confinement_width"] = float(np.sqrt(study["physics"]["kT"] / conf["strength"]))
        return out

    def run_closure_test(self, study, folder, grid, *, quiet: bool = False) -> dict:
        """``smolu closure-test``: N = ``closure.n_particles`` dipoles with full RPY hydrodynamics and the 2s pair flows
        (``closure.realizations``, ``steps``, ``dt``, ``sample_every``, ``samples``, ``seed``) against the continuum
        with the mean field and with the particles' own g(r) and g(r, cos)
        (:func:`smolu.compare.dipoles.compare_confined_dipoles`): the anisotropy and the active pressure; hydro.h5,
        summary section ``hydrodynamics``. Bulk fluid and p = z only."""
        from ...compare.dipoles import compare_confined_dipoles

        ph = study["physics"]
        if ph["geometry"] != "unbounded" or list(ph["orientation"]) != [0.0, 0.0, 1.0] or ph["gravity"]:
            raise NotAvailableError("closure-test of model 'dipoles3d' needs physics.geometry = \"unbounded\", "
                                    "physics.orientation = [0, 0, 1] and no gravity (the particles' integrator)")
        cl = study["closure"]
        res = compare_confined_dipoles(study.geometry, kT=ph["kT"], confinement=self.confinement(study),
                                       n_particles=cl["n_particles"], V2s=(ph["slip"] or {}).get("V2s", 0.0), grid=grid,
                                       realizations=cl["realizations"], steps=cl["steps"], dt=cl["dt"],
                                       sample_every=cl["sample_every"], samples=cl["samples"], seed=cl["seed"])
        values = {"anisotropy_particles": [res.anisotropy_particles, res.anisotropy_particles_se],
                  "anisotropy_mean_field": res.anisotropy_continuum, **{f"anisotropy_{k}": v for k, v in
                                                                        res.anisotropy_closures.items()},
                  "pressure_radius": res.pressure_radius, "realizations": cl["realizations"],
                  "n_particles": cl["n_particles"]}
        arrays = {"theta": res.theta, "pressure_particles": res.pressure_particles,
                  "pressure_particles_se": res.pressure_particles_se, "pressure_continuum": res.pressure_continuum}
        folder.write_h5("hydro.h5", {"dipoles": (arrays, values)})
        folder.update_summary("hydrodynamics", [f"closure test: N = {cl['n_particles']} dipoles x "
                                                f"{cl['realizations']} realizations with RPY and 2s pair flows",
                                                *res.lines()], values)
        return values

    def confinement(self, study):
        from particles.fields import SphericalConfinement

        c = study["physics"]["confinement"]
        return SphericalConfinement(c["radius"], c["strength"], r_max=c["r_max"], form=c["form"],
                                    centre=c["centre"] or (0.0, 0.0, 0.0))

    def fields(self, study):
        from particles import fields as F

        w = self.weight(study)
        return field_sum([self.confinement(study), F.Gravity(w) if w else None])

    def model_kwargs(self, study):
        from closures import registry

        cl = study["closure"]
        closure = None
        if cl["name"] != "ideal":
            cls = registry.closure_class(cl["name"])
            takes_n = "n_particles" in {f.name for f in dataclasses.fields(cls)}  # every Closure is a dataclass
            closure = registry.get(cl["name"], **({"n_particles": cl["n_particles"]} if takes_n else {}))
        slip = {k: v for k, v in (study["physics"]["slip"] or {}).items() if v} or None
        return {"closure": closure, "slip": slip, "orientation": tuple(study["physics"]["orientation"])}

    def solve_steady(self, study, model, grid):
        return model.steady_state(grid, mass=float(study["closure"]["n_particles"]))

    def summary(self, study, eq, field, vals, lines):
        mo = eq.moments(field)
        info = getattr(eq, "solver_info", None) or {}
        vals.update(mass=mo["mass"], mean=[mo[f"mean_{q}"] for q in "xyz"], x2=mo["x2"], y2=mo["y2"], z2=mo["z2"],
                    anisotropy=mo["anisotropy"], iterations=int(info.get("iterations", getattr(field, "iterations", 0))))
        slip = {k: v for k, v in (study["physics"]["slip"] or {}).items() if v}
        lines.append(f"N = {mo['mass']:.12g} particles, closure {study['closure']['name']}, slip "
                     f"{', '.join(f'{k} = {v:g}' for k, v in slip.items()) or 'none'}: <x^2> = {mo['x2']:.5g}, "
                     f"<y^2> = {mo['y2']:.5g}, <z^2> = {mo['z2']:.5g}, anisotropy <z^2>/<x^2> = "
                     f"{mo['anisotropy']:.5f} ({vals['iterations']} fixed-point iterations)")

    def plot_continuum(self, study, times, fields, when):
        from .. import plots as P

        field = fields[-1]
        g = field.grid
        h = g.discretization
        (x0, x1), _, (z0, z1) = g.axes_bounds
        fig, ax = P.subplots(1, 2, figsize=(10, 4.4))
        P.density_map(ax[0], field.data.sum(axis=1) * h[1], [x0, x1, z0, z1],
                      title=f"rho(x, z) (y-integrated), {when}", xlabel="x / b", ylabel="z / b")
        for a in range(3):
            other = tuple(b for b in range(3) if b != a)
            P.profile(ax[1], g.axes_coords[a], field.data.sum(axis=other) * float(np.prod([h[b] for b in other])),
                      xlabel="position / b", ylabel="marginal density", title="marginals along x, y, z")
        ax[1].legend(["x", "y", "z"])
        return [("continuum.png", fig)]
