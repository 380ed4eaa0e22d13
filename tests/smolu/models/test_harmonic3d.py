"""3D ABPs with the orientation in real spherical harmonics (smolu.models.harmonic3d): exact coupling matrices,
compiled RHS = sparse operator, conservation, stability bound, and exact / reduced-solver references
(free MSD, trap moments, sedimentation, bottom-heavy orientation)."""

import math

import numpy as np
import pde
import pytest
import scipy.linalg as sla
from scipy.optimize import brentq
from scipy.special import spherical_in

import particles
import particles.fields as F
from particles.exact import angular_ground_eigenvalue, msd_free, sedimentation_decay, trap_moments
from smolu.models.harmonic3d import (ABPHarmonic3D, coupling_matrices, coupling_matrices_quadrature, make_grid, make_state,
                              mode_index, modes, project_orientation, real_sph_harm)
from smolu.models.height3d import ABPHeight3D, make_height_grid
from smolu.models.trap3d import ABPTrap3D, make_trap_grid

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))  # mu_R = 1, mu_T = 4/3
COLUMN = ("periodic", "periodic", "wall")  # 1D-in-space problems: one periodic cell in x and y


def _column(height, nz):
    return make_grid(((0, 1), (0, 1), (0, height)), (1, 1, nz), COLUMN)


def _fields(trap_stiffness=0.0, trap_centre=(0.0, 0.0, 0.0), weight=0.0, force=None, T0=0.0, torque=None):
    """The former scalar keywords as particles.fields (trap + constant force + gravity, bottom heaviness, torque)."""
    parts = []
    if trap_stiffness:
        parts.append(F.HarmonicTraps(trap_stiffness, trap_centre))
    if force is not None:
        parts.append(F.ConstantForce(force))
    if weight:
        parts.append(F.Gravity(weight))
    if T0:
        parts.append(F.BottomHeavy(T0))
    if torque is not None:
        parts.append(F.ConstantTorque(torque))
    return sum(parts[1:], parts[0]) if parts else None


def _isotropic(grid, L, rho):
    d = np.zeros(((L + 1) ** 2,) + tuple(grid.shape))
    d[0] = rho / math.sqrt(4 * math.pi)
    return make_state(grid, L, d)


# ---------------------------------------------------------------------------------------------- couplings
@pytest.mark.parametrize("L", [1, 2, 5, 8])
def test_closed_forms_equal_quadrature(L):
    """Recursions + ladder algebra vs Gauss-Legendre x trapezoid quadrature of scipy's harmonics (exact for
    these band-limited integrands: more points change nothing): agreement to 1e-13 of the largest entry."""
    closed = coupling_matrices(L)
    quad = coupling_matrices_quadrature(L)
    finer = coupling_matrices_quadrature(L, n_theta=L + 9, n_phi=2 * L + 13)
    for name in closed._fields:
        a, b, c = getattr(closed, name), getattr(quad, name), getattr(finer, name)
        scale = np.abs(a).max()
        assert np.abs(a - b).max() < 1e-13 * scale, name
        assert np.abs(b - c).max() < 1e-13 * scale, name


def test_harmonics_are_real_orthonormal_and_l1_is_p():
    x, w = np.polynomial.legendre.leggauss(12)
    th, ph = np.meshgrid(np.arccos(x), 2 * np.pi * np.arange(24) / 24, indexing="ij")
    y = real_sph_harm(4, th, ph)
    gram = np.einsum("jab,kab,a->jk", y, y, w) * 2 * np.pi / 24
    np.testing.assert_allclose(gram, np.eye(25), atol=1e-14)
    p = np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    s = math.sqrt(3 / (4 * math.pi))
    for m, a in ((1, 0), (-1, 1), (0, 2)):  # no Condon-Shortley phase: Y_1,1 = +sqrt(3/4pi) p_x
        np.testing.assert_allclose(y[mode_index(1, m)], s * p[a], atol=1e-15)
    np.testing.assert_allclose(y[0], 1 / math.sqrt(4 * math.pi), atol=1e-15)
    assert modes(2) == [(0, 0), (1, -1), (1, 0), (1, 1), (2, -2), (2, -1), (2, 0), (2, 1), (2, 2)]


def test_coupling_structure():
    """A symmetric and l -> l +- 1 only; sum_a A_a A_a = 1 (p.p = 1) on l <= L-1; G antisymmetric, l-preserving,
    [G_x, G_y] = -G_z (G = i L); Lambda = -l(l+1); the torque matrices leave the mass row at zero."""
    L = 6
    c = coupling_matrices(L)
    ls = np.array([l for l, _ in modes(L)])
    dl = ls[:, None] - ls[None, :]
    for a in range(3):
        np.testing.assert_array_equal(c.A[a], c.A[a].T)
        assert np.all(c.A[a][np.abs(dl) != 1] == 0)
        np.testing.assert_allclose(c.G[a], -c.G[a].T, atol=1e-14)
        assert np.all(np.abs(c.G[a][dl != 0]) < 1e-14)
    inner = ls < L
    pp = sum(c.A[a] @ c.A[a] for a in range(3))
    np.testing.assert_allclose(pp[np.ix_(inner, inner)], np.eye(inner.sum()), atol=1e-14)
    g = c.G
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        np.testing.assert_allclose(g[i] @ g[j] - g[j] @ g[i], -g[k], atol=1e-13)
    np.testing.assert_array_equal(np.diag(c.laplacian), -ls * (ls + 1.0))
    assert not np.any(c.laplacian - np.diag(np.diag(c.laplacian)))
    assert np.all(c.heavy[0] == 0) and np.all(np.abs(c.G[:, 0]) < 1e-15)


