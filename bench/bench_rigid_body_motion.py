"""Benchmark: Unbounded.rigid_body_motion (the compiled O(N^2) pair sums of particles._unbounded_kernels)
against measured floors, its cold first call, and PyStokes 2.3.2, same machine, same run, same threads.

Figures:

* **cold first call**: a fresh subprocess with an empty numba cache (a new temporary ``NUMBA_CACHE_DIR``) imports
  particles, builds Unbounded and makes one call at N = 100 (forces, torques and every slip mode; and forces
  only), import and call timed separately;
* **ns per pair at N = 4000** (N^2 pairs, the self pair included as in every loop here) of the pair sums alone
  (``rigid_body_kernel``) for forces only, forces + torques and all terms, each taken alternately with two
  floors compiled here with the same numba threads and fastmath flags (SAFE_FASTMATH):
  the *minimal floor*, a loop over receivers (on the kernel's own threads and receiver chunks) whose inner
  loop over sources has the same sqrt and
  division count per pair as the kernel (one of each) and the fewest flops that accumulate a 3-vector
  (3 sub, 5 for r^2, 3 mul + 3 add), and the *input floor*, the same loop that also reads every source
  component the configuration reads and multiply-adds each once into 6 accumulators (the kernel cannot read
  less). The flops per pair of the kernel are counted from its source (mul, add, sub each 1; a fused
  multiply-add 2), printed beside the floors';
* **public call** ``rigid_body_motion`` (pair sums + one-body terms + overlap correction) at N = 100, 1000, 4000
  against the sum of the PyStokes calls computing the same terms (mobilityTT/TR/RT/RR,
  propulsionT2s/T3t/T3a/T3s/T4a, propulsionR2s/R3a/R3s/R4a), and operator for operator at N = 2000: each
  single-term call of ours (it gives V and Omega at once) against the PyStokes calls of that term (e.g.
  forces: mobilityTT + mobilityRT; each PyStokes operator timed too).

All timings: ``_record.interleaved`` (alternating), min and median; the run is appended to
bench/records/bench_rigid_body_motion.json with the load average before and after.

Run:  python bench/bench_rigid_body_motion.py [--quick]     (--quick: N <= 1000 only)
PyStokes is optional: pip install cython wheel && pip install --no-build-isolation pystokes==2.3.2
Threads: numba and OpenMP both use NUMBA_NUM_THREADS/OMP_NUM_THREADS (default: all cores); the script sets
OMP_NUM_THREADS to numba's thread count so both use the same.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

import numba  # noqa: E402

os.environ.setdefault("OMP_NUM_THREADS", str(numba.get_num_threads()))

import numpy as np  # noqa: E402

import _record  # noqa: E402
import particles  # noqa: E402
from particles import _unbounded_kernels as K  # noqa: E402
from particles._jit import SAFE_FASTMATH  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
B, ETA = 1.0, 1.0 / 6.0
PYSTOKES_METHODS = [("mobilityTT", "F"), ("mobilityTR", "T"), ("propulsionT2s", "2s"), ("propulsionT3t", "3t"),
                    ("propulsionT3a", "3a"), ("propulsionT3s", "3s"), ("propulsionT4a", "4a"),
                    ("mobilityRT", "F"), ("mobilityRR", "T"), ("propulsionR2s", "2s"), ("propulsionR3a", "3a"),
                    ("propulsionR3s", "3s"), ("propulsionR4a", "4a")]
TERMS = ("F", "T", "2s", "3t", "3a", "3s", "4a")
#: source rows read per pair (positions 3 + the SoA rows of each term)
ROWS = {"F": 3, "T": 3, "2s": 6, "3t": 3, "3a": 6, "3s": 10, "4a": 10}
#: flops per pair of _pair_rows counted from its source (mul/add/sub 1, so an FMA 2): the shared part (two
#: passes: 3 sub + 5 for r^2, then 3 sub again and 1/r^2, 1/r^3, 1/r^5: 14; 1/r^7: 1 more), each term, the
#: products x x shared by 3s and 4a (9), and the merged slip parts (the multiples of x and the vectors crossed
#: with x of all slip terms are summed before one x and one cross product: 6 for cv x, 12 for x cross pw,
#: 18 for x cross pv and cw x); sqrt and division: one each per pair in every configuration. Pass 1 also
#: counts pairs closer than 2b (2 compares, an and, an integer add: not counted)
FLOPS_SHARED, FLOPS_R7, FLOPS_XX = 14, 1, 9
FLOPS = {"F": 37, "T": 35, "2s": 39, "3t": 15, "3a": 36, "3s": 59, "4a": 56}
CONFIGS = {"forces": ("F",), "forces+torques": ("F", "T"), "all": TERMS}
FLOOR_MIN_FLOPS = 14  # 3 sub, 5 for r^2, 3 mul + 3 add


def kernel_flops(terms) -> int:
    t = set(terms)
    f = FLOPS_SHARED + sum(FLOPS[k] for k in terms)
    f += FLOPS_R7 if t & {"3a", "3s", "4a"} else 0
    f += FLOPS_XX if t & {"3s", "4a"} else 0
    f += 6 if t & {"2s", "3t", "3s"} else 0
    f += 12 if t & {"2s", "3s"} else 0
    return f + (18 if t & {"3a", "4a"} else 0)


def input_floor_flops(terms) -> int:
    return 8 + 2 * sum(ROWS[t] for t in terms)  # 3 sub + 5 for r^2, one multiply-add per source component


# ----------------------------------------------------------------------------------------------- floors
# The floors run on the kernel's own threads (particles._threads.run_chunks over serial nogil loops, the same
# receiver chunks as rigid_body_kernel): as OpenMP prange loops they left numba's OpenMP workers spinning into
# the next call of the kernel, which then ran 1.01-1.3x slower right after a floor than alone (forces at
# N = 4000, six runs at load 0.7: 1.43-1.72 against 1.10-1.61 ns/pair), an artefact of mixing two thread pools
# in one timing loop.
@numba.njit(fastmath=SAFE_FASTMATH, cache=True, nogil=True)
def _floor_minimal_rows(i0, i1, x, y, z, f, out):
    """One sqrt and one division per pair, the fewest flops accumulating a 3-vector (receivers i0..i1)."""
    n = x.shape[0]
    for i in range(i0, i1):
        xi, yi, zi = x[i], y[i], z[i]
        vx = vy = vz = 0.0
        for j in range(n):
            dx = xi - x[j]
            dy = yi - y[j]
            dz = zi - z[j]
            r2 = dx * dx + dy * dy + dz * dz
            idr = 1.0 / math.sqrt(r2) if r2 > 0.0 else 0.0
            vx += idr * f[0, j]
            vy += idr * f[1, j]
            vz += idr * f[2, j]
        out[0, i] = vx
        out[1, i] = vy
        out[2, i] = vz


def floor_minimal(x, y, z, f, out):
    """:func:`_floor_minimal_rows` over all receivers on the kernel's threads."""
    K._run_rows(x.shape[0], lambda i0, i1: _floor_minimal_rows(i0, i1, x, y, z, f, out))


