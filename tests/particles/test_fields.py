"""Force fields: F = -grad U (finite differences), torques = -p x dU/dp, lattices, bad input."""

import numpy as np
import pytest

from particles import fields as F

FIELDS = [
    F.HarmonicTraps(2.0, centres=[[0.1, 0.2, 0.3], [1.0, -1.0, 0.0], [0.0, 0.0, 2.0]]),
    F.ConstantForce([0.3, -0.2, 1.0]),
    F.Gravity(1.5),
    F.HarmonicWall(50.0, height=1.0),
    F.SphericalConfinement(radius=2.0, strength=3.0),
    F.SphericalConfinement(radius=2.0, strength=0.5, r_max=4.0, form="paper"),
    F.WCA(1.0, 2.0),
]


@pytest.mark.parametrize("field", FIELDS, ids=repr)
def test_force_is_minus_gradient_of_energy(field, rng):
    pos = np.array([[0.0, 0.5, 0.2], [1.5, -0.4, 0.9], [0.3, 1.2, 2.3]])
    ori = np.tile([0.0, 0.0, 1.0], (3, 1))
    f, t = field.forces_torques(pos, ori)
    h = 1e-6
    for i in range(3):
        for a in range(3):
            e = np.zeros_like(pos)
            e[i, a] = h
            num = -(field.energy(pos + e, ori) - field.energy(pos - e, ori)) / (2 * h)
            assert f[i, a] == pytest.approx(num, rel=1e-5, abs=1e-7)


def test_bottom_heavy_torque_is_minus_orientational_gradient(rng):
    """T = -p x dU/dp with U = -T0 p.z: T = T0 p x z, zero when p = z, aligning p with +z."""
    bh = F.BottomHeavy(2.0)
    p = rng.normal(size=(4, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    _, t = bh.forces_torques(np.zeros((4, 3)), p)
    np.testing.assert_allclose(t, -np.cross(p, np.tile([0, 0, -2.0], (4, 1))), atol=1e-15)
    np.testing.assert_allclose(bh.forces_torques(np.zeros((1, 3)), [[0, 0, 1.0]])[1], 0, atol=1e-15)
    # rotating p by Omega = mu T dt decreases the energy
    p2 = p + 1e-4 * np.cross(t, p)
    assert bh.energy(None, p2) < bh.energy(None, p)


def test_lattices_and_sums():
    sq = F.HarmonicTraps.square(1.0, 3, 3, spacing=5.0)
    assert sq.centres.shape == (9, 3)
    np.testing.assert_allclose(sq.centres.mean(axis=0), 0, atol=1e-12)
    d = np.linalg.norm(sq.centres[:, None] - sq.centres[None], axis=2)
    assert np.isclose(np.min(d + 1e9 * np.eye(9)), 5.0)
    tri = F.HarmonicTraps.triangular(1.0, 2, 2, spacing=4.0)
    d = np.linalg.norm(tri.centres[:, None] - tri.centres[None], axis=2) + 1e9 * np.eye(4)
    assert np.allclose(np.sort(d, axis=1)[:, 0], 4.0)  # nearest neighbours at the spacing
    line = F.HarmonicTraps.line(1.0, 4, spacing=3.0, axis=(0, 1, 0))
    np.testing.assert_allclose(line.centres[:, 1], [-4.5, -1.5, 1.5, 4.5])
    total = F.Gravity(1.0) + F.HarmonicWall(10.0) + F.BottomHeavy(1.0)
    assert len(total.parts) == 3 and total.stiffness == 10.0
    f, t = total.forces_torques(np.array([[0, 0, -0.1]]), np.array([[1.0, 0, 0]]))
    np.testing.assert_allclose(f, [[0, 0, -1.0 + 1.0]], atol=1e-12)
    np.testing.assert_allclose(t, [[0, -1.0, 0]], atol=1e-12)


def test_bad_parameters():
    with pytest.raises(ValueError, match="stiffness must be a positive"):
        F.HarmonicTraps(-1.0)
    with pytest.raises(ValueError, match="r_max > radius"):
        F.SphericalConfinement(2.0, 1.0, r_max=1.0, form="paper")
    with pytest.raises(ValueError, match="form must be"):
        F.SphericalConfinement(2.0, 1.0, form="hard")
    with pytest.raises(ValueError, match="r >= r_max"):
        F.SphericalConfinement(2.0, 1.0, r_max=3.0, form="paper").forces_torques(np.array([[3.5, 0, 0]]), None)
