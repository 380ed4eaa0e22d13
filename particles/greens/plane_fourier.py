"""In-plane Fourier transforms of the image parts of the pair kernels of a monolayer at height h above a plane
boundary z = 0 (fluid z > 0): the quasi-2D kernels of a periodic monolayer next to a wall, a free surface or a
fluid-fluid interface, ``K^(q) = Int d^2x K(x) e^{-i q.x}`` at in-plane wave vectors q (the convention of
:class:`closures.convolution.Convolution`).

Both spheres are at height h, so the image sits at the vertical distance ``Z = 2 h`` and every image kernel is a
polynomial in q times ``e^{-2 h q}``. Derivation: the 2D transforms of the harmonic and biharmonic functions,
``Int d^2x e^{-i q.x}/r = 2 pi e^{-q|Z|}/q`` and ``Int d^2x e^{-i q.x} r = -2 pi (1 + q|Z|) e^{-q|Z|}/q^3``
(``r = sqrt(x^2 + y^2 + Z^2)``, q > 0), with ``d_a -> i q_a`` in the plane and ``d_Z`` on the exponential;
``G^o = (I lap - grad grad) r/(8 pi eta)``; Blake's image ``-G^o(R) - 2 h M_bb d_b G^o_a3(R) + h^2 M_bb lap
G^o_ab(R)`` (wall) or the mirror stokeslet ``G^o(R) M`` (free surface), ``R = x - M y``; then the Faxen operators
of both spheres, ``(1 + b^2 lap_x/6)(1 + b^2 lap_y/6)``, ``lap = d_z^2 - q^2`` on the receiver's and the
source's heights, and ``Omega_z = (i/2)(q_x u_y - q_y u_x)`` (the RPB blocks of :mod:`particles.greens.wall`).
Result (``E = e^{-2 h q}``, ``qq = q_a q_b``, a, b in-plane)::

    wall:          tt = -E [18 q^2 I + qq (2 b^4 q^4 - 12 b^2 h q^3 + 6 b^2 q^2 + 18 h^2 q^2 - 18 h q - 9)]/(36 eta q^3)
                   rt_z = (i/(4 eta q)) E (q_y, -q_x)
    free surface:  tt =  E [6 q^2 I + qq (2 b^2 q^2 - 6 h q - 3)]/(12 eta q^3)
                   rt_z = -(i/(4 eta q)) E (q_y, -q_x)

and the interface ``w_fs fs + w_wall wall``.

Slip modes (:func:`image_slip_fourier_monolayer`): the image flows of :mod:`particles.greens.reflection` (the
free-sphere flows through ``D^n = grad^n (1/r)``, ``x D^n`` and ``r^2 D^n``, transformed with ``x_a -> i d/dq_a`` in
the plane and ``x_z -> Z``; the Lorentz reflection ``-u0(x*) + 2 z M.grad u0_z(x*) + (z^2/eta) M.grad p0(x*)``
(wall) or the mirror flow ``M u0(M x)`` (free surface), ``Z = -(z + h)`` at the mirror point), then
``V = (1 + b^2 lap/6) u_img`` and ``Omega_z = (i/2)(q_x u_y - q_y u_x)`` at z = h. The polynomials multiplying
``e^{-2 h q}`` are generated with sympy by :func:`_generate` into :mod:`particles.greens._plane_fourier_slip`
(``python -m particles.greens.plane_fourier`` rewrites it; a slow test checks it is up to date). Tested against the real-space blocks
(:func:`particles.greens.plane_images.image_block`) by numerical inverse transforms (1e-12,
``tests/particles/greens/test_plane_fourier.py``).

q -> 0. The unbounded quasi-2D kernel (:func:`particles.greens.unbounded.rpy_fourier_monolayer`) is
``(2 I - q^ q^)/(4 eta q) - b I/(3 eta) + O(q)``; the wall image is ``-(2 I - q^ q^)/(4 eta q) + h I/eta + O(q)``,
so next to a wall the whole kernel has the finite, direction-independent limit :func:`mean_mobility` =
``(h - b/3) I/eta``: a uniform force density f per area on the monolayer drives the Couette flow ``U = f h/eta``
(less the spheres' finite size). The free surface and the interface (``w_fs > 0``) leave a ``1/q`` at q = 0:
no mean mobility (the periodic convolution's zero-mean-flow convention).
"""

