"""Benchmark: right-hand side of the 2D ABP Smoluchowski equation (smolu.models.abp2d) at 64^3 and
128 x 128 x 64 cells (ABP in a harmonic trap, upwind finite volumes, no-flux walls in x and y).

Printed for every size, all timed alternately in one run: 50 ms of sleep, one unrecorded call, two recorded
calls of each (``_record.interleaved``, ``block=2, settle=0.05``: ours runs on Python threads, the others on
OpenMP's, whose workers spin for milliseconds after their loops and slowed ours by up to 1.5x right after
them), min and median:

* **ours**: ``ABP2D.make_evolution_rate(state, backend=None)(data, t)``, the fused kernel of
  :mod:`smolu.numerics._abp2d_kernel` (x planes shared by ``numba.get_num_threads()`` threads), ns per cell;
* the **DRAM one-pass floor**: 2 x state bytes (read the state once, write the rate once) at the copy bandwidth
  of two 256 MB arrays measured out of cache in this run with the same numba threads (``_record.dram_bandwidth``),
  and the ratio ours / floor. The state of 128 x 128 x 64 (8.4 MB) and its rate fit the 32 MB L3 together, so a
  kernel that reads and writes it at cache speed can come out below this floor;
* **before**: the kernel of smolu before issue 17 (a frozen copy below, for this comparison only), same inputs,
  checked to give the same bits;
* the **py-pde baseline**, the fairest a user would otherwise write: py-pde's documented custom-PDE pattern
  (a ``PDEBase`` whose ``make_evolution_rate`` returns one function compiled with py-pde's numba ``jit``, its
  defaults: parallel, py-pde's fastmath flags) for the *same* discretisation, upwind finite volumes with the
  same no-flux walls, written the direct way (precomputed face velocities on every face, six face fluxes per
  cell, walls and the theta wrap by index tests); checked to agree with ours to round-off before timing. (The
  stock py-pde operator composition of the earlier version of this benchmark, central differences with Neumann
  conditions, was a different equation and is gone; so is its in-cache "memory floor".)

And the **first call** with an empty numba cache (a subprocess, fresh ``NUMBA_CACHE_DIR``: import, build
ABP2D, first ``rhs(data, 0.0)``; ours, then the kernel before issue 17 the same way), and the first py-pde
``solve(..., backend="numba")`` after it (py-pde compiles its stepper and our closure in every process: its
closures capture arrays, numba cannot cache them). Recorded in ``bench/records/bench_abp2d_rhs.json``.

Run: python bench/bench_abp2d_rhs.py
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numba
import numpy as np
import pde
from numba import prange
from numba.extending import overload
from pde.backends.numba.utils import jit as pde_jit

import _record
import particles
import particles.fields as F
from particles._jit import jit
from smolu.models.abp2d import ABP2D, make_grid

SHAPES = ((64, 64, 64), (128, 128, 64))
HERE = Path(__file__).resolve().parent


# ---------------------------------------------------------------- the kernel before issue 17 (comparison only)
@jit(inline="always")
def _flux(u, cl, cr, d, h, central):
    if central:
        a = 0.5 * u * (cl + cr)
    else:
        a = max(u, 0.0) * cl + min(u, 0.0) * cr
    return a - d * (cr - cl) / h


def _cell_part(b, i, j):
    """``b[i, j]`` of a 2D pair field, 0 for a 3D one."""


def _theta_part(b, i, j, k):
    """0 for a 2D pair field, ``b[i, j, k]`` for a 3D one."""


@overload(_cell_part, inline="always")
def _cell_part_impl(b, i, j):
    if b.ndim == 2:
        return lambda b, i, j: b[i, j]
    return lambda b, i, j: 0.0


@overload(_theta_part, inline="always")
def _theta_part_impl(b, i, j, k):
    if b.ndim == 2:
        return lambda b, i, j, k: 0.0
    return lambda b, i, j, k: b[i, j, k]


@jit(parallel=True)
def before_kernel(c, ax, ay, ex, ey, ut, sx, sy, bx, by, bw, dt_, dr_, hx, hy, ht, px, py, central, out):
    nx, ny, nt = c.shape
    for i in prange(nx):
        il = i - 1 if i > 0 else nx - 1
        ir = i + 1 if i < nx - 1 else 0
        wl = 1.0 if (i > 0 or px) else 0.0
        wr = 1.0 if (i < nx - 1 or px) else 0.0
        ylow = np.empty(nt)
        j0 = ny - 1
        v0 = 1.0 if py else 0.0
        for k in range(nt):
            u = sy[i, 0] * ey[k] + ay[i, 0] + _cell_part(by, i, 0) + _theta_part(by, i, 0, k)
            ylow[k] = v0 * _flux(u, c[i, j0, k], c[i, 0, k], dt_, hy, central)
        for j in range(ny):
            jr = j + 1 if j < ny - 1 else 0
            vr = 1.0 if (j < ny - 1 or py) else 0.0
            sxl, sxr = sx[i, j], sx[i + 1, j]
            uxl, uxr = ax[i, j] + _cell_part(bx, i, j), ax[i + 1, j] + _cell_part(bx, i + 1, j)
            syr, uyr = sy[i, j + 1], ay[i, j + 1] + _cell_part(by, i, j + 1)
            w = _cell_part(bw, i, j)
            tlow = _flux(ut[i, j, 0] + w + _theta_part(bw, i, j, 0), c[i, j, nt - 1], c[i, j, 0], dr_, ht, central)
            for k in range(nt):
                kr = k + 1 if k < nt - 1 else 0
                ci = c[i, j, k]
                fxr = wr * _flux(sxr * ex[k] + uxr + _theta_part(bx, i + 1, j, k), ci, c[ir, j, k], dt_, hx, central)
                fxl = wl * _flux(sxl * ex[k] + uxl + _theta_part(bx, i, j, k), c[il, j, k], ci, dt_, hx, central)
                fyr = vr * _flux(syr * ey[k] + uyr + _theta_part(by, i, j + 1, k), ci, c[i, jr, k], dt_, hy, central)
                ftr = _flux(ut[i, j, k + 1] + w + _theta_part(bw, i, j, kr), ci, c[i, j, kr], dr_, ht, central)
                out[i, j, k] = -(fxr - fxl) / hx - (fyr - ylow[k]) / hy - (ftr - tlow) / ht
                ylow[k] = fyr
                tlow = ftr


def before_rhs(eq, grid):
    """``rhs(data, t)`` of the kernel before issue 17 with the same face data."""
    _, (hx, hy, ht), (px, py), parts = eq._data(grid)
    a = (*parts, *eq.pair_fields(None, grid), eq.D_t, eq.D_r, hx, hy, ht, px, py, eq.scheme == "central")

    def rhs(data, t=0.0):
        out = np.empty_like(data)
        before_kernel(data, *a, out)
        return out

    return rhs


# ---------------------------------------------------------------- py-pde baseline (the same equation)
def _user_fv(c, ux, uy, ut, d_t, d_r, hx, hy, ht, px, py):
    """Upwind finite volumes written the direct way: every face flux of every cell from the face velocities
    ``ux`` (nx+1, ny, nt), ``uy`` (nx, ny+1, nt), ``ut`` (nx, ny, nt+1); zero flux through walls."""
    nx, ny, nt = c.shape
    out = np.empty_like(c)
    for i in prange(nx):
        for j in range(ny):
            for k in range(nt):
                ci = c[i, j, k]
                div = 0.0
                # x faces
                if i > 0 or px:
                    cl = c[(i - 1) % nx, j, k]
                    u = ux[i, j, k]
                    div += (max(u, 0.0) * cl + min(u, 0.0) * ci - d_t * (ci - cl) / hx) / hx
                if i < nx - 1 or px:
                    cr = c[(i + 1) % nx, j, k]
                    u = ux[i + 1, j, k]
                    div -= (max(u, 0.0) * ci + min(u, 0.0) * cr - d_t * (cr - ci) / hx) / hx
                # y faces
                if j > 0 or py:
                    cl = c[i, (j - 1) % ny, k]
                    u = uy[i, j, k]
                    div += (max(u, 0.0) * cl + min(u, 0.0) * ci - d_t * (ci - cl) / hy) / hy
                if j < ny - 1 or py:
                    cr = c[i, (j + 1) % ny, k]
                    u = uy[i, j + 1, k]
                    div -= (max(u, 0.0) * ci + min(u, 0.0) * cr - d_t * (cr - ci) / hy) / hy
                # theta faces (periodic)
                cl, cr = c[i, j, (k - 1) % nt], c[i, j, (k + 1) % nt]
                u, v = ut[i, j, k], ut[i, j, k + 1]
                div += (max(u, 0.0) * cl + min(u, 0.0) * ci - d_r * (ci - cl) / ht) / ht
                div -= (max(v, 0.0) * ci + min(v, 0.0) * cr - d_r * (cr - ci) / ht) / ht
                out[i, j, k] = div
    return out


user_fv = pde_jit(parallel=True)(_user_fv)  # py-pde's jit, its defaults


class UpwindABP(pde.PDEBase):
    """py-pde's custom-PDE pattern for the same upwind finite volumes (face velocities from ABP2D)."""

    def __init__(self, eq: ABP2D, grid):
        super().__init__()
        (self.ux, self.uy, self.ut), self.h, self.periodic, _ = eq._data(grid)
        self.d_t, self.d_r = eq.D_t, eq.D_r

    def evolution_rate(self, state, t=0):
        return state.copy(data=self.make_evolution_rate(state, "numba")(state.data, t))

    def make_evolution_rate(self, state, backend="numba"):
        ux, uy, ut, d_t, d_r = self.ux, self.uy, self.ut, self.d_t, self.d_r
        (hx, hy, ht), (px, py) = self.h, self.periodic

        def pde_rhs(data, t):  # py-pde jits this closure in its steppers; timed here through user_fv directly
            return user_fv(data, ux, uy, ut, d_t, d_r, hx, hy, ht, px, py)

        return pde_rhs


