"""Contractile and extensile dipoles in a spherical confinement, in the continuum (paper section
`sec:Active-pressure`).

Spheres (b = 1, mu_T = 1, kT = 1) with orientation fixed along z (bottom-heavy limit), 2s slip V2s = -1
(contractile) or +1 (extensile), N = 20 particles in the smooth confinement U = (k_c/2)(r - R)^2, R = 4 b,
k_c = 2 kT/b^2; mean-field pair closure (smolu.models.dipoles3d.ConfinedDipoles3D):

    d_t rho = -div[(mu_T F + U[rho]) rho - D_T grad rho],   U = mu^TT * (F rho - kT grad rho) + pi^(T,2s).V^(2s) * rho.

Writes to --out (default results/confined_dipoles/): slices rho(x, 0, z) of both steady states, the fluid
pressure p(theta) (phi-averaged) on the confining sphere |r| = R and on an enclosing sphere |r| = 2R (active 2s
part and total with the confinement's force term), and a summary.json. Runs in about 20 s on 2 cores (24^3 grid; measured 19 s).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import particles  # noqa: E402
from particles.fields import SphericalConfinement  # noqa: E402
from smolu.models.dipoles3d import ConfinedDipoles3D, make_confinement_grid  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/confined_dipoles")
    ap.add_argument("--n", type=int, default=24, help="cells per axis")
    ap.add_argument("--particles", type=float, default=20.0)
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (6 * np.pi))
    conf = SphericalConfinement(4.0, 2.0)
    grid = make_confinement_grid(6.0, args.n)
    theta = np.linspace(0, np.pi, 37)
    cases = {"contractile": -1.0, "extensile": 1.0, "no slip": 0.0}
    res, summary = {}, {}
    for name, v2s in cases.items():
        eq = ConfinedDipoles3D(fluid, kT=1.0, fields=conf, slip={"V2s": v2s} if v2s else None)
        st = eq.steady_state(grid, mass=args.particles)
        m = eq.moments(st)
        p = {f"{part}@{a:g}": eq.sphere_pressure(st, theta, radius=a, part=part, n_phi=16,
                                                   supersample=2 if a == conf.R else 1)
             for a in (conf.R, 2 * conf.R) for part in ("active", "total")}
        res[name] = (st, p)
        summary[name] = {"V2s": v2s, "iterations": st.iterations, "x2": m["x2"], "z2": m["z2"],
                         "anisotropy_z2_over_x2": m["anisotropy"],
                         **{f"p_pole-p_equator[{k}]": float(v[0] - v[len(theta) // 2]) for k, v in p.items()}}
        print(name, json.dumps(summary[name]))
    x, _, z = grid.axes_coords
    j = args.n // 2
    fig, axs = plt.subplots(1, 3, figsize=(13, 4))
    for ax, name in zip(axs, ("contractile", "extensile")):
        st = res[name][0]
        sl = 0.5 * (st.data[:, j - 1, :] + st.data[:, j, :]) if args.n % 2 == 0 else st.data[:, j, :]
        im = ax.pcolormesh(x, z, sl.T, shading="auto")
        ax.add_patch(plt.Circle((0, 0), conf.R, fill=False, color="w", ls="--"))
        ax.set(aspect="equal", xlabel="x / b", ylabel="z / b",
               title=f"{name}: <z^2>/<x^2> = {summary[name]['anisotropy_z2_over_x2']:.3f}")
        fig.colorbar(im, ax=ax, label="rho(x, 0, z)")
    ax = axs[2]
    for name, col in (("contractile", "C0"), ("extensile", "C3"), ("no slip", "k")):
        p = res[name][1]
        ax.plot(np.degrees(theta), p[f"total@{conf.R:g}"], color=col, label=f"{name}, total, |r| = R")
        ax.plot(np.degrees(theta), 10 * p[f"active@{2 * conf.R:g}"], color=col, ls=":",
                label=f"{name}, active x10, |r| = 2R")
    ax.set(xlabel="polar angle theta (deg)", ylabel="fluid pressure p(theta)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "confined_dipoles.png", dpi=130)
    summary["run_time_s"] = time.perf_counter() - t0
    summary["grid"] = list(grid.shape)
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"wrote {out}/confined_dipoles.png and summary.json in {summary['run_time_s']:.1f} s")


if __name__ == "__main__":
    main()
