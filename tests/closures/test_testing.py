"""Closure testing on synthetic ensembles whose c2 is known."""

import numpy as np
import pytest

import particles
from closures.testing import evaluate_closures, measure, pair_velocities
from particles.brownian.monolayer import make_monolayer_integrator
from particles.fields import HarmonicTraps
from smolu.models.abp2d import make_grid

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
WALL = particles.Wall(radius=1.0, viscosity=1 / (8 * np.pi)).monolayer(1.5)
# the unbounded fluid and two monolayers above plane boundaries (issue 12): the same closure tests apply unchanged
GEOMETRIES = {"unbounded": FLUID, "wall_h1.5": WALL,
              "free_surface_h2": particles.FreeSurface(radius=1.0, viscosity=1 / (8 * np.pi)).monolayer(2.0)}


def _independent(m, n, sigma, seed=1):
    rng = np.random.default_rng(seed)
    pos = np.zeros((m, n, 3))
    pos[..., :2] = rng.normal(scale=sigma, size=(m, n, 2))
    th = rng.uniform(0, 2 * np.pi, (m, n))
    return pos, np.stack([np.cos(th), np.sin(th), 0 * th], -1)


@pytest.mark.parametrize("name", GEOMETRIES)
def test_pair_velocities_are_the_hydrodynamic_part_of_one_step(name):
    """kT = 0: U_i equals (displacement of one deterministic monolayer step)/dt minus the self term
    (mu_T = mu_par(h) above a boundary)."""
    FLUID = GEOMETRIES[name]
    pos, ori = _independent(3, 4, 2.0)
    k, dt = 0.5, 1e-4
    init, step = make_monolayer_integrator(FLUID, kT=0.0, dt=dt, fields=HarmonicTraps(k))
    st = step(init(pos, ori, seed=0), 1)
    u = pair_velocities(FLUID, pos, kT=0.0, forces=-k * pos[..., :2])
    want = (st.positions - pos)[..., :2] / dt - FLUID.mu_t * (-k * pos[..., :2])
    assert np.allclose(u[..., :2], want, rtol=1e-9, atol=1e-12)
    th0, th1 = np.arctan2(ori[..., 1], ori[..., 0]), np.arctan2(st.orientations[..., 1], st.orientations[..., 0])
    assert np.allclose(u[..., 2], np.angle(np.exp(1j * (th1 - th0))) / dt, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("name", ["unbounded", "wall_h1.5"])
def test_independent_particles_select_the_mean_field_closure(name):
    """Particles drawn independently from c1: c2 = (1 - 1/N) c1 c1 exactly, so the mean-field (and the measured,
    tabulated g ~ 1) closure reproduce the measured two-body velocity within statistics; excluded volume does not."""
    FLUID = GEOMETRIES[name]
    m, n, k = 8000, 5, 0.5
    pos, ori = _independent(m, n, 2.0)
    grid = make_grid((-7, 7), (-7, 7), (24, 24, 4))
    x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
    rep = evaluate_closures(FLUID, grid, pos, ori, kT=1.0, forces=-k * pos[..., :2], force_cells=np.stack([-k * x, -k * y]),
                            min_counts=100)
    tol = 1 + 4 * np.sqrt(2 / (3 * rep.cells))
    assert rep.cells > 50
    assert rep.chi2_per_dof["mean_field"] < tol
    assert rep.chi2_per_dof["tabulated"] < tol
    assert rep.chi2_per_dof["excluded_volume"] > 10
    rc, g = rep.g
    assert np.nanmax(np.abs(g[rc < 6] - 1)) < 0.1


def test_the_wall_two_body_velocity_is_not_the_unbounded_one():
    """The closure test sees the boundary: the two-body velocity measured above a wall (h = 1.5 b; pair
    mobilities screened by the images) is predicted within statistics by the mean field built on the wall's
    kernels and rejected (chi2/dof more than 20 of its standard deviations above 1; measured 3.88 over 3 x 247 cells,
    sd 0.052; the wall closure 1.06) by the same closure built on the unbounded fluid's."""
    from closures.registry import get
    from closures.testing import measured_density, predict

    m, n, k = 40000, 5, 0.5
    pos, ori = _independent(m, n, 2.0)
    grid = make_grid((-7, 7), (-7, 7), (24, 24, 4))
    x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
    cells = np.stack([-k * x, -k * y])
    rep = evaluate_closures(WALL, grid, pos, ori, kT=1.0, forces=-k * pos[..., :2], force_cells=cells,
                            min_counts=100, closures=("mean_field",))
    tol = 1 + 4 * np.sqrt(2 / (3 * rep.cells))
    assert rep.chi2_per_dof["mean_field"] < tol
    bulk = predict(get("mean_field", n_particles=n), FLUID, grid, measured_density(grid, pos, ori), kT=1.0,
                   force_cells=cells)
    use = (rep.counts >= 100) & np.all(np.isfinite(rep.standard_error), axis=0)
    z = (bulk - rep.measured) / rep.standard_error
    assert np.mean(z[:, use] ** 2) > 1 + 20 * np.sqrt(2 / (3 * rep.cells)), rep.cells


def test_measure_standard_errors():
    """A per-particle value equal to x + noise of known variance: the cell means and their SE."""
    rng = np.random.default_rng(2)
    grid = make_grid((-2, 2), (-2, 2), (4, 4, 4))
    pos = np.zeros((4000, 3, 3))
    pos[..., :2] = rng.uniform(-2, 2, size=(4000, 3, 2))
    val = rng.normal(size=(4000, 3, 1))
    mean, se, counts = measure(grid, pos, val, batches=20)
    assert counts.sum() == 12000
    expected_se = 1 / np.sqrt(counts)
    assert np.all(np.abs(mean[0]) < 5 * expected_se)
    ratio = se[0] / expected_se  # 20 batches: each SE has ~16 % noise
    assert abs(ratio.mean() - 1) < 0.1 and np.all((ratio > 0.5) & (ratio < 2))
    with pytest.raises(ValueError, match="realizations"):
        measure(grid, pos[:10], val[:10], batches=20)
