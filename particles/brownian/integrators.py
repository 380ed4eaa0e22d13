"""Integrator factories with one signature, one state and one error.

Every kind is built the same way::

    init, step = make_<kind>_integrator(geometry, *, kT, dt, v0=0.0, omega=0.0, slip=None, fields=None,
                                        max_jump=None, **kind_specific)
    state = init(positions, orientations, *, realizations=None, seed=None, first=0)  # EnsembleState
    state = step(state, n_steps)                                                      # in place

or through the registry, ``make_integrator(kind, geometry, **kw)`` with ``kind`` in :data:`KINDS`:

* ``"ideal"`` (:func:`make_ideal_integrator`): no hydrodynamic interactions (one-body mobilities of the
  geometry), compiled and parallel over M independent realizations of N particles (:mod:`.ideal`);
  any one-body field (static, time-dependent, user potentials) through a generic path. Kind-specific:
  ``plane``.
* ``"hydrodynamic"`` (:func:`.hydro.make_hydrodynamic_integrator`): full hydrodynamic interactions
  through the geometry (mobilities and propulsion tensors), noise by Cholesky or Lanczos, the
  ``kT div(mu)`` drift. Kind-specific: ``noise``, ``tol``, ``plane``, ``drift``, ``divergence``, ``rfd_delta``.
* ``"monolayer"`` (:func:`.monolayer.make_monolayer_integrator`): compiled, hydrodynamically interacting
  spheres in the plane z = 0. Kind-specific: ``drift`` (bool).
* ``"fixed_orientation"`` (:func:`.dipoles.make_fixed_orientation_integrator`): compiled, hydrodynamically
  interacting spheres with one fixed orientation in 3D. Kind-specific: ``orientation``.

Common parameters (the same meaning for every kind):

* ``kT`` >= 0 [energy]; ``dt`` > 0 [time].
* ``v0``: self-propulsion, ``V^A = v0 p`` [length/time].
* ``omega``: self-rotation rate [1/time]: ``Omega^A = omega p`` in 3D; for motion in a plane (``"ideal"``
  with ``plane=n``, ``"monolayer"``) the rotation rate about the plane normal (chiral ABPs,
  ``Omega^A = omega n``), a self-rotation, not a torque.
* ``slip``: the higher uniaxial modes ``{"V2s", "V3t", "V3a", "V3s", "V4a"}`` [velocity]
  (eq. `uniaxial-parametrization`); a kind that cannot carry a mode refuses it (ValueError naming it).
* ``fields``: a :class:`particles.fields.Field` or a sum of fields (body forces and torques); a kind
  refuses a field it cannot carry with a ValueError listing the ones it supports.
* ``max_jump``: the largest displacement of a particle in one step [length] (default: the radius).

One state: :class:`EnsembleState` (positions and orientations (M, N, 3), the random streams of the M
realizations in ``rng``: an (M, 4) uint64 array of xoshiro256** states for the compiled kinds, a list
of ``numpy.random.Generator`` for the hydrodynamic kind; ``step``; ``dt``; ``time``).

One error, :class:`SimulationError`, with one semantics for every kind. When a step of a realization
gives a NaN or a displacement larger than ``max_jump``:

* nothing of the failing step is applied to the failing realization: it keeps its positions and
  orientations from before that step (and takes no further steps in this call);
* the other realizations complete the chunk of ``n_steps`` steps;
* ``state.step`` advances by ``n_steps`` (the count of the realizations that completed the chunk);
* the error carries ``.state`` (the state, advanced as above), ``.step`` (the absolute index of the failing
  step: the failing realization holds the state after ``.step`` steps), ``.realization`` (the first
  failing realization), ``.particle`` (the first failing particle of it) and ``.reason``
  (``"nan"`` or ``"jump"``).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from collections.abc import Mapping

import numpy as np

from .. import _validate as _v
from .. import fields as _f
from .ideal import JUMP, NAN, OK, run_ideal, run_ideal_external
from .rng import stream_states

__all__ = ["EnsembleState", "SimulationError", "make_ideal_integrator", "make_integrator", "KINDS"]


class SimulationError(RuntimeError):
    """A step of a realization gave a NaN or a displacement larger than ``max_jump`` (module docstring).

    Attributes:
        state: the :class:`EnsembleState` (failing realization unchanged by its failing step, the others
            through the chunk, ``state.step`` advanced by ``n_steps``).
        step (int): absolute index of the failing step. realization (int), particle (int): the first
            failing realization and its first failing particle. reason (str): ``"nan"`` or ``"jump"``.
    """

    def __init__(self, message: str, state, *, step: int | None = None, realization: int | None = None,
                 particle: int | None = None, reason: str | None = None):
        super().__init__(message)
        self.state = state
        self.step = step
        self.realization = realization
        self.particle = particle
        self.reason = reason

    def __reduce__(self):  # picklable (distributed workers send it back)
        return (_rebuild_error, (type(self), str(self), self.state, self.step, self.realization, self.particle,
                                 self.reason))


def _rebuild_error(cls, message, state, step, realization, particle, reason):
    return cls(message, state, step=step, realization=realization, particle=particle, reason=reason)


@dataclasses.dataclass
class EnsembleState:
    """M realizations of N particles.

    Attributes:
        positions ((M, N, 3) ndarray) [length]; orientations ((M, N, 3) ndarray), unit vectors;
        rng: per-realization random streams: ((M, 4) uint64 ndarray) xoshiro256** states (compiled kinds)
            or a list of M ``numpy.random.Generator`` (hydrodynamic kind); step: steps taken;
        dt: time step [time]; time: ``step * dt``.
    """

    positions: np.ndarray
    orientations: np.ndarray
    rng: np.ndarray | list
    step: int
    dt: float

    @property
    def time(self) -> float:
        return self.step * self.dt

    def copy(self) -> "EnsembleState":
        if isinstance(self.rng, np.ndarray):
            rng = self.rng.copy()
        else:
            rng = []
            for g in self.rng:
                bg = type(g.bit_generator)()
                bg.state = g.bit_generator.state
                rng.append(np.random.Generator(bg))
        return dataclasses.replace(self, positions=self.positions.copy(), orientations=self.orientations.copy(),
                                   rng=rng)


# ---------------------------------------------------------------------------------------------- shared checks


def _check_common(kT, dt, v0, omega, max_jump, radius) -> tuple[float, float, float, float, float]:
    """Validate the common parameters; returns (kT, dt, v0, omega, max_jump)."""
    try:
        kT = float(kT)
    except (TypeError, ValueError):
        raise ValueError(f"kT must be a finite number >= 0, got {kT!r}") from None
    if not np.isfinite(kT) or kT < 0:
        raise ValueError(f"kT must be finite and >= 0, got {kT!r}")
    dt = _v.positive_scalar(dt, "dt")
    out = []
    for name, val in (("v0", v0), ("omega", omega)):
        try:
            x = float(val)
        except (TypeError, ValueError):
            x = float("nan")
        if not np.isfinite(x):
            raise ValueError(f"{name} must be a finite number, got {val!r}")
        out.append(x)
    max_jump = float(radius if max_jump is None else _v.positive_scalar(max_jump, "max_jump"))
    return kT, dt, out[0], out[1], max_jump


#: the higher uniaxial slip modes of ``slip=`` (V^A and Omega^A are ``v0`` and ``omega``)
SLIP_MODES = ("V2s", "V3t", "V3a", "V3s", "V4a")


def _check_slip(slip, supported: tuple, kind: str) -> dict:
    """``slip`` as a dict of floats over ``supported`` modes; a mode outside them raises ValueError."""
    if slip is None:
        return {}
    if not isinstance(slip, Mapping):
        raise ValueError(f"slip must be a dict of uniaxial mode amplitudes {list(SLIP_MODES)}, got {slip!r}")
    out = {}
    for key, val in slip.items():
        if key not in SLIP_MODES:
            raise ValueError(f"slip: unknown mode {key!r}; the modes are {list(SLIP_MODES)} (self-propulsion and "
                             "self-rotation are v0= and omega=)")
        try:
            x = float(val)
        except (TypeError, ValueError):
            x = float("nan")
        if not np.isfinite(x):
            raise ValueError(f"slip[{key!r}] must be a finite number, got {val!r}")
        if x != 0 and key not in supported:
            raise ValueError(f"slip: the {kind} integrator cannot carry mode {key!r}; it supports "
                             f"{list(supported) if supported else 'no slip modes'}")
        out[key] = x
    return out


def _field_parts(fields) -> list:
    """The parts of a Field (or a list of fields); None -> []."""
    if fields is None:
        return []
    if isinstance(fields, _f.Field):
        return list(_f.components(fields))
    if isinstance(fields, (list, tuple)):
        return [q for f in fields for q in _field_parts(f)]
    raise ValueError(f"fields must be a particles.fields.Field (or a sum of fields), got {type(fields).__name__}")


def _sum_fields(parts):
    total = None
    for p in parts:
        total = p if total is None else total + p
    return total


def _field_evaluator(fields):
    """``f(positions, orientations, t) -> (F, T)`` of a field (or None), passing ``t`` where it is accepted."""
    if fields is None:
        return None
    fields = _sum_fields(_field_parts(fields)) if not isinstance(fields, _f.Field) else fields
    try:
        params = list(inspect.signature(fields.forces_torques).parameters.values())
    except (TypeError, ValueError):
        params = []
    takes_t = any(p.kind == p.VAR_POSITIONAL for p in params) or len(params) >= 3
    if takes_t:
        return lambda pos, ori, t: fields.forces_torques(pos, ori, t)
    return lambda pos, ori, t: fields.forces_torques(pos, ori)


def _first_realization(first) -> int:
    """Validate a realization offset (an int >= 0)."""
    if isinstance(first, (bool, np.bool_)) or not isinstance(first, (int, np.integer)) or first < 0:
        raise ValueError(f"first (the index of the first realization) must be an int >= 0, got {first!r}")
    return int(first)


def _n_steps(n_steps) -> int:
    if isinstance(n_steps, (bool, np.bool_)) or not isinstance(n_steps, (int, np.integer)) or n_steps < 0:
        raise ValueError(f"n_steps must be an int >= 0, got {n_steps!r}")
    return int(n_steps)


def _raise_failures(state, n_steps: int, start: int, status, fail_step, fail_particle, max_jump: float, hint: str):
    """Advance ``state.step`` by ``n_steps`` and raise SimulationError for the first failed realization
    (``fail_step`` relative to ``start``), or return the state when none failed."""
    state.step = start + n_steps
    bad = np.flatnonzero(np.asarray(status) != OK)
    if not len(bad):
        return state
    r = int(bad[0])
    reason = "nan" if int(status[r]) == NAN else "jump"
    what = "NaN in the displacement" if reason == "nan" else f"displacement larger than max_jump = {max_jump:g}"
    step, particle = start + int(fail_step[r]), int(fail_particle[r])
    raise SimulationError(f"{what} at step {step}, particle {particle}, realization {r}: {len(bad)} of {len(status)} "
                          f"realizations stopped before their failing steps, the others completed the chunk of "
                          f"{n_steps} steps from step {start} (realization {r}: {what} at step {step} of the run, "
                          f"step {int(fail_step[r])} of the chunk, for particle {particle}); {hint}", state, step=step,
                          realization=r, particle=particle, reason=reason)


# ---------------------------------------------------------------------------------------------- ideal


_IDEAL_COMPILED = (_f.HarmonicTraps, _f.ConstantForce, _f.Gravity, _f.ConstantTorque, _f.BottomHeavy,
                   _f.HarmonicWall)


def _compiled_ideal(parts) -> bool:
    """Whether the compiled ideal kernel carries every part (static fields of the supported types)."""
    return all(type(f) in _IDEAL_COMPILED and not getattr(f, "time_dependent", False) for f in parts) and \
        sum(type(f) is _f.HarmonicWall for f in parts) <= 1 and sum(type(f) is _f.HarmonicTraps for f in parts) <= 1


def _ideal_params(parts, n):
    """Translate the supported one-body fields into kernel parameters."""
    trap_k, centres = 0.0, np.zeros((n, 3))
    force, torque = np.zeros(3), np.zeros(3)
    T0, wall_k, wall_h = 0.0, 0.0, -np.inf
    for f in parts:
        if isinstance(f, _f.HarmonicTraps):
            trap_k = f.k
            centres = np.broadcast_to(f.centres, (n, 3)).astype(float).copy()
        elif isinstance(f, _f.ConstantForce):
            force = force + f.force
        elif isinstance(f, _f.ConstantTorque):
            torque = torque + f.torque
        elif isinstance(f, _f.BottomHeavy):
            T0 += f.T0
        elif isinstance(f, _f.HarmonicWall):
            wall_k, wall_h = f.k, f.height
    return trap_k, centres, force, torque, T0, wall_k, wall_h


def _check_one_body(parts, kind: str):
    pair = [type(f).__name__ for f in parts if getattr(f, "pair", False) or isinstance(f, _f.WCA)]
    if pair:
        raise ValueError(f"fields: {', '.join(pair)} is not a one-body field (it acts between particles), which the "
                         f"{kind} integrator does not carry; supported: one-body fields (HarmonicTraps, ConstantForce, Gravity, ConstantTorque, "
                         "BottomHeavy, HarmonicWall, SphericalConfinement, time-dependent and user fields)")


def _check_rates(parts, mu_t, mu_r, dt):
    """Refuse a dt at which a restoring force or torque relaxes in less than two steps."""
    compiled = _compiled_ideal(parts)
    if compiled:  # per field, as the compiled path always did
        trap_k = max([f.k for f in parts if isinstance(f, _f.HarmonicTraps)], default=0.0)
        wall_k = sum(f.k for f in parts if isinstance(f, _f.HarmonicWall))
        T0 = sum(f.T0 for f in parts if isinstance(f, _f.BottomHeavy))
        checks = (("the trap", mu_t * trap_k), ("the wall", mu_t * wall_k), ("the bottom-heavy torque", mu_r * T0))
    else:
        stiff = sum(float(getattr(f, "stiffness", 0.0)) for f in parts)
        ang = sum(float(getattr(f, "angular_stiffness", 0.0)) for f in parts)
        checks = (("the fields", mu_t * stiff if np.isfinite(stiff) else 0.0),
                  ("the torques of the fields", mu_r * ang if np.isfinite(ang) else 0.0))
    for name, rate in checks:
        if rate * dt >= 0.5:
            raise ValueError(f"dt = {dt:g} is too large for {name}: relaxation rate * dt = {rate * dt:.3g} must be "
                             f"< 0.5 (dt < {0.5 / rate:.3g})")


def make_ideal_integrator(geometry, *, kT: float, dt: float, v0: float = 0.0, omega: float = 0.0, slip=None,
                          fields=None, max_jump: float | None = None, plane=None):
    """Brownian dynamics of non-interacting active spheres (one-body mobilities of ``geometry``).

    ``R(t+dt) = R + (v0 p + mu_T F) dt + sqrt(2 kT mu_T dt) xi``; p rotated by
    ``(Omega^A + mu_R T) dt + sqrt(2 kT mu_R dt) zeta`` (:mod:`.ideal`), ``Omega^A = omega p`` in 3D and
    ``omega n`` in a plane of normal n.

    Args:
        geometry: a geometry with ``mu_t``, ``mu_r`` and ``radius`` (e.g. :class:`particles.Unbounded`).
        kT: thermal energy >= 0 [energy]. dt: time step > 0 [time].
        v0: self-propulsion speed [length/time]. omega: self-rotation rate [1/time] (module docstring).
        slip: refused unless empty (higher slip modes act only through hydrodynamic interactions).
        fields: a one-body :class:`~particles.fields.Field` or sum. HarmonicTraps (one stiffness),
            ConstantForce/Gravity, ConstantTorque, BottomHeavy and one HarmonicWall, all static, run in the
            compiled kernel; any other one-body field (time-dependent traps, switched fields, user
            potentials, SphericalConfinement, soft walls) runs through the generic path: forces and torques
            evaluated with numpy at the positions, orientations and time ``t = state.time`` of each step for
            all realizations at once, then the compiled update with the same random streams.
        max_jump: largest displacement per step before the run stops [length] (default: the radius).
        plane ((3,) array_like, optional): unit normal of the plane of motion (monolayer / 2D); None: 3D.

    Returns:
        ``init(positions, orientations, *, realizations=None, seed=None, first=0) -> EnsembleState`` and
        ``step(state, n_steps) -> EnsembleState`` (advances in place and returns the state), which raises
        :class:`SimulationError` at a NaN or an over-large step (module docstring).
    """
    mu_t, mu_r = float(geometry.mu_t), float(geometry.mu_r)
    kT, dt, v0, omega, max_jump = _check_common(kT, dt, v0, omega, max_jump, geometry.radius)
    _check_slip(slip, (), "ideal")
    planar = plane is not None
    normal = np.zeros(3) if plane is None else _v.array(plane, "plane", (3,))
    if planar:
        if np.linalg.norm(normal) == 0:
            raise ValueError("plane must be a non-zero normal vector")
        normal = normal / np.linalg.norm(normal)
    parts = _field_parts(fields)
    _check_one_body(parts, "ideal")
    compiled = _compiled_ideal(parts)
    _check_rates(parts, mu_t, mu_r, dt)
    evaluate = None if compiled else _field_evaluator(_sum_fields(parts))

    def init(positions, orientations, *, realizations: int | None = None, seed=None, first: int = 0) -> EnsembleState:
        """``first``: index of the first realization (its random stream is that of realization ``first``
        of a run of more realizations with the same seed; used to split an ensemble into chunks)."""
        first = _first_realization(first)
        pos = np.asarray(positions, dtype=float)
        ori = np.asarray(orientations, dtype=float)
        if pos.ndim == 2:
            m = 1 if realizations is None else int(realizations)
            pos = np.broadcast_to(pos, (m,) + pos.shape)
        if ori.ndim == 2:
            ori = np.broadcast_to(ori, pos.shape)
        pos = _v.array(pos, "positions", (None, None, 3)).copy()
        ori = _v.array(ori, "orientations", pos.shape).copy()
        norm = np.linalg.norm(ori, axis=-1)
        if np.any(norm == 0):
            raise ValueError("orientations must be non-zero")
        ori /= norm[..., None]
        if planar and np.max(np.abs(ori @ normal)) > 1e-12:
            raise ValueError("orientations must lie in the plane of motion (p . plane = 0)")
        return EnsembleState(pos, ori, stream_states(seed, pos.shape[0], first), 0, dt)

    def step(state: EnsembleState, n_steps: int) -> EnsembleState:
        n_steps = _n_steps(n_steps)
        m, n = state.positions.shape[:2]
        start = state.step
        status = np.zeros(m, dtype=np.int64)
        fstep = np.full(m, -1, dtype=np.int64)
        fpart = np.full(m, -1, dtype=np.int64)
        if compiled:
            trap_k, centres, force, torque, T0, wall_k, wall_h = _ideal_params(parts, n)
            run_ideal(state.positions, state.orientations, state.rng, n_steps, dt, mu_t, mu_r, kT, v0, omega, trap_k,
                      centres, force, torque, T0, wall_k, wall_h, normal, planar, max_jump, status, fstep, fpart)
        else:
            frozen = np.zeros((m, n, 3))
            for k in range(n_steps):
                if evaluate is None:
                    F = T = frozen
                else:
                    F, T = evaluate(state.positions, state.orientations, (start + k) * dt)
                    F = np.ascontiguousarray(np.broadcast_to(F, (m, n, 3)), dtype=float)
                    T = np.ascontiguousarray(np.broadcast_to(T, (m, n, 3)), dtype=float)
                was = status.copy()
                run_ideal_external(state.positions, state.orientations, state.rng, dt, mu_t, mu_r, kT, v0, omega, F, T,
                                   normal, planar, max_jump, status, fpart)
                new = (status != OK) & (was == OK)
                fstep[new] = k
                if np.all(status != OK):
                    break
        return _raise_failures(state, n_steps, start, status, fstep, fpart, max_jump, "reduce dt or check the fields")

    return init, step


# ---------------------------------------------------------------------------------------------- registry


class _Registry(Mapping):
    """``kind -> factory``; the factories are imported on first use (their modules import this one)."""

    def __init__(self, entries: dict):
        self._entries = dict(entries)

    def __getitem__(self, kind):
        if kind not in self._entries:
            raise KeyError(kind)
        module, name = self._entries[kind]
        return getattr(importlib.import_module(module, __package__), name)

    def __iter__(self):
        return iter(self._entries)

    def __len__(self):
        return len(self._entries)

    def __repr__(self) -> str:
        return f"KINDS({', '.join(self._entries)})"


#: the integrator kinds: ``KINDS[kind](geometry, *, kT, dt, v0, omega, slip, fields, max_jump, **kind_specific)``
KINDS = _Registry({"ideal": (".integrators", "make_ideal_integrator"),
                   "hydrodynamic": (".hydro", "make_hydrodynamic_integrator"),
                   "monolayer": (".monolayer", "make_monolayer_integrator"),
                   "fixed_orientation": (".dipoles", "make_fixed_orientation_integrator")})


def make_integrator(kind: str, geometry, **kw):
    """``init, step`` of the integrator ``kind`` (one of :data:`KINDS`) with the common signature."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {list(KINDS)}, got {kind!r}")
    return KINDS[kind](geometry, **kw)
