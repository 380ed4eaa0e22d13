"""The compiled ideal kernel (``ideal.run_ideal``: chunked over realizations, one particle in registers) against
a reference computed another way: the generic path's one-step kernel ``ideal.run_ideal_external``, stepped from
Python with the built-in fields' forces and torques evaluated in numpy by the same formulas. Same streams, same
arithmetic: the same bits, with several particles or one, in a plane or in 3D, and where realizations fail at
random steps (the failing realization keeps the state before its failing step, and stops drawing)."""

from __future__ import annotations

import numpy as np
import pytest

import particles
from particles import fields as F
from particles.brownian.ideal import OK, run_ideal_external
from particles.brownian.integrators import SimulationError, make_ideal_integrator

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))


def _reference(state, n_steps, *, dt, v0, omega, k, centres, force, torque, T0, wall_k, wall_h, plane, max_jump):
    """Positions, orientations, streams and status after ``n_steps`` steps of run_ideal_external."""
    pos, ori, rng = state.positions.copy(), state.orientations.copy(), state.rng.copy()
    m, n = pos.shape[:2]
    status = np.zeros(m, np.int64)
    fpart = np.full(m, -1, np.int64)
    normal = np.zeros(3) if plane is None else np.asarray(plane, float)
    for _ in range(n_steps):
        f = force - k * (pos - centres)
        low = pos[..., 2] < wall_h
        fz = f[..., 2]
        fz[low] = fz[low] + wall_k * (wall_h - pos[..., 2][low])
        t = np.empty_like(ori)
        t[..., 0] = torque[0] + T0 * ori[..., 1]
        t[..., 1] = torque[1] - T0 * ori[..., 0]
        t[..., 2] = torque[2]
        run_ideal_external(pos, ori, rng, dt, FLUID.mu_t, FLUID.mu_r, 1.0, v0, omega, np.ascontiguousarray(f),
                           np.ascontiguousarray(t), normal, plane is not None, max_jump, status, fpart)
    return pos, ori, rng, status


@pytest.mark.parametrize("n", [1, 3])
@pytest.mark.parametrize("plane", [(0.0, 0.0, 1.0), None])
@pytest.mark.parametrize("max_jump", [None, 0.21])
def test_compiled_kernel_equals_the_stepped_external_kernel(n, plane, max_jump):
    dt, v0, omega, k = 1e-3, 1.5, 0.7, 2.0
    centres = np.array([[0.5, -0.25, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])[:n]
    force, torque = np.array([0.1, -0.2, 0.0]), np.array([0.0, 0.0, 0.3])
    T0, wall_k, wall_h = (0.0, 0.0, -np.inf) if plane is not None else (0.4, 5.0, 0.05)
    fields = F.HarmonicTraps(k, centres=centres) + F.ConstantForce(force) + F.ConstantTorque(torque)
    if plane is None:
        fields = fields + F.BottomHeavy(T0) + F.HarmonicWall(wall_k, wall_h)
    init, step = make_ideal_integrator(FLUID, kT=1.0, dt=dt, v0=v0, omega=omega, fields=fields, plane=plane,
                                       max_jump=max_jump)
    m = 300  # not a multiple of the kernel's chunk of realizations
    rng = np.random.default_rng(n)
    th = rng.uniform(0, 2 * np.pi, (m, n))
    ori = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], -1)
    if plane is None:
        ori = rng.normal(size=(m, n, 3))
    pos = rng.normal(size=(m, n, 3)) * 0.5
    if plane is not None:
        pos[..., 2] = 0.0
    state = init(pos, ori, seed=11)
    want = _reference(state, 150, dt=dt, v0=v0, omega=omega, k=k, centres=centres, force=force, torque=torque, T0=T0,
                      wall_k=wall_k, wall_h=wall_h, plane=plane, max_jump=1.0 if max_jump is None else max_jump)
    failed = np.count_nonzero(want[3] != OK)
    if max_jump is None:
        assert failed == 0
        step(state, 150)
    else:
        assert 0 < failed < m  # some realizations fail, at various steps
        with pytest.raises(SimulationError):
            step(state, 150)
    np.testing.assert_array_equal(state.positions, want[0])
    np.testing.assert_array_equal(state.orientations, want[1])
    np.testing.assert_array_equal(state.rng, want[2])  # the same number of draws per realization
