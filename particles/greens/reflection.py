"""Images of the exact one-sphere flows at a plane no-slip wall and at a plane fluid-fluid interface.

Geometry (``docs/``, spec ``plane.md``): the boundary is the plane ``z = 0``; fluid 1 (viscosity ``eta``)
fills ``z > 0`` and holds the sources (sphere centres ``y`` with ``y_z >= b``); fluid 2 (viscosity
``lam eta``) fills ``z < 0``. ``M = diag(1, 1, -1)``; ``x* = M x`` is the mirror point of ``x``.

Free flows. ``(u0, p0)`` is the exact free-sphere flow of :mod:`particles.greens.unbounded` (kinds
``force`` F (3,), ``torque`` T (3,), ``2s`` E (3,3), ``3t`` V (3,), ``3a`` A (3,3), ``3s`` S (3,3,3),
``4a`` B (3,3,3); only the symmetric trace-free part of E, A, S, B makes flow and is kept). Here every one
is written through the harmonic tensors ``D^n = grad^n (1/r)`` (``D^n`` = ``(-1)^n (2n-1)!! STF(x^n)/r^(2n+1)``)
so that its gradients are exact closed forms too (``x`` = field point minus source centre):

* force: ``8 pi eta u = F/r - x (F.D^1) - (b^2/3) F.D^2``,  ``p = -F.D^1/(4 pi)``;
* torque: ``8 pi eta u_a = -eps_abc T_b D^1_c``;
* 2s: ``u_a = (b^4/6) E_bc D^3_abc + (5 b^2/6) x_a E:D^2``,  ``p = (5/3) eta b^2 E:D^2``;
* 3t: ``u = (b^3/45) D^2.V``;  3a: ``u_a = -(b^3/27) eps_abc A_cd D^2_bd``;
* 3s: with ``psi = -S:D^3/15``: ``u = (5 b^5/48) grad psi + (35 b^3/24)[-(r^2/30) grad psi + (4/15) x psi]``,
  ``p = (35/24) eta b^3 psi``;
* 4a: ``u_a = (b^4/900) eps_abc B_cde D^3_bde``.

Derivatives: ``d_b (x_a s) = delta_ab s + x_a d_b s``, ``d_b (r^2 f) = 2 x_b f + r^2 d_b f``, ``d D^n = D^(n+1)``.

**No-slip wall (Lorentz reflection).** For any Stokes flow ``(u0, p0)`` regular in ``z <= 0`` let
``u0*, G* = grad u0 (G_ab = d_b u0_a), p0*`` be evaluated at ``x* = M x``. Then, for ``z >= 0``,

    w(x) = -u0(x*) + 2 z M.grad u0_z(x*) + (z^2/eta) M.grad p0(x*),
    q(x) =  p0(x*) - 2 z (d_z p0)(x*) - 4 eta (d_z u0_z)(x*),

is a Stokes flow (``div w = 0``, ``eta lap w = grad q``) regular in ``z > 0`` with ``w = -u0`` on ``z = 0``;
``u0 + w`` is the wall flow. Derivation: with the mirror flow ``ubar(x) = M u0(M x)``, ``pbar = p0(M x)``
(regular in ``z > 0``) and ``v = ubar_z e_z - z grad ubar_z + (z^2/2 eta) grad pbar`` (a Stokes flow, pressure
``pbar + z d_z pbar - 2 eta d_z ubar_z``, equal to ``ubar_z e_z`` on the plane), ``w = -ubar + 2 v``. For the
stokeslet it is Blake's image (paper, table ``tab:geometries-G``; tested).

**Free surface.** The image is the mirror flow ``ubar(x) = M u0(M x)``, ``pbar(x) = p0(M x)`` (zero normal
velocity and shear stress on ``z = 0``); equivalently the mirror sphere with ``M F``, ``-M T``, every true tensor
reflected on each index and the pseudotensors (torque, 3a, 4a) with an extra minus sign.

**Fluid-fluid interface** (flat; normal-stress balance not imposed: the interface is held flat).
In fluid 1 (``z >= 0``):  ``u1 = u0 + (ubar + lam w)/(1 + lam)``, ``p1 = p0 + (pbar + lam q)/(1 + lam)``.
In fluid 2 (``z < 0``, viscosity ``lam eta``), with ``u0``, ``grad u0``, ``p0`` at ``x`` itself (regular there):

    u2(x) = (2/(1 + lam)) [u0 - u0_z e_z + z grad u0_z - (z^2/(2 eta)) grad p0],
    p2(x) = (2 lam/(1 + lam)) [2 eta d_z u0_z - z d_z p0].

On ``z = 0``: ``u1 = u2 = 2 u0_tan/(1 + lam)``, ``u1_z = u2_z = 0`` and
``eta d_z u1_tan = lam eta d_z u2_tan = (2 lam eta/(1 + lam)) (d_z u0_tan + grad_tan u0_z)``.
``lam = 0``: free surface (gas, ``p2 = 0``); ``lam = inf``: wall (``u2 = 0``). For a stokeslet the fluid-1 image is
the paper's ``G^f`` = ``(G^fs + lam G^w)/(1 + lam)``, Aderogba & Blake (1978).

**Propulsion by the image** (:func:`image_propulsion`): ``V = <u_img>`` over the receiver sphere
(= ``(1 + b^2 lap/6) u_img``), ``Omega = (3/(2 b)) <n x u_img>`` (= ``curl u_img/2``), by Gauss-Legendre x
trapezoid quadrature, exact in the limit since ``u_img`` is a Stokes flow regular in the ball; and in closed
form (:func:`image_propulsion_faxen`) from ``V = u_img + (b^2/(6 eta)) grad q_img``, ``Omega = curl u_img/2``.

**Self propulsion at a wall (tested; exact, from the closed-form Faxen laws).** Uniaxial swimmer at height h,
axis ``p = (sin t, 0, cos t)`` (t from the wall normal, ``dt/dt = Omega_y``), ``a = b^2/h^2``:

* 2s, ``V^(2s) = V0 Y2(p)``, dipole strength ``P = (20/3) pi eta b^2 V0`` (V0 > 0 pusher):
  ``V_z = -3 P (1 - 3 cos^2 t)/(64 pi eta h^2) (1 - a + a^2/3)``,
  ``V_x = 3 P sin t cos t/(32 pi eta h^2) (1 - 4a/5 + a^2/3)``, ``Omega_y = 3 P sin t cos t/(64 pi eta h^3) (1 - 4a/5)``
  (leading terms: Berke et al., PRL 101, 038102 (2008), for a sphere, with their angle measured from the wall);
* 3t, ``V^(3t) = V0 p``, ``sigma = b^3 V0/45``: ``V = sigma (-p_x (1 - a)/4, 0, -p_z (1 - a/2))/h^3``,
  ``Omega_y = -3 sigma p_x/(8 h^4)`` (leading terms: Spagnolie & Lauga, JFM 700, 105 (2012), source dipole).

Units: lengths [L], ``eta`` [viscosity]; F [force], T [force L], mode tensors [velocity]; flows [velocity],
pressures [viscosity/time].
"""

