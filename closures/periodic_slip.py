"""Fourier transforms of the slip (propulsion) pair kernels of spheres, all active modes (2s, 3t, 3a, 3s, 4a),
translational and rotational, for periodic boxes (3D) and periodic monolayers (quasi-2D), in the conventions of
:mod:`closures.convolution` (``K^(k) = Int K(x) e^{-i k.x} d^3x``; the caller drops k = 0). Checks and measured
accuracies: ``tests/closures/test_periodic_slip.py``.

**Derivative basis.** For ``r > 0`` every kernel of :func:`particles.greens.unbounded.propulsion_t` /
``propulsion_r`` is a sum of constant tensors contracted with derivatives of the harmonic ``1/r`` ("h") or the
biharmonic ``r`` ("b"),

.. math::  \\pi_a(x) = \\sum_t c_t\\, C^{(t)}_{a i_1 \\dots i_n}\\, \\partial_{i_1} \\cdots \\partial_{i_n} f_t(r),
           \\qquad f_h = 1/r,\\quad f_b = r,

(coefficients in :func:`slip_derivative_terms`; with ``phi = E:xx/r^5``, ``psi = S:xxx/r^7``:
``E:dd(1/r) = 3 phi``, ``S:ddd(1/r) = -15 psi``, ``x phi = [E_bc d_a d_b d_c r - 2 E_ac d_c(1/r)]/3``,
``x psi = [3 S_abc d_b d_c(1/r) - S_bcd d_a d_b d_c d_d r]/15``, ``x x (E.x)/r^5 = eps_abc E_cd d_b d_d(1/r)/3``,
``x x (S:xx)/r^7 = -eps_abc S_cde d_b d_d d_e(1/r)/15``). Fourier transform ``K^(k) = Int K(x) e^{-i k.x} d^3x``:
``d_a -> i k_a``, ``1/r -> 4 pi/k^2``, ``r -> -8 pi/k^4``.

**Regularisation, exact for r > 2b.** Each h-term is multiplied by ``gh(k)`` and each b-term by ``gb(k)``, the
transforms of radial densities supported in ``r <= a = 2b``. The convolution ``g * f`` of a normalised radial density
with a harmonic f is f outside the support (mean-value property); for a biharmonic f it is
``f + (<r^2>_g/6) lap f``, so gb must also have zero second moment, i.e. ``gb(k) = 1 + O(k^4)``. We use the
polynomial bumps ``G_m(s) ~ (1 - s^2)^m`` (``s = r/a``), transform ``g_m(x) = (2m+3)!! j_{m+1}(x)/x^{m+1}``
(``x = k a``, ``j_n`` spherical Bessel), with ``gh = g_4`` and ``gb = -(13/2) g_4 + (15/2) g_5``. They decay as
``x^-6``, so even the fourth-derivative terms (3s, 4a) give kernels that are C^1 everywhere and integrable quasi-2D
transforms. (Two surface/ball averages, ``sinc^2`` and ``((5 j - 3 sinc)/2)^2``, are also exact for r > 2b but decay
only as ``x^-2``: the 3s/4a transforms then grow like k^0 and the kernels are singular at r = 0, ~r^-3.)

**Monolayer.** The quasi-2D transform ``(1/2 pi) Int dk_z K^(q, k_z)`` equals the 2D transform of the in-plane
restriction ``K(x, y, 0)`` (Fourier slice theorem). Expanding ``C:k^n`` in powers of ``k_z`` and
``k_z^2 = k^2 - q^2`` reduces every term to the radial moments ``N^(e)(q) = (1/2 pi) Int dk_z g(k) k^{2e}``, which
are order-0 Hankel transforms of compactly supported polynomials (the exterior parts ``1/r`` and ``r`` are done
analytically: ``N^(-1) = 1/(2q) + ...``, ``N^(-2) = 1/(4 q^3) + ...``), evaluated by Gauss-Legendre on ``[0, a]``.
For p in the plane, 3a and 4a give no in-plane velocity and no ``W_z`` in the plane (mirror symmetry z -> -z).
The 3s quasi-2D kernel has a finite, direction-independent limit ``U^(q -> 0) = (539 pi/10240) b^2 V3s p``
(0.1654 b^2 V3s p, from the regularised ``S_acd d_c d_d(1/r)`` with ``c = d = z``: it depends on the profile inside
2b); the q = 0 convention (zero at q = 0) therefore subtracts a uniform ``U^(0+) M/L^2`` (M the number of particles
in the cell), the one slowly (L^-2) converging image term of the monolayer.
"""