def test_bottom_heavy_orientation_is_boltzmann():
    """D_R lap c - mu_R T0 div((z - p_z p) c) = 0 for c ~ exp(beta cos theta), beta = T0/kT: the Galerkin null
    vector's coefficients c_l0/c_00 -> sqrt(2l+1) i_l(beta)/i_0(beta), spectrally in L (max error 3.8e-3, 1.7e-6,
    1.6e-10 at L = 4, 8, 12; 5e-15 at 16). Through the PDE (one homogeneous cell): <p_z> = coth(beta) - 1/beta."""
    kT, T0 = 0.8, 2.0
    beta = T0 / kT
    errs = []
    for L in (4, 8, 12):
        eq = ABPHarmonic3D(FLUID, L=L, kT=kT, fields=_fields(T0=T0))
        null = sla.null_space(eq.angular)
        assert null.shape[1] == 1
        c = null[:, 0] / null[0, 0]
        want = np.zeros_like(c)
        for l in range(L + 1):
            want[mode_index(l, 0)] = math.sqrt(2 * l + 1) * spherical_in(l, beta) / spherical_in(0, beta)
        errs.append(np.abs(c - want).max())
    assert errs[0] > 1e3 * errs[1] > 1e6 * errs[2] and errs[2] < 1e-9
    st = eq.steady_state(make_grid(((0, 1),) * 3, (1, 1, 1), ("periodic",) * 3))
    assert eq.moments(st)["polar"][2] == pytest.approx(1 / math.tanh(beta) - 1 / beta, rel=1e-9)
    assert eq.moments(st)["mass"] == pytest.approx(1.0, rel=1e-13)


def test_homogeneous_relaxation_and_rotation_by_a_constant_torque():
    """Uniform in space: c_lm(t) = exp(-l(l+1) D_R t) c_lm(0) (exact propagator of the operator, 1e-13); explicit
    Euler gives (1 - dt D_R l(l+1))^n c_lm(0) exactly (1e-13). A constant torque T z_hat rotates every pair
    (c_lm, c_l,-m) by the angle m mu_R T t; a torque along x rotates the polarisation about x (pdot = mu_R T x p)."""
    L, t = 3, 0.7
    grid = make_grid(((0, 1),) * 3, (1, 1, 1), ("periodic",) * 3)
    c0 = np.random.default_rng(3).normal(size=(L + 1) ** 2)
    c0[0] = 1.0
    state = make_state(grid, L, c0[:, None, None, None])
    ls = np.array([l for l, _ in modes(L)])
    eq = ABPHarmonic3D(FLUID, L=L, kT=0.9)
    decay = np.exp(-ls * (ls + 1) * eq.D_r * t)
    np.testing.assert_allclose(sla.expm(t * eq.matrix(grid).toarray()) @ c0, decay * c0, atol=1e-13)
    n = 40
    out = eq.evolve(state, t_range=t, dt=t / n)
    np.testing.assert_allclose(out.data.ravel(), (1 - t / n * eq.D_r * ls * (ls + 1)) ** n * c0, atol=1e-13)
    assert np.abs(out.data.ravel() - decay * c0).max() > 1e-3  # the Euler error is visible: the check is sharp

    tz = 1.7
    rot = ABPHarmonic3D(FLUID, L=L, kT=0.9, fields=_fields(torque=(0.0, 0.0, tz)))
    got = sla.expm(t * rot.matrix(grid).toarray()) @ c0
    want = decay * c0
    for l, m in modes(L):
        if m > 0:
            a, b = want[mode_index(l, m)], want[mode_index(l, -m)]
            ang = m * FLUID.mu_r * tz * t
            want_a, want_b = a * math.cos(ang) - b * math.sin(ang), a * math.sin(ang) + b * math.cos(ang)
            assert got[mode_index(l, m)] == pytest.approx(want_a, abs=1e-13)
            assert got[mode_index(l, -m)] == pytest.approx(want_b, abs=1e-13)
    tx = -0.9
    rot = ABPHarmonic3D(FLUID, L=L, kT=0.9, fields=_fields(torque=(tx, 0.0, 0.0)))
    got = sla.expm(t * rot.matrix(grid).toarray()) @ c0
    p0 = c0[[mode_index(1, 1), mode_index(1, -1), mode_index(1, 0)]]  # (x, y, z) components of the polarisation
    ang = FLUID.mu_r * tx * t
    r_x = np.array([[1, 0, 0], [0, math.cos(ang), -math.sin(ang)], [0, math.sin(ang), math.cos(ang)]])
    want = math.exp(-2 * eq.D_r * t) * r_x @ p0
    np.testing.assert_allclose(got[[mode_index(1, 1), mode_index(1, -1), mode_index(1, 0)]], want, atol=1e-13)


