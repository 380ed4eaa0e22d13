"""Compiled matrix-free pair part of the rigid-body motion next to a no-slip wall (numba, parallel over
receivers): the direct (unbounded) pairs and the images, in one kernel (:func:`pair_kernel`), so that
:meth:`particles.plane.Wall.rigid_body_motion` makes one parallel pass over the receivers for both.

For every receiver i, over every source j (the self pair j = i included for the images: the image of a sphere acts
on the sphere itself; excluded for the direct terms):

* direct pairs: the far RPY mobilities and the slip flows of :func:`particles._unbounded_kernels.rigid_body_kernel`
  (the same formulas, in units of b and the storage below; the one-body terms and the overlap form of close
  pairs are added by the caller, as :meth:`particles.Unbounded.rigid_body_motion` does);
* forces and torques: the wall parts of the Rotne-Prager-Blake mobilities, the closed forms of
  :mod:`particles.greens.wall` (``image_tt``, ``image_rt``, ``image_tr = image_rt(y, x)^T``, ``image_rr``;
  :func:`_force_torque_images`), generated like the modes below (polynomials in d and 1/|d|: the ratio
  ``z_y/(z_x + z_y)`` only enters times ``e_z``, so no division is left);
* slip modes 2s, 3t, 3a, 3s, 4a: the Faxen velocities of the Lorentz images (:mod:`particles.greens.reflection`),
  ``V = w + (b^2/(6 eta)) grad q``, ``Omega = curl w/2`` at the receiver ``x`` with (``M = diag(1, 1, -1)``,
  ``U, G = grad U, H = grad grad U, P, grad P, grad grad P`` the free flow and pressure of the source at
  ``d = M x - y``, ``z = x_z``)::

      w = -U + 2 z M.G_z. + (z^2/eta) M.grad P
      grad q = M.grad P - 2 (d_z P) e_z - 2 z M.(grad grad P)_z. - 4 eta M.H_zz.
      Omega = curl w/2 = (-(G_xz + 3 G_zy + 2 z P_y/eta), G_xz + 3 G_zx + 2 z P_x/eta, G_xy - G_yx)/2
      (G_ab = d_b U_a; the terms z M H_z M and z^2 M HP M of grad w are symmetric and drop out of the curl).

  Only 21 numbers of the free flow enter (``U``, ``G``, ``grad P``, ``d_z grad P``, ``d_z grad U_z``; pressures
  divided by eta), in 12 combinations independent of the receiver height (:func:`_free_quantities`, the free
  flows written through contracted tensors ``E.d``, ``E:dd``, ``S.d``, ``S:dd``, ``S:ddd`` whose derivatives are
  known), combined with the receiver height per pair into V and b Omega (:func:`_pair_outputs`, b = 1).

  The image code of a pair is generated with sympy (:func:`_image_code`): each of the six outputs is expanded into
  monomials of the source's quantities and the horizontal displacement (d1, d2) times polynomials in d_z, z and
  1/|d|; those polynomials are few (about ten per mode, shared by the outputs) and evaluated once per pair
  (Horner in 1/|d|^2), the x and y components share their factors (``V_x = d1 K + ..., V_y = d2 K + ...``), then
  common subexpressions: about 60 % of the operations of one common-subexpression pass over the raw formulas.
  :func:`_generate` pastes the code between the GENERATED markers below; ``python -m particles._wall_kernels``
  rewrites that block and its self-only twin (``tests/particles/test_wall_kernels.py`` checks that both are up
  to date, slow).

Units: the kernel works in units of the radius (positions / b, forces / (8 pi eta b), torques / (8 pi eta b^2), the
slip velocities as they are), so no power of b is left in the loops; :func:`pair_motion` scales in and out.
Per receiver the kernel first computes the inverse distances to every source (direct and image; short loops of
square roots), then makes one pass over the sources per term: direct F, T, 2s, 3t, 3a, 3s, 4a
(:func:`_direct_force` ...), then the images of the same seven (generated, :func:`_image_force` ...). Each pass
is its own compiled function (one short loop without branches; the flags choose the passes) and reads its own
source arrays only (at most 14 rows of N: they stay in the core's L2 cache at N = 4000, where one pass over all
the terms, about 40 rows, did not: the cost per pair grew with N). Separate functions also keep numba's parfor
passes on a small parallel body (first compile about 10 s instead of 15 s for the same loops inline).

Lone spheres (:meth:`particles.plane.Wall.self_propulsion`): :func:`self_image_motion` evaluates only the j = i
term of the modes for every i (the same generated formulas at ``d = (0, 0, -2 z_i)``), parallel over i, O(N).

Tensor storage (:func:`mode_arrays`): 3t as (3, N); 2s and 3a as their 5 independent symmetric trace-free
components (xx, xy, xz, yy, yz) and then zz; 3s and 4a as their 7 (xxx, xxy, xxz, xyy, xyz, yyy, yyz) and then
xzz, yzz, zzz: the components the zero traces fix are stored too (O(N) once, instead of sums in every pair;
the self-only kernel reads the first 5 or 7). The inputs must be symmetric and trace-free, as ``SlipModes.full``
is.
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
_STF2 = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
_STF3 = ((0, 0, 0), (0, 0, 1), (0, 0, 2), (0, 1, 1), (0, 1, 2), (1, 1, 1), (1, 1, 2), (0, 2, 2), (1, 2, 2), (2, 2, 2))
#: receivers per chunk of the dynamic schedule of :func:`pair_kernel` (:func:`pair_motion`)
_CHUNK = 8
_NCOMP = {"2s": 5, "3t": 3, "3a": 5, "3s": 7, "4a": 7}
#: rows of the full storage of :func:`mode_arrays` (the independent components, then zz; xzz, yzz, zzz)
_NFULL = {"2s": 6, "3t": 3, "3a": 6, "3s": 10, "4a": 10}


def mode_arrays(modes, which=KERNEL_MODES):
    """Kernel inputs (arrays (k, N) in the full storage of the module docstring, int flags (5,)) of the modes in
    ``which`` that are non-zero; absent modes get (k, 1) zeros and flag 0."""
    arrays, flags = [], np.zeros(5, dtype=np.int64)
    for m, mode in enumerate(KERNEL_MODES):
        arr = np.zeros((_NFULL[mode], 1))
        if modes is not None and mode in which and np.any(modes.compact(mode)):
            full = modes.full(mode)
            idx = ((0,), (1,), (2,)) if mode == "3t" else (_STF2 if mode in ("2s", "3a") else _STF3)
            arr = np.ascontiguousarray(np.stack([full[(slice(None),) + k] for k in idx]))
            flags[m] = 1
        arrays.append(arr)
    return arrays, flags


@jit(inline="always")
def _add6(a, b):
    """The sum of two 6-tuples (V, b Omega)."""
    return a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4], a[5] + b[5]


@jit(parallel=True, fastmath=SAFE_FASTMATH)
def pair_kernel(pos, force, torque, e2s, v3t, a3a, s3s, b4a, flags, vel, omg):
    """Add to vel, omg (3, N) the direct pair terms (j != i, far RPY and slip flows, as
    :func:`particles._unbounded_kernels.rigid_body_kernel`) and the image terms (every j, self included) of
    every source, parallel over the receivers i, all in units of the radius (b = 1). Per receiver: the inverse
    distances to every source (direct and image) first, then one pass over the sources per term (module
    docstring: :func:`_direct_force` ... :func:`_direct_4a`, the generated :func:`_image_force` ...
    :func:`_image_4a`); each flag calls its pass or not, so the loop bodies have no branches.

    pos (3, N) / b with heights > 0; force (3, N) / (8 pi eta b), torque (3, N) / (8 pi eta b^2); modes as
    :func:`mode_arrays` (velocities, unscaled); flags int (14,): ``[F, T, 2s, 3t, 3a, 3s, 4a]`` for the direct
    terms, then the same seven for the images. Adds V to vel and b Omega to omg.
    """
    n = pos.shape[1]
    df, dt, d2s, d3t, d3a, d3s, d4a = flags[0], flags[1], flags[2], flags[3], flags[4], flags[5], flags[6]
    hf, ht, h2s, h3t, h3a, h3s, h4a = flags[7], flags[8], flags[9], flags[10], flags[11], flags[12], flags[13]
    hd = df + dt + d2s + d3t + d3a + d3s + d4a
    hi = hf + ht + h2s + h3t + h3a + h3s + h4a
    for i in prange(n):
        xi, yi, zi = pos[0, i], pos[1, i], pos[2, i]
        # inverse distances first (short loops of square roots, read by every pass)
        sd = np.empty(n)  # 1/|x_i - x_j|, 0 for j = i (direct)
        sc = np.empty(n)  # 1/|M x_i - x_j| (images)
        for j in range(n if hd else 0):
            d1 = xi - pos[0, j]
            d2 = yi - pos[1, j]
            d3 = zi - pos[2, j]
            r2 = d1 * d1 + d2 * d2 + d3 * d3
            sd[j] = 1.0 / math.sqrt(r2) if r2 > 0.0 else 0.0
        for j in range(n if hi else 0):
            d1 = xi - pos[0, j]
            d2 = yi - pos[1, j]
            d3 = zi + pos[2, j]
            sc[j] = 1.0 / math.sqrt(d1 * d1 + d2 * d2 + d3 * d3)
        acc = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)  # V, b Omega
        if df:
            acc = _add6(acc, _direct_force(xi, yi, zi, pos, sd, force))
        if dt:
            acc = _add6(acc, _direct_torque(xi, yi, zi, pos, sd, torque))
        if d2s:
            acc = _add6(acc, _direct_2s(xi, yi, zi, pos, sd, e2s))
        if d3t:
            acc = _add6(acc, _direct_3t(xi, yi, zi, pos, sd, v3t))
        if d3a:
            acc = _add6(acc, _direct_3a(xi, yi, zi, pos, sd, a3a))
        if d3s:
            acc = _add6(acc, _direct_3s(xi, yi, zi, pos, sd, s3s))
        if d4a:
            acc = _add6(acc, _direct_4a(xi, yi, zi, pos, sd, b4a))
        if hf:
            acc = _add6(acc, _image_force(xi, yi, zi, pos, sc, force))
        if ht:
            acc = _add6(acc, _image_torque(xi, yi, zi, pos, sc, torque))
        if h2s:
            acc = _add6(acc, _image_2s(xi, yi, zi, pos, sc, e2s))
        if h3t:
            acc = _add6(acc, _image_3t(xi, yi, zi, pos, sc, v3t))
        if h3a:
            acc = _add6(acc, _image_3a(xi, yi, zi, pos, sc, a3a))
        if h3s:
            acc = _add6(acc, _image_3s(xi, yi, zi, pos, sc, s3s))
        if h4a:
            acc = _add6(acc, _image_4a(xi, yi, zi, pos, sc, b4a))
        vel[0, i] += acc[0]
        vel[1, i] += acc[1]
        vel[2, i] += acc[2]
        omg[0, i] += acc[3]
        omg[1, i] += acc[4]
        omg[2, i] += acc[5]


# ---------------------------------------------------------------------------- the passes of pair_kernel
# Each returns its sums over the sources j of V and b Omega at the receiver (xi, yi, zi), units of b.
@jit(fastmath=SAFE_FASTMATH)
def _direct_force(xi, yi, zi, pos, sd, force):
    """The direct pairs (j != i) of the forces: RPY F^0_i F^0_j G and the rotlet of a Stokeslet."""
    n = pos.shape[1]
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        dz = zi - pos[2, j]
        idr = sd[j]
        idr2 = idr * idr
        idr3 = idr2 * idr
        idr5 = idr3 * idr2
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
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _direct_torque(xi, yi, zi, pos, sd, torque):
    """The direct pairs (j != i) of the torques: the rotlet and the RPY rotation of a torque."""
    n = pos.shape[1]
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        dz = zi - pos[2, j]
        idr = sd[j]
        idr2 = idr * idr
        idr3 = idr2 * idr
        idr5 = idr3 * idr2
        tx, ty, tz = torque[0, j], torque[1, j], torque[2, j]
        vx += idr3 * (ty * dz - tz * d2)
        vy += idr3 * (tz * d1 - tx * dz)
        vz += idr3 * (tx * d2 - ty * d1)
        xt = 1.5 * (d1 * tx + d2 * ty + dz * tz) * idr5
        wx += xt * d1 - 0.5 * tx * idr3
        wy += xt * d2 - 0.5 * ty * idr3
        wz += xt * dz - 0.5 * tz * idr3
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _direct_2s(xi, yi, zi, pos, sd, e2s):
    """The direct pairs (j != i) of the 2s modes: E.x, phi = x.E.x/r^5; u = (5/2) x phi + (4/3) grad phi,
    swirl -(5/2) x x E.x/r^5."""
    n = pos.shape[1]
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        dz = zi - pos[2, j]
        idr = sd[j]
        idr2 = idr * idr
        idr5 = idr2 * idr2 * idr
        exx, exy, exz, eyy, eyz, ezz = e2s[0, j], e2s[1, j], e2s[2, j], e2s[3, j], e2s[4, j], e2s[5, j]
        ax = exx * d1 + exy * d2 + exz * dz
        ay = exy * d1 + eyy * d2 + eyz * dz
        az = exz * d1 + eyz * d2 + ezz * dz
        c1 = (2.5 - (20.0 / 3.0) * idr2) * (ax * d1 + ay * d2 + az * dz) * idr5  # (5/2) phi - (20/3) phi/r^2
        c2 = (8.0 / 3.0) * idr5
        q = 2.5 * idr5
        vx += c1 * d1 + c2 * ax
        vy += c1 * d2 + c2 * ay
        vz += c1 * dz + c2 * az
        wx += q * (ay * dz - az * d2)
        wy += q * (az * d1 - ax * dz)
        wz += q * (ax * d2 - ay * d1)
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _direct_3t(xi, yi, zi, pos, sd, v3t):
    """The direct pairs (j != i) of the 3t modes: the source dipole (1/45)(3 x x.V/r^5 - V/r^3)."""
    n = pos.shape[1]
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        dz = zi - pos[2, j]
        idr = sd[j]
        idr3 = idr * idr * idr
        ux, uy, uz = v3t[0, j], v3t[1, j], v3t[2, j]
        c1 = (1.0 / 15.0) * (d1 * ux + d2 * uy + dz * uz) * idr3 * idr * idr
        c2 = (1.0 / 45.0) * idr3
        vx += c1 * d1 - c2 * ux
        vy += c1 * d2 - c2 * uy
        vz += c1 * dz - c2 * uz
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _direct_3a(xi, yi, zi, pos, sd, a3a):
    """The direct pairs (j != i) of the 3a modes: swirl -(1/9) x x A.x/r^5, Omega = -(1/18) grad(x.A.x/r^5)."""
    n = pos.shape[1]
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        dz = zi - pos[2, j]
        idr = sd[j]
        idr2 = idr * idr
        idr5 = idr2 * idr2 * idr
        axx, axy, axz, ayy, ayz, azz = a3a[0, j], a3a[1, j], a3a[2, j], a3a[3, j], a3a[4, j], a3a[5, j]
        ax = axx * d1 + axy * d2 + axz * dz
        ay = axy * d1 + ayy * d2 + ayz * dz
        az = axz * d1 + ayz * d2 + azz * dz
        c1 = (5.0 / 18.0) * (ax * d1 + ay * d2 + az * dz) * idr5 * idr2
        q = (1.0 / 9.0) * idr5
        vx += q * (ay * dz - az * d2)
        vy += q * (az * d1 - ax * dz)
        vz += q * (ax * d2 - ay * d1)
        wx += c1 * d1 - q * ax
        wy += c1 * d2 - q * ay
        wz += c1 * dz - q * az
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _direct_3s(xi, yi, zi, pos, sd, s3s):
    """The direct pairs (j != i) of the 3s modes: S:xx (through S.x), psi = S:xxx/r^7; u = cg grad psi + (7/18) x psi,
    swirl -(35/48) x x S:xx/r^7."""
    n = pos.shape[1]
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        dz = zi - pos[2, j]
        idr = sd[j]
        idr2 = idr * idr
        idr7 = idr2 * idr2 * idr2 * idr
        sxxx, sxxy, sxxz, sxyy, sxyz, syyy, syyz = (s3s[0, j], s3s[1, j], s3s[2, j], s3s[3, j],
                                                    s3s[4, j], s3s[5, j], s3s[6, j])
        sxzz, syzz, szzz = s3s[7, j], s3s[8, j], s3s[9, j]
        sxx = sxxx * d1 + sxxy * d2 + sxxz * dz
        sxy = sxxy * d1 + sxyy * d2 + sxyz * dz
        sxz = sxxz * d1 + sxyz * d2 + sxzz * dz
        syy = sxyy * d1 + syyy * d2 + syyz * dz
        syz = sxyz * d1 + syyz * d2 + syzz * dz
        szz = sxzz * d1 + syzz * d2 + szzz * dz
        ax = sxx * d1 + sxy * d2 + sxz * dz
        ay = sxy * d1 + syy * d2 + syz * dz
        az = sxz * d1 + syz * d2 + szz * dz
        cg = 25.0 / 72.0 - (7.0 / 144.0) * (d1 * d1 + d2 * d2 + dz * dz)
        c1 = ((7.0 / 18.0) - 7.0 * cg * idr2) * (ax * d1 + ay * d2 + az * dz) * idr7  # (7/18) psi - 7 cg psi/r^2
        c2 = 3.0 * cg * idr7
        q = (35.0 / 48.0) * idr7
        vx += c1 * d1 + c2 * ax
        vy += c1 * d2 + c2 * ay
        vz += c1 * dz + c2 * az
        wx += q * (ay * dz - az * d2)
        wy += q * (az * d1 - ax * dz)
        wz += q * (ax * d2 - ay * d1)
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _direct_4a(xi, yi, zi, pos, sd, b4a):
    """The direct pairs (j != i) of the 4a modes: swirl -(1/60) x x B:xx/r^7, Omega = -(1/120) grad(B:xxx/r^7)."""
    n = pos.shape[1]
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        dz = zi - pos[2, j]
        idr = sd[j]
        idr2 = idr * idr
        idr7 = idr2 * idr2 * idr2 * idr
        bxxx, bxxy, bxxz, bxyy, bxyz, byyy, byyz = (b4a[0, j], b4a[1, j], b4a[2, j], b4a[3, j],
                                                    b4a[4, j], b4a[5, j], b4a[6, j])
        bxzz, byzz, bzzz = b4a[7, j], b4a[8, j], b4a[9, j]
        bxx = bxxx * d1 + bxxy * d2 + bxxz * dz
        bxy = bxxy * d1 + bxyy * d2 + bxyz * dz
        bxz = bxxz * d1 + bxyz * d2 + bxzz * dz
        byy = bxyy * d1 + byyy * d2 + byyz * dz
        byz = bxyz * d1 + byyz * d2 + byzz * dz
        bzz = bxzz * d1 + byzz * d2 + bzzz * dz
        ax = bxx * d1 + bxy * d2 + bxz * dz
        ay = bxy * d1 + byy * d2 + byz * dz
        az = bxz * d1 + byz * d2 + bzz * dz
        c1 = (7.0 / 120.0) * (ax * d1 + ay * d2 + az * dz) * idr7 * idr2
        q = (1.0 / 60.0) * idr7
        c2 = (1.0 / 40.0) * idr7
        vx += q * (ay * dz - az * d2)
        vy += q * (az * d1 - ax * dz)
        vz += q * (ax * d2 - ay * d1)
        wx += c1 * d1 - c2 * ax
        wy += c1 * d2 - c2 * ay
        wz += c1 * dz - c2 * az
    return vx, vy, vz, wx, wy, wz


# the images: generated (_generate, _image_code)
# ---- BEGIN GENERATED (python -m particles._wall_kernels) ----
@jit(fastmath=SAFE_FASTMATH)
def _image_force(xi, yi, zi, pos, sc, force):
    """Wall images of the forces (Rotne-Prager-Blake): sums over the sources of V, b Omega at (xi, yi, zi)."""
    n = pos.shape[1]
    z = zi
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        d3 = -zi - pos[2, j]
        ir = sc[j]
        ir2 = ir * ir
        ir3 = ir2 * ir
        ir4 = ir3 * ir
        ir5 = ir4 * ir
        fx, fy, fz = force[0, j], force[1, j], force[2, j]
        gf_c0 = ir3
        gf_c1 = 6*d3
        gf_c2 = gf_c1*z
        gf_c3 = (z*z)
        gf_c4 = 6*gf_c3
        gf_c5 = (d3*d3)
        gf_c6 = 10*gf_c5
        gf_c7 = 10*d3
        gf_c8 = (d3*d3*d3)
        gf_c9 = gf_c7 - 70/3*gf_c8*ir2 + 10*gf_c8
        gf_c10 = 6*z
        gf_c11 = d3*gf_c4 - 2*d3 + gf_c10*gf_c5
        gf_c12 = 2*z
        gf_c13 = d3 + gf_c12
        gf_c14 = d3*gf_c12 + 2*gf_c3
        gf_c15 = (d3*d3*d3*d3)
        gf_p0 = gf_c0*(ir2*(-gf_c2 - gf_c4 + ir2*((70/3)*gf_c5*ir2 - gf_c6 - 10/3) + 2) - 1)
        gf_p1 = gf_c0*(-gf_c13 + ir2*(-gf_c11 - gf_c9*ir2))
        gf_p2 = ir*(ir2*(gf_c14 + ir2*(-10/3*gf_c5*ir2 + 2*gf_c5 + 2/3) - 2/3) - 1)
        gf_p3 = gf_c0*(-gf_c13 + ir2*(gf_c11 + gf_c9*ir2))
        gf_p4 = ir*(ir2*(-gf_c14 - gf_c5 + ir2*(gf_c10*gf_c8 + gf_c4*gf_c5 - 4*gf_c5 + ir2*(-70/3*gf_c15*ir2 + 10*gf_c15 + 20*gf_c5) - 2) - 2/3) - 1)
        gf_p5 = ir5*(gf_c1 + gf_c10 - gf_c7*ir2)
        gf_p6 = gf_c0*(ir2*(gf_c2 + 6*gf_c5 - gf_c6*ir2 + 2) + 1)
        gf_p7 = gf_c0*(2*d3*ir2 - gf_c13)
        gf_p8 = gf_c0
        gf_r0 = d2*fy
        gf_r1 = gf_p0*gf_r0
        gf_r2 = fz*gf_p1
        gf_r3 = d1*fx
        gf_r4 = gf_p0*gf_r3
        gf_r5 = gf_p5*gf_r3
        gf_r6 = fz*gf_p6
        gf_r7 = gf_p5*gf_r0
        vx += d1*gf_r1 + d1*(gf_r2 + gf_r4) + fx*gf_p2
        vy += d2*gf_r4 + d2*(gf_r1 + gf_r2) + fy*gf_p2
        vz += fz*gf_p4 + gf_p3*gf_r0 + gf_p3*gf_r3
        wx += d2*gf_r5 + d2*(gf_r6 + gf_r7) + fy*gf_p7
        wy += -d1*gf_r7 + d1*(-gf_r5 - gf_r6) - fx*gf_p7
        wz += d1*fy*gf_p8 - d2*fx*gf_p8
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _image_torque(xi, yi, zi, pos, sc, torque):
    """Wall images of the torques (Rotne-Prager-Blake): sums over the sources of V, b Omega at (xi, yi, zi)."""
    n = pos.shape[1]
    z = zi
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        d3 = -zi - pos[2, j]
        ir = sc[j]
        ir2 = ir * ir
        ir3 = ir2 * ir
        ir4 = ir3 * ir
        ir5 = ir4 * ir
        tx, ty, tz = torque[0, j], torque[1, j], torque[2, j]
        gt_c0 = ir5
        gt_c1 = 6*z
        gt_c2 = d3*ir2
        gt_c3 = ir3
        gt_c4 = (d3*d3)*ir2
        gt_c5 = (3/2)*gt_c0
        gt_p0 = gt_c0*(gt_c1 + 10*gt_c2)
        gt_p1 = gt_c3
        gt_p2 = gt_c3*(-d3 - 2*gt_c2 - 2*z)
        gt_p3 = gt_c3*(ir2*(-d3*gt_c1 - 10*gt_c4 + 2) + 1)
        gt_p4 = -gt_c5
        gt_p5 = d3*gt_c5
        gt_p6 = gt_c3*(1/2 - 3*gt_c4)
        gt_p7 = gt_c3*(1/2 - 3/2*gt_c4)
        gt_r0 = (d1*d1)
        gt_r1 = gt_p0*ty
        gt_r2 = -gt_p1*tz
        gt_r3 = gt_p0*tx
        gt_r4 = (d2*d2)
        gt_r5 = gt_p4*tx
        gt_r6 = gt_p5*tz
        gt_r7 = gt_p4*ty
        vx += d2*(-d1*gt_r3 - gt_r2) + gt_p2*ty + gt_r0*gt_r1
        vy += d1*(d2*gt_r1 + gt_r2) - gt_p2*tx - gt_r3*gt_r4
        vz += d1*gt_p3*ty - d2*gt_p3*tx
        wx += d1*(3*d2*gt_r7 + gt_r6) + gt_p6*tx + gt_r0*gt_r5 - 2*gt_r4*gt_r5
        wy += d2*(3*d1*gt_r5 + gt_r6) + gt_p6*ty - 2*gt_r0*gt_r7 + gt_r4*gt_r7
        wz += -d1*gt_p5*tx - d2*gt_p5*ty + gt_p7*tz
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _image_2s(xi, yi, zi, pos, sc, e2s):
    """Wall images of the 2s modes (Faxen velocities): sums over the sources of V, b Omega at (xi, yi, zi)."""
    n = pos.shape[1]
    z = zi
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        d3 = -zi - pos[2, j]
        ir = sc[j]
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
        t2s_5 = e2s[5, j]
        m2s_e1_0 = d1*t2s_0 + d2*t2s_1 + d3*t2s_2
        m2s_e1_1 = d1*t2s_1 + d2*t2s_3 + d3*t2s_4
        m2s_e1_2 = d1*t2s_2 + d2*t2s_4 + d3*t2s_5
        m2s_e0 = d1*m2s_e1_0 + d2*m2s_e1_1 + d3*m2s_e1_2
        g2s_c0 = ir5
        g2s_c1 = 25*d3
        g2s_c2 = (z*z)
        g2s_c3 = 25*g2s_c2
        g2s_c4 = (70/3)*z
        g2s_c5 = (d3*d3)
        g2s_c6 = ir7
        g2s_c7 = (20/3)*z
        g2s_c8 = 10*d3
        g2s_c9 = 10*g2s_c2 + g2s_c8*z
        g2s_c10 = (10/3)*d3 + (4/3)*z
        g2s_c11 = 25*z
        g2s_c12 = 35*d3
        g2s_c13 = (d3*d3*d3)
        g2s_c14 = -g2s_c8*ir2
        g2s_p0 = g2s_c0*(ir2*(-g2s_c1*z - g2s_c3 + ir2*(-d3*g2s_c4 + 105*g2s_c5*ir2 - 175/3*g2s_c5 - 35/3) + 20/3) - 5/2)
        g2s_p1 = g2s_c6*(-140/3*d3*ir2 + (50/3)*d3 + g2s_c7)
        g2s_p2 = (10/3)*g2s_c6
        g2s_p3 = g2s_c0*(g2s_c9 + ir2*(d3*g2s_c7 - 70/3*g2s_c5*ir2 + (50/3)*g2s_c5 + 10/3) - 8/3)
        g2s_p4 = g2s_c0*((20/3)*d3*ir2 - g2s_c10)
        g2s_p5 = g2s_c0*(-5/2*d3 + ir2*(d3*g2s_c3 + g2s_c11*g2s_c5 - g2s_c8 + ir2*(g2s_c12 - 105*g2s_c13*ir2 + (175/3)*g2s_c13 + g2s_c4*g2s_c5) - 10/3*z) - 5*z)
        g2s_p6 = g2s_c0*(-g2s_c9 + ir2*(-40/3*d3*z + 70*g2s_c5*ir2 - 100/3*g2s_c5 - 10) + 2/3)
        g2s_p7 = g2s_c0*(g2s_c10 + g2s_c14)
        g2s_p8 = g2s_c6*(g2s_c1 + g2s_c11 - g2s_c12*ir2)
        g2s_p9 = g2s_c0*(10*ir2 - 5/2)
        g2s_p10 = g2s_c0*(-15/2*d3 - g2s_c14 - 10*z)
        g2s_p11 = -2*g2s_c0
        g2s_r0 = g2s_p0*m2s_e0 + g2s_p1*m2s_e1_2 + g2s_p2*t2s_5
        g2s_r1 = g2s_p8*m2s_e0 + g2s_p9*m2s_e1_2
        vx += d1*g2s_r0 + g2s_p3*m2s_e1_0 + g2s_p4*t2s_2
        vy += d2*g2s_r0 + g2s_p3*m2s_e1_1 + g2s_p4*t2s_4
        vz += g2s_p5*m2s_e0 + g2s_p6*m2s_e1_2 + g2s_p7*t2s_5
        wx += d2*g2s_r1 + g2s_p10*m2s_e1_1 + g2s_p11*t2s_4
        wy += -d1*g2s_r1 - g2s_p10*m2s_e1_0 - g2s_p11*t2s_2
        wz += -5/4*d1*g2s_p11*m2s_e1_1 + (5/4)*d2*g2s_p11*m2s_e1_0
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _image_3t(xi, yi, zi, pos, sc, v3t):
    """Wall images of the 3t modes (Faxen velocities): sums over the sources of V, b Omega at (xi, yi, zi)."""
    n = pos.shape[1]
    z = zi
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        d3 = -zi - pos[2, j]
        ir = sc[j]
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
        g3t_c0 = ir5
        g3t_c1 = (2/3)*d3
        g3t_c2 = (d3*d3)
        g3t_c3 = g3t_c2*ir2
        g3t_c4 = (2/15)*z
        g3t_c5 = ir3
        g3t_c6 = (2/15)*g3t_c0
        g3t_p0 = g3t_c0*(ir2*(-g3t_c1*z - 14/9*g3t_c3 + 2/9) - 1/15)
        g3t_p1 = g3t_c0*((4/9)*d3*ir2 + g3t_c4)
        g3t_p2 = g3t_c5*(ir2*(d3*g3t_c4 + (2/9)*g3t_c3 - 2/45) + 1/45)
        g3t_p3 = g3t_c0*(-1/15*d3 - g3t_c4 + ir2*((14/9)*(d3*d3*d3)*ir2 - g3t_c1 + (2/3)*g3t_c2*z))
        g3t_p4 = g3t_c5*(ir2*(-4/15*d3*z - 2/3*g3t_c3 + 2/15) + 1/45)
        g3t_p5 = g3t_c1*ir7
        g3t_p6 = -g3t_c6
        g3t_p7 = -d3*g3t_c6
        g3t_r0 = g3t_p0*m3t_v0 + g3t_p1*t3t_2
        g3t_r1 = g3t_p5*m3t_v0 + g3t_p6*t3t_2
        vx += d1*g3t_r0 + g3t_p2*t3t_0
        vy += d2*g3t_r0 + g3t_p2*t3t_1
        vz += g3t_p3*m3t_v0 + g3t_p4*t3t_2
        wx += d2*g3t_r1 + g3t_p7*t3t_1
        wy += -d1*g3t_r1 - g3t_p7*t3t_0
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _image_3a(xi, yi, zi, pos, sc, a3a):
    """Wall images of the 3a modes (Faxen velocities): sums over the sources of V, b Omega at (xi, yi, zi)."""
    n = pos.shape[1]
    z = zi
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        d3 = -zi - pos[2, j]
        ir = sc[j]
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
        t3a_5 = a3a[5, j]
        m3a_e1_0 = d1*t3a_0 + d2*t3a_1 + d3*t3a_2
        m3a_e1_1 = d1*t3a_1 + d2*t3a_3 + d3*t3a_4
        m3a_e1_2 = d1*t3a_2 + d2*t3a_4 + d3*t3a_5
        g3a_c0 = ir7
        g3a_c1 = (10/9)*z
        g3a_c2 = d3*ir2
        g3a_c3 = ir5
        g3a_c4 = (2/9)*z
        g3a_c5 = (10/27)*g3a_c2 + g3a_c4
        g3a_c6 = (d3*d3)*ir2
        g3a_p0 = g3a_c0*(g3a_c1 + (70/27)*g3a_c2)
        g3a_p1 = -10/27*g3a_c0
        g3a_p2 = -g3a_c3*g3a_c5
        g3a_p3 = (1/9)*g3a_c3
        g3a_p4 = g3a_c3*(-1/9*d3 - g3a_c5)
        g3a_p5 = g3a_c3*(ir2*(-d3*g3a_c1 - 70/27*g3a_c6 + 10/27) + 1/9)
        g3a_p6 = g3a_c3*((20/27)*g3a_c2 + g3a_c4)
        g3a_p7 = (5/18)*d3*g3a_c0
        g3a_p8 = g3a_c3*(-5/18*g3a_c6 - 1/9)
        g3a_p9 = (1/18)*d3*g3a_c3
        g3a_r0 = (2/3)*g3a_p3
        g3a_r1 = g3a_p2*t3a_1
        g3a_r2 = g3a_p0*m3a_e1_1 + g3a_p1*t3a_4
        g3a_r3 = g3a_p3*m3a_e1_2
        g3a_r4 = -g3a_p0*m3a_e1_0 - g3a_p1*t3a_2
        g3a_r5 = -g3a_r3
        g3a_r6 = (3/2)*g3a_p3
        g3a_r7 = g3a_r6*t3a_1
        g3a_r8 = (9/4)*g3a_p1
        g3a_r9 = d2*g3a_r8
        g3a_r10 = (1/2)*g3a_p3
        g3a_r11 = g3a_p7*m3a_e1_2 - g3a_r10*t3a_5
        g3a_r12 = d1*g3a_r8
        g3a_r13 = (3/4)*g3a_p1*m3a_e1_2
        vx += d1*(d1*g3a_r2 + g3a_r1) + d2*(d1*g3a_r4 - g3a_p2*t3a_0 + g3a_r3) + g3a_p4*m3a_e1_1 + g3a_r0*t3a_4
        vy += d1*(d2*g3a_r2 + g3a_p2*t3a_3 + g3a_r5) + d2*(d2*g3a_r4 - g3a_r1) - g3a_p4*m3a_e1_0 - g3a_r0*t3a_2
        vz += d1*(g3a_p5*m3a_e1_1 + g3a_p6*t3a_4) + d2*(-g3a_p5*m3a_e1_0 - g3a_p6*t3a_2)
        wx += d1*(g3a_r11 + g3a_r6*t3a_3 + g3a_r9*m3a_e1_1) + d2*(-g3a_r7 - g3a_r9*m3a_e1_0) + g3a_p8*m3a_e1_0 + g3a_p9*t3a_2
        wy += d1*(-g3a_r12*m3a_e1_1 - g3a_r7) + d2*(g3a_r11 + g3a_r12*m3a_e1_0 + g3a_r6*t3a_0) + g3a_p8*m3a_e1_1 + g3a_p9*t3a_4
        wz += -(d1*d1)*g3a_r13 + d1*(-g3a_p7*m3a_e1_0 - g3a_r10*t3a_2) + d2*(-d2*g3a_r13 - g3a_p7*m3a_e1_1 - g3a_r10*t3a_4) + g3a_p9*t3a_0 + g3a_p9*t3a_3 + g3a_r5
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _image_3s(xi, yi, zi, pos, sc, s3s):
    """Wall images of the 3s modes (Faxen velocities): sums over the sources of V, b Omega at (xi, yi, zi)."""
    n = pos.shape[1]
    z = zi
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        d3 = -zi - pos[2, j]
        ir = sc[j]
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
        t3s_7 = s3s[7, j]
        t3s_8 = s3s[8, j]
        t3s_9 = s3s[9, j]
        m3s_s2_00 = d1*t3s_0 + d2*t3s_1 + d3*t3s_2
        m3s_s2_01 = d1*t3s_1 + d2*t3s_3 + d3*t3s_4
        m3s_s2_02 = d1*t3s_2 + d2*t3s_4 + d3*t3s_7
        m3s_s2_11 = d1*t3s_3 + d2*t3s_5 + d3*t3s_6
        m3s_s2_12 = d1*t3s_4 + d2*t3s_6 + d3*t3s_8
        m3s_s2_22 = d1*t3s_7 + d2*t3s_8 + d3*t3s_9
        m3s_s1_0 = d1*m3s_s2_00 + d2*m3s_s2_01 + d3*m3s_s2_02
        m3s_s1_1 = d1*m3s_s2_01 + d2*m3s_s2_11 + d3*m3s_s2_12
        m3s_s1_2 = d1*m3s_s2_02 + d2*m3s_s2_12 + d3*m3s_s2_22
        m3s_s0 = d1*m3s_s1_0 + d2*m3s_s1_1 + d3*m3s_s1_2
        g3s_c0 = ir7
        g3s_c1 = (245/24)*d3
        g3s_c2 = (z*z)
        g3s_c3 = (245/24)*g3s_c2
        g3s_c4 = (35/2)*z
        g3s_c5 = (d3*d3)
        g3s_c6 = (35/24)*z
        g3s_c7 = (35/6)*z
        g3s_c8 = d3*ir2
        g3s_c9 = ir5
        g3s_c10 = (35/8)*d3
        g3s_c11 = (35/8)*g3s_c2
        g3s_c12 = d3*g3s_c7
        g3s_c13 = (245/24)*g3s_c5
        g3s_c14 = (7/12)*z
        g3s_c15 = (5/3)*z
        g3s_c16 = (105/8)*d3
        g3s_c17 = (d3*d3*d3)
        g3s_p0 = g3s_c0*(ir2*(-g3s_c1*z - g3s_c3 + ir2*(-d3*g3s_c4 + (385/8)*g3s_c5*ir2 - 245/8*g3s_c5 - 35/8) + 175/72) - 35/48)
        g3s_p1 = g3s_c0*(g3s_c6 + ir2*((245/18)*d3 + g3s_c7 - 105/4*g3s_c8))
        g3s_p2 = g3s_c0*((35/12)*ir2 - 35/36)
        g3s_p3 = g3s_c9*(ir2*(g3s_c10*z + g3s_c11 + ir2*(g3s_c12 + g3s_c13 - 105/8*g3s_c5*ir2 + 35/24) - 25/24) + 7/48)
        g3s_p4 = g3s_c9*(-g3s_c14 + ir2*((35/6)*d3*ir2 - 35/9*d3 - g3s_c15))
        g3s_p5 = g3s_c9*(7/36 - 5/12*ir2)
        g3s_p6 = g3s_c0*(-35/48*d3 - g3s_c6 + ir2*(d3*g3s_c3 - g3s_c10 + g3s_c13*z + ir2*(g3s_c16 - 385/8*g3s_c17*ir2 + (245/8)*g3s_c17 + g3s_c4*g3s_c5) - 35/18*z))
        g3s_p7 = g3s_c9*(ir2*(-g3s_c11 - g3s_c12 + ir2*(-35/3*d3*z + (315/8)*g3s_c5*ir2 - 1715/72*g3s_c5 - 35/8) + 65/72) + 7/48)
        g3s_p8 = g3s_c9*(g3s_c14 + ir2*((175/36)*d3 + g3s_c15 - 35/4*g3s_c8))
        g3s_p9 = ir9*(g3s_c1 - g3s_c16*ir2 + (245/24)*z)
        g3s_p10 = g3s_c0*((35/8)*ir2 - 35/16)
        g3s_p11 = g3s_c0*((35/8)*d3*ir2 - 175/48*d3 - 35/8*z)
        g3s_p12 = (35/48)*g3s_c0
        g3s_r0 = g3s_p0*m3s_s0 + g3s_p1*m3s_s1_2 + g3s_p2*m3s_s2_22
        g3s_r1 = 3*g3s_p5
        g3s_r2 = g3s_p10*m3s_s1_2 + g3s_p9*m3s_s0
        vx += d1*g3s_r0 + g3s_p3*m3s_s1_0 + g3s_p4*m3s_s2_02 + g3s_p5*t3s_7
        vy += d2*g3s_r0 + g3s_p3*m3s_s1_1 + g3s_p4*m3s_s2_12 + g3s_p5*t3s_8
        vz += -g3s_p5*t3s_9 + g3s_p6*m3s_s0 + g3s_p7*m3s_s1_2 + g3s_p8*m3s_s2_22
        wx += d2*g3s_r2 + g3s_p11*m3s_s1_1 + g3s_r1*m3s_s2_12
        wy += -d1*g3s_r2 - g3s_p11*m3s_s1_0 - g3s_r1*m3s_s2_02
        wz += d1*g3s_p12*m3s_s1_1 - d2*g3s_p12*m3s_s1_0
    return vx, vy, vz, wx, wy, wz


@jit(fastmath=SAFE_FASTMATH)
def _image_4a(xi, yi, zi, pos, sc, b4a):
    """Wall images of the 4a modes (Faxen velocities): sums over the sources of V, b Omega at (xi, yi, zi)."""
    n = pos.shape[1]
    z = zi
    vx = vy = vz = 0.0
    wx = wy = wz = 0.0
    for j in range(n):
        d1 = xi - pos[0, j]
        d2 = yi - pos[1, j]
        d3 = -zi - pos[2, j]
        ir = sc[j]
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
        t4a_7 = b4a[7, j]
        t4a_8 = b4a[8, j]
        t4a_9 = b4a[9, j]
        m4a_s2_00 = d1*t4a_0 + d2*t4a_1 + d3*t4a_2
        m4a_s2_01 = d1*t4a_1 + d2*t4a_3 + d3*t4a_4
        m4a_s2_02 = d1*t4a_2 + d2*t4a_4 + d3*t4a_7
        m4a_s2_11 = d1*t4a_3 + d2*t4a_5 + d3*t4a_6
        m4a_s2_12 = d1*t4a_4 + d2*t4a_6 + d3*t4a_8
        m4a_s2_22 = d1*t4a_7 + d2*t4a_8 + d3*t4a_9
        m4a_s1_0 = d1*m4a_s2_00 + d2*m4a_s2_01 + d3*m4a_s2_02
        m4a_s1_1 = d1*m4a_s2_01 + d2*m4a_s2_11 + d3*m4a_s2_12
        m4a_s1_2 = d1*m4a_s2_02 + d2*m4a_s2_12 + d3*m4a_s2_22
        g4a_c0 = ir9
        g4a_c1 = (7/30)*z
        g4a_c2 = d3*ir2
        g4a_c3 = ir7
        g4a_c4 = (1/15)*z
        g4a_c5 = (1/60)*d3
        g4a_c6 = (d3*d3)*ir2
        g4a_p0 = g4a_c0*(g4a_c1 + (7/10)*g4a_c2)
        g4a_p1 = -7/45*g4a_c0
        g4a_p2 = g4a_c3*(-7/45*g4a_c2 - g4a_c4)
        g4a_p3 = (1/45)*g4a_c3
        g4a_p4 = g4a_c3*(-7/90*g4a_c2 - g4a_c5 - 1/30*z)
        g4a_p5 = g4a_c3*(ir2*(-d3*g4a_c1 - 7/10*g4a_c6 + 7/90) + 1/60)
        g4a_p6 = g4a_c3*((14/45)*g4a_c2 + g4a_c4)
        g4a_p7 = (7/120)*d3*g4a_c0
        g4a_p8 = g4a_c3*(-7/120*g4a_c6 - 1/60)
        g4a_p9 = g4a_c3*g4a_c5
        g4a_r0 = g4a_p3*m4a_s2_12
        g4a_r1 = g4a_p0*m4a_s1_1 + g4a_p1*m4a_s2_12
        g4a_r2 = g4a_p2*m4a_s2_01 + g4a_p3*t4a_4
        g4a_r3 = (3/4)*g4a_p3
        g4a_r4 = g4a_r3*m4a_s1_2
        g4a_r5 = -g4a_p0*m4a_s1_0 - g4a_p1*m4a_s2_02
        g4a_r6 = g4a_p3*m4a_s2_02
        g4a_r7 = -g4a_r4
        g4a_r8 = (9/4)*g4a_p3
        g4a_r9 = g4a_r8*m4a_s2_01
        g4a_r10 = (9/8)*g4a_p1
        g4a_r11 = d2*g4a_r10
        g4a_r12 = g4a_p7*m4a_s1_2 - g4a_r3*m4a_s2_22
        g4a_r13 = d1*g4a_r10
        g4a_r14 = (3/8)*g4a_p1*m4a_s1_2
        vx += d1*(d1*g4a_r1 + g4a_r2) + d2*(d1*g4a_r5 - g4a_p2*m4a_s2_00 - g4a_p3*t4a_2 + g4a_r4) + g4a_p4*m4a_s1_1 + g4a_r0
        vy += d1*(d2*g4a_r1 + g4a_p2*m4a_s2_11 + g4a_p3*t4a_6 + g4a_r7) + d2*(d2*g4a_r5 - g4a_r2) - g4a_p4*m4a_s1_0 - g4a_r6
        vz += d1*(-g4a_p3*t4a_8 + g4a_p5*m4a_s1_1 + g4a_p6*m4a_s2_12) + d2*(g4a_p3*t4a_7 - g4a_p5*m4a_s1_0 - g4a_p6*m4a_s2_02)
        wx += d1*(g4a_r11*m4a_s1_1 + g4a_r12 + g4a_r8*m4a_s2_11) + d2*(-g4a_r11*m4a_s1_0 - g4a_r9) + g4a_p8*m4a_s1_0 + g4a_p9*m4a_s2_02
        wy += d1*(-g4a_r13*m4a_s1_1 - g4a_r9) + d2*(g4a_r12 + g4a_r13*m4a_s1_0 + g4a_r8*m4a_s2_00) + g4a_p8*m4a_s1_1 + g4a_p9*m4a_s2_12
        wz += -(d1*d1)*g4a_r14 + d1*(-g4a_p7*m4a_s1_0 - 3/4*g4a_r6) + d2*(-d2*g4a_r14 - g4a_p7*m4a_s1_1 - 3/4*g4a_r0) + g4a_p9*m4a_s2_00 + g4a_p9*m4a_s2_11 + g4a_r7
    return vx, vy, vz, wx, wy, wz


# ---- END GENERATED ----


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


def _free_quantities(mode, full=False):
    """sympy: (tensor symbols, definitions [(symbol, expr)] of the contracted tensors, the 12 sums
    :data:`_OUTPUTS` at displacement d = (d1, d2, d3), ``ir = 1/|d|``) of the free flow of ``mode``
    (particles.greens.reflection; module docstring): from ``U``, ``G_ac = d_c U_a``, ``Q = grad(P/eta)``,
    ``QZ = d_z Q``, ``HZ = d_z grad U_z``, ``bb = b^2/6``, ``m = diag M``::

        A_a = -U_a + bb m_a (Q_a - 4 HZ_a) - 2 bb Q_z delta_az,   B_a = 2 m_a (G_za - bb QZ_a),
        W = (G_yz + 3 G_zy, G_xz + 3 G_zx, G_xy - G_yx);
        V = A + z B + z^2 M Q,   Omega = (-(W_x + 2 z Q_y), W_y + 2 z Q_x, W_z)/2.

    ``full``: the components fixed by the zero traces (zz; xzz, yzz, zzz) are symbols of their own (the full
    storage of :func:`mode_arrays`), not sums of the others."""
    import sympy as sp

    d = sp.symbols("d1 d2 d3", real=True)
    b = sp.Symbol("b", positive=True)
    ir = sp.Symbol("ir", positive=True)
    t = sp.symbols(f"t{mode}_0:{(_NFULL if full else _NCOMP)[mode]}", real=True)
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
        xx, xy, xz, yy, yz = t[:5]
        E = [[xx, xy, xz], [xy, yy, yz], [xz, yz, t[5] if full else -xx - yy]]
        e1 = [sym(f"e1_{a}", sum(E[a][c] * d[c] for c in rng), [E[a][c] for c in rng]) for a in rng]
    if mode in ("3s", "4a"):
        xxx, xxy, xxz, xyy, xyz, yyy, yyz = t[:7]
        xzz, yzz, zzz = t[7:] if full else (-xxx - xyy, -xxy - yyy, -xxz - yyz)
        val = {(0, 0, 0): xxx, (0, 0, 1): xxy, (0, 0, 2): xxz, (0, 1, 1): xyy, (0, 1, 2): xyz,
               (0, 2, 2): xzz, (1, 1, 1): yyy, (1, 1, 2): yyz, (1, 2, 2): yzz, (2, 2, 2): zzz}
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


def _pair_outputs(vals):
    """sympy: the 12 sums :data:`_OUTPUTS` combined with the receiver height ``z`` into V and b Omega (b = 1)."""
    import sympy as sp

    A, B, Q, W = vals[0:3], vals[3:6], vals[6:9], vals[9:12]
    z = sp.Symbol("z", real=True)
    return [A[0] + z * (B[0] + z * Q[0]), A[1] + z * (B[1] + z * Q[1]), A[2] + z * (B[2] - z * Q[2]),
            -(W[0] / 2 + z * Q[1]), W[1] / 2 + z * Q[0], W[2] / 2]


def _horner_ir(c, ir, ir2):
    """sympy: a polynomial in ``ir`` (coefficients polynomials in d3, z) as ``ir^k * (Horner in ir2)`` per parity
    of the powers."""
    import sympy as sp

    terms = {k[0]: co for k, co in sp.Poly(c, ir).terms()}
    kmin, out = min(terms), 0
    for parity in (0, 1):
        ks = sorted(k for k in terms if (k - kmin) % 2 == parity)
        if ks:
            h = 0
            for k in range(ks[-1], ks[0] - 1, -2):
                h = h * ir2 + terms.get(k, 0)
            out += ir**ks[0] * h
    return out


def _force_torque_images():
    """sympy: the six pair outputs (V, b Omega; b = 1, receiver height ``z``) of the wall images of a force
    (fx, fy, fz) and of a torque (tx, ty, tz) of a source at height ``-d3 - z``: the Rotne-Prager-Blake wall parts
    of :mod:`particles.greens.wall` (``image_tt``, ``image_rt``; ``image_tr = image_rt(y, x)^T``, ``image_rr``) at
    ``d = M x - y``. Polynomials in d and ir: the ratios ``hh = z_y/(z_x + z_y)`` only enter times ``e_z``, and
    ``hh e_z = z_y ir``."""
    import sympy as sp

    d1, d2, d3 = sp.symbols("d1 d2 d3", real=True)
    ir, z = sp.Symbol("ir", positive=True), sp.Symbol("z", real=True)
    fx, fy, fz, tx, ty, tz = sp.symbols("fx fy fz tx ty tz", real=True)
    zj = -d3 - z
    ex, ey, ez = d1 * ir, d2 * ir, -d3 * ir  # e = R/|R|, R = x - M y = (d1, d2, -d3)
    ez2 = ez * ez
    hh = zj / (z + zj)
    q = hh * (1 - hh)
    f1 = -(3 * (1 + 2 * q * ez2) * ir + 2 * (1 - 3 * ez2) * ir**3 - 2 * (1 - 5 * ez2) * ir**5) / 3
    f2 = -(3 * (1 - 6 * q * ez2) * ir - 6 * (1 - 5 * ez2) * ir**3 + 10 * (1 - 7 * ez2) * ir**5) / 3
    f3 = 2 * ez * (3 * hh * (1 - 6 * (1 - hh) * ez2) * ir - 6 * (1 - 5 * ez2) * ir**3
                   + 10 * (2 - 7 * ez2) * ir**5) / 3
    f4 = 2 * ez * (3 * hh * ir - 10 * ir**5) / 3
    f5 = -4 * (3 * hh**2 * ez2 * ir + 3 * ez2 * ir**3 + (2 - 15 * ez2) * ir**5) / 3
    ef = ex * fx + ey * fy + ez * fz
    c = f2 * ef + f3 * fz
    g2 = 2 * (6 * hh * ez2 * ir**2 + (1 - 10 * ez2) * ir**4)
    g3 = -2 * ez * (3 * hh * ir**2 - 5 * ir**4)
    g4 = -2 * ez * (hh * ir**2 - ir**4)
    s = g2 * fz + g3 * ef  # along z x e = (-ey, ex, 0)
    force = [f1 * fx + c * ex, f1 * fy + c * ey, f1 * fz + c * ez + f4 * ef + f5 * fz,
             ir**2 * (ey * fz - ez * fy) + s * ey - g4 * fy, ir**2 * (ez * fx - ex * fz) - s * ex + g4 * fx,
             ir**2 * (ex * fy - ey * fx)]
    hp = z / (z + zj)  # image_tr(x, y) T = image_rt(y, x)^T T: e' = (-ex, -ey, ez), hh' = x_z/(x_z + y_z)
    g2 = 2 * (6 * hp * ez2 * ir**2 + (1 - 10 * ez2) * ir**4)
    g3 = -2 * ez * (3 * hp * ir**2 - 5 * ir**4)
    g4 = -2 * ez * (hp * ir**2 - ir**4)
    s = ey * tx - ex * ty  # (z x e').T
    k1 = (1 - 6 * ez2) * ir**3 / 2
    et = ex * tx + ey * ty + ez * tz
    st = 3 * ir**3 * (ex * ty - ey * tx)  # (z x e).T, times 3/|R|^3
    torque = [ir**2 * (ey * tz + ez * ty) + g3 * ex * s + g4 * ty, -ir**2 * (ez * tx + ex * tz) + g3 * ey * s - g4 * tx,
              ir**2 * (ex * ty - ey * tx) - g2 * s - g3 * ez * s,
              k1 * tx - sp.Rational(3, 2) * ir**3 * ex * et - st * ey,
              k1 * ty - sp.Rational(3, 2) * ir**3 * ey * et + st * ex,
              k1 * tz - sp.Rational(3, 2) * ir**3 * ez * et + 3 * ez * ir**3 * et]
    out = []
    for vals in (force, torque):
        vals = [sp.cancel(sp.expand(v)) for v in vals]
        assert all(sp.fraction(v)[1].is_number for v in vals)  # polynomials: no 1/(z_x + z_y) left
        out.append([sp.expand(v) for v in vals])
    return out


def _image_code(vals, pre):
    """sympy -> code lines: six pair outputs (expressions in d1, d2, d3, z, ir and source symbols), written as
    ``out = sum_k P_k R_k``: each output expanded and split into monomials of the source's quantities and the
    horizontal displacement (d1, d2; R_k, constant coefficients) times polynomials in d3, z and ir (P_k, few and
    shared across the six outputs, Horner in ir^2, scaled to their first use); each output then as a Horner scheme
    in d1, d2 and the source's quantities (the x and y components share their factors), and common subexpressions
    of the P_k and of the outputs. Names start with ``pre``; powers of ir as ``ir3``, ... (:func:`_generate`)."""
    import itertools
    import re

    import sympy as sp
    from sympy.polys.polyfuncs import horner
    from sympy.printing.pycode import pycode

    ir, z = sp.Symbol("ir", positive=True), sp.Symbol("z", real=True)
    d1, d2, d3 = sp.symbols("d1 d2 d3", real=True)
    geo = {d3, z, ir}
    polys, pdefs, outs = {}, [], []
    for v in vals:
        v = sp.expand(v)
        acc = {}
        rest = sorted(v.free_symbols - geo, key=str)
        for mon, c in (sp.Poly(v, *rest).terms() if rest else ()):
            m = sp.Mul(*[x**k for x, k in zip(rest, mon)])
            g = sp.Poly(c, d3, z, ir)
            lc = g.coeffs()[0]
            key = tuple(sorted((gm, gc / lc) for gm, gc in g.terms()))
            if key not in polys:
                polys[key] = (sp.Symbol(f"{pre}p{len(polys)}", real=True), lc)
                pdefs.append((polys[key][0], _horner_ir(sp.expand(c), ir, sp.Symbol("ir2"))))
            p, lc0 = polys[key]
            acc[p] = acc.get(p, 0) + (lc / lc0) * m
        outs.append(sum(p * r for p, r in acc.items()))

    def canon(c):  # one Horner scheme for every output: equal factors are equal expressions
        c = sp.expand(c)
        names = sorted(c.free_symbols, key=lambda x: (str(x).startswith(pre + "p"), str(x)))
        return horner(sp.Poly(c, *names), *names) if names else c

    def split(out, g):  # out = sum_k g^k canon(coefficient)
        return sum(g**k * canon(c) for (k,), c in sp.Poly(out, g).terms()) if out != 0 else out

    def cost(exprs):
        repl, red = sp.cse(exprs)
        return sum(sp.count_ops(e) for e in [e for _, e in repl] + list(red))

    # the horizontal components first in d1 and d2 or in d2 and d1 (V_x = d1 K + ..., V_y = d2 K + ... share K;
    # V_x = d2 K + ..., V_y = -d1 K + ... for the rotated forms), the cheapest
    best = None
    for (gx, gy), (hx, hy) in itertools.product(((d1, d2), (d2, d1)), repeat=2):
        lead = {0: gx, 1: gy, 3: hx, 4: hy}  # vx, vy, wx, wy; vz, wz in d1
        trial = [split(o, lead.get(k, d1)) for k, o in enumerate(outs)]
        ops = cost(trial)
        if best is None or ops < best[0]:
            best = (ops, trial)
    outs = best[1]
    powers = {ir**k: sp.Symbol(f"ir{k}") for k in range(3, 16)}
    repl, red = sp.cse([e for _, e in pdefs], symbols=sp.numbered_symbols(pre + "c"))
    repl2, red2 = sp.cse(outs, symbols=sp.numbered_symbols(pre + "r"))
    code = [f"{x} = {pycode(e.xreplace(powers))}" for x, e in repl]
    code += [f"{x} = {pycode(sp.sympify(e).xreplace(powers))}" for (x, _), e in zip(pdefs, red)]
    code += [f"{x} = {pycode(e)}" for x, e in repl2]
    code += [f"{name} += {pycode(e)}" for name, e in zip(_PAIR_OUTPUTS, red2) if e != 0]
    code = [re.sub(r"(\w+)\*\*(\d+)", lambda g: "(" + "*".join([g[1]] * int(g[2])) + ")", c) for c in code]
    assert not any("**" in c or "/ir" in c for c in code), code
    return code


def _kmax(code):
    """Highest power of ir that generated code lines use."""
    import re

    text = "\n".join(code)
    return max([k for k in range(2, 16) if re.search(rf"\bir{k}\b", text)] + [2])


def _mode_image_code(mode):
    """Code lines of the image of ``mode`` for one pair (:func:`_image_code` of :func:`_free_quantities` in
    the full storage, b = 1, the receiver height folded in): (tensor symbols used, lines)."""
    import re

    import sympy as sp
    from sympy.printing.pycode import pycode

    t, defs, vals = _free_quantities(mode, full=True)
    b = sp.Symbol("b", positive=True)
    code = _image_code(_pair_outputs([sp.sympify(v).subs(b, 1) for v in vals]), f"g{mode}_")
    code = [f"{x} = {pycode(e)}" for x, e in defs] + code
    text = "\n".join(code)
    return [x for x in t if re.search(rf"\b{x}\b", text)], code


def _generate(self_only=False) -> str:
    """The generated image passes of :func:`pair_kernel` (module level): one function per term, ``_image_force``,
    ``_image_torque``, ``_image_2s`` ... ``_image_4a``, each one loop over the sources (:func:`_image_code`: the
    polynomials and the pair's V and b Omega, in units of the radius, b = 1, with the receiver height folded in
    per pair); ``self_only``: the formulas for the one source j = i at ``d = (0, 0, -2 z_i)`` (no source loop;
    the twelve sums in physical units, for :func:`self_image_kernel`, from one common-subexpression pass over the
    free-flow quantities)."""
    import re

    import sympy as sp
    from sympy.printing.pycode import pycode

    if not self_only:
        lines = [_BEGIN]
        head = ["d1 = xi - pos[0, j]", "d2 = yi - pos[1, j]", "d3 = -zi - pos[2, j]", "ir = sc[j]", "ir2 = ir * ir"]
        ft = dict(zip(("force", "torque"), _force_torque_images()))
        for key in ("force", "torque") + KERNEL_MODES:
            if key in ft:
                arr, what = key, f"Wall images of the {key}s (Rotne-Prager-Blake)"
                code = _image_code(ft[key], f"g{key[0]}_")
                loads = [f"{arr[0]}x, {arr[0]}y, {arr[0]}z = {arr}[0, j], {arr}[1, j], {arr}[2, j]"]
            else:
                arr, what = _ARR[key], f"Wall images of the {key} modes (Faxen velocities)"
                t, code = _mode_image_code(key)
                loads = [f"{x} = {arr}[{str(x).rsplit('_', 1)[1]}, j]" for x in t]
            body = head + [f"ir{k} = ir{k - 1} * ir" for k in range(3, _kmax(code) + 1)] + loads + code
            lines += ["@jit(fastmath=SAFE_FASTMATH)", f"def _image_{key}(xi, yi, zi, pos, sc, {arr}):",
                      f'    """{what}: sums over the sources of V, b Omega at (xi, yi, zi)."""',
                      "    n = pos.shape[1]", "    z = zi", "    vx = vy = vz = 0.0", "    wx = wy = wz = 0.0",
                      "    for j in range(n):"]
            lines += ["        " + x for x in body] + ["    return vx, vy, vz, wx, wy, wz", "", ""]
        lines.append(_END)
        return "\n".join(lines) + "\n"
    ind = " " * 8
    lines = [ind + _BEGIN_SELF]
    ir, b = sp.Symbol("ir", positive=True), sp.Symbol("b", positive=True)
    powers = {ir**k: sp.Symbol(f"ir{k}") for k in range(2, 16)}  # explicit products: no powi in the loop
    powers.update({b**k: sp.Symbol(f"b{k}") for k in range(2, 6)})
    for mode in KERNEL_MODES:
        t, defs, vals = _free_quantities(mode)
        vals = [sp.sympify(v) for v in vals]
        repl, red = sp.cse(vals, symbols=sp.numbered_symbols(f"m{mode}_c"))
        repl = [(s, e.xreplace(powers)) for s, e in repl]
        red = [sp.sympify(e).xreplace(powers) for e in red]
        code = [f"{s} = {pycode(e)}" for s, e in defs] + [f"{s} = {pycode(e)}" for s, e in repl]
        code += [f"a{name} += {pycode(e)}" for name, e in zip(_OUTPUTS, red) if e != 0]
        code = [re.sub(r"(\w+)\*\*(\d+)", lambda g: "(" + "*".join([g[1]] * int(g[2])) + ")", c) for c in code]
        text = "\n".join(code)
        assert "**" not in text, text
        kmax = max([k for k in range(2, 16) if f"ir{k}" in text] + [1])
        lines.append(f"{ind}if {('h' + mode)}:")
        body = ["j = i", "d1 = 0.0", "d2 = 0.0", "d3 = -2.0 * zi", "ir = 0.5 / zi"]
        body += ["ir2 = ir * ir"] + [f"ir{k} = ir{k - 1} * ir" for k in range(3, kmax + 1)]
        body += [f"{t[k]} = {_ARR[mode]}[{k}, j]" for k in range(len(t))] + code
        lines += [ind + "    " + x for x in body]
    lines.append(ind + _END)
    return "\n".join(lines) + "\n"


def _block(text, self_only=False):
    """Start and end (after its newline) of the generated block in the text of this file: the image passes at
    the module level, or the self-only block of :func:`self_image_kernel`."""
    begin = " " * 8 + _BEGIN_SELF + "\n" if self_only else "\n" + _BEGIN + "\n"
    a = text.index(begin) + (0 if self_only else 1)
    return a, text.index(_END, a) + len(_END) + 1


def _regenerate(path=None) -> bool:
    """Rewrite the generated block of this file; True if it changed."""
    from pathlib import Path

    path = Path(path or __file__)
    text = path.read_text()
    new = text
    for self_only in (False, True):
        a, b = _block(new, self_only)
        new = new[:a] + _generate(self_only) + new[b:]
    if new != text:
        path.write_text(new)
    return new != text


if __name__ == "__main__":
    print("regenerated" if _regenerate() else "up to date")
