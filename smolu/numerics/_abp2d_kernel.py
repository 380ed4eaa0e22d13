"""Fused finite-volume right-hand side of the 2D ABP Smoluchowski equation (:mod:`smolu.models.abp2d`).

The work is a serial, GIL-free kernel over a range of x planes, one per scheme (upwind or central) and pair-field
layout (independent of theta or orientation-resolved), each compiled only when a model uses it and cached (a first
call compiles one small serial function: no parfor). The pair fields always arrive as 3D arrays whose last axis is
1 or ntheta; the theta velocities as (nx, ny, nt+1) or, when they do not depend on the position (no torque, a
uniform one), (1, 1, nt+1), so that they do not add a state-sized read. Walls and periodic wraps are handled per
plane and per row, outside the loop over theta, which reads contiguous theta rows only and vectorises with no
scalar remainder when 4 divides nt: the low y fluxes are carried in a row buffer, the nt + 1 theta fluxes of a row
(the wrap face twice) are computed into a second one first (1.4-1.5x faster serially than carrying the theta flux
in a register, whose wrap left the loop nt - 1 cells and a scalar tail). The state is read where it lies: a
block of a C-contiguous array (py-pde's ``field.data`` inside the data with ghost cells, :func:`padded`) is
indexed with offsets instead of copied.

Two entries: :func:`rate` (from Python: the planes split over ``numba.get_num_threads()`` threads, one of them
the caller's) and :func:`rate_kernel` (a ``prange`` over planes, for py-pde's compiled steppers, compiled only
when one of them is built). Each cell is computed by the same code whatever the split.

The arithmetic is that of the kernel before issue 17, operation for operation (face flux ``u c_face -
(d (c_R - c_L)) / h``, the divergence ``-(dF_x)/h_x - (dF_y)/h_y - (dF_theta)/h_theta``, divisions by h as
products with 1/h as the reciprocal-approximation flag of :data:`particles._jit.REPRODUCIBLE_FASTMATH` already
compiled them): same bits for finite data; no reassociation or contraction, so the same bits with any thread
count and compiled fresh or loaded from the cache. Upwinding selects the upwind cell (``u c_L`` if ``u > 0``
else ``u c_R``) instead of ``max(u, 0) c_L + min(u, 0) c_R``: equal for finite values (the dropped term is a
zero). Wall faces get zero velocity and diffusivity (zero flux) instead of a factor 0 on the flux.
"""

from __future__ import annotations

import numpy as np
from numba import prange

from particles._jit import jit
from particles._threads import run_chunks

__all__ = ["face_average", "resolved_pair_faces", "rate", "padded", "planes_for", "rate_kernel", "kernel_args",
           "check_state", "compress_theta_velocity"]


@jit
def _upwind(u, cl, cr, d, rh):
    return u * (cl if u > 0.0 else cr) - d * (cr - cl) * rh


@jit
def _central(u, cl, cr, d, rh):
    return 0.5 * u * (cl + cr) - d * (cr - cl) * rh


@jit
def _flux(central, u, cl, cr, d, rh):
    return _central(u, cl, cr, d, rh) if central else _upwind(u, cl, cr, d, rh)


@jit
def _cell(central, ci, cxl, cxr, cyr, uxl, uxr, uyr, dxl, dxr, dyr, rhx, rhy, rht, fyl, ftl, ftr):
    """Rate of one cell from its three new face fluxes (x low and high, y high), the carried low y flux and its
    two theta fluxes; returns (rate, high y flux)."""
    if central:
        fxr = _central(uxr, ci, cxr, dxr, rhx)
        fxl = _central(uxl, cxl, ci, dxl, rhx)
        fyr = _central(uyr, ci, cyr, dyr, rhy)
    else:
        fxr = _upwind(uxr, ci, cxr, dxr, rhx)
        fxl = _upwind(uxl, cxl, ci, dxl, rhx)
        fyr = _upwind(uyr, ci, cyr, dyr, rhy)
    return -(fxr - fxl) * rhx - (fyr - fyl) * rhy - (ftr - ftl) * rht, fyr