# ---------------------------------------------------------------------------------------------- operator
@pytest.mark.filterwarnings("ignore:cell Peclet")
@pytest.mark.parametrize("scheme", ["upwind", "central"])
@pytest.mark.parametrize("boundaries", [("wall",) * 3, COLUMN, ("periodic", "wall", "periodic")])
def test_compiled_rhs_equals_sparse_reference_and_conserves_mass(scheme, boundaries, rng):
    grid = make_grid(((-3, 3), (-2, 2), (0, 4)), (6, 5, 7), boundaries)
    k = 0.0 if "periodic" in boundaries else 0.7
    eq = ABPHarmonic3D(FLUID, L=3, kT=0.8, v0=1.3, scheme=scheme,
                       fields=_fields(trap_stiffness=k, weight=0.4, force=(0.2, -0.1, 0.3), T0=1.1, torque=(0.3, -0.2, 0.5)))
    state = make_state(grid, 3, rng.uniform(-1, 1, size=(16,) + grid.shape))
    ref = eq.evolution_rate(state).data
    rhs = eq.make_evolution_rate(state, backend=None)(state.data, 0.0)
    np.testing.assert_allclose(rhs, ref, atol=1e-12 * np.abs(ref).max())
    assert abs(rhs[0].sum()) < 1e-13 * np.abs(rhs[0]).sum()  # d(mass)/dt = 0: only c_00 carries mass


@pytest.mark.filterwarnings("ignore:cell Peclet", "ignore:grid spacing")
@pytest.mark.parametrize("scheme", ["upwind", "central"])
@pytest.mark.parametrize("L", [2, 4])
@pytest.mark.parametrize("boundaries", [("wall",) * 3, ("periodic", "wall", "periodic")])
def test_both_kernels_equal_the_sparse_operator_and_each_other_bitwise(L, scheme, boundaries, rng):
    """The serial and the threaded kernel (any x-chunking) against the sparse operator ``matrix(grid) @ c`` and
    the upwinded advection part against ``_advection_matrix``, to 1e-12 of the largest rate, with a trap (walls)
    or a constant force (periodic axes), bottom heaviness and a constant torque; the threaded kernel gives the
    serial kernel's bits with 1 and 2 numba threads and for any split of the slabs between chunks (the first
    face of a chunk is computed by the same loop as every other)."""
    import numba

    from smolu.models import harmonic3d as h3

    grid = make_grid(((-3, 3), (-2, 2.5), (0, 4)), (7, 6, 5), boundaries)
    force = dict(force=(0.2, -0.1, 0.3)) if "periodic" in boundaries else dict(trap_stiffness=0.7)
    eq = ABPHarmonic3D(FLUID, L=L, kT=0.8, v0=1.3, scheme=scheme,
                       fields=_fields(weight=0.4, T0=1.1, torque=(0.3, -0.2, 0.5), **force))
    n = (L + 1) ** 2
    state = make_state(grid, L, rng.uniform(-1, 1, size=(n,) + grid.shape))
    c = state.data
    for part, mat in (("full", eq.matrix(grid)), ("advection", eq._advection_matrix(grid))):
        ref = (mat @ c.ravel()).reshape(c.shape)
        args = eq._kernel_args(grid, part)
        serial = np.empty_like(c)
        h3._rhs_serial(c, *args, serial)
        assert np.abs(serial - ref).max() <= 1e-12 * np.abs(ref).max(), part
        old = numba.get_num_threads()
        try:
            for threads in sorted({1, min(2, numba.config.NUMBA_NUM_THREADS)}):
                numba.set_num_threads(threads)
                for nch in (1, 2, 3, 4, 7, threads):  # 7: one slab per chunk
                    par = np.full_like(c, np.nan)
                    h3._rhs_parallel(c, *args, par, nch)
                    assert np.array_equal(par, serial), (part, threads, nch)
        finally:
            numba.set_num_threads(old)
        for cuts in ([0, 3, 7], [0, 1, 2, 6, 7]):  # chunks as threads would take them
            split = np.full_like(c, np.nan)
            for i0, i1 in zip(cuts[:-1], cuts[1:]):
                h3._chunk(c, i0, i1, *args, split)
            assert np.array_equal(split, serial), (part, cuts)


