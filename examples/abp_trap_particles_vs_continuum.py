"""2D active Brownian particles in a harmonic trap: particle ensemble against the continuum.

Physics: ``dR/dt = v0 p + mu_T F + noise``, ``F = -k R``, p rotating diffusively in the plane
(no hydrodynamic interactions yet: the mean-field closure is its own issue). The continuum is the
steady state of the one-body Smoluchowski equation on (x, y, theta) (smolu.models.abp2d, direct sparse
solve); the ensemble is M independent particles (particles.brownian, compiled). Both are binned on
the same cells and compared with the ensemble's standard errors; moments are checked against the exact
closed hierarchy (particles.exact).

Run:      python examples/abp_trap_particles_vs_continuum.py [--out results] [--realizations 200000]
Expected: about 1 minute on 2 cores; writes results/abp_trap_particles_vs_continuum.png and .txt.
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
from particles import exact  # noqa: E402
from particles.brownian import estimators  # noqa: E402
from particles import fields as F  # noqa: E402
from particles.brownian.integrators import make_ideal_integrator  # noqa: E402
from smolu.models.abp2d import ABP2D, make_grid  # noqa: E402
from smolu.compare.density import compare_density  # noqa: E402

V0, K, KT = 2.0, 0.75, 1.0


def main(out: pathlib.Path, realizations: int) -> None:
    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))  # mu_R = 1, mu_T = 4/3
    kappa, d_t, d_r = fluid.mu_t * K, KT * fluid.mu_t, KT * fluid.mu_r
    init, step = make_ideal_integrator(fluid, kT=KT, dt=2e-3, v0=V0, fields=F.HarmonicTraps(K), plane=(0, 0, 1))
    state = step(init(np.zeros((1, 3)), [[1.0, 0, 0]], realizations=realizations, seed=2018), 5000)
    t_bd = time.perf_counter() - t0
    grid = make_grid((-8, 8), (-8, 8), (48, 48, 24))
    eq = ABP2D(fluid, kT=KT, v0=V0, fields=F.HarmonicTraps(K), scheme="central")
    field = eq.steady_state(grid)
    t_pde = time.perf_counter() - t0 - t_bd
    xy = compare_density(field, state.positions, state.orientations, marginal=(2,))
    xt = compare_density(field, state.positions, state.orientations, marginal=(1,))
    want = exact.trap_moments(2, d_t, d_r, V0, kappa)
    mo_p = estimators.moments(state.positions, state.orientations)
    mo_c = eq.moments(field)

    fig, ax = plt.subplots(2, 2, figsize=(11, 9.5), constrained_layout=True)
    ext = [-8, 8, -8, 8]
    vmax = max(xy.particles.max(), xy.continuum.max())
    for a, data, title in ((ax[0, 0], xy.particles, f"particles (M = {realizations})"),
                           (ax[0, 1], xy.continuum, "continuum (steady state)")):
        im = a.imshow(data.T, origin="lower", extent=ext, vmin=0, vmax=vmax, cmap="magma")
        a.set_title(f"{title}: c(x, y)")
        a.set_xlabel("x / b")
        a.set_ylabel("y / b")
        fig.colorbar(im, ax=a, shrink=0.8)
    # radial profile through y ~ 0 (the row of cells around y = 0), with error bars
    xc = grid.axes_coords[0]
    row = grid.shape[1] // 2
    a = ax[1, 0]
    prof_p = 0.5 * (xy.particles[:, row - 1] + xy.particles[:, row])
    prof_se = 0.5 * np.hypot(xy.standard_error[:, row - 1], xy.standard_error[:, row])
    prof_c = 0.5 * (xy.continuum[:, row - 1] + xy.continuum[:, row])
    a.errorbar(xc, prof_p, yerr=prof_se, fmt="o", ms=3, label="particles (+- 1 SE)")
    a.plot(xc, prof_c, "-", label="continuum")
    a.set_xlabel("x / b (y = 0)")
    a.set_ylabel("c")
    a.set_title("density profile through the trap centre")
    a.legend()
    a = ax[1, 1]
    im = a.imshow(xy.z.T, origin="lower", extent=ext, vmin=-4, vmax=4, cmap="RdBu_r")
    a.set_title(f"z = (particles - continuum)/SE: chi2/dof = {xy.chi2_per_dof:.2f}")
    a.set_xlabel("x / b")
    a.set_ylabel("y / b")
    fig.colorbar(im, ax=a, shrink=0.8)
    png = out / "abp_trap_particles_vs_continuum.png"
    fig.savefig(png, dpi=100)

    lines = [
        f"2D ABPs in a harmonic trap: v0 = {V0}, kappa = mu_T k = {kappa:.4f}, D_T = {d_t:.4f}, D_R = {d_r:.4f}",
        f"particles: {realizations} realizations x 5000 steps in {t_bd:.1f} s; continuum {grid.shape} in {t_pde:.1f} s",
        f"c(x, y): chi2/dof = {xy.chi2_per_dof:.3f} over {xy.cells} cells, max |z| = {xy.max_abs_z:.2f}",
        f"c(x, theta): chi2/dof = {xt.chi2_per_dof:.3f} over {xt.cells} cells, max |z| = {xt.max_abs_z:.2f}",
        f"<r^2>: exact {want['r2']:.4f}, particles {mo_p['r2'][0]:.4f} +- {mo_p['r2'][1]:.4f}, continuum {mo_c['r2']:.4f}",
        f"<r.p>: exact {want['r_dot_p']:.4f}, particles {mo_p['r_dot_p'][0]:.4f} +- {mo_p['r_dot_p'][1]:.4f}, "
        f"continuum {mo_c['r_dot_p']:.4f}",
        f"<x^4>: exact {want['x4']:.4f}, particles {mo_p['x4'][0][0]:.4f} +- {mo_p['x4'][1][0]:.4f}, "
        f"continuum {mo_c['x4']:.4f}",
        f"wrote {png} in {time.perf_counter() - t0:.1f} s",
    ]
    (out / "abp_trap_particles_vs_continuum.txt").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("results"), help="output folder")
    parser.add_argument("--realizations", type=int, default=200_000, help="ensemble size M")
    args = parser.parse_args()
    main(args.out, args.realizations)
