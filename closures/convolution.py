"""Discrete convolutions of grid fields with pair kernels, by FFT, with a direct-sum reference.

On a Cartesian cell grid (spacing ``h_a``, cell centres ``R_i``) a pair kernel ``K(r)`` (n_out, n_in)
acts on source fields ``s_b(R_j)`` as

.. math::  u_a(R_i) = \\sum_j K_{ab}(R_i - R_j)\\, s_b(R_j)\\, \\Delta V,  \\qquad \\Delta V = \\prod_a h_a,

the midpoint rule of ``Int K(R - R') s(R') dR'``. Two conventions:

* ``periodic=False`` (free space, confined systems): the kernel is sampled at every offset
  ``m h``, ``|m_a| <= n_a - 1``, and the grids are zero-padded to ``2 n_a``, so the cyclic FFT product
  equals the aperiodic sum exactly (to round-off);
* ``periodic=True`` (periodic box of side ``L_a = n_a h_a``): the kernel is given by its continuous
  Fourier transform ``K^(k)``, evaluated at ``k = 2 pi m / L``; the ``k = 0`` term is dropped, i.e. the
  box has zero mean flow (the suspension's own backflow balances its net force, the Hasimoto
  convention). The result is the spectrally exact periodic convolution of the trigonometric
  interpolant of ``s``. A short-range real-space part (support within half the box, e.g. ``(g - 1) K`` of a
  closure) enters through :func:`min_image_transform`: its periodic sum is then exact.

Kernels are callables of the offsets ``r`` (..., 3) (free space; 2D grids get ``r_z = 0``: the monolayer)
or of the wave vectors ``k`` (..., 3) (periodic), returning (..., n_out, n_in). The value at ``r = 0`` must
be finite (regularise with the overlap forms or zero it). Cost per call: ``n_in`` forward and ``n_out``
inverse real FFTs of the padded grid; :func:`fft_floor` times exactly those. Free space does less: the transforms
are pruned (the rows of zero padding and those the crop drops are skipped), and a source whose kernel column is a
multiple of another's is summed into that one's before the forward transforms (:attr:`Convolution.n_fwd`).
"""

from __future__ import annotations

import os
import threading
import time

import numpy as np
import scipy.fft as sfft
from numba import prange

from particles._jit import jit

try:  # transforms into owned buffers (``out=``): the buffered path of Convolution.convolve_into
    from scipy.fft._pocketfft import pypocketfft as _pocketfft
except ImportError:  # another scipy: the allocating path
    _pocketfft = None


def _pocketfft_works() -> bool:
    """The private pocketfft calls of the buffered path, checked once against numpy on a small array (a scipy
    whose private API changed takes the allocating path instead of failing)."""
    if _pocketfft is None:
        return False
    try:
        a = np.random.default_rng(0).normal(size=(2, 6, 8))
        w = np.empty((2, 6, 5), complex)
        _pocketfft.r2c(a, axes=[2], forward=True, inorm=0, out=w, nthreads=1)
        x = np.empty_like(w)
        _pocketfft.c2c(w, axes=[1], forward=True, inorm=0, out=x, nthreads=1)
        back = np.empty_like(a)
        _pocketfft.c2c(x, axes=[1], forward=False, inorm=0, out=x, nthreads=1)
        _pocketfft.c2r(x, axes=[2], lastsize=8, forward=False, inorm=0, out=back, nthreads=1)
        return bool(np.allclose(w, np.fft.rfft(a, axis=2)) and np.allclose(back / 48, a))
    except Exception:  # noqa: BLE001 - any failure of a private API means: do not use it
        return False


if not _pocketfft_works():
    _pocketfft = None

#: compiled loops with fewer multiply-adds run serial: a numba-parallel region waits for every thread, and on a
#: busy machine (2 shared cores, or the processes of a sweep) that wait is a scheduler slice, ~4 ms (measured),
#: against a gain of 0.1 ms on 2 idle cores (the contraction at 128^2, 3 outputs, 5 sources: 0.28 ms serial)
_PARALLEL_WORK = 4_000_000

