"""Compiled Brownian dynamics of non-interacting active spheres (one-body mobilities), vectorised
over realizations: the fast path for ideal, trapped and sedimenting swimmers.

Euler-Maruyama for positions and an exact rotation of p by the rotation vector
``Omega dt + sqrt(2 kT mu_R dt) zeta`` (Rodrigues), so ``|p| = 1`` always and the Ito drift on the
sphere comes out right:

``R(t+dt) = R + (V^A + mu_T F) dt + sqrt(2 kT mu_T dt) xi``,  ``V^A = v0 p``,  ``Omega = omega p + mu_R T``.

In a plane with unit normal ``n`` (monolayers: ``n = z``; vertical 2D sedimentation: ``n = y``)
translation noise is projected on the plane and rotations are about ``n`` only, at the rate
``omega + mu_R T.n`` (+ noise): ``omega`` is then the self-rotation rate about ``n`` (chiral ABPs).
Built-in fields (:func:`run_ideal`): HarmonicTraps, ConstantForce/Gravity, ConstantTorque, BottomHeavy,
HarmonicWall; :func:`run_ideal_external` takes the forces and torques per particle from arrays (one step:
the generic path of any one-body field). Both share the update :func:`_displacement`.
A failing realization keeps the state it had before its failing step (the step is computed into a
buffer and applied only when every particle passed the checks).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from .._jit import jit
from .rng import normal

# status codes returned per realization (BOUNDARY: a centre would cross the boundary of a non-uniform geometry)
OK, NAN, JUMP, BOUNDARY = 0, 1, 2, 3


def rotate_vectors(p, t):
    """Rodrigues rotation of unit vectors p (K, 3) by rotation vectors t (K, 3) (numpy; the exact rotation of the
    hydrodynamic kind and of the ideal kind next to boundaries)."""
    th = np.linalg.norm(t, axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(th > 0, t / th, 0.0)
    c, s = np.cos(th), np.sin(th)
    q = p * c + np.cross(k, p) * s + k * np.einsum("na,na->n", k, p)[:, None] * (1 - c)
    return q / np.linalg.norm(q, axis=1, keepdims=True)


@jit
def _fill_normals_serial(rng, status, out):
    for m in range(out.shape[0]):
        if status[m] != OK:
            continue
        s = rng[m]
        for k in range(out.shape[1]):
            out[m, k] = normal(s)


@jit(parallel=True)
def _fill_normals_parallel(rng, status, out):
    for m in prange(out.shape[0]):
        if status[m] != OK:
            continue
        s = rng[m]
        for k in range(out.shape[1]):
            out[m, k] = normal(s)


def fill_normals(rng, status, out):
    """Standard normals into ``out[m]`` (M, K) from the stream of each realization m with ``status[m] == OK``
    (the noise of the numpy path of the ideal kind next to boundaries; the streams of the compiled kernels). The
    same numbers serial or parallel (parallel only for large arrays: a parallel launch costs milliseconds)."""
    (_fill_normals_parallel if out.size >= 1 << 18 else _fill_normals_serial)(rng, status, out)


@jit
def cholesky_apply(a, xi, out):
    """``out[k] = L_k xi[k]`` for the Cholesky factors ``L_k`` (lower, ``L L^T = a[k]``) of the symmetric
    positive definite matrices a (K, d, d); a matrix that is not positive definite gives NaN in its row."""
    d = a.shape[1]
    low = np.empty((d, d))
    for k in range(a.shape[0]):
        ok = True
        for i in range(d):
            for j in range(i + 1):
                acc = a[k, i, j]
                for q in range(j):
                    acc -= low[i, q] * low[j, q]
                if i == j:
                    if not acc > 0.0:
                        ok = False
                        break
                    low[i, i] = math.sqrt(acc)
                else:
                    low[i, j] = acc / low[j, j]
            if not ok:
                break
        for i in range(d):
            if not ok:
                out[k, i] = np.nan
                continue
            acc = 0.0
            for q in range(i + 1):
                acc += low[i, q] * xi[k, q]
            out[k, i] = acc


@jit(inline="always")
def _rotate(px, py, pz, tx, ty, tz):
    """Rotate p by the rotation vector t (Rodrigues), ``p + s (t x p) + c t x (t x p)`` with
    ``s = sin|t|/|t|``, ``c = (1 - cos|t|)/|t|^2`` (Taylor series in |t|^2 below 1/16: error < 1e-15).
    One Newton step ``p (3 - p.p)/2`` keeps |p| = 1 against round-off."""
    t2 = tx * tx + ty * ty + tz * tz
    if t2 < 0.0625:
        sc = 1.0 - t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0 * (1.0 - t2 / 110.0))))
        cc = 0.5 * (1.0 - t2 / 12.0 * (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0 * (1.0 - t2 / 132.0)))))
    else:
        th = math.sqrt(t2)
        sc = math.sin(th) / th
        cc = (1.0 - math.cos(th)) / t2
    cx, cy, cz = ty * pz - tz * py, tz * px - tx * pz, tx * py - ty * px
    dx, dy, dz = ty * cz - tz * cy, tz * cx - tx * cz, tx * cy - ty * cx
    qx = px + sc * cx + cc * dx
    qy = py + sc * cy + cc * dy
    qz = pz + sc * cz + cc * dz
    g = 1.5 - 0.5 * (qx * qx + qy * qy + qz * qz)
    return qx * g, qy * g, qz * g


@jit(inline="always")
def _displacement(s, px, py, pz, fx, fy, fz, tqx, tqy, tqz, dt, mu_t, mu_r, v0, omega, st, sr, nx, ny, nz, planar):
    """Displacement (dx, dy, dz) and rotation vector (tx, ty, tz) of one particle in one step (module
    docstring); draws 3 + (1 in a plane, else 3) normals from the stream ``s``."""
    g1, g2, g3 = normal(s), normal(s), normal(s)
    dx = (v0 * px + mu_t * fx) * dt + st * g1
    dy = (v0 * py + mu_t * fy) * dt + st * g2
    dz = (v0 * pz + mu_t * fz) * dt + st * g3
    if planar:
        # confined to the plane: remove the normal displacement; rotate about n only
        dn = dx * nx + dy * ny + dz * nz
        dx -= dn * nx
        dy -= dn * ny
        dz -= dn * nz
        w = (omega + mu_r * (tqx * nx + tqy * ny + tqz * nz)) * dt + sr * normal(s)
        tx, ty, tz = w * nx, w * ny, w * nz
    else:
        tx = (omega * px + mu_r * tqx) * dt + sr * normal(s)
        ty = (omega * py + mu_r * tqy) * dt + sr * normal(s)
        tz = (omega * pz + mu_r * tqz) * dt + sr * normal(s)
    return dx, dy, dz, tx, ty, tz


@jit(parallel=True)
def run_ideal(pos, ori, rng, nsteps, dt, mu_t, mu_r, kT, v0, omega, trap_k, centres, force, torque, T0, wall_k,
              wall_h, plane, planar, max_jump, status, fail_step, fail_particle):
    """Advance pos, ori (M, N, 3) in place by nsteps with the built-in fields. rng (M, 4) uint64 streams,
    one per realization.

    Stops a realization at the first NaN or displacement larger than max_jump and records it; nothing of
    that step is applied to it.
    """
    m_tot, n = pos.shape[0], pos.shape[1]
    st = math.sqrt(2.0 * kT * mu_t * dt)
    sr = math.sqrt(2.0 * kT * mu_r * dt)
    nx, ny, nz = plane[0], plane[1], plane[2]
    for m in prange(m_tot):
        s = rng[m]
        if status[m] != OK:
            continue
        buf = np.empty((n, 6))
        for step in range(nsteps):
            for i in range(n):
                x, y, z = pos[m, i, 0], pos[m, i, 1], pos[m, i, 2]
                px, py, pz = ori[m, i, 0], ori[m, i, 1], ori[m, i, 2]
                fx = force[0] - trap_k * (x - centres[i, 0])
                fy = force[1] - trap_k * (y - centres[i, 1])
                fz = force[2] - trap_k * (z - centres[i, 2])
                if z < wall_h:
                    fz += wall_k * (wall_h - z)
                tqx = torque[0] + T0 * py
                tqy = torque[1] - T0 * px
                tqz = torque[2]
                dx, dy, dz, tx, ty, tz = _displacement(s, px, py, pz, fx, fy, fz, tqx, tqy, tqz, dt, mu_t, mu_r, v0,
                                                       omega, st, sr, nx, ny, nz, planar)
                jump = dx * dx + dy * dy + dz * dz
                if not (jump <= max_jump * max_jump):
                    status[m] = NAN if jump != jump else JUMP
                    fail_step[m] = step
                    fail_particle[m] = i
                    break
                if n == 1:  # one particle: it passed, nothing else to hold back (no buffer traffic)
                    pos[m, 0, 0], pos[m, 0, 1], pos[m, 0, 2] = x + dx, y + dy, z + dz
                    ori[m, 0, 0], ori[m, 0, 1], ori[m, 0, 2] = _rotate(px, py, pz, tx, ty, tz)
                else:
                    buf[i, 0] = x + dx
                    buf[i, 1] = y + dy
                    buf[i, 2] = z + dz
                    buf[i, 3], buf[i, 4], buf[i, 5] = _rotate(px, py, pz, tx, ty, tz)
            if status[m] != OK:
                break
            if n > 1:
                for i in range(n):
                    for a in range(3):
                        pos[m, i, a] = buf[i, a]
                        ori[m, i, a] = buf[i, 3 + a]


@jit(parallel=True)
def run_ideal_external(pos, ori, rng, dt, mu_t, mu_r, kT, v0, omega, forces, torques, plane, planar, max_jump,
                       status, fail_particle):
    """One step of pos, ori (M, N, 3) in place with given forces and torques (M, N, 3) (the generic path of
    any one-body field: evaluated with numpy before the call). The same random streams and arithmetic as
    :func:`run_ideal`; realizations with ``status != OK`` are skipped, a failing one keeps its state and
    records its status and particle."""
    m_tot, n = pos.shape[0], pos.shape[1]
    st = math.sqrt(2.0 * kT * mu_t * dt)
    sr = math.sqrt(2.0 * kT * mu_r * dt)
    nx, ny, nz = plane[0], plane[1], plane[2]
    for m in prange(m_tot):
        s = rng[m]
        if status[m] != OK:
            continue
        buf = np.empty((n, 6))
        for i in range(n):
            x, y, z = pos[m, i, 0], pos[m, i, 1], pos[m, i, 2]
            px, py, pz = ori[m, i, 0], ori[m, i, 1], ori[m, i, 2]
            dx, dy, dz, tx, ty, tz = _displacement(s, px, py, pz, forces[m, i, 0], forces[m, i, 1], forces[m, i, 2],
                                                   torques[m, i, 0], torques[m, i, 1], torques[m, i, 2], dt, mu_t,
                                                   mu_r, v0, omega, st, sr, nx, ny, nz, planar)
            jump = dx * dx + dy * dy + dz * dz
            if not (jump <= max_jump * max_jump):
                status[m] = NAN if jump != jump else JUMP
                fail_particle[m] = i
                break
            buf[i, 0] = x + dx
            buf[i, 1] = y + dy
            buf[i, 2] = z + dz
            buf[i, 3], buf[i, 4], buf[i, 5] = _rotate(px, py, pz, tx, ty, tz)
        if status[m] != OK:
            continue
        for i in range(n):
            for a in range(3):
                pos[m, i, a] = buf[i, a]
                ori[m, i, a] = buf[i, 3 + a]
