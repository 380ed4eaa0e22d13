"""Generalized Stokes laws for active colloids (Singh & Adhikari, J. Phys. Commun. 2, 025025 (2018)).

Public objects: :class:`Unbounded` (the fluid geometry with all many-body operators),
:class:`SlipModes` (irreducible slip tensors), and the modules :mod:`particles.harmonics`,
:mod:`particles.quadrature`, :mod:`particles.greens`.
"""

from . import configurations, exact, fields, greens, harmonics, quadrature
from .errors import ConfigurationError, OverlapError
from .modes import ACTIVE_MODES, MODES, SlipModes
from .unbounded import Unbounded, precompile

__all__ = ["Unbounded", "precompile", "SlipModes", "MODES", "ACTIVE_MODES", "ConfigurationError", "OverlapError", "configurations", "exact", "fields", "greens", "harmonics", "quadrature"]
__version__ = "0.1.0"
