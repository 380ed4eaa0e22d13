"""Benchmark: the spherical-harmonic 3D ABP equation (smolu.models.harmonic3d).

1. Compiled right-hand side at 32^3 cells for L = 2, 4, 6 (9, 25, 49 coefficient fields), upwind and central,
   against a one-pass memory-traffic floor (a parallel loop that reads the state once and writes the result
   once) and against the sparse matrix-vector product of the same operator (the numpy reference).
2. Iterative steady state (GMRES preconditioned by the exact diffusion + angular inverse) of the active
   trap of the tests: iterations and time for 16^3 .. 32^3 cells (the count should hardly grow with the grid).

Same run, same threads. On a shared machine pin BLAS to one thread (OPENBLAS_NUM_THREADS=1): GMRES's
vector operations otherwise wait on busy cores. Run: python bench/bench_harmonic3d.py
"""

from __future__ import annotations

import time
import warnings

import numba
import numpy as np
from numba import prange

import particles
import particles.fields as F
from smolu.models.harmonic3d import _PARALLEL_MIN_SIZE, ABPHarmonic3D, make_grid, make_state

FIELDS = F.HarmonicTraps(0.75) + F.BottomHeavy(1.0) + F.ConstantTorque((0.0, 0.0, 0.5))


@numba.njit(parallel=True, cache=True)
def _floor_parallel(c, out):
    n, nx, ny, nz = c.shape
    for i in prange(nx):
        for r in range(n):
            for j in range(ny):
                for k in range(nz):
                    out[r, i, j, k] = 1.0001 * c[r, i, j, k]


@numba.njit(cache=True)
def _floor_serial(c, out):
    n, nx, ny, nz = c.shape
    for r in range(n):
        for i in range(nx):
            for j in range(ny):
                for k in range(nz):
                    out[r, i, j, k] = 1.0001 * c[r, i, j, k]


def _floor(c, out):  # threaded exactly when the compiled right-hand side is
    (_floor_parallel if c.size >= _PARALLEL_MIN_SIZE else _floor_serial)(c, out)


def best(fn, reps=10):
    fn()
    t = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return min(t)


def main():
    warnings.simplefilter("ignore")
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    print(f"numba threads {numba.get_num_threads()} (kernels threaded from {_PARALLEL_MIN_SIZE} unknowns)")
    grid = make_grid(((-8, 8),) * 3, (32, 32, 32))
    for L in (2, 4, 6):
        for scheme in ("upwind", "central"):
            eq = ABPHarmonic3D(fluid, L=L, kT=1.0, v0=2.0, fields=FIELDS,
                               scheme=scheme)
            state = make_state(grid, L, np.random.default_rng(0).uniform(size=((L + 1) ** 2,) + grid.shape))
            t0 = time.perf_counter()
            rhs = eq.make_evolution_rate(state)
            rhs(state.data)
            first = time.perf_counter() - t0
            t_rhs = best(lambda: rhs(state.data))
            out = np.empty_like(state.data)
            t_floor = best(lambda: _floor(state.data, out))
            m = eq.matrix(grid)
            v = state.data.ravel()
            t_sparse = best(lambda: m @ v, reps=3)
            print(f"L = {L} ({(L + 1) ** 2:2d} fields) {scheme:>7}: compiled {t_rhs * 1e3:7.2f} ms = "
                  f"{t_rhs / t_floor:5.1f}x the memory floor ({t_floor * 1e3:5.2f} ms); sparse matvec "
                  f"{t_sparse * 1e3:7.1f} ms ({t_sparse / t_rhs:.1f}x compiled, {m.nnz / 1e6:.0f}M nonzeros); "
                  f"first call {first:.1f} s", flush=True)
    eq = ABPHarmonic3D(fluid, L=2, kT=1.0, v0=4.0, fields=F.HarmonicTraps(0.75), scheme="central")
    for n in (16, 24, 32):
        g = make_grid(((-10.58, 10.58),) * 3, (n,) * 3)
        t0 = time.perf_counter()
        eq.steady_state(g, method="iterative")
        print(f"steady state, trap, L = 2, {n}^3 cells ({9 * n**3} unknowns): {eq.solver_info['iterations']} GMRES iterations, "
              f"{time.perf_counter() - t0:.2f} s", flush=True)


if __name__ == "__main__":
    main()
