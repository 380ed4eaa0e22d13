"""The geometry protocol, checked on every registered geometry and on a toy wall defined here.

The toy (spheres above a no-slip plane with the leading wall corrections of the one-body mobility and no pair
coupling) is one class of a few dozen lines: a new geometry plugs in by subclassing :class:`particles.Geometry`,
and every check below runs on it. References are independent of the code under test: dense matrices against
the matrix-free actions, central finite differences of ``mobility_matrix`` against the divergences, and the
dense matrices against the compiled kernels.
"""

import numpy as np
import pytest

import particles
from particles import geometry
from particles.modes import SlipModes
from particles.plane import PlaneBoundary


class ToyWall(geometry.Geometry, name="toy_wall", register=False):
    """Spheres above a wall at z = 0, self mobilities only: ``mu^TT = mu_T diag(1 - 9b/(16z), 1 - 9b/(16z),
    1 - 9b/(8z))`` (Lorentz/Faxen leading order), ``mu^RR = mu_R (1 - b^3/(8 z^3)) I``, no pair terms."""

    def _t(self, z):
        b = self.radius
        return self.mu_t * np.stack([1 - 9 * b / (16 * z), 1 - 9 * b / (16 * z), 1 - 9 * b / (8 * z)], -1)

    def self_mobility(self, positions):
        z = np.asarray(positions, float)[:, 2]
        out = np.zeros((len(z), 6, 6))
        out[:, np.arange(3), np.arange(3)] = self._t(z)
        out[:, np.arange(3, 6), np.arange(3, 6)] = (self.mu_r * (1 - self.radius**3 / (8 * z**3)))[:, None]
        return out

    def mobility_matrix(self, positions):
        s = self.self_mobility(positions)
        n = len(s)
        out = np.zeros((6 * n, 6 * n))
        for i in range(n):
            for a, blk in ((0, slice(0, 3)), (3 * n, slice(3, 6))):
                out[a + 3 * i:a + 3 * i + 3, a + 3 * i:a + 3 * i + 3] = s[i, blk, blk]
        return out

    def _dt(self, z):  # d mu^TT / dz, diagonal (N, 3)
        b = self.radius
        return self.mu_t * np.stack([9 * b / (16 * z**2), 9 * b / (16 * z**2), 9 * b / (8 * z**2)], -1)

    def mobility_divergence(self, positions):
        pos = np.asarray(positions, float)
        out = np.zeros(6 * len(pos))
        out[2:3 * len(pos):3] = self._dt(pos[:, 2])[:, 2]  # sum_b d mu_{ab}/dR_b = d mu_zz/dz only
        return out

    def inplane_divergence(self, positions, normal):
        pos = np.asarray(positions, float)
        t = self.inplane(normal).tangents  # (2, 3)
        d = self._dt(pos[:, 2])  # (N, 3)
        # sum_k (t_k . grad)(mu t_k) = sum_k t_kz (mu' t_k), projected on the plane
        v = sum(t[k, 2] * d * t[k] for k in range(2))
        out = np.zeros(6 * len(pos))
        out[:3 * len(pos)] = (v @ t.T @ t).ravel()
        return out


B, ETA = 1.3, 0.7
#: parameters beyond radius and viscosity that a registered geometry needs
EXTRA = {"interface": dict(viscosity_ratio=0.7), "periodic": dict(box=(13 * B, 14 * B, 15 * B), tol=1e-12)}
GEOMETRIES = [geometry.get(name)(radius=B, viscosity=ETA, **EXTRA.get(name, {})) for name in geometry.names()] + [
    ToyWall(B, ETA)]
IDS = geometry.names() + ["toy_wall"]
NORMALS = [(0.0, 0.0, 1.0), (0.3, -0.2, 1.0)]


def _configuration(rng, n=5, min_gap=2.2):
    """n non-overlapping spheres (centre distances > min_gap b), heights in [2.5 b, 5 b] above z = 0."""
    pos = []
    while len(pos) < n:
        x = rng.uniform([-4 * B, -4 * B, 2.5 * B], [4 * B, 4 * B, 5 * B])
        if all(np.linalg.norm(x - p) > min_gap * B for p in pos):
            pos.append(x)
    return np.array(pos)


