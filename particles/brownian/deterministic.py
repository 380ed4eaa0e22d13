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

__all__ = ["Trajectory", "integrate_deterministic", "rest_state", "linearization", "LimitCycle", "limit_cycle"]


@dataclasses.dataclass
class Trajectory:
    """times (T,), positions (T, N, 3), orientations (T, N, 3) (unit vectors), and the solver result."""

    times: np.ndarray
    positions: np.ndarray
    orientations: np.ndarray
    solution: object


def _right_hand_side(geometry, n, v0, omega, slip, fields):
    """``rhs(t, y)`` of ``y = (R (3N), p (3N))`` (compiled in unbounded fluid) for :func:`integrate_deterministic`,
    :func:`rest_state` and :func:`linearization`."""
    from .integrators import SLIP_MODES, _check_slip, _field_evaluator

    fluid = geometry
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

    return _compiled_rhs(fluid, n, slip, evaluate, python_rhs) if type(fluid) is Unbounded else python_rhs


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
    pos = _v.positions(positions)
    ori = _v.array(orientations, "orientations", pos.shape)
    ori = ori / np.linalg.norm(ori, axis=1, keepdims=True)
    n = pos.shape[0]
    rhs = _right_hand_side(geometry, n, v0, omega, slip, fields)
    sol = solve_ivp(rhs, t_span, np.concatenate([pos.ravel(), ori.ravel()]), method=method, t_eval=t_eval,
                    rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    y = sol.y.T
    p = y[:, 3 * n:].reshape(-1, n, 3)
    return Trajectory(sol.t, y[:, : 3 * n].reshape(-1, n, 3), p / np.linalg.norm(p, axis=2, keepdims=True), sol)


def _tangents(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Orthonormal (e1, e2) (N, 3) each, perpendicular to the unit vectors p (N, 3)."""
    a = np.where((np.abs(p[:, 2]) < 0.9)[:, None], np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0]))
    e1 = np.cross(p, a)
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    return e1, np.cross(p, e1)


class _Tangent:
    """The 5N-dimensional state around ``(R, p)``: ``x = (dR (3N), a (N), c (N))``, ``p' = (p + a e1 + c e2)/|..|``;
    the velocity in the same coordinates, ``(dR/dt, dp/dt . e1, dp/dt . e2)``."""

    def __init__(self, rhs, pos, ori):
        self.rhs, self.pos, self.ori = rhs, pos, ori
        self.n = pos.shape[0]
        self.e1, self.e2 = _tangents(ori)

    def state(self, x):
        n = self.n
        r = self.pos + x[:3 * n].reshape(n, 3)
        p = self.ori + x[3 * n:4 * n, None] * self.e1 + x[4 * n:, None] * self.e2
        return r, p / np.linalg.norm(p, axis=1, keepdims=True)

    def velocity(self, x):
        n = self.n
        r, p = self.state(x)
        f = self.rhs(0.0, np.concatenate([r.ravel(), p.ravel()]))
        dp = f[3 * n:].reshape(n, 3)
        return np.concatenate([f[:3 * n], np.einsum("ia,ia->i", dp, self.e1), np.einsum("ia,ia->i", dp, self.e2)])

    def jacobian(self, x, h):
        cols = []
        for k in range(5 * self.n):
            d = np.zeros(5 * self.n)
            d[k] = h
            cols.append((self.velocity(x + d) - self.velocity(x - d)) / (2 * h))
        return np.array(cols).T


def rest_state(geometry, positions, orientations, *, v0: float = 0.0, omega: float = 0.0, slip: dict | None = None,
               fields=None, tol: float = 1e-11, maxiter: int = 30, h: float = 1e-6):
    """A stationary state ``V = 0``, ``Omega x p = 0`` near ``(positions, orientations)`` by Newton's method on the
    5N tangent coordinates (positions, and two directions perpendicular to each p), central-difference Jacobian
    (step ``h``): ``(positions, orientations, residual)``, the residual ``max |(V, dp/dt)|``. Time-independent
    fields only. Start it from a nearby state (e.g. the end of :func:`integrate_deterministic`).

    Raises:
        RuntimeError: no convergence to ``tol`` within ``maxiter`` Newton steps (the residual reached is named).
    """
    pos = _v.positions(positions)
    ori = _v.array(orientations, "orientations", pos.shape)
    ori = ori / np.linalg.norm(ori, axis=1, keepdims=True)
    if getattr(fields, "time_dependent", False):
        raise ValueError("rest_state needs time-independent fields")
    rhs = _right_hand_side(geometry, pos.shape[0], v0, omega, slip, fields)
    res = np.inf
    for _ in range(maxiter + 1):
        tan = _Tangent(rhs, pos, ori)
        f = tan.velocity(np.zeros(5 * pos.shape[0]))
        res = float(np.abs(f).max())
        if res <= tol:
            return pos, ori, res
        step = np.linalg.lstsq(tan.jacobian(np.zeros_like(f), h), -f, rcond=None)[0]
        pos, ori = tan.state(step)
    raise RuntimeError(f"rest_state: Newton did not reach tol={tol:g} in maxiter={maxiter} steps (residual {res:.3g})")


def linearization(geometry, positions, orientations, *, v0: float = 0.0, omega: float = 0.0, slip: dict | None = None,
                  fields=None, h: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Jacobian (5N, 5N) of the dynamics at a state in the tangent coordinates of :func:`rest_state` (positions,
    then for each p its two perpendicular directions; central differences, step ``h``) and its eigenvalues
    [1/time]: at a rest state, all real parts negative means linearly stable; a zero eigenvalue is a neutral
    direction (e.g. the two orientations of a lone trapped swimmer)."""
    pos = _v.positions(positions)
    ori = _v.array(orientations, "orientations", pos.shape)
    ori = ori / np.linalg.norm(ori, axis=1, keepdims=True)
    rhs = _right_hand_side(geometry, pos.shape[0], v0, omega, slip, fields)
    J = _Tangent(rhs, pos, ori).jacobian(np.zeros(5 * pos.shape[0]), h)
    return J, np.linalg.eigvals(J)


@dataclasses.dataclass
class LimitCycle:
    """A periodic orbit found by :func:`limit_cycle`: ``period`` [time], the state on the Poincare section
    (``positions``, ``orientations`` (N, 3)), the successive periods and return distances (relative to the orbit's
    size, ``max - min`` of the state over the last return) of the section crossings after the transient, and one
    period sampled at ``n_samples`` times (:class:`Trajectory`)."""

    period: float
    positions: np.ndarray
    orientations: np.ndarray
    periods: np.ndarray
    returns: np.ndarray
    trajectory: Trajectory

    @property
    def return_error(self) -> float:
        """The last return distance (relative): a converged attracting cycle gives round-off."""
        return float(self.returns[-1])


def limit_cycle(geometry, positions, orientations, *, particle: int, t_transient: float, v0: float = 0.0,
                omega: float = 0.0, slip: dict | None = None, fields=None, angle: float = 0.0, returns: int = 3,
                t_max: float | None = None, n_samples: int = 401, rtol: float = 1e-11,
                atol: float = 1e-13) -> LimitCycle:
    """The periodic orbit the in-plane (z = 0) motion settles on: integrate for ``t_transient``, then follow the
    crossings of the Poincare section ``theta_particle = angle`` (in-plane angle of p of one ``particle``, crossed in
    the sense the particle turns) for ``returns`` returns; the period is the last interval, and one period from the
    last crossing is sampled at ``n_samples`` times. Time-independent fields only.

    Raises:
        ValueError: particle out of range, non-positive times or counts, time-dependent fields.
        RuntimeError: fewer than ``returns + 1`` crossings within ``t_max`` after the transient (default: ``returns +
            2`` turns at the particle's mean rate over the transient's second half): the motion came to rest or does
            not turn the particle round (the crossings found are named).
    """
    pos = _v.positions(positions)
    ori = _v.array(orientations, "orientations", pos.shape)
    ori = ori / np.linalg.norm(ori, axis=1, keepdims=True)
    n = pos.shape[0]
    if int(particle) != particle or not 0 <= particle < n:
        raise ValueError(f"particle must be an index in 0..{n - 1}, got {particle!r}")
    for name, val in (("t_transient", t_transient), ("returns", returns), ("n_samples", n_samples)):
        if not (np.isfinite(float(val)) and float(val) > 0):
            raise ValueError(f"{name} must be positive, got {val!r}")
    if int(returns) != returns or int(n_samples) != n_samples or n_samples < 2:
        raise ValueError(f"returns and n_samples must be integers (n_samples >= 2), got {returns!r}, {n_samples!r}")
    if getattr(fields, "time_dependent", False):
        raise ValueError("limit_cycle needs time-independent fields")
    if t_max is not None:
        t_max = _v.positive_scalar(t_max, "t_max")
    rhs = _right_hand_side(geometry, n, v0, omega, slip, fields)
    y0 = np.concatenate([pos.ravel(), ori.ravel()])
    sol = solve_ivp(rhs, (0.0, float(t_transient)), y0, rtol=rtol, atol=atol,
                    t_eval=np.linspace(0.5 * float(t_transient), float(t_transient), 201))
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed in the transient: {sol.message}")
    i = 3 * n + 3 * int(particle)
    th = np.unwrap(np.arctan2(sol.y[i + 1], sol.y[i]))
    sense = 1.0 if th[-1] >= th[0] else -1.0
    if t_max is None:  # (returns + 2) turns at the rate of the transient's second half
        turned = abs(th[-1] - th[0])
        if turned < 0.5:
            raise RuntimeError(f"limit_cycle: particle {particle} turned by {turned:.3g} rad over the second half of "
                               f"the transient: at rest or not turning round (give t_max to look further)")
        t_max = (int(returns) + 2) * 2 * np.pi * 0.5 * float(t_transient) / turned

    def section(t, y):
        return np.sin(np.arctan2(y[i + 1], y[i]) - angle)

    section.direction = sense
    out = solve_ivp(rhs, (0.0, t_max), sol.y[:, -1], rtol=rtol, atol=atol, events=section)
    keep = [(t, y) for t, y in zip(out.t_events[0], out.y_events[0])
            if t > 0 and np.cos(np.arctan2(y[i + 1], y[i]) - angle) > 0]
    if len(keep) < int(returns) + 1:
        raise RuntimeError(f"limit_cycle: {len(keep)} crossings of the section theta_{particle} = {angle:g} in "
                           f"t_max = {t_max:g} after the transient, {int(returns) + 1} needed (at rest, or particle "
                           f"{particle} does not turn round)")
    keep = keep[:int(returns) + 1]
    ts = np.array([t for t, _ in keep])
    ys = np.array([y for _, y in keep])
    periods = np.diff(ts)
    period = float(periods[-1])
    one = solve_ivp(rhs, (0.0, period), ys[-1], rtol=rtol, atol=atol, t_eval=np.linspace(0.0, period, int(n_samples)))
    size = float(np.linalg.norm(np.ptp(one.y, axis=1)))
    rets = np.linalg.norm(np.diff(ys, axis=0), axis=1) / size
    yy = one.y.T
    p = yy[:, 3 * n:].reshape(-1, n, 3)
    traj = Trajectory(one.t, yy[:, :3 * n].reshape(-1, n, 3), p / np.linalg.norm(p, axis=2, keepdims=True), one)
    p_end = ys[-1, 3 * n:].reshape(n, 3)
    return LimitCycle(period, ys[-1, :3 * n].reshape(n, 3), p_end / np.linalg.norm(p_end, axis=1, keepdims=True),
                      periods, rets, traj)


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