from __future__ import annotations

import numpy as np

from ..modes import MODE_RANK

__all__ = ["image_fourier_monolayer", "image_slip_fourier_monolayer", "mean_mobility"]

#: tensor ranks of the slip modes that have image flows
_RANK = {m: MODE_RANK[m] for m in ("2s", "3t", "3a", "3s", "4a")}


def image_fourier_monolayer(q, height: float, b: float, eta: float, w_fs: float, w_wall: float):
    """Image parts ``(tt (..., 2, 2) real, rt (..., 2) complex)`` of the in-plane mobility ``mu^TT_ab`` and of
    ``mu^RT_za`` (Omega_z from an in-plane force) at in-plane wave vectors ``q`` (..., 2) or (..., 3) (``q_z``
    ignored), both spheres at ``height`` (module docstring); 0 at q = 0 (the caller sets the mean).

    Units: tt [length/viscosity] (the 2D transform of a mobility, 1/(viscosity length)), rt [1/viscosity]."""
    q = np.asarray(q, float)
    if q.shape[-1] not in (2, 3):
        raise ValueError(f"q must have a last axis of length 2 or 3, got shape {q.shape}")
    q2 = q[..., :2]
    qq = np.sqrt((q2**2).sum(-1))
    nz = qq > 0
    s = np.where(nz, qq, 1.0)
    h = float(height)
    E = np.where(nz, np.exp(-2 * h * s), 0.0)
    outer = q2[..., :, None] * q2[..., None, :]
    eye = np.eye(2)
    tt = np.zeros(q2.shape[:-1] + (2, 2))
    if w_wall:
        poly = 2 * b**4 * s**4 - 12 * b**2 * h * s**3 + 6 * b**2 * s**2 + 18 * h**2 * s**2 - 18 * h * s - 9
        tt = tt - w_wall * (E / (36 * eta * s**3))[..., None, None] * (18 * (s**2)[..., None, None] * eye
                                                                      + outer * poly[..., None, None])
    if w_fs:
        poly = 2 * b**2 * s**2 - 6 * h * s - 3
        tt = tt + w_fs * (E / (12 * eta * s**3))[..., None, None] * (6 * (s**2)[..., None, None] * eye
                                                                    + outer * poly[..., None, None])
    rot = np.stack([q2[..., 1], -q2[..., 0]], -1)
    rt = ((w_wall - w_fs) * 1j * E / (4 * eta * s))[..., None] * rot
    return tt, rt


def mean_mobility(height: float, b: float, eta: float, w_fs: float, w_wall: float):
    """The q = 0 value (2, 2) of the whole quasi-2D in-plane mobility (unbounded + image): ``(h - b/3) I/eta``
    next to a no-slip wall, None where the limit diverges (``w_fs > 0``: free surface, interface)."""
    if w_fs:
        return None
    return (float(height) - float(b) / 3) / float(eta) * np.eye(2)