#: a real or imaginary part of a transformed kernel block below this times ``sum |K| dV`` (the scale of the
#: transform's round-off) is dropped: the exactly even (odd) kernels have real (imaginary) transforms
_PART_TOL = 1e-13

__all__ = ["Convolution", "direct_sum", "offsets", "fft_floor", "min_image_transform"]


def _check(shape, spacing):
    shape = tuple(int(n) for n in shape)
    spacing = tuple(float(h) for h in spacing)
    if len(shape) not in (2, 3) or len(spacing) != len(shape):
        raise ValueError(f"shape and spacing must have 2 or 3 entries each, got {shape}, {spacing}")
    if min(shape) < 1 or not all(np.isfinite(h) and h > 0 for h in spacing):
        raise ValueError(f"shape entries must be >= 1 and spacings > 0, got {shape}, {spacing}")
    return shape, spacing


def _as3(v):
    """Pad (..., 2) vectors to (..., 3) with a zero z component (monolayer in the plane z = 0)."""
    if v.shape[-1] == 3:
        return v
    return np.concatenate([v, np.zeros(v.shape[:-1] + (3 - v.shape[-1],))], axis=-1)


def offsets(shape, spacing) -> np.ndarray:
    """Offsets ``r = m h`` in FFT order on the zero-padded grid (2 n_a per axis), (..., 3); the slot
    ``m_a = n_a`` (never reached by two cells) holds ``n_a h_a``."""
    shape, spacing = _check(shape, spacing)
    axes = [np.fft.fftfreq(2 * n, 1.0 / (2 * n)) * h for n, h in zip(shape, spacing)]
    for a, n in enumerate(shape):
        axes[a][n] = abs(axes[a][n])
    return _as3(np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1))


def min_image_transform(kernel, shape, spacing) -> np.ndarray:
    """``sum_j K(r_j) e^{-i k.r_j} dV`` (..., n_out, n_in) at the wave vectors of a periodic :class:`Convolution`
    (rfft layout) for a short-range real-space kernel sampled at the minimum-image offsets ``r_j`` of the
    box: added to a Fourier kernel it contributes its exact periodic sum (the kernel must vanish beyond half
    the box)."""
    shape, spacing = _check(shape, spacing)
    axes = [np.fft.fftfreq(n, 1.0 / n) * h for n, h in zip(shape, spacing)]
    r = _as3(np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1))
    with np.errstate(divide="ignore", invalid="ignore"):
        kr = np.asarray(kernel(r), dtype=float)
    if not np.all(np.isfinite(kr)):
        raise ValueError("the kernel is not finite at some offset (regularise it at r = 0)")
    kh = sfft.rfftn(np.moveaxis(kr, (-2, -1), (0, 1)), axes=tuple(range(2, 2 + len(shape))))
    return np.moveaxis(kh, (0, 1), (-2, -1)) * float(np.prod(spacing))


def _wavevectors(shape, spacing) -> np.ndarray:
    ks = [2 * np.pi * np.fft.fftfreq(n, h) for n, h in zip(shape[:-1], spacing[:-1])]
    ks.append(2 * np.pi * np.fft.rfftfreq(shape[-1], spacing[-1]))
    return _as3(np.stack(np.meshgrid(*ks, indexing="ij"), axis=-1))


