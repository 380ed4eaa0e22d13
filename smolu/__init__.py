"""One-body Smoluchowski equation of active colloids on py-pde grids.

* :mod:`smolu.abp2d`: 2D active Brownian particles on (x, y, theta), fused numba right-hand side;
* :mod:`smolu.height3d`: 3D ABPs depending on height and cos(theta) (sedimentation, bottom heaviness);
* :mod:`smolu.fixed3d`: 3D positions with the orientation held fixed (bottom-heavy limit);
* :mod:`smolu.harmonic3d`: 3D positions with the orientation resolved in real spherical harmonics up to L;
* :mod:`smolu.dipoles3d`: the paper's confined dipoles (fixed orientation, spherical confinement, pair flows);
* :mod:`smolu.compare_hydro`, :mod:`smolu.compare_dipoles`: particle vs continuum with hydrodynamics;
* :mod:`smolu.cli`, :mod:`smolu.study`, :mod:`smolu.results`, :mod:`smolu.plots`: the ``smolu`` command line;
* :mod:`smolu.trap3d`: 3D ABPs in a harmonic trap in the reduced variables (r, R_hat . p);
* :mod:`smolu.fv`: the conservative finite-volume operator both use;
* :mod:`smolu.compare`: particle ensembles against continuum densities on the same cells.

Depends on :mod:`particles` and :mod:`closures`.
"""

from .abp2d import ABP2D, make_grid
from .compare import compare_density
from .dipoles3d import ConfinedDipoles3D
from .fixed3d import ABPFixed3D
from .harmonic3d import ABPHarmonic3D
from .height3d import ABPHeight3D, make_height_grid
from .trap3d import ABPTrap3D, make_trap_grid

__all__ = ["ABP2D", "make_grid", "ABPHeight3D", "make_height_grid", "ABPTrap3D", "make_trap_grid", "ABPFixed3D", "compare_density",
           "ABPHarmonic3D", "ConfinedDipoles3D"]
