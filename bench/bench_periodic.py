"""Benchmark: the periodic RPY mobility action (split Ewald: neighbour-list real space + finufft wave space) and a
full Brownian step with hydrodynamics in a periodic box, at N = 10^4 spheres, volume fraction 0.1, tol 1e-4.

Printed against baselines measured in the same run:
* the FFT floor: 12 complex 3D FFTs (6 components forward and back) on finufft's fine grid (1.25x the Fourier modes
  per axis down to tol 1e-8, else 2x), by scipy.fft with the same threads -- the issue's "within 10x of the FFTs on
  its grid";
* the dense Ewald reference on a small N (its cost per pair, extrapolated quadratically to N is printed);
* PyStokes' periodic Ewald mobility (``pip install .[bench]``; skipped without it) at N = 1000, non-overlapping
  spheres (PyStokes has no overlap form), its splitting xi = 3.5/L with one box of images and 10 modes per axis
  (its defaults, xi = sqrt(pi)/L, stall at 5 % error), both errors against smolu at tol 1e-10.
Targets (issue 16): action within 10x the FFT floor; a Brownian step (mobility, self-propulsion, split noise) under
1 s on 2 cores; >= 100x faster than PyStokes at N = 1000 at equal accuracy.

Run: python bench/bench_periodic.py [N] [tol]
"""

from __future__ import annotations

import os
import sys
import time

import numba
import numpy as np
import scipy.fft

import _record
import particles
from particles.brownian.hydro import make_hydrodynamic_integrator


def _best(fn, repeat=3):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main(n=10_000, tol=1e-4, phi=0.1):
    load_before = _record.load_average()
    b = 1.0
    L = (n * 4 * np.pi / 3 * b**3 / phi) ** (1 / 3)
    print(f"numba threads {numba.get_num_threads()}, load average {os.getloadavg()}, N = {n}, phi = {phi}, "
          f"L = {L:.2f} b, tol = {tol:g}")
    rng = np.random.default_rng(0)
    pos = rng.uniform(0, L, (n, 3))
    f, t = rng.standard_normal((n, 3)), rng.standard_normal((n, 3))
    t0 = time.perf_counter()
    g = particles.Periodic(b, 1.0, L, tol=tol)
    g.apply_mobility(pos, forces=f, torques=t)
    first = time.perf_counter() - t0
    print(f"Ewald parameters: {g.ewald}")
    print(f"first call (tables, numba cache or compile, plans): {first:.2f} s")
    act = _best(lambda: g.apply_mobility(pos, forces=f, torques=t))
    p = g.box * 0 + pos  # noqa: the same positions
    real = _best(lambda: g._real_apply(np.mod(p, g.box), f, t))
    pairs = _best(lambda: g._pairs(np.mod(p, g.box)))
    wave = _best(lambda: g._wave_apply(np.mod(p, g.box), f, t))
    up = g._nufft_accuracy()[1]
    fine = tuple(scipy.fft.next_fast_len(int(np.ceil(up * m))) for m in g.modes)
    grid = np.zeros((6,) + fine, complex)
    workers = numba.get_num_threads()
    fft = _best(lambda: scipy.fft.ifftn(scipy.fft.fftn(grid, axes=(1, 2, 3), workers=workers), axes=(1, 2, 3),
                                        workers=workers))
    print(f"action: {act * 1e3:.1f} ms (real space {real * 1e3:.1f} ms of which neighbour list {pairs * 1e3:.1f} ms, "
          f"wave space {wave * 1e3:.1f} ms); FFT floor (12 FFTs on {fine}) {fft * 1e3:.1f} ms; "
          f"action / FFT floor = {act / fft:.1f} (target <= 10)")
    # dense reference on a small sub-box with the same density, cost per pair
    m = 40
    small = particles.Periodic(b, 1.0, (m * 4 * np.pi / 3 / phi) ** (1 / 3), tol=tol)
    ps = rng.uniform(0, small.box[0], (m, 3))
    dense = _best(lambda: small.mobility_matrix(ps), repeat=1)
    print(f"dense Ewald reference at N = {m}: {dense:.2f} s ({dense / m**2 * 1e6:.0f} us per pair; at N = {n} that "
          f"is ~{dense / m**2 * n**2 / 3600:.0f} h)")
    # a full Brownian step: mobility . forces (none here), self-propulsion, split noise
    init, step = make_hydrodynamic_integrator(g, kT=1.0, dt=1e-4, v0=1.0, noise="split")
    ori = rng.standard_normal((n, 3))
    st = init(pos, ori, seed=1)
    step(st, 1)
    bd = _best(lambda: step(st, 1))
    print(f"Brownian step (hydrodynamics, self-propulsion, split noise): {bd:.2f} s (target < 1 s); "
          f"{bd / act:.1f} actions")
    figures = {"n": n, "tol": tol, "phi": phi, "first_call_s": first, "action_s": act, "real_space_s": real,
               "neighbour_list_s": pairs, "wave_space_s": wave, "fft_floor_s": fft, "action_over_fft_floor": act / fft,
               "dense_reference_N": m, "dense_reference_s": dense, "brownian_step_s": bd}
    figures["pystokes"] = pystokes_comparison()
    print(f"load average after: {os.getloadavg()}")
    _record.record(__file__, figures, load_before)


def pystokes_comparison(n=1000, phi=0.1):
    try:
        import pystokes
    except ImportError:
        print("PyStokes not installed (pip install .[bench]): comparison skipped")
        return None
    b, eta = 1.0, 1 / 6
    L = (n * 4 * np.pi / 3 / phi) ** (1 / 3)
    rng = np.random.default_rng(5)
    pos = []
    while len(pos) < n:  # random sequential addition: no overlaps
        x = rng.uniform(0, L, 3)
        if all(np.linalg.norm((x - p) - L * np.round((x - p) / L)) > 2.0 * b for p in pos):
            pos.append(x)
    pos = np.array(pos)
    F = rng.standard_normal((n, 3))
    ref, _ = particles.Periodic(b, eta, L, tol=1e-10).apply_mobility(pos, forces=F)
    g = particles.Periodic(b, eta, L, tol=1e-4)
    g.apply_mobility(pos, forces=F)
    ours = _best(lambda: g.apply_mobility(pos, forces=F))
    V, _ = g.apply_mobility(pos, forces=F)
    r = np.concatenate([pos[:, 0], pos[:, 1], pos[:, 2]])
    f = np.concatenate([F[:, 0], F[:, 1], F[:, 2]])
    rbm = pystokes.periodic.Rbm(b, n, eta, L)
    v = np.zeros(3 * n)
    t0 = time.perf_counter()
    rbm.mobilityTT(v, r, f, 1, 10, 3.5 / L)
    theirs = time.perf_counter() - t0
    vp = np.stack([v[:n], v[n:2 * n], v[2 * n:]], 1)
    err = lambda u: np.abs(u - ref).max() / np.abs(ref).max()  # noqa: E731
    print(f"N = {n}: smolu (tol 1e-4) {ours * 1e3:.1f} ms, error {err(V):.1e}; PyStokes periodic mobilityTT "
          f"{theirs:.1f} s, error {err(vp):.1e}; ratio {theirs / ours:.0f}x (target >= 100x)")
    return {"n": n, "smolu_s": ours, "smolu_error": err(V), "pystokes_s": theirs, "pystokes_error": err(vp),
            "ratio": theirs / ours}


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 10_000, float(sys.argv[2]) if len(sys.argv) > 2 else 1e-4)
