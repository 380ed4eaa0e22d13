"""3D positions with fixed orientation: exact shifted-Gaussian trap state and sedimentation lengths."""

import numpy as np
import pde
import pytest

import particles
import particles.fields as F
from smolu.models.fixed3d import ABPFixed3D

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))  # mu_T = 4/3


@pytest.mark.slow
def test_trapped_fixed_swimmer_is_a_shifted_gaussian():
    """Fixed p: the steady state is Gaussian about R_0 + v0 p/(mu_T k) with variance kT/k per axis."""
    k, v0 = 1.5, 1.0
    p = np.array([0.6, 0.0, 0.8])
    eq = ABPFixed3D(FLUID, kT=1.0, v0=v0, orientation=p, fields=F.HarmonicTraps(k))
    out = []
    for n in (16, 32):
        grid = pde.CartesianGrid([(-4, 4)] * 3, [n] * 3)
        out.append(ABPFixed3D.mean_and_variance(eq.steady_state(grid)))
    shift = v0 * p / (FLUID.mu_t * k)
    np.testing.assert_allclose((4 * out[1][0] - out[0][0]) / 3, shift, atol=2e-4)
    np.testing.assert_allclose((4 * out[1][1] - out[0][1]) / 3, 1 / k, rtol=2e-3)


@pytest.mark.parametrize("v0", [0.0, 0.4])
def test_fixed_upward_swimmers_sediment_with_decay_length_DT_over_vs_minus_v0(v0):
    """Bottom-heavy limit: p = z, net drift v0 - mu_T w: rho(z) ~ exp(-z (mu_T w - v0)/D_T)."""
    w = 0.75
    eq = ABPFixed3D(FLUID, kT=1.0, v0=v0, fields=F.Gravity(w))
    lengths = []
    for nz in (60, 120):
        grid = pde.CartesianGrid([(0, 1), (0, 1), (0, 15)], [3, 3, nz], periodic=[True, True, False])
        rho = eq.steady_state(grid).data.sum(axis=(0, 1))
        z = grid.axes_coords[2]
        sel = (z > 1) & (z < 8)
        lengths.append(-1 / np.polyfit(z[sel], np.log(rho[sel]), 1)[0])
    want = FLUID.mu_t / (FLUID.mu_t * w - v0)
    assert (4 * lengths[1] - lengths[0]) / 3 == pytest.approx(want, rel=1e-4)


def test_bad_input():
    with pytest.raises(ValueError, match="orientation must be a non-zero"):
        ABPFixed3D(FLUID, kT=1.0, orientation=(0, 0, 0))
    with pytest.raises(ValueError, match="weight must be"):
        ABPFixed3D(FLUID, kT=1.0, fields=F.Gravity(-1.0))