# ---------------------------------------------------------------- first call with an empty cache
_COLD = textwrap.dedent("""
    import sys, time
    t0 = time.perf_counter()
    import numpy as np, pde
    import particles, particles.fields as F
    from smolu.models.abp2d import ABP2D, make_grid
    which = sys.argv[1]
    if which == "before":
        sys.path.insert(0, {here!r})
        from bench_abp2d_rhs import before_rhs
    t1 = time.perf_counter()
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    eq = ABP2D(fluid, kT=1.0, v0=2.0, fields=F.HarmonicTraps(0.75))
    grid = make_grid((-8, 8), (-8, 8), (64, 64, 64))
    state = pde.ScalarField(grid, np.random.default_rng(0).uniform(size=grid.shape))
    rhs = eq.make_evolution_rate(state, backend=None) if which == "ours" else before_rhs(eq, grid)
    rhs(state.data, 0.0)
    t2 = time.perf_counter()
    out = {{"import_s": t1 - t0, "first_rhs_s": t2 - t1, "total_s": t2 - t0}}
    if which == "ours":
        dt = 0.5 * eq.stable_dt(grid)
        t3 = time.perf_counter()
        eq.solve(state, t_range=4 * dt, dt=dt, solver="euler", backend="numba", tracker=None)
        out["first_pypde_solve_s"] = time.perf_counter() - t3
    print("RESULT", __import__("json").dumps(out))
""").format(here=str(HERE))


