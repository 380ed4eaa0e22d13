"""Benchmark: dry 2D active Brownian particles with WCA repulsion in a periodic box (the steric kind), the particle
side of motility-induced phase separation. Particle-steps per second at N = 10^4 and 10^5 against, in the same run,
(i) the ideal kind's compiled path at the same N (ideal ABPs, no WCA, one realization of N particles) and the steric
kind without WCA (the ideal path in the box), (ii) a numpy + scipy cKDTree(boxsize=...) baseline (same physics).
Target (issue 16): >= 2e7 particle-steps/s at N = 10^5 on 2 cores.

Parameters: b = 1, mu_T = 1 (eta = 1/(6 pi)), kT = 1, WCA eps = kT, r_min = 2b, v0 = 50 (Pe = 3 v0/(2b D_R) = 100),
dt = 2e-4 (v0 dt = 0.01 b; mu_T WCA.stiffness dt = 0.024), area fraction N pi b^2/L^2 = 0.55. Two configurations:
"homogeneous" (a square lattice, shuffled, after 200 steps) and "clustered" (half of the particles in a hexagonal
slab of spacing 1.8 b, as in a MIPS state, the rest spread over the remaining area). Skins 0 (cell list rebuilt
every step), 0.4, 0.8 (default: 0.4 r_min), 1.2; particles kept in cell order inside the kernel or not.

Timings on a shared machine are noisy: every number is the best of several repeats, and the load average is
printed before and after.

Run: python bench/bench_steric.py [--quick] [--cold]   (--cold: the first call in a fresh numba cache, i.e. the
compile time, in a subprocess)
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

import _record
from particles import Unbounded
from particles import fields as F
from particles.brownian import steric
from particles.brownian.integrators import make_ideal_integrator
from particles.brownian.steric import make_steric_integrator
from particles.periodic import Periodic

B, KT, V0, DT, PHI = 1.0, 1.0, 50.0, 2e-4, 0.55
ETA = 1 / (6 * np.pi)
WCA = F.WCA(KT, 2 * B)


def box_side(n):
    return float(np.sqrt(n * np.pi * B**2 / PHI))


def configuration(n, kind, seed=0):
    """Positions (n, 3) in z = 0 and in-plane orientations of a homogeneous or a clustered state."""
    rng = np.random.default_rng(seed)
    L = box_side(n)
    if kind == "homogeneous":
        side = int(np.ceil(np.sqrt(n)))
        a = L / side
        g = np.stack(np.meshgrid(np.arange(side), np.arange(side), indexing="ij"), -1).reshape(-1, 2)[:n]
        xy = (g + 0.5) * a
    else:  # a hexagonal slab of spacing 1.8 b across the box in x, the gas on a square lattice in the rest
        a = 1.8
        nx = int(L / a)
        dy = a * np.sqrt(3) / 2
        ny = int(np.ceil(n / 2 / nx))
        ny += ny % 2  # an even number of rows: the hexagonal lattice is periodic in y across the slab
        ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        slab = np.stack([(ii + 0.5 * (jj % 2)) * (L / nx), jj * dy], -1).reshape(-1, 2)
        m = n - len(slab)
        rest = L - ny * dy - 1.8  # the height left for the gas
        side_x = int(np.ceil(np.sqrt(m * L / rest)))
        side_y = int(np.ceil(m / side_x))
        gi, gj = np.meshgrid(np.arange(side_x), np.arange(side_y), indexing="ij")
        gas = np.stack([(gi + 0.5) * (L / side_x), ny * dy + 0.9 + (gj + 0.5) * (rest / side_y)], -1).reshape(-1, 2)
        xy = np.concatenate([slab, gas[:m]])
    pos = np.zeros((n, 3))
    pos[:, :2] = xy[rng.permutation(n)]
    th = rng.uniform(0, 2 * np.pi, n)
    return pos, np.stack([np.cos(th), np.sin(th), np.zeros(n)], 1), L


def rate(step, state, n, n_steps, repeats):
    """Best particle-steps/s over repeats of n_steps steps."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        step(state, n_steps)
        best = min(best, time.perf_counter() - t0)
    return n * n_steps / best


