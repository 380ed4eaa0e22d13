"""Confined dipoles: continuum (mean field) against RPY particles with 2s pair flows."""

import numpy as np
import pytest

import particles
from particles.fields import SphericalConfinement
from smolu.compare.dipoles import compare_confined_dipoles
from smolu.models.dipoles3d import make_confinement_grid

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (6 * np.pi))
CONF = SphericalConfinement(4.0, 2.0)


def test_small_comparison_runs():
    res = compare_confined_dipoles(FLUID, kT=1.0, confinement=CONF, n_particles=6, V2s=1.0,
                                   grid=make_confinement_grid(6.0, 12), realizations=20, steps=50, dt=0.01,
                                   sample_every=10, samples=3, pressure_samples=5)
    assert res.anisotropy_continuum > 1 and res.anisotropy_particles_se > 0
    assert res.pressure_particles.shape == res.theta.shape == res.pressure_continuum.shape
    assert np.all(np.isfinite(res.pressure_particles)) and len(res.lines()) == 2
    with pytest.raises(ValueError, match="n_particles"):
        compare_confined_dipoles(FLUID, kT=1.0, confinement=CONF, n_particles=1, V2s=1.0,
                                 grid=make_confinement_grid(6.0, 8), realizations=4, steps=1, dt=0.01)


@pytest.mark.slow
@pytest.mark.parametrize("v2s", [-1.0, 1.0])
def test_contractile_oblate_extensile_prolate_particles_and_continuum(v2s):
    """Measured 2026-12-13 (N = 20, R = 4b, k_c = 2 kT/b^2, 20^3 cells, M = 600): <z^2>/<x^2> contractile
    0.7345 +- 0.0055 (particles) vs mean field 0.7559, the particles' g(r) 0.7584, their g(r, cos) 0.7254 (same g
    without pair forces 0.7501); extensile 1.3365 +- 0.0089 vs 1.3000, 1.2996, 1.3349 (1.3128). Same sign in all;
    the mean field misses the size by ~4 SE, the orientation-resolved g (cos = p . r^) gets it within 2 SE. The
    pressure on the enclosing sphere is higher at the equator (contractile) or at the poles (extensile) in both."""
    res = compare_confined_dipoles(FLUID, kT=1.0, confinement=CONF, n_particles=20, V2s=v2s,
                                   grid=make_confinement_grid(6.0, 20), realizations=600, steps=3000, dt=0.01,
                                   sample_every=100, samples=10, seed=3, pressure_samples=100)
    se = res.anisotropy_particles_se
    dev_p, dev_c = res.anisotropy_particles - 1, res.anisotropy_continuum - 1
    assert (dev_p > 0) == (v2s > 0) and (dev_c > 0) == (v2s > 0)
    assert abs(dev_p) > 20 * se
    assert abs(dev_c / dev_p - 1) < 0.15
    assert abs(res.anisotropy_continuum - res.anisotropy_particles) > 3 * se  # mean field: right sign, not size
    assert abs(res.anisotropy_closures["tabulated_oriented"] - res.anisotropy_particles) < 2.5 * se
    mid = len(res.theta) // 2
    for p in (res.pressure_particles, res.pressure_continuum):
        assert (p[0] - p[mid] > 0) == (v2s > 0)
