"""Particle vs continuum with hydrodynamic interactions: N active spheres in a harmonic trap in a monolayer.

Continuum: the steady state of :class:`smolu.ABP2D` for ``c1`` normalised to N, without a two-body term
(``ideal``) and with the closures of a closed system of N particles (``c2 = (1 - 1/N) c1 c1 g``,
:mod:`closures.pair`): ``mean_field`` (g = 1), ``excluded_volume``, ``tabulated`` with the g(r) measured in
the particle ensemble (pair counts over those of particles shuffled between realizations) and
``tabulated_oriented`` with its g(r, cos), both in the Boltzmann (potential of mean force) form; the closure
test adds the same g with ``steric="none"`` (the exact Brownian term of particles without pair forces, as these
are, which predicts their two-body velocity worse: docs/conventions.md, section 9). The two-body velocity measured in the ensemble is tested against each closure's prediction
(:mod:`closures.testing`), binned in (x, y) and, separately, in (x, y, theta_1). Particles: M realizations of N spheres with full RPY hydrodynamics in the plane
(:mod:`particles.brownian.monolayer`, Cholesky noise and the in-plane Ito drift) and, as the reference
without hydrodynamics, the exact stationary moments of independent ABPs (:func:`particles.exact.trap_moments`).
Radial densities ``rho(r)`` (per area, integrating to N) are binned on the same rings for all of them.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["TrapHydroComparison", "compare_trap_hydrodynamics", "radial_density", "TrapReleaseComparison",
           "compare_trap_release"]


@dataclasses.dataclass
class TrapHydroComparison:
    """Radial rings ``r_edges`` (B+1,), densities (B,) and <r^2> of every description; ``particles_se`` and
    ``r2_particles_se`` are standard errors over realizations."""

    r_edges: np.ndarray
    continuum_ideal: np.ndarray
    continuum_mean_field: np.ndarray
    continuum_tabulated: np.ndarray
    continuum_excluded_volume: np.ndarray
    continuum_tabulated_oriented: np.ndarray
    particles: np.ndarray
    particles_se: np.ndarray
    r2_exact_ideal: float
    r2_continuum_ideal: float
    r2_continuum_mean_field: float
    r2_continuum_tabulated: float
    r2_continuum_excluded_volume: float
    r2_continuum_tabulated_oriented: float
    r2_particles: float
    r2_particles_se: float
    n_particles: int
    realizations: int
    picard_iterations: int
    g_r: np.ndarray
    g: np.ndarray
    closure_report: object = None
    closure_report_theta: object = None

    def summary_lines(self) -> list[str]:
        hi = self.r2_particles / self.r2_exact_ideal - 1
        rel = lambda v: f"{v:.4f} ({v / self.r2_continuum_ideal - 1:+.1%})"  # noqa: E731
        out = [f"N = {self.n_particles} particles per trap, M = {self.realizations} realizations with RPY hydrodynamics",
               f"<r^2> without HI: exact {self.r2_exact_ideal:.4f}, continuum {self.r2_continuum_ideal:.4f}",
               f"<r^2> with HI, particles: {self.r2_particles:.4f} +- {self.r2_particles_se:.4f} ({hi:+.1%} vs exact "
               "without HI)",
               f"<r^2> with HI, continuum (change vs continuum without HI): mean field {rel(self.r2_continuum_mean_field)}, "
               f"excluded volume {rel(self.r2_continuum_excluded_volume)}, tabulated g(r) of the particles "
               f"{rel(self.r2_continuum_tabulated)}, tabulated g(r, cos) {rel(self.r2_continuum_tabulated_oriented)}",
               f"measured g(r) at r = {self.g_r[0]:.2f}, {self.g_r[len(self.g_r) // 4]:.2f}: "
               f"{self.g[0]:.3f}, {self.g[len(self.g) // 4]:.3f}"]
        if self.closure_report is not None:
            out += ["closure test (two-body velocity conditional on the cell of particle 1):"] + \
                self.closure_report.lines()
        if self.closure_report_theta is not None:
            out += ["closure test conditional on (x, y, theta_1), 4 theta bins:"] + self.closure_report_theta.lines()
        return out


def radial_density(field, r_edges) -> np.ndarray:
    """Ring averages of ``rho(x, y) = Int c dtheta`` of an (x, y, theta) field about the origin (per area);
    cells are split into 4 x 4 sub-points so that a ring gets the area it covers."""
    grid = field.grid
    hx, hy, ht = grid.discretization
    rho = field.data.sum(axis=2) * ht
    sub = (np.arange(4) + 0.5) / 4 - 0.5
    x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
    mass = np.zeros(len(r_edges) - 1)
    area = np.zeros(len(r_edges) - 1)
    for sx in sub:
        for sy in sub:
            r = np.hypot(x + sx * hx, y + sy * hy).ravel()
            idx = np.searchsorted(r_edges, r, side="right") - 1
            ok = (idx >= 0) & (idx < len(mass))
            np.add.at(mass, idx[ok], rho.ravel()[ok] * hx * hy / 16)
    area = np.pi * np.diff(np.asarray(r_edges, float) ** 2)
    return mass / area


def compare_trap_hydrodynamics(fluid, *, kT: float, v0: float, trap_stiffness: float, n_particles: int, grid,
                               realizations: int, steps: int, dt: float, seed=0, sample_every: int = 100,
                               samples: int = 10, r_edges=None, progress=None) -> TrapHydroComparison:
    """Run both descriptions (module docstring). The particles start from independent draws of a Gaussian of
    the exact variance, relax for ``steps`` steps, then ``samples`` samples ``sample_every`` steps apart are
    averaged (their spread over realizations gives the standard errors)."""
    from closures import registry
    from particles import exact
    from particles.brownian.monolayer import make_monolayer_integrator

    from ..models.abp2d import ABP2D

    n = int(n_particles)
    if n < 2:
        raise ValueError(f"n_particles must be >= 2 for hydrodynamic interactions, got {n_particles!r}")
    if realizations < 2 or steps < 1 or samples < 1 or sample_every < 1:
        raise ValueError("realizations >= 2, steps >= 1, samples >= 1 and sample_every >= 1 are required")
    kappa = fluid.mu_t * trap_stiffness
    want = exact.trap_moments(2, kT * fluid.mu_t, kT * fluid.mu_r, v0, kappa)
    r2_exact = 2 * want["x2"]
    if r_edges is None:
        r_edges = np.linspace(0.0, 3.0 * np.sqrt(r2_exact), 16)
    r_edges = np.asarray(r_edges, float)

    from particles.fields import HarmonicTraps

    kw = dict(kT=kT, v0=v0, fields=HarmonicTraps(trap_stiffness), scheme="central")
    one = ABP2D(fluid, **kw)  # the one-body model: its moments are those of every density below
    lin = one.steady_state(grid, mass=n)
    mf = ABP2D(fluid, closure=registry.get("mean_field", n_particles=n), **kw).steady_state(grid, mass=n, tol=1e-8)
    ev = ABP2D(fluid, closure=registry.get("excluded_volume", n_particles=n), **kw).steady_state(grid, mass=n,
                                                                                                  tol=1e-8)

    rng = np.random.default_rng(seed)
    pos = np.zeros((realizations, n, 3))
    pos[..., :2] = rng.normal(scale=np.sqrt(want["x2"]), size=(realizations, n, 2))
    th = rng.uniform(0, 2 * np.pi, size=(realizations, n))
    ori = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], axis=-1)
    from particles.fields import HarmonicTraps

    init, step = make_monolayer_integrator(fluid, kT=kT, dt=dt, v0=v0,
                                           fields=HarmonicTraps(trap_stiffness) if trap_stiffness else None,
                                           max_jump=3.0 * fluid.radius)
    state = init(pos, ori, seed=seed)
    total = steps + samples * sample_every
    done = 0
    while done < steps:
        k = min(steps - done, 500)
        step(state, k)
        done += k
        if progress is not None:
            progress(done, total)
    r2 = np.zeros(realizations)
    counts = np.zeros((realizations, len(r_edges) - 1))
    spos, sori = [], []
    for _ in range(samples):
        step(state, sample_every)
        spos.append(state.positions.copy())
        sori.append(state.orientations.copy())
        done += sample_every
        if progress is not None:
            progress(done, total)
        rr = np.linalg.norm(state.positions[..., :2], axis=-1)
        r2 += (rr**2).mean(axis=1) / samples
        for b in range(len(r_edges) - 1):
            counts[:, b] += ((rr >= r_edges[b]) & (rr < r_edges[b + 1])).sum(axis=1) / samples
    area = np.pi * np.diff(r_edges**2)
    dens = counts / area
    # samples realization-major, so that batches of configurations hold whole realizations
    spos = np.stack(spos, 1).reshape(-1, n, 3)
    sori = np.stack(sori, 1).reshape(-1, n, 3)
    from closures.testing import tabulated_from_ensemble
    from particles.brownian.estimators import pair_correlation

    g_edges = np.linspace(0.0, 8.0 * fluid.radius, 33)
    g = pair_correlation(spos, g_edges, dim=2)
    g_r = 0.5 * (g_edges[1:] + g_edges[:-1])
    tab = tabulated_from_ensemble(spos, sori, fluid, n_particles=n, r_edges=g_edges)
    tab_or = tabulated_from_ensemble(spos, sori, fluid, n_particles=n, r_edges=g_edges, oriented=True)
    tb = ABP2D(fluid, closure=tab, **kw).steady_state(grid, mass=n, tol=1e-8)
    to = ABP2D(fluid, closure=tab_or, **kw).steady_state(grid, mass=n, tol=1e-8)
    report = report_theta = None
    if spos.shape[0] >= 40:
        from closures.testing import evaluate_closures

        from ..models.abp2d import make_grid

        # the velocity is measured on cells twice as wide as the continuum's (statistics per cell)
        (x0, x1), (y0, y1), _ = grid.axes_bounds
        mgrid = make_grid((x0, x1), (y0, y1), (max(8, grid.shape[0] // 2), max(8, grid.shape[1] // 2), 16))
        x, y = np.meshgrid(*mgrid.axes_coords[:2], indexing="ij")
        for bins in (1, 4):
            rep = evaluate_closures(fluid, mgrid, spos, sori, kT=kT, forces=-trap_stiffness * spos[..., :2],
                                    force_cells=np.stack([-trap_stiffness * x, -trap_stiffness * y]),
                                    min_counts=200.0 / bins, theta_bins=bins, r_edges=g_edges,
                                    closures=("mean_field", "excluded_volume", "tabulated", "tabulated_oriented",
                                              "tabulated_none", "tabulated_oriented_none"))
            report, report_theta = (rep, report_theta) if bins == 1 else (report, rep)
    return TrapHydroComparison(
        r_edges=r_edges, continuum_ideal=radial_density(lin, r_edges), continuum_mean_field=radial_density(mf, r_edges),
        continuum_tabulated=radial_density(tb, r_edges), continuum_excluded_volume=radial_density(ev, r_edges),
        continuum_tabulated_oriented=radial_density(to, r_edges),
        r2_continuum_tabulated=float(one.moments(tb)["r2"]), r2_continuum_excluded_volume=float(one.moments(ev)["r2"]),
        r2_continuum_tabulated_oriented=float(one.moments(to)["r2"]),
        g_r=g_r, g=g, closure_report=report, closure_report_theta=report_theta,
        particles=dens.mean(axis=0), particles_se=dens.std(axis=0, ddof=1) / np.sqrt(realizations),
        r2_exact_ideal=float(r2_exact), r2_continuum_ideal=float(one.moments(lin)["r2"]),
        r2_continuum_mean_field=float(one.moments(mf)["r2"]), r2_particles=float(r2.mean()),
        r2_particles_se=float(r2.std(ddof=1) / np.sqrt(realizations)), n_particles=n, realizations=int(realizations),
        picard_iterations=int(getattr(mf, "picard_iterations", 0)))


@dataclasses.dataclass
class TrapReleaseComparison:
    """<r^2>(t) per particle after a harmonic trap is weakened from ``k_initial`` to ``k_final`` at t = 0
    (passive spheres, equilibrium at t = 0): exact without HI (Ornstein-Uhlenbeck), continuum without and with
    the mean-field closure, particles with RPY hydrodynamics (mean +- SE over realizations)."""

    times: np.ndarray
    exact_ideal: np.ndarray
    continuum_ideal: np.ndarray
    continuum_mean_field: np.ndarray
    particles: np.ndarray
    particles_se: np.ndarray
    n_particles: int
    realizations: int


def compare_trap_release(fluid, *, kT: float, k_initial: float, k_final: float, n_particles: int, grid, times,
                         realizations: int, dt: float, seed=0) -> TrapReleaseComparison:
    """Passive spheres in a monolayer, relaxing after the trap is weakened (in the spirit of Rex & Loewen,
    PRL 101, 148302 (2008)). At t = 0 they are in equilibrium in ``k_initial`` -- the Boltzmann density, with
    or without HI, and ``c2 = (1 - 1/N) c1 c1`` exactly -- so the mean-field closure is exact at t = 0 and
    the comparison tests it during the relaxation. ``times`` (increasing, > 0) are multiples of ``dt``."""
    import pde
    from closures import registry
    from particles.brownian.monolayer import make_monolayer_integrator

    from ..models.abp2d import ABP2D

    n = int(n_particles)
    times = np.asarray(times, float)
    if n < 2 or realizations < 2 or not (k_initial > 0 and k_final > 0) or times.ndim != 1 or np.any(times <= 0) \
            or np.any(np.diff(times) <= 0):
        raise ValueError("n_particles >= 2, realizations >= 2, k_initial, k_final > 0 and increasing times > 0 "
                         "are required")
    steps = np.rint(times / dt).astype(int)
    if np.any(np.abs(steps * dt - times) > 1e-9 * times):
        raise ValueError(f"times must be multiples of dt = {dt:g}")
    var0, var1 = kT / k_initial, kT / k_final
    exact_r2 = 2 * (var1 + (var0 - var1) * np.exp(-2 * fluid.mu_t * k_final * times))

    x, y, _ = np.meshgrid(*grid.axes_coords, indexing="ij")
    c0 = np.exp(-(x**2 + y**2) / (2 * var0))
    c0 *= n / (c0.sum() * np.prod(grid.discretization))
    out = {}
    for name, closure in (("ideal", None), ("mean_field", registry.get("mean_field", n_particles=n))):
        from particles.fields import HarmonicTraps

        eq = ABP2D(fluid, kT=kT, fields=HarmonicTraps(k_final), scheme="central", closure=closure)
        field = pde.ScalarField(grid, c0.copy())
        h = 0.5 * eq.stable_dt(grid, field.data if closure is not None else None)
        t, vals = 0.0, []
        for tt in times:
            field = eq.evolve(field, tt - t, min(h, tt - t))
            t = tt
            vals.append(eq.moments(field)["r2"])
        out[name] = np.array(vals)

    rng = np.random.default_rng(seed)
    pos = np.zeros((realizations, n, 3))
    pos[..., :2] = rng.normal(scale=np.sqrt(var0), size=(realizations, n, 2))
    ori = np.zeros_like(pos)
    ori[..., 0] = 1.0
    from particles.fields import HarmonicTraps

    init, step = make_monolayer_integrator(fluid, kT=kT, dt=dt, fields=HarmonicTraps(k_final),
                                           max_jump=3.0 * fluid.radius)
    state = init(pos, ori, seed=seed)
    r2, se, done = [], [], 0
    for s in steps:
        step(state, int(s - done))
        done = int(s)
        per = (state.positions[..., :2] ** 2).sum(-1).mean(axis=1)
        r2.append(per.mean())
        se.append(per.std(ddof=1) / np.sqrt(realizations))
    return TrapReleaseComparison(times, exact_r2, out["ideal"], out["mean_field"], np.array(r2), np.array(se), n,
                                 int(realizations))
