"""Three active colloids in a triangle of harmonic traps at kT = 0: the periodic orbit and its power dissipation
(the paper's section `sec:Dynamics-optical`, figure `fig:power-dissipation-three-traps`).

Physics: spheres of radius b in unbounded fluid (eta = 1/6), one per trap of an equilateral triangle of side 14 b
(apex on +x, the pair at y = +-7 b), stiffness k = 1 (activity number A_T = R*/b = 6 pi eta vs/k = pi), uniaxial
slip ``V^A = vs p`` (vs = 1), V2s = 0.3, V3t = 0.5 (the 3x3 lattice's). Initial state: every p along +x (the apex
points away from the pair), each colloid at R* p from its trap, the in-plane angles perturbed by 1e-6 (seeded, so
the departure from the unstable symmetric state does not hang on round-off). The motion settles on a stable limit
cycle (:func:`particles.brownian.deterministic.limit_cycle`, after 2000 tau_r): the pair turns round in opposite
senses, one full turn each per period; the apex colloid oscillates with no net rotation. The orbit is mirror-
symmetric (y -> -y) only with a half-period shift: the paper's "the colloid in the central trap has no rotational
dynamics" is not what this orbit does (see the note of issue 14).

Dissipation along one period: ``E(t)`` of the three colloids relative to three isolated ones at rest in their traps
(E0, exact), from the superposition (today's ``dissipation``) and from the linear system's solution to order 4
(every slip mode and pair term; the dynamics itself is the superposition's). Checks printed: the order-4 E at the
minimum and maximum against orders 2, 6, 8 and against the volume integral of 2 eta e:e of the computed flow by
quadrature (:meth:`particles.Unbounded.volume_dissipation`), and E0 against its own volume integral.

Run:      python examples/trap_lattice_triangle.py [--out results] [--quick]
Expected: 60 s with --quick (skips the volume integrals; fresh clone, empty numba cache), 2 min 40 s without;
          writes
          results/trap_lattice_triangle.png and results/trap_lattice_triangle.txt.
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
from particles.brownian.deterministic import limit_cycle  # noqa: E402

B, ETA, K, VS, SIDE = 1.0, 1.0 / 6.0, 1.0, 1.0, 14.0
SLIP = dict(V2s=0.3, V3t=0.5)
ORDER = 4


def centres(side: float) -> np.ndarray:
    """Apex (0) at (side/sqrt3, 0), the pair up (1) and down (2) at (-side/(2 sqrt3), +-side/2)."""
    rc = side / np.sqrt(3)
    return np.array([[rc, 0, 0], [-rc / 2, side / 2, 0], [-rc / 2, -side / 2, 0.0]])


def mirror(pos, ori):
    """y -> -y with the pair exchanged."""
    m = np.array([1.0, -1.0, 1.0])
    idx = [0, 2, 1]
    return pos[..., idx, :] * m, ori[..., idx, :] * m


def _frame(ax, fluid, traps, pos, ori, title, xs):
    X, Y = np.meshgrid(xs, xs)
    pts = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    f, _ = traps.forces_torques(pos, ori)
    u = fluid.flow(pts, pos, forces=f, modes=particles.SlipModes.uniaxial(ori, vs=VS, **SLIP)).reshape(len(xs),
                                                                                                        len(xs), 3)
    speed = np.linalg.norm(u[..., :2], axis=-1)
    ax.pcolormesh(X, Y, np.log10(speed / np.nanmax(speed)), shading="auto", cmap="viridis", vmin=-3, vmax=0)
    ax.streamplot(xs, xs, np.nan_to_num(u[..., 0]), np.nan_to_num(u[..., 1]), color="w", density=1.0, linewidth=0.5)
    for c in traps.centres:
        ax.add_patch(plt.Circle(c[:2], 0.35, color="0.7"))
    for i in range(len(pos)):
        ax.add_patch(plt.Circle(pos[i, :2], B, color="tab:green"))
        ax.arrow(pos[i, 0], pos[i, 1], 1.6 * ori[i, 0], 1.6 * ori[i, 1], color="k", width=0.12)
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal")
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(xs[0], xs[-1])


def main(out: pathlib.Path, quick: bool = False) -> None:
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    c = centres(SIDE)
    traps = F.HarmonicTraps(K, c)
    r_star, tau_r = 6 * np.pi * ETA * B * VS / K, 8 * np.pi * ETA * B / K
    a = 1e-6 * np.random.default_rng(1).normal(size=3)
    p0 = np.stack([np.cos(a), np.sin(a), np.zeros(3)], axis=1)
    lc = limit_cycle(fluid, c + r_star * p0, p0, particle=1, t_transient=2000 * tau_r, fields=traps, v0=VS,
                     slip=SLIP, n_samples=241)
    t_cycle = time.perf_counter() - t0
    tr = lc.trajectory
    T = lc.period
    th = np.unwrap(np.arctan2(tr.orientations[..., 1], tr.orientations[..., 0]), axis=0)
    omega = np.array([fluid.rigid_body_motion(p, *traps.forces_torques(p, o),
                                              modes=particles.SlipModes.uniaxial(o, vs=VS, **SLIP))[1][:, 2]
                      for p, o in zip(tr.positions, tr.orientations)])
    # mirror + half-period shift: y(t + T/2) = M y(t)
    half = (len(tr.times) - 1) // 2
    mp, mo = mirror(tr.positions[:half + 1], tr.orientations[:half + 1])
    sym_shift = max(np.abs(tr.positions[half:] - mp).max(), np.abs(tr.orientations[half:] - mo).max())
    mp0, mo0 = mirror(tr.positions, tr.orientations)
    sym_now = np.abs(tr.positions - mp0).max()
    # dissipation
    one = fluid.dissipation(c[:1] + r_star * p0[:1], forces=traps.forces_torques(c + r_star * p0, p0)[0][:1],
                            modes=particles.SlipModes.uniaxial(p0[:1], vs=VS, **SLIP))
    e_sup, e_ord = np.empty(len(tr.times)), np.empty(len(tr.times))
    for k, (p, o) in enumerate(zip(tr.positions, tr.orientations)):
        f = traps.forces_torques(p, o)[0]
        m = particles.SlipModes.uniaxial(o, vs=VS, **SLIP)
        e_sup[k] = fluid.dissipation(p, forces=f, modes=m) / (3 * one)
        e_ord[k] = fluid.dissipation(p, forces=f, modes=m, order=ORDER) / (3 * one)
    k_min, k_max = int(np.argmin(e_ord)), int(np.argmax(e_ord))
    k_mid = int(np.argmin(np.abs(e_ord - 0.5 * (e_ord[k_min] + e_ord[k_max]))))
    d = lambda k, i, j: float(np.linalg.norm(tr.positions[k, i] - tr.positions[k, j]))  # noqa: E731
    lines = [f"triangle of traps, side {SIDE:g} b, k = {K:g} (A_T = {r_star / B:.4f}), vs = {VS:g}, V2s = "
             f"{SLIP['V2s']}, V3t = {SLIP['V3t']}, tau_r = 8 pi eta b/k = {tau_r:.4f}",
             f"limit cycle found in {t_cycle:.1f} s: period {T / tau_r:.5f} tau_r (successive periods "
             + ", ".join(f"{q / tau_r:.6f}" for q in lc.periods) + "), returns to the section "
             + ", ".join(f"{q:.1e}" for q in lc.returns) + " of the orbit size",
             f"turns per period / 2 pi: apex {(th[-1, 0] - th[0, 0]) / (2 * np.pi):+.3f}, up "
             f"{(th[-1, 1] - th[0, 1]) / (2 * np.pi):+.3f}, down {(th[-1, 2] - th[0, 2]) / (2 * np.pi):+.3f}; "
             f"max |Omega_z| tau_r: apex {np.abs(omega[:, 0]).max() * tau_r:.4f}, pair "
             f"{np.abs(omega[:, 1:]).max() * tau_r:.4f}; max |Omega_up + Omega_down| tau_r "
             f"{np.abs(omega[:, 1] + omega[:, 2]).max() * tau_r:.4f}",
             f"mirror symmetry: instantaneous deviation up to {sym_now:.2f} b; mirror + half-period shift "
             f"{sym_shift:.1e} (sampling: the period is split in {len(tr.times) - 1} steps)",
             f"isolated colloid at rest in its trap: E0 = {one:.6f} (exact one-body)",
             f"E/(3 E0) over a period, order {ORDER}: min {e_ord.min():.5f} (t/T = {tr.times[k_min] / T:.3f}), max "
             f"{e_ord.max():.5f} (t/T = {tr.times[k_max] / T:.3f}), mean {e_ord.mean():.5f}; superposition: min "
             f"{e_sup.min():.5f}, max {e_sup.max():.5f}, mean {e_sup.mean():.5f}, largest difference "
             f"{np.abs(e_sup - e_ord).max():.2e}"]
    for lab, k in (("minimum", k_min), ("maximum", k_max)):
        lines.append(f"  at the {lab}: distances pair {d(k, 1, 2):.2f} b, apex-up {d(k, 0, 1):.2f} b, apex-down "
                     f"{d(k, 0, 2):.2f} b")
    lines.append(f"corr(E, pair distance) = {np.corrcoef(e_ord, [d(k, 1, 2) for k in range(len(e_ord))])[0, 1]:+.3f}")
    for lab, k in (("minimum", k_min), ("maximum", k_max)):
        p, o = tr.positions[k], tr.orientations[k]
        f = traps.forces_torques(p, o)[0]
        m = particles.SlipModes.uniaxial(o, vs=VS, **SLIP)
        conv = {L: fluid.dissipation(p, forces=f, modes=m, order=L) / (3 * one) for L in (2, 4, 6, 8)}
        lines.append(f"  E/(3 E0) at the {lab} vs order: " + ", ".join(f"{L}: {v:.9f}" for L, v in conv.items()))
        if not quick:
            tv = time.perf_counter()
            vol = fluid.volume_dissipation(p, forces=f, modes=m, order=ORDER, n_radial=56, n_theta=44) / (3 * one)
            lines.append(f"  volume integral of 2 eta e:e of the order-{ORDER} flow: {vol:.9f} (relative difference "
                         f"{vol / conv[ORDER] - 1:+.1e}; {time.perf_counter() - tv:.0f} s)")
    if not quick:
        p1 = c[:1] + r_star * p0[:1]
        vol1 = fluid.volume_dissipation(p1, forces=traps.forces_torques(c + r_star * p0, p0)[0][:1],
                                        modes=particles.SlipModes.uniaxial(p0[:1], vs=VS, **SLIP))
        lines.append(f"isolated colloid: volume integral {vol1:.9f} vs E0 {one:.9f} ({vol1 / one - 1:+.1e})")

    fig = plt.figure(figsize=(15, 9), constrained_layout=True)
    gs = fig.add_gridspec(2, 3)
    ax = fig.add_subplot(gs[0, :2])
    ax.plot(tr.times / T, e_ord, label=f"linear system, order {ORDER}")
    ax.plot(tr.times / T, e_sup, "--", label="superposition")
    for k, mk in ((k_min, "v"), (k_max, "^"), (k_mid, "o")):
        ax.plot(tr.times[k] / T, e_ord[k], mk, color="k", ms=9)
    ax.axhline(1.0, color="0.6", lw=0.8)
    ax.set_xlabel(f"t / T  (T = {T / tau_r:.2f} tau_r)")
    ax.set_ylabel("E / (3 E0)")
    ax.set_title("power dissipation over one period, relative to three isolated colloids")
    ax.legend()
    ax = fig.add_subplot(gs[0, 2])
    ax.plot(tr.times / T, omega * tau_r)
    ax.legend(["apex", "up", "down"], fontsize=8)
    ax.set_xlabel("t / T")
    ax.set_ylabel("Omega_z tau_r")
    ax.set_title("angular velocities")
    xs = np.linspace(-13, 15, 120)
    for col, (k, lab) in enumerate(((k_min, "minimum (v)"), (k_max, "maximum (^)"), (k_mid, "intermediate (o)"))):
        _frame(fig.add_subplot(gs[1, col]), fluid, traps, tr.positions[k], tr.orientations[k],
               f"{lab}: t/T = {tr.times[k] / T:.2f}, E/(3E0) = {e_ord[k]:.3f}", xs)
    png = out / "trap_lattice_triangle.png"
    fig.savefig(png, dpi=90)
    lines.append(f"wrote {png} in {time.perf_counter() - t0:.0f} s")
    (out / "trap_lattice_triangle.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="output folder")
    parser.add_argument("--quick", action="store_true", help="skip the volume integrals of the dissipation")
    args = parser.parse_args()
    main(args.out, args.quick)
