"""Stresslets and power dissipation from the full solution (particles.linear_system.system)."""

import numpy as np

import particles as P
from particles.linear_system import operators as op
from particles.linear_system import system as S
from particles.quadrature import sphere_quadrature

GEO = P.Unbounded(1.0, 1.0)


def _modes(rng, n):
    return P.SlipModes.uniaxial(rng.normal(size=(n, 3)), vs=1.0, V2s=0.7, V3t=0.4, V3a=0.3, V3s=0.2, V4a=0.5)


def test_one_body_stresslet_and_dissipation_are_the_exact_ones():
    modes = _modes(np.random.default_rng(0), 1)
    system = GEO.traction_system(np.zeros((1, 3)), 1)
    _, _, coef = system.solve(slip_fields=modes.slip)
    assert np.abs(S.stresslets(system, coef) - GEO.stresslet(modes)).max() < 1e-14 * np.abs(GEO.stresslet(modes)).max()
    f, t = np.array([[0.3, -0.2, 0.5]]), np.array([[0.1, 0.4, -0.3]])
    assert np.isclose(S.dissipation(system, f, t, modes), GEO.dissipation(np.zeros((1, 3)), f, t, modes), rtol=1e-13)


def _flow(x):
    """Flow of sphere 2 (at the origin, unit force along x, b = eta = 1) at points x: (G + lap G/6) . F."""
    r = np.linalg.norm(x, axis=-1)[..., None, None]
    xx = x[..., :, None] * x[..., None, :]
    g = (np.eye(3) / r + xx / r**3 + (2 * np.eye(3) / r**3 - 6 * xx / r**5) / 6) / (8 * np.pi)
    return g[..., :, 0]


def _strain(x, h=1e-4):
    grad = np.stack([(_flow(x + h * e) - _flow(x - h * e)) / (2 * h) for e in np.eye(3)], axis=-1)   # d_b u_a
    return 0.5 * (grad + np.swapaxes(grad, -1, -2))


def test_induced_stresslet_of_a_passive_sphere_is_faxens_far_away():
    # S_1 = (20/3) pi eta b^3 (1 + b^2 lap/10) e(R_1): the remainder (reflections) falls as s^-6 here
    rem = []
    for s in (10.0, 20.0):
        pos = np.array([[s, 0.0, 0.0], [0.0, 0.0, 0.0]])
        system = GEO.traction_system(pos, 4)
        _, _, coef = system.solve(np.array([[0.0, 0, 0], [1.0, 0, 0]]))
        x, h = pos[0], 1e-2
        lap = sum(_strain(x + h * e) - 2 * _strain(x) + _strain(x - h * e) for e in np.eye(3)) / h**2
        faxen = 20 / 3 * np.pi * (_strain(x) + lap / 10)
        rem.append(np.abs(S.stresslets(system, coef)[0] - faxen).max() / np.abs(faxen).max())
    assert rem[0] < 1e-4 and rem[0] / rem[1] > 30, rem                # measured 2.5e-5, 4.4e-7: ratio 58 ~ 2^6


def _dissipation_from_the_field(system, coef, v, w, modes):
    """-sum_i Int f . v_i dS with the traction f = (-p I + 2 eta e) . n of the solution's flow (exterior closed
    forms of every density, central differences across the surface)."""
    nodes, wq = sphere_quadrature(30)
    total = 0.0
    h = 1e-5
    for i in range(system.n):
        x = system.pos[i] + system.b * nodes

        def field(pts):
            u, p = np.zeros((len(pts), 3)), np.zeros(len(pts))
            for j in range(system.n):
                raw = system.big.rot @ coef[j]
                uu, pp = op.field(system.big.dens, system.b, system.eta, pts - system.pos[j])
                u += uu @ raw
                p += pp @ raw
            return u, p

        _, p = field(x)
        grad = np.stack([(field(x + h * e)[0] - field(x - h * e)[0]) / (2 * h) for e in np.eye(3)], axis=-1)
        stress = -p[:, None, None] * np.eye(3) + system.eta * (grad + np.swapaxes(grad, 1, 2))
        f = np.einsum("qab,qb->qa", stress, nodes)
        vel = v[i] + np.cross(w[i], system.b * nodes) + modes.slip(nodes)[i]
        total -= system.b**2 * np.sum(wq * np.einsum("qa,qa->q", f, vel))
    return total


def test_dissipation_of_two_squirmers_equals_the_field_traction_integral_and_converges():
    rng = np.random.default_rng(1)
    pos = np.array([[0.0, 0.0, 0.0], [3.0, 0.4, -0.2]])
    modes = _modes(rng, 2)
    out = {}
    for order in (2, 6):
        system = GEO.traction_system(pos, order)
        e = S.dissipation(system, None, None, modes)
        v, w, coef = system.solve(slip_fields=modes.slip)
        out[order] = (e, _dissipation_from_the_field(system, coef, v, w, modes))
    e6, f6 = out[6]
    # once the test space holds the slip (degree <= 3, order >= 4) the two agree to the differences' rounding
    # (measured 1e-12); at order 2 the field's no-slip residual shows (7e-4)
    assert e6 > 0 and abs(e6 - f6) < 1e-9 * e6, out
    assert abs(out[2][0] - out[2][1]) > 1e-4 * e6, out
    assert abs(out[2][0] - e6) < 1e-2 * e6                           # 8.6559 vs 8.72184 (order 8: 8.72197)
    # today's superposition (leading 2s pair term only) is 1.4 % low here
    assert abs(GEO.dissipation(pos, modes=modes) / e6 - 1) > 5e-3


def test_dissipation_is_the_volume_integral_of_2_eta_e_e():
    """Int 2 eta e:e dV of the flow by quadrature (Unbounded.volume_dissipation): the exact one-body value for a
    forced, torqued swimmer with every mode to 1e-8 (the central difference of the flow); two swimmers with trap-like
    forces at order 5 to 5e-5 at a coarse rule (24 x 16 x 32 per sphere; 1.8e-6 at 40 x 32 x 64)."""
    rng = np.random.default_rng(5)
    geo = P.Unbounded(1.0, 1 / 6)
    m1 = _modes(rng, 1)
    f1, t1 = np.array([[0.3, -0.2, 0.5]]), np.array([[0.1, 0.4, -0.3]])
    e1 = geo.dissipation(np.zeros((1, 3)), f1, t1, m1)
    assert np.isclose(geo.volume_dissipation(np.zeros((1, 3)), f1, t1, m1, n_radial=24, n_theta=16), e1, rtol=1e-8)
    pos = np.array([[0.0, 0.0, 0.0], [4.5, 1.0, 0.5]])
    m2 = P.SlipModes.uniaxial(np.array([[1.0, 0, 0], [0.6, 0.8, 0]]), vs=1, V2s=0.3, V3t=0.5, V3a=0.2, V4a=0.3)
    f2 = np.array([[0.3, -0.2, 0.1], [0.0, 0.4, 0.0]])
    e2 = geo.dissipation(pos, forces=f2, modes=m2, order=5)
    assert np.isclose(geo.volume_dissipation(pos, forces=f2, modes=m2, order=5, n_radial=24, n_theta=16), e2,
                      rtol=1.5e-4)
    with np.testing.assert_raises_regex(ValueError, "step must be < 0.1 b"):
        geo.volume_dissipation(pos, forces=f2, order=2, step=0.5)
