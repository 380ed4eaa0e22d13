"""The single-layer operator between tensorial-harmonic densities (particles.linear_system.operators)."""

import numpy as np
from particles.linear_system import operators as op
from particles.linear_system import solid
from particles.linear_system.system import _degree1_rotation
from particles.quadrature import sphere_quadrature

B, ETA = 1.3, 0.7


def _oseen(x):
    r = np.linalg.norm(x)
    return (np.eye(3) / r + np.outer(x, x) / r**3) / (8 * np.pi * ETA)


def _brute_force(dens, c, x, n_theta=60):
    """Int G(x - y) sigma(y) dS_y and Int P(x - y) . sigma dS_y by a Gauss rule over the source sphere."""
    nodes, w = sphere_quadrature(n_theta)
    sigma = (solid.regular(nodes, dens.deg) @ c.reshape(dens.k, 3)) / B**2       # (Q, 3)
    u = np.zeros(3)
    p = 0.0
    for y, wq, s in zip(B * nodes, w * B**2, sigma):
        u += wq * _oseen(x - y) @ s
        r = x - y
        p += wq * r @ s / (4 * np.pi * np.linalg.norm(r) ** 3)
    return u, p


def test_uniform_density_is_the_faxen_stokeslet():
    dens = op.Density(3)
    force = np.array([0.3, -1.2, 0.5])
    c = np.zeros((dens.k, 3))
    c[0] = force / np.sqrt(4 * np.pi)
    x = np.array([[2.5, 1.0, -0.7], [0.1, 3.0, 1.0]])
    u, p = op.field(dens, B, ETA, x)
    for xi, ui, pi_ in zip(x, u @ c.ravel(), p @ c.ravel()):
        r = np.linalg.norm(xi)
        lap = (2 * np.eye(3) / r**3 - 6 * np.outer(xi, xi) / r**5) / (8 * np.pi * ETA)
        assert np.allclose(ui, (_oseen(xi) + B**2 / 6 * lap) @ force, rtol=1e-13, atol=0)
        assert np.isclose(pi_, force @ xi / (4 * np.pi * r**3), rtol=1e-13)
    # on the surface: the translating sphere's uniform velocity F/(6 pi eta b)
    a = op.self_block(3, dens, B, ETA) @ c.ravel()
    assert np.allclose(a[:3] / (np.sqrt(4 * np.pi) * B**2), force / (6 * np.pi * ETA * B), rtol=1e-14)
    assert np.abs(a[3:]).max() < 1e-14 * np.abs(a[:3]).max()


def test_rotlet_density_rotates_the_sphere():
    dens = op.Density(2)
    torque = np.array([0.4, 0.9, -0.3])
    rot = np.eye(dens.size)
    rot[3:12, 3:12] = _degree1_rotation()
    c = np.zeros(dens.size)
    c[3:6] = -torque / (B * np.sqrt(8 * np.pi / 3))            # rotated layout: antisymmetric block
    raw = rot @ c
    nodes, w = solid.surface_rule(8)
    u, _ = op.field(dens, B, ETA, B * nodes, interior=True)
    omega = torque / (8 * np.pi * ETA * B**3)
    assert np.abs(u @ raw - np.cross(omega, B * nodes)).max() < 1e-15
    x = np.array([[0.0, 2.0, 2.5]])
    uo, po = op.field(dens, B, ETA, x)
    assert np.allclose(uo @ raw, np.cross(torque, x[0]) / (8 * np.pi * ETA * np.linalg.norm(x) ** 3), rtol=1e-13)
    assert abs(po @ raw) < 1e-17


def test_closed_form_field_equals_the_boundary_integral():
    dens = op.Density(4)
    rng = np.random.default_rng(7)
    c = rng.normal(size=dens.size)
    x = np.array([3.1, -1.0, 2.2])
    u, p = op.field(dens, B, ETA, x[None])
    ub, pb = _brute_force(dens, c, x)
    assert np.abs(u[0] @ c - ub).max() < 1e-12 * np.abs(ub).max()
    assert abs(p[0] @ c - pb) < 1e-12 * abs(pb)


def test_self_block_is_symmetric_semidefinite_with_the_normal_as_null_vector():
    dens = op.Density(5)
    a = op.self_block(5, dens, B, ETA)
    assert np.abs(a - a.T).max() < 1e-14 * np.abs(a).max()
    ev, vec = np.linalg.eigh(a)
    assert ev[0] > -1e-14 * ev[-1] and ev[1] > 1e-3 * ev[-1]
    normal = np.zeros(dens.size)
    normal[3:12] = _degree1_rotation()[:, 8]                    # sigma ~ n: trace of the degree-1 block
    assert np.abs(a @ normal).max() < 1e-15 * np.abs(a).max()


def test_pair_blocks_are_reciprocal_and_converged():
    dens = op.Density(4)
    offset = np.array([2.3 * B, 0.4 * B, -0.3 * B])
    aij = op.pair_block(4, dens, B, ETA, offset)
    aji = op.pair_block(4, dens, B, ETA, -offset)
    assert np.abs(aij - aji.T).max() < 1e-13 * np.abs(aij).max()
    deg = op.pair_quadrature_degree(4, 4, np.linalg.norm(offset), B)
    finer = op.pair_block(4, dens, B, ETA, offset, exact_degree=deg + 20)
    assert np.abs(aij - finer).max() < 1e-14 * np.abs(aij).max()


def test_field_values_contract_the_coefficients_first():
    """field_values(x, c) = field(x) @ c (outside and inside, in chunks smaller than the point count)."""
    rng = np.random.default_rng(4)
    dens = op.Density(6)
    c = rng.normal(size=dens.size)
    x = rng.normal(size=(400, 3)) * 3
    for pts, interior in ((x[np.linalg.norm(x, axis=1) > 1], False), (rng.uniform(-0.55, 0.55, (300, 3)), True)):
        u, p = op.field(dens, 1.0, 0.3, pts, interior=interior)
        u2, p2 = op.field_values(dens, 1.0, 0.3, pts, c, interior=interior, chunk=97)
        np.testing.assert_allclose(u2, u @ c, rtol=0, atol=1e-14 * np.abs(u @ c).max())
        np.testing.assert_allclose(p2, p @ c, rtol=0, atol=1e-14 * np.abs(p @ c).max())
