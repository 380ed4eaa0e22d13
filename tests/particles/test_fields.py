"""Force fields: F = -grad U (finite differences), torques = -p x dU/dp, lattices, bad input."""

import numpy as np
import pytest

from particles import fields as F

FIELDS = [
    F.HarmonicTraps(2.0, centres=[[0.1, 0.2, 0.3], [1.0, -1.0, 0.0], [0.0, 0.0, 2.0]]),
    F.ConstantForce([0.3, -0.2, 1.0]),
    F.Gravity(1.5),
    F.HarmonicWall(50.0, height=1.0),
    F.SphericalConfinement(radius=2.0, strength=3.0),
    F.SphericalConfinement(radius=2.0, strength=0.5, r_max=4.0, form="paper"),
    F.WCA(1.0, 2.0),
]


@pytest.mark.parametrize("field", FIELDS, ids=repr)
def test_force_is_minus_gradient_of_energy(field, rng):
    pos = np.array([[0.0, 0.5, 0.2], [1.5, -0.4, 0.9], [0.3, 1.2, 2.3]])
    ori = np.tile([0.0, 0.0, 1.0], (3, 1))
    f, t = field.forces_torques(pos, ori)
    h = 1e-6
    for i in range(3):
        for a in range(3):
            e = np.zeros_like(pos)
            e[i, a] = h
            num = -(field.energy(pos + e, ori) - field.energy(pos - e, ori)) / (2 * h)
            assert f[i, a] == pytest.approx(num, rel=1e-5, abs=1e-7)


