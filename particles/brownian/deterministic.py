"""Deterministic dynamics (kT = 0) with an adaptive ODE integrator (scipy ``solve_ivp``), for the
paper's trap lattices (section `sec:Dynamics-optical`): ``dR/dt = V``, ``dp/dt = Omega x p`` with
``(V, Omega)`` from the geometry's ``rigid_body_motion`` (full hydrodynamic interactions)."""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.integrate import solve_ivp

from .. import _validate as _v
from ..modes import SlipModes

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

    def rhs(t, y):
        r = y[: 3 * n].reshape(n, 3)
        p = y[3 * n:].reshape(n, 3)
        p = p / np.linalg.norm(p, axis=1, keepdims=True)
        F = T = None
        if evaluate is not None:
            F, T = evaluate(r, p, t)
        modes = SlipModes.uniaxial(p, radius=b, **slip) if slip else None
        V, W = fluid.rigid_body_motion(r, forces=F, torques=T, modes=modes)
        return np.concatenate([V.ravel(), np.cross(W, p).ravel()])

    sol = solve_ivp(rhs, t_span, np.concatenate([pos.ravel(), ori.ravel()]), method=method, t_eval=t_eval,
                    rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    y = sol.y.T
    p = y[:, 3 * n:].reshape(-1, n, 3)
    return Trajectory(sol.t, y[:, : 3 * n].reshape(-1, n, 3), p / np.linalg.norm(p, axis=2, keepdims=True), sol)
