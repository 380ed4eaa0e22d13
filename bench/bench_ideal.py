"""Benchmark: ideal ABPs in a harmonic trap, N = 1, M = 10^6 realizations (the compiled fast path),
particle-steps per second in 2D (monolayer) and 3D, against a vectorised numpy Euler-Maruyama baseline
(numpy Generator noise, same physics) measured in the same run. Target: >= 5e7 particle-steps/s on 2 cores.

Run: python bench/bench_ideal.py [M]
"""

from __future__ import annotations

import sys
import time

import numba
import numpy as np

import particles
from particles import fields as F
from particles.brownian.integrators import make_ideal_integrator


def numpy_baseline(m, n_steps, dt, mu_t, mu_r, kT, vs, k, planar):
    rng = np.random.default_rng(0)
    pos = np.zeros((m, 3))
    th = np.zeros(m)
    p = np.zeros((m, 3))
    p[:, 0] = 1.0
    for _ in range(n_steps):
        if planar:
            p = np.stack([np.cos(th), np.sin(th), np.zeros(m)], 1)
        pos += (vs * p - mu_t * k * pos) * dt + np.sqrt(2 * kT * mu_t * dt) * rng.standard_normal((m, 3))
        if planar:
            pos[:, 2] = 0.0
            th += np.sqrt(2 * kT * mu_r * dt) * rng.standard_normal(m)
        else:
            p = p + np.cross(np.sqrt(2 * kT * mu_r * dt) * rng.standard_normal((m, 3)), p)  # first order only
            p /= np.linalg.norm(p, axis=1, keepdims=True)
    return pos


def main(m):
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    print(f"numba threads: {numba.get_num_threads()}, M = {m}")
    for label, plane in (("2D", (0.0, 0.0, 1.0)), ("3D", None)):
        init, step = make_ideal_integrator(fluid, kT=1.0, dt=1e-3, v0=1.0, fields=F.HarmonicTraps(1.0), plane=plane)
        st = init(np.zeros((1, 3)), [[1.0, 0, 0]], realizations=m, seed=1)
        t0 = time.perf_counter()
        step(st, 1)
        first = time.perf_counter() - t0
        n = 200
        t0 = time.perf_counter()
        step(st, n)
        ours = m * n / (time.perf_counter() - t0)
        nb = 20
        t0 = time.perf_counter()
        numpy_baseline(m, nb, 1e-3, fluid.mu_t, fluid.mu_r, 1.0, 1.0, 1.0, plane is not None)
        base = m * nb / (time.perf_counter() - t0)
        print(f"{label}: {ours:.3g} particle-steps/s (first call incl. compile {first:.2f} s); numpy baseline "
              f"{base:.3g}/s; ratio {ours / base:.1f}x")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10**6)
