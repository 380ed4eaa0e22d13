"""Trapped active monolayer with hydrodynamics: continuum (ideal, mean field) against RPY particles."""

import numpy as np
import pytest

import particles
from smolu.models.abp2d import make_grid
from smolu.compare.hydro import compare_trap_hydrodynamics, radial_density

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))


def test_radial_density_integrates_to_the_mass():
    import pde

    grid = make_grid((-6, 6), (-6, 6), (30, 30, 8))
    x, y, _ = np.meshgrid(*grid.axes_coords, indexing="ij")
    field = pde.ScalarField(grid, np.exp(-(x**2 + y**2) / 2))
    field.data *= 3.0 / field.integral
    edges = np.linspace(0, 6, 13)
    rho = radial_density(field, edges)
    assert abs((rho * np.pi * np.diff(edges**2)).sum() / 3.0 - 1) < 2e-3
    # a Gaussian of unit variance: rho(r) = (3 / 2 pi) exp(-r^2/2) at the ring centres, to the ring width
    rc = 0.5 * (edges[1:] + edges[:-1])
    assert np.allclose(rho[:6], 3 / (2 * np.pi) * np.exp(-rc[:6] ** 2 / 2), rtol=0.05)


def test_small_comparison_runs_and_is_consistent():
    grid = make_grid((-8, 8), (-8, 8), (24, 24, 12))
    res = compare_trap_hydrodynamics(FLUID, kT=1.0, v0=2.0, trap_stiffness=0.75, n_particles=2, grid=grid,
                                     realizations=300, steps=300, dt=2e-3, seed=1, sample_every=50, samples=4)
    area = np.pi * np.diff(res.r_edges**2)
    assert abs((res.continuum_ideal * area).sum() / 2 - 1) < 0.02  # rings out to 3 sigma hold ~all the mass
    assert abs((res.particles * area).sum() / 2 - 1) < 0.02
    assert abs(res.r2_continuum_ideal / res.r2_exact_ideal - 1) < 0.05
    # the mean-field pair flow of the trap's force density converges in the plane: it compresses the cloud
    assert res.r2_continuum_mean_field < res.r2_continuum_ideal
    assert np.all(res.particles_se[:8] > 0) and res.r2_particles_se > 0  # (the outer rings may be empty)
    assert abs((res.continuum_tabulated * area).sum() / 2 - 1) < 0.02
    # excluded volume removes the overlap region's converging flow and adds the steric push: the cloud swells
    assert res.r2_continuum_excluded_volume > res.r2_continuum_ideal
    assert res.g.shape == res.g_r.shape and np.isfinite(res.g[:8]).all()
    names = {"mean_field", "excluded_volume", "tabulated", "tabulated_oriented", "tabulated_none",
             "tabulated_oriented_none"}
    assert res.closure_report is not None and set(res.closure_report.chi2_per_dof) == names
    assert res.closure_report_theta is not None and set(res.closure_report_theta.chi2_per_dof) == names
    assert res.closure_report_theta.measured.shape[-1] == 4  # binned in theta_1
    assert abs((res.continuum_tabulated_oriented * area).sum() / 2 - 1) < 0.02
    assert any("closure test" in line for line in res.summary_lines())


def test_bad_input():
    grid = make_grid((-8, 8), (-8, 8), (12, 12, 8))
    with pytest.raises(ValueError, match="n_particles"):
        compare_trap_hydrodynamics(FLUID, kT=1.0, v0=2.0, trap_stiffness=0.75, n_particles=1, grid=grid,
                                   realizations=10, steps=1, dt=1e-3)
    with pytest.raises(ValueError, match="realizations"):
        compare_trap_hydrodynamics(FLUID, kT=1.0, v0=2.0, trap_stiffness=0.75, n_particles=2, grid=grid,
                                   realizations=1, steps=1, dt=1e-3)