def _planar(rng, normal, n=5, min_gap=2.2):
    """n spheres in the plane through (0, 0, 3.5 b) with the given normal, in-plane gaps > min_gap b."""
    t = geometry.InPlane(GEOMETRIES[0], normal).tangents
    pos = []
    while len(pos) < n:
        s = rng.uniform(-3.5 * B, 3.5 * B, 2)
        x = np.array([0.0, 0.0, 3.5 * B]) + s @ t
        if all(np.linalg.norm(x - p) > min_gap * B for p in pos):
            pos.append(x)
    return np.array(pos)


def _fd_divergence(matrix, pos, directions, columns, h=1e-5 * B):
    """``sum_{j, k} d matrix[:, columns(j, k)] / d (R_j . directions[k])``, central differences (error
    O(h^2 M''') ~ 1e-10 relative, round-off O(eps M/h) ~ 1e-11)."""
    out = 0.0
    for j in range(len(pos)):
        for k, e in enumerate(directions):
            plus, minus = pos.copy(), pos.copy()
            plus[j] += h * e
            minus[j] -= h * e
            out = out + (matrix(plus)[:, columns(j, k)] - matrix(minus)[:, columns(j, k)]) / (2 * h)
    return out


def _parallel_only(geom, normal):
    """A plane boundary has monolayers parallel to it only: a tilted plane is refused (checked here) and skipped."""
    if isinstance(geom, PlaneBoundary) and normal != (0.0, 0.0, 1.0):
        with pytest.raises(ValueError, match="parallel to the boundary"):
            geom.inplane(normal).divergence(_planar(np.random.default_rng(0), normal))
        return True
    return False


# ----------------------------------------------------------------------------------------------- registry
def test_registry_lists_and_returns_geometries():
    assert "unbounded" in geometry.names()
    assert geometry.get("unbounded") is particles.Unbounded
    assert isinstance(particles.Unbounded(1.0, 1.0), particles.Geometry)
    with pytest.raises(ValueError, match="unbounded"):
        geometry.get("no_such_geometry")
    assert "toy_wall" not in geometry.names()  # register=False keeps the test double out
    assert ToyWall.name == "toy_wall"


def test_subclass_registers_itself_by_name(monkeypatch):
    monkeypatch.setattr(geometry, "_REGISTRY", dict(geometry._REGISTRY))

    class Registered(ToyWall, name="registered_toy"):
        pass

    assert geometry.get("registered_toy") is Registered
    assert "registered_toy" in geometry.names()
    with pytest.raises(ValueError, match="already taken"):
        type("Other", (ToyWall,), {}, name="registered_toy")


def test_geometry_is_abstract_and_validates():
    with pytest.raises(TypeError):
        geometry.Geometry(1.0, 1.0)
    for bad in (0.0, -1.0, np.nan, np.inf):
        with pytest.raises(ValueError, match="radius"):
            ToyWall(bad, 1.0)
        with pytest.raises(ValueError, match="viscosity"):
            ToyWall(1.0, bad)
    with pytest.raises(ValueError, match="normal"):
        ToyWall(1.0, 1.0).inplane((0.0, 0.0, 0.0))


@pytest.mark.parametrize("geom", GEOMETRIES, ids=IDS)
def test_bulk_one_body_mobilities(geom):
    assert np.isclose(geom.mu_t, 1 / (6 * np.pi * ETA * B), rtol=1e-15)  # conventions: mu_T = 1/(6 pi eta b)
    assert np.isclose(geom.mu_r, 1 / (8 * np.pi * ETA * B**3), rtol=1e-15)


# ----------------------------------------------------------------------------------------- dense and actions
@pytest.mark.parametrize("geom", GEOMETRIES, ids=IDS)
def test_mobility_matrix_is_symmetric_positive_definite(geom, rng):
    for _ in range(3):
        m = geom.mobility_matrix(_configuration(rng))
        assert np.allclose(m, m.T, rtol=0, atol=1e-14 * np.abs(m).max())  # reciprocity, round-off
        assert np.linalg.eigvalsh(m).min() > 0


@pytest.mark.parametrize("geom", GEOMETRIES, ids=IDS)
def test_self_mobility_is_the_diagonal_blocks(geom, rng):
    pos = _configuration(rng)
    n = len(pos)
    m = geom.mobility_matrix(pos)
    s = geom.self_mobility(pos)
    assert s.shape == (n, 6, 6)
    for i in range(n):
        rows = [3 * i + a for a in range(3)] + [3 * n + 3 * i + a for a in range(3)]
        assert np.array_equal(s[i], m[np.ix_(rows, rows)])  # the same numbers: exact


