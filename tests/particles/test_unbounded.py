"""The Unbounded geometry: compiled actions against dense operators, exact one-body boundary
conditions, symmetry and positivity of the grand mobility, dissipation, and bad input."""

import numpy as np
import pytest

from particles import SlipModes, Unbounded
from particles.greens import unbounded as g
from particles.quadrature import sphere_quadrature
from particles.unbounded import DISSIPATION_COEFFICIENT
from tests.particles._fd import jacobian

B, ETA = 1.2, 0.35
FLUID = Unbounded(radius=B, viscosity=ETA)
NODES, W = sphere_quadrature(16)
ALL = dict(vs=0.7, ws=-1.3, V2s=1.1, V3t=-2.0, V3a=0.8, V3s=1.7, V4a=-1.2)


def _config(rng, n, box):
    pos = rng.uniform(0, box, size=(n, 3))
    modes = SlipModes.uniaxial(rng.normal(size=(n, 3)), radius=B, **ALL)
    return pos, rng.normal(size=(n, 3)), rng.normal(size=(n, 3)), modes


@pytest.mark.parametrize("box", [30.0, 4.0])  # dilute, and dense with overlapping pairs
def test_compiled_action_equals_dense_operators(box, rng):
    pos, F, T, modes = _config(rng, 40, box)
    V, Wv = FLUID.rigid_body_motion(pos, forces=F, torques=T, modes=modes)
    ref = FLUID.mobility_matrix(pos) @ np.concatenate([F.ravel(), T.ravel()])
    for mode in ("1s", "2a", "2s", "3t", "3a", "3s", "4a"):
        ref = ref + FLUID.propulsion_matrix(pos, mode) @ modes.compact(mode).ravel()
    scale = np.abs(ref).max()
    np.testing.assert_allclose(V.ravel(), ref[:120], atol=1e-12 * scale)
    np.testing.assert_allclose(Wv.ravel(), ref[120:], atol=1e-12 * scale)


def test_mobility_matrix_symmetric_positive_definite(rng):
    """Onsager: mu^TR_ij = (mu^RT_ji)^T, mu^TT and mu^RR symmetric; SPD for dense and overlapping
    configurations thanks to the overlap form (the plain far form is not)."""
    for box in (10.0, 3.0, 1.5):
        pos = rng.uniform(0, box, size=(30, 3))
        m = FLUID.mobility_matrix(pos)
        np.testing.assert_allclose(m, m.T, atol=1e-15 / (ETA * B**3))
        assert np.linalg.eigvalsh(m).min() > 0
    n = 30
    tr, rt = m[: 3 * n, 3 * n:], m[3 * n:, : 3 * n]
    np.testing.assert_allclose(tr, rt.T, atol=1e-16)


def test_one_sphere_flow_satisfies_boundary_condition(rng):
    """For one sphere the flow is exact: u(R + b n) = V + Omega x (b n) + v^A(n) with V, Omega from
    rigid_body_motion, for a body force, a body torque and every slip mode at once."""
    R = np.array([[0.3, -1.0, 2.0]])
    F, T = rng.normal(size=(1, 3)), rng.normal(size=(1, 3))
    modes = SlipModes.uniaxial(rng.normal(size=(1, 3)), radius=B, **ALL)
    V, Wv = FLUID.rigid_body_motion(R, forces=F, torques=T, modes=modes)
    u = FLUID.flow(R + B * NODES, R, forces=F, torques=T, modes=modes)
    want = V + np.cross(Wv, B * NODES) + modes.slip(NODES)[0]
    np.testing.assert_allclose(u, want, atol=1e-12 * np.abs(want).max())
    assert np.all(np.isnan(FLUID.flow(R + 0.5 * B * NODES[:3], R, forces=F)))


