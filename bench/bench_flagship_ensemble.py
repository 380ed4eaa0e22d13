"""Benchmark: the flagship study's particle ensemble (``examples/studies/flagship_abp_trap.toml``, section
``[ensemble]``: 2D ABPs in a harmonic trap, M = 2e5 realizations of N = 1, dt = 2e-3, samples every 500 steps)
as ``smolu compare`` runs it (``smolu.app.results.run_ensemble``: chunks between samples/checkpoints, moments
per sample, the series file, HDF5 checkpoints, and at the end the moments, the density on the continuum's
(x, y, theta) cells and ensemble.h5), against the bare compiled kernel (``make_ideal_integrator`` ``step``)
at the same M, N, dt, fields, initial state and number of steps, timed alternately in the same run.

Figures: particle-steps/s of the ensemble section's loop (what the study reports as its seconds), of the
whole ``run_ensemble`` call (loop + final estimators + ensemble.h5), and of the bare kernel; the ratios. On a
shared machine two 10 s timings taken a minute apart differ by more than 10 %, so the section's own overhead is also
measured inside each section call: the time spent in the compiled kernel (``run_ideal``, wrapped with a timer)
against the section's whole time, the same seconds on both sides.
Target (issue 17): the study's ensemble within 10 % of the kernel's rate. Fewer steps than the study (default
1000 = 2 samples of 500) keep the run short; the per-chunk costs are the study's, per sample.

Run: python bench/bench_flagship_ensemble.py [steps] [repeats]
"""

from __future__ import annotations

import logging
import shutil
import sys
import tempfile
from pathlib import Path

import numba
import numpy as np

import _record

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "examples" / "studies" / "flagship_abp_trap.toml"


def main(steps: int = 1000, repeats: int = 3):
    from particles.brownian.integrators import make_ideal_integrator
    from smolu.app.results import ResultsFolder, run_ensemble
    from smolu.app.study import ensemble_setup, load_study

    logging.getLogger("smolu").setLevel(logging.WARNING)
    load_before = _record.load_average()
    study = load_study(STUDY, overrides={"ensemble.steps": steps})
    ens = study["ensemble"]
    m, n, dt = ens["realizations"], ens["particles"], ens["dt"]
    ps = m * n * steps
    print(f"numba threads {numba.get_num_threads()}; flagship ensemble: M = {m}, N = {n}, dt = {dt}, {steps} steps "
          f"(study: {load_study(STUDY)['ensemble']['steps']}), sample_every = {ens['sample_every']}, "
          f"checkpoint_every = {ens['checkpoint_every'] or ens['sample_every']}; load {load_before}")
    kw = ensemble_setup(study)
    tmp = Path(tempfile.mkdtemp(prefix="bench_flagship_"))
    loop_seconds, in_kernel, whole = [], [], []
    import time

    import particles.brownian.integrators as integ

    bare = integ.run_ideal
    spent = [0.0]

    def timed_kernel(*args):
        t0 = time.perf_counter()
        bare(*args)
        spent[0] += time.perf_counter() - t0

    def section():
        folder = ResultsFolder(tmp / "res", study, fresh=True)
        spent[0] = 0.0
        integ.run_ideal = timed_kernel
        t0 = time.perf_counter()
        try:
            out = run_ensemble(study, folder, quiet=True)
        finally:
            integ.run_ideal = bare
        whole.append(time.perf_counter() - t0)
        in_kernel.append(spent[0])
        loop_seconds.append(out["seconds"])
        section.state = out["state"]

    init, step = make_ideal_integrator(kw["fluid"], kT=kw["kT"], dt=dt, v0=kw["v0"], omega=kw["omega"],
                                       fields=kw["fields"], plane=kw["plane"])

    def kernel():
        st = init(kw["positions"], kw["orientations"], realizations=m, seed=kw["seed"])
        step(st, steps)
        kernel.state = st

    try:
        ts = _record.interleaved({"kernel": kernel, "section": section}, repeats=repeats, warmup=1)
        same = (np.array_equal(section.state.positions, kernel.state.positions)
                and np.array_equal(section.state.orientations, kernel.state.orientations))
        loop = loop_seconds[1:]  # the warm-up call's loop is not a timing
        overhead = [(w - k) / k for w, k in zip(whole[1:], in_kernel[1:])]
        overhead_loop = [(w - k) / k for w, k in zip(loop, in_kernel[1:])]
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    k, s, lp = _record.summary(ts["kernel"]), _record.summary(ts["section"]), _record.summary(loop)
    fig = {"M": m, "N": n, "dt": dt, "steps": steps, "sample_every": ens["sample_every"],
           "kernel_s": k, "section_s": s, "loop_s": lp,
           "kernel_rate_min": ps / k["min"], "loop_rate_min": ps / lp["min"], "section_rate_min": ps / s["min"],
           "loop_over_kernel_min": lp["min"] / k["min"], "loop_over_kernel_median": lp["median"] / k["median"],
           "section_over_kernel_min": s["min"] / k["min"],
           "section_over_kernel_median": s["median"] / k["median"], "same_final_state": same,
           "overhead_in_call_over_kernel": overhead, "overhead_in_loop_over_kernel": overhead_loop}
    print(f"bare kernel      : min {k['min']:.2f} s, median {k['median']:.2f} s: {ps / k['min']:.3g} particle-steps/s")
    print(f"ensemble loop    : min {lp['min']:.2f} s, median {lp['median']:.2f} s: {ps / lp['min']:.3g} "
          f"particle-steps/s"
          f" = {lp['min'] / k['min']:.3f}x kernel time (median {lp['median'] / k['median']:.3f}x)")
    print(f"run_ensemble call: min {s['min']:.2f} s, median {s['median']:.2f} s: {ps / s['min']:.3g} particle-steps/s"
          f" = {s['min'] / k['min']:.3f}x kernel time (median {s['median'] / k['median']:.3f}x)")
    print(f"inside each section call: time outside the compiled kernel / time in it = loop "
          f"{', '.join(f'{x:.1%}' for x in overhead_loop)}; whole call {', '.join(f'{x:.1%}' for x in overhead)}")
    print(f"final state of the study's ensemble == bare kernel's, bitwise: {same}")
    _record.record(__file__, fig, load_before)


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:3]))
