"""Lubrication correction of the truncated linear system (particles.linear_system.lubrication)."""

import json
from pathlib import Path

import numpy as np
import pytest

import particles as P
from particles.linear_system import lubrication as lub

GEO = P.Unbounded(1.0, 1.0)


def test_pair_friction_assembles_the_solvers_two_sphere_friction_in_any_direction():
    d = np.array([0.3, -0.8, 0.52])
    d /= np.linalg.norm(d)
    for s in (2.5, 3.0):
        full = GEO.friction_matrix(np.array([[0.0, 0.0, 0.0], s * d]), order=5)
        built = lub.pair_friction(d, lub.truncated_scalars(s, 5, 1.0, 1.0), 1.0, 1.0)
        assert np.abs(full - built).max() < 1e-13 * np.abs(full).max()


def test_two_spheres_near_contact_get_the_exact_tables():
    ref = json.loads((Path(__file__).parents[2] / "data" / "two_sphere_functions.json").read_text())
    k = ref["s"].index(2.1)
    m = GEO.mobility_matrix(np.array([[0.0, 0.0, 0.0], [2.1, 0.0, 0.0]]), order=3, lubrication=True)
    ours = lub.scalars_from_matrix(m, 1.0, 1.0, kind="mobility")
    for name, value in ours.items():                  # the 1e-4 at r = 2.1 b, reached to rounding
        assert abs(value / ref[name][k] - 1) < 1e-8, (name, value, ref[name][k])


def test_a_near_pair_among_three_converges_with_the_order_only_when_corrected():
    pos = np.array([[0.0, 0.0, 0.0], [2.05, 0.0, 0.0], [1.0, 3.2, 0.5]])       # gap 0.05 b
    ref = GEO.friction_matrix(pos, order=10, lubrication=True)
    scale = np.abs(ref).max()
    assert np.abs(GEO.friction_matrix(pos, order=6, lubrication=True) - ref).max() < 3e-4 * scale   # 7.7e-5
    assert np.abs(GEO.friction_matrix(pos, order=6) - ref).max() > 0.1 * scale                      # 0.25
    g = GEO.friction_matrix(pos, order=6, lubrication=True)
    assert np.abs(g - g.T).max() < 1e-12 * scale and np.linalg.eigvalsh(g).min() > 0


def test_lubrication_needs_an_order_and_refuses_slip_modes():
    pos = np.array([[0.0, 0.0, 0.0], [2.05, 0.0, 0.0]])
    with pytest.raises(ValueError, match="needs an order"):
        GEO.friction_matrix(pos, lubrication=True)
    modes = P.SlipModes.uniaxial(np.array([[1.0, 0, 0], [0, 1.0, 0]]), vs=1.0)
    with pytest.raises(NotImplementedError, match="passive friction only"):
        GEO.rigid_body_motion(pos, modes=modes, order=3, lubrication=True)
    v, _ = GEO.rigid_body_motion(pos, np.array([[1.0, 0, 0], [-1.0, 0, 0]]), order=3, lubrication=True)
    from particles.linear_system.two_sphere import mobility_functions

    m = mobility_functions([2.05])                # squeezing the 0.05 b gap: (x11a - x12a) F/(6 pi eta b)
    assert abs(v[0, 0] / ((m["x11a"][0] - m["x12a"][0]) * GEO.mu_t) - 1) < 1e-10


@pytest.mark.slow  # (moved to the slow checks to keep the default run under 15 min)
def test_wall_correction_makes_one_sphere_exact_at_any_order():
    """One sphere 0.1 b above a wall: order 2 alone is far off (the exact sphere-wall friction:
    particles.linear_system.sphere_wall); corrected it is the exact 6 x 6 friction."""
    from particles.linear_system.sphere_wall import wall_friction_matrix

    wall = P.Wall(1.0, 1.0)
    exact = wall_friction_matrix(1.1)
    pos = np.array([[0.3, -0.2, 1.1]])
    assert np.abs(wall.friction_matrix(pos, order=2) - exact).max() > 0.1 * np.abs(exact).max()
    assert np.abs(wall.friction_matrix(pos, order=2, lubrication=True) - exact).max() < 1e-12 * np.abs(exact).max()
    V, W = wall.rigid_body_motion(pos, forces=[[1.0, 0.0, 0.0]], order=2, lubrication=True)
    u = np.linalg.solve(exact, [1.0, 0, 0, 0, 0, 0])
    assert np.abs(np.concatenate([V[0], W[0]]) - u).max() < 1e-12 * np.abs(u).max()
    assert W[0, 1] > 0                                 # pushed along +x near the wall it turns in the rolling sense
    with pytest.raises(ValueError, match="needs an order"):
        wall.friction_matrix(pos, lubrication=True)


@pytest.mark.slow
def test_two_spheres_near_a_wall_converge_with_the_order_only_when_corrected():
    """Gaps 0.1 b and 0.15 b to the wall, 3.6 b apart: corrected order 3 vs 7 differ by 6.1e-4 of the largest entry
    (uncorrected 34 %); about 30 s (the image blocks near the wall)."""
    wall = P.Wall(1.0, 1.0)
    pos = np.array([[0.0, 0.0, 1.1], [3.6, 0.0, 1.15]])
    ref = wall.friction_matrix(pos, order=7, lubrication=True)
    scale = np.abs(ref).max()
    assert np.abs(wall.friction_matrix(pos, order=3, lubrication=True) - ref).max() < 2e-3 * scale
    assert np.abs(wall.friction_matrix(pos, order=3) - wall.friction_matrix(pos, order=7)).max() > 0.1 * scale
    assert np.abs(ref - ref.T).max() < 1e-12 * scale and np.linalg.eigvalsh(ref).min() > 0
