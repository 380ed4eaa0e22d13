"""Benchmark: ideal ABPs in a harmonic trap, N = 1, M realizations (default M = 2e5, 200 steps, 3 repeats: about
3 min on 2 cores; the compiled fast path, ``make_ideal_integrator`` -> ``particles.brownian.ideal.run_ideal``),
particle-steps per second in 2D
(monolayer, plane z) and 3D, reported as a ratio against a minimal loop measured in the same run.

The floor: a minimal numba ``prange`` Euler-Maruyama loop with the same physics (harmonic trap, self-propulsion,
rotational diffusion), the same loop order (realizations in parallel, steps inside, state in registers), the same
numba threads, and as many standard normals per particle-step as our integrator draws
(``ideal._displacement``: 3 translation normals + 1 rotation normal in a plane = **4 in 2D**, 3 + 3 = **6 in 3D**),
drawn with numba's own ``np.random.standard_normal``; it has no failure checks, no fields other than the trap,
and a first-order rotation in 3D. Rate ratio = ours / minimal (1 = as fast as the minimal loop; above 1 where
our generator, xoshiro256** + ziggurat per realization, beats numba's). The same minimal loop with our generator
(``particles.brownian.rng.normal``) is printed beside it: the floor of the kernel's own work.
Also: the vectorised numpy baseline (numpy Generator noise, same physics), and the first-call compile time of
``step`` with an empty numba cache (a subprocess with a fresh ``NUMBA_CACHE_DIR``).
Timings alternate (``_record.interleaved``): min and median.

Run: python bench/bench_ideal.py [M] [steps] [repeats]
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile

import numba
import numpy as np
from numba import prange

import _record
import particles
from particles import fields as F
from particles.brownian.integrators import make_ideal_integrator
from particles.brownian.rng import normal, stream_states

NORMALS = {"2D": 4, "3D": 6}  # per particle-step, as ideal._displacement draws them


@numba.njit(parallel=True, cache=True)
def minimal_2d(x, y, th, nsteps, dt, mu_t, k, v0, st, sr):
    """x, y, theta of M ABPs in a trap: 4 normals per particle-step (x, y, the discarded normal one, theta)."""
    for m in prange(x.shape[0]):
        a, b, c = x[m], y[m], th[m]
        for _ in range(nsteps):
            g1 = np.random.standard_normal()
            g2 = np.random.standard_normal()
            g3 = np.random.standard_normal()
            g4 = np.random.standard_normal()
            a2 = a + (v0 * math.cos(c) - mu_t * k * a) * dt + st * g1
            b2 = b + (v0 * math.sin(c) - mu_t * k * b) * dt + st * g2 + 0.0 * g3
            c = c + sr * g4
            a, b = a2, b2
        x[m], y[m], th[m] = a, b, c


@numba.njit(parallel=True, cache=True)
def minimal_3d(pos, ori, nsteps, dt, mu_t, k, v0, st, sr):
    """pos, ori (M, 3) of M ABPs in a trap: 6 normals per particle-step; p += t x p, normalised."""
    for m in prange(pos.shape[0]):
        x, y, z = pos[m, 0], pos[m, 1], pos[m, 2]
        px, py, pz = ori[m, 0], ori[m, 1], ori[m, 2]
        for _ in range(nsteps):
            x2 = x + (v0 * px - mu_t * k * x) * dt + st * np.random.standard_normal()
            y2 = y + (v0 * py - mu_t * k * y) * dt + st * np.random.standard_normal()
            z2 = z + (v0 * pz - mu_t * k * z) * dt + st * np.random.standard_normal()
            tx = sr * np.random.standard_normal()
            ty = sr * np.random.standard_normal()
            tz = sr * np.random.standard_normal()
            qx = px + ty * pz - tz * py
            qy = py + tz * px - tx * pz
            qz = pz + tx * py - ty * px
            inv = 1.0 / math.sqrt(qx * qx + qy * qy + qz * qz)
            px, py, pz = qx * inv, qy * inv, qz * inv
            x, y, z = x2, y2, z2
        pos[m, 0], pos[m, 1], pos[m, 2] = x, y, z
        ori[m, 0], ori[m, 1], ori[m, 2] = px, py, pz


@numba.njit(parallel=True, cache=True)
def minimal_2d_ours(x, y, th, rng, nsteps, dt, mu_t, k, v0, st, sr):
    """:func:`minimal_2d` with our generator (``particles.brownian.rng.normal``, xoshiro256** + ziggurat, one
    stream per realization): the floor of the kernel's own arithmetic and bookkeeping."""
    for m in prange(x.shape[0]):
        s = rng[m]
        a, b, c = x[m], y[m], th[m]
        for _ in range(nsteps):
            g1 = normal(s)
            g2 = normal(s)
            g3 = normal(s)
            g4 = normal(s)
            a2 = a + (v0 * math.cos(c) - mu_t * k * a) * dt + st * g1
            b2 = b + (v0 * math.sin(c) - mu_t * k * b) * dt + st * g2 + 0.0 * g3
            c = c + sr * g4
            a, b = a2, b2
        x[m], y[m], th[m] = a, b, c