from __future__ import annotations

import itertools
import math
from functools import lru_cache

import numpy as np

from ..quadrature import sphere_quadrature

__all__ = [
    "KINDS",
    "free_flow",
    "free_flow_gradient",
    "free_pressure",
    "wall_image_flow",
    "wall_image_gradient",
    "wall_image_pressure",
    "free_surface_image_flow",
    "interface_flow",
    "interface_gradient",
    "interface_pressure",
    "image_flow",
    "image_pressure",
    "image_propulsion",
    "image_propulsion_faxen",
    "quadrature_nodes",
]

KINDS = ("force", "torque", "2s", "3t", "3a", "3s", "4a")
_RANK = {"force": 1, "torque": 1, "2s": 2, "3t": 1, "3a": 2, "3s": 3, "4a": 3}
_MIRROR = np.diag([1.0, 1.0, -1.0])
_EPS = np.zeros((3, 3, 3))
for _i, _j, _k in itertools.permutations(range(3)):
    _EPS[_i, _j, _k] = np.linalg.det(np.eye(3)[[_i, _j, _k]])


# ------------------------------------------------------------------------ harmonic tensors D^n(1/r)
def _matchings(idx):
    """All perfect matchings of the sorted tuple idx (list of tuples of pairs)."""
    if not idx:
        return [()]
    first, rest = idx[0], idx[1:]
    out = []
    for j, other in enumerate(rest):
        for m in _matchings(rest[:j] + rest[j + 1:]):
            out.append(((first, other),) + m)
    return out


