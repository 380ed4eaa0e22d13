"""Figures: the drawing functions show the data they are given, folders without results are refused, and
the movie is written when imageio-ffmpeg is there (a clear message when it is not)."""

import sys

import matplotlib.pyplot as plt
import numpy as np
import pde
import pytest

from smolu.app import plots
from smolu.models.abp2d import make_grid
from smolu.app.study import NotAvailableError


def test_particles_vs_continuum_panels_show_the_given_profiles(rng):
    nx, ny = 10, 8
    cont = rng.uniform(size=(nx, ny))
    part = cont + 0.01 * rng.normal(size=(nx, ny))
    se = np.full((nx, ny), 0.01)
    xy = {"particles": part, "standard_error": se, "continuum": cont, "z": (part - cont) / se, "chi2_per_dof": 1.02}
    xc = np.linspace(-1, 1, nx)
    fig = plots.particles_vs_continuum(xy, [-1, 1, -1, 1], xc)
    ax = fig.axes[:4]  # the four panels (colorbars follow)
    np.testing.assert_array_equal(ax[0].images[0].get_array(), part.T)
    np.testing.assert_array_equal(ax[1].images[0].get_array(), cont.T)
    prof = ax[2]  # the profile through the two middle rows (ny even)
    line = prof.get_lines()
    np.testing.assert_allclose(line[-1].get_ydata(), cont[:, 3:5].mean(axis=1), rtol=1e-15)
    np.testing.assert_allclose(line[0].get_ydata(), part[:, 3:5].mean(axis=1), rtol=1e-15)
    bars = prof.containers[0].lines[2][0].get_segments()
    np.testing.assert_allclose([s[1, 1] - s[0, 1] for s in bars], 2 * 0.01 / np.sqrt(2), rtol=1e-12)  # +- SE
    assert "chi2/dof = 1.02" in ax[3].get_title()
    plt.close(fig)


def test_moment_series_draws_the_exact_line():
    fig, ax = plt.subplots()
    plots.moment_series(ax, [0, 1, 2], [0.0, 1.0, 1.5], [0.1, 0.1, 0.1], exact=1.75, ylabel="<r^2>")
    exact_line = [ln for ln in ax.get_lines() if ln.get_linestyle() == "--"]
    assert len(exact_line) == 1 and exact_line[0].get_ydata()[0] == 1.75
    plt.close(fig)


def test_plot_folder_refuses_a_folder_without_results(tmp_path):
    with pytest.raises(FileNotFoundError, match="is not a results folder"):
        plots.plot_folder(tmp_path)


def _frames():
    grid = make_grid((-2, 2), (-2, 2), (8, 8, 4))
    x, y, _ = np.meshgrid(*grid.axes_coords, indexing="ij")
    return [0.0, 0.5, 1.0], [pde.ScalarField(grid, np.exp(-(x**2 + y**2) / (1 + t))) for t in (0.0, 0.5, 1.0)]


def test_movie_has_one_frame_per_field(tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    times, fields = _frames()
    path = plots.write_movie(tmp_path / "movie.mp4", times, fields)
    n_frames, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert n_frames == 3
    assert [p.name for p in tmp_path.iterdir()] == ["movie.mp4"]  # no temporary file left


def test_movie_without_imageio_ffmpeg_says_how_to_get_it(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    times, fields = _frames()
    with pytest.raises(NotAvailableError, match=r'pip install "smolu\[movie\]"'):
        plots.write_movie(tmp_path / "movie.mp4", times, fields)
    assert not list(tmp_path.iterdir())


def test_movie_scales_keep_a_decaying_density_visible():
    """A density whose peak falls 100x: per-frame scales follow each peak; the global one would draw the last frame
    at 1 % of the colour range; the log scale spans 4 decades below the overall peak."""
    maps = [np.full((4, 4), 1.0), np.full((4, 4), 0.01)]
    assert [s[1] for s in plots.movie_scales(maps, "frame")] == [1.0, 0.01]
    assert [s[1] for s in plots.movie_scales(maps, "global")] == [1.0, 1.0]
    lo, hi, log = plots.movie_scales(maps, "log")[1]
    assert log and hi == 1.0 and lo == pytest.approx(1e-4)
    with pytest.raises(ValueError, match="scale must be"):
        plots.movie_scales(maps, "linear")
