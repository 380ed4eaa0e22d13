"""Particle vs continuum: 2D ABPs in a harmonic trap, ensemble against the steady state on the same cells."""

import numpy as np
import pytest

import particles
from particles import fields as F
from particles.brownian.integrators import make_ideal_integrator
from smolu.models.abp2d import ABP2D, make_grid
from smolu.compare.density import compare_density

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
V0, K = 2.0, 0.75


@pytest.fixture(scope="module")
def ensemble():
    init, step = make_ideal_integrator(FLUID, kT=1.0, dt=2e-3, v0=V0, fields=F.HarmonicTraps(K), plane=(0, 0, 1))
    st = init(np.zeros((1, 3)), [[1.0, 0, 0]], realizations=50_000, seed=3)
    return step(st, 4000)  # 8 relaxation times


def test_trap_density_agrees_within_statistics(ensemble):
    grid = make_grid((-8, 8), (-8, 8), (40, 40, 20))
    c = ABP2D(FLUID, kT=1.0, v0=V0, fields=F.HarmonicTraps(K), scheme="central").steady_state(grid)
    for marginal in ((2,), (1,)):  # (x, y) and (x, theta) densities
        cmp_ = compare_density(c, ensemble.positions, ensemble.orientations, marginal=marginal)
        assert cmp_.cells > 200
        per_cell = cmp_.z[np.isfinite(cmp_.z)]
        assert np.mean(per_cell**2) < 1 + 5 * np.sqrt(2 / cmp_.cells)  # chi^2/dof = 1 +- sqrt(2/dof)
        assert np.max(np.abs(per_cell)) < 5.5
    # the pooled tail (cells expecting < 25 particles each, ~1200 together) holds 6 Poisson sigma more particles
    # than this grid's continuum: its h^2 error makes the density too compact (<x^4> -3.8 % at h = 0.4)
    assert compare_density(c, ensemble.positions, ensemble.orientations, marginal=(2,)).pooled_z > 3
    # the metric discriminates: a continuum with a 20 % different speed is rejected
    wrong = ABP2D(FLUID, kT=1.0, v0=1.2 * V0, fields=F.HarmonicTraps(K), scheme="central").steady_state(grid)
    assert compare_density(wrong, ensemble.positions, ensemble.orientations, marginal=(2,)).chi2_per_dof > 2


def test_sedimentation_particles_stay_in_the_continuum_steady_state():
    """ABPs sedimenting in the vertical xz-plane: start the ensemble from the continuum steady state
    (sampled cell by cell), evolve it for several relaxation times of the orientational modes; the
    (height, theta) density must stay equal to the continuum within the statistics (a wrong steady state
    would relax away from it)."""
    from particles import fields as F

    v0, w, lz = 2.0, 0.75, 24.0
    grid = make_grid((0, 1), (0, lz), (3, 64, 16), periodic=(True, False))
    field = ABP2D(FLUID, kT=1.0, v0=v0, fields=F.ConstantForce([0.0, -w, 0.0]), scheme="central").steady_state(grid)
    rng = np.random.default_rng(11)
    m = 60_000
    prob = field.data.sum(axis=0).ravel()
    cells = rng.choice(prob.size, size=m, p=prob / prob.sum())
    iy, it = np.unravel_index(cells, grid.shape[1:])
    hy, ht = grid.discretization[1:]
    z = (iy + rng.uniform(size=m)) * hy
    th = (it + rng.uniform(size=m)) * ht  # grid angle: p = (cos, sin) in (x, height)
    pos = np.stack([rng.uniform(size=m), np.zeros(m), z], 1)[:, None, :]
    ori = np.stack([np.cos(th), np.zeros(m), np.sin(th)], 1)[:, None, :]
    # the continuum has a hard no-flux wall at 0; the particles a stiff soft wall (penetration ~ 0.01)
    init, step = make_ideal_integrator(FLUID, kT=1.0, dt=1e-3, v0=v0, fields=F.Gravity(w) + F.HarmonicWall(300.0),
                                       plane=(0.0, 1.0, 0.0))
    st = step(init(pos, ori, seed=12), 3000)  # 3 / D_R
    p = st.positions[:, 0]
    o = st.orientations[:, 0]
    mapped_pos = np.stack([np.mod(p[:, 0], 1.0), p[:, 2], np.zeros(m)], 1)[:, None, :]
    mapped_ori = np.stack([o[:, 0], o[:, 2], np.zeros(m)], 1)[:, None, :]
    cmp_ = compare_density(field, mapped_pos, mapped_ori, marginal=(0,))
    # above the wall layer (the continuum's hard wall and the particles' soft wall differ within ~3 cells,
    # z < 3 = 2.6 sqrt(D_T/D_R)) the densities agree within the statistics
    above = grid.axes_coords[1] > 3.0
    z_above = cmp_.z[above]
    z_above = z_above[np.isfinite(z_above)]
    assert len(z_above) > 150
    assert np.mean(z_above**2) < 1 + 5 * np.sqrt(2 / len(z_above))
    assert cmp_.chi2_per_dof > np.mean(z_above**2)  # the wall layer is where they differ


