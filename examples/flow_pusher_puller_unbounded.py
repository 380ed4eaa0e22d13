"""Flow and pressure around a contractile (puller) and an extensile (pusher) active sphere, and the
forces on tracer spheres held in that flow (cf. the paper's figures `fig:Flow-diagram-dipole` and
`fig:orientation-dependence`).

Physics: one sphere of radius b with uniaxial slip along p = z, self-propulsion V^A = vs p, the
symmetric dipole V^(2s) = V0 Y^(2)(p) (V0 < 0 contractile, V0 > 0 extensile) and the neutral-squirmer
mode V^(3t) = 15 B1 p with vs = 2 B1/3. The flow is the exact one-sphere solution (eq. `fluid-flow-irred`),
the pressure eq. `fuid-pressure-irred`; tracers feel F = 6 pi eta b V_i, V_i their Faxen velocity.

Run:      python examples/flow_pusher_puller_unbounded.py [--out results]
Expected: about 10 s (most of it compiling the kernels once); writes
          results/flow_pusher_puller.png and results/flow_pusher_puller.txt.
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

B, ETA, B1 = 1.0, 1.0 / 6.0, 1.0


def swimmer(v0: float) -> particles.SlipModes:
    return particles.SlipModes.uniaxial([[0.0, 0.0, 1.0]], vs=2 * B1 / 3, V2s=v0, V3t=15 * B1)


def main(out: pathlib.Path) -> None:
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    origin = np.zeros((1, 3))
    n = 240
    xs = np.linspace(-6, 6, n)
    X, Z = np.meshgrid(xs, xs)
    pts = np.stack([X.ravel(), np.zeros(X.size), Z.ravel()], axis=1)
    tracers = 4.0 * np.array([[np.sin(a), 0.0, np.cos(a)] for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)])
    lines = []
    fig, axes = plt.subplots(2, 2, figsize=(10, 9.5), constrained_layout=True)
    for col, (label, v0) in enumerate((("contractile (puller)", -3.0), ("extensile (pusher)", 3.0))):
        modes = swimmer(v0)
        V, _ = fluid.rigid_body_motion(origin, modes=modes)
        # lab-frame flow (NaN inside the sphere)
        u = fluid.flow(pts, origin, modes=modes).reshape(n, n, 3)
        speed = np.linalg.norm(u, axis=-1)
        ax = axes[0, col]
        im = ax.pcolormesh(X, Z, np.log10(speed), shading="auto", cmap="viridis", vmin=-3, vmax=0.5)
        ax.streamplot(xs, xs, np.nan_to_num(u[..., 0]), np.nan_to_num(u[..., 2]), color="w", density=1.3, linewidth=0.6)
        ax.add_patch(plt.Circle((0, 0), B, color="tab:green"))
        # forces on held tracers: two-body Faxen velocity of each tracer times 6 pi eta b
        for tr in tracers:
            pos = np.vstack([origin, tr[None]])
            pair = particles.SlipModes.from_compact(
                **{"V" + m: np.vstack([modes.compact(m), np.zeros_like(modes.compact(m))]) for m in ("2s", "3t")})
            v_tr, _ = fluid.rigid_body_motion(pos, modes=pair)
            f = 6 * np.pi * ETA * B * v_tr[1]
            ax.add_patch(plt.Circle((tr[0], tr[2]), B, color="w", alpha=0.8))
            ax.arrow(tr[0], tr[2], 3 * f[0], 3 * f[2], color="k", width=0.05)
        ax.set_xlim(-6, 6)
        ax.set_ylim(-6, 6)
        ax.set_title(f"{label}: V0^(2s) = {v0:+.0f}, log10 |u|")
        ax.set_xlabel("x / b")
        ax.set_ylabel("z / b")
        ax.set_aspect("equal")
        fig.colorbar(im, ax=ax, shrink=0.8)
        p = fluid.pressure(pts, origin, modes=modes).reshape(n, n)
        ax = axes[1, col]
        lim = np.nanmax(np.abs(p[np.hypot(X, Z) > 1.5]))
        im = ax.pcolormesh(X, Z, p, shading="auto", cmap="RdBu_r", vmin=-lim, vmax=lim)
        ax.add_patch(plt.Circle((0, 0), B, color="tab:green"))
        ax.set_title(f"{label}: pressure")
        ax.set_xlabel("x / b")
        ax.set_ylabel("z / b")
        ax.set_aspect("equal")
        fig.colorbar(im, ax=ax, shrink=0.8)
        stress = fluid.stresslet(modes)[0]
        ring = 3.0 * np.array([[np.sin(a), 0, np.cos(a)] for a in (0.0, np.pi / 2)])
        p_pole, p_eq = fluid.pressure(ring, origin, modes=modes)
        lines.append(f"{label}: V = {V[0].round(6).tolist()} (2 B1/3 = {2 * B1 / 3:.6f}), "
                     f"particle stresslet S_zz = {stress[2, 2]:.6f}, pressure at r=3b: pole {p_pole:.5f}, "
                     f"equator {p_eq:.5f}")
    png = out / "flow_pusher_puller.png"
    fig.savefig(png, dpi=110)
    lines.append(f"wrote {png} in {time.perf_counter() - t0:.1f} s")
    (out / "flow_pusher_puller.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="output folder")
    main(parser.parse_args().out)
