"""One-body Smoluchowski equation of active colloids on py-pde grids.

* :mod:`smolu.models`: the continuum models, one module each, registered by name
  (``smolu.models.names()``, ``smolu.models.get(name)``);
* :mod:`smolu.numerics`: conservative finite volumes and the solvers every model shares (fixed points,
  stepping to an exact end time, Krylov and sparse direct steady states);
* :mod:`smolu.compare`: particle ensembles against continuum densities (one body, and with hydrodynamics);
* :mod:`smolu.app`: the ``smolu`` command line (studies, results folders, plots, one adapter per model).

Depends on :mod:`particles` and :mod:`closures`.
"""

from importlib.metadata import PackageNotFoundError, version as _version

from . import models
from .compare.density import compare_density
from .models.abp2d import ABP2D, make_grid
from .models.dipoles3d import ConfinedDipoles3D
from .models.fixed3d import ABPFixed3D
from .models.harmonic3d import ABPHarmonic3D
from .models.height3d import ABPHeight3D, make_height_grid
from .models.trap3d import ABPTrap3D, make_trap_grid

try:
    __version__ = _version("smolu")
except PackageNotFoundError:  # pragma: no cover - running from a source tree that is not installed
    __version__ = "0.0.0+unknown"

__all__ = ["models", "ABP2D", "make_grid", "ABPHeight3D", "make_height_grid", "ABPTrap3D", "make_trap_grid", "ABPFixed3D",
           "compare_density", "ABPHarmonic3D", "ConfinedDipoles3D", "__version__"]
