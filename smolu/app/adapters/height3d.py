"""Adapter of :class:`smolu.models.height3d.ABPHeight3D`: 3D ABPs sedimenting onto a wall, c(z, cos theta).

Study: ``[physics.gravity]``, ``[physics.bottom_heavy]``; grid ``z``, ``shape = (nz, nu)``. Summary: the tail
against the exact 3D (Legendre) condition. Particles: 3D, the continuum's hard wall replaced by a stiff soft
wall (``ensemble.wall_stiffness``), heights drawn from the barometric law; compared on (z, cos theta).

``physics.geometry`` = a plane boundary (wall, free_surface, interface): the continuum takes the one-body
mobilities and the lone-swimmer propulsion at each height (``[physics.slip]`` then acts in the continuum: the
image of its own flow turns and moves a swimmer); the grid must start at ``z >= physics.radius``. Summary: the
mobilities at the grid ends, the passive spheres of the same grid against the Boltzmann law (exact whatever
mu(z)), and the active ones against the same swimmers in the bulk fluid (the boundary's effect).

Particles on a plane boundary (``[ensemble]``, the ideal kind: the one-body mobility mu(R) of each sphere at its
height, its ``kT div mu`` Ito drift and the motion of each lone swimmer from its slip, ``[physics.slip]``
included): the two sides carry the SAME fields, a steric ``[physics.walls]`` along z (``SoftWalls(axis=2)``,
``low`` a little above ``b`` and with ``k (low - z0)^2 / 2 >= 20 kT``, so that no centre reaches the grid start
``z0 >= b`` or the boundary; without gravity also ``high`` below the grid top), and no extra wall. Compared on
(z, cos theta) cells (every cell: there is no hard-vs-soft wall layer), on the rho(z) marginal, and in the
near-wall layer ``z < compare.near_wall`` (default ``walls.low + b``): the fraction of particles in it and the
orientation there (``<u>``, ``<u^2>``, the u histogram), with standard errors.
"""

from __future__ import annotations

import math

import numpy as np

from ..schema import INF, key
from .base import Adapter, field_sum, tail_fit

__all__ = ["Height3DAdapter"]


