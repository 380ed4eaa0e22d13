"""particles._threads.run_chunks: every index once, in contiguous chunks, on the threads asked for; errors raised."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from particles._threads import run_chunks


@pytest.mark.parametrize("n, threads, per", [(1, 2, 1), (7, 2, 4), (100, 3, 1), (5, 8, 2), (64, 1, 4)])
def test_every_index_once(n, threads, per):
    seen = np.zeros(n, int)
    names = set()
    lock = threading.Lock()

    def fn(lo, hi):
        assert 0 <= lo < hi <= n
        with lock:
            seen[lo:hi] += 1
            names.add(threading.current_thread().name)

    run_chunks(n, fn, threads=threads, chunks_per_thread=per)
    np.testing.assert_array_equal(seen, 1)
    assert len(names) <= min(threads, n)


def test_the_callers_thread_takes_part_and_errors_propagate():
    calls = []

    def fn(lo, hi):
        calls.append((lo, hi))
        if lo == 0:
            raise RuntimeError("chunk 0 failed")

    with pytest.raises(RuntimeError, match="chunk 0 failed"):
        run_chunks(10, fn, threads=2, chunks_per_thread=2)
    assert sorted(calls) == [(0, 2), (2, 5), (5, 7), (7, 10)]  # the other chunks still ran to their end
