"""Particle vs continuum: 2D ABPs in a harmonic trap, ensemble against the steady state on the same cells."""

import numpy as np
import pytest

import particles
from particles.brownian import forces as F
from particles.brownian.integrators import make_ideal_integrator
from smolu.abp2d import ABP2D, make_grid
from smolu.compare import compare_density

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
V0, K = 2.0, 0.75


@pytest.fixture(scope="module")
def ensemble():
    init, step = make_ideal_integrator(FLUID, kT=1.0, dt=2e-3, vs=V0, fields=F.HarmonicTraps(K), plane=(0, 0, 1))
    st = init(np.zeros((1, 3)), [[1.0, 0, 0]], realizations=50_000, seed=3)
    return step(st, 4000)  # 8 relaxation times


def test_trap_density_agrees_within_statistics(ensemble):
    grid = make_grid((-8, 8), (-8, 8), (40, 40, 20))
    c = ABP2D(FLUID, kT=1.0, v0=V0, trap_stiffness=K, scheme="central").steady_state(grid)
    for marginal in ((2,), (1,)):  # (x, y) and (x, theta) densities
        cmp_ = compare_density(c, ensemble.positions, ensemble.orientations, marginal=marginal)
        assert cmp_.cells > 200
        assert cmp_.chi2_per_dof < 1 + 5 * np.sqrt(2 / cmp_.cells)  # chi^2/dof = 1 +- sqrt(2/dof)
        assert cmp_.max_abs_z < 5.5
    # the metric discriminates: a continuum with a 20 % different speed is rejected
    wrong = ABP2D(FLUID, kT=1.0, v0=1.2 * V0, trap_stiffness=K, scheme="central").steady_state(grid)
    assert compare_density(wrong, ensemble.positions, ensemble.orientations, marginal=(2,)).chi2_per_dof > 2
