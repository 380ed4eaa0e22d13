"""Deterministic dynamics (kT = 0) with an adaptive ODE integrator (scipy ``solve_ivp``), for the
paper's trap lattices (section `sec:Dynamics-optical`): ``dR/dt = V``, ``dp/dt = Omega x p`` with
``(V, Omega)`` from the geometry's ``rigid_body_motion`` (full hydrodynamic interactions).

In unbounded fluid the right-hand side is one compiled call (:func:`particles._unbounded_kernels.uniaxial_motion`:
the uniaxial mode tensors, the pair sums and the one-body terms), the same numbers as ``rigid_body_motion`` to
round-off; a step that brings two spheres closer than 2b takes ``rigid_body_motion`` (its overlap form)."""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.integrate import solve_ivp

from .. import _validate as _v
from ..modes import SlipModes
from ..unbounded import Unbounded

__all__ = ["Trajectory", "integrate_deterministic"]


@dataclasses.dataclass
class Trajectory:
    """times (T,), positions (T, N, 3), orientations (T, N, 3) (unit vectors), and the solver result."""

    times: np.ndarray
    positions: np.ndarray
    orientations: np.ndarray
    solution: object


def integrate_deterministic(geometry, positions, orientations, t_span, *, v0: float = 0.0, omega: float = 0.0,
                            slip: dict | None = None, fields=None, t_eval=None, method: str = "RK45",
                            rtol: float = 1e-8, atol: float = 1e-10) -> Trajectory:
    """Integrate ``dR/dt = V(R, p)``, ``dp/dt = Omega(R, p) x p`` from ``t_span[0]`` to ``t_span[1]``.

    Args:
        geometry: geometry (e.g. :class:`particles.Unbounded`); positions, orientations ((N, 3)).
        v0: self-propulsion ``V^A = v0 p`` [length/time]; omega: self-rotation ``Omega^A = omega p`` [1/time].
        slip: higher uniaxial amplitudes ``{"V2s", "V3t", "V3a", "V3s", "V4a"}`` [velocity] (as the integrators).
        fields: body forces and torques (:mod:`particles.fields`), evaluated at the time t.
        t_eval, method, rtol, atol: passed to :func:`scipy.integrate.solve_ivp`.
    """
    from .integrators import SLIP_MODES, _check_slip, _field_evaluator

    fluid = geometry
    pos = _v.positions(positions)
    ori = _v.array(orientations, "orientations", pos.shape)
    ori = ori / np.linalg.norm(ori, axis=1, keepdims=True)
    n = pos.shape[0]
    slip = {k: v for k, v in _check_slip(slip, SLIP_MODES, "deterministic").items() if v != 0}
    for name, val in (("vs", v0), ("ws", omega)):
        x = float(val)
        if not np.isfinite(x):
            raise ValueError(f"{'v0' if name == 'vs' else 'omega'} must be a finite number, got {val!r}")
        if x != 0:
            slip[name] = x
    evaluate = _field_evaluator(fields)
    b = fluid.radius

    def python_rhs(t, y):
        r = y[: 3 * n].reshape(n, 3)
        p = y[3 * n:].reshape(n, 3)
        p = p / np.linalg.norm(p, axis=1, keepdims=True)
        F = T = None
        if evaluate is not None:
            F, T = evaluate(r, p, t)
        modes = SlipModes.uniaxial(p, radius=b, **slip) if slip else None
        V, W = fluid.rigid_body_motion(r, forces=F, torques=T, modes=modes)
        return np.concatenate([V.ravel(), np.cross(W, p).ravel()])

    rhs = _compiled_rhs(fluid, n, slip, evaluate, python_rhs) if type(fluid) is Unbounded else python_rhs
    sol = solve_ivp(rhs, t_span, np.concatenate([pos.ravel(), ori.ravel()]), method=method, t_eval=t_eval,
                    rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    y = sol.y.T
    p = y[:, 3 * n:].reshape(-1, n, 3)
    return Trajectory(sol.t, y[:, : 3 * n].reshape(-1, n, 3), p / np.linalg.norm(p, axis=2, keepdims=True), sol)


_AMP_KEYS = ("vs", "ws", "V2s", "V3t", "V3a", "V3s", "V4a")


def _compiled_rhs(fluid, n, slip, evaluate, fallback):
    """The right-hand side with one compiled motion call (module docstring); ``fallback(t, y)`` takes over for an
    evaluation with a pair closer than 2b."""
    from .._unbounded_kernels import uniaxial_motion

    amps = np.zeros((n, 7))
    for c, key in enumerate(_AMP_KEYS):
        amps[:, c] = slip.get(key, 0.0)
    base_flags = np.zeros(7, dtype=np.int64)
    base_flags[2:] = [int(np.any(amps[:, c] != 0)) for c in range(2, 7)]
    b, eta, mu_t, mu_r = fluid.radius, fluid.viscosity, fluid.mu_t, fluid.mu_r
    zero = np.zeros((3, n))
    vel, omg = np.empty((3, n)), np.empty((3, n))

    def rhs(t, y):
        r = y[: 3 * n].reshape(n, 3)
        p = y[3 * n:].reshape(n, 3)
        p = p / np.linalg.norm(p, axis=1, keepdims=True)
        flags = base_flags.copy()
        F = T = zero
        if evaluate is not None:
            f, tq = evaluate(r, p, t)
            if f is not None and np.any(f):
                F, flags[0] = np.ascontiguousarray(f.T), 1
            if tq is not None and np.any(tq):
                T, flags[1] = np.ascontiguousarray(tq.T), 1
        if not uniaxial_motion(np.ascontiguousarray(r.T), np.ascontiguousarray(p.T), F, T, amps, flags, b, eta, mu_t,
                               mu_r, vel, omg):
            return fallback(t, y)
        return np.concatenate([vel.T.ravel(), np.cross(omg.T, p).ravel()])

    return rhs