def _make_planes(CENTRAL: bool, RESOLVED: bool):
    """The serial kernel of one scheme (``CENTRAL``) and pair-field layout (``RESOLVED``: orientation-resolved, the
    pair fields' theta axis has length nt; else 1); both are compile-time constants (numba prunes the other
    branches), so each use compiles only its own loop, lazily, and caches it (the cache index keys on them)."""

    def planes(i_lo, i_hi, c_full, off, ax, ay, ex, ey, ut, sx, sy, bx, by, bw, dt_, dr_, hx, hy, ht, px, py, out):
        nx, ny, nt = out.shape
        o0, o1, o2 = off
        rhx, rhy, rht = 1.0 / hx, 1.0 / hy, 1.0 / ht
        t_hi = o2 + nt
        for i in range(i_lo, i_hi):
            il = i - 1 if i > 0 else nx - 1
            ir = i + 1 if i < nx - 1 else 0
            wl = 1.0 if (i > 0 or px) else 0.0  # 0: wall face (zero velocity and diffusivity: zero flux)
            wr = 1.0 if (i < nx - 1 or px) else 0.0
            dxl, dxr = wl * dt_, wr * dt_
            iu = i if ut.shape[0] > 1 else 0
            ylow = np.empty(nt)  # y flux through the low face of the current row, carried along j
            ft = np.empty(nt + 1)  # theta fluxes of the current row: face k between cells k - 1 and k (0, nt: wrap)
            wy = 1.0 if py else 0.0
            for k in range(nt):
                if RESOLVED:
                    u = wy * sy[i, 0] * ey[k] + wy * ay[i, 0] + wy * by[i, 0, k]
                else:
                    u = wy * sy[i, 0] * ey[k] + wy * ay[i, 0] + wy * by[i, 0, 0]  # (the old kernel's order)
                ylow[k] = _flux(CENTRAL, u, c_full[o0 + i, o1 + ny - 1, o2 + k], c_full[o0 + i, o1, o2 + k], wy * dt_,
                                rhy)
            for j in range(ny):
                jr = j + 1 if j < ny - 1 else 0
                wy = 1.0 if (j < ny - 1 or py) else 0.0
                dyr = wy * dt_
                ju = j if ut.shape[1] > 1 else 0
                # the rows of this cell and of its x and high y neighbours (contiguous: the theta loop vectorises)
                cc, cxl, cxr = c_full[o0 + i, o1 + j, o2:t_hi], c_full[o0 + il, o1 + j, o2:t_hi], c_full[o0 + ir, o1 + j,
                                                                                                        o2:t_hi]
                cyr = c_full[o0 + i, o1 + jr, o2:t_hi]
                sxl, sxr, syr = wl * sx[i, j], wr * sx[i + 1, j], wy * sy[i, j + 1]
                if RESOLVED:
                    axl, axr, ayr, w = wl * ax[i, j], wr * ax[i + 1, j], wy * ay[i, j + 1], 0.0
                    ft[0] = _flux(CENTRAL, ut[iu, ju, 0] + w + bw[i, j, 0], cc[nt - 1], cc[0], dr_, rht)
                    for k in range(nt - 1):
                        ft[k + 1] = _flux(CENTRAL, ut[iu, ju, k + 1] + w + bw[i, j, k + 1], cc[k], cc[k + 1], dr_, rht)
                    ft[nt] = _flux(CENTRAL, ut[iu, ju, nt] + w + bw[i, j, 0], cc[nt - 1], cc[0], dr_, rht)
                else:
                    axl, axr = wl * (ax[i, j] + bx[i, j, 0]), wr * (ax[i + 1, j] + bx[i + 1, j, 0])
                    ayr, w = wy * (ay[i, j + 1] + by[i, j + 1, 0]), bw[i, j, 0]
                    ft[0] = _flux(CENTRAL, ut[iu, ju, 0] + w, cc[nt - 1], cc[0], dr_, rht)
                    for k in range(nt - 1):
                        ft[k + 1] = _flux(CENTRAL, ut[iu, ju, k + 1] + w, cc[k], cc[k + 1], dr_, rht)
                    ft[nt] = _flux(CENTRAL, ut[iu, ju, nt] + w, cc[nt - 1], cc[0], dr_, rht)
                # every cell of the row in one loop without a wrap (its theta fluxes precomputed above), so that it
                # vectorises with no scalar remainder when 4 divides nt
                for k in range(nt):
                    if RESOLVED:
                        uxl = sxl * ex[k] + axl + wl * bx[i, j, k]
                        uxr = sxr * ex[k] + axr + wr * bx[i + 1, j, k]
                        uyr = syr * ey[k] + ayr + wy * by[i, j + 1, k]
                    else:
                        uxl, uxr, uyr = sxl * ex[k] + axl, sxr * ex[k] + axr, syr * ey[k] + ayr
                    out[i, j, k], ylow[k] = _cell(CENTRAL, cc[k], cxl[k], cxr[k], cyr[k], uxl, uxr, uyr, dxl, dxr, dyr,
                                                  rhx, rhy, rht, ylow[k], ft[k], ft[k + 1])

    planes.__qualname__ = planes.__name__ = f"rate_planes_{'central' if CENTRAL else 'upwind'}" + (
        "_resolved" if RESOLVED else "")
    disp = jit(planes)
    try:  # a stable uuid: rate_kernel, which receives it as an argument, then hits the cache in a new process
        disp._set_uuid(f"{__name__}.{planes.__qualname__}")  # (see particles._jit.kernel)
    except (AttributeError, AssertionError):  # another numba: a cold cache per process, still correct
        pass
    return disp


