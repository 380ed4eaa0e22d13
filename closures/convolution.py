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
inverse real FFTs of the padded grid; :func:`fft_floor` times exactly those.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.fft as sfft
from numba import prange

from particles._jit import jit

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
    ``u`` (n_out, *shape).

    Args:
        kernel: callable ``r (..., 3) -> (..., n_out, n_in)`` (free space) or ``k (..., 3) -> (..., n_out, n_in)``
            (periodic, the continuous Fourier transform ``Int K(r) e^{-i k.r} dr``; complex allowed).
        shape, spacing: the grid (2 or 3 axes).
        periodic: free space (False) or a periodic box (True).
        workers: threads of scipy.fft (default 1: on few cores, threaded FFTs between numba-parallel kernels
            measured slower overall, 17.6 vs 14.0 ms per monolayer right-hand side at 128 x 128 x 64).
    """

    def __init__(self, kernel, shape, spacing, periodic: bool = False, workers: int = 1):
        self.shape, self.spacing = _check(shape, spacing)
        self.periodic = bool(periodic)
        self.workers = workers
        self.cell_volume = float(np.prod(self.spacing))
        if self.periodic:
            k = _wavevectors(self.shape, self.spacing)
            kh = np.asarray(kernel(k))
            kh = kh.reshape(kh.shape[: len(self.shape)] + kh.shape[-2:]).astype(complex)
            kh[(0,) * len(self.shape)] = 0.0  # zero mean flow
            self.padded = self.shape
        else:
            r = offsets(self.shape, self.spacing)
            with np.errstate(divide="ignore", invalid="ignore"):
                kr = np.asarray(kernel(r), dtype=float)
            if not np.all(np.isfinite(kr)):
                raise ValueError("the kernel is not finite at some offset (regularise it at r = 0)")
            self.padded = tuple(2 * n for n in self.shape)
            # zero the unused slot m_a = n_a so that the cyclic product is the aperiodic sum
            for a, n in enumerate(self.shape):
                idx = [slice(None)] * len(self.shape)
                idx[a] = n
                kr[tuple(idx)] = 0.0
            kh = sfft.rfftn(np.moveaxis(kr, (-2, -1), (0, 1)), axes=tuple(range(2, 2 + len(self.shape))),
                            workers=workers) * self.cell_volume
            kh = np.moveaxis(kh, (0, 1), (-2, -1))
        self.n_out, self.n_in = kh.shape[-2:]
        # (n_out, n_in, *k) contiguous for the contraction
        self._kh = np.ascontiguousarray(np.moveaxis(kh, (-2, -1), (0, 1)))
        self._kh_flat = self._kh.reshape(self.n_out, self.n_in, -1)
        self._axes = tuple(range(1, 1 + len(self.shape)))

    def __call__(self, sources) -> np.ndarray:
        s = np.asarray(sources, dtype=float)
        if s.shape != (self.n_in,) + self.shape:
            raise ValueError(f"sources must have shape {(self.n_in,) + self.shape}, got {s.shape}")
        sh = sfft.rfftn(s, s=self.padded, axes=self._axes, workers=self.workers)
        uh = np.empty((self.n_out,) + sh.shape[1:], complex)
        contract = _contract_blocked if self.n_out > 8 else _contract
        contract(self._kh_flat, sh.reshape(self.n_in, -1), uh.reshape(self.n_out, -1))
        u = sfft.irfftn(uh, s=self.padded, axes=self._axes, workers=self.workers)
        if self.periodic:  # u = (1/N) sum_k K^(k) s^_k e^{i k x}: the box integral of K_per(x - y) s(y)
            return u
        return np.ascontiguousarray(u[(slice(None),) + tuple(slice(0, n) for n in self.shape)])


@jit(parallel=True)
def _contract(kh, sh, out):
    """``out[a, k] = sum_b kh[a, b, k] sh[b, k]`` over flattened wave vectors k (parallel over k): best for few
    outputs (the sums stay in registers)."""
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
