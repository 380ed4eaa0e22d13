"""The O(phi) active stress, particles vs continuum vs exact (smolu.compare.stress)."""

from __future__ import annotations

import numpy as np
import pytest

import particles
from particles.exact import aligned_orientation
from smolu.compare.stress import compare_polar_suspension, compare_trapped_suspension
from smolu.models.trap3d import make_trap_grid

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / 6)  # mu_R = 0.2387, D_R = 0.2387 kT
SMALL = dict(n_particles=20, realizations=40, dt=0.01, n_steps=1500, sample_every=100, burn_in=8.0)


def test_polar_suspension_particles_continuum_and_exact():
    """T0/kT = 2: the harmonic expansion at L = 8 is the exact Langevin law to 1e-10 (Q_zz = 0.129352), the
    particles agree within 4 SE; the stress is -(20/3) pi eta b^2 n V2s Q; pullers (V2s < 0) raise it."""
    c = compare_polar_suspension(FLUID, kT=1.0, T0=2.0, V2s=-0.5, number_density=0.02, v0=1.0, seed=1,
                                 **{**SMALL, "n_particles": 50, "realizations": 100, "n_steps": 3000})
    q = aligned_orientation(2.0)[1]
    np.testing.assert_allclose(c.nematic_exact, q * np.diag([-0.5, -0.5, 1.0]), atol=1e-16)
    np.testing.assert_allclose(c.nematic_continuum, c.nematic_exact, atol=1e-10)
    assert c.max_abs_z < 4
    assert c.nematic_particles_se[2, 2] < 0.02 * q  # the test resolves Q_zz to better than 2 %
    want = -(20 / 3) * np.pi * (1 / 6) * 0.02 * (-0.5) * c.nematic_exact
    np.testing.assert_allclose(c.stress_exact, want, atol=1e-15)
    assert c.stress_continuum[2, 2] > 0 and len(c.lines()) == 2


def test_polar_suspension_continuum_converges_spectrally_in_L():
    """Relative error of Q_zz at T0/kT = 2: L = 2: 8.5 %, 4: 1.8e-4, 6: 1e-8, 8: 2e-11 (one periodic cell)."""
    from smolu.models.harmonic3d import ABPHarmonic3D
    import particles.fields as F

    q = aligned_orientation(2.0)[1]
    errs = []
    for L in (2, 4, 6, 8):
        eq = ABPHarmonic3D(FLUID, kT=1.0, v0=1.0, L=L, fields=F.BottomHeavy(2.0))
        grid = eq.make_grid(((0.0, 1.0),) * 3, (1, 1, 1), periodic=(True,) * 3)
        errs.append(abs(eq.moments(eq.steady_state(grid))["nematic"][2, 2] / q - 1))
    assert 0.05 < errs[0] < 0.12 and errs[1] < 5e-4 and errs[2] < 1e-7 and errs[3] < 1e-10
    assert all(a > 100 * b for a, b in zip(errs, errs[1:]))


def test_isotropic_suspension_has_no_O_phi_active_stress():
    """T0 = 0 (Pedley & Ishikawa): the continuum's Q is zero to round-off, the particles' within 4 SE."""
    c = compare_polar_suspension(FLUID, kT=1.0, T0=0.0, V2s=1.0, number_density=0.02, v0=1.0, seed=2, **SMALL)
    np.testing.assert_allclose(c.nematic_continuum, 0.0, atol=1e-15)
    np.testing.assert_allclose(c.stress_exact, 0.0, atol=0)
    assert c.max_abs_z < 4


def test_trapped_swimmers_radial_order_small():
    """Trapped swimmers point outwards at the rim: <u^2 - 1/3> > 0 on both sides; lab-frame Q is zero (continuum)
    and within 4 SE of zero (particles)."""
    t = compare_trapped_suspension(FLUID, kT=0.5, k=1.0, v0=1.0, V2s=1.0, number_density=1 / 512,
                                   grid=make_trap_grid(6.0, (20, 40)), n_particles=20, realizations=20, dt=0.02,
                                   n_steps=1500, sample_every=50, burn_in=10.0, seed=3)
    m, se = t.mean_nematic_radial_particles
    assert t.mean_nematic_radial_continuum > 0.15 and abs(m - t.mean_nematic_radial_continuum) < 4 * se + 0.01
    assert np.all(np.abs(t.nematic_particles) < 4 * t.nematic_particles_se + 1e-12)
    assert t.stress_rr_continuum.shape == t.nematic_radial_continuum.shape == (20,)
    # the radial stress of pushers is negative where they point out
    assert t.stress_rr_continuum[np.argmax(t.nematic_radial_continuum)] < 0 and len(t.lines()) == 2


@pytest.mark.slow
def test_trapped_swimmers_radial_profile_matches_the_continuum():
    """Measured 2026-12-24 (kT = 0.5, k = 1, v0 = 1, 60 x 160 cells, M = 100 x 50, dt = 0.01 to t = 80):
    <u^2 - 1/3> particles 0.21789 +- 0.00073, continuum 0.21814; profile chi2/dof 1.16 (30 shells: 2.2, the
    continuum's r discretisation)."""
    t = compare_trapped_suspension(FLUID, kT=0.5, k=1.0, v0=1.0, V2s=1.0, number_density=1 / 512,
                                   grid=make_trap_grid(6.0, (60, 160)), n_particles=50, realizations=100, dt=0.01,
                                   n_steps=8000, sample_every=50, burn_in=20.0)
    m, se = t.mean_nematic_radial_particles
    assert abs(m - t.mean_nematic_radial_continuum) < 3 * se
    assert t.chi2_per_dof < 1.6 and t.max_abs_z < 4.5


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="T0 must be"):
        compare_polar_suspension(FLUID, kT=1.0, T0=-1.0, V2s=1.0, number_density=1.0)
    with pytest.raises(ValueError, match="kT must be"):
        compare_polar_suspension(FLUID, kT=0.0, T0=1.0, V2s=1.0, number_density=1.0)
    with pytest.raises(ValueError, match="realizations must be an integer >= 2"):
        compare_polar_suspension(FLUID, kT=1.0, T0=1.0, V2s=1.0, number_density=1.0, realizations=1)
    with pytest.raises(ValueError, match="burn_in"):
        compare_polar_suspension(FLUID, kT=1.0, T0=1.0, V2s=1.0, number_density=1.0, n_steps=10, burn_in=5.0,
                                 realizations=2, n_particles=2)
