"""Figures of a results folder (matplotlib, object-oriented: :class:`matplotlib.figure.Figure` drawn by the Agg
canvas, no pyplot state, the user's backend left alone): density maps, radial and height profiles with error
bars, particle-vs-continuum panels, time series of moments, and a movie of an evolution.

The ``plot_*`` functions read only the files of the folder (:mod:`smolu.app.storage`), so ``smolu plot FOLDER``
redraws everything a run drew; what a figure shows for a model comes from its adapter
(:mod:`smolu.app.adapters`). The drawing functions (``density_map``, ``profile``, ``moment_series``,
``particles_vs_continuum``) take arrays and an Axes/Figure and are usable on their own.
"""

from __future__ import annotations

import logging
import pathlib

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .schema import NotAvailableError
from .storage import atomic_path, read_fields, read_study

__all__ = ["density_map", "profile", "moment_series", "particles_vs_continuum", "plot_continuum", "plot_ensemble",
           "plot_compare", "plot_hydrodynamics", "plot_folder", "write_movie", "movie_scales", "subplots"]

log = logging.getLogger("smolu")


def subplots(nrows: int = 1, ncols: int = 1, *, figsize=(6.4, 4.8), constrained_layout: bool = True, **kw):
    """``(Figure, axes)`` like ``pyplot.subplots``, but a free-standing Figure on an Agg canvas (no pyplot state,
    nothing to close)."""
    fig = Figure(figsize=figsize, constrained_layout=constrained_layout, **kw)
    FigureCanvasAgg(fig)
    return fig, fig.subplots(nrows, ncols)


def _save(fig, path) -> pathlib.Path:
    path = pathlib.Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    log.info("wrote %s", path)
    return path


def _adapter(study):
    from .adapters import get

    return get(study.model)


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
    fig, ax = subplots(2, 2, figsize=(11, 9.5))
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
    """continuum.png (the last frame; what it shows comes from the model's adapter), continuum_moments.png
    (moments against time, evolutions only) and movie.mp4 (``movie``) from fields.h5."""
    folder = pathlib.Path(folder)
    study = read_study(folder)
    times, fields, info = read_fields(folder / "fields.h5")
    when = "steady state" if info.get("solver") == "steady" else f"t = {times[-1]:g}"
    out = [_save(fig, folder / name) for name, fig in _adapter(study).plot_continuum(study, times, fields, when)]
    if movie and len(times) > 1:
        try:
            out.append(write_movie(folder / "movie.mp4", times, fields, model=study.model))
        except NotAvailableError as e:
            log.warning("no movie: %s", e)
    return out


def plot_ensemble(folder) -> list[pathlib.Path]:
    """ensemble_moments.png (moments against time with standard errors and exact values) and
    ensemble_density.png (the particle density on the continuum cells) from ensemble.h5."""
    from particles.brownian import estimators

    folder = pathlib.Path(folder)
    study = read_study(folder)
    ad = _adapter(study)
    series, _ = estimators.load(folder / "ensemble.h5", "series")
    dens, dparams = estimators.load(folder / "ensemble.h5", "density")
    t = series["time"]
    height = ad.log_density
    exact = ad.exact_trap_moments(study) or {}
    fig, ax = subplots(1, 2, figsize=(10, 4))
    for a, (k, label) in zip(ax, ad.series_keys):
        moment_series(a, t, series[k][:, 0], series[k][:, 1], exact=exact.get(k), label="particles", ylabel=label)
    out = [_save(fig, folder / "ensemble_moments.png")]
    names = dparams["names"]
    c1, se = dens["c1"], dens["se"]
    edges = [dens[f"edges_{n}"] for n in names]
    fig, ax = subplots(1, 2, figsize=(10, 4.2))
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
    """compare.png: particles vs continuum on the same cells (the model's adapter), from compare.h5 and fields.h5;
    hydro.png where the folder holds hydro.h5."""
    folder = pathlib.Path(folder)
    study = read_study(folder)
    _, fields, _ = read_fields(folder / "fields.h5")
    out = [_save(fig, folder / name) for name, fig in _adapter(study).plot_compare(study, folder, fields[-1].grid)]
    if (folder / "hydro.h5").exists():
        out.append(plot_hydrodynamics(folder))
    return out