@pytest.mark.parametrize("geom", GEOMETRIES, ids=IDS)
def test_matrix_free_actions_equal_the_dense_matrix(geom, rng):
    pos = _configuration(rng)
    n = len(pos)
    f, t = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    want = geom.mobility_matrix(pos) @ np.concatenate([f.ravel(), t.ravel()])
    for V, W in (geom.apply_mobility(pos, forces=f, torques=t), geom.rigid_body_motion(pos, forces=f, torques=t)):
        got = np.concatenate([V.ravel(), W.ravel()])
        if getattr(geom, "tol", None):  # a fast action with a stated accuracy (periodic Ewald): within it
            assert np.abs(got - want).max() <= geom.tol * np.abs(want).max()
        else:
            assert np.allclose(got, want, rtol=1e-12, atol=1e-14 * np.abs(want).max())  # summation order only


# ------------------------------------------------------------------------------------------- divergences
@pytest.mark.parametrize("geom", GEOMETRIES, ids=IDS)
def test_mobility_divergence_equals_finite_differences(geom, rng):
    pos = _configuration(rng)
    n = len(pos)
    fd = _fd_divergence(geom.mobility_matrix, pos, np.eye(3), lambda j, k: 3 * j + k)
    got = geom.mobility_divergence(pos)
    assert got.shape == (6 * n,)
    scale = geom.mu_t / B
    assert np.allclose(got, fd, rtol=0, atol=1e-8 * scale)  # FD error budget (_fd_divergence), 1e-8 mu_T/b
    if isinstance(geom, ToyWall):
        assert np.abs(got).max() > 1e-2 * scale  # the toy's divergence is not zero: the check has teeth


@pytest.mark.parametrize("normal", NORMALS)
@pytest.mark.parametrize("geom", GEOMETRIES, ids=IDS)
def test_inplane_matrix_is_the_restriction(geom, normal, rng):
    if _parallel_only(geom, normal):
        return
    pos = _planar(rng, normal)
    n = len(pos)
    plane = geom.inplane(normal)
    full = geom.mobility_matrix(pos)
    got = plane.matrix(pos)
    if normal == (0.0, 0.0, 1.0):  # (x, y, theta): rows and columns of the 6N matrix
        dofs = [3 * i + a for i in range(n) for a in range(2)] + [3 * n + 3 * i + 2 for i in range(n)]
        assert np.array_equal(got, full[np.ix_(dofs, dofs)])
    else:
        t, nrm = plane.tangents, plane.normal
        assert np.allclose(t @ t.T, np.eye(2), atol=1e-15) and np.allclose(t @ nrm, 0, atol=1e-15)
        assert np.allclose(np.cross(t[0], t[1]), nrm, atol=1e-15)
        i, j = 1, 3
        assert np.allclose(got[2 * i:2 * i + 2, 2 * j:2 * j + 2], t @ full[3 * i:3 * i + 3, 3 * j:3 * j + 3] @ t.T,
                           rtol=1e-13, atol=1e-16)
        assert np.isclose(got[2 * n + i, 2 * j], nrm @ full[3 * n + 3 * i:3 * n + 3 * i + 3, 3 * j:3 * j + 3] @ t[0],
                          rtol=1e-13, atol=1e-16)
    assert np.linalg.eigvalsh(got).min() > 0


@pytest.mark.parametrize("normal", NORMALS)
@pytest.mark.parametrize("geom", GEOMETRIES, ids=IDS)
def test_inplane_divergence_equals_finite_differences(geom, normal, rng):
    if _parallel_only(geom, normal):
        return
    plane = geom.inplane(normal)
    # overlapping pairs included for a pair geometry (the overlap forms have their own divergence)
    pos = _planar(rng, normal, min_gap=1.2)
    n = len(pos)
    fd = _fd_divergence(plane.matrix, pos, plane.tangents, lambda j, k: 2 * j + k)  # (3N,) on (s1, s2, theta)
    got = plane.divergence(pos)
    assert got.shape == (6 * n,)
    restricted = plane.basis(n).T @ got
    scale = geom.mu_t / B
    assert np.allclose(restricted, fd, rtol=0, atol=1e-8 * scale)  # FD error budget, as above
    # nothing out of the plane: the translational rows lie in it, the rotational ones along n
    assert np.allclose(got, plane.basis(n) @ restricted, rtol=0, atol=1e-15 * scale)
    if isinstance(geom, ToyWall) and normal != (0.0, 0.0, 1.0):
        assert np.abs(got).max() > 1e-3 * scale  # a tilted plane sees the wall: non-zero drift


