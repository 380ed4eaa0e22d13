"""Brownian dynamics with hydrodynamic interactions: noise covariance, the kT div(mu) drift with a
synthetic position-dependent mobility (Boltzmann only with the drift), failures."""

import numpy as np
import pytest

import particles
from particles import fields as F
from particles.brownian.hydro import make_hydrodynamic_integrator
from particles.brownian.integrators import SimulationError

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
POS = np.array([[0.0, 0.0, 0.0], [2.5, 0.3, 0.0], [0.4, 2.6, 1.0]])
ORI = np.tile([0.0, 0.0, 1.0], (3, 1))


@pytest.mark.parametrize("noise", ["cholesky", pytest.param("lanczos", marks=pytest.mark.slow)])  # lanczos: 45 s
def test_one_step_covariance_is_2kT_dt_mu(noise):
    dt, kT, m = 1e-4, 1.0, 4000
    init, step = make_hydrodynamic_integrator(FLUID, kT=kT, dt=dt, noise=noise, tol=1e-6)
    st = init(POS, ORI, realizations=m, seed=4)
    step(st, 1)
    d = (st.positions - POS).reshape(m, -1)
    cov = d.T @ d / m
    want = 2 * kT * dt * FLUID.mobility_matrix(POS)[:9, :9]
    se = np.sqrt((np.diag(want)[:, None] * np.diag(want)[None, :] + want**2) / m)  # of a sample covariance
    assert np.all(np.abs(cov - want) < 5 * se)
    assert np.all(np.abs(d.mean(axis=0)) < 5 * np.sqrt(np.diag(want) / m))  # RPY: no spurious drift


class SyntheticMobility:
    """Independent spheres with a translational mobility mu(z) = mu0 (1 + a tanh(z/L)) (isotropic),
    rotational mu_R const. Used only to test the drift mechanism: with kT div(mu), the stationary
    density in a potential is exp(-U/kT) whatever mu(z) is; without it it is exp(-U/kT)/mu(z)."""

    radius = 1.0

    def __init__(self, mu0=1.0, a=0.6, L=0.5, mu_r=1.0):
        self.mu0, self.a, self.L, self.mu_r = mu0, a, L, mu_r
        self.mu_t = mu0

    def mu(self, pos):
        return self.mu0 * (1 + self.a * np.tanh(pos[:, 2] / self.L))

    def rigid_body_motion(self, pos, forces=None, torques=None, modes=None):
        V = np.zeros_like(pos) if forces is None else self.mu(pos)[:, None] * forces
        W = np.zeros_like(pos) if torques is None else self.mu_r * torques
        return V, W

    apply_mobility = rigid_body_motion

    def sqrt_mobility(self, pos, xi):
        n = len(pos)
        s = np.concatenate([np.repeat(np.sqrt(self.mu(pos)), 3), np.full(3 * n, np.sqrt(self.mu_r))])
        return s * xi

    def divergence(self, pos):
        n = len(pos)
        out = np.zeros(6 * n)
        out[2:3 * n:3] = self.mu0 * self.a / self.L / np.cosh(pos[:, 2] / self.L) ** 2
        return out


@pytest.mark.parametrize("drift", ["analytic", "rfd", "none"])
def test_kT_div_mu_drift_gives_boltzmann(drift):
    mob = SyntheticMobility()
    k, kT, n = 2.0, 1.0, 3000
    init, step = make_hydrodynamic_integrator(mob, kT=kT, dt=2e-3, fields=F.HarmonicTraps(k), noise=mob.sqrt_mobility,
                                              drift=drift, divergence=mob.divergence, rfd_delta=1e-3)
    st = init(np.zeros((n, 3)), np.tile([0, 0, 1.0], (n, 1)), seed=7)
    step(st, 1500)  # ~ 4 relaxation times mu(z) k at the slowest
    z = st.positions[0, :, 2]
    se = z.std() / np.sqrt(n)
    if drift == "none":
        # without the drift the density is exp(-U/kT)/mu(z): biased to low mobility (z < 0)
        assert z.mean() < -5 * se
    else:
        assert abs(z.mean()) < 5 * se
        assert abs(np.mean(z**2) - kT / k) < 5 * np.std(z**2) / np.sqrt(n) + 0.02 * kT / k


def test_deterministic_swimmer_in_trap_settles_at_R_star():
    """kT = 0: one swimmer (vs p) in a trap of stiffness k comes to rest at R* = 6 pi eta b vs/k."""
    k, vs = 1.0, 0.3
    init, step = make_hydrodynamic_integrator(FLUID, kT=0.0, dt=2e-2, fields=F.HarmonicTraps(k), v0=vs)
    st = init(np.zeros((1, 3)), [[0.0, 0.6, 0.8]])
    step(st, 600)
    r_star = 6 * np.pi * FLUID.viscosity * FLUID.radius * vs / k
    np.testing.assert_allclose(st.positions[0, 0], r_star * np.array([0, 0.6, 0.8]), rtol=1e-6)


def test_failures_keep_state():
    with pytest.raises(ValueError, match="overlapping start"):
        make_hydrodynamic_integrator(FLUID, kT=1.0, dt=1e-3, fields=F.WCA(1.0, 2.0))[0](
            [[0, 0, 0], [0.5, 0, 0]], [[0, 0, 1.0]] * 2)
    with pytest.raises(ValueError, match="too large for the fields"):
        make_hydrodynamic_integrator(FLUID, kT=1.0, dt=10.0, fields=F.HarmonicTraps(10.0))
    with pytest.raises(ValueError, match="drift must be one of"):
        make_hydrodynamic_integrator(FLUID, kT=1.0, dt=1e-3, drift="ito")
    init, step = make_hydrodynamic_integrator(FLUID, kT=0.0, dt=1.0, v0=50.0)
    st = init(POS, ORI)
    with pytest.raises(SimulationError, match=r"larger than max_jump = 1 at step 0, particle 0, realization 0"):
        step(st, 3)
    np.testing.assert_array_equal(st.positions[0], POS)  # nothing of the failing step applied
