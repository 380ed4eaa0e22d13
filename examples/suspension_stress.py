"""The O(phi) active stress of a suspension (the paper's section `sec:Suspension-stress`), particles vs continuum
vs exact: polar (bottom-heavy), isotropic and trapped swimmers.

Physics: swimmers of radius b in unbounded fluid (eta = 1/6), vs = 1, V2s = +-1 (extensile / contractile), number
density n. The one-body stresslet is -(20/3) pi eta b^2 V^(2s) (docs/conventions.md section 3: the paper's -(28/3)
corrected), so at O(phi) ``Sigma = -(20/3) pi eta b^2 n V2s Q``, ``Q = <p p - I/3>`` (:func:`particles.stress.
dilute_stress`). (1) A homogeneous suspension aligned by a bottom-heavy torque T0: exact law exp((T0/kT) p_z),
the continuum's harmonic expansion (L = 2, 4, 8) and particle ensembles (:func:`smolu.compare.stress.
compare_polar_suspension`); T0 = 0 is the isotropic suspension (no O(phi) active stress). (2) Swimmers in a
harmonic trap: Q = 0, but the local radial order ``Int (u^2 - 1/3) c du`` (u = R_hat . p) is not; particles vs the
(r, u) continuum per shell (:func:`smolu.compare.stress.compare_trapped_suspension`).

Run:      python examples/suspension_stress.py [--out results]
Expected: 18 s (fresh clone, empty numba cache, load 0.6-0.8); writes results/suspension_stress.png and results/suspension_stress.txt.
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
from particles.exact import aligned_orientation  # noqa: E402
from particles.stress import dilute_stress  # noqa: E402
from smolu.compare.stress import compare_polar_suspension, compare_trapped_suspension  # noqa: E402
from smolu.models.harmonic3d import ABPHarmonic3D  # noqa: E402
from smolu.models.trap3d import make_trap_grid  # noqa: E402

B, ETA, VS, N_DENSITY = 1.0, 1.0 / 6.0, 1.0, 0.01


def main(out: pathlib.Path) -> None:
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    kT = 1.0
    xs = np.linspace(0.0, 8.0, 161)
    exact_q = np.array([aligned_orientation(x)[1] for x in xs])
    lines = [f"polar suspension: b = {B}, eta = {ETA:.4f}, vs = {VS}, kT = {kT}, n = {N_DENSITY}; "
             f"Q_zz = <p_z^2> - 1/3, Sigma_zz for V2s = +1 (extensile)"]
    cont = {}
    for L in (2, 4, 8):
        vals = []
        for x in xs[::10]:
            eq = ABPHarmonic3D(fluid, kT=kT, v0=VS, L=L, fields=F.BottomHeavy(x * kT) if x > 0 else None)
            grid = eq.make_grid(((0.0, 1.0),) * 3, (1, 1, 1), periodic=(True,) * 3)
            vals.append(eq.moments(eq.steady_state(grid))["nematic"][2, 2])
        cont[L] = np.array(vals)
        err = np.abs(cont[L][1:] / exact_q[::10][1:] - 1).max()
        lines.append(f"  continuum L = {L}: largest relative error of Q_zz over T0/kT in (0, 8]: {err:.1e}")
    pts = []
    for x in (0.0, 0.5, 1.0, 2.0, 4.0, 8.0):
        # the rotation step's bias is O(mu_R T0 dt): keep mu_R T0 dt <= 0.005 (at T0/kT = 8 and dt = 0.01 the
        # particles' Q_zz is 0.0018 = 3.6 SE low, at dt/4 0.0008 +- 0.0006)
        dt = min(0.01, 0.005 / (fluid.mu_r * x * kT)) if x > 0 else 0.01
        steps = int(round(30.0 / dt))
        c = compare_polar_suspension(fluid, kT=kT, T0=x * kT, V2s=1.0, number_density=N_DENSITY, v0=VS, n_particles=50,
                                     realizations=60, dt=dt, n_steps=steps, sample_every=steps // 30, burn_in=8.0,
                                     seed=11)
        pts.append((x, c))
        lines += c.lines()
    trap = compare_trapped_suspension(fluid, kT=0.5, k=1.0, v0=VS, V2s=1.0, number_density=N_DENSITY,
                                      grid=make_trap_grid(6.0, (60, 160)), n_particles=50, realizations=100, dt=0.01,
                                      n_steps=8000, sample_every=50, burn_in=20.0)
    lines += trap.lines()

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5), constrained_layout=True)
    ax = axes[0]
    ax.plot(xs, exact_q, "k", label="exact: 2/3 - 2 L(x)/x")
    for L, v in cont.items():
        ax.plot(xs[::10], v, "o--" if L < 8 else "s", ms=4, label=f"continuum, L = {L}")
    ax.errorbar([x for x, _ in pts], [c.nematic_particles[2, 2] for _, c in pts],
                [c.nematic_particles_se[2, 2] for _, c in pts], fmt="x", color="tab:red", ms=8, label="particles")
    ax.set_xlabel("T0 / kT")
    ax.set_ylabel("Q_zz = <p_z^2> - 1/3")
    ax.set_title("bottom-heavy swimmers: orientation order")
    ax.legend(fontsize=8)
    ax = axes[1]
    unit = dilute_stress(fluid, N_DENSITY, np.diag([-0.5, -0.5, 1.0]), 1.0)[2, 2]  # Sigma_zz per unit V2s Q_zz
    for v2s, style in ((1.0, "-"), (-1.0, "--")):
        ax.plot(xs, unit * v2s * exact_q, style, label=f"V2s = {v2s:+g} ({'extensile' if v2s > 0 else 'contractile'})")
    ax.errorbar([x for x, _ in pts], [c.stress_particles[2, 2] for _, c in pts],
                [c.stress_particles_se[2, 2] for _, c in pts], fmt="x", color="tab:red", label="particles, V2s = +1")
    ax.axhline(0, color="0.6", lw=0.8)
    ax.set_xlabel("T0 / kT")
    ax.set_ylabel("Sigma_zz (active, O(phi))")
    ax.set_title(f"active stress, n = {N_DENSITY} / b^3")
    ax.legend(fontsize=8)
    ax = axes[2]
    r = 0.5 * (trap.r_edges[1:] + trap.r_edges[:-1])
    ax.plot(r, trap.nematic_radial_continuum, label="continuum (r, u)")
    ax.errorbar(r, trap.nematic_radial_particles, trap.nematic_radial_particles_se, fmt=".", label="particles")
    ax.set_xlabel("r / b")
    ax.set_ylabel("Int (u^2 - 1/3) c du  (per unit r)")
    ax.set_title("trapped swimmers: radial order (Q = 0 overall)")
    ax.legend(fontsize=8)
    png = out / "suspension_stress.png"
    fig.savefig(png, dpi=90)
    lines.append(f"wrote {png} in {time.perf_counter() - t0:.0f} s")
    (out / "suspension_stress.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="output folder")
    main(parser.parse_args().out)