@pytest.mark.slow
def test_mean_field_misses_the_expansion_of_a_trapped_active_pair():
    """Closure test (measured, 2026-12-13): two active spheres in a trap with RPY hydrodynamics spread out
    (+12 % in <r^2>), while the mean-field closure -- exact to first order in the pair mobility -- predicts a
    2 % compression: the expansion comes from pair correlations that HI build within ~0.2 D_R^-1 (g(r) ~ 0.5 at
    contact). The closure with the particles' own g(r) recovers most of it (5.08 vs 5.19 +- 0.02), and it predicts
    the measured two-body velocity far better than mean field does (chi2/dof 4.9 vs 211 over 112 cells)."""
    grid = make_grid((-8, 8), (-8, 8), (40, 40, 16))
    res = compare_trap_hydrodynamics(FLUID, kT=1.0, v0=2.0, trap_stiffness=0.75, n_particles=2, grid=grid,
                                     realizations=20000, steps=2500, dt=2e-3, seed=4, sample_every=100, samples=10)
    assert res.r2_particles - res.r2_exact_ideal > 8 * res.r2_particles_se  # HI expand the cloud
    assert res.r2_continuum_mean_field < res.r2_continuum_ideal  # mean field compresses it
    gain_tab = res.r2_continuum_tabulated - res.r2_continuum_ideal
    gain_particles = res.r2_particles - res.r2_exact_ideal
    assert 0.5 * gain_particles < gain_tab < 1.5 * gain_particles
    rep = res.closure_report
    assert rep.chi2_per_dof["tabulated"] < 0.2 * rep.chi2_per_dof["mean_field"]
    assert rep.relative_error["tabulated"] < 0.5 * rep.relative_error["mean_field"]
    # measured 2026-12-13: the same g without pair forces (exact Brownian term on the product closure) does worse
    # (chi2/dof 45 vs 4.9); binned in theta_1 too, the orientation-resolved g does better (3.6 vs 5.0)
    assert rep.chi2_per_dof["tabulated_none"] > 3 * rep.chi2_per_dof["tabulated"]
    rt = res.closure_report_theta
    assert rt.chi2_per_dof["tabulated_oriented"] < rt.chi2_per_dof["tabulated"] - 10 * np.sqrt(2 / (3 * rt.cells))
    gain_or = res.r2_continuum_tabulated_oriented - res.r2_continuum_ideal
    assert 0.5 * gain_particles < gain_or < 1.5 * gain_particles


def test_trap_release_small():
    from smolu.compare.hydro import compare_trap_release

    grid = make_grid((-8, 8), (-8, 8), (24, 24, 4))
    res = compare_trap_release(FLUID, kT=1.0, k_initial=1.0, k_final=0.25, n_particles=3, grid=grid,
                               times=np.array([0.5, 1.0, 2.0]), realizations=200, dt=5e-3, seed=2)
    # the one-body continuum relaxes like the exact Ornstein-Uhlenbeck process (2nd order in h)
    assert np.allclose(res.continuum_ideal, res.exact_ideal, rtol=0.03)
    for series in (res.exact_ideal, res.continuum_ideal, res.continuum_mean_field, res.particles):
        assert np.all(np.diff(series) > 0)  # the cloud expands into the weaker trap
    assert np.all(res.particles_se > 0)
    with pytest.raises(ValueError, match="multiples of dt"):
        compare_trap_release(FLUID, kT=1.0, k_initial=1.0, k_final=0.25, n_particles=3, grid=grid,
                             times=np.array([0.5003]), realizations=10, dt=5e-3)
    with pytest.raises(ValueError, match="increasing times"):
        compare_trap_release(FLUID, kT=1.0, k_initial=1.0, k_final=0.25, n_particles=3, grid=grid,
                             times=np.array([1.0, 0.5]), realizations=10, dt=5e-3)


@pytest.mark.slow
def test_released_cloud_expands_faster_with_hydrodynamics_and_mean_field_follows():
    """Rex-Loewen-type release (measured 2026-12-13): 10 passive spheres, trap weakened from k = 0.1 to 0.025
    (area fraction ~0.5 at t = 0). In the monolayer HI speed the expansion up (+6.5 % in <r^2> at t = 2); the
    mean-field continuum, exact at t = 0 (equilibrium, c2 = (1 - 1/N) c1 c1), follows the particles within their
    errors up to t ~ 1/(mu_T k) and overestimates the late expansion by ~4 %."""
    from smolu.compare.hydro import compare_trap_release

    grid = make_grid((-30, 30), (-30, 30), (48, 48, 4))
    res = compare_trap_release(FLUID, kT=1.0, k_initial=0.1, k_final=0.025, n_particles=10, grid=grid,
                               times=np.array([2.0, 4.0, 16.0]), realizations=1000, dt=1e-2, seed=1)
    se = res.particles_se
    assert np.all(res.particles[:2] - res.exact_ideal[:2] > 4 * se[:2])  # HI accelerate the expansion
    disc = res.continuum_ideal / res.exact_ideal  # the grid's own error, corrected for below
    assert np.all(np.abs(res.continuum_mean_field[:2] / disc[:2] - res.particles[:2]) < 3 * se[:2])
    assert res.continuum_mean_field[2] / disc[2] > res.particles[2]  # late: mean field runs ahead
