"""Generalized Stokes laws for active colloids (Singh & Adhikari, J. Phys. Commun. 2, 025025 (2018)).

Public objects: :class:`Geometry` (the protocol and registry of fluid geometries, :mod:`particles.geometry`),
:class:`Unbounded` (the unbounded fluid with all many-body operators), the plane boundaries
:class:`FreeSurface`, :class:`Wall`, :class:`FluidInterface` (:mod:`particles.plane`), the periodic box
:class:`Periodic` (:mod:`particles.periodic`),
:class:`SlipModes` (irreducible slip tensors), and the modules :mod:`particles.harmonics`,
:mod:`particles.quadrature`, :mod:`particles.greens`, :mod:`particles.stress` (the suspension stress).
"""

from . import configurations, fields, geometry, greens, harmonics, quadrature, stress
from .errors import ConfigurationError, OverlapError
from .geometry import Geometry
from .modes import ACTIVE_MODES, MODES, SlipModes
from .unbounded import Unbounded, precompile
from .plane import FluidInterface, FreeSurface, Wall
from .periodic import Periodic

__all__ = ["Geometry", "Unbounded", "FreeSurface", "Wall", "FluidInterface", "Periodic", "precompile", "SlipModes", "MODES", "ACTIVE_MODES", "ConfigurationError", "OverlapError", "configurations", "exact", "fields", "geometry", "greens", "harmonics", "quadrature", "stress"]
__version__ = "0.1.0"

#: submodules imported on first use: :mod:`particles.exact` needs scipy.optimize and scipy.linalg (about 0.4 s of
#: every ``import particles``, measured), which nothing on the way to a first rigid_body_motion needs
_LAZY = ("exact",)


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
