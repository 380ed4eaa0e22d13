"""3D active Brownian spheres on a Cartesian (x, y, z) grid with the orientation resolved by a truncated
expansion in real spherical harmonics of p.

One-body Smoluchowski equation (the L11 part of eq. `one-particle-density`), ``c(R, p, t)``, ``|p| = 1``:

.. math::
    \\partial_t c = -\\nabla_R \\cdot [(v_0 p + \\mu_T F) c - D_T \\nabla_R c]
                    - \\nabla_p \\cdot [\\dot p\\, c] + D_R \\nabla_p^2 c,\\qquad
    \\dot p = \\mu_R T \\times p,

``F = -k (R - R_0) - w \\hat z + F_0`` (trap, buoyant weight, constant force), torques
``T = T_0 p \\times \\hat z`` (bottom heaviness, ``\\dot p = \\mu_R T_0 (\\hat z - p_z p)``) plus a constant
``T_c``. ``D_T = kT mu_T``, ``D_R = kT mu_R`` from the fluid's one-body mobilities.

Galerkin truncation at order L: ``c(R, p) = sum_{l <= L, |m| <= l} c_lm(R) Y_lm(p)`` in the real orthonormal
harmonics ``Y_lm`` (no Condon-Shortley phase; ``m > 0``: cos(m phi), ``m < 0``: sin(|m| phi), so
``Y_1,1; Y_1,-1; Y_1,0 = sqrt(3/4pi) (p_x; p_y; p_z)``). Every p-operator is an exact constant matrix on the
``(L+1)^2`` coefficients (index ``l^2 + l + m``):

.. math::
    \\partial_t c_j = -\\partial_a [v_0 (A_a)_{jk} c_k + \\mu_T F_a c_j - D_T \\partial_a c_j] + B_{jk} c_k,
    \\qquad B = D_R \\Lambda + \\mu_R T_0 H - \\mu_R T_{c,a} G_a,

``A_a = <Y_j p_a Y_k>`` (symmetric, l to l +- 1), ``Lambda = diag(-l(l+1))``, ``G_a = <Y_j (p x grad_p)_a Y_k>``
(antisymmetric, within each l) and ``H = A_z + (A_z Lambda - Lambda A_z)/2`` (the matrix of
``-grad_p . [(z - p_z p) c]``). Derivation: ``docs/derivations/harmonic3d_couplings.md``; closed forms
(:func:`coupling_matrices`) are tested against Gauss-Legendre x trapezoid quadrature
(:func:`coupling_matrices_quadrature`).

Space: conservative finite volumes, each axis periodic or closed by no-flux walls (zero flux of every
moment ``c_lm`` at the wall face: the exact condition ``J . n = 0`` for every p, projected). Face flux
``Phi = M_f^+ c_L + M_f^- c_R - D_T (c_R - c_L)/h`` with ``M_f = v0 A_a + u_f I`` (``u_f = mu_T F_a`` at the
face) and ``M_f^+- = Q diag(max/min(v0 lambda + u_f, 0)) Q^T`` for ``A_a = Q diag(lambda) Q^T``:
characteristic (flux-vector-splitting) upwinding, the exact Riemann flux of the linear hyperbolic system
(``scheme="upwind"``, order 1), or ``M_f (c_L + c_R)/2`` (``scheme="central"``, order 2, for cell Peclet
numbers < 1). A truncated expansion does not keep ``c(R, p) >= 0``, whatever the scheme; the density
``rho = sqrt(4 pi) c_00`` is not guaranteed positive either. Mass ``Int rho`` is conserved to round-off.

The upwind flux upwinds the whole face matrix ``M_f`` in its characteristic variables (the brief's
``v0 A^+- c`` plus a separately upwinded ``u_f c`` would add ``|v0 A| + |u_f| - |v0 A + u_f|`` of numerical
diffusion where forces act); it reduces to that form where ``u_f = 0`` and to per-component upwinding where
``v0 = 0``.

Solvers: :meth:`ABPHarmonic3D.evolve` (explicit Euler, compiled kernel, refuses ``dt > stable_dt``),
:meth:`ABPHarmonic3D.evolve_imex` (diffusion and the angular operator implicit by exact diagonalisation,
advection explicit), :meth:`ABPHarmonic3D.steady_state` (sparse LU for 1D-like grids, GMRES preconditioned by
the exact diffusion + angular inverse for 3D grids). py-pde's own solvers work through
:meth:`ABPHarmonic3D.make_evolution_rate` (numba backend) and ``evolution_rate`` (sparse numpy reference).

Data layout: a :class:`pde.FieldCollection` of ``(L+1)^2`` :class:`pde.ScalarField` labelled ``c_l_m``,
data ``(N, nx, ny, nz)``; the sparse operator acts on ``data.ravel()``.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import numba
import numba.extending
import numpy as np
import pde
import scipy.fft as sfft
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.special import sph_harm_y

from particles._jit import jit

from ..numerics import solvers
from .base import Model

__all__ = [
    "ABPHarmonic3D",
    "Couplings",
    "coupling_matrices",
    "coupling_matrices_quadrature",
    "make_grid",
    "make_state",
    "mode_index",
    "modes",
    "project_orientation",
    "real_sph_harm",
]

_BOUNDARIES = ("periodic", "wall")


# ---------------------------------------------------------------------------------------------- harmonics
def _check_order(L) -> int:
    if isinstance(L, bool) or not isinstance(L, (int, np.integer)) or L < 1:
        raise ValueError(f"L (truncation order) must be an integer >= 1, got {L!r}")
    return int(L)


def mode_index(l: int, m: int) -> int:
    """Position ``l^2 + l + m`` of ``c_lm`` in the coefficient vector."""
    if not (l >= 0 and -l <= m <= l):
        raise ValueError(f"need l >= 0 and |m| <= l, got l={l!r}, m={m!r}")
    return l * l + l + m


def modes(L: int) -> list[tuple[int, int]]:
    """``[(l, m)]`` in storage order, ``(L+1)^2`` entries."""
    return [(l, m) for l in range(_check_order(L) + 1) for m in range(-l, l + 1)]


def _real_from_complex(L: int) -> np.ndarray:
    """``U`` with ``Y^real_k = sum_q U_kq Y^complex_q`` (complex ones with the Condon-Shortley phase):
    ``Y_l,m = ((-1)^m Y_l^m + Y_l^-m)/sqrt 2``, ``Y_l,-m = ((-1)^m Y_l^m - Y_l^-m)/(i sqrt 2)`` (m > 0)."""
    n = (L + 1) ** 2
    u = np.zeros((n, n), complex)
    s = 1 / math.sqrt(2)
    for l in range(L + 1):
        u[mode_index(l, 0), mode_index(l, 0)] = 1.0
        for m in range(1, l + 1):
            sg = (-1.0) ** m
            u[mode_index(l, m), mode_index(l, m)] = sg * s
            u[mode_index(l, m), mode_index(l, -m)] = s
            u[mode_index(l, -m), mode_index(l, m)] = sg * s / 1j
            u[mode_index(l, -m), mode_index(l, -m)] = -s / 1j
    return u


def real_sph_harm(L: int, theta, phi, derivative: bool = False):
    """Real orthonormal harmonics ``Y_lm(theta, phi)``, shape ``(N,) + shape(theta)`` (theta from +z).

    With ``derivative=True`` also ``(d_theta Y, d_phi Y)``, each of the same shape. From scipy's complex
    ``sph_harm_y`` (independent of the recursions used by :func:`coupling_matrices`)."""
    L = _check_order(L)
    theta, phi = np.broadcast_arrays(np.asarray(theta, float), np.asarray(phi, float))
    ls = np.array([l for l, _ in modes(L)])[(...,) + (None,) * theta.ndim]
    ms = np.array([m for _, m in modes(L)])[(...,) + (None,) * theta.ndim]  # complex Y_l^m in the same order
    u = _real_from_complex(L)
    if not derivative:
        yc = sph_harm_y(ls, ms, theta[None], phi[None])
        return np.real(np.tensordot(u, yc, axes=1))
    yc, grad = sph_harm_y(ls, ms, theta[None], phi[None], diff_n=1)
    return tuple(np.real(np.tensordot(u, f, axes=1)) for f in (yc, grad[..., 0], grad[..., 1]))


class Couplings(NamedTuple):
    """Exact p-operators on the coefficients of order ``L`` (``N = (L+1)^2``), each ``(N, N)`` unless stated.

    ``A[a] = <Y_j p_a Y_k>`` (3, N, N); ``G[a] = <Y_j (p x grad_p)_a Y_k>`` (3, N, N);
    ``laplacian = <Y_j lap_p Y_k> = diag(-l(l+1))``; ``heavy``: matrix of ``-grad_p . [(z_hat - p_z p) c]``."""

    A: np.ndarray
    G: np.ndarray
    laplacian: np.ndarray
    heavy: np.ndarray


def coupling_matrices(L: int) -> Couplings:
    """Closed forms: ``p_z Y_lm = a_lm Y_l+1,m + a_l-1,m Y_l-1,m``, ``a_lm = sqrt(((l+1)^2 - m^2)/((2l+1)(2l+3)))``;
    ``G = i L`` from the ladder operators ``L_+- Y_l^m = sqrt(l(l+1) - m(m +- 1)) Y_l^(m+-1)`` in the complex
    basis, rotated to the real one; ``A_x = [A_z, G_y]``, ``A_y = [G_x, A_z]`` (from ``G_y p_z = -p_x``,
    ``G_x p_z = p_y``; exact under truncation since G keeps l); ``H = A_z + (A_z Lambda - Lambda A_z)/2``."""
    L = _check_order(L)
    n = (L + 1) ** 2
    az = np.zeros((n, n))
    for l in range(L):
        for m in range(-l, l + 1):
            a = math.sqrt(((l + 1) ** 2 - m * m) / ((2 * l + 1) * (2 * l + 3)))
            az[mode_index(l + 1, m), mode_index(l, m)] = az[mode_index(l, m), mode_index(l + 1, m)] = a
    lp = np.zeros((n, n), complex)
    lm = np.zeros((n, n), complex)
    lz = np.zeros((n, n), complex)
    for l in range(L + 1):
        for m in range(-l, l + 1):
            k = mode_index(l, m)
            lz[k, k] = m
            if m < l:
                lp[mode_index(l, m + 1), k] = math.sqrt(l * (l + 1) - m * (m + 1))
            if m > -l:
                lm[mode_index(l, m - 1), k] = math.sqrt(l * (l + 1) - m * (m - 1))
    u = _real_from_complex(L)
    g = []
    for op in ((lp + lm) / 2, (lp - lm) / 2j, lz):
        gr = np.conj(u) @ (1j * op) @ u.T
        g.append(np.real(gr))
    gx, gy, gz = g
    ax = az @ gy - gy @ az
    ay = gx @ az - az @ gx
    lap = np.array([-l * (l + 1.0) for l, _ in modes(L)])
    heavy = az + (az * lap[None, :] - lap[:, None] * az) / 2
    return Couplings(np.array([ax, ay, az]), np.array(g), np.diag(lap), heavy)


def coupling_matrices_quadrature(L: int, n_theta: int | None = None, n_phi: int | None = None) -> Couplings:
    """The same matrices by Gauss-Legendre (in cos theta) x trapezoid (in phi) quadrature of the integrands
    with scipy's harmonics and their derivatives; exact for these band-limited integrands (degree <= 2L+2)
    with the default ``n_theta = L + 3``, ``n_phi = 2L + 4`` (any more points give the same numbers).

    Uses ``p . grad Y = 0``, ``(z - p_z p) . grad Y = -sin(theta) d_theta Y`` and
    ``p x grad Y = phi_hat d_theta Y - theta_hat d_phi Y/sin(theta)``."""
    L = _check_order(L)
    n_theta = L + 3 if n_theta is None else n_theta
    n_phi = 2 * L + 4 if n_phi is None else n_phi
    x, wx = np.polynomial.legendre.leggauss(n_theta)
    th = np.arccos(x)
    ph = 2 * np.pi * np.arange(n_phi) / n_phi
    th, ph = np.meshgrid(th, ph, indexing="ij")
    w = np.broadcast_to(wx[:, None] * (2 * np.pi / n_phi), th.shape)
    y, dth, dph = real_sph_harm(L, th, ph, derivative=True)
    st, ct, sp_, cp = np.sin(th), np.cos(th), np.sin(ph), np.cos(ph)
    p = np.array([st * cp, st * sp_, ct])
    e_th = np.array([ct * cp, ct * sp_, -st])
    e_ph = np.array([-sp_, cp, np.zeros_like(ph)])

    def inner(f, g_):  # <f_j g_k> over the sphere
        return np.einsum("jab,kab,ab->jk", f, g_, w)

    a = np.array([inner(y, p[c] * y) for c in range(3)])
    cross = e_ph[:, None] * dth[None] - e_th[:, None] * (dph / st)[None]  # (3, N, ...) = p x grad Y
    g = np.array([inner(y, cross[c]) for c in range(3)])
    heavy = inner(-st * dth, y)  # <((z - p_z p).grad Y_j) Y_k> = <Y_j (-div((z - p_z p) Y_k))>
    lap = -(inner(dth, dth) + inner(dph / st, dph / st))  # <Y_j lap Y_k> = -<grad Y_j . grad Y_k>
    return Couplings(a, g, lap, heavy)


def project_orientation(L: int, f, n_theta: int | None = None, n_phi: int | None = None) -> np.ndarray:
    """Coefficients ``f_lm = Int Y_lm(p) f(p) dp`` (N,) of a function of the orientation, by Gauss-Legendre x
    trapezoid quadrature (exact for band-limited f of degree < min(2 n_theta, n_phi) - L; defaults
    ``n_theta = max(2L + 2, 48)``, ``n_phi = 2 n_theta``). ``f`` takes ``p`` of shape (3, ...) and returns (...)."""
    L = _check_order(L)
    n_theta = max(2 * L + 2, 48) if n_theta is None else int(n_theta)
    n_phi = 2 * n_theta if n_phi is None else int(n_phi)
    x, wx = np.polynomial.legendre.leggauss(n_theta)
    th, ph = np.meshgrid(np.arccos(x), 2 * np.pi * np.arange(n_phi) / n_phi, indexing="ij")
    p = np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    vals = np.asarray(f(p), float)
    if vals.shape != th.shape:
        raise ValueError(f"f must map p of shape {p.shape} to values of shape {th.shape}, got {vals.shape}")
    w = wx[:, None] * (2 * np.pi / n_phi)
    return np.einsum("jab,ab->j", real_sph_harm(L, th, ph), vals * w)


# ---------------------------------------------------------------------------------------------- grid, state
def make_grid(bounds, shape, boundaries=("wall", "wall", "wall")) -> pde.CartesianGrid:
    """Cartesian grid over (x, y, z); ``bounds = ((x0, x1), (y0, y1), (z0, z1))``, ``shape = (nx, ny, nz)``
    (a periodic axis may have a single cell), ``boundaries`` per axis ``"periodic"`` or ``"wall"`` (no flux)."""
    if len(shape) != 3 or len(bounds) != 3 or len(boundaries) != 3:
        raise ValueError("bounds, shape and boundaries need one entry per axis (x, y, z)")
    for b in boundaries:
        if b not in _BOUNDARIES:
            raise ValueError(f"boundaries must each be one of {_BOUNDARIES}, got {b!r}")
    per = [b == "periodic" for b in boundaries]
    for n, p in zip(shape, per):
        if int(n) != n or n < (1 if p else 2):
            raise ValueError(f"shape entries must be integers >= 2 (>= 1 on a periodic axis), got {tuple(shape)}")
    for lo, hi in bounds:
        if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
            raise ValueError(f"bounds must be finite pairs (low, high) with high > low, got {bounds!r}")
    return pde.CartesianGrid([tuple(map(float, b)) for b in bounds], [int(n) for n in shape], periodic=per)


def make_state(grid: pde.CartesianGrid, L: int, data=None) -> pde.FieldCollection:
    """FieldCollection of the ``(L+1)^2`` coefficient fields ``c_l_m`` (data ``(N, nx, ny, nz)``, zero if None)."""
    L = _check_order(L)
    n = (L + 1) ** 2
    if data is not None:
        data = np.asarray(data, float)
        if data.shape != (n,) + tuple(grid.shape):
            raise ValueError(f"data must have shape {(n,) + tuple(grid.shape)}, got {data.shape}")
    return pde.FieldCollection([pde.ScalarField(grid, 0.0 if data is None else data[j], label=f"c_{l}_{m}")
                                for j, (l, m) in enumerate(modes(L))])


# ---------------------------------------------------------------------------------------------- kernel
# Structure. Face f of an axis carries ``Phi_f = M^L_f c_(f-1) + M^R_f c_f`` (pre-divided by h, zero on wall
# faces); each face flux is computed once and the cell gets ``Phi_f - Phi_(f+1)`` (the former kernel applied
# the three-point stencil ``M^L_i, M^R_i - M^L_(i+1), -M^R_(i+1)`` with the union pattern of all faces padded to
# its longest row: 1.5 - 3x the multiply-adds). x- and y-faces keep their own sparsity pattern (the exact zeros
# of the characteristic upwinding dropped face by face: where a force dominates the self-propulsion one side
# carries only ``A + I``); z-faces, whose matrices vary along the contiguous (vectorised) index, share the union
# pattern with values stored along z.
#
# Memory. The state (N, nx, ny, nz) (py-pde: a view with ghost cells) is read once, slab by slab, into a
# buffer (N, ny + 1, nz) (the spare line keeps coefficient rows off 4 KB multiples); x-fluxes and the angular
# part then run over whole planes (1024 doubles at 32^3: their values are constant on the plane), y and z along
# z-lines, the x-flux plane of face i rolling from slab to slab and the y-flux line from line to line. The rates
# of a slab are collected in a buffer and written plane by plane: writing them line by line, N stores scattered
# over N planes, cost 2 - 4 ms of 8 at L = 4 (measured).
#
# Bits. All sums run in stored order (REPRODUCIBLE_FASTMATH: no reassociation, no contraction), so the result
# depends neither on the thread count nor on where a thread's chunk of slabs starts (the first face of a chunk
# is computed by the same loop as every other).
@jit
def _rows(dst, d0, val, col, ptr, f, p0, src, sr, so, m, first, n):
    """``dst[d0 + r, :m] (= if first, else +=) sum_q val[q] src[sr + col[q], so:so + m]`` over the stored terms
    ``ptr[f, p0 + r] <= q < ptr[f, p0 + r + 1]`` of every row ``r < n``, two terms per pass, in stored order (0 + x
    is x: a first assignment gives the bits of a zero start). One helper, with one signature (2-d C dst and src
    with row offsets), for whole planes (x-fluxes, angular part: so = 0, m = ny nz) and z-lines (y-fluxes: so =
    j nz, m = nz), all N rows of a face per call: one call per row cost 1.25-1.4x the whole kernel in call
    overhead (the array arguments' reference counts), and every extra jitted helper or specialisation about 0.5 s
    of cold compile (measured)."""
    so, m = np.uint64(so), np.uint64(m)  # unsigned: so + k needs no negative-index wrap (measured 1.5x)
    for r in range(n):
        q, q1, dr = ptr[f, p0 + r], ptr[f, p0 + r + 1], d0 + r
        if first:
            if q < q1:
                v0, s0 = val[q], sr + col[q]
                for k in range(m):
                    dst[dr, k] = v0 * src[s0, so + k]
                q += 1
            else:
                for k in range(m):
                    dst[dr, k] = 0.0
        while q + 2 <= q1:
            v0, s0, v1, s1 = val[q], sr + col[q], val[q + 1], sr + col[q + 1]
            for k in range(m):
                dst[dr, k] = (dst[dr, k] + v0 * src[s0, so + k]) + v1 * src[s1, so + k]
            q += 2
        if q < q1:
            v0, s0 = val[q], sr + col[q]
            for k in range(m):
                dst[dr, k] += v0 * src[s0, so + k]


@jit
def _z_lines(fz, val, col, ptr, w, ra, o, nz, n):
    """z-fluxes ``fz[r, :nz + 1]`` of faces 0..nz of every row r < n on the z-line at ``w[ra + s, o:o + nz]``
    (faces 0 and nz from the wrapped cells; their values vanish on walls), ``fz[r, k] = sum_q vl[q, k] w[s, k-1]
    + vr[q, k] w[s, k]``."""
    o, nz, one = np.uint64(o), np.uint64(nz), np.uint64(1)  # unsigned indices: no negative-index wrap
    for r in range(n):
        for k in range(nz + one):
            fz[r, k] = 0.0
        q, q1 = ptr[r], ptr[r + 1]
        while q + 2 <= q1:  # two terms per pass: the sums of one term after the other, in the same order
            s0, s1 = ra + col[q], ra + col[q + 1]
            fz[r, 0] = (((fz[r, 0] + val[0, q, 0] * w[s0, o + nz - one]) + val[1, q, 0] * w[s0, o])
                        + val[0, q + 1, 0] * w[s1, o + nz - one]) + val[1, q + 1, 0] * w[s1, o]
            for k in range(one, nz):
                fz[r, k] = (((fz[r, k] + val[0, q, k] * w[s0, o + k - one]) + val[1, q, k] * w[s0, o + k])
                            + val[0, q + 1, k] * w[s1, o + k - one]) + val[1, q + 1, k] * w[s1, o + k]
            fz[r, nz] = (((fz[r, nz] + val[0, q, nz] * w[s0, o + nz - one]) + val[1, q, nz] * w[s0, o])
                         + val[0, q + 1, nz] * w[s1, o + nz - one]) + val[1, q + 1, nz] * w[s1, o]
            q += 2
        if q < q1:
            s0 = ra + col[q]
            fz[r, 0] = (fz[r, 0] + val[0, q, 0] * w[s0, o + nz - one]) + val[1, q, 0] * w[s0, o]
            for k in range(one, nz):
                fz[r, k] = (fz[r, k] + val[0, q, k] * w[s0, o + k - one]) + val[1, q, k] * w[s0, o + k]
            fz[r, nz] = (fz[r, nz] + val[0, q, nz] * w[s0, o + nz - one]) + val[1, q, nz] * w[s0, o]


@jit
def _chunk(c, i0, i1, bptr, bcol, bval, xptr, xcol, xval, yptr, ycol, yval, zptr, zcol, zval, out):
    """Slabs ``i0 <= i < i1`` of the right-hand side ``out = B c - sum_a (Phi_a(f+1) - Phi_a(f))/h_a`` per cell,
    ``Phi(f) = M^L_f c_(f-1) + M^R_f c_f`` (operands from :meth:`ABPHarmonic3D._pack`); ``_chunk(c, 0, nx, ...)``
    is the serial kernel, :func:`_rhs_parallel` threads it over chunks. Iteration ``i = i0 - 1`` only computes
    the x-flux of face i0 (by the same loop as every other face). The helpers are called, not inlined: numba's
    inline="always" there cost atomic reference counts of the array arguments per call (measured: 7 of 13 ms at
    L = 4). Cold compile: two helpers (:func:`_rows`, one signature, and :func:`_z_lines`), all buffers 2-d, the
    slab copies written out here (each separate jitted function cost 0.2 - 0.6 s to compile)."""
    n, nx, ny, nz = c.shape
    # planes (N, ny + 1, nz) flattened: one spare line keeps the coefficient rows off 4 KB multiples (cache sets)
    p = (ny + 1) * nz
    w = np.zeros((2 * n, p))  # slab i in rows sa n .. sa n + n, slab i + 1 in rows sb n ..
    fx = np.zeros((2 * n, p))  # x-flux of face i in slot sa, of face i + 1 in slot sb
    ob = np.zeros((n, p))  # rates of slab i (first its angular part)
    fy = np.zeros((2 * n, nz))  # y-flux of face j in slot so, of face j + 1 in slot sn
    fz = np.zeros((n, nz + 1))  # z-fluxes of the current line
    m = ny * nz
    nzu, one = np.uint64(nz), np.uint64(1)  # unsigned z index: o + k needs no negative-index wrap
    yes, no, zero = nx > 0, nx < 0, nx - nx  # runtime values: literals would compile each helper again
    for i in range(i0 - 2, i1):
        sa = (i - i0 + 2) % 2
        sb = 1 - sa
        ra, rb = sa * n, sb * n  # rows of slot sa, sb in w and fx (row offsets, not views: one signature of _rows)
        ic = (i + 1 + nx) % nx  # copy slab i + 1 into slot sb
        for s in range(n):
            for j in range(ny):
                o = np.uint64(j * nz)
                for k in range(nzu):
                    w[rb + s, o + k] = c[s, ic, j, k]
        if i < i0 - 1:
            continue
        # x-flux of face i + 1: M^L slab i + M^R slab i + 1
        _rows(fx, rb, xval, xcol, xptr, i + 1, zero, w, ra, zero, m, yes, n)
        _rows(fx, rb, xval, xcol, xptr, i + 1, n, w, rb, zero, m, no, n)
        if i < i0:
            continue
        _rows(ob, zero, bval, bcol, bptr, zero, zero, w, ra, zero, m, yes, n)
        # y-flux of face 0 (from the wrapped line on a periodic axis; no terms on a wall)
        _rows(fy, zero, yval, ycol, yptr, zero, zero, w, ra, (ny - 1) * nz, nz, yes, n)
        _rows(fy, zero, yval, ycol, yptr, zero, n, w, ra, zero, nz, no, n)
        for j in range(ny):
            jn = (j + 1) % ny  # the next line (wrapped)
            so = j % 2
            sn = 1 - so
            yo, yn = so * n, sn * n
            # y-flux of face j + 1: M^L (line j) + M^R (line j + 1)
            _rows(fy, yn, yval, ycol, yptr, j + 1, zero, w, ra, j * nz, nz, yes, n)
            _rows(fy, yn, yval, ycol, yptr, j + 1, n, w, ra, jn * nz, nz, no, n)
            o = np.uint64(j * nz)
            _z_lines(fz, zval, zcol, zptr, w, ra, o, nz, n)
            for r in range(n):
                for k in range(nzu):
                    ob[r, o + k] = ob[r, o + k] + (((fx[ra + r, o + k] - fx[rb + r, o + k])
                                                    + (fy[yo + r, k] - fy[yn + r, k])) + (fz[r, k] - fz[r, k + one]))
        for r in range(n):  # the slab's rates, each coefficient plane written as one contiguous block (stores
            for j in range(ny):  # scattered over the N planes, 4 KB-aliased, cost more than the arithmetic)
                for k in range(nz):
                    out[r, i, j, k] = ob[r, j * nz + k]


def _rhs_serial(c, bptr, bcol, bval, xptr, xcol, xval, yptr, ycol, yval, zptr, zcol, zval, out):
    """The serial kernel: :func:`_chunk` over all slabs, called straight from Python (no jitted wrapper: that
    one re-optimised the linked-in _chunk, about 1 s of cold compile; the Python int 0 types as int64, so the
    threaded kernel and this share one compiled _chunk)."""
    _chunk(c, 0, c.shape[1], bptr, bcol, bval, xptr, xcol, xval, yptr, ycol, yval, zptr, zcol, zval, out)


@jit(parallel=True)
def _rhs_parallel(c, bptr, bcol, bval, xptr, xcol, xval, yptr, ycol, yval, zptr, zcol, zval, out, nch):
    """:func:`_chunk` threaded over ``nch`` contiguous chunks of x-slabs (pass ``numba.get_num_threads()``:
    calling it in here would keep the kernel out of numba's cache); the bits do not depend on nch. (Python
    threads over the nogil _chunk would save this wrapper's cold compile, about 4.5 s, but were 10 - 25% slower
    warm at load 2.4 - 2.7 on the 2 shared cores: measured, not kept.)"""
    nx = c.shape[1]
    nch = max(1, min(nx, nch))
    for t in numba.prange(nch):
        _chunk(c, (t * nx) // nch, ((t + 1) * nx) // nch, bptr, bcol, bval, xptr, xcol, xval, yptr, ycol, yval,
               zptr, zcol, zval, out)


@numba.extending.overload(_rhs_serial)
def _rhs_serial_jitted(c, bptr, bcol, bval, xptr, xcol, xval, yptr, ycol, yval, zptr, zcol, zval, out):
    def impl(c, bptr, bcol, bval, xptr, xcol, xval, yptr, ycol, yval, zptr, zcol, zval, out):
        _chunk(c, c.shape[1] * 0, c.shape[1], bptr,  # a literal 0 would compile a second, Literal-typed _chunk
               bcol, bval, xptr, xcol, xval, yptr, ycol, yval, zptr, zcol, zval, out)

    return impl


_PARALLEL_MIN_SIZE = 1 << 18  # unknowns; below, one thread is as fast (2 shared cores: ~4 ms to wake a busy one)


def _rhs_kernel(c, *args):
    if c.size >= _PARALLEL_MIN_SIZE:
        _rhs_parallel(c, *args, numba.get_num_threads())
    else:
        _rhs_serial(c, *args)


def _csr(mat):
    """``(ptr (N+1,), cols, vals)`` of the nonzeros of one (N, N) matrix, row by row."""
    rows, cols = np.nonzero(mat)
    ptr = np.searchsorted(rows, np.arange(mat.shape[0] + 1)).astype(np.int64)
    return ptr, cols.astype(np.int64), np.ascontiguousarray(mat[rows, cols], dtype=float)


def _face_csr(ml, mr):
    """Per-face CSR of ``[M^L_f; M^R_f]`` (each ``(F, N, N)``): ``ptr (F, 2N+1)`` into ``cols``, ``vals``."""
    stack = np.concatenate([ml, mr], axis=1)  # (F, 2N, N)
    nf, m = stack.shape[:2]
    mask = stack != 0
    starts = np.concatenate([[0], np.cumsum(mask.sum(axis=2).ravel())])
    ptr = np.stack([starts[f * m:f * m + m + 1] for f in range(nf)]).astype(np.int64)
    cols = np.nonzero(mask)[2].astype(np.int64)
    return ptr, cols, np.ascontiguousarray(stack[mask], dtype=float)


def _line_csr(ml, mr):
    """Union pattern over the faces of ``M^L``, ``M^R`` (each ``(F, N, N)``): ``ptr (N+1,)``, ``cols``, and the
    values ``(2, nnz, F)`` (L, R) along the faces (zero where a face lacks the entry)."""
    mask = np.any((ml != 0) | (mr != 0), axis=0)
    rows, cols = np.nonzero(mask)
    ptr = np.searchsorted(rows, np.arange(mask.shape[0] + 1)).astype(np.int64)
    vals = np.ascontiguousarray(np.stack([ml[:, rows, cols].T, mr[:, rows, cols].T]), dtype=float)
    return ptr, cols.astype(np.int64), vals


# ---------------------------------------------------------------------------------------------- PDE
def _has_torque(field) -> bool:
    """Whether a (time-dependent) field exerts torques (probed at two orientations and times)."""
    pts = np.array([[0.3, -0.2, 0.1], [1.0, 0.5, -0.7]])
    for t in (0.0, 0.37):
        for p in (np.eye(3)[0], np.eye(3)[2]):
            if np.any(field.forces_torques(pts, p, t)[1]):
                return True
    return False


class ABPHarmonic3D(Model, name="harmonic3d"):
    """Active Brownian spheres in 3D, orientation in real spherical harmonics up to order L (module docstring).

    Args:
        geometry: the fluid with the one-body mobilities ``mu_t`` [velocity/force], ``mu_r`` [angular
            velocity/torque] (e.g. :class:`particles.Unbounded`).
        kT: thermal energy > 0. v0: self-propulsion speed along p [length/time].
        fields: external field (:mod:`particles.fields`): forces that depend on the position only,
            evaluated at the faces (separable forces, ``F_a`` a function of ``r_a``, run in the fused kernel; any
            other, e.g. a user :class:`~particles.fields.Potential`, on the assembled sparse operator), torques
            from :class:`~particles.fields.BottomHeavy` (``T0 p x z_hat``) and :class:`~particles.fields.ConstantTorque`; time-dependent forces are re-evaluated at every t.
        scheme: ``"upwind"`` (default; characteristic upwinding, order 1) or ``"central"`` (order 2).
        L: truncation order >= 1 (``(L+1)^2`` coefficient fields).
    """

    n_spatial = 3
    rotates = False
    evolve_methods = ("euler", "imex")

    def __init__(self, geometry, *, kT: float, v0: float = 0.0, omega: float = 0.0, fields=None, closure=None,
                 scheme: str | None = None, L: int):
        super().__init__(geometry, kT=kT, v0=v0, omega=omega, fields=fields, closure=closure, scheme=scheme)
        from particles.fields import BottomHeavy, ConstantTorque

        self.L = _check_order(L)
        self.n_modes = (self.L + 1) ** 2
        self.T0, self.torque = 0.0, np.zeros(3)
        for f in self.field_parts():
            if isinstance(f, BottomHeavy) and not f.time_dependent:
                self.T0 += f.T0
            elif isinstance(f, ConstantTorque) and not f.time_dependent:
                self.torque = self.torque + f.torque
            elif getattr(f, "angular_stiffness", 0.0) or (f.time_dependent and _has_torque(f)):
                self._refuse_fields("forces of the position and the torques of BottomHeavy and ConstantTorque")
        self.couplings = coupling_matrices(self.L)
        cp = self.couplings
        self.angular = (self.D_r * cp.laplacian + self.mu_r * self.T0 * cp.heavy
                        - self.mu_r * np.einsum("a,aij->ij", self.torque, cp.G))
        self._eig = [np.linalg.eigh(cp.A[a]) for a in range(3)]
        self._cache: dict = {}

    # ------------------------------------------------------------------ operator data
    def _check_state(self, state):
        if not isinstance(state, pde.FieldCollection) or len(state) != self.n_modes:
            raise ValueError(f"state must be a pde.FieldCollection of (L+1)^2 = {self.n_modes} ScalarFields "
                             "(use smolu.models.harmonic3d.make_state)")
        self._check_grid(state.grid)

    @staticmethod
    def _check_grid(grid):
        if not isinstance(grid, pde.CartesianGrid) or grid.num_axes != 3:
            raise ValueError("grid must be a 3-axis pde.CartesianGrid over (x, y, z); use smolu.models.harmonic3d.make_grid")

    def face_velocity(self, grid, axis: int, t: float = 0.0) -> np.ndarray:
        """``u = mu_T F_axis`` at the faces along ``axis`` at time t, the fields evaluated at every face of the axis
        (orientation z_hat): ``(n_axis + 1,)`` when ``F_axis`` depends on ``r_axis`` only (separable, to 1e-12),
        else ``(n_axis + 1, M)`` with M the cells of the other axes in C order (:meth:`separable` is False)."""
        ax = list(grid.axes_coords)
        lo, n, h = grid.axes_bounds[axis][0], grid.shape[axis], grid.discretization[axis]
        ax[axis] = lo + h * np.arange(n + 1)
        faces = np.stack(np.meshgrid(*ax, indexing="ij"), axis=-1)
        f = np.moveaxis(self.forces_torques(faces, np.array([0.0, 0.0, 1.0]), t)[0][..., axis], axis, 0)
        line = f.reshape(n + 1, -1)
        scale = np.abs(line).max()
        if np.any(np.abs(line - line[:, :1]) > 1e-12 * scale):
            return self.mu_t * line
        return self.mu_t * line[:, 0]

    def separable(self, grid) -> bool:
        """Whether every face velocity depends on its own axis only (the fused kernel's layout); a non-separable
        force (e.g. a user :class:`particles.fields.Potential`) runs on the assembled sparse operator."""
        d = self._data(grid)
        return all(ml.ndim == 3 for ml, _ in d["faces"])

    def face_matrices(self, grid, axis: int, scheme: str | None = None, diffusion: bool = True, t: float = 0.0):
        """``(M^L, M^R)``, each ``(n_axis + 1, N, N)`` (``(n_axis + 1, M, N, N)`` for a non-separable force,
        :meth:`face_velocity`): the face flux ``Phi_f = M^L_f c_(f-1) + M^R_f c_f``
        (not divided by h), with the translational diffusion unless ``diffusion=False``; zero on wall faces; on a
        periodic axis face n is face 0. ``scheme`` defaults to the equation's."""
        scheme = self.scheme if scheme is None else scheme
        h = grid.discretization[axis]
        per = grid.periodic[axis]
        u = self.face_velocity(grid, axis, t).copy()
        from particles.fields import HarmonicTraps

        if per and any(isinstance(f, HarmonicTraps) for f in self.field_parts()):
            raise ValueError("a harmonic trap needs no-flux walls on every axis (boundaries 'wall')")
        if per:
            u[-1] = u[0]
        a = self.couplings.A[axis]
        eye = np.eye(self.n_modes)
        if scheme == "central":
            m = self.v0 * a + u[..., None, None] * eye
            ml, mr = 0.5 * m, 0.5 * m
        else:
            lam, q = self._eig[axis]
            s = self.v0 * lam + u[..., None]
            sub = "ik,fk,jk->fij" if u.ndim == 1 else "ik,fmk,jk->fmij"
            ml = np.einsum(sub, q, np.maximum(s, 0.0), q)
            mr = np.einsum(sub, q, np.minimum(s, 0.0), q)
            # exact zeros of the symmetry-blocked structure come out of eigh as ~1e-17: restore them
            for mm in (ml, mr):
                mm[np.abs(mm) < 1e-14 * max(1.0, np.abs(s).max())] = 0.0
        if diffusion:
            ml = ml + (self.D_t / h) * eye
            mr = mr - (self.D_t / h) * eye
        if not per:
            ml[[0, -1]] = 0.0
            mr[[0, -1]] = 0.0
        return ml, mr

    def _data(self, grid):
        key = (id(grid), tuple(grid.shape), tuple(map(tuple, grid.axes_bounds)), tuple(grid.periodic))
        if key not in self._cache:
            self._cache.clear()
            self._check_grid(grid)
            faces = [self.face_matrices(grid, a) for a in range(3)]
            self._check_resolution(grid)
            self._cache[key] = {"faces": faces}
        return self._cache[key]

    def _check_resolution(self, grid):
        """Warn when the spacing exceeds the smallest length of the density, ``max(v0/D_R, sqrt(D_T/D_R))`` (as
        :mod:`smolu.models.abp2d`), or when the central scheme's cell Peclet number ``max|v0 lambda + u| h/(2 D_T)``
        exceeds 1."""
        if self.v0 != 0:
            length = max(abs(self.v0) / self.D_r, math.sqrt(self.D_t / self.D_r))
            h = max(d for d, n in zip(grid.discretization, grid.shape) if n > 1) if max(grid.shape) > 1 else 0.0
            if h > length:
                warnings.warn(f"grid spacing h = {h:.3g} does not resolve the persistence length: max(v0/D_R, "
                              f"sqrt(D_T/D_R)) = {length:.3g}; use h < {length:.3g}", stacklevel=4)
        if self.scheme == "central":
            pe = max((self._max_speed(grid, a) * grid.discretization[a] / (2 * self.D_t)
                      for a in range(3) if grid.shape[a] > 1), default=0.0)
            if pe > 1:
                warnings.warn(f"cell Peclet number max|v0 lambda + mu_T F| h/(2 D_T) = {pe:.3g} > 1: the central "
                              "scheme may oscillate; refine the grid or use scheme='upwind'", stacklevel=4)

    def _max_speed(self, grid, axis):
        u = self.face_velocity(grid, axis)
        lam = self._eig[axis][0]
        return float(np.abs(self.v0 * lam[None, :] + u.reshape(-1)[:, None]).max())

    def angular_rate(self) -> float:
        """Smallest ``r`` with ``|1 + mu/r| <= 1`` for every eigenvalue mu of the angular matrix B: explicit Euler
        on the angular part alone is stable for ``dt <= 1/r`` (``r = max |mu|^2/(2 |Re mu|)``)."""
        if "_angular_rate" not in self.__dict__:
            mu = np.linalg.eigvals(self.angular)
            mu = mu[np.abs(mu) > 1e-12 * max(1.0, np.abs(mu).max())]
            if np.any(mu.real >= 0):  # pragma: no cover - D_R > 0 damps every l >= 1 mode
                raise ValueError("the angular operator has undamped modes; explicit stepping is unstable")
            self.__dict__["_angular_rate"] = float(np.max(np.abs(mu) ** 2 / (2 * np.abs(mu.real)), initial=0.0))
        return self.__dict__["_angular_rate"]

    def advection_dt(self, grid, state=None) -> float:
        """Explicit bound of the advective part alone, ``dt sum_a max|v0 lambda + u_a|/h_a <= 1`` (IMEX limit)."""
        self._data(grid)
        rate = sum(self._max_speed(grid, a) / grid.discretization[a] for a in range(3) if grid.shape[a] > 1)
        return 1.0 / rate if rate > 0 else math.inf

    def stable_dt(self, grid, state=None) -> float:
        """Largest explicit-Euler step: ``dt [sum_a (max|v0 lambda + u_a|/h_a + 2 D_T/h_a^2) + r_B] <= 1``
        (characteristic upwind bound per axis plus :meth:`angular_rate`)."""
        self._data(grid)
        rate = self.angular_rate()
        for a in range(3):
            if grid.shape[a] > 1 or not grid.periodic[a]:
                h = grid.discretization[a]
                rate += self._max_speed(grid, a) / h + 2 * self.D_t / h**2
        return 1.0 / rate

    def matrix(self, grid, t: float = 0.0) -> sp.csr_matrix:
        """The whole linear operator (at time t) as a sparse matrix on ``state.data.ravel()`` (numpy reference;
        cached for time-independent fields)."""
        if self.time_dependent:
            self._check_grid(grid)
            return self._assemble(grid, [self.face_matrices(grid, a, t=t) for a in range(3)])
        d = self._data(grid)
        if "matrix" not in d:
            d["matrix"] = self._assemble(grid, d["faces"])
        return d["matrix"]

    def evolution_rate(self, state, t: float = 0.0):
        """numpy reference: the sparse operator at ``t`` times the state."""
        self._check_state(state)
        out = state.copy()
        out.data[...] = (self.matrix(state.grid, t) @ state.data.ravel()).reshape(state.data.shape)
        return out

    def _assemble(self, grid, faces, angular=None):
        """COO assembly: for every face f of every axis, cell L = f-1 loses ``Phi_f/h``, cell R = f gains it (face
        matrices per slab cell for a non-separable force)."""
        angular = self.angular if angular is None else angular
        shape = tuple(grid.shape)
        ncell = int(np.prod(shape))
        n = self.n_modes
        cell = np.arange(ncell).reshape(shape)
        rows, cols, vals = [], [], []
        bi, bj = np.nonzero(angular)
        for r, s in zip(bi, bj):
            rows.append(r * ncell + cell.ravel())
            cols.append(s * ncell + cell.ravel())
            vals.append(np.full(ncell, angular[r, s]))
        for axis in range(3):
            ml, mr = faces[axis]
            na, h = shape[axis], grid.discretization[axis]
            for f in range(na if grid.periodic[axis] else na + 1):
                if not (np.any(ml[f]) or np.any(mr[f])):
                    continue
                left = np.take(cell, (f - 1) % na, axis=axis).ravel()
                right = np.take(cell, f % na, axis=axis).ravel()
                for mat, src in ((ml[f], left), (mr[f], right)):
                    ii, jj = np.nonzero(mat if mat.ndim == 2 else np.any(mat != 0, axis=0))
                    for r, s in zip(ii, jj):
                        v = mat[r, s] / h if mat.ndim == 2 else mat[:, r, s] / h
                        rows += [r * ncell + left, r * ncell + right]
                        cols += [s * ncell + src, s * ncell + src]
                        vals += [np.broadcast_to(-v, left.shape), np.broadcast_to(v, left.shape)]
        m = n * ncell
        return sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(m, m))

    # ------------------------------------------------------------------ py-pde interface
    def _pack(self, grid, faces, ang):
        """Packed operands of :func:`_rhs_parallel` for the face matrices ``faces`` and angular matrix ``ang``:
        ``bptr (1, N+1), bcol, bval`` (CSR of B), per-face CSR of ``[M^L; M^R]/h`` for x and y (``ptr (n+1,
        2N+1)``), the union CSR of z with values ``(2, nnz, nz+1)`` along z."""
        ptr, col, val = _csr(np.asarray(ang, float))
        args = [ptr[None, :], col, val]
        for axis in range(3):
            ml, mr = faces[axis]
            h = grid.discretization[axis]
            args += list((_face_csr if axis < 2 else _line_csr)(ml / h, mr / h))
        return tuple(args)

    def _kernel_args(self, grid, part: str = "full", t=None):
        """Packed operands of :func:`_rhs_kernel`: the whole operator (``part="full"``) or only the upwinded
        advection (``"advection"``, the explicit part of :meth:`evolve_imex`), at time t (cached when the fields
        do not depend on it)."""
        d = self._data(grid)
        if self.time_dependent and t is not None:
            if part == "full":
                faces, ang = [self.face_matrices(grid, a, t=t) for a in range(3)], self.angular
            else:
                faces = [self.face_matrices(grid, a, scheme="upwind", diffusion=False, t=t) for a in range(3)]
                ang = np.zeros_like(self.angular)
            return self._pack(grid, faces, ang)
        if part not in d:
            if part == "full":
                faces, ang = d["faces"], self.angular
            else:
                faces = [self.face_matrices(grid, a, scheme="upwind", diffusion=False) for a in range(3)]
                ang = np.zeros_like(self.angular)
            d[part] = self._pack(grid, faces, ang)
        return d[part]

    def make_evolution_rate(self, state, backend=None):
        """Right-hand side ``rhs(data, t)``: the fused numba kernel (parallel over x for large states); compiled by
        py-pde's numba backend (time-independent fields)."""
        self._check_state(state)
        return super().make_evolution_rate(state, backend)

    def _advection_matrix(self, grid, t=0.0):
        faces = [self.face_matrices(grid, a, scheme="upwind", diffusion=False, t=t) for a in range(3)]
        return self._assemble(grid, faces, np.zeros_like(self.angular))

    def _compiled_rate(self, grid, part: str = "full"):
        if not self.separable(grid):  # the assembled operator: the fused kernel's layout is separable
            return solvers.csr_rate(self.matrix(grid) if part == "full" else self._advection_matrix(grid))
        b0, b1, b2, x0, x1, x2, y0, y1, y2, z0, z1, z2 = self._kernel_args(grid, part)
        if self.n_modes * int(np.prod(grid.shape)) >= _PARALLEL_MIN_SIZE:  # chosen here: a global dispatch
            kernel = _rhs_parallel  # does not compile

            def rhs(data, t=0.0):
                out = np.empty_like(data)
                kernel(data, b0, b1, b2, x0, x1, x2, y0, y1, y2, z0, z1, z2, out, numba.get_num_threads())
                return out

            return rhs
        kernel_s = _rhs_serial

        def rhs_serial(data, t=0.0):
            out = np.empty_like(data)
            kernel_s(data, b0, b1, b2, x0, x1, x2, y0, y1, y2, z0, z1, z2, out)
            return out

        return rhs_serial

    def _rate(self, grid, t, part: str = "full"):
        if not self.time_dependent:
            return self._compiled_rate(grid, part)
        if not self.separable(grid):
            def rhs_sparse(data, t=0.0):
                m = self.matrix(grid, t) if part == "full" else self._advection_matrix(grid, t)
                return (m @ data.ravel()).reshape(data.shape)

            return rhs_sparse
        kernel_args = self._kernel_args

        def rhs(data, t=0.0):
            out = np.empty_like(data)
            _rhs_kernel(data, *kernel_args(grid, part, t), out)
            return out

        return rhs

    # ------------------------------------------------------------------ solvers
    def validate_initial(self, state) -> None:
        """Refuse non-finite coefficients and a negative density ``rho = sqrt(4 pi) c_00`` (beyond round-off)."""
        self._check_state(state)
        super().validate_initial(state)

    def _density_data(self, data):
        return data[0]

    def _implicit_solver(self, grid, dt):
        """``(I - dt (D_T lap_h + B))^(-1)`` on data ``(N, nx, ny, nz)``. The FV Laplacian is diagonal in DCT-II
        modes on wall axes and DFT modes on periodic ones, ``lambda = -(4 D_T/h^2) sin^2(pi k/(2n))`` resp.
        ``sin^2(pi k/n)``; per spatial mode the angular system ``((1 - dt lambda) I - dt B) x = y`` is solved
        through the complex Schur form ``B = Z T Z^H`` by back substitution (unitary Z, no eigenvector
        conditioning), or by division when B is diagonal (no torques)."""
        shape = tuple(grid.shape)
        lam = np.zeros(shape)
        for axis, (n, h, per) in enumerate(zip(shape, grid.discretization, grid.periodic)):
            k = np.arange(n)
            l1 = -(4 * self.D_t / h**2) * np.sin(np.pi * k / (n if per else 2 * n)) ** 2
            lam = lam + l1.reshape([n if a == axis else 1 for a in range(3)])
        d = (1.0 - dt * lam).ravel()
        nm = self.n_modes
        per = grid.periodic
        walls = tuple(a + 1 for a in range(3) if not per[a])
        pers = tuple(a + 1 for a in range(3) if per[a])
        b = self.angular
        diagonal = not np.any(b - np.diag(np.diag(b)))
        if diagonal:
            inv = 1.0 / (d[None, :] - dt * np.diag(b)[:, None])
        else:
            t_s, z = sla.schur(b.astype(complex), output="complex")
            zh = np.ascontiguousarray(z.conj().T)
            shift = d[None, :] - dt * np.diag(t_s)[:, None]  # (N, M)

        def solve(rhs):
            y = sfft.dctn(rhs, type=2, axes=walls, norm="ortho") if walls else rhs
            if pers:
                y = sfft.fftn(y, axes=pers)
            y = y.reshape(nm, -1)
            if diagonal:
                x = y * inv
            else:
                w = zh @ y
                x = np.empty_like(w)
                for i in range(nm - 1, -1, -1):
                    x[i] = (w[i] + dt * (t_s[i, i + 1:] @ x[i + 1:])) / shift[i]
                x = z @ x
            x = x.reshape((nm,) + shape)
            if pers:
                x = sfft.ifftn(x, axes=pers)
            x = np.real(x) if np.iscomplexobj(x) else x
            return sfft.idctn(x, type=2, axes=walls, norm="ortho") if walls else x

        return solve

    def evolve_imex(self, state, t_range: float, dt: float, *, t_start: float = 0.0):
        """IMEX Euler ``(I - dt (D_T lap_h + B)) c^(n+1) = c^n + dt L_A c^n``: translational diffusion and the
        whole angular operator B implicit (exact diagonalisation, no factorisation), the characteristic-upwind
        advection L_A (self-propulsion and forces, at t) explicit; both parts conserve mass, so does the step.
        Always upwinds L_A, whatever ``scheme`` (central explicit advection is unstable without the diffusion
        it treats implicitly). Refuses ``dt`` above :meth:`advection_dt`."""
        self.validate_initial(state)
        grid = state.grid
        bound = self.advection_dt(grid)
        if not (t_range > 0 and dt > 0):
            raise ValueError(f"t_range and dt must be > 0, got t_range={t_range!r}, dt={dt!r}")
        if dt > bound:
            raise ValueError(f"dt = {dt:g} exceeds the advective stability bound advection_dt = {bound:.4g} of the "
                             "IMEX step")
        l_adv = self._rate(grid, None, "advection")
        c = solvers.imex_euler(l_adv, lambda h: self._implicit_solver(grid, h), state.data, t_start, t_range, dt)
        out = state.copy()
        out.data[...] = c
        return out

    def steady_state(self, grid, mass: float = 1.0, method: str = "auto", tol: float = 1e-11,
                     maxiter: int = 2000):
        """Stationary state of total ``mass`` (a FieldCollection).

        ``method="direct"``: null vector of :meth:`matrix` with ``c_00`` pinned in one cell (its row replaced by
        the identity, as :func:`smolu.numerics.solvers.pinned_null_vector`), sparse LU (SuperLU). Fast for 1D- and 2D-like grids; a
        3D grid fills in badly (12^3 cells x 9 modes: 10 s, 16^3 x 9: 330 s).
        ``method="iterative"``: GMRES on ``tau S M c + e (m . c) = e``, where ``M`` is the operator (compiled
        kernel), ``S = (I - tau (D_T lap_h + B))^(-1)`` the exact inverse of the diffusive and angular part
        (:meth:`_implicit_solver`, DCT/FFT + Schur; ``tau`` the crossing time ``l / max|v0 lambda + u|`` of the
        longest resolved side l),
        ``m . c`` the mass and ``e`` an isotropic uniform state of unit mass. The rank-one term removes the null
        space: its solution has ``m . c = 1`` and ``S M c = 0``, i.e. ``M c = 0`` (S is invertible and keeps
        mass). Convergence (relative residual ``tol``) hardly depends on the grid spacing: the preconditioned
        operator is the identity plus the advection relative to diffusion. ``"auto"``: direct when at most one
        axis has more than 4 cells (1D problems) or below 4000 unknowns, else iterative.
        """
        if method not in ("auto", "direct", "iterative"):
            raise ValueError(f"method must be 'auto', 'direct' or 'iterative', got {method!r}")
        self._check_stationary()
        if not (math.isfinite(mass) and mass > 0):
            raise ValueError(f"mass must be positive and finite, got {mass!r}")
        self._check_grid(grid)
        shape = tuple(grid.shape)
        ncell = int(np.prod(shape))
        vol = float(np.prod(grid.discretization))
        if method == "auto":
            small = self.n_modes * ncell <= 4000 or sum(n > 4 for n in shape) <= 1
            method = "direct" if small else "iterative"
        if method == "direct":
            c, its = self._steady_direct(grid), 1
        else:
            c, its = self._steady_iterative(grid, tol, maxiter)
        self.solver_info = {"method": method, "iterations": its,
                            "residual": solvers.relative_residual(self.matrix(grid), c) if method == "direct" else tol}
        c = c.reshape((self.n_modes,) + shape)
        total = math.sqrt(4 * math.pi) * c[0].sum() * vol
        return make_state(grid, self.L, c * (mass / total))

    def _steady_direct(self, grid):
        shape = tuple(grid.shape)  # pinned: c_00 in the centre cell (the first prod(shape) entries are c_00)
        return solvers.pinned_null_vector(self.matrix(grid), shape, cells=int(np.prod(shape)))

    def _steady_iterative(self, grid, tol, maxiter):
        shape = tuple(grid.shape)
        full = (self.n_modes,) + shape
        size = int(np.prod(full))
        ncell = int(np.prod(shape))
        vol = float(np.prod(grid.discretization))
        resolved = [a for a in range(3) if shape[a] > 1]
        side = max((grid.axes_bounds[a][1] - grid.axes_bounds[a][0] for a in resolved), default=0.0)
        speed = max((self._max_speed(grid, a) for a in resolved), default=0.0)
        # pseudo time step: the crossing time of the domain (1/D_R if nothing is resolved); fewer iterations
        # than tau -> inf (146 vs 228 for the 24^3 trap of the tests)
        tau = side / speed if speed > 0 else (side**2 / self.D_t if side > 0 else 1 / self.D_r)
        solve = self._implicit_solver(grid, tau)
        rhs = self._compiled_rate(grid)
        m_w = math.sqrt(4 * math.pi) * vol  # mass = m_w sum(c_00)
        e = np.zeros(full)
        e[0] = 1.0 / (m_w * ncell)

        def apply(v):
            c = v.reshape(full)
            return (tau * solve(rhs(c)) + e * (m_w * c[0].sum())).ravel()

        restart = int(min(30, max(10, 5e8 / (8 * size))))  # Krylov basis of at most ~0.5 GB
        return solvers.gmres(apply, e.ravel(), e.ravel(), tol=tol, maxiter=maxiter, restart=restart)

    # ------------------------------------------------------------------ observables
    def _order_arrays(self, state):
        self._check_state(state)
        c = state.data
        a = self.couplings.A
        s4 = math.sqrt(4 * math.pi)
        rho = s4 * c[0]
        pol = s4 * np.tensordot(a[:, :, 0], c, axes=1)
        w2 = np.einsum("aks,bs->abk", a, a[:, :, 0])
        q = s4 * np.tensordot(w2, c, axes=1) - np.eye(3)[:, :, None, None, None] * rho / 3
        return rho, pol, q

    def order_fields(self, state) -> dict:
        """Orientational moments as py-pde fields on the grid: ``density`` ``rho = Int c dp`` (ScalarField),
        ``polarisation`` ``P_a = Int p_a c dp`` (VectorField, (3, nx, ny, nz)), ``nematic``
        ``Q_ab = Int (p_a p_b - delta_ab/3) c dp`` (Tensor2Field, (3, 3, nx, ny, nz); zero for L = 1). From
        ``Int p_a Y_k = sqrt(4 pi) (A_a)_k0``, ``Int p_a p_b Y_k = sqrt(4 pi) (A_a A_b)_k0``."""
        rho, pol, q = self._order_arrays(state)
        g = state.grid
        return {"density": pde.ScalarField(g, rho), "polarisation": pde.VectorField(g, pol),
                "nematic": pde.Tensor2Field(g, q)}

    def moments(self, state, centre=(0.0, 0.0, 0.0)) -> dict:
        """``mass``, ``x2``, ``y2``, ``z2``, ``r2``, ``x4``, ``r4``, ``r`` (mean |R|), ``r_dot_p``, the mean
        orientation ``polar`` (3,) (``<p_z> = polar[2]``) and the orientation tensor ``nematic`` ``<p p - I/3>``
        (3, 3; zero for L = 1), about ``centre``."""
        rho, pol, q = self._order_arrays(state)
        grid = state.grid
        x, y, z = (q - c0 for q, c0 in zip(np.meshgrid(*grid.axes_coords, indexing="ij"), centre))
        vol = float(np.prod(grid.discretization))
        w = rho * vol
        mass = float(w.sum())
        r2 = x**2 + y**2 + z**2
        avg = lambda f: float((w * f).sum() / mass)  # noqa: E731
        pol = pol * vol
        return {"mass": mass, "x2": avg(x**2), "y2": avg(y**2), "z2": avg(z**2), "r2": avg(r2), "x4": avg(x**4),
                "r4": avg(r2**2), "r": avg(np.sqrt(r2)),
                "r_dot_p": float((x * pol[0] + y * pol[1] + z * pol[2]).sum() / mass),
                "polar": pol.reshape(3, -1).sum(axis=1) / mass, "nematic": q.reshape(3, 3, -1).sum(axis=2) * vol / mass}

    # ------------------------------------------------------------------ states
    def _particle_coords(self, positions, orientations):
        return positions

    def _make_state(self, grid, data):
        """Isotropic state of density ``data`` (nx, ny, nz): ``c_00 = rho / sqrt(4 pi)``."""
        c = np.zeros((self.n_modes,) + tuple(grid.shape))
        c[0] = data / math.sqrt(4 * math.pi)
        return make_state(grid, self.L, c)

    def initial_state(self, grid, kind: str = "uniform", *, centre=None, width=None, positions=None,
                      orientations=None, mass: float = 1.0):
        """As :meth:`smolu.models.base.Model.initial_state` (uniform and gaussian states are isotropic in p); for
        ``kind="ensemble"`` the coefficients ``c_lm`` of the cells are the histograms of the positions weighted by
        ``Y_lm(p_i)`` (the projection of the particles' empirical density)."""
        self._check_grid(grid)
        return super().initial_state(grid, kind, centre=centre, width=width, positions=positions,
                                     orientations=orientations, mass=mass)

    def _ensemble_state(self, grid, edges, pos, ori, mass):
        ori = ori / np.linalg.norm(ori, axis=1, keepdims=True)
        y = real_sph_harm(self.L, np.arccos(np.clip(ori[:, 2], -1, 1)), np.arctan2(ori[:, 1], ori[:, 0]))
        c = np.array([np.histogramdd(pos, bins=edges, weights=yk)[0] for yk in y])
        count = np.histogramdd(pos, bins=edges)[0].sum()
        if not count > 0:
            raise ValueError("no particle of the ensemble lies inside the grid")
        return make_state(grid, self.L, c * (mass / (count * float(np.prod(grid.discretization)))))

    def orientation_density(self, state, theta, phi) -> np.ndarray:
        """``c(R, p)`` at the directions (theta, phi): shape ``shape(theta) + (nx, ny, nz)``."""
        self._check_state(state)
        y = real_sph_harm(self.L, theta, phi)
        return np.tensordot(np.moveaxis(y, 0, -1), state.data, axes=1)

    @property
    def expressions(self):
        return {f"c_{l}_{m}": "Galerkin moment of the 3D ABP Smoluchowski equation (see smolu.models.harmonic3d)"
                for l, m in modes(self.L)}