def test_flow_and_pressure_equal_kernel_sums_and_solve_stokes(rng):
    pos, F, T, modes = _config(rng, 5, 12.0)
    pts = rng.uniform(-5, 17, size=(50, 3))
    d = np.linalg.norm(pts[:, None] - pos[None], axis=2)
    pts = pts[d.min(axis=1) > 1.5 * B]
    u = FLUID.flow(pts, pos, forces=F, torques=T, modes=modes)
    p = FLUID.pressure(pts, pos, forces=F, modes=modes)
    want_u, want_p = 0.0, 0.0
    for j in range(5):
        x = pts - pos[j]
        want_u = want_u + g.flow_force(x, F[j], B, ETA) + g.flow_torque(x, T[j], ETA)
        want_p = want_p + g.pressure_force(x, F[j])
        for mode, fn in (("2s", g.flow_2s), ("3t", g.flow_3t), ("3a", g.flow_3a), ("3s", g.flow_3s), ("4a", g.flow_4a)):
            want_u = want_u + fn(x, modes.full(mode)[j], B)
        want_p = want_p + g.pressure_2s(x, modes.full("2s")[j], B, ETA) + g.pressure_3s(x, modes.full("3s")[j], B, ETA)
    np.testing.assert_allclose(u, want_u, atol=1e-12 * np.abs(want_u).max())
    np.testing.assert_allclose(p, want_p, atol=1e-12 * np.abs(want_p).max())
    jac = jacobian(lambda x: FLUID.flow(x, pos, forces=F, torques=T, modes=modes), pts, 1e-4)
    np.testing.assert_allclose(np.einsum("paa->p", jac), 0, atol=1e-7 * np.abs(u).max())


def test_two_spheres_reciprocity_of_propulsion_and_mobility(rng):
    """Swapping the two spheres flips x: pi^(T,2s) is even, pi^(R,2s) odd, mu^RT odd."""
    pos = np.array([[0.0, 0.0, 0.0], [3.0, 1.0, -2.0]])
    modes = SlipModes.uniaxial(np.array([[0, 0, 1.0], [0, 0, 1.0]]), V2s=1.0)
    V, Wv = FLUID.rigid_body_motion(pos, modes=modes)
    np.testing.assert_allclose(V[0], -V[1], atol=1e-15)
    np.testing.assert_allclose(Wv[0], Wv[1], atol=1e-15)


def _volume_dissipation(u, rmin, n_r=40):
    """Int_{r > rmin} 2 eta e:e dV by Gauss-Legendre in s = rmin/r and sphere quadrature."""
    s, ws = np.polynomial.legendre.leggauss(n_r)
    s, ws = 0.5 * (s + 1), 0.5 * ws
    total = 0.0
    for si, wi in zip(s, ws):
        r = rmin / si
        jac = jacobian(u, r * NODES, 1e-4 * r)
        e = 0.5 * (jac + np.swapaxes(jac, 1, 2))
        total += wi * rmin**3 / si**4 * np.sum(W * 2 * ETA * np.einsum("qab,qab->q", e, e))
    return total


@pytest.mark.parametrize("mode", sorted(DISSIPATION_COEFFICIENT))
def test_one_body_dissipation_equals_volume_quadrature(mode, rng):
    R = np.zeros((1, 3))
    modes = SlipModes.uniaxial(rng.normal(size=(1, 3)), **{"V" + mode: 1.3})
    direct = _volume_dissipation(lambda x: FLUID.flow(x, R, modes=modes), B)
    assert FLUID.dissipation(R, modes=modes) == pytest.approx(direct, rel=1e-7)


def test_one_body_dissipation_with_force_torque_and_self_propulsion(rng):
    """A forced swimmer: E_dot = F^2/(6 pi eta b) + T^2/(8 pi eta b^3) + slip terms; pure 1s/2a slip
    dissipates nothing."""
    R = np.zeros((1, 3))
    F, T = rng.normal(size=(1, 3)), rng.normal(size=(1, 3))
    modes = SlipModes.uniaxial(rng.normal(size=(1, 3)), radius=B, **ALL)
    direct = _volume_dissipation(lambda x: FLUID.flow(x, R, forces=F, torques=T, modes=modes), B, n_r=60)
    assert FLUID.dissipation(R, forces=F, torques=T, modes=modes) == pytest.approx(direct, rel=1e-6)
    only_rigid = SlipModes.uniaxial(rng.normal(size=(1, 3)), vs=2.0, ws=1.0, radius=B)
    assert FLUID.dissipation(R, modes=only_rigid) == 0.0


def test_many_body_dissipation_positive_and_pair_term_symmetric(rng):
    pos = np.array([[0.0, 0.0, 0.0], [2.6, 0.4, -0.3]])
    m1 = SlipModes.uniaxial(rng.normal(size=(2, 3)), V2s=1.0)
    single = sum(FLUID.dissipation(pos[[k]], modes=m1[k]) for k in range(2))
    pair = FLUID.dissipation(pos, modes=m1) - single
    swapped = FLUID.dissipation(pos[::-1], modes=m1[[1, 0]]) - single
    assert pair == pytest.approx(swapped, rel=1e-12)
    assert abs(pair) > 1e-3 * single  # the pair term is there
    for box in (12.0, 5.0):  # 60 spheres: dense; and heavily overlapping
        pos, F, T, modes = _config(rng, 60, box)
        assert FLUID.dissipation(pos, F, T, modes) > 0
        aligned = SlipModes.uniaxial(np.tile([0, 0, 1.0], (60, 1)), V2s=1.0)
        assert FLUID.dissipation(pos, modes=aligned) > 0


