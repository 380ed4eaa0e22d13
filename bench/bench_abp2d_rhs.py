"""Benchmark: right-hand side of the 2D ABP Smoluchowski equation (smolu.models.abp2d) at 64^3 and
128 x 128 x 64 cells: the fused numba finite-volume kernel against (a) the same equation composed from
stock py-pde operators (d_dx, d_dy, d_dz, d2_dx2, d2_dy2, d2_dz2 with numba backends, central
differences; a cost reference, boundary handling not identical) and (b) a one-pass memory-traffic
floor (a parallel loop that reads the state once and writes the result once). Same run, same threads.

Run: python bench/bench_abp2d_rhs.py
"""

from __future__ import annotations

import time

import numba
import numpy as np
import pde
from numba import prange

import particles
import particles.fields as F
from smolu.models.abp2d import ABP2D, make_grid


@numba.njit(parallel=True, cache=True)
def _floor(c, out):
    nx, ny, nt = c.shape
    for i in prange(nx):
        for j in range(ny):
            for k in range(nt):
                out[i, j, k] = 1.0001 * c[i, j, k]


def best(fn, reps=20):
    fn()
    t = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return min(t)


def main():
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    eq = ABP2D(fluid, kT=1.0, v0=2.0, fields=F.HarmonicTraps(0.75))
    print(f"numba threads {numba.get_num_threads()}")
    for shape in ((64, 64, 64), (128, 128, 64)):
        grid = make_grid((-8, 8), (-8, 8), shape)
        rng = np.random.default_rng(0)
        state = pde.ScalarField(grid, rng.uniform(size=shape))
        t0 = time.perf_counter()
        rhs = eq.make_evolution_rate(state, backend=None)
        rhs(state.data, 0.0)
        compile_ours = time.perf_counter() - t0
        t_ours = best(lambda: rhs(state.data, 0.0))
        # stock py-pde composition
        t0 = time.perf_counter()
        ops = {name: grid.make_operator(name, bc="auto_periodic_neumann", backend="numba")
               for name in ("d_dx", "d_dy", "d_dz", "d2_dx2", "d2_dy2", "d2_dz2")}
        x, y, th = np.meshgrid(*grid.axes_coords, indexing="ij")
        ux = 2.0 * np.cos(th) - fluid.mu_t * 0.75 * x
        uy = 2.0 * np.sin(th) - fluid.mu_t * 0.75 * y

        def stock(c=state.data):
            return (-ops["d_dx"](ux * c) - ops["d_dy"](uy * c) + eq.D_t * (ops["d2_dx2"](c) + ops["d2_dy2"](c))
                    + eq.D_r * ops["d2_dz2"](c))

        stock()
        compile_stock = time.perf_counter() - t0
        t_stock = best(stock)
        out = np.empty_like(state.data)
        t_floor = best(lambda: _floor(state.data, out))
        print(f"{'x'.join(map(str, shape)):>11}: fused {t_ours * 1e3:7.2f} ms, stock py-pde {t_stock * 1e3:7.2f} ms "
              f"({t_stock / t_ours:.1f}x slower), memory floor {t_floor * 1e3:6.2f} ms (fused = {t_ours / t_floor:.1f}x floor); "
              f"first call: fused {compile_ours:.1f} s, stock {compile_stock:.1f} s", flush=True)


if __name__ == "__main__":
    main()
