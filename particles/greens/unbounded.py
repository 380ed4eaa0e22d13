"""Unbounded fluid: Oseen tensor, exact one-sphere flows of forces, torques and slip modes, and the
pair kernels (mobility and propulsion) that follow from them through the Faxen laws.

Every function is a pure numpy kernel of the displacement ``x`` (..., 3) from the centre of the
source sphere (radius ``b``) to the field point or receiving sphere, broadcast against per-source
tensors. These are the readable references; :mod:`particles._unbounded_kernels` holds the compiled,
fused versions. Derivations: ``docs/conventions.md``.

Exact exterior flows of a single free sphere (force-free, torque-free unless F, T given), with
``r = |x|``:

* force F (Stokes' solution, ``F^0 G``): ``u = [(1/r + b^2/(3r^3)) F + (1/r^3 - b^2/r^5)(x.F) x]/(8 pi eta)``,
  ``p = F.x/(4 pi r^3)``;
* torque T: ``u = T x x/(8 pi eta r^3)``, ``p = 0``;
* 2s (slip ``E.n``): ``u = (b^4/2) grad(phi) + (5/2) b^2 x phi``, ``phi = x.E.x/r^5``, ``p = 5 eta b^2 phi``;
* 3t (slip ``Y2(n).V/15``): ``u = b^3 (3 x (x.V) - r^2 V)/(45 r^5)``, ``p = 0``;
* 3a (slip ``-n x (A.n)/9``): ``u = -b^3 x x (A.x)/(9 r^5)``, ``p = 0``;
* 3s (slip ``S:nn/6``): ``u = (5 b^5/48) grad(psi) + (35 b^3/24)[-(r^2/30) grad(psi) + (4/15) x psi]``,
  ``psi = S:xxx/r^7``, ``p = (35/24) eta b^3 psi``;
* 4a (slip ``-n x (B:nn)/60``): ``u = -b^4 x x (B:xx)/(60 r^7)``, ``p = 0``.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "oseen",
    "pressure_vector",
    "flow_force",
    "flow_torque",
    "flow_2s",
    "flow_3t",
    "flow_3a",
    "flow_3s",
    "flow_4a",
    "pressure_force",
    "pressure_2s",
    "pressure_3s",
    "mu_tt",
    "mu_tr",
    "mu_rt",
    "mu_rr",
    "inplane_drift",
    "propulsion_t",
    "propulsion_r",
    "rpy_fourier",
    "rpy_fourier_monolayer",
]


def _r(x):
    x = np.asarray(x, dtype=float)
    return x, np.sqrt(np.einsum("...a,...a->...", x, x))


def oseen(x, eta):
    """Oseen tensor ``G(x) = (I/r + x x/r^3)/(8 pi eta)`` (..., 3, 3)."""
    x, r = _r(x)
    return (np.eye(3) / r[..., None, None] + x[..., :, None] * x[..., None, :] / r[..., None, None] ** 3) / (8 * np.pi * eta)


def pressure_vector(x):
    """``P(x) = x/(4 pi r^3)``: pressure of a unit point force (..., 3)."""
    x, r = _r(x)
    return x / (4 * np.pi * r[..., None] ** 3)


# ------------------------------------------------------------------------- exact one-sphere flows
def flow_force(x, F, b, eta):
    x, r = _r(x)
    xf = np.einsum("...a,...a->...", x, F)[..., None]
    r = r[..., None]
    return ((1 / r + b**2 / (3 * r**3)) * F + (1 / r**3 - b**2 / r**5) * xf * x) / (8 * np.pi * eta)


def flow_torque(x, T, eta):
    x, r = _r(x)
    return np.cross(T, x) / (8 * np.pi * eta * r[..., None] ** 3)


def _phi2(x, E):
    """phi = x.E.x/r^5 and grad(phi) = 2 E.x/r^5 - 5 phi x/r^2."""
    x, r = _r(x)
    ex = np.einsum("...ab,...b->...a", E, x)
    phi = np.einsum("...a,...a->...", x, ex) / r**5
    grad = 2 * ex / r[..., None] ** 5 - 5 * phi[..., None] * x / r[..., None] ** 2
    return phi, grad


def _psi3(x, S):
    """psi = S:xxx/r^7 and grad(psi) = 3 S:xx/r^7 - 7 psi x/r^2; also returns S:xx."""
    x, r = _r(x)
    sxx = np.einsum("...abc,...b,...c->...a", S, x, x)
    psi = np.einsum("...a,...a->...", sxx, x) / r**7
    grad = 3 * sxx / r[..., None] ** 7 - 7 * psi[..., None] * x / r[..., None] ** 2
    return psi, grad, sxx


def flow_2s(x, E, b):
    x = np.asarray(x, float)
    phi, grad = _phi2(x, E)
    return 0.5 * b**4 * grad + 2.5 * b**2 * x * phi[..., None]


def flow_3t(x, V, b):
    x, r = _r(x)
    xv = np.einsum("...a,...a->...", x, V)[..., None]
    r = r[..., None]
    return b**3 * (3 * x * xv - r**2 * V) / (45 * r**5)


def flow_3a(x, A, b):
    x, r = _r(x)
    return -(b**3) * np.cross(x, np.einsum("...ab,...b->...a", A, x)) / (9 * r[..., None] ** 5)


def flow_3s(x, S, b):
    x, r = _r(x)
    psi, grad, _ = _psi3(x, S)
    r2 = (r**2)[..., None]
    return (5 * b**5 / 48) * grad + (35 * b**3 / 24) * (-(r2 / 30) * grad + (4.0 / 15.0) * x * psi[..., None])


def flow_4a(x, B, b):
    x, r = _r(x)
    bxx = np.einsum("...abc,...b,...c->...a", B, x, x)
    return -(b**4) * np.cross(x, bxx) / (60 * r[..., None] ** 7)


def pressure_force(x, F):
    return np.einsum("...a,...a->...", pressure_vector(x), F)


def pressure_2s(x, E, b, eta):
    phi, _ = _phi2(x, E)
    return 5 * eta * b**2 * phi


def pressure_3s(x, S, b, eta):
    psi, _, _ = _psi3(x, S)
    return (35.0 / 24.0) * eta * b**3 * psi


# ------------------------------------------------------------------------------ mobilities (RPY)
def _rhat(x):
    x, r = _r(x)
    return x / r[..., None], r


def mu_tt(x, b, eta, regularize: bool = True):
    """``mu^TT_ij`` (..., 3, 3) at ``x = R_i - R_j``: Rotne-Prager-Yamakawa ``F^0_i F^0_j G``,
    and for overlapping spheres (r < 2b) the regularised form of Wajnryb et al., JFM 731, R3 (2013)."""
    n, r = _rhat(x)
    nn = n[..., :, None] * n[..., None, :]
    eye = np.eye(3)
    far = (r >= 2 * b) | (not regularize)
    rs = r[..., None, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        a_far = (1 / rs + 2 * b**2 / (3 * rs**3)) / (8 * np.pi * eta)
        c_far = (1 / rs - 2 * b**2 / rs**3) / (8 * np.pi * eta)
    a_near = (1 - 9 * rs / (32 * b)) / (6 * np.pi * eta * b)
    c_near = (3 * rs / (32 * b)) / (6 * np.pi * eta * b)
    f = far[..., None, None]
    return np.where(f, a_far, a_near) * eye + np.where(f, c_far, c_near) * nn


def _cross_matrix(n):
    """[n]_x with [n]_x v = n x v."""
    z = np.zeros(n.shape[:-1])
    return np.stack(
        [np.stack([z, -n[..., 2], n[..., 1]], -1), np.stack([n[..., 2], z, -n[..., 0]], -1),
         np.stack([-n[..., 1], n[..., 0], z], -1)], -2)


def mu_rt(x, b, eta, regularize: bool = True):
    """``mu^RT_ij`` (..., 3, 3): ``Omega_i = F_j x x/(8 pi eta r^3)`` = ``(1/2) curl G``; overlap form for r < 2b."""
    n, r = _rhat(x)
    far = (r >= 2 * b) | (not regularize)
    with np.errstate(divide="ignore"):
        mag = np.where(far, 1 / (8 * np.pi * eta * r**2), (r / b - 3 * r**2 / (8 * b**2)) / (16 * np.pi * eta * b**2))
    return -mag[..., None, None] * _cross_matrix(n)


def mu_tr(x, b, eta, regularize: bool = True):
    """``mu^TR_ij = (mu^RT_ji)^T`` (..., 3, 3): ``V_i = T_j x x/(8 pi eta r^3)``."""
    return mu_rt(x, b, eta, regularize)


def mu_rr(x, b, eta, regularize: bool = True):
    """``mu^RR_ij`` (..., 3, 3): ``(3 nn - I)/(16 pi eta r^3)``; overlap form for r < 2b."""
    n, r = _rhat(x)
    nn = n[..., :, None] * n[..., None, :]
    far = ((r >= 2 * b) | (not regularize))[..., None, None]
    rs = r[..., None, None]
    with np.errstate(divide="ignore"):
        a_far = -1 / (16 * np.pi * eta * rs**3)
        c_far = 3 / (16 * np.pi * eta * rs**3)
    a_near = (1 - 27 * rs / (32 * b) + 5 * rs**3 / (64 * b**3)) / (8 * np.pi * eta * b**3)
    c_near = (9 * rs / (32 * b) - 3 * rs**3 / (64 * b**3)) / (8 * np.pi * eta * b**3)
    return np.where(far, a_far, a_near) * np.eye(3) + np.where(far, c_far, c_near) * nn


def inplane_drift(r, b, eta):
    """Magnitude ``m(r)`` of the in-plane divergence of the RPY pair mobility of spheres in one plane:
    ``sum_beta d_{R_2, beta} mu^TT_{alpha beta}(R_1 - R_2) = m(r) n_alpha`` (alpha, beta in the plane,
    ``n = (R_1 - R_2)/r``), ``m = (1/r^2 - 2 b^2/r^4)/(8 pi eta)`` for r >= 2b and ``1/(64 pi eta b^2)`` for the
    overlap form (r < 2b); r (...) the in-plane distance [length], m [1/(viscosity length^2)]."""
    r = np.asarray(r, float)
    return np.where(r >= 2 * b, (1 / r**2 - 2 * b**2 / r**4) / (8 * np.pi * eta), 1 / (64 * np.pi * eta * b**2))


# ------------------------------------------------------------------------ propulsion (Faxen of flows)
def propulsion_t(mode: str, x, tensor, b):
    """``pi^(T, l sigma)_ij . V_j^(l sigma)`` (..., 3): velocity of free sphere i, ``x = R_i - R_j``.

    ``V_i = F^0_i u_j(R_i) = (1 + b^2 lap/6) u_j`` of the exact flow of mode ``l sigma`` of sphere j.
    """
    x, r = _r(x)
    if mode == "2s":
        phi, grad = _phi2(x, tensor)
        return 2.5 * b**2 * x * phi[..., None] + (4.0 / 3.0) * b**4 * grad
    if mode == "3t":
        return flow_3t(x, tensor, b)
    if mode == "3a":
        return flow_3a(x, tensor, b)
    if mode == "3s":
        _, grad, _ = _psi3(x, tensor)
        return flow_3s(x, tensor, b) + (35 * b**5 / 144) * grad
    if mode == "4a":
        return flow_4a(x, tensor, b)
    raise ValueError(f"no propulsion for mode {mode!r}; valid: ['2s', '3t', '3a', '3s', '4a']")


def propulsion_r(mode: str, x, tensor, b):
    """``pi^(R, l sigma)_ij . V_j^(l sigma)`` (..., 3): angular velocity ``(1/2) curl u_j (R_i)``."""
    x, r = _r(x)
    rv = r[..., None]
    if mode == "2s":
        return -2.5 * b**2 * np.cross(x, np.einsum("...ab,...b->...a", tensor, x)) / rv**5
    if mode == "3t":
        return np.zeros(np.broadcast_shapes(x.shape, np.shape(tensor)))
    if mode == "3a":
        _, grad = _phi2(x, tensor)
        return -(b**3 / 18) * grad
    if mode == "3s":
        _, _, sxx = _psi3(x, tensor)
        return -(35 * b**3 / 48) * np.cross(x, sxx) / rv**7
    if mode == "4a":
        _, grad, _ = _psi3(x, tensor)
        return -(b**4 / 120) * grad
    raise ValueError(f"no propulsion for mode {mode!r}; valid: ['2s', '3t', '3a', '3s', '4a']")


# ------------------------------------------------------------------ Fourier forms (periodic boxes)
def rpy_fourier_monolayer(q, b, eta, nodes: int = 400):
    """Quasi-2D Fourier kernels of spheres in the plane z = 0 of an unbounded fluid, periodic in x, y:
    ``(M_TT (..., 2, 2), M_RT,z (..., 2))`` at in-plane wave vectors ``q`` (..., 3) (``q_z`` ignored), the
    ``k_z`` integrals ``(1/2 pi) Int dk_z`` of the 3D transforms at ``k = (q, k_z)``: RPY
    ``sinc(kb)^2 (I - kk/k^2)/(eta k^2)`` and ``Omega_z = (i/2) sinc(kb) j(kb) (k x F)_z/(eta k^2)``,
    ``j(x) = 3 (sin x - x cos x)/x^3`` (rotational Faxen average over the receiving sphere). Gauss-Legendre in
    ``t`` with ``k_z = |q| sinh t``; zero at q = 0 (zero mean flow). For ``b -> 0``:
    ``M_TT = (2 I - q q/q^2)/(4 eta q)``, ``M_RT,z = (i/2) (q x .)_z/(2 eta q)``."""
    q = np.asarray(q, float)[..., :2]
    qq = np.sqrt((q**2).sum(-1))
    t, w = np.polynomial.legendre.leggauss(nodes)
    t, w = 40.0 * t, 40.0 * w  # |t| < 40: the integrand falls as 1/cosh t
    tt = np.zeros(q.shape[:-1] + (2, 2))
    rt = np.zeros(q.shape[:-1] + (2,), complex)
    safe = np.where(qq > 0, qq, 1.0)
    for tk, wk in zip(t, w):
        kz = safe * np.sinh(tk)
        jac = safe * np.cosh(tk) * wk / (2 * np.pi)
        k2 = safe**2 + kz**2
        kk = np.sqrt(k2)
        x = kk * b
        sinc = np.sin(x) / x
        with np.errstate(invalid="ignore", divide="ignore"):
            jr = np.where(x > 1e-4, 3 * (np.sin(x) - x * np.cos(x)) / x**3, 1 - x**2 / 10)
        base = jac / (eta * k2)
        proj = np.eye(2) - q[..., :, None] * q[..., None, :] / k2[..., None, None]
        tt += (sinc**2 * base)[..., None, None] * proj
        rt += (0.5j * sinc * jr * base)[..., None] * np.stack([-q[..., 1], q[..., 0]], -1)
    tt = np.where((qq > 0)[..., None, None], tt, 0.0)
    rt = np.where((qq > 0)[..., None], rt, 0.0)
    return tt, rt


def rpy_fourier(k, b, eta):
    """Fourier transform of the RPY tensor with its overlap form, ``(sin kb/kb)^2 (I - k k/k^2)/(eta k^2)``
    (..., 3, 3); 0 at k = 0 (zero mean flow). Transverse: ``k . M^(k) = 0`` exactly."""
    k = np.asarray(k, float)
    k2 = np.einsum("...a,...a->...", k, k)
    kk = np.sqrt(k2)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(kk > 0, np.sin(kk * b) / (kk * b), 1.0)
        proj = np.eye(3) - k[..., :, None] * k[..., None, :] / np.where(k2 > 0, k2, 1.0)[..., None, None]
        m = (s**2 / np.where(k2 > 0, eta * k2, np.inf))[..., None, None] * proj
    return np.where((k2 > 0)[..., None, None], m, 0.0)
