"""One place for numba flags.

``fastmath`` never uses ``nnan``/``ninf``, so NaN and inf propagate. The default, REPRODUCIBLE_FASTMATH
(no-signed-zeros, reciprocal approximations), gives the same bits whether a kernel was compiled in this process
or loaded from the numba cache: with reassociation/contraction allowed, the abp2d right-hand side compiled fresh
and the cached one differed in the last bit of some cells (measured), which breaks "a resumed run ends in the
bits of an uninterrupted one" across processes. SAFE_FASTMATH adds reassociation and contraction (reductions
vectorise); the pair sums of :mod:`particles._unbounded_kernels` opt in, their results are not checkpointed.
``NUMBA_CACHE_DIR`` / ``cache=True`` keeps compiled kernels between runs.
"""

from __future__ import annotations

import numba

SAFE_FASTMATH = {"nsz", "arcp", "contract", "reassoc"}
REPRODUCIBLE_FASTMATH = {"nsz", "arcp"}


def jit(*args, parallel: bool = False, **kwargs):
    kwargs.setdefault("fastmath", REPRODUCIBLE_FASTMATH)
    kwargs.setdefault("cache", True)
    kwargs.setdefault("nogil", True)
    return numba.njit(*args, parallel=parallel, **kwargs)


def kernel(*args, **kwargs):
    """:func:`jit` for a geometry kernel that compiled loops receive as an argument (``geometry.kernels``).

    A jitted function passed to a jitted loop types as its dispatcher, and numba's cache keys the loop on that
    type, which pickles the dispatcher's per-process random uuid: the loop would miss the cache in every new
    process (measured: a full recompile). Giving the dispatcher a stable uuid (its module and qualified name)
    keeps the cache key fixed, so a loop specialised for a geometry's kernels compiles once per machine.
    """

    def wrap(fn):
        disp = jit(**kwargs)(fn)
        try:
            disp._set_uuid(f"{fn.__module__}.{fn.__qualname__}")
        except (AttributeError, AssertionError):  # another numba: a cold cache per process, still correct
            pass
        return disp

    return wrap(args[0]) if args and callable(args[0]) else wrap
