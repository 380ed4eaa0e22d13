"""Plane boundaries (particles.plane): references of each boundary, boundary conditions, bad input.

The generic protocol checks (SPD, matrix-free = dense, divergences = finite differences) run for every registered
geometry in tests/particles/test_geometry.py.
"""

import numpy as np
import pytest

import particles
from particles import FreeSurface, SlipModes
from particles.plane import MIRROR, reflect_modes

B, ETA = 0.8, 1.3


def _cluster(rng, n, low=1.0, high=3.0, gap=2.0):
    """n non-overlapping spheres (centre distances >= gap b) with heights in [low b, high b]."""
    pos = []
    while len(pos) < n:
        x = np.r_[rng.uniform(-3 * B, 3 * B, 2), rng.uniform(low * B, high * B)]
        if all(np.linalg.norm(x - p) >= gap * B for p in pos):
            pos.append(x)
    return np.array(pos)


def _d_dz(fn, pts, d=1e-3):
    """One-sided d/dz at z = 0 (fourth order: error O(d^4 f^(5)))."""
    c = np.array([-25.0, 48.0, -36.0, 16.0, -3.0]) / 12.0
    return sum(ck * fn(pts + [0.0, 0.0, k * d]) for k, ck in enumerate(c)) / d


# ---------------------------------------------------------------------------------------------- free surface
def test_free_surface_self_mobilities_are_the_image_stokeslet_series():
    fs = FreeSurface(B, ETA)
    h = np.array([1.0, 1.1, 1.7, 3.0, 20.0]) * B
    pos = np.c_[np.zeros((5, 2)), h]
    s = fs.self_mobility(pos)
    x = B / h
    assert np.allclose(s[:, 0, 0] / fs.mu_t, 1 + 3 / 8 * x + x**3 / 16, rtol=1e-12, atol=0)
    assert np.allclose(s[:, 1, 1] / fs.mu_t, 1 + 3 / 8 * x + x**3 / 16, rtol=1e-12, atol=0)
    assert np.allclose(s[:, 2, 2] / fs.mu_t, 1 - 3 / 4 * x + x**3 / 8, rtol=1e-12, atol=0)
    # rotation and coupling: the mirror torque -M T at x* = (0, 0, 2h), rotlet u = T' x x/(8 pi eta r^3) and its
    # vorticity; parallel axis (3 nn - I) -> -1, -M -> -1: mu_R (1 + b^3/(16 h^3)); normal axis: mu_R (1 + b^3/(8 h^3))
    assert np.allclose(s[:, 3, 3] / fs.mu_r, 1 + x**3 / 16, rtol=1e-12, atol=0)
    assert np.allclose(s[:, 5, 5] / fs.mu_r, 1 + x**3 / 8, rtol=1e-12, atol=0)
    # V_y from T_x: (-M T) x (0, 0, 2h) / (8 pi eta (2h)^3) = T_x / (32 pi eta h^2) along +y
    assert np.allclose(s[:, 1, 3], 1 / (32 * np.pi * ETA * h**2), rtol=1e-12, atol=0)
    assert np.allclose(s[:, 0, 4], -1 / (32 * np.pi * ETA * h**2), rtol=1e-12, atol=0)
    assert np.allclose(s[:, :3, 3:], np.swapaxes(s[:, 3:, :3], 1, 2), rtol=0, atol=1e-17)  # reciprocity


def test_free_surface_mobility_is_spd_down_to_contact(rng):
    fs = FreeSurface(B, ETA)
    for _ in range(5):
        pos = _cluster(rng, 6, low=1.0, high=1.3)
        m = fs.mobility_matrix(pos)
        assert np.allclose(m, m.T, rtol=0, atol=1e-15 * np.abs(m).max())
        assert np.linalg.eigvalsh(m).min() > 0


