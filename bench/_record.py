"""Shared bookkeeping of the benchmarks: timings, measured floors, and a JSON record of every run.

* :func:`timings` / :func:`summary`: repeated wall-clock timings reported as min and median (the min is the
  figure least disturbed by a shared machine, the median says how noisy the run was);
* :func:`dram_bandwidth`: STREAM-style copy bandwidth, bytes read + written per second, of arrays far larger
  than the last-level cache (256 MB each: L3 is 32 MB here), one pass, the numba threads the code uses;
  :func:`dram_floor` turns a byte count into the time of one pass at that bandwidth (the "DRAM one-pass floor":
  e.g. 2 x state bytes for a right-hand side that reads the state once and writes its rate once);
* :func:`fft_workers_floor`: the time of real FFTs of a shape with a given number of scipy workers;
* :func:`record`: appends one run (date, git revision, load average before and after, threads, CPU, the
  figures) to ``bench/records/<benchmark>.json`` beside the benchmark (``SMOLU_BENCH_RECORDS`` elsewhere), so
  runs can be compared.

Rates are only comparable between runs through ratios measured in the same run; the load average says how
shared the machine was.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import subprocess
import time
from pathlib import Path

import numba
import numpy as np
from numba import prange

#: where the records go; ``SMOLU_BENCH_RECORDS`` overrides it (e.g. for a smoke run that should leave no record)
RECORDS = Path(os.environ.get("SMOLU_BENCH_RECORDS", Path(__file__).resolve().parent / "records"))


def load_average() -> list[float]:
    """The 1, 5 and 15 minute load averages."""
    return [round(x, 2) for x in os.getloadavg()]


def timings(fn, repeats: int = 10, warmup: int = 1) -> list[float]:
    """Wall-clock seconds of ``repeats`` calls of ``fn()`` after ``warmup`` untimed calls."""
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return out


def summary(ts) -> dict:
    """``{"min": ..., "median": ..., "n": ...}`` of a list of timings (seconds)."""
    return {"min": min(ts), "median": statistics.median(ts), "n": len(ts)}


def interleaved(fns: dict, repeats: int = 10, warmup: int = 1, block: int = 1, settle: float = 0.0) -> dict:
    """Timings of several callables taken alternately (A B C A B C ..., or with ``block`` = 2 A A B B C C ...),
    so a change of machine load hits all of them alike: ``{name: [seconds, ...]}`` (``repeats * block`` each).
    Where the callables run on different thread pools, use ``settle`` (seconds of sleep before each block):
    numba's OpenMP workers keep spinning for milliseconds after a ``prange`` loop, and a kernel on other threads
    started then runs slower (by up to 1.5x, measured), an artefact of the timing loop. After the sleep they are
    asleep; one unrecorded call then wakes the callable's own threads (and the clock of a core that slept), and
    the ``block`` calls after it are recorded."""
    for fn in fns.values():
        for _ in range(warmup):
            fn()
    out = {k: [] for k in fns}
    for _ in range(repeats):
        for k, fn in fns.items():
            if settle > 0:
                time.sleep(settle)
                fn()
            for _ in range(block):
                t0 = time.perf_counter()
                fn()
                out[k].append(time.perf_counter() - t0)
    return out


@numba.njit(parallel=True, cache=True)
def _copy(src, dst, nb):
    n = src.size
    chunk = (n + nb - 1) // nb
    for t in prange(nb):
        lo = t * chunk
        hi = min(n, lo + chunk)
        for i in range(lo, hi):
            dst[i] = src[i]


def dram_bandwidth(nbytes: int = 256 * 2**20, repeats: int = 5) -> float:
    """Copy bandwidth (bytes read + bytes written per second, as STREAM's Copy counts them) of two arrays of
    ``nbytes`` each, far out of cache, with numba's threads; the best of ``repeats`` passes."""
    n = nbytes // 8
    src = np.random.default_rng(0).random(n)
    dst = np.empty_like(src)
    ts = timings(lambda: _copy(src, dst, numba.get_num_threads()), repeats=repeats, warmup=1)
    return 2 * nbytes / min(ts)


def dram_floor(bytes_moved: float, bandwidth: float) -> float:
    """Seconds to move ``bytes_moved`` bytes at ``bandwidth`` (bytes/s)."""
    return bytes_moved / bandwidth


def fft_workers_floor(shape, workers: int, axes=None, repeats: int = 5) -> float:
    """Minimum seconds of one forward and one inverse real FFT (``scipy.fft.rfftn``/``irfftn``) of a float64
    array of ``shape`` over ``axes`` with ``workers`` threads."""
    import scipy.fft as sfft

    a = np.random.default_rng(0).random(shape)
    axes = tuple(range(len(shape))) if axes is None else tuple(axes)

    def go():
        sfft.irfftn(sfft.rfftn(a, axes=axes, workers=workers), s=[shape[i] for i in axes], axes=axes,
                    workers=workers)

    return min(timings(go, repeats=repeats, warmup=1))


def _git_revision() -> str | None:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).resolve().parent, timeout=10).stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def _cpu() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def record(bench_file: str, figures: dict, load_before=None) -> Path:
    """Append one run of the benchmark ``bench_file`` (pass ``__file__``) with its ``figures`` (a JSON-able
    dict) to ``bench/records/<stem>.json`` and return that path. ``load_before``: the load average taken at the
    start of the run (:func:`load_average`); the load after is taken here."""
    RECORDS.mkdir(parents=True, exist_ok=True)
    path = RECORDS / (Path(bench_file).stem + ".json")
    runs = json.loads(path.read_text()) if path.exists() else []
    runs.append({"date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "revision": _git_revision(),
                 "load_before": load_before, "load_after": load_average(), "numba_threads": numba.get_num_threads(),
                 "cores": os.cpu_count(), "cpu": _cpu(), "python": platform.python_version(),
                 "numba": numba.__version__, "numpy": np.__version__, "figures": figures})
    path.write_text(json.dumps(runs, indent=1, default=float) + "\n")
    print(f"recorded in {path} (load average {runs[-1]['load_after']})")
    return path
