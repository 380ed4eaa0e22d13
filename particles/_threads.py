"""Compiled work split over numba's thread count by plain Python threads.

A compiled serial kernel over a range of rows releases the GIL (``nogil=True`` in :func:`particles._jit.jit`), so
Python threads run chunks of it in parallel. This replaces numba's ``prange`` where the first compile matters: a
parfor roughly triples a kernel's compile time and is paid for every specialisation (measured in issue 17: the
abp2d right-hand side 2-3 s serial against 6-8 s parallel; the unbounded pair sums 1.0 s against 1.2-1.6 s for a
trivial loop). Every row is computed by the same compiled code whatever the split, so a kernel whose rows are
independent gives the same bits with any thread count.

One pool of worker threads serves every caller (created on first use, resized when ``numba.get_num_threads()``
changes); the calling thread takes chunks too. Chunks are handed out from a shared counter, so a core that is busy
with other work takes fewer.
"""

from __future__ import annotations

import threading
from concurrent.futures import ThreadPoolExecutor

import numba

__all__ = ["run_chunks"]

_POOL: dict = {"executor": None, "workers": 0}
_LOCK = threading.Lock()


def _executor(workers: int) -> ThreadPoolExecutor:
    with _LOCK:
        if _POOL["workers"] < workers:
            old = _POOL["executor"]
            _POOL["executor"] = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="smolu-rows")
            _POOL["workers"] = workers
            if old is not None:
                old.shutdown(wait=False)
        return _POOL["executor"]


def run_chunks(n: int, fn, *, threads: int | None = None, chunks_per_thread: int = 1) -> None:
    """Call ``fn(lo, hi)`` over ``[0, n)`` in contiguous chunks on ``threads`` threads (``numba.get_num_threads()``
    by default, at most ``n``), the caller's thread among them; ``chunks_per_thread`` chunks per thread (more
    balance the load of a shared machine). Exceptions of ``fn`` are raised here after every chunk has ended."""
    nt = numba.get_num_threads() if threads is None else int(threads)
    nt = max(1, min(nt, n))
    if nt == 1:
        fn(0, n)
        return
    chunks = min(n, nt * max(1, int(chunks_per_thread)))
    bounds = [n * k // chunks for k in range(chunks + 1)]
    todo = iter(range(chunks))
    take = threading.Lock()

    def work():
        while True:
            with take:
                k = next(todo, None)
            if k is None:
                return
            fn(bounds[k], bounds[k + 1])

    futures = [_executor(nt - 1).submit(work) for _ in range(nt - 1)]
    error = None
    try:
        work()
    except BaseException as exc:  # noqa: BLE001  (the workers must finish before the arrays go away)
        error = exc
    for f in futures:
        exc = f.exception()
        error = error or exc
    if error is not None:
        raise error
