"""The two-body term under product closures: particle-core far fields, the Brownian identities, the
excluded-volume contact term."""

import numpy as np
import pde
import pytest

import particles
from closures.pair import FixedOrientationPair, MonolayerPair
from particles.greens import unbounded as gu
from particles.quadrature import sphere_quadrature
from smolu.models.abp2d import make_grid

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (6 * np.pi))
B = 1.0
SLIP = {"V2s": -0.7, "V3t": 1.3, "V3a": 0.4, "V3s": 0.9, "V4a": -0.5}


def test_monolayer_single_neighbour_equals_particle_core():
    """c1 = one particle in one cell (orientation theta_k, force F, torque T): the pair velocity at another cell
    is the rigid-body motion of the receiver in the two-sphere problem of particles.Unbounded (all modes)."""
    h = 1.5
    grid = make_grid((0, 9 * h), (0, 8 * h), (9, 8, 8))
    pair = MonolayerPair(FLUID, kT=1e-12, grid=grid, closure="mean_field", slip=SLIP, supersample=1)
    i0, j0, k0 = 2, 3, 3
    c = np.zeros(grid.shape)
    dv = np.prod(grid.discretization)
    c[i0, j0, k0] = 1.0 / dv
    F = np.array([0.8, -0.3])
    T = 0.6
    force = np.zeros((2,) + grid.shape[:2])
    force[:, i0, j0] = F
    tau = np.zeros(grid.shape[:2])
    tau[i0, j0] = T / (h * h)  # torque density of one particle with torque T
    u, w = pair.velocities(c, force, tau)
    xc, yc, tc = grid.axes_coords
    p0 = np.array([np.cos(tc[k0]), np.sin(tc[k0]), 0.0])
    for i1, j1 in [(7, 3), (6, 7), (2, 7), (8, 0)]:
        pos = np.array([[xc[i1], yc[j1], 0.0], [xc[i0], yc[j0], 0.0]])
        modes = particles.SlipModes.uniaxial(np.array([p0, p0]), **SLIP)
        V, W = FLUID.rigid_body_motion(pos, forces=np.array([[0, 0, 0], [F[0], F[1], 0]]),
                                       torques=np.array([[0, 0, 0], [0, 0, T]]), modes=modes)
        assert np.allclose(u[:, i1, j1], V[0, :2], rtol=1e-10, atol=1e-13)
        assert np.isclose(w[i1, j1], W[0, 2], rtol=1e-10, atol=1e-13)
        assert abs(V[0, :2]).max() > 1e-3  # a non-trivial velocity


def _gaussian3d(n, L, sigma, centre=(0.0, 0.0, 0.0)):
    grid = pde.CartesianGrid([(-L, L)] * 3, [n] * 3)
    X = np.meshgrid(*grid.axes_coords, indexing="ij")
    r2 = sum((x - c0) ** 2 for x, c0 in zip(X, centre))
    return grid, np.exp(-r2 / (2 * sigma**2)), X


def test_bulk_brownian_term_vanishes_for_mean_field():
    """g = 1 in bulk 3D: -kT mu^TT * grad rho = kT (div mu) * rho = 0 (Donev & Vanden-Eijnden 2014). On the grid it
    is a discretisation error: it falls ~h^2 and is far below the excluded-volume term of the same density."""
    sizes = []
    for n in (12, 24):
        grid, rho, _ = _gaussian3d(n, 5.0, 1.2)
        u_mf = FixedOrientationPair(FLUID, kT=1.0, grid=grid, closure="mean_field").velocity(rho)
        u_ev = FixedOrientationPair(FLUID, kT=1.0, grid=grid, closure="excluded_volume").velocity(rho)
        sizes.append(np.abs(u_mf).max() / np.abs(u_ev).max())
    assert sizes[1] < 0.02
    assert sizes[0] / sizes[1] > 3.0


def test_periodic_brownian_term_vanishes_identically():
    """Periodic box, spectral gradient: k . M^(k) = 0 makes the mean-field Brownian term zero to round-off."""
    n = 16
    grid = pde.CartesianGrid([(0, 12.0)] * 3, [n] * 3, periodic=True)
    rho = 1 + np.random.default_rng(4).random((n, n, n))
    pair = FixedOrientationPair(FLUID, kT=1.0, grid=grid, closure="mean_field")
    u = pair.velocity(rho)
    # the same density as a force density (f = rho e_x) gives velocities of order mu_T L rho: the scale
    scale = np.abs(pair.velocity(rho, force=np.array([1.0, 0, 0])[:, None, None, None]
                                 * np.ones((3, n, n, n)))).max()
    assert np.abs(u).max() < 1e-13 * scale


