"""Particle vs continuum with hydrodynamics for the paper's confined dipoles (section `sec:Active-pressure`).

Continuum: the steady states of :class:`smolu.models.dipoles3d.ConfinedDipoles3D` (N particles, fixed orientation
p = z, 2s slip ``V2s``, smooth spherical confinement) with the mean-field closure and, after the particles have
run, with their own pair correlation: ``tabulated`` g(r) and ``tabulated_oriented`` g(r, cos), cos = p . r^,
in the Boltzmann (potential of mean force) form, and ``tabulated_oriented_none`` without pair forces
(``steric="none"``, exact for these particles, which overlap freely: the Brownian term then vanishes in 3D). Particles: M realizations of N spheres with
full RPY hydrodynamics and the 2s pair flows (:mod:`particles.brownian.dipoles`, the same regularisation:
slip kernels cut at r < 2b). Compared: the anisotropy ``<z^2>/<x^2>`` (``<x^2>`` the mean of the x and y second
moments) with its standard error over realizations (delta method), and the active (2s) fluid pressure on a
sphere of radius ``pressure_radius`` as a function of the polar angle (particles: the exact pressure field of
the 2s singularities, :meth:`particles.Unbounded.pressure`, averaged over samples and azimuths).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["DipoleComparison", "compare_confined_dipoles"]


@dataclasses.dataclass
class DipoleComparison:
    v2s: float
    anisotropy_particles: float
    anisotropy_particles_se: float
    anisotropy_continuum: float
    theta: np.ndarray
    pressure_particles: np.ndarray
    pressure_particles_se: np.ndarray
    pressure_continuum: np.ndarray
    pressure_radius: float
    #: <z^2>/<x^2> of the continuum with the particles' g, per closure (``tabulated=True``)
    anisotropy_closures: dict = dataclasses.field(default_factory=dict)

    def lines(self) -> list[str]:
        d = lambda p: p[0] - p[len(p) // 2]  # noqa: E731  pole minus equator
        tab = "".join(f", {k} {v:.4f}" for k, v in self.anisotropy_closures.items())
        return [f"V2s = {self.v2s:+g}: <z^2>/<x^2> particles {self.anisotropy_particles:.4f} +- "
                f"{self.anisotropy_particles_se:.4f}, continuum: mean field {self.anisotropy_continuum:.4f}{tab}",
                f"  active pressure on |r| = {self.pressure_radius:g}, pole - equator: particles "
                f"{d(self.pressure_particles):.4g}, continuum {d(self.pressure_continuum):.4g}"]


def compare_confined_dipoles(fluid, *, kT: float, confinement, n_particles: int, V2s: float, grid, realizations: int,
                             steps: int, dt: float, sample_every: int = 100, samples: int = 20, seed=0,
                             pressure_radius: float | None = None, theta=None, pressure_samples: int = 200,
                             tabulated: bool = True):
    """Run both descriptions (module docstring); particles start from a Gaussian of width R/2. ``tabulated``:
    also the continuum with the particles' g(r) and g(r, cos) (two more steady states)."""
    from particles import SlipModes
    from particles.brownian.dipoles import make_fixed_orientation_integrator

    from ..models.dipoles3d import ConfinedDipoles3D

    n = int(n_particles)
    if n < 2 or realizations < 2 or steps < 1 or samples < 1:
        raise ValueError("n_particles >= 2, realizations >= 2, steps >= 1 and samples >= 1 are required")
    big_r = float(confinement.R)
    a = 2 * big_r if pressure_radius is None else float(pressure_radius)
    theta = np.linspace(0, np.pi, 19) if theta is None else np.asarray(theta, float)
    from closures import registry

    # a closed system of N: c2 = (1 - 1/N) c1 c1 g (the particles' g is normalised the same way)
    eq = ConfinedDipoles3D(fluid, kT=kT, fields=confinement, slip={"V2s": V2s} if V2s else None,
                           closure=registry.get("mean_field", n_particles=n))
    st = eq.steady_state(grid, mass=n)
    cont = eq.moments(st)["anisotropy"]
    p_cont = eq.sphere_pressure(st, theta, radius=a, part="active", n_phi=16, supersample=1)

    rng = np.random.default_rng(seed)
    init, step = make_fixed_orientation_integrator(fluid, kT=kT, dt=dt, slip={"V2s": V2s}, fields=confinement,
                                                   max_jump=3.0 * fluid.radius)
    state = step(init(rng.normal(scale=big_r / 2, size=(realizations, n, 3)), seed=seed), steps)
    z2, x2 = np.zeros(realizations), np.zeros(realizations)
    configs = []
    for _ in range(samples):
        step(state, sample_every)
        z2 += (state.positions[..., 2] ** 2).mean(1) / samples
        x2 += 0.5 * (state.positions[..., 0] ** 2 + state.positions[..., 1] ** 2).mean(1) / samples
        configs.append(state.positions.copy())
    ratio = z2.mean() / x2.mean()
    cov = np.cov(np.stack([z2, x2]), ddof=1) / realizations
    grad = np.array([1 / x2.mean(), -z2.mean() / x2.mean() ** 2])
    se = float(np.sqrt(grad @ cov @ grad))

    phi = 2 * np.pi * np.arange(8) / 8
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    pts = a * np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1).reshape(-1, 3)
    pz = np.array([0.0, 0.0, 1.0])
    modes = SlipModes.uniaxial(np.tile(pz, (n, 1)), V2s=V2s)
    allc = np.concatenate(configs, axis=0)
    pick = np.linspace(0, len(allc) - 1, min(pressure_samples, len(allc))).astype(int)
    vals = np.array([fluid.pressure(pts, allc[k], modes=modes).reshape(th.shape).mean(axis=1) for k in pick])
    tab = {}
    if tabulated:
        from closures.testing import tabulated_from_ensemble

        ori = np.broadcast_to(pz, allc.shape)
        kw = dict(n_particles=n, r_edges=np.linspace(0.0, 6.0 * fluid.radius, 25),
                  cos_edges=np.linspace(-1.0, 1.0, 9), dim=3)
        closures = {"tabulated": tabulated_from_ensemble(allc, ori, fluid, **kw),
                    "tabulated_oriented": tabulated_from_ensemble(allc, ori, fluid, oriented=True, **kw),
                    "tabulated_oriented_none": tabulated_from_ensemble(allc, ori, fluid, oriented=True, steric="none",
                                                                       **kw)}
        for name, cl in closures.items():
            eq_t = ConfinedDipoles3D(fluid, kT=kT, fields=confinement, closure=cl,
                                     slip={"V2s": V2s} if V2s else None)
            tab[name] = float(eq_t.moments(eq_t.steady_state(grid, mass=n))["anisotropy"])
    return DipoleComparison(float(V2s), float(ratio), se, float(cont), theta, vals.mean(0),
                            vals.std(0, ddof=1) / np.sqrt(len(pick)), np.asarray(p_cont), a, tab)
