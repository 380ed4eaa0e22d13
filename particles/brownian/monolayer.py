"""Compiled Brownian dynamics of hydrodynamically interacting active spheres in a monolayer (unbounded fluid),
vectorised over realizations.

Spheres move in the plane z = 0 (x, y) and turn about z (theta, ``p = (cos theta, sin theta, 0)``). On these
3N degrees of freedom the mobility is the in-plane restriction of the 6N x 6N RPY matrix of
:class:`particles.Unbounded` (overlap forms of Wajnryb et al. for r < 2b): per pair
``mu^TT = a I + c n n`` (2 x 2), ``mu^RT_z = -m(r) (n x .)_z``, ``mu^RR_zz = a_R(r)``. Euler-Maruyama:

``X(t+dt) = X + [M.(F, T) + V^A] dt + kT div_2D(M) dt + sqrt(2 kT dt) L xi``,  ``L L^T = M`` (Cholesky),

with ``V^A = v0 p``, ``Omega^A = omega z`` (self-rotation about the normal) and the in-plane Ito drift of :mod:`.drift` (the 3D RPY tensor is divergence-free, its
in-plane block is not). Forces: a harmonic trap ``-k (R - R_0)`` and a constant force; torques: constant.
Random streams: xoshiro256** per realization from ``(seed, index)`` (:mod:`.rng`), as the ideal path.

**Trap lattices and slip modes** (the paper's `sec:Dynamics-optical` with noise): with a HarmonicTraps of N
centres in z = 0 (particle i in trap i) or uniaxial slip amplitudes (V2s, V3t, V3a, V3s, V4a), the deterministic
part is the in-plane mobility times the forces and torques plus one compiled call of
:func:`particles._unbounded_kernels.uniaxial_motion` per step for the slip modes' pair propulsion and ``vs p``
(together the numbers of ``rigid_body_motion``), the noise and the drift the in-plane mobility's as above. The slip
pair terms have no overlap form: a step that starts with two spheres closer than 2b fails with reason ``"overlap"``; a
:class:`~particles.fields.WCA` repulsion with ``r_min > 2b`` keeps them apart.
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .. import _validate as _v
from .._jit import jit
from .. import fields as _f
from .._unbounded_kernels import uniaxial_motion
from .integrators import (SLIP_MODES, EnsembleState, SimulationError, _check_common, _check_slip, _field_parts,
                          _first_realization, _n_steps, _raise_failures)
from .rng import normal, stream_states

__all__ = ["make_monolayer_integrator", "monolayer_mobility"]

OK, NAN, JUMP, OVERLAP = 0, 1, 2, 4


def monolayer_mobility(fluid, xy, out, drift):
    """Fill ``out`` (3N, 3N) with the mobility of ``fluid`` on (x_1, y_1, ..., x_N, y_N, theta_1..theta_N) and
    ``drift`` (2N,) with ``div_2D`` of its translational part; ``xy`` (N, 2) C-contiguous. The compiled kernel
    ``fluid.kernels.inplane_mobility`` (for the unbounded fluid: :func:`particles._unbounded_kernels.inplane_mobility`)."""
    k = fluid.kernels
    k.inplane_mobility(xy, k.params, out, drift)


@jit(parallel=True)
def _run(pos, ori, rng, nsteps, dt, params, mobility, kT, vs, omega, trap_k, centre, force, torque, with_drift,
         max_jump, status, fail_step, fail_particle):
    """The compiled loop; ``mobility(xy, params, out, drift)`` is the geometry's in-plane kernel
    (``geometry.kernels.inplane_mobility``), a jitted function passed as an argument (one specialisation per
    kernel, kept in numba's cache: :func:`particles._jit.kernel`)."""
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
            mobility(xy, params, mob, drift)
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
                gen[2 * n + i] = (vel[2 * n + i] + omega) * dt + amp * noise[2 * n + i]
            if bad:  # nothing of the failing step is applied
                break
            for i in range(n):
                xy[i, 0] += gen[2 * i]
                xy[i, 1] += gen[2 * i + 1]
                th[i] += gen[2 * n + i]
        for i in range(n):
            pos[mm, i, 0], pos[mm, i, 1] = xy[i, 0], xy[i, 1]
            ori[mm, i, 0], ori[mm, i, 1], ori[mm, i, 2] = math.cos(th[i]), math.sin(th[i]), 0.0


@jit(parallel=True)
def _run_lattice(pos, ori, rng, nsteps, dt, params, mobility, kT, amps, flags, b, eta, mu_t, mu_r, omega, trap_k,
                 centres, force, torque, wca_eps, wca_rmin, with_drift, max_jump, status, fail_step, fail_particle):
    """The compiled loop of trap lattices and slip modes (module docstring): ``centres`` (N, 2) one trap per
    particle, ``amps`` (N, 7) the uniaxial amplitudes of :func:`uniaxial_motion` (ws = 0: ``omega`` turns about z),
    a WCA pair repulsion ``eps [(r_min/r)^12 - 2 (r_min/r)^6 + 1]`` below r_min when ``wca_eps > 0``."""
    m_tot, n = pos.shape[0], pos.shape[1]
    amp = math.sqrt(2 * kT * dt)
    for mm in prange(m_tot):
        if status[mm] != OK:
            continue
        s = rng[mm]
        mob = np.empty((3 * n, 3 * n))
        drift = np.zeros(2 * n)
        xy = np.empty((n, 2))
        th = np.empty(n)
        r3 = np.zeros((3, n))
        p3 = np.zeros((3, n))
        f3 = np.zeros((3, n))
        t3 = np.zeros((3, n))
        vel = np.empty((3, n))
        omg = np.empty((3, n))
        zero3 = np.zeros((3, n))
        gen = np.empty(3 * n)
        move = np.empty(3 * n)
        xi = np.empty(3 * n)
        noise = np.zeros(3 * n)
        for i in range(n):
            xy[i, 0], xy[i, 1] = pos[mm, i, 0], pos[mm, i, 1]
            th[i] = math.atan2(ori[mm, i, 1], ori[mm, i, 0])
        for step in range(nsteps):
            for i in range(n):
                r3[0, i], r3[1, i] = xy[i, 0], xy[i, 1]
                p3[0, i], p3[1, i] = math.cos(th[i]), math.sin(th[i])
                f3[0, i] = force[0] - trap_k * (xy[i, 0] - centres[i, 0])
                f3[1, i] = force[1] - trap_k * (xy[i, 1] - centres[i, 1])
                t3[2, i] = torque
            if wca_eps > 0:
                for i in range(n):
                    for j in range(i + 1, n):
                        dx = xy[i, 0] - xy[j, 0]
                        dy = xy[i, 1] - xy[j, 1]
                        r2 = dx * dx + dy * dy
                        if r2 < wca_rmin * wca_rmin:
                            s6 = (wca_rmin * wca_rmin / r2) ** 3
                            g = 12.0 * wca_eps * (s6 * s6 - s6) / r2  # -dU/dr / r
                            f3[0, i] += g * dx
                            f3[1, i] += g * dy
                            f3[0, j] -= g * dx
                            f3[1, j] -= g * dy
            # slip pair terms and vs p from the compiled uniaxial kernel (forces and torques zero there), the
            # mobility times the forces and torques from the in-plane matrix the noise needs anyway
            if not uniaxial_motion(r3, p3, zero3, zero3, amps, flags, b, eta, mu_t, mu_r, vel, omg):
                status[mm] = OVERLAP
                fail_step[mm] = step
                fail_particle[mm] = -1
                break
            mobility(xy, params, mob, drift)
            for i in range(n):
                gen[2 * i], gen[2 * i + 1], gen[2 * n + i] = f3[0, i], f3[1, i], t3[2, i]
            mf = mob @ gen
            for i in range(n):
                vel[0, i] += mf[2 * i]
                vel[1, i] += mf[2 * i + 1]
                omg[2, i] += mf[2 * n + i]
            if kT > 0:
                chol = np.linalg.cholesky(mob)
                for k in range(3 * n):
                    xi[k] = normal(s)
                noise = chol @ xi
            bad = False
            for i in range(n):
                dx = vel[0, i] * dt + amp * noise[2 * i]
                dy = vel[1, i] * dt + amp * noise[2 * i + 1]
                if with_drift and kT > 0:
                    dx += kT * dt * drift[2 * i]
                    dy += kT * dt * drift[2 * i + 1]
                jump = dx * dx + dy * dy
                if not (jump <= max_jump * max_jump):
                    status[mm] = NAN if jump != jump else JUMP
                    fail_step[mm] = step
                    fail_particle[mm] = i
                    bad = True
                    break
                move[2 * i], move[2 * i + 1] = dx, dy
                move[2 * n + i] = (omg[2, i] + omega) * dt + amp * noise[2 * n + i]
            if bad:  # nothing of the failing step is applied
                break
            for i in range(n):
                xy[i, 0] += move[2 * i]
                xy[i, 1] += move[2 * i + 1]
                th[i] += move[2 * n + i]
        for i in range(n):
            pos[mm, i, 0], pos[mm, i, 1] = xy[i, 0], xy[i, 1]
            ori[mm, i, 0], ori[mm, i, 1], ori[mm, i, 2] = math.cos(th[i]), math.sin(th[i]), 0.0


def _monolayer_fields(fields):
    """(trap_k, centres (K, 2), force (2,), torque T_z) of the fields the compiled monolayer carries (K = 1: one
    trap for all; K > 1: one trap per particle)."""
    supported = ("HarmonicTraps with one centre or one per particle, ConstantForce (in-plane), ConstantTorque "
                 "(about z) and WCA (pair repulsion), all static; the monolayer's plane is z = 0")
    trap_k, centre, force, torque = 0.0, np.zeros((1, 2)), np.zeros(2), 0.0
    wca = (0.0, 0.0)
    traps = 0
    for f in _field_parts(fields):
        if getattr(f, "time_dependent", False):
            raise ValueError(f"fields: the monolayer integrator carries static fields only, got the time-dependent "
                             f"{type(f).__name__}; supported: {supported}")
        if type(f) is _f.HarmonicTraps:
            c = np.atleast_2d(f.centres)
            if traps:
                raise ValueError(f"fields: the monolayer integrator carries one HarmonicTraps; supported: {supported}")
            if np.any(c[:, 2] != 0):
                raise ValueError(f"fields: the trap centres must lie in the plane z = 0, got {c.tolist()}")
            traps += 1
            trap_k, centre = float(f.k), np.ascontiguousarray(c[:, :2], dtype=float)
        elif isinstance(f, _f.ConstantForce) and type(f) in (_f.ConstantForce, _f.Gravity):
            if f.force[2] != 0:
                raise ValueError(f"fields: a force on the monolayer must lie in the plane z = 0, got {f.force.tolist()}; "
                                 f"supported: {supported}")
            force = force + f.force[:2]
        elif type(f) is _f.WCA:
            wca = (float(f.eps), float(f.r_min))
        elif type(f) is _f.ConstantTorque:
            if f.torque[0] != 0 or f.torque[1] != 0:
                raise ValueError(f"fields: a torque on the monolayer must be about z, got {f.torque.tolist()}; "
                                 f"supported: {supported}")
            torque += float(f.torque[2])
        else:
            raise ValueError(f"fields: {type(f).__name__} is not carried by the monolayer integrator; supported: "
                             f"{supported}")
    return trap_k, centre, force, torque, wca


def make_monolayer_integrator(geometry, *, kT: float, dt: float, v0: float = 0.0, omega: float = 0.0, slip=None,
                              fields=None, max_jump: float | None = None, drift: bool = True):
    """Factory ``init, step`` for the compiled monolayer with hydrodynamic interactions (module docstring).

    Args:
        geometry: :class:`particles.Unbounded` (``radius``, ``viscosity``). kT >= 0 [energy]; dt > 0 [time].
        v0: self-propulsion speed along p [length/time]. omega: self-rotation rate about z [1/time]
            (``Omega^A = omega z``, added to the angular velocity, not a torque).
        slip: uniaxial amplitudes ``{"V2s", "V3t", "V3a", "V3s", "V4a"}`` [velocity] (module docstring: their pair
            propulsion through :func:`particles._unbounded_kernels.uniaxial_motion`).
        fields: HarmonicTraps in z = 0 (stiffness k) with one centre, or one centre per particle (a trap
            lattice: particle i in trap i), ConstantForce (F_x, F_y, 0), ConstantTorque (0, 0, T_z) and a WCA
            repulsion with r_min > 2b (the lattice path), static; others raise ValueError.
        max_jump: largest displacement per step (default: the radius).
        drift: include ``kT div_2D(M)`` (switch off only to show that it is needed).

    ``init(positions (N, 3) or (M, N, 3) with z = 0, orientations in the plane, *, realizations, seed, first=0)``;
    ``step(state, n_steps)`` advances in place; raises :class:`~.integrators.SimulationError` at a NaN or an
    over-large step (semantics of :mod:`.integrators`).
    """
    if geometry.kernels is None:
        raise ValueError(f"the compiled monolayer integrator needs a geometry with compiled kernels "
                         f"(particles.Unbounded); {type(geometry).__name__} has none: use the 'hydrodynamic' kind"
                         " with plane=(0, 0, 1) or, without interactions, 'ideal'")
    b, eta = float(geometry.radius), float(geometry.viscosity)
    kT, dt, v0, omega, max_jump = _check_common(kT, dt, v0, omega, max_jump, b)
    slip = {k: v for k, v in _check_slip(slip, SLIP_MODES, "monolayer").items() if v != 0}
    trap_stiffness, centres, f0, torque, (wca_eps, wca_rmin) = _monolayer_fields(fields)
    lattice = bool(slip) or centres.shape[0] > 1 or wca_eps > 0
    if wca_eps > 0 and wca_rmin <= 2 * b:
        raise ValueError(f"fields: WCA r_min must exceed 2b = {2 * b:g} in the monolayer (its slip pair terms have no "
                         f"overlap form: the repulsion must act before contact), got r_min = {wca_rmin:g}")
    if wca_eps > 0 and _f.WCA(wca_eps, wca_rmin).stiffness * geometry.mu_t * dt > 0.5:
        raise ValueError(f"dt = {dt:g} is too large for the WCA repulsion: mu_T * stiffness * dt must be <= 0.5 "
                         f"(stiffness {_f.WCA(wca_eps, wca_rmin).stiffness:.3g} at 0.9 r_min)")
    amps = np.zeros(7)
    amps[0] = v0
    for c, key in enumerate(("V2s", "V3t", "V3a", "V3s", "V4a")):
        amps[2 + c] = slip.get(key, 0.0)
    flags = np.zeros(7, dtype=np.int64)  # forces and torques go through the in-plane mobility (the loop)
    flags[2:] = (amps[2:] != 0).astype(np.int64)
    if trap_stiffness * dt * geometry.mu_t > 0.5:
        raise ValueError(f"dt = {dt:g} is too large for the trap: mu_T k dt must be <= 0.5")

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
        if centres.shape[0] > 1 and centres.shape[0] != pos.shape[1]:
            raise ValueError(f"fields: a trap lattice needs one trap per particle, got {centres.shape[0]} traps for "
                             f"{pos.shape[1]} particles")
        return EnsembleState(pos.copy(), ori / norm[..., None], stream_states(seed, pos.shape[0], first), 0, dt)

    def step(state: EnsembleState, n_steps: int) -> EnsembleState:
        n_steps = _n_steps(n_steps)
        m = state.positions.shape[0]
        start = state.step
        status = np.zeros(m, np.int64)
        fail_step = np.full(m, -1, np.int64)
        fail_particle = np.full(m, -1, np.int64)
        if lattice:
            n = state.positions.shape[1]
            c = centres if centres.shape[0] == n else np.repeat(centres, n, axis=0)
            _run_lattice(state.positions, state.orientations, state.rng, n_steps, dt, geometry.kernels.params,
                         geometry.kernels.inplane_mobility, kT, np.ascontiguousarray(np.tile(amps, (n, 1))), flags, b,
                         eta, geometry.mu_t, geometry.mu_r, omega, trap_stiffness, np.ascontiguousarray(c), f0, torque,
                         wca_eps, wca_rmin, bool(drift), max_jump, status, fail_step, fail_particle)
            over = np.flatnonzero(status == OVERLAP)
            if len(over):
                status[status == OVERLAP] = OK  # reported here; _raise_failures words the others
                r = int(over[0])
                state.step = start + n_steps
                raise SimulationError(f"two spheres closer than 2b at step {start + int(fail_step[r])}, realization "
                                      f"{r}: the slip modes' pair terms have no overlap form; {len(over)} of {m} "
                                      f"realizations stopped before that step, the others completed the chunk of "
                                      f"{n_steps} steps; reduce dt or kT, or space the traps further", state,
                                      step=start + int(fail_step[r]), realization=r, particle=-1, reason="overlap")
        else:
            _run(state.positions, state.orientations, state.rng, n_steps, dt, geometry.kernels.params,
                 geometry.kernels.inplane_mobility, kT, v0, omega, trap_stiffness,
                 centres[0], f0, torque, bool(drift), max_jump, status, fail_step, fail_particle)
        return _raise_failures(state, n_steps, start, status, fail_step, fail_particle, max_jump, "reduce dt")

    return init, step
