"""Benchmark and cross-check: FreeSurface (plane z = 0, fluid z > 0, images = mirror spheres) against PyStokes
2.3.2 ``pystokes.interface`` (its default ``ll = 0``, viscosity ratio zero: the free surface; same half space,
boundary z = 0, layout ``[x1..xN, y1..yN, z1..zN]``).

1. Every deterministic ``interface.Rbm`` call (mobilityTT/TR/RT/RR, propulsionT2s/T3t/R2s/R3t) against the same
   term of FreeSurface.rigid_body_motion: a lone sphere at several heights, pairs, a random cluster. Amplitudes:
   "raw" passes our tensors unchanged (as bench_wall.py does); "unb-matched" rescales them so that
   ``pystokes.unbounded`` equals ``Unbounded`` (``S = -5/7 V^(2s)``, ``D = V^(3t)/9``, checked here); the interface
   module itself follows ours for 2s (self term, pair sign) and pystokes.unbounded for 3t (IFACE). For the pairs
   each term is split into the direct part (the pair lifted to H = 1e6 b, where the images vanish) and the image
   part (total minus lifted), at b = 1 and b = 2 (b = 1 hides errors in powers of b).
2. Which side is right: the free-surface self mobilities (reference), the boundary conditions u_z = 0 and
   d_z u_x = d_z u_y = 0 on z = 0 of FreeSurface.flow and of PyStokes ``interface.Flow``, our image motion
   recomputed as the Faxen laws (surface quadrature) of the mirror spheres' flows, reciprocity and positivity
   of both grand mobilities, the one-sphere noise covariance of PyStokes against 2 kT mu (kT = 1).
3. Timing: one FreeSurface.rigid_body_motion with F, T and all slip modes (2s, 3t, 3a, 3s, 4a) against the sum
   of the eight PyStokes interface calls (it has no 3a, 3s, 4a and R2s/R3t are one-body only: less work).

Run:  python bench/bench_free_surface.py [N ...]     (default 1000 4000; --no-check: timings only)
PyStokes is optional (never a project dependency), e.g. in a separate target:
  pip install cython wheel && pip install --no-build-isolation --no-deps --target /tmp/ps pystokes==2.3.2
  PYTHONPATH=/tmp/ps python bench/bench_free_surface.py
Threads: numba and OpenMP both use NUMBA_NUM_THREADS/OMP_NUM_THREADS (default: all cores).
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
from particles.modes import MODES  # noqa: E402
from particles.plane import FreeSurface  # noqa: E402
from particles.quadrature import sphere_quadrature, surface_average  # noqa: E402

try:
    import pystokes.interface
    import pystokes.unbounded
except ImportError as exc:
    sys.exit(f"bench_free_surface.py needs PyStokes 2.3.2 ({exc}). Install it apart from the project:\n"
             "  pip install cython wheel && pip install --no-build-isolation --no-deps --target /tmp/ps "
             "pystokes==2.3.2\nthen run with PYTHONPATH=/tmp/ps")

ETA = 1.0 / 6.0
ALL_MODES = ("2s", "3t", "3a", "3s", "4a")
#: PyStokes interface call -> (our input, output V or W)
CALLS = [("mobilityTT", "F", "V"), ("mobilityTR", "T", "V"), ("propulsionT2s", "2s", "V"),
         ("propulsionT3t", "3t", "V"), ("mobilityRT", "F", "W"), ("mobilityRR", "T", "W"),
         ("propulsionR2s", "2s", "W"), ("propulsionR3t", "3t", "W")]
#: PyStokes amplitude per ours: MATCH makes pystokes.unbounded == Unbounded (2s: sign and 28/20; 3t: 9); IFACE is
#: the interface module's own (its 2s self term and pair sign follow ours, its 3t pair term pystokes.unbounded)
MATCH, IFACE, RAW = {"2s": -5.0 / 7.0, "3t": 1.0 / 9.0}, {"2s": 1.0, "3t": 1.0 / 9.0}, {"2s": 1.0, "3t": 1.0}
H_LIFT = 1e6


def uptime():
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def configuration(n, b=1.0, phi=0.05, seed=0):
    """Random non-overlapping cluster (lowest centre at 1.1 b), forces, torques, uniaxial modes."""
    rng = np.random.default_rng(seed)
    pos = particles.configurations.jittered_lattice(n, phi, radius=b, rng=rng)
    pos[:, 2] += 1.1 * b - pos[:, 2].min()
    return pos, *sources(n, rng, b)


def sources(n, rng, b=1.0):
    modes = particles.SlipModes.uniaxial(rng.normal(size=(n, 3)), **{"V" + m: 1.0 for m in ALL_MODES}, radius=b)
    return rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), modes


def flat(a):
    return np.ascontiguousarray(np.asarray(a, float).T).ravel()  # (n, k) -> [c1 of all, c2 of all, ...]


def ps_2s(s):
    return np.stack([s[:, 0, 0], s[:, 1, 1], s[:, 0, 1], s[:, 0, 2], s[:, 1, 2]], 1)  # PyStokes order


def ps_inputs(pos, F, T, modes, amp=IFACE):
    """PyStokes arrays (layout [x1..xN, y1..yN, ...]), 2s and 3t amplitudes times ``amp``."""
    return {"r": flat(pos), "F": flat(F), "T": flat(T), "2s": flat(ps_2s(modes.full("2s") * amp["2s"])),
            "3t": flat(modes.full("3t") * amp["3t"])}


def ps_term(module, name, pos, inp, b):
    rbm = getattr(pystokes, module).Rbm(radius=b, particles=len(pos), viscosity=ETA)
    out = np.zeros(3 * len(pos))
    getattr(rbm, name)(out, inp["r"], inp[dict((c, k) for c, k, _ in CALLS)[name]])
    return out.reshape(3, -1).T


def our_term(geom, pos, key, out, F, T, modes):
    if key == "F":
        V, W = geom.rigid_body_motion(pos, forces=F)
    elif key == "T":
        V, W = geom.rigid_body_motion(pos, torques=T)
    else:
        V, W = geom.rigid_body_motion(pos, modes=particles.SlipModes(n=len(pos), **{"V" + key: modes.full(key)}))
    return V if out == "V" else W


def rel(theirs, ours):
    scale = np.abs(ours).max()
    if scale > 0:
        return f"{np.abs(theirs - ours).max() / scale:9.1e}"
    a = np.abs(theirs).max()
    return "     both 0" if a == 0 else f" abs {a:7.1e}"


def table(title, labels, rows):
    print(f"\n{title}\n{'':26s}" + "".join(f"{lab:>11s}" for lab in labels))
    for name, cells in rows:
        print(f"{name:26s}" + "".join(f"{c:>11s}" for c in cells))


def compare():
    rng = np.random.default_rng(3)
    lone = [(f"h={h:g}b", np.array([[0.3, -0.2, h]])) for h in (1.0, 1.5, 3.0, 10.0)]
    pairs = [("side", np.array([[0.0, 0.0, 2.0], [3.0, 0.0, 2.0]])),
             ("stacked", np.array([[0.0, 0.0, 1.5], [0.0, 0.0, 4.0]])),
             ("oblique", np.array([[0.0, 0.0, 1.2], [2.0, 1.5, 3.0]])),
             ("N=20", configuration(20, phi=0.1, seed=5)[0])]
    data = {lab: (pos, *sources(len(pos), rng)) for lab, pos in lone + pairs}
    fs = FreeSurface(1.0, ETA)

    # the amplitude match, in unbounded space
    pos, F, T, modes = data["N=20"]
    ub = particles.Unbounded(radius=1.0, viscosity=ETA)
    diffs = [rel(ps_term("unbounded", c, pos, ps_inputs(pos, F, T, modes, MATCH), 1.0),
                 our_term(ub, pos, k, o, F, T, modes)).strip() for c, k, o in CALLS[:3] + CALLS[4:7]]
    print("\npystokes.unbounded vs Unbounded, N=20, unb-matched 2s and 3t: rel. diff "
          + ", ".join(f"{c} {d}" for (c, _, _), d in zip(CALLS[:3] + CALLS[4:7], diffs)))

    rows = []
    for name, key, out in CALLS:
        for tag, amp in ([("", RAW)] if key not in MATCH else [(" raw", RAW), (" unb-matched", MATCH)]):
            cells = [rel(ps_term("interface", name, p, ps_inputs(p, F, T, m, amp), 1.0),
                         our_term(fs, p, key, out, F, T, m)) for p, F, T, m in data.values()]
            rows.append((name + tag, cells))
    table("Totals, PyStokes interface (ll=0) vs FreeSurface.rigid_body_motion, b = 1: |theirs - ours|/max|ours|",
          list(data), rows)

    # direct / image split, b = 1 and b = 2 (positions scaled by b)
    cases = [(lab, 1.0) for lab, _ in pairs] + [("oblique", 2.0)]
    rows = []
    for name, key, out in CALLS:
        d_cells, i_cells = [], []
        for lab, b in cases:
            pos, F, T, modes = data[lab]
            pos = pos * b
            if b != 1.0:
                modes = sources(len(pos), np.random.default_rng(0), b)[2]
            geom, lift = FreeSurface(b, ETA), pos + [0.0, 0.0, H_LIFT * b]
            th, th_l = (ps_term("interface", name, p, ps_inputs(p, F, T, modes), b) for p in (pos, lift))
            us, us_l = (our_term(geom, p, key, out, F, T, modes) for p in (pos, lift))
            d_cells.append(rel(th_l, us_l))
            i_cells.append(rel(th - th_l, us - us_l))
        rows += [(name + " direct", d_cells), (name + " image", i_cells)]
    table("Pairs split: direct = lifted to H = 1e6 b; image = total - lifted (amplitudes IFACE: 2s raw, 3t/9)",
          [lab if b == 1 else f"obl. b={b:g}" for lab, b in cases], rows)


def check_self_mobility():
    fs, hs = FreeSurface(1.0, ETA), np.array([1.0, 1.1, 1.5, 2.0, 3.0, 10.0])
    ref_par, ref_perp = 1 + 3 / 8 / hs + 1 / 16 / hs**3, 1 - 3 / 4 / hs + 1 / 8 / hs**3
    ours = fs.self_mobility(np.stack([np.zeros_like(hs), np.zeros_like(hs), hs], 1)) / fs.mu_t
    theirs = np.zeros((len(hs), 3))
    for k, h in enumerate(hs):
        for c in range(3):
            v, e = np.zeros(3), np.zeros(3)
            e[c] = 1.0
            pystokes.interface.Rbm(radius=1.0, particles=1, viscosity=ETA).mobilityTT(v, np.array([0.0, 0.0, h]), e)
            theirs[k, c] = v[c] / fs.mu_t
    print("\nSelf mobility vs mu_par/mu0 = 1 + 3/8 b/h + 1/16 (b/h)^3, mu_perp/mu0 = 1 - 3/4 b/h + 1/8 (b/h)^3, "
          f"h/b in {hs.tolist()}: max |dev| ours par {np.abs(ours[:, 0, 0] - ref_par).max():.1e} "
          f"perp {np.abs(ours[:, 2, 2] - ref_perp).max():.1e}; PyStokes par {np.abs(theirs[:, 0] - ref_par).max():.1e} "
          f"perp {np.abs(theirs[:, 2] - ref_perp).max():.1e}")


def ps_flow(kind, pts, pos, arr, b):
    """PyStokes interface.Flow; flowField2a swaps its point and particle loops, so it gets Nt == N (the extra
    particles, far away, carry no torque)."""
    pts, pos, arr = np.asarray(pts), np.asarray(pos), np.asarray(arr)
    n = len(pos)
    if kind == "2a":
        m = len(pts)
        pos = np.concatenate([pos, np.column_stack([np.zeros(m - n), np.zeros(m - n), 1e9 + np.arange(m - n)])])
        arr = np.concatenate([arr, np.zeros((m - n, 3))])
        n = m
    flow = pystokes.interface.Flow(radius=b, particles=n, viscosity=ETA, gridpoints=len(pts))
    vv = np.zeros(3 * len(pts))
    getattr(flow, {"F": "flowField1s", "2a": "flowField2a", "2s": "flowField2s", "3t": "flowField3t"}[kind])(
        vv, flat(pts), flat(pos), flat(arr))
    return vv.reshape(3, -1).T


def check_flows():
    """u_z and d_z u_par on z = 0 (second-order one-sided differences), relative to the unbounded flow of the
    same sources there; and PyStokes Flow against FreeSurface.flow in the fluid (IFACE amplitudes)."""
    b, d = 1.0, 1e-4
    fs, ub = FreeSurface(b, ETA), particles.Unbounded(radius=b, viscosity=ETA)
    pos = np.array([[0.0, 0.0, 1.5], [2.0, 1.0, 2.5]])
    F, T, modes = sources(2, np.random.default_rng(7), b)
    g = np.linspace(-4, 4, 9)
    plane = np.array([[x, y, 0.0] for x in g for y in g])
    fluid = np.array([[x, y, z] for x in g[::2] for y in g[::2] for z in (0.5, 4.0, 6.0)])
    src = {"F": dict(forces=F), "2a": dict(torques=T)}
    src.update({m: dict(modes=particles.SlipModes(n=2, **{"V" + m: modes.full(m)})) for m in ALL_MODES})
    ps_arr = {"F": F, "2a": T, "2s": ps_2s(modes.full("2s") * IFACE["2s"]), "3t": modes.full("3t") * IFACE["3t"]}

    def bc(flow):
        u0, u1, u2 = (flow(plane + [0.0, 0.0, k * d]) for k in range(3))
        return u0[:, 2], (-3 * u0[:, :2] + 4 * u1[:, :2] - u2[:, :2]) / (2 * d)

    print("\nBoundary conditions on z = 0, max|u_z| and max|d_z u_x, d_z u_y| / the same of the unbounded flow")
    print(f"{'source':8s}{'ours u_z':>11s}{'ours d_z':>11s}{'PyS u_z':>11s}{'PyS d_z':>11s}{'PyS vs ours':>13s}")
    for kind, kw in src.items():
        uz0, dz0 = bc(lambda p: ub.flow(p, pos, **kw))
        uz, dz = bc(lambda p: fs.flow(p, pos, **kw))
        line = f"{kind:8s}{np.abs(uz).max() / np.abs(uz0).max():11.1e}{np.abs(dz).max() / np.abs(dz0).max():11.1e}"
        if kind in ps_arr:
            puz, pdz = bc(lambda p: ps_flow(kind, p, pos, ps_arr[kind], b))
            ours = fs.flow(fluid, pos, **kw)
            line += (f"{np.abs(puz).max() / np.abs(uz0).max():11.1e}{np.abs(pdz).max() / np.abs(dz0).max():11.1e}"
                     f"{rel(ps_flow(kind, fluid, pos, ps_arr[kind], b), ours):>13s}")
        print(line)


def take(modes, idx):
    return particles.SlipModes(n=len(idx), **{"V" + m: modes.full(m)[idx] for m in MODES if np.any(modes.compact(m))})


def check_faxen(n_theta=32):
    """Image motion of each sphere as the Faxen laws of the flow of all the other spheres and of all mirror spheres
    (FreeSurface.flow sources minus the sphere itself): V = <u>, Omega = (3/2b) <n x u> over its surface."""
    b = 1.0
    fs = FreeSurface(b, ETA)
    nodes, w = sphere_quadrature(n_theta)
    worst = {}
    for lab, pos in [("oblique", np.array([[0.0, 0.0, 1.2], [2.0, 1.5, 3.0]])),
                     ("N=5", configuration(5, phi=0.1, seed=2)[0])]:
        n = len(pos)
        F, T, modes = sources(n, np.random.default_rng(11), b)
        for key in ("F", "T") + ALL_MODES:
            kw = dict(forces=F) if key == "F" else dict(torques=T) if key == "T" else \
                dict(modes=particles.SlipModes(n=n, **{"V" + key: modes.full(key)}))
            V, W = fs.rigid_body_motion(pos, **kw)
            p2, f2, t2, m2 = fs._mirror(pos, kw.get("forces"), kw.get("torques"), kw.get("modes"))
            vq, wq = np.zeros((n, 3)), np.zeros((n, 3))
            for i in range(n):
                keep = [j for j in range(2 * n) if j != i]
                u = fs._bulk.flow(pos[i] + b * nodes, p2[keep], forces=None if f2 is None else f2[keep],
                                  torques=None if t2 is None else t2[keep],
                                  modes=None if m2 is None else take(m2, keep))
                one = {k: v[i:i + 1] if k != "modes" else take(v, [i]) for k, v in kw.items()}
                v1, w1 = fs._bulk.rigid_body_motion(pos[i:i + 1], **one)  # the sphere's own (one-body) motion
                vq[i] = v1[0] + surface_average(u, w)
                wq[i] = w1[0] + 1.5 / b * surface_average(np.cross(nodes, u), w)
            err = max(np.abs(V - vq).max(), np.abs(W - wq).max()) / max(np.abs(V).max(), np.abs(W).max())
            worst[key] = max(worst.get(key, 0.0), err)
    print("\nFaxen check of FreeSurface.rigid_body_motion (surface quadrature of the mirror-system flow, "
          f"n_theta={n_theta}), max rel. diff over a pair and N=5: "
          + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))


def grand_mobility(apply, n):
    M = np.zeros((6 * n, 6 * n))
    for c in range(6 * n):
        ft = np.zeros(6 * n)
        ft[c] = 1.0
        V, W = apply(ft[:3 * n].reshape(n, 3), ft[3 * n:].reshape(n, 3))
        M[:, c] = np.concatenate([V.ravel(), W.ravel()])
    return M


def check_reciprocity():
    b = 1.0
    fs = FreeSurface(b, ETA)
    pos = configuration(4, phi=0.1, seed=4)[0]
    n, r = len(pos), flat(pos)

    def theirs(F, T):
        rbm = pystokes.interface.Rbm(radius=b, particles=n, viscosity=ETA)
        v, o = np.zeros(3 * n), np.zeros(3 * n)
        rbm.mobilityTT(v, r, flat(F))
        rbm.mobilityTR(v, r, flat(T))
        rbm.mobilityRT(o, r, flat(F))
        rbm.mobilityRR(o, r, flat(T))
        return v.reshape(3, n).T, o.reshape(3, n).T

    print("\nGrand mobility (N=4, probed): max|M - M^T|/max|M|, min eigenvalue of (M + M^T)/2 / mu0")
    for lab, apply in [("ours", lambda F, T: fs.rigid_body_motion(pos, forces=F, torques=T)), ("PyStokes", theirs)]:
        M = grand_mobility(apply, n)
        print(f"  {lab:9s} {np.abs(M - M.T).max() / np.abs(M).max():9.1e} "
              f"{np.linalg.eigvalsh(0.5 * (M + M.T)).min() / fs.mu_t:9.2e}")


def check_noise(h=1.5):
    """One sphere: PyStokes noiseTT/TR/RT/RR draw their own N(0, 1) numbers (np.random); each is linear in its
    draw, so three seeded calls give its 3x3 matrix L. With shared draws the covariance would be S S^T,
    S = [[L_TT, L_TR], [L_RT, L_RR]]; it should be 2 kT mu (kT = 1)."""
    fs = FreeSurface(1.0, ETA)
    rbm = pystokes.interface.Rbm(radius=1.0, particles=1, viscosity=ETA)
    r = np.array([0.0, 0.0, h])
    S = np.zeros((6, 6))
    for k, name in enumerate(["noiseTT", "noiseTR", "noiseRT", "noiseRR"]):
        out, xi = np.zeros((3, 3)), np.zeros((3, 3))
        for s in range(3):
            np.random.seed(100 + s)
            xi[:, s] = np.random.normal(size=3)
            np.random.seed(100 + s)
            v = np.zeros(3)
            getattr(rbm, name)(v, r)
            out[:, s] = v
        S[3 * (k // 2):3 * (k // 2) + 3, 3 * (k % 2):3 * (k % 2) + 3] = out @ np.linalg.inv(xi)
    mu = fs.self_mobility(r[None])[0]
    print(f"\nNoise, one sphere at h = {h:g}b: max|S S^T - 2 mu|/max|2 mu| = "
          f"{np.abs(S @ S.T - 2 * mu).max() / np.abs(2 * mu).max():.1e}; with independent draws per call "
          f"(as PyStokes does) the V-Omega covariance is lost (max|mu^TR|/max|mu| = "
          f"{np.abs(mu[:3, 3:]).max() / np.abs(mu).max():.1e})")


def timings(sizes):
    load_before = _record.load_average()
    figures = {}
    fs = FreeSurface(1.0, ETA)
    print(f"numba threads: {numba.get_num_threads()}, OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}")
    print("load average:", uptime())
    pos, F, T, modes = configuration(8)
    t0 = time.perf_counter()
    fs.rigid_body_motion(pos, forces=F, torques=T, modes=modes)
    figures["first_call_s"] = time.perf_counter() - t0
    print(f"first call (compile or cache load + run, N=8): {figures['first_call_s']:.2f} s")

    def best(fn, reps):
        ts = []
        for _ in range(reps):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        return min(ts), float(np.median(ts))

    for n in sizes:
        pos, F, T, modes = configuration(n)
        inp = ps_inputs(pos, F, T, modes)
        rbm = pystokes.interface.Rbm(radius=1.0, particles=n, viscosity=ETA)

        def theirs():
            v, o = np.zeros(3 * n), np.zeros(3 * n)
            for name, key, out in CALLS:
                getattr(rbm, name)(v if out == "V" else o, inp["r"], inp[key])

        reps = 10 if n <= 1000 else 3
        theirs()
        ours, ours_med = best(lambda: fs.rigid_body_motion(pos, forces=F, torques=T, modes=modes), reps)
        ps, ps_med = best(theirs, reps)
        print(f"N={n:5d}  smolu FreeSurface {ours * 1e3:9.2f} ms (median {ours_med * 1e3:.2f})  PyStokes interface "
              f"{ps * 1e3:9.2f} ms (median {ps_med * 1e3:.2f})  ratio {ps / ours:5.2f}x", flush=True)
        figures[n] = {"smolu_min_s": ours, "smolu_median_s": ours_med, "pystokes_min_s": ps, "pystokes_median_s": ps_med,
                      "ratio": ps / ours}
    print("load average:", uptime())
    _record.record(__file__, figures, load_before)


def main(sizes, check=True):
    timings(sizes)
    if check:
        compare()
        check_self_mobility()
        check_flows()
        check_faxen()
        check_reciprocity()
        check_noise()


if __name__ == "__main__":
    args = [int(a) for a in sys.argv[1:] if not a.startswith("--")]
    main(args or [1000, 4000], check="--no-check" not in sys.argv)