def cold_start(which: str) -> dict:
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        run = subprocess.run([sys.executable, "-c", _COLD, which], capture_output=True, text=True, env=env,
                             timeout=600, cwd=str(HERE))
    if run.returncode != 0:
        raise RuntimeError(f"cold-start subprocess failed:\n{run.stderr[-3000:]}")
    line = [x for x in run.stdout.splitlines() if x.startswith("RESULT ")][-1]
    return json.loads(line[len("RESULT "):])


def main():
    load_before = _record.load_average()
    threads = numba.get_num_threads()
    bw = _record.dram_bandwidth()
    print(f"numba threads {threads}, load average {load_before}, DRAM copy bandwidth {bw / 1e9:.1f} GB/s "
          f"(2 x 256 MB, out of cache)")
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    eq = ABP2D(fluid, kT=1.0, v0=2.0, fields=F.HarmonicTraps(0.75))
    figures = {"threads": threads, "dram_bandwidth_GBs": bw / 1e9, "sizes": {}}
    for shape in SHAPES:
        grid = make_grid((-8, 8), (-8, 8), shape)
        state = pde.ScalarField(grid, np.random.default_rng(0).uniform(size=shape))
        c = state.data
        ours = eq.make_evolution_rate(state, backend=None)
        before = before_rhs(eq, grid)
        base = UpwindABP(eq, grid).make_evolution_rate(state)
        r_ours, r_before, r_base = ours(c, 0.0), before(c, 0.0), base(c, 0.0)
        if not np.array_equal(r_ours.view(np.int64), r_before.view(np.int64)):
            raise AssertionError("ours and the kernel before issue 17 differ")
        base_err = float(np.abs(r_base - r_ours).max() / np.abs(r_ours).max())
        if base_err > 1e-12:
            raise AssertionError(f"the py-pde baseline disagrees with ours: {base_err:.3g}")
        ts = _record.interleaved({"ours": lambda: ours(c, 0.0), "before": lambda: before(c, 0.0),
                                  "pypde_baseline": lambda: base(c, 0.0)}, repeats=8, warmup=2,
                                 block=2, settle=0.05)  # ours on Python threads, the others on OpenMP's
        s = {k: _record.summary(v) for k, v in ts.items()}
        floor = _record.dram_floor(2 * c.nbytes, bw)
        n = c.size
        name = "x".join(map(str, shape))
        print(f"{name:>11}: ours {s['ours']['min'] * 1e3:6.2f} ms (median {s['ours']['median'] * 1e3:6.2f}), "
              f"{s['ours']['min'] / n * 1e9:.2f} ns/cell; DRAM floor {floor * 1e3:.2f} ms -> ours = "
              f"{s['ours']['min'] / floor:.2f} x floor")
        print(f"{'':>11}  before issue 17 {s['before']['min'] * 1e3:6.2f} ms (median "
              f"{s['before']['median'] * 1e3:6.2f}, {s['before']['min'] / n * 1e9:.2f} ns/cell, same bits) = "
              f"{s['before']['min'] / s['ours']['min']:.2f} x ours; py-pde baseline {s['pypde_baseline']['min'] * 1e3:6.2f} ms "
              f"(median {s['pypde_baseline']['median'] * 1e3:6.2f}, {s['pypde_baseline']['min'] / n * 1e9:.2f} ns/cell, "
              f"max rel. difference {base_err:.1e}) = {s['pypde_baseline']['min'] / s['ours']['min']:.2f} x ours",
              flush=True)
        figures["sizes"][name] = {"cells": n, "state_MB": c.nbytes / 1e6, "dram_floor_s": floor,
                                  "ours_s": s["ours"], "before_s": s["before"], "pypde_baseline_s": s["pypde_baseline"],
                                  "ours_ns_per_cell": s["ours"]["min"] / n * 1e9,
                                  "ours_over_floor": s["ours"]["min"] / floor,
                                  "before_over_ours": s["before"]["min"] / s["ours"]["min"],
                                  "baseline_over_ours": s["pypde_baseline"]["min"] / s["ours"]["min"],
                                  "baseline_max_rel_difference": base_err}
    cold = {"ours": cold_start("ours"), "before": cold_start("before")}
    print(f"first call, empty numba cache (64^3; import + build + first rhs): ours {cold['ours']['total_s']:.1f} s "
          f"(import {cold['ours']['import_s']:.1f} s, compile + first call {cold['ours']['first_rhs_s']:.1f} s), "
          f"before issue 17 {cold['before']['total_s']:.1f} s (compile + first call "
          f"{cold['before']['first_rhs_s']:.1f} s); then py-pde's first solve(backend='numba') "
          f"{cold['ours']['first_pypde_solve_s']:.1f} s (its stepper and our closure, compiled in every process)")
    figures["cold_start"] = cold
    _record.record(__file__, figures, load_before)


if __name__ == "__main__":
    main()
