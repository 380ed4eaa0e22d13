"""Benchmark: one Brownian-dynamics step with full hydrodynamic interactions (active swimmers in traps,
slip 1s + 2s + 3t, RPY + propulsion), Cholesky vs Lanczos noise, N = 256 and 1024 at volume fraction 0.1.
Prints the time per step of each and their ratio (same run, same machine).

Run: python bench/bench_hydro_step.py [N ...]
"""

from __future__ import annotations

import sys
import time

import numba
import numpy as np

import _record
import particles
from particles import fields as F
from particles.brownian.hydro import make_hydrodynamic_integrator


def configuration(n, phi=0.1, seed=0):
    rng = np.random.default_rng(seed)
    pos = particles.configurations.jittered_lattice(n, phi, rng=rng)
    ori = rng.normal(size=(n, 3))
    return pos, ori / np.linalg.norm(ori, axis=1, keepdims=True)


def main(sizes):
    load_before = _record.load_average()
    figures = {}
    fluid = particles.Unbounded(radius=1.0, viscosity=1.0)
    print(f"numba threads {numba.get_num_threads()}")
    for n in sizes:
        pos, ori = configuration(n)
        times = {}
        for kind in ("cholesky", "lanczos"):
            init, step = make_hydrodynamic_integrator(fluid, kT=1.0, dt=1e-3, fields=F.HarmonicTraps(1.0, pos.copy()),
                                                      v0=1.0, slip=dict(V2s=0.5, V3t=1.0), noise=kind)
            st = init(pos, ori, seed=1)
            step(st, 1)  # warm up
            reps = 2 if (kind == "cholesky" and n > 500) else 5
            t0 = time.perf_counter()
            step(st, reps)
            times[kind] = (time.perf_counter() - t0) / reps
        print(f"N={n:5d}: Cholesky {times['cholesky'] * 1e3:9.1f} ms/step, Lanczos {times['lanczos'] * 1e3:8.1f} ms/step, "
              f"ratio {times['cholesky'] / times['lanczos']:.1f}x", flush=True)
        figures[n] = {"cholesky_s_per_step": times["cholesky"], "lanczos_s_per_step": times["lanczos"],
                      "ratio": times["cholesky"] / times["lanczos"]}
    _record.record(__file__, figures, load_before)


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [256, 1024])