class Height3DAdapter(Adapter, model="height3d"):
    doc = "(z, cos theta)"
    tables = frozenset({"gravity", "bottom_heavy", "walls"})
    grid_keys = ("z",)
    shape_doc = "(nz, nu)"
    shape_length = 2
    keys = {"numerics.grid.z": {}, "ensemble.wall_stiffness": {}}
    density_names = ("z", "cos")
    series_keys = (("z", "<z>"), ("p_z", "<p_z>"))
    compare_moments = (("mean_height", "z"), ("mean_polar", "p_z"))
    log_density = True
    new_keys = {"compare.near_wall": key("float", "height below which the near-wall layer of a plane boundary is "
                                                  "compared: its fraction of particles and their orientation "
                                                  "(height3d; default physics.walls.low + physics.radius) [length]",
                                         None, gt=0, lt=INF)}
    #: the ensemble_setup of the study admits plane geometries for this model (ideal kind, one-body mobilities)
    nonuniform_ensembles = True
    #: the steric wall must lie this many kT (``k (low - z0)^2 / 2``) above the grid start on a plane boundary
    wall_margin_kT = 20.0

    @staticmethod
    def _plane(ph) -> bool:
        """True when ``physics.geometry`` is position-dependent (a plane boundary)."""
        from particles import geometry

        try:
            return not geometry.get(ph["geometry"]).uniform
        except ValueError:  # an unknown name: reported by the study's geometry rules
            return False

    def rules(self, data, errors):
        ph = data["physics"]
        if not self._plane(ph):
            super().rules(data, errors)
            return
        z = data["numerics"]["grid"]["z"]
        if z is not None and z[0] < ph["radius"]:
            errors.append(f"numerics.grid.z = {z} must start at z >= physics.radius = {ph['radius']:g} above the "
                          f"boundary of physics.geometry = {ph['geometry']!r} (sphere centres at height h >= b)")
        if data.get("ensemble") is None or z is None:
            return
        w, kT = ph.get("walls"), ph["kT"]
        if w is None or w["stiffness"] is None or w["low"] is None or w["high"] is None:
            errors.append(f"particle ensembles above physics.geometry = {ph['geometry']!r} need a steric "
                          "[physics.walls] (stiffness, low, high; SoftWalls along z, carried by the continuum too) "
                          "so that no centre reaches the grid start or the boundary")
            return
        k, low, high = w["stiffness"], w["low"], w["high"]
        m = self.wall_margin_kT
        if not (low > z[0] and 0.5 * k * (low - z[0]) ** 2 >= m * kT):
            errors.append(f"physics.walls.low = {low:g} must lie above numerics.grid.z[0] = {z[0]:g} with "
                          f"k (low - z0)^2 / 2 >= {m:g} kT (now {0.5 * k * max(low - z[0], 0) ** 2 / kT:.3g} kT; "
                          f"physics.walls.stiffness = {k:g}): a centre reaching the grid start or the boundary would "
                          "stop the ensemble")
        if not data["physics"].get("gravity") and not (high < z[1] and 0.5 * k * (z[1] - high) ** 2 >= m * kT):
            errors.append(f"without [physics.gravity] physics.walls.high = {high:g} must confine the particles below "
                          f"numerics.grid.z[1] = {z[1]:g} with k (z1 - high)^2 / 2 >= {m:g} kT")

    def model_kwargs(self, study):
        ph = study["physics"]
        if not self._plane(ph):
            return {}
        return {"slip": {k: v for k, v in (ph["slip"] or {}).items() if v}}

    def wall_edges(self, study):
        """The bottom of the z grid is the wall (or the ground the soft wall and gravity press against)."""
        return {(0, "low")}

    def fields(self, study):
        """Gravity along -z and the bottom-heavy torque (the same fields as the particles, less their wall)."""
        from particles import fields as F

        ph = study["physics"]
        w = ph["walls"]
        return field_sum([F.Gravity(ph["gravity"]["weight"]) if ph["gravity"] else None,
                          F.BottomHeavy(ph["bottom_heavy"]["T0"]) if ph["bottom_heavy"] else None,
                          F.SoftWalls(w["stiffness"], w["low"], w["high"], axis=2) if w else None])

    # ------------------------------------------------------------------ continuum results
    def summary(self, study, eq, field, vals, lines):
        from particles import exact

        ph = study["physics"]
        g = field.grid
        d_t, d_r, mu_t = self.diffusivities(study)
        v0 = ph["v0"]
        weight = self.weight(study)
        rho, pol = eq.profiles(field)
        z = g.axes_coords[0]
        vals["mass"] = float(rho.sum() * g.discretization[0])
        vals["mean_height"] = float((z * rho).sum() / rho.sum())
        vals["mean_polar"] = float((pol * rho).sum() / rho.sum())
        lines.append(f"mass {vals['mass']:.12g}; <z> = {vals['mean_height']:.5g}; <p_z> at the wall "
                     f"{pol[0]:.4g}, at the top {pol[-1]:.4g}")
        if self._plane(ph):
            self._plane_summary(study, eq, field, vals, lines)
            return
        if weight and not ph["bottom_heavy"]:
            ws = mu_t * weight
            tail = exact.sedimentation_decay(3, d_t, d_r, v0, ws) if v0 > 0 else None
            lam = tail.decay_length if tail else exact.sedimentation_decay_passive(d_t, ws)
            decay, sel = tail_fit(z, rho, g.axes_bounds[0][0], lam)
            vals["exact_decay_length"] = lam
            if decay is not None:
                p_tail = float(pol[sel].mean())
                ex_p = tail.polar_order if tail else 0.0
                vals.update(decay_length=decay, rel_error_decay_length=decay / lam - 1, polar_order=p_tail,
                            exact_polar_order=ex_p)
                lines.append(f"sedimentation tail (fit over 3-7 lambda): decay length {decay:.5g} vs exact {lam:.5g} "
                             f"(rel. error {decay / lam - 1:+.2e}); <p_z> = {p_tail:.4g} vs exact {ex_p:.4g}")
            else:
                lines.append(f"exact decay length {lam:.5g}: the grid does not reach 7 lambda (no fit)")

    def _plane_summary(self, study, eq, field, vals, lines):
        """Above a plane boundary: the one-body mobilities at the grid ends, the passive spheres of the same grid
        against the Boltzmann law, and the active ones against the same swimmers in the bulk fluid."""
        import particles

        ph = study["physics"]
        geo, g = study.geometry, field.grid
        z = g.axes_coords[0]
        ends = np.zeros((2, 3))
        ends[:, 2] = g.axes_bounds[0]
        mob = geo.self_mobility(ends)
        vals["mu_perp_ratio_bottom"], vals["mu_perp_ratio_top"] = (mob[:, 2, 2] / geo.mu_t).tolist()
        vals["mu_rot_ratio_bottom"] = float(mob[0, 3, 3] / geo.mu_r)
        lines.append(f"{geo.name} at z = {ends[0, 2]:g}: mu_perp/mu_T = {vals['mu_perp_ratio_bottom']:.4g}, "
                     f"mu^R_par/mu_R = {vals['mu_rot_ratio_bottom']:.4g}; at z = {ends[1, 2]:g}: mu_perp/mu_T = "
                     f"{vals['mu_perp_ratio_top']:.4g}")
        kT, weight = ph["kT"], self.weight(study)
        model = self.model_class
        if weight or ph["walls"]:
            passive = model(geo, kT=kT, fields=self.fields(study), scheme=eq.scheme)
            pf = field if not (eq.v0 or eq.slip) else passive.steady_state(g)
            u = g.axes_coords[1]
            t0 = ph["bottom_heavy"]["T0"] if ph["bottom_heavy"] else 0.0
            pts = np.zeros((len(z), 3))
            pts[:, 2] = z
            side = np.broadcast_to([1.0, 0.0, 0.0], pts.shape)
            u_z = np.asarray(self.fields(study).point_energy(pts, side), float)  # gravity and walls, u = 0
            exact = np.exp(-(u_z - u_z.min())[:, None] / kT + t0 * u[None, :] / kT)
            exact *= pf.data.sum() / exact.sum()
            err = float(np.abs(pf.data - exact).max() / exact.max())
            vals["passive_boltzmann_error"] = err
            lines.append(f"passive spheres on this grid: Boltzmann c_B ~ exp(-(U(z) - T0 u)/kT) to max|c - c_B|/max "
                         f"c_B "
                         f"= {err:.3e} (the steady state does not depend on mu(z))")
        if eq.v0 or eq.slip:
            bulk_geo = particles.Unbounded(radius=geo.radius, viscosity=geo.viscosity)
            bulk = model(bulk_geo, kT=kT, v0=eq.v0, fields=self.fields(study), scheme=eq.scheme)
            rho_b, pol_b = bulk.profiles(bulk.steady_state(g))
            rho, pol = eq.profiles(field)
            # at the grid start, or at the steric wall's edge where [physics.walls] keeps the grid start empty
            i = int(np.searchsorted(z, ph["walls"]["low"])) if ph["walls"] else 0
            i = min(i, len(z) - 1)
            vals.update(boundary_density_ratio=float(rho[i] / rho_b[i]), boundary_polar=float(pol[i]),
                        bulk_boundary_polar=float(pol_b[i]), boundary_height=float(z[i]),
                        bulk_mean_height=float((z * rho_b).sum() / rho_b.sum()))
            lines.append(f"active, against the same swimmers in the bulk fluid (same grid and fields, hard wall at z "
                         f"= {ends[0, 2]:g}): density at z = {z[i]:.4g} x {vals['boundary_density_ratio']:.4g}, "
                         f"<p_z> there "
                         f"{pol[i]:.4g} (bulk {pol_b[i]:.4g}), <z> = {vals['mean_height']:.5g} (bulk "
                         f"{vals['bulk_mean_height']:.5g})")

    def plot_continuum(self, study, times, fields, when):
        from .. import plots as P

        field = fields[-1]
        g = field.grid
        rho, pol = self.model_class.profiles(field)
        z = g.axes_coords[0]
        fig, ax = P.subplots(1, 3, figsize=(15, 4.4))
        (z0, z1), (u0, u1) = g.axes_bounds
        P.density_map(ax[0], field.data, [z0, z1, u0, u1], title="c(z, cos theta)", xlabel="z / b",
                      ylabel="cos theta")
        P.profile(ax[1], z, rho, xlabel="z / b", ylabel="rho(z)", title="height profile", log_y=True)
        P.profile(ax[2], z, pol, xlabel="z / b", ylabel="<p_z>(z)", title="polar order")
        return [("continuum.png", fig)]

    # ------------------------------------------------------------------ particles
    def particle_fields(self, study):
        """The continuum's fields plus a stiff soft wall at the bottom of the grid (the continuum's hard wall); on a
        plane boundary exactly the continuum's fields (its steric ``[physics.walls]`` keeps both off the grid ends)."""
        from particles import fields as F
        from particles.fields import components

        if self._plane(study["physics"]):
            return self.fields(study), None
        wall = F.HarmonicWall(study["ensemble"]["wall_stiffness"], height=study["numerics"]["grid"]["z"][0])
        return field_sum([*components(self.fields(study)), wall]), None

    def ensemble_start(self, study, rng, m, n):
        # heights drawn from the barometric law of the effective diffusivity D_T + v0^2/(6 D_R) (close to the
        # steady profile, so that the slow filling of the tail is not part of the run)
        # (plane boundary: above the steric wall, below the top of the grid and of the walls; uniform there
        # without gravity)
        ph = study["physics"]
        geo = study.geometry
        v_s = geo.mu_t * self.weight(study)
        d_eff = ph["kT"] * geo.mu_t + ph["v0"] ** 2 / (6 * ph["kT"] * geo.mu_r)
        z0 = study["numerics"]["grid"]["z"][0]
        if self._plane(ph):
            # the Boltzmann law of the fields (gravity and the steric walls) at the effective temperature
            # d_eff / mu_T of the swimmers in the bulk: exact for passive spheres (mu(z) does not enter), the
            # bulk active law for active ones (their near-wall layer must relax in the run)
            z0, z1 = study["numerics"]["grid"]["z"]
            zs = np.linspace(z0, z1, 20001)
            pts = np.zeros((len(zs), 3))
            pts[:, 2] = zs
            side = np.broadcast_to([1.0, 0.0, 0.0], pts.shape)
            u_pot = np.asarray(self.fields(study).point_energy(pts, side), float)
            w = np.exp(-(u_pot - u_pot.min()) / (d_eff / geo.mu_t))
            cdf = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(zs))])
            heights = np.interp(rng.uniform(0, cdf[-1], size=(m, n)), cdf, zs)
            return [0.0, 0.0, ph["walls"]["low"]], heights
        heights = z0 + rng.exponential(d_eff / v_s, size=(m, n)) if v_s > 0 else None
        return [0.0, 0.0, z0 + ph["radius"]], heights

    def ensemble_lines(self, kind, state, mo, vals):
        return [f"{kind} ensemble at t = {state.time:g}: <z> = {vals['mean_height'][0]:.5g} +- "
                f"{vals['mean_height'][1]:.2g}, <p_z> = {mo['polar'][0][2]:.4g} +- {mo['polar'][1][2]:.2g}"]

    # ------------------------------------------------------------------ comparisons
    def check_compare(self, study):
        pass

    def compare(self, study, field, state, min_counts, error=None):
        from ...compare.density import compare_density

        c = compare_density(field, state.positions, state.orientations, names=("z", "cos"), min_counts=min_counts,
                            continuum_error=error)
        if self._plane(study["physics"]):
            return self._plane_compare(study, field, state, min_counts, c)
        d_t, d_r, _ = self.diffusivities(study)
        layer = field.grid.axes_bounds[0][0] + 3 * math.sqrt(d_t / d_r)
        above = field.grid.axes_coords[0] > layer
        za = c.z[above]
        za = za[np.isfinite(za)]
        chi_above = float(np.mean(za**2)) if za.size else float("nan")
        arrays = {"particles": c.particles, "standard_error": c.standard_error, "continuum": c.continuum, "z": c.z}
        groups = {"zu": (arrays, {"chi2_per_dof": c.chi2_per_dof, "chi2_per_dof_above_wall_layer": chi_above,
                                  "cells": c.cells})}
        vals = {"zu": {"chi2_per_dof": c.chi2_per_dof, "chi2_per_dof_above_wall_layer": chi_above,
                       "cells_above": int(za.size), "cells": c.cells, "dof": c.dof, "pooled_z": c.pooled_z}}
        lines = [f"c(z, cos theta): chi2/dof = {c.chi2_per_dof:.3f} over {c.cells} cells; above the wall layer "
                 f"(z > {layer:.3g}, hard vs soft wall): {chi_above:.3f} over {za.size} cells"]
        for name, marg, label in (("rho_z", (1,), "rho(z)"), ("cos", (0,), "c(cos theta)")):  # the 1D marginals
            m = compare_density(field, state.positions, state.orientations, names=("z", "cos"), marginal=marg,
                                min_counts=min_counts, continuum_error=error)
            vals[name] = {"chi2_per_dof": m.chi2_per_dof, "cells": m.cells, "dof": m.dof, "max_abs_z": m.max_abs_z,
                          "pooled_z": m.pooled_z}
            lines.append(f"{label}: chi2/dof = {m.chi2_per_dof:.3f} over {m.cells} cells, max |z| = {m.max_abs_z:.2f}")
        return groups, lines, vals

    def _plane_compare(self, study, field, state, min_counts, c):
        """Above a plane boundary (both sides carry the same fields): every (z, u) cell, the rho(z) marginal, and
        the near-wall layer ``z < z_n``: fraction of particles, ``<u>``, ``<u^2>`` and the u histogram there."""
        from ...compare.density import compare_density

        g = field.grid
        rho = compare_density(field, state.positions, state.orientations, names=("z", "cos"), marginal=(1,),
                              min_counts=min_counts)
        near = self.near_wall(study)
        pos, ori = np.asarray(state.positions, float), np.asarray(state.orientations, float)
        zp, up = pos[..., 2], ori[..., 2] / np.linalg.norm(ori, axis=-1)
        layer = self.layer(field, near)
        # particles: the fraction per realization (mean, SE over realizations); u in the layer (iid samples of
        # independent particles: SE = std / sqrt(count))
        inside = zp < near
        frac = inside.mean(axis=1)
        u_in = up[inside]
        cnt = u_in.size
        part = {"fraction": (float(frac.mean()), float(frac.std(ddof=1) / np.sqrt(len(frac)))),
                "u": (float(u_in.mean()), float(u_in.std(ddof=1) / np.sqrt(cnt))) if cnt > 1 else (np.nan, np.nan),
                "u2": (float((u_in**2).mean()), float((u_in**2).std(ddof=1) / np.sqrt(cnt))) if cnt > 1
                else (np.nan, np.nan)}
        # u histogram in the layer, on the continuum's u cells: counts against the continuum's expected counts
        edges = g.axes_bounds[1][0] + g.discretization[1] * np.arange(g.shape[1] + 1)
        hist = np.histogram(u_in, bins=edges)[0].astype(float)
        p_u = layer["p_u"]
        expected = cnt * p_u
        ok = expected >= min_counts
        zu = (hist[ok] - expected[ok]) / np.sqrt(expected[ok])
        chi_u = float(np.mean(zu**2)) if ok.any() else float("nan")
        zs = {k: (part[k][0] - layer[k]) / part[k][1] if part[k][1] > 0 else np.nan for k in part}
        m_real = pos.shape[0]
        vol = float(np.prod(g.discretization))
        pearson = {"zu": _pearson(c.particles * vol * m_real, c.continuum * vol * m_real, min_counts),
                   "rho_z": _pearson(rho.particles * g.discretization[0] * m_real,
                                     rho.continuum * g.discretization[0] * m_real, min_counts)}
        arrays = {"particles": c.particles, "standard_error": c.standard_error, "continuum": c.continuum, "z": c.z}
        marg = {"particles": rho.particles, "standard_error": rho.standard_error, "continuum": rho.continuum,
                "z": rho.z}
        vals = {"zu": {"chi2_per_dof": c.chi2_per_dof, "cells": c.cells, "dof": c.dof, "max_abs_z": c.max_abs_z,
                       **pearson["zu"]},
                "rho_z": {"chi2_per_dof": rho.chi2_per_dof, "cells": rho.cells, "dof": rho.dof,
                          "max_abs_z": rho.max_abs_z, **pearson["rho_z"]},
                "near_wall": {"height": near, "count": int(cnt), "u_cells": int(ok.sum()), "u_chi2_per_dof": chi_u,
                              **{f"{k}_particles": list(part[k]) for k in part},
                              **{f"{k}_continuum": float(layer[k]) for k in part},
                              **{f"{k}_z": float(zs[k]) for k in part}}}
        groups = {"zu": (arrays, {"chi2_per_dof": c.chi2_per_dof, "cells": c.cells}),
                  "rho_z": (marg, {"chi2_per_dof": rho.chi2_per_dof, "cells": rho.cells}),
                  "near_wall_u": ({"particles": hist, "continuum": expected, "edges": edges},
                                  {"height": near, "chi2_per_dof": chi_u})}
        nw = vals["near_wall"]
        lines = [f"c(z, cos theta) above the {study.geometry.name} (same fields on both sides): chi2/dof = "
                 f"{c.chi2_per_dof:.3f} over {c.cells} cells (max |z| {c.max_abs_z:.2f}); rho(z) marginal: chi2/dof = "
                 f"{rho.chi2_per_dof:.3f} over {rho.cells} cells (max |z| {rho.max_abs_z:.2f}); Pearson "
                 f"(expected-count errors): {pearson['zu']['pearson_chi2_per_dof']:.3f} (max |z| "
                 f"{pearson['zu']['pearson_max_abs_z']:.2f}) and {pearson['rho_z']['pearson_chi2_per_dof']:.3f} "
                 f"(max |z| {pearson['rho_z']['pearson_max_abs_z']:.2f})",
                 f"near the wall (z < {near:g}, {cnt} particles): fraction {part['fraction'][0]:.4f} +- "
                 f"{part['fraction'][1]:.2g} vs {layer['fraction']:.4f} (z = {zs['fraction']:+.2f}); <u> "
                 f"{part['u'][0]:.4f} +- {part['u'][1]:.2g} vs {layer['u']:.4f} (z = {zs['u']:+.2f}); <u^2> "
                 f"{part['u2'][0]:.4f} +- {part['u2'][1]:.2g} vs {layer['u2']:.4f} (z = {zs['u2']:+.2f}); "
                 f"u histogram chi2/dof = {chi_u:.3f} over {nw['u_cells']} cells"]
        return groups, lines, vals

    def near_wall(self, study) -> float:
        """The height below which the near-wall layer is compared (``compare.near_wall``, default
        ``walls.low + b``, or the grid start + 2 b without walls)."""
        cmp = study["compare"]
        if cmp is not None and cmp.get("near_wall") is not None:
            return float(cmp["near_wall"])
        ph = study["physics"]
        w = ph["walls"]
        return float(w["low"] + ph["radius"]) if w else float(study["numerics"]["grid"]["z"][0] + 2 * ph["radius"])

    @staticmethod
    def layer(field, height) -> dict:
        """The continuum's near-wall layer ``z < height`` (cells cut at the height with their volume fraction):
        ``fraction`` of the mass, ``u`` = <u>, ``u2`` = <u^2> in it (exact for c constant in each cell), ``p_u`` the
        probability of each u cell."""
        g = field.grid
        (z0, _), _ = g.axes_bounds
        hz, hu = g.discretization
        lo = z0 + hz * np.arange(g.shape[0])
        wz = np.clip((height - lo) / hz, 0.0, 1.0)  # part of each z cell below the height (c uniform in a cell)
        u = g.axes_coords[1]
        c = field.data * wz[:, None]
        mass = float(c.sum())
        cu = c.sum(axis=0)
        # u^2 averaged over each u cell (u_c^2 + hu^2/12): the piecewise-constant c, not the cell centres
        return {"fraction": mass / float(field.data.sum()), "u": float(cu @ u / mass),
                "u2": float(cu @ (u**2 + hu**2 / 12) / mass), "p_u": cu / mass}

    def plot_compare(self, study, folder, grid):
        from particles.brownian import estimators

        from .. import plots as P

        arrays, params = estimators.load(folder / "compare.h5", "zu")
        z = grid.axes_coords[0]
        hu = grid.discretization[1]
        fig, ax = P.subplots(1, 2, figsize=(11, 4.4))
        P.profile(ax[0], z, arrays["continuum"].sum(axis=1) * hu, arrays["particles"].sum(axis=1) * hu,
                  np.sqrt((arrays["standard_error"] ** 2).sum(axis=1)) * hu, xlabel="z / b", ylabel="rho(z)",
                  title="height profile", log_y=True)
        (z0, z1), (u0, u1) = grid.axes_bounds
        P.density_map(ax[1], arrays["z"], [z0, z1, u0, u1], title=f"z-scores: chi2/dof = {params['chi2_per_dof']:.2f}",
                      xlabel="z / b", ylabel="cos theta", vmin=-4, vmax=4, cmap="RdBu_r")
        return [("compare.png", fig)]


def _pearson(counts, expected, min_counts) -> dict:
    """Pearson chi2/dof ``mean((n - e)^2 / e)`` over the cells with ``e >= min_counts`` (independent particles:
    Poisson errors from the expected counts, so that a deficit in a low-count cell is not magnified by its own
    small count) and its largest ``|n - e| / sqrt(e)``."""
    n, e = np.asarray(counts, float), np.asarray(expected, float)
    ok = e >= min_counts
    if not ok.any():
        return {"pearson_chi2_per_dof": float("nan"), "pearson_max_abs_z": float("nan")}
    z = (n[ok] - e[ok]) / np.sqrt(e[ok])
    return {"pearson_chi2_per_dof": float(np.mean(z**2)), "pearson_max_abs_z": float(np.max(np.abs(z)))}
