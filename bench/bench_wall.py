"""Benchmark: one call of Wall.rigid_body_motion with forces, torques and all slip modes (2s, 3t, 3a, 3s, 4a),
against the sum of the PyStokes 2.3.2 ``wallBounded`` calls (mobilityTT/TR/RT/RR, propulsionT2s/T3t,
propulsionR2s/R3t/R3a/R4a: all the wall terms PyStokes has; it has no T3a, T3s, T4a, R3s, so it does less
work than we do), and against the old numpy image path (``Wall._images(..., compiled=False)``) at small N;
same machine, same run, same threads, the two timed alternately (best and median of the reps: a slow spell of a
shared machine hits both). Also compares each PyStokes wall call with the same term of Wall.rigid_body_motion (a
lone sphere at several heights, pairs, a random cluster): relative differences.

Run:  python bench/bench_wall.py [N ...]      (default 1000 4000; --no-check skips the comparison)
PyStokes is optional (never a project dependency), e.g. in a separate target:
  pip install cython wheel && pip install --no-build-isolation --no-deps --target /tmp/ps pystokes==2.3.2
  PYTHONPATH=/tmp/ps python bench/bench_wall.py
Threads: numba and OpenMP both use NUMBA_NUM_THREADS/OMP_NUM_THREADS (default: all cores). The numba cache is
the user's (compile time is reported for the first call, warm or cold).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numba

os.environ.setdefault("OMP_NUM_THREADS", str(numba.get_num_threads()))

import numpy as np  # noqa: E402

import _record  # noqa: E402
import particles  # noqa: E402
from particles.plane import Wall  # noqa: E402

B, ETA = 1.0, 1.0 / 6.0
MODES = ("2s", "3t", "3a", "3s", "4a")
#: PyStokes wallBounded call -> (our input, output V or Omega)
PYSTOKES_CALLS = [("mobilityTT", "F", "V"), ("mobilityTR", "T", "V"), ("propulsionT2s", "2s", "V"),
                  ("propulsionT3t", "3t", "V"), ("mobilityRT", "F", "W"), ("mobilityRR", "T", "W"),
                  ("propulsionR2s", "2s", "W"), ("propulsionR3t", "3t", "W"), ("propulsionR3a", "3a", "W"),
                  ("propulsionR4a", "4a", "W")]


def configuration(n, phi=0.05, seed=0):
    """Non-overlapping random positions (volume fraction phi) in a slab above the wall (lowest centre at
    h = 1.1 b), random forces and torques, uniaxial modes of random orientation."""
    rng = np.random.default_rng(seed)
    pos = particles.configurations.jittered_lattice(n, phi, radius=B, rng=rng)
    pos[:, 2] += 1.1 * B - pos[:, 2].min()
    modes = particles.SlipModes.uniaxial(rng.normal(size=(n, 3)), V2s=1.0, V3t=1.0, V3a=1.0, V3s=1.0, V4a=1.0,
                                         radius=B)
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
    return {"r": flat(pos), "F": flat(F), "T": flat(T), "2s": flat(two(modes.full("2s"))),
            "3t": flat(modes.full("3t")), "3a": flat(two(modes.full("3a"))), "3s": flat(three(modes.full("3s"))),
            "4a": flat(three(modes.full("4a")))}


def pystokes_all(rbm, inp, n):
    v, o = np.zeros(3 * n), np.zeros(3 * n)
    for name, key, out in PYSTOKES_CALLS:
        getattr(rbm, name)(v if out == "V" else o, inp["r"], inp[key])
    return v, o


def ours_single(wall, pos, key, F, T, modes):
    """Our (V, Omega) of one term alone."""
    if key == "F":
        return wall.rigid_body_motion(pos, forces=F)
    if key == "T":
        return wall.rigid_body_motion(pos, torques=T)
    return wall.rigid_body_motion(pos, modes=particles.SlipModes(n=len(pos), **{"V" + key: modes.full(key)}))


def compare(pystokes):
    """Relative max difference of each PyStokes wall call against our same term, per configuration."""
    wall = Wall(B, ETA)
    rng = np.random.default_rng(3)
    configs = [(f"lone h={h:g}b", np.array([[0.3, -0.2, h * B]])) for h in (1.0, 1.5, 3.0, 10.0)]
    configs += [("pair side by side h=2b, 3b apart", np.array([[0.0, 0.0, 2.0], [3.0, 0.0, 2.0]]) * B),
                ("pair stacked h=1.5b, 4b", np.array([[0.0, 0.0, 1.5], [0.0, 0.0, 4.0]]) * B),
                ("pair oblique", np.array([[0.0, 0.0, 1.2], [2.0, 1.5, 3.0]]) * B)]
    pos20, *_ = configuration(20, phi=0.1, seed=5)
    configs.append(("random N=20", pos20))
    print("\nPyStokes wallBounded vs Wall.rigid_body_motion, relative max difference |theirs - ours|/max|ours|")
    print(f"{'call':16s} " + " ".join(f"{c[0][:22]:>23s}" for c in configs))
    for name, key, out in PYSTOKES_CALLS:
        row = []
        for _, pos in configs:
            n = len(pos)
            F, T = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
            modes = particles.SlipModes.uniaxial(rng.normal(size=(n, 3)), V2s=1.0, V3t=1.0, V3a=1.0, V3s=1.0,
                                                 V4a=1.0, radius=B)
            inp = pystokes_inputs(pos, F, T, modes)
            rbm = pystokes.wallBounded.Rbm(radius=B, particles=n, viscosity=ETA)
            res = np.zeros(3 * n)
            getattr(rbm, name)(res, inp["r"], inp[key])
            theirs = res.reshape(3, n).T
            V, W = ours_single(wall, pos, key, F, T, modes)
            ours = V if out == "V" else W
            scale = np.abs(ours).max()
            row.append(np.abs(theirs - ours).max() / scale if scale > 0 else np.abs(theirs).max())
        print(f"{name:16s} " + " ".join(f"{x:23.1e}" for x in row))


def main(sizes, check=True):
    load_before = _record.load_average()
    figures = {"sizes": {}}
    wall = Wall(B, ETA)
    print(f"numba threads: {numba.get_num_threads()}, OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}")
    print("load average:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    pos, F, T, modes = configuration(8)
    t0 = time.perf_counter()
    wall.rigid_body_motion(pos, forces=F, torques=T, modes=modes)
    figures["first_call_s"] = time.perf_counter() - t0
    print(f"first call (compile or cache load + run, N=8): {figures['first_call_s']:.2f} s")
    try:
        import pystokes
    except ImportError:
        pystokes = None
        print("PyStokes not installed: smolu timings only")
    for n in (100, 200):  # the old numpy image path
        pos, F, T, modes = configuration(n)
        new, _ = best_of(lambda: wall.rigid_body_motion(pos, forces=F, torques=T, modes=modes), 5)
        old, _ = best_of(lambda: (wall._bulk.rigid_body_motion(pos, forces=F, torques=T, modes=modes),
                                  wall._images(pos, F, T, modes, compiled=False)), 1)
        print(f"N={n:5d}  compiled {new * 1e3:9.2f} ms  old numpy images {old * 1e3:9.1f} ms  ratio {old / new:7.1f}x")
        figures[f"numpy_images_N{n}"] = {"compiled_s": new, "numpy_s": old, "ratio": old / new}
    for n in sizes:
        pos, F, T, modes = configuration(n)
        reps = 10 if n <= 1000 else 4
        ours = lambda: wall.rigid_body_motion(pos, forces=F, torques=T, modes=modes)  # noqa: E731
        ours()
        t_ours, t_theirs = [], []
        if pystokes is not None:
            rbm = pystokes.wallBounded.Rbm(radius=B, particles=n, viscosity=ETA)
            inp = pystokes_inputs(pos, F, T, modes)
            pystokes_all(rbm, inp, n)
        for _ in range(reps):  # interleaved: a slow spell of the machine hits both
            t_ours.append(best_of(ours, 1)[0])
            if pystokes is not None:
                t_theirs.append(best_of(lambda: pystokes_all(rbm, inp, n), 1)[0])
        a = min(t_ours)
        figures["sizes"][n] = {"smolu": _record.summary(t_ours), "ns_per_pair": a / n**2 * 1e9}
        line = f"N={n:5d}  smolu {a * 1e3:9.2f} ms (median {np.median(t_ours) * 1e3:.2f}; {a / n**2 * 1e9:.1f} ns/pair)"
        if pystokes is not None:
            c = min(t_theirs)
            figures["sizes"][n].update(pystokes=_record.summary(t_theirs), ratio_min=c / a,
                                       ratio_median=float(np.median(t_theirs) / np.median(t_ours)))
            line += (f"  PyStokes wallBounded {c * 1e3:9.2f} ms (median {np.median(t_theirs) * 1e3:.2f})"
                     f"  ratio {c / a:5.2f}x (medians {np.median(t_theirs) / np.median(t_ours):5.2f}x)")
        print(line, flush=True)
    print("load average:", subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip())
    _record.record(__file__, figures, load_before)
    if pystokes is not None and check:
        compare(pystokes)


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:] if not a.startswith("--")]
    main(args or [1000, 4000], check="--no-check" not in sys.argv)
