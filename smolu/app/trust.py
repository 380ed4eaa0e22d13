"""The trust checks of a study's results (:mod:`smolu.trust`), assembled from what the model's adapter knows.

:func:`continuum_checks` (after a solve), :func:`ensemble_checks` (after an ensemble) and :func:`compare_checks`
(after a comparison) return lists of :class:`smolu.trust.Check`; :mod:`smolu.app.results` records them per section
in ``summary.json`` (``"trust"``) and ``summary.txt``. Limits come from the study's ``[trust]`` table.
"""

from __future__ import annotations

import logging
import math
import warnings

import numpy as np

from .. import trust as T
from .study import Study, build_equation, build_grid, build_initial, parse_study, time_grid

__all__ = ["limits", "continuum_checks", "ensemble_checks", "compare_checks", "time_checks", "time_lines",
           "series_checks", "ensemble_series_checks",
           "coarse_study", "coarse_summary", "record_warnings", "discretisation_errors"]

log = logging.getLogger("smolu")


def limits(study: Study) -> dict:
    """The limits of the study's ``[trust]`` table (defaults :data:`smolu.trust.LIMITS`)."""
    return {**T.LIMITS, **{k: v for k, v in (study.get("trust") or {}).items() if v is not None}}


class record_warnings(warnings.catch_warnings):
    """Context manager that records the UserWarnings the models raise (resolution, cell Peclet number, ntheta) so
    that they become trust checks (:func:`warning_checks`) instead of a line lost in a log."""

    def __init__(self):
        super().__init__(record=True)

    def __enter__(self):
        self.log = super().__enter__()
        warnings.simplefilter("always", UserWarning)
        return self

    def messages(self) -> list[str]:
        import pathlib

        import smolu

        home = str(pathlib.Path(smolu.__file__).resolve().parent)
        seen, out = set(), []
        for w in self.log:
            mine = str(pathlib.Path(w.filename).resolve()).startswith(home)
            if w.category is UserWarning and mine and str(w.message) not in seen:
                seen.add(str(w.message))
                out.append(str(w.message))
        return out


def warning_checks(messages) -> list:
    """One failed check per distinct model warning (value 1, limit 0: no warning accepted)."""
    return [T.check(f"model_warning_{i + 1}", 1.0, 0.0, msg) for i, msg in enumerate(messages)]