def test_kernels_called_from_jitted_code_give_the_same_bits(rng):
    """py-pde's numba backend jits the right-hand side closure: there ``_rhs_serial`` (a Python function calling
    ``_chunk``) runs through its numba overload and ``_rhs_parallel`` as a callee; both give the serial bits."""
    import numba

    from smolu.models import harmonic3d as h3

    grid = make_grid(((-3, 3), (-2, 2.5), (0, 4)), (7, 6, 5))
    eq = ABPHarmonic3D(FLUID, L=2, kT=0.8, v0=1.3, fields=_fields(trap_stiffness=0.7, weight=0.4, T0=1.1,
                                                                     torque=(0.3, -0.2, 0.5)))
    c = make_state(grid, 2, rng.uniform(-1, 1, size=(9,) + grid.shape)).data
    args = eq._kernel_args(grid)
    serial = np.empty_like(c)
    h3._rhs_serial(c, *args, serial)

    @numba.njit
    def threaded(c, args, out, nch):
        h3._rhs_parallel(c, *args, out, nch)

    @numba.njit
    def one(c, args, out):
        h3._rhs_serial(c, *args, out)

    for nch in (1, 2, 3):
        out = np.full_like(c, np.nan)
        threaded(c, args, out, nch)
        assert np.array_equal(out, serial), nch
    out = np.full_like(c, np.nan)
    one(c, args, out)
    assert np.array_equal(out, serial)


def test_mass_conserved_over_many_steps(rng):
    grid = make_grid(((-3, 3), (-3, 3), (0, 5)), (8, 8, 10))
    eq = ABPHarmonic3D(FLUID, L=2, kT=1.0, v0=1.0,
                       fields=_fields(trap_stiffness=0.5, trap_centre=(0, 0, 2.5), weight=0.5, T0=1.5, torque=(0.2, 0.0, 0.4)))
    d = np.zeros((9,) + grid.shape)
    d[0] = rng.uniform(0.5, 1.0, size=grid.shape)
    d[1:] = 0.05 * rng.normal(size=(8,) + grid.shape)
    state = make_state(grid, 2, d)
    m0 = eq.moments(state)["mass"]
    dt = 0.9 * eq.stable_dt(grid)
    out = eq.evolve(state, t_range=3000 * dt, dt=dt)
    assert abs(eq.moments(out)["mass"] - m0) < 1e-12 * m0


@pytest.mark.filterwarnings("ignore:grid spacing", "ignore:cell Peclet")  # a deliberately coarse 3x3x4 grid
@pytest.mark.parametrize("scheme", ["upwind", "central"])
def test_stable_dt_bounds_the_spectrum(scheme):
    """Every eigenvalue mu of the full operator satisfies |1 + dt mu| <= 1 at dt = stable_dt (explicit Euler is
    stable), and the bound is not more than 4x conservative (some mode is unstable at 4 stable_dt)."""
    cases = [dict(v0=1.0, fields=_fields(trap_stiffness=0.5)),
             dict(v0=2.0, fields=_fields(trap_stiffness=1.0, T0=5.0, torque=(1.0, 0.5, 0.0)))]
    for kw in cases:
        eq = ABPHarmonic3D(FLUID, L=2, kT=1.0, scheme=scheme, **kw)
        grid = make_grid(((-2, 2),) * 3, (3, 3, 4))
        mu = np.linalg.eigvals(eq.matrix(grid).toarray())
        dt = eq.stable_dt(grid)
        assert np.abs(1 + dt * mu).max() <= 1 + 1e-12
        assert np.abs(1 + 4 * dt * mu).max() > 1


def test_iterative_steady_state_equals_direct():
    """GMRES with the exact diffusion+angular inverse as preconditioner and LU with a pinned cell give the same
    null vector (1e-9 of its maximum); the residual of the operator is at round-off."""
    eq = ABPHarmonic3D(FLUID, L=2, kT=1.0, v0=1.5, scheme="upwind",
                       fields=_fields(trap_stiffness=1.0, T0=1.0, torque=(0.0, 0.3, 0.0)))
    grid = make_grid(((-4, 4),) * 3, (8, 8, 8))
    a = eq.steady_state(grid, method="direct")
    b = eq.steady_state(grid, method="iterative", tol=1e-12)
    assert np.abs(a.data - b.data).max() < 1e-9 * np.abs(a.data).max()
    assert eq.moments(b)["mass"] == pytest.approx(1.0, rel=1e-12)
    assert np.abs(eq.evolution_rate(b).data).max() < 1e-9 * np.abs(b.data).max()


def test_imex_matches_fine_explicit_steps():
    """IMEX Euler (diffusion and the whole angular operator implicit, upwind advection explicit) at 4x the
    explicit bound: first order in dt against fine explicit steps (error ratio 1.89 on halving dt; the
    first-order extrapolation leaves 11 % of the dt/2 error), mass conserved to round-off."""
    grid = make_grid(((-4, 4),) * 3, (16, 16, 16))
    eq = ABPHarmonic3D(FLUID, L=2, kT=1.0, v0=0.5, fields=_fields(trap_stiffness=0.25, T0=1.0, torque=(0.0, 0.0, 0.8)))
    x, y, z = np.meshgrid(*grid.axes_coords, indexing="ij")
    st = _isotropic(grid, 2, np.exp(-(x**2 + y**2 + z**2)))
    ref = eq.evolve(st, t_range=1.0, dt=0.2 * eq.stable_dt(grid)).data
    dt = 4 * eq.stable_dt(grid)
    assert dt < eq.advection_dt(grid)
    outs = []
    for step in (dt, dt / 2):
        out = eq.evolve_imex(st, t_range=1.0, dt=step)
        assert eq.moments(out)["mass"] == pytest.approx(eq.moments(st)["mass"], rel=1e-12)
        outs.append(out.data)
    errs = [np.abs(o - ref).max() for o in outs]
    assert 1.6 < errs[0] / errs[1] < 2.4
    # both converge to the same semi-discrete solution: the first-order extrapolation removes most of the error
    assert np.abs(2 * outs[1] - outs[0] - ref).max() < 0.2 * errs[1]
    with pytest.raises(ValueError, match="advective stability bound"):
        eq.evolve_imex(st, t_range=1.0, dt=2 * eq.advection_dt(grid))


