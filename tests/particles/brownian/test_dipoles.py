"""Compiled fixed-orientation 3D Brownian dynamics with RPY and slip pair flows."""

import numpy as np
import pytest
from scipy.integrate import quad

import particles
from particles.brownian.dipoles import make_fixed_orientation_integrator, slip_pair_velocity, translational_mobility
from particles.fields import Gravity, SphericalConfinement
from particles.greens import unbounded as gu

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (6 * np.pi))  # mu_T = 1


def _spread(n, seed, box=6.0):
    rng = np.random.default_rng(seed)
    pos = []
    while len(pos) < n:
        x = rng.uniform(-box, box, 3)
        if all(np.linalg.norm(x - y) > 2.2 for y in pos):
            pos.append(x)
    return np.array(pos)


def test_kernels_equal_the_particle_core():
    pos = _spread(6, 0)
    pos[1] = pos[0] + [0.9, 0.5, -0.3]  # an overlapping pair: overlap form in the mobility, slip cut
    mob = np.empty((18, 18))
    translational_mobility(FLUID, pos, mob)
    assert np.allclose(mob, FLUID.mobility_matrix(pos)[:18, :18], rtol=1e-13, atol=1e-16)
    p = np.array([0.3, -0.4, 0.866])
    p /= np.linalg.norm(p)
    out = np.empty((6, 3))
    slip_pair_velocity(FLUID, pos, p, 0.7, -1.3, out)
    modes = particles.SlipModes.uniaxial(np.array([p]), V2s=0.7, V4a=-1.3)
    want = np.zeros((6, 3))
    for i in range(6):
        for j in range(6):
            x = pos[i] - pos[j]
            if i != j and np.linalg.norm(x) >= 2.0:
                want[i] += gu.propulsion_t("2s", x, modes.full("2s")[0], 1.0) + gu.propulsion_t("4a", x, modes.full("4a")[0],
                                                                                                 1.0)
    assert np.allclose(out, want, rtol=1e-12, atol=1e-15)
    assert np.abs(want).max() > 1e-3


def test_deterministic_step_equals_rigid_body_motion():
    pos = _spread(7, 1)
    conf = SphericalConfinement(3.0, 2.0)
    p = np.array([0.0, 0.0, 1.0])
    dt = 1e-3
    init, step = make_fixed_orientation_integrator(FLUID, kT=0.0, dt=dt, orientation=p, v0=0.4,
                                                   slip={"V2s": -0.8, "V4a": 0.5}, fields=conf + Gravity(0.3))
    st = step(init(pos, realizations=2, seed=0), 1)
    forces, _ = conf.forces_torques(pos, np.tile(p, (7, 1)))
    forces = forces + np.array([0, 0, -0.3])
    modes = particles.SlipModes.uniaxial(np.tile(p, (7, 1)), V2s=-0.8, V4a=0.5)
    V, _ = FLUID.rigid_body_motion(pos, forces=forces, modes=modes)
    assert np.allclose(st.positions[0], pos + dt * (V + 0.4 * p), rtol=0, atol=1e-14)
    assert np.array_equal(st.positions[0], st.positions[1])


def test_passive_spheres_in_the_confinement_reach_boltzmann():
    """HI do not change equilibrium: <r^2> = Int r^4 e^(-U/kT) dr / Int r^2 e^(-U/kT) dr of the confinement."""
    conf = SphericalConfinement(2.0, 4.0)
    u = lambda r: 0.5 * 4.0 * max(r - 2.0, 0.0) ** 2  # noqa: E731
    want = quad(lambda r: r**4 * np.exp(-u(r)), 0, 8)[0] / quad(lambda r: r**2 * np.exp(-u(r)), 0, 8)[0]
    rng = np.random.default_rng(3)
    pos = rng.uniform(-1.2, 1.2, size=(600, 4, 3))
    init, step = make_fixed_orientation_integrator(FLUID, kT=1.0, dt=4e-3, fields=conf, max_jump=3.0)
    st = step(init(pos, seed=5), 1500)
    acc = []
    for _ in range(5):
        step(st, 200)
        acc.append((st.positions**2).sum(-1).mean())
    assert abs(np.mean(acc) / want - 1) < 0.03


def test_bad_input():
    with pytest.raises(ValueError, match="orientation"):
        make_fixed_orientation_integrator(FLUID, kT=1.0, dt=1e-3, orientation=(0, 0, 0))
    with pytest.raises(ValueError, match="smooth"):
        make_fixed_orientation_integrator(FLUID, kT=1.0, dt=1e-3, fields=SphericalConfinement(2.0, 1.0, 3.0, "paper"))
    with pytest.raises(ValueError, match="confinement"):
        make_fixed_orientation_integrator(FLUID, kT=1.0, dt=1.0, fields=SphericalConfinement(2.0, 4.0))
    with pytest.raises(ValueError, match="weight"):
        make_fixed_orientation_integrator(FLUID, kT=1.0, dt=1e-3, fields=Gravity(-1.0))
