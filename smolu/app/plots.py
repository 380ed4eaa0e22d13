"""Figures of a results folder (matplotlib, Agg backend): density maps, radial and height profiles with
error bars, particle-vs-continuum panels, time series of moments, and a movie of an evolution.

The ``plot_*`` functions read only the files of the folder (:mod:`smolu.app.results`), so ``smolu plot FOLDER``
redraws everything a run drew. The drawing functions (``density_map``, ``profile``, ``moment_series``,
``particles_vs_continuum``) take arrays and an Axes/Figure and are usable on their own.
"""

from __future__ import annotations

import json
import logging
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .results import atomic_path, read_fields  # noqa: E402
from .study import NotAvailableError, Study  # noqa: E402

__all__ = ["density_map", "profile", "moment_series", "particles_vs_continuum", "plot_continuum", "plot_ensemble",
           "plot_compare", "plot_folder", "write_movie"]

log = logging.getLogger("smolu")


def _save(fig, path) -> pathlib.Path:
    path = pathlib.Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
    log.info("wrote %s", path)
    return path


def _study(folder) -> Study:
    folder = pathlib.Path(folder)
    p = folder / "study.json"
    if not p.exists():
        raise FileNotFoundError(f"{folder} is not a results folder (no study.json)")
    return Study(json.loads(p.read_text())["study"])


# ---------------------------------------------------------------------------------------------- drawing
def density_map(ax, data, extent, *, title="", xlabel="x / b", ylabel="y / b", vmin=0.0, vmax=None, cmap="magma",
                colorbar=True):
    """``data`` (nx, ny) as an image over ``extent = [x0, x1, y0, y1]`` (first axis horizontal)."""
    im = ax.imshow(np.asarray(data).T, origin="lower", extent=extent, vmin=vmin, vmax=vmax, cmap=cmap,
                   aspect="auto")
    ax.set_title(title)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if colorbar:
        ax.figure.colorbar(im, ax=ax, shrink=0.8)
    return im


def profile(ax, x, continuum=None, particles=None, se=None, *, xlabel="", ylabel="", title="", log_y=False):
    """A continuum line and particle points with +- 1 standard error bars."""
    if particles is not None:
        ax.errorbar(x, particles, yerr=se, fmt="o", ms=3, label="particles (+- 1 SE)")
    if continuum is not None:
        ax.plot(x, continuum, "-", label="continuum")
    if log_y:
        ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if particles is not None and continuum is not None:
        ax.legend()


def moment_series(ax, t, mean, se=None, *, exact=None, label="", ylabel=""):
    """A moment against time with error bars, and its exact stationary value as a dashed line."""
    if se is None:
        ax.plot(t, mean, "-o", ms=3, label=label)
    else:
        ax.errorbar(t, mean, yerr=se, fmt="-o", ms=3, label=label)
    if exact is not None:
        ax.axhline(exact, ls="--", color="k", lw=1, label="exact (stationary)")
    ax.set_xlabel("t")
    ax.set_ylabel(ylabel)
    ax.legend()


def particles_vs_continuum(xy, extent, xc, *, title=""):
    """The four panels of a 2D comparison: particle and continuum c(x, y), the profile through y = 0 with
    error bars, and the map of z-scores. ``xy`` holds ``particles``, ``standard_error``, ``continuum``, ``z``
    arrays (nx, ny) and ``chi2_per_dof``."""
    fig, ax = plt.subplots(2, 2, figsize=(11, 9.5), constrained_layout=True)
    vmax = float(max(np.nanmax(xy["particles"]), np.nanmax(xy["continuum"])))
    density_map(ax[0, 0], xy["particles"], extent, title="particles: c(x, y)", vmax=vmax)
    density_map(ax[0, 1], xy["continuum"], extent, title="continuum: c(x, y)", vmax=vmax)
    row = xy["particles"].shape[1] // 2
    sl = slice(row - 1, row + 1) if xy["particles"].shape[1] % 2 == 0 else slice(row, row + 1)
    prof_p = xy["particles"][:, sl].mean(axis=1)
    prof_se = np.sqrt((xy["standard_error"][:, sl] ** 2).sum(axis=1)) / (sl.stop - sl.start)
    profile(ax[1, 0], xc, xy["continuum"][:, sl].mean(axis=1), prof_p, prof_se, xlabel="x / b (y = 0)",
            ylabel="c", title="density profile through the centre")
    density_map(ax[1, 1], xy["z"], extent, title=f"z = (particles - continuum)/SE: chi2/dof = "
                f"{xy['chi2_per_dof']:.2f}", vmin=-4, vmax=4, cmap="RdBu_r")
    if title:
        fig.suptitle(title)
    return fig