def test_order_fields_of_a_product_state():
    """c = rho(R) exp(beta p.n)/Z: P = rho L(beta) n, Q = rho (1 - 3 L(beta)/beta)(n n - I/3) (L = coth - 1/x)
    exactly at any L >= 2 (P, Q only see l <= 2); L = 1 has no nematic order."""
    beta, n = 1.7, np.array([1.0, -2.0, 2.0]) / 3.0
    grid = make_grid(((-1, 1),) * 3, (3, 4, 5))
    x = np.meshgrid(*grid.axes_coords, indexing="ij")[0]
    rho = 1.0 + 0.5 * x
    lang = 1 / math.tanh(beta) - 1 / beta
    for L in (1, 2, 4):
        f = project_orientation(L, lambda p: np.exp(beta * np.tensordot(n, p, axes=1)))
        f /= f[0] * math.sqrt(4 * math.pi)
        eq = ABPHarmonic3D(FLUID, L=L, kT=1.0)
        o = {k: v.data for k, v in eq.order_fields(make_state(grid, L, f[:, None, None, None] * rho[None])).items()}
        o["rho"] = o["density"]
        np.testing.assert_allclose(o["rho"], rho, rtol=1e-13)
        np.testing.assert_allclose(o["polarisation"], lang * n[:, None, None, None] * rho[None], atol=1e-13)
        want_q = (1 - 3 * lang / beta) * (np.outer(n, n) - np.eye(3) / 3) if L > 1 else np.zeros((3, 3))
        np.testing.assert_allclose(o["nematic"], want_q[:, :, None, None, None] * rho, atol=1e-13)


def test_orientation_density_reproduces_band_limited_functions():
    """A polynomial of degree 2 in p is exactly representable at L = 2: projected and evaluated back at random
    directions it is reproduced to round-off."""
    f = lambda p: 1.0 + 0.3 * p[0] * p[2] - 0.2 * p[1] + 0.1 * p[2] ** 2  # noqa: E731
    grid = make_grid(((0, 1),) * 3, (2, 1, 1), ("wall", "periodic", "periodic"))
    eq = ABPHarmonic3D(FLUID, L=2, kT=1.0)
    coef = project_orientation(2, f)
    state = make_state(grid, 2, coef[:, None, None, None] * np.array([1.0, 2.0])[None, :, None, None])
    rng = np.random.default_rng(5)
    th, ph = np.arccos(rng.uniform(-1, 1, 7)), rng.uniform(0, 2 * np.pi, 7)
    p = np.array([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)])
    got = eq.orientation_density(state, th, ph)
    assert got.shape == (7, 2, 1, 1)
    np.testing.assert_allclose(got[:, 1, 0, 0], 2 * f(p), rtol=1e-13)


# ---------------------------------------------------------------------------------------------- free ABP
def _euler_msd(n, dt, v0, d_t, d_r):
    """MSD after n explicit-Euler steps of the exact moment ODEs d<r^2>/dt = 6 D_T + 2 v0 <r.p>,
    d<r.p>/dt = v0 - 2 D_R <r.p> (the central scheme satisfies them exactly away from the walls)."""
    s = m2 = 0.0
    for _ in range(n):
        m2 += dt * (6 * d_t + 2 * v0 * s)
        s += dt * (v0 - 2 * d_r * s)
    return m2


def _msd(L, n, scheme, v0, t, half=14.0, dt_from_L=None):
    eq = ABPHarmonic3D(FLUID, L=L, kT=1.0, v0=v0, scheme=scheme)
    grid = make_grid(((-half, half),) * 3, (n,) * 3)
    x, y, z = np.meshgrid(*grid.axes_coords, indexing="ij")
    st = _isotropic(grid, L, np.exp(-(x**2 + y**2 + z**2) / (2 * 0.6**2)))
    ref = eq if dt_from_L is None else ABPHarmonic3D(FLUID, L=dt_from_L, kT=1.0, v0=v0, scheme=scheme)
    dt = 0.5 * ref.stable_dt(grid)
    steps = int(np.ceil(t / dt - 1e-9))
    out = eq.evolve(st, t_range=t, dt=dt)
    return eq.moments(out)["r2"] - eq.moments(st)["r2"], steps, t / steps


