"""Compiled Brownian dynamics of hydrodynamically interacting active spheres in a monolayer (unbounded fluid),
vectorised over realizations.

Spheres move in the plane z = 0 (x, y) and turn about z (theta, ``p = (cos theta, sin theta, 0)``). On these
3N degrees of freedom the mobility is the in-plane restriction of the 6N x 6N RPY matrix of
:class:`particles.Unbounded` (overlap forms of Wajnryb et al. for r < 2b): per pair
``mu^TT = a I + c n n`` (2 x 2), ``mu^RT_z = -m(r) (n x .)_z``, ``mu^RR_zz = a_R(r)``. Euler-Maruyama:

``X(t+dt) = X + [M.(F, T) + V^A] dt + kT div_2D(M) dt + sqrt(2 kT dt) L xi``,  ``L L^T = M`` (Cholesky),

with ``V^A = vs p`` and the in-plane Ito drift of :mod:`.drift` (the 3D RPY tensor is divergence-free, its
in-plane block is not). Forces: a harmonic trap ``-k (R - R_0)`` and a constant force; torques: constant.
Random streams: xoshiro256** per realization from ``(seed, index)`` (:mod:`.rng`), as the ideal path.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .. import _validate as _v
from .._jit import jit
from .integrators import EnsembleState, SimulationError, _first_realization
from .rng import normal, stream_states

__all__ = ["make_monolayer_integrator", "monolayer_mobility"]

OK, NAN, JUMP = 0, 1, 2


@jit(inline="always")
def _pair(r, b, eta):
    """RPY pair functions at distance r: (a, c) of mu^TT, m of mu^RT, a_R of mu^RR_zz, drift magnitude."""
    if r >= 2 * b:
        a = (1 / r + 2 * b * b / (3 * r**3)) / (8 * math.pi * eta)
        c = (1 / r - 2 * b * b / r**3) / (8 * math.pi * eta)
        m = 1 / (8 * math.pi * eta * r * r)
        ar = -1 / (16 * math.pi * eta * r**3)
        d = (1 / (r * r) - 2 * b * b / r**4) / (8 * math.pi * eta)
    else:
        a = (1 - 9 * r / (32 * b)) / (6 * math.pi * eta * b)
        c = (3 * r / (32 * b)) / (6 * math.pi * eta * b)
        m = (r / b - 3 * r * r / (8 * b * b)) / (16 * math.pi * eta * b * b)
        ar = (1 - 27 * r / (32 * b) + 5 * r**3 / (64 * b**3)) / (8 * math.pi * eta * b**3)
        d = 1 / (64 * math.pi * eta * b * b)
    return a, c, m, ar, d


@jit
def monolayer_mobility(xy, b, eta, out, drift):
    """Fill ``out`` (3N, 3N) with the mobility on (x_1, y_1, ..., x_N, y_N, theta_1..theta_N) and ``drift`` (2N,)
    with ``div_2D`` of its translational part; ``xy`` (N, 2)."""
    n = xy.shape[0]
    mu_t = 1 / (6 * math.pi * eta * b)
    mu_r = 1 / (8 * math.pi * eta * b**3)
    out[:, :] = 0.0
    drift[:] = 0.0
    for i in range(n):
        out[2 * i, 2 * i] = mu_t
        out[2 * i + 1, 2 * i + 1] = mu_t
        out[2 * n + i, 2 * n + i] = mu_r
        for j in range(n):
            if j == i:
                continue
            dx, dy = xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]
            r = math.sqrt(dx * dx + dy * dy)
            nx, ny = dx / r, dy / r
            a, c, m, ar, d = _pair(r, b, eta)
            out[2 * i, 2 * j] = a + c * nx * nx
            out[2 * i, 2 * j + 1] = c * nx * ny
            out[2 * i + 1, 2 * j] = c * nx * ny
            out[2 * i + 1, 2 * j + 1] = a + c * ny * ny
            # Omega_z,i = -m (n x F_j)_z = -m (nx Fy - ny Fx); V_i = -m (n x T_j z) = m T (-ny, nx)
            out[2 * n + i, 2 * j] = m * ny
            out[2 * n + i, 2 * j + 1] = -m * nx
            out[2 * i, 2 * n + j] = -m * ny
            out[2 * i + 1, 2 * n + j] = m * nx
            out[2 * n + i, 2 * n + j] = ar
            drift[2 * i] += d * nx
            drift[2 * i + 1] += d * ny


@jit(parallel=True)
def _run(pos, ori, rng, nsteps, dt, b, eta, kT, vs, trap_k, centre, force, torque, with_drift, max_jump, status,
         fail_step, fail_particle):
    m_tot, n = pos.shape[0], pos.shape[1]
    amp = math.sqrt(2 * kT * dt)
    for mm in prange(m_tot):
        if status[mm] != OK:
            continue
        s = rng[mm]
        mob = np.empty((3 * n, 3 * n))
        drift = np.empty(2 * n)
        xy = np.empty((n, 2))
        th = np.empty(n)
        gen = np.empty(3 * n)
        xi = np.empty(3 * n)
        for i in range(n):
            xy[i, 0], xy[i, 1] = pos[mm, i, 0], pos[mm, i, 1]
            th[i] = math.atan2(ori[mm, i, 1], ori[mm, i, 0])
        for step in range(nsteps):
            monolayer_mobility(xy, b, eta, mob, drift)
            for i in range(n):
                gen[2 * i] = force[0] - trap_k * (xy[i, 0] - centre[0])
                gen[2 * i + 1] = force[1] - trap_k * (xy[i, 1] - centre[1])
                gen[2 * n + i] = torque
            vel = mob @ gen
            if kT > 0:
                chol = np.linalg.cholesky(mob)
                for k in range(3 * n):
                    xi[k] = normal(s)
                noise = chol @ xi
            else:
                noise = np.zeros(3 * n)
            bad = False
            for i in range(n):
                dx = (vel[2 * i] + vs * math.cos(th[i])) * dt + amp * noise[2 * i]
                dy = (vel[2 * i + 1] + vs * math.sin(th[i])) * dt + amp * noise[2 * i + 1]
                if with_drift:
                    dx += kT * dt * drift[2 * i]
                    dy += kT * dt * drift[2 * i + 1]
                jump = dx * dx + dy * dy
                if not (jump <= max_jump * max_jump):
                    status[mm] = NAN if jump != jump else JUMP
                    fail_step[mm] = step
                    fail_particle[mm] = i
                    bad = True
                    break
                gen[2 * i], gen[2 * i + 1] = dx, dy  # the forces are no longer needed: reuse as move buffer
                gen[2 * n + i] = vel[2 * n + i] * dt + amp * noise[2 * n + i]
            if bad:  # nothing of the failing step is applied
                break
            for i in range(n):
                xy[i, 0] += gen[2 * i]
                xy[i, 1] += gen[2 * i + 1]
                th[i] += gen[2 * n + i]
        for i in range(n):
            pos[mm, i, 0], pos[mm, i, 1] = xy[i, 0], xy[i, 1]
            ori[mm, i, 0], ori[mm, i, 1], ori[mm, i, 2] = math.cos(th[i]), math.sin(th[i]), 0.0


def make_monolayer_integrator(fluid, *, kT: float, dt: float, vs: float = 0.0, trap_stiffness: float = 0.0,
                              trap_centre=(0.0, 0.0), force=(0.0, 0.0), torque: float = 0.0, drift: bool = True,
                              max_jump: float | None = None):
    """Factory ``init, step`` for the compiled monolayer with hydrodynamic interactions (module docstring).

    Args:
        fluid: :class:`particles.Unbounded` (``radius``, ``viscosity``). kT >= 0; dt > 0.
        vs: self-propulsion speed along p. trap_stiffness k >= 0 about ``trap_centre`` (x, y);
        force (F_x, F_y) and torque T_z: constant. drift: include ``kT div_2D(M)`` (switch off only to show
        that it is needed). max_jump: largest displacement per step (default: the radius).

    ``init(positions (N, 3) or (M, N, 3) with z = 0, orientations in the plane, *, realizations, seed, first=0)``;
    ``step(state, n_steps)`` advances in place; raises :class:`SimulationError` at a NaN or an over-large step.
    """
    kT = float(kT)
    if not np.isfinite(kT) or kT < 0:
        raise ValueError(f"kT must be finite and >= 0, got {kT!r}")
    dt = _v.positive_scalar(dt, "dt")
    if not (np.isfinite(trap_stiffness) and trap_stiffness >= 0):
        raise ValueError(f"trap_stiffness must be >= 0, got {trap_stiffness!r}")
    b, eta = float(fluid.radius), float(fluid.viscosity)
    centre = np.asarray(trap_centre, float)
    f0 = np.asarray(force, float)
    if centre.shape != (2,) or f0.shape != (2,) or not (np.all(np.isfinite(centre)) and np.all(np.isfinite(f0))):
        raise ValueError("trap_centre and force must be finite 2-vectors (x, y)")
    if not np.isfinite(vs) or not np.isfinite(torque):
        raise ValueError("vs and torque must be finite")
    if trap_stiffness * dt / (6 * np.pi * eta * b) > 0.5:
        raise ValueError(f"dt = {dt:g} is too large for the trap: mu_T k dt must be <= 0.5")
    max_jump = float(b if max_jump is None else _v.positive_scalar(max_jump, "max_jump"))

    def init(positions, orientations, *, realizations: int | None = None, seed=None, first: int = 0):
        first = _first_realization(first)
        pos = np.asarray(positions, dtype=float)
        ori = np.asarray(orientations, dtype=float)
        if pos.ndim == 2:
            if realizations is None:
                raise ValueError("give realizations= when positions has shape (N, 3)")
            pos = np.repeat(pos[None], int(realizations), axis=0)
            ori = np.repeat(ori[None], int(realizations), axis=0)
        if pos.ndim != 3 or pos.shape[2] != 3 or ori.shape != pos.shape:
            raise ValueError(f"positions and orientations must have shape (M, N, 3), got {pos.shape}, {ori.shape}")
        if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(ori))):
            raise ValueError("positions and orientations must be finite")
        if np.any(pos[..., 2] != 0) or np.any(np.abs(ori[..., 2]) > 1e-12):
            raise ValueError("a monolayer lives in the plane z = 0: positions need z = 0 and orientations p_z = 0")
        norm = np.linalg.norm(ori, axis=-1)
        if np.any(np.abs(norm - 1) > 1e-8):
            raise ValueError("orientations must be unit vectors")
        return EnsembleState(pos.copy(), ori / norm[..., None], stream_states(seed, pos.shape[0], first), 0, dt)

    def step(state: EnsembleState, n_steps: int) -> EnsembleState:
        n_steps = int(n_steps)
        m = state.positions.shape[0]
        status = np.zeros(m, np.int64)
        fail_step = np.zeros(m, np.int64)
        fail_particle = np.zeros(m, np.int64)
        _run(state.positions, state.orientations, state.rng, n_steps, dt, b, eta, kT, float(vs), float(trap_stiffness),
             centre, f0, float(torque), bool(drift), max_jump, status, fail_step, fail_particle)
        bad = np.flatnonzero(status != OK)
        if len(bad):
            k = int(bad[0])
            what = "NaN in the displacement" if status[k] == NAN else f"displacement larger than max_jump = {max_jump:g}"
            raise SimulationError(f"{what} in realization {k} at step {state.step + int(fail_step[k])}, particle "
                                  f"{int(fail_particle[k])}; reduce dt", state)
        state.step += n_steps
        return state

    return init, step