class Convolution:
    """``u = K * s`` on a cell grid (module docstring); ``u = conv(s)`` with ``s`` (n_in, *shape) ->
    ``u`` (n_out, *shape), a new array; :meth:`convolve_into` fills the sources straight into the
    convolution's own zero-padded buffer instead (no padding copy).

    Args:
        kernel: callable ``r (..., 3) -> (..., n_out, n_in)`` (free space) or ``k (..., 3) -> (..., n_out, n_in)``
            (periodic, the continuous Fourier transform ``Int K(r) e^{-i k.r} dr``; complex allowed).
        shape, spacing: the grid (2 or 3 axes).
        periodic: free space (False) or a periodic box (True).
        mean: periodic only: keep the kernel's k = 0 value (a geometry that takes up the net force, e.g. a monolayer
            above a no-slip wall, whose mean mobility is finite) instead of the zero-mean-flow convention.
        workers: threads of scipy.fft (default 1: on few cores, threaded FFTs between numba-parallel kernels
            measured slower overall, 17.6 vs 14.0 ms per monolayer right-hand side at 128 x 128 x 64).

    Free space: the transforms are pruned (each axis is transformed only over the rows that are not all padding,
    and inverted only over the rows the crop keeps), and each transformed kernel block keeps only its parts above
    round-off (``_PART_TOL``: an exactly even block is real, an odd one imaginary), equal parts (up to sign) stored
    once.
    """

    def __init__(self, kernel, shape, spacing, periodic: bool = False, workers: int = 1, mean: bool = False):
        self.shape, self.spacing = _check(shape, spacing)
        self.periodic = bool(periodic)
        self.mean = bool(mean)
        self.workers = workers
        self.cell_volume = float(np.prod(self.spacing))
        d = len(self.shape)
        self._axes = tuple(range(1, 1 + d))
        if self.periodic:
            k = _wavevectors(self.shape, self.spacing)
            kh = np.asarray(kernel(k))
            kh = kh.reshape(kh.shape[:d] + kh.shape[-2:]).astype(complex)
            if not self.mean:
                kh[(0,) * d] = 0.0  # zero mean flow
            elif not np.all(np.isfinite(kh[(0,) * d])):
                raise ValueError("mean=True needs a finite kernel at k = 0")
            self.padded = self.shape
            self.n_out, self.n_in = kh.shape[-2:]
            # (n_out, n_in, *k) contiguous for the contraction
            self._kh = np.ascontiguousarray(np.moveaxis(kh, (-2, -1), (0, 1)))
            self._kh_flat = self._kh.reshape(self.n_out, self.n_in, -1)
        else:
            r = offsets(self.shape, self.spacing)
            with np.errstate(divide="ignore", invalid="ignore"):
                kr = np.asarray(kernel(r), dtype=float)
            if not np.all(np.isfinite(kr)):
                raise ValueError("the kernel is not finite at some offset (regularise it at r = 0)")
            self.padded = tuple(2 * n for n in self.shape)
            # zero the unused slot m_a = n_a so that the cyclic product is the aperiodic sum
            for a, n in enumerate(self.shape):
                idx = [slice(None)] * d
                idx[a] = n
                kr[tuple(idx)] = 0.0
            self.n_out, self.n_in = kr.shape[-2:]
            kr = np.moveaxis(kr, (-2, -1), (0, 1))  # (n_out, n_in, *padded)
            scale = np.array([[np.abs(kr[a, b]).sum() for b in range(self.n_in)] for a in range(self.n_out)])
            kh = sfft.rfftn(kr, axes=tuple(range(2, 2 + d)), workers=workers) * self.cell_volume
            del kr
            self._kshape = kh.shape[2:]
            kh = kh.reshape(self.n_out, self.n_in, -1)
            tol = _PART_TOL * self.cell_volume * scale
            self._leaders, self._merges = _merge_columns(kh, tol)
            self._coef, self._rows, self._signs = _compact(kh, tol, self._leaders)
        self._buffered = not self.periodic and d == 2 and _pocketfft is not None
        self._lock = threading.Lock()
        self._buf = None

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_lock"], state["_buf"] = None, None
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._lock = threading.Lock()

    @property
    def n_rows(self) -> int:
        """Real coefficient arrays the free-space contraction reads per wave vector (at most 2 n_out n_in)."""
        return 2 * self.n_out * self.n_in if self.periodic else len(self._coef)

    @property
    def n_fwd(self) -> int:
        """Forward transforms per call: ``n_in``, less the sources whose kernel column is a multiple of another's
        (free space: summed into that one's source first)."""
        return self.n_in if self.periodic else len(self._leaders)

    def __call__(self, sources) -> np.ndarray:
        s = np.asarray(sources, dtype=float)
        if s.shape != (self.n_in,) + self.shape:
            raise ValueError(f"sources must have shape {(self.n_in,) + self.shape}, got {s.shape}")
        if self._buffered:
            return self.convolve_into(lambda buf: np.copyto(buf, s))
        return self._apply(s)

    def convolve_into(self, fill) -> np.ndarray:
        """``u`` (n_out, *shape), a new array, of the sources that ``fill(s)`` writes into ``s`` (n_in, *shape), a
        view of the convolution's own buffer (2D free space: the top-left block of the zero-padded one) that holds
        the previous call's sources: ``fill`` must write every entry. The same numbers as ``conv(s)``. One call
        at a time uses the buffer; a concurrent one (another thread) fills a private array."""
        if not self._lock.acquire(blocking=False):
            s = np.empty((self.n_in,) + self.shape)
            fill(s)
            return self._apply(s)
        try:
            if not self._buffered:
                if self._buf is None:
                    self._buf = np.empty((self.n_in,) + self.shape)
                fill(self._buf)
                return self._apply(self._buf)
            if self._buf is None:
                self._buf = self._buffers_2d()
            src, w, x, uh, u = self._buf
            nx, ny = self.shape
            fill(src[:, :, :ny])
            if not self._leaders:  # a zero kernel
                return np.zeros((self.n_out,) + self.shape)
            self._merge(src)
            nt = _threads(self.workers)
            # rows x < nx only (the rest is padding); w[:, nx:] stays zero: the x transform writes x
            if self._leaders == list(range(self.n_fwd)):
                _pocketfft.r2c(src[:self.n_fwd], axes=[2], forward=True, inorm=0, out=w[:, :nx], nthreads=nt)
            else:
                for j, b in enumerate(self._leaders):
                    _pocketfft.r2c(src[b], axes=[1], forward=True, inorm=0, out=w[j, :nx], nthreads=nt)
            _pocketfft.c2c(w, axes=[1], forward=True, inorm=0, out=x, nthreads=nt)
            self._contract(x, uh)
            _pocketfft.c2c(uh, axes=[1], forward=False, inorm=0, out=uh, nthreads=nt)
            _pocketfft.c2r(uh[:, :nx], axes=[2], lastsize=2 * ny, forward=False, inorm=0, out=u, nthreads=nt)
            out = np.empty((self.n_out,) + self.shape)
            np.multiply(u[:, :, :ny], 1.0 / (4 * nx * ny), out=out)  # the inverse's 1/N and the crop in one pass
            return out
        finally:
            self._lock.release()

    def _buffers_2d(self):
        """Sources (n_in, nx, 2 ny) (zero beyond ny), the row transforms of the merged ones (n_fwd, 2 nx, ny + 1)
        (zero beyond nx), their transform (n_fwd, 2 nx, ny + 1), the product (n_out, 2 nx, ny + 1), the result rows
        (n_out, nx, 2 ny)."""
        (nx, ny), n_g, n_out = self.shape, self.n_fwd, self.n_out
        return (np.zeros((self.n_in, nx, 2 * ny)), np.zeros((n_g, 2 * nx, ny + 1), complex),
                np.empty((n_g, 2 * nx, ny + 1), complex), np.empty((n_out, 2 * nx, ny + 1), complex),
                np.empty((n_out, nx, 2 * ny)))

    def _merge(self, s, out=None):
        """Add ``c_b s[b]`` of each merged source b to its leader's: in the leader's row of s itself (``out`` None), or
        to row g of ``out`` = ``s[leaders]`` (n_fwd, ...)."""
        for g, lead, b, c in self._merges:
            if out is None:
                s[lead] += c * s[b]
            else:
                out[g] += c * s[b]

    def _apply(self, s) -> np.ndarray:
        """``u`` (n_out, *shape) of the sources s (n_in, *shape), in new arrays."""
        if self.periodic:  # u = (1/N) sum_k K^(k) s^_k e^{i k x}: the box integral of K_per(x - y) s(y)
            sh = sfft.rfftn(s, axes=self._axes, workers=self.workers)
            uh = np.empty((self.n_out,) + sh.shape[1:], complex)
            contract = _contract_blocked if self.n_out > 8 else _contract
            contract(self._kh_flat, sh.reshape(self.n_in, -1), uh.reshape(self.n_out, -1))
            return sfft.irfftn(uh, s=self.padded, axes=self._axes, workers=self.workers)
        d, w = len(self.shape), self.workers
        if not self._leaders:  # a zero kernel
            return np.zeros((self.n_out,) + self.shape)
        if self.n_fwd < self.n_in:
            t = s[self._leaders]
            self._merge(s, t)
            s = t
        # forward, pruned: the last axis over the rows of the sources, each earlier one over the rows padded so far
        sh = sfft.rfft(s, n=self.padded[-1], axis=d, workers=w)
        for ax in range(d - 1, 0, -1):
            sh = sfft.fft(sh, n=self.padded[ax - 1], axis=ax, overwrite_x=True, workers=w)
        uh = np.empty((self.n_out,) + self._kshape, complex)
        self._contract(np.ascontiguousarray(sh), uh)
        # inverse, pruned: each axis but the last, then the crop of it (the rows the result keeps)
        for ax in range(1, d):
            uh = sfft.ifft(uh, axis=ax, overwrite_x=True, workers=w)
            uh = uh[(slice(None),) * ax + (slice(0, self.shape[ax - 1]),)]
        u = sfft.irfft(uh, n=self.padded[-1], axis=d, workers=w)
        return np.ascontiguousarray(u[..., : self.shape[-1]])

    def _contract(self, sh, uh):
        """``uh[a] = sum_b K^_ab sh[b]`` (free space) for sh (n_in, *k), uh (n_out, *k), both C-contiguous; parallel
        from ``_PARALLEL_WORK`` multiply-adds."""
        args = (self._coef, self._rows, self._signs, sh.reshape(self.n_fwd, -1).view(float),
                uh.reshape(self.n_out, -1).view(float))
        nk = self._coef.shape[1]
        if np.count_nonzero(self._rows >= 0) * nk >= _PARALLEL_WORK:
            _contract_parts_parallel(*args)
        else:
            _contract_parts(*args, 0, (nk + 255) // 256)


def _threads(workers) -> int:
    """scipy.fft's ``workers`` as a thread count (None: scipy's default; negative: counted back from the cores)."""
    if workers is None:
        return int(sfft.get_workers())
    w = int(workers)
    return w if w > 0 else max(1, (os.cpu_count() or 1) + 1 + w)


def _merge_columns(kh, tol):
    """Sources whose kernel column is a real multiple of an earlier one's, ``K^_:b = c K^_:l`` to ``tol``
    (n_out, n_in) in every output (the mean field's Brownian columns: ``-kT`` times the mobility's): the columns
    kept (``leaders``, a list) and ``(g, l, b, c)`` for each merged b (leader l at position g); a zero column is
    dropped (kh (n_out, n_in, nk))."""
    n_out, n_in, nk = kh.shape
    leaders, merges = [], []
    sample = slice(None, None, max(1, nk // 997))  # a cheap look first
    for b in range(n_in):
        col = kh[:, b]
        if all(not np.max(np.abs(col[a])) > tol[a, b] for a in range(n_out)):
            continue  # a zero column: its source does not enter
        for g, lead in enumerate(leaders):
            ref = kh[:, lead]
            i = np.unravel_index(np.argmax(np.abs(ref)), ref.shape)
            c = float((col[i] / ref[i]).real)
            if all(np.max(np.abs(col[a, sample] - c * ref[a, sample])) <= tol[a, b] for a in range(n_out)) and all(
                    np.max(np.abs(col[a] - c * ref[a])) <= tol[a, b] for a in range(n_out)):
                merges.append((g, lead, b, c))
                break
        else:
            leaders.append(b)
    return leaders, merges


def _compact(kh, tol, cols):
    """Real coefficient rows of the columns ``cols`` (a list) of a transformed kernel kh (n_out, n_in, nk):
    ``coef`` (n_rows, nk), ``rows`` (n_out, len(cols), 2) (the row of the real and of the imaginary part of block
    (a, cols[j]); -1: none) and ``signs`` (n_out, len(cols), 2) (+-1), with
    ``K^_ab = signs[a, j, 0] coef[rows[a, j, 0]] + i signs[a, j, 1] coef[rows[a, j, 1]]``. A part with
    ``max |.| <= tol[a, b]`` (n_out, n_in) is round-off and dropped; equal parts (up to sign) share a row."""
    n_out = kh.shape[0]
    rows = np.full((n_out, len(cols), 2), -1, np.int64)
    signs = np.ones((n_out, len(cols), 2))
    coef, seen = [], {}  # seen: hash of a row's bytes -> its indices
    for a in range(n_out):
        for j, b in enumerate(cols):
            for p, part in enumerate((kh[a, b].real, kh[a, b].imag)):
                if not np.max(np.abs(part)) > tol[a, b]:
                    continue
                part = part + 0.0  # contiguous, and -0 -> +0 (the bytes are hashed)
                for sign, cand in ((1.0, part), (-1.0, 0.0 - part)):
                    i = next((i for i in seen.get(hash(cand.tobytes()), ()) if np.array_equal(coef[i], cand)), None)
                    if i is not None:
                        rows[a, j, p], signs[a, j, p] = i, sign
                        break
                else:
                    rows[a, j, p] = len(coef)
                    seen.setdefault(hash(part.tobytes()), []).append(len(coef))
                    coef.append(part)
    out = np.empty((len(coef), kh.shape[2]))
    for i in range(len(coef)):  # row by row: the list and the array are not both held in full (3D kernels)
        out[i], coef[i] = coef[i], None
    return out, rows, signs


@jit
def _contract_parts(coef, rows, signs, sh, out, b0, b1):
    """``out[a] = sum_b K^_ab sh[b]`` with K^ as the real rows of :func:`_compact`, on the blocks b0..b1 - 1 of 256
    wave vectors (serial); sh (n_in, 2 nk) and out (n_out, 2 nk) complex arrays viewed as (re, im) pairs. Summed
    in local arrays (2x faster than in ``out``: no aliasing of out and sh to rule out)."""
    n_out, n_in = rows.shape[:2]
    nk = coef.shape[1]
    block = 256
    re = np.empty(block)
    im = np.empty(block)
    for ib in range(b0, b1):
        lo = ib * block
        n = min(lo + block, nk) - lo
        for a in range(n_out):
            for k in range(n):
                re[k] = 0.0
                im[k] = 0.0
            for b in range(n_in):
                s = sh[b, 2 * lo:2 * (lo + n)]
                r = rows[a, b, 0]
                if r >= 0:  # real part w: w (x + i y)
                    sg = signs[a, b, 0]
                    c = coef[r, lo:lo + n]
                    for k in range(n):
                        w = sg * c[k]
                        re[k] += w * s[2 * k]
                        im[k] += w * s[2 * k + 1]
                r = rows[a, b, 1]
                if r >= 0:  # imaginary part i w: i w (x + i y) = -w y + i w x
                    sg = signs[a, b, 1]
                    c = coef[r, lo:lo + n]
                    for k in range(n):
                        w = sg * c[k]
                        re[k] -= w * s[2 * k + 1]
                        im[k] += w * s[2 * k]
            o = out[a, 2 * lo:2 * (lo + n)]
            for k in range(n):
                o[2 * k] = re[k]
                o[2 * k + 1] = im[k]


@jit(parallel=True)
def _contract_parts_parallel(coef, rows, signs, sh, out):
    """:func:`_contract_parts` on every block, parallel over blocks."""
    for ib in prange((coef.shape[1] + 255) // 256):
        _contract_parts(coef, rows, signs, sh, out, ib, ib + 1)


@jit(parallel=True)
def _contract(kh, sh, out):
    """``out[a, k] = sum_b kh[a, b, k] sh[b, k]`` over flattened wave vectors k (parallel over k): best for few
    outputs (the sums stay in registers). Periodic kernels (complex)."""
    n_out, n_in, nk = kh.shape
    for k in prange(nk):
        for a in range(n_out):
            acc = 0j
            for b in range(n_in):
                acc += kh[a, b, k] * sh[b, k]
            out[a, k] = acc


@jit(parallel=True)
def _contract_blocked(kh, sh, out):
    """The same in blocks of 512 contiguous k (parallel over blocks, unit-stride inner loops): best for many
    outputs (orientation-resolved closures: 2.4x faster than :func:`_contract` at 21 outputs, 2x slower at 3)."""
    n_out, n_in, nk = kh.shape
    block = 512
    for ib in prange((nk + block - 1) // block):
        lo = ib * block
        hi = min(lo + block, nk)
        for a in range(n_out):
            for k in range(lo, hi):
                out[a, k] = 0j
            for b in range(n_in):
                for k in range(lo, hi):
                    out[a, k] += kh[a, b, k] * sh[b, k]


def direct_sum(kernel, sources, spacing) -> np.ndarray:
    """Reference ``u_a(R_i) = sum_j K_ab(R_i - R_j) s_b(R_j) dV`` by explicit double sum (free space),
    O(cells^2): for tests on small grids."""
    s = np.asarray(sources, dtype=float)
    shape = s.shape[1:]
    _check(shape, spacing)
    coords = np.stack(np.meshgrid(*[h * np.arange(n) for n, h in zip(shape, spacing)], indexing="ij"), -1)
    pts = coords.reshape(-1, len(shape))
    flat = s.reshape(s.shape[0], -1)
    dv = float(np.prod(spacing))
    out = np.empty((0,))
    for i, x in enumerate(pts):
        k = np.asarray(kernel(_as3(x[None, :] - pts)), dtype=float)  # (cells, n_out, n_in)
        val = np.einsum("jab,bj->a", k, flat) * dv
        if i == 0:
            out = np.empty((k.shape[1], len(pts)))
        out[:, i] = val
    return out.reshape((out.shape[0],) + tuple(shape))


def fft_floor(shape, n_in: int, n_out: int, periodic: bool = False, repeat: int = 5, workers: int = 1) -> float:
    """Seconds for the FFTs a :class:`Convolution` needs (``n_in`` forward, ``n_out`` inverse on the
    padded grid), best of ``repeat``: the floor a pair term is measured against."""
    shape = tuple(int(n) for n in shape)
    padded = shape if periodic else tuple(2 * n for n in shape)
    axes = tuple(range(1, 1 + len(shape)))
    s = np.random.default_rng(0).random((n_in,) + shape)
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        sh = sfft.rfftn(s, s=padded, axes=axes, workers=workers)
        uh = np.broadcast_to(sh[:1], (n_out,) + sh.shape[1:])
        sfft.irfftn(uh, s=padded, axes=axes, workers=workers)
        best = min(best, time.perf_counter() - t0)
    return best