_PLANES = {(central, resolved): _make_planes(central, resolved) for central in (False, True)
           for resolved in (False, True)}


@jit(parallel=True)
def rate_kernel(planes, c, ax, ay, ex, ey, ut, sx, sy, bx, by, bw, dt_, dr_, hx, hy, ht, px, py, out):
    """``out = L c`` on numba's threads, one x plane per task, with the serial kernel ``planes``
    (:func:`planes_for`): the form py-pde's compiled steppers call (compiled only when one of them is built, for
    the one kernel it uses)."""
    off = (np.int64(0), np.int64(0), np.int64(0))
    for i in prange(c.shape[0]):
        lo = np.int64(i)  # the parfor index is unsigned: one int64 specialisation of the planes
        planes(lo, lo + 1, c, off, ax, ay, ex, ey, ut, sx, sy, bx, by, bw, dt_, dr_, hx, hy, ht, px, py, out)


def planes_for(args):
    """The serial kernel (``planes(i_lo, i_hi, c_full, offsets, *args[:-1], out)``: ``c = c_full[o0:o0+nx,
    o1:o1+ny, o2:o2+nt]``, :func:`padded`) of the arguments ``args`` of
    :func:`kernel_args`: its scheme and pair-field layout."""
    return _PLANES[bool(args[-1]), args[9].shape[2] > 1]


def rate(c, args, out):
    """``out = L c`` from Python: the x planes split into ``numba.get_num_threads()`` slabs, the caller's thread
    among those that compute them (:func:`particles._threads.run_chunks`: the kernel releases the GIL). Every cell
    is computed by the same compiled code whatever the split: the same bits with any thread count. ``c``: float64
    of the grid's shape, C-contiguous or a block of a C-contiguous array (:func:`padded`: py-pde's ``field.data``,
    a view of the data with ghost cells, is read in place); ``out``: C-contiguous float64 of the grid's shape
    (ValueError otherwise: the kernel does not check its indices)."""
    shape = (args[0].shape[0] - 1, args[0].shape[1], args[2].shape[0])
    for name, a in (("c", c), ("out", out)):
        if a.shape != shape or a.dtype != np.float64 or (name == "out" and not a.flags.c_contiguous):
            raise ValueError(f"{name} must be a {'C-contiguous ' if name == 'out' else ''}float64 array of shape "
                             f"{shape}, got {a.dtype} {a.shape}")
    c_full, off = padded(c)
    planes, args = planes_for(args), args[:-1]
    run_chunks(c.shape[0], lambda lo, hi: planes(lo, hi, c_full, off, *args, out))
    return out


