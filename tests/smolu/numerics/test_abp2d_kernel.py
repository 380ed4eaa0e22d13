"""The fused ABP2D kernel (smolu.numerics._abp2d_kernel) against the sparse finite-volume operator, for both
schemes, walls and periodic axes, theta velocities with and without position dependence, and pair fields of
both layouts; the same bits with any thread count, from Python and from the parallel (py-pde) entry, and
compiled fresh or loaded from the numba cache. No timings here (bench/bench_abp2d_rhs.py)."""

import json
import os
import subprocess
import sys
import textwrap

import numba
import numpy as np
import pde
import pytest

import particles
import particles.fields as F
from smolu.models.abp2d import ABP2D, make_grid
from smolu.numerics import _abp2d_kernel as K
from smolu.numerics.fv import flux_matrix

FLUID = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
PERIODIC = [(False, False), (True, True), (True, False), (False, True)]


def _model(periodic, scheme, torque="position"):
    fields = F.ConstantForce((0.2, -0.1, 0.0))
    if torque == "position" and not periodic[1]:
        fields = fields + F.SoftWalls(3.0, -1.5, 1.5, axis=1, torque=2.0)  # a torque that depends on y
    elif torque == "uniform":
        fields = fields + F.ConstantTorque((0.0, 0.0, 0.3))  # theta velocities compressed to (1, 1, nt+1)
    if not any(periodic):
        fields = fields + F.HarmonicTraps(0.7)
    return ABP2D(FLUID, kT=0.8, v0=1.3, omega=0.4, fields=fields, scheme=scheme)


def _reference(eq, grid, c, pair):
    """``flux_matrix(...) @ c`` with the face velocities of the parts and the pair fields ``pair``."""
    (_, _, _), h, (px, py), (ax, ay, ex, ey, ut) = eq._data(grid)
    sx, sy, bx, by, bw = pair
    if bw.ndim == 2:
        bx, by, bwf = bx[:, :, None], by[:, :, None], bw[:, :, None]
    else:
        bwf = np.concatenate([bw, bw[:, :, :1]], axis=2)
    ux = sx[:, :, None] * ex[None, None, :] + ax[:, :, None] + bx
    uy = sy[:, :, None] * ey[None, None, :] + ay[:, :, None] + by
    m = flux_matrix(grid.shape, h, (px, py, True), (ux, uy, ut + bwf), (eq.D_t, eq.D_t, eq.D_r), eq.scheme)
    return (m @ c.ravel()).reshape(grid.shape)


def _random_pair(grid, rng, resolved):
    """Random speed factors and pair velocities; on a periodic axis face n is face 0 (as the closures make them)."""
    nx, ny, nt = grid.shape
    tail = (nt,) if resolved else ()
    sx, sy = rng.uniform(0.5, 1.5, (nx + 1, ny)), rng.uniform(0.5, 1.5, (nx, ny + 1))
    bx, by = rng.normal(0, 0.5, (nx + 1, ny) + tail), rng.normal(0, 0.5, (nx, ny + 1) + tail)
    if grid.periodic[0]:
        sx[-1], bx[-1] = sx[0], bx[0]
    if grid.periodic[1]:
        sy[:, -1], by[:, -1] = sy[:, 0], by[:, 0]
    return sx, sy, bx, by, rng.normal(0, 0.5, (nx, ny) + tail)


def _args(eq, grid, pair):
    _, h, per, parts = eq._data(grid)
    return K.kernel_args(grid.shape, *parts, *pair, eq.D_t, eq.D_r, h, per, eq.scheme == "central")


