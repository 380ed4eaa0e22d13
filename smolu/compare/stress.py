"""Particle vs continuum for the O(phi) active stress of a suspension (section `sec:Suspension-stress`).

The one-body stresslet of a uniaxial swimmer is linear in ``V^(2s) = V2s (p p - I/3)``, so at O(phi) the active
stress of swimmers at number density n is ``Sigma = n V2s S^(2s)[Q]`` with ``Q = <p p - I/3>``
(:func:`particles.stress.dilute_stress`; ``-(20/3) pi eta b^2 n V2s Q`` in unbounded fluid). Both sides give Q:
the particles as the ensemble mean (:func:`particles.brownian.estimators.moments`, standard error over
realizations), the continuum as ``model.moments(state)["nematic"]``.

- :func:`compare_polar_suspension`: a homogeneous suspension aligned by a bottom-heavy torque ``T0 p x z_hat``
  (ideal ABPs; the continuum :class:`smolu.models.harmonic3d.ABPHarmonic3D` to order L on one periodic cell), and
  the exact Boltzmann law ``exp((T0/kT) p_z)`` (:func:`particles.exact.aligned_orientation`). ``T0 = 0`` is the
  isotropic suspension (no O(phi) active stress), ``T0/kT -> infinity`` the aligned one.
- :func:`compare_trapped_suspension`: swimmers in harmonic traps (one per trap, n traps per volume). Q vanishes
  (isotropic trap), so does the mean O(phi) stress; the local stress does not: swimmers at the rim point
  outwards, ``R_hat . Q(R) . R_hat = Int (u^2 - 1/3) c du`` (u = R_hat . p), compared per radial shell with the
  continuum :class:`smolu.models.trap3d.ABPTrap3D`.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from particles import exact
from particles import fields as F
from particles.brownian.ensemble import run_ideal_ensemble
from particles.brownian.estimators import moments
from particles.stress import dilute_stress

__all__ = ["StressComparison", "compare_polar_suspension", "TrapStressProfile", "compare_trapped_suspension"]


@dataclasses.dataclass
class StressComparison:
    """Orientation tensors ``<p p - I/3>`` (3, 3) and O(phi) active stresses (3, 3) [force/area] of the particles
    (with standard errors over realizations), the continuum and the exact law (None where there is none);
    ``max_abs_z``: the largest |particles - continuum|/SE over the entries with SE > 0."""

    label: str
    nematic_particles: np.ndarray
    nematic_particles_se: np.ndarray
    nematic_continuum: np.ndarray
    nematic_exact: np.ndarray | None
    stress_particles: np.ndarray
    stress_particles_se: np.ndarray
    stress_continuum: np.ndarray
    stress_exact: np.ndarray | None
    max_abs_z: float
    realizations: int
    n_particles: int

    def lines(self) -> list[str]:
        e = "" if self.stress_exact is None else f", exact {self.stress_exact[2, 2]:.6g}"
        return [f"{self.label}: Q_zz particles {self.nematic_particles[2, 2]:.5f} +- "
                f"{self.nematic_particles_se[2, 2]:.5f}, continuum {self.nematic_continuum[2, 2]:.6f}"
                + ("" if self.nematic_exact is None else f", exact {self.nematic_exact[2, 2]:.6f}"),
                f"  Sigma_zz particles {self.stress_particles[2, 2]:.6g} +- {self.stress_particles_se[2, 2]:.2g}, "
                f"continuum {self.stress_continuum[2, 2]:.6g}{e}; max |z| {self.max_abs_z:.2f} "
                f"({self.realizations} realizations x {self.n_particles} particles)"]


def _check_counts(**counts):
    for name, (value, low) in counts.items():
        if int(value) != value or value < low:
            raise ValueError(f"{name} must be an integer >= {low}, got {value!r}")


def _ideal_samples(fluid, field, *, n_particles, realizations, n_steps, kT, dt, v0, sample_every, seed, burn_in):
    """Ideal swimmers from isotropic orientations at the origin under ``field``: the samples after ``burn_in``,
    pooled per realization, (M, S N, 3) positions and orientations."""
    rng = np.random.default_rng(seed)
    p0 = rng.normal(size=(n_particles, 3))
    p0 /= np.linalg.norm(p0, axis=1, keepdims=True)
    res = run_ideal_ensemble(fluid, positions=np.zeros((n_particles, 3)), orientations=p0, realizations=realizations,
                             n_steps=n_steps, kT=kT, dt=dt, v0=v0, fields=field, sample_every=sample_every, seed=seed)
    return _pooled(res, burn_in)


def _pooled(res, burn_in: float):
    """Samples after ``burn_in`` of an ensemble, (S, M, N, 3) -> (M, S N, 3) per realization."""
    keep = res.times >= burn_in
    if not keep.any():
        raise ValueError(f"burn_in = {burn_in} leaves no sample (last sample at t = {res.times[-1]:g})")
    pos, ori = res.positions[keep], res.orientations[keep]
    s, m, n = pos.shape[:3]
    return (pos.transpose(1, 0, 2, 3).reshape(m, s * n, 3), ori.transpose(1, 0, 2, 3).reshape(m, s * n, 3))


def _max_z(a, b, se):
    ok = se > 0
    return float(np.max(np.abs(a[ok] - b[ok]) / se[ok])) if ok.any() else float("nan")


def compare_polar_suspension(fluid, *, kT: float, T0: float, V2s: float, number_density: float, v0: float = 0.0,
                             L: int = 8, n_particles: int = 50, realizations: int = 100, dt: float = 0.01,
                             n_steps: int = 2000, sample_every: int = 100, burn_in: float | None = None,
                             seed: int = 0) -> StressComparison:
    """Homogeneous suspension aligned by ``BottomHeavy(T0)``: particles (ideal ABPs from isotropic orientations,
    samples after ``burn_in``, default ``5/D_R``), continuum (harmonic expansion to order ``L``), exact.

    Raises:
        ValueError: kT not positive, T0 negative or not finite, V2s/number_density not finite (number_density >= 0),
            counts not positive integers, or no sample after burn_in.
    """
    kT = float(kT)
    if not (np.isfinite(kT) and kT > 0):
        raise ValueError(f"kT must be a positive finite number, got {kT!r}")
    if not (np.isfinite(float(T0)) and float(T0) >= 0):
        raise ValueError(f"T0 must be a finite number >= 0 (0: isotropic), got {T0!r}")
    _check_counts(n_particles=(n_particles, 1), realizations=(realizations, 2), n_steps=(n_steps, 1),
                  sample_every=(sample_every, 1), L=(L, 2))
    from ..models.harmonic3d import ABPHarmonic3D

    field = F.BottomHeavy(float(T0)) if float(T0) != 0 else None  # T0 = 0: the isotropic suspension
    burn = 5.0 / (kT * fluid.mu_r) if burn_in is None else float(burn_in)
    pos, ori = _ideal_samples(fluid, field, n_particles=n_particles, realizations=realizations, n_steps=n_steps, kT=kT,
                              dt=dt, v0=v0, sample_every=sample_every, seed=seed, burn_in=burn)
    q_p, q_se = moments(pos, ori)["nematic"]
    eq = ABPHarmonic3D(fluid, kT=kT, v0=v0, L=L, fields=field)
    grid = eq.make_grid(((0.0, 1.0),) * 3, (1, 1, 1), periodic=(True,) * 3)  # homogeneous: one periodic cell
    q_c = np.asarray(eq.moments(eq.steady_state(grid))["nematic"])
    q_e = exact.aligned_orientation(float(T0) / kT)[1] * np.diag([-0.5, -0.5, 1.0])
    def st(q):  # the particles' mean is symmetric and traceless only to round-off
        return dilute_stress(fluid, number_density, 0.5 * (q + q.T) - np.trace(q) * np.eye(3) / 3, V2s)

    s_p, s_c, s_e = st(q_p), st(q_c), st(q_e)
    s_se = abs(st(np.diag([-0.5, -0.5, 1.0]))[2, 2]) * q_se  # the stress is (that scalar) x Q, entry by entry
    return StressComparison(label=f"polar suspension, T0/kT = {float(T0) / kT:g}, L = {L}", nematic_particles=q_p,
                            nematic_particles_se=q_se, nematic_continuum=q_c, nematic_exact=q_e, stress_particles=s_p,
                            stress_particles_se=s_se, stress_continuum=s_c, stress_exact=s_e,
                            max_abs_z=_max_z(q_p, q_c, q_se), realizations=int(realizations),
                            n_particles=int(n_particles))


@dataclasses.dataclass
class TrapStressProfile:
    """Per radial shell (edges ``r_edges`` (B+1,)): the radial orientation order per unit r,
    ``Int (u^2 - 1/3) c du`` (particles with SE, continuum), the density per unit r, and the radial active stress
    ``Sigma_rr = n_traps V2s S^(2s)_zz[Q = diag(-1/2, -1/2, 1)] * nematic_radial`` per unit r; the lab-frame
    orientation tensors (both zero for an isotropic trap); ``chi2_per_dof`` and ``max_abs_z`` over shells with
    SE > 0."""

    r_edges: np.ndarray
    nematic_radial_particles: np.ndarray
    nematic_radial_particles_se: np.ndarray
    nematic_radial_continuum: np.ndarray
    density_continuum: np.ndarray
    stress_rr_continuum: np.ndarray
    nematic_particles: np.ndarray
    nematic_particles_se: np.ndarray
    mean_nematic_radial_particles: tuple[float, float]
    mean_nematic_radial_continuum: float
    chi2_per_dof: float
    max_abs_z: float

    def lines(self) -> list[str]:
        m, se = self.mean_nematic_radial_particles
        return [f"trapped swimmers: <u^2 - 1/3> particles {m:.5f} +- {se:.5f}, continuum "
                f"{self.mean_nematic_radial_continuum:.5f}; lab-frame |Q| particles "
                f"{np.abs(self.nematic_particles).max():.2e} (SE {self.nematic_particles_se.max():.1e}), continuum 0",
                f"  radial profile: chi2/dof {self.chi2_per_dof:.2f}, max |z| {self.max_abs_z:.2f} over "
                f"{np.isfinite(self.nematic_radial_particles_se).sum()} shells"]


def compare_trapped_suspension(fluid, *, kT: float, k: float, v0: float, V2s: float, number_density: float,
                               grid, n_particles: int = 20, realizations: int = 100, dt: float = 0.01,
                               n_steps: int = 2000, sample_every: int = 50, burn_in: float | None = None,
                               seed: int = 0) -> TrapStressProfile:
    """Ideal swimmers in ``HarmonicTraps(k)`` (one trap; ``n_particles`` independent copies per realization) against
    :class:`smolu.models.trap3d.ABPTrap3D` on ``grid`` ((r, u), e.g. :func:`smolu.models.trap3d.make_trap_grid`):
    the radial orientation order per shell of the grid's r cells. ``number_density``: traps per volume.

    Raises:
        ValueError: as :func:`compare_polar_suspension`; k or v0 out of the trap model's range (from the model).
    """
    _check_counts(n_particles=(n_particles, 1), realizations=(realizations, 2), n_steps=(n_steps, 1),
                  sample_every=(sample_every, 1))
    from ..models.trap3d import ABPTrap3D

    trap = F.HarmonicTraps(float(k))
    eq = ABPTrap3D(fluid, kT=kT, v0=v0, fields=trap)
    st = eq.steady_state(grid)
    fields = eq.order_fields(st)
    nem_c = fields["nematic_radial"].data
    rho_c = fields["density"].data
    r_edges = np.linspace(*grid.axes_bounds[0], grid.shape[0] + 1)
    burn = 5.0 / min(kT * fluid.mu_r, fluid.mu_t * float(k)) if burn_in is None else float(burn_in)
    pos, ori = _ideal_samples(fluid, trap, n_particles=n_particles, realizations=realizations, n_steps=n_steps, kT=kT,
                              dt=dt, v0=v0, sample_every=sample_every, seed=seed, burn_in=burn)
    m, n = pos.shape[:2]
    r = np.linalg.norm(pos, axis=2)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(r > 0, np.einsum("mna,mna->mn", pos, ori) / r, 0.0)
    w = u * u - 1.0 / 3.0
    h = np.diff(r_edges)
    per = np.stack([np.histogram(r[i], r_edges, weights=w[i])[0] for i in range(m)]) / n / h  # per unit r
    nem_p, nem_se = per.mean(axis=0), per.std(axis=0, ddof=1) / np.sqrt(m)
    ok = nem_se > 0
    z = np.full(nem_p.shape, np.nan)
    z[ok] = (nem_p[ok] - nem_c[ok]) / nem_se[ok]
    nem_se = np.where(ok, nem_se, np.nan)
    mom = moments(pos, ori)
    mean_w = w.mean(axis=1)
    unit = dilute_stress(fluid, number_density, np.diag([-0.5, -0.5, 1.0]), V2s)[2, 2]  # Q_rr = 1 per unit order
    return TrapStressProfile(r_edges=r_edges, nematic_radial_particles=nem_p, nematic_radial_particles_se=nem_se,
                             nematic_radial_continuum=nem_c, density_continuum=rho_c,
                             stress_rr_continuum=unit * nem_c, nematic_particles=mom["nematic"][0],
                             nematic_particles_se=mom["nematic"][1],
                             mean_nematic_radial_particles=(float(mean_w.mean()),
                                                            float(mean_w.std(ddof=1) / np.sqrt(m))),
                             mean_nematic_radial_continuum=float(eq.moments(st)["nematic_radial"]),
                             chi2_per_dof=float(np.mean(z[ok] ** 2)) if ok.any() else float("nan"),
                             max_abs_z=float(np.max(np.abs(z[ok]))) if ok.any() else float("nan"))