@pytest.mark.slow
def test_excluded_volume_contact_term():
    """g = Theta(r - 2b): the pair velocity of a force-free density is the contact integral
    U(R) = kT (2b)^2 [mu_T - n.mu^TT(2b n).n] Oint n rho(R - 2b n) dOmega (steric push through the self mobility,
    hydrodynamic pull-back through mu_12), evaluated by sphere quadrature; the grid converges to it."""
    nodes, weights = sphere_quadrature(24)
    a_c = gu.mu_tt(np.array([0, 0, 2 * B]), B, FLUID.viscosity)[2, 2]  # n . mu(2b n) . n
    pref = 1.0 * (2 * B) ** 2 * (FLUID.mu_t - a_c)
    sigma, centre = 1.2, (0.3, -0.2, 0.1)
    errs = []
    for n in (16, 32):
        grid, rho, X = _gaussian3d(n, 5.0, sigma, centre)
        u = FixedOrientationPair(FLUID, kT=1.0, grid=grid, closure="excluded_volume", supersample=3).velocity(rho)
        cells = [(n // 2 + n // 8, n // 2, n // 2), (n // 2, n // 2 - n // 8, n // 2 + n // 16)]
        err = 0.0
        for idx in cells:
            R = np.array([x[idx] for x in X])
            q = R[None, :] - 2 * B * nodes
            rq = np.exp(-((q - centre) ** 2).sum(-1) / (2 * sigma**2))
            want = pref * (weights[:, None] * nodes * rq[:, None]).sum(0)
            err = max(err, np.abs(u[(slice(None),) + idx] - want).max() / np.abs(want).max())
        errs.append(err)
    assert errs[1] < 0.03
    assert errs[1] < errs[0]


def test_monolayer_brownian_term_is_the_in_plane_divergence():
    """In a monolayer the in-plane block of mu^TT is compressible: -kT mu * grad rho = -kT (div_2D mu) * rho with
    div_2D mu = (a' + c' + c/r) n (derived in docs/conventions.md), not zero."""
    n, L = 40, 8.0
    grid = make_grid((-L, L), (-L, L), (n, n, 4))
    x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
    rho = np.exp(-(x**2 + y**2) / (2 * 1.5**2))
    c = np.repeat(rho[:, :, None], 4, axis=2) / (2 * np.pi)
    pair = MonolayerPair(FLUID, kT=1.0, grid=grid, closure="mean_field", supersample=1)
    u, _ = pair.velocities(c)
    eta = FLUID.viscosity
    xi, yj = x[:, :1] - x[:, 0][None, :, None].squeeze(-1), None
    h = grid.discretization[0]
    # direct sum of the divergence kernel at a few cells
    pts = np.stack([x.ravel(), y.ravel()], -1)
    for (i, j) in [(n // 2 + 3, n // 2), (n // 2 - 5, n // 2 + 4)]:
        d = np.array([x[i, j], y[i, j]])[None, :] - pts
        r = np.linalg.norm(d, axis=-1)
        with np.errstate(divide="ignore", invalid="ignore"):
            far = -(1 / r**2 - 2 * B**2 / r**4) / (8 * np.pi * eta)
            near = -np.ones_like(r) / (64 * np.pi * eta * B**2)
            mag = np.where(r >= 2 * B, far, near)
            nvec = np.where(r[:, None] > 0, d / r[:, None], 0.0)
        want = -1.0 * (mag[:, None] * nvec * rho.ravel()[:, None]).sum(0) * h * h
        assert np.allclose(u[:, i, j], want, rtol=0.03, atol=0.01 * np.abs(want).max())
        assert np.abs(want).max() > 1e-3
    del xi, yj


def test_passive_boltzmann_density_has_no_pair_flow():
    """Passive spheres in a trap at equilibrium: f - kT grad rho = 0, so the mean-field pair velocity vanishes
    (hydrodynamics does not change equilibrium); on the grid only at the O(h^2) of the discrete gradient."""
    n, L, k, kT = 48, 6.0, 1.0, 1.0
    grid = make_grid((-L, L), (-L, L), (n, n, 4))
    x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
    rho = np.exp(-k * (x**2 + y**2) / (2 * kT))
    c = np.repeat(rho[:, :, None], 4, axis=2) / (2 * np.pi)
    force = np.stack([-k * x, -k * y])
    pair = MonolayerPair(FLUID, kT=kT, grid=grid, closure="mean_field", supersample=1)
    u, w = pair.velocities(c, force)
    u_force, _ = MonolayerPair(FLUID, kT=1e-12, grid=grid, closure="mean_field", supersample=1).velocities(c, force)
    assert np.abs(u).max() < 0.01 * np.abs(u_force).max()
    assert np.abs(w).max() < 0.01 * np.abs(u_force).max()


def test_bad_input():
    grid = make_grid((0, 4), (0, 4), (4, 4, 4))
    with pytest.raises(ValueError, match="unknown closure"):
        MonolayerPair(FLUID, kT=1.0, grid=grid, closure="hypernetted")
    with pytest.raises(ValueError, match="unknown slip"):
        MonolayerPair(FLUID, kT=1.0, grid=grid, slip={"V1s": 1.0})
    with pytest.raises(ValueError, match="kT"):
        MonolayerPair(FLUID, kT=0.0, grid=grid)
    with pytest.raises(ValueError, match="periodic"):
        MonolayerPair(FLUID, kT=1.0, grid=make_grid((0, 4), (0, 4), (4, 4, 4), periodic=(True, False)))
    pair = MonolayerPair(FLUID, kT=1.0, grid=grid)
    with pytest.raises(ValueError, match="grid shape"):
        pair.velocities(np.zeros((4, 4, 5)))
    g3 = pde.CartesianGrid([(0, 4)] * 3, [4] * 3, periodic=[True, True, False])
    with pytest.raises(ValueError, match="mixed periodic"):
        FixedOrientationPair(FLUID, kT=1.0, grid=g3)


def test_closed_system_factor_scales_the_pair_term():
    from closures import registry

    grid = make_grid((-4, 4), (-4, 4), (8, 8, 4))
    c = np.random.default_rng(0).random(grid.shape)
    u1, w1 = MonolayerPair(FLUID, kT=1.0, grid=grid, closure="mean_field").velocities(c)
    u2, w2 = MonolayerPair(FLUID, kT=1.0, grid=grid, closure=registry.get("mean_field", n_particles=5)).velocities(c)
    assert np.allclose(u2, 0.8 * u1, rtol=1e-14) and np.allclose(w2, 0.8 * w1, rtol=1e-14)


def test_rotation_covariance_of_the_monolayer_pair_term():
    """Rotating c1 by 90 degrees about z (square grid, n_theta a multiple of 4) rotates U and leaves W_z."""
    grid = make_grid((-5, 5), (-5, 5), (10, 10, 8))
    rng = np.random.default_rng(7)
    c = rng.random(grid.shape)
    x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
    force = np.stack([-x + 0.3, -y])
    pair = MonolayerPair(FLUID, kT=1.0, grid=grid, closure="mean_field", slip=SLIP, supersample=1)
    u, w = pair.velocities(c, force)
    # R -> Q R with Q the rotation by +90 degrees: (i, j) -> (n-1-j, i), theta -> theta + pi/2 (2 cells)
    rot = lambda a: np.rot90(a, 1, axes=(0, 1))  # noqa: E731
    c_r = np.roll(rot(c), 2, axis=2)
    f_r = np.stack([-rot(force[1]), rot(force[0])])
    u_r, w_r = pair.velocities(c_r, f_r)
    assert np.allclose(u_r[0], -rot(u[1]), rtol=1e-10, atol=1e-12 * np.abs(u).max())
    assert np.allclose(u_r[1], rot(u[0]), rtol=1e-10, atol=1e-12 * np.abs(u).max())
    assert np.allclose(w_r, rot(w), rtol=1e-10, atol=1e-12 * np.abs(w).max())


def test_periodic_slip_kernels_converge_to_the_free_space_kernels():
    """Periodic box, fixed orientation, 2s + 3t slip: the Fourier kernels (slip_fourier) applied to a Gaussian blob
    equal the direct sum of the real-space propulsion kernels (cut at r < 2b) up to the periodic images, which fall
    as L^-3 (8x per doubling; here 1.7 % at L = 64 and 0.2 % at L = 128, 8.5 b from the blob)."""
    p = np.array([0.3, -0.2, 0.93])
    p /= np.linalg.norm(p)
    slip = {"V2s": 1.0, "V3t": 2.0}
    modes = particles.SlipModes.uniaxial(np.array([p]), **slip)
    errs = []
    for n in (64, 128):
        L = float(n)
        grid = pde.CartesianGrid([(0, L)] * 3, [n] * 3, periodic=True)
        X = np.meshgrid(*grid.axes_coords, indexing="ij")
        c0 = np.full(3, L / 2)
        rho = np.exp(-sum((x - c) ** 2 for x, c in zip(X, c0)) / (2 * 1.5**2))
        rho /= rho.sum()
        u = FixedOrientationPair(FLUID, kT=1e-12, grid=grid, orientation=p, closure="mean_field",
                                 slip=slip).velocity(rho)  # grid spacing 1: rho sums to one particle
        idx = (n // 2 + 8, n // 2, n // 2)
        R = np.array([x[idx] for x in X])
        sel = rho > 1e-14 * rho.max()
        d = R - np.stack([x[sel] for x in X], -1)
        far = np.linalg.norm(d, axis=1) >= 2 * B
        want = sum(gu.propulsion_t(m, d[far], modes.full(m)[0], B) for m in ("2s", "3t"))
        want = (want * rho[sel][far, None]).sum(0)
        errs.append(np.abs(u[(slice(None),) + idx] - want).max() / np.abs(want).max())
    assert errs[1] < 5e-3 and errs[0] / errs[1] > 4


def test_wca_closure_limits():
    """WCA with eps = 0 is the mean field (g = 1); with a very stiff repulsion it approaches excluded volume."""
    from closures import registry

    grid = make_grid((-6, 6), (-6, 6), (16, 16, 8))
    x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
    c = np.repeat(np.exp(-(x**2 + y**2) / 4)[:, :, None], 8, axis=2) * (1 + 0.2 * np.cos(grid.axes_coords[2]))
    force = np.stack([-x, -y])
    vel = {}
    for name, cl in (("mf", "mean_field"), ("w0", registry.get("wca", epsilon_kT=0.0)),
                     ("ev", "excluded_volume"), ("w_hard", registry.get("wca", epsilon_kT=1e4))):
        u, w = MonolayerPair(FLUID, kT=1.0, grid=grid, closure=cl, slip={"V2s": 0.5}, supersample=4).velocities(c, force)
        vel[name] = np.concatenate([u, w[None]])
    assert np.allclose(vel["w0"], vel["mf"], rtol=1e-13, atol=1e-15)
    scale = np.abs(vel["ev"]).max()
    assert np.abs(vel["w_hard"] - vel["ev"]).max() < 0.05 * scale
    assert np.abs(vel["mf"] - vel["ev"]).max() > 0.2 * scale  # the limits are really different


def _oriented_reference(pair, closure, c, force, grid):
    """Direct sum of the orientation-resolved pair velocity: U(R_i, theta_k) = sum_j K(R_i - R_j)
    g(|x|, -p(theta_k) . x/|x|) s_j dA with the full g (no angular truncation)."""
    src = pair.sources(c, force)
    h = grid.discretization[:2]
    pts = np.stack(np.meshgrid(*[hh * np.arange(n) for n, hh in zip(grid.shape[:2], h)], indexing="ij"), -1)
    pts = pts.reshape(-1, 2)
    flat = src.reshape(src.shape[0], -1)
    th = grid.axes_coords[2]
    out = np.zeros((3, len(pts), len(th)))
    for i, x in enumerate(pts):
        d = np.zeros((len(pts), 3))
        d[:, :2] = x[None, :] - pts
        k1 = pair._unit_kernel(d, np.ones(len(pts)))
        rr = np.linalg.norm(d, axis=1)
        with np.errstate(invalid="ignore", divide="ignore"):
            xh = np.where(rr[:, None] > 0, d[:, :2] / np.where(rr > 0, rr, 1)[:, None], 0.0)
        al = 2 * np.pi * np.arange(4096) / 4096
        g0 = closure.g_oriented(0.0 * al, np.cos(al), B).mean()  # r = 0: the average over directions
        for k, t in enumerate(th):
            g = closure.g_oriented(rr, -(xh @ np.array([np.cos(t), np.sin(t)])), B)
            g = np.where(rr > 0, g, g0)
            out[:, i, k] = np.einsum("jab,bj->a", g[:, None, None] * k1, flat) * np.prod(h)
    return out.reshape((3,) + grid.shape)


def test_orientation_resolved_g_equals_the_direct_sum():
    """g(r, cos) linear in cos (two cos nodes): its angular harmonics stop at m = 1, so angular_order = 1 is exact
    and the FFT route equals the direct sum with the full g(r, -p_1 . x^) at every theta_1 to 1e-10; a
    g with five cos nodes needs more harmonics: the truncation error falls with angular_order."""
    from closures.registry import Tabulated

    grid = make_grid((-4.5, 4.5), (-4.5, 4.5), (9, 9, 8))
    x, y, th = np.meshgrid(*grid.axes_coords, indexing="ij")
    c = np.exp(-(x**2 + y**2) / 5) * (1 + 0.5 * np.cos(th - 0.4))
    force = np.stack([-0.5 * x[..., 0], -0.5 * y[..., 0]])
    r = np.linspace(0, 5, 11)
    lin = Tabulated(r, np.stack([1 - 0.7 * np.exp(-r / 2), 1 + 0.5 * np.exp(-r / 2)], 1), steric="none",
                    cos=[-1.0, 1.0])
    pair = MonolayerPair(FLUID, kT=0.7, grid=grid, closure=lin, slip={"V2s": 0.6, "V3t": -0.4}, supersample=1,
                         angular_order=1)
    u, w = pair.velocities(c, force)
    got = np.concatenate([u, w[None]])
    want = _oriented_reference(pair, lin, c, force, grid)
    assert np.abs(got - want).max() < 1e-10 * np.abs(want).max()
    assert np.abs(want[..., 0] - want[..., 4]).max() > 0.1 * np.abs(want).max()  # really depends on theta_1
    # five cos nodes: kinks in cos, harmonics of every order
    cos = np.linspace(-1, 1, 5)
    kinked = Tabulated(r, 1 + 0.8 * np.exp(-r[:, None] / 2) * np.abs(cos[None, :]) ** 1.5, steric="none", cos=cos)
    want = _oriented_reference(pair, kinked, c, force, grid)
    errs = []
    for order in (1, 2, 4, 8):
        p = MonolayerPair(FLUID, kT=0.7, grid=grid, closure=kinked, slip={"V2s": 0.6, "V3t": -0.4}, supersample=1,
                          angular_order=order)
        u, w = p.velocities(c, force)
        errs.append(np.abs(np.concatenate([u, w[None]]) - want).max() / np.abs(want).max())
    assert errs[0] > 5 * errs[2] and errs[3] < errs[2] and errs[3] < 2e-3


@pytest.mark.parametrize("steric", ["none", "boltzmann"])
def test_isotropic_table_through_the_oriented_route(steric):
    """A g(r, cos) that does not depend on cos gives the isotropic tabulated closure to 1e-12, at every theta_1
    (with the Boltzmann form the constant -kT mu_T grad rho part sits in the isotropic channel only)."""
    from closures.registry import Tabulated

    grid = make_grid((-4, 4), (-4, 4), (8, 8, 8))
    x, y, th = np.meshgrid(*grid.axes_coords, indexing="ij")
    c = np.exp(-(x**2 + y**2) / 5) * (1 + 0.5 * np.cos(th))
    r = np.linspace(0, 5, 11)
    gr = 1 - 0.6 * np.exp(-r)
    force = np.stack([-x[..., 0], -0.5 * y[..., 0]])
    iso = MonolayerPair(FLUID, kT=1.0, grid=grid, closure=Tabulated(r, gr, steric=steric), slip={"V3s": 0.5})
    ori = MonolayerPair(FLUID, kT=1.0, grid=grid, slip={"V3s": 0.5}, angular_order=2,
                        closure=Tabulated(r, np.repeat(gr[:, None], 3, 1), steric=steric, cos=[-1, 0, 1]))
    u0, w0 = iso.velocities(c, force)
    u1, w1 = ori.velocities(c, force)
    assert u1.shape == (2, 8, 8, 8) and w1.shape == (8, 8, 8)
    assert np.abs(u1 - u0[..., None]).max() < 1e-12 * np.abs(u0).max()
    assert np.abs(w1 - w0[..., None]).max() < 1e-12 * np.abs(w0).max()


def test_boltzmann_form_adds_the_potential_of_mean_force():
    """For the same g (smooth, g(0) = 0.5), Boltzmann form - no-force form = kT Int (mu_12 - mu_T) . grad_2 g rho:
    checked against a direct sum with the analytic g'; the two discretisations converge to it (9.4 %, 2.4 % at
    h = 0.75, 0.375 b)."""
    from closures.convolution import direct_sum
    from closures.registry import Tabulated

    rn = np.linspace(0, 12, 1201)
    gn = 1 - 0.5 * np.exp(-rn**2 / 4)
    errs = []
    for n in (16, 32):
        grid = make_grid((-6, 6), (-6, 6), (n, n, 4))
        x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
        c = np.repeat(np.exp(-(x**2 + y**2) / 4)[:, :, None], 4, axis=2)
        none = MonolayerPair(FLUID, kT=1.0, grid=grid, closure=Tabulated(rn, gn, steric="none")).velocities(c)[0]
        bol = MonolayerPair(FLUID, kT=1.0, grid=grid, closure=Tabulated(rn, gn)).velocities(c)[0]
        rho = c.sum(2) * grid.discretization[2]

        def kern(r):
            rr = np.linalg.norm(r, axis=-1)
            xh = np.where(rr[..., None] > 0, r / np.where(rr > 0, rr, 1.0)[..., None], 0)
            grad2 = -(0.25 * rr * np.exp(-rr**2 / 4))[..., None] * xh  # grad_2 g(|R_1 - R_2|) = -g'(r) x^
            m = gu.mu_tt(np.where(rr[..., None] > 0, r, [1e-9, 0, 0]), B, FLUID.viscosity)
            return np.einsum("...ab,...b->...a", m - FLUID.mu_t * np.eye(3), grad2)[..., :2, None]

        ref = direct_sum(kern, rho[None], grid.discretization[:2])
        errs.append(np.abs(bol - none - ref).max() / np.abs(ref).max())
        assert np.abs(ref).max() > 0.5 * np.abs(none).max()  # a large term
    assert errs[1] < 0.03 and errs[0] / errs[1] > 3, errs


def test_divergence_form_of_the_brownian_term():
    """Without pair forces (steric='none') the Brownian part is kT [g div_2 mu] * rho; for g = 1 it equals the
    gradient form -kT [mu] * grad rho of the mean field by parts: the difference (only the discretisations of
    the two forms differ) falls with h (measured 5.8 %, 1.5 %, 0.38 % at h = 1, 0.5, 0.25 b: 3.9x per halving), while the Brownian
    term itself stays O(1)."""
    from closures.registry import Tabulated

    errs = []
    for n in (12, 24, 48):
        grid = make_grid((-6, 6), (-6, 6), (n, n, 4))
        x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
        c = np.repeat((np.exp(-(x**2 + y**2) / 4))[:, :, None], 4, axis=2)
        mf = MonolayerPair(FLUID, kT=1.0, grid=grid, closure="mean_field").velocities(c)[0]
        one = MonolayerPair(FLUID, kT=1.0, grid=grid, closure=Tabulated([0, 1], [1, 1], steric="none")).velocities(c)[0]
        errs.append(np.abs(one - mf).max() / np.abs(mf).max())
    assert errs[0] / errs[1] > 3 and errs[1] / errs[2] > 3 and errs[2] < 5e-3, errs


def test_oriented_g_for_fixed_orientation():
    """3D, fixed p: g(r, cos) enters as g(|x|, -p . x^) in the kernel; the FFT route equals the direct sum."""
    from closures.convolution import direct_sum
    from closures.registry import Tabulated

    grid = pde.CartesianGrid([(-3, 3)] * 3, [6] * 3)
    X = np.meshgrid(*grid.axes_coords, indexing="ij")
    rho = np.exp(-sum(x**2 for x in X) / 3)
    p = np.array([0.2, -0.3, 0.93])
    p /= np.linalg.norm(p)
    r = np.linspace(0, 5, 11)
    cos = np.linspace(-1, 1, 5)
    cl = Tabulated(r, 1 + 0.7 * np.exp(-r[:, None] / 2) * cos[None, :] ** 2, steric="none", cos=cos)
    pair = FixedOrientationPair(FLUID, kT=1.0, grid=grid, orientation=p, closure=cl, slip={"V2s": 0.5},
                                supersample=1)
    force = np.stack([-x for x in X])
    u = pair.velocity(rho, force)
    unit = FixedOrientationPair(FLUID, kT=1.0, grid=grid, orientation=p, slip={"V2s": 0.5}, supersample=1,
                                closure=Tabulated([0, 1], [1, 1], steric="none"))

    def kernel(x):  # the unit kernel times g at cos = p . (R_2 - R_1)/r = -p . x/|x|
        rr = np.linalg.norm(x, axis=-1)
        cs = -(x @ p) / np.where(rr > 0, rr, 1.0)
        # r = 0: the average over cos of the table, piecewise linear in cos, so the trapezoid rule on its nodes
        g0 = np.trapezoid(cl.g_oriented(0.0 * cos, cos, B), cos) / 2
        g = np.where(rr > 0, cl.g_oriented(rr, cs, B), g0)
        return g[..., None, None] * unit._kernel(x)

    want = direct_sum(kernel, pair.sources(rho, force), grid.discretization)
    assert np.abs(u - want).max() < 1e-10 * np.abs(want).max()
    iso = FixedOrientationPair(FLUID, kT=1.0, grid=grid, orientation=p, supersample=1, slip={"V2s": 0.5},
                               closure=Tabulated(r, 1 + 0.7 * np.exp(-r / 2) / 3, steric="none")).velocity(rho, force)
    assert np.abs(u - iso).max() > 1e-2 * np.abs(iso).max()  # the orientation dependence matters


def _closure_part(pair_cls, grid, args, closure, ref_closure):
    return pair_cls(FLUID, kT=1.0, grid=grid, closure=closure).velocities(*args)[0] if pair_cls is MonolayerPair \
        else pair_cls(FLUID, kT=1.0, grid=grid, closure=closure).velocity(*args)


@pytest.mark.parametrize("dim", [2, 3])
def test_periodic_closures_add_the_short_range_correction(dim):
    """Periodic boxes with g != 1: Fourier kernel of the mean field plus the minimum-image sum of (g - 1) K. For
    a blob in the middle of the box the closure's part (closure minus the g = 1 kernel of the same form) equals
    the free-space one: to 1e-12 (2D) / 1e-9 (3D) without pair forces (the same rho column), and converging with
    h in the Boltzmann form, whose gradient is spectral in the box and a central difference in free space
    (measured: monolayer 1.3 % -> 0.35 % (tabulated), 1.7 % -> 0.46 % (excluded volume) at h = 1, 0.5 b; 3D
    7.7 % -> 2.5 %, 8.5 % -> 3.0 % at h = 1.33, 0.67 b)."""
    from closures.registry import Tabulated

    r = np.linspace(0, 6, 61)
    g = 1 - 0.5 * np.exp(-r**2)
    one = lambda steric: Tabulated(r, np.ones_like(r), steric=steric)  # noqa: E731  g = 1, same Brownian form
    errs = {"none": [], "boltzmann": [], "excluded_volume": []}
    for n in ((24, 48) if dim == 2 else (12, 24)):
        parts = []
        for per in (True, False):
            if dim == 2:
                grid = make_grid((-12, 12), (-12, 12), (n, n, 4), periodic=(per, per))
                x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
                args = (np.repeat(np.exp(-(x**2 + y**2) / 4)[:, :, None], 4, axis=2), np.stack([-x, -y]))
                cls = MonolayerPair
            else:
                grid = pde.CartesianGrid([(-8, 8)] * 3, [n] * 3, periodic=per)
                X = np.meshgrid(*grid.axes_coords, indexing="ij")
                args = (np.exp(-sum(x**2 for x in X) / 2), np.stack([-x for x in X]))
                cls = FixedOrientationPair
            parts.append({
                "none": _closure_part(cls, grid, args, Tabulated(r, g, steric="none"), None)
                - _closure_part(cls, grid, args, one("none"), None),
                "boltzmann": _closure_part(cls, grid, args, Tabulated(r, g), None)
                - _closure_part(cls, grid, args, one("boltzmann"), None),
                "excluded_volume": _closure_part(cls, grid, args, "excluded_volume", None)
                - _closure_part(cls, grid, args, one("boltzmann"), None)})
        for name in errs:
            errs[name].append(np.abs(parts[0][name] - parts[1][name]).max() / np.abs(parts[1][name]).max())
    assert max(errs["none"]) < (1e-11 if dim == 2 else 1e-8), errs
    for name in ("boltzmann", "excluded_volume"):
        assert errs[name][1] < (0.006 if dim == 2 else 0.035) and errs[name][0] / errs[name][1] > 2.5, errs
    with pytest.raises(ValueError, match="beyond half the periodic box"):
        MonolayerPair(FLUID, kT=1.0, grid=make_grid((0, 8), (0, 8), (8, 8, 4), periodic=(True, True)),
                      closure=Tabulated(r, g))


def test_periodic_monolayer_slip_converges_to_free_space():
    """Periodic monolayer, mean field with 2s + 3t slip (quasi-2D Fourier kernels of closures.periodic_slip on the
    theta harmonics of c1): far from a blob (9 b) the pair velocity approaches the free-space one as the box grows,
    the images falling as L^-3 (measured 15 %, 1.7 % at L = 32, 64 b: 8.7x)."""
    slip = {"V2s": 0.8, "V3t": -0.6}
    errs = []
    for L in (32.0, 64.0):
        n = int(L / 0.5)
        out = []
        for per in (True, False):
            grid = make_grid((-L / 2, L / 2), (-L / 2, L / 2), (n, n, 8), periodic=(per, per))
            x, y, th = np.meshgrid(*grid.axes_coords, indexing="ij")
            c = np.exp(-(x**2 + y**2) / 2) * (1 + 0.6 * np.cos(th - 0.5) + 0.3 * np.cos(2 * th))
            u, w = MonolayerPair(FLUID, kT=1e-12, grid=grid, closure="mean_field", slip=slip,
                                 supersample=1).velocities(c)
            i, j = n // 2 + 18, n // 2 + 4  # (9 b, 2 b) from the blob's centre
            out.append(np.array([u[0, i, j], u[1, i, j], w[i, j]]))
        errs.append(np.abs(out[0] - out[1]).max() / np.abs(out[1]).max())
    assert errs[1] < 0.025 and errs[0] / errs[1] > 6, errs


@pytest.mark.parametrize("closure", ["mean_field", "excluded_volume"])
def test_monolayer_velocities_equal_the_direct_sum_of_the_sources(closure):
    """Free space: velocities (sources written into the convolution's buffer) equal the direct double sum of the
    kernel over :meth:`sources` (force, grad rho with zero ghost cells, torque density, theta harmonics) to 1e-12,
    the results of one call are new arrays that the next call (another density) leaves unchanged, and
    ``rho``/``harmonics`` passed in give the same numbers (to round-off: without slip rho is otherwise summed by
    numpy)."""
    from closures.convolution import direct_sum

    grid = make_grid((-4.0, 4.0), (-3.5, 3.5), (8, 7, 8))
    x, y, th = np.meshgrid(*grid.axes_coords, indexing="ij")
    slip = {"V2s": 0.6, "V3t": -0.4} if closure == "mean_field" else None
    pair = MonolayerPair(FLUID, kT=0.7, grid=grid, closure=closure, slip=slip, supersample=1)
    force = np.stack([-0.5 * x[..., 0], 0.3 + 0 * y[..., 0]])
    h = grid.discretization[:2]
    out = []
    for shift in (0.4, -0.9):
        c = np.exp(-((x - shift) ** 2 + y**2) / 5) * (1 + 0.5 * np.cos(th - shift))
        tau = 0.2 * c.sum(axis=2) * grid.discretization[2]
        u, w = pair.velocities(c, force, tau)
        src = pair.sources(c, force, tau)
        rho = np.pad(pair.moments(c)[0], 1)  # zero ghost cells
        grad = [(rho[2:, 1:-1] - rho[:-2, 1:-1]) / (2 * h[0]), (rho[1:-1, 2:] - rho[1:-1, :-2]) / (2 * h[1])]
        assert np.allclose(src[2:4], grad, rtol=1e-13, atol=0) and np.allclose(src[0:2], force * rho[1:-1, 1:-1])
        want = pair.closure.pair_factor * direct_sum(pair._kernel, src, h)
        assert np.abs(np.concatenate([u, w[None]]) - want).max() < 1e-12 * np.abs(want).max()
        harm = pair.moments(c)
        u2, w2 = pair.velocities(c, force, tau, rho=harm[0], harmonics=harm)
        assert np.abs(u2 - u).max() < 1e-13 * np.abs(u).max() and np.abs(w2 - w).max() < 1e-13 * np.abs(w).max()
        out.append((u, u.copy(), w, w.copy()))
    for u, uc, w, wc in out:
        assert np.array_equal(u, uc) and np.array_equal(w, wc)
    assert np.abs(out[0][0] - out[1][0]).max() > 1e-3 * np.abs(out[0][0]).max()


def test_converged_two_body_single_neighbour_equals_the_two_sphere_solve(two_body_tables):
    """FixedOrientationPair(two_body=...): one particle in one cell (force F, slip of every tabulated mode, p
    fixed); the pair velocity at another cell is the receiver's two-body velocity in the converged two-sphere
    problem where both carry F and the slip: cross (mu_12 F + pi_12 V) plus self (dmu_11 F + dpi_11 V), the
    latter the neighbour's change of the receiver's own motion. Reference: the linear system solved in place (no
    tables): the slip at the tables' order 6, the forces at order 12 (the tables' mobility is the exact one); the
    superposition differs by far more."""
    fluid = particles.Unbounded(radius=1.0, viscosity=1.0)
    h = 1.5
    grid = pde.CartesianGrid([[0, 6 * h], [0, 6 * h], [2, 2 + 6 * h]], [6, 6, 6])
    p = np.array([0.3, -0.5, 0.81])
    p /= np.linalg.norm(p)
    slip = {"V2s": 0.9, "V3t": -0.6, "V3s": 0.5}
    kT = 1e-12                                     # no Brownian term: the test isolates the deterministic kernels
    F = np.array([0.4, -0.2, -1.0])
    force = np.broadcast_to(F[:, None, None, None], (3,) + grid.shape)
    j = (2, 3, 1)
    rho = np.zeros(grid.shape)
    rho[j] = 1.0 / np.prod(grid.discretization)
    centres = grid.cell_coords
    conv = FixedOrientationPair(fluid, kT=kT, grid=grid, orientation=p, closure="excluded_volume", slip=slip,
                                supersample=1, two_body=two_body_tables).velocity(rho, force)
    rpy = FixedOrientationPair(fluid, kT=kT, grid=grid, orientation=p, closure="excluded_volume", slip=slip,
                               supersample=1).velocity(rho, force)
    from particles.modes import SlipModes

    for i in ((4, 3, 1), (2, 5, 2), (0, 0, 0), (3, 4, 4)):
        pos = np.array([centres[i], centres[j]])
        modes = SlipModes.uniaxial(np.array([p, p]), **slip)
        Vs, _ = fluid.rigid_body_motion(pos, modes=modes, order=6)             # the tables' order
        Vf, _ = fluid.rigid_body_motion(pos, forces=np.array([F, F]), order=12)  # exact mobility to 1e-9
        want = Vs[0] + Vf[0] - fluid.mu_t * F - modes.active_velocity()[0]
        assert np.abs(conv[(slice(None),) + i] - want).max() < 2e-5 * np.abs(want).max(), i
        assert np.abs(rpy[(slice(None),) + i] - want).max() > 1e-4 * np.abs(want).max(), i


def test_converged_two_body_refuses_what_it_does_not_hold(two_body_tables):
    grid = pde.CartesianGrid([[0, 6], [0, 6], [2, 8]], [4, 4, 4])
    fluid = particles.Unbounded(radius=1.0, viscosity=1.0)
    with pytest.raises(ValueError, match="not tabulated"):
        FixedOrientationPair(fluid, kT=1.0, grid=grid, slip={"V4a": 1.0}, two_body=two_body_tables)
    with pytest.raises(ValueError, match="viscosity"):
        FixedOrientationPair(FLUID, kT=1.0, grid=grid, two_body=two_body_tables)
    with pytest.raises(ValueError, match="free-space grid"):
        FixedOrientationPair(fluid, kT=1.0, grid=pde.CartesianGrid([[0, 6]] * 3, [4] * 3, periodic=True),
                             two_body=two_body_tables)
    with pytest.raises(ValueError, match="Boltzmann"):
        FixedOrientationPair(fluid, kT=1.0, grid=grid, closure=particles_free_closure(), two_body=two_body_tables)
    with pytest.raises(ValueError, match="unbounded"):
        FixedOrientationPair(particles.Wall(radius=1.0, viscosity=1.0), kT=1.0, grid=grid,
                             two_body=two_body_tables)


def particles_free_closure():
    from closures.registry import get

    return get("excluded_volume", steric="none")


def test_monolayer_refuses_the_two_body_tensors_as_pair_kernels(two_body_tables):
    """Cross kernels alone would drop the self terms (the leading higher-order correction): a clear error."""
    grid = make_grid((0, 8.0), (0, 8.0), (8, 8, 8))
    with pytest.raises(ValueError, match="self terms"):
        MonolayerPair(particles.Unbounded(1.0, 1.0), kT=1.0, grid=grid, greens=two_body_tables)


def test_fixed_orientation_term_is_the_same_bits_with_any_fft_workers():
    """The 3D term uses numba's thread count for its FFTs; one worker gives the same bits."""
    import numba
    import pde

    import particles
    from closures.pair import FixedOrientationPair

    grid = pde.CartesianGrid([(-6, 6)] * 3, [12] * 3)
    pair = FixedOrientationPair(particles.Unbounded(1.0, 1 / (8 * np.pi)), kT=1.0, grid=grid, closure="mean_field",
                                slip={"V2s": 1.0}, supersample=1)
    assert pair.conv.workers == numba.get_num_threads()
    rho = np.random.default_rng(0).random(grid.shape)
    force = np.zeros((3,) + grid.shape)
    force[2] = -1.0
    many = pair.velocity(rho, force)
    pair.conv.workers = 1
    one = pair.velocity(rho, force)
    for a, b in zip(np.atleast_1d(many), np.atleast_1d(one)):
        np.testing.assert_array_equal(a, b)