def test_bottom_heavy_torque_is_minus_orientational_gradient(rng):
    """T = -p x dU/dp with U = -T0 p.z: T = T0 p x z, zero when p = z, aligning p with +z."""
    bh = F.BottomHeavy(2.0)
    p = rng.normal(size=(4, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    _, t = bh.forces_torques(np.zeros((4, 3)), p)
    np.testing.assert_allclose(t, -np.cross(p, np.tile([0, 0, -2.0], (4, 1))), atol=1e-15)
    np.testing.assert_allclose(bh.forces_torques(np.zeros((1, 3)), [[0, 0, 1.0]])[1], 0, atol=1e-15)
    # rotating p by Omega = mu T dt decreases the energy
    p2 = p + 1e-4 * np.cross(t, p)
    assert bh.energy(None, p2) < bh.energy(None, p)


def test_lattices_and_sums():
    sq = F.HarmonicTraps.square(1.0, 3, 3, spacing=5.0)
    assert sq.centres.shape == (9, 3)
    np.testing.assert_allclose(sq.centres.mean(axis=0), 0, atol=1e-12)
    d = np.linalg.norm(sq.centres[:, None] - sq.centres[None], axis=2)
    assert np.isclose(np.min(d + 1e9 * np.eye(9)), 5.0)
    tri = F.HarmonicTraps.triangular(1.0, 2, 2, spacing=4.0)
    d = np.linalg.norm(tri.centres[:, None] - tri.centres[None], axis=2) + 1e9 * np.eye(4)
    assert np.allclose(np.sort(d, axis=1)[:, 0], 4.0)  # nearest neighbours at the spacing
    line = F.HarmonicTraps.line(1.0, 4, spacing=3.0, axis=(0, 1, 0))
    np.testing.assert_allclose(line.centres[:, 1], [-4.5, -1.5, 1.5, 4.5])
    total = F.Gravity(1.0) + F.HarmonicWall(10.0) + F.BottomHeavy(1.0)
    assert len(total.parts) == 3 and total.stiffness == 10.0
    f, t = total.forces_torques(np.array([[0, 0, -0.1]]), np.array([[1.0, 0, 0]]))
    np.testing.assert_allclose(f, [[0, 0, -1.0 + 1.0]], atol=1e-12)
    np.testing.assert_allclose(t, [[0, -1.0, 0]], atol=1e-12)


def test_bad_parameters():
    with pytest.raises(ValueError, match="stiffness must be a positive"):
        F.HarmonicTraps(-1.0)
    with pytest.raises(ValueError, match="r_max > radius"):
        F.SphericalConfinement(2.0, 1.0, r_max=1.0, form="paper")
    with pytest.raises(ValueError, match="form must be"):
        F.SphericalConfinement(2.0, 1.0, form="hard")
    with pytest.raises(ValueError, match="r >= r_max"):
        F.SphericalConfinement(2.0, 1.0, r_max=3.0, form="paper").forces_torques(np.array([[3.5, 0, 0]]), None)


# ----------------------------------------------------------------------------- the shared vocabulary
# Fields for the continuum and time protocols. Tolerances: finite differences with h = 1e-6 on O(1)
# energies have round-off ~1e-10 and truncation ~1e-12 (rel=1e-5, abs=1e-7 as above); broadcast versus
# point-by-point evaluation runs the same elementwise arithmetic (rtol=1e-14 covers reassociation only).


def U_nonseparable(r):
    """U = k/2 (x^2 + 3 y^2 + x y) with k = 2 (positive definite: 3 - 1/4 > 0)."""
    x, y = r[..., 0], r[..., 1]
    return 1.0 * (x**2 + 3 * y**2 + x * y)


def U_moving(r, t):
    """A time-dependent non-separable well: k/2 |r - c(t)|^2 + a x z, c(t) = (sin t, t/2, 0)."""
    d = r - np.stack([np.sin(t), 0.5 * t, 0.0])
    return 0.75 * np.einsum("...a,...a->...", d, d) + 0.2 * r[..., 0] * r[..., 2]


def _moving_centre(t):
    return np.array([0.3 * t, -0.2 * t, 0.1])


def _stiffness_of_t(t):
    return 1.0 + np.sin(t) ** 2


STATIC_NEW = [
    F.SoftWalls(20.0, low=0.0, high=1.0, axis=1, torque=1.5),
    F.SoftWalls(5.0, low=-0.5, high=1.0, axis=2),
    F.Gravity(2.0, direction=(0.0, -1.0, 0.0)),
    F.Potential(U_nonseparable),
    F.Potential(U_nonseparable, step=1e-4),
]

TIMED = [
    F.HarmonicTraps(2.0, centres=_moving_centre),
    F.HarmonicTraps(_stiffness_of_t, centres=(0.1, 0.0, -0.2), max_stiffness=2.0),
    F.Potential(U_moving),
    F.Switched(F.HarmonicTraps(3.0), lambda t: 0.5 + 0.25 * np.cos(t)),
]

#: one-body fields with a single trap centre (a point-by-point loop then sees the same field)
ONE_BODY = [
    F.HarmonicTraps(2.0, centres=(0.1, 0.2, 0.3)),
    F.ConstantForce([0.3, -0.2, 1.0]),
    F.Gravity(1.5),
    F.ConstantTorque([0.1, 0.0, -0.4]),
    F.BottomHeavy(0.7),
    F.HarmonicWall(50.0, height=1.0),
    F.SphericalConfinement(radius=1.0, strength=3.0),
    F.SphericalConfinement(radius=1.0, strength=0.5, r_max=40.0, form="paper"),
    *STATIC_NEW,
    *TIMED,
    F.Gravity(1.0) + F.SoftWalls(3.0, 0.0, 0.5, torque=0.4) + F.BottomHeavy(0.2),
]


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@pytest.mark.parametrize("t", [0.0, 1.3])
@pytest.mark.parametrize("field", STATIC_NEW + TIMED, ids=repr)
def test_new_fields_force_is_minus_gradient_of_energy(field, t):
    """F = -grad_r U at t (a moving trap, a varying stiffness, U(r, t), a switched trap at t != 0)."""
    pos = np.array([[0.0, 0.5, 0.2], [1.5, -0.4, 0.9], [0.3, 1.2, 2.3]])
    ori = _unit(np.array([[0.3, 0.8, 0.1], [1.0, -0.5, 0.2], [0.0, 0.6, -1.0]]))
    f, _ = field.forces_torques(pos, ori, t)
    h = 1e-6
    for i in range(3):
        for a in range(3):
            e = np.zeros_like(pos)
            e[i, a] = h
            num = -(field.energy(pos + e, ori, t) - field.energy(pos - e, ori, t)) / (2 * h)
            assert f[i, a] == pytest.approx(num, rel=1e-5, abs=1e-7)


@pytest.mark.parametrize("field", [f for f in ONE_BODY if not isinstance(f, F.ConstantTorque)] + [FIELDS[-1]], ids=repr)
def test_torque_is_minus_p_cross_orientational_gradient(field):
    """T = -p x dU/dp (U extended off the unit sphere as written): bottom heaviness, the walls' aligning
    torque and zero for position-only fields. The points avoid the walls' edges low, high."""
    pos = np.array([[0.0, 0.5, 0.2], [1.5, -0.4, 0.9], [0.3, 1.2, 2.3]])
    ori = _unit(np.array([[0.3, 0.8, 0.1], [1.0, -0.5, 0.2], [0.0, 0.6, -1.0]]))
    _, torque = field.forces_torques(pos, ori, 0.7)
    h = 1e-6
    grad = np.zeros_like(ori)
    for i in range(3):
        for a in range(3):
            e = np.zeros_like(ori)
            e[i, a] = h
            grad[i, a] = (field.energy(pos, ori + e, 0.7) - field.energy(pos, ori - e, 0.7)) / (2 * h)
    np.testing.assert_allclose(torque, -np.cross(ori, grad), rtol=1e-5, atol=1e-7)


@pytest.mark.parametrize("shapes", [((4, 1, 3), (1, 5, 3)), ((3, 2, 1, 3), (1, 1, 4, 3)), ((2, 3), (2, 3)),
                                    ((3,), (4, 3))])
@pytest.mark.parametrize("field", ONE_BODY, ids=repr)
def test_one_body_fields_broadcast(field, shapes, rng):
    """Positions and orientations of broadcastable shapes (e.g. cell faces against orientation cells) give
    forces, torques and point energies of the broadcast shape, equal to a loop over the points."""
    pos = rng.uniform(-1.5, 1.5, size=shapes[0])
    ori = _unit(rng.normal(size=shapes[1]))
    t = 0.9
    shape = np.broadcast_shapes(pos.shape, ori.shape)
    f, tq = field.forces_torques(pos, ori, t)
    u = field.point_energy(pos, ori, t)
    assert f.shape == shape and tq.shape == shape and u.shape == shape[:-1]
    P, O = np.broadcast_to(pos, shape), np.broadcast_to(ori, shape)
    for idx in np.ndindex(shape[:-1]):
        f1, t1 = field.forces_torques(P[idx][None], O[idx][None], t=t)
        np.testing.assert_allclose(f[idx], f1[0], rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(tq[idx], t1[0], rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(u[idx], field.energy(P[idx][None], O[idx][None], t), rtol=1e-14, atol=1e-14)


def test_traps_with_k_centres_broadcast_over_leading_axes(rng):
    """K centres (K, 3) against positions (M, K, 3) and orientations (K, 3): trap i acts on particle i."""
    traps = F.HarmonicTraps.square(1.5, 2, 2, spacing=3.0)
    pos = rng.normal(size=(5, 4, 3))
    ori = _unit(rng.normal(size=(4, 3)))
    f, tq = traps.forces_torques(pos, ori)
    np.testing.assert_allclose(f, -1.5 * (pos - traps.centres[None]), rtol=1e-15, atol=0)
    assert tq.shape == (5, 4, 3) and not tq.any()
    np.testing.assert_allclose(traps.point_energy(pos, ori), 0.75 * ((pos - traps.centres) ** 2).sum(-1), rtol=1e-14)


def test_soft_walls_as_the_continuum_wrote_them():
    """The abp2d soft walls: force k[(lo - y)_+ - (y - hi)_+] along y and, inside the walls, the torque
    T_z = -G sin(theta) cos(theta) (zero in the slab) for p = (cos theta, sin theta, 0); same arithmetic."""
    k, lo, hi, G = 7.0, 0.2, 1.1, 0.8
    walls = F.SoftWalls(k, lo, hi, axis=1, torque=G)
    y = np.linspace(-0.5, 1.8, 24)
    th = np.linspace(0, 2 * np.pi, 17)[:-1] + 0.05
    pos = np.stack([0.3 + 0 * y, y, 0 * y], -1)[:, None, :]  # (ny, 1, 3)
    ori = np.stack([np.cos(th), np.sin(th), 0 * th], -1)[None, :, :]  # (1, nt, 3)
    f, tq = walls.forces_torques(pos, ori)
    fy_ref = k * (np.clip(lo - y, 0.0, None) - np.clip(y - hi, 0.0, None))
    inside = (np.clip(lo - y, 0.0, None) - np.clip(y - hi, 0.0, None) != 0).astype(float)
    tz_ref = -(G * inside[:, None] * np.sin(th)[None, :] * np.cos(th)[None, :])
    assert inside.any() and not inside.all()
    np.testing.assert_array_equal(f[..., 1], np.broadcast_to(fy_ref[:, None], (24, 16)))
    np.testing.assert_array_equal(f[..., [0, 2]], 0.0)
    np.testing.assert_array_equal(tq[..., 2], tz_ref)
    np.testing.assert_array_equal(tq[..., :2], 0.0)
    assert walls.stiffness == k and walls.angular_stiffness == G
    # no torque: only the force
    f0, t0 = F.SoftWalls(k, lo, hi).forces_torques(pos, ori)
    np.testing.assert_array_equal(f0, f)
    assert not t0.any()


def test_gravity_direction():
    g = F.Gravity(2.0, direction=(0.0, -3.0, 0.0))
    np.testing.assert_array_equal(g.force, [0.0, -2.0, 0.0])
    np.testing.assert_array_equal(g.direction, [0.0, -1.0, 0.0])
    f, _ = g.forces_torques(np.zeros((2, 3)), None)
    np.testing.assert_array_equal(f, [[0.0, -2.0, 0.0]] * 2)
    np.testing.assert_array_equal(F.Gravity(1.5).force, [0.0, 0.0, -1.5])  # the default: -z
    assert repr(F.Gravity(1.5)) == "Gravity(weight=1.5)"


def test_moving_trap_and_varying_stiffness():
    k = 2.0
    moving = F.HarmonicTraps(k, centres=_moving_centre)
    r = np.array([[0.4, 0.1, -0.3], [1.0, 2.0, 3.0]])
    for t in (0.0, 2.5):
        f, _ = moving.forces_torques(r, None, t)
        np.testing.assert_allclose(f, -k * (r - np.array([0.3 * t, -0.2 * t, 0.1])), rtol=1e-15, atol=1e-15)
    varying = F.HarmonicTraps(_stiffness_of_t, max_stiffness=2.0)
    f, _ = varying.forces_torques(r, None, t=1.0)
    np.testing.assert_allclose(f, -(1 + np.sin(1.0) ** 2) * r, rtol=1e-15)
    assert varying.stiffness == 2.0 and moving.stiffness == k
    assert moving.time_dependent and varying.time_dependent


def test_linear_motion_drags_the_trap_and_names_its_parameters():
    motion = F.LinearMotion([1.0, -2.0, 0.0], [0.5, 0.25, 0.0])
    trap = F.HarmonicTraps(3.0, motion)
    r = np.array([[0.4, 0.1, -0.3]])
    f, _ = trap.forces_torques(r, None, 2.0)
    np.testing.assert_allclose(f, -3.0 * (r - np.array([2.0, -1.5, 0.0])), rtol=1e-15)
    assert trap.time_dependent
    # different motions must not share a repr (reprs are the stored parameters of runs)
    other = F.HarmonicTraps(3.0, F.LinearMotion([1.0, -2.0, 0.0], [0.5, 0.0, 0.0]))
    assert repr(trap) != repr(other) and "velocity=[0.5, 0.25, 0.0]" in repr(trap)
    with pytest.raises(ValueError, match="velocity"):
        F.LinearMotion([0.0, 0.0, 0.0], [1.0, 0.0])


def test_potential_exact_force_and_time_detection():
    """A given force is used as is; U(r) vs U(r, t) from the signature (also for numba dispatchers)."""
    import numba

    def U_t(r, t):
        return (1.0 + t) * (r**2).sum(-1)

    def U_kw(r, k=3.0):  # a defaulted second parameter not named t: U(r)
        return k * (r**2).sum(-1)

    @numba.njit
    def U_numba(r, t):
        out = np.empty(r.shape[0])
        for i in range(r.shape[0]):
            out[i] = (1.0 + t) * (r[i, 0] ** 2 + r[i, 1] ** 2 + r[i, 2] ** 2)
        return out

    r = np.array([[0.3, -0.2, 0.5], [1.0, 0.1, -0.7]])
    assert not F.Potential(U_nonseparable).time_dependent
    assert not F.Potential(U_kw).time_dependent
    assert F.Potential(U_t).time_dependent and F.Potential(lambda r, t=0.0: 0 * r[..., 0] + t).time_dependent
    p = F.Potential(U_numba)
    assert p.time_dependent
    f, tq = p.forces_torques(r, None, 2.0)
    np.testing.assert_allclose(f, -2 * 3.0 * r, rtol=1e-8)  # FD of a quadratic: round-off only
    assert not tq.any()
    np.testing.assert_allclose(F.Potential(U_kw).forces_torques(r, None)[0], -6.0 * r, rtol=1e-8)
    # declared static although it takes t: still called with t
    static = F.Potential(U_t, time_dependent=False)
    assert not static.time_dependent
    np.testing.assert_allclose(static.energy(r, None, 1.0), 2.0 * (r**2).sum())
    # an exact force: no finite differences
    exact = F.Potential(U_nonseparable, force=lambda r: -np.stack([2 * r[..., 0] + r[..., 1],
                                                                   6 * r[..., 1] + r[..., 0], 0 * r[..., 2]], -1))
    fd = F.Potential(U_nonseparable)
    np.testing.assert_allclose(exact.forces_torques(r, None)[0], fd.forces_torques(r, None)[0], rtol=1e-7, atol=1e-9)
    np.testing.assert_array_equal(exact.forces_torques(r, None)[0][:, 0], -(2 * r[:, 0] + r[:, 1]))
    assert repr(exact).startswith("Potential(U=U_nonseparable, force=test_potential_exact_force_and_time_detection.")
    assert "0x" not in repr(exact)  # no memory address: reprs enter the parameters of runs


def test_switched_and_periodic_switch():
    sched = F.periodic_switch(2.0, 0.25, phase=0.5)  # on in [0.5, 1.0) + 2n
    on = [0.5, 0.9, 2.5, 2.99, -1.5]
    off = [0.4, 1.0, 1.7, 2.49, 3.0]
    assert [sched(t) for t in on] == [1.0] * len(on) and [sched(t) for t in off] == [0.0] * len(off)
    np.testing.assert_allclose(sched.switch_times(0.0, 5.0), [0.5, 1.0, 2.5, 3.0, 4.5], rtol=1e-15)
    for ts in sched.switch_times(-3.0, 7.0):
        assert sched(ts - 1e-9) != sched(ts + 1e-9)
    trap = F.HarmonicTraps(3.0, centres=(1.0, 0.0, 0.0))
    sw = F.Switched(trap, sched)
    assert sw.time_dependent and sw.stiffness == trap.stiffness and not trap.time_dependent
    r = np.array([[0.2, 0.3, -0.1]])
    np.testing.assert_array_equal(sw.forces_torques(r, None, 0.6)[0], trap.forces_torques(r, None)[0])
    assert not sw.forces_torques(r, None, 1.2)[0].any()
    assert sw.energy(r, None, 1.2) == 0 and sw.energy(r, None, 0.6) == trap.energy(r, None)
    half = F.Switched(trap, lambda t: 0.5)
    np.testing.assert_allclose(half.forces_torques(r, None)[0], 0.5 * trap.forces_torques(r, None)[0], rtol=1e-15)
    assert not F.periodic_switch(1.0, 1.0)(0.7) == 0 and F.periodic_switch(1.0, 0.0)(0.0) == 0
    with pytest.raises(ValueError, match=r"schedule\(t\) must return a number in \[0, 1\]"):
        F.Switched(trap, lambda t: 1.5).forces_torques(r, None)


def test_components_flags_and_sums():
    a, b, c = F.Gravity(1.0), F.HarmonicTraps(2.0), F.WCA(1.0, 2.0)
    s = a + b
    assert F.components(s) == [a, b] and F.components(a) == [a] and F.components(None) == []
    assert F.components([s, c]) == [a, b, c] and F._parts(s) == [a, b]
    assert s.parts == (a, b) and a.parts == (a,)
    assert not s.time_dependent and not s.pair and (s + c).pair and c.pair
    assert (s + F.Switched(a, F.periodic_switch(1.0, 0.5))).time_dependent
    assert F.components(sum([a, b, c])) == [a, b, c]
    for f in FIELDS + ONE_BODY:
        assert isinstance(f.time_dependent, bool) and isinstance(f.pair, bool)
    assert not any(f.time_dependent for f in FIELDS + STATIC_NEW) and all(f.time_dependent for f in TIMED)


def test_new_bad_parameters():
    r = np.zeros((2, 3))
    with pytest.raises(ValueError, match="stiffness must be a positive"):
        F.SoftWalls(-1.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="low < high"):
        F.SoftWalls(1.0, 1.0, 0.0)
    with pytest.raises(ValueError, match="low < high"):
        F.SoftWalls(1.0, 0.5, 0.5)
    with pytest.raises(ValueError, match="axis must be 0, 1 or 2"):
        F.SoftWalls(1.0, 0.0, 1.0, axis=3)
    with pytest.raises(ValueError, match="direction must be a non-zero"):
        F.Gravity(1.0, direction=(0, 0, 0))
    with pytest.raises(ValueError, match="max_stiffness"):
        F.HarmonicTraps(lambda t: 1.0)
    with pytest.raises(ValueError, match=r"stiffness\(t\) must lie in \[0, max_stiffness"):
        F.HarmonicTraps(lambda t: 3.0, max_stiffness=2.0).forces_torques(r, None, 1.0)
    with pytest.raises(ValueError, match=r"centres\(t\) must have shape"):
        F.HarmonicTraps(1.0, centres=lambda t: np.zeros(2)).forces_torques(r, None)
    with pytest.raises(ValueError, match=r"U\(r\) must return energies of shape"):
        F.Potential(lambda r: np.zeros(3)).forces_torques(r, None)
    with pytest.raises(ValueError, match=r"U\(r\) must return finite"):
        F.Potential(lambda r: np.full(r.shape[:-1], np.nan)).energy(r, None)
    with pytest.raises(ValueError, match="U must be a callable"):
        F.Potential(1.0)
    with pytest.raises(ValueError, match="U must be a function"):
        F.Potential(lambda r, t, s: 0.0)
    with pytest.raises(ValueError, match="stiffness must be a finite number >= 0"):
        F.Potential(U_nonseparable, stiffness=-1.0)
    with pytest.raises(ValueError, match="on_fraction must lie in"):
        F.periodic_switch(1.0, 1.5)
    with pytest.raises(ValueError, match="period must be a positive"):
        F.periodic_switch(0.0, 0.5)
    with pytest.raises(ValueError, match="must broadcast"):
        F.Gravity(1.0).forces_torques(np.zeros((2, 3)), np.zeros((3, 3)))
