"""Integrator factories: ``init, step = make_*_integrator(...)``; the state is a dataclass.

* :func:`make_ideal_integrator`: no hydrodynamic interactions (one-body mobilities of the fluid),
  compiled and parallel over M independent realizations of N particles (:mod:`.ideal`).
* :func:`make_hydrodynamic_integrator`: full hydrodynamic interactions through a geometry such as
  :class:`particles.Unbounded` (mobilities and propulsion tensors), Brownian noise
  ``sqrt(2 kT dt) mu^(1/2) xi`` by Cholesky or Lanczos, and the ``kT div(mu)`` drift (analytic or by
  random finite differences) where the mobility depends on position (:mod:`.hydro`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import _validate as _v
from .. import fields as _f
from .ideal import JUMP, NAN, OK, run_ideal
from .rng import stream_states

__all__ = ["EnsembleState", "SimulationError", "make_ideal_integrator"]


class SimulationError(RuntimeError):
    """A run stopped (NaN, a step too large); ``state`` holds everything computed up to then."""

    def __init__(self, message: str, state):
        super().__init__(message)
        self.state = state


@dataclasses.dataclass
class EnsembleState:
    """M realizations of N particles.

    Attributes:
        positions ((M, N, 3) ndarray) [length]; orientations ((M, N, 3) ndarray), unit vectors;
        rng ((M, 4) uint64 ndarray): per-realization xoshiro256** streams; step: steps taken;
        dt: time step [time]; time: ``step * dt``.
    """

    positions: np.ndarray
    orientations: np.ndarray
    rng: np.ndarray
    step: int
    dt: float

    @property
    def time(self) -> float:
        return self.step * self.dt

    def copy(self) -> "EnsembleState":
        return dataclasses.replace(self, positions=self.positions.copy(), orientations=self.orientations.copy(),
                                   rng=self.rng.copy())


def _ideal_params(fields, n):
    """Translate supported one-body fields into kernel parameters."""
    trap_k, centres = 0.0, np.zeros((n, 3))
    force, torque = np.zeros(3), np.zeros(3)
    T0, wall_k, wall_h = 0.0, 0.0, -np.inf
    parts = [] if fields is None else (_f._parts(fields) if isinstance(fields, _f.Field) else
                                       [q for f in fields for q in _f._parts(f)])
    for f in parts:
        if isinstance(f, _f.HarmonicTraps):
            if trap_k and f.k != trap_k:
                raise ValueError("the ideal path supports one trap stiffness; combine traps into one HarmonicTraps")
            trap_k = f.k
            centres = np.broadcast_to(f.centres, (n, 3)).astype(float).copy()
        elif isinstance(f, _f.ConstantForce):
            force = force + f.force
        elif isinstance(f, _f.ConstantTorque):
            torque = torque + f.torque
        elif isinstance(f, _f.BottomHeavy):
            T0 += f.T0
        elif isinstance(f, _f.HarmonicWall):
            if wall_k:
                raise ValueError("the ideal path supports one HarmonicWall")
            wall_k, wall_h = f.k, f.height
        else:
            raise ValueError(f"{type(f).__name__} is not a one-body field supported by the ideal path; supported: "
                             "HarmonicTraps, ConstantForce, Gravity, ConstantTorque, BottomHeavy, HarmonicWall")
    return trap_k, centres, force, torque, T0, wall_k, wall_h


def make_ideal_integrator(fluid, *, kT: float, dt: float, vs: float = 0.0, ws: float = 0.0, fields=None,
                          plane=None, max_jump: float | None = None):
    """Brownian dynamics of non-interacting active spheres (one-body mobilities of ``fluid``).

    Args:
        fluid: geometry with ``mu_t``, ``mu_r`` and ``radius`` (e.g. :class:`particles.Unbounded`).
        kT: thermal energy >= 0 [energy]. dt: time step > 0 [time].
        vs: self-propulsion speed, ``V^A = vs p`` [length/time]; ws: self-rotation rate, ``Omega^A = ws p``.
        fields: a :class:`~particles.fields.Field` (or a list) of supported one-body fields.
        plane: unit normal of the plane of motion (monolayer / 2D), or None for 3D.
        max_jump: largest displacement per step before the run stops [length] (default: the radius).

    Returns:
        ``init(positions, orientations, *, realizations=None, seed=None, first=0) -> EnsembleState`` and
        ``step(state, n_steps) -> EnsembleState`` (advances in place and returns the state).
        ``step`` raises :class:`SimulationError` (with ``.state``) at a NaN or an over-large step.
    """
    mu_t, mu_r = float(fluid.mu_t), float(fluid.mu_r)
    kT = float(kT)
    if not np.isfinite(kT) or kT < 0:
        raise ValueError(f"kT must be finite and >= 0, got {kT!r}")
    dt = _v.positive_scalar(dt, "dt")
    vs, ws = float(vs), float(ws)
    planar = plane is not None
    normal = np.zeros(3) if plane is None else _v.array(plane, "plane", (3,))
    if planar:
        if np.linalg.norm(normal) == 0:
            raise ValueError("plane must be a non-zero normal vector")
        normal = normal / np.linalg.norm(normal)
    max_jump = float(fluid.radius if max_jump is None else _v.positive_scalar(max_jump, "max_jump"))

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
        params = _ideal_params(fields, pos.shape[1])
        _check_dt(params, mu_t, mu_r, dt)
        return EnsembleState(pos, ori, stream_states(seed, pos.shape[0], first), 0, dt)

    def step(state: EnsembleState, n_steps: int) -> EnsembleState:
        n_steps = int(n_steps)
        if n_steps < 0:
            raise ValueError(f"n_steps must be >= 0, got {n_steps}")
        m, n = state.positions.shape[:2]
        trap_k, centres, force, torque, T0, wall_k, wall_h = _ideal_params(fields, n)
        status = np.zeros(m, dtype=np.int64)
        fstep = np.full(m, -1, dtype=np.int64)
        fpart = np.full(m, -1, dtype=np.int64)
        run_ideal(state.positions, state.orientations, state.rng, n_steps, dt, mu_t, mu_r, kT, vs, ws, trap_k,
                  centres, force, torque, T0, wall_k, wall_h, normal, planar, max_jump, status, fstep, fpart)
        bad = np.flatnonzero(status != OK)
        if len(bad):
            r = int(bad[0])
            what = {NAN: "NaN in the displacement", JUMP: f"displacement larger than max_jump = {max_jump:g}"}[
                int(status[r])]
            state.step += n_steps  # realizations that did not fail completed the chunk
            raise SimulationError(
                f"{what} at step {state.step - n_steps + int(fstep[r])} (of this chunk starting at "
                f"{state.step - n_steps}), particle {int(fpart[r])}, realization {r} ({len(bad)} realizations "
                f"stopped); reduce dt or check the fields", state)
        state.step += n_steps
        return state

    return init, step


def _first_realization(first) -> int:
    """Validate a realization offset (an int >= 0)."""
    if isinstance(first, (bool, np.bool_)) or not isinstance(first, (int, np.integer)) or first < 0:
        raise ValueError(f"first (the index of the first realization) must be an int >= 0, got {first!r}")
    return int(first)


def _check_dt(params, mu_t, mu_r, dt):
    trap_k, _, _, _, T0, wall_k, _ = params
    for name, rate in (("the trap", mu_t * trap_k), ("the wall", mu_t * wall_k), ("the bottom-heavy torque", mu_r * T0)):
        if rate * dt >= 0.5:
            raise ValueError(f"dt = {dt:g} is too large for {name}: relaxation rate * dt = {rate * dt:.3g} must be "
                             f"< 0.5 (dt < {0.5 / rate:.3g})")