@numba.njit(fastmath=SAFE_FASTMATH, cache=True, nogil=True)
def _floor_input_rows(i0, i1, x, y, z, f, t, e2s, v3t, a3a, s3s, b4a, out):
    """The minimal floor reading every source component of the configuration once (None: not read)."""
    n = x.shape[0]
    for i in range(i0, i1):
        xi, yi, zi = x[i], y[i], z[i]
        v0 = v1 = v2 = v3 = v4 = v5 = 0.0
        for j in range(n):
            dx = xi - x[j]
            dy = yi - y[j]
            dz = zi - z[j]
            r2 = dx * dx + dy * dy + dz * dz
            idr = 1.0 / math.sqrt(r2) if r2 > 0.0 else 0.0
            if f is not None:
                v0 += idr * f[0, j]
                v1 += idr * f[1, j]
                v2 += idr * f[2, j]
            if t is not None:
                v3 += idr * t[0, j]
                v4 += idr * t[1, j]
                v5 += idr * t[2, j]
            if e2s is not None:
                v0 += idr * e2s[0, j]
                v1 += idr * e2s[1, j]
                v2 += idr * e2s[2, j]
                v3 += idr * e2s[3, j]
                v4 += idr * e2s[4, j]
                v5 += idr * e2s[5, j]
            if v3t is not None:
                v0 += idr * v3t[0, j]
                v1 += idr * v3t[1, j]
                v2 += idr * v3t[2, j]
            if a3a is not None:
                v0 += idr * a3a[0, j]
                v1 += idr * a3a[1, j]
                v2 += idr * a3a[2, j]
                v3 += idr * a3a[3, j]
                v4 += idr * a3a[4, j]
                v5 += idr * a3a[5, j]
            if s3s is not None:
                v0 += idr * s3s[0, j]
                v1 += idr * s3s[1, j]
                v2 += idr * s3s[2, j]
                v3 += idr * s3s[3, j]
                v4 += idr * s3s[4, j]
                v5 += idr * s3s[5, j]
                v0 += idr * s3s[6, j]
                v1 += idr * s3s[7, j]
                v2 += idr * s3s[8, j]
                v3 += idr * s3s[9, j]
            if b4a is not None:
                v0 += idr * b4a[0, j]
                v1 += idr * b4a[1, j]
                v2 += idr * b4a[2, j]
                v3 += idr * b4a[3, j]
                v4 += idr * b4a[4, j]
                v5 += idr * b4a[5, j]
                v0 += idr * b4a[6, j]
                v1 += idr * b4a[7, j]
                v2 += idr * b4a[8, j]
                v3 += idr * b4a[9, j]
        out[0, i] = v0
        out[1, i] = v1
        out[2, i] = v2
        out[3, i] = v3
        out[4, i] = v4
        out[5, i] = v5


