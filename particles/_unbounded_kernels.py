"""Compiled matrix-free actions for the unbounded fluid (numba, parallel over receivers).

One fused O(N^2) pass evaluates every pair term at once: RPY mobilities (far form; the overlap
correction for r < 2b is added by the caller from a neighbour list) and the propulsion of all slip
modes, or the flow and pressure at field points. Inputs are structure-of-arrays (component, N) so the
inner loop vectorises. Formulas: :mod:`particles.greens.unbounded` (the numpy references, tested
against each other in tests/particles/test_unbounded.py).

Tensor storage here: E, A (2s, 3a) as symmetric 6-vectors (xx, xy, xz, yy, yz, zz); S, B (3s, 4a) as
symmetric 10-vectors (xxx, xxy, xxz, xyy, xyz, xzz, yyy, yyz, yzz, zzz).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from ._jit import jit


@jit(inline="always")
def _sym2_dot(e, j, dx, dy, dz):
    ax = e[0, j] * dx + e[1, j] * dy + e[2, j] * dz
    ay = e[1, j] * dx + e[3, j] * dy + e[4, j] * dz
    az = e[2, j] * dx + e[4, j] * dy + e[5, j] * dz
    return ax, ay, az


@jit(inline="always")
def _sym3_dot(s, j, dx, dy, dz):
    xx, xy, xz, yy, yz, zz = dx * dx, dx * dy, dx * dz, dy * dy, dy * dz, dz * dz
    ax = s[0, j] * xx + s[3, j] * yy + s[5, j] * zz + 2.0 * (s[1, j] * xy + s[2, j] * xz + s[4, j] * yz)
    ay = s[1, j] * xx + s[6, j] * yy + s[8, j] * zz + 2.0 * (s[3, j] * xy + s[4, j] * xz + s[7, j] * yz)
    az = s[2, j] * xx + s[7, j] * yy + s[9, j] * zz + 2.0 * (s[4, j] * xy + s[5, j] * xz + s[8, j] * yz)
    return ax, ay, az


@jit(parallel=True)
def rigid_body_kernel(pos, force, torque, e2s, v3t, a3a, s3s, b4a, flags, b, eta, vel, omg):
    """Add pair contributions (j != i) to vel, omg (3, N): mobility (far RPY) and propulsion.

    flags: int array [has_F, has_T, has_2s, has_3t, has_3a, has_3s, has_4a].
    """
    n = pos.shape[1]
    c8 = 1.0 / (8.0 * math.pi * eta)
    c16 = 1.0 / (16.0 * math.pi * eta)
    b2 = b * b
    b3 = b2 * b
    b4 = b2 * b2
    b5 = b4 * b
    hf, ht, h2s, h3t, h3a, h3s, h4a = flags[0], flags[1], flags[2], flags[3], flags[4], flags[5], flags[6]
    for i in prange(n):
        xi, yi, zi = pos[0, i], pos[1, i], pos[2, i]
        vx = vy = vz = 0.0
        wx = wy = wz = 0.0
        for j in range(n):
            dx = xi - pos[0, j]
            dy = yi - pos[1, j]
            dz = zi - pos[2, j]
            r2 = dx * dx + dy * dy + dz * dz
            idr = 1.0 / math.sqrt(r2) if r2 > 0.0 else 0.0
            idr2 = idr * idr
            idr3 = idr2 * idr
            idr5 = idr3 * idr2
            idr7 = idr5 * idr2
            if hf:
                fx, fy, fz = force[0, j], force[1, j], force[2, j]
                xf = dx * fx + dy * fy + dz * fz
                a = c8 * (idr + (2.0 / 3.0) * b2 * idr3)
                c = c8 * (idr3 - 2.0 * b2 * idr5) * xf
                vx += a * fx + c * dx
                vy += a * fy + c * dy
                vz += a * fz + c * dz
                wx += c8 * idr3 * (fy * dz - fz * dy)
                wy += c8 * idr3 * (fz * dx - fx * dz)
                wz += c8 * idr3 * (fx * dy - fy * dx)
            if ht:
                tx, ty, tz = torque[0, j], torque[1, j], torque[2, j]
                vx += c8 * idr3 * (ty * dz - tz * dy)
                vy += c8 * idr3 * (tz * dx - tx * dz)
                vz += c8 * idr3 * (tx * dy - ty * dx)
                xt = 3.0 * (dx * tx + dy * ty + dz * tz) * idr5
                wx += c16 * (xt * dx - tx * idr3)
                wy += c16 * (xt * dy - ty * idr3)
                wz += c16 * (xt * dz - tz * idr3)
            if h2s:
                ex, ey, ez = _sym2_dot(e2s, j, dx, dy, dz)
                phi = (ex * dx + ey * dy + ez * dz) * idr5
                gx = 2.0 * ex * idr5 - 5.0 * phi * dx * idr2
                gy = 2.0 * ey * idr5 - 5.0 * phi * dy * idr2
                gz = 2.0 * ez * idr5 - 5.0 * phi * dz * idr2
                p1 = 2.5 * b2 * phi
                p2 = (4.0 / 3.0) * b4
                vx += p1 * dx + p2 * gx
                vy += p1 * dy + p2 * gy
                vz += p1 * dz + p2 * gz
                q = -2.5 * b2 * idr5
                wx += q * (dy * ez - dz * ey)
                wy += q * (dz * ex - dx * ez)
                wz += q * (dx * ey - dy * ex)
            if h3t:
                ux, uy, uz = v3t[0, j], v3t[1, j], v3t[2, j]
                xv = 3.0 * (dx * ux + dy * uy + dz * uz) * idr5
                k = b3 / 45.0
                vx += k * (xv * dx - ux * idr3)
                vy += k * (xv * dy - uy * idr3)
                vz += k * (xv * dz - uz * idr3)
            if h3a:
                ax_, ay_, az_ = _sym2_dot(a3a, j, dx, dy, dz)
                q = -(b3 / 9.0) * idr5
                vx += q * (dy * az_ - dz * ay_)
                vy += q * (dz * ax_ - dx * az_)
                vz += q * (dx * ay_ - dy * ax_)
                phi = (ax_ * dx + ay_ * dy + az_ * dz) * idr5
                k = -(b3 / 18.0)
                wx += k * (2.0 * ax_ * idr5 - 5.0 * phi * dx * idr2)
                wy += k * (2.0 * ay_ * idr5 - 5.0 * phi * dy * idr2)
                wz += k * (2.0 * az_ * idr5 - 5.0 * phi * dz * idr2)
            if h3s:
                sx, sy, sz = _sym3_dot(s3s, j, dx, dy, dz)
                psi = (sx * dx + sy * dy + sz * dz) * idr7
                gx = 3.0 * sx * idr7 - 7.0 * psi * dx * idr2
                gy = 3.0 * sy * idr7 - 7.0 * psi * dy * idr2
                gz = 3.0 * sz * idr7 - 7.0 * psi * dz * idr2
                cg = (25.0 / 72.0) * b5 - (7.0 / 144.0) * b3 * r2
                cx = (7.0 / 18.0) * b3 * psi
                vx += cg * gx + cx * dx
                vy += cg * gy + cx * dy
                vz += cg * gz + cx * dz
                q = -(35.0 / 48.0) * b3 * idr7
                wx += q * (dy * sz - dz * sy)
                wy += q * (dz * sx - dx * sz)
                wz += q * (dx * sy - dy * sx)
            if h4a:
                sx, sy, sz = _sym3_dot(b4a, j, dx, dy, dz)
                q = -(b4 / 60.0) * idr7
                vx += q * (dy * sz - dz * sy)
                vy += q * (dz * sx - dx * sz)
                vz += q * (dx * sy - dy * sx)
                psi = (sx * dx + sy * dy + sz * dz) * idr7
                k = -(b4 / 120.0)
                wx += k * (3.0 * sx * idr7 - 7.0 * psi * dx * idr2)
                wy += k * (3.0 * sy * idr7 - 7.0 * psi * dy * idr2)
                wz += k * (3.0 * sz * idr7 - 7.0 * psi * dz * idr2)
        vel[0, i] += vx
        vel[1, i] += vy
        vel[2, i] += vz
        omg[0, i] += wx
        omg[1, i] += wy
        omg[2, i] += wz


@jit(parallel=True)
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
            idr = 1.0 / math.sqrt(r2) if r2 > 0.0 else 0.0
            idr2 = idr * idr
            idr3 = idr2 * idr
            idr5 = idr3 * idr2
            idr7 = idr5 * idr2
            if hf:
                fx, fy, fz = force[0, j], force[1, j], force[2, j]
                xf = dx * fx + dy * fy + dz * fz
                a = c8 * (idr + b2 * idr3 / 3.0)
                c = c8 * (idr3 - b2 * idr5) * xf
                vx += a * fx + c * dx
                vy += a * fy + c * dy
                vz += a * fz + c * dz
                pr += c4 * xf * idr3
            if ht:
                tx, ty, tz = torque[0, j], torque[1, j], torque[2, j]
                vx += c8 * idr3 * (ty * dz - tz * dy)
                vy += c8 * idr3 * (tz * dx - tx * dz)
                vz += c8 * idr3 * (tx * dy - ty * dx)
            if h2s:
                ex, ey, ez = _sym2_dot(e2s, j, dx, dy, dz)
                phi = (ex * dx + ey * dy + ez * dz) * idr5
                gx = 2.0 * ex * idr5 - 5.0 * phi * dx * idr2
                gy = 2.0 * ey * idr5 - 5.0 * phi * dy * idr2
                gz = 2.0 * ez * idr5 - 5.0 * phi * dz * idr2
                p1 = 2.5 * b2 * phi
                vx += p1 * dx + 0.5 * b4 * gx
                vy += p1 * dy + 0.5 * b4 * gy
                vz += p1 * dz + 0.5 * b4 * gz
                pr += 5.0 * eta * b2 * phi
            if h3t:
                ux, uy, uz = v3t[0, j], v3t[1, j], v3t[2, j]
                xv = 3.0 * (dx * ux + dy * uy + dz * uz) * idr5
                k = b3 / 45.0
                vx += k * (xv * dx - ux * idr3)
                vy += k * (xv * dy - uy * idr3)
                vz += k * (xv * dz - uz * idr3)
            if h3a:
                ax_, ay_, az_ = _sym2_dot(a3a, j, dx, dy, dz)
                q = -(b3 / 9.0) * idr5
                vx += q * (dy * az_ - dz * ay_)
                vy += q * (dz * ax_ - dx * az_)
                vz += q * (dx * ay_ - dy * ax_)
            if h3s:
                sx, sy, sz = _sym3_dot(s3s, j, dx, dy, dz)
                psi = (sx * dx + sy * dy + sz * dz) * idr7
                gx = 3.0 * sx * idr7 - 7.0 * psi * dx * idr2
                gy = 3.0 * sy * idr7 - 7.0 * psi * dy * idr2
                gz = 3.0 * sz * idr7 - 7.0 * psi * dz * idr2
                cg = (5.0 / 48.0) * b5 - (35.0 / 720.0) * b3 * r2
                cx = (7.0 / 18.0) * b3 * psi
                vx += cg * gx + cx * dx
                vy += cg * gy + cx * dy
                vz += cg * gz + cx * dz
                pr += (35.0 / 24.0) * eta * b3 * psi
            if h4a:
                sx, sy, sz = _sym3_dot(b4a, j, dx, dy, dz)
                q = -(b4 / 60.0) * idr7
                vx += q * (dy * sz - dz * sy)
                vy += q * (dz * sx - dx * sz)
                vz += q * (dx * sy - dy * sx)
        if inside > 0:
            vx = vy = vz = pr = np.nan
        vel[0, p] = vx
        vel[1, p] = vy
        vel[2, p] = vz
        prs[p] = pr
