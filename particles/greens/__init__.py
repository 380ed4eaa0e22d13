"""Green's functions of Stokes flow and the exact one-sphere flows built on them, one module per geometry."""

from . import unbounded

__all__ = ["unbounded"]
