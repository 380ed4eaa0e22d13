"""Particle vs continuum with hydrodynamic interactions: N active spheres in a harmonic trap in a monolayer.

Continuum: the steady state of :class:`smolu.ABP2D` for ``c1`` normalised to N, without a two-body term
(``ideal``) and with the mean-field closure for a closed system of N particles (``c2 = (1 - 1/N) c1 c1``,
:mod:`closures.pair`). Particles: M realizations of N spheres with full RPY hydrodynamics in the plane
(:mod:`particles.brownian.monolayer`, Cholesky noise and the in-plane Ito drift) and, as the reference
without hydrodynamics, the exact stationary moments of independent ABPs (:func:`particles.brownian.exact.trap_moments`).
Radial densities ``rho(r)`` (per area, integrating to N) are binned on the same rings for all of them.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["TrapHydroComparison", "compare_trap_hydrodynamics", "radial_density"]


@dataclasses.dataclass
class TrapHydroComparison:
    """Radial rings ``r_edges`` (B+1,), densities (B,) and <r^2> of every description; ``particles_se`` and
    ``r2_particles_se`` are standard errors over realizations."""

    r_edges: np.ndarray
    continuum_ideal: np.ndarray
    continuum_mean_field: np.ndarray
    particles: np.ndarray
    particles_se: np.ndarray
    r2_exact_ideal: float
    r2_continuum_ideal: float
    r2_continuum_mean_field: float
    r2_particles: float
    r2_particles_se: float
    n_particles: int
    realizations: int
    picard_iterations: int

    def summary_lines(self) -> list[str]:
        hi = self.r2_particles / self.r2_exact_ideal - 1
        mf = self.r2_continuum_mean_field / self.r2_continuum_ideal - 1
        return [f"N = {self.n_particles} particles per trap, M = {self.realizations} realizations with RPY hydrodynamics",
                f"<r^2> without HI: exact {self.r2_exact_ideal:.4f}, continuum {self.r2_continuum_ideal:.4f}",
                f"<r^2> with HI: particles {self.r2_particles:.4f} +- {self.r2_particles_se:.4f} ({hi:+.1%} vs no HI); "
                f"mean-field continuum {self.r2_continuum_mean_field:.4f} ({mf:+.1%} vs no HI)"]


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
    from particles.brownian import exact
    from particles.brownian.monolayer import make_monolayer_integrator

    from .abp2d import ABP2D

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

    kw = dict(kT=kT, v0=v0, trap_stiffness=trap_stiffness, scheme="central")
    lin = ABP2D(fluid, **kw).steady_state(grid, mass=n)
    mf = ABP2D(fluid, closure=registry.get("mean_field", n_particles=n), **kw).steady_state(grid, mass=n, tol=1e-8)

    rng = np.random.default_rng(seed)
    pos = np.zeros((realizations, n, 3))
    pos[..., :2] = rng.normal(scale=np.sqrt(want["x2"]), size=(realizations, n, 2))
    th = rng.uniform(0, 2 * np.pi, size=(realizations, n))
    ori = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], axis=-1)
    init, step = make_monolayer_integrator(fluid, kT=kT, dt=dt, vs=v0, trap_stiffness=trap_stiffness,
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
    for _ in range(samples):
        step(state, sample_every)
        done += sample_every
        if progress is not None:
            progress(done, total)
        rr = np.linalg.norm(state.positions[..., :2], axis=-1)
        r2 += (rr**2).mean(axis=1) / samples
        for b in range(len(r_edges) - 1):
            counts[:, b] += ((rr >= r_edges[b]) & (rr < r_edges[b + 1])).sum(axis=1) / samples
    area = np.pi * np.diff(r_edges**2)
    dens = counts / area
    return TrapHydroComparison(
        r_edges=r_edges, continuum_ideal=radial_density(lin, r_edges), continuum_mean_field=radial_density(mf, r_edges),
        particles=dens.mean(axis=0), particles_se=dens.std(axis=0, ddof=1) / np.sqrt(realizations),
        r2_exact_ideal=float(r2_exact), r2_continuum_ideal=float(ABP2D.moments(lin)["r2"]),
        r2_continuum_mean_field=float(ABP2D.moments(mf)["r2"]), r2_particles=float(r2.mean()),
        r2_particles_se=float(r2.std(ddof=1) / np.sqrt(realizations)), n_particles=n, realizations=int(realizations),
        picard_iterations=int(getattr(mf, "picard_iterations", 0)))
