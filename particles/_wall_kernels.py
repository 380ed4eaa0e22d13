"""Compiled matrix-free pair part of the rigid-body motion next to a no-slip wall (numba, parallel over
receivers): the direct (unbounded) pairs and the images, in one kernel (:func:`pair_kernel`), so that
:meth:`particles.plane.Wall.rigid_body_motion` makes one parallel pass over the receivers for both.

For every receiver i, over every source j (the self pair j = i included for the images: the image of a sphere acts
on the sphere itself; excluded for the direct terms):

* direct pairs: the far RPY mobilities and the slip flows of :func:`particles._unbounded_kernels.rigid_body_kernel`
  (the same formulas, in units of b and the trace-free storage below; the one-body terms and the overlap form
  of close pairs are added by the caller, as :meth:`particles.Unbounded.rigid_body_motion` does);
* forces and torques: the wall parts of the Rotne-Prager-Blake mobilities, the closed forms of
  :mod:`particles.greens.wall` (``image_tt``, ``image_rt``, ``image_tr = image_rt(y, x)^T``, ``image_rr``) written
  out as scalar code;
* slip modes 2s, 3t, 3a, 3s, 4a: the Faxen velocities of the Lorentz images (:mod:`particles.greens.reflection`),
  ``V = w + (b^2/(6 eta)) grad q``, ``Omega = curl w/2`` at the receiver ``x`` with (``M = diag(1, 1, -1)``,
  ``U, G = grad U, H = grad grad U, P, grad P, grad grad P`` the free flow and pressure of the source at
  ``d = M x - y``, ``z = x_z``)::

      w = -U + 2 z M.G_z. + (z^2/eta) M.grad P
      grad q = M.grad P - 2 (d_z P) e_z - 2 z M.(grad grad P)_z. - 4 eta M.H_zz.
      Omega = curl w/2 = (-(G_xz + 3 G_zy + 2 z P_y/eta), G_xz + 3 G_zx + 2 z P_x/eta, G_xy - G_yx)/2
      (G_ab = d_b U_a; the terms z M H_z M and z^2 M HP M of grad w are symmetric and drop out of the curl).

  Only 21 numbers of the free flow enter (``U``, ``G``, ``grad P``, ``d_z grad P``, ``d_z grad U_z``; pressures
  divided by eta), in 12 combinations independent of the receiver height (:func:`_free_quantities`), combined
  with the receiver height per pair into V and b Omega (:func:`_pair_outputs`: six running sums instead of twelve,
  fewer live registers in the long loop body). Their closed forms are generated with sympy by :func:`_generate`
  (the free flows written through contracted tensors ``E.d``, ``E:dd``, ``S.d``, ``S:dd``, ``S:ddd`` whose
  derivatives are known, b = 1, then common subexpressions) and pasted between the GENERATED markers below;
  ``python -m particles._wall_kernels`` rewrites that block and its self-only twin
  (``tests/particles/test_wall_kernels.py`` checks that both are up to date, slow).

Units: the kernel works in units of the radius (positions / b, forces / (8 pi eta b), torques / (8 pi eta b^2), the
slip velocities as they are), so no power of b is left in the loops; :func:`pair_motion` scales in and out.
Per receiver the kernel first computes the inverse distances to every source (direct and image; a short loop
of square roots), then makes one pass over the sources for the forces and torques and one for the slip modes
(direct and image each). Flags select the terms, as flat ``if`` statements in the loops on purpose (see
:func:`pair_kernel`).

Lone spheres (:meth:`particles.plane.Wall.self_propulsion`): :func:`self_image_motion` evaluates only the j = i
term of the modes for every i (the same generated formulas at ``d = (0, 0, -2 z_i)``), parallel over i, O(N).

Tensor storage: 3t as (3, N); 2s and 3a as their 5 independent symmetric trace-free components
(xx, xy, xz, yy, yz); 3s and 4a as 7 (xxx, xxy, xxz, xyy, xyz, yyy, yyz); the rest follow from the zero traces
(:func:`mode_arrays`). The inputs must be symmetric and trace-free, as ``SlipModes.full`` is.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import prange

from ._jit import SAFE_FASTMATH, jit

#: the kernel's mode slots, in the order of the flags ``[F, T, 2s, 3t, 3a, 3s, 4a]``
KERNEL_MODES = ("2s", "3t", "3a", "3s", "4a")
#: modes whose wall images Wall.rigid_body_motion takes from the kernel (any other: numpy path)
COMPILED_MODES = KERNEL_MODES
_STF2 = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2))
_STF3 = ((0, 0, 0), (0, 0, 1), (0, 0, 2), (0, 1, 1), (0, 1, 2), (1, 1, 1), (1, 1, 2))
#: receivers per chunk of the dynamic schedule of :func:`pair_kernel`
_CHUNK = 8
_NCOMP = {"2s": 5, "3t": 3, "3a": 5, "3s": 7, "4a": 7}


def mode_arrays(modes, which=KERNEL_MODES):
    """Kernel inputs (arrays (k, N) in the storage of the module docstring, int flags (5,)) of the modes in
    ``which`` that are non-zero; absent modes get (k, 1) zeros and flag 0."""
    arrays, flags = [], np.zeros(5, dtype=np.int64)
    for m, mode in enumerate(KERNEL_MODES):
        arr = np.zeros((_NCOMP[mode], 1))
        if modes is not None and mode in which and np.any(modes.compact(mode)):
            full = modes.full(mode)
            idx = ((0,), (1,), (2,)) if mode == "3t" else (_STF2 if mode in ("2s", "3a") else _STF3)
            arr = np.ascontiguousarray(np.stack([full[(slice(None),) + k] for k in idx]))
            flags[m] = 1
        arrays.append(arr)
    return arrays, flags


@jit(parallel=True, fastmath=SAFE_FASTMATH)
def pair_kernel(pos, force, torque, e2s, v3t, a3a, s3s, b4a, flags, vel, omg):
    """Add to vel, omg (3, N) the direct pair terms (j != i, far RPY and slip flows, as
    :func:`particles._unbounded_kernels.rigid_body_kernel`) and the image terms (every j, self included) of
    every source, parallel over the receivers i, all in units of the radius (b = 1). Per receiver: the inverse
    distances to every source (direct and image) first, then one pass over the sources for the forces and torques
    (direct and image) and one for the slip modes (direct and image, one long loop body); each flag guards one
    term (flat ``if``s in the source loops: nested conditions or ``or`` there keep LLVM from vectorising the loop
    in its first optimisation, which is the code a process that compiled the kernel runs, unlike the cached copy).

    pos (3, N) / b with heights > 0; force (3, N) / (8 pi eta b), torque (3, N) / (8 pi eta b^2); modes as
    :func:`mode_arrays` (velocities, unscaled); flags int (14,): ``[F, T, 2s, 3t, 3a, 3s, 4a]`` for the direct
    terms, then the same seven for the images. Adds V to vel and b Omega to omg.
    """
    n = pos.shape[1]
    df, dt, d2s, d3t, d3a, d3s, d4a = flags[0], flags[1], flags[2], flags[3], flags[4], flags[5], flags[6]
    hf, ht, h2s, h3t, h3a, h3s, h4a = flags[7], flags[8], flags[9], flags[10], flags[11], flags[12], flags[13]
    hd = df + dt + d2s + d3t + d3a + d3s + d4a
    hm = h2s + h3t + h3a + h3s + h4a
    for i in prange(n):
        xi, yi, zi = pos[0, i], pos[1, i], pos[2, i]
        z = zi
        vx = vy = vz = 0.0
        wx = wy = wz = 0.0
        # inverse distances first (a short loop of square roots; the long loop below then has no sqrt latency)
        sc = np.empty(n)  # 1/|M x_i - x_j| (images)
        sd = np.empty(n)  # 1/|x_i - x_j|, 0 for j = i (direct)
        for j in range(n):
            d1 = xi - pos[0, j]
            d2 = yi - pos[1, j]
            d3 = zi + pos[2, j]
            sc[j] = 1.0 / math.sqrt(d1 * d1 + d2 * d2 + d3 * d3)
        if hd:
            for j in range(n):
                d1 = xi - pos[0, j]
                d2 = yi - pos[1, j]
                d3 = zi - pos[2, j]
                r2 = d1 * d1 + d2 * d2 + d3 * d3
                sd[j] = 1.0 / math.sqrt(r2) if r2 > 0.0 else 0.0
        else:
            sd[:] = 0.0
        for j in range(n if df + dt + hf + ht else 0):  # forces and torques: direct pairs and images
            d1 = xi - pos[0, j]
            d2 = yi - pos[1, j]
            zj = pos[2, j]
            # ---- direct pairs (x = x_i - x_j; zero for j = i through idr = 0)
            dz = zi - zj
            idr = sd[j]
            idr2 = idr * idr
            idr3 = idr2 * idr
            idr5 = idr3 * idr2
            idr7 = idr5 * idr2
            if df:  # RPY F^0_i F^0_j G and the rotlet of a Stokeslet
                fx, fy, fz = force[0, j], force[1, j], force[2, j]
                xf = d1 * fx + d2 * fy + dz * fz
                a = idr + (2.0 / 3.0) * idr3
                c = (idr3 - 2.0 * idr5) * xf
                vx += a * fx + c * d1
                vy += a * fy + c * d2
                vz += a * fz + c * dz
                wx += idr3 * (fy * dz - fz * d2)
                wy += idr3 * (fz * d1 - fx * dz)
                wz += idr3 * (fx * d2 - fy * d1)
            if dt:
                tx, ty, tz = torque[0, j], torque[1, j], torque[2, j]
                vx += idr3 * (ty * dz - tz * d2)
                vy += idr3 * (tz * d1 - tx * dz)
                vz += idr3 * (tx * d2 - ty * d1)
                xt = 1.5 * (d1 * tx + d2 * ty + dz * tz) * idr5
                wx += xt * d1 - 0.5 * tx * idr3
                wy += xt * d2 - 0.5 * ty * idr3
                wz += xt * dz - 0.5 * tz * idr3
            # ---- images: d = M x_i - x_j = (d1, d2, d3), R = x_i - M x_j = (d1, d2, -d3), ir = 1/|d|
            d3 = -zi - zj
            ir = sc[j]
            ir2 = ir * ir
            ir3 = ir2 * ir
            ir4 = ir3 * ir
            ir5 = ir4 * ir
            ir6 = ir5 * ir
            ir7 = ir6 * ir
            ir8 = ir7 * ir
            ir9 = ir8 * ir
            ex, ey, ez = d1 * ir, d2 * ir, -d3 * ir
            ez2 = ez * ez
            if hf:  # Rotne-Prager-Blake wall parts (particles.greens.wall)
                hh = zj / (zi + zj)
                fx, fy, fz = force[0, j], force[1, j], force[2, j]
                q = hh * (1.0 - hh)
                f1 = -(3.0 * (1.0 + 2.0 * q * ez2) * ir + 2.0 * (1.0 - 3.0 * ez2) * ir3
                       - 2.0 * (1.0 - 5.0 * ez2) * ir5) / 3.0
                f2 = -(3.0 * (1.0 - 6.0 * q * ez2) * ir - 6.0 * (1.0 - 5.0 * ez2) * ir3
                       + 10.0 * (1.0 - 7.0 * ez2) * ir5) / 3.0
                f3 = 2.0 * ez * (3.0 * hh * (1.0 - 6.0 * (1.0 - hh) * ez2) * ir - 6.0 * (1.0 - 5.0 * ez2) * ir3
                                 + 10.0 * (2.0 - 7.0 * ez2) * ir5) / 3.0
                f4 = 2.0 * ez * (3.0 * hh * ir - 10.0 * ir5) / 3.0
                f5 = -4.0 * (3.0 * hh * hh * ez2 * ir + 3.0 * ez2 * ir3 + (2.0 - 15.0 * ez2) * ir5) / 3.0
                ef = ex * fx + ey * fy + ez * fz
                c = f2 * ef + f3 * fz
                vx += f1 * fx + c * ex
                vy += f1 * fy + c * ey
                vz += f1 * fz + c * ez + f4 * ef + f5 * fz
                g2 = 2.0 * (6.0 * hh * ez2 * ir2 + (1.0 - 10.0 * ez2) * ir4)
                g3 = -2.0 * ez * (3.0 * hh * ir2 - 5.0 * ir4)
                g4 = -2.0 * ez * (hh * ir2 - ir4)
                s = g2 * fz + g3 * ef  # along z x e = (-ey, ex, 0)
                wx += ir2 * (ey * fz - ez * fy) + s * ey - g4 * fy
                wy += ir2 * (ez * fx - ex * fz) - s * ex + g4 * fx
                wz += ir2 * (ex * fy - ey * fx)
            if ht:  # image_tr(x, y) T = image_rt(y, x)^T T: e' = (-ex, -ey, ez), hh' = x_z/(x_z + y_z)
                hp = zi / (zi + zj)
                tx, ty, tz = torque[0, j], torque[1, j], torque[2, j]
                g2 = 2.0 * (6.0 * hp * ez2 * ir2 + (1.0 - 10.0 * ez2) * ir4)
                g3 = -2.0 * ez * (3.0 * hp * ir2 - 5.0 * ir4)
                g4 = -2.0 * ez * (hp * ir2 - ir4)
                s = ey * tx - ex * ty  # (z x e').T
                # -g1 e' x T - g2 z s - g3 e' s - g4 z x T
                vx += ir2 * (ey * tz + ez * ty) + g3 * ex * s + g4 * ty
                vy += -ir2 * (ez * tx + ex * tz) + g3 * ey * s - g4 * tx
                vz += ir2 * (ex * ty - ey * tx) - g2 * s - g3 * ez * s
                k1 = (1.0 - 6.0 * ez2) * ir3 / 2.0
                et = ex * tx + ey * ty + ez * tz
                st = 3.0 * ir3 * (ex * ty - ey * tx)  # (z x e).T, times 3/|R|^3
                wx += k1 * tx - 1.5 * ir3 * ex * et - st * ey
                wy += k1 * ty - 1.5 * ir3 * ey * et + st * ex
                wz += k1 * tz - 1.5 * ir3 * ez * et + 3.0 * ez * ir3 * et
        # slip modes, direct and images: a second pass over the sources (one long loop body)
        for j in range(n if hm + d2s + d3t + d3a + d3s + d4a else 0):
            d1 = xi - pos[0, j]
            d2 = yi - pos[1, j]
            zj = pos[2, j]
            # ---- direct pairs of the modes (x = x_i - x_j; zero for j = i through idr = 0)
            dz = zi - zj
            idr = sd[j]
            idr2 = idr * idr
            idr3 = idr2 * idr
            idr5 = idr3 * idr2
            idr7 = idr5 * idr2
            if d2s:  # E.x, phi = x.E.x/r^5, grad phi; u = (5/2) x phi + (4/3) grad phi, swirl -(5/2) x x E.x/r^5
                exx, exy, exz, eyy, eyz = e2s[0, j], e2s[1, j], e2s[2, j], e2s[3, j], e2s[4, j]
                ax = exx * d1 + exy * d2 + exz * dz
                ay = exy * d1 + eyy * d2 + eyz * dz
                az = exz * d1 + eyz * d2 - (exx + eyy) * dz
                phi = (ax * d1 + ay * d2 + az * dz) * idr5
                p5 = 5.0 * phi * idr2
                vx += 2.5 * phi * d1 + (4.0 / 3.0) * (2.0 * ax * idr5 - p5 * d1)
                vy += 2.5 * phi * d2 + (4.0 / 3.0) * (2.0 * ay * idr5 - p5 * d2)
                vz += 2.5 * phi * dz + (4.0 / 3.0) * (2.0 * az * idr5 - p5 * dz)
                q = -2.5 * idr5
                wx += q * (d2 * az - dz * ay)
                wy += q * (dz * ax - d1 * az)
                wz += q * (d1 * ay - d2 * ax)
            if d3t:
                ux, uy, uz = v3t[0, j], v3t[1, j], v3t[2, j]
                xv = 3.0 * (d1 * ux + d2 * uy + dz * uz) * idr5
                vx += (xv * d1 - ux * idr3) / 45.0
                vy += (xv * d2 - uy * idr3) / 45.0
                vz += (xv * dz - uz * idr3) / 45.0
            if d3a:  # swirl -(1/9) x x A.x/r^5; Omega = -(1/18) grad(x.A.x/r^5)
                axx, axy, axz, ayy, ayz = a3a[0, j], a3a[1, j], a3a[2, j], a3a[3, j], a3a[4, j]
                ax = axx * d1 + axy * d2 + axz * dz
                ay = axy * d1 + ayy * d2 + ayz * dz
                az = axz * d1 + ayz * d2 - (axx + ayy) * dz
                phi = (ax * d1 + ay * d2 + az * dz) * idr5
                p5 = 5.0 * phi * idr2
                q = -(1.0 / 9.0) * idr5
                vx += q * (d2 * az - dz * ay)
                vy += q * (dz * ax - d1 * az)
                vz += q * (d1 * ay - d2 * ax)
                wx -= (2.0 * ax * idr5 - p5 * d1) / 18.0
                wy -= (2.0 * ay * idr5 - p5 * d2) / 18.0
                wz -= (2.0 * az * idr5 - p5 * dz) / 18.0
            if d3s:  # S:xx, psi = S:xxx/r^7, grad psi; u = cg grad psi + (7/18) x psi, swirl -(35/48) x x S:xx/r^7
                xx, xy, xz, yy, yz, zz = d1 * d1, d1 * d2, d1 * dz, d2 * d2, d2 * dz, dz * dz
                sxxx, sxxy, sxxz, sxyy, sxyz, syyy, syyz = (s3s[0, j], s3s[1, j], s3s[2, j], s3s[3, j],
                                                            s3s[4, j], s3s[5, j], s3s[6, j])
                sxzz, syzz, szzz = -sxxx - sxyy, -sxxy - syyy, -sxxz - syyz
                ax = sxxx * xx + sxyy * yy + sxzz * zz + 2.0 * (sxxy * xy + sxxz * xz + sxyz * yz)
                ay = sxxy * xx + syyy * yy + syzz * zz + 2.0 * (sxyy * xy + sxyz * xz + syyz * yz)
                az = sxxz * xx + syyz * yy + szzz * zz + 2.0 * (sxyz * xy + sxzz * xz + syzz * yz)
                psi = (ax * d1 + ay * d2 + az * dz) * idr7
                p7 = 7.0 * psi * idr2
                cg = 25.0 / 72.0 - (7.0 / 144.0) * (xx + yy + zz)
                cx = (7.0 / 18.0) * psi
                vx += cg * (3.0 * ax * idr7 - p7 * d1) + cx * d1
                vy += cg * (3.0 * ay * idr7 - p7 * d2) + cx * d2
                vz += cg * (3.0 * az * idr7 - p7 * dz) + cx * dz
                q = -(35.0 / 48.0) * idr7
                wx += q * (d2 * az - dz * ay)
                wy += q * (dz * ax - d1 * az)
                wz += q * (d1 * ay - d2 * ax)
            if d4a:  # swirl -(1/60) x x B:xx/r^7; Omega = -(1/120) grad(B:xxx/r^7)
                xx, xy, xz, yy, yz, zz = d1 * d1, d1 * d2, d1 * dz, d2 * d2, d2 * dz, dz * dz
                bxxx, bxxy, bxxz, bxyy, bxyz, byyy, byyz = (b4a[0, j], b4a[1, j], b4a[2, j], b4a[3, j],
                                                            b4a[4, j], b4a[5, j], b4a[6, j])
                bxzz, byzz, bzzz = -bxxx - bxyy, -bxxy - byyy, -bxxz - byyz
                ax = bxxx * xx + bxyy * yy + bxzz * zz + 2.0 * (bxxy * xy + bxxz * xz + bxyz * yz)
                ay = bxxy * xx + byyy * yy + byzz * zz + 2.0 * (bxyy * xy + bxyz * xz + byyz * yz)
                az = bxxz * xx + byyz * yy + bzzz * zz + 2.0 * (bxyz * xy + bxzz * xz + byzz * yz)
                psi = (ax * d1 + ay * d2 + az * dz) * idr7
                p7 = 7.0 * psi * idr2
                q = -(1.0 / 60.0) * idr7
                vx += q * (d2 * az - dz * ay)
                vy += q * (dz * ax - d1 * az)
                vz += q * (d1 * ay - d2 * ax)
                wx -= (3.0 * ax * idr7 - p7 * d1) / 120.0
                wy -= (3.0 * ay * idr7 - p7 * d2) / 120.0
                wz -= (3.0 * az * idr7 - p7 * dz) / 120.0
            # ---- images of the modes
            d3 = -zi - zj
            ir = sc[j]
            ir2 = ir * ir
            ir3 = ir2 * ir
            ir4 = ir3 * ir
            ir5 = ir4 * ir
            ir6 = ir5 * ir
            ir7 = ir6 * ir
            ir8 = ir7 * ir
            ir9 = ir8 * ir
            # Lorentz images of the modes, V = A + z B + z^2 M Q, b Omega = (-(W_x + 2 z Q_y), W_y + 2 z Q_x, W_z)/2
            # (module docstring, _free_quantities), summed per pair
            # ---- BEGIN GENERATED (python -m particles._wall_kernels) ----
            if h2s:
                t2s_0 = e2s[0, j]
                t2s_1 = e2s[1, j]
                t2s_2 = e2s[2, j]
                t2s_3 = e2s[3, j]
                t2s_4 = e2s[4, j]
                m2s_e1_0 = d1*t2s_0 + d2*t2s_1 + d3*t2s_2
                m2s_e1_1 = d1*t2s_1 + d2*t2s_3 + d3*t2s_4
                m2s_e1_2 = d1*t2s_2 + d2*t2s_4 + d3*(-t2s_0 - t2s_3)
                m2s_e0 = d1*m2s_e1_0 + d2*m2s_e1_1 + d3*m2s_e1_2
                m2s_c0 = ir5
                m2s_c1 = (5/2)*m2s_c0
                m2s_c2 = ir7
                m2s_c3 = m2s_c2*m2s_e0
                m2s_c4 = d1*m2s_c3
                m2s_c5 = d3*m2s_c2
                m2s_c6 = (10/3)*d3*m2s_c0 - 20/3*m2s_c5
                m2s_c7 = ir4
                m2s_c8 = ir6
                m2s_c9 = (35/2)*m2s_c8
                m2s_c10 = d3*m2s_c9
                m2s_c11 = (25/2)*d3*m2s_c7 - m2s_c10
                m2s_c12 = ir3
                m2s_c13 = d3*m2s_c12
                m2s_c14 = (5/2)*m2s_c2
                m2s_c15 = -5/2*m2s_c0 + m2s_c14
                m2s_c16 = -4/3*m2s_c11*m2s_c13 - 4/3*m2s_c15
                m2s_c17 = (4/3)*m2s_c0
                m2s_c18 = (50/3)*m2s_c5
                m2s_c19 = (5/2)*d3*m2s_c0 - d3*m2s_c14
                m2s_c20 = 4*m2s_c19
                m2s_c21 = z*(10*m2s_c0*m2s_e1_0 - 25*m2s_c4)
                m2s_c22 = d1*m2s_c12
                m2s_c23 = d3*m2s_e0
                m2s_c24 = -175/3*m2s_c23*m2s_c8 + (50/3)*m2s_c7*m2s_e1_2
                m2s_c25 = (25/2)*m2s_c7
                m2s_c26 = d3*m2s_c25*m2s_e0 - m2s_c10*m2s_e0 + 5*m2s_c7*m2s_e1_2
                m2s_c27 = m2s_c12*m2s_c26
                m2s_c28 = 2*m2s_c27
                m2s_c29 = -t2s_0 - t2s_3
                m2s_c30 = m2s_c9*m2s_e0
                m2s_c31 = m2s_c30 - 25/2*m2s_c7*m2s_e0
                m2s_c32 = -3*d3*ir2*m2s_c26 + 2*m2s_c11*m2s_e1_2 - m2s_c13*(-105*m2s_c0*m2s_c23 + 20*m2s_c12*m2s_e1_2 + 50*m2s_c13*m2s_e0) + 5*m2s_c29*m2s_c7 - m2s_c31
                m2s_c33 = d2*m2s_c3
                m2s_c34 = z*(10*m2s_c0*m2s_e1_1 - 25*m2s_c33)
                m2s_c35 = d2*m2s_c12
                m2s_c36 = m2s_c5*m2s_e0
                m2s_c37 = 2*m2s_c0
                m2s_c38 = (5/2)*d2*m2s_c0 - d2*m2s_c14
                m2s_c39 = 3*m2s_c19
                m2s_c40 = 5*m2s_c7
                m2s_c41 = m2s_c25*m2s_e0
                m2s_c42 = -d2*m2s_c30 + d2*m2s_c41 + m2s_c40*m2s_e1_1
                m2s_c43 = (5/2)*d1*m2s_c0 - d1*m2s_c14
                m2s_c44 = -d1*m2s_c30 + d1*m2s_c41 + m2s_c40*m2s_e1_0
                vx += -d1*m2s_c1*m2s_e0 + (2/3)*d1*m2s_c12*m2s_c32 + (2/3)*m2s_c0*m2s_e1_0 - m2s_c16*m2s_e1_0 - 5/3*m2s_c4 - m2s_c6*t2s_2 + z*(-d1*m2s_c28 - m2s_c17*t2s_2 + m2s_c18*m2s_e1_0 + m2s_c20*m2s_e1_0 + m2s_c21 + m2s_c22*m2s_c24)
                vy += -d2*m2s_c1*m2s_e0 + (2/3)*d2*m2s_c12*m2s_c32 + (2/3)*m2s_c0*m2s_e1_1 - m2s_c16*m2s_e1_1 - 5/3*m2s_c33 - m2s_c6*t2s_4 + z*(-d2*m2s_c28 - m2s_c17*t2s_4 + m2s_c18*m2s_e1_1 + m2s_c20*m2s_e1_1 + m2s_c24*m2s_c35 + m2s_c34)
                vz += -d3*m2s_c1*m2s_e0 - 6*m2s_c0*m2s_e1_2 + (2/3)*m2s_c13*m2s_c31 - 2/3*m2s_c13*m2s_c32 - 4/3*m2s_c15*m2s_e1_2 + m2s_c16*m2s_e1_2 - 2/3*m2s_c27 + m2s_c29*m2s_c6 + 15*m2s_c36 + z*(2*d3*m2s_c12*m2s_c26 + (4/3)*m2s_c0*m2s_c29 - 5*m2s_c0*m2s_e0 - m2s_c13*m2s_c24 - m2s_c18*m2s_e1_2 - m2s_c20*m2s_e1_2 - 10/3*m2s_c3 - z*(10*m2s_c0*m2s_e1_2 - 25*m2s_c36))
                wx += (3/2)*d2*m2s_c12*m2s_c26 + (1/2)*d3*m2s_c12*m2s_c42 - m2s_c34 - m2s_c37*t2s_4 - m2s_c38*m2s_e1_2 - m2s_c39*m2s_e1_1
                wy += -3/2*d1*m2s_c27 - 1/2*m2s_c13*m2s_c44 + m2s_c21 + m2s_c37*t2s_2 + m2s_c39*m2s_e1_0 + m2s_c43*m2s_e1_2
                wz += (1/2)*m2s_c22*m2s_c42 - 1/2*m2s_c35*m2s_c44 - m2s_c38*m2s_e1_0 + m2s_c43*m2s_e1_1
            if h3t:
                t3t_0 = v3t[0, j]
                t3t_1 = v3t[1, j]
                t3t_2 = v3t[2, j]
                m3t_v0 = d1*t3t_0 + d2*t3t_1 + d3*t3t_2
                m3t_c0 = ir3
                m3t_c1 = (1/45)*m3t_c0
                m3t_c2 = ir5
                m3t_c3 = (1/15)*m3t_c2*m3t_v0
                m3t_c4 = ir7
                m3t_c5 = -1/3*(d3*d3)*m3t_c4 + (1/15)*m3t_c2
                m3t_c6 = (2/3)*m3t_c5
                m3t_c7 = ir2
                m3t_c8 = 3*m3t_c7
                m3t_c9 = ir4
                m3t_c10 = m3t_c9*m3t_v0
                m3t_c11 = 15*m3t_c10
                m3t_c12 = d3*m3t_c11 - m3t_c8*t3t_2
                m3t_c13 = m3t_c0*m3t_c12
                m3t_c14 = (2/45)*m3t_c13
                m3t_c15 = d3*m3t_c0
                m3t_c16 = -2/3*d3*m3t_c1*(-6*ir*t3t_2 + 60*m3t_c15*m3t_v0) - 2/45*d3*m3t_c12*m3t_c7 + (2/9)*d3*m3t_c9*t3t_2 + (2/9)*m3t_c10
                m3t_c17 = d1*m3t_c0
                m3t_c18 = d2*m3t_c0
                m3t_c19 = (2/15)*m3t_c2
                m3t_c20 = m3t_c2*t3t_2
                m3t_c21 = (1/30)*d2
                m3t_c22 = m3t_c2*t3t_1
                m3t_c23 = (1/10)*d3
                m3t_c24 = d2*m3t_c11 - m3t_c8*t3t_1
                m3t_c25 = (1/30)*d1
                m3t_c26 = m3t_c2*t3t_0
                m3t_c27 = d1*m3t_c11 - m3t_c8*t3t_0
                vx += -d1*m3t_c3 + m3t_c1*t3t_0 + m3t_c16*m3t_c17 - m3t_c6*t3t_0 + z*(-d1*m3t_c14 + (2/15)*d3*m3t_c2*t3t_0)
                vy += -d2*m3t_c3 + m3t_c1*t3t_1 + m3t_c16*m3t_c18 - m3t_c6*t3t_1 + z*(-d2*m3t_c14 + (2/15)*d3*m3t_c2*t3t_1)
                vz += -d3*m3t_c3 - 2/9*d3*m3t_c4*m3t_v0 + (1/45)*m3t_c0*t3t_2 - 2/135*m3t_c13 - m3t_c15*m3t_c16 + (2/45)*m3t_c2*t3t_2 + (2/3)*m3t_c5*t3t_2 + z*((2/45)*d3*m3t_c0*m3t_c12 - d3*m3t_c19*t3t_2 - m3t_c19*m3t_v0)
                wx += (1/30)*d2*m3t_c0*m3t_c12 + (1/90)*d3*m3t_c0*m3t_c24 - m3t_c20*m3t_c21 - m3t_c22*m3t_c23
                wy += -m3t_c13*m3t_c25 - 1/90*m3t_c15*m3t_c27 + m3t_c20*m3t_c25 + m3t_c23*m3t_c26
                wz += (1/90)*m3t_c17*m3t_c24 - 1/90*m3t_c18*m3t_c27 - m3t_c21*m3t_c26 + m3t_c22*m3t_c25
            if h3a:
                t3a_0 = a3a[0, j]
                t3a_1 = a3a[1, j]
                t3a_2 = a3a[2, j]
                t3a_3 = a3a[3, j]
                t3a_4 = a3a[4, j]
                m3a_e1_0 = d1*t3a_0 + d2*t3a_1 + d3*t3a_2
                m3a_e1_1 = d1*t3a_1 + d2*t3a_3 + d3*t3a_4
                m3a_e1_2 = d1*t3a_2 + d2*t3a_4 + d3*(-t3a_0 - t3a_3)
                m3a_c0 = ir5
                m3a_c1 = (2/27)*m3a_c0
                m3a_c2 = (1/9)*m3a_c0
                m3a_c3 = m3a_c2*m3a_e1_2
                m3a_c4 = m3a_c2*m3a_e1_1
                m3a_c5 = d3*m3a_e1_1
                m3a_c6 = (10/27)*ir7
                m3a_c7 = d3*m3a_c6
                m3a_c8 = d1*m3a_c7
                m3a_c9 = d2*t3a_0
                m3a_c10 = (2/9)*m3a_c0
                m3a_c11 = d1*m3a_c10
                m3a_c12 = ir3
                m3a_c13 = ir4
                m3a_c14 = 15*m3a_c13
                m3a_c15 = d1*m3a_e1_1
                m3a_c16 = d2*m3a_e1_0
                m3a_c17 = m3a_c14*m3a_c15 - m3a_c14*m3a_c16
                m3a_c18 = (5/9)*m3a_c13
                m3a_c19 = d1*t3a_4
                m3a_c20 = d2*t3a_2
                m3a_c21 = 60*m3a_c12
                m3a_c22 = d3*m3a_c12
                m3a_c23 = (2/27)*d3*ir2*m3a_c17 - 2/3*m3a_c18*m3a_c19 + (2/3)*m3a_c18*m3a_c20 + (2/81)*m3a_c22*(m3a_c15*m3a_c21 - m3a_c16*m3a_c21)
                m3a_c24 = d1*m3a_c12
                m3a_c25 = m3a_c2*m3a_e1_0
                m3a_c26 = d2*t3a_1
                m3a_c27 = d2*m3a_c10
                m3a_c28 = m3a_c12*m3a_c17
                m3a_c29 = (2/27)*m3a_c28
                m3a_c30 = (1/6)*m3a_c0
                m3a_c31 = (1/18)*m3a_c0
                m3a_c32 = m3a_c31*(-t3a_0 - t3a_3)
                m3a_c33 = (1/18)*m3a_c28
                m3a_c34 = m3a_c14*m3a_e1_2
                m3a_c35 = -d1*m3a_c34 + 15*d3*m3a_c13*m3a_e1_0
                m3a_c36 = (1/54)*m3a_c22
                m3a_c37 = d2*m3a_c34 - m3a_c14*m3a_c5
                vx += d2*m3a_c3 - d3*m3a_c4 + m3a_c1*t3a_4 + m3a_c23*m3a_c24 - m3a_c5*m3a_c6 + m3a_c7*m3a_c9 - m3a_c8*t3a_1 + z*((2/27)*d1*m3a_c12*m3a_c17 + (2/9)*d2*m3a_c0*t3a_0 - m3a_c10*m3a_e1_1 - m3a_c11*t3a_1)
                vy += -d1*m3a_c3 + d2*m3a_c12*m3a_c23 + d3*m3a_c25 + d3*m3a_c6*m3a_e1_0 - m3a_c1*t3a_2 + m3a_c26*m3a_c7 - m3a_c8*t3a_3 + z*(d2*m3a_c29 + m3a_c10*m3a_e1_0 - m3a_c11*t3a_3 + m3a_c27*t3a_1)
                vz += d1*m3a_c4 - d2*m3a_c25 + m3a_c19*m3a_c7 - m3a_c20*m3a_c7 - m3a_c22*m3a_c23 + (2/81)*m3a_c28 + z*((2/9)*d1*m3a_c0*t3a_4 - d3*m3a_c29 - m3a_c27*t3a_2)
                wx += (1/6)*d1*m3a_c0*t3a_3 - d1*m3a_c32 - d2*m3a_c33 + (1/18)*d3*m3a_c0*t3a_2 - m3a_c25 - m3a_c26*m3a_c30 - m3a_c35*m3a_c36
                wy += -d1*m3a_c30*t3a_1 + d1*m3a_c33 - d2*m3a_c32 + d3*m3a_c31*t3a_4 + m3a_c30*m3a_c9 + m3a_c36*m3a_c37 - m3a_c4
                wz += -d1*m3a_c31*t3a_2 + (1/54)*d2*m3a_c12*m3a_c37 - d2*m3a_c31*t3a_4 + (1/18)*d3*m3a_c0*t3a_0 + (1/18)*d3*m3a_c0*t3a_3 - 1/54*m3a_c24*m3a_c35 - m3a_c3
            if h3s:
                t3s_0 = s3s[0, j]
                t3s_1 = s3s[1, j]
                t3s_2 = s3s[2, j]
                t3s_3 = s3s[3, j]
                t3s_4 = s3s[4, j]
                t3s_5 = s3s[5, j]
                t3s_6 = s3s[6, j]
                m3s_s2_00 = d1*t3s_0 + d2*t3s_1 + d3*t3s_2
                m3s_s2_01 = d1*t3s_1 + d2*t3s_3 + d3*t3s_4
                m3s_s2_02 = d1*t3s_2 + d2*t3s_4 + d3*(-t3s_0 - t3s_3)
                m3s_s2_11 = d1*t3s_3 + d2*t3s_5 + d3*t3s_6
                m3s_s2_12 = d1*t3s_4 + d2*t3s_6 + d3*(-t3s_1 - t3s_5)
                m3s_s2_22 = d1*(-t3s_0 - t3s_3) + d2*(-t3s_1 - t3s_5) + d3*(-t3s_2 - t3s_6)
                m3s_s1_0 = d1*m3s_s2_00 + d2*m3s_s2_01 + d3*m3s_s2_02
                m3s_s1_1 = d1*m3s_s2_01 + d2*m3s_s2_11 + d3*m3s_s2_12
                m3s_s1_2 = d1*m3s_s2_02 + d2*m3s_s2_12 + d3*m3s_s2_22
                m3s_s0 = d1*m3s_s1_0 + d2*m3s_s1_1 + d3*m3s_s1_2
                m3s_c0 = ir7
                m3s_c1 = m3s_c0*m3s_s0
                m3s_c2 = (7/18)*m3s_c1
                m3s_c3 = ir9
                m3s_c4 = m3s_c3*m3s_s0
                m3s_c5 = d1*m3s_c4
                m3s_c6 = -3*m3s_c0*m3s_s1_0 + 7*m3s_c5
                m3s_c7 = ir2
                m3s_c8 = (7/144)/m3s_c7
                m3s_c9 = ir5
                m3s_c10 = (5/12)*m3s_c0 - 7/36*m3s_c9
                m3s_c11 = ir6
                m3s_c12 = ir8
                m3s_c13 = (105/16)*m3s_c12
                m3s_c14 = d3*m3s_c13
                m3s_c15 = (245/48)*d3*m3s_c11 - m3s_c14
                m3s_c16 = ir3
                m3s_c17 = d3*m3s_c16
                m3s_c18 = (35/48)*m3s_c3
                m3s_c19 = -35/48*m3s_c0 + m3s_c18
                m3s_c20 = -2*m3s_c15*m3s_c17 - 2*m3s_c19
                m3s_c21 = ir4
                m3s_c22 = (35/16)*m3s_c11
                m3s_c23 = -35/48*m3s_c21 + m3s_c22
                m3s_c24 = (35/12)*d3*m3s_c0 - 35/12*d3*m3s_c3 - 4/3*m3s_c17*m3s_c23
                m3s_c25 = (35/48)*d3*m3s_c0 - d3*m3s_c18
                m3s_c26 = 6*m3s_c25
                m3s_c27 = (35/12)*m3s_c0
                m3s_c28 = d3*m3s_s0
                m3s_c29 = (49/18)*m3s_c11
                m3s_c30 = 7*m3s_c4
                m3s_c31 = d3*m3s_c30 - 3*m3s_c0*m3s_s1_2
                m3s_c32 = 1/m3s_c16
                m3s_c33 = (7/72)*m3s_c32
                m3s_c34 = m3s_c12*m3s_c28
                m3s_c35 = -21*m3s_c11*m3s_s1_2 + 63*m3s_c34
                m3s_c36 = -m3s_c14*m3s_s0 + m3s_c22*m3s_s1_2 + m3s_c28*m3s_c29 - m3s_c31*m3s_c33 + m3s_c35*m3s_c8
                m3s_c37 = m3s_c16*m3s_c36
                m3s_c38 = 2*m3s_c37
                m3s_c39 = d1*m3s_c16
                m3s_c40 = (245/24)*m3s_c11*m3s_s1_2 - 245/8*m3s_c34
                m3s_c41 = (245/24)*d3
                m3s_c42 = m3s_c3*m3s_c41
                m3s_c43 = (5/4)*m3s_c0 - 7/12*m3s_c9
                m3s_c44 = m3s_c43*m3s_s2_02 + z*((35/8)*m3s_c0*m3s_s1_0 - 245/24*m3s_c5)
                m3s_c45 = m3s_c9*m3s_s1_2
                m3s_c46 = d3*m3s_c1
                m3s_c47 = m3s_c13*m3s_s0
                m3s_c48 = -245/48*m3s_c11*m3s_s0 + m3s_c47
                m3s_c49 = -3*d3*m3s_c36*m3s_c7 + 3*m3s_c15*m3s_s1_2 - m3s_c17*((49/3)*m3s_c28*m3s_c9 - 7/36*m3s_c32*m3s_c35 + (105/8)*m3s_c45 - 105/2*m3s_c46 + m3s_c8*(-126*m3s_c45 + 504*m3s_c46) + (7/24)*m3s_c31/m3s_c21) + 2*m3s_c23*m3s_s2_22 - m3s_c48
                m3s_c50 = d2*m3s_c4
                m3s_c51 = d2*m3s_c30 - 3*m3s_c0*m3s_s1_1
                m3s_c52 = d2*m3s_c16
                m3s_c53 = m3s_c43*m3s_s2_12 + z*((35/8)*m3s_c0*m3s_s1_1 - 245/24*m3s_c50)
                m3s_c54 = (35/48)*d2*m3s_c0 - d2*m3s_c18
                m3s_c55 = (3/2)*m3s_s1_2
                m3s_c56 = (9/2)*m3s_c25
                m3s_c57 = d2*m3s_s0
                m3s_c58 = 21*m3s_c11
                m3s_c59 = 63*m3s_c12
                m3s_c60 = -d2*m3s_c47 + m3s_c22*m3s_s1_1 + m3s_c29*m3s_c57 - m3s_c33*m3s_c51 + m3s_c8*(m3s_c57*m3s_c59 - m3s_c58*m3s_s1_1)
                m3s_c61 = (35/48)*d1*m3s_c0 - d1*m3s_c18
                m3s_c62 = d1*m3s_s0
                m3s_c63 = -d1*m3s_c47 + m3s_c22*m3s_s1_0 + m3s_c29*m3s_c62 - m3s_c33*m3s_c6 + m3s_c8*(-m3s_c58*m3s_s1_0 + m3s_c59*m3s_c62)
                vx += (2/3)*d1*m3s_c16*m3s_c49 - d1*m3s_c2 + (5/12)*m3s_c0*m3s_s1_0 - m3s_c10*(-t3s_0 - t3s_3) - m3s_c20*m3s_s1_0 - m3s_c24*m3s_s2_02 - 35/36*m3s_c5 - m3s_c6*m3s_c8 + z*(-d1*m3s_c38 + m3s_c26*m3s_s1_0 - m3s_c27*m3s_s2_02 + m3s_c39*m3s_c40 + m3s_c42*m3s_s1_0 + m3s_c44)
                vy += (2/3)*d2*m3s_c16*m3s_c49 - d2*m3s_c2 + (5/12)*m3s_c0*m3s_s1_1 - m3s_c10*(-t3s_1 - t3s_5) - m3s_c20*m3s_s1_1 - m3s_c24*m3s_s2_12 - 35/36*m3s_c50 - m3s_c51*m3s_c8 + z*(-d2*m3s_c38 + m3s_c26*m3s_s1_1 - m3s_c27*m3s_s2_12 + m3s_c40*m3s_c52 + m3s_c42*m3s_s1_1 + m3s_c53)
                vz += -d3*m3s_c2 + (35/6)*d3*m3s_c4 - 5/2*m3s_c0*m3s_s1_2 + m3s_c10*(-t3s_2 - t3s_6) + (2/3)*m3s_c17*m3s_c48 - 2/3*m3s_c17*m3s_c49 - 2*m3s_c19*m3s_s1_2 + m3s_c20*m3s_s1_2 + m3s_c24*m3s_s2_22 - m3s_c31*m3s_c8 - 2/3*m3s_c37 + z*(2*d3*m3s_c16*m3s_c36 + (35/12)*m3s_c0*m3s_s2_22 - 35/24*m3s_c1 - m3s_c17*m3s_c40 - m3s_c26*m3s_s1_2 - 35/18*m3s_c4 - m3s_c42*m3s_s1_2 - m3s_c43*m3s_s2_22 - z*((35/8)*m3s_c0*m3s_s1_2 - m3s_c4*m3s_c41))
                wx += (3/2)*d2*m3s_c16*m3s_c36 + (1/2)*d3*m3s_c16*m3s_c60 - m3s_c53 - m3s_c54*m3s_c55 - m3s_c56*m3s_s1_1
                wy += -3/2*d1*m3s_c37 - 1/2*m3s_c17*m3s_c63 + m3s_c44 + m3s_c55*m3s_c61 + m3s_c56*m3s_s1_0
                wz += (1/2)*m3s_c39*m3s_c60 - 1/2*m3s_c52*m3s_c63 - 3/2*m3s_c54*m3s_s1_0 + (3/2)*m3s_c61*m3s_s1_1
            if h4a:
                t4a_0 = b4a[0, j]
                t4a_1 = b4a[1, j]
                t4a_2 = b4a[2, j]
                t4a_3 = b4a[3, j]
                t4a_4 = b4a[4, j]
                t4a_5 = b4a[5, j]
                t4a_6 = b4a[6, j]
                m4a_s2_00 = d1*t4a_0 + d2*t4a_1 + d3*t4a_2
                m4a_s2_01 = d1*t4a_1 + d2*t4a_3 + d3*t4a_4
                m4a_s2_02 = d1*t4a_2 + d2*t4a_4 + d3*(-t4a_0 - t4a_3)
                m4a_s2_11 = d1*t4a_3 + d2*t4a_5 + d3*t4a_6
                m4a_s2_12 = d1*t4a_4 + d2*t4a_6 + d3*(-t4a_1 - t4a_5)
                m4a_s2_22 = d1*(-t4a_0 - t4a_3) + d2*(-t4a_1 - t4a_5) + d3*(-t4a_2 - t4a_6)
                m4a_s1_0 = d1*m4a_s2_00 + d2*m4a_s2_01 + d3*m4a_s2_02
                m4a_s1_1 = d1*m4a_s2_01 + d2*m4a_s2_11 + d3*m4a_s2_12
                m4a_s1_2 = d1*m4a_s2_02 + d2*m4a_s2_12 + d3*m4a_s2_22
                m4a_c0 = ir7
                m4a_c1 = (1/45)*m4a_c0
                m4a_c2 = d1*m4a_c1
                m4a_c3 = (1/60)*m4a_c0
                m4a_c4 = m4a_c3*m4a_s1_2
                m4a_c5 = d2*m4a_c1
                m4a_c6 = m4a_c3*m4a_s1_1
                m4a_c7 = ir9
                m4a_c8 = (7/90)*m4a_c7
                m4a_c9 = d1*m4a_s2_01
                m4a_c10 = (7/45)*d3*m4a_c7
                m4a_c11 = (1/15)*m4a_c0
                m4a_c12 = ir3
                m4a_c13 = ir6
                m4a_c14 = 105*m4a_c13
                m4a_c15 = d1*m4a_s1_1
                m4a_c16 = 105*d2*m4a_c13*m4a_s1_0 - m4a_c14*m4a_c15
                m4a_c17 = m4a_c12*m4a_c16
                m4a_c18 = (1/450)*m4a_c17
                m4a_c19 = d1*m4a_s2_12
                m4a_c20 = ir5
                m4a_c21 = d3*m4a_c12
                m4a_c22 = (7/45)*d2*m4a_c13*m4a_s2_02 - 1/450*d3*ir2*m4a_c16 - 7/45*m4a_c13*m4a_c19 - 1/1350*m4a_c21*(630*d2*m4a_c20*m4a_s1_0 - 630*m4a_c15*m4a_c20)
                m4a_c23 = m4a_c3*m4a_s1_0
                m4a_c24 = d3*m4a_s1_0
                m4a_c25 = d1*m4a_s2_11
                m4a_c26 = d2*m4a_s2_01
                m4a_c27 = d2*m4a_c12
                m4a_c28 = (1/20)*m4a_c0
                m4a_c29 = m4a_c3*m4a_s2_22
                m4a_c30 = (1/600)*m4a_c17
                m4a_c31 = m4a_c14*m4a_s1_2
                m4a_c32 = d1*m4a_c31 - m4a_c14*m4a_c24
                m4a_c33 = (1/1800)*m4a_c21
                m4a_c34 = -d2*m4a_c31 + 105*d3*m4a_c13*m4a_s1_1
                vx += d1*m4a_c12*m4a_c22 + d2*m4a_c10*m4a_s2_00 + d2*m4a_c4 - d3*m4a_c6 - d3*m4a_c8*m4a_s1_1 + m4a_c1*m4a_s2_12 - m4a_c10*m4a_c9 + m4a_c2*t4a_4 - m4a_c5*t4a_2 + z*(-d1*m4a_c18 + (1/15)*d2*m4a_c0*m4a_s2_00 - 1/30*m4a_c0*m4a_s1_1 - m4a_c11*m4a_c9)
                vy += -d1*m4a_c4 + d3*m4a_c23 - m4a_c1*m4a_s2_02 - m4a_c10*m4a_c25 + m4a_c10*m4a_c26 + m4a_c2*t4a_6 + m4a_c22*m4a_c27 + m4a_c24*m4a_c8 - m4a_c5*t4a_4 + z*((1/15)*d2*m4a_c0*m4a_s2_01 - d2*m4a_c18 + (1/30)*m4a_c0*m4a_s1_0 - m4a_c11*m4a_c25)
                vz += (7/45)*d1*d3*m4a_c7*m4a_s2_12 + (1/60)*d1*m4a_c0*m4a_s1_1 + (1/45)*d2*m4a_c0*(-t4a_0 - t4a_3) - d2*m4a_c10*m4a_s2_02 - d2*m4a_c23 - 1/1350*m4a_c17 - m4a_c2*(-t4a_1 - t4a_5) - m4a_c21*m4a_c22 + z*(-d2*m4a_c11*m4a_s2_02 + d3*m4a_c18 + m4a_c11*m4a_c19)
                wx += -d1*m4a_c29 + d2*m4a_c30 + d3*m4a_c3*m4a_s2_02 - m4a_c23 + m4a_c25*m4a_c28 - m4a_c26*m4a_c28 + m4a_c32*m4a_c33
                wy += -d1*m4a_c30 + (1/20)*d2*m4a_c0*m4a_s2_00 - d2*m4a_c29 + (1/60)*d3*m4a_c0*m4a_s2_12 - m4a_c28*m4a_c9 - m4a_c33*m4a_c34 - m4a_c6
                wz += (1/1800)*d1*m4a_c12*m4a_c32 - d1*m4a_c3*m4a_s2_02 - d2*m4a_c3*m4a_s2_12 + (1/60)*d3*m4a_c0*m4a_s2_00 + (1/60)*d3*m4a_c0*m4a_s2_11 - 1/1800*m4a_c27*m4a_c34 - m4a_c4
            # ---- END GENERATED ----
        vel[0, i] += vx
        vel[1, i] += vy
        vel[2, i] += vz
        omg[0, i] += wx
        omg[1, i] += wy
        omg[2, i] += wz


def _kernel_inputs(pos, force, torque, modes, b, eta, direct, which):
    """Scaled kernel inputs (units of b) and flags of :func:`pair_kernel`: direct terms (``direct``) of F, T and
    every mode, images of F, T and the modes in ``which``."""
    flags = np.zeros(14, dtype=np.int64)
    f = t = np.zeros((3, 1))
    if force is not None and np.any(force):
        f = np.ascontiguousarray(force.T, dtype=float) / (8.0 * math.pi * eta * b)
        flags[0] = flags[7] = 1
    if torque is not None and np.any(torque):
        t = np.ascontiguousarray(torque.T, dtype=float) / (8.0 * math.pi * eta * b * b)
        flags[1] = flags[8] = 1
    arrays, mflags = mode_arrays(modes, KERNEL_MODES)
    flags[9:] = mflags * np.array([m in which for m in KERNEL_MODES])
    if direct:
        flags[2:7] = mflags
    else:
        flags[:7] = 0
    return np.ascontiguousarray(pos.T, dtype=float) / b, f, t, arrays, flags


def pair_motion(pos, force, torque, modes, b, eta, which=KERNEL_MODES, direct=True):
    """Pair parts (N, 3) x 2 of V and Omega next to the wall: the direct unbounded pairs (j != i; far RPY form, no
    one-body terms, no overlap correction, as :func:`particles._unbounded_kernels.rigid_body_kernel`) of forces,
    torques (N, 3) or None and of every mode of ``modes`` (a :class:`particles.SlipModes` or None), plus the
    images (self images included) of the forces, torques and the modes in ``which``; ``direct=False``: the
    images alone. Positions (N, 3) with heights > 0."""
    n = pos.shape[0]
    p, f, t, arrays, flags = _kernel_inputs(pos, force, torque, modes, float(b), float(eta), direct, which)
    vel, omg = np.zeros((3, n)), np.zeros((3, n))
    if n and np.any(flags):
        # receivers handed out in small chunks (dynamic scheduling): a core slowed by another process then takes
        # less of the work instead of holding everyone up at the end (static halves)
        chunk = numba.set_parallel_chunksize(_CHUNK)
        try:
            pair_kernel(p, f, t, *arrays, flags, vel, omg)
        finally:
            numba.set_parallel_chunksize(chunk)
    W = omg.T.copy()
    W /= b
    return vel.T.copy(), W


def image_motion(pos, force, torque, modes, b, eta, which=KERNEL_MODES):
    """Image parts (N, 3) x 2 of V and Omega (self images included) of forces, torques (N, 3) or None and of
    the modes in ``which`` (a :class:`particles.SlipModes` or None); positions (N, 3) with heights > 0."""
    return pair_motion(pos, force, torque, modes, b, eta, which=which, direct=False)


@jit(parallel=True, fastmath=SAFE_FASTMATH)
def self_image_kernel(pos, e2s, v3t, a3a, s3s, b4a, flags, b, eta, vel, omg):
    """Add to vel, omg (3, N) the image contribution of each sphere's OWN slip modes only (the j = i term of
    :func:`pair_kernel`, the same formulas at ``d = M x_i - x_i = (0, 0, -2 z_i)``), parallel over i;
    lone spheres, so coincident centres are allowed. pos (3, N) with heights > 0; modes and flags (5,) as
    :func:`mode_arrays`."""
    n = pos.shape[1]
    h2s, h3t, h3a, h3s, h4a = flags[0], flags[1], flags[2], flags[3], flags[4]
    b2 = b * b
    b3 = b2 * b
    b4 = b2 * b2
    b5 = b4 * b
    for i in prange(n):
        zi = pos[2, i]
        aA0 = aA1 = aA2 = aB0 = aB1 = aB2 = 0.0
        aQ0 = aQ1 = aQ2 = aW0 = aW1 = aW2 = 0.0
        # ---- BEGIN GENERATED SELF (python -m particles._wall_kernels) ----
        if h2s:
            j = i
            d1 = 0.0
            d2 = 0.0
            d3 = -2.0 * zi
            ir = 0.5 / zi
            ir2 = ir * ir
            ir3 = ir2 * ir
            ir4 = ir3 * ir
            ir5 = ir4 * ir
            ir6 = ir5 * ir
            ir7 = ir6 * ir
            t2s_0 = e2s[0, j]
            t2s_1 = e2s[1, j]
            t2s_2 = e2s[2, j]
            t2s_3 = e2s[3, j]
            t2s_4 = e2s[4, j]
            m2s_e1_0 = d1*t2s_0 + d2*t2s_1 + d3*t2s_2
            m2s_e1_1 = d1*t2s_1 + d2*t2s_3 + d3*t2s_4
            m2s_e1_2 = d1*t2s_2 + d2*t2s_4 + d3*(-t2s_0 - t2s_3)
            m2s_e0 = d1*m2s_e1_0 + d2*m2s_e1_1 + d3*m2s_e1_2
            m2s_c0 = ir5
            m2s_c1 = b2
            m2s_c2 = m2s_c0*m2s_c1
            m2s_c3 = (5/2)*m2s_c2
            m2s_c4 = ir7
            m2s_c5 = m2s_c4*m2s_e0
            m2s_c6 = 15*m2s_c5
            m2s_c7 = b4
            m2s_c8 = (1/6)*m2s_c7
            m2s_c9 = m2s_c4*m2s_c7
            m2s_c10 = 20*d3*m2s_c0*m2s_c1 - 40*d3*m2s_c9
            m2s_c11 = ir4
            m2s_c12 = ir6
            m2s_c13 = d3*m2s_c12
            m2s_c14 = (35/2)*m2s_c7
            m2s_c15 = (25/2)*d3*m2s_c1*m2s_c11 - m2s_c13*m2s_c14
            m2s_c16 = ir3
            m2s_c17 = d3*m2s_c16
            m2s_c18 = (5/2)*m2s_c9
            m2s_c19 = -5/2*m2s_c0*m2s_c1 + m2s_c18
            m2s_c20 = -8*m2s_c15*m2s_c17 - 8*m2s_c19
            m2s_c21 = m2s_c1*m2s_e0
            m2s_c22 = d3*m2s_e0
            m2s_c23 = -t2s_0 - t2s_3
            m2s_c24 = (25/2)*m2s_c1*m2s_c11
            m2s_c25 = 105*m2s_e0
            m2s_c26 = d3*m2s_c24*m2s_e0 + m2s_c8*(30*m2s_c11*m2s_e1_2 - m2s_c13*m2s_c25)
            m2s_c27 = 3*m2s_c26
            m2s_c28 = -25/2*m2s_c1*m2s_c11*m2s_e0 + m2s_c12*m2s_c14*m2s_e0
            m2s_c29 = -d3*ir2*m2s_c27 + 5*m2s_c11*m2s_c23*m2s_c7 + 2*m2s_c15*m2s_e1_2 - m2s_c17*(50*m2s_c17*m2s_c21 + m2s_c8*(-630*m2s_c0*m2s_c22 + 120*m2s_c16*m2s_e1_2)) - m2s_c28
            m2s_c30 = m2s_c1*m2s_c5
            m2s_c31 = 25*m2s_c30
            m2s_c32 = d1*m2s_c31 - 10*m2s_c0*m2s_c1*m2s_e1_0
            m2s_c33 = d2*m2s_c31 - 10*m2s_c0*m2s_c1*m2s_e1_1
            m2s_c34 = 50*d3
            m2s_c35 = 4*m2s_c17
            m2s_c36 = d3*m2s_c31 - 10*m2s_c2*m2s_e1_2
            m2s_c37 = 2*m2s_c0
            m2s_c38 = m2s_c37*m2s_c7
            m2s_c39 = (5/2)*d3*m2s_c0*m2s_c1 - d3*m2s_c18
            m2s_c40 = 4*m2s_c39
            m2s_c41 = d1*m2s_c16
            m2s_c42 = 2*m2s_c26
            m2s_c43 = m2s_c1*m2s_c4
            m2s_c44 = m2s_c34*m2s_c43
            m2s_c45 = 50*m2s_c1*m2s_c11*m2s_e1_2 - 175*m2s_c13*m2s_c21
            m2s_c46 = m2s_c16*m2s_c45
            m2s_c47 = (1/3)*m2s_c1
            m2s_c48 = d2*m2s_c16
            m2s_c49 = 4*m2s_c0*m2s_c7
            m2s_c50 = 6*m2s_c39
            m2s_c51 = (5/2)*d2*m2s_c0*m2s_c1 - d2*m2s_c18
            m2s_c52 = 2*m2s_e1_2
            m2s_c53 = m2s_c24*m2s_e0
            m2s_c54 = m2s_c12*m2s_c25
            m2s_c55 = d2*m2s_c53 + m2s_c8*(-d2*m2s_c54 + 30*m2s_c11*m2s_e1_1)
            m2s_c56 = (5/2)*d1*m2s_c0*m2s_c1 - d1*m2s_c18
            m2s_c57 = d1*m2s_c53 + m2s_c8*(-d1*m2s_c54 + 30*m2s_c11*m2s_e1_0)
            aA0 += -d1*m2s_c3*m2s_e0 + (1/6)*m2s_c1*(4*d1*m2s_c16*m2s_c29 - m2s_c10*t2s_2 - m2s_c20*m2s_e1_0 - m2s_c32) - m2s_c8*(-d1*m2s_c6 + 6*m2s_c0*m2s_e1_0)
            aA1 += -d2*m2s_c3*m2s_e0 + (1/6)*m2s_c1*(4*d2*m2s_c16*m2s_c29 - m2s_c10*t2s_4 - m2s_c20*m2s_e1_1 - m2s_c33) - m2s_c8*(-d2*m2s_c6 + 6*m2s_c0*m2s_e1_1)
            aA2 += (1/6)*m2s_c1*(-20*m2s_c2*m2s_e1_2 + m2s_c30*m2s_c34) + (1/6)*m2s_c1*(m2s_c10*m2s_c23 - 4*m2s_c16*m2s_c26 - 8*m2s_c19*m2s_e1_2 + m2s_c20*m2s_e1_2 + m2s_c28*m2s_c35 - m2s_c29*m2s_c35 + m2s_c36) - m2s_c22*m2s_c3 - m2s_c8*(-d3*m2s_c6 + 6*m2s_c0*m2s_e1_2)
            aB0 += m2s_c38*t2s_2 + m2s_c40*m2s_e1_0 - m2s_c41*m2s_c42 - m2s_c47*(-d1*m2s_c46 + 10*m2s_c0*m2s_c1*t2s_2 - m2s_c44*m2s_e1_0)
            aB1 += m2s_c38*t2s_4 + m2s_c40*m2s_e1_1 - m2s_c42*m2s_c48 - m2s_c47*(-d2*m2s_c46 + 10*m2s_c0*m2s_c1*t2s_4 - m2s_c44*m2s_e1_1)
            aB2 += m2s_c17*m2s_c42 - 5*m2s_c2*m2s_e0 - m2s_c23*m2s_c37*m2s_c7 - m2s_c40*m2s_e1_2 + m2s_c47*(-50*d3*m2s_c43*m2s_e1_2 + 10*m2s_c0*m2s_c1*m2s_c23 - m2s_c17*m2s_c45 - m2s_c31) + 5*m2s_c9*m2s_e0
            aQ0 += -m2s_c32
            aQ1 += -m2s_c33
            aQ2 += -m2s_c36
            aW0 += -m2s_c17*m2s_c55 - m2s_c27*m2s_c48 + m2s_c49*t2s_4 + m2s_c50*m2s_e1_1 + m2s_c51*m2s_c52
            aW1 += -m2s_c17*m2s_c57 - m2s_c27*m2s_c41 + m2s_c49*t2s_2 + m2s_c50*m2s_e1_0 + m2s_c52*m2s_c56
            aW2 += m2s_c41*m2s_c55 - m2s_c48*m2s_c57 - 2*m2s_c51*m2s_e1_0 + 2*m2s_c56*m2s_e1_1
        if h3t:
            j = i
            d1 = 0.0
            d2 = 0.0
            d3 = -2.0 * zi
            ir = 0.5 / zi
            ir2 = ir * ir
            ir3 = ir2 * ir
            ir4 = ir3 * ir
            ir5 = ir4 * ir
            ir6 = ir5 * ir
            ir7 = ir6 * ir
            t3t_0 = v3t[0, j]
            t3t_1 = v3t[1, j]
            t3t_2 = v3t[2, j]
            m3t_v0 = d1*t3t_0 + d2*t3t_1 + d3*t3t_2
            m3t_c0 = ir3
            m3t_c1 = d1*m3t_v0
            m3t_c2 = ir5
            m3t_c3 = 3*m3t_c2
            m3t_c4 = b3
            m3t_c5 = (1/45)*m3t_c4
            m3t_c6 = b2
            m3t_c7 = ir7
            m3t_c8 = (1/3)*m3t_c4
            m3t_c9 = -(d3*d3)*m3t_c7*m3t_c8 + (1/15)*m3t_c2*m3t_c4
            m3t_c10 = 4*m3t_c9
            m3t_c11 = d1*m3t_c0
            m3t_c12 = ir4
            m3t_c13 = m3t_c12*m3t_v0
            m3t_c14 = d3*m3t_v0
            m3t_c15 = m3t_c0*m3t_c5
            m3t_c16 = d3*m3t_c15
            m3t_c17 = ir2
            m3t_c18 = 3*m3t_c17
            m3t_c19 = 15*m3t_c13
            m3t_c20 = d3*m3t_c19 - m3t_c18*t3t_2
            m3t_c21 = m3t_c20*m3t_c4
            m3t_c22 = (1/15)*m3t_c21
            m3t_c23 = 4*d3*m3t_c12*m3t_c8*t3t_2 - 4*d3*m3t_c17*m3t_c22 + 4*m3t_c13*m3t_c8 - 4*m3t_c16*(-6*ir*t3t_2 + 60*m3t_c0*m3t_c14)
            m3t_c24 = m3t_c0*m3t_c23
            m3t_c25 = m3t_c0*m3t_c21
            m3t_c26 = m3t_c2*m3t_c4
            m3t_c27 = (1/15)*m3t_c26
            m3t_c28 = m3t_c27*t3t_2
            m3t_c29 = (1/5)*d3*m3t_c26
            m3t_c30 = d2*m3t_c19 - m3t_c18*t3t_1
            m3t_c31 = 15*m3t_c1*m3t_c12 - m3t_c18*t3t_0
            aA0 += -m3t_c5*(-m3t_c0*t3t_0 + m3t_c1*m3t_c3) + (1/6)*m3t_c6*(-m3t_c10*t3t_0 + m3t_c11*m3t_c23)
            aA1 += -m3t_c5*(d2*m3t_c3*m3t_v0 - m3t_c0*t3t_1) + (1/6)*m3t_c6*(d2*m3t_c24 - m3t_c10*t3t_1)
            aA2 += -m3t_c5*(-m3t_c0*t3t_2 + m3t_c14*m3t_c3) + (1/6)*m3t_c6*(-d3*m3t_c24 - 4/3*m3t_c14*m3t_c4*m3t_c7 + (4/15)*m3t_c2*m3t_c4*t3t_2 - 4/45*m3t_c25 + 4*m3t_c9*t3t_2)
            aB0 += (2/15)*d3*m3t_c2*m3t_c4*t3t_0 - 2/45*m3t_c11*m3t_c21
            aB1 += -2/45*d2*m3t_c25 + (2/15)*d3*m3t_c2*m3t_c4*t3t_1
            aB2 += (2/45)*d3*m3t_c0*m3t_c20*m3t_c4 - 2/15*d3*m3t_c26*t3t_2 - 2/15*m3t_c26*m3t_v0
            aW0 += -1/15*d2*m3t_c25 + d2*m3t_c28 - m3t_c16*m3t_c30 + m3t_c29*t3t_1
            aW1 += d1*m3t_c28 - m3t_c11*m3t_c22 - m3t_c16*m3t_c31 + m3t_c29*t3t_0
            aW2 += d1*m3t_c27*t3t_1 - d2*m3t_c15*m3t_c31 - d2*m3t_c27*t3t_0 + m3t_c11*m3t_c30*m3t_c5
        if h3a:
            j = i
            d1 = 0.0
            d2 = 0.0
            d3 = -2.0 * zi
            ir = 0.5 / zi
            ir2 = ir * ir
            ir3 = ir2 * ir
            ir4 = ir3 * ir
            ir5 = ir4 * ir
            ir6 = ir5 * ir
            ir7 = ir6 * ir
            t3a_0 = a3a[0, j]
            t3a_1 = a3a[1, j]
            t3a_2 = a3a[2, j]
            t3a_3 = a3a[3, j]
            t3a_4 = a3a[4, j]
            m3a_e1_0 = d1*t3a_0 + d2*t3a_1 + d3*t3a_2
            m3a_e1_1 = d1*t3a_1 + d2*t3a_3 + d3*t3a_4
            m3a_e1_2 = d1*t3a_2 + d2*t3a_4 + d3*(-t3a_0 - t3a_3)
            m3a_c0 = ir5
            m3a_c1 = 3*m3a_c0
            m3a_c2 = m3a_c1*m3a_e1_2
            m3a_c3 = d3*m3a_e1_1
            m3a_c4 = b3
            m3a_c5 = (1/27)*m3a_c4
            m3a_c6 = m3a_c0*m3a_c4
            m3a_c7 = (4/9)*m3a_c6
            m3a_c8 = (20/9)*ir7*m3a_c4
            m3a_c9 = d3*m3a_c8
            m3a_c10 = m3a_c9*t3a_1
            m3a_c11 = d2*t3a_0
            m3a_c12 = ir3
            m3a_c13 = d1*m3a_c12
            m3a_c14 = d1*t3a_4
            m3a_c15 = ir4
            m3a_c16 = (5/9)*m3a_c15*m3a_c4
            m3a_c17 = d2*t3a_2
            m3a_c18 = 15*m3a_c15
            m3a_c19 = d1*m3a_e1_1
            m3a_c20 = d2*m3a_e1_0
            m3a_c21 = m3a_c18*m3a_c19 - m3a_c18*m3a_c20
            m3a_c22 = m3a_c21*m3a_c4
            m3a_c23 = (1/9)*d3
            m3a_c24 = 60*m3a_c12
            m3a_c25 = d3*m3a_c12*m3a_c5
            m3a_c26 = 4*ir2*m3a_c22*m3a_c23 - 4*m3a_c14*m3a_c16 + 4*m3a_c16*m3a_c17 + 4*m3a_c25*(m3a_c19*m3a_c24 - m3a_c20*m3a_c24)
            m3a_c27 = (1/6)*b2
            m3a_c28 = d1*t3a_3
            m3a_c29 = m3a_c12*m3a_c26
            m3a_c30 = m3a_c12*m3a_c22
            m3a_c31 = (2/9)*m3a_c6
            m3a_c32 = m3a_c31*m3a_e1_1
            m3a_c33 = d1*m3a_c31
            m3a_c34 = m3a_c31*m3a_e1_0
            m3a_c35 = (2/27)*m3a_c30
            m3a_c36 = (1/3)*m3a_c6
            m3a_c37 = m3a_c36*t3a_1
            m3a_c38 = m3a_c23*m3a_c6
            m3a_c39 = (1/9)*m3a_c6
            m3a_c40 = m3a_c39*(-t3a_0 - t3a_3)
            m3a_c41 = m3a_c18*m3a_e1_2
            m3a_c42 = -d1*m3a_c41 + 15*d3*m3a_c15*m3a_e1_0
            m3a_c43 = d2*m3a_c41 - m3a_c18*m3a_c3
            aA0 += m3a_c27*(-d1*m3a_c10 + m3a_c11*m3a_c9 + m3a_c13*m3a_c26 - m3a_c3*m3a_c8 + m3a_c7*t3a_4) + m3a_c5*(d2*m3a_c2 - m3a_c1*m3a_c3)
            aA1 += m3a_c27*(d2*m3a_c10 + d2*m3a_c29 + d3*m3a_c8*m3a_e1_0 - m3a_c28*m3a_c9 - m3a_c7*t3a_2) + m3a_c5*(-d1*m3a_c2 + 3*d3*m3a_c0*m3a_e1_0)
            aA2 += m3a_c27*(-d3*m3a_c29 + m3a_c14*m3a_c9 - m3a_c17*m3a_c9 + (4/27)*m3a_c30) + m3a_c5*(m3a_c1*m3a_c19 - m3a_c1*m3a_c20)
            aB0 += (2/27)*d1*m3a_c12*m3a_c21*m3a_c4 + (2/9)*d2*m3a_c0*m3a_c4*t3a_0 - m3a_c32 - m3a_c33*t3a_1
            aB1 += d2*m3a_c31*t3a_1 + d2*m3a_c35 - m3a_c33*t3a_3 + m3a_c34
            aB2 += (2/9)*d1*m3a_c0*m3a_c4*t3a_4 - d3*m3a_c35 - m3a_c17*m3a_c31
            aW0 += d1*m3a_c40 + (1/9)*d2*m3a_c30 + d2*m3a_c37 + m3a_c25*m3a_c42 - m3a_c28*m3a_c36 + m3a_c34 - m3a_c38*t3a_2
            aW1 += -d1*m3a_c37 - d2*m3a_c40 + m3a_c11*m3a_c36 + (1/9)*m3a_c13*m3a_c22 + m3a_c25*m3a_c43 - m3a_c32 + m3a_c38*t3a_4
            aW2 += -d1*m3a_c39*t3a_2 + (1/27)*d2*m3a_c12*m3a_c4*m3a_c43 - d2*m3a_c39*t3a_4 + (1/9)*d3*m3a_c0*m3a_c4*t3a_0 + (1/9)*d3*m3a_c0*m3a_c4*t3a_3 - m3a_c13*m3a_c42*m3a_c5 - m3a_c31*m3a_e1_2
        if h3s:
            j = i
            d1 = 0.0
            d2 = 0.0
            d3 = -2.0 * zi
            ir = 0.5 / zi
            ir2 = ir * ir
            ir3 = ir2 * ir
            ir4 = ir3 * ir
            ir5 = ir4 * ir
            ir6 = ir5 * ir
            ir7 = ir6 * ir
            ir8 = ir7 * ir
            ir9 = ir8 * ir
            t3s_0 = s3s[0, j]
            t3s_1 = s3s[1, j]
            t3s_2 = s3s[2, j]
            t3s_3 = s3s[3, j]
            t3s_4 = s3s[4, j]
            t3s_5 = s3s[5, j]
            t3s_6 = s3s[6, j]
            m3s_s2_00 = d1*t3s_0 + d2*t3s_1 + d3*t3s_2
            m3s_s2_01 = d1*t3s_1 + d2*t3s_3 + d3*t3s_4
            m3s_s2_02 = d1*t3s_2 + d2*t3s_4 + d3*(-t3s_0 - t3s_3)
            m3s_s2_11 = d1*t3s_3 + d2*t3s_5 + d3*t3s_6
            m3s_s2_12 = d1*t3s_4 + d2*t3s_6 + d3*(-t3s_1 - t3s_5)
            m3s_s2_22 = d1*(-t3s_0 - t3s_3) + d2*(-t3s_1 - t3s_5) + d3*(-t3s_2 - t3s_6)
            m3s_s1_0 = d1*m3s_s2_00 + d2*m3s_s2_01 + d3*m3s_s2_02
            m3s_s1_1 = d1*m3s_s2_01 + d2*m3s_s2_11 + d3*m3s_s2_12
            m3s_s1_2 = d1*m3s_s2_02 + d2*m3s_s2_12 + d3*m3s_s2_22
            m3s_s0 = d1*m3s_s1_0 + d2*m3s_s1_1 + d3*m3s_s1_2
            m3s_c0 = ir7
            m3s_c1 = 3*m3s_c0
            m3s_c2 = d1*m3s_s0
            m3s_c3 = ir9
            m3s_c4 = 7*m3s_c3
            m3s_c5 = -m3s_c1*m3s_s1_0 + m3s_c2*m3s_c4
            m3s_c6 = b5
            m3s_c7 = (5/48)*m3s_c6
            m3s_c8 = (4/15)*m3s_c0
            m3s_c9 = ir2
            m3s_c10 = (1/30)/m3s_c9
            m3s_c11 = b3
            m3s_c12 = (35/24)*m3s_c11
            m3s_c13 = b2
            m3s_c14 = ir5
            m3s_c15 = m3s_c11*m3s_c14
            m3s_c16 = m3s_c0*m3s_c6
            m3s_c17 = -7/6*m3s_c15 + (5/2)*m3s_c16
            m3s_c18 = m3s_c3*m3s_c6
            m3s_c19 = ir4
            m3s_c20 = ir6
            m3s_c21 = -35/48*m3s_c11*m3s_c19 + (35/16)*m3s_c20*m3s_c6
            m3s_c22 = ir3
            m3s_c23 = d3*m3s_c22
            m3s_c24 = (35/2)*d3*m3s_c0*m3s_c11 - 35/2*d3*m3s_c18 - 8*m3s_c21*m3s_c23
            m3s_c25 = ir8
            m3s_c26 = d3*m3s_c25
            m3s_c27 = (105/16)*m3s_c6
            m3s_c28 = (245/48)*d3*m3s_c11*m3s_c20 - m3s_c26*m3s_c27
            m3s_c29 = (35/48)*m3s_c18
            m3s_c30 = -35/48*m3s_c0*m3s_c11 + m3s_c29
            m3s_c31 = -12*m3s_c23*m3s_c28 - 12*m3s_c30
            m3s_c32 = d3*m3s_s0
            m3s_c33 = 504*m3s_c0*m3s_c32 - 126*m3s_c14*m3s_s1_2
            m3s_c34 = -m3s_c1*m3s_s1_2 + m3s_c32*m3s_c4
            m3s_c35 = 1/m3s_c22
            m3s_c36 = 63*m3s_s0
            m3s_c37 = -21*m3s_c20*m3s_s1_2 + m3s_c26*m3s_c36
            m3s_c38 = (28/15)*m3s_c20
            m3s_c39 = (1/15)*m3s_c35
            m3s_c40 = m3s_c12*(m3s_c10*m3s_c37 + m3s_c32*m3s_c38 - m3s_c34*m3s_c39) - m3s_c37*m3s_c7
            m3s_c41 = 3*m3s_c40
            m3s_c42 = -245/48*m3s_c11*m3s_c20*m3s_s0 + m3s_c25*m3s_c27*m3s_s0
            m3s_c43 = -d3*m3s_c41*m3s_c9 + 2*m3s_c21*m3s_s2_22 - m3s_c23*(m3s_c12*(m3s_c10*m3s_c33 + (56/5)*m3s_c14*m3s_c32 - 2/15*m3s_c35*m3s_c37 + (1/5)*m3s_c34/m3s_c19) - m3s_c33*m3s_c7) + 3*m3s_c28*m3s_s1_2 - m3s_c42
            m3s_c44 = (245/24)*m3s_c3
            m3s_c45 = -35/8*m3s_c0*m3s_c11*m3s_s1_0 + m3s_c11*m3s_c2*m3s_c44
            m3s_c46 = d2*m3s_s0
            m3s_c47 = -m3s_c1*m3s_s1_1 + m3s_c4*m3s_c46
            m3s_c48 = m3s_c11*m3s_s0
            m3s_c49 = m3s_c44*m3s_c48
            m3s_c50 = d2*m3s_c49 - 35/8*m3s_c0*m3s_c11*m3s_s1_1
            m3s_c51 = m3s_c0*m3s_c11
            m3s_c52 = d3*m3s_c11
            m3s_c53 = m3s_c52*m3s_s0
            m3s_c54 = 4*m3s_c23
            m3s_c55 = m3s_c44*m3s_c53 - 35/8*m3s_c51*m3s_s1_2
            m3s_c56 = -7/48*m3s_c15 + (5/16)*m3s_c16
            m3s_c57 = (35/48)*d3*m3s_c0*m3s_c11 - d3*m3s_c29
            m3s_c58 = m3s_c3*m3s_c52
            m3s_c59 = (245/8)*m3s_c58
            m3s_c60 = (245/8)*m3s_c11*m3s_c20*m3s_s1_2 - 735/8*m3s_c26*m3s_c48
            m3s_c61 = m3s_c22*m3s_c60
            m3s_c62 = (1/3)*m3s_c13
            m3s_c63 = d1*m3s_c22
            m3s_c64 = 2*m3s_c40
            m3s_c65 = d2*m3s_c22
            m3s_c66 = 8*m3s_c56
            m3s_c67 = 9*m3s_c57
            m3s_c68 = (35/48)*d2*m3s_c0*m3s_c11 - d2*m3s_c29
            m3s_c69 = 3*m3s_s1_2
            m3s_c70 = d2*m3s_c25*m3s_c36 - 21*m3s_c20*m3s_s1_1
            m3s_c71 = m3s_c12*(m3s_c10*m3s_c70 + m3s_c38*m3s_c46 - m3s_c39*m3s_c47) - m3s_c7*m3s_c70
            m3s_c72 = (35/48)*d1*m3s_c0*m3s_c11 - d1*m3s_c29
            m3s_c73 = 63*m3s_c2*m3s_c25 - 21*m3s_c20*m3s_s1_0
            m3s_c74 = m3s_c12*(m3s_c10*m3s_c73 + m3s_c2*m3s_c38 - m3s_c39*m3s_c5) - m3s_c7*m3s_c73
            aA0 += -m3s_c12*(m3s_c10*m3s_c5 + m3s_c2*m3s_c8) + (1/6)*m3s_c13*(4*d1*m3s_c22*m3s_c43 - m3s_c17*(-t3s_0 - t3s_3) - m3s_c24*m3s_s2_02 - m3s_c31*m3s_s1_0 - m3s_c45) + m3s_c5*m3s_c7
            aA1 += -m3s_c12*(m3s_c10*m3s_c47 + m3s_c46*m3s_c8) + (1/6)*m3s_c13*(4*d2*m3s_c22*m3s_c43 - m3s_c17*(-t3s_1 - t3s_5) - m3s_c24*m3s_s2_12 - m3s_c31*m3s_s1_1 - m3s_c50) + m3s_c47*m3s_c7
            aA2 += -m3s_c12*(m3s_c10*m3s_c34 + m3s_c32*m3s_c8) + (1/6)*m3s_c13*((245/12)*m3s_c3*m3s_c53 - 35/4*m3s_c51*m3s_s1_2) + (1/6)*m3s_c13*(m3s_c17*(-t3s_2 - t3s_6) - 4*m3s_c22*m3s_c40 + m3s_c24*m3s_s2_22 - 12*m3s_c30*m3s_s1_2 + m3s_c31*m3s_s1_2 + m3s_c42*m3s_c54 - m3s_c43*m3s_c54 + m3s_c55) + m3s_c34*m3s_c7
            aB0 += 4*m3s_c56*m3s_s2_02 + 6*m3s_c57*m3s_s1_0 - m3s_c62*(-d1*m3s_c61 + (35/4)*m3s_c0*m3s_c11*m3s_s2_02 - m3s_c59*m3s_s1_0) - m3s_c63*m3s_c64
            aB1 += 4*m3s_c56*m3s_s2_12 + 6*m3s_c57*m3s_s1_1 - m3s_c62*(-d2*m3s_c61 + (35/4)*m3s_c0*m3s_c11*m3s_s2_12 - m3s_c59*m3s_s1_1) - m3s_c64*m3s_c65
            aB2 += -m3s_c0*m3s_c12*m3s_s0 + (35/24)*m3s_c18*m3s_s0 + m3s_c23*m3s_c64 - 4*m3s_c56*m3s_s2_22 - 6*m3s_c57*m3s_s1_2 + m3s_c62*((35/4)*m3s_c0*m3s_c11*m3s_s2_22 - m3s_c23*m3s_c60 - m3s_c49 - 245/8*m3s_c58*m3s_s1_2)
            aQ0 += -m3s_c45
            aQ1 += -m3s_c50
            aQ2 += -m3s_c55
            aW0 += -m3s_c23*m3s_c71 - m3s_c41*m3s_c65 + m3s_c66*m3s_s2_12 + m3s_c67*m3s_s1_1 + m3s_c68*m3s_c69
            aW1 += -m3s_c23*m3s_c74 - m3s_c41*m3s_c63 + m3s_c66*m3s_s2_02 + m3s_c67*m3s_s1_0 + m3s_c69*m3s_c72
            aW2 += m3s_c63*m3s_c71 - m3s_c65*m3s_c74 - 3*m3s_c68*m3s_s1_0 + 3*m3s_c72*m3s_s1_1
        if h4a:
            j = i
            d1 = 0.0
            d2 = 0.0
            d3 = -2.0 * zi
            ir = 0.5 / zi
            ir2 = ir * ir
            ir3 = ir2 * ir
            ir4 = ir3 * ir
            ir5 = ir4 * ir
            ir6 = ir5 * ir
            ir7 = ir6 * ir
            ir8 = ir7 * ir
            ir9 = ir8 * ir
            t4a_0 = b4a[0, j]
            t4a_1 = b4a[1, j]
            t4a_2 = b4a[2, j]
            t4a_3 = b4a[3, j]
            t4a_4 = b4a[4, j]
            t4a_5 = b4a[5, j]
            t4a_6 = b4a[6, j]
            m4a_s2_00 = d1*t4a_0 + d2*t4a_1 + d3*t4a_2
            m4a_s2_01 = d1*t4a_1 + d2*t4a_3 + d3*t4a_4
            m4a_s2_02 = d1*t4a_2 + d2*t4a_4 + d3*(-t4a_0 - t4a_3)
            m4a_s2_11 = d1*t4a_3 + d2*t4a_5 + d3*t4a_6
            m4a_s2_12 = d1*t4a_4 + d2*t4a_6 + d3*(-t4a_1 - t4a_5)
            m4a_s2_22 = d1*(-t4a_0 - t4a_3) + d2*(-t4a_1 - t4a_5) + d3*(-t4a_2 - t4a_6)
            m4a_s1_0 = d1*m4a_s2_00 + d2*m4a_s2_01 + d3*m4a_s2_02
            m4a_s1_1 = d1*m4a_s2_01 + d2*m4a_s2_11 + d3*m4a_s2_12
            m4a_s1_2 = d1*m4a_s2_02 + d2*m4a_s2_12 + d3*m4a_s2_22
            m4a_c0 = ir7
            m4a_c1 = 15*m4a_c0
            m4a_c2 = d2*m4a_s1_2
            m4a_c3 = b4
            m4a_c4 = (1/900)*m4a_c3
            m4a_c5 = b2
            m4a_c6 = m4a_c0*m4a_c3
            m4a_c7 = (2/15)*m4a_c6
            m4a_c8 = d1*m4a_c7
            m4a_c9 = d2*m4a_c7
            m4a_c10 = ir9
            m4a_c11 = d3*m4a_c10*m4a_c3
            m4a_c12 = (7/15)*m4a_c11
            m4a_c13 = d1*m4a_s2_01
            m4a_c14 = (14/15)*m4a_c11
            m4a_c15 = d2*m4a_c14
            m4a_c16 = ir3
            m4a_c17 = d1*m4a_c16
            m4a_c18 = d1*m4a_s2_12
            m4a_c19 = ir6
            m4a_c20 = 105*m4a_c19
            m4a_c21 = d1*m4a_s1_1
            m4a_c22 = m4a_c3*(105*d2*m4a_c19*m4a_s1_0 - m4a_c20*m4a_c21)
            m4a_c23 = (1/300)*m4a_c22
            m4a_c24 = ir5
            m4a_c25 = m4a_c16*m4a_c4
            m4a_c26 = d3*m4a_c25
            m4a_c27 = (14/15)*d2*m4a_c19*m4a_c3*m4a_s2_02 - 4*d3*ir2*m4a_c23 - 14/15*m4a_c18*m4a_c19*m4a_c3 - 4*m4a_c26*(630*d2*m4a_c24*m4a_s1_0 - 630*m4a_c21*m4a_c24)
            m4a_c28 = d1*m4a_s1_2
            m4a_c29 = d1*m4a_s2_11
            m4a_c30 = m4a_c16*m4a_c27
            m4a_c31 = d2*m4a_s2_02
            m4a_c32 = m4a_c16*m4a_c22
            m4a_c33 = (1/30)*m4a_c6
            m4a_c34 = m4a_c33*m4a_s1_1
            m4a_c35 = (1/15)*m4a_c6
            m4a_c36 = -1/30*m4a_c0*m4a_c3*m4a_s1_0
            m4a_c37 = (1/450)*m4a_c32
            m4a_c38 = (1/10)*m4a_c6
            m4a_c39 = -d3*m4a_c20*m4a_s1_0 + m4a_c20*m4a_c28
            m4a_c40 = 105*d3*m4a_c19*m4a_s1_1 - m4a_c2*m4a_c20
            aA0 += -m4a_c4*(15*d3*m4a_c0*m4a_s1_1 - m4a_c1*m4a_c2) + (1/6)*m4a_c5*(-m4a_c12*m4a_s1_1 - m4a_c13*m4a_c14 + m4a_c15*m4a_s2_00 + m4a_c17*m4a_c27 + m4a_c7*m4a_s2_12 + m4a_c8*t4a_4 - m4a_c9*t4a_2)
            aA1 += -m4a_c4*(-d3*m4a_c1*m4a_s1_0 + m4a_c1*m4a_c28) + (1/6)*m4a_c5*(d2*m4a_c30 + m4a_c12*m4a_s1_0 - m4a_c14*m4a_c29 + m4a_c15*m4a_s2_01 - m4a_c7*m4a_s2_02 + m4a_c8*t4a_6 - m4a_c9*t4a_4)
            aA2 += -m4a_c4*(15*d2*m4a_c0*m4a_s1_0 - m4a_c1*m4a_c21) + (1/6)*m4a_c5*((14/15)*d1*d3*m4a_c10*m4a_c3*m4a_s2_12 + (2/15)*d2*m4a_c0*m4a_c3*(-t4a_0 - t4a_3) - d3*m4a_c30 - m4a_c14*m4a_c31 - 1/225*m4a_c32 - m4a_c8*(-t4a_1 - t4a_5))
            aB0 += (1/15)*d2*m4a_c0*m4a_c3*m4a_s2_00 - m4a_c13*m4a_c35 - 1/450*m4a_c17*m4a_c22 - m4a_c34
            aB1 += (1/15)*d2*m4a_c0*m4a_c3*m4a_s2_01 - d2*m4a_c37 - m4a_c29*m4a_c35 - m4a_c36
            aB2 += d3*m4a_c37 + m4a_c18*m4a_c35 - m4a_c31*m4a_c35
            aW0 += (1/30)*d1*m4a_c0*m4a_c3*m4a_s2_22 + (1/10)*d2*m4a_c0*m4a_c3*m4a_s2_01 - 1/300*d2*m4a_c32 - d3*m4a_c33*m4a_s2_02 - m4a_c26*m4a_c39 - m4a_c29*m4a_c38 - m4a_c36
            aW1 += (1/10)*d2*m4a_c0*m4a_c3*m4a_s2_00 - d2*m4a_c33*m4a_s2_22 + (1/30)*d3*m4a_c0*m4a_c3*m4a_s2_12 - m4a_c13*m4a_c38 - m4a_c17*m4a_c23 - m4a_c26*m4a_c40 - m4a_c34
            aW2 += (1/900)*d1*m4a_c16*m4a_c3*m4a_c39 - d1*m4a_c33*m4a_s2_02 - d2*m4a_c25*m4a_c40 - d2*m4a_c33*m4a_s2_12 + (1/30)*d3*m4a_c0*m4a_c3*m4a_s2_00 + (1/30)*d3*m4a_c0*m4a_c3*m4a_s2_11 - m4a_c33*m4a_s1_2
        # ---- END GENERATED ----
        z = zi
        vel[0, i] += aA0 + z * (aB0 + z * aQ0)
        vel[1, i] += aA1 + z * (aB1 + z * aQ1)
        vel[2, i] += aA2 + z * (aB2 - z * aQ2)
        omg[0, i] -= 0.5 * (aW0 + 2.0 * z * aQ1)
        omg[1, i] += 0.5 * (aW1 + 2.0 * z * aQ0)
        omg[2, i] += 0.5 * aW2


def self_image_motion(pos, modes, b, eta, which=KERNEL_MODES):
    """Lone-sphere image parts (N, 3) x 2 of V and Omega: the Faxen velocities of each sphere's own image flow
    of the modes in ``which`` (a :class:`particles.SlipModes` or None), no pair terms (coincident centres
    allowed); positions (N, 3) with heights > 0. ``V^A, Omega^A`` are not included."""
    n = pos.shape[0]
    arrays, flags = mode_arrays(modes, which)
    vel, omg = np.zeros((3, n)), np.zeros((3, n))
    if n and np.any(flags):
        self_image_kernel(np.ascontiguousarray(pos.T, dtype=float), *arrays, flags, float(b), float(eta), vel, omg)
    return vel.T.copy(), omg.T.copy()


# ============================================================================ derivation (sympy; not run at import)
_ARR = {"2s": "e2s", "3t": "v3t", "3a": "a3a", "3s": "s3s", "4a": "b4a"}
#: per-source sums of the generated block (module docstring): V = A + z B + z^2 M Q, Omega from W and Q
_OUTPUTS = ("A0", "A1", "A2", "B0", "B1", "B2", "Q0", "Q1", "Q2", "W0", "W1", "W2")
_BEGIN = "# ---- BEGIN GENERATED (python -m particles._wall_kernels) ----"
_BEGIN_SELF = "# ---- BEGIN GENERATED SELF (python -m particles._wall_kernels) ----"
_END = "# ---- END GENERATED ----"


def _free_quantities(mode):
    """sympy: (tensor symbols, definitions [(symbol, expr)] of the contracted tensors, the 12 sums
    :data:`_OUTPUTS` at displacement d = (d1, d2, d3), ``ir = 1/|d|``) of the free flow of ``mode``
    (particles.greens.reflection; module docstring): from ``U``, ``G_ac = d_c U_a``, ``Q = grad(P/eta)``,
    ``QZ = d_z Q``, ``HZ = d_z grad U_z``, ``bb = b^2/6``, ``m = diag M``::

        A_a = -U_a + bb m_a (Q_a - 4 HZ_a) - 2 bb Q_z delta_az,   B_a = 2 m_a (G_za - bb QZ_a),
        W = (G_yz + 3 G_zy, G_xz + 3 G_zx, G_xy - G_yx);
        V = A + z B + z^2 M Q,   Omega = (-(W_x + 2 z Q_y), W_y + 2 z Q_x, W_z)/2."""
    import sympy as sp

    d = sp.symbols("d1 d2 d3", real=True)
    b = sp.Symbol("b", positive=True)
    ir = sp.Symbol("ir", positive=True)
    t = sp.symbols(f"t{mode}_0:{_NCOMP[mode]}", real=True)
    deriv = {ir: [-d[c] * ir**3 for c in range(3)]}
    defs = []
    pre = f"m{mode}_"

    def sym(name, expr, derivs):
        s = sp.Symbol(pre + name, real=True)
        deriv[s] = derivs
        defs.append((s, expr))
        return s

    def D(f, c):  # total derivative d/d d_c through the contracted tensors and ir
        f = sp.sympify(f)
        out = sp.diff(f, d[c])
        for s, ds in deriv.items():
            if f.has(s):
                out += sp.diff(f, s) * ds[c]
        return out

    def grad(f):
        return [D(f, c) for c in range(3)]

    def curl(v):
        return [D(v[2], 1) - D(v[1], 2), D(v[0], 2) - D(v[2], 0), D(v[1], 0) - D(v[0], 1)]

    rng = range(3)
    if mode in ("2s", "3a"):
        xx, xy, xz, yy, yz = t
        E = [[xx, xy, xz], [xy, yy, yz], [xz, yz, -xx - yy]]
        e1 = [sym(f"e1_{a}", sum(E[a][c] * d[c] for c in rng), [E[a][c] for c in rng]) for a in rng]
    if mode in ("3s", "4a"):
        xxx, xxy, xxz, xyy, xyz, yyy, yyz = t
        val = {(0, 0, 0): xxx, (0, 0, 1): xxy, (0, 0, 2): xxz, (0, 1, 1): xyy, (0, 1, 2): xyz,
               (0, 2, 2): -xxx - xyy, (1, 1, 1): yyy, (1, 1, 2): yyz, (1, 2, 2): -xxy - yyy, (2, 2, 2): -xxz - yyz}
        S = lambda *k: val[tuple(sorted(k))]  # noqa: E731
        s2 = {}
        for a in rng:
            for c in range(a, 3):
                s2[a, c] = s2[c, a] = sym(f"s2_{a}{c}", sum(S(a, c, e) * d[e] for e in rng), [S(a, c, e) for e in rng])
        s1 = [sym(f"s1_{a}", sum(s2[a, c] * d[c] for c in rng), [2 * s2[a, c] for c in rng]) for a in rng]
    p = sp.Integer(0)
    if mode == "2s":  # u = (b^4/6) grad phi + (5 b^2/6) d phi, phi = E:D^2 = 3 E:dd/r^5, p/eta = (5/3) b^2 phi
        e0 = sym("e0", sum(e1[a] * d[a] for a in rng), [2 * e1[c] for c in rng])
        phi = 3 * e0 * ir**5
        g = grad(phi)
        u = [b**4 / 6 * g[a] + sp.Rational(5, 6) * b**2 * d[a] * phi for a in rng]
        p = sp.Rational(5, 3) * b**2 * phi
    elif mode == "3t":  # u = (b^3/45) grad(V.grad(1/r))
        v0 = sym("v0", sum(t[a] * d[a] for a in rng), list(t))
        u = [b**3 / 45 * x for x in grad(-v0 * ir**3)]
    elif mode == "3a":  # u = -(b^3/27) curl(A.grad(1/r))
        u = [-b**3 / 27 * x for x in curl([-e1[a] * ir**3 for a in rng])]
    elif mode == "3s":  # psi = S:ddd/r^7, u = (5 b^5/48) grad psi + (35 b^3/24)(-(r^2/30) grad psi + (4/15) d psi)
        s0 = sym("s0", sum(s1[a] * d[a] for a in rng), [3 * s1[c] for c in rng])
        psi = s0 * ir**7
        g = grad(psi)
        u = [sp.Rational(5, 48) * b**5 * g[a]
             + sp.Rational(35, 24) * b**3 * (-g[a] / (30 * ir**2) + sp.Rational(4, 15) * d[a] * psi) for a in rng]
        p = sp.Rational(35, 24) * b**3 * psi
    elif mode == "4a":  # u = (b^4/900) curl(B:D^2), (B:D^2)_c = 3 (B:dd)_c/r^5
        u = [b**4 / 900 * x for x in curl([3 * s1[c] * ir**5 for c in rng])]
    G = [[D(u[a], c) for c in rng] for a in rng]
    gp = grad(p)
    qz = [D(gp[2], c) for c in rng]
    hz = [D(G[2][2], c) for c in rng]
    bb = b**2 / 6
    m = (1, 1, -1)  # M
    A = [-u[a] + bb * (m[a] * gp[a] - 4 * m[a] * hz[a]) for a in rng]
    A[2] += bb * (-2 * gp[2])
    B = [2 * m[a] * G[2][a] - 2 * bb * m[a] * qz[a] for a in rng]
    W = [G[1][2] + 3 * G[2][1], G[0][2] + 3 * G[2][0], G[0][1] - G[1][0]]
    return t, defs, A + B + gp + W


#: the summed pair outputs of :func:`pair_kernel`'s generated block: V and b Omega
_PAIR_OUTPUTS = ("vx", "vy", "vz", "wx", "wy", "wz")
#: highest power of ``ir`` that pair_kernel computes before the generated block
_PAIR_KMAX = 9


def _pair_outputs(vals):
    """sympy: the 12 sums :data:`_OUTPUTS` combined with the receiver height ``z`` into V and b Omega (b = 1)."""
    import sympy as sp

    A, B, Q, W = vals[0:3], vals[3:6], vals[6:9], vals[9:12]
    z = sp.Symbol("z", real=True)
    return [A[0] + z * (B[0] + z * Q[0]), A[1] + z * (B[1] + z * Q[1]), A[2] + z * (B[2] - z * Q[2]),
            -(W[0] / 2 + z * Q[1]), W[1] / 2 + z * Q[0], W[2] / 2]


def _generate(self_only=False) -> str:
    """The generated block of :func:`pair_kernel` (indented for its source loop): per mode, the contracted
    tensors, common subexpressions and the pair's V and b Omega, in units of the radius (b = 1, so no powers of b
    in the loop) with the receiver height folded in per pair (six sums instead of twelve, fewer live registers);
    ``self_only``: the formulas for the one source j = i at ``d = (0, 0, -2 z_i)`` (no source loop; the twelve
    sums in physical units, for :func:`self_image_kernel`)."""
    import re

    import sympy as sp
    from sympy.printing.pycode import pycode

    ind = " " * (8 if self_only else 12)
    lines = [ind + (_BEGIN_SELF if self_only else _BEGIN)]
    ir, b = sp.Symbol("ir", positive=True), sp.Symbol("b", positive=True)
    powers = {ir**k: sp.Symbol(f"ir{k}") for k in range(2, 16)}  # explicit products: no powi in the loop
    powers.update({b**k: sp.Symbol(f"b{k}") for k in range(2, 6)})
    for mode in KERNEL_MODES:
        t, defs, vals = _free_quantities(mode)
        vals = [sp.sympify(v) for v in vals]
        if not self_only:
            vals = _pair_outputs([v.subs(b, 1) for v in vals])
        repl, red = sp.cse(vals, symbols=sp.numbered_symbols(f"m{mode}_c"))
        repl = [(s, e.xreplace(powers)) for s, e in repl]
        red = [sp.sympify(e).xreplace(powers) for e in red]
        code = [f"{s} = {pycode(e)}" for s, e in defs] + [f"{s} = {pycode(e)}" for s, e in repl]
        names = _OUTPUTS if self_only else _PAIR_OUTPUTS
        code += [f"{'a' if self_only else ''}{name} += {pycode(e)}" for name, e in zip(names, red) if e != 0]
        code = [re.sub(r"(\w+)\*\*(\d+)", lambda g: "(" + "*".join([g[1]] * int(g[2])) + ")", c) for c in code]
        text = "\n".join(code)
        assert "**" not in text, text
        kmax = max([k for k in range(2, 16) if f"ir{k}" in text] + [1])
        lines.append(f"{ind}if {('h' + mode)}:")
        if self_only:
            body = ["j = i", "d1 = 0.0", "d2 = 0.0", "d3 = -2.0 * zi", "ir = 0.5 / zi"]
            body += ["ir2 = ir * ir"] + [f"ir{k} = ir{k - 1} * ir" for k in range(3, kmax + 1)]
        else:
            assert kmax <= _PAIR_KMAX, kmax
            body = []
        body += [f"{t[k]} = {_ARR[mode]}[{k}, j]" for k in range(len(t))] + code
        lines += [ind + "    " + x for x in body]
    lines.append(ind + _END)
    return "\n".join(lines) + "\n"


def _regenerate(path=None) -> bool:
    """Rewrite the generated block of this file; True if it changed."""
    from pathlib import Path

    path = Path(path or __file__)
    text = path.read_text()
    new = text
    for self_only, begin in ((False, " " * 12 + _BEGIN), (True, " " * 8 + _BEGIN_SELF)):
        a = new.index(begin)
        b = new.index(_END, a) + len(_END) + 1
        new = new[:a] + _generate(self_only) + new[b:]
    if new != text:
        path.write_text(new)
    return new != text


if __name__ == "__main__":
    print("regenerated" if _regenerate() else "up to date")
