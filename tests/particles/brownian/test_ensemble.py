"""Ensembles: checkpoint/resume equals an uninterrupted run; estimators on known distributions."""

import numpy as np
import pytest

import particles
from particles.brownian import estimators as est
from particles import fields as F
from particles.brownian.ensemble import read_checkpoint, run_hydro_ensemble, run_ideal_ensemble

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
KW = dict(positions=np.zeros((2, 3)), orientations=[[1.0, 0, 0], [0, 1.0, 0]], realizations=50, kT=1.0, dt=1e-3,
          seed=3, v0=1.0, fields=F.HarmonicTraps(1.0), plane=(0, 0, 1))


def test_resume_equals_uninterrupted(tmp_path):
    full = run_ideal_ensemble(FLUID, n_steps=300, sample_every=100, **KW)
    ck = tmp_path / "run.h5"
    part = run_ideal_ensemble(FLUID, n_steps=170, sample_every=100, checkpoint=ck, checkpoint_every=50, **KW)
    assert part.state.step == 170
    state, params, times, *_ = read_checkpoint(ck)
    assert state.step == 170 and params["realizations"] == 50 and len(times) == 2  # samples at 100 and 170
    done = run_ideal_ensemble(FLUID, n_steps=300, sample_every=100, checkpoint=ck, checkpoint_every=50, **KW)
    np.testing.assert_array_equal(done.state.positions, full.state.positions)
    np.testing.assert_array_equal(done.state.orientations, full.state.orientations)
    np.testing.assert_array_equal(done.positions[-1], full.positions[-1])
    with pytest.raises(ValueError, match=r"different parameters \['dt'\]"):
        run_ideal_ensemble(FLUID, n_steps=400, checkpoint=ck, **{**KW, "dt": 2e-3})


def test_density_and_standard_errors_of_a_known_distribution(rng):
    """Uniform points in a box: c1 = N/V in every bin, and the reported SE matches the spread of
    independent repeats."""
    m, n = 400, 5
    pos = rng.uniform(0, 2, size=(m, n, 3))
    ori = np.tile([1.0, 0, 0], (m, n, 1))
    edges = [np.linspace(0, 2, 5), np.linspace(0, 2, 3)]
    c1, se = est.density(pos, ori, edges, names=("x", "y"))
    area = 4.0
    z = (c1 - n / area) / se
    assert np.all(np.abs(z) < 5)
    repeats = [est.density(rng.uniform(0, 2, size=(m, n, 3)), ori, edges, names=("x", "y"))[0] for _ in range(30)]
    np.testing.assert_allclose(np.std(repeats, axis=0, ddof=1).mean(), se.mean(), rtol=0.3)
    with pytest.raises(ValueError, match="unknown coordinate"):
        est.density(pos, ori, edges, names=("x", "w"))


def test_moments_msd_and_pair_correlation_of_ideal_gas(rng):
    m, n, box = 50, 60, 10.0
    pos = rng.uniform(0, box, size=(m, n, 3))
    edges = np.linspace(0.5, 4.5, 9)
    g = est.pair_correlation(pos, edges, box=box)
    expected = m * n * (n - 1) / box**3 * 4 / 3 * np.pi * np.diff(edges**3)  # ideal-gas pair counts
    assert np.all(np.abs(g - 1) < 5 / np.sqrt(expected))  # Poisson error of the counts
    g_open = est.pair_correlation(pos, edges)  # normalised by a shuffled copy: two Poisson errors
    assert np.all(np.abs(g_open - 1) < 5 * np.sqrt(2 / expected))
    ori = rng.normal(size=(m, n, 3))
    ori /= np.linalg.norm(ori, axis=-1, keepdims=True)
    cos_edges = np.linspace(-1, 1, 5)
    g2 = est.pair_correlation(pos, edges, box=box, orientations=ori, cos_edges=cos_edges)
    assert g2.shape == (8, 4)
    assert np.all(np.abs(g2 - 1) < 5 / np.sqrt(expected[:, None] / 4))  # random orientations: flat in cos
    gauss = rng.normal(size=(4000, 1, 3)) * 0.7
    mo = est.moments(gauss, np.tile([0, 0, 1.0], (4000, 1, 1)))
    np.testing.assert_allclose(mo["x2"][0], 0.49, atol=5 * mo["x2"][1].max())
    np.testing.assert_allclose(mo["x4"][0], 3 * 0.49**2, atol=5 * mo["x4"][1].max())
    steps = np.cumsum(rng.normal(size=(20, 500, 1, 3)), axis=0)
    msd, se = est.mean_square_displacement(np.concatenate([np.zeros((1, 500, 1, 3)), steps]))
    assert np.all(np.abs(msd - 3 * np.arange(21)) <= 5 * se + 1e-12)


