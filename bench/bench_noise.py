"""Benchmark: one Brownian noise sample sqrt(2 kT dt) M^(1/2) xi of the RPY grand mobility (6N x 6N),
dense Cholesky against matrix-free Lanczos, for non-overlapping random configurations at phi ~ 0.1.

Cholesky: assemble the dense M (Unbounded.mobility_matrix), factor it (LAPACK potrf), then L xi per
sample; in Brownian dynamics M changes every step, so a step pays assembly + factorisation + one sample.
Lanczos: lanczos_sqrt on Unbounded.apply_mobility (compiled O(N^2) action), tol 1e-3 (default rule:
three successive estimates below tol); reports products M v per sample.

The factorisation is also timed against plain ``scipy.linalg.cholesky(M, lower=True)`` on the same matrix,
and against LAPACK's potrf alone (``scipy.linalg.cholesky(M.T, lower=False, check_finite=False)``: no checks,
the symmetric M handed over in Fortran order), alternately (``_record.interleaved``, min and median):
``cholesky_factor`` adds its checks (finite, symmetric, by two matrix-vector products) to that potrf.

Run:  python bench/bench_noise.py [N ...]      (default 256 1024)
Threads: BLAS (OpenBLAS/MKL) and numba use all cores unless OMP_NUM_THREADS / NUMBA_NUM_THREADS say
otherwise; timings are the best of repeated runs (Lanczos: best over 20 xi, median printed too). The run is
appended to bench/records/bench_noise.json with the load average before and after.
"""

from __future__ import annotations

import os
import sys
import time

import numba
import numpy as np
import scipy.linalg

import _record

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
    fac = _record.interleaved({"cholesky_factor": lambda: cholesky_factor(M),
                               "scipy": lambda: scipy.linalg.cholesky(M, lower=True),
                               # LAPACK alone: no checks, M^T = M handed over in Fortran order (a plain copy)
                               "potrf": lambda: scipy.linalg.cholesky(M.T, lower=False, check_finite=False)},
                              repeats=5 if n <= 512 else 3, warmup=1)
    fac = {k: _record.summary(v) for k, v in fac.items()}
    t_factor = fac["cholesky_factor"]["min"]
    factor = cholesky_factor(M)
    err = float(np.abs(factor.lower - scipy.linalg.cholesky(M, lower=True)).max() / np.abs(factor.lower).max())
    t_sample = best_time(lambda: [cholesky_noise(factor, x) for x in xis], 3)[0] / samples
    t_apply = best_time(lambda: op(xis[0]), 50)[0]

    iters, errs, t_lanczos = [], [], []
    for x in xis:
        t0 = time.perf_counter()
        _, info = lanczos_sqrt(op, x, tol=TOL)
        t_lanczos.append(time.perf_counter() - t0)
        iters.append(info.iterations)
        errs.append(info.error)
    return dict(n=n, t_assemble=t_assemble, t_factor=t_factor, factor=fac, factor_vs_scipy_rel_diff=err, t_sample=t_sample, t_apply=t_apply,
                t_lanczos=float(np.min(t_lanczos)), t_lanczos_median=float(np.median(t_lanczos)),
                iters=(min(iters), float(np.mean(iters)), max(iters)), err=max(errs))


def main(argv):
    load_before = _record.load_average()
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
    print("\nfactorisation of the same M, alternating: cholesky_factor (checks + potrf) vs scipy.linalg.cholesky"
          "(M, lower=True)")
    for r in rows:
        ours, theirs = r["factor"]["cholesky_factor"], r["factor"]["scipy"]
        print(f"  6N = {6 * r['n']:5d}: cholesky_factor {ours['min']:.3f} s (median {ours['median']:.3f}), scipy "
              f"{theirs['min']:.3f} s (median {theirs['median']:.3f}), ratio {ours['min'] / theirs['min']:.3f} "
              f"(median {ours['median'] / theirs['median']:.3f}); factors differ by {r['factor_vs_scipy_rel_diff']:.1e}")
        bare = r["factor"]["potrf"]
        print(f"  {'':12s}potrf alone (no checks) {bare['min']:.3f} s (median {bare['median']:.3f}): the checks cost "
              f"{ours['min'] / bare['min'] - 1:+.1%} (median {ours['median'] / bare['median'] - 1:+.1%})")
    _record.record(__file__, {str(r["n"]): {k: v for k, v in r.items() if k != "n"} for r in rows}, load_before)


if __name__ == "__main__":
    main(sys.argv[1:])
