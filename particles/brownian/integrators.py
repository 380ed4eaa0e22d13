"""Integrator factories with one signature, one state and one error.

Every kind is built the same way::

    init, step = make_<kind>_integrator(geometry, *, kT, dt, v0=0.0, omega=0.0, slip=None, fields=None,
                                        max_jump=None, **kind_specific)
    state = init(positions, orientations, *, realizations=None, seed=None, first=0)  # EnsembleState
    state = step(state, n_steps)                                                      # in place

or through the registry, ``make_integrator(kind, geometry, **kw)`` with ``kind`` in :data:`KINDS`:

* ``"ideal"`` (:func:`make_ideal_integrator`): no hydrodynamic interactions (one-body mobilities of the
  geometry), compiled and parallel over M independent realizations of N particles (:mod:`.ideal`);
  any one-body field (static, time-dependent, user potentials) through a generic path. On a non-uniform
  geometry (``geometry.uniform`` False: next to a plane boundary) a numpy path vectorised over all
  realizations: position-dependent one-body mobility (N, 6, 6), its ``kT div(mu)`` Ito drift, the motion of
  each swimmer alone (``geometry.self_propulsion``, slip modes accepted). Kind-specific: ``plane``.
* ``"hydrodynamic"`` (:func:`.hydro.make_hydrodynamic_integrator`): full hydrodynamic interactions
  through the geometry (mobilities and propulsion tensors), noise by Cholesky or Lanczos, the
  ``kT div(mu)`` drift (default ``drift="auto"``: the geometry's analytic divergence on a non-uniform
  geometry, none on a uniform one). Kind-specific: ``noise``, ``tol``, ``plane``, ``drift``, ``divergence``,
  ``rfd_delta``.
* ``"monolayer"`` (:func:`.monolayer.make_monolayer_integrator`): compiled, hydrodynamically interacting
  spheres in the plane z = 0. Kind-specific: ``drift`` (bool).
* ``"fixed_orientation"`` (:func:`.dipoles.make_fixed_orientation_integrator`): compiled, hydrodynamically
  interacting spheres with one fixed orientation in 3D. Kind-specific: ``orientation``.
* ``"steric"`` (:func:`.steric.make_steric_integrator`): compiled dry active spheres (one-body mobilities) with a
  WCA repulsion in a periodic box (``particles.periodic.Periodic``; cell and Verlet lists, parallel over the
  particles of a realization); positions stored modulo the box, crossings in ``state.images``. Kind-specific:
  ``plane``, ``skin``.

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
gives a NaN or a displacement larger than ``max_jump``, or (non-uniform geometries) would put a centre across
the boundary (``geometry.clearance < 0``, i.e. h < b; with or without a declared steric wall such as
``fields.HarmonicWall`` or ``fields.SoftWalls(axis=2)``: nothing is clipped):

* nothing of the failing step is applied to the failing realization: it keeps its positions and
  orientations from before that step (and takes no further steps in this call);
* the other realizations complete the chunk of ``n_steps`` steps;
* ``state.step`` advances by ``n_steps`` (the count of the realizations that completed the chunk);
* the error carries ``.state`` (the state, advanced as above), ``.step`` (the absolute index of the failing
  step: the failing realization holds the state after ``.step`` steps), ``.realization`` (the first
  failing realization), ``.particle`` (the first failing particle of it) and ``.reason``
  (``"nan"``, ``"jump"`` or ``"boundary"``; the message of a crossing names the attempted height and the
  allowed range h >= b).

Starting positions with a negative clearance are refused by ``init`` (ValueError).
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
from collections.abc import Mapping

import numpy as np

from .. import _validate as _v
from .. import fields as _f
from ..modes import SlipModes
from .ideal import BOUNDARY, JUMP, NAN, OK, cholesky_apply, fill_normals, rotate_vectors, run_ideal, run_ideal_external
from .rng import stream_states

__all__ = ["EnsembleState", "SimulationError", "make_ideal_integrator", "make_integrator", "KINDS"]


class SimulationError(RuntimeError):
    """A step of a realization gave a NaN or a displacement larger than ``max_jump`` (module docstring).

    Attributes:
        state: the :class:`EnsembleState` (failing realization unchanged by its failing step, the others
            through the chunk, ``state.step`` advanced by ``n_steps``).
        step (int): absolute index of the failing step. realization (int), particle (int): the first
            failing realization and its first failing particle. reason (str): ``"nan"``, ``"jump"``,
            ``"boundary"`` (a centre would cross the boundary of a non-uniform geometry) or ``"overlap"`` (two
            spheres closer than 2b where the kernel has no overlap form: the monolayer's slip pair terms).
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


def _raise_failures(state, n_steps: int, start: int, status, fail_step, fail_particle, max_jump: float, hint: str,
                    boundary=None):
    """Advance ``state.step`` by ``n_steps`` and raise SimulationError for the first failed realization
    (``fail_step`` relative to ``start``), or return the state when none failed. ``boundary``: a
    :class:`_BoundaryGuard` (non-uniform geometries), which words the failures with status BOUNDARY."""
    state.step = start + n_steps
    bad = np.flatnonzero(np.asarray(status) != OK)
    if not len(bad):
        return state
    r = int(bad[0])
    step, particle = start + int(fail_step[r]), int(fail_particle[r])
    if int(status[r]) == BOUNDARY:
        what, detail, hint = boundary.describe(r)
        raise SimulationError(f"{what} at step {step}, particle {particle}, realization {r}: {detail}; {len(bad)} of "
                              f"{len(status)} realizations stopped before their failing steps, the others completed "
                              f"the chunk of {n_steps} steps from step {start} (realization {r}: step "
                              f"{int(fail_step[r])} of the chunk); {hint}", state, step=step, realization=r, particle=particle,
                              reason="boundary")
    reason = "nan" if int(status[r]) == NAN else "jump"
    what = "NaN in the displacement" if reason == "nan" else f"displacement larger than max_jump = {max_jump:g}"
    raise SimulationError(f"{what} at step {step}, particle {particle}, realization {r}: {len(bad)} of {len(status)} "
                          f"realizations stopped before their failing steps, the others completed the chunk of "
                          f"{n_steps} steps from step {start} (realization {r}: {what} at step {step} of the run, "
                          f"step {int(fail_step[r])} of the chunk, for particle {particle}); {hint}", state, step=step,
                          realization=r, particle=particle, reason=reason)


# ---------------------------------------------------------------------------------------------- boundaries


def _steric_walls(parts) -> list:
    """The declared fields that push centres away from a boundary z = 0 (HarmonicWall, SoftWalls along z)."""
    return [f for f in parts if isinstance(f, _f.HarmonicWall) or (isinstance(f, _f.SoftWalls) and f.axis == 2)]


class _BoundaryGuard:
    """Boundary crossings of a non-uniform geometry (``geometry.clearance(positions) < 0``: a centre below
    ``h = b``): a crossing is a failure with reason ``"boundary"`` (module docstring), whether or not a steric
    wall is declared (nothing is clipped: a declared wall that let a centre through needs a smaller dt or a
    stiffer wall). Records the attempted height and clearance of each failing realization for the message."""

    def __init__(self, geometry, parts, m: int):
        self.geometry = geometry
        self.walls = _steric_walls(parts)
        self.height = np.full(m, np.nan)
        self.gap = np.full(m, np.nan)

    def clearance(self, positions) -> np.ndarray:
        """Clearance (..., N) of positions (..., N, 3)."""
        pos = np.asarray(positions, float)
        return np.asarray(self.geometry.clearance(pos.reshape(-1, 3)), float).reshape(pos.shape[:-1])

    def check_start(self, positions) -> None:
        """ValueError naming the first realization and particle whose starting centre crosses the boundary."""
        gap = self.clearance(positions)
        bad = np.argwhere(~(gap >= 0))
        if len(bad):
            m, i = map(int, bad[0])
            b = self.geometry.radius
            raise ValueError(f"positions: realization {m}, particle {i} starts at height z = {positions[m, i, 2]:.6g} "
                             f"(clearance {gap[m, i]:.3g} < 0); {type(self.geometry).__name__} needs every centre at "
                             f"clearance >= 0 (h >= b = {b:g} above the boundary)")

    def record(self, m: int, z: float, gap: float) -> None:
        self.height[m], self.gap[m] = z, gap

    def describe(self, r: int) -> tuple[str, str, str]:
        b = self.geometry.radius
        what = "boundary crossing"
        detail = (f"the step would put the centre at height z = {self.height[r]:.6g} (clearance h - b = "
                  f"{self.gap[r]:.3g} < 0); the allowed range is clearance >= 0, i.e. h >= b = {b:g} above the "
                  f"boundary of {type(self.geometry).__name__}")
        if self.walls:
            hint = (f"the declared steric wall ({', '.join(map(repr, self.walls))}) did not keep it out: reduce dt or "
                    "stiffen the wall (crossings are never clipped)")
        else:
            hint = (f"declare a steric wall that keeps the centres above h = b, e.g. fields.HarmonicWall(k, "
                    f"height=h_w) or fields.SoftWalls(k, low=h_w, high=..., axis=2) with h_w > b, or reduce dt")
        return what, detail, hint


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

    On a non-uniform geometry (``geometry.uniform`` False, e.g. :class:`particles.FreeSurface`) the one-body
    mobility depends on position: ``X(t+dt) = X + [mu(R) (F, T) + U^A + kT div mu(R)] dt + sqrt(2 kT dt) L(R) xi``
    with ``mu = geometry.self_mobility``, ``L`` its Cholesky factor, ``div mu = geometry.self_mobility_divergence``
    and ``U^A = geometry.self_propulsion(R, SlipModes.uniaxial(p, vs=v0, ws=omega, **slip))`` (numpy, vectorised
    over realizations and particles; noise from the same per-realization streams); a centre crossing the boundary
    fails the step with reason ``"boundary"`` (module docstring). ``plane`` must then be parallel or normal to the
    boundary.

    Args:
        geometry: a geometry with ``mu_t``, ``mu_r`` and ``radius`` (e.g. :class:`particles.Unbounded`).
        kT: thermal energy >= 0 [energy]. dt: time step > 0 [time].
        v0: self-propulsion speed [length/time]. omega: self-rotation rate [1/time] (module docstring).
        slip: refused unless empty on a uniform geometry (higher slip modes act only through hydrodynamic
            interactions); on a non-uniform one the modes ``{"V2s", "V3t", "V3a", "V3s", "V4a"}`` move a lone
            swimmer through its image (``geometry.self_propulsion``).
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
    nonuniform = not getattr(geometry, "uniform", True)
    slip = _check_slip(slip, SLIP_MODES if nonuniform else (), "ideal")
    planar = plane is not None
    normal = np.zeros(3) if plane is None else _v.array(plane, "plane", (3,))
    if planar:
        if np.linalg.norm(normal) == 0:
            raise ValueError("plane must be a non-zero normal vector")
        normal = normal / np.linalg.norm(normal)
    if getattr(geometry, "inplane_only", False) and not (planar and np.allclose(normal, [0.0, 0.0, 1.0])):
        raise ValueError(f"{type(geometry).__name__} is a monolayer (its mu_t, mu_r are the in-plane one-body values "
                         f"at its height): the ideal kind needs plane=(0, 0, 1) with it, got plane={plane!r}")
    parts = _field_parts(fields)
    _check_one_body(parts, "ideal")
    compiled = _compiled_ideal(parts) and not nonuniform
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

    if nonuniform:
        return _nonuniform_ideal(geometry, init, kT=kT, dt=dt, v0=v0, omega=omega, slip=slip, parts=parts,
                                 evaluate=evaluate, max_jump=max_jump, normal=normal if planar else None)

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


def _nonuniform_ideal(geometry, base_init, *, kT, dt, v0, omega, slip, parts, evaluate, max_jump, normal):
    """``init, step`` of the ideal kind on a non-uniform geometry (``geometry.uniform`` False: next to a plane
    boundary), numpy, vectorised over all realizations and particles at once (Euler-Maruyama):

    ``X(t+dt) = X + [mu(R) (F, T) + U^A(R, p) + kT div mu(R)] dt + sqrt(2 kT dt) L(R) xi``,  ``X = (R, angles)``,

    ``mu(R)`` the one-body mobility (N, 6, 6) (``geometry.self_mobility``) with Cholesky factor ``L``, ``div mu``
    its divergence (``geometry.self_mobility_divergence``, the Ito drift), ``U^A`` the motion of each swimmer
    alone (``geometry.self_propulsion`` of ``SlipModes.uniaxial(p, vs=v0, ws=omega, **slip)``); p rotated
    exactly. In a plane of normal n the 6D step is projected on the plane (translations) and on n (rotations):
    exact in distribution (covariance ``P^T mu P``) and in the drift when the mobility varies along a direction
    in the plane or normal to it, so n must be parallel or normal to the boundary normal ``geometry.normal``.
    Noise: 6N normals per realization and step from its xoshiro256** stream. A centre that would cross the
    boundary (``geometry.clearance < 0``) fails the step with reason ``"boundary"``."""
    b = float(geometry.radius)
    amplitudes = {k: v for k, v in slip.items() if v != 0}
    if v0 != 0:
        amplitudes["vs"] = v0
    if omega != 0 and normal is None:
        amplitudes["ws"] = omega
    chiral = omega != 0 and normal is not None
    propel = bool(amplitudes) or chiral
    if normal is not None:
        wall = getattr(geometry, "normal", None)
        c = None if wall is None else abs(float(np.dot(np.asarray(wall, float), normal)))
        if c is None or not (c < 1e-12 or c > 1 - 1e-12):
            shown = None if wall is None else np.asarray(wall).tolist()
            raise ValueError(f"plane: motion in a plane on {type(geometry).__name__} needs a plane normal parallel or "
                             f"perpendicular to the boundary normal {shown} (the one-body drift is exact only then), "
                             f"got {normal.tolist()}")
    sq = np.sqrt(2.0 * kT * dt)

    def propulsion(pos, ori):
        """Motion (K N, 3) x 2 of each swimmer alone, at positions and orientations (K, N, 3)."""
        x, p = pos.reshape(-1, 3), ori.reshape(-1, 3)
        modes = SlipModes.uniaxial(p, radius=b, **amplitudes)
        if chiral:  # Omega^A = omega n about the plane normal: V^(2a) = -b omega n
            modes._c["2a"] = np.broadcast_to(-b * omega * normal, p.shape).copy()
        return geometry.self_propulsion(x, modes)  # one-body: centres of different realizations may coincide

    def init(positions, orientations, *, realizations: int | None = None, seed=None, first: int = 0) -> EnsembleState:
        """``first``: index of the first realization (module docstring of :mod:`.integrators`); every centre must
        start at clearance >= 0."""
        state = base_init(positions, orientations, realizations=realizations, seed=seed, first=first)
        _BoundaryGuard(geometry, parts, 0).check_start(state.positions)
        return state

    def displacement(pos, ori, xi, t):
        """Displacements dr (K, N, 3) and rotation vectors (K, N, 3) of K realizations in one step."""
        k, n = pos.shape[:2]
        x, p = pos.reshape(-1, 3), ori.reshape(-1, 3)
        mu = np.asarray(geometry.self_mobility(x), float)
        u = np.zeros((k * n, 6))
        if evaluate is not None:
            F, T = evaluate(pos, ori, t)
            ft = np.concatenate([np.broadcast_to(F, pos.shape).reshape(-1, 3),
                                 np.broadcast_to(T, pos.shape).reshape(-1, 3)], axis=1)
            u += np.einsum("kab,kb->ka", mu, ft)
        if propel:
            V, W = propulsion(pos, ori)
            u[:, :3] += V
            u[:, 3:] += W
        dx = u * dt
        if kT > 0:
            dx += (kT * dt) * np.asarray(geometry.self_mobility_divergence(x), float)
            noise = np.empty((k * n, 6))
            cholesky_apply(np.ascontiguousarray(mu), np.ascontiguousarray(xi.reshape(k * n, 6)), noise)
            dx += sq * noise
        dr, dth = dx[:, :3], dx[:, 3:]
        if normal is not None:
            dr = dr - np.outer(dr @ normal, normal)
            dth = np.outer(dth @ normal, normal)
        return dr.reshape(k, n, 3), dth.reshape(k, n, 3)

    def step(state: EnsembleState, n_steps: int) -> EnsembleState:
        """Advance all realizations by ``n_steps`` (failures: module docstring of :mod:`.integrators`)."""
        n_steps = _n_steps(n_steps)
        m, n = state.positions.shape[:2]
        start = state.step
        status = np.zeros(m, dtype=np.int64)
        fstep = np.full(m, -1, dtype=np.int64)
        fpart = np.full(m, -1, dtype=np.int64)
        guard = _BoundaryGuard(geometry, parts, m)
        xi = np.zeros((m, 6 * n))
        for k in range(n_steps):
            if kT > 0:
                fill_normals(state.rng, status, xi)
            act = np.flatnonzero(status == OK)
            if not len(act):
                break
            pos, ori = state.positions[act], state.orientations[act]
            dr, dth = displacement(pos, ori, xi[act], (start + k) * dt)
            jump = np.einsum("kia,kia->ki", dr, dr)
            bad_jump = ~(jump <= max_jump * max_jump)
            new = pos + np.where(bad_jump[..., None], 0.0, dr)
            gap = guard.clearance(new)
            bad = bad_jump | ~(gap >= 0)
            failed = np.flatnonzero(bad.any(axis=1))
            for j in failed:
                r, i = int(act[j]), int(np.argmax(bad[j]))
                if bad_jump[j, i]:
                    status[r] = NAN if jump[j, i] != jump[j, i] else JUMP
                else:
                    status[r] = BOUNDARY
                    guard.record(r, new[j, i, 2], gap[j, i])
                fstep[r], fpart[r] = k, i
            ok = np.flatnonzero(~bad.any(axis=1))
            rows = act[ok]
            state.positions[rows] = new[ok]
            state.orientations[rows] = rotate_vectors(ori[ok].reshape(-1, 3), dth[ok].reshape(-1, 3)).reshape(-1, n, 3)
            if np.all(status != OK):
                break
        return _raise_failures(state, n_steps, start, status, fstep, fpart, max_jump, "reduce dt or check the fields",
                               boundary=guard)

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
                   "fixed_orientation": (".dipoles", "make_fixed_orientation_integrator"),
                   "steric": (".steric", "make_steric_integrator")})


def make_integrator(kind: str, geometry, **kw):
    """``init, step`` of the integrator ``kind`` (one of :data:`KINDS`) with the common signature."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {list(KINDS)}, got {kind!r}")
    return KINDS[kind](geometry, **kw)
