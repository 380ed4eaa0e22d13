"""The image part of a pair term in the half space z > 0 above a plane boundary, as one FFT convolution.

A pair term ``U(R_1) = Int K(R_1, R_2) s(R_2) dR_2`` next to a plane boundary (free surface, no-slip wall,
fluid-fluid interface) has the unbounded kernel of ``R_1 - R_2`` (a plain convolution,
:class:`closures.convolution.Convolution`) plus the image kernel ``K_im`` of
:mod:`particles.greens.plane_images`, which is not translation invariant in z. It depends on the source through
``R = R_1 - M R_2`` (``M = diag(1, 1, -1)``) and, at fixed R, polynomially in the source height ``h_2`` (degree
2, the structure of Blake's image system):

.. math::  K_{im}(R_1, R_2) = \\sum_{k=0}^{2} h_2^k A_k(x_1 - x_2,\\ y_1 - y_2,\\ z_1 + z_2).

On cells ``z_j = z_0 + (j + 1/2) h`` (j = 0..n-1), ``z_i + z_j = 2 z_0 + n h + (i - j') h`` with ``j' = n - 1 - j``,
so the image term is a free-space convolution in (x, y, z) of the kernels ``A_k`` (offset ``r``, evaluated at
``z_1 + z_2 = 2 z_0 + n h + r_z``) with the z-flipped, ``h^k``-weighted sources:

.. math::  U_{im}(i) = \\sum_k \\sum_{j'} A_k(r_{ij'})\\, [h^k s](n - 1 - j')\\, \\Delta V,

one :class:`~closures.convolution.Convolution` with ``3 n_in`` inputs, exact to round-off against the direct
double sum over cells (the midpoint rule of the integral). The ``A_k`` follow exactly from the kernel at three
source heights per offset (a Vandermonde solve) and are checked at a fourth (on every fourth slab of offsets):
if the kernel is not quadratic in ``h_2`` to 1e-9 (relative) the construction raises, rather than returning a
wrong term.
"""

from __future__ import annotations

import numpy as np

from .convolution import Convolution

__all__ = ["ImageConvolution"]

#: source heights (in units of the grid's lower edge z_0) at which the kernel is sampled, and the check
_SAMPLES = (0.5, 1.0, 1.5)
_CHECK = 0.75
#: the check runs on every _CHECK_EVERY-th slab of offsets (first axis; the first slab always)
_CHECK_EVERY = 4


class ImageConvolution:
    """``U_im`` (n_out, nx, ny, nz) of source fields (n_in, nx, ny, nz) on a 3D cell grid above a plane boundary
    (module docstring).

    Args:
        kernel: ``kernel(ri, rj)`` -> (..., n_out, n_in), the image kernel from sources at ``rj`` (..., 3) to
            receivers at ``ri`` (..., 3) (any heights > 0; the algebraic form is used below b for the samples).
        shape, spacing: the grid's cells and spacings (3 each). z0: lower edge of the grid in z (> 0).
        sample: ``sample(fn, r)`` -> the kernel ``fn`` of the offsets r sampled on the cells (default: at the
            cell centres; :func:`closures.pair._supersampled` averages it over sub-points).
    """

    def __init__(self, kernel, shape, spacing, z0: float, *, sample=None, workers=None):
        self.shape = tuple(int(n) for n in shape)
        self.spacing = tuple(float(h) for h in spacing)
        if len(self.shape) != 3:
            raise ValueError(f"the image convolution needs a 3D grid, got shape {self.shape}")
        if not (np.isfinite(z0) and z0 > 0):
            raise ValueError(f"z0 (the grid's lower edge above the boundary) must be > 0, got {z0!r}")
        self.z0 = float(z0)
        nz, hz = self.shape[2], self.spacing[2]
        self._s0 = 2 * self.z0 + nz * hz  # z_1 + z_2 at zero offset
        self.heights = self.z0 + hz * (np.arange(nz) + 0.5)
        self.kernel = kernel
        t = self.z0 * np.asarray(_SAMPLES)
        self._t = t
        self._vinv = np.linalg.inv(np.vander(t, 3, increasing=True))  # A = V^-1 K(t)
        sample = (lambda fn, r: fn(r)) if sample is None else sample
        self.conv = Convolution(lambda r: sample(self._stacked, r), self.shape, self.spacing, workers=workers)

    def _coefficients(self, r, check: bool = True):
        """``A_k`` (3, ..., n_out, n_in) at the offsets r (..., 3) and the relative misfit of the quadratic at the
        check height (0 without ``check``)."""
        s = self._s0 + r[..., 2]
        vals = []
        for tk in (*self._t, *((_CHECK * self.z0,) if check else ())):
            rj = np.zeros(r.shape)
            rj[..., 2] = tk
            ri = np.stack([r[..., 0], r[..., 1], s - tk], axis=-1)
            vals.append(np.asarray(self.kernel(ri, rj), float))
        k3 = np.stack(vals[:3])
        a = np.einsum("km,m...->k...", self._vinv, k3)
        if not check:
            return a, 0.0
        tc = _CHECK * self.z0
        fit = a[0] + tc * a[1] + tc**2 * a[2]
        scale = max(float(np.max(np.abs(k3))), 1e-300)
        misfit = float(np.max(np.abs(fit - vals[3]))) / scale
        return a, misfit

    def _stacked(self, r):
        """``[A_0 | A_1 | A_2]`` (..., n_out, 3 n_in) at the offsets r (..., 3), in slabs of the first axis (memory)."""
        r = np.asarray(r, float)
        out = None
        for i in range(r.shape[0]):
            a, misfit = self._coefficients(r[i], check=i % _CHECK_EVERY == 0)
            if not misfit < 1e-9:
                raise ValueError(f"the image kernel is not quadratic in the source height (relative misfit "
                                 f"{misfit:.2e}): the half-space convolution would be wrong")
            if out is None:
                out = np.empty(r.shape[:-1] + a.shape[-2:-1] + (3 * a.shape[-1],))
            out[i] = np.concatenate([a[0], a[1], a[2]], axis=-1)
        return out

    def sources(self, s) -> np.ndarray:
        """The stacked inputs ``[s, h s, h^2 s]`` (3 n_in, nx, ny, nz), flipped in z."""
        s = np.asarray(s, float)
        h = self.heights[None, None, None, :]
        flip = s[..., ::-1]
        hf = h[..., ::-1]
        return np.concatenate([flip, hf * flip, hf**2 * flip])

    def __call__(self, s) -> np.ndarray:
        """``U_im`` (n_out, nx, ny, nz) of the source fields ``s`` (n_in, nx, ny, nz)."""
        return self.conv(self.sources(s))