@numba.njit(parallel=True, cache=True)
def minimal_3d_ours(pos, ori, rng, nsteps, dt, mu_t, k, v0, st, sr):
    """:func:`minimal_3d` with our generator (as :func:`minimal_2d_ours`)."""
    for m in prange(pos.shape[0]):
        s = rng[m]
        x, y, z = pos[m, 0], pos[m, 1], pos[m, 2]
        px, py, pz = ori[m, 0], ori[m, 1], ori[m, 2]
        for _ in range(nsteps):
            x2 = x + (v0 * px - mu_t * k * x) * dt + st * normal(s)
            y2 = y + (v0 * py - mu_t * k * y) * dt + st * normal(s)
            z2 = z + (v0 * pz - mu_t * k * z) * dt + st * normal(s)
            tx = sr * normal(s)
            ty = sr * normal(s)
            tz = sr * normal(s)
            qx = px + ty * pz - tz * py
            qy = py + tz * px - tx * pz
            qz = pz + tx * py - ty * px
            inv = 1.0 / math.sqrt(qx * qx + qy * qy + qz * qz)
            px, py, pz = qx * inv, qy * inv, qz * inv
            x, y, z = x2, y2, z2
        pos[m, 0], pos[m, 1], pos[m, 2] = x, y, z
        ori[m, 0], ori[m, 1], ori[m, 2] = px, py, pz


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


_COLD = """
import time, numpy as np
t0 = time.perf_counter()
import particles
from particles import fields as F
from particles.brownian.integrators import make_ideal_integrator
t1 = time.perf_counter()
fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
init, step = make_ideal_integrator(fluid, kT=1.0, dt=1e-3, v0=1.0, fields=F.HarmonicTraps(1.0), plane={plane})
st = init(np.zeros((1, 3)), [[1.0, 0, 0]], realizations=1000, seed=1)
t2 = time.perf_counter()
step(st, 1)
t3 = time.perf_counter()
print(t1 - t0, t3 - t2)
"""


def cold_compile(plane) -> tuple[float, float]:
    """(import seconds, first step call seconds) in a fresh process with an empty numba cache."""
    with tempfile.TemporaryDirectory(prefix="numba_cold_") as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = subprocess.run([sys.executable, "-c", _COLD.format(plane=plane)], env=env, capture_output=True,
                             text=True, check=True, timeout=300).stdout.split()
    return float(out[-2]), float(out[-1])


