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
from .. import fields as _f
from .integrators import (EnsembleState, _check_common, _check_slip, _field_parts, _first_realization, _n_steps,
                          _raise_failures)
from .rng import normal, stream_states

__all__ = ["make_fixed_orientation_integrator", "translational_mobility", "slip_pair_velocity"]

OK, NAN, JUMP = 0, 1, 2


def translational_mobility(fluid, pos, out):
    """Fill ``out`` (3N, 3N) with the translational mobility of ``fluid`` at positions (N, 3) (C-contiguous): the
    compiled kernel ``fluid.kernels.translational_mobility`` (unbounded: RPY, overlap form for r < 2b)."""
    k = fluid.kernels
    k.translational_mobility(pos, k.params, out)


def slip_pair_velocity(fluid, pos, p, v2s, v4a, out):
    """Fill ``out`` (N, 3) with the velocity of every sphere from the 2s and 4a slip of the others (module
    docstring): the compiled kernel ``fluid.kernels.slip_pair_velocity``, cut at r < 2b."""
    k = fluid.kernels
    k.slip_pair_velocity(pos, p, k.params, v2s, v4a, out)


@jit(parallel=True)
def _run(pos, rng, nsteps, dt, params, mobility, slip_velocity, kT, v0, p, v2s, v4a, big_r, k_c, weight, max_jump,
         status, fail_step, fail_particle):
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
            mobility(x, params, mob)
            slip_velocity(x, p, params, v2s, v4a, slip)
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


def _fixed_orientation_fields(fields, kc_check):
    """(R, k_c, weight) of the fields the compiled fixed-orientation path carries."""
    supported = "SphericalConfinement(form='smooth') and Gravity (a static weight along -z)"
    big_r, k_c, weight = np.inf, 0.0, 0.0
    for f in _field_parts(fields):
        if getattr(f, "time_dependent", False):
            raise ValueError(f"fields: the fixed-orientation integrator carries static fields only, got the "
                             f"time-dependent {type(f).__name__}; supported: {supported}")
        if type(f) is _f.SphericalConfinement:
            if getattr(f, "form", None) != "smooth":
                raise ValueError(f"fields: the confinement must be a SphericalConfinement with form='smooth', got "
                                 f"form={getattr(f, 'form', None)!r}; supported: {supported}")
            if np.isfinite(big_r):
                raise ValueError(f"fields: one SphericalConfinement only; supported: {supported}")
            if np.any(f.centre != 0):
                raise ValueError(f"fields: the fixed-orientation integrator's confinement is centred at the origin, "
                                 f"got centre={f.centre.tolist()}; supported: {supported}")
            big_r, k_c = float(f.R), float(f.kc)
        elif isinstance(f, _f.ConstantForce) and type(f) in (_f.ConstantForce, _f.Gravity):
            if f.force[0] != 0 or f.force[1] != 0 or f.force[2] > 0:
                raise ValueError(f"fields: the fixed-orientation integrator carries a weight along -z only, got the "
                                 f"force {f.force.tolist()}; supported: {supported}")
            weight += -float(f.force[2])
        else:
            raise ValueError(f"fields: {type(f).__name__} is not carried by the fixed-orientation integrator; "
                             f"supported: {supported}")
    kc_check(k_c)
    return big_r, k_c, weight