from __future__ import annotations

import itertools
from functools import lru_cache
from math import comb

import numpy as np
from scipy import special

from particles.harmonics import levi_civita
from particles.modes import SlipModes

__all__ = [
    "SLIP_KEYS",
    "BUMP_ORDER",
    "slip_derivative_terms",
    "regulariser",
    "bump_profiles",
    "slip_fourier_3d",
    "slip_fourier_monolayer",
    "monolayer_slip_harmonics_fourier",
    "image_slip_harmonics_fourier",
]

#: uniaxial slip amplitudes with pair flows (same keys as :data:`closures.pair.SLIP_KEYS`)
SLIP_KEYS = ("V2s", "V3t", "V3a", "V3s", "V4a")
_MODE = {"V2s": "2s", "V3t": "3t", "V3a": "3a", "V3s": "3s", "V4a": "4a"}
#: exponent m of the harmonic regulariser ``(1 - s^2)^m`` (the biharmonic one mixes m and m + 1)
BUMP_ORDER = 4
_CHUNK = 1 << 15


def _check_slip(slip):
    slip = dict(slip or {})
    bad = set(slip) - set(SLIP_KEYS)
    if bad:
        raise ValueError(f"unknown slip amplitudes {sorted(bad)}; valid: {list(SLIP_KEYS)} "
                         "(1s and 2a slip make no flow)")
    out = {}
    for key, val in slip.items():
        v = float(val)
        if not np.isfinite(v):
            raise ValueError(f"slip amplitude {key} must be finite, got {val!r}")
        if v != 0.0:
            out[key] = v
    return out


# ------------------------------------------------------------------------------------------ derivative basis
def slip_derivative_terms(p, slip, b) -> dict:
    """Derivative-basis form of ``sum_modes propulsion_t`` and ``propulsion_r`` (module docstring).

    Args:
        p ((3,)): orientation of the source sphere (normalised here). slip: amplitudes, keys of :data:`SLIP_KEYS`.
        b: sphere radius.

    Returns:
        ``{(out, kind, n): C}`` with ``out`` in ``'t', 'r'`` (velocity, angular velocity), ``kind`` in ``'h'``
        (derivatives of ``1/r``) or ``'b'`` (of ``r``), and ``C`` (3,) + (3,) * n real, the coefficient folded in:
        ``pi_a(x) = sum C_{a i1..in} d_i1 .. d_in f_kind(r)`` for r > 0. Per mode (``T`` its tensor,
        ``SlipModes.uniaxial(p, **slip).full(mode)``):

        * 2s (E): t: ``(4/9) b^4 d_a E:dd(1/r) + (5/6) b^2 d_a E:dd r - (5/3) b^2 E_ac d_c(1/r)``;
          r: ``-(5/6) b^2 eps_abc E_cd d_b d_d (1/r)``;
        * 3t (V): t: ``(b^3/45) V_c d_a d_c (1/r)``;
        * 3a (A): t: ``-(b^3/27) eps_abc A_cd d_b d_d (1/r)``; r: ``-(b^3/54) d_a A:dd(1/r)``;
        * 3s (S): t: ``-(5 b^5/216) d_a S:ddd(1/r) + (7 b^3/72) S_acd d_c d_d(1/r) - (7 b^3/144) d_a S:ddd r``;
          r: ``(7 b^3/144) eps_abc S_cde d_b d_d d_e (1/r)``;
        * 4a (B): t: ``(b^4/900) eps_abc B_cde d_b d_d d_e (1/r)``; r: ``(b^4/1800) d_a B:ddd(1/r)``.
    """
    slip = _check_slip(slip)
    b = float(b)
    if not (np.isfinite(b) and b > 0):
        raise ValueError(f"radius b must be a positive finite number, got {b!r}")
    p = np.asarray(p, float).reshape(3)
    eps = levi_civita()
    eye = np.eye(3)
    out: dict = {}

    def add(o, kind, coef, c):
        key = (o, kind, c.ndim - 1)
        out[key] = out.get(key, 0.0) + coef * c

    if not slip:
        return out
    modes = SlipModes.uniaxial(p[None, :], **slip)
    for key in slip:
        mode = _MODE[key]
        t = modes.full(mode)[0]
        if mode == "2s":
            grad = np.einsum("ai,jk->aijk", eye, t)
            add("t", "h", 4 * b**4 / 9, grad)
            add("t", "b", 5 * b**2 / 6, grad)
            add("t", "h", -5 * b**2 / 3, t)
            add("r", "h", -5 * b**2 / 6, np.einsum("abc,cd->abd", eps, t))
        elif mode == "3t":
            add("t", "h", b**3 / 45, np.einsum("ai,j->aij", eye, t))
        elif mode == "3a":
            add("t", "h", -(b**3) / 27, np.einsum("abc,cd->abd", eps, t))
            add("r", "h", -(b**3) / 54, np.einsum("ai,jk->aijk", eye, t))
        elif mode == "3s":
            grad = np.einsum("ai,jkl->aijkl", eye, t)
            add("t", "h", -5 * b**5 / 216, grad)
            add("t", "h", 7 * b**3 / 72, t)
            add("t", "b", -7 * b**3 / 144, grad)
            add("r", "h", 7 * b**3 / 144, np.einsum("abc,cde->abde", eps, t))
        elif mode == "4a":
            add("t", "h", b**4 / 900, np.einsum("abc,cde->abde", eps, t))
            add("r", "h", b**4 / 1800, np.einsum("ai,jkl->aijkl", eye, t))
    return out


