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
    "propulsion_t",
    "propulsion_r",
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