def test_free_surface_flow_satisfies_the_boundary_conditions(rng):
    fs = FreeSurface(B, ETA)
    pos = _cluster(rng, 4)
    f, t = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    modes = SlipModes.uniaxial(rng.normal(size=(4, 3)), vs=1.0, V2s=0.8, V3t=-0.5, V3a=0.4, V3s=0.3, V4a=-0.6)
    pts = np.c_[rng.uniform(-4, 4, (20, 2)), np.zeros(20)]

    def u(p):
        return fs.flow(p, pos, forces=f, torques=t, modes=modes)

    u0 = u(pts)
    scale = np.abs(u0).max()
    assert scale > 0.1
    assert np.abs(u0[:, 2]).max() < 1e-14 * scale  # no normal velocity
    # zero tangential stress: eta (d u_x/dz + d u_z/dx) with u_z = 0 on the plane, so d u_t / dz = 0
    shear = _d_dz(u, pts)[:, :2]
    assert np.abs(shear).max() < 1e-7 * scale / B  # the one-sided stencil's error, d^4 ~ 1e-12
    # and the pressure exists and is finite on the surface; NaN below it (no fluid)
    assert np.all(np.isfinite(fs.pressure(pts, pos, forces=f, modes=modes)))
    assert np.all(np.isnan(fs.flow(pts - [0, 0, 0.1], pos, forces=f)))


def test_free_surface_lone_swimmer_moves_by_its_image(rng):
    """self_propulsion = rigid_body_motion of one sphere; it differs from the bulk V^A for every active mode, and by
    the mirror symmetry a swimmer parallel to the surface gets no rotation out of its symmetric modes."""
    fs = FreeSurface(B, ETA)
    p = rng.normal(size=(6, 3))
    pos = np.c_[rng.uniform(-1, 1, (6, 2)), rng.uniform(1.0, 2.0, 6) * B]
    for mode in ("V2s", "V3t", "V3a", "V3s", "V4a"):
        modes = SlipModes.uniaxial(p, **{mode: 1.0})
        V, W = fs.self_propulsion(pos, modes)
        for i in range(6):
            v1, w1 = fs.rigid_body_motion(pos[i:i + 1], modes=modes[i:i + 1])
            assert np.allclose(V[i], v1[0], rtol=1e-13, atol=1e-16)
            assert np.allclose(W[i], w1[0], rtol=1e-13, atol=1e-16)
        assert np.abs(V).max() > 1e-5, mode  # bulk: exactly no motion from these modes; the image makes one
    par = SlipModes.uniaxial(np.array([[1.0, 0.0, 0.0]]), V2s=1.0, V3t=1.0)
    V, W = fs.self_propulsion(np.array([[0.0, 0.0, 1.5 * B]]), par)
    assert abs(W[0, 1]) < 1e-15 and abs(V[0, 1]) < 1e-15  # the plane y = 0 is a plane of symmetry


def test_reflect_modes_reflects_the_slip_field():
    """The mirror sphere's slip is the reflected slip field: v'(n) = M v(M n) on the surface nodes."""
    from particles.quadrature import sphere_quadrature

    rng = np.random.default_rng(3)
    modes = SlipModes.uniaxial(rng.normal(size=(2, 3)), vs=0.3, ws=0.7, V2s=1.0, V3t=0.5, V3a=-0.4, V3s=0.8,
                               V4a=0.6, radius=B)
    ref = reflect_modes(modes)
    nodes, _ = sphere_quadrature(8)
    for mode in ("1s", "2a", "2s", "3t", "3a", "3s", "4a"):
        one = SlipModes.from_compact(n=2, **{"V" + mode: modes.compact(mode)})
        got = SlipModes.from_compact(n=2, **{"V" + mode: ref.compact(mode)}).slip(nodes)
        want = one.slip(nodes @ MIRROR) @ MIRROR
        assert np.allclose(got, want, rtol=0, atol=1e-14), mode


