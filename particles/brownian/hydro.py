"""Brownian dynamics with hydrodynamic interactions (eq. `mobility-formulation`), Ermak-McCammon.

Per step, for each realization (positions R, orientations p of N spheres):

``X(t+dt) = X + [U(X) + kT div(mu)] dt + sqrt(2 kT dt) mu^(1/2) xi``,  ``X = (R, rotation angles)``,

where ``U = (V, Omega)`` is the deterministic rigid-body motion of the geometry (mobilities times body
forces and torques, plus the propulsion tensors times the slip modes, which follow the orientations:
``SlipModes.uniaxial(p, ...)``), the Brownian part has covariance ``2 kT dt mu`` (Cholesky or Lanczos,
:mod:`.noise`), and ``p`` is advanced by an exact rotation. The ``kT div(mu)`` drift is zero for the
unbounded RPY mobility (divergence-free, including its overlap form) and needed for position-dependent
mobilities (walls): ``drift="analytic"`` takes a callable or the geometry's own ``mobility_divergence``,
``drift="rfd"`` uses random finite differences ``(kT/delta) [mu(R + delta W/2) - mu(R - delta W/2)] . W``
(Delong, Usabiaga, Donev, JCP 143, 144107 (2015)), unbiased in the mean. The default ``drift="auto"`` is the
geometry's analytic divergence on a non-uniform geometry (``geometry.uniform`` False: plane boundaries) and no
drift on a uniform one. On a non-uniform geometry a centre crossing the boundary (``geometry.clearance < 0``)
fails its step with reason ``"boundary"``.

Realizations get independent ``numpy.random.Generator`` streams spawned from one SeedSequence (held in
``EnsembleState.rng`` as a list), so a realization's trajectory depends only on (seed, its index). The
fields are evaluated at ``t = state.time`` of each step. Failures follow :mod:`.integrators`.
"""

from __future__ import annotations

import numpy as np

from .. import _validate as _v
from ..modes import SlipModes
from .. import fields as _f
from .ideal import BOUNDARY, JUMP, NAN, OK
from .ideal import rotate_vectors as _rotate
from .integrators import (SLIP_MODES, EnsembleState, _BoundaryGuard, _check_common, _check_slip, _field_evaluator,
                          _field_parts, _first_realization, _n_steps, _raise_failures)
from .noise import make_noise, mobility_operator

__all__ = ["make_hydrodynamic_integrator"]


