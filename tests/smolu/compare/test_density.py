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
        assert cmp_.chi2_per_dof < 1 + 5 * np.sqrt(2 / cmp_.cells)  # chi^2/dof = 1 +- sqrt(2/dof)
        assert cmp_.max_abs_z < 5.5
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
