"""Benchmark: the spherical-harmonic 3D ABP equation (smolu.models.harmonic3d).

1. Compiled right-hand side at 32^3 cells for L = 2, 4, 6 (9, 25, 49 coefficient fields), upwind and central,
   a trap + bottom heaviness + constant torque, timed alternately (``_record.interleaved``, min and median)
   with the baseline a user would otherwise write, the sparse matrix-vector product of the same operator:
   scipy's CSR ``m @ v`` (allocates its result) and, with a preallocated result, scipy's own
   ``_sparsetools.csr_matvec`` (which accumulates, ``y += A x``, so the timing includes zeroing y).
   Beside them: the DRAM one-pass floor ``(state bytes read + rate bytes written) / bandwidth``
   (``_record.dram_bandwidth()``, copy bandwidth out of cache, measured in the same run, numba's threads) and
   the kernel's arithmetic: multiply-adds per cell from the nonzeros it applies (angular part, per-face x and
   y matrices, the union pattern along z, both sides of each face) against the sparse operator's nonzeros.
2. Iterative steady state (GMRES preconditioned by the exact diffusion + angular inverse) of the active
   trap of the tests: iterations and time for 16^3 .. 32^3 cells (the count should hardly grow with the grid).

On a shared machine pin BLAS to one thread (OPENBLAS_NUM_THREADS=1): GMRES's vector operations otherwise wait
on busy cores. Run: python bench/bench_harmonic3d.py
"""

from __future__ import annotations

import time
import warnings

import _record
import numba
import numpy as np
from scipy.sparse import _sparsetools

import particles
import particles.fields as F
from smolu.models.harmonic3d import _PARALLEL_MIN_SIZE, ABPHarmonic3D, make_grid, make_state

FIELDS = F.HarmonicTraps(0.75) + F.BottomHeavy(1.0) + F.ConstantTorque((0.0, 0.0, 0.5))


def kernel_madds_per_cell(eq, grid) -> float:
    """Multiply-adds per cell the compiled kernel performs (its packed operands): angular nonzeros, the x and
    y face matrices (both sides, averaged over the faces, one face per cell and axis), the z union pattern
    (both sides)."""
    b, _, _, xptr, _, _, yptr, _, _, zptr, _, _ = eq._kernel_args(grid)
    per_face = lambda ptr: float(np.mean(ptr[:-1, -1] - ptr[:-1, 0]))  # noqa: E731  (faces 0..n-1: one per cell)
    return float(b[0, -1]) + per_face(xptr) + per_face(yptr) + 2.0 * float(zptr[-1])


def main():
    warnings.simplefilter("ignore")
    load_before = _record.load_average()
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    threads = numba.get_num_threads()
    bw = _record.dram_bandwidth()
    print(f"numba threads {threads} (kernels threaded from {_PARALLEL_MIN_SIZE} unknowns); DRAM copy bandwidth "
          f"{bw / 1e9:.1f} GB/s (read + write); load average {load_before}", flush=True)
    grid = make_grid(((-8, 8),) * 3, (32, 32, 32))
    ncell = int(np.prod(grid.shape))
    figures = {"dram_bandwidth_GBps": bw / 1e9, "rhs": []}
    for L in (2, 4, 6):
        for scheme in ("upwind", "central"):
            eq = ABPHarmonic3D(fluid, L=L, kT=1.0, v0=2.0, fields=FIELDS, scheme=scheme)
            n = (L + 1) ** 2
            state = make_state(grid, L, np.random.default_rng(0).uniform(size=(n,) + grid.shape))
            data = state.data
            t0 = time.perf_counter()
            rhs = eq.make_evolution_rate(state)
            r = rhs(data)
            first = time.perf_counter() - t0
            m = eq.matrix(grid).tocsr()
            v = np.ascontiguousarray(data).ravel()
            y = np.empty_like(v)
            err = float(np.abs(r.ravel() - m @ v).max() / np.abs(m @ v).max())

            def matvec_prealloc():
                y.fill(0.0)
                _sparsetools.csr_matvec(m.shape[0], m.shape[1], m.indptr, m.indices, m.data, v, y)

            ts = _record.interleaved({"kernel": lambda: rhs(data), "scipy_csr": lambda: m @ v,
                                      "scipy_csr_matvec_prealloc": matvec_prealloc}, repeats=7 if L < 6 else 5)
            s = {k: _record.summary(x) for k, x in ts.items()}
            floor = _record.dram_floor(2 * 8 * n * ncell, bw)  # state read once, rate written once
            madds = kernel_madds_per_cell(eq, grid)
            sp_madds = m.nnz / ncell
            tk = s["kernel"]["min"]
            row = {"L": L, "fields": n, "scheme": scheme, "first_call_s": first, "max_rel_diff_vs_sparse": err,
                   "dram_floor_s": floor, "kernel_madds_per_cell": madds, "sparse_nnz_per_cell": sp_madds,
                   "kernel_gflops": 2 * madds * ncell / tk / 1e9,
                   "speedup_vs_csr_min": s["scipy_csr"]["min"] / tk,
                   "speedup_vs_csr_median": s["scipy_csr"]["median"] / s["kernel"]["median"],
                   "speedup_vs_csr_prealloc_min": s["scipy_csr_matvec_prealloc"]["min"] / tk, **s}
            figures["rhs"].append(row)
            print(f"L = {L} ({n:2d} fields) {scheme:>7}: kernel {tk * 1e3:6.2f} ms (median "
                  f"{s['kernel']['median'] * 1e3:6.2f}) = {tk / floor:4.1f}x the DRAM floor ({floor * 1e3:.2f} ms); "
                  f"scipy CSR @ {s['scipy_csr']['min'] * 1e3:6.1f} ms (median {s['scipy_csr']['median'] * 1e3:6.1f}), "
                  f"preallocated csr_matvec {s['scipy_csr_matvec_prealloc']['min'] * 1e3:6.1f} ms: "
                  f"{row['speedup_vs_csr_min']:.1f}x / {row['speedup_vs_csr_prealloc_min']:.1f}x faster (min), "
                  f"{row['speedup_vs_csr_median']:.1f}x (median); kernel {madds:.0f} multiply-adds/cell "
                  f"({row['kernel_gflops']:.1f} GFlop/s) vs {sp_madds:.0f} sparse nonzeros/cell; "
                  f"max diff {err:.1e}; first call {first:.1f} s", flush=True)
    eq = ABPHarmonic3D(fluid, L=2, kT=1.0, v0=4.0, fields=F.HarmonicTraps(0.75), scheme="central")
    figures["steady_state"] = []
    for n in (16, 24, 32):
        g = make_grid(((-10.58, 10.58),) * 3, (n,) * 3)
        t0 = time.perf_counter()
        eq.steady_state(g, method="iterative")
        dt = time.perf_counter() - t0
        figures["steady_state"].append({"cells": n**3, "iterations": eq.solver_info["iterations"], "seconds": dt})
        print(f"steady state, trap, L = 2, {n}^3 cells ({9 * n**3} unknowns): {eq.solver_info['iterations']} "
              f"GMRES iterations, {dt:.2f} s", flush=True)
    _record.record(__file__, figures, load_before)


if __name__ == "__main__":
    main()
