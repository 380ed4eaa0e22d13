"""Active colloids in a 3x3 square lattice of harmonic traps at kT = 0 (the paper's section
`sec:Dynamics-optical` and figure `fig:3x3-traps`): configurations, the angular velocities and their mirror
synchronisation over time, and the flow in the plane of the traps (streamlines on the logarithmic flow speed).

Physics: spheres of radius b in unbounded fluid (eta = 1/6), one per trap (stiffness k = 2, spacing 8 b), uniaxial
slip ``V^A = vs p`` (vs = 1), ``V^(2s) = V2s Y2(p)`` (V2s = 0.3) and ``V^(3t) = V3t p`` (V3t = 0.5). Initial state:
every p along x and every colloid at ``R* = 6 pi eta b vs/k`` from its trap centre, the rest state without
hydrodynamic interactions. With them, the colloids on the symmetry axis (the middle row, y = 0) keep p and do not
turn; those above and below turn in opposite senses, mirror pairs (y -> -y) exactly synchronised. Mirror
synchronisation order parameter ``S(t) = (1/3) sum_pairs cos(theta_up + theta_down)`` (theta the in-plane angle of
p: 1 when every mirror pair is exactly mirror-symmetric): from the symmetric initial state S stays 1 to round-off;
a second run from initial angles perturbed by 1e-6 (random) shows whether the mirror synchronisation survives a
broken symmetry (1 - S on a log scale). Time unit: ``tau_r = 8 pi eta b/k``.

Run:      python examples/trap_lattice_3x3.py [--out results] [--t-end 200] [--movie]
Expected: about 10 s (the compiled right-hand side: integrate_deterministic in unbounded fluid); writes
          results/trap_lattice_3x3.png and results/trap_lattice_3x3.txt; with --movie (needs the optional
          imageio-ffmpeg, ``pip install "smolu[movie]"``) also results/trap_lattice_3x3.mp4 (flow and colloids,
          200 frames, about two minutes more).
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
from particles.brownian.deterministic import integrate_deterministic  # noqa: E402

B, ETA, K, VS, SPACING = 1.0, 1.0 / 6.0, 2.0, 1.0, 8.0
SLIP = dict(V2s=0.3, V3t=0.5)


def _frame(ax, fluid, traps, pos, ori, t, xs):
    """Streamlines on the log flow speed in the plane z = 0, traps and colloids."""
    n = len(xs)
    X, Y = np.meshgrid(xs, xs)
    pts = np.stack([X.ravel(), Y.ravel(), np.zeros(X.size)], axis=1)
    f, _ = traps.forces_torques(pos, ori)
    u = fluid.flow(pts, pos, forces=f, modes=particles.SlipModes.uniaxial(ori, vs=VS, **SLIP)).reshape(n, n, 3)
    speed = np.linalg.norm(u[..., :2], axis=-1)
    im = ax.pcolormesh(X, Y, np.log10(speed / np.nanmax(speed)), shading="auto", cmap="viridis", vmin=-3, vmax=0)
    ax.streamplot(xs, xs, np.nan_to_num(u[..., 0]), np.nan_to_num(u[..., 1]), color="w", density=1.2, linewidth=0.5)
    for c in traps.centres:
        ax.add_patch(plt.Circle(c[:2], 0.35, color="0.7"))
    for i in range(len(pos)):
        ax.add_patch(plt.Circle(pos[i, :2], B, color="tab:green"))
        ax.arrow(pos[i, 0], pos[i, 1], 1.6 * ori[i, 0], 1.6 * ori[i, 1], color="k", width=0.12)
    ax.set_title(f"t = {t:.0f} tau_r: log10 |u|/max |u| in the plane of the traps")
    ax.set_aspect("equal")
    ax.set_xlim(xs[0], xs[-1])
    ax.set_ylim(xs[0], xs[-1])
    ax.set_xlabel("x / b")
    ax.set_ylabel("y / b")
    return im


def _movie(path, fluid, traps, tr, tau_r, xs):
    import imageio_ffmpeg

    fig, ax = plt.subplots(figsize=(6.4, 6.0), dpi=100)
    frames = np.linspace(0, len(tr.times) - 1, 200).astype(int)
    fig.canvas.draw()
    w, h = fig.canvas.get_width_height()
    writer = imageio_ffmpeg.write_frames(str(path), (w, h), fps=20, macro_block_size=1)
    writer.send(None)
    for k in frames:
        ax.clear()
        _frame(ax, fluid, traps, tr.positions[k], tr.orientations[k], tr.times[k] / tau_r, xs)
        fig.canvas.draw()
        writer.send(np.asarray(fig.canvas.buffer_rgba())[..., :3].tobytes())
    writer.close()
    plt.close(fig)


def main(out: pathlib.Path, t_end: float, movie: bool = False) -> None:
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    traps = F.HarmonicTraps.square(K, 3, 3, spacing=SPACING)
    r_star = 6 * np.pi * ETA * B * VS / K
    tau_r = 8 * np.pi * ETA * B / K
    p0 = np.tile([1.0, 0.0, 0.0], (9, 1))
    times = np.linspace(0, t_end * tau_r, 401)
    tr = integrate_deterministic(fluid, traps.centres + r_star * p0, p0, (0, times[-1]), fields=traps, v0=VS,
                                 slip=SLIP, t_eval=times, rtol=1e-10, atol=1e-12)
    t_run = time.perf_counter() - t0
    a = 1e-6 * np.random.default_rng(1).normal(size=9)
    pp = np.stack([np.cos(a), np.sin(a), np.zeros(9)], axis=1)
    tr_p = integrate_deterministic(fluid, traps.centres + r_star * pp, pp, (0, times[-1]), fields=traps, v0=VS,
                                   slip=SLIP, t_eval=times, rtol=1e-10, atol=1e-12)
    y = traps.centres[:, 1]
    axis, down, up = np.flatnonzero(y == 0), np.flatnonzero(y < 0), np.flatnonzero(y > 0)
    down, up = down[np.argsort(traps.centres[down, 0])], up[np.argsort(traps.centres[up, 0])]
    omega = np.empty((len(times), 9))
    for k, (pos, ori) in enumerate(zip(tr.positions, tr.orientations)):
        _, W = fluid.rigid_body_motion(pos, *traps.forces_torques(pos, ori),
                                       modes=particles.SlipModes.uniaxial(ori, vs=VS, **SLIP))
        omega[k] = W[:, 2]
    theta = np.arctan2(tr.orientations[..., 1], tr.orientations[..., 0])
    sync = np.cos(theta[:, up] + theta[:, down]).mean(axis=1)
    theta_p = np.arctan2(tr_p.orientations[..., 1], tr_p.orientations[..., 0])
    sync_p = np.cos(theta_p[:, up] + theta_p[:, down]).mean(axis=1)
    lines = [f"3x3 lattice, k = {K}, spacing {SPACING} b, R* = {r_star:.4f} b, tau_r = {tau_r:.4f}, "
             f"t_end = {t_end} tau_r: integrated in {t_run:.2f} s ({tr.solution.nfev} right-hand sides)",
             f"symmetry axis (middle row): max |Omega_z| = {np.abs(omega[:, axis]).max():.2e}",
             f"mirror pairs: max |Omega_z(up) + Omega_z(down)| = {np.abs(omega[:, up] + omega[:, down]).max():.2e}, "
             f"max |Omega_z| off the axis = {np.abs(omega[:, up]).max():.4f}",
             f"mirror synchronisation S: min over time {sync.min():.15f}; perturbed by 1e-6: 1 - S = "
             f"{1 - sync_p[1]:.1e} at t = {times[1] / tau_r:.1f} tau_r, max {1 - sync_p.min():.1e}, final "
             f"{1 - sync_p[-1]:.1e}",
             "final in-plane angles theta / pi (rows y = -8, 0, 8; columns x = -8, 0, 8): "
             + str(np.round(theta[-1].reshape(3, 3).T / np.pi, 4).tolist())]
    fig, axes = plt.subplots(2, 3, figsize=(15, 9.5), constrained_layout=True)
    xs = np.linspace(-14, 14, 160)
    for col, k in enumerate((0, len(times) // 8, len(times) - 1)):
        ax = axes[0, col]
        im = _frame(ax, fluid, traps, tr.positions[k], tr.orientations[k], times[k] / tau_r, xs)
        fig.colorbar(im, ax=ax, shrink=0.8)
    ax = axes[1, 0]
    for i, style in zip(range(9), ["-"] * 9):
        ax.plot(times / tau_r, omega[:, i] * tau_r, style, label=f"trap ({traps.centres[i, 0]:+.0f}, "
                                                              f"{traps.centres[i, 1]:+.0f})")
    ax.set_xlabel("t / tau_r")
    ax.set_ylabel("Omega_z tau_r")
    ax.set_title("angular velocities (middle row: 0; mirror pairs: opposite)")
    ax.legend(fontsize=7, ncol=3)
    ax = axes[1, 1]
    ax.plot(times / tau_r, theta / np.pi)
    ax.set_xlabel("t / tau_r")
    ax.set_ylabel("theta / pi")
    ax.set_title("in-plane orientation angles")
    ax = axes[1, 2]
    ax.semilogy(times / tau_r, np.maximum(1 - sync, 1e-17), label="symmetric start")
    ax.semilogy(times / tau_r, np.maximum(1 - sync_p, 1e-17), label="angles perturbed by 1e-6")
    ax.set_xlabel("t / tau_r")
    ax.set_ylabel("1 - S")
    ax.legend()
    ax.set_title("mirror synchronisation: 1 - S(t)")
    png = out / "trap_lattice_3x3.png"
    fig.savefig(png, dpi=100)
    if movie:
        _movie(out / "trap_lattice_3x3.mp4", fluid, traps, tr, tau_r, xs)
        png = f"{png} and {out / 'trap_lattice_3x3.mp4'}"
    lines.append(f"wrote {png} in {time.perf_counter() - t0:.1f} s")
    (out / "trap_lattice_3x3.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="output folder")
    parser.add_argument("--t-end", type=float, default=200.0, help="end time in units of tau_r = 8 pi eta b/k")
    parser.add_argument("--movie", action="store_true", help="also write an mp4 (needs imageio-ffmpeg)")
    args = parser.parse_args()
    main(args.out, args.t_end, args.movie)
