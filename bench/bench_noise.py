"""Benchmark: one Brownian noise sample sqrt(2 kT dt) M^(1/2) xi of the RPY grand mobility (6N x 6N),
dense Cholesky against matrix-free Lanczos, for non-overlapping random configurations at phi ~ 0.1.

Cholesky: assemble the dense M (Unbounded.mobility_matrix), factor it (LAPACK potrf), then L xi per
sample; in Brownian dynamics M changes every step, so a step pays assembly + factorisation + one sample.
Lanczos: lanczos_sqrt on Unbounded.apply_mobility (compiled O(N^2) action), tol 1e-3 (default rule:
three successive estimates below tol); reports products M v per sample.

Run:  python bench/bench_noise.py [N ...]      (default 256 1024)
Threads: BLAS (OpenBLAS/MKL) and numba use all cores unless OMP_NUM_THREADS / NUMBA_NUM_THREADS say
otherwise; timings are the best of repeated runs (Lanczos: best over 20 xi, median printed too).
"""

from __future__ import annotations

import os
import sys
import time

import numba
import numpy as np

import particles
from particles import configurations
from particles.brownian.noise import cholesky_factor, cholesky_noise, lanczos_sqrt, mobility_operator

B, ETA, PHI, TOL = 1.0, 1.0 / 6.0, 0.1, 1e-3


def random_sequential(n, phi=PHI, seed=0, b=B):
    return configurations.random_sequential(n, phi, radius=b, rng=seed)


def best_time(fn, reps):
    """Shortest of ``reps`` runs (robust against other load on the machine) and the last result."""
    times = []
    out = None
    for _ in range(reps):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.min(times)), out


def bench(n, samples=20):
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    pos = random_sequential(n)
    rng = np.random.default_rng(1)
    xis = rng.standard_normal((samples, 6 * n))
    op = mobility_operator(fluid, pos)
    op(xis[0])  # compile / load the kernel

    reps_dense = 3 if n <= 512 else 2
    t_assemble, M = best_time(lambda: fluid.mobility_matrix(pos), reps_dense)
    t_factor, factor = best_time(lambda: cholesky_factor(M), reps_dense)
    t_sample = best_time(lambda: [cholesky_noise(factor, x) for x in xis], 3)[0] / samples
    t_apply = best_time(lambda: op(xis[0]), 50)[0]

    iters, errs, t_lanczos = [], [], []
    for x in xis:
        t0 = time.perf_counter()
        _, info = lanczos_sqrt(op, x, tol=TOL)
        t_lanczos.append(time.perf_counter() - t0)
        iters.append(info.iterations)
        errs.append(info.error)
    return dict(n=n, t_assemble=t_assemble, t_factor=t_factor, t_sample=t_sample, t_apply=t_apply,
                t_lanczos=float(np.min(t_lanczos)), t_lanczos_median=float(np.median(t_lanczos)),
                iters=(min(iters), float(np.mean(iters)), max(iters)), err=max(errs))


def main(argv):
    sizes = [int(a) for a in argv] or [256, 1024]
    print(f"Brownian noise sample, RPY grand mobility, phi = {PHI}, radius {B}, tol = {TOL:g}; "
          f"numba threads {numba.get_num_threads()}, cpus {os.cpu_count()}, load {os.getloadavg()[0]:.1f}")
    rows = [bench(n) for n in sizes]
    hdr = (f"{'N':>5} {'6N':>6} | {'assemble':>9} {'factor':>9} {'L xi':>9} {'chol/step':>9} | {'M v':>8} "
           f"{'Lanczos':>9} {'(median)':>9} {'Mv/sample':>13} | {'step ratio':>10} {'sample ratio':>12}")
    print(hdr)
    print("-" * len(hdr))
    for r in rows:
        chol_step = r["t_assemble"] + r["t_factor"] + r["t_sample"]
        lo, mean, hi = r["iters"]
        print(f"{r['n']:>5} {6 * r['n']:>6} | {r['t_assemble']:>8.3f}s {r['t_factor']:>8.3f}s "
              f"{1e3 * r['t_sample']:>7.3f}ms {chol_step:>8.3f}s | {1e3 * r['t_apply']:>6.2f}ms "
              f"{1e3 * r['t_lanczos']:>7.2f}ms {1e3 * r['t_lanczos_median']:>7.2f}ms {mean:>5.1f} [{lo}-{hi}] | "
              f"{chol_step / r['t_lanczos']:>10.1f} {r['t_sample'] / r['t_lanczos']:>12.3f}")
    print("chol/step = assemble + factor + one L xi (M changes every step); step ratio = chol/step / Lanczos;\n"
          "sample ratio = L xi / Lanczos (a reused factor, M fixed); Mv/sample = mean [min-max] products "
          f"over 20 xi; largest final Lanczos estimate {max(r['err'] for r in rows):.2e}")


if __name__ == "__main__":
    main(sys.argv[1:])