def test_plane_boundaries_refuse_centres_below_one_radius():
    fs = FreeSurface(B, ETA)
    pos = np.array([[0.0, 0.0, 2.0], [3.0, 0.0, 0.99 * B]])
    for call in (fs.mobility_matrix, fs.self_mobility, fs.mobility_divergence,
                 lambda p: fs.rigid_body_motion(p, forces=np.ones((2, 3)))):
        with pytest.raises(ValueError, match=r"particle 1 has height z = 0\.792.*z >= b = 0\.8"):
            call(pos)
    assert np.allclose(fs.clearance(pos), [2.0 - B, -0.01 * B])
    assert np.all(np.isinf(particles.Unbounded(B, ETA).clearance(pos)))


# ---------------------------------------------------------------------------------------------- wall, interface
def test_wall_rpb_blocks_equal_the_lorentz_reflection_of_the_force_and_torque_flows(rng):
    """Two independent derivations: the closed Swan-Brady forms (greens.wall) against the Faxen laws applied to the
    Lorentz image of the exact one-sphere force and torque flows (greens.reflection)."""
    from particles.greens import reflection, wall

    ri = _cluster(rng, 6, low=1.0, high=3.0)
    rj = np.roll(ri, 1, axis=0)
    for a, c in ((ri, rj), (ri, ri)):  # pairs and the self image
        for kind, blocks in (("force", (wall.image_tt, wall.image_rt)), ("torque", (wall.image_tr, wall.image_rr))):
            for e in np.eye(3):
                v, w = reflection.image_propulsion_faxen(a, c, kind, e, B, ETA, "wall")
                vt, wt = blocks[0](a, c, B, ETA) @ e, blocks[1](a, c, B, ETA) @ e
                scale = np.abs(vt).max() + np.abs(wt).max()
                assert np.allclose(v, vt, rtol=0, atol=1e-12 * scale)
                assert np.allclose(w, wt, rtol=0, atol=1e-12 * scale)


@pytest.mark.parametrize("lam, limit", [(0.0, FreeSurface), (np.inf, particles.Wall)])
def test_interface_is_the_free_surface_and_the_wall_in_its_limits(lam, limit, rng):
    inter, ref = particles.FluidInterface(B, ETA, lam), limit(B, ETA)
    pos = _cluster(rng, 4)
    f, t = rng.normal(size=(4, 3)), rng.normal(size=(4, 3))
    modes = SlipModes.uniaxial(rng.normal(size=(4, 3)), vs=1.0, V2s=0.8, V3t=-0.5, V3a=0.4, V3s=0.3, V4a=-0.6)
    assert np.array_equal(inter.mobility_matrix(pos), ref.mobility_matrix(pos))
    for got, want in ((inter.rigid_body_motion(pos, forces=f, torques=t, modes=modes),
                       ref.rigid_body_motion(pos, forces=f, torques=t, modes=modes)),
                      (inter.self_propulsion(pos, modes), ref.self_propulsion(pos, modes))):
        assert np.array_equal(got[0], want[0]) and np.array_equal(got[1], want[1])
    pts = np.c_[rng.uniform(-4, 4, (6, 2)), rng.uniform(0, 4, 6)]
    assert np.array_equal(inter.flow(pts, pos, forces=f, modes=modes), ref.flow(pts, pos, forces=f, modes=modes))


def test_interface_is_the_convex_combination_and_spd(rng):
    lam = 0.6
    inter = particles.FluidInterface(B, ETA, lam)
    pos = _cluster(rng, 6, low=1.0, high=1.3)
    m = inter.mobility_matrix(pos)
    want = (FreeSurface(B, ETA).mobility_matrix(pos) + lam * particles.Wall(B, ETA).mobility_matrix(pos)) / (1 + lam)
    assert np.allclose(m, want, rtol=1e-14, atol=0)
    assert np.linalg.eigvalsh(m).min() > 0
    # one body: parallel mobility between the wall's and the free surface's
    s = inter.self_mobility(pos[:1])[0, 0, 0]
    assert particles.Wall(B, ETA).self_mobility(pos[:1])[0, 0, 0] < s < FreeSurface(B, ETA).self_mobility(pos[:1])[0, 0, 0]