# ---------------------------------------------------------------------------------------------- regularisers
def _bumps(x):
    """``(g_m(x), g_{m+1}(x))``, ``g_m = (2m+3)!! j_{m+1}(x)/x^{m+1}`` (m = :data:`BUMP_ORDER`), the transforms of
    the normalised ``(1 - s^2)^m`` on the unit ball; to ~2e-16 absolute: the Taylor series
    ``j_n(x)/x^n = sum_s (-x^2/2)^s/(s! (2n+2s+1)!!)`` for x < 8, upward recurrence from ``sin x/x`` beyond."""
    m = BUMP_ORDER
    x = np.abs(np.asarray(x, float))
    shape = x.shape
    x = x.reshape(-1)
    out = np.empty((2, x.size))
    small = x < 8.0
    xs = x[small]
    for i, n in enumerate((m + 1, m + 2)):
        ser = np.zeros(xs.shape)
        term = np.ones(xs.shape)
        fac = 1.0  # (2n+1)!!/(2n+2s+1)!!
        for s in range(40):
            ser += term * fac
            fac /= 2 * n + 2 * s + 3
            term = term * (-(xs**2) / 2) / (s + 1)
        out[i][small] = ser
    xl = x[~small]
    jm, jl = np.sin(xl) / xl, (np.sin(xl) / xl - np.cos(xl)) / xl  # j_0, j_1
    for l in range(1, m + 2):
        jm, jl = jl, (2 * l + 1) / xl * jl - jm  # j_{l+1}
        if l + 1 in (m + 1, m + 2):
            n = l + 1
            out[n - m - 1][~small] = float(np.prod(np.arange(2 * n + 1, 0, -2))) * jl / xl**n
    return out.reshape((2,) + shape)


def regulariser(kind: str, k, b):
    """``gh(|k|)`` (``kind='h'``) or ``gb(|k|)`` (``'b'``), arrays like ``|k|``; ``x = 2 b |k|``:
    ``gh = g_4(x)``, ``gb = -(13/2) g_4(x) + (15/2) g_5(x)``, ``g_m = (2m+3)!! j_{m+1}(x)/x^{m+1}``."""
    if kind not in ("h", "b"):
        raise ValueError(f"kind must be 'h' or 'b', got {kind!r}")
    m = BUMP_ORDER
    g = _bumps(2.0 * float(b) * np.asarray(k, float))
    if kind == "h":
        return g[0]
    return -(2 * m + 5) / 2 * g[0] + (2 * m + 7) / 2 * g[1]


