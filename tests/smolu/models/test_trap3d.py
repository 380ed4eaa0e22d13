"""3D ABPs in a harmonic trap in the reduced variables (r, u = R_hat.p): exact stationary moments."""

import numpy as np
import pytest

import particles
import particles.fields as F
from particles.exact import trap_moments
from smolu.models.trap3d import ABPTrap3D, make_trap_grid

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))  # mu_R = 1, mu_T = 4/3


@pytest.mark.parametrize("v0", [0.0, 2.0, 5.0])
def test_stationary_moments_converge_to_the_closed_hierarchy(v0):
    """<r^2>, <r.p>, <x^4>: errors fall by 4 per halving of h (second order) and the Richardson
    extrapolation matches the exact 3D moments (Gaussian for v0 = 0)."""
    k = 0.75
    eq = ABPTrap3D(FLUID, kT=1.0, v0=v0, fields=F.HarmonicTraps(k))
    want = trap_moments(3, FLUID.mu_t, FLUID.mu_r, v0, FLUID.mu_t * k)
    r_max = 6 * np.sqrt(want["r2"])
    got = [eq.moments(eq.steady_state(make_trap_grid(r_max, n))) for n in ((60, 16), (120, 32))]
    assert got[1]["mass"] == pytest.approx(1.0, rel=1e-12)
    for key in ("r2", "x4") + (("r_dot_p",) if v0 else ()):
        e1, e2 = got[0][key] - want[key], got[1][key] - want[key]
        assert 3.0 < e1 / e2 < 5.0, (key, e1, e2)
        assert (4 * got[1][key] - got[0][key]) / 3 == pytest.approx(want[key], rel=2e-4)
    if not v0:
        assert abs(got[1]["r_dot_p"]) < 1e-12


def test_bad_input():
    with pytest.raises(ValueError, match="stiffness must be a positive"):
        ABPTrap3D(FLUID, kT=1.0, v0=1.0, fields=F.HarmonicTraps(0.0))
    with pytest.raises(ValueError, match="exactly one static HarmonicTraps"):
        ABPTrap3D(FLUID, kT=1.0, v0=1.0, fields=F.HarmonicTraps(1.0, (0.5, 0.0, 0.0)))
    with pytest.raises(ValueError, match="r_max must be > 0"):
        make_trap_grid(0.0, (10, 10))
