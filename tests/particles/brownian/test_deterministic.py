"""kT = 0 trap lattices (section `sec:Dynamics-optical`)."""

import numpy as np
import pytest

import particles
from particles import fields as F
from particles.brownian.deterministic import integrate_deterministic

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / 6)


def test_single_swimmer_settles_at_R_star():
    k, vs = 2.0, 0.5
    p0 = np.array([[0.48, 0.6, 0.64]])
    tr = integrate_deterministic(FLUID, np.zeros((1, 3)), p0, (0, 60), fields=F.HarmonicTraps(k), v0=vs)
    r_star = 6 * np.pi * FLUID.viscosity * FLUID.radius * vs / k
    np.testing.assert_allclose(tr.positions[-1, 0], r_star * p0[0], rtol=1e-6)


def test_collinear_traps_facing_along_the_line_reach_a_stationary_state():
    """Swimmers in collinear traps with p along the line: the hydrodynamic torque vanishes by symmetry
    and they come to rest at a radius altered from R* by the interactions."""
    k, vs = 1.0, 0.4
    traps = F.HarmonicTraps.line(k, 3, spacing=8.0)
    p0 = np.tile([1.0, 0.0, 0.0], (3, 1))
    tr = integrate_deterministic(FLUID, traps.centres.copy(), p0, (0, 200), fields=traps,
                                 v0=vs, slip=dict(V2s=0.3, V3t=0.5), t_eval=[150, 200])
    np.testing.assert_allclose(tr.positions[-1], tr.positions[-2], atol=1e-7)  # at rest
    np.testing.assert_allclose(tr.orientations[-1], p0, atol=1e-10)  # still along the line
    from particles import SlipModes

    pos, ori = tr.positions[-1], tr.orientations[-1]
    V, W = FLUID.rigid_body_motion(pos, *traps.forces_torques(pos, ori),
                                   modes=SlipModes.uniaxial(ori, vs=vs, V2s=0.3, V3t=0.5))
    np.testing.assert_allclose(V, 0, atol=1e-8)
    np.testing.assert_allclose(W, 0, atol=1e-10)
    r_star = 6 * np.pi * FLUID.viscosity * FLUID.radius * vs / k
    offset = pos[:, 0] - traps.centres[:, 0]
    assert np.all(np.abs(offset - r_star) > 1e-3 * r_star)  # hydrodynamic interactions shift the rest point
    with pytest.raises(ValueError, match="orientations must have shape"):
        integrate_deterministic(FLUID, np.zeros((2, 3)), np.zeros((1, 3)), (0, 1))
