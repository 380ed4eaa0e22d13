"""Compiled matrix-free actions for the unbounded fluid (numba, parallel over receivers).

One O(N^2) sweep evaluates every pair term a call has: RPY mobilities (far form; the overlap
correction for r < 2b is added by the caller from a neighbour list, needed only when the sweep reports a
pair that close) and the propulsion of the slip modes (:func:`rigid_body_kernel`: :func:`_pair_rows`,
compiled once per combination of terms, on numba's thread count), or the flow and pressure at field points
(:func:`flow_kernel`). Inputs are structure-of-arrays (component, N) so the inner loop vectorises. Formulas: :mod:`particles.greens.unbounded` (the numpy references, tested
against each other in tests/particles/test_unbounded.py).

Tensor storage here: E, A (2s, 3a) as symmetric 6-vectors (xx, xy, xz, yy, yz, zz); S, B (3s, 4a) as
symmetric 10-vectors (xxx, xxy, xxz, xyy, xyz, xzz, yyy, yyz, yzz, zzz).

The second half holds the kernels that compiled integrators and continuum kernels receive through
``Unbounded(...).kernels`` (:data:`UnboundedKernels`): each takes the float64 array ``params = [b, eta]``
and is the only place its formula is written (in-plane pair mobility and Ito drift of the monolayer, 3D
translational RPY, 2s/4a slip pair velocity, the monolayer two-body velocity, the pressure of a force and of
the 2s/3s modes).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from numba import prange

from ._jit import SAFE_FASTMATH, jit, kernel
from ._threads import run_chunks


@jit(inline="always", fastmath=SAFE_FASTMATH)
def _sym2_dot(e, j, dx, dy, dz):
    ax = e[0, j] * dx + e[1, j] * dy + e[2, j] * dz
    ay = e[1, j] * dx + e[3, j] * dy + e[4, j] * dz
    az = e[2, j] * dx + e[4, j] * dy + e[5, j] * dz
    return ax, ay, az


@jit(inline="always", fastmath=SAFE_FASTMATH)
def _sym3_dot(s, j, dx, dy, dz):
    xx, xy, xz, yy, yz, zz = dx * dx, dx * dy, dx * dz, dy * dy, dy * dz, dz * dz
    ax = s[0, j] * xx + s[3, j] * yy + s[5, j] * zz + 2.0 * (s[1, j] * xy + s[2, j] * xz + s[4, j] * yz)
    ay = s[1, j] * xx + s[6, j] * yy + s[8, j] * zz + 2.0 * (s[3, j] * xy + s[4, j] * xz + s[7, j] * yz)
    az = s[2, j] * xx + s[7, j] * yy + s[9, j] * zz + 2.0 * (s[4, j] * xy + s[5, j] * xz + s[8, j] * yz)
    return ax, ay, az


@jit(inline="always", fastmath=SAFE_FASTMATH)
def _inverse_powers(r2):
    """1/r, 1/r^2, 1/r^3, 1/r^5, 1/r^7; all zero for r = 0 (the self pair drops out of every term)."""
    idr = 1.0 / math.sqrt(r2) if r2 > 0.0 else 0.0
    idr2 = idr * idr
    idr3 = idr2 * idr
    idr5 = idr3 * idr2
    return idr, idr2, idr3, idr5, idr5 * idr2


@jit(inline="always", fastmath=SAFE_FASTMATH)
def _cross(ax, ay, az, bx, by, bz):
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@jit(inline="always", fastmath=SAFE_FASTMATH)
def _phi2(e, j, dx, dy, dz, idr2, idr5):
    """E.x, phi = x.E.x/r^5 and grad(phi) for the symmetric rank-2 tensor of source j."""
    ex, ey, ez = _sym2_dot(e, j, dx, dy, dz)
    phi = (ex * dx + ey * dy + ez * dz) * idr5
    return ex, ey, ez, phi, 2.0 * ex * idr5 - 5.0 * phi * dx * idr2, 2.0 * ey * idr5 - 5.0 * phi * dy * idr2, \
        2.0 * ez * idr5 - 5.0 * phi * dz * idr2


@jit(inline="always", fastmath=SAFE_FASTMATH)
def _psi3(s, j, dx, dy, dz, idr2, idr7):
    """S:xx, psi = S:xxx/r^7 and grad(psi) for the symmetric rank-3 tensor of source j."""
    sx, sy, sz = _sym3_dot(s, j, dx, dy, dz)
    psi = (sx * dx + sy * dy + sz * dz) * idr7
    return sx, sy, sz, psi, 3.0 * sx * idr7 - 7.0 * psi * dx * idr2, 3.0 * sy * idr7 - 7.0 * psi * dy * idr2, \
        3.0 * sz * idr7 - 7.0 * psi * dz * idr2


@jit(inline="always", fastmath=SAFE_FASTMATH)
def _flow_3t(v, j, dx, dy, dz, idr3, idr5, b3):
    ux, uy, uz = v[0, j], v[1, j], v[2, j]
    xv = 3.0 * (dx * ux + dy * uy + dz * uz) * idr5
    k = b3 / 45.0
    return k * (xv * dx - ux * idr3), k * (xv * dy - uy * idr3), k * (xv * dz - uz * idr3)


@jit(inline="always", fastmath=SAFE_FASTMATH)
def _swirl(ax, ay, az, dx, dy, dz, q):
    """q x x a: the toroidal 3a (a = A.x, q = -b^3/(9 r^5)) and 4a (a = B:xx, q = -b^4/(60 r^7)) flows."""
    cx, cy, cz = _cross(dx, dy, dz, ax, ay, az)
    return q * cx, q * cy, q * cz


#: sources per block of :func:`_pair_rows` (every source array of a block stays in L2: 44 doubles per source
#: with all modes, 1024 sources = 360 kB of the 1 MB L2 here)
PAIR_BLOCK = 1024
#: below this many pairs a call runs on one thread (starting threads costs more than it saves)
PAIR_THREAD_MIN = 200_000


@jit(fastmath=SAFE_FASTMATH)
def _pair_rows(i0, i1, x, y, z, force, torque, e2s, v3t, a3a, s3s, b4a, b, vel, omg, near):
    """The pair sums of :func:`rigid_body_kernel` for receivers i0 <= i < i1, specialised at compile time.

    A source array that is ``None`` drops its term when numba compiles this function (branch pruning on
    ``is not None`` of an argument), so every combination of terms is its own loop without a runtime test
    inside; a combination compiles when a call first needs it. x, y, z (N,) and the sources (k, N) are
    structure-of-arrays, the loop over sources j is branch-free (the self pair: 1/r = 0 by a select) and
    vectorises; one sqrt and one division per pair. Sources are taken in blocks of ``PAIR_BLOCK`` (kept in
    L2 across the receivers). With forces and torques only, 1/r of a block comes first in a pass of its own
    (the terms then wait on no long-latency result); with a slip term the terms have enough independent
    multiply-adds to hide the sqrt and division, and one pass is 1.1-1.26x faster (measured at N = 4000; the
    same for 2s and 3a alone). Coefficients: as :func:`_rigid_body_row` with the constants folded in; ``force``
    and ``torque`` come multiplied by 1/(8 pi eta) (:func:`rigid_body_kernel`), so no factor per pair.
    ``near[0]`` is set to 1 if a pair of these receivers is closer than 2b (counted where 1/r is computed, on
    the ports the sqrt and division leave idle), so the caller needs no neighbour search to know there is none.
    """
    n = x.shape[0]
    lim = 4.0 * b * b * (1.0 + 1e-12)  # conservative: the caller's exact test decides
    close = 0
    b2 = b * b
    b3 = b2 * b
    b4 = b2 * b2
    b5 = b4 * b
    kf2 = (2.0 / 3.0) * b2               # F: V = (1/r + kf2/r^3) F + (1/r^3 - kf3/r^5) (x.F) x, Omega = F x x/r^3
    kf3 = 2.0 * b2                       # T: V = T x x/r^3, Omega = 1.5 (x.T) x/r^5 - 0.5 T/r^3
    k2a = (8.0 / 3.0) * b4               # 2s: V = k2a E.x/r^5 + phi (k2b - k2c/r^2) x, Omega = -k2b/r^5 x (E.x)
    k2b = 2.5 * b2
    k2c = (20.0 / 3.0) * b4
    k3t1 = b3 / 15.0                     # 3t: V = k3t1 (x.u) x/r^5 - k3t2 u/r^3
    k3t2 = b3 / 45.0
    k3a1 = -b3 / 9.0                     # 3a: V = k3a1/r^5 x (A.x), Omega = k3a1 A.x/r^5 + k3a2 phi x/r^2
    k3a2 = (5.0 / 18.0) * b3
    ks1 = (25.0 / 24.0) * b5             # 3s: V = (ks1/r^7 - ks2/r^5) S:xx + psi (ks3 - ks4/r^2) x,
    ks2 = (7.0 / 48.0) * b3              #     Omega = -ks3/r^7 x (S:xx)
    ks3 = (35.0 / 48.0) * b3
    ks4 = (175.0 / 72.0) * b5
    k4a1 = -b4 / 60.0                    # 4a: V = k4a1/r^7 x (B:xx), Omega = k4a2 B:xx/r^7 + k4a3 psi x/r^2
    k4a2 = -b4 / 40.0
    k4a3 = (7.0 / 120.0) * b4
    rinv = np.empty(PAIR_BLOCK)
    for j0 in range(0, n, PAIR_BLOCK):
        j1 = min(n, j0 + PAIR_BLOCK)
        for i in range(i0, i1):
            xi, yi, zi = x[i], y[i], z[i]
            if e2s is None and v3t is None and a3a is None and s3s is None and b4a is None:
                for j in range(j0, j1):  # pass 1 (forces and torques only): 1/r of the block, the one sqrt and
                    dx = xi - x[j]        # division per pair; the terms (pass 2) then wait on no long-latency
                    dy = yi - y[j]        # result
                    dz = zi - z[j]
                    r2 = dx * dx + dy * dy + dz * dz
                    rinv[j - j0] = 1.0 / math.sqrt(r2) if r2 > 0.0 else 0.0
                    close += (r2 < lim) & (r2 > 0.0)
            vx = vy = vz = 0.0
            wx = wy = wz = 0.0
            for j in range(j0, j1):  # the terms, multiply-adds only (and with a slip term the 1/r too)
                dx = xi - x[j]
                dy = yi - y[j]
                dz = zi - z[j]
                if e2s is None and v3t is None and a3a is None and s3s is None and b4a is None:
                    idr = rinv[j - j0]
                else:  # enough independent multiply-adds per pair to hide the sqrt and division: one pass
                    r2 = dx * dx + dy * dy + dz * dz
                    idr = 1.0 / math.sqrt(r2) if r2 > 0.0 else 0.0
                    close += (r2 < lim) & (r2 > 0.0)
                idr2 = idr * idr
                idr3 = idr2 * idr
                idr5 = idr3 * idr2
                idr7 = idr5 * idr2
                # a slip term is a vector (added as is), a multiple of x, or x cross a vector; the multiples of
                # x and the crossed vectors of all slip terms are summed first: one x and one cross per pair
                cv = 0.0                 # V += cv x + x cross pv
                cw = 0.0                 # Omega += cw x + x cross pw
                pvx = pvy = pvz = 0.0
                pwx = pwy = pwz = 0.0
                if force is not None:
                    fx, fy, fz = force[0, j], force[1, j], force[2, j]
                    a = idr + kf2 * idr3
                    c = (idr3 - kf3 * idr5) * (dx * fx + dy * fy + dz * fz)
                    vx += a * fx + c * dx
                    vy += a * fy + c * dy
                    vz += a * fz + c * dz
                    wx += idr3 * (fy * dz - fz * dy)
                    wy += idr3 * (fz * dx - fx * dz)
                    wz += idr3 * (fx * dy - fy * dx)
                if torque is not None:
                    tx, ty, tz = torque[0, j], torque[1, j], torque[2, j]
                    vx += idr3 * (ty * dz - tz * dy)
                    vy += idr3 * (tz * dx - tx * dz)
                    vz += idr3 * (tx * dy - ty * dx)
                    s = 1.5 * idr5 * (dx * tx + dy * ty + dz * tz)
                    u = 0.5 * idr3
                    wx += s * dx - u * tx
                    wy += s * dy - u * ty
                    wz += s * dz - u * tz
                if e2s is not None:
                    ex, ey, ez = _sym2_dot(e2s, j, dx, dy, dz)
                    al = k2a * idr5
                    vx += al * ex
                    vy += al * ey
                    vz += al * ez
                    cv += (ex * dx + ey * dy + ez * dz) * idr5 * (k2b - k2c * idr2)
                    ga = k2b * idr5
                    pwx -= ga * ex
                    pwy -= ga * ey
                    pwz -= ga * ez
                if v3t is not None:
                    ux, uy, uz = v3t[0, j], v3t[1, j], v3t[2, j]
                    cv += k3t1 * idr5 * (dx * ux + dy * uy + dz * uz)
                    u = k3t2 * idr3
                    vx -= u * ux
                    vy -= u * uy
                    vz -= u * uz
                if a3a is not None:
                    ax, ay, az = _sym2_dot(a3a, j, dx, dy, dz)
                    qa = k3a1 * idr5
                    pvx += qa * ax
                    pvy += qa * ay
                    pvz += qa * az
                    wx += qa * ax
                    wy += qa * ay
                    wz += qa * az
                    cw += k3a2 * idr7 * (ax * dx + ay * dy + az * dz)
                if s3s is not None:
                    sx, sy, sz = _sym3_dot(s3s, j, dx, dy, dz)
                    al = ks1 * idr7 - ks2 * idr5
                    vx += al * sx
                    vy += al * sy
                    vz += al * sz
                    cv += (sx * dx + sy * dy + sz * dz) * idr7 * (ks3 - ks4 * idr2)
                    ga = ks3 * idr7
                    pwx -= ga * sx
                    pwy -= ga * sy
                    pwz -= ga * sz
                if b4a is not None:
                    sx, sy, sz = _sym3_dot(b4a, j, dx, dy, dz)
                    qb = k4a1 * idr7
                    pvx += qb * sx
                    pvy += qb * sy
                    pvz += qb * sz
                    qc = k4a2 * idr7
                    wx += qc * sx
                    wy += qc * sy
                    wz += qc * sz
                    cw += k4a3 * idr7 * idr2 * (sx * dx + sy * dy + sz * dz)
                if e2s is not None or v3t is not None or s3s is not None:
                    vx += cv * dx
                    vy += cv * dy
                    vz += cv * dz
                if e2s is not None or s3s is not None:
                    wx += dy * pwz - dz * pwy
                    wy += dz * pwx - dx * pwz
                    wz += dx * pwy - dy * pwx
                if a3a is not None or b4a is not None:
                    vx += dy * pvz - dz * pvy
                    vy += dz * pvx - dx * pvz
                    vz += dx * pvy - dy * pvx
                    wx += cw * dx
                    wy += cw * dy
                    wz += cw * dz
            vel[0, i] += vx
            vel[1, i] += vy
            vel[2, i] += vz
            omg[0, i] += wx
            omg[1, i] += wy
            omg[2, i] += wz
    if close > 0:
        near[0] = 1  # only ever 1 is written: threads racing here agree


def _run_rows(n: int, rows, threads: int | None = None) -> None:
    """Call ``rows(i0, i1)`` over the receivers 0..n on ``threads`` threads (numba's thread count by default;
    :func:`particles._threads.run_chunks`: the compiled rows release the GIL), four chunks per thread handed out
    from a shared counter; one thread below :data:`PAIR_THREAD_MIN` pairs."""
    nt = numba.get_num_threads() if threads is None else int(threads)
    run_chunks(n, rows, threads=max(1, min(nt, (n * n) // PAIR_THREAD_MIN)), chunks_per_thread=4)


def rigid_body_kernel(pos, force, torque, e2s, v3t, a3a, s3s, b4a, flags, b, eta, vel, omg, threads=None) -> bool:
    """Add pair contributions (j != i) to vel, omg (3, N): mobility (far RPY) and propulsion; returns whether a
    pair is closer than 2b (to rounding: True may still mean none is, False means none is).

    pos (3, N); flags: int array [has_F, has_T, has_2s, has_3t, has_3a, has_3s, has_4a]: the terms whose flag
    is 0 are not compiled in (:func:`_pair_rows`, one specialisation per combination, compiled on first use);
    parallel over receivers on numba's thread count (``threads`` to override).
    """
    c8 = 1.0 / (8.0 * math.pi * float(eta))
    src = [None if not flags[k] else np.ascontiguousarray(a, dtype=np.float64) * c8 if k < 2 else
           np.ascontiguousarray(a, dtype=np.float64) for k, a in enumerate((force, torque, e2s, v3t, a3a, s3s, b4a))]
    if not any(s is not None for s in src):
        return False
    x, y, z = (np.ascontiguousarray(pos[c], dtype=np.float64) for c in range(3))
    b = float(b)
    near = np.zeros(1, dtype=np.int64)
    _run_rows(x.shape[0], lambda i0, i1: _pair_rows(i0, i1, x, y, z, *src, b, vel, omg, near), threads)
    return bool(near[0])


@jit(fastmath=SAFE_FASTMATH)
def rigid_body_serial(pos, force, torque, e2s, v3t, a3a, s3s, b4a, flags, b, eta, vel, omg):
    """:func:`rigid_body_kernel` on one thread with the terms selected at run time by ``flags`` (one compiled
    function for every combination: called from compiled code, :func:`uniaxial_motion`; the reference that the
    specialised :func:`_pair_rows` is tested against)."""
    for i in range(pos.shape[1]):
        _rigid_body_row(i, pos, force, torque, e2s, v3t, a3a, s3s, b4a, flags, b, eta, vel, omg)


@jit(inline="always", fastmath=SAFE_FASTMATH)
def _rigid_body_row(i, pos, force, torque, e2s, v3t, a3a, s3s, b4a, flags, b, eta, vel, omg):
    """The pair sums of :func:`rigid_body_kernel` for receiver i."""
    n = pos.shape[1]
    c8 = 1.0 / (8.0 * math.pi * eta)
    c16 = 1.0 / (16.0 * math.pi * eta)
    b2 = b * b
    b3 = b2 * b
    b4 = b2 * b2
    b5 = b4 * b
    hf, ht, h2s, h3t, h3a, h3s, h4a = flags[0], flags[1], flags[2], flags[3], flags[4], flags[5], flags[6]
    xi, yi, zi = pos[0, i], pos[1, i], pos[2, i]
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        dx = xi - pos[0, j]
        dy = yi - pos[1, j]
        dz = zi - pos[2, j]
        r2 = dx * dx + dy * dy + dz * dz
        idr, idr2, idr3, idr5, idr7 = _inverse_powers(r2)
        if hf:  # RPY F^0_i F^0_j G and rotlet of a Stokeslet
            fx, fy, fz = force[0, j], force[1, j], force[2, j]
            xf = dx * fx + dy * fy + dz * fz
            a = c8 * (idr + (2.0 / 3.0) * b2 * idr3)
            c = c8 * (idr3 - 2.0 * b2 * idr5) * xf
            vx += a * fx + c * dx
            vy += a * fy + c * dy
            vz += a * fz + c * dz
            cx, cy, cz = _cross(fx, fy, fz, dx, dy, dz)
            wx += c8 * idr3 * cx
            wy += c8 * idr3 * cy
            wz += c8 * idr3 * cz
        if ht:
            tx, ty, tz = torque[0, j], torque[1, j], torque[2, j]
            cx, cy, cz = _cross(tx, ty, tz, dx, dy, dz)
            vx += c8 * idr3 * cx
            vy += c8 * idr3 * cy
            vz += c8 * idr3 * cz
            xt = 3.0 * (dx * tx + dy * ty + dz * tz) * idr5
            wx += c16 * (xt * dx - tx * idr3)
            wy += c16 * (xt * dy - ty * idr3)
            wz += c16 * (xt * dz - tz * idr3)
        if h2s:
            ex, ey, ez, phi, gx, gy, gz = _phi2(e2s, j, dx, dy, dz, idr2, idr5)
            p1 = 2.5 * b2 * phi
            p2 = (4.0 / 3.0) * b4
            vx += p1 * dx + p2 * gx
            vy += p1 * dy + p2 * gy
            vz += p1 * dz + p2 * gz
            ux, uy, uz = _swirl(ex, ey, ez, dx, dy, dz, -2.5 * b2 * idr5)
            wx += ux
            wy += uy
            wz += uz
        if h3t:
            ux, uy, uz = _flow_3t(v3t, j, dx, dy, dz, idr3, idr5, b3)
            vx += ux
            vy += uy
            vz += uz
        if h3a:
            ax_, ay_, az_, phi, gx, gy, gz = _phi2(a3a, j, dx, dy, dz, idr2, idr5)
            ux, uy, uz = _swirl(ax_, ay_, az_, dx, dy, dz, -(b3 / 9.0) * idr5)
            vx += ux
            vy += uy
            vz += uz
            wx -= (b3 / 18.0) * gx
            wy -= (b3 / 18.0) * gy
            wz -= (b3 / 18.0) * gz
        if h3s:
            sx, sy, sz, psi, gx, gy, gz = _psi3(s3s, j, dx, dy, dz, idr2, idr7)
            cg = (25.0 / 72.0) * b5 - (7.0 / 144.0) * b3 * r2
            cx = (7.0 / 18.0) * b3 * psi
            vx += cg * gx + cx * dx
            vy += cg * gy + cx * dy
            vz += cg * gz + cx * dz
            ux, uy, uz = _swirl(sx, sy, sz, dx, dy, dz, -(35.0 / 48.0) * b3 * idr7)
            wx += ux
            wy += uy
            wz += uz
        if h4a:
            sx, sy, sz, psi, gx, gy, gz = _psi3(b4a, j, dx, dy, dz, idr2, idr7)
            ux, uy, uz = _swirl(sx, sy, sz, dx, dy, dz, -(b4 / 60.0) * idr7)
            vx += ux
            vy += uy
            vz += uz
            wx -= (b4 / 120.0) * gx
            wy -= (b4 / 120.0) * gy
            wz -= (b4 / 120.0) * gz
    vel[0, i] += vx
    vel[1, i] += vy
    vel[2, i] += vz
    omg[0, i] += wx
    omg[1, i] += wy
    omg[2, i] += wz


@jit(fastmath=SAFE_FASTMATH)
def uniaxial_motion(pos, ori, force, torque, amps, flags, b, eta, mu_t, mu_r, vel, omg):
    """Rigid-body motion of N spheres with uniaxial slip about their orientations, in one compiled call (the
    deterministic trap lattices' right-hand side): the mode tensors ``V2s Y2(p)``, ``V3t p``, ``V3a Y2(p)``,
    ``V3s Y3(p)``, ``V4a Y3(p)`` (``Y2 = pp - I/3``, ``Y3 = ppp - (p I + ...)/5``, :meth:`particles.SlipModes.uniaxial`)
    in the storage of :func:`rigid_body_kernel`, its pair sums, then the one-body terms ``mu_t F + vs p`` and
    ``mu_r T + ws p``. pos, ori (unit), force, torque: (3, N); amps (N, 7) = [vs, ws, V2s, V3t, V3a, V3s, V4a];
    flags as :func:`rigid_body_kernel`; vel, omg (3, N) overwritten. Returns False (vel, omg unset) if a pair is
    closer than 2b (the caller then needs the overlap form)."""
    n = pos.shape[1]
    lim = 4.0 * b * b
    for i in range(n):
        for j in range(i + 1, n):
            dx = pos[0, i] - pos[0, j]
            dy = pos[1, i] - pos[1, j]
            dz = pos[2, i] - pos[2, j]
            if dx * dx + dy * dy + dz * dz < lim:
                return False
    e2s = np.zeros((6, n))
    v3t = np.zeros((3, n))
    a3a = np.zeros((6, n))
    s3s = np.zeros((10, n))
    b4a = np.zeros((10, n))
    y2 = np.empty(6)
    y3 = np.empty(10)
    for j in range(n):
        p0, p1, p2 = ori[0, j], ori[1, j], ori[2, j]
        p = (p0, p1, p2)
        for c, (a, bb) in enumerate(((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
            y2[c] = p[a] * p[bb] - (1.0 / 3.0 if a == bb else 0.0)
        for c, (a, bb, cc) in enumerate(((0, 0, 0), (0, 0, 1), (0, 0, 2), (0, 1, 1), (0, 1, 2), (0, 2, 2),
                                          (1, 1, 1), (1, 1, 2), (1, 2, 2), (2, 2, 2))):
            tr = (p[a] if bb == cc else 0.0) + (p[bb] if a == cc else 0.0) + (p[cc] if a == bb else 0.0)
            y3[c] = p[a] * p[bb] * p[cc] - 0.2 * tr
        for c in range(6):
            e2s[c, j] = amps[j, 2] * y2[c]
            a3a[c, j] = amps[j, 4] * y2[c]
        for c in range(3):
            v3t[c, j] = amps[j, 3] * p[c]
        for c in range(10):
            s3s[c, j] = amps[j, 5] * y3[c]
            b4a[c, j] = amps[j, 6] * y3[c]
    vel[:] = 0.0
    omg[:] = 0.0
    if n > 1:
        rigid_body_serial(pos, force, torque, e2s, v3t, a3a, s3s, b4a, flags, b, eta, vel, omg)
    for j in range(n):
        for c in range(3):
            vel[c, j] += mu_t * force[c, j] + amps[j, 0] * ori[c, j]
            omg[c, j] += mu_r * torque[c, j] + amps[j, 1] * ori[c, j]
    return True


@jit(parallel=True, fastmath=SAFE_FASTMATH)
def flow_kernel(points, pos, force, torque, e2s, v3t, a3a, s3s, b4a, flags, b, eta, vel, prs):
    """Fluid velocity vel (3, P) and pressure prs (P,) at field points from N spheres.

    Points inside a sphere (r < b (1 - 1e-12)) get NaN.
    """
    npt = points.shape[1]
    n = pos.shape[1]
    c8 = 1.0 / (8.0 * math.pi * eta)
    c4 = 1.0 / (4.0 * math.pi)
    b2 = b * b
    b3 = b2 * b
    b4 = b2 * b2
    b5 = b4 * b
    inside_r2 = b2 * (1.0 - 1e-12) ** 2
    hf, ht, h2s, h3t, h3a, h3s, h4a = flags[0], flags[1], flags[2], flags[3], flags[4], flags[5], flags[6]
    for p in prange(npt):
        xi, yi, zi = points[0, p], points[1, p], points[2, p]
        vx = vy = vz = 0.0
        pr = 0.0
        inside = 0
        for j in range(n):
            dx = xi - pos[0, j]
            dy = yi - pos[1, j]
            dz = zi - pos[2, j]
            r2 = dx * dx + dy * dy + dz * dz
            inside += r2 < inside_r2
            idr, idr2, idr3, idr5, idr7 = _inverse_powers(r2)
            if hf:  # Stokes' translating sphere F^0 G
                fx, fy, fz = force[0, j], force[1, j], force[2, j]
                xf = dx * fx + dy * fy + dz * fz
                a = c8 * (idr + b2 * idr3 / 3.0)
                c = c8 * (idr3 - b2 * idr5) * xf
                vx += a * fx + c * dx
                vy += a * fy + c * dy
                vz += a * fz + c * dz
                pr += c4 * xf * idr3
            if ht:
                cx, cy, cz = _cross(torque[0, j], torque[1, j], torque[2, j], dx, dy, dz)
                vx += c8 * idr3 * cx
                vy += c8 * idr3 * cy
                vz += c8 * idr3 * cz
            if h2s:
                ex, ey, ez, phi, gx, gy, gz = _phi2(e2s, j, dx, dy, dz, idr2, idr5)
                p1 = 2.5 * b2 * phi
                vx += p1 * dx + 0.5 * b4 * gx
                vy += p1 * dy + 0.5 * b4 * gy
                vz += p1 * dz + 0.5 * b4 * gz
                pr += 5.0 * eta * b2 * phi
            if h3t:
                ux, uy, uz = _flow_3t(v3t, j, dx, dy, dz, idr3, idr5, b3)
                vx += ux
                vy += uy
                vz += uz
            if h3a:
                ax_, ay_, az_ = _sym2_dot(a3a, j, dx, dy, dz)
                ux, uy, uz = _swirl(ax_, ay_, az_, dx, dy, dz, -(b3 / 9.0) * idr5)
                vx += ux
                vy += uy
                vz += uz
            if h3s:
                sx, sy, sz, psi, gx, gy, gz = _psi3(s3s, j, dx, dy, dz, idr2, idr7)
                cg = (5.0 / 48.0) * b5 - (35.0 / 720.0) * b3 * r2
                cx = (7.0 / 18.0) * b3 * psi
                vx += cg * gx + cx * dx
                vy += cg * gy + cx * dy
                vz += cg * gz + cx * dz
                pr += (35.0 / 24.0) * eta * b3 * psi
            if h4a:
                sx, sy, sz = _sym3_dot(b4a, j, dx, dy, dz)
                ux, uy, uz = _swirl(sx, sy, sz, dx, dy, dz, -(b4 / 60.0) * idr7)
                vx += ux
                vy += uy
                vz += uz
        if inside > 0:
            vx = vy = vz = pr = np.nan
        vel[0, p] = vx
        vel[1, p] = vy
        vel[2, p] = vz
        prs[p] = pr


# ------------------------------------------------------------------------ kernels of Unbounded(...).kernels
@jit(inline="always")
def _inplane_pair(r, b, eta):
    """RPY pair functions at distance r: (a, c) of mu^TT, m of mu^RT, a_R of mu^RR_zz, drift magnitude."""
    if r >= 2 * b:
        a = (1 / r + 2 * b * b / (3 * r**3)) / (8 * math.pi * eta)
        c = (1 / r - 2 * b * b / r**3) / (8 * math.pi * eta)
        m = 1 / (8 * math.pi * eta * r * r)
        ar = -1 / (16 * math.pi * eta * r**3)
        d = (1 / (r * r) - 2 * b * b / r**4) / (8 * math.pi * eta)
    else:
        a = (1 - 9 * r / (32 * b)) / (6 * math.pi * eta * b)
        c = (3 * r / (32 * b)) / (6 * math.pi * eta * b)
        m = (r / b - 3 * r * r / (8 * b * b)) / (16 * math.pi * eta * b * b)
        ar = (1 - 27 * r / (32 * b) + 5 * r**3 / (64 * b**3)) / (8 * math.pi * eta * b**3)
        d = 1 / (64 * math.pi * eta * b * b)
    return a, c, m, ar, d


@kernel
def inplane_mobility(xy, params, out, drift):
    """Monolayer in the plane z = const: fill ``out`` (3N, 3N) with the RPY mobility (overlap form for r < 2b) on
    ``(x_1, y_1, ..., x_N, y_N, theta_1, ..., theta_N)`` and ``drift`` (2N,) with the in-plane Ito drift
    ``div_2D`` of its translational part, ``sum_j (1/r^2 - 2 b^2/r^4) n_ij/(8 pi eta)`` (r >= 2b; ``n/(64 pi eta
    b^2)`` inside); ``xy`` (N, 2) [length], ``params = [b, eta]``."""
    b, eta = params[0], params[1]
    n = xy.shape[0]
    mu_t = 1 / (6 * math.pi * eta * b)
    mu_r = 1 / (8 * math.pi * eta * b**3)
    out[:, :] = 0.0
    drift[:] = 0.0
    for i in range(n):
        out[2 * i, 2 * i] = mu_t
        out[2 * i + 1, 2 * i + 1] = mu_t
        out[2 * n + i, 2 * n + i] = mu_r
        for j in range(n):
            if j == i:
                continue
            dx, dy = xy[i, 0] - xy[j, 0], xy[i, 1] - xy[j, 1]
            r = math.sqrt(dx * dx + dy * dy)
            nx, ny = dx / r, dy / r
            a, c, m, ar, d = _inplane_pair(r, b, eta)
            out[2 * i, 2 * j] = a + c * nx * nx
            out[2 * i, 2 * j + 1] = c * nx * ny
            out[2 * i + 1, 2 * j] = c * nx * ny
            out[2 * i + 1, 2 * j + 1] = a + c * ny * ny
            # Omega_z,i = -m (n x F_j)_z = -m (nx Fy - ny Fx); V_i = -m (n x T_j z) = m T (-ny, nx)
            out[2 * n + i, 2 * j] = m * ny
            out[2 * n + i, 2 * j + 1] = -m * nx
            out[2 * i, 2 * n + j] = -m * ny
            out[2 * i + 1, 2 * n + j] = m * nx
            out[2 * n + i, 2 * n + j] = ar
            drift[2 * i] += d * nx
            drift[2 * i + 1] += d * ny


@kernel
def inplane_pair_velocity(xy, fx, fy, tz, params, kT, out):
    """Two-body part ``(U_x, U_y, W_z)`` (N, 3) of the velocity of every sphere of one monolayer configuration
    ``xy`` (N, 2) with in-plane forces ``fx, fy`` (N,) and torques ``tz`` (N,): ``M.(F, T)`` minus the self terms
    ``mu_T F``, ``mu_R T``, plus ``kT div_2D M`` (:func:`inplane_mobility`)."""
    b, eta = params[0], params[1]
    n = xy.shape[0]
    mu_t = 1 / (6 * math.pi * eta * b)
    mu_r = 1 / (8 * math.pi * eta * b**3)
    mob = np.empty((3 * n, 3 * n))
    drift = np.empty(2 * n)
    gen = np.empty(3 * n)
    inplane_mobility(xy, params, mob, drift)
    for i in range(n):
        gen[2 * i], gen[2 * i + 1], gen[2 * n + i] = fx[i], fy[i], tz[i]
    v = mob @ gen
    for i in range(n):  # remove the self terms
        out[i, 0] = v[2 * i] - mu_t * fx[i] + kT * drift[2 * i]
        out[i, 1] = v[2 * i + 1] - mu_t * fy[i] + kT * drift[2 * i + 1]
        out[i, 2] = v[2 * n + i] - mu_r * tz[i]


@kernel
def translational_mobility(pos, params, out):
    """RPY translational mobility (3N, 3N) of positions (N, 3), overlap form for r < 2b; ``params = [b, eta]``."""
    b, eta = params[0], params[1]
    n = pos.shape[0]
    mu_t = 1 / (6 * math.pi * eta * b)
    out[:, :] = 0.0
    for i in range(n):
        for a in range(3):
            out[3 * i + a, 3 * i + a] = mu_t
        for j in range(n):
            if j == i:
                continue
            d0, d1, d2 = pos[i, 0] - pos[j, 0], pos[i, 1] - pos[j, 1], pos[i, 2] - pos[j, 2]
            r = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
            if r >= 2 * b:
                aa = (1 / r + 2 * b * b / (3 * r**3)) / (8 * math.pi * eta)
                cc = (1 / r - 2 * b * b / r**3) / (8 * math.pi * eta)
            else:
                aa = (1 - 9 * r / (32 * b)) / (6 * math.pi * eta * b)
                cc = (3 * r / (32 * b)) / (6 * math.pi * eta * b)
            nv = (d0 / r, d1 / r, d2 / r)
            for a in range(3):
                for c in range(3):
                    out[3 * i + a, 3 * j + c] = cc * nv[a] * nv[c] + (aa if a == c else 0.0)


@kernel
def slip_pair_velocity(pos, p, params, v2s, v4a, out):
    """Velocity (N, 3) of every sphere from the uniaxial 2s and 4a slip (one orientation p (3,)) of the others,
    cut at r < 2b: ``pi^(T,2s).V^(2s) = V2s [(5/2) b^2 x phi + (4/3) b^4 grad phi]``, ``phi = x.Y2(p).x/r^5``;
    ``pi^(T,4a).V^(4a) = -V4a b^4 [(p.x)^2 - r^2/5] (x x p)/(60 r^7)``."""
    b = params[0]
    n = pos.shape[0]
    y2 = np.empty((3, 3))
    for a in range(3):
        for c in range(3):
            y2[a, c] = p[a] * p[c] - (1.0 / 3.0 if a == c else 0.0)
    out[:, :] = 0.0
    for i in range(n):
        for j in range(n):
            if j == i:
                continue
            x = np.empty(3)
            for a in range(3):
                x[a] = pos[i, a] - pos[j, a]
            r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2]
            r = math.sqrt(r2)
            if r < 2 * b:
                continue
            if v2s != 0.0:
                ex = y2 @ x
                phi = (x[0] * ex[0] + x[1] * ex[1] + x[2] * ex[2]) / r**5
                for a in range(3):
                    grad = 2 * ex[a] / r**5 - 5 * phi * x[a] / r2
                    out[i, a] += v2s * (2.5 * b * b * x[a] * phi + (4.0 / 3.0) * b**4 * grad)
            if v4a != 0.0:
                px = p[0] * x[0] + p[1] * x[1] + p[2] * x[2]
                f = -v4a * b**4 * (px * px - r2 / 5) / (60 * r**7)
                out[i, 0] += f * (x[1] * p[2] - x[2] * p[1])
                out[i, 1] += f * (x[2] * p[0] - x[0] * p[2])
                out[i, 2] += f * (x[0] * p[1] - x[1] * p[0])


@kernel(inline="always")
def pressure_pair(w, x0, x1, x2, r2, f0, f1, f2, E, S, params):
    """Pressure at offset ``x = (x0, x1, x2)`` (``r2 = |x|^2``) from ``w`` spheres with body force ``f`` and the 2s,
    3s tensors ``E`` (3, 3), ``S`` (3, 3, 3): ``(w F.x/(4 pi r^3), w [5 eta b^2 x.E.x/r^5 + (35/24) eta b^3
    S:xxx/r^7])`` (force part, slip part); ``params = [b, eta]``."""
    b, eta = params[0], params[1]
    c2 = 5.0 * eta * b * b
    c3 = (35.0 / 24.0) * eta * b**3
    r = np.sqrt(r2)
    ir3 = 1.0 / (r2 * r)
    pf = w * (f0 * x0 + f1 * x1 + f2 * x2) * ir3 / (4 * np.pi)
    xs = (x0, x1, x2)
    exx = 0.0
    sxxx = 0.0
    for a in range(3):
        for c in range(3):
            exx += E[a, c] * xs[a] * xs[c]
            for d in range(3):
                sxxx += S[a, c, d] * xs[a] * xs[c] * xs[d]
    return pf, w * (c2 * exx * ir3 / r2 + c3 * sxxx * ir3 / (r2 * r2))


class UnboundedKernels(NamedTuple):
    """The compiled kernels of :class:`particles.Unbounded` (``fluid.kernels``); every one takes ``params``."""

    params: np.ndarray
    inplane_mobility: object
    inplane_pair_velocity: object
    translational_mobility: object
    slip_pair_velocity: object
    pressure_pair: object


def unbounded_kernels(b: float, eta: float) -> UnboundedKernels:
    return UnboundedKernels(np.array([float(b), float(eta)]), inplane_mobility, inplane_pair_velocity,
                            translational_mobility, slip_pair_velocity, pressure_pair)
