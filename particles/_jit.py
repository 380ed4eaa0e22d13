"""One place for numba flags.

``fastmath`` uses only value-safe flags: reassociation/contraction (so reductions vectorise) and
no-signed-zeros/reciprocal approximations; never ``nnan``/``ninf``, so NaN and inf propagate.
``NUMBA_CACHE_DIR`` / ``cache=True`` keeps compiled kernels between runs.
"""

from __future__ import annotations

import numba

SAFE_FASTMATH = {"nsz", "arcp", "contract", "reassoc"}


def jit(*args, parallel: bool = False, **kwargs):
    kwargs.setdefault("fastmath", SAFE_FASTMATH)
    kwargs.setdefault("cache", True)
    kwargs.setdefault("nogil", True)
    return numba.njit(*args, parallel=parallel, **kwargs)