# ---------------------------------------------------------------------------------------------- continuum
def _coarse_shape(shape) -> list:
    return [n // 2 if n >= 8 else n for n in shape]


def coarse_study(study: Study) -> Study | None:
    """The same study on a grid coarser by 2 in every axis of ``numerics.grid.shape`` with at least 8 cells (None
    when no axis has 8)."""
    shape = study["numerics"]["grid"]["shape"]
    coarse = _coarse_shape(shape)
    if coarse == list(shape):
        return None
    if study.text:
        st = parse_study(study.text, name=study.name, overrides={**study.overrides, "numerics.grid.shape": coarse})
    else:  # a study without its text (read back from a folder): the validated data with the coarse shape
        import copy

        data = copy.deepcopy(study.data)
        data["numerics"]["grid"]["shape"] = coarse
        st = Study(data)
    st._geometry = study.geometry  # the same fluid: one geometry per study
    return st


def coarse_summary(study: Study, *, with_field: bool = False):
    """The continuum summary values of :func:`coarse_study` (steady state, or the same evolution to ``t_end`` in
    memory), or None where the grid cannot be coarsened or the coarse solve fails; its warnings are not recorded
    (a coarse grid is expected to resolve less). ``with_field``: ``(values, coarse state)``."""
    from .results import continuum_summary

    st = coarse_study(study)
    if st is None:
        return (None, None) if with_field else None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            grid = build_grid(st)
            eq = build_equation(st)
            solver = st["numerics"]["solver"]
            if solver == "steady":
                field = st.adapter.solve_steady(st, eq, grid)
            else:
                nu = st["numerics"]  # a given numerics.dt satisfies the coarse grid's (larger) bound too
                tg = time_grid(st, eq, grid)
                field = build_initial(st, grid)
                t_end = nu["t_end"]
                if solver == "euler":
                    field = eq.evolve(field, t_range=t_end, dt=tg["dt"])
                elif solver == "imex":
                    field = eq.evolve_imex(field, t_range=t_end, dt=tg["dt"])
                else:
                    field = eq.evolve_adaptive(field, t_range=t_end, tolerance=nu["tolerance"])
            vals, _ = continuum_summary(st, eq, field)
    except Exception as e:  # noqa: BLE001 - the estimate is optional; say why it is missing
        log.info("no discretisation-error estimate: the coarse solve failed (%s)", e)
        return (None, None) if with_field else None
    return (vals, field) if with_field else vals


def error_field(fine, coarse, order: int):
    """Richardson estimate of the signed discretisation error of every cell of ``fine`` (a state on the grid of the
    study) from ``coarse`` (the same on the grid of :func:`coarse_study`): ``c_h - c = (I c_2h - c_h) / (2^order - 1)``
    with
    ``I`` the cubic-spline interpolation of the coarse cell values to the fine cell centres (fourth order, so that
    it does not add an O(h^2) error of its own; periodic axes periodic). An array of the shape of ``fine.data``, or
    None where the grids are not a factor 2 apart."""
    from scipy.interpolate import CubicSpline

    if fine is None or coarse is None:
        return None
    f, c = np.asarray(fine.data, float), np.asarray(coarse.data, float)
    lead = f.ndim - len(fine.grid.shape)  # component axes of a FieldCollection state
    if f.shape[:lead] != c.shape[:lead]:
        return None
    interp = c
    for a, (nf, nc) in enumerate(zip(f.shape[lead:], c.shape[lead:])):
        ax = lead + a
        if nf == nc:
            continue
        if nf != 2 * nc or nc < 4:
            return None
        xc = np.asarray(coarse.grid.axes_coords[a], float)
        xf = np.asarray(fine.grid.axes_coords[a], float)
        if coarse.grid.periodic[a]:
            period = coarse.grid.axes_bounds[a][1] - coarse.grid.axes_bounds[a][0]
            ext = np.concatenate([interp, np.take(interp, [0], axis=ax)], axis=ax)
            spline = CubicSpline(np.append(xc, xc[0] + period), ext, axis=ax, bc_type="periodic")
        else:
            spline = CubicSpline(xc, interp, axis=ax, bc_type="not-a-knot")
        interp = spline(xf)
    return (interp - f) / (2.0 ** order - 1.0)


def _spacing(grid) -> float:
    """The largest cell size over the non-periodic axes of the spatial grid (all axes if all are periodic)."""
    axes = [a for a in range(grid.num_axes) if not grid.periodic[a]] or list(range(grid.num_axes))
    return float(max(grid.discretization[a] for a in axes))


def continuum_checks(study: Study, eq, field, vals: dict, coarse: dict | None, messages=()) -> list:
    """Negative densities, mass at artificial box edges, resolution of the physical lengths, exact results, the
    Richardson estimate of the discretisation error of the adapter's ``accuracy_keys`` (from ``coarse``, the
    summary values on a grid coarser by 2) and the model's warnings."""
    ad = study.adapter
    lim = limits(study)
    rho = eq.order_fields(field)["density"]
    g = rho.grid
    out = [T.negative_density(rho.data, limit=lim["negative_density"])]
    walls = ad.wall_edges(study)
    keys = ad.edge_keys(study)
    edges = [(a, side, keys[a] if a < len(keys) else f"axis {a}") for a in range(g.num_axes) if not g.periodic[a]
             for side in ("low", "high") if (a, side) not in walls]
    out += T.edge_mass(rho.data, edges, limit=lim["edge_mass"])
    out += T.resolution(_spacing(g), ad.trust_lengths(study), cells_per_length=lim["cells_per_length"])
    for name, err, what in ad.exact_checks(vals):
        out.append(T.exact(name, err, limit=lim["accuracy"], what=what))
    order = 2 if study["numerics"]["scheme"] == "central" else 1
    if coarse is not None:
        for k in ad.accuracy_keys:
            if _scalar(vals.get(k)) and _scalar(coarse.get(k)):
                out.append(T.richardson(k, vals[k], coarse[k], order, limit=lim["accuracy"]))
    out += warning_checks(messages)
    return out


def discretisation_errors(vals: dict, coarse: dict | None, order: int) -> dict:
    """``{key: absolute Richardson error estimate}`` of the scalar summary values present in both."""
    if coarse is None:
        return {}
    return {k: abs(v - coarse[k]) / (2.0 ** order - 1.0) for k, v in vals.items()
            if _scalar(v) and _scalar(coarse.get(k))}


def _scalar(v) -> bool:
    return isinstance(v, (int, float, np.floating)) and not isinstance(v, bool) and math.isfinite(v)


# ---------------------------------------------------------------------------------------------- particles
def ensemble_checks(study: Study, vals: dict, series: list, kind: str) -> list:
    """The relaxation of the sampled moments (studies with a steady continuum, whose comparison needs a stationary
    ensemble) and the ideal ensemble against the exact trap moments (``z_<k>``)."""
    ad = study.adapter
    lim = limits(study)
    out = []
    if study["numerics"]["solver"] == "steady" and len(series) > 1:
        times = [r["time"] for r in series]
        for key, label in ad.series_keys:
            if key in series[-1]:
                out.append(T.relaxed(key, times, [r[key][0] for r in series], [r[key][1] for r in series],
                                     limit=lim["relaxation"]))
    for k, z in vals.items():
        if k.startswith("z_") and _scalar(z):
            out.append(T.check(f"ensemble_exact_{k[2:]}", abs(z), lim["standard_errors"],
                               f"the particles' <{k[2:]}> is {z:+.1f} standard errors off the exact value: the time "
                               "step's O(dt) bias (lower ensemble.dt) or incomplete relaxation (raise ensemble.steps)"))
    return out


def compare_checks(study: Study, cmp_vals: dict, cont: dict, ens: dict, disc: dict, initial: tuple | None) -> list:
    """Every per-cell comparison (cells, chi^2 excess), the compared moments (continuum vs particles within the
    particles' standard error and the continuum's Richardson error ``disc`` in quadrature) and, for a time
    evolution, the initial moments of both sides (``initial = (continuum values, first series row)``)."""
    ad = study.adapter
    lim = limits(study)
    out = []
    for name, v in cmp_vals.items():
        if isinstance(v, dict) and "cells" in v and "chi2_per_dof" in v:
            out.append(T.cells(name, v["cells"]))
            if v["cells"] >= 1:
                out.append(T.chi2_excess(name, v["chi2_per_dof"], v.get("dof", v["cells"]),
                                         limit=lim["standard_errors"]))
    for k, label in ad.compare_moments:
        if _scalar(cont.get(k)) and k in ens and np.ndim(ens[k][0]) == 0:
            mean, se = float(ens[k][0]), float(ens[k][1])
            err = disc.get(k, 0.0)
            total = math.hypot(se, err)
            out.append(T.agreement(f"moment_{k}", cont[k], mean, total, limit=lim["standard_errors"], advice=(
                f"<{label}>: continuum {cont[k]:.5g} vs particles {mean:.5g} +- {se:.2g} (continuum error estimate "
                f"{err:.2g}): {abs(cont[k] - mean) / total if total > 0 else math.inf:.1f} standard errors apart; check "
                "the relaxation, the time step and the continuum's grid")))
    if initial is not None:
        c0, row = initial
        for key, label in ad.series_keys:
            label = label.strip("<>")
            if _scalar(c0.get(key)) and key in row and row[key][1] >= 0:
                mean, se = row[key]
                scale = max(se, 1e-3 * abs(c0[key]), 1e-12)
                out.append(T.agreement(f"initial_{key}", c0[key], mean, scale, limit=lim["standard_errors"], advice=(
                    f"the two sides start differently: <{label}>(0) = {c0[key]:.4g} (continuum) vs {mean:.4g} "
                    "(particles); give numerics.initial and ensemble.start the same initial density (remove "
                    "ensemble.start to sample the particles from the continuum's initial density)")))
    return out


def _matched(cont: dict, ens: dict):
    """``[(t, continuum values {key: v}, ensemble row)]`` at the times both sides sampled (within 1e-6 of t_end)."""
    series = cont.get("series") or {}
    times = np.asarray(series.get("time", []), float)
    if times.size == 0:
        return []
    tol = 1e-6 * max(float(times[-1]), 1e-300)
    out = []
    for row in ens["series"]:
        i = int(np.argmin(np.abs(times - row["time"]))) if times.size else 0
        if abs(times[i] - row["time"]) <= tol:
            out.append((float(times[i]), {k: v[i] for k, v in series.items() if k != "time"}, row))
    return out


def time_checks(study: Study, cont: dict, ens: dict) -> list:
    """A time evolution compared with particles: both end at the same time (``final_time``: |t_particles - t_end|
    over the ensemble's dt), and each compared moment agrees at every sample time both sides hold
    (``moment_series_<k>``: the largest |difference| over those times in standard errors, the continuum's final
    relative discretisation error scaled to each frame in quadrature)."""
    lim = limits(study)
    ad = study.adapter
    dt = study["ensemble"]["dt"]
    t_p = float(ens["series"][-1]["time"])
    t_c = float(cont.get("t_end", math.nan))
    out = [T.check("final_time", abs(t_p - t_c) / dt, 0.5,
                   f"the particles end at t = {t_p:.6g} and the continuum at t = {t_c:.6g}: make ensemble.steps * "
                   "ensemble.dt equal numerics.t_end")]
    matched = _matched(cont, ens)
    disc = cont.get("discretisation_error", {})
    for k, label in ad.compare_moments:
        pairs = [(t, c[k], row[k]) for t, c, row in matched if k in c and k in row]
        if len(pairs) < 2:
            continue
        rel = disc.get(k, 0.0) / abs(cont[k]) if _scalar(cont.get(k)) and cont[k] else 0.0
        zs = [abs(c - r[0]) / max(math.hypot(r[1], rel * abs(c)), 1e-300) for t, c, r in pairs[1:]]
        worst = int(np.argmax(zs))
        t, c, r = pairs[1:][worst]
        out.append(T.check(f"moment_series_{k}", zs[worst], lim["standard_errors"],
                           f"<{label}>(t) differs at t = {t:.4g}: continuum {c:.5g} vs particles {r[0]:.5g} +- "
                           f"{r[1]:.2g} ({zs[worst]:.1f} standard errors; {len(zs)} sample times compared)"))
    return out


def time_lines(study: Study, cont: dict, ens: dict) -> list:
    """Summary lines of the moments of both sides at the common sample times."""
    ad = study.adapter
    lines = []
    for k, label in ad.compare_moments:
        pairs = [(t, c[k], row[k]) for t, c, row in _matched(cont, ens) if k in c and k in row]
        if pairs:
            lines.append(f"<{label}>(t), continuum vs particles: " + ", ".join(
                f"t = {t:.3g}: {c:.4g} vs {r[0]:.4g} +- {r[1]:.2g}" for t, c, r in pairs))
    return lines


def series_checks(study: Study, series: dict) -> list:
    """A time evolution against the exact time-dependent moments (the adapter's ``exact_moment_series`` from the
    continuum's own initial moments): ``exact_series_<k>``, the largest relative error over the saved frames."""
    lim = limits(study)
    times = series.get("time", [])
    if len(times) < 2:
        return []
    want = study.adapter.exact_moment_series(study, times, {k: v[0] for k, v in series.items() if k != "time"})
    out = []
    for k, w in (want or {}).items():
        if k not in series:
            continue
        got, w = np.asarray(series[k], float)[1:], np.asarray(w, float)[1:]  # t = 0 is the initial condition
        scale = max(float(np.abs(w).max()), 1e-300)
        rel = np.abs(got - w) / np.maximum(np.abs(w), 1e-3 * scale)
        i = int(np.argmax(rel))
        out.append(T.check(f"exact_series_{k}", float(rel[i]), lim["accuracy"],
                           f"<{k}>(t) of the evolution is {rel[i]:.2%} off the exact closed hierarchy at t = "
                           f"{times[i + 1]:.4g} ({got[i]:.5g} vs {w[i]:.5g}): refine numerics.grid.shape or lower numerics.dt"))
    return out


def ensemble_series_checks(study: Study, ens_series: list, kind: str) -> list:
    """The ideal particles against the exact time-dependent moments from their own initial moments:
    ``ensemble_exact_series_<k>``, the largest |difference| over the sample times in standard errors."""
    if kind != "ideal" or len(ens_series) < 2:
        return []
    lim = limits(study)
    times = [r["time"] for r in ens_series]
    first = {k: v[0] for k, v in ens_series[0].items() if isinstance(v, list)}
    want = study.adapter.exact_moment_series(study, times, first)
    out = []
    for k, w in (want or {}).items():
        rows = [(t, r[k]) for t, r in zip(times, ens_series) if k in r]
        zs = [abs(m - wi) / se if se > 0 else (0.0 if m == wi else math.inf)
              for (t, (m, se)), wi in zip(rows[1:], np.asarray(w)[1:])]
        if not zs:
            continue
        i = int(np.argmax(zs))
        t, (m, se) = rows[1:][i]
        out.append(T.check(f"ensemble_exact_series_{k}", zs[i], lim["standard_errors"],
                           f"the particles' <{k}>(t) is {zs[i]:.1f} standard errors off the exact value at t = {t:.4g} "
                           f"({m:.5g} +- {se:.2g} vs {np.asarray(w)[1:][i]:.5g}): lower ensemble.dt"))
    return out
