"""The 3x3 lattice of traps with thermal noise: where Brownian motion destroys the mirror synchronisation (the
statistical mechanics the paper's section `sec:Dynamics-optical` postpones).

Physics: the lattice of examples/trap_lattice_3x3.py (b = 1, eta = 1/6, k = 2, spacing 8 b, vs = 1, V2s = 0.3,
V3t = 0.5, every p along x at R* p), now with kT > 0: Brownian dynamics in the plane of the traps with full
hydrodynamic interactions (the compiled monolayer path with one trap per particle and the slip modes' pair terms,
:mod:`particles.brownian.monolayer`: RPY mobilities and noise ``sqrt(2 kT dt) L xi``, ``L L^T`` the in-plane
mobility, Ito drift) and a WCA repulsion between 2b and 2.2 b (eps = 1; noise brings neighbours into contact:
without it the run stops at the first contact, above kT ~ 0.03 with it). At kT = 0 the two front corners
(x = 8 b, y = +-8 b) turn round for ever in opposite senses, mirror images of each other, the rest oscillate. Measured over M realizations, for each kT: the mirror
synchronisation ``S = <(1/3) sum_pairs cos(theta_up + theta_down)>`` (1: every mirror pair exactly mirror-symmetric;
0: independent angles) averaged over the second half of the run, and the front corners' mean rotation rates
``<d theta/dt>`` (opposite at kT = 0). The Peclet number ``Pe = vs/(b D_R)``, ``D_R = kT mu_R``.

Run:      python examples/trap_lattice_noise.py [--out results] [--realizations 24] [--t-end 400]
Expected: 96 s on 2 cores (fresh clone, empty numba cache, load 0.8-1.6); writes results/trap_lattice_noise.png and results/trap_lattice_noise.txt.
"""

from __future__ import annotations

import argparse
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import particles  # noqa: E402
from particles import fields as F  # noqa: E402
from particles.brownian.monolayer import make_monolayer_integrator  # noqa: E402

B, ETA, K, VS, SPACING = 1.0, 1.0 / 6.0, 2.0, 1.0, 8.0
SLIP = dict(V2s=0.3, V3t=0.5)
KTS = (0.0, 1e-10, 1e-8, 1e-6, 1e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2)
STERIC = F.WCA(1.0, 2.2)  # keeps the spheres apart before contact (the slip pair terms have no overlap form)


def run(fluid, traps, kT, realizations, t_end, dt, tau_r, seed):
    """Angles (S, M, 9) unwrapped, sampled every tau_r/2, and the sample times (S,)."""
    r_star = 6 * np.pi * ETA * B * VS / K
    p0 = np.tile([1.0, 0.0, 0.0], (9, 1))
    init, step = make_monolayer_integrator(fluid, kT=kT, dt=dt, v0=VS, slip=SLIP, fields=traps + STERIC)
    st = init(traps.centres + r_star * p0, p0, realizations=realizations, seed=seed)
    every = max(1, int(round(0.5 * tau_r / dt)))
    n = int(round(t_end * tau_r / dt)) // every
    th = np.empty((n + 1, realizations, 9))
    th[0] = 0.0
    for s in range(n):
        step(st, every)
        th[s + 1] = np.arctan2(st.orientations[..., 1], st.orientations[..., 0])
    return np.unwrap(th, axis=0), np.arange(n + 1) * every * dt