def padded(c: np.ndarray):
    """``(c_full, (o0, o1, o2))`` with ``c == c_full[o0:o0+nx, o1:o1+ny, o2:o2+nt]`` and ``c_full`` C-contiguous:
    ``c`` itself (offsets 0) if it is C-contiguous; its base if ``c`` is a block of it (py-pde's ``field.data``
    inside the data with ghost cells), so the kernel reads it in place with contiguous theta rows; else a
    C-contiguous copy. ``c``: a 3D float64 array."""
    zero = (0, 0, 0)
    if c.flags.c_contiguous:
        return c, zero
    b = c.base
    if (isinstance(b, np.ndarray) and b.ndim == 3 and b.dtype == c.dtype and b.flags.c_contiguous
            and b.strides == c.strides):
        start = c.__array_interface__["data"][0] - b.__array_interface__["data"][0]
        off, rest = [], start
        for s in b.strides:
            off.append(rest // s)
            rest -= off[-1] * s
        if start >= 0 and rest == 0 and all(o + n <= m for o, n, m in zip(off, c.shape, b.shape)):
            return b, tuple(off)
    return np.ascontiguousarray(c), zero


@jit
def _face_rows(f, axis, periodic, out, i0, i1):
    """Rows i0 <= i < i1 (along x) of :func:`face_average` of the C-contiguous (nx, ny, m) ``f`` into ``out``."""
    nx, ny, m = f.shape
    if axis == 0:
        for i in range(i0, i1):
            if i == 0 or i == nx:
                for j in range(ny):
                    for k in range(m):
                        out[i, j, k] = 0.5 * (f[0, j, k] + f[nx - 1, j, k]) if periodic else f[min(i, nx - 1), j, k]
            else:
                for j in range(ny):
                    for k in range(m):
                        out[i, j, k] = 0.5 * (f[i, j, k] + f[i - 1, j, k])
    else:
        for i in range(i0, i1):
            for k in range(m):
                e = f[i, 0, k] if not periodic else 0.5 * (f[i, 0, k] + f[i, ny - 1, k])
                out[i, 0, k] = e
                out[i, ny, k] = e if periodic else f[i, ny - 1, k]
            for j in range(1, ny):
                for k in range(m):
                    out[i, j, k] = 0.5 * (f[i, j, k] + f[i, j - 1, k])


def face_average(field, axis: int, periodic: bool) -> np.ndarray:
    """Cell field (nx, ny) or (nx, ny, m) -> face values along ``axis`` (0 or 1; n + 1 faces), C-contiguous:
    neighbour averages ``(f_i + f_(i-1))/2``; the boundary faces average across the wrap (periodic) or copy the
    edge cell (walls: their flux is zero anyway). The bits of :func:`smolu.models.abp2d._to_faces` (numpy),
    compiled and shared by numba's threads (x rows): 0.36-0.38 ms against numpy's 2.0-4.0 ms for a (128, 128,
    64) field."""
    f = np.ascontiguousarray(field, dtype=float)
    two = f.ndim == 2
    if two:
        f = f[:, :, None]
    if f.ndim != 3 or axis not in (0, 1):
        raise ValueError(f"face_average takes a (nx, ny) or (nx, ny, m) field and axis 0 or 1, got {f.shape}, {axis}")
    shape = list(f.shape)
    shape[axis] += 1
    out = np.empty(shape)
    run_chunks(shape[0], lambda lo, hi: _face_rows(f, axis, bool(periodic), out, lo, hi))
    return out[:, :, 0] if two else out


@jit
def _expand(out, i, j, ch, comp, i_a, j_a, i_b, j_b, half, basis):
    """``out[i, j, :] = sum_c v_c basis[c, :]``, ``v_c = (ch[c, comp, i_a, j_a] + ch[c, comp, i_b, j_b]) / 2`` if
    ``half`` else ``ch[c, comp, i_a, j_a]``, summed in channel order."""
    nc, nt = basis.shape
    for c in range(nc):
        v = 0.5 * (ch[c, comp, i_a, j_a] + ch[c, comp, i_b, j_b]) if half else ch[c, comp, i_a, j_a]
        if c == 0:
            for k in range(nt):
                out[i, j, k] = v * basis[c, k]
        else:
            for k in range(nt):
                out[i, j, k] += v * basis[c, k]


@jit
def _resolved_rows(ch, basis, bt, px, py, bx, by, bw, i0, i1):
    """x rows i0 <= i < i1 of :func:`resolved_pair_faces` (and the last x face with the last row)."""
    nx, ny = ch.shape[2], ch.shape[3]
    for i in range(i0, i1 + (1 if i1 == nx else 0)):
        for j in range(ny):  # x faces: face i between cells i - 1 and i
            if 0 < i < nx:
                _expand(bx, i, j, ch, 0, i, j, i - 1, j, True, basis)
            elif px:
                _expand(bx, i, j, ch, 0, 0, j, nx - 1, j, True, basis)
            else:
                _expand(bx, i, j, ch, 0, min(i, nx - 1), j, 0, 0, False, basis)
        if i == nx:
            break
        for j in range(ny + 1):  # y faces
            if 0 < j < ny:
                _expand(by, i, j, ch, 1, i, j, i, j - 1, True, basis)
            elif py:
                _expand(by, i, j, ch, 1, i, 0, i, ny - 1, True, basis)
            else:
                _expand(by, i, j, ch, 1, i, min(j, ny - 1), 0, 0, False, basis)
        for j in range(ny):  # low theta faces: the basis averaged over the two theta cells
            _expand(bw, i, j, ch, 2, i, j, 0, 0, False, bt)


def resolved_pair_faces(ch, basis, periodic):
    """Face fields of an orientation-resolved closure from its angular channels: ``ch`` (n_c, 3, nx, ny) the
    channels of (U_x, U_y, W_z) at cell centres (:meth:`closures.pair.MonolayerPair.channel_velocities`
    reshaped),
    ``basis`` (n_c, nt) the channel functions at the theta cells, ``periodic = (px, py)``. Returns ``bx`` (nx+1,
    ny, nt), ``by`` (nx, ny+1, nt), ``bw`` (nx, ny, nt) at the low theta faces: the face averages of
    ``U(R, theta) = sum_c ch_c(R) basis_c(theta)``, computed by averaging the channels (or the basis, for theta)
    first, which is the same linear map, then expanding straight into the face arrays: no cell-centred (3, nx,
    ny, nt) intermediate (the fields agree with expanding first to round-off). Compiled, x rows shared by numba's
    threads."""
    ch = np.ascontiguousarray(ch, dtype=float)
    basis = np.ascontiguousarray(basis, dtype=float)
    if ch.ndim != 4 or ch.shape[1] != 3 or basis.ndim != 2 or basis.shape[0] != ch.shape[0]:
        raise ValueError(f"ch must be (n_c, 3, nx, ny) and basis (n_c, nt), got {ch.shape} and {basis.shape}")
    _, _, nx, ny = ch.shape
    nt = basis.shape[1]
    bt = 0.5 * (basis + np.roll(basis, 1, axis=1))
    bx, by, bw = np.empty((nx + 1, ny, nt)), np.empty((nx, ny + 1, nt)), np.empty((nx, ny, nt))
    px, py = bool(periodic[0]), bool(periodic[1])
    run_chunks(nx, lambda lo, hi: _resolved_rows(ch, basis, bt, px, py, bx, by, bw, lo, hi))
    return bx, by, bw


def compress_theta_velocity(ut: np.ndarray) -> np.ndarray:
    """The theta face velocities (nx, ny, nt+1) as (1, 1, nt+1) when they do not depend on the position (no
    torque, or a uniform one): the kernel then reads one row instead of a state-sized array."""
    ut = np.ascontiguousarray(ut, dtype=float)
    if ut.ndim == 3 and np.all(ut == ut[:1, :1]):
        return np.ascontiguousarray(ut[:1, :1])
    return ut


def kernel_args(shape, ax, ay, ex, ey, ut, sx, sy, bx, by, bw, d_t, d_r, h, periodic, central) -> tuple:
    """The arguments of :func:`rate_kernel` after ``c`` (before ``out``), checked against the grid ``shape``
    (nx, ny, nt) and normalised (C-contiguous float64, pair fields 3D, theta velocities compressed when they do not
    depend on the position): build them once per grid (or per call where they change) and call
    ``rate_kernel(c, *args, out)``.

    Face data (:meth:`smolu.models.abp2d.ABP2D._face_velocities`, :meth:`~smolu.models.abp2d.ABP2D.pair_fields`):
    ``ax`` (nx+1, ny), ``ay`` (nx, ny+1), ``ex``/``ey`` (nt,), ``ut`` (nx, ny, nt+1) or (1, 1, nt+1), ``sx``
    (nx+1, ny), ``sy`` (nx, ny+1), pair velocities ``bx`` (nx+1, ny[, m]), ``by`` (nx, ny+1[, m]), ``bw`` (nx,
    ny[, m]) with m = 1 (independent of theta) or nt; ``d_t``, ``d_r`` the diffusivities, ``h = (hx, hy, ht)``,
    ``periodic = (px, py)`` (theta is always periodic), ``central`` the scheme. ValueError for shapes that do not
    match: the compiled kernel does not check its indices."""
    nx, ny, nt = map(int, shape)
    if min(nx, ny, nt) < 2:
        raise ValueError(f"the grid needs at least 2 cells along every axis, got {tuple(shape)}")
    m = np.shape(bw)[2] if np.ndim(bw) == 3 else 1
    if m not in (1, nt):
        raise ValueError(f"orientation-resolved pair fields need a theta axis of length {nt}, got {m}")
    want = (("ax", ax, (nx + 1, ny)), ("ay", ay, (nx, ny + 1)), ("ex", ex, (nt,)), ("ey", ey, (nt,)),
            ("ut", ut, None), ("sx", sx, (nx + 1, ny)), ("sy", sy, (nx, ny + 1)), ("bx", bx, (nx + 1, ny, m)),
            ("by", by, (nx, ny + 1, m)), ("bw", bw, (nx, ny, m)))
    out = []
    for name, a, want_shape in want:
        a = np.asarray(a, dtype=float)
        if name == "ut":
            if a.shape != (nx, ny, nt + 1) and a.shape != (1, 1, nt + 1):
                raise ValueError(f"ut must have shape ({nx}, {ny}, {nt + 1}) or (1, 1, {nt + 1}), got {a.shape}")
            out.append(compress_theta_velocity(a))
            continue
        if name in ("bx", "by", "bw") and a.ndim == 2:
            a = a[:, :, None]
        if a.shape != want_shape:
            raise ValueError(f"{name} must have shape {want_shape}, got {a.shape}")
        out.append(np.ascontiguousarray(a))
    hx, hy, ht = map(float, h)
    return (*out, float(d_t), float(d_r), hx, hy, ht, bool(periodic[0]), bool(periodic[1]), bool(central))


def check_state(c, shape) -> np.ndarray:
    """``c`` as a float64 array (a copy only if it is not one; a non-contiguous float64 view stays a view, for
    :func:`padded`); ValueError unless it is a real (float or integer) array of the grid ``shape`` (complex or
    object data are refused)."""
    c = np.asarray(c)
    if c.shape != tuple(shape) or not (np.issubdtype(c.dtype, np.floating) or np.issubdtype(c.dtype, np.integer)):
        raise ValueError(f"data must be a real array of shape {tuple(shape)}, got {c.dtype} {c.shape}")
    return np.asarray(c, dtype=np.float64)