def numpy_baseline(pos, ori, L, n_steps, seed=0):
    """Euler-Maruyama with numpy: WCA pair forces from scipy's periodic cKDTree each step, numpy normal noise."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    x = pos[:, :2].copy() % L
    th = np.arctan2(ori[:, 1], ori[:, 0])
    mu_t, mu_r = 1.0, 0.75
    st, sr = np.sqrt(2 * KT * mu_t * DT), np.sqrt(2 * KT * mu_r * DT)
    n = len(x)
    for _ in range(n_steps):
        pairs = cKDTree(x, boxsize=L).query_pairs(WCA.r_min, output_type="ndarray")
        d = x[pairs[:, 0]] - x[pairs[:, 1]]
        d -= L * np.round(d / L)
        r2 = np.einsum("ka,ka->k", d, d)
        s6 = (WCA.r_min**2 / r2) ** 3
        f = (12 * WCA.eps * (s6 * s6 - s6) / r2)[:, None] * d
        force = np.stack([np.bincount(pairs[:, 0], f[:, a], n) - np.bincount(pairs[:, 1], f[:, a], n)
                          for a in range(2)], 1)
        p = np.stack([np.cos(th), np.sin(th)], 1)
        x = (x + (V0 * p + mu_t * force) * DT + st * rng.standard_normal((n, 2))) % L
        x[x >= L] = 0.0
        th = th + sr * rng.standard_normal(n)
    return x


def cold_compile_time() -> float:
    """Seconds of the first call (2D, WCA, Verlet) in a fresh process with an empty numba cache."""
    code = ("import time, numpy as np; from particles import fields as F; from particles.periodic import Periodic; "
            "from particles.brownian.steric import make_steric_integrator as m; "
            "g = Periodic(1.0, 1/(6*np.pi), (20.0, 20.0, 3.0)); init, step = m(g, kT=1.0, dt=1e-3, v0=1.0, "
            "fields=F.WCA(1.0, 2.0), plane=(0, 0, 1)); "
            "p = np.zeros((4, 3)); p[:, 0] = [1, 4, 7, 10]; s = init(p, [[1.0, 0, 0]] * 4); "
            "t = time.perf_counter(); step(s, 1); print(time.perf_counter() - t)")
    with tempfile.TemporaryDirectory() as cache:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                             env={**os.environ, "NUMBA_CACHE_DIR": cache})
    return float(out.stdout.split()[-1])


def main(quick: bool, cold: bool):
    load_before = _record.load_average()
    figures = {}
    print(f"numba threads: {numba.get_num_threads()}, threading layer after the first run below; load average "
          f"{os.getloadavg()}")
    if cold:
        figures["cold_first_call_s"] = cold_compile_time()
        print(f"first call in a fresh numba cache (compile): {figures['cold_first_call_s']:.1f} s")
    plane = (0.0, 0.0, 1.0)
    sizes = (10_000,) if quick else (10_000, 100_000)
    for n in sizes:
        steps = 100 if n <= 10_000 else 20
        repeats = 3 if quick else 5
        for kind in ("homogeneous", "clustered"):
            pos, ori, L = configuration(n, kind)
            geo = Periodic(radius=B, viscosity=ETA, box=(L, L, 3.0))
            results = {}
            for skin in (0.0, 0.4, 0.8, 1.2):
                for sort in ((True, False) if skin == 0.8 else (True,)):
                    steric._SORT_CELLS = sort
                    init, step = make_steric_integrator(geo, kT=KT, dt=DT, v0=V0, fields=WCA, plane=plane, skin=skin)
                    st = init(pos, ori, seed=1)
                    t0 = time.perf_counter()
                    step(st, 1)
                    first = time.perf_counter() - t0
                    if kind == "homogeneous":
                        step(st, 200 if n <= 10_000 else 50)  # leave the lattice
                    results[(skin, sort)] = rate(step, st, n, steps, repeats)
                    if skin == 0.4 and sort:
                        print(f"N = {n}, {kind}: first call {first:.2f} s (compile or cache load), threading layer "
                              f"{numba.threading_layer()}")
            steric._SORT_CELLS = True
            # the ideal paths at the same N: the steric kind without WCA (parallel over particles) and the ideal kind
            init, step = make_steric_integrator(geo, kT=KT, dt=DT, v0=V0, plane=plane)
            free = rate(step, init(pos, ori, seed=1), n, steps, repeats)
            init, step = make_ideal_integrator(Unbounded(radius=B, viscosity=ETA), kT=KT, dt=DT, v0=V0, plane=plane)
            st = init(pos, ori, seed=1)
            step(st, 1)
            ideal = rate(step, st, n, steps, repeats)
            nb = 3 if n <= 10_000 else 2
            t0 = time.perf_counter()
            numpy_baseline(pos, ori, L, nb)
            base = n * nb / (time.perf_counter() - t0)
            best = results[(0.8, True)]
            figures[f"N{n}_{kind}"] = {"steric": {f"skin {s:g}{'' if srt else ' unsorted'}": r
                                                  for (s, srt), r in results.items()},
                                       "steric_without_wca": free, "ideal_kind": ideal, "numpy_baseline": base,
                                       "over_baseline": best / base, "over_ideal_kind": best / ideal}
            print(f"N = {n}, {kind}: steric (WCA) particle-steps/s: " + ", ".join(
                f"skin {s:g}{'' if srt else ' unsorted'} {r:.3g}" for (s, srt), r in results.items()))
            print(f"    ideal paths: steric kind without WCA {free:.3g}/s, ideal kind (one realization of N) "
                  f"{ideal:.3g}/s; numpy cKDTree baseline {base:.3g}/s; WCA default skin / baseline "
                  f"{best / base:.0f}x, / ideal kind {best / ideal:.2f}x; target 2e7 at N = 1e5: "
                  f"{'reached' if best >= 2e7 else 'not reached'}" + ("" if n == 100_000 else " (N = 1e4 here)"))
    print(f"load average after: {os.getloadavg()}")
    _record.record(__file__, figures, load_before)


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="N = 10^4 only, fewer repeats")
    ap.add_argument("--cold", action="store_true", help="also time the first call in a fresh numba cache")
    args = ap.parse_args()
    main(args.quick, args.cold)