@pytest.mark.parametrize("geometry", ["wall", "interface"])
def test_flows_satisfy_the_boundary_conditions(geometry, rng):
    lam = 2.5
    g = particles.Wall(B, ETA) if geometry == "wall" else particles.FluidInterface(B, ETA, lam)
    pos = _cluster(rng, 3)
    f, t = rng.normal(size=(3, 3)), rng.normal(size=(3, 3))
    modes = SlipModes.uniaxial(rng.normal(size=(3, 3)), vs=1.0, V2s=0.8, V3t=-0.5, V3a=0.4, V3s=0.3, V4a=-0.6)
    pts = np.c_[rng.uniform(-4, 4, (12, 2)), np.zeros(12)]

    def u(p):
        return g.flow(p, pos, forces=f, torques=t, modes=modes)

    u0 = u(pts)
    scale = np.abs(u(pts + [0, 0, 0.5])).max()
    if geometry == "wall":
        assert np.abs(u0).max() < 1e-13 * scale  # no slip
        return
    assert np.abs(u0[:, 2]).max() < 1e-13 * scale  # no normal velocity
    below = u(pts - [0, 0, 1e-12])
    assert np.allclose(below, u0, rtol=0, atol=1e-10 * scale)  # continuous velocity (fluid 2 formula below)
    # tangential stress: eta d u_t/dz above = lam eta d u_t/dz below (u_z = 0 on the plane), one-sided stencils
    up = _d_dz(u, pts)[:, :2]
    down = -_d_dz(lambda p: u(p * [1, 1, -1]), pts)[:, :2]
    assert np.allclose(up, lam * down, rtol=0, atol=1e-6 * scale / B)
    assert np.abs(up).max() > 1e-2 * scale / B  # the stress is not trivially zero


def test_wall_lone_pusher_turns_parallel_and_source_dipole_is_repelled():
    """Signs of the self propulsion at a wall (the closed forms are checked in tests/particles/greens): a pusher
    (V2s > 0) tilted from the normal turns towards the wall plane and one lying parallel is attracted; a source dipole
    (3t, the slip of a neutral squirmer) pointing at the wall is pushed away from it."""
    w = particles.Wall(B, ETA)
    pos = np.array([[0.0, 0.0, 3.0 * B]])
    th = 0.6  # from the normal
    p = np.array([[np.sin(th), 0.0, np.cos(th)]])
    V, W = w.self_propulsion(pos, SlipModes.uniaxial(p, V2s=1.0))
    assert W[0, 1] > 0  # d theta/dt = Omega_y > 0: towards theta = pi/2
    V, _ = w.self_propulsion(pos, SlipModes.uniaxial(np.array([[1.0, 0.0, 0.0]]), V2s=1.0))
    assert V[0, 2] < 0  # attracted
    V, _ = w.self_propulsion(pos, SlipModes.uniaxial(np.array([[0.0, 0.0, -1.0]]), V3t=1.0))
    assert V[0, 2] > 0


def test_wall_self_propulsion_is_the_lone_sphere_motion_and_the_pair_terms_vanish_far_apart(rng):
    w = particles.Wall(B, ETA)
    p = rng.normal(size=(2, 3))
    modes = SlipModes.uniaxial(p, vs=0.4, V2s=1.0, V3t=0.5, V3a=-0.3, V3s=0.7, V4a=0.2)
    pos = np.array([[0.0, 0.0, 1.4 * B], [1e4 * B, 0.0, 2.1 * B]])
    V, W = w.rigid_body_motion(pos, modes=modes)
    Vs, Ws = w.self_propulsion(pos, modes)
    assert np.allclose(V, Vs, rtol=0, atol=1e-9) and np.allclose(W, Ws, rtol=0, atol=1e-9)
    for i in range(2):
        v1, w1 = w.rigid_body_motion(pos[i:i + 1], modes=modes[i:i + 1])
        assert np.allclose(v1[0], Vs[i], rtol=1e-13, atol=1e-16) and np.allclose(w1[0], Ws[i], rtol=1e-13, atol=1e-16)