@lru_cache(maxsize=None)
def _placements(n):
    """For each k: the axis permutations placing k deltas and n-2k x's on n slots (all distinct ways)."""
    res = {}
    for k in range(n // 2 + 1):
        perms = []
        for chosen in itertools.combinations(range(n), 2 * k):
            singles = [i for i in range(n) if i not in chosen]
            for m in _matchings(chosen):
                pos = [i for pair in m for i in pair] + singles
                perms.append(tuple(int(a) for a in np.argsort(pos)))
        res[k] = perms
    return res


def _dn_all(x, nmax):
    """[D^0, ..., D^nmax], D^n = grad^n (1/r) at x (..., 3), each (..., 3, ..., 3) (n axes)."""
    r2 = np.einsum("...a,...a->...", x, x)
    r = np.sqrt(r2)
    lead = x.shape[:-1]
    xp = [np.ones(lead)]
    for m in range(nmax):
        xp.append(xp[-1][..., None] * x.reshape(lead + (1,) * m + (3,)))
    out = []
    eye = np.eye(3)
    for n in range(nmax + 1):
        tot = np.zeros(lead + (3,) * n)
        nl = len(lead)
        for k, perms in _placements(n).items():
            c = (-1) ** (n - k) * _dfact(2 * n - 2 * k - 1) / r ** (2 * n - 2 * k + 1)
            delta = np.ones(())
            for _ in range(k):
                delta = np.multiply.outer(delta, eye)
            canon = xp[n - 2 * k].reshape(lead + (1,) * (2 * k) + (3,) * (n - 2 * k)) * delta.reshape(
                (3,) * (2 * k) + (1,) * (n - 2 * k))
            acc = np.zeros(lead + (3,) * n)
            for perm in perms:
                acc = acc + np.transpose(canon, tuple(range(nl)) + tuple(nl + p for p in perm))
            tot = tot + c.reshape(lead + (1,) * n) * acc
        out.append(tot)
    return out


def _dfact(m):
    return 1.0 if m <= 0 else float(np.prod(np.arange(m, 0, -2)))


# --------------------------------------------------------------------- free flows as D^n contractions
def _stf2(t):
    s = 0.5 * (t + np.swapaxes(t, -1, -2))
    return s - np.einsum("...aa->...", s)[..., None, None] * np.eye(3) / 3


def _stf3(t):
    s = sum(np.transpose(t, tuple(range(t.ndim - 3)) + tuple(t.ndim - 3 + p for p in perm))
            for perm in itertools.permutations(range(3))) / 6
    tr = np.einsum("...aab->...b", s)  # (..., 3)
    eye = np.eye(3)
    sub = (np.einsum("...c,ab->...abc", tr, eye) + np.einsum("...b,ac->...abc", tr, eye)
           + np.einsum("...a,bc->...abc", tr, eye)) / 5
    return s - sub


def _terms(kind, tensor, b, eta):
    """Flow terms [(type, n, K)] and pressure terms [(n, K)] of a free sphere.

    type 'D': u_a = K_{a J} D^n_J; 'x': u_a = x_a K_J D^n_J; 'r2': u_a = r^2 K_{a J} D^n_J;
    pressure p = K_J D^n_J.  K carries the source's leading (batch) axes."""
    t = np.asarray(tensor, float)
    eye = np.eye(3)
    c = 1.0 / (8 * np.pi * eta)
    if kind == "force":
        F = t
        flow = [("D", 0, c * F),
                ("x", 1, -c * F),
                ("D", 2, -(b**2 / 3) * c * np.einsum("...j,ak->...ajk", F, eye))]
        pres = [(1, -F / (4 * np.pi))]
    elif kind == "torque":
        flow = [("D", 1, -c * np.einsum("abc,...b->...ac", _EPS, t))]
        pres = []
    elif kind == "2s":
        E = _stf2(t)
        flow = [("D", 3, (b**4 / 6) * np.einsum("...bc,ad->...abcd", E, eye)),
                ("x", 2, (5 * b**2 / 6) * E)]
        pres = [(2, (5 * eta * b**2 / 3) * E)]
    elif kind == "3t":
        flow = [("D", 2, (b**3 / 45) * np.einsum("...b,ac->...abc", t, eye))]
        pres = []
    elif kind == "3a":
        A = _stf2(t)
        flow = [("D", 2, -(b**3 / 27) * np.einsum("abc,...cd->...abd", _EPS, A))]
        pres = []
    elif kind == "3s":
        S = _stf3(t)
        sd = np.einsum("...bcd,ae->...abcde", S, eye)
        flow = [("D", 4, -(5 * b**5 / 48) / 15 * sd),
                ("r2", 4, (35 * b**3 / 24) / 450 * sd),
                ("x", 3, -(35 * b**3 / 24) * (4 / 15) / 15 * S)]
        pres = [(3, -(35 / 24) * eta * b**3 / 15 * S)]
    elif kind == "4a":
        B = _stf3(t)
        flow = [("D", 3, (b**4 / 900) * np.einsum("abc,...cde->...abde", _EPS, B))]
        pres = []
    else:
        raise ValueError(f"unknown kind {kind!r}; valid: {list(KINDS)}")
    return flow, pres


def _check_kind_tensor(kind, tensor):
    if kind not in KINDS:
        raise ValueError(f"unknown kind {kind!r}; valid: {list(KINDS)}")
    t = np.asarray(tensor, float)
    r = _RANK[kind]
    if t.ndim < r or t.shape[-r:] != (3,) * r:
        raise ValueError(f"tensor for kind {kind!r} must end in shape {(3,) * r}, got {t.shape}")
    return t


def _contract(K, n, ktail, Dm, m):
    """K (..., [3,] 3^n) contracted with D^(n+m) (..., 3^(n+m)) over the n leading D axes -> (..., [3,] 3^m)."""
    lead = np.broadcast_shapes(K.shape[: K.ndim - ktail - n], Dm.shape[: Dm.ndim - n - m])
    Kf = np.broadcast_to(K, lead + K.shape[K.ndim - ktail - n:]).reshape(lead + (3**ktail, 3**n))
    Df = np.broadcast_to(Dm, lead + (3,) * (n + m)).reshape(lead + (3**n, 3**m))
    out = Kf @ Df
    shape = lead + (3,) * ktail + (3,) * m
    return out.reshape(shape)


def _free_derivs(d, kind, tensor, b, eta, order):
    """Free flow and pressure and their derivatives at displacements d (..., 3).

    Returns (U, G, H, P, gP, HP) with U (..., 3), G_ab = d_b U_a, H_abc = d_b d_c U_a, P (...,), gP (..., 3),
    HP (..., 3, 3); entries above ``order`` are None (P-derivatives to order too)."""
    d = np.asarray(d, float)
    flow, pres = _terms(kind, tensor, b, eta)
    nmax = max([n for _, n, _ in flow] + [n for n, _ in pres]) + order
    D = _dn_all(d, nmax)
    lead = np.broadcast_shapes(d.shape[:-1], *[K.shape[: K.ndim - n - (0 if tp == "x" else 1)] for tp, n, K in flow])
    r2 = np.einsum("...a,...a->...", d, d)
    eye = np.eye(3)
    U = np.zeros(lead + (3,))
    G = np.zeros(lead + (3, 3)) if order >= 1 else None
    H = np.zeros(lead + (3, 3, 3)) if order >= 2 else None
    for tp, n, K in flow:
        if tp == "D":
            U = U + _contract(K, n, 1, D[n], 0)
            if order >= 1:
                G = G + _contract(K, n, 1, D[n + 1], 1)
            if order >= 2:
                H = H + _contract(K, n, 1, D[n + 2], 2)
        elif tp == "x":
            s0 = _contract(K, n, 0, D[n], 0)
            U = U + d * s0[..., None]
            if order >= 1:
                s1 = _contract(K, n, 0, D[n + 1], 1)
                G = G + eye * s0[..., None, None] + d[..., :, None] * s1[..., None, :]
            if order >= 2:
                s2 = _contract(K, n, 0, D[n + 2], 2)
                H = H + (eye[:, :, None] * s1[..., None, None, :] + eye[:, None, :] * s1[..., None, :, None]
                         + d[..., :, None, None] * s2[..., None, :, :])
        elif tp == "r2":
            f0 = _contract(K, n, 1, D[n], 0)
            U = U + r2[..., None] * f0
            if order >= 1:
                f1 = _contract(K, n, 1, D[n + 1], 1)
                G = G + 2 * f0[..., :, None] * d[..., None, :] + r2[..., None, None] * f1
            if order >= 2:
                f2 = _contract(K, n, 1, D[n + 2], 2)
                H = H + (2 * f0[..., :, None, None] * eye + 2 * d[..., None, :, None] * f1[..., :, None, :]
                         + 2 * d[..., None, None, :] * f1[..., :, :, None] + r2[..., None, None, None] * f2)
    P = np.zeros(lead)
    gP = np.zeros(lead + (3,)) if order >= 1 else None
    HP = np.zeros(lead + (3, 3)) if order >= 2 else None
    for n, K in pres:
        P = P + _contract(K, n, 0, D[n], 0)
        if order >= 1:
            gP = gP + _contract(K, n, 0, D[n + 1], 1)
        if order >= 2:
            HP = HP + _contract(K, n, 0, D[n + 2], 2)
    return U, G, H, P, gP, HP


def _prep(points, source, kind, tensor):
    x = np.asarray(points, float)
    y = np.asarray(source, float)
    if x.shape[-1:] != (3,) or y.shape[-1:] != (3,):
        raise ValueError(f"points and source must end in shape (3,), got {x.shape} and {y.shape}")
    t = _check_kind_tensor(kind, tensor)
    return x, y, t


def free_flow(points, source, kind, tensor, b, eta):
    """Exact free-sphere flow ``u0(x - y)`` (P, 3) of a sphere at ``source`` (= particles.greens.unbounded)."""
    x, y, t = _prep(points, source, kind, tensor)
    return _free_derivs(x - y, kind, t, b, eta, 0)[0]


def free_flow_gradient(points, source, kind, tensor, b, eta):
    """``G_ab = d u0_a/d x_b`` (P, 3, 3) of the free-sphere flow, closed form."""
    x, y, t = _prep(points, source, kind, tensor)
    return _free_derivs(x - y, kind, t, b, eta, 1)[1]


def free_pressure(points, source, kind, tensor, b, eta):
    """Free-sphere pressure ``p0(x - y)`` (P,) (zero for torque, 3t, 3a, 4a)."""
    x, y, t = _prep(points, source, kind, tensor)
    return _free_derivs(x - y, kind, t, b, eta, 0)[3]


# ------------------------------------------------------------------------------------------- images
def _wall(x, y, kind, t, b, eta, order):
    """Lorentz wall image (w, grad w, q, grad q) at x (z >= 0); gradients only for order >= 1."""
    M = _MIRROR
    xs = x * np.array([1.0, 1.0, -1.0])
    U, G, H, P, gP, HP = _free_derivs(xs - y, kind, t, b, eta, order + 1)
    z = x[..., 2]
    zz = z[..., None]
    w = -U + 2 * zz * (G[..., 2, :] @ M) + (zz**2 / eta) * (gP @ M)
    q = P - 2 * z * gP[..., 2] - 4 * eta * G[..., 2, 2]
    if order == 0:
        return w, None, q, None
    ez = np.array([0.0, 0.0, 1.0])
    gw = (-G @ M + 2 * (G[..., 2, :] @ M)[..., :, None] * ez
          + 2 * zz[..., None] * (M @ H[..., 2, :, :] @ M)
          + (2 * zz[..., None] / eta) * (gP @ M)[..., :, None] * ez
          + (zz[..., None] ** 2 / eta) * (M @ HP @ M))
    gq = (gP @ M - 2 * gP[..., 2, None] * ez - 2 * zz * (HP[..., 2, :] @ M) - 4 * eta * (H[..., 2, 2, :] @ M))
    return w, gw, q, gq


def _mirror(x, y, kind, t, b, eta, order):
    """Free-surface image ubar = M u0(M x - y), grad, pbar, grad pbar."""
    M = _MIRROR
    xs = x * np.array([1.0, 1.0, -1.0])
    U, G, _, P, gP, _ = _free_derivs(xs - y, kind, t, b, eta, order)
    if order == 0:
        return U @ M, None, P, None
    return U @ M, M @ G @ M, P, gP @ M


def _fluid2(x, y, kind, t, b, eta, lam, order):
    """Fluid-2 flow (z < 0): u2 = 2/(1+lam) [u0 - u0_z e_z + z grad u0_z - z^2 grad p0/(2 eta)]."""
    U, G, H, P, gP, HP = _free_derivs(x - y, kind, t, b, eta, order + 1)
    c = 0.0 if np.isinf(lam) else 2.0 / (1.0 + lam)
    cp = 2.0 if np.isinf(lam) else 2.0 * lam / (1.0 + lam)
    z = x[..., 2]
    zz = z[..., None]
    ez = np.array([0.0, 0.0, 1.0])
    V = U - U[..., 2, None] * ez + zz * G[..., 2, :] - (zz**2 / (2 * eta)) * gP
    qv = 2 * eta * G[..., 2, 2] - z * gP[..., 2]
    if order == 0:
        return c * V, None, cp * qv, None
    gV = (G - ez[:, None] * G[..., 2, None, :] + G[..., 2, :, None] * ez + zz[..., None] * H[..., 2, :, :]
          - (zz[..., None] / eta) * gP[..., :, None] * ez - (zz[..., None] ** 2 / (2 * eta)) * HP)
    gqv = 2 * eta * H[..., 2, 2, :] - gP[..., 2, None] * ez - zz * HP[..., 2, :]
    return c * V, c * gV, cp * qv, cp * gqv


def _weights(lam):
    """(free-surface weight, wall weight) of the fluid-1 image: 1/(1+lam), lam/(1+lam)."""
    lam = float(lam)
    if not lam >= 0:
        raise ValueError(f"viscosity ratio lam must be >= 0 (inf allowed), got {lam!r}")
    if np.isinf(lam):
        return 0.0, 1.0
    return 1.0 / (1.0 + lam), lam / (1.0 + lam)


def _parse_boundary(boundary):
    if isinstance(boundary, str):
        if boundary == "wall":
            return np.inf
        if boundary == "free_surface":
            return 0.0
    elif isinstance(boundary, (tuple, list)) and len(boundary) == 2 and boundary[0] == "interface":
        _weights(boundary[1])
        return float(boundary[1])
    raise ValueError(f"boundary must be 'wall', 'free_surface' or ('interface', lam), got {boundary!r}")


def _image1(x, y, kind, t, b, eta, lam, order):
    """Fluid-1 image (ubar + lam w)/(1 + lam) and its pressure, with gradients for order 1."""
    a_fs, a_w = _weights(lam)
    u = 0.0
    gu = 0.0
    p = 0.0
    gp = 0.0
    for a, fn in ((a_fs, _mirror), (a_w, _wall)):
        if a == 0:
            continue
        ui, gi, pi_, gpi = fn(x, y, kind, t, b, eta, order)
        u = u + a * ui
        p = p + a * pi_
        if order:
            gu = gu + a * gi
            gp = gp + a * gpi
    return u, (gu if order else None), p, (gp if order else None)


def wall_image_flow(points, source, kind, tensor, b, eta):
    """Lorentz image ``w`` (P, 3) [velocity] of the free flow of a sphere at ``source`` near a no-slip wall.

    ``w(x) = -u0(x*) + 2 z M.grad u0_z(x*) + (z^2/eta) M.grad p0(x*)``, ``x* = M x`` (module docstring); the wall
    flow is ``free_flow + w``, zero on ``z = 0``.

    Args:
        points ((P, 3)): field points in fluid 1 (z >= 0) [L]. source ((3,) or (P, 3)): sphere centre(s), z > 0.
        kind: one of KINDS. tensor: per-source tensor of that kind (broadcast against points).
        b: radius [L]. eta: viscosity of fluid 1.
    """
    x, y, t = _prep(points, source, kind, tensor)
    return _wall(x, y, kind, t, b, eta, 0)[0]


def wall_image_pressure(points, source, kind, tensor, b, eta):
    """Image pressure ``q = p0(x*) - 2 z d_z p0(x*) - 4 eta d_z u0_z(x*)`` (P,) of :func:`wall_image_flow`."""
    x, y, t = _prep(points, source, kind, tensor)
    return _wall(x, y, kind, t, b, eta, 0)[2]


def wall_image_gradient(points, source, kind, tensor, b, eta):
    """``d w_a/d x_b`` (P, 3, 3) of :func:`wall_image_flow`, closed form (needs second derivatives of u0)."""
    x, y, t = _prep(points, source, kind, tensor)
    return _wall(x, y, kind, t, b, eta, 1)[1]


def free_surface_image_flow(points, source, kind, tensor, b, eta):
    """Free-surface (mirror) image ``M u0(M x - y)`` (P, 3)."""
    x, y, t = _prep(points, source, kind, tensor)
    return _mirror(x, y, kind, t, b, eta, 0)[0]


def image_flow(points, source, kind, tensor, b, eta, boundary="wall"):
    """Image part (P, 3) of the fluid-1 flow for ``boundary`` in {'wall', 'free_surface', ('interface', lam)}:
    ``(ubar + lam w)/(1 + lam)`` (lam = inf: ``w``; lam = 0: ``ubar``)."""
    lam = _parse_boundary(boundary)
    x, y, t = _prep(points, source, kind, tensor)
    return _image1(x, y, kind, t, b, eta, lam, 0)[0]


def image_gradient(points, source, kind, tensor, b, eta, boundary="wall"):
    """``d u_img_a/d x_b`` (P, 3, 3) of :func:`image_flow`, closed form."""
    lam = _parse_boundary(boundary)
    x, y, t = _prep(points, source, kind, tensor)
    return _image1(x, y, kind, t, b, eta, lam, 1)[1]


def image_pressure(points, source, kind, tensor, b, eta, boundary="wall"):
    """Image part (P,) of the fluid-1 pressure, ``(pbar + lam q)/(1 + lam)``."""
    lam = _parse_boundary(boundary)
    x, y, t = _prep(points, source, kind, tensor)
    return _image1(x, y, kind, t, b, eta, lam, 0)[2]


def _interface(points, source, kind, tensor, b, eta, lam, order):
    lam = _parse_boundary(("interface", lam))
    x, y, t = _prep(points, source, kind, tensor)
    x = np.atleast_2d(x) if x.ndim == 1 else x
    U, G, _, P, gP, _ = _free_derivs(x - y, kind, t, b, eta, order)
    u1, g1, p1, _ = _image1(x, y, kind, t, b, eta, lam, order)
    u2, g2, p2, _ = _fluid2(x, y, kind, t, b, eta, lam, order)
    upper = x[..., 2] >= 0
    u = np.where(upper[..., None], U + u1, u2)
    p = np.where(upper, P + p1, p2)
    g = np.where(upper[..., None, None], G + g1, g2) if order else None
    return u, g, p


def interface_flow(points, source, kind, tensor, b, eta, lam):
    """Total flow (P, 3) next to a flat fluid-fluid interface, viscosity ratio ``lam = eta_2/eta`` in [0, inf].

    ``z >= 0``: ``u0 + (ubar + lam w)/(1 + lam)``; ``z < 0``:
    ``(2/(1 + lam)) [u0 - u0_z e_z + z grad u0_z - (z^2/(2 eta)) grad p0]`` (module docstring). Continuous at z = 0,
    zero normal velocity and continuous shear stress there. Shapes as :func:`wall_image_flow`."""
    return _interface(points, source, kind, tensor, b, eta, lam, 0)[0]


def interface_gradient(points, source, kind, tensor, b, eta, lam):
    """``d u_a/d x_b`` (P, 3, 3) of :func:`interface_flow`, closed form, on either side."""
    return _interface(points, source, kind, tensor, b, eta, lam, 1)[1]


def interface_pressure(points, source, kind, tensor, b, eta, lam):
    """Total pressure (P,): ``p0 + (pbar + lam q)/(1 + lam)`` in fluid 1,
    ``(2 lam/(1 + lam)) [2 eta d_z u0_z - z d_z p0]`` in fluid 2 (viscosity ``lam eta``)."""
    return _interface(points, source, kind, tensor, b, eta, lam, 0)[2]


def image_faxen_strain(receiver, source, kind, tensor, b, eta, boundary="wall", step: float = 2e-3):
    """``(1 + b^2 lap/10) e_img`` (P, 3, 3) at the receivers: the strain rate of the IMAGE flow of a source sphere
    averaged over the receiver's ball (the volume mean of a biharmonic field), the Faxen law of the stresslet.

    ``= sym grad u_img + (b^2/(10 eta)) grad grad q_img`` (``eta lap u_img = grad q_img``); the closed-form
    ``grad q_img`` is differentiated by the fourth-order central difference of step ``step * b`` (error
    ``~ (step b/d)^4`` of the Laplacian term, d >= 2b the distance to the image singularity; measured 1e-11 of the
    whole against the exact mirror system of the free surface). Same arguments as :func:`image_propulsion`."""
    lam = _parse_boundary(boundary)
    R = np.atleast_2d(np.asarray(receiver, float))
    y = np.asarray(source, float)
    t = _check_kind_tensor(kind, tensor)
    gu = _image1(R, y, kind, t, b, eta, lam, 1)[1]
    out = 0.5 * (gu + np.swapaxes(gu, -1, -2))
    d = float(step) * b
    hess = np.zeros(out.shape)
    def gq(shift):
        return _image1(R + shift, y, kind, t, b, eta, lam, 1)[3]

    for c in range(3):
        dx = np.zeros(3)
        dx[c] = d
        hess[..., :, c] = (8 * (gq(dx) - gq(-dx)) - (gq(2 * dx) - gq(-2 * dx))) / (12 * d)
    return out + (b**2 / (20 * eta)) * (hess + np.swapaxes(hess, -1, -2))


# -------------------------------------------------------------------------------------- propulsion
def quadrature_nodes(rho, tol=1e-15):
    """Gauss-Legendre node count n_theta for a Stokes flow whose nearest singularity lies at distance
    ``b/rho`` from the centre of the sphere (rho = b/d < 1): the error of the (n_theta, 2 n_theta) rule falls
    as ~ rho^(2 n_theta) times a power of n_theta; we take ``ceil(log(tol)/(2 log rho)) + 10``, at most 120."""
    rho = float(np.max(rho))
    if not rho < 1:
        raise ValueError(f"the receiver sphere reaches an image singularity (b/d = {rho})")
    if rho <= 0:
        return 12
    return int(min(120, math.ceil(math.log(tol) / (2 * math.log(rho))) + 10))


def image_propulsion(receiver, source, kind, tensor, b, eta, boundary="wall", n_theta=None):
    """Rigid-body motion (V, Omega), (P, 3) each, of a receiver sphere in the IMAGE flow of a source sphere.

    ``V = <u_img>_S`` (= ``(1 + b^2 lap/6) u_img(R)``), ``Omega = (3/(2 b)) <n x u_img>_S`` (= ``curl u_img(R)/2``),
    averages over the receiver's surface S (radius b) by :func:`particles.quadrature.sphere_quadrature`
    (exact in the limit: ``u_img`` is a Stokes flow regular in the ball). ``receiver == source`` gives the self
    term of a lone sphere. n_theta (default :func:`quadrature_nodes` of ``b/|R - M y|``, converged to ~1e-13).

    Args:
        receiver, source ((P, 3) or (3,)): sphere centres, z >= b. kind, tensor: as :func:`wall_image_flow`.
        boundary: 'wall', 'free_surface' or ('interface', lam).
    Returns: V [velocity], Omega [1/time], (P, 3) each.
    """
    lam = _parse_boundary(boundary)
    R = np.atleast_2d(np.asarray(receiver, float))
    y = np.asarray(source, float)
    t = _check_kind_tensor(kind, tensor)
    P = np.broadcast_shapes(R.shape, y.shape)[0] if y.ndim == 2 else R.shape[0]
    R = np.broadcast_to(R, (P, 3))
    yb = np.broadcast_to(y, (P, 3))
    if n_theta is None:
        dist = np.linalg.norm(R - yb * np.array([1.0, 1.0, -1.0]), axis=-1)
        n_theta = quadrature_nodes(b / dist)
    nodes, w = sphere_quadrature(n_theta)
    r = _RANK[kind]
    tb = t if t.ndim == r else t[:, None]  # per-source tensors gain a node axis
    pts = R[:, None, :] + b * nodes[None, :, :]
    u = _image1(pts, yb[:, None, :], kind, tb, b, eta, lam, 0)[0]  # (P, Q, 3)
    V = np.einsum("q,pqa->pa", w, u) / (4 * np.pi)
    Om = (3 / (2 * b)) * np.einsum("q,pqa->pa", w, np.cross(nodes[None], u)) / (4 * np.pi)
    return V, Om


def image_propulsion_faxen(receiver, source, kind, tensor, b, eta, boundary="wall"):
    """Closed-form Faxen laws on the image flow: ``V = u_img(R) + (b^2/(6 eta)) grad q_img(R)``
    (``eta lap u_img = grad q_img``), ``Omega = curl u_img(R)/2``; (P, 3) each. Same arguments as
    :func:`image_propulsion`; agrees with it to round-off."""
    lam = _parse_boundary(boundary)
    R = np.atleast_2d(np.asarray(receiver, float))
    y = np.asarray(source, float)
    t = _check_kind_tensor(kind, tensor)
    a_fs, a_w = _weights(lam)
    V = 0.0
    Om = 0.0
    for a, part in ((a_fs, "fs"), (a_w, "w")):
        if a == 0:
            continue
        if part == "w":
            u, g, _, gq = _wall(R, y, kind, t, b, eta, 1)
        else:
            M = _MIRROR
            xs = R * np.array([1.0, 1.0, -1.0])
            U, G, H, P_, gP, HP = _free_derivs(xs - y, kind, t, b, eta, 1)
            u, g, gq = U @ M, M @ G @ M, gP @ M
        V = V + a * (u + (b**2 / (6 * eta)) * gq)
        Om = Om + a * 0.5 * np.einsum("abc,...cb->...a", _EPS, g)
    return V, Om