def floor_input(x, y, z, f, t, e2s, v3t, a3a, s3s, b4a, out):
    """:func:`_floor_input_rows` over all receivers on the kernel's threads."""
    K._run_rows(x.shape[0], lambda i0, i1: _floor_input_rows(i0, i1, x, y, z, f, t, e2s, v3t, a3a, s3s, b4a, out))


# ----------------------------------------------------------------------------------------------- inputs
def configuration(n, phi=0.05, seed=0):
    """Non-overlapping random positions (volume fraction phi), forces, torques, uniaxial modes."""
    rng = np.random.default_rng(seed)
    pos = particles.configurations.jittered_lattice(n, phi, radius=B, rng=rng)
    ori = rng.normal(size=(n, 3))
    modes = particles.SlipModes.uniaxial(ori, vs=1.0, ws=0.3, V2s=1.0, V3t=1.0, V3a=1.0, V3s=1.0, V4a=1.0, radius=B)
    return pos, rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), modes, ori


def single_term(term, F, T, ori):
    """Keyword arguments of a rigid_body_motion call with only ``term``."""
    if term == "F":
        return {"forces": F}
    if term == "T":
        return {"torques": T}
    amps = {"V" + term: 1.0}
    return {"modes": particles.SlipModes.uniaxial(ori, radius=B, **amps)}


def pystokes_inputs(pos, F, T, modes):
    flat = lambda a: np.ascontiguousarray(np.asarray(a).T).ravel()  # noqa: E731  [x1..xN, y1..yN, ...]
    # PyStokes compact orders: 2s/3a (xx, yy, xy, xz, yz); 3s/4a (xxx, yyy, xxy, xxz, xyy, xyz, yyz)
    two = lambda t: np.stack([t[:, 0, 0], t[:, 1, 1], t[:, 0, 1], t[:, 0, 2], t[:, 1, 2]], 1)  # noqa: E731
    three = lambda t: np.stack([t[:, 0, 0, 0], t[:, 1, 1, 1], t[:, 0, 0, 1], t[:, 0, 0, 2], t[:, 0, 1, 1],  # noqa: E731
                                t[:, 0, 1, 2], t[:, 1, 1, 2]], 1)
    return {"r": flat(pos), "F": flat(F), "T": flat(T), "2s": flat(two(modes.full("2s"))), "3t": flat(modes.full("3t")),
            "3a": flat(two(modes.full("3a"))), "3s": flat(three(modes.full("3s"))), "4a": flat(three(modes.full("4a")))}


def pystokes_call(rbm, inp, n, names):
    def go():
        v, o = np.zeros(3 * n), np.zeros(3 * n)
        for name, key in PYSTOKES_METHODS:
            if name in names:
                getattr(rbm, name)(v if name.startswith(("mobilityT", "propulsionT")) else o, inp["r"], inp[key])
        return v, o
    return go


def fmt(s, scale=1e3, unit="ms"):
    return f"{s['min'] * scale:8.2f} {unit} (median {s['median'] * scale:.2f})"


