"""Pair closures of the BBGKY hierarchy (two-body term of eq. `one-particle-density`).

Not implemented yet: see the issue "closures". Depends on :mod:`particles` only.
"""

__all__: list[str] = []
