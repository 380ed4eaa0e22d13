"""Positively split Ewald sums of the RPY mobility in a periodic box (the numerics of :mod:`particles.periodic`).

The periodic grand mobility is the Fourier sum over the reciprocal lattice ``k = 2 pi (n_x/L_x, n_y/L_y, n_z/L_z)``
without ``k = 0`` (zero mean flow),

.. math::  \\mu_{ij} = \\frac1V \\sum_{k \\ne 0} \\hat\\mu(k)\\, e^{i k\\cdot(R_i - R_j)},\\qquad
           \\hat\\mu^{TT} = \\frac{s^2}{\\eta k^2}(I - \\hat k\\hat k),\\quad
           \\hat\\mu^{RT}_{\\alpha\\beta} = \\hat\\mu^{TR}_{\\alpha\\beta}
              = \\frac{i\\, s\\, f}{2 \\eta k^2}\\,\\epsilon_{\\alpha\\gamma\\beta} k_\\gamma,\\quad
           \\hat\\mu^{RR} = \\frac{f^2}{4\\eta}(I - \\hat k\\hat k),

``s = sin(kb)/(kb)`` (translational Faxen: surface average) and ``f = 3 j_1(kb)/(kb)`` (rotational: volume average):
the transforms of the RPY tensors with their overlap forms (Wajnryb et al. 2013), whose inverse transforms are
:func:`particles.greens.unbounded.mu_tt` etc. The sum converges slowly; Hasimoto's split
``H(k) = (1 + k^2/(4 xi^2)) exp(-k^2/(4 xi^2))`` (``0 < H <= 1``) writes it as a wave-space part with ``H mu^``
and a real-space part with ``(1 - H) mu^``, both positive semi-definite (Fiore, Balboa Usabiaga, Donev & Swan,
JCP 146, 124116 (2017)). The real-space part is a lattice sum of the short-ranged
``mu_r(x) = mu_RPY(x) - w(x)``, where ``w`` is the unbounded inverse transform of ``H mu^``; with the angular
averages ``<e^{ik.x}> = j_0(kx)``, ``<k^_a k^_b e^{ik.x}> = (j_1/x) delta_ab - j_2 x^_a x^_b`` each ``w`` is a
radial integral (:func:`wave_radial`):

* TT: ``w = A I + B x^x^``, ``A = (1/(2 pi^2 eta)) Int s^2 H (j_0 - j_1/(kx)) dk``, ``B = (1/(2 pi^2 eta)) Int s^2 H j_2 dk``;
* RT, TR: ``w = C eps.x^`` (``w F = C F x x^``), ``C = (1/(4 pi^2 eta)) Int k s f H j_1 dk``;
* RR: ``A_R I + B_R x^x^`` with ``k^2 f^2/4`` in place of ``s^2``.

Both the dense reference (:func:`dense_mobility`: explicit sums over images and wave vectors, the radial integrals
by composite Gauss-Legendre to round-off) and the fast action of :mod:`particles.periodic` (spectral Ewald:
Gaussian spreading to a grid, FFT, the wave-space multiplier, back-interpolation; the real-space part on a
neighbour list from tabulated ``w``) are built on these functions.
"""

from __future__ import annotations

import numpy as np
from .greens import unbounded as _g

__all__ = ["split_factor", "wave_radial", "real_radial", "dense_mobility", "lattice_vectors", "image_shifts"]

#: log(1/eps) of the wave-space integrals' upper limit: H(k) < 1e-19 beyond k = K_FACTOR xi
K_FACTOR = 14.0


def split_factor(k2, xi):
    """Hasimoto's ``H = (1 + k^2/(4 xi^2)) exp(-k^2/(4 xi^2))`` at squared wave numbers ``k2``."""
    u = np.asarray(k2, float) / (4 * xi * xi)
    return (1 + u) * np.exp(-u)


def _form_factors(k, b):
    """``s = sin(kb)/(kb)``, ``f = 3 j_1(kb)/(kb)`` at ``k`` (..., >= 0)."""
    x = np.asarray(k, float) * b
    small = x < 1e-3
    xs = np.where(small, 1.0, x)
    s = np.where(small, 1 - x * x / 6, np.sin(xs) / xs)
    f = np.where(small, 1 - x * x / 10, 3 * (np.sin(xs) - xs * np.cos(xs)) / xs**3)
    return s, f


