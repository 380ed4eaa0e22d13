"""Exact reference results for non-interacting active Brownian particles (ABPs).

Model (overdamped, ``d = 2`` or ``3``): position ``r``, unit orientation ``p`` on the sphere S^(d-1),

    dr = [v0 p + F(r)] dt + sqrt(2 D_t) dW,     p: Brownian motion on S^(d-1) with diffusivity D_r,

so that ``<p(t).p(0)> = exp(-(d-1) D_r t)``. ``F = 0`` (free), ``-kappa r`` (harmonic trap) or
``-v_s z_hat`` (sedimentation). Units: any consistent set of a length L and a time T; ``D_t`` [L^2/T],
``D_r`` [1/T], ``v0``, ``v_s`` [L/T], ``kappa`` [1/T] (trap stiffness over friction coefficient).

The fourth trap moments are derived from the closed moment hierarchy in
``docs/derivations/abp_trap_moments.py`` (sympy), which also derives the Mathieu mapping of the
sedimentation tail. Everything here is plain numpy/scipy: this module imports no dynamics (no
integrator, geometry or continuum model), so both the particle side and the continuum can test against it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.linalg import eigh_tridiagonal
from scipy.optimize import brentq
from scipy.special import mathieu_a

from . import _validate as _v

__all__ = [
    "msd_free",
    "trap_moments",
    "trap_moments_time",
    "free_moments_time",
    "angular_ground_eigenvalue",
    "SedimentationTail",
    "sedimentation_decay",
    "sedimentation_decay_passive",
    "aligned_orientation",
]

_EPS = np.finfo(float).eps
# scipy.special.mathieu_a(0, q) agrees with the Fourier Galerkin to 1e-15 up to q ~ 2e4, 4e-14 at 2e5,
# but only 3e-10 at 2e6 and 1e-5 at 2e7; beyond this beta the 'mathieu' method uses the Galerkin problem
_MATHIEU_BETA_MAX = 1e5


# --------------------------------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------------------------------
def _dimension(d) -> int:
    if isinstance(d, bool) or d not in (2, 3):
        raise ValueError(f"d must be 2 or 3, got {d!r}")
    return int(d)


def _positive(value, name: str) -> float:
    v = _v.nonnegative_scalar(value, name)
    if v == 0:
        raise ValueError(f"{name} must be positive (0 < {name} < inf), got {value!r}")
    return v


# --------------------------------------------------------------------------------------------------
# free ABP
# --------------------------------------------------------------------------------------------------
def _phi(x: np.ndarray) -> np.ndarray:
    """``(x - 1 + exp(-x))/x^2`` for ``x >= 0``, without cancellation (series below 1e-2)."""
    small = x < 1e-2
    xs = np.where(small, 1.0, x)  # both branches are evaluated: keep each in its safe range
    xt = np.where(small, x, 0.0)
    direct = (1.0 + np.expm1(-xs) / xs) / xs
    series = 1 / 2 - xt * (1 / 6 - xt * (1 / 24 - xt * (1 / 120 - xt * (1 / 720 - xt / 5040))))
    return np.where(small, series, direct)


def _times(t) -> np.ndarray:
    """``t`` as a float array; ValueError unless finite and non-negative."""
    try:
        ta = np.asarray(t, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"t must be a non-negative number or array, got {t!r}") from None
    if not np.all(np.isfinite(ta)) or np.any(ta < 0):
        raise ValueError("t must be finite and non-negative")
    return ta


def msd_free(t, d, D_t, D_r, v0):
    """Mean-square displacement of a free ABP.

    ``MSD(t) = 2 d D_t t + 2 v0^2/((d-1) D_r) [t - (1 - exp(-(d-1) D_r t))/((d-1) D_r)]``,

    i.e. ``2 d D_t t + 2 v0^2 Int_0^t (t - u) exp(-(d-1) D_r u) du``: ballistic ``v0^2 t^2`` for
    ``t << 1/((d-1) D_r)``, diffusive with ``D_eff = D_t + v0^2/(d (d-1) D_r)`` at long times. ``D_r = 0``
    gives the ballistic limit ``2 d D_t t + v0^2 t^2`` exactly. Reference: Howse et al., PRL 99, 048102
    (2007) (d = 3); ten Hagen, van Teeffelen, Loewen, J. Phys.: Condens. Matter 23, 194119 (2011).

    Args:
        t: lag time(s) [T], scalar or array, ``t >= 0``.
        d: dimension, 2 or 3.
        D_t: translational diffusivity [L^2/T], ``>= 0``.
        D_r: rotational diffusivity [1/T], ``>= 0``.
        v0: self-propulsion speed [L/T], ``>= 0``.

    Returns:
        MSD [L^2], a float for scalar ``t``, else an array of the shape of ``t``.

    Raises:
        ValueError: ``d`` not 2 or 3, a negative (or non-finite) parameter, or a negative ``t``.
    """
    d = _dimension(d)
    D_t, D_r, v0 = (_v.nonnegative_scalar(x, n) for x, n in ((D_t, "D_t"), (D_r, "D_r"), (v0, "v0")))
    ta = _times(t)
    x = (d - 1) * D_r * ta
    out = 2 * d * D_t * ta + 2 * v0**2 * ta * (ta * _phi(x))
    return float(out) if out.ndim == 0 else out


def free_moments_time(t, d, D_t, D_r, v0, *, r2_0: float) -> dict:
    """``<r^2>(t) = r2_0 + MSD(t)`` (:func:`msd_free`) and ``<r.p>(t) = v0 (1 - exp(-(d-1) D_r t))/((d-1) D_r)`` of free
    ABPs whose orientations are independent of their initial positions (the displacement is independent of the
    start and ``<r(0).p(t)> = 0``); ``v0 t`` for ``D_r = 0``."""
    d = _dimension(d)
    ta = _times(t)
    D_r = _v.nonnegative_scalar(D_r, "D_r")
    v0 = _v.nonnegative_scalar(v0, "v0")
    g = (d - 1) * D_r
    s = v0 * (1 - np.exp(-g * ta)) / g if g > 0 else v0 * ta
    r2 = _v.nonnegative_scalar(r2_0, "r2_0") + msd_free(ta, d, D_t, D_r, v0)
    if np.ndim(ta) == 0:
        return {"r2": float(r2), "r_dot_p": float(s)}
    return {"r2": r2, "r_dot_p": s}


# --------------------------------------------------------------------------------------------------
# harmonic trap
# --------------------------------------------------------------------------------------------------
def trap_moments(d, D_t, D_r, v0, kappa) -> dict:
    """Stationary moments of an ABP in the isotropic harmonic trap ``F = -kappa r``.

    With ``s = r.p``, ``R = |r|^2`` and ``gamma = kappa + (d-1) D_r``, Ito's formula with
    ``lap_S p = -(d-1) p``, ``lap_S pp = -2d (pp - I/d)`` gives the closed hierarchy (stationary: lhs = 0)

        d<s>/dt     = v0 - gamma <s>
        d<R>/dt     = 2 d D_t + 2 v0 <s> - 2 kappa <R>
        d<s^2>/dt   = 2 D_t + 2 D_r <R> + 2 v0 <s> - 2 (kappa + d D_r) <s^2>
        d<R s>/dt   = v0 <R> + 2 v0 <s^2> + 2 (d+2) D_t <s> - (3 kappa + (d-1) D_r) <R s>
        d<R^2>/dt   = 4 (d+2) D_t <R> + 4 v0 <R s> - 4 kappa <R^2>,

    whence ``<r.p> = v0/gamma``, ``<r^2> = d D_t/kappa + v0^2/(kappa gamma)``,
    ``<(r.p)^2> = (D_t + D_r <r^2> + v0 <r.p>)/(kappa + d D_r)``,
    ``<r^2 r.p> = (v0 <r^2> + 2 v0 <(r.p)^2> + 2 (d+2) D_t <r.p>)/(3 kappa + (d-1) D_r)``,
    ``<r^4> = ((d+2) D_t <r^2> + v0 <r^2 r.p>)/kappa``.
    The stationary state is invariant under joint rotations of (r, p), so the position moments are
    isotropic: ``<x^2> = <r^2>/d``, ``<x^4> = 3 <r^4>/(d (d+2))`` (the only isotropic symmetric rank-4
    tensor is ``A (dd + dd + dd)``). The excess kurtosis of one component is

        <x^4>/<x^2>^2 - 3 = -6 kappa v0^4 (3 kappa + (4d-1) D_r)
                            / [(d+2) (kappa + d D_r) (3 kappa + (d-1) D_r) (d D_t gamma + v0^2)^2]  (<= 0).

    Derivation and an isotropy-free check (hierarchy of ``<x^n p_x^m>``):
    ``docs/derivations/abp_trap_moments.py``. Compare Chaudhuri & Dhar, J. Stat. Mech. (2021) 013207.
    ``D_r = 0`` is allowed and then refers to an isotropic ensemble of frozen orientations.

    Args:
        d: dimension, 2 or 3.
        D_t: translational diffusivity [L^2/T], ``>= 0``.
        D_r: rotational diffusivity [1/T], ``>= 0``.
        v0: self-propulsion speed [L/T], ``>= 0``.
        kappa: trap relaxation rate (stiffness / friction) [1/T], ``> 0``.

    Returns:
        dict with ``'r_dot_p'`` <r.p> [L], ``'r_dot_p2'`` <(r.p)^2> [L^2], ``'r2_r_dot_p'`` <r^2 r.p> [L^3],
        ``'r2'`` <|r|^2>, ``'x2'`` <x^2> [L^2], ``'r4'`` <|r|^4>, ``'x4'`` <x^4> [L^4] and
        ``'excess_kurtosis_x'`` (dimensionless; NaN when the particle sits at the origin,
        ``D_t = v0 = 0``).

    Raises:
        ValueError: ``d`` not 2 or 3, a negative parameter, or ``kappa <= 0``.
    """
    d = _dimension(d)
    D_t, D_r, v0 = (_v.nonnegative_scalar(x, n) for x, n in ((D_t, "D_t"), (D_r, "D_r"), (v0, "v0")))
    kappa = _positive(kappa, "kappa")
    gamma = kappa + (d - 1) * D_r
    s1 = v0 / gamma
    r2 = (d * D_t + v0 * s1) / kappa
    s2 = (D_t + D_r * r2 + v0 * s1) / (kappa + d * D_r)
    r2s = (v0 * r2 + 2 * v0 * s2 + 2 * (d + 2) * D_t * s1) / (3 * kappa + (d - 1) * D_r)
    r4 = ((d + 2) * D_t * r2 + v0 * r2s) / kappa
    if v0 == 0 and D_t == 0:
        excess = math.nan
    elif v0 == 0:
        excess = 0.0
    else:
        excess = -6 * kappa * v0**4 * (3 * kappa + (4 * d - 1) * D_r) / (
            (d + 2) * (kappa + d * D_r) * (3 * kappa + (d - 1) * D_r) * (d * D_t * gamma + v0**2) ** 2)
    return {
        "r_dot_p": s1,
        "r_dot_p2": s2,
        "r2_r_dot_p": r2s,
        "r2": r2,
        "x2": r2 / d,
        "r4": r4,
        "x4": 3 * r4 / (d * (d + 2)),
        "excess_kurtosis_x": excess,
    }


def trap_moments_time(t, d, D_t, D_r, v0, kappa, *, r2_0: float, r_dot_p_0: float = 0.0) -> dict:
    """``<r.p>(t)`` and ``<r^2>(t)`` of ABPs in the harmonic trap ``F = -kappa r`` from the initial moments
    ``<r^2>(0) = r2_0`` and ``<r.p>(0) = r_dot_p_0`` (0 for orientations independent of the positions).

    The first two equations of the hierarchy of :func:`trap_moments` are closed and linear; with
    ``gamma = kappa + (d-1) D_r``, ``s_inf = v0/gamma`` and ``R_inf = (d D_t + v0 s_inf)/kappa``:

        <r.p>(t) = s_inf + (s_0 - s_inf) e^{-gamma t}
        <r^2>(t) = R_inf + B e^{-gamma t} + (R_0 - R_inf - B) e^{-2 kappa t},  B = 2 v0 (s_0 - s_inf)/(2 kappa - gamma)

    (for ``gamma = 2 kappa`` the middle term is ``2 v0 (s_0 - s_inf) t e^{-2 kappa t}``, the limit of the above).

    Args:
        t: time(s) [T], ``>= 0``; the other parameters as in :func:`trap_moments`.

    Returns:
        dict with ``'r_dot_p'`` and ``'r2'``: floats for scalar ``t``, else arrays of its shape.
    """
    d = _dimension(d)
    D_t, D_r, v0 = (_v.nonnegative_scalar(x, n) for x, n in ((D_t, "D_t"), (D_r, "D_r"), (v0, "v0")))
    kappa = _positive(kappa, "kappa")
    r2_0 = _v.nonnegative_scalar(r2_0, "r2_0")
    ta = _times(t)
    if not math.isfinite(r_dot_p_0):
        raise ValueError(f"r_dot_p_0 must be finite, got {r_dot_p_0!r}")
    gamma = kappa + (d - 1) * D_r
    s_inf = v0 / gamma
    r_inf = (d * D_t + v0 * s_inf) / kappa
    ds = r_dot_p_0 - s_inf
    s = s_inf + ds * np.exp(-gamma * ta)
    if abs(2 * kappa - gamma) > 1e-9 * gamma:
        b = 2 * v0 * ds / (2 * kappa - gamma)
        r2 = r_inf + b * np.exp(-gamma * ta) + (r2_0 - r_inf - b) * np.exp(-2 * kappa * ta)
    else:
        r2 = r_inf + (r2_0 - r_inf + 2 * v0 * ds * ta) * np.exp(-2 * kappa * ta)
    if ta.ndim == 0:
        return {"r_dot_p": float(s), "r2": float(r2)}
    return {"r_dot_p": s, "r2": r2}


# --------------------------------------------------------------------------------------------------
# angular eigenproblem of the sedimentation tail
# --------------------------------------------------------------------------------------------------
def _tridiagonal(beta: float, d: int, n: int):
    """-lap_S - beta cos(theta) on axisymmetric functions, orthonormal basis, n modes."""
    m = np.arange(n, dtype=float)
    if d == 2:  # 1/sqrt(2 pi), cos(m theta)/sqrt(pi)
        diag = m**2
        off = np.full(n - 1, 0.5)
        off[0] = math.sqrt(0.5)
    else:  # sqrt((2l+1)/2) P_l(cos theta)
        diag = m * (m + 1)
        l = m[:-1]
        off = (l + 1) / np.sqrt((2 * l + 1) * (2 * l + 3))
    return diag, -beta * off


def _ground(beta: float, d: int, n: int) -> float:
    diag, off = _tridiagonal(beta, d, n)
    # tol ~ 0: bisection to full relative accuracy (the default eps*|T| would spoil small |eps_0|)
    return float(eigh_tridiagonal(diag, off, eigvals_only=True, select="i", select_range=(0, 0),
                                  tol=1e-300)[0])


def angular_ground_eigenvalue(beta, d, *, method: str | None = None, n_modes: int | None = None) -> float:
    """Lowest eigenvalue ``eps_0(beta)`` of ``-lap_S - beta p_z`` on S^(d-1) (dimensionless).

    The ground state is axisymmetric about z (and positive), so with ``p_z = cos(theta)`` it is the
    lowest eigenvalue of ``-f'' - beta cos(theta) f`` (2D) or
    ``-(1/sin) d/dtheta (sin df/dtheta) - beta cos(theta) f`` (3D). Methods:

    * ``'mathieu'`` (2D, default): ``eps_0 = a_0(2 beta)/4``, with ``theta = 2X`` turning the equation
      into Mathieu's ``y'' + (a - 2 q cos 2X) y = 0`` at ``a = 4 eps_0``, ``q = -2 beta`` and
      ``a_0(-q) = a_0(q)`` (``scipy.special.mathieu_a``). For ``beta > 1e5``, where scipy's ``a_0``
      loses accuracy (1e-5 relative at beta = 1e7), the Fourier problem below is used instead.
    * ``'fourier'`` (2D): Galerkin in the orthonormal basis ``1/sqrt(2 pi), cos(m theta)/sqrt(pi)``:
      tridiagonal, diagonal ``m^2``, off-diagonal ``-beta/sqrt 2`` (0-1), ``-beta/2``.
    * ``'legendre'`` (3D, default): Galerkin in ``sqrt((2l+1)/2) P_l(cos theta)``: diagonal ``l(l+1)``,
      off-diagonal ``-beta (l+1)/sqrt((2l+1)(2l+3))``.

    The Galerkin matrices are exact sections of the operator; without ``n_modes`` the truncation starts
    at ``24 + 4 sqrt(beta)`` modes and is doubled until two sizes agree to a few ulps. Small beta:
    ``eps_0 = -beta^2/(d(d-1)) + c4 beta^4``, ``c4 = 7/32`` (2D), ``11/1080`` (3D); large beta:
    ``eps_0 = -beta + sqrt(beta/2) - 1/16 + ...`` (2D), ``-beta + sqrt(2 beta) - 1/2 + ...`` (3D).

    Args:
        beta: coupling (the sign is irrelevant, ``eps_0`` is even in beta).
        d: dimension, 2 or 3.
        method: ``'mathieu'``/``'fourier'`` for d = 2, ``'legendre'`` for d = 3 (None: the default).
        n_modes: fixed truncation (Galerkin methods only); None for the converged adaptive one.

    Returns:
        ``eps_0(beta) <= 0``.

    Raises:
        ValueError: bad ``d``, ``method`` or ``n_modes``, or a non-finite beta.
        RuntimeError: the Galerkin truncation does not converge (beta beyond ~1e9).
    """
    d = _dimension(d)
    try:
        b = abs(float(beta))
    except (TypeError, ValueError):
        raise ValueError(f"beta must be a finite number, got {beta!r}") from None
    if not math.isfinite(b):
        raise ValueError(f"beta must be a finite number, got {beta!r}")
    allowed = ("mathieu", "fourier") if d == 2 else ("legendre",)
    method = allowed[0] if method is None else method
    if method not in allowed:
        raise ValueError(f"method must be one of {allowed} for d={d}, got {method!r}")
    if n_modes is not None and (not isinstance(n_modes, (int, np.integer)) or isinstance(n_modes, bool)
                                or n_modes < 2):
        raise ValueError(f"n_modes must be an integer >= 2, got {n_modes!r}")
    if b == 0:
        return 0.0
    if method == "mathieu" and b <= _MATHIEU_BETA_MAX:
        return float(mathieu_a(0, 2 * b)) / 4
    if n_modes is not None:
        return _ground(b, d, int(n_modes))
    n = 24 + int(4 * math.sqrt(b))
    e = _ground(b, d, n)
    while n < 2**22:
        n *= 2
        e2 = _ground(b, d, n)
        if abs(e2 - e) <= 8 * _EPS * abs(e2):
            return e2
        e = e2
    raise RuntimeError(f"angular eigenproblem not converged for beta={beta!r}")


# --------------------------------------------------------------------------------------------------
# sedimentation
# --------------------------------------------------------------------------------------------------
class SedimentationTail(NamedTuple):
    """Exponential tail ``c(z) ~ exp(-z/decay_length)`` of ABPs sedimenting onto a wall."""

    decay_length: float
    """lambda [L]."""
    polar_order: float
    """``<p_z>`` in the tail (dimensionless, > 0: the particles there point upwards)."""
    decay_rate: float
    """``q = 1/lambda`` [1/L]."""


def sedimentation_decay_passive(D_t, v_s) -> float:
    """Barometric length of passive colloids, ``lambda = D_t/v_s`` (= k_B T/(m_b g)).

    Args:
        D_t: translational diffusivity [L^2/T], ``>= 0``.
        v_s: sedimentation speed [L/T], ``> 0``.

    Returns:
        lambda [L].

    Raises:
        ValueError: negative ``D_t`` or non-positive ``v_s``.
    """
    return _v.nonnegative_scalar(D_t, "D_t") / _positive(v_s, "v_s")


def sedimentation_decay(d, D_t, D_r, v0, v_s, *, method: str | None = None) -> SedimentationTail:
    """Decay length and polar order of the exponential tail of sedimenting ABPs above a wall.

    Drift ``v0 p - v_s z_hat``, wall at ``z = 0`` (any no-flux wall: the tail does not depend on it).
    The z-flux vanishes in the steady state, and far from the wall the density is the slowest mode
    ``c(z, p) = exp(-q z) f(p)`` of the stationary Fokker-Planck equation
    ``0 = -div_z[(v0 p_z - v_s) c] + D_t d_z^2 c + D_r lap_S c``, i.e. (``p_z = cos theta``, theta from +z)

        D_r lap_S f + (D_t q^2 - q v_s + q v0 cos theta) f = 0
        <=>  D_t q^2 - q v_s = D_r eps_0(beta),   beta = q v0/D_r,

    with ``eps_0`` the ground eigenvalue of ``-lap_S - beta cos theta`` (:func:`angular_ground_eigenvalue`;
    the tail must be positive in p). In 2D this is ``4 (D_t q^2 - q v_s)/D_r = a_0(2 q v0/D_r)``
    (Mathieu characteristic value; Hermann & Schmidt, Soft Matter 14, 1614 (2018)); in 3D ``eps_0``
    comes from the Legendre Galerkin problem. ``eps_0(beta)/beta`` is non-increasing (``eps_0`` is
    concave with ``eps_0(0) = 0``), so ``q`` is the unique positive root; the branches of the excited
    eigenvalues give faster-decaying modes only (for ``D_t > 0`` the quadratic eigenproblem in q is
    hyperbolic, so all z-modes are real; the tests check the tail against its full spectrum). Zero flux in the tail,
    ``v0 <p_z> - v_s + D_t q = 0``, gives ``<p_z> = (v_s - D_t/lambda)/v0 = -eps_0(beta)/beta``
    (the second form is used: no cancellation). Limits: ``v0 -> 0``: ``lambda = D_t/v_s``;
    ``v_s -> 0``: ``lambda v_s -> D_t + v0^2/(d (d-1) D_r)`` (Tailleur & Cates, EPL 86, 60002 (2009);
    Enculescu & Stark, PRL 107, 058301 (2011)).

    Args:
        d: dimension, 2 or 3.
        D_t: translational diffusivity [L^2/T], ``>= 0``.
        D_r: rotational diffusivity [1/T], ``> 0`` (may be 0 only if ``v0 = 0``).
        v0: self-propulsion speed [L/T], ``>= 0``.
        v_s: sedimentation speed [L/T], ``> 0``.
        method: passed to :func:`angular_ground_eigenvalue` (2D: ``'mathieu'`` or ``'fourier'``).

    Returns:
        :class:`SedimentationTail` ``(decay_length, polar_order, decay_rate)``.

    Raises:
        ValueError: bad ``d``, a negative parameter, ``v_s <= 0``, ``D_r = 0 < v0``, or no tail
            (``D_t = 0`` and ``v0 <= v_s``: every particle ends on the wall).
    """
    d = _dimension(d)
    D_t, D_r, v0 = (_v.nonnegative_scalar(x, n) for x, n in ((D_t, "D_t"), (D_r, "D_r"), (v0, "v0")))
    v_s = _positive(v_s, "v_s")
    if D_t == 0 and v0 <= v_s:
        raise ValueError(f"no sedimentation tail for D_t = 0 and v0 <= v_s (v0={v0!r}, v_s={v_s!r}): "
                         "the particles collapse onto the wall")
    if v0 == 0:
        q = v_s / D_t
        return SedimentationTail(1 / q, 0.0, q)
    if D_r == 0:
        raise ValueError("D_r must be positive for an active particle (v0 > 0) to have a stationary tail")

    def ratio(qq):  # -eps_0(beta)/beta, in [0, 1)
        beta = qq * v0 / D_r
        return -angular_ground_eigenvalue(beta, d, method=method) / beta

    def h(qq):  # = (D_t q^2 - q v_s - D_r eps_0)/q, increasing in q
        return D_t * qq - v_s + v0 * ratio(qq)

    D_eff = D_t + v0**2 / (d * (d - 1) * D_r)
    q_lo = 0.5 * v_s / D_eff
    while h(q_lo) >= 0:
        q_lo *= 0.25
    if D_t > 0:
        q_hi = v_s / D_t  # h(q_hi) = v0 ratio > 0
    else:  # h -> v0 - v_s > 0 as q -> inf
        q_hi = 2 * q_lo
        for _ in range(200):
            if h(q_hi) > 0:
                break
            q_lo, q_hi = q_hi, 4 * q_hi
        else:  # pragma: no cover - v0/v_s - 1 ~ 1e-8 would need beta ~ 1e16
            raise RuntimeError("no bracket for the sedimentation decay rate")
    h_hi = h(q_hi)
    if h_hi <= 0:  # only if eps_0(beta) underflows to 0: then q = v_s/D_t to round-off
        q = q_hi
    else:
        q = brentq(h, q_lo, q_hi, xtol=1e-300, rtol=4 * _EPS, maxiter=500)
    return SedimentationTail(1 / q, ratio(q), q)


# --------------------------------------------------------------------------------------------------
# orientations aligned by a torque (bottom heaviness, a magnetic moment)
# --------------------------------------------------------------------------------------------------
def aligned_orientation(x) -> tuple[float, float]:
    """``(<p_z>, <p_z^2> - 1/3)`` of 3D orientations in the Boltzmann law ``exp(x p_z)``, ``x = T0/kT``.

    The bottom-heavy torque ``T0 p x z_hat`` turns p at ``mu_R T0 (z_hat - p_z p) = -mu_R grad_p U``,
    ``U = -T0 p_z``, and rotational diffusion is ``D_R = kT mu_R``: the stationary law is ``exp(x p_z)``
    (Langevin's paramagnet), ``<p_z> = L(x) = coth x - 1/x``, ``<p_z^2> = 1 - 2 L(x)/x``; the orientation tensor is
    ``<p p - I/3> = q diag(-1/2, -1/2, 1)``, ``q = <p_z^2> - 1/3``. Below |x| = 0.1 from the series
    ``L = sum_n 2^(2n) B_2n x^(2n-1)/(2n)!`` (Bernoulli numbers; to x^9), so q has no cancellation.

    Raises:
        ValueError: x not a finite number.
    """
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"x = T0/kT must be a finite number, got {x!r}")
    if abs(x) < 0.1:
        c = (1 / 3, -1 / 45, 2 / 945, -1 / 4725, 2 / 93555)  # L = sum c_n x^(2n-1)
        x2 = x * x
        lang = x * sum(cn * x2**n for n, cn in enumerate(c))
        return lang, -2.0 * sum(cn * x2**n for n, cn in enumerate(c) if n > 0)
    lang = 1.0 / math.tanh(x) - 1.0 / x
    return lang, 2.0 / 3.0 - 2.0 * lang / x