def make_fixed_orientation_integrator(geometry, *, kT: float, dt: float, v0: float = 0.0, omega: float = 0.0,
                                      slip=None, fields=None, max_jump: float | None = None,
                                      orientation=(0.0, 0.0, 1.0)):
    """Factory ``init, step`` (module docstring).

    Args:
        geometry: :class:`particles.Unbounded`. kT >= 0 [energy], dt > 0 [time].
        v0: self-propulsion along p [length/time]. omega: must be 0 (p is held fixed; the kernel carries no
            rotlet of a self-rotation).
        slip: ``{"V2s": .., "V4a": ..}`` uniaxial slip amplitudes [velocity]; other modes raise ValueError.
        fields: :class:`particles.fields.SphericalConfinement` with ``form="smooth"`` and/or
            :class:`particles.fields.Gravity` (weight w: force ``-w z_hat``); others raise ValueError.
        max_jump: largest displacement per step (default b).
        orientation: the fixed p (normalised).

    ``init(positions (N, 3) or (M, N, 3), orientations=None, *, realizations, seed, first=0)`` (orientations, if
    given, must all be the fixed p); ``step(state, n_steps)`` raises :class:`~.integrators.SimulationError`
    (semantics of :mod:`.integrators`).
    """
    if geometry.kernels is None or getattr(geometry.kernels, "translational_mobility", None) is None:
        raise ValueError(f"the compiled fixed-orientation integrator needs a geometry with compiled kernels "
                         f"(particles.Unbounded); {type(geometry).__name__} has none: use the 'hydrodynamic' kind"
                         " or, without interactions, 'ideal'")
    b, eta = float(geometry.radius), float(geometry.viscosity)
    kT, dt, v0, omega, max_jump = _check_common(kT, dt, v0, omega, max_jump, b)
    if omega != 0:
        raise ValueError(f"omega must be 0 for the fixed-orientation integrator (p is held fixed), got {omega!r}")
    amps = _check_slip(slip, ("V2s", "V4a"), "fixed-orientation")
    V2s, V4a = amps.get("V2s", 0.0), amps.get("V4a", 0.0)
    p = np.asarray(orientation, float)
    if p.shape != (3,) or not np.linalg.norm(p) > 0:
        raise ValueError(f"orientation must be a non-zero 3-vector, got {orientation!r}")
    p = p / np.linalg.norm(p)

    def kc_check(k_c):
        if k_c * geometry.mu_t * dt > 0.5:
            raise ValueError(f"dt = {dt:g} too large for the confinement: mu_T k_c dt must be <= 0.5")

    big_r, k_c, weight = _fixed_orientation_fields(fields, kc_check)

    def init(positions, orientations=None, *, realizations: int | None = None, seed=None,
             first: int = 0) -> EnsembleState:
        first = _first_realization(first)
        pos = np.asarray(positions, dtype=float)
        if pos.ndim == 2:
            if realizations is None:
                raise ValueError("give realizations= when positions has shape (N, 3)")
            pos = np.repeat(pos[None], int(realizations), axis=0)
        if pos.ndim != 3 or pos.shape[2] != 3 or not np.all(np.isfinite(pos)):
            raise ValueError(f"positions must be finite with shape (M, N, 3), got {pos.shape}")
        if orientations is not None:
            o = np.asarray(orientations, dtype=float)
            with np.errstate(invalid="ignore", divide="ignore"):
                o = o / np.linalg.norm(o, axis=-1, keepdims=True)
            if not np.all(np.abs(np.broadcast_to(o, pos.shape) - p) <= 1e-12):
                raise ValueError(f"orientations must all be the fixed orientation {p.tolist()} of this integrator "
                                 "(or None)")
        ori = np.broadcast_to(p, pos.shape).copy()
        return EnsembleState(pos.copy(), ori, stream_states(seed, pos.shape[0], first), 0, dt)

    def step(state: EnsembleState, n_steps: int) -> EnsembleState:
        n_steps = _n_steps(n_steps)
        m = state.positions.shape[0]
        start = state.step
        status = np.zeros(m, np.int64)
        fail_step = np.full(m, -1, np.int64)
        fail_particle = np.full(m, -1, np.int64)
        _run(state.positions, state.rng, n_steps, dt, geometry.kernels.params,
             geometry.kernels.translational_mobility, geometry.kernels.slip_pair_velocity, kT, v0, p, V2s, V4a,
             big_r, k_c, weight, max_jump, status, fail_step, fail_particle)
        return _raise_failures(state, n_steps, start, status, fail_step, fail_particle, max_jump, "reduce dt")

    return init, step