# ----------------------------------------------------------------------------------------------- parts
COLD = textwrap.dedent("""
    import sys, time
    t0 = time.perf_counter()
    import numpy as np
    import particles
    t1 = time.perf_counter()
    fluid = particles.Unbounded(radius=1.0, viscosity=1.0 / 6.0)
    rng = np.random.default_rng(0)
    n = 100
    pos = particles.configurations.jittered_lattice(n, 0.05, radius=1.0, rng=rng)
    F, T = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    modes = particles.SlipModes.uniaxial(rng.normal(size=(n, 3)), vs=1.0, V2s=1.0, V3t=1.0, V3a=1.0, V3s=1.0,
                                         V4a=1.0, radius=1.0)
    kw = dict(forces=F, torques=T, modes=modes) if sys.argv[1] == "all" else dict(forces=F)
    t2 = time.perf_counter()
    fluid.rigid_body_motion(pos, **kw)
    t3 = time.perf_counter()
    fluid.rigid_body_motion(pos, **kw)
    t4 = time.perf_counter()
    print(t1 - t0, t3 - t2, t4 - t3)
""")


def cold_start(which: str) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=tempfile.mkdtemp(prefix="smolu-bench-numba-"))
    out = subprocess.run([sys.executable, "-c", COLD, which], capture_output=True, text=True, env=env, cwd=ROOT,
                         check=True).stdout.split()
    imp, first, second = map(float, out[-3:])
    return {"import_s": imp, "first_call_s": first, "second_call_s": second}


def pair_sums(n: int, repeats: int) -> dict:
    """ns/pair of rigid_body_kernel per configuration against the two floors, all alternating."""
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    pos, F, T, modes, ori = configuration(n)
    args, _ = fluid._kernel_args(F, T, modes)
    P = np.ascontiguousarray(pos.T)
    x, y, z = (np.ascontiguousarray(P[c]) for c in range(3))
    vel, omg, o3, o6 = np.zeros((3, n)), np.zeros((3, n)), np.zeros((3, n)), np.zeros((6, n))
    fns = {"floor minimal": lambda: floor_minimal(x, y, z, args[0], o3)}
    for name, terms in CONFIGS.items():
        flags = np.array([int(t in terms) for t in TERMS])
        src = [a if t in terms else None for t, a in zip(TERMS, args)]
        fns[f"floor input {name}"] = (lambda src=src: floor_input(x, y, z, *src, o6))
        fns[f"kernel {name}"] = (lambda flags=flags: K.rigid_body_kernel(P, *args, flags, B, ETA, vel, omg))
    ts = _record.interleaved(fns, repeats=repeats, warmup=1)
    res = {k: _record.summary(v) for k, v in ts.items()}
    pairs = n * n
    fl = res["floor minimal"]["min"]
    print(f"\npair sums at N = {n} ({pairs:.2e} pairs; ns/pair = min (median); 1 sqrt + 1 div per pair everywhere)")
    print(f"  {'':26s} {'ns/pair':>16s} {'flops':>6s}  {'/ minimal floor':>15s} {'/ input floor':>13s}")
    print(f"  {'floor minimal':26s} {fl / pairs * 1e9:7.2f} ({res['floor minimal']['median'] / pairs * 1e9:6.2f}) "
          f"{FLOOR_MIN_FLOPS:6d}")
    out = {"n": n, "floor_minimal_ns": fl / pairs * 1e9, "floor_minimal_flops": FLOOR_MIN_FLOPS, "configs": {}}
    for name, terms in CONFIGS.items():
        k, fi = res[f"kernel {name}"], res[f"floor input {name}"]
        print(f"  {'floor input ' + name:26s} {fi['min'] / pairs * 1e9:7.2f} ({fi['median'] / pairs * 1e9:6.2f}) "
              f"{input_floor_flops(terms):6d}  {fi['min'] / fl:14.2f}x")
        print(f"  {'kernel ' + name:26s} {k['min'] / pairs * 1e9:7.2f} ({k['median'] / pairs * 1e9:6.2f}) "
              f"{kernel_flops(terms):6d}  {k['min'] / fl:14.2f}x {k['min'] / fi['min']:12.2f}x")
        out["configs"][name] = {"kernel_ns": k["min"] / pairs * 1e9, "kernel_median_ns": k["median"] / pairs * 1e9,
                                "kernel_flops": kernel_flops(terms), "input_floor_ns": fi["min"] / pairs * 1e9,
                                "input_floor_flops": input_floor_flops(terms),
                                "ratio_minimal_floor": k["min"] / fl, "ratio_input_floor": k["min"] / fi["min"]}
    return out