def plot_hydrodynamics(folder) -> pathlib.Path:
    """hydro.png: radial densities of N trapped particles with RPY hydrodynamics (+- 1 SE) against the continuum
    without and with the mean-field closure (or, for the confined dipoles, the active pressure against the polar
    angle), from hydro.h5."""
    from particles.brownian import estimators

    import h5py

    folder = pathlib.Path(folder)
    with h5py.File(folder / "hydro.h5", "r") as f:
        dipoles = "dipoles" in f
    if dipoles:  # the confined dipoles' closure test: the active pressure on a sphere against the polar angle
        a, p = estimators.load(folder / "hydro.h5", "dipoles")
        fig, ax = subplots(figsize=(6.4, 4.6))
        ax.errorbar(a["theta"], a["pressure_particles"], yerr=a["pressure_particles_se"], fmt="o", ms=3,
                    label=f"particles, RPY + 2s: <z^2>/<x^2> = {p['anisotropy_particles'][0]:.4f} +- "
                          f"{p['anisotropy_particles'][1]:.4f}")
        ax.plot(a["theta"], a["pressure_continuum"], "-",
                label=f"continuum, mean field: <z^2>/<x^2> = {p['anisotropy_mean_field']:.4f}")
        ax.set_xlabel("polar angle theta")
        ax.set_ylabel(f"active pressure on |r| = {p['pressure_radius']:g}")
        ax.set_title(f"N = {int(p['n_particles'])} confined dipoles, M = {int(p['realizations'])}")
        ax.legend(fontsize=8)
        return _save(fig, folder / "hydro.png")
    a, p = estimators.load(folder / "hydro.h5", "radial")
    rc = 0.5 * (a["r_edges"][1:] + a["r_edges"][:-1])
    fig, ax = subplots(figsize=(6.4, 4.6))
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
    read_study(folder)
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


def movie_scales(maps, scale: str = "frame"):
    """``[(vmin, vmax, log?)]`` of each frame of a movie: ``"frame"`` rescales every frame to its own peak (a
    spreading or decaying density stays visible), ``"log"`` one logarithmic scale over 4 decades below the overall
    peak, ``"global"`` one linear scale to the overall peak."""
    if scale not in ("frame", "log", "global"):
        raise ValueError(f"scale must be 'frame', 'log' or 'global', got {scale!r}")
    top = float(max(np.max(m) for m in maps))
    if scale == "frame":
        return [(0.0, float(np.max(m)) or 1.0, False) for m in maps]
    if scale == "log":
        return [(1e-4 * top, top, True)] * len(maps)
    return [(0.0, top, False)] * len(maps)


def write_movie(path, times, fields, *, model: str | None = None, fps: int = 8, scale: str = "frame") -> pathlib.Path:
    """An mp4 of the density of each frame (``model``: its adapter's map, e.g. rho(x, y); None: the field, summed
    over its third axis) with the ffmpeg binary of the optional ``imageio-ffmpeg`` package
    (``pip install "smolu[movie]"``); ``scale`` as in :func:`movie_scales` (the title gives each frame's peak)."""
    try:
        import imageio_ffmpeg
    except ImportError:
        raise NotAvailableError("movies need the optional package imageio-ffmpeg: pip install \"smolu[movie]\"") \
            from None
    path = pathlib.Path(path)
    g = fields[0].grid
    if model is not None:
        from .adapters import get

        maps = [get(model).movie_map(f) for f in fields]
    else:
        maps = [f.data if f.data.ndim == 2 else f.data.sum(axis=2) for f in fields]
    extent = [*g.axes_bounds[0], *g.axes_bounds[1]]
    scales = movie_scales(maps, scale)
    fig, ax = subplots(figsize=(6.4, 4.8), dpi=100, constrained_layout=False)
    im = density_map(ax, maps[0], extent, vmax=scales[0][1], title="")
    if scales[0][2]:
        from matplotlib.colors import LogNorm

        im.set_norm(LogNorm(vmin=scales[0][0], vmax=scales[0][1]))
    fig.canvas.draw()
    w, h = fig.canvas.get_width_height()
    with atomic_path(path) as tmp:
        writer = imageio_ffmpeg.write_frames(str(tmp), (w, h), fps=fps, macro_block_size=1, output_params=["-f", "mp4"])
        writer.send(None)
        for t, m, (lo, hi, log_scale) in zip(times, maps, scales):
            data = np.asarray(m).T
            im.set_data(np.clip(data, lo, None) if log_scale else data)
            if not log_scale:
                im.set_clim(lo, hi)
            ax.set_title(f"t = {t:.3g}, peak {float(np.max(m)):.3g}")
            fig.canvas.draw()
            writer.send(np.asarray(fig.canvas.buffer_rgba())[..., :3].tobytes())
        writer.close()
    log.info("wrote %s", path)
    return path