@pytest.mark.parametrize("geometry", ["wall", "interface"])
def test_propulsion_matrix_equals_the_matrix_free_propulsion(geometry, rng):
    g = particles.Wall(B, ETA) if geometry == "wall" else particles.FluidInterface(B, ETA, 0.4)
    pos = _cluster(rng, 4)
    modes = SlipModes.uniaxial(rng.normal(size=(4, 3)), vs=1.0, ws=0.3, V2s=0.8, V3t=-0.5, V3a=0.4, V3s=0.3,
                               V4a=-0.6, radius=B)
    V, W = g.apply_propulsion(pos, modes)
    tot = sum(g.propulsion_matrix(pos, m) @ modes.compact(m).ravel() for m in ("1s", "2a", "2s", "3t", "3a", "3s", "4a"))
    assert np.allclose(tot[:12], V.ravel(), rtol=1e-12, atol=1e-15)
    assert np.allclose(tot[12:], W.ravel(), rtol=1e-12, atol=1e-15)


def test_bad_viscosity_ratio_is_refused():
    for bad in (-0.1, np.nan, "x", None):
        with pytest.raises(ValueError, match="viscosity_ratio"):
            particles.FluidInterface(B, ETA, bad)


# ------------------------------------------------------------------------------------------------ dissipation
def _swimmers(seed=0):
    rng = np.random.default_rng(seed)
    pos = np.array([[0.0, 0.0, 1.2], [2.1, 0.3, 1.6], [0.4, 2.2, 2.5]]) * B
    p = rng.normal(size=(3, 3))
    p /= np.linalg.norm(p, axis=1)[:, None]
    return pos, SlipModes.uniaxial(p, V2s=1.0, V3t=0.5, V3s=0.3, V4a=-0.2), rng.normal(size=(3, 3))


def test_slip_dissipation_through_the_image_strain_is_the_mirror_system_for_a_free_surface():
    """The image-strain form of the slip dissipation (used for the wall) on the free surface's mirror image equals
    half the dissipation of the exact mirror system (an independent route: Unbounded's pair term with each
    sphere's mirror), to round-off; the force part adds (F . mu . F with the free surface's mobility)."""
    from particles.plane import Wall

    fs = FreeSurface(B, ETA)
    pos, modes, forces = _swimmers()
    assert Wall._slip_dissipation(fs, pos, modes, "free_surface") == pytest.approx(
        fs.dissipation(pos, modes=modes), rel=1e-11)
    V, _ = fs.rigid_body_motion(pos, forces=forces)
    assert fs.dissipation(pos, forces=forces, modes=modes) == pytest.approx(
        fs.dissipation(pos, modes=modes) + float(np.sum(forces * V)), rel=1e-12)


