"""Compiled Brownian dynamics of hydrodynamically interacting spheres with one fixed orientation ``p``
(the bottom-heavy limit) in 3D, vectorised over realizations: the particle side of the paper's confined
dipoles (section `sec:Active-pressure`).

``R(t+dt) = R + [M.F + v0 p + sum_j pi^(T)_ij . V_j] dt + sqrt(2 kT dt) L xi``, ``L L^T = M`` (Cholesky of the
3N x 3N RPY translational mobility with its overlap form; RPY is divergence-free in 3D: no drift). Slip of
the neighbours: ``V^(2s) = V2s Y2(p)``, ``V^(4a) = V4a Y3(p)`` through the propulsion kernels of
:mod:`particles.greens.unbounded`,

``pi^(T,2s).V^(2s) = V2s [(5/2) b^2 x phi + (4/3) b^4 grad phi]``, ``phi = x.Y2(p).x/r^5``;
``pi^(T,4a).V^(4a) = -V4a b^4 [(p.x)^2 - r^2/5] (x x p)/(60 r^7)``,

cut at ``r < 2b`` exactly as in the continuum (:mod:`closures.pair`; there is no overlap form). Forces: the
smooth spherical confinement ``-k_c (r - R) r_hat`` (r > R), weight ``-w z_hat``. Orientations are held
fixed: the constraint torques that hold them act on translation only at second order in the pair
mobilities and are left out (as in the continuum). Random streams as in :mod:`.ideal`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .. import _validate as _v
from .._jit import jit
from .integrators import EnsembleState, SimulationError, _first_realization
from .rng import normal, stream_states

__all__ = ["make_fixed_orientation_integrator", "translational_mobility", "slip_pair_velocity"]

OK, NAN, JUMP = 0, 1, 2


@jit
def translational_mobility(pos, b, eta, out):
    """RPY translational mobility (3N, 3N) of positions (N, 3), overlap form for r < 2b."""
    n = pos.shape[0]
    mu_t = 1 / (6 * math.pi * eta * b)
    out[:, :] = 0.0
    for i in range(n):
        for a in range(3):
            out[3 * i + a, 3 * i + a] = mu_t
        for j in range(n):
            if j == i:
                continue
            d0, d1, d2 = pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2]
            r = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            if r >= 2 * b:
                aa = (1 / r + 2 * b * b / (3 * r**3)) / (8 * math.pi * eta)
                cc = (1 / r - 2 * b * b / r**3) / (8 * math.pi * eta)
            else:
                aa = (1 - 9 * r / (32 * b)) / (6 * math.pi * eta * b)
                cc = (3 * r / (32 * b)) / (6 * math.pi * eta * b)
            nv = (d0 / r, d1 / r, d2 / r)
            for a in range(3):
                for c in range(3):
                    out[3 * i + a, 3 * j + c] = cc * nv[a] * nv[c] + (aa if a == c else 0.0)


@jit
def slip_pair_velocity(pos, p, b, v2s, v4a, out):
    """Velocity (N, 3) of every sphere from the 2s and 4a slip of the others (module docstring), cut at r < 2b."""
    n = pos.shape[0]
    y2 = np.empty((3, 3))
    for a in range(3):
        for c in range(3):
            y2[a, c] = p[a] * p[c] - (1.0 / 3.0 if a == c else 0.0)
    out[:, :] = 0.0
    for i in range(n):
        for j in range(n):
            if j == i:
                continue
            x = np.empty(3)
            for a in range(3):
                x[a] = pos[i, a] - pos[j, a]
            r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2]
            r = math.sqrt(r2)
            if r < 2 * b:
                continue
            if v2s != 0.0:
                ex = y2 @ x
                phi = (x[0] * ex[0] + x[1] * ex[1] + x[2] * ex[2]) / r**5
                for a in range(3):
                    grad = 2 * ex[a] / r**5 - 5 * phi * x[a] / r2
                    out[i, a] += v2s * (2.5 * b * b * x[a] * phi + (4.0 / 3.0) * b**4 * grad)
            if v4a != 0.0:
                px = p[0] * x[0] + p[1] * x[1] + p[2] * x[2]
                f = -v4a * b**4 * (px * px - r2 / 5) / (60 * r**7)
                out[i, 0] += f * (x[1] * p[2] - x[2] * p[1])
                out[i, 1] += f * (x[2] * p[0] - x[0] * p[2])
                out[i, 2] += f * (x[0] * p[1] - x[1] * p[0])


@jit(parallel=True)
def _run(pos, rng, nsteps, dt, b, eta, kT, v0, p, v2s, v4a, big_r, k_c, weight, max_jump, status, fail_step,
         fail_particle):
    m_tot, n = pos.shape[0], pos.shape[1]
    amp = math.sqrt(2 * kT * dt)
    for m in prange(m_tot):
        if status[m] != OK:
            continue
        s = rng[m]
        x = pos[m].copy()
        mob = np.empty((3 * n, 3 * n))
        slip = np.empty((n, 3))
        f = np.empty(3 * n)
        xi = np.empty(3 * n)
        move = np.empty((n, 3))
        for step in range(nsteps):
            translational_mobility(x, b, eta, mob)
            slip_pair_velocity(x, p, b, v2s, v4a, slip)
            for i in range(n):
                r = math.sqrt(x[i, 0] ** 2 + x[i, 1] ** 2 + x[i, 2] ** 2)
                g = -k_c * (r - big_r) / r if r > big_r else 0.0
                f[3 * i], f[3 * i + 1], f[3 * i + 2] = g * x[i, 0], g * x[i, 1], g * x[i, 2] - weight
            vel = mob @ f
            if kT > 0:
                chol = np.linalg.cholesky(mob)
                for k in range(3 * n):
                    xi[k] = normal(s)
                noise = chol @ xi
            else:
                noise = np.zeros(3 * n)
            bad = False
            for i in range(n):
                jump = 0.0
                for a in range(3):
                    d = (vel[3 * i + a] + v0 * p[a] + slip[i, a]) * dt + amp * noise[3 * i + a]
                    move[i, a] = d
                    jump += d * d
                if not (jump <= max_jump * max_jump):
                    status[m] = NAN if jump != jump else JUMP
                    fail_step[m] = step
                    fail_particle[m] = i
                    bad = True
                    break
            if bad:
                break
            for i in range(n):
                for a in range(3):
                    x[i, a] += move[i, a]
        pos[m, :, :] = x


def make_fixed_orientation_integrator(fluid, *, kT: float, dt: float, orientation=(0.0, 0.0, 1.0), v0: float = 0.0,
                                      V2s: float = 0.0, V4a: float = 0.0, confinement=None, weight: float = 0.0,
                                      max_jump: float | None = None):
    """Factory ``init, step`` (module docstring).

    Args:
        fluid: :class:`particles.Unbounded`. kT >= 0, dt > 0. orientation: the fixed p (normalised).
        v0: self-propulsion along p; V2s, V4a: uniaxial slip amplitudes (velocity units).
        confinement: :class:`particles.fields.SphericalConfinement` with ``form="smooth"`` (or None).
        weight: buoyant weight w >= 0 (force ``-w z_hat``). max_jump: largest displacement per step (default b).

    ``init(positions (N, 3) or (M, N, 3), *, realizations, seed, first=0)``; ``step(state, n_steps)``.
    """
    kT = float(kT)
    if not np.isfinite(kT) or kT < 0:
        raise ValueError(f"kT must be finite and >= 0, got {kT!r}")
    dt = _v.positive_scalar(dt, "dt")
    p = np.asarray(orientation, float)
    if p.shape != (3,) or not np.linalg.norm(p) > 0:
        raise ValueError(f"orientation must be a non-zero 3-vector, got {orientation!r}")
    p = p / np.linalg.norm(p)
    for name, v in (("v0", v0), ("V2s", V2s), ("V4a", V4a), ("weight", weight)):
        if not np.isfinite(v):
            raise ValueError(f"{name} must be finite, got {v!r}")
    if weight < 0:
        raise ValueError(f"weight must be >= 0, got {weight!r}")
    big_r, k_c = np.inf, 0.0
    if confinement is not None:
        if getattr(confinement, "form", None) != "smooth":
            raise ValueError("confinement must be a SphericalConfinement with form='smooth'")
        big_r, k_c = float(confinement.R), float(confinement.kc)
        if k_c * fluid.mu_t * dt > 0.5:
            raise ValueError(f"dt = {dt:g} too large for the confinement: mu_T k_c dt must be <= 0.5")
    b, eta = float(fluid.radius), float(fluid.viscosity)
    max_jump = float(b if max_jump is None else _v.positive_scalar(max_jump, "max_jump"))

    def init(positions, *, realizations: int | None = None, seed=None, first: int = 0) -> EnsembleState:
        first = _first_realization(first)
        pos = np.asarray(positions, dtype=float)
        if pos.ndim == 2:
            if realizations is None:
                raise ValueError("give realizations= when positions has shape (N, 3)")
            pos = np.repeat(pos[None], int(realizations), axis=0)
        if pos.ndim != 3 or pos.shape[2] != 3 or not np.all(np.isfinite(pos)):
            raise ValueError(f"positions must be finite with shape (M, N, 3), got {pos.shape}")
        ori = np.broadcast_to(p, pos.shape).copy()
        return EnsembleState(pos.copy(), ori, stream_states(seed, pos.shape[0], first), 0, dt)

    def step(state: EnsembleState, n_steps: int) -> EnsembleState:
        n_steps = int(n_steps)
        m = state.positions.shape[0]
        status = np.zeros(m, np.int64)
        fail_step = np.zeros(m, np.int64)
        fail_particle = np.zeros(m, np.int64)
        _run(state.positions, state.rng, n_steps, dt, b, eta, kT, float(v0), p, float(V2s), float(V4a), big_r, k_c,
             float(weight), max_jump, status, fail_step, fail_particle)
        bad = np.flatnonzero(status != OK)
        if len(bad):
            k = int(bad[0])
            what = "NaN in the displacement" if status[k] == NAN else f"displacement larger than max_jump = {max_jump:g}"
            raise SimulationError(f"{what} in realization {k} at step {state.step + int(fail_step[k])}, particle "
                                  f"{int(fail_particle[k])}; reduce dt", state)
        state.step += n_steps
        return state

    return init, step