# --------------------------------------------------------------------------------------- compiled kernels
def _with_kernels():
    return [pytest.param(g, id=i, marks=() if g.kernels is not None else pytest.mark.skip("no compiled kernels"))
            for g, i in zip(GEOMETRIES, IDS)]


@pytest.mark.parametrize("geom", _with_kernels())
def test_compiled_inplane_kernels_equal_the_dense_matrices(geom, rng):
    k = geom.kernels
    pos = _planar(rng, (0.0, 0.0, 1.0), n=6, min_gap=1.2)
    pos[:, 2] = 0.0  # the monolayer integrator's plane
    n = len(pos)
    mob, drift = np.empty((3 * n, 3 * n)), np.empty(2 * n)
    k.inplane_mobility(np.ascontiguousarray(pos[:, :2]), k.params, mob, drift)
    plane = geom.inplane()
    assert np.allclose(mob, plane.matrix(pos), rtol=1e-13, atol=1e-15 * geom.mu_t)  # same formulas, round-off
    div = plane.divergence(pos)[:3 * n].reshape(n, 3)[:, :2].ravel()
    assert np.allclose(drift, div, rtol=1e-13, atol=1e-15 * geom.mu_t / B)
    # the two-body velocity: M.(F, T) - self terms + kT div
    kT = 0.8
    fx, fy, tz = rng.normal(size=n), rng.normal(size=n), rng.normal(size=n)
    out = np.empty((n, 3))
    k.inplane_pair_velocity(np.ascontiguousarray(pos[:, :2]), fx, fy, tz, k.params, kT, out)
    gen = np.concatenate([np.stack([fx, fy], 1).ravel(), tz])
    v = plane.matrix(pos) @ gen
    want = np.stack([v[0:2 * n:2] - geom.mu_t * fx + kT * drift[0::2], v[1:2 * n:2] - geom.mu_t * fy + kT * drift[1::2],
                     v[2 * n:] - geom.mu_r * tz], 1)
    assert np.allclose(out, want, rtol=1e-12, atol=1e-14 * geom.mu_t)


@pytest.mark.parametrize("geom", _with_kernels())
def test_compiled_3d_kernels_equal_the_dense_operators(geom, rng):
    k = geom.kernels
    pos = _configuration(rng, n=6, min_gap=1.2)
    n = len(pos)
    mob = np.empty((3 * n, 3 * n))
    k.translational_mobility(pos, k.params, mob)
    assert np.allclose(mob, geom.mobility_matrix(pos)[:3 * n, :3 * n], rtol=1e-13, atol=1e-15 * geom.mu_t)
    # slip pair velocity: propulsion of the 2s and 4a modes of the neighbours (non-overlapping: no cut)
    pos = _configuration(rng, n=6)
    p = np.array([0.3, -0.4, 0.8])
    p /= np.linalg.norm(p)
    out = np.empty((n, 3))
    k.slip_pair_velocity(pos, p, k.params, 0.7, -1.3, out)
    want, _ = geom.apply_propulsion(pos, SlipModes.uniaxial(np.tile(p, (n, 1)), V2s=0.7, V4a=-1.3))
    assert np.allclose(out, want, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("geom", _with_kernels())
def test_compiled_pressure_pair_equals_the_pressure(geom, rng):
    k = geom.kernels
    p = np.array([0.2, 0.5, -0.7])
    modes = SlipModes.uniaxial(p[None], V2s=0.9, V3s=-0.4)
    E, S = modes.full("2s")[0], modes.full("3s")[0]
    f = rng.normal(size=3)
    pts = rng.normal(size=(8, 3)) * 3 * B
    pts = pts[np.linalg.norm(pts, axis=1) > 1.1 * B]
    w = 1.7
    got = np.array([k.pressure_pair(w, x[0], x[1], x[2], x @ x, f[0], f[1], f[2], E, S, k.params) for x in pts])
    origin = np.zeros((1, 3))
    want_f = geom.pressure(pts, origin, forces=f[None])
    want_s = geom.pressure(pts, origin, modes=modes)
    assert np.allclose(got[:, 0], w * want_f, rtol=1e-12, atol=1e-15)
    assert np.allclose(got[:, 1], w * want_s, rtol=1e-12, atol=1e-15)
