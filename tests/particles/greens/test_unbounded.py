"""Exact one-sphere flows and the pair kernels built from them, checked against the Stokes
equations, the boundary condition, and Faxen laws evaluated by surface quadrature."""

import numpy as np
import pytest

from particles import SlipModes
from particles.greens import unbounded as g
from particles.quadrature import sphere_quadrature, surface_average
from tests.particles._fd import jacobian, laplacian

B, ETA = 1.3, 0.7
NODES, W = sphere_quadrature(24)
P_ORIENT = np.array([[0.3, -0.4, 0.866]])


def _modes(rng):
    p = rng.normal(size=(1, 3))
    return SlipModes.uniaxial(p, V2s=1.1, V3t=-2.0, V3a=0.8, V3s=1.7, V4a=-1.2)


def _mode_flow(mode, tensor):
    fn = {"2s": g.flow_2s, "3t": g.flow_3t, "3a": g.flow_3a, "3s": g.flow_3s, "4a": g.flow_4a}[mode]
    return lambda x: fn(x, tensor, B)


def _mode_pressure(mode, tensor):
    if mode == "2s":
        return lambda x: g.pressure_2s(x, tensor, B, ETA)[..., None]
    if mode == "3s":
        return lambda x: g.pressure_3s(x, tensor, B, ETA)[..., None]
    return lambda x: np.zeros(x.shape[:-1] + (1,))


MODES = ["2s", "3t", "3a", "3s", "4a"]


def _points(rng, n=6, rmin=1.5, rmax=4.0):
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return d * rng.uniform(rmin * B, rmax * B, size=(n, 1))


@pytest.mark.parametrize("mode", MODES)
def test_mode_flow_solves_stokes_and_matches_slip(mode, rng):
    """div u = 0, grad p = eta lap u (finite differences), u = slip on r = b, decay ~ r^-l."""
    m = _modes(rng)
    tensor = m.full(mode)[0]
    u, p = _mode_flow(mode, tensor), _mode_pressure(mode, tensor)
    x = _points(rng)
    h = 1e-3 * B
    jac = jacobian(u, x, h)
    scale = np.max(np.abs(u(x)))
    np.testing.assert_allclose(np.einsum("paa->p", jac), 0, atol=1e-8 * scale)
    gp = jacobian(p, x, h)[:, 0, :]
    np.testing.assert_allclose(gp, ETA * laplacian(u, x, h), atol=1e-7 * scale * ETA / B**2 + 1e-12)
    # boundary condition: the sphere is free, the rigid-body modes cancel, u = non-rigid slip
    single = SlipModes.from_compact(**{"V" + mode: m.compact(mode)})
    np.testing.assert_allclose(u(B * NODES), single.slip(NODES)[0], atol=1e-13 * max(1, np.abs(tensor).max()))
    # decay: u(2x)/u(x) -> 2^-l far away (l = 2, 3, 3, 3, 4)
    l = {"2s": 2, "3t": 3, "3a": 3, "3s": 3, "4a": 4}[mode]
    far = x * 1e4
    np.testing.assert_allclose(np.linalg.norm(u(2 * far), axis=1) / np.linalg.norm(u(far), axis=1), 2.0**-l, rtol=1e-6)


def test_force_and_torque_flows(rng):
    """Stokes' translating sphere (exact) and the rotlet: Stokes equations and rigid surface motion."""
    F, T = rng.normal(size=3), rng.normal(size=3)
    uf = lambda x: g.flow_force(x, F, B, ETA)  # noqa: E731
    pf = lambda x: g.pressure_force(x, F)[..., None]  # noqa: E731
    x = _points(rng)
    h = 1e-3 * B
    np.testing.assert_allclose(np.einsum("paa->p", jacobian(uf, x, h)), 0, atol=1e-9)
    np.testing.assert_allclose(jacobian(pf, x, h)[:, 0], ETA * laplacian(uf, x, h), atol=1e-8)
    np.testing.assert_allclose(uf(B * NODES), np.broadcast_to(F / (6 * np.pi * ETA * B), NODES.shape), atol=1e-14)
    ut = g.flow_torque(B * NODES, T, ETA)
    np.testing.assert_allclose(ut, np.cross(T / (8 * np.pi * ETA * B**3), B * NODES), atol=1e-14)


def _surface_traction(u, p, n, eta, h):
    """f = n . sigma on the sphere surface from finite differences of the exact flow (outside)."""
    out = []  # evaluate slightly outside and extrapolate to r = b (2nd order)
    for shift in (3, 4, 5):
        xs = B * n * (1 + shift * h / B)
        jac = jacobian(u, xs, h)
        sig = -p(xs)[:, 0, None, None] * np.eye(3) + eta * (jac + np.swapaxes(jac, 1, 2))
        out.append(np.einsum("pab,pb->pa", sig, n))
    # quadratic extrapolation to shift 0 from 3, 4, 5
    return 10 * out[0] - 15 * out[1] + 6 * out[2]