def main(out: pathlib.Path, realizations: int, t_end: float) -> None:
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    traps = F.HarmonicTraps.square(K, 3, 3, spacing=SPACING)
    tau_r = 8 * np.pi * ETA * B / K
    c = traps.centres
    up = [i for i in range(9) if c[i, 1] > 0]
    down = [int(np.flatnonzero((c[:, 0] == c[i, 0]) & (c[:, 1] == -c[i, 1]))[0]) for i in up]
    front_up = int(np.flatnonzero((c[:, 0] == 8) & (c[:, 1] == 8))[0])
    front_down = int(np.flatnonzero((c[:, 0] == 8) & (c[:, 1] == -8))[0])
    dt = 0.01
    rows, curves = [], {}
    for kT in KTS:
        tk = time.perf_counter()
        th, times = run(fluid, traps, kT, realizations, t_end, dt, tau_r, seed=7)
        sync = np.cos(th[:, :, up] + th[:, :, down]).mean(axis=2)        # (S, M)
        late = times >= 0.5 * times[-1]
        s_r = sync[late].mean(axis=0)                                      # per realization
        span = times[late][-1] - times[late][0]
        rate = (th[late][-1] - th[late][0]) / (span / tau_r)               # (M, 9) per tau_r
        d_r = kT * fluid.mu_r
        rows.append(dict(kT=kT, Pe=np.inf if kT == 0 else VS / (B * d_r), S=s_r.mean(),
                         S_se=s_r.std(ddof=1) / np.sqrt(realizations), up=rate[:, front_up].mean(),
                         up_se=rate[:, front_up].std(ddof=1) / np.sqrt(realizations), down=rate[:, front_down].mean(),
                         down_se=rate[:, front_down].std(ddof=1) / np.sqrt(realizations), dr_tau=d_r * tau_r,
                         seconds=time.perf_counter() - tk))
        curves[kT] = (times / tau_r, sync.mean(axis=1))
    lines = [f"3x3 lattice with noise: k = {K}, spacing {SPACING} b, vs = {VS}, V2s = {SLIP['V2s']}, V3t = "
             f"{SLIP['V3t']}, {realizations} realizations to t = {t_end:g} tau_r (tau_r = {tau_r:.4f}), dt = {dt}",
             "kT, Pe = vs/(b D_R), D_R tau_r: S (late half) +- SE; front corners' rates <d theta/dt> tau_r (up, down)"]
    for r in rows:
        lines.append(f"  kT = {r['kT']:<7g} Pe = {r['Pe']:<9.4g} D_R tau_r = {r['dr_tau']:.2e}: S = {r['S']:.4f} +- "
                     f"{r['S_se']:.4f}; rates {r['up']:+.4f} +- {r['up_se']:.4f}, {r['down']:+.4f} +- "
                     f"{r['down_se']:.4f} ({r['seconds']:.0f} s)")
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5), constrained_layout=True)
    for kT, (t, s) in curves.items():
        axes[0].plot(t, s, label=f"kT = {kT:g}")
    axes[0].set_xlabel("t / tau_r")
    axes[0].set_ylabel("S(t)")
    axes[0].set_title("mirror synchronisation, mean over realizations")
    axes[0].legend(fontsize=7)
    pe = np.array([r["Pe"] for r in rows[1:]])
    axes[1].errorbar(pe, [r["S"] for r in rows[1:]], [r["S_se"] for r in rows[1:]], marker="o")
    axes[1].axhline(rows[0]["S"], color="0.5", ls="--", label="kT = 0")
    axes[1].set_xscale("log")
    axes[1].set_xlabel("Pe = vs/(b D_R)")
    axes[1].set_ylabel("S (late half)")
    axes[1].legend()
    axes[2].errorbar(pe, [r["up"] for r in rows[1:]], [r["up_se"] for r in rows[1:]], marker="^", label="front up")
    axes[2].errorbar(pe, [r["down"] for r in rows[1:]], [r["down_se"] for r in rows[1:]], marker="v",
                     label="front down")
    for key in ("up", "down"):
        axes[2].axhline(rows[0][key], color="0.5", ls="--")
    axes[2].set_xscale("log")
    axes[2].set_xlabel("Pe")
    axes[2].set_ylabel("<d theta/dt> tau_r")
    axes[2].set_title("front corners' rotation (dashed: kT = 0)")
    axes[2].legend()
    png = out / "trap_lattice_noise.png"
    fig.savefig(png, dpi=90)
    lines.append(f"wrote {png} in {time.perf_counter() - t0:.0f} s")
    (out / "trap_lattice_noise.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="output folder")
    parser.add_argument("--realizations", type=int, default=24, help="realizations per kT")
    parser.add_argument("--t-end", type=float, default=400.0, help="run length in tau_r = 8 pi eta b/k")
    args = parser.parse_args()
    main(args.out, args.realizations, args.t_end)