# ---------------------------------------------------------------------------------------------- folders
def plot_continuum(folder, *, movie: bool = False) -> list[pathlib.Path]:
    """continuum.png (density maps and profiles of the last frame), continuum_moments.png (moments against
    time, evolutions only) and movie.mp4 (``movie``) from fields.h5."""
    folder = pathlib.Path(folder)
    study = _study(folder)
    times, fields, info = read_fields(folder / "fields.h5")
    when = "steady state" if info.get("solver") == "steady" else f"t = {times[-1]:g}"
    field = fields[-1]
    g = field.grid
    out = []
    m = study.model
    if m == "abp2d":
        from ..models.abp2d import ABP2D

        of = ABP2D.order_fields(field)
        (x0, x1), (y0, y1), _ = g.axes_bounds
        fig, ax = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
        density_map(ax[0], of["rho"], [x0, x1, y0, y1], title=f"rho(x, y), {when}")
        pol = of["polarisation"]
        density_map(ax[1], np.hypot(pol[0], pol[1]), [x0, x1, y0, y1], title="|P(x, y)|", cmap="viridis")
        step = max(1, g.shape[0] // 16)
        xc, yc = g.axes_coords[0], g.axes_coords[1]
        ax[1].quiver(xc[::step], yc[::step], pol[0][::step, ::step].T, pol[1][::step, ::step].T, color="w")
        profile(ax[2], yc, of["rho"].sum(axis=0) * g.discretization[0] / (x1 - x0), xlabel="y / b",
                ylabel="rho(y) (x-averaged)", title="profile along y")
        out.append(_save(fig, folder / "continuum.png"))
        if len(times) > 1:
            mo = [ABP2D.moments(f, _trap_centre(study)) for f in fields]
            fig, ax = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
            moment_series(ax[0], times, [q["r2"] for q in mo], exact=_exact(study, "r2"), label="continuum",
                          ylabel="<r^2>")
            moment_series(ax[1], times, [q["r_dot_p"] for q in mo], exact=_exact(study, "r_dot_p"),
                          label="continuum", ylabel="<r.p>")
            out.append(_save(fig, folder / "continuum_moments.png"))
    elif m == "height3d":
        from ..models.height3d import ABPHeight3D

        rho, pol = ABPHeight3D.profiles(field)
        z = g.axes_coords[0]
        fig, ax = plt.subplots(1, 3, figsize=(15, 4.4), constrained_layout=True)
        (z0, z1), (u0, u1) = g.axes_bounds
        density_map(ax[0], field.data, [z0, z1, u0, u1], title="c(z, cos theta)", xlabel="z / b",
                    ylabel="cos theta")
        profile(ax[1], z, rho, xlabel="z / b", ylabel="rho(z)", title="height profile", log_y=True)
        profile(ax[2], z, pol, xlabel="z / b", ylabel="<p_z>(z)", title="polar order")
        out.append(_save(fig, folder / "continuum.png"))
    elif m == "trap3d":
        r, u = g.axes_coords
        (r0, r1), (u0, u1) = g.axes_bounds
        rho_r = field.data.sum(axis=1) * g.discretization[1]
        with np.errstate(invalid="ignore", divide="ignore"):
            mean_u = np.where(rho_r > 0, (field.data @ u) * g.discretization[1] / rho_r, np.nan)
        fig, ax = plt.subplots(1, 3, figsize=(15, 4.4), constrained_layout=True)
        density_map(ax[0], field.data, [r0, r1, u0, u1], title="rho(r, R_hat.p)", xlabel="r / b",
                    ylabel="R_hat . p")
        profile(ax[1], r, rho_r, xlabel="r / b", ylabel="rho(r) (per unit r)", title="radial density")
        profile(ax[2], r, mean_u, xlabel="r / b", ylabel="<R_hat.p>(r)", title="radial polar order")
        out.append(_save(fig, folder / "continuum.png"))
    else:
        fig, ax = plt.subplots(1, 3, figsize=(15, 4.2), constrained_layout=True)
        for a, (name, coords) in enumerate(zip("xyz", g.axes_coords)):
            other = tuple(b for b in range(3) if b != a)
            marg = field.data.sum(axis=other) * float(np.prod([g.discretization[b] for b in other]))
            profile(ax[a], coords, marg, xlabel=f"{name} / b", ylabel=f"c({name})", title=f"marginal along {name}")
        out.append(_save(fig, folder / "continuum.png"))
    if movie and len(times) > 1:
        try:
            out.append(write_movie(folder / "movie.mp4", times, fields, model=m))
        except NotAvailableError as e:
            log.warning("no movie: %s", e)
    return out


def _trap_centre(study):
    t = study["physics"]["trap"]
    return tuple(t["centre"]) if t and t.get("centre") else (0.0, 0.0)


def _exact(study, key):
    """Exact stationary trap moment where it applies, else None."""
    import math

    from particles import exact

    ph = study["physics"]
    t = ph["trap"]
    if not t or study.model not in ("abp2d", "trap3d"):
        return None
    if study.model == "abp2d" and (any(ph.get("force") or []) or ph.get("torque") or ph.get("omega")
                                   or ph.get("gravity") or ph.get("walls")):
        return None
    mu_t = 1 / (6 * math.pi * ph["viscosity"] * ph["radius"])
    mu_r = 1 / (8 * math.pi * ph["viscosity"] * ph["radius"] ** 3)
    d = 2 if study.model == "abp2d" else 3
    return exact.trap_moments(d, ph["kT"] * mu_t, ph["kT"] * mu_r, ph["v0"], mu_t * t["stiffness"])[key]


def plot_ensemble(folder) -> list[pathlib.Path]:
    """ensemble_moments.png (moments against time with standard errors and exact values) and
    ensemble_density.png (the particle density on the continuum cells) from ensemble.h5."""
    from particles.brownian import estimators

    folder = pathlib.Path(folder)
    study = _study(folder)
    series, _ = estimators.load(folder / "ensemble.h5", "series")
    dens, dparams = estimators.load(folder / "ensemble.h5", "density")
    t = series["time"]
    height = study.model == "height3d"
    keys = (("z", "<z>"), ("p_z", "<p_z>")) if height else (("r2", "<r^2>"), ("r_dot_p", "<r.p>"))
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    for a, (k, label) in zip(ax, keys):
        moment_series(a, t, series[k][:, 0], series[k][:, 1], exact=None if height else _exact(study, k),
                      label="particles", ylabel=label)
    out = [_save(fig, folder / "ensemble_moments.png")]
    names = dparams["names"]
    c1, se = dens["c1"], dens["se"]
    edges = [dens[f"edges_{n}"] for n in names]
    fig, ax = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    if len(names) >= 2:
        h = [np.diff(e)[0] for e in edges]
        c2 = c1.sum(axis=tuple(range(2, c1.ndim))) * float(np.prod(h[2:])) if c1.ndim > 2 else c1
        density_map(ax[0], c2, [edges[0][0], edges[0][-1], edges[1][0], edges[1][-1]],
                    title=f"particles: c({names[0]}, {names[1]})", xlabel=names[0], ylabel=names[1])
        axis = tuple(range(1, c1.ndim))
        marg = c1.sum(axis=axis) * float(np.prod(h[1:]))
        # the standard error of a sum over cells needs per-realization counts; show the largest cell SE scaled
        se_m = np.sqrt((se**2).sum(axis=axis)) * float(np.prod(h[1:]))
        centres = 0.5 * (edges[0][1:] + edges[0][:-1])
        profile(ax[1], centres, particles=marg, se=se_m, xlabel=names[0], ylabel=f"c({names[0]})",
                title=f"marginal along {names[0]} (error bars: cell SEs in quadrature)", log_y=height)
    else:
        centres = 0.5 * (edges[0][1:] + edges[0][:-1])
        profile(ax[0], centres, particles=c1, se=se, xlabel=names[0], ylabel=f"c({names[0]})",
                title="radial density (per unit r)")
        ax[1].axis("off")
    out.append(_save(fig, folder / "ensemble_density.png"))
    return out


def plot_compare(folder) -> list[pathlib.Path]:
    """compare.png: particles vs continuum on the same cells, from compare.h5 and fields.h5."""
    from particles.brownian import estimators

    folder = pathlib.Path(folder)
    study = _study(folder)
    _, fields, _ = read_fields(folder / "fields.h5")
    g = fields[-1].grid
    out = []
    if study.model == "abp2d":
        arrays, params = estimators.load(folder / "compare.h5", "xy")
        (x0, x1), (y0, y1), _ = g.axes_bounds
        fig = particles_vs_continuum({**arrays, "chi2_per_dof": params["chi2_per_dof"]}, [x0, x1, y0, y1],
                                     g.axes_coords[0], title=f"{study.name}: particles vs continuum")
        out.append(_save(fig, folder / "compare.png"))
    elif study.model == "height3d":
        arrays, params = estimators.load(folder / "compare.h5", "zu")
        z = g.axes_coords[0]
        hu = g.discretization[1]
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
        profile(ax[0], z, arrays["continuum"].sum(axis=1) * hu, arrays["particles"].sum(axis=1) * hu,
                np.sqrt((arrays["standard_error"] ** 2).sum(axis=1)) * hu, xlabel="z / b", ylabel="rho(z)",
                title="height profile", log_y=True)
        (z0, z1), (u0, u1) = g.axes_bounds
        density_map(ax[1], arrays["z"], [z0, z1, u0, u1], title=f"z-scores: chi2/dof = {params['chi2_per_dof']:.2f}",
                    xlabel="z / b", ylabel="cos theta", vmin=-4, vmax=4, cmap="RdBu_r")
        out.append(_save(fig, folder / "compare.png"))
    if (folder / "hydro.h5").exists():
        out.append(plot_hydrodynamics(folder))
    return out


def plot_hydrodynamics(folder) -> pathlib.Path:
    """hydro.png: radial densities of N trapped particles with RPY hydrodynamics (+- 1 SE) against the continuum
    without and with the mean-field closure, from hydro.h5."""
    from particles.brownian import estimators

    folder = pathlib.Path(folder)
    a, p = estimators.load(folder / "hydro.h5", "radial")
    rc = 0.5 * (a["r_edges"][1:] + a["r_edges"][:-1])
    fig, ax = plt.subplots(figsize=(6.4, 4.6), constrained_layout=True)
    ax.errorbar(rc, a["particles"], yerr=a["particles_se"], fmt="o", ms=3,
                label=f"particles, RPY hydrodynamics: <r^2> = {p['r2_particles']:.3f} +- {p['r2_particles_se']:.3f}")
    ax.plot(rc, a["continuum_ideal"], "-", label=f"continuum, no HI: <r^2> = {p['r2_continuum_ideal']:.3f} "
                                                  f"(exact {p['r2_exact_ideal']:.3f})")
    ax.plot(rc, a["continuum_mean_field"], "--", label=f"continuum, mean-field HI: <r^2> = "
                                                      f"{p['r2_continuum_mean_field']:.3f}")
    if "continuum_tabulated" in a:
        ax.plot(rc, a["continuum_tabulated"], ":", lw=2, label=f"continuum, HI with the particles' g(r): <r^2> = "
                                                               f"{p['r2_continuum_tabulated']:.3f}")
    if "continuum_tabulated_oriented" in a:
        ax.plot(rc, a["continuum_tabulated_oriented"], "-.", label="continuum, HI with the particles' g(r, cos): "
                f"<r^2> = {p['r2_continuum_tabulated_oriented']:.3f}")
    ax.set_xlabel("r / b")
    ax.set_ylabel("rho(r) (particles per area)")
    ax.set_title(f"N = {int(p['n_particles'])} active spheres per trap, M = {int(p['realizations'])}")
    ax.legend(fontsize=8)
    return _save(fig, folder / "hydro.png")


def plot_folder(folder, *, movie: bool = False) -> list[pathlib.Path]:
    """Redraw every figure whose data the folder holds."""
    folder = pathlib.Path(folder)
    _study(folder)
    out = []
    if (folder / "fields.h5").exists():
        out += plot_continuum(folder, movie=movie)
    if (folder / "ensemble.h5").exists():
        out += plot_ensemble(folder)
    if (folder / "compare.h5").exists() and (folder / "fields.h5").exists():
        out += plot_compare(folder)
    if not out:
        raise FileNotFoundError(f"{folder} holds no results to plot (fields.h5, ensemble.h5)")
    return out


def write_movie(path, times, fields, *, model: str = "abp2d", fps: int = 8) -> pathlib.Path:
    """An mp4 of the density of each frame (abp2d: rho(x, y); others: the field) with the ffmpeg binary
    of the optional ``imageio-ffmpeg`` package (``pip install "smolu[movie]"``)."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise NotAvailableError("movies need the optional package imageio-ffmpeg: pip install \"smolu[movie]\"") \
            from None
    path = pathlib.Path(path)
    g = fields[0].grid
    if model == "abp2d":
        from ..models.abp2d import ABP2D

        maps = [ABP2D.order_fields(f)["rho"] for f in fields]
        extent = [*g.axes_bounds[0], *g.axes_bounds[1]]
    else:
        maps = [f.data if f.data.ndim == 2 else f.data.sum(axis=2) for f in fields]
        extent = [*g.axes_bounds[0], *g.axes_bounds[1]]
    vmax = float(max(np.max(m) for m in maps))
    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    im = density_map(ax, maps[0], extent, vmax=vmax, title="")
    fig.canvas.draw()
    w, h = fig.canvas.get_width_height()
    with atomic_path(path) as tmp:
        writer = imageio_ffmpeg.write_frames(str(tmp), (w, h), fps=fps, macro_block_size=1, output_params=["-f", "mp4"])
        writer.send(None)
        for t, m in zip(times, maps):
            im.set_data(np.asarray(m).T)
            ax.set_title(f"t = {t:.3g}")
            fig.canvas.draw()
            writer.send(np.asarray(fig.canvas.buffer_rgba())[..., :3].tobytes())
        writer.close()
    plt.close(fig)
    log.info("wrote %s", path)
    return path