def test_stresslet_and_mobilities():
    modes = SlipModes.uniaxial([[0, 0, 1.0]], V2s=2.0)
    np.testing.assert_allclose(FLUID.stresslet(modes), -(20 / 3) * np.pi * ETA * B**2 * modes.full("2s"))
    np.testing.assert_allclose(FLUID.stresslet(modes, kind="traction"), -4 * np.pi * ETA * B**2 * modes.full("2s"))
    assert FLUID.mu_t == pytest.approx(1 / (6 * np.pi * ETA * B))
    assert FLUID.mu_r == pytest.approx(1 / (8 * np.pi * ETA * B**3))
    with pytest.raises(ValueError, match="kind must be one of"):
        FLUID.stresslet(modes, kind="x")


@pytest.mark.parametrize("kwargs,match", [
    (dict(radius=0.0, viscosity=1.0), "radius must be a positive finite number"),
    (dict(radius=1.0, viscosity=-1.0), "viscosity must be a positive finite number"),
    (dict(radius=np.nan, viscosity=1.0), "radius must be a positive finite number"),
])
def test_bad_geometry(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Unbounded(**kwargs)


def test_bad_configuration():
    pos = np.array([[0.0, 0, 0], [3.0, 0, 0]])
    with pytest.raises(ValueError, match=r"positions must have shape \(N, 3\)"):
        FLUID.rigid_body_motion(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="positions must be finite"):
        FLUID.rigid_body_motion([[0, 0, np.nan]])
    with pytest.raises(ValueError, match="particles 0 and 1 coincide"):
        FLUID.rigid_body_motion([[1.0, 2, 3], [1.0, 2, 3]], forces=np.ones((2, 3)))
    with pytest.raises(ValueError, match=r"forces must have shape \(2, 3\)"):
        FLUID.rigid_body_motion(pos, forces=np.ones((3, 3)))
    with pytest.raises(ValueError, match="torques must be finite"):
        FLUID.rigid_body_motion(pos, torques=[[0, 0, np.inf], [0, 0, 0]])
    with pytest.raises(ValueError, match="modes describe 1 particles but positions hold 2"):
        FLUID.rigid_body_motion(pos, modes=SlipModes.uniaxial([[0, 0, 1.0]], vs=1.0))
    with pytest.raises(ValueError, match=r"points must have shape \(N, 3\)"):
        FLUID.flow(np.zeros(3), pos)
    with pytest.raises(ValueError, match="unknown slip mode"):
        FLUID.propulsion_matrix(pos, "5a")
    with pytest.raises(ValueError, match="coincide"):
        pos_big = np.random.default_rng(0).uniform(size=(300, 3))
        pos_big[7] = pos_big[123]
        FLUID.mobility_matrix(pos_big)


# --------------------------------------------------------------------------- the specialised pair kernels
TERMS = ("F", "T", "2s", "3t", "3a", "3s", "4a")
COMBOS_FAST = [(t,) for t in TERMS] + [("F", "T"), TERMS]


def _reference_parts(pos, F, T, modes):
    """Pair sums (V, Omega) of each term from the dense numpy operators (one-body terms removed)."""
    n = len(pos)
    parts = {}
    mob = FLUID.mobility_matrix(pos)
    mob[np.arange(6 * n), np.arange(6 * n)] = 0.0  # the one-body mu_T, mu_R
    z = np.zeros((n, 3))
    parts["F"] = mob @ np.concatenate([F.ravel(), z.ravel()])
    parts["T"] = mob @ np.concatenate([z.ravel(), T.ravel()])
    for mode in TERMS[2:]:
        parts[mode] = FLUID.propulsion_matrix(pos, mode) @ modes.compact(mode).ravel()
    return parts


def _kernel_sums(pos, F, T, modes, combo, threads=None):
    from particles._unbounded_kernels import rigid_body_kernel

    n = len(pos)
    args, _ = FLUID._kernel_args(F, T, modes)
    flags = np.array([int(t in combo) for t in TERMS])
    vel, omg = np.zeros((3, n)), np.zeros((3, n))
    rigid_body_kernel(np.ascontiguousarray(pos.T), *args, flags, B, ETA, vel, omg, threads=threads)
    return np.concatenate([vel.T.ravel(), omg.T.ravel()])


def _general_sums(pos, F, T, modes, combo):
    from particles._unbounded_kernels import rigid_body_serial

    n = len(pos)
    args, _ = FLUID._kernel_args(F, T, modes)
    flags = np.array([int(t in combo) for t in TERMS])
    vel, omg = np.zeros((3, n)), np.zeros((3, n))
    rigid_body_serial(np.ascontiguousarray(pos.T), *args, flags, B, ETA, vel, omg)
    return np.concatenate([vel.T.ravel(), omg.T.ravel()])


def _check_combos(combos, rng):
    from particles import configurations

    pos = configurations.jittered_lattice(60, 0.08, radius=B, rng=rng)  # non-overlapping: no overlap form
    _, F, T, modes = _config(rng, 60, 1.0)
    parts = _reference_parts(pos, F, T, modes)
    for combo in combos:
        ref = sum(parts[t] for t in combo)
        got = _kernel_sums(pos, F, T, modes, combo)
        scale = np.abs(ref).max()
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13 * scale, err_msg=str(combo))
        np.testing.assert_allclose(got, _general_sums(pos, F, T, modes, combo), rtol=0, atol=1e-13 * scale,
                                   err_msg=str(combo))