def _spherical_j012(x):
    """Spherical Bessel ``j_0, j_1, j_2`` at ``x >= 0`` (closed forms; the series ``x^n sum_k (-x^2/2)^k /
    (k! (2n + 2k + 1)!!)`` below x = 1, free of the closed forms' cancellation)."""
    x = np.asarray(x, float)
    small = x < 1.0
    xs = np.where(small, 1.0, x)
    sn, cs = np.sin(xs), np.cos(xs)
    j0 = sn / xs
    j1 = sn / xs**2 - cs / xs
    j2 = (3 / xs**2 - 1) * sn / xs - 3 * cs / xs**2
    if np.any(small):
        u = -0.5 * x * x
        out = []
        for n in range(3):
            term = np.ones_like(x) / float(np.prod(np.arange(1, 2 * n + 2, 2)))
            acc = term.copy()
            for k in range(1, 10):
                term = term * u / (k * (2 * n + 2 * k + 1))
                acc = acc + term
            out.append(acc * x**n)
        j0, j1, j2 = (np.where(small, o, j) for o, j in zip(out, (j0, j1, j2)))
    return j0, j1, j2


def _nodes(r_max, b, xi):
    """Composite Gauss-Legendre nodes and weights on ``[0, K_FACTOR xi]``: 16 per panel, each panel spanning at most
    1.5 rad of ``k r_max`` and of ``2 k b``."""
    k_max = K_FACTOR * xi
    width = 1.5 / max(float(r_max), 2.0 * b, 1.5 / xi)
    panels = max(4, int(np.ceil(k_max / width)))
    t, w = np.polynomial.legendre.leggauss(16)
    edges = np.linspace(0.0, k_max, panels + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    return (mid[:, None] + half[:, None] * t).ravel(), (half[:, None] * w).ravel()


def wave_radial(r, b, eta, xi, chunk: int = 256):
    """The wave-space part's unbounded inverse transforms at distances ``r`` (P,) >= 0 (module docstring):
    ``(A, B, C, A_R, B_R)``, each (P,), by composite Gauss-Legendre (round-off accurate)."""
    r = np.asarray(r, float).ravel()
    k, w = _nodes(r.max(initial=0.0), b, xi)
    s, f = _form_factors(k, b)
    h = split_factor(k * k, xi)
    gt = w * s * s * h / (2 * np.pi**2 * eta)
    gc = w * k * s * f * h / (4 * np.pi**2 * eta)
    gr = w * k * k * f * f * h / (8 * np.pi**2 * eta)
    out = np.zeros((5, r.size))
    for lo in range(0, r.size, chunk):
        rr = r[lo:lo + chunk]
        x = np.outer(rr, k)
        zero = rr == 0
        xs = np.where(x > 0, x, 1.0)
        j0, j1, j2 = _spherical_j012(xs)
        iso = np.where(x > 0, j0 - j1 / xs, 2.0 / 3.0)
        j1 = np.where(x > 0, j1, 0.0)
        j2 = np.where(x > 0, j2, 0.0)
        out[0, lo:lo + chunk] = iso @ gt
        out[1, lo:lo + chunk] = j2 @ gt
        out[2, lo:lo + chunk] = j1 @ gc
        out[3, lo:lo + chunk] = iso @ gr
        out[4, lo:lo + chunk] = j2 @ gr
        out[1:3, lo:lo + chunk][:, zero] = 0.0
        out[4, lo:lo + chunk][zero] = 0.0
    return tuple(out)


def _rpy_radial(r, b, eta):
    """The RPY pair mobilities with their overlap forms as radial functions ``(A, B, C, A_R, B_R)`` at r > 0 (the
    same decomposition as :func:`wave_radial`), read off :mod:`particles.greens.unbounded` on the z axis."""
    r = np.asarray(r, float).ravel()
    x = np.zeros((r.size, 3))
    x[:, 2] = r
    tt, rt, rr = _g.mu_tt(x, b, eta), _g.mu_rt(x, b, eta), _g.mu_rr(x, b, eta)
    # on the z axis: A = M_xx, A + B = M_zz; RT: (M F)_a = C (F x z^)_a, so M_xy = C (F = y: y x z = x)
    return tt[:, 0, 0], tt[:, 2, 2] - tt[:, 0, 0], rt[:, 0, 1], rr[:, 0, 0], rr[:, 2, 2] - rr[:, 0, 0]


def real_radial(r, b, eta, xi):
    """The real-space part ``mu_RPY - w`` as radial functions ``(A, B, C, A_R, B_R)`` at r > 0 (P,) each."""
    r = np.asarray(r, float).ravel()
    if np.any(r <= 0):
        raise ValueError("real_radial takes r > 0 (the self term is mu_0 - w(0))")
    rpy = _rpy_radial(r, b, eta)
    wave = wave_radial(r, b, eta, xi)
    return tuple(a - c for a, c in zip(rpy, wave))


def self_real(b, eta, xi):
    """Real-space self term ``(mu_T - A(0), mu_R - A_R(0))`` (the sphere's own ``mu_r`` at x = 0)."""
    a = wave_radial(np.zeros(1), b, eta, xi)
    return 1 / (6 * np.pi * eta * b) - a[0][0], 1 / (8 * np.pi * eta * b**3) - a[3][0]


def _tensors(x, coef):
    """Assemble (P, 6, 6) pair blocks ``[[TT, TR], [RT, RR]]`` from offsets x (P, 3) and radial functions."""
    r = np.linalg.norm(x, axis=1)
    n = x / r[:, None]
    nn = n[:, :, None] * n[:, None, :]
    eye = np.eye(3)
    a, bb, c, ar, br = coef
    out = np.zeros((x.shape[0], 6, 6))
    out[:, :3, :3] = a[:, None, None] * eye + bb[:, None, None] * nn
    cross = np.zeros((x.shape[0], 3, 3))  # (M F) = C F x n: M = -C [n]_x
    cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = n[:, 2], -n[:, 1], n[:, 0]
    cross = cross - np.transpose(cross, (0, 2, 1))
    out[:, :3, 3:] = out[:, 3:, :3] = c[:, None, None] * cross
    out[:, 3:, 3:] = ar[:, None, None] * eye + br[:, None, None] * nn
    return out


def image_shifts(box, r_cut):
    """Lattice vectors ``n L`` (S, 3) with ``|n L| < r_cut + |L|`` (every image within r_cut of any offset in the
    box is reached from the minimum image)."""
    box = np.asarray(box, float)
    reach = r_cut + np.linalg.norm(box)
    m = np.ceil(reach / box).astype(int)
    grid = np.stack(np.meshgrid(*[np.arange(-q, q + 1) for q in m], indexing="ij"), -1).reshape(-1, 3)
    sh = grid * box
    return sh[np.linalg.norm(sh, axis=1) < reach]


def lattice_vectors(box, k_cut):
    """Reciprocal lattice vectors (K, 3) with ``0 < |k| <= k_cut``, one of each pair ``+-k`` (the half space)."""
    box = np.asarray(box, float)
    m = np.floor(k_cut * box / (2 * np.pi)).astype(int)
    grid = np.stack(np.meshgrid(*[np.arange(-q, q + 1) for q in m], indexing="ij"), -1).reshape(-1, 3)
    half = (grid[:, 0] > 0) | ((grid[:, 0] == 0) & (grid[:, 1] > 0)) | \
        ((grid[:, 0] == 0) & (grid[:, 1] == 0) & (grid[:, 2] > 0))
    k = grid[half] * (2 * np.pi / box)
    return k[np.einsum("ka,ka->k", k, k) <= k_cut * k_cut]


def _dense_cutoffs(b, box, xi, tol):
    """``(xi, r_cut, k_cut)`` of the dense sums: xi default ``6/min(L)``, real space to
    ``2b + (sqrt(log(1/tol)) + 2)/xi``, wave vectors to ``H(k) < tol``."""
    if xi is None:
        xi = 6.0 / box.min()
    ln = np.log(1 / tol)
    return xi, 2 * b + (np.sqrt(ln) + 2.0) / xi, 2 * xi * np.sqrt(ln + 2 * np.log(ln))


def dense_mobility(pos, b, eta, box, xi=None, tol: float = 1e-14):
    """Grand mobility (6N, 6N) of spheres at ``pos`` (N, 3) in the periodic ``box`` by explicit Ewald sums (the slow
    reference, O(N^2) with every image and wave vector): ``xi`` the splitting parameter (default ``6/min(L)``);
    real-space images to ``|x| < 2b + (sqrt(log(1/tol)) + 2)/xi`` (the real-space part decays as
    ``exp(-xi^2 (r - 2b)^2)``: the form factors ``s, f`` have real-space support 2b), wave vectors to
    ``H(k) < tol``."""
    pos = np.asarray(pos, float)
    box = np.asarray(box, float)
    n = pos.shape[0]
    xi, r_cut, k_cut = _dense_cutoffs(b, box, xi, tol)
    # ---- real space: every image within r_cut
    d = pos[:, None, :] - pos[None, :, :]
    d = d - box * np.round(d / box)
    shifts = image_shifts(box, r_cut)
    x = d[:, :, None, :] + shifts[None, None, :, :]
    r = np.linalg.norm(x, axis=-1)
    use = (r < r_cut) & (r > 0)
    ii, jj, ss = np.nonzero(use)
    blocks = _tensors(x[ii, jj, ss], real_radial(r[ii, jj, ss], b, eta, xi))
    m6 = np.zeros((n, n, 6, 6))
    np.add.at(m6, (ii, jj), blocks)
    st, sr = self_real(b, eta, xi)
    idx = np.arange(n)
    m6[idx, idx, :3, :3] += st * np.eye(3)
    m6[idx, idx, 3:, 3:] += sr * np.eye(3)
    # ---- wave space: half space of k, the pair (k, -k) as cos / sin
    k = lattice_vectors(box, k_cut)
    k2 = np.einsum("ka,ka->k", k, k)
    kk = np.sqrt(k2)
    s, f = _form_factors(kk, b)
    h = split_factor(k2, xi) * (2.0 / np.prod(box))  # 2: the -k partner
    khat = k / kk[:, None]
    proj = np.eye(3) - khat[:, :, None] * khat[:, None, :]
    tt = (s * s * h / (eta * k2))[:, None, None] * proj
    rr = (f * f * h / (4 * eta))[:, None, None] * proj
    q = (s * f * h / (2 * eta * k2))  # RT = i q eps_{a g b} k_g
    phase = pos @ k.T  # (N, K)
    c, sn = np.cos(phase), np.sin(phase)
    for a in range(3):
        for bb in range(3):
            m6[:, :, a, bb] += (c * tt[:, a, bb]) @ c.T + (sn * tt[:, a, bb]) @ sn.T
            m6[:, :, 3 + a, 3 + bb] += (c * rr[:, a, bb]) @ c.T + (sn * rr[:, a, bb]) @ sn.T
    eps = np.zeros((3, 3, 3))
    eps[0, 1, 2] = eps[1, 2, 0] = eps[2, 0, 1] = 1
    eps[0, 2, 1] = eps[2, 1, 0] = eps[1, 0, 2] = -1
    qk = q[:, None, None] * np.einsum("agb,kg->kab", eps, k)  # real; RT(k) = i qk
    for a in range(3):
        for bb in range(3):
            # Re[i qk e^{ik.(Ri-Rj)}] = -qk sin(k.Ri - k.Rj) = -qk (s_i c_j - c_i s_j)
            blk = -((sn * qk[:, a, bb]) @ c.T - (c * qk[:, a, bb]) @ sn.T)
            m6[:, :, 3 + a, bb] += blk
            m6[:, :, a, 3 + bb] += blk
    out = np.zeros((6 * n, 6 * n))
    for a in range(2):
        for bb in range(2):
            out[3 * n * a:3 * n * (a + 1), 3 * n * bb:3 * n * (bb + 1)] = \
                m6[:, :, 3 * a:3 * a + 3, 3 * bb:3 * bb + 3].transpose(0, 2, 1, 3).reshape(3 * n, 3 * n)
    return out


def _radial_derivative(r, b, eta, xi, h):
    """d/dr of :func:`real_radial` at r > 0 (5, P): 5-point central differences with step h, one-sided 5-point
    stencils where the central one would cross the RPY kink at r = 2b or reach r <= 0."""
    r = np.asarray(r, float).ravel()
    out = np.zeros((5, r.size))
    kind = np.where((np.abs(r - 2 * b) < 2 * h) | (r < 2 * h), np.where(r >= 2 * b, 1, -1), 0)
    kind = np.where((r < 2 * h) & (r < 2 * b), 1, kind)  # near r = 0: forward, away from the origin
    central = np.array([1.0, -8.0, 0.0, 8.0, -1.0]) / (12 * h)
    forward = np.array([-25.0, 48.0, -36.0, 16.0, -3.0]) / (12 * h)
    for k, (offsets, weights) in ((0, (np.arange(-2, 3), central)), (1, (np.arange(5), forward)),
                                  (-1, (-np.arange(5), -forward))):
        sel = kind == k
        if not np.any(sel):
            continue
        pts = r[sel][None, :] + h * offsets[:, None]
        vals = np.array(real_radial(pts.ravel(), b, eta, xi)).reshape(5, len(offsets), -1)
        out[:, sel] = np.einsum("fkp,k->fp", vals, weights)
    return out


def dense_inplane_divergence(pos, b, eta, box, normal, xi=None, tol: float = 1e-14):
    """In-plane Ito drift per unit kT (6N,) of the periodic mobility (explicit Ewald sums as :func:`dense_mobility`):
    ``d_i = -sum_{j != i} P_bc d_c mu_{ab}(R_i - R_j)`` over the translational columns b, ``P = I - n n``,
    translational rows projected on the plane, rotational rows on n. Real space: with ``mu^TT = A I + B x^x^``,
    ``P_bc d_c mu_ab = A' (P x^)_a + B' x^_a (x^.P x^) + (B/r)[(P x^)_a + x^_a (2 - 2 x^.P x^)]`` and
    ``mu^RT = C eps.x^``: ``(C' - C/r) ((P x^) x x^)_a``; wave space: ``d_c -> i k_c``."""
    pos = np.asarray(pos, float)
    box = np.asarray(box, float)
    nrm = np.asarray(normal, float) / np.linalg.norm(normal)
    proj = np.eye(3) - np.outer(nrm, nrm)
    n = pos.shape[0]
    xi, r_cut, k_cut = _dense_cutoffs(b, box, xi, tol)
    trans, rot = np.zeros((n, 3)), np.zeros((n, 3))
    d = pos[:, None, :] - pos[None, :, :]
    d = d - box * np.round(d / box)
    shifts = image_shifts(box, r_cut)
    x = d[:, :, None, :] + shifts[None, None, :, :]
    r = np.linalg.norm(x, axis=-1)
    off = ~np.eye(n, dtype=bool)[:, :, None]
    ii, jj, ss = np.nonzero((r < r_cut) & off)
    if ii.size:
        rr = r[ii, jj, ss]
        u = x[ii, jj, ss] / rr[:, None]
        a, bb, c, _, _ = real_radial(rr, b, eta, xi)
        da, dbb, dc, _, _ = _radial_derivative(rr, b, eta, xi, 1e-3 * b)
        pu = u @ proj
        upu = np.einsum("pa,pa->p", u, pu)
        t_tt = da[:, None] * pu + (dbb * upu)[:, None] * u + (bb / rr)[:, None] * (pu + (2 - 2 * upu)[:, None] * u)
        t_rt = (dc - c / rr)[:, None] * np.cross(pu, u)
        np.add.at(trans, ii, -t_tt)
        np.add.at(rot, ii, -t_rt)
    k = lattice_vectors(box, k_cut)
    k2 = np.einsum("ka,ka->k", k, k)
    kk = np.sqrt(k2)
    s, f = _form_factors(kk, b)
    h = split_factor(k2, xi) * (2.0 / np.prod(box))
    pk = k @ proj
    khat = k / kk[:, None]
    mpk = (s * s * h / (eta * k2))[:, None] * (pk - khat * np.einsum("ka,ka->k", khat, pk)[:, None])  # M^TT P k
    q = s * f * h / (2 * eta * k2)
    kpk = q[:, None] * np.cross(k, pk)
    phase = pos @ k.T
    c_, s_ = np.cos(phase), np.sin(phase)
    # sin(k.(Ri - Rj)) = s_i c_j - c_i s_j ; cos = c_i c_j + s_i s_j; sums over j != i: subtract j = i
    cj, sj = c_.sum(0), s_.sum(0)
    sin_sum = s_ * cj - c_ * sj  # (N, K): sum_j sin(k.(Ri - Rj)), the j = i term is 0
    cos_sum = c_ * cj + s_ * sj - 1.0  # minus the j = i term cos 0 = 1
    trans += sin_sum @ mpk
    rot += cos_sum @ kpk
    trans = trans @ proj
    rot = np.outer(rot @ nrm, nrm)
    return np.concatenate([trans.ravel(), rot.ravel()])