def test_free_abp_mean_square_displacement():
    """Only l <= 1 couple to <r^2>: with the central scheme the MSD of L = 1 and L = 3 agree and equal the
    explicit-Euler solution of the exact moment ODEs, to 1e-9 (measured 4e-11 and 1.1e-10, 1.6e-10: the mass that
    reaches the walls 7.5 sigma away; 250x more with the walls at 6.5 sigma), which is msd_free(t, 3) up to its
    O(dt) error (measured 6.4e-4 for 52 steps). Upwinding adds numerical diffusion: the error is
    first order in h (21 % -> 10.5 % on halving h)."""
    v0, t = 1.5, 1.0
    d_t, d_r = FLUID.mu_t, FLUID.mu_r
    want = msd_free(t, 3, d_t, d_r, v0)
    m1, steps, dt = _msd(1, 38, "central", v0, t, dt_from_L=3)
    m3, _, _ = _msd(3, 38, "central", v0, t, dt_from_L=3)
    assert m3 == pytest.approx(m1, rel=1e-9)
    euler = _euler_msd(steps, dt, v0, d_t, d_r)
    assert m1 == pytest.approx(euler, rel=1e-9)  # the whole error is the time step's ...
    assert abs(euler / want - 1) < 2e-3  # ... and it is small
    errs = [abs(_msd(1, n, "upwind", v0, t, half=9.0)[0] / want - 1) for n in (24, 48)]
    assert 1.8 < errs[0] / errs[1] < 2.2


# ---------------------------------------------------------------------------------------------- trap
def _trap_l1(d_t, d_r, v0, kappa):
    """The closed hierarchy of particles.exact.trap_moments (d = 3) with <(r.p)^2> replaced by <r^2>/3,
    which is what an L = 1 truncation does (no l = 2 coefficients): returns <x^4> = <r^4>/5."""
    gamma = kappa + 2 * d_r
    s1 = v0 / gamma
    r2 = (3 * d_t + v0 * s1) / kappa
    s2 = r2 / 3
    r2s = (v0 * r2 + 2 * v0 * s2 + 10 * d_t * s1) / (3 * kappa + 2 * d_r)
    return ((5 * d_t * r2 + v0 * r2s) / kappa) / 5


def _trap(L, n, half, v0, k, kT=1.0):
    eq = ABPHarmonic3D(FLUID, L=L, kT=kT, v0=v0, scheme="central", fields=_fields(trap_stiffness=k))
    grid = make_grid(((-half, half),) * 3, (n,) * 3)
    st = eq.steady_state(grid)
    return eq.moments(st), grid.discretization[0]


@pytest.mark.filterwarnings("ignore:cell Peclet")  # the cell Peclet number exceeds 1 only near the walls
def test_trap_moments_against_the_closed_hierarchy():
    """Active trapped ABP (v0 = 4, kappa = 1, D_T = 4/3, D_R = 1, excess kurtosis -0.27), central scheme, walls
    6 sigma away:

    * 24^3 cells: <r.p> = v0/(kappa + 2 D_R) and <x^2> = exact - h^2/4 (the face-centred trap force shifts the
      discrete second moment by exactly h^2/4; first moments obey the continuum identities), to 1e-7 (measured
      <= 1.8e-8 and 1.4e-8: the mass in the wall cells). On 16^3 the central scheme oscillates at the walls (cell
      Peclet 5; -7e-6 of the mass there), which is why these identities are checked on 24^3 only.
    * <x^4> converges as h^2 (error ratio 2.11 for an h ratio of 1.5) towards exact.trap_moments (L = 2).
    * The truncation: x4(L=2) - x4(L=1) on the same grid = exact - (hierarchy with <(r.p)^2> = <r^2>/3), to 1e-3
      (measured 1.1e-5): L = 1 misses 4.3 % of <x^4>, L = 2 is exact."""
    v0, k = 4.0, 0.75
    d_t, d_r, kappa = FLUID.mu_t, FLUID.mu_r, FLUID.mu_t * k
    want = trap_moments(3, d_t, d_r, v0, kappa)
    half = 6 * math.sqrt(want["x2"])
    (m16, _), (m24, h24), (l1_24, _) = _trap(2, 16, half, v0, k), _trap(2, 24, half, v0, k), _trap(1, 24, half, v0, k)
    for mo in (m24, l1_24):
        assert mo["mass"] == pytest.approx(1.0, rel=1e-12)
        assert mo["r_dot_p"] == pytest.approx(want["r_dot_p"], rel=1e-7)
        assert mo["x2"] + h24**2 / 4 == pytest.approx(want["x2"], rel=1e-7)
    e16, e24 = m16["x4"] - want["x4"], m24["x4"] - want["x4"]
    assert 1.9 < e16 / e24 < 2.4  # (h16/h24)^2 = 2.25
    l1 = _trap_l1(d_t, d_r, v0, kappa)
    assert want["x4"] / l1 - 1 > 0.04
    assert m24["x4"] - l1_24["x4"] == pytest.approx(want["x4"] - l1, rel=1e-3)