def main(m=200_000, n=200, repeats=3):
    load_before = _record.load_average()
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    dt, kT, v0, k = 1e-3, 1.0, 1.0, 1.0
    mu_t, mu_r = fluid.mu_t, fluid.mu_r
    st, sr = math.sqrt(2 * kT * mu_t * dt), math.sqrt(2 * kT * mu_r * dt)
    print(f"numba threads: {numba.get_num_threads()}, M = {m}, {n} steps per timing, load {load_before}")
    figures = {"M": m, "steps": n, "normals_per_particle_step": NORMALS}
    for label, plane in (("2D", (0.0, 0.0, 1.0)), ("3D", None)):
        init, step = make_ideal_integrator(fluid, kT=kT, dt=dt, v0=v0, fields=F.HarmonicTraps(k), plane=plane)
        state = init(np.zeros((1, 3)), [[1.0, 0, 0]], realizations=m, seed=1)
        streams = stream_states(2, m)
        if plane is not None:
            xs, ys, ths = np.zeros(m), np.zeros(m), np.zeros(m)
            minimal = lambda: minimal_2d(xs, ys, ths, n, dt, mu_t, k, v0, st, sr)  # noqa: E731
            mine = lambda: minimal_2d_ours(xs, ys, ths, streams, n, dt, mu_t, k, v0, st, sr)  # noqa: E731
        else:
            mp, mo = np.zeros((m, 3)), np.tile([1.0, 0.0, 0.0], (m, 1))
            minimal = lambda: minimal_3d(mp, mo, n, dt, mu_t, k, v0, st, sr)  # noqa: E731
            mine = lambda: minimal_3d_ours(mp, mo, streams, n, dt, mu_t, k, v0, st, sr)  # noqa: E731
        nb = 10
        ts = _record.interleaved({"ours": lambda: step(state, n), "minimal": minimal, "minimal_ours": mine,
                                  "numpy": lambda: numpy_baseline(m, nb, dt, mu_t, mu_r, kT, v0, k, plane is not None)},
                                 repeats=repeats, warmup=1)
        s = {key: _record.summary(v) for key, v in ts.items()}
        rate = {key: (m * (nb if key == "numpy" else n)) / s[key]["min"] for key in s}
        rate_med = {key: (m * (nb if key == "numpy" else n)) / s[key]["median"] for key in s}
        imp, first = cold_compile(plane)
        print(f"{label}: ours {rate['ours']:.3g} particle-steps/s (median {rate_med['ours']:.3g}); minimal prange loop "
              f"({NORMALS[label]} numba normals/particle-step) {rate['minimal']:.3g}/s (median "
              f"{rate_med['minimal']:.3g}); ratio ours/minimal {rate['ours'] / rate['minimal']:.2f} (median "
              f"{rate_med['ours'] / rate_med['minimal']:.2f})"
              f"; minimal loop with our normals {rate['minimal_ours']:.3g}/s, ours/that "
              f"{rate['ours'] / rate['minimal_ours']:.2f} (median {rate_med['ours'] / rate_med['minimal_ours']:.2f})"
              f"; numpy baseline {rate['numpy']:.3g}/s, ours/numpy {rate['ours'] / rate['numpy']:.1f}x; "
              f"cold first call (empty numba cache) {first:.2f} s (+ import {imp:.2f} s)", flush=True)
        figures[label] = {"timings_s": s, "rate_min": rate["ours"], "rate_median": rate_med["ours"],
                          "minimal_rate_min": rate["minimal"], "minimal_rate_median": rate_med["minimal"],
                          "ratio_min": rate["ours"] / rate["minimal"],
                          "ratio_median": rate_med["ours"] / rate_med["minimal"],
                          "minimal_ours_rate_min": rate["minimal_ours"],
                          "ratio_to_minimal_ours_min": rate["ours"] / rate["minimal_ours"],
                          "ratio_to_minimal_ours_median": rate_med["ours"] / rate_med["minimal_ours"],
                          "numpy_rate_min": rate["numpy"], "cold_first_call_s": first, "cold_import_s": imp}
    _record.record(__file__, figures, load_before)


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:4]))