def test_orientation_resolved_pair_correlation_of_independent_particles(rng):
    """g(r, cos) = 1 for independent particles (a) in a periodic square, whose uniform directions make cos
    arcsine-distributed in 2D (the shell fraction is -d arccos/pi, not d cos/2), and (b) in a trap where each
    particle points away from the centre: the shuffled reference must move a particle's orientation with it
    (the old reference did not: g(r, cos) came out 0.27 ... 1.9)."""
    m, n, box = 400, 30, 12.0
    pos = np.zeros((m, n, 3))
    pos[..., :2] = rng.uniform(0, box, size=(m, n, 2))
    th = rng.uniform(0, 2 * np.pi, size=(m, n))
    ori = np.stack([np.cos(th), np.sin(th), 0 * th], -1)
    edges = np.linspace(0.5, 3.5, 4)
    cos_edges = np.linspace(-1, 1, 5)
    g2 = est.pair_correlation(pos, edges, box=box, orientations=ori, cos_edges=cos_edges, dim=2)
    counts = m * n * (n - 1) / box**2 * np.pi * np.diff(edges**2)[:, None] / 4
    assert np.all(np.abs(g2 - 1) < 5 / np.sqrt(counts * 0.6)), g2
    # (b) a trap, orientations along the position (outward) plus noise
    pos = np.zeros((4000, 3, 3))
    pos[..., :2] = rng.normal(size=(4000, 3, 2)) * 2.0
    phi = np.arctan2(pos[..., 1], pos[..., 0]) + rng.normal(size=(4000, 3)) * 0.5
    ori = np.stack([np.cos(phi), np.sin(phi), 0 * phi], -1)
    g2 = est.pair_correlation(pos, np.linspace(0, 4, 3), orientations=ori, cos_edges=cos_edges, dim=2)
    assert np.all(np.abs(g2 - 1) < 0.1), g2


def test_hdf5_round_trip(tmp_path):
    est.save(tmp_path / "r.h5", "moments", params={"k": 1.5}, x2=np.arange(3.0))
    arrays, params = est.load(tmp_path / "r.h5", "moments")
    np.testing.assert_array_equal(arrays["x2"], np.arange(3.0))
    assert params == {"k": 1.5}


def test_density_on_a_py_pde_grid(rng):
    import pde

    grid = pde.CartesianGrid([(-2, 2), (0, 2 * np.pi)], [8, 6], periodic=[False, True])
    edges = est.edges_from_grid(grid)
    np.testing.assert_allclose(edges[0], np.linspace(-2, 2, 9))
    np.testing.assert_allclose(np.diff(edges[1]), grid.discretization[1])
    m = 3000
    th = rng.uniform(0, 2 * np.pi, size=(m, 1))
    ori = np.stack([np.cos(th), np.sin(th), 0 * th], -1)
    pos = np.zeros((m, 1, 3))
    pos[..., 0] = rng.uniform(-2, 2, size=(m, 1))
    c1, se = est.density(pos, ori, edges, names=("x", "theta"))
    assert c1.shape == grid.shape
    assert np.all(np.abs(c1 - 1 / (4 * 2 * np.pi)) < 5 * se)
    assert (c1 * np.prod(grid.discretization)).sum() == pytest.approx(1.0)  # all particles binned


def test_hydro_resume_equals_uninterrupted(tmp_path):
    kw = dict(positions=np.array([[0.0, 0, 0], [3.0, 0, 0]]), orientations=[[1.0, 0, 0], [0, 1.0, 0]], realizations=2,
              kT=1.0, dt=1e-3, seed=5, fields=F.HarmonicTraps(1.0, [[0.0, 0, 0], [3.0, 0, 0]]), v0=1.0, slip=dict(V2s=0.5))
    full = run_hydro_ensemble(FLUID, n_steps=40, **kw)
    ck = tmp_path / "hydro.h5"
    run_hydro_ensemble(FLUID, n_steps=25, checkpoint=ck, checkpoint_every=10, **kw)
    done = run_hydro_ensemble(FLUID, n_steps=40, checkpoint=ck, **kw)
    np.testing.assert_array_equal(done.state.positions, full.state.positions)
    np.testing.assert_array_equal(done.state.orientations, full.state.orientations)