def _extrapolate(h, values):
    """Value at h = 0 of ``a + b h^2 + c h^4`` through three (h, value) pairs (central scheme: even powers)."""
    h = np.asarray(h, float)
    return float(np.linalg.solve(np.stack([np.ones(3), h**2, h**4], axis=1), np.asarray(values, float))[0])


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:cell Peclet")
def test_trap_converged_and_against_the_reduced_solver():
    """24^3, 32^3, 40^3 cells, extrapolated in h^2 and h^4: <x^4> at L = 2 and 3 equals exact.trap_moments to 1e-6
    (measured 1.2e-7, 5e-8), and at L = 1 the truncated hierarchy (<(r.p)^2> = <r^2>/3, 4.3 % lower) to 1e-6.
    The mean distance <|R|> is not closed in the hierarchy: it converges spectrally in L to the reduced
    (r, R_hat.p) solver smolu.models.trap3d.ABPTrap3D (its own Richardson limit, converged to 3e-7): measured
    relative errors 8.2e-3, 1.7e-4, 3.1e-6 at L = 1, 2, 3."""
    v0, k = 4.0, 0.75
    d_t, d_r, kappa = FLUID.mu_t, FLUID.mu_r, FLUID.mu_t * k
    want = trap_moments(3, d_t, d_r, v0, kappa)
    half = 6 * math.sqrt(want["x2"])
    ref = ABPTrap3D(FLUID, kT=1.0, v0=v0, fields=F.HarmonicTraps(k))
    r_ref = []
    for shape in ((80, 24), (160, 48)):
        f = ref.steady_state(make_trap_grid(half, shape))
        r, _ = np.meshgrid(*f.grid.axes_coords, indexing="ij")
        r_ref.append(float((f.data * r).sum() / f.data.sum()))
    r_ref = (4 * r_ref[1] - r_ref[0]) / 3
    r_err = []
    for L in (1, 2, 3):
        runs = [_trap(L, n, half, v0, k) for n in (24, 32, 40)]
        h = [hh for _, hh in runs]
        x4 = _extrapolate(h, [mo["x4"] for mo, _ in runs])
        target = _trap_l1(d_t, d_r, v0, kappa) if L == 1 else want["x4"]
        assert x4 == pytest.approx(target, rel=1e-6)
        r_err.append(abs(_extrapolate(h, [mo["r"] for mo, _ in runs]) / r_ref - 1))
    assert r_err[0] > 20 * r_err[1] > 400 * r_err[2]
    assert r_err[2] < 2e-5


# ---------------------------------------------------------------------------------------------- sedimentation
def _decay_rate(n_modes, d_t, d_r, v0, v_s):
    """Tail rate q of the L-truncated problem: D_T q^2 - q v_s = D_R eps_0(q v0/D_R) with the (L+1)-mode Legendre
    Galerkin eigenvalue (the m = 0 block of A_z is that matrix)."""
    return brentq(lambda q: d_t * q * q - q * v_s - d_r * angular_ground_eigenvalue(q * v0 / d_r, 3, n_modes=n_modes),
                  1e-9, v_s / d_t, xtol=1e-15)


def _tail(eq, grid, lam):
    o = {k: v.data for k, v in eq.order_fields(eq.steady_state(grid)).items()}
    o["rho"] = o["density"]
    rho, pz = o["rho"][0, 0], o["polarisation"][2, 0, 0]
    z = grid.axes_coords[2]
    sel = (z > 3 * lam) & (z < 7 * lam)
    return -1 / np.polyfit(z[sel], np.log(rho[sel]), 1)[0], float((pz / rho)[sel].mean())


def test_sedimentation_tail_against_exact():
    """Gravity above a hard wall, no bottom heaviness: the tail decay length (Richardson over nz = 120, 240) equals
    the L-truncated prediction to 1e-4 (measured 9e-6 .. 3e-5); the truncated prediction converges spectrally to
    exact.sedimentation_decay(3, ...) (6.5e-3, 2.3e-5, 2.5e-8 at L = 1, 2, 3); tail <p_z> within 1e-3."""
    v0, w = 2.0, 0.75
    d_t, d_r, v_s = FLUID.mu_t, FLUID.mu_r, FLUID.mu_t * w
    exact = sedimentation_decay(3, d_t, d_r, v0, v_s)
    lam = exact.decay_length
    trunc = []
    for L in (1, 2, 3):
        lam_l = 1 / _decay_rate(L + 1, d_t, d_r, v0, v_s)
        trunc.append(abs(lam_l / lam - 1))
        eq = ABPHarmonic3D(FLUID, L=L, kT=1.0, v0=v0, scheme="central", fields=_fields(weight=w))
        (d1, _), (d2, pol) = (_tail(eq, _column(12 * lam, nz), lam) for nz in (120, 240))
        assert (4 * d2 - d1) / 3 == pytest.approx(lam_l, rel=1e-4)
        if L == 3:
            assert pol == pytest.approx(exact.polar_order, rel=1e-3)
    assert trunc[0] > 5e-3 and trunc[0] > 100 * trunc[1] > 1e4 * trunc[2]