def make_hydrodynamic_integrator(geometry, *, kT: float, dt: float, v0: float = 0.0, omega: float = 0.0,
                                 slip: dict | None = None, fields=None, max_jump: float | None = None,
                                 noise="cholesky", tol: float = 1e-3, plane=None, drift: str = "auto",
                                 divergence=None, rfd_delta: float = 1e-4):
    """Factory ``init, step`` for Brownian dynamics with full hydrodynamic interactions.

    Args:
        geometry: geometry with ``radius``, ``rigid_body_motion(pos, forces, torques, modes)``,
            ``mobility_matrix(pos)`` and ``apply_mobility(pos, forces, torques)`` (e.g. :class:`particles.Unbounded`).
        kT: thermal energy >= 0 [energy]; dt: time step > 0 [time].
        v0: self-propulsion ``V^A = v0 p`` [length/time]; omega: self-rotation ``Omega^A = omega p`` [1/time]
            (in a plane: ``omega n`` about the normal), both as slip modes (1s, 2a) whose flows reach the
            neighbours.
        slip: higher uniaxial amplitudes ``{"V2s", "V3t", "V3a", "V3s", "V4a"}`` [velocity]
            (:meth:`particles.SlipModes.uniaxial`).
        fields: body forces/torques (:mod:`particles.fields`), evaluated per realization at ``t = state.time``.
        max_jump: largest displacement per step before the run stops (default: the radius).
        noise: ``"cholesky"``, ``"lanczos"`` (matrix-free, tolerance ``tol``), ``"split"`` (the geometry's own
            sampler ``geometry.brownian_sample(positions, rng)``, e.g. the positively split Ewald noise of
            :class:`particles.Periodic`: O(N log N)) or a callable ``(positions, xi) -> mu^(1/2) xi`` (6N,)
            supplied with a custom mobility.
        plane: unit normal of the plane of motion (monolayer), or None for 3D.
        drift: the ``kT div(mu)`` term. ``"auto"`` (default): ``"analytic"`` when ``divergence`` is given or the
            geometry is not uniform (``geometry.uniform`` False: next to a boundary), ``"none"`` otherwise (the
            unbounded RPY mobility is divergence-free in 3D; in a plane pass ``drift="analytic"`` for its in-plane
            drift). ``"analytic"``: ``divergence(positions) -> (6N,)`` gives ``div mu``; without ``divergence``
            the geometry's own, ``geometry.mobility_divergence`` in 3D, ``geometry.inplane(plane).divergence`` in
            a plane. ``"rfd"``: random finite differences with step ``rfd_delta * radius``. ``"none"``: no drift
            (biased for a position-dependent mobility: the stationary density is then not Boltzmann). The choice
            made is ``step.drift``.

    Returns:
        ``init(positions, orientations, *, realizations=None, seed=None, first=0) -> EnsembleState`` (``rng``:
        one Generator per realization) and ``step(state, n_steps)``, which raises
        :class:`~.integrators.SimulationError` (semantics of :mod:`.integrators`). On a non-uniform geometry a
        step after which a centre has ``geometry.clearance < 0`` (it crosses the boundary) fails with reason
        ``"boundary"``, with or without a declared steric wall (nothing is clipped), and ``init`` refuses starts
        with a negative clearance.
    """
    fluid = geometry
    b = float(fluid.radius)
    kT, dt, v0, omega, max_jump = _check_common(kT, dt, v0, omega, max_jump, b)
    amplitudes = {k: v for k, v in _check_slip(slip, SLIP_MODES, "hydrodynamic").items() if v != 0}
    if v0 != 0:
        amplitudes["vs"] = v0
    if drift not in ("auto", "none", "analytic", "rfd"):
        raise ValueError(f"drift must be one of ['auto', 'none', 'analytic', 'rfd'], got {drift!r}")
    nonuniform = not getattr(fluid, "uniform", True)
    if drift == "auto":
        drift = "analytic" if (divergence is not None or nonuniform) else "none"
    own_divergence = drift == "analytic" and divergence is None
    if own_divergence:
        divergence = _geometry_divergence(fluid, plane)
    if drift == "analytic" and not callable(divergence):
        raise ValueError("drift='analytic' needs divergence=callable(positions) -> (6N,) div(mu)")
    split = isinstance(noise, str) and noise == "split"
    if split and not callable(getattr(fluid, "brownian_sample", None)):
        raise ValueError(f"noise='split' needs a geometry with brownian_sample(positions, rng) (e.g. particles.Periodic); "
                         f"{type(fluid).__name__} has none: use noise='cholesky' or 'lanczos'")
    if callable(noise) or split:
        sqrt_mobility = noise if callable(noise) else None
        sampler = None
    else:
        sqrt_mobility = None
        sampler = make_noise(noise, kT=max(kT, 1e-300), dt=dt, tol=tol) if kT > 0 else None
    normal = None if plane is None else _v.array(plane, "plane", (3,))
    if normal is not None:
        if np.linalg.norm(normal) == 0:
            raise ValueError("plane must be a non-zero normal vector")
        normal = normal / np.linalg.norm(normal)
    if omega != 0 and normal is None:
        amplitudes["ws"] = omega
    parts = _field_parts(fields)
    stiff = sum(float(f.stiffness) for f in parts)
    if np.isfinite(stiff) and stiff * fluid.mu_t * dt >= 0.5:
        raise ValueError(f"dt = {dt:g} is too large for the fields: mu_T * stiffness * dt = "
                         f"{stiff * fluid.mu_t * dt:.3g} must be < 0.5 (dt < {0.5 / (stiff * fluid.mu_t):.3g})")
    wca = [f for f in parts if isinstance(f, _f.WCA)]
    box = getattr(fluid, "box", None)
    for w in wca:
        if box is not None and (w.box is None or not np.allclose(w.box, box, rtol=1e-12, atol=0)):
            raise ValueError(f"fields: on the periodic geometry {fluid!r} the WCA repulsion needs the same box for its "
                             f"minimum images: WCA(epsilon, r_min, box=geometry.box), got {w!r}")
    evaluate = _field_evaluator(fields)
    guard_start = _BoundaryGuard(fluid, parts, 0) if nonuniform else None

    def init(positions, orientations, *, realizations: int | None = None, seed=None, first: int = 0) -> EnsembleState:
        """``first``: index of the first realization; realization ``m`` gets the Generator of child
        ``first + m`` of ``SeedSequence(seed)``, as in a run of more realizations with the same seed."""
        first = _first_realization(first)
        pos = np.asarray(positions, dtype=float)
        ori = np.asarray(orientations, dtype=float)
        if pos.ndim == 2:
            pos = np.broadcast_to(pos, (1 if realizations is None else int(realizations),) + pos.shape)
        if ori.ndim == 2:
            ori = np.broadcast_to(ori, pos.shape)
        pos = _v.array(pos, "positions", (None, None, 3)).copy()
        ori = _v.array(ori, "orientations", pos.shape).copy()
        ori /= np.linalg.norm(ori, axis=-1, keepdims=True)
        if guard_start is not None:
            guard_start.check_start(pos)
        if own_divergence and kT > 0:  # the geometry's divergence exists for this motion (e.g. in-plane normals)
            try:
                divergence(pos[0])
            except (NotImplementedError, ValueError) as err:
                raise ValueError(f"drift='analytic' (the default on {type(fluid).__name__}) needs the geometry's "
                                 f"divergence, which fails here: {err}; pass drift='rfd' or divergence=") from err
        for w in wca:
            for m, p in enumerate(pos):
                d = w.min_distance(p)
                if d < 0.8 * w.r_min:
                    raise ValueError(f"overlapping start: realization {m} has two particles at distance {d:.3g} "
                                     f"< 0.8 r_min = {0.8 * w.r_min:.3g} of the WCA repulsion")
        ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
        if first:  # the children first, first+1, ... of ss (what ss.spawn would give after `first` children)
            ss = np.random.SeedSequence(ss.entropy, spawn_key=ss.spawn_key, pool_size=ss.pool_size,
                                        n_children_spawned=ss.n_children_spawned + first)
        rngs = [np.random.default_rng(s) for s in ss.spawn(pos.shape[0])]
        return EnsembleState(pos, ori, rngs, 0, dt)

    def _velocity(pos, ori, t):
        n = pos.shape[0]
        F = T = None
        if evaluate is not None:
            F, T = evaluate(pos, ori, t)
        modes = None
        if amplitudes:
            modes = SlipModes.uniaxial(ori, radius=b, **amplitudes)
        if omega != 0 and normal is not None:  # chiral: Omega^A = omega n, i.e. V^(2a) = -b omega n
            modes = modes if modes is not None else SlipModes(n=n)
            modes._c["2a"] = np.broadcast_to(-b * omega * normal, (n, 3)).copy()
        V, W = fluid.rigid_body_motion(pos, forces=F, torques=T, modes=modes)
        return np.concatenate([V.ravel(), W.ravel()]), n

    def _one_step(pos, ori, rng, t):
        u, n = _velocity(pos, ori, t)
        dx = u * dt
        if kT > 0:
            xi = None if split else rng.standard_normal(6 * n)
            if split:
                dx += np.sqrt(2 * kT * dt) * fluid.brownian_sample(pos, rng)
            elif sqrt_mobility is not None:
                dx += np.sqrt(2 * kT * dt) * sqrt_mobility(pos, xi)
            elif sampler.kind == "cholesky":
                dx += sampler(fluid.mobility_matrix(pos), xi)
            else:
                dx += sampler(mobility_operator(fluid, pos), xi)
            if drift == "analytic":
                dx += kT * dt * np.asarray(divergence(pos), dtype=float)
            elif drift == "rfd":
                w = rng.standard_normal(6 * n)
                if normal is not None:  # in-plane displacements only: the RFD then estimates div_2D(M)
                    wt = w[: 3 * n].reshape(n, 3)
                    wt -= np.outer(wt @ normal, normal)
                delta = rfd_delta * b
                shift = 0.5 * delta * w[: 3 * n].reshape(n, 3)
                fw, tw = w[: 3 * n].reshape(n, 3), w[3 * n:].reshape(n, 3)
                vp, wp = fluid.apply_mobility(pos + shift, forces=fw, torques=tw)
                vm, wm = fluid.apply_mobility(pos - shift, forces=fw, torques=tw)
                dx += kT * dt / delta * np.concatenate([(vp - vm).ravel(), (wp - wm).ravel()])
        dr = dx[: 3 * n].reshape(n, 3)
        dth = dx[3 * n:].reshape(n, 3)
        if normal is not None:
            dr = dr - np.outer(dr @ normal, normal)
            dth = np.outer(dth @ normal, normal)
        return dr, dth

    def step(state: EnsembleState, n_steps: int) -> EnsembleState:
        """Advance all realizations by ``n_steps``; a failing realization keeps its state from before its
        failing step and stops, the others complete the chunk (:mod:`.integrators`)."""
        n_steps = _n_steps(n_steps)
        start = state.step
        m_tot = state.positions.shape[0]
        status = np.zeros(m_tot, np.int64)
        fail_step = np.full(m_tot, -1, np.int64)
        fail_particle = np.full(m_tot, -1, np.int64)
        guard = _BoundaryGuard(fluid, parts, m_tot) if nonuniform else None
        for k in range(n_steps):
            t = (start + k) * dt
            for m in range(m_tot):
                if status[m] != OK:
                    continue
                dr, dth = _one_step(state.positions[m], state.orientations[m], state.rng[m], t)
                jump = np.linalg.norm(dr, axis=1)
                bad = np.flatnonzero(~(jump <= max_jump))
                if len(bad):
                    i = int(bad[0])
                    status[m] = JUMP if np.isfinite(jump[i]) else NAN
                    fail_step[m], fail_particle[m] = k, i
                    continue
                if guard is not None:
                    new = state.positions[m] + dr
                    gap = guard.clearance(new)
                    bad = np.flatnonzero(~(gap >= 0))
                    if len(bad):
                        i = int(bad[0])
                        status[m] = BOUNDARY
                        fail_step[m], fail_particle[m] = k, i
                        guard.record(m, new[i, 2], gap[i])
                        continue
                state.positions[m] += dr
                state.orientations[m] = _rotate(state.orientations[m], dth)
            if np.all(status != OK):
                break
        return _raise_failures(state, n_steps, start, status, fail_step, fail_particle, max_jump,
                               "reduce dt or check the forces", boundary=guard)

    step.drift = drift
    return init, step


def _geometry_divergence(fluid, plane):
    """The geometry's ``div mu`` (6N,) as a callable (3D: ``mobility_divergence``; in a plane: the in-plane one of
    ``fluid.inplane(plane)``), or None when the geometry has none."""
    if plane is None:
        return getattr(fluid, "mobility_divergence", None)
    if not hasattr(fluid, "inplane"):
        return None
    return fluid.inplane(plane).divergence
