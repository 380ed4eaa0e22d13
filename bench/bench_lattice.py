"""Benchmark: the paper's 3x3 trap lattice at kT = 0 (section `sec:Dynamics-optical`), integrate_deterministic to
t = 400 (and 400 tau_r, tau_r = 8 pi eta b/k the trap's rotational relaxation time of the paper's figure) with
the compiled right-hand side (unbounded fluid: one call of ``_unbounded_kernels.uniaxial_motion``) against the same
run through ``Unbounded.rigid_body_motion`` (the Python-level superposition, the path every other geometry takes),
same run, alternately; best and median of the reps, the number of right-hand-side calls, and the largest
difference of the final states (same solver, same tolerances: only round-off differs).

Setup: b = 1, eta = 1/6, k = 2, vs = 1, V2s = 0.3, V3t = 0.5, spacing 8 b, all p along x at R* = 6 pi eta b vs/k
from the trap centres (the rest state without hydrodynamics), rtol 1e-8, atol 1e-10 (solve_ivp RK45).

With noise (kT = 0.01, dt = 0.01, 64 realizations): the cost per realization-step of the compiled monolayer path
with one trap per particle, the slip modes' pair terms and a WCA repulsion (the trap lattice), against the same
compiled path for 9 spheres in one trap without slip modes (the issue's yardstick: "at the compiled monolayer path's
cost per realization-step or better") and the Python-level 3D hydrodynamic kind (Cholesky noise), same run.

Run:  python bench/bench_lattice.py [--reps R]
"""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np

import _record
import particles
from particles import fields as F
from particles.brownian import deterministic as D


def setup():
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / 6)
    k, vs = 2.0, 1.0
    traps = F.HarmonicTraps.square(k, 3, 3, spacing=8.0)
    r_star = 6 * np.pi * fluid.viscosity * fluid.radius * vs / k
    p0 = np.tile([1.0, 0.0, 0.0], (9, 1))
    return fluid, traps, traps.centres + r_star * p0, p0, vs, 8 * np.pi * fluid.viscosity * fluid.radius / k


class _PythonPath(particles.Unbounded):
    """The same fluid, seen by integrate_deterministic as another geometry (the rigid_body_motion path)."""


def run(fluid, traps, pos0, p0, vs, t_end):
    t0 = time.perf_counter()
    tr = D.integrate_deterministic(fluid, pos0, p0, (0, t_end), fields=traps, v0=vs, slip=dict(V2s=0.3, V3t=0.5),
                                   t_eval=np.linspace(0, t_end, 201))
    return time.perf_counter() - t0, tr


def main(argv):
    reps = int(argv[argv.index("--reps") + 1]) if "--reps" in argv else 3
    load_before = _record.load_average()
    figures = {}
    fluid, traps, pos0, p0, vs, tau_r = setup()
    slow = _PythonPath(radius=fluid.radius, viscosity=fluid.viscosity)
    t0 = time.perf_counter()
    run(fluid, traps, pos0, p0, vs, 1.0)
    figures["first_call_s"] = time.perf_counter() - t0
    print(f"first call (compile or cache load, t_end = 1): {figures['first_call_s']:.2f} s")
    print("load average:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    for t_end, label in ((400.0, "t = 400"), (400 * tau_r, f"t = 400 tau_r = {400 * tau_r:.0f}")):
        times = {"compiled": [], "rigid_body_motion": []}
        for _ in range(reps):
            tc, trc = run(fluid, traps, pos0, p0, vs, t_end)
            tp, trp = run(slow, traps, pos0, p0, vs, t_end)
            times["compiled"].append(tc)
            times["rigid_body_motion"].append(tp)
        diff = max(np.abs(trc.positions[-1] - trp.positions[-1]).max(),
                   np.abs(trc.orientations[-1] - trp.orientations[-1]).max())
        best = {k: min(v) for k, v in times.items()}
        figures[label] = {k: _record.summary(v) for k, v in times.items()}
        figures[label].update(ratio=best["rigid_body_motion"] / best["compiled"], max_difference=float(diff))
        med = {k: float(np.median(v)) for k, v in times.items()}
        print(f"{label}: compiled {best['compiled']:.3f} s (median {med['compiled']:.3f}), rigid_body_motion "
              f"{best['rigid_body_motion']:.2f} s (median {med['rigid_body_motion']:.2f}): "
              f"{best['rigid_body_motion'] / best['compiled']:.1f}x; rhs calls {trc.solution.nfev} / "
              f"{trp.solution.nfev}; final states differ by {diff:.1e}")
    figures["noisy_s_per_realization_step"] = noisy(fluid, traps, pos0, p0, vs, reps)
    print("load average:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    _record.record(__file__, figures, load_before)


def noisy(fluid, traps, pos0, p0, vs, reps):
    from particles.brownian.hydro import make_hydrodynamic_integrator
    from particles.brownian.monolayer import make_monolayer_integrator

    m, steps, kT, dt = 64, 400, 0.01, 0.01
    paths = {"lattice (compiled, slip + 9 traps + WCA)":
             make_monolayer_integrator(fluid, kT=kT, dt=dt, v0=vs, slip=dict(V2s=0.3, V3t=0.5),
                                       fields=traps + F.WCA(1.0, 2.2)),
             "monolayer (compiled, one trap, no slip)":
             make_monolayer_integrator(fluid, kT=kT, dt=dt, v0=vs, fields=F.HarmonicTraps(traps.k))}
    hydro = make_hydrodynamic_integrator(fluid, kT=kT, dt=dt, v0=vs, slip=dict(V2s=0.3, V3t=0.5), fields=traps,
                                         noise="cholesky")
    per = {k: [] for k in paths}
    per["hydrodynamic (Python-level 3D)"] = []
    for init, step in paths.values():  # compile / load the cache
        step(init(pos0, p0, realizations=2, seed=0), 2)
    for _ in range(reps):
        for name, (init, step) in paths.items():
            st = init(pos0, p0, realizations=m, seed=1)
            t0 = time.perf_counter()
            step(st, steps)
            per[name].append((time.perf_counter() - t0) / (m * steps))
        init, step = hydro
        st = init(pos0, p0, realizations=4, seed=1)
        t0 = time.perf_counter()
        step(st, 20)
        per["hydrodynamic (Python-level 3D)"].append((time.perf_counter() - t0) / (4 * 20))
    base = min(per["monolayer (compiled, one trap, no slip)"])
    print(f"with noise (kT = {kT}, dt = {dt}), cost per realization-step, best of {reps}:")
    for name, v in per.items():
        print(f"  {name}: {min(v) * 1e6:.2f} us ({min(v) / base:.2f}x the compiled monolayer)")
    return {name: _record.summary(v) for name, v in per.items()}


if __name__ == "__main__":
    main(sys.argv[1:])