def image_slip_fourier_monolayer(mode: str, q, tensor, height: float, b: float, w_fs: float, w_wall: float):
    """Image part ``(V (..., 2), Omega_z (...))`` (complex) of the in-plane propulsion ``pi^(T, l sigma) . V^(l
    sigma)`` and ``pi^(R, l sigma)_z . V^(l sigma)`` of a source with the slip-mode tensor ``tensor`` (rank 1, 2 or
    3; its symmetric trace-free part acts), both spheres at ``height``, at in-plane wave vectors q (..., 2 or 3)
    (module docstring); 0 at q = 0. Units: velocity x length^2 and length^2/time."""
    from . import _plane_fourier_slip as _gen
    from .reflection import _stf2, _stf3

    if mode not in _RANK:
        raise ValueError(f"mode must be one of {sorted(_RANK)}, got {mode!r}")
    t = np.asarray(tensor, float)
    if t.shape != (3,) * _RANK[mode]:
        raise ValueError(f"tensor of mode {mode} must have shape {(3,) * _RANK[mode]}, got {t.shape}")
    t = {1: lambda a: a, 2: _stf2, 3: _stf3}[_RANK[mode]](t)
    q = np.asarray(q, float)
    if q.shape[-1] not in (2, 3):
        raise ValueError(f"q must have a last axis of length 2 or 3, got shape {q.shape}")
    qx, qy = q[..., 0], q[..., 1]
    qq = np.sqrt(qx**2 + qy**2)
    nz = qq > 0
    s = np.where(nz, qq, 1.0)
    E = np.where(nz, np.exp(-2 * float(height) * s), 0.0)
    V = np.zeros(q.shape[:-1] + (2,), complex)
    W = np.zeros(q.shape[:-1], complex)
    for w, part in ((w_wall, "wall"), (w_fs, "fs")):
        if w:
            vx, vy, wz = getattr(_gen, f"image_{mode}_{part}")(qx, qy, s, float(height), float(b), t)
            V[..., 0] += w * E * vx
            V[..., 1] += w * E * vy
            W += w * E * wz
    return V, W


# ------------------------------------------------------------------------------------------ generator (sympy)
def _free_flow_fourier(kind, T, sp, syms):
    """Free-sphere flow ``u0`` (3) and pressure ``p0`` of :func:`particles.greens.reflection._terms` as 2D
    transforms at the vertical offset Z < 0 (symbols ``qx, qy, q, Z, b, eta``)."""
    qx, qy, q, Z, b, eta = syms
    R3 = range(3)

    def dq(f, v):  # d/dq_v with q = |(qx, qy)|
        return sp.diff(f, v) + (v / q) * sp.diff(f, q)

    def Dn(J):
        f = 2 * sp.pi * sp.exp(q * Z) / q  # Int d^2x e^{-i q.x}/r, Z < 0
        for j in J:
            f = [sp.I * qx * f, sp.I * qy * f, sp.diff(f, Z)][j]
        return f

    def xmul(a, f):
        return [sp.I * dq(f, qx), sp.I * dq(f, qy), Z * f][a]

    def r2mul(f):
        return -dq(dq(f, qx), qx) - dq(dq(f, qy), qy) + Z**2 * f

    eps = sp.LeviCivita
    u, p = [0, 0, 0], 0
    if kind == "2s":
        ed = sum(T[i, j] * Dn((i, j)) for i in R3 for j in R3)
        for a in R3:
            u[a] = (b**4 / 6) * sum(T[i, j] * Dn((a, i, j)) for i in R3 for j in R3) + (5 * b**2 / 6) * xmul(a, ed)
        p = (5 * eta * b**2 / 3) * ed
    elif kind == "3t":
        u = [(b**3 / 45) * sum(T[i] * Dn((a, i)) for i in R3) for a in R3]
    elif kind == "3a":
        u = [-(b**3 / 27) * sum(eps(a, i, j) * T[j, k] * Dn((i, k)) for i in R3 for j in R3 for k in R3) for a in R3]
    elif kind == "3s":
        def sddd(J):
            return sum(T[i, j, k] * Dn(tuple(J) + (i, j, k)) for i in R3 for j in R3 for k in R3)
        s0 = sddd(())
        for a in R3:
            sa = sddd((a,))
            u[a] = (-(5 * b**5 / 48) / 15 * sa + (35 * b**3 / 24) / 450 * r2mul(sa)
                    - (35 * b**3 / 24) * sp.Rational(4, 15) / 15 * xmul(a, s0))
        p = -sp.Rational(35, 24) * eta * b**3 / 15 * s0
    elif kind == "4a":
        u = [(b**4 / 900) * sum(eps(a, i, j) * T[j, k, m] * Dn((i, k, m))
                                for i in R3 for j in R3 for k in R3 for m in R3) for a in R3]
    return u, p