@pytest.mark.parametrize("scheme", ["upwind", "central"])
@pytest.mark.parametrize("periodic", PERIODIC)
@pytest.mark.parametrize("torque", ["position", "uniform"])
def test_rate_equals_sparse_operator(scheme, periodic, torque, rng):
    grid = make_grid((-3, 3), (-2, 2), (10, 8, 12), periodic=periodic)
    eq = _model(periodic, scheme, torque)
    state = pde.ScalarField(grid, rng.uniform(0.1, 1.0, size=grid.shape))
    got = eq.make_evolution_rate(state, backend=None)(state.data, 0.0)
    ref = eq.matrix(grid) @ state.data.ravel()
    np.testing.assert_allclose(got.ravel(), ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    assert abs(got.sum()) < 1e-12 * np.abs(got).sum()
    args = _args(eq, grid, eq.pair_fields(None, grid))
    assert args[4].shape[:2] == ((1, 1) if torque == "uniform" or periodic[1] else grid.shape[:2])


@pytest.mark.parametrize("scheme", ["upwind", "central"])
@pytest.mark.parametrize("periodic", [(False, False), (True, True), (False, True)])
@pytest.mark.parametrize("resolved", [False, True])
def test_pair_fields_of_both_layouts_equal_sparse_operator(scheme, periodic, resolved, rng):
    """Speed factors and pair velocities (x, y) or (x, y, theta), as a closure hands them to the kernel."""
    grid = make_grid((-3, 3), (-2, 2), (9, 7, 10), periodic=periodic)
    eq = _model(periodic, scheme)
    pair = _random_pair(grid, rng, resolved)
    c = rng.uniform(0.1, 1.0, size=grid.shape)
    got = K.rate(c, _args(eq, grid, pair), np.empty_like(c))
    ref = _reference(eq, grid, c, pair)
    np.testing.assert_allclose(got, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    assert abs(got.sum()) < 1e-12 * np.abs(got).sum()


@pytest.mark.parametrize("resolved", [False, True])
def test_same_bits_with_one_and_two_threads_and_both_entries(resolved, rng):
    grid = make_grid((-3, 3), (-3, 3), (11, 9, 16), periodic=(False, True))
    eq = _model((False, True), "upwind")
    args = _args(eq, grid, _random_pair(grid, rng, resolved))
    c = rng.uniform(0.0, 1.0, size=grid.shape)
    planes = K.planes_for(args)
    old = numba.get_num_threads()
    outs = []
    try:
        for n in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(n)
            outs.append(K.rate(c, args, np.empty_like(c)))
            out = np.empty_like(c)
            K.rate_kernel(planes, c, *args[:-1], out)
            outs.append(out)
    finally:
        numba.set_num_threads(old)
    for o in outs[1:]:
        assert np.array_equal(o.view(np.int64), outs[0].view(np.int64))


def test_compiled_closure_for_pypde_equals_python_rate(rng):
    """The ``backend="numba"`` right-hand side, compiled the way py-pde compiles it, gives the same bits."""
    grid = make_grid((-3, 3), (-3, 3), (8, 8, 8))
    eq = _model((False, False), "central")
    state = pde.ScalarField(grid, rng.uniform(0.1, 1.0, size=grid.shape))
    py = eq.make_evolution_rate(state, backend=None)(state.data, 0.0)
    compiled = numba.njit(eq.make_evolution_rate(state, backend="numba"))
    assert np.array_equal(compiled(state.data, 0.0), py)
    with pytest.raises(ValueError, match="shape of the grid"):
        compiled(state.data[:-1].copy(), 0.0)


def test_bad_input():
    grid = make_grid((-3, 3), (-3, 3), (8, 8, 8))
    eq = _model((False, False), "upwind")
    _, h, per, parts = eq._data(grid)
    pair = eq.pair_fields(None, grid)
    with pytest.raises(ValueError, match="ax must have shape"):
        K.kernel_args(grid.shape, parts[0][:-1], *parts[1:], *pair, 1.0, 1.0, h, per, False)
    with pytest.raises(ValueError, match="ut must have shape"):
        K.kernel_args(grid.shape, *parts[:4], parts[4][:, :, :-1], *pair, 1.0, 1.0, h, per, False)
    with pytest.raises(ValueError, match="theta axis of length"):
        bad = (*pair[:2], np.zeros((9, 8, 3)), np.zeros((8, 9, 3)), np.zeros((8, 8, 3)))
        K.kernel_args(grid.shape, *parts, *bad, 1.0, 1.0, h, per, False)
    rhs = eq.make_evolution_rate(pde.ScalarField(grid, 1.0), backend=None)
    with pytest.raises(ValueError, match="shape"):
        rhs(np.ones((8, 8, 7)))
    with pytest.raises(ValueError, match="real array"):
        rhs(np.ones((8, 8, 8), complex))
    view = np.ones((8, 8, 16))[:, :, ::2]  # not contiguous: copied, same result
    assert np.array_equal(rhs(view), rhs(np.ascontiguousarray(view)))


@pytest.mark.parametrize("periodic", [False, True])
@pytest.mark.parametrize("shape", [(7, 5), (7, 5, 6), (2, 3, 1)])
def test_face_averages_are_the_bits_of_numpy(shape, periodic, rng):
    """The compiled face averages of the pair fields equal the numpy form bit for bit (x and y faces of 2D and
    3D fields, walls and periodic wraps)."""
    from smolu.models.abp2d import _to_faces

    f = rng.normal(size=shape)
    for axis in (0, 1):
        got, ref = K.face_average(f, axis, periodic), _to_faces(f, axis, periodic)
        assert got.shape == ref.shape and got.flags.c_contiguous
        assert np.array_equal(got.view(np.int64), ref.view(np.int64))
    with pytest.raises(ValueError, match="axis 0 or 1"):
        K.face_average(f, 2, periodic)


@pytest.mark.parametrize("periodic", PERIODIC)
def test_resolved_pair_faces_equal_expanding_first(periodic, rng):
    """Face fields of an orientation-resolved closure from its channels equal expanding U(R, theta) = sum_c
    ch_c(R) basis_c(theta) at the cells first and then averaging to the faces (to round-off: the same linear
    map in another order), for walls and periodic wraps; bad shapes are refused."""
    from smolu.models.abp2d import _to_faces

    nc, nx, ny, nt = 5, 7, 6, 12
    th = (np.arange(nt) + 0.5) * 2 * np.pi / nt
    basis = np.array([np.ones(nt), np.cos(th), np.sin(th), np.cos(2 * th), np.sin(2 * th)])
    ch = rng.normal(size=(nc, 3, nx, ny))
    cells = np.einsum("caij,ck->aijk", ch, basis)
    ref = (_to_faces(cells[0], 0, periodic[0]), _to_faces(cells[1], 1, periodic[1]),
           0.5 * (cells[2] + np.roll(cells[2], 1, axis=2)))
    got = K.resolved_pair_faces(ch, basis, periodic)
    for g, r in zip(got, ref):
        assert g.shape == r.shape
        np.testing.assert_allclose(g, r, rtol=0, atol=1e-14 * np.abs(r).max())
    with pytest.raises(ValueError, match="n_c, 3, nx, ny"):
        K.resolved_pair_faces(ch[:, :2], basis, periodic)
    with pytest.raises(ValueError, match="n_c, 3, nx, ny"):
        K.resolved_pair_faces(ch, basis[:3], periodic)


def test_pypde_field_data_is_read_in_place(rng):
    """py-pde's ``field.data`` is a block of the data with ghost cells: the kernel reads it there (no copy) and
    gives the bits of its contiguous copy; a block of another shape or strides is copied instead."""
    grid = make_grid((-3, 3), (-3, 3), (9, 8, 12))
    eq = _model((False, False), "upwind")
    state = pde.ScalarField(grid, rng.uniform(0.1, 1.0, size=grid.shape))
    view = state.data
    assert not view.flags.c_contiguous
    full, off = K.padded(view)
    assert full is state._data_full and off == (1, 1, 1)
    assert np.shares_memory(full, view) and np.array_equal(full[1:-1, 1:-1, 1:-1], view)
    rhs = eq.make_evolution_rate(state, backend=None)
    assert np.array_equal(rhs(view, 0.0).view(np.int64), rhs(view.copy(), 0.0).view(np.int64))
    big = rng.uniform(size=(12, 11, 15))
    block = big[2:11, 1:9, 3:15]  # any block of a C-contiguous array
    assert K.padded(block)[1] == (2, 1, 3) and K.padded(block)[0] is big
    assert np.array_equal(rhs(block).view(np.int64), rhs(block.copy()).view(np.int64))
    other = np.ones((9, 8, 24))[:, :, ::2]  # other strides: copied
    full, off = K.padded(other)
    assert full.flags.c_contiguous and off == (0, 0, 0) and not np.shares_memory(full, other)


_SCRIPT = textwrap.dedent("""
    import hashlib, json, sys
    import numpy as np, particles, particles.fields as F
    from smolu.models.abp2d import ABP2D, make_grid
    import pde
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    eq = ABP2D(fluid, kT=1.0, v0=2.0, fields=F.HarmonicTraps(0.75) + F.ConstantTorque((0, 0, 0.2)))
    grid = make_grid((-8, 8), (-8, 8), (12, 10, 16))
    c = np.random.default_rng(3).uniform(size=grid.shape)
    out = eq.make_evolution_rate(pde.ScalarField(grid, c), backend=None)(c, 0.0)
    print(json.dumps(hashlib.sha256(out.tobytes()).hexdigest()))
""")


def test_fresh_and_cached_compiles_give_the_same_bits(tmp_path):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    digests = []
    for _ in range(2):  # the first compiles into the empty cache, the second loads from it
        run = subprocess.run([sys.executable, "-c", _SCRIPT], capture_output=True, text=True, env=env, timeout=300)
        assert run.returncode == 0, run.stderr[-2000:]
        digests.append(json.loads(run.stdout.strip().splitlines()[-1]))
    assert any(p.suffix == ".nbc" for p in tmp_path.rglob("*")), "nothing was cached"
    assert digests[0] == digests[1]
