"""Particle vs continuum with hydrodynamic interactions: the two cases of the closures issue, with pictures.

1. Passive spheres released from a trap (in the spirit of Rex & Loewen, PRL 101, 148302 (2008)): N = 10 spheres
   in a monolayer, trap weakened from k = 0.1 to 0.025 kT/b^2 at t = 0. <r^2>(t) of RPY particles
   (particles.brownian.monolayer) against the continuum without and with the mean-field closure
   (smolu.compare.hydro.compare_trap_release) and the exact relaxation without HI.
2. The paper's confined dipoles: N = 20 spheres with orientation fixed along z, 2s slip V2s = -1 (contractile)
   and +1 (extensile), smooth spherical confinement R = 4 b, k_c = 2 kT/b^2: anisotropy <z^2>/<x^2> and the active
   pressure on the sphere |r| = 2R, RPY particles (particles.brownian.dipoles) against the mean-field continuum
   (smolu.compare.dipoles).

Units b = 1, kT = 1; mu_T = 4/3 (case 1), 1 (case 2).
Run:      python examples/hydrodynamics_particles_vs_continuum.py [--out results] [--scale 1.0]
Expected: about 4 minutes on 2 cores at --scale 1 (realizations scale with --scale); writes
          results/hydrodynamics_particles_vs_continuum.png and .json.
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
from smolu.models.abp2d import make_grid  # noqa: E402
from smolu.compare.dipoles import compare_confined_dipoles  # noqa: E402
from smolu.compare.hydro import compare_trap_release  # noqa: E402
from smolu.models.dipoles3d import make_confinement_grid  # noqa: E402


def main(out: pathlib.Path, scale: float) -> None:
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    mono = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    times = np.array([1.0, 2.0, 4.0, 8.0, 16.0, 32.0])
    rel = compare_trap_release(mono, kT=1.0, k_initial=0.1, k_final=0.025, n_particles=10,
                               grid=make_grid((-30, 30), (-30, 30), (48, 48, 4)), times=times,
                               realizations=max(20, int(1000 * scale)), dt=1e-2, seed=1)
    bulk = particles.Unbounded(radius=1.0, viscosity=1 / (6 * np.pi))
    conf = SphericalConfinement(4.0, 2.0)
    dip = {name: compare_confined_dipoles(bulk, kT=1.0, confinement=conf, n_particles=20, V2s=v, realizations=
                                          max(10, int(120 * scale)), grid=make_confinement_grid(6.0, 20), steps=3000,
                                          dt=0.01, sample_every=100, samples=10, seed=3, pressure_samples=100)
           for name, v in (("contractile", -1.0), ("extensile", 1.0))}

    fig, ax = plt.subplots(1, 3, figsize=(16, 4.6), constrained_layout=True)
    a = ax[0]
    a.errorbar(times, rel.particles, yerr=rel.particles_se, fmt="o", label="particles, RPY (+- 1 SE)")
    a.plot(times, rel.exact_ideal, "k-", label="exact, no HI")
    a.plot(times, rel.continuum_ideal, "--", label="continuum, no HI")
    a.plot(times, rel.continuum_mean_field, "-.", label="continuum, mean-field HI")
    a.set(xscale="log", xlabel="t (b^2/(mu_T kT))", ylabel="<r^2>", title="release from a trap, N = 10, monolayer")
    a.legend()
    a = ax[1]
    names = list(dip)
    xs = np.arange(len(names))
    a.bar(xs - 0.27, [dip[k].anisotropy_particles for k in names], 0.27,
          yerr=[dip[k].anisotropy_particles_se for k in names], label="particles, RPY")
    a.bar(xs, [dip[k].anisotropy_continuum for k in names], 0.27, label="continuum, mean field")
    a.bar(xs + 0.27, [dip[k].anisotropy_closures["tabulated_oriented"] for k in names], 0.27,
          label="continuum, particles' g(r, cos)")
    a.axhline(1.0, color="k", lw=0.8)
    a.set(xticks=xs, xticklabels=names, ylabel="<z^2>/<x^2>", title="confined dipoles: shape of the cloud")
    a.legend()
    a = ax[2]
    for k, style in zip(names, ("C0", "C3")):
        d = dip[k]
        a.errorbar(np.degrees(d.theta), d.pressure_particles, yerr=d.pressure_particles_se, fmt="o", ms=3,
                   color=style, label=f"{k}: particles")
        a.plot(np.degrees(d.theta), d.pressure_continuum, "-", color=style, label=f"{k}: continuum")
    a.set(xlabel="polar angle on |r| = 2R (deg)", ylabel="active pressure (kT/b^3)",
          title="2s pressure on the enclosing sphere")
    a.legend(fontsize=8)
    fig.savefig(out / "hydrodynamics_particles_vs_continuum.png", dpi=120)
    summary = {"trap_release": {k: np.asarray(getattr(rel, k)).tolist() for k in
                                ("times", "exact_ideal", "continuum_ideal", "continuum_mean_field", "particles",
                                 "particles_se")},
               "confined_dipoles": {k: {"anisotropy_particles": d.anisotropy_particles,
                                        "anisotropy_particles_se": d.anisotropy_particles_se,
                                        "anisotropy_continuum": d.anisotropy_continuum,
                                        "anisotropy_closures": d.anisotropy_closures} for k, d in dip.items()},
               "seconds": time.perf_counter() - t0}
    (out / "hydrodynamics_particles_vs_continuum.json").write_text(json.dumps(summary, indent=1))
    for d in dip.values():
        print("\n".join(d.lines()))
    print(f"release: <r^2>(t = {times[1]:g}) particles {rel.particles[1]:.3f} +- {rel.particles_se[1]:.3f}, mean field "
          f"{rel.continuum_mean_field[1]:.3f}, no HI {rel.exact_ideal[1]:.3f}")
    print(f"wrote {out}/hydrodynamics_particles_vs_continuum.png in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"))
    ap.add_argument("--scale", type=float, default=1.0, help="multiply the number of realizations")
    args = ap.parse_args()
    main(args.out, args.scale)