def test_2s_stresslet_traction_and_far_field(rng):
    """Traction moment b F^(2s) = Int f rho dS = -4 pi eta b^2 V^(2s) (the appendix prints -20/3);
    the Landau-Batchelor particle stresslet Int[f rho - eta(u n + n u)] dS = -(20/3) pi eta b^2 V^(2s),
    and the far field is (5/2) b^2 (x.V.x) x/r^5 (the appendix's 28/3 would give 7/2)."""
    E = SlipModes.uniaxial(P_ORIENT, V2s=1.0).full("2s")[0]
    u, p = _mode_flow("2s", E), _mode_pressure("2s", E)
    f = _surface_traction(u, p, NODES, ETA, 1e-4 * B)
    rho = B * NODES
    moment = 4 * np.pi * B**2 * surface_average(np.einsum("qa,qb->qab", f, rho), W)
    np.testing.assert_allclose(moment, -4 * np.pi * ETA * B**2 * E, atol=1e-5)
    us = u(rho)
    landau = moment - ETA * 4 * np.pi * B**2 * surface_average(
        np.einsum("qa,qb->qab", us, NODES) + np.einsum("qa,qb->qab", NODES, us), W)
    np.testing.assert_allclose(landau, -(20 / 3) * np.pi * ETA * B**2 * E, atol=1e-5)
    x = 1e5 * B * np.array([[0.6, 0.0, 0.8], [0.0, 1.0, 0.0]])
    r = np.linalg.norm(x, axis=1)
    far = np.einsum("pa,ab,pb->p", x, E, x)[:, None] * x / r[:, None] ** 5
    np.testing.assert_allclose(u(x), 2.5 * B**2 * far, rtol=1e-8, atol=1e-8 * np.abs(far).max() * B**2)
    assert not np.allclose(u(x), 3.5 * B**2 * far, rtol=1e-2, atol=0)


@pytest.mark.parametrize("mode", MODES)
def test_propulsion_is_faxen_of_exact_flow(mode, rng):
    """pi^(T) = surface average of the source's exact flow over the receiving sphere, pi^(R) =
    (3/2b) <n x u>: both exact Faxen laws for a free rigid sphere in a Stokes flow."""
    m = _modes(rng)
    tensor = m.full(mode)[0]
    u = _mode_flow(mode, tensor)
    for x in _points(rng, n=4, rmin=2.5, rmax=6.0):
        us = u(x + B * NODES)
        v_quad = surface_average(us, W)
        w_quad = 1.5 / B * surface_average(np.cross(NODES, us), W)
        scale = np.linalg.norm(u(x[None])[0])
        np.testing.assert_allclose(g.propulsion_t(mode, x, tensor, B), v_quad, atol=1e-10 * scale)
        np.testing.assert_allclose(g.propulsion_r(mode, x, tensor, B), w_quad, atol=1e-10 * scale / B)


@pytest.mark.parametrize("mode,lt,lr", [("2s", 2, 3), ("3t", 3, None), ("3a", 3, 4), ("3s", 3, 4), ("4a", 4, 5)])
def test_propulsion_decay_exponents(mode, lt, lr, rng):
    """pi^(T, l sigma) ~ r^-(l+l'-1) with l' = 1 and pi^(R, l sigma) with l' = 2."""
    tensor = _modes(rng).full(mode)[0]
    x = np.array([0.3, 0.5, -0.8]) * 1e4
    ratio = np.linalg.norm(g.propulsion_t(mode, 2 * x, tensor, B)) / np.linalg.norm(g.propulsion_t(mode, x, tensor, B))
    assert ratio == pytest.approx(2.0**-lt, rel=1e-6)
    wr = g.propulsion_r(mode, x, tensor, B)
    if lr is None:
        np.testing.assert_array_equal(wr, 0)
    else:
        assert np.linalg.norm(g.propulsion_r(mode, 2 * x, tensor, B)) / np.linalg.norm(wr) == pytest.approx(2.0**-lr, rel=1e-6)


def test_paper_coefficients_for_2s_propulsion_and_lattice_torque():
    """The appendix's pi^(T,2s) = (28 pi eta b^2/3) F0 F1 grad_j G has far field 7/2; the exact value
    is 5/2 = (3/8pi eta)(20 pi eta/3). The optical-lattice torque coefficient is 5/2, not 14:
    Omega_i = (5/2) V0 b^2 (p.r)(p x r)/r^3 for V^(2s) = V0 Y2(p)."""
    v0 = 1.0
    p = np.array([0.0, 0.6, 0.8])
    E = v0 * (np.outer(p, p) - np.eye(3) / 3)
    x = np.array([1.0, 2.0, -0.5]) * 1e4
    r = np.linalg.norm(x)
    rh = x / r
    far = (rh @ E @ rh) * rh / r**2 * B**2
    np.testing.assert_allclose(g.propulsion_t("2s", x, E, B), 2.5 * far, rtol=1e-7)
    assert not np.allclose(g.propulsion_t("2s", x, E, B), 3.5 * far, rtol=1e-2, atol=0)
    torque_dir = (p @ rh) * np.cross(p, rh) * v0 * B**2 / r**3
    np.testing.assert_allclose(g.propulsion_r("2s", x, E, B), 2.5 * torque_dir, rtol=1e-12)