def test_specialised_pair_kernels_equal_numpy_and_general_kernel(rng):
    """Each term alone, forces + torques, and all terms: the kernel compiled for that combination (terms not
    present are not compiled in) equals the dense numpy operators and the run-time-flag kernel to 1e-13."""
    _check_combos(COMBOS_FAST, rng)


@pytest.mark.slow
def test_every_pair_of_terms_equals_numpy(rng):
    """Every combination of two terms (21; single terms, forces + torques and all terms run by default): the terms
    share accumulators in pairs only (2s, 3t, 3s the multiple of x; 2s, 3s the crossed Omega vector; 3a, 4a the
    crossed V vector and the multiple of x in Omega), so every sharing is exercised. All 127 combinations passed
    once (676 s, almost all of it compiling)."""
    import itertools

    _check_combos(list(itertools.combinations(TERMS, 2)), rng)


def test_pair_kernel_threads_give_the_same_bits(rng):
    """Receivers are split among threads, every receiver's sums are the same loop: same bits for any count."""
    pos, F, T, modes = _config(rng, 700, 60.0)  # 490 000 pairs: above the one-thread limit
    one = _kernel_sums(pos, F, T, modes, TERMS, threads=1)
    for threads in (2, 3):
        np.testing.assert_array_equal(_kernel_sums(pos, F, T, modes, TERMS, threads=threads), one)


def test_pair_kernel_self_pair_and_coincident_sources_drop_out(rng):
    """The self pair (r = 0) contributes nothing in the branch-free loop: one sphere gives zero pair sums, and
    two spheres' sums do not depend on the other sources' blocks (a block boundary inside the pair loop)."""
    from particles import _unbounded_kernels as K

    pos, F, T, modes = _config(rng, 1, 5.0)
    np.testing.assert_array_equal(_kernel_sums(pos, F, T, modes, TERMS), 0.0)
    n = K.PAIR_BLOCK + 5  # two source blocks
    pos, F, T, modes = _config(rng, n, 200.0)
    ref = _general_sums(pos, F, T, modes, TERMS)
    got = _kernel_sums(pos, F, T, modes, TERMS)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-13 * np.abs(ref).max())


def test_pair_kernel_reports_pairs_closer_than_contact():
    """rigid_body_kernel says whether a pair is closer than 2b: rigid_body_motion then skips the neighbour
    search of the overlap form when none is (and the result equals the one with the search)."""
    from particles._unbounded_kernels import rigid_body_kernel

    F = np.ones((2, 3))
    for gap, close in ((1 - 1e-9, True), (1 + 1e-9, False)):
        pos = np.array([[0.0, 0.0, 0.0], [2 * B * gap, 0.0, 0.0]])
        args, flags = FLUID._kernel_args(F, None, None)
        vel, omg = np.zeros((3, 2)), np.zeros((3, 2))
        assert rigid_body_kernel(np.ascontiguousarray(pos.T), *args, flags, B, ETA, vel, omg) is close
        V, Wv = FLUID.rigid_body_motion(pos, forces=F)
        ref = FLUID.mobility_matrix(pos)[:6, :6] @ F.ravel()
        np.testing.assert_allclose(V.ravel(), ref, rtol=1e-13)