def _generate() -> str:
    """Source of :mod:`particles.greens._plane_fourier_slip` (module docstring; needs sympy)."""
    import itertools

    import sympy as sp

    qx, qy = sp.symbols("qx qy", real=True)
    q, h, b, eta, z = sp.symbols("q h b eta z", positive=True)
    Z = sp.Symbol("Z", negative=True)
    lines = ['"""Generated by ``python -m particles.greens.plane_fourier`` (:func:`particles.greens.plane_fourier._generate`):',
             "image propulsion of the slip modes in the in-plane Fourier domain, both spheres at height h; each function",
             "returns ``(V_x, V_y, Omega_z)`` divided by ``e^{-2 h q}``; T symmetric trace-free. Do not edit.\"\"\"", "",
             "import math  # noqa: F401", ""]
    for kind in ("2s", "3t", "3a", "3s", "4a"):
        r = _RANK[kind]
        idx = list(itertools.product(range(3), repeat=r))
        T = sp.Array([sp.Symbol("T[" + ", ".join(map(str, sorted(i))) + "]") for i in idx], (3,) * r)
        u0, p0 = _free_flow_fourier(kind, T, sp, (qx, qy, q, Z, b, eta))
        for part in ("wall", "fs"):
            M = [1, 1, -1]
            sub = {Z: -z - h}
            if part == "fs":
                w = [M[a] * u0[a].subs(sub) for a in range(3)]
            else:
                guz = [sp.I * qx * u0[2], sp.I * qy * u0[2], sp.diff(u0[2], Z)]
                gp = [sp.I * qx * p0, sp.I * qy * p0, sp.diff(p0, Z)]
                w = [(-u0[a] + 2 * z * M[a] * guz[a] + (z**2 / eta) * M[a] * gp[a]).subs(sub) for a in range(3)]
            out = [(w[a] + b**2 / 6 * (sp.diff(w[a], z, 2) - q**2 * w[a])).subs(z, h) for a in range(2)]
            out.append((sp.Rational(1, 2) * (sp.I * qx * w[1] - sp.I * qy * w[0])).subs(z, h))
            ex = []
            for e in out:
                e = sp.expand(sp.powsimp(sp.expand(e * sp.exp(2 * h * q))))
                if e.has(sp.exp) or eta in e.free_symbols:
                    raise RuntimeError(f"{kind} {part}: not a polynomial times e^(-2hq) free of eta")
                ts = sorted({x for x in e.free_symbols if x.name.startswith("T")}, key=lambda x: x.name)
                ex.append(sum(sp.collect(sp.expand(e.coeff(t)), [q, h, b]) * t for t in ts) if ts else e)
            red, fin = sp.cse(ex, optimizations="basic")
            lines += ["", f"def image_{kind}_{part}(qx, qy, q, h, b, T):"]
            lines += [f"    {a} = {sp.pycode(v)}" for a, v in red]
            lines += ["    return (" + ", ".join(sp.pycode(f) if f != 0 else "0 * q" for f in fin) + ")"]
    return "\n".join(lines) + "\n"


def _regenerate(path=None) -> bool:
    """Rewrite :mod:`particles.greens._plane_fourier_slip`; True if it changed."""
    import pathlib

    path = pathlib.Path(path or pathlib.Path(__file__).with_name("_plane_fourier_slip.py"))
    new = _generate()
    old = path.read_text() if path.exists() else None
    if new != old:
        path.write_text(new)
    return new != old


if __name__ == "__main__":
    print("regenerated" if _regenerate() else "up to date")