def test_rpy_closed_forms_and_overlap_continuity(rng):
    """RPY two-sphere blocks (Rotne & Prager 1969; Wajnryb et al. 2013 for r < 2b)."""
    n = np.array([0.48, 0.6, 0.64])
    for r in (2.5 * B, 7.0 * B):
        x = r * n
        nn = np.outer(n, n)
        tt = ((1 + 2 * B**2 / (3 * r**2)) * np.eye(3) + (1 - 2 * B**2 / r**2) * nn) / (8 * np.pi * ETA * r)
        np.testing.assert_allclose(g.mu_tt(x, B, ETA), tt, rtol=1e-14)
        np.testing.assert_allclose(g.mu_rr(x, B, ETA), (3 * nn - np.eye(3)) / (16 * np.pi * ETA * r**3), rtol=1e-14)
        F = rng.normal(size=3)
        np.testing.assert_allclose(g.mu_rt(x, B, ETA) @ F, np.cross(F, x) / (8 * np.pi * ETA * r**3), rtol=1e-12)
        # Faxen of the exact translating-sphere flow gives mu^TT; half its vorticity mu^RT
        us = g.flow_force(x + B * NODES, F, B, ETA)
        np.testing.assert_allclose(g.mu_tt(x, B, ETA) @ F, surface_average(us, W), rtol=1e-10)
        np.testing.assert_allclose(g.mu_rt(x, B, ETA) @ F, 1.5 / B * surface_average(np.cross(NODES, us), W), rtol=1e-9)
        T = rng.normal(size=3)
        ut = g.flow_torque(x + B * NODES, T, ETA)
        np.testing.assert_allclose(g.mu_tr(x, B, ETA) @ T, surface_average(ut, W), rtol=1e-10)
        np.testing.assert_allclose(g.mu_rr(x, B, ETA) @ T, 1.5 / B * surface_average(np.cross(NODES, ut), W), rtol=1e-9)
    for fn in (g.mu_tt, g.mu_rt, g.mu_rr):
        inner, outer = fn(2 * B * (1 - 1e-12) * n, B, ETA), fn(2 * B * (1 + 1e-12) * n, B, ETA)
        np.testing.assert_allclose(inner, outer, atol=1e-10 / (ETA * B))
    np.testing.assert_allclose(g.mu_tt(1e-14 * n, B, ETA), np.eye(3) / (6 * np.pi * ETA * B), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(g.mu_rr(1e-14 * n, B, ETA), np.eye(3) / (8 * np.pi * ETA * B**3), rtol=1e-12, atol=1e-15)


def test_2s_flow_is_the_corrected_appendix_operator_form(rng):
    """Exact 2s flow = (20 pi eta b^2/3) F^1_j grad_j G : E with F^1 = 1 + b^2 lap/10, and
    pi^(T,2s) = (20 pi eta b^2/3) F^0_i F^1_j grad_j G : E (the appendix's form with 28 -> 20).
    grad_{R_j} G : E = 3 x (x.E.x)/(8 pi eta r^5) by hand; lap G is biharmonic-free (lap^2 = 0 off the
    source) so F^0 F^1 = 1 + (b^2/6 + b^2/10) lap; Laplacians by finite differences."""
    E = SlipModes.uniaxial(rng.normal(size=(1, 3)), V2s=1.0).full("2s")[0]
    c = 20 * np.pi * ETA * B**2 / 3

    def dipole(x):
        r = np.linalg.norm(x, axis=1, keepdims=True)
        return 3 * x * np.einsum("pa,ab,pb->p", x, E, x)[:, None] / (8 * np.pi * ETA * r**5)

    x = _points(rng, n=5, rmin=3.0, rmax=6.0)
    lap = laplacian(dipole, x, 1e-3)
    scale = np.abs(g.flow_2s(x, E, B)).max()
    np.testing.assert_allclose(g.flow_2s(x, E, B), c * (dipole(x) + B**2 / 10 * lap), atol=1e-8 * scale)
    np.testing.assert_allclose(g.propulsion_t("2s", x, E, B), c * (dipole(x) + (B**2 / 6 + B**2 / 10) * lap),
                               atol=1e-8 * scale)
    np.testing.assert_allclose(laplacian(lambda y: laplacian(dipole, y, 1e-2), x, 1e-1), 0, atol=1e-5 * scale / c)