def public_calls(sizes, pystokes) -> dict:
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    out = {}
    print("\nrigid_body_motion (forces, torques, all modes) against the sum of the 13 PyStokes calls")
    for n in sizes:
        pos, F, T, modes, ori = configuration(n)
        reps = 10 if n <= 1000 else 2
        fns = {"smolu": lambda: fluid.rigid_body_motion(pos, forces=F, torques=T, modes=modes)}
        if pystokes is not None:
            rbm = pystokes.unbounded.Rbm(radius=B, particles=n, viscosity=ETA)
            inp = pystokes_inputs(pos, F, T, modes)
            fns["PyStokes"] = pystokes_call(rbm, inp, n, {m for m, _ in PYSTOKES_METHODS})
        res = {k: _record.summary(v) for k, v in _record.interleaved(fns, repeats=reps, warmup=1).items()}
        line = f"  N={n:5d}  smolu {fmt(res['smolu'])}"
        out[n] = {"smolu": res["smolu"]}
        if pystokes is not None:
            ratio = res["PyStokes"]["min"] / res["smolu"]["min"]
            line += f"  PyStokes {fmt(res['PyStokes'])}  PyStokes/smolu {ratio:5.2f}x"
            out[n].update(pystokes=res["PyStokes"], ratio=ratio)
            v, o = pystokes_call(rbm, inp, n, {"mobilityTT", "mobilityTR", "mobilityRT", "mobilityRR"})()
            V, W = fluid.rigid_body_motion(pos, forces=F, torques=T)
            ev = np.abs(v.reshape(3, n).T - V).max() / np.abs(V).max()
            ew = np.abs(o.reshape(3, n).T - W).max() / np.abs(W).max()
            line += f"  mobility rel. diff {max(ev, ew):.1e}"  # PyStokes hard-codes pi to 12 digits
        print(line, flush=True)
    return out


def per_operator(n, pystokes) -> dict:
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    pos, F, T, modes, ori = configuration(n)
    rbm = pystokes.unbounded.Rbm(radius=B, particles=n, viscosity=ETA)
    inp = pystokes_inputs(pos, F, T, modes)
    fns = {}
    for term in TERMS:
        kw = single_term(term, F, T, ori)
        fns[f"smolu {term}"] = (lambda kw=kw: fluid.rigid_body_motion(pos, **kw))
        for name, key in PYSTOKES_METHODS:
            if key == term:
                fns[name] = pystokes_call(rbm, inp, n, {name})
    res = {k: _record.summary(v) for k, v in _record.interleaved(fns, repeats=5, warmup=1).items()}
    print(f"\noperator for operator at N = {n}: one term of ours (V and Omega) against PyStokes' calls of that term")
    out = {}
    for term in TERMS:
        names = [m for m, k in PYSTOKES_METHODS if k == term]
        theirs = sum(res[m]["min"] for m in names)
        ours = res[f"smolu {term}"]["min"]
        each = ", ".join(f"{m} {res[m]['min'] * 1e3:.2f}" for m in names)
        print(f"  {term:3s} smolu {fmt(res[f'smolu {term}'])}   PyStokes {theirs * 1e3:8.2f} ms ({each})  "
              f"PyStokes/smolu {theirs / ours:5.2f}x")
        out[term] = {"smolu": res[f"smolu {term}"], **{m: res[m] for m in names}, "ratio": theirs / ours}
    return out


def main(argv):
    quick = "--quick" in argv
    load_before = _record.load_average()
    print(f"numba threads: {numba.get_num_threads()}, OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}, "
          f"load average {load_before}")
    figures = {"cold": {}}
    for which in ("all", "forces"):
        c = cold_start(which)
        figures["cold"][which] = c
        print(f"cold start ({which}, empty numba cache, N = 100): import {c['import_s']:.2f} s, first call "
              f"{c['first_call_s']:.2f} s, second call {c['second_call_s'] * 1e3:.2f} ms")
    figures["pairs"] = pair_sums(1000 if quick else 4000, repeats=10)
    try:
        import pystokes
    except ImportError:
        pystokes = None
        print("PyStokes not installed: smolu timings only")
    figures["public"] = public_calls([100, 1000] if quick else [100, 1000, 4000], pystokes)
    if pystokes is not None:
        figures["per_operator"] = per_operator(1000 if quick else 2000, pystokes)
    _record.record(__file__, figures, load_before)


if __name__ == "__main__":
    main(sys.argv[1:])
