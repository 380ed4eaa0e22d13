"""Benchmark: one call of Unbounded.rigid_body_motion with forces, torques and all slip modes,
against the sum of the separate PyStokes 2.3.2 calls that compute the same terms (mobilityTT/TR/RT/RR,
propulsionT2s/T3t/T3a/T3s/T4a, propulsionR2s/R3a/R3s/R4a), same machine, same run, same threads.

Run:  python bench/bench_rigid_body_motion.py [N ...]      (default 100 1000 4000)
PyStokes is optional: pip install cython wheel && pip install --no-build-isolation pystokes==2.3.2
The first-call time is measured with an empty numba cache (a fresh temporary NUMBA_CACHE_DIR) unless
--warm-cache is given. Threads: numba and OpenMP both use NUMBA_NUM_THREADS/OMP_NUM_THREADS (default:
all cores); the script sets OMP_NUM_THREADS to numba's thread count so both use the same.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time

if "--warm-cache" not in sys.argv:
    os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="smolu-bench-numba-")

import numba  # noqa: E402

os.environ.setdefault("OMP_NUM_THREADS", str(numba.get_num_threads()))

import numpy as np  # noqa: E402

import particles  # noqa: E402

B, ETA = 1.0, 1.0 / 6.0
PYSTOKES_METHODS = [("mobilityTT", "F"), ("mobilityTR", "T"), ("propulsionT2s", "2s"), ("propulsionT3t", "3t"),
                    ("propulsionT3a", "3a"), ("propulsionT3s", "3s"), ("propulsionT4a", "4a"),
                    ("mobilityRT", "F"), ("mobilityRR", "T"), ("propulsionR2s", "2s"), ("propulsionR3a", "3a"),
                    ("propulsionR3s", "3s"), ("propulsionR4a", "4a")]


def configuration(n, phi=0.05, seed=0):
    """Non-overlapping random positions (volume fraction phi), forces, torques, uniaxial modes."""
    rng = np.random.default_rng(seed)
    pos = particles.configurations.jittered_lattice(n, phi, radius=B, rng=rng)
    modes = particles.SlipModes.uniaxial(rng.normal(size=(n, 3)), vs=1.0, ws=0.3, V2s=1.0, V3t=1.0, V3a=1.0,
                                         V3s=1.0, V4a=1.0, radius=B)
    return pos, rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), modes


def best_of(fn, reps):
    times = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times), float(np.median(times))


def pystokes_inputs(pos, F, T, modes):
    flat = lambda a: np.ascontiguousarray(np.asarray(a).T).ravel()  # noqa: E731  [x1..xN, y1..yN, ...]
    # PyStokes compact orders: 2s/3a (xx, yy, xy, xz, yz); 3s/4a (xxx, yyy, xxy, xxz, xyy, xyz, yyz)
    two = lambda t: np.stack([t[:, 0, 0], t[:, 1, 1], t[:, 0, 1], t[:, 0, 2], t[:, 1, 2]], 1)  # noqa: E731
    three = lambda t: np.stack([t[:, 0, 0, 0], t[:, 1, 1, 1], t[:, 0, 0, 1], t[:, 0, 0, 2], t[:, 0, 1, 1],  # noqa: E731
                                t[:, 0, 1, 2], t[:, 1, 1, 2]], 1)
    return {"r": flat(pos), "F": flat(F), "T": flat(T), "2s": flat(two(modes.full("2s"))), "3t": flat(modes.full("3t")),
            "3a": flat(two(modes.full("3a"))), "3s": flat(three(modes.full("3s"))), "4a": flat(three(modes.full("4a")))}


def main(sizes):
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    print(f"numba threads: {numba.get_num_threads()}, OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}, "
          f"numba cache: {'warm' if '--warm-cache' in sys.argv else 'empty (compile measured)'}")
    pos, F, T, modes = configuration(8)
    t0 = time.perf_counter()
    fluid.rigid_body_motion(pos, forces=F, torques=T, modes=modes)
    print(f"first call (compile + run, N=8): {time.perf_counter() - t0:.2f} s")
    try:
        import pystokes
    except ImportError:
        pystokes = None
        print("PyStokes not installed: smolu timings only")
    for n in sizes:
        pos, F, T, modes = configuration(n)
        reps = 20 if n <= 1000 else 5
        ours, ours_med = best_of(lambda: fluid.rigid_body_motion(pos, forces=F, torques=T, modes=modes), reps)
        line = f"N={n:5d}  smolu {ours * 1e3:9.2f} ms (median {ours_med * 1e3:.2f})"
        if pystokes is not None:
            rbm = pystokes.unbounded.Rbm(radius=B, particles=n, viscosity=ETA)
            inp = pystokes_inputs(pos, F, T, modes)

            def all_calls():
                v, o = np.zeros(3 * n), np.zeros(3 * n)
                for name, key in PYSTOKES_METHODS:
                    getattr(rbm, name)(v if name.startswith(("mobilityT", "propulsionT")) else o, inp["r"], inp[key])
                return v, o

            all_calls()
            theirs, theirs_med = best_of(all_calls, reps)
            line += f"  PyStokes {theirs * 1e3:9.2f} ms (median {theirs_med * 1e3:.2f})  ratio {theirs / ours:5.2f}x"
            # unbounded mobilities agree (PyStokes hard-codes pi to 12 digits)
            v, o = np.zeros(3 * n), np.zeros(3 * n)
            rbm.mobilityTT(v, inp["r"], inp["F"])
            rbm.mobilityTR(v, inp["r"], inp["T"])
            rbm.mobilityRT(o, inp["r"], inp["F"])
            rbm.mobilityRR(o, inp["r"], inp["T"])
            V, W = fluid.rigid_body_motion(pos, forces=F, torques=T)
            ev = np.abs(v.reshape(3, n).T - V).max() / np.abs(V).max()
            ew = np.abs(o.reshape(3, n).T - W).max() / np.abs(W).max()
            line += f"  mobility rel. diff {max(ev, ew):.1e}"
        print(line, flush=True)


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:] if not a.startswith("--")]
    main(args or [100, 1000, 4000])
