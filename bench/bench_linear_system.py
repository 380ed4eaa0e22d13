"""The paper's linear system to any order (particles.linear_system): the compiled matrix-free pair action against its
arithmetic floor, and the iteration counts of Jacobi (the paper's iteration) and conjugate gradients side by side.

    python bench/bench_linear_system.py [--n 100 1000] [--order 3]

For each N: random non-overlapping spheres (volume fraction 0.05, gaps >= 0.2 b) with forces and uniaxial slip
(vs, V2s, V3t); the induced part solved to relative residual 1e-8 by CG and by Jacobi (direct Cholesky as well up to
N = 100). The floor of one action is pairs x flops per pair (the sparse translation tables: 2 flops per table entry
and Phi component, the d . Phi correction, the irregular harmonics) over the peak of this machine measured in the
same run (the best of seven 2-thread float64 matrix products). The issue's target: N = 1000, l_max = 3, within 3x of that floor
and the whole solve under 10 s on 2 cores.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

import _record
import particles as P


def suspension(n: int, rng, phi: float = 0.05, gap: float = 0.2) -> np.ndarray:
    side = (n * 4 / 3 * np.pi / phi) ** (1 / 3)
    pos = np.empty((0, 3))
    while len(pos) < n:
        p = rng.uniform(-side / 2, side / 2, (4 * n, 3))
        for q in p:
            if len(pos) == n:
                break
            if len(pos) == 0 or np.min(np.sum((pos - q) ** 2, axis=1)) > (2 + gap) ** 2:
                pos = np.vstack([pos, q])
    return pos


def peak_flops() -> float:
    """Best of 7 float64 1500^3 matrix products (OpenBLAS, 2 threads): the machine's arithmetic peak."""
    a = np.random.default_rng(0).normal(size=(1500, 1500))
    a @ a
    best = np.inf
    for _ in range(7):
        t0 = time.perf_counter()
        a @ a
        best = min(best, time.perf_counter() - t0)
    return 2 * 1500**3 / best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, nargs="+", default=[100, 1000])
    ap.add_argument("--order", type=int, default=3)
    args = ap.parse_args()
    load_before = _record.load_average()
    figures = {"order": args.order}
    geo = P.Unbounded(1.0, 1.0)
    rng = np.random.default_rng(0)
    t0 = time.perf_counter()
    small = suspension(8, rng)
    geo.rigid_body_motion(small, np.ones((8, 3)), order=args.order, solver="krylov")
    figures["first_call_s"] = time.perf_counter() - t0
    print(f"first call (compile or cache load) {figures['first_call_s']:.2f} s")
    peak = peak_flops()
    figures["peak_flops"] = peak
    print(f"load average {os.getloadavg()[0]:.2f}; peak {peak / 1e9:.1f} GFlop/s (2-thread matmul); order "
          f"{args.order}; relative residual 1e-8")
    print(f"{'N':>5} {'unknowns':>8} {'action s':>8} {'floor s':>7} {'ratio':>5} {'rhs s':>6} {'cg it':>5} "
          f"{'cg s':>6} {'jac it':>6} {'jac s':>6} {'direct s':>8}")
    for n in args.n:
        pos = suspension(n, rng)
        f = rng.normal(size=(n, 3))
        modes = P.SlipModes.uniaxial(rng.normal(size=(n, 3)), vs=1.0, V2s=0.5, V3t=0.3)
        system = geo.traction_system(pos, args.order)
        m = len(system.U)
        # one induced action, and its floor
        x = rng.normal(size=n * m)
        system._matvec(x)
        act = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            system._matvec(x)
            act = min(act, time.perf_counter() - t0)
        tr = system._translator(system.tgt.dens.deg)
        flops = 2 * 3 * len(tr._phi_table[0]) + 2 * len(tr._chi_table[0]) + 6 * tr.klc + 6 * (tr.top + 1) ** 2
        floor = n * (n - 1) * flops / peak
        out = {}
        for solver in ("krylov", "jacobi") + (("direct",) if n <= 100 else ()):
            t0 = time.perf_counter()
            v, _, _ = system.solve(f, None, modes.slip, solver=solver, tol=1e-8)
            out[solver] = (time.perf_counter() - t0, system.iterations, v)
        t0 = time.perf_counter()
        c1, _, _ = system.one_body(f, np.zeros((n, 3)), modes.slip)
        system._pair_rows(c1, system.big)
        rhs = time.perf_counter() - t0
        assert np.abs(out["jacobi"][2] - out["krylov"][2]).max() < 1e-6 * np.abs(out["krylov"][2]).max()
        direct = f"{out['direct'][0]:8.2f}" if "direct" in out else f"{'-':>8}"
        figures[n] = {"action_s": act, "floor_s": floor, "ratio": act / floor, "rhs_s": rhs,
                      **{f"{k}_s": v[0] for k, v in out.items()}, **{f"{k}_iterations": v[1] for k, v in out.items()}}
        print(f"{n:5d} {n * m:8d} {act:8.3f} {floor:7.3f} {act / floor:5.1f} {rhs:6.2f} {out['krylov'][1]:5d} "
              f"{out['krylov'][0]:6.2f} {out['jacobi'][1]:6d} {out['jacobi'][0]:6.2f} {direct}")
    print(f"flops per pair of the induced action: {flops} ({len(tr._phi_table[0])} + {len(tr._chi_table[0])} table "
          f"entries)")
    figures["flops_per_pair"] = flops
    _record.record(__file__, figures, load_before)


if __name__ == "__main__":
    main()