def test_image_faxen_strain_is_the_ball_average_of_the_image_strain():
    """(1 + b^2 lap/10) e^img (closed-form gradient + differentiated image pressure) against an independent volume
    quadrature of the image flow's strain over the receiver's ball (Gauss-Legendre in r x the sphere rule): the
    mean of a biharmonic field; wall and interface, the source's own image (i = j) and a neighbour's."""
    from particles.greens import reflection as rf
    from particles.quadrature import sphere_quadrature

    e2 = SlipModes.uniaxial(np.array([[0.3, -0.5, 0.8]]) / np.linalg.norm([0.3, -0.5, 0.8]), V2s=1.0).full("2s")[0]
    nodes, w = sphere_quadrature(14)
    x, wr = np.polynomial.legendre.leggauss(10)
    r = 0.5 * B * (x + 1)
    wr = 0.5 * B * wr * r**2
    for spec in ("wall", ("interface", 0.7)):
        for rec, src in ((np.array([0.0, 0.0, 1.3]) * B, np.array([0.0, 0.0, 1.3]) * B),
                         (np.array([0.2, 0.1, 1.4]) * B, np.array([2.3, -0.4, 2.0]) * B)):
            pts = (rec + r[:, None, None] * nodes[None, :, :]).reshape(-1, 3)
            g = rf.image_gradient(pts, src, "2s", e2, B, ETA, spec)
            strain = 0.5 * (g + np.swapaxes(g, -1, -2))
            mean = np.einsum("k,q,kqab->ab", wr, w, strain.reshape(len(r), len(w), 3, 3)) * 3 / (4 * np.pi * B**3)
            got = rf.image_faxen_strain(rec, src, "2s", e2, B, ETA, spec)[0]
            assert np.allclose(got, mean, rtol=1e-9, atol=1e-11 * np.abs(mean).max()), (spec, got, mean)


def test_wall_slip_dissipation_reciprocity_limits_and_interface():
    """Wall: the image pair term is symmetric (Lorentz reciprocity, V_1 : e^img_2(R_1) = V_2 : e^img_1(R_2)); far from
    the boundary a lone stresslet parallel to it dissipates C/h^3 more than in bulk: free surface C = 25/216
    (b = 1, eta = 1/(6 pi), V2s = 1; by hand: the mirror stresslet's strain at 2h, -(15/2) b^2 E_zz^2/(2h)^3, E_zz =
    -1/3, times -(20/3) pi eta b^2), wall C = 0.40503 at h = 80 b (measured, 3.5 times the free surface's); the
    interface is (fs + lam wall)/(1 + lam) and reaches both."""
    from particles.greens.reflection import image_faxen_strain

    wall = particles.Wall(B, ETA)
    pos, modes, forces = _swimmers(1)
    e = modes.full("2s")
    a = np.sum(e[0] * image_faxen_strain(pos[0], pos[1], "2s", e[1], B, ETA)[0])
    c = np.sum(e[1] * image_faxen_strain(pos[1], pos[0], "2s", e[0], B, ETA)[0])
    assert a == pytest.approx(c, rel=1e-10) and abs(a) > 1e-3 * np.sum(e * e)
    b1, eta1 = 1.0, 1 / (6 * np.pi)
    one = SlipModes.uniaxial(np.array([[1.0, 0.0, 0.0]]), V2s=1.0)
    excess = {}
    for name, geo in (("wall", particles.Wall(b1, eta1)), ("free_surface", FreeSurface(b1, eta1))):
        bulk = particles.Unbounded(b1, eta1).dissipation(np.array([[0.0, 0, 80.0]]), modes=one)
        excess[name] = (geo.dissipation(np.array([[0.0, 0, 80.0]]), modes=one) - bulk) * 80.0**3
    assert excess["free_surface"] == pytest.approx(25 / 216, rel=1e-3)  # O((b/h)^2) corrections at h = 80 b
    assert excess["wall"] > 3 * excess["free_surface"] > 0
    fs = FreeSurface(B, ETA)
    for lam, want in ((0.0, fs.dissipation(pos, forces=forces, modes=modes)),
                      (np.inf, wall.dissipation(pos, forces=forces, modes=modes))):
        got = particles.FluidInterface(B, ETA, lam).dissipation(pos, forces=forces, modes=modes)
        assert got == pytest.approx(want, rel=1e-12)
    mid = particles.FluidInterface(B, ETA, 0.7).dissipation(pos, modes=modes)
    lo, hi = sorted([fs.dissipation(pos, modes=modes), wall.dissipation(pos, modes=modes)])
    assert lo < mid < hi