def test_low_count_cells_are_pooled_not_dropped():
    """Particles drawn exactly from a continuum density: the pooled low-count bin agrees (|z| < 4); remove the
    particles of the tail only (where no cell reaches min_counts): the per-cell terms cannot see it, the pooled bin
    does (z far below -5)."""
    grid = make_grid((-6, 6), (-6, 6), (24, 24, 4))
    field = ABP2D(FLUID, kT=1.0, v0=0.0, fields=F.HarmonicTraps(1.0), scheme="central").steady_state(grid)
    rng = np.random.default_rng(5)
    m = 20_000
    prob = field.data.ravel()
    cells = rng.choice(prob.size, size=m, p=prob / prob.sum())
    ix, iy, it = np.unravel_index(cells, grid.shape)
    h = grid.discretization
    x = -6 + (ix + rng.uniform(size=m)) * h[0]
    y = -6 + (iy + rng.uniform(size=m)) * h[1]
    th = (it + rng.uniform(size=m)) * h[2]
    pos = np.stack([x, y, np.zeros(m)], 1)[:, None, :]
    ori = np.stack([np.cos(th), np.sin(th), np.zeros(m)], 1)[:, None, :]
    good = compare_density(field, pos, ori, marginal=(2,), min_counts=25.0)
    assert good.pooled_expected > 100 and abs(good.pooled_z) < 4
    moved = pos.copy()  # the tail particles moved off the grid: the same realizations, an empty tail
    moved[np.hypot(x, y) > 2.6, 0, :2] = 100.0
    cut = compare_density(field, moved, ori, marginal=(2,), min_counts=25.0)
    assert cut.pooled_z < -5 and cut.cells == good.cells


def test_cell_averages_of_point_values_are_exact_for_cubics():
    """c = x^2 + x^3 at cell centres: the cell average is c(x_c) + h^2/12 (1 + 3 x_c), which the h^2/24 c'' correction
    gives exactly in the interior (and periodic axes wrap)."""
    import pde

    from smolu.compare.density import cell_averages

    grid = pde.CartesianGrid([(0.0, 2.0), (0.0, 1.0)], [10, 4], periodic=[False, True])
    x = grid.axes_coords[0]
    h = grid.discretization[0]
    c = np.broadcast_to((x**2 + x**3)[:, None], grid.shape)
    e = np.linspace(0, 2, 11)
    exact = np.diff(e**3 / 3 + e**4 / 4) / h
    np.testing.assert_allclose(cell_averages(c, grid)[1:-1, 0], exact[1:-1], rtol=1e-12)
    np.testing.assert_allclose(cell_averages(c, grid)[:, 1], cell_averages(c, grid)[:, 0])  # periodic y: constant