@lru_cache(maxsize=None)
def bump_profiles(kind: str):
    """Real-space profiles of the regulariser ``kind`` on the unit ball (``s = r/a``, ``a = 2b``), as
    :class:`numpy.polynomial.Polynomial` in s: ``(G, lapG, Phi, X)`` with the density ``g(r) = G(s)/a^3``,
    ``lapG = G'' + 2 G'/s`` (3D Laplacian), ``g * (1/r) = Phi(s)/a`` and ``g * r = a X(s)`` for ``s <= 1``
    (``= 1/s`` and ``s`` outside; ``X`` only for ``'b'``)."""
    P = np.polynomial.Polynomial
    m = BUMP_ORDER

    def norm_bump(mm):
        g = P([1.0, 0.0, -1.0]) ** mm
        mass = 4 * np.pi * (g * P([0, 0, 1.0])).integ()(1.0)
        return g / mass

    if kind == "h":
        G = norm_bump(m)
    elif kind == "b":
        G = -(2 * m + 5) / 2 * norm_bump(m) + (2 * m + 7) / 2 * norm_bump(m + 1)
    else:
        raise ValueError(f"kind must be 'h' or 'b', got {kind!r}")
    s = P([0, 1.0])
    p1 = (G * s**2).integ()  # Int_0^s G t^2
    p2 = (G * s).integ()
    p3 = (G * s**3).integ()
    p4 = (G * s**4).integ()
    div_s = lambda q: P(q.coef[1:])  # noqa: E731  (q(0) = 0)
    phi = 4 * np.pi * (div_s(p1) + (p2(1.0) - p2))
    x = 4 * np.pi * (s * p1 + div_s(p4) / 3 + (p3(1.0) - p3) + s**2 * (p2(1.0) - p2) / 3)
    dg = G.deriv()
    lap = G.deriv(2) + 2 * div_s(dg)
    return G, lap, phi, x


# ------------------------------------------------------------------------------------------------------- 3D
@lru_cache(maxsize=None)
def _monomials(n):
    """Sorted index tuples (combinations with replacement) of the degree-n monomials of k, and their
    multiplicities (number of distinct orderings)."""
    combos = list(itertools.combinations_with_replacement(range(3), n))
    mult = [len(set(itertools.permutations(c))) for c in combos]
    return combos, np.array(mult, float)


def _monomial_matrix(c):
    """``M`` (n_mono, 3) with ``C:k^n = sum_m M[m] k^(m)`` (monomials of :func:`_monomials`)."""
    n = c.ndim - 1
    combos, mult = _monomials(n)
    cs = _symmetrize(c)
    return np.stack([cs[(slice(None),) + idx] for idx in combos]) * mult[:, None]


def _monomial_values(k, nmax):
    """Values ``[(N, n_mono(n)) for n = 0..nmax]`` of the monomials of k (N, 3), ordered as :func:`_monomials`."""
    out = [np.ones((k.shape[0], 1))]
    for n in range(1, nmax + 1):
        prev = {c: i for i, c in enumerate(_monomials(n - 1)[0])}
        out.append(np.stack([out[-1][:, prev[c[:-1]]] * k[:, c[-1]] for c in _monomials(n)[0]], axis=1))
    return out


def _fourier_terms(terms, k, b):
    """``(u, w)`` (..., 3) complex: ``sum i^n C:k^n R_kind(k)``, ``R_h = 4 pi gh/k^2``, ``R_b = -8 pi gb/k^4``;
    0 at k = 0."""
    k = np.asarray(k, float)
    if k.shape[-1:] != (3,):
        raise ValueError(f"k must have a last axis of length 3, got shape {k.shape}")
    shape = k.shape[:-1]
    kf = k.reshape(-1, 3)
    # real and imaginary parts of u and w: (2 outputs, 2 parts, N, 3)
    acc = np.zeros((2, 2, kf.shape[0], 3))
    mats = {key: _monomial_matrix(c) for key, c in terms.items()}
    nmax = max((n for (_, _, n) in terms), default=0)
    for lo in range(0, kf.shape[0], _CHUNK):
        kc = kf[lo:lo + _CHUNK]
        k2 = np.einsum("ia,ia->i", kc, kc)
        nz = k2 > 0
        inv = np.where(nz, 1.0 / np.where(nz, k2, 1.0), 0.0)
        kk = np.sqrt(k2)
        g = _bumps(2.0 * float(b) * kk)
        m = BUMP_ORDER
        radial = {"h": 4 * np.pi * g[0] * inv,
                  "b": -8 * np.pi * (-(2 * m + 5) / 2 * g[0] + (2 * m + 7) / 2 * g[1]) * inv**2}
        mono = _monomial_values(kc, nmax)
        for (o, kind, n), mat in mats.items():
            sign = (1, 1, -1, -1)[n % 4]  # i^n = sign * (1 or i)
            acc[0 if o == "t" else 1, n % 2, lo:lo + _CHUNK] += (mono[n] @ mat) * (sign * radial[kind])[:, None]
    u = (acc[0, 0] + 1j * acc[0, 1]).reshape(shape + (3,))
    w = (acc[1, 0] + 1j * acc[1, 1]).reshape(shape + (3,))
    return u, w