@pytest.mark.parametrize("T0", [0.0, 1.5])
def test_sedimentation_profile_against_the_axisymmetric_solver(T0):
    """Same z cells, same walls: the height profile rho(z) converges spectrally in L to ABPHeight3D's, whose
    u-discretisation error is removed by Richardson over nu = 64, 128 (residual ~1e-7). Measured max relative
    differences (T0 = 1.5): 3.9e-2, 1.3e-3, 2.7e-5, 8e-8 at L = 2, 3, 4, 6; without bottom heaviness 6e-5 .. 2e-8."""
    v0, w, height, nz = 2.0, 0.75, 20.0, 100
    ref = ABPHeight3D(FLUID, kT=1.0, v0=v0, fields=F.Gravity(w) + F.BottomHeavy(T0) if T0 else F.Gravity(w))
    prof = [ABPHeight3D.profiles(ref.steady_state(make_height_grid((0, height), (nz, nu))))[0] for nu in (64, 128)]
    want = (4 * prof[1] - prof[0]) / 3
    errs = []
    for L in (2, 3, 4, 6):
        eq = ABPHarmonic3D(FLUID, L=L, kT=1.0, v0=v0, scheme="central", fields=_fields(weight=w, T0=T0))
        rho = eq.order_fields(eq.steady_state(_column(height, nz)))["density"].data[0, 0]
        errs.append(np.abs(rho / want - 1).max())
    assert errs[0] > errs[1] > errs[2] > errs[3]
    assert errs[3] < 1e-6
    if T0:
        assert errs[0] > 1e-2  # L = 2 visibly misses the bottom-heavy orientation distribution


# ---------------------------------------------------------------------------------------------- input
def test_bad_input():
    grid = make_grid(((-3, 3),) * 3, (6, 6, 6))
    eq = ABPHarmonic3D(FLUID, L=2, kT=1.0, v0=1.0, fields=_fields(trap_stiffness=1.0))
    state = _isotropic(grid, 2, np.ones(grid.shape))
    with pytest.raises(ValueError, match="L \\(truncation order\\) must be an integer >= 1"):
        ABPHarmonic3D(FLUID, L=0, kT=1.0)
    with pytest.raises(ValueError, match="L \\(truncation order\\)"):
        ABPHarmonic3D(FLUID, L=1.5, kT=1.0)
    with pytest.raises(ValueError, match="kT must be a positive"):
        ABPHarmonic3D(FLUID, L=2, kT=0.0)
    with pytest.raises(ValueError, match="scheme must be"):
        ABPHarmonic3D(FLUID, L=2, kT=1.0, scheme="weno")
    with pytest.raises(ValueError, match="stiffness must be a positive"):
        ABPHarmonic3D(FLUID, L=2, kT=1.0, fields=_fields(trap_stiffness=-1.0))
    with pytest.raises(ValueError, match="torque must have shape"):
        ABPHarmonic3D(FLUID, L=2, kT=1.0, fields=_fields(torque=(1.0, 0.0)))
    with pytest.raises(ValueError, match="boundaries must each be one of"):
        make_grid(((0, 1),) * 3, (4, 4, 4), ("wall", "reflecting", "wall"))
    with pytest.raises(ValueError, match="shape entries must be"):
        make_grid(((0, 1),) * 3, (4, 1, 4))
    with pytest.raises(ValueError, match="needs no-flux walls"):
        eq.stable_dt(make_grid(((0, 1),) * 3, (4, 4, 4), ("periodic", "wall", "wall")))
    with pytest.raises(ValueError, match="exceeds the explicit stability bound stable_dt"):
        eq.evolve(state, t_range=1.0, dt=2 * eq.stable_dt(grid))
    bad = state.copy()
    bad.data[0, 0, 0, 0] = -1.0
    with pytest.raises(ValueError, match="must be non-negative"):
        eq.evolve(bad, t_range=1.0, dt=eq.stable_dt(grid))
    bad.data[3, 0, 0, 0] = np.nan
    with pytest.raises(ValueError, match="must be finite"):
        eq.evolve(bad, t_range=1.0, dt=eq.stable_dt(grid))
    with pytest.raises(ValueError, match="FieldCollection of \\(L\\+1\\)\\^2 = 9"):
        eq.evolve(_isotropic(grid, 3, np.ones(grid.shape)), t_range=1.0, dt=eq.stable_dt(grid))
    with pytest.raises(ValueError, match="FieldCollection"):
        eq.make_evolution_rate(pde.ScalarField(grid, 1.0))
    with pytest.raises(ValueError, match="method must be"):
        eq.steady_state(grid, method="lu")
    with pytest.raises(ValueError, match="data must have shape"):
        make_state(grid, 2, np.zeros((4,) + grid.shape))


def test_under_resolved_grids_warn():
    eq = ABPHarmonic3D(FLUID, L=2, kT=1.0, v0=0.5)  # persistence length v0/D_R = 0.5, sqrt(D_T/D_R) = 1.15
    with pytest.warns(UserWarning, match="does not resolve the persistence length"):
        eq.stable_dt(make_grid(((-5, 5),) * 3, (4, 4, 4)))
    central = ABPHarmonic3D(FLUID, L=2, kT=0.1, v0=3.0, scheme="central")
    with pytest.warns(UserWarning, match="cell Peclet number"):
        central.stable_dt(make_grid(((-5, 5),) * 3, (40, 4, 4)))
