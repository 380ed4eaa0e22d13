"""One-body Smoluchowski equation of active colloids on py-pde grids.

Not implemented yet: see the issue "smolu". Depends on :mod:`particles` and :mod:`closures`.
"""

__all__: list[str] = []