def slip_fourier_3d(k, p, slip, b):
    """Fourier transforms of ``sum_modes propulsion_t`` and ``propulsion_r`` of a neighbour with orientation p.

    .. math:: \\hat\\pi_a(k) = \\sum_t c_t C^{(t)}_{a i_1..i_n} (i k_{i_1})\\cdots(i k_{i_n})\\, \\hat f_t(k),
              \\quad \\hat f_h = 4\\pi g_h(k)/k^2, \\quad \\hat f_b = -8\\pi g_b(k)/k^4,

    (terms of :func:`slip_derivative_terms`, regularisers of :func:`regulariser`). The inverse transform is
    exactly the real-space kernel for ``r > 2b``, and C^1 inside. E.g. 3t: ``-(4 pi b^3/45) gh k (k.V)/k^2``,
    2s: ``-(20 pi i b^2/3) P(k).(E.k)/k^2 - (16 pi i b^4/9) k (k.E.k)/k^2`` (before regularisation,
    ``P = I - kk/k^2``).

    Args:
        k ((..., 3)): wave vectors. p ((3,)): orientation. slip: amplitudes (:data:`SLIP_KEYS`). b: radius.

    Returns:
        ``(u_hat, w_hat)``, each (..., 3) complex: velocity and angular-velocity kernels; 0 at k = 0.
    """
    return _fourier_terms(slip_derivative_terms(p, slip, b), k, b)


# ------------------------------------------------------------------------------------------------ monolayer
def _radial_moments(qq, b, nodes=None):
    """``N[(kind, e)](q) = (1/2 pi) Int dk_z g_kind(k) k^{2e}`` for ``q = |q| > 0`` (flat array), e = -1..1 ('h'),
    -2..0 ('b'); order-0 Hankel transforms of the profiles on ``[0, a]`` by Gauss-Legendre."""
    a = 2.0 * float(b)
    qmax = float(qq.max()) if qq.size else 0.0
    n = int(nodes) if nodes is not None else int(64 + 1.2 * qmax * a)
    s, w = np.polynomial.legendre.leggauss(n)
    s, w = 0.5 * (s + 1), 0.5 * w
    j0 = special.j0(qq[:, None] * (a * s)[None, :])  # (N, n)
    out = {}
    for kind in ("h", "b"):
        G, lap, phi, x = bump_profiles(kind)
        f = np.stack([G(s) * s, lap(s) * s, phi(s) * s - 1.0, (x(s) - s) * s], axis=1) * w[:, None]
        h = j0 @ f  # (N, 4)
        out[(kind, 0)] = 2 * np.pi / a * h[:, 0]
        out[(kind, 1)] = -2 * np.pi / a**3 * h[:, 1]
        out[(kind, -1)] = 0.5 / qq + 0.5 * a * h[:, 2]
        if kind == "b":
            out[(kind, -2)] = 0.25 / qq**3 - 0.25 * a**3 * h[:, 3]
    return out


def _kz_moment(kind, j, qq, mom):
    """``(1/2 pi) Int dk_z k_z^j R_kind(k)`` (j even) with ``R_h = 4 pi gh/k^2``, ``R_b = -8 pi gb/k^4``."""
    s, pref = (1, 4 * np.pi) if kind == "h" else (2, -8 * np.pi)
    half = j // 2
    acc = 0.0
    for i in range(half + 1):
        acc = acc + comb(half, i) * (-(qq**2)) ** (half - i) * mom[(kind, i - s)]
    return pref * acc


@lru_cache(maxsize=None)
def _perms(n):
    return list(itertools.permutations(range(1, n + 1)))


