"""One-body Smoluchowski equation of active colloids on py-pde grids.

So far: :mod:`smolu.abp2d`, 2D active Brownian particles on (x, y, theta) (conservative finite volumes,
compiled right-hand side, sparse steady states). Depends on :mod:`particles` (and later :mod:`closures`).
"""

from .abp2d import ABP2D, make_grid

__all__ = ["ABP2D", "make_grid"]
