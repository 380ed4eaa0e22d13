"""Pair closures of the BBGKY hierarchy: the two-body term of eq. `one-particle-density`.

* :mod:`closures.registry`: closures by name (``ideal``, ``mean_field``, ``excluded_volume``, ``tabulated``
  (g(r) or g(r, cos)), ``wca``, ``effective_speed``);
* :mod:`closures.pair`: the two-body velocity and angular velocity fields of a product closure as
  convolutions of orientational moments of c1 with kernels built from the particle tensors
  (:class:`MonolayerPair` on (x, y, theta), :class:`FixedOrientationPair` on (x, y, z));
* :mod:`closures.convolution`: FFT convolutions (free space, zero-padded; periodic, zero mean flow) with
  a direct-sum reference;
* :mod:`closures.periodic_slip`: Fourier transforms of the slip kernels (all modes) for periodic boxes and
  periodic monolayers;
* :mod:`closures.testing`: the exact two-body velocity of a particle ensemble against closure predictions.

Depends on :mod:`particles` only.
"""

from . import registry
from .convolution import Convolution, direct_sum
from .pair import FixedOrientationPair, MonolayerPair
from .registry import get, names

__all__ = ["registry", "Convolution", "direct_sum", "FixedOrientationPair", "MonolayerPair", "get", "names"]