def _symmetrize(c):
    n = c.ndim - 1
    perms = _perms(n)
    return sum(np.transpose(c, (0,) + p) for p in perms) / len(perms)


def _monolayer_terms(terms, q2, qq, mom):
    """In-plane velocity (N, 2) and ``W_z`` (N,) from derivative terms at in-plane q (N, 2)."""
    val = {"t": np.zeros((q2.shape[0], 3), complex), "r": np.zeros((q2.shape[0], 3), complex)}
    for (o, kind, n), c in terms.items():
        cs = _symmetrize(c)
        for j in range(0, n + 1, 2):
            cq = cs[(slice(None),) + (slice(0, 2),) * (n - j) + (2,) * j]  # (3, 2, .., 2)
            cq = np.broadcast_to(cq, (q2.shape[0],) + cq.shape)
            for _ in range(n - j):
                cq = np.einsum("N...a,Na->N...", cq, q2)
            val[o] += (1j**n * comb(n, j)) * cq * _kz_moment(kind, j, qq, mom)[:, None]
    return val["t"][:, :2], val["r"][:, 2]


def _inplane(q):
    q = np.asarray(q, float)
    if q.shape[-1] not in (2, 3):
        raise ValueError(f"q must have a last axis of length 2 or 3, got shape {q.shape}")
    q2 = q[..., :2].reshape(-1, 2)
    qq = np.sqrt(np.einsum("na,na->n", q2, q2))
    return q.shape[:-1], q2, qq


def slip_fourier_monolayer(q, theta, slip, b, nodes=None):
    """Quasi-2D transforms of the propulsion kernels of spheres in the plane z = 0, the neighbour's orientation
    ``p = (cos theta, sin theta, 0)``:

    .. math:: \\hat U_\\alpha(q) = \\frac{1}{2\\pi}\\int dk_z\\, \\hat\\pi^T_\\alpha(q, k_z), \\qquad
              \\hat W_z(q) = \\frac{1}{2\\pi}\\int dk_z\\, \\hat\\pi^R_z(q, k_z),

    the 3D transforms of :func:`slip_fourier_3d` (= the 2D transforms of the in-plane kernels ``pi(x, y, 0)``).
    Done exactly: ``C:k^n`` is expanded in ``k_z``, and the ``k_z`` moments reduce to Hankel transforms of the
    regularisers' polynomial profiles plus the point parts (module docstring). Zero at q = 0 (for 3s the limit
    q -> 0 is the finite ``(539 pi/10240) b^2 V3s p``: see the module docstring).

    Args:
        q ((..., 2) or (..., 3)): in-plane wave vectors (``q_z`` ignored). theta: orientation angle (scalar).
        slip: amplitudes (:data:`SLIP_KEYS`). b: radius.
        nodes: Gauss-Legendre nodes of the radial integrals on ``[0, 2b]`` (default ``64 + 2.4 b max|q|``).

    Returns:
        ``(u_hat (..., 2), w_hat (...))`` complex.
    """
    shape, q2, qq = _inplane(q)
    theta = float(theta)
    terms = slip_derivative_terms(np.array([np.cos(theta), np.sin(theta), 0.0]), slip, b)
    u = np.zeros((q2.shape[0], 2), complex)
    w = np.zeros(q2.shape[0], complex)
    nz = qq > 0
    if terms and nz.any():
        mom = _radial_moments(qq[nz], b, nodes)
        u[nz], w[nz] = _monolayer_terms(terms, q2[nz], qq[nz], mom)
    return u.reshape(shape + (2,)), w.reshape(shape)


def _harmonic_rows(order, nq: int = 16):
    """Trapezoid nodes ``theta_i`` (nq,) and the projection rows (1 + 2 order, nq) ``phi_h(theta_i) 2 pi/(nq N_h)``
    (``phi_h = 1, cos, sin, cos 2theta, ...``; ``N_0 = 2 pi``, ``N_h = pi``): ``a_h = sum_i row_h[i] f(theta_i)``, exact
    for trigonometric polynomials f of degree < nq - order."""
    order = int(order)
    if order < 0:
        raise ValueError(f"order must be >= 0, got {order}")
    tq = 2 * np.pi * np.arange(nq) / nq
    rows = [np.full(nq, 1.0 / nq)]
    for mm in range(1, order + 1):
        rows += [2.0 / nq * np.cos(mm * tq), 2.0 / nq * np.sin(mm * tq)]
    return tq, np.array(rows)


