"""Adapter of :class:`smolu.models.abp2d.ABP2D`: 2D active Brownian particles on (x, y, theta).

Study: ``[physics.trap]`` (centre (2,)), ``[physics.gravity]`` (along -y), soft walls in y ``[physics.walls]``,
a constant force (2,), torque and self-rotation ``omega``; grid ``x``, ``y``, ``periodic`` (2,),
``shape = (nx, ny, ntheta)``; every solver. Summary: trap moments against the exact closed hierarchy,
the sedimentation tail against the exact Mathieu condition, wall pressures against the ideal-gas sum rule.
Particles: the compiled monolayer path (traps, constant forces and torques); compared on the (x, y) and
(x, theta) marginals; the mean-field hydrodynamic comparison (:mod:`smolu.compare.hydro`).
"""

from __future__ import annotations

import math

import numpy as np

from .base import Adapter, exact_moments_line, field_sum, tail_fit
from ..schema import NotAvailableError

__all__ = ["ABP2DAdapter"]


class ABP2DAdapter(Adapter, model="abp2d"):
    doc = "(x, y, theta)"
    tables = frozenset({"trap", "gravity", "walls"})
    grid_keys = ("x", "y")
    shape_doc = "(nx, ny, ntheta)"
    shape_length = 3
    keys = {"physics.omega": {}, "physics.torque": {}, "physics.height": {}, "physics.force": {"length": 2, "doc": "(F_x, F_y)"},
            "physics.trap.centre": {"length": 2, "doc": "2 numbers"}, "physics.walls.torque": {},
            "physics.trap.velocity": {"length": 2, "doc": "(u_x, u_y)"}, "physics.trap.switch_period": {},
            "physics.trap.on_fraction": {},
            "numerics.grid.x": {}, "numerics.grid.y": {},
            "numerics.grid.periodic": {"length": 2, "default": [False, False]}}
    solvers = ("steady", "euler", "imex", "adaptive")
    density_names = ("x", "y", "theta")

    def rules(self, data, errors):
        super().rules(data, errors)
        grid = data["numerics"]["grid"]
        trap = data["physics"].get("trap")
        if trap is not None and grid.get("periodic") and any(grid["periodic"]):
            errors.append("a harmonic trap needs hard walls: numerics.grid.periodic must be [false, false]")
        if trap is not None and trap.get("on_fraction") is not None and trap.get("switch_period") is None:
            errors.append("physics.trap.on_fraction needs physics.trap.switch_period (the period of the on/off trap)")
        if trap is not None and (trap.get("velocity") is not None or trap.get("switch_period") is not None):
            if data["numerics"]["solver"] not in ("euler", "imex"):
                errors.append("a time-dependent trap (physics.trap.velocity or switch_period) has no steady state: "
                              f"numerics.solver must be \"euler\" or \"imex\", got {data['numerics']['solver']!r}")

    def trap_field(self, study):
        """The ``[physics.trap]`` of the study as a field: a static trap, dragged at ``velocity``
        (:class:`particles.fields.LinearMotion`) and/or switched on and off (:func:`particles.fields.periodic_switch`)."""
        from particles import fields as F

        trap = study["physics"]["trap"]
        if trap is None:
            return None
        centre = [*(trap["centre"] or (0.0, 0.0)), 0.0]
        if trap["velocity"] is not None:
            centre = F.LinearMotion(centre, [*trap["velocity"], 0.0])
        field = F.HarmonicTraps(trap["stiffness"], centre)
        if trap["switch_period"] is not None:
            field = F.Switched(field, F.periodic_switch(trap["switch_period"], 0.5 if trap["on_fraction"] is None else trap["on_fraction"]))
        return field

    @staticmethod
    def _time_dependent(study) -> bool:
        trap = study["physics"]["trap"]
        return trap is not None and (trap["velocity"] is not None or trap["switch_period"] is not None)

    # ------------------------------------------------------------------ the model
    def fields(self, study):
        """Constant force, gravity along -y (y is the height), the trap, a constant torque about z and the soft
        walls in y, summed in this order (the order in which the forces add at the faces)."""
        from particles import fields as F

        ph = study["physics"]
        w = ph["walls"]
        return field_sum([
            F.ConstantForce([*ph["force"], 0.0]) if ph["force"] is not None and any(ph["force"]) else None,
            F.Gravity(ph["gravity"]["weight"], direction=(0.0, -1.0, 0.0)) if ph["gravity"] else None,
            self.trap_field(study),
            F.ConstantTorque([0.0, 0.0, ph["torque"]]) if ph["torque"] else None,
            F.SoftWalls(w["stiffness"], w["low"], w["high"], axis=1, torque=w["torque"]) if w else None])

    def build_model(self, study):
        ph = study["physics"]
        return self.model_class(study.geometry, kT=ph["kT"], v0=ph["v0"], omega=ph["omega"],
                                fields=self.fields(study), scheme=study["numerics"]["scheme"])

    def initial_state(self, study, grid):
        """Uniform, or a gaussian of ``width`` about the trap centre (or the grid centre), uniform in theta."""
        import pde

        ini = study["numerics"]["initial"]
        if ini["kind"] == "uniform":
            data = np.ones(grid.shape)
        else:
            _, centre = self.trap(study)
            c = centre if centre is not None else [0.5 * (lo + hi) for lo, hi in grid.axes_bounds[:2]]
            x, y, _ = np.meshgrid(*grid.axes_coords, indexing="ij")
            data = np.exp(-((x - c[0]) ** 2 + (y - c[1]) ** 2) / (2 * ini["width"] ** 2))
        data /= data.sum() * float(np.prod(grid.discretization))
        return pde.ScalarField(grid, data)

    def _centre(self, study):
        trap = study["physics"]["trap"]
        return tuple(trap["centre"]) if trap and trap["centre"] else (0.0, 0.0)

    # ------------------------------------------------------------------ trust
    def wall_edges(self, study):
        """Without a trap or soft walls the grid's no-flux edges are the study's hard walls (pressure, sedimentation);
        under gravity (along -y) only the bottom one holds mass, the top is a box edge the tail must not reach."""
        ph = study["physics"]
        if ph["trap"] or ph["walls"]:
            return set()
        down = self.weight(study) > 0 or (ph["force"] is not None and ph["force"][1] < 0)
        up = ph["force"] is not None and ph["force"][1] > 0 and not down
        walls = {(0, "low"), (0, "high")}
        if down:
            return walls | {(1, "low")}
        if up:
            return walls | {(1, "high")}
        return walls | {(1, "low"), (1, "high")}

    # ------------------------------------------------------------------ continuum results
    def exact_trap_moments(self, study):
        from particles import exact

        ph = study["physics"]
        if (not ph["trap"] or any(ph["force"] or []) or ph["torque"] or ph["omega"] or ph["gravity"] or ph["walls"]
                or self._time_dependent(study)):
            return None
        d_t, d_r, mu_t = self.diffusivities(study)
        return exact.trap_moments(2, d_t, d_r, ph["v0"], mu_t * ph["trap"]["stiffness"])

    def exact_moment_series(self, study, times, initial):
        """``<r^2>(t)``, ``<r.p>(t)`` of the closed hierarchy (:func:`particles.exact.trap_moments_time`) from the
        initial ``r2`` and ``r_dot_p``, in a static trap without other forces (where the stationary moments are
        exact too); for free ABPs (no fields, hard box walls) the initial ``<r^2>`` plus the free MSD
        (:func:`particles.exact.msd_free`)."""
        from particles import exact

        ph = study["physics"]
        d_t, d_r, mu_t = self.diffusivities(study)
        free = not (ph["trap"] or (ph["force"] and any(ph["force"])) or ph["torque"] or ph["omega"] or ph["gravity"]
                    or ph["walls"] or any(study["numerics"]["grid"]["periodic"]))
        if free and "r2" in initial and abs(float(initial.get("r_dot_p", 0.0))) < 1e-12:
            # free ABPs from orientations independent of the positions (box edges are checked by edge_mass)
            return exact.free_moments_time(np.asarray(times, float), 2, d_t, d_r, ph["v0"],
                                           r2_0=max(float(initial["r2"]), 0.0))
        if self.exact_trap_moments(study) is None or "r2" not in initial:
            return None
        return exact.trap_moments_time(np.asarray(times, float), 2, d_t, d_r, ph["v0"], mu_t * ph["trap"]["stiffness"],
                                       r2_0=max(float(initial["r2"]), 0.0),
                                       r_dot_p_0=float(initial.get("r_dot_p", 0.0)))

    def summary(self, study, eq, field, vals, lines):
        from particles import exact

        ph = study["physics"]
        g = field.grid
        d_t, d_r, mu_t = self.diffusivities(study)
        v0 = ph["v0"]
        trap = ph["trap"]
        weight = self.weight(study)
        mo = eq.moments(field, self._centre(study))
        vals.update({k: mo[k] for k in ("mass", "r2", "x2", "y2", "x4", "r_dot_p")}, polar=list(mo["polar"]))
        if trap:
            lines.append(f"mass {mo['mass']:.12g}; <r^2> = {mo['r2']:.5g}, <x^4> = {mo['x4']:.5g}, "
                         f"<r.p> = {mo['r_dot_p']:.5g}, <p> = ({mo['polar'][0]:.3g}, {mo['polar'][1]:.3g})")
        else:
            mean_y = float((field.data.sum(axis=(0, 2)) * g.axes_coords[1]).sum() / field.data.sum())
            vals["mean_y"] = mean_y
            lines.append(f"mass {mo['mass']:.12g}; <y> = {mean_y:.5g}, <p> = ({mo['polar'][0]:.3g}, "
                         f"{mo['polar'][1]:.3g})")
        want = self.exact_trap_moments(study)
        if want is not None:
            lines.append(exact_moments_line(vals, mo, want, ("r2", "x4", "r_dot_p")))
        fy = (ph["force"][1] if ph["force"] else 0.0) - weight
        c_yt = field.data.sum(axis=0) * g.discretization[0]  # (ny, ntheta)
        y, th = g.axes_coords[1], g.axes_coords[2]
        ht = g.discretization[2]
        if fy < 0 and not trap and not ph["walls"] and not (ph["force"] and ph["force"][0]) and not g.periodic[1]:
            ws = -fy
            tail = exact.sedimentation_decay(2, d_t, d_r, v0, mu_t * ws) if v0 > 0 else None
            lam = tail.decay_length if tail else d_t / (mu_t * ws)
            rho = c_yt.sum(axis=1) * ht
            decay, sel = tail_fit(y, rho, g.axes_bounds[1][0], lam)
            vals["exact_decay_length"] = lam
            if decay is None:
                lines.append(f"sedimentation: exact decay length {lam:.5g}; the grid does not reach 7 lambda above "
                             "the wall (no fit)")
            else:
                polar = float(((c_yt @ np.sin(th)) * ht / rho)[sel].mean())
                vals.update(decay_length=decay, rel_error_decay_length=decay / lam - 1, polar_order=polar)
                ex_p = tail.polar_order if tail else 0.0
                vals["exact_polar_order"] = ex_p
                lines.append(f"sedimentation tail (fit over 3-7 lambda): decay length {decay:.5g} vs exact {lam:.5g} "
                             f"(rel. error {decay / lam - 1:+.2e}); <p_y> = {polar:.4g} vs exact {ex_p:.4g}")
        if not g.periodic[1] and not trap:
            sides = ("y_low", "y_high")
            if ph["walls"]:
                press = {s: eq.soft_wall_pressure(field, s) for s in sides}
                kind = "soft-wall"
            else:
                press = {s: eq.wall_pressure(field, s) for s in sides}
                kind = "hard-wall"
            vals.update({f"pressure_{s}": p for s, p in press.items()})
            line = f"{kind} pressure: y_low {press['y_low']:.5g}, y_high {press['y_high']:.5g}"
            if not (trap or fy or ph["torque"] or ph["omega"] or (ph["force"] and ph["force"][0])):
                rho_b = float(field.data[:, g.shape[1] // 2].sum(axis=-1).mean() * ht)
                ideal = rho_b * (d_t + v0**2 / (2 * d_r)) / mu_t
                vals.update(bulk_density=rho_b, pressure_sum_rule=ideal, pressure_ratio=press["y_low"] / ideal)
                line += (f"; sum rule rho_b (D_T + v0^2/(2 D_R))/mu_T = {ideal:.5g}, ratio {press['y_low'] / ideal:.5f}"
                         + (" (torque-exerting wall: not a state function)" if ph["walls"] and ph["walls"]["torque"]
                            else ""))
            if fy and not trap and not ph["walls"]:  # force balance: the walls carry the whole load
                (x0, x1) = g.axes_bounds[0]
                load = -fy * vals["mass"] / (x1 - x0)
                vals["pressure_force_balance"] = load
                line += (f"; force balance P(y_low) - P(y_high) = N |F_y|/L_x = {load:.5g} (ratio "
                         f"{(press['y_low'] - press['y_high']) / load:.5f})")
            lines.append(line)

    def plot_continuum(self, study, times, fields, when):
        from .. import plots as P

        model = self.build_model(study)
        field = fields[-1]
        g = field.grid
        out = []
        of = model.order_fields(field)
        rho = of["density"].data
        (x0, x1), (y0, y1), _ = g.axes_bounds
        fig, ax = P.subplots(1, 3, figsize=(15, 4.6))
        P.density_map(ax[0], rho, [x0, x1, y0, y1], title=f"rho(x, y), {when}")
        pol = of["polarisation"].data
        P.density_map(ax[1], np.hypot(pol[0], pol[1]), [x0, x1, y0, y1], title="|P(x, y)|", cmap="viridis")
        step = max(1, g.shape[0] // 16)
        xc, yc = g.axes_coords[0], g.axes_coords[1]
        ax[1].quiver(xc[::step], yc[::step], pol[0][::step, ::step].T, pol[1][::step, ::step].T, color="w")
        P.profile(ax[2], yc, rho.sum(axis=0) * g.discretization[0] / (x1 - x0), xlabel="y / b",
                  ylabel="rho(y) (x-averaged)", title="profile along y")
        out.append(("continuum.png", fig))
        if len(times) > 1:
            out.append(("continuum_moments.png", self._moment_figure(study, model, times, fields)))
        return out

    def _moment_figure(self, study, model, times, fields):
        """<r^2> and <r.p> of the frames against time, with the exact stationary values where they exist."""
        from .. import plots as P

        mo = [model.moments(f, self._centre(study)) for f in fields]
        exact = self.exact_trap_moments(study) or {}
        fig, ax = P.subplots(1, 2, figsize=(10, 4))
        P.moment_series(ax[0], times, [q["r2"] for q in mo], exact=exact.get("r2"), label="continuum",
                        ylabel="<r^2>")
        P.moment_series(ax[1], times, [q["r_dot_p"] for q in mo], exact=exact.get("r_dot_p"),
                        label="continuum", ylabel="<r.p>")
        return fig

    def movie_map(self, field):
        return field.data.sum(axis=2) * field.grid.discretization[2]  # rho(x, y) = Int c dtheta

    # ------------------------------------------------------------------ particles
    def particle_fields(self, study):
        from particles import fields as F

        ph = study["physics"]
        if ph["walls"] is not None:
            raise NotAvailableError(f"particle ensembles of model {self.name!r} with soft walls in y are not "
                                    "available yet (the compiled path has one wall along z)")
        if ph["gravity"] is not None:
            raise NotAvailableError(f"particle ensembles of 2D sedimentation (model {self.name!r} with gravity) are "
                                    "not available yet; use model 'height3d'")
        if any(study["numerics"]["grid"]["periodic"]):
            raise NotAvailableError(f"particle ensembles on periodic {self.name} grids are not available yet")
        # the self-rotation omega about the plane normal is not a torque: ensemble_setup passes it as omega=
        return field_sum([self.trap_field(study),
                          F.ConstantForce([*ph["force"], 0.0]) if ph["force"] is not None and any(ph["force"]) else None,
                          F.ConstantTorque([0.0, 0.0, ph["torque"]]) if ph["torque"] else None]), (0.0, 0.0, 1.0)

    def ensemble_start(self, study, rng, m, n):
        """The trap centre (or the origin) for a steady study; for a time evolution, positions drawn from the
        continuum's initial density (``[numerics.initial]``: a gaussian of ``width`` about the trap centre or the
        grid centre, or uniform over the grid), so that both sides start alike."""
        _, centre = self.trap(study)
        if study["numerics"]["solver"] == "steady":
            return [*(centre or (0.0, 0.0)), 0.0][:3], None
        ini = study["numerics"]["initial"]
        (x0, x1), (y0, y1) = self.bounds(study)
        pos = np.zeros((m, n, 3))
        if ini["kind"] == "uniform":
            pos[..., 0], pos[..., 1] = rng.uniform(x0, x1, (m, n)), rng.uniform(y0, y1, (m, n))
        else:
            c = centre if centre is not None else (0.5 * (x0 + x1), 0.5 * (y0 + y1))
            pos[..., :2] = np.asarray(c, float) + ini["width"] * rng.normal(size=(m, n, 2))
        return pos, None

    def ensemble_centre(self, study):
        t = study["physics"]["trap"]
        return [*t["centre"], 0.0] if t and t["centre"] else [0.0, 0.0, 0.0]

    # ------------------------------------------------------------------ comparisons
    def check_compare(self, study):
        pass

    def compare(self, study, field, state, min_counts, error=None):
        from ...compare.density import compare_density

        groups, lines, vals = {}, [], {}
        for name, marg, label in (("xy", (2,), "c(x, y)"), ("xtheta", (1,), "c(x, theta)"), ("x", (1, 2), "rho(x)"),
                                  ("y", (0, 2), "rho(y)"), ("theta", (0, 1), "c(theta)")):
            c = compare_density(field, state.positions, state.orientations, marginal=marg, min_counts=min_counts,
                                continuum_error=error)
            groups[name] = (_cmp_arrays(c), {"marginal": list(marg), "chi2_per_dof": c.chi2_per_dof,
                                             "max_abs_z": c.max_abs_z, "cells": c.cells})
            vals[name] = {"chi2_per_dof": c.chi2_per_dof, "max_abs_z": c.max_abs_z, "cells": c.cells, "dof": c.dof,
                          "pooled_z": c.pooled_z}
            pooled = f", pooled low-count cells z = {c.pooled_z:+.2f}" if math.isfinite(c.pooled_z) else ""
            lines.append(f"{label}: chi2/dof = {c.chi2_per_dof:.3f} over {c.dof} terms (1 +- "
                         f"{math.sqrt(2 / max(c.dof, 1)):.3f} for agreement), max |z| = {c.max_abs_z:.2f}{pooled}")
        return groups, lines, vals

    def plot_compare(self, study, folder, grid):
        from particles.brownian import estimators

        from .. import plots as P

        arrays, params = estimators.load(folder / "compare.h5", "xy")
        (x0, x1), (y0, y1), _ = grid.axes_bounds
        fig = P.particles_vs_continuum({**arrays, "chi2_per_dof": params["chi2_per_dof"]}, [x0, x1, y0, y1],
                                       grid.axes_coords[0], title=f"{study.name}: particles vs continuum")
        return [("compare.png", fig)]

    def hydro_compare_kwargs(self, study):
        ph = study["physics"]
        if not ph["trap"] or ph["walls"] or ph["gravity"] or ph["force"] or ph["torque"] or ph["omega"]:
            return super().hydro_compare_kwargs(study)
        return dict(kT=ph["kT"], v0=ph["v0"], trap_stiffness=ph["trap"]["stiffness"])


def _cmp_arrays(c) -> dict:
    return {"particles": c.particles, "standard_error": c.standard_error, "continuum": c.continuum, "z": c.z}
