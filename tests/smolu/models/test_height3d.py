"""Axisymmetric 3D ABPs c(z, cos theta): conservation, barometric law, bottom-heavy orientation
(Langevin function), and the exact 3D sedimentation tail."""

import numpy as np
import pytest

import particles
import particles.fields as F
from particles.exact import sedimentation_decay
from smolu.models.height3d import ABPHeight3D, make_height_grid

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))  # mu_R = 1, mu_T = 4/3


def test_operator_conserves_mass():
    eq = ABPHeight3D(FLUID, kT=1.0, v0=2.0, fields=F.Gravity(0.5) + F.BottomHeavy(1.5))
    a = eq.matrix(make_height_grid((0, 10), (20, 12)))
    np.testing.assert_allclose(np.asarray(a.sum(axis=0)).ravel(), 0, atol=1e-12)  # column sums: d(mass)/dt = 0


def test_passive_barometric_law():
    w = 0.75
    eq = ABPHeight3D(FLUID, kT=1.0, fields=F.Gravity(w))
    lengths = []
    for nz in (80, 160):
        grid = make_height_grid((0, 16.0), (nz, 4))
        rho, _ = ABPHeight3D.profiles(eq.steady_state(grid))
        z = grid.axes_coords[0]
        sel = (z > 2) & (z < 10)
        lengths.append(-1 / np.polyfit(z[sel], np.log(rho[sel]), 1)[0])
    assert (4 * lengths[1] - lengths[0]) / 3 == pytest.approx(1.0 / w, rel=1e-4)  # kT/w, second order


def test_bottom_heavy_orientation_is_langevin():
    """Passive bottom-heavy spheres: f(u) ~ exp(T0 u/kT), <u> = coth(b) - 1/b with b = T0/kT."""
    t0 = 2.5
    eq = ABPHeight3D(FLUID, kT=1.0, fields=F.BottomHeavy(t0))
    pol = []
    for nu in (20, 40):
        _, p = ABPHeight3D.profiles(eq.steady_state(make_height_grid((0, 4.0), (4, nu))))
        pol.append(p.mean())
    assert (4 * pol[1] - pol[0]) / 3 == pytest.approx(1 / np.tanh(t0) - 1 / t0, rel=1e-4)


def test_3d_sedimentation_tail_against_exact():
    v0, w = 2.0, 0.75
    tail = sedimentation_decay(3, FLUID.mu_t, FLUID.mu_r, v0, FLUID.mu_t * w)
    lam = tail.decay_length
    eq = ABPHeight3D(FLUID, kT=1.0, v0=v0, fields=F.Gravity(w))
    got = []
    for nz, nu in ((120, 32), (240, 64)):
        grid = make_height_grid((0, 12 * lam), (nz, nu))
        rho, pol = ABPHeight3D.profiles(eq.steady_state(grid))
        z = grid.axes_coords[0]
        sel = (z > 3 * lam) & (z < 7 * lam)
        got.append((-1 / np.polyfit(z[sel], np.log(rho[sel]), 1)[0], float(pol[sel].mean())))
    assert abs(got[1][0] - lam) < abs(got[0][0] - lam) / 2.5
    assert (4 * got[1][0] - got[0][0]) / 3 == pytest.approx(lam, rel=1e-4)
    assert got[1][1] == pytest.approx(tail.polar_order, rel=2e-3)


def test_bad_input():
    with pytest.raises(ValueError, match="kT must be"):
        ABPHeight3D(FLUID, kT=-1.0)
    with pytest.raises(ValueError, match="weight must be"):
        ABPHeight3D(FLUID, kT=1.0, fields=F.Gravity(-1.0))
    with pytest.raises(ValueError, match="accepts static Gravity along -z"):
        ABPHeight3D(FLUID, kT=1.0, fields=F.HarmonicTraps(1.0))
    with pytest.raises(ValueError, match="scheme must be"):
        ABPHeight3D(FLUID, kT=1.0, scheme="quick")
    with pytest.raises(ValueError, match="shape must be"):
        make_height_grid((0, 1), (2, 5))