def monolayer_slip_harmonics_fourier(q, slip, b, order, nodes=None):
    """Orientational harmonic coefficients of the quasi-2D slip kernels (Fourier counterpart of the ``a_h`` of
    :class:`closures.pair.MonolayerPair`):

    .. math:: a_h(q) = \\frac{1}{N_h} \\int_0^{2\\pi} d\\theta\\, \\hat\\pi(q; p(\\theta))\\, \\phi_h(\\theta), \\quad
              \\phi_h = 1, \\cos\\theta, \\sin\\theta, \\cos 2\\theta, \\dots, \\sin(\\mathrm{order}\\,\\theta),

    ``N_0 = 2 pi``, ``N_h = pi`` otherwise. The kernels are linear in the derivative-term tensors, which are
    trigonometric polynomials of degree <= 3 in theta: the theta integral is done on the tensors by a 16-point
    trapezoid rule (exact), then one quasi-2D evaluation per harmonic. ``sum_h a_h phi_h(theta)`` reproduces
    :func:`slip_fourier_monolayer` when ``order >= 3`` (or >= the largest mode degree: 2s, 3a: 2, 3t: 1,
    3s, 4a: 3).

    Returns:
        ``(ut (..., 2, n_h), wz (..., n_h))`` complex, ``n_h = 1 + 2 order``.
    """
    shape, q2, qq = _inplane(q)
    tq, rows = _harmonic_rows(order)
    nh = len(rows)
    per_theta = [slip_derivative_terms(np.array([np.cos(t), np.sin(t), 0.0]), slip, b) for t in tq]
    ut = np.zeros((q2.shape[0], 2, nh), complex)
    wz = np.zeros((q2.shape[0], nh), complex)
    nz = qq > 0
    if per_theta[0] and nz.any():
        mom = _radial_moments(qq[nz], b, nodes)
        for h, row in enumerate(rows):
            terms = {key: sum(row[i] * per_theta[i][key] for i in range(len(tq))) for key in per_theta[0]}
            ut[nz, :, h], wz[nz, h] = _monolayer_terms(terms, q2[nz], qq[nz], mom)
    return ut.reshape(shape + (2, nh)), wz.reshape(shape + (nh,))


def image_slip_harmonics_fourier(q, slip, b, order, image):
    """The orientational harmonics ``a_h(q)`` of :func:`monolayer_slip_harmonics_fourier` for the image part of a
    monolayer above a plane boundary: ``image(mode, q, tensor, b) -> (V (..., 2), W_z (...))`` is the geometry's
    Fourier image propulsion (:meth:`particles.plane_monolayer.MonolayerGreens.image_slip_fourier_monolayer`).
    The image is linear in the mode tensors ``SlipModes.uniaxial(p(theta)).full(mode)``, trigonometric polynomials
    of degree <= 3 in theta: they are projected on the harmonics by a 16-point trapezoid rule (exact), then one
    image evaluation per mode and harmonic. Unlike the direct kernels the image is smooth and is not cut at r < 2b.

    Returns:
        ``(ut (..., 2, n_h), wz (..., n_h))`` complex, ``n_h = 1 + 2 order``.
    """
    slip = _check_slip(slip)
    shape, q2, _ = _inplane(q)
    tq, rows = _harmonic_rows(order)
    nh = len(rows)
    ut = np.zeros((q2.shape[0], 2, nh), complex)
    wz = np.zeros((q2.shape[0], nh), complex)
    if not slip:
        return ut.reshape(shape + (2, nh)), wz.reshape(shape + (nh,))
    p = np.stack([np.cos(tq), np.sin(tq), np.zeros(len(tq))], -1)
    modes = SlipModes.uniaxial(p, **slip)
    for key in slip:
        mode = _MODE[key]
        tensors = modes.full(mode)  # (nq, 3, ...)
        for h, row in enumerate(rows):
            t = np.tensordot(row, tensors, axes=(0, 0))
            v, w = image(mode, q2, t, b)
            ut[:, :, h] += v
            wz[:, h] += w
    return ut.reshape(shape + (2, nh)), wz.reshape(shape + (nh,))
