"""Compiled wall images (particles._wall_kernels) against the numpy references: the RPB closed forms of
particles.greens.wall (forces, torques) and reflection.image_propulsion_faxen (slip modes), self images included;
Wall.rigid_body_motion against the dense mobility and propulsion matrices."""

from __future__ import annotations

import numpy as np
import pytest

import particles
from particles import _wall_kernels as wk
from particles.greens import reflection as rf
from particles.plane import Wall

B, ETA = 1.3, 0.7
TOL = 1e-12


def _rel(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


def _config(n, seed, low=True):
    rng = np.random.default_rng(seed)
    side = 3.0 * B * max(1.0, n ** (1 / 3))
    pos = np.c_[rng.uniform(-side, side, (n, 2)), rng.uniform(B, 4 * B, n)]
    if low:
        pos[0, 2] = B  # touching the wall
    F, T = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    modes = particles.SlipModes.uniaxial(rng.normal(size=(n, 3)), vs=0.4, ws=0.2, V2s=1.0, V3t=0.7, V3a=1.1,
                                         V3s=0.9, V4a=1.2, radius=B)
    return pos, F, T, modes


CONFIGS = [("lone h=b", np.array([[0.2, -0.1, B]])), ("lone h=1.5b", np.array([[0.0, 0.0, 1.5 * B]])),
           ("lone h=6b", np.array([[1.0, 2.0, 6 * B]])), ("pair", np.array([[0.0, 0.0, B], [2.1 * B, 0.3, 1.2 * B]])),
           ("random", _config(9, 1)[0])]


def _faxen_sum(pos, mode, tensors):
    n = len(pos)
    i, j = np.repeat(np.arange(n), n), np.tile(np.arange(n), n)
    v, w = rf.image_propulsion_faxen(pos[i], pos[j], mode, tensors[j], B, ETA, "wall")
    V, W = np.zeros((n, 3)), np.zeros((n, 3))
    np.add.at(V, i, v)
    np.add.at(W, i, w)
    return V, W


@pytest.mark.parametrize("name,pos", CONFIGS, ids=[c[0] for c in CONFIGS])
def test_forces_torques_match_numpy(name, pos):
    wall = Wall(B, ETA)
    rng = np.random.default_rng(2)
    n = len(pos)
    F, T = rng.normal(size=(n, 3)), rng.normal(size=(n, 3))
    for f, t in ((F, None), (None, T), (F, T)):
        V, W = wall._image_forces(pos, f, t)
        Vr, Wr = wall._image_forces(pos, f, t, compiled=False)
        assert _rel(V, Vr) < TOL and _rel(W, Wr) < TOL


@pytest.mark.parametrize("mode", wk.COMPILED_MODES)
@pytest.mark.parametrize("name,pos", CONFIGS, ids=[c[0] for c in CONFIGS])
def test_modes_match_faxen(name, pos, mode):
    modes = _config(len(pos), 3)[3]
    V, W = wk.image_motion(pos, None, None, modes, B, ETA, which=(mode,))
    Vr, Wr = _faxen_sum(pos, mode, modes.full(mode))
    assert _rel(V, Vr) < TOL and _rel(W, Wr) < TOL


def test_self_image_heights():
    """Lone spheres from contact outwards: compiled self images of every term against the references."""
    wall = Wall(B, ETA)
    h = B * np.array([1.0, 1.01, 1.2, 2.0, 5.0, 30.0])
    for k, hk in enumerate(h):
        pos = np.array([[0.5, -0.3, hk]])
        _, F, T, modes = _config(1, 10 + k, low=False)
        V, W = wall._images(pos, F, T, modes)
        Vr, Wr = wall._images(pos, F, T, modes, compiled=False)
        assert _rel(V, Vr) < TOL and _rel(W, Wr) < TOL


def test_numpy_path_matches_compiled():
    wall = Wall(B, ETA)
    pos, F, T, modes = _config(6, 4)
    V, W = wall._images(pos, F, T, modes)
    Vr, Wr = wall._images(pos, F, T, modes, compiled=False)
    assert _rel(V, Vr) < TOL and _rel(W, Wr) < TOL


def test_mixed_path(monkeypatch):
    """Modes left out of the compiled set go through the numpy path, same result."""
    wall = Wall(B, ETA)
    pos, F, T, modes = _config(5, 5)
    V, W = wall.rigid_body_motion(pos, forces=F, torques=T, modes=modes)
    monkeypatch.setattr(wk, "COMPILED_MODES", ("2s", "3t"))
    V2, W2 = wall.rigid_body_motion(pos, forces=F, torques=T, modes=modes)
    assert _rel(V2, V) < TOL and _rel(W2, W) < TOL


def test_rigid_body_motion_mobility_matrix():
    wall = Wall(B, ETA)
    pos, F, T, _ = _config(8, 6)
    n = len(pos)
    V, W = wall.rigid_body_motion(pos, forces=F, torques=T)
    out = wall.mobility_matrix(pos) @ np.concatenate([F.ravel(), T.ravel()])
    assert _rel(V, out[:3 * n].reshape(n, 3)) < TOL and _rel(W, out[3 * n:].reshape(n, 3)) < TOL


@pytest.mark.parametrize("mode", wk.COMPILED_MODES)
def test_rigid_body_motion_propulsion_matrix(mode):
    wall = Wall(B, ETA)
    pos, _, _, modes = _config(6, 7)
    n = len(pos)
    one = particles.SlipModes(n=n, **{"V" + mode: modes.full(mode)})
    V, W = wall.rigid_body_motion(pos, modes=one)
    out = wall.propulsion_matrix(pos, mode) @ one.compact(mode).ravel()
    assert _rel(V, out[:3 * n].reshape(n, 3)) < TOL and _rel(W, out[3 * n:].reshape(n, 3)) < TOL


def test_zero_and_absent_terms():
    wall = Wall(B, ETA)
    pos, F, T, modes = _config(4, 8)
    V, W = wall._images(pos, None, None, None)
    assert not V.any() and not W.any()
    V, W = wall.rigid_body_motion(pos, forces=np.zeros_like(F))
    assert np.array_equal(V, np.zeros_like(V)) and np.array_equal(W, np.zeros_like(W))


def test_parallel_matches_one_thread():
    import numba

    pos, F, T, modes = _config(40, 9)
    V, W = wk.image_motion(pos, F, T, modes, B, ETA)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        V1, W1 = wk.image_motion(pos, F, T, modes, B, ETA)
    finally:
        numba.set_num_threads(old)
    assert _rel(V1, V) < TOL and _rel(W1, W) < TOL


@pytest.mark.slow
def test_generated_block_up_to_date():
    """The pasted kernel code is what the sympy derivation generates today."""
    from pathlib import Path

    text = Path(wk.__file__).read_text()
    a, b = wk._block(text)
    assert text[a:b].startswith(wk._BEGIN) and text[a:b] == wk._generate()


# ---------------------------------------------------------------------------- self-only (lone spheres)
def _lone(n, seed):
    """Lone spheres from contact to 30 b, random orientations, many coincident centres (repeated rows)."""
    rng = np.random.default_rng(seed)
    h = B * np.r_[1.0, 1.0 + 1e-9, 1.01, 1.2, 2.0, 5.0, 30.0, rng.uniform(1.0, 30.0, n - 7)]
    pos = np.c_[rng.uniform(-2 * B, 2 * B, (n, 2)), h]
    pos[n // 2:] = pos[rng.integers(0, n // 2, n - n // 2)]  # half of them on top of others
    pos[1] = pos[0]
    ori = rng.normal(size=(n, 3))
    modes = particles.SlipModes.uniaxial(ori, vs=0.4, ws=0.2, V2s=1.0, V3t=0.7, V3a=1.1, V3s=0.9, V4a=1.2, radius=B)
    return pos, modes


@pytest.mark.parametrize("mode", wk.COMPILED_MODES)
def test_self_only_matches_numpy(mode):
    """Compiled self-only images = the numpy self images (receivers = sources = each sphere alone), per mode."""
    wall = Wall(B, ETA)
    pos, modes = _lone(40, 11)
    one = particles.SlipModes(n=len(pos), **{"V" + mode: modes.full(mode)})
    V, W = wk.self_image_motion(pos, one, B, ETA)
    Vr, Wr = wall._mode_images(pos, pos, np.arange(len(pos)), one)
    assert np.abs(Vr).max() > 0  # a non-trivial self image
    assert _rel(V, Vr) < TOL and _rel(W, Wr) < TOL
    # row by row, on each sphere's own scale (from contact to 30 b; a component zero by symmetry is rounding noise
    # on that scale, e.g. the self rotation of 3a, 4a)
    for k in range(len(pos)):
        scale = max(np.abs(Vr[k]).max(), B * np.abs(Wr[k]).max(), 1e-300)
        assert np.abs(V[k] - Vr[k]).max() <= TOL * scale and B * np.abs(W[k] - Wr[k]).max() <= TOL * scale


def test_self_propulsion_compiled_matches_numpy(monkeypatch):
    """Wall.self_propulsion (compiled, all modes) = the old numpy path; coincident centres; a mixed split."""
    wall = Wall(B, ETA)
    pos, modes = _lone(60, 12)
    V, W = wall.self_propulsion(pos, modes)
    v, w = wall._mode_images(pos, pos, np.arange(len(pos)), modes)
    Vr, Wr = modes.active_velocity() + v, modes.active_angular_velocity(B) + w
    assert _rel(V, Vr) < TOL and _rel(W, Wr) < TOL
    same = np.all(pos[:, None] == pos[None], axis=2) & ~np.eye(len(pos), dtype=bool)
    assert same.sum() >= 60  # many coincident pairs
    monkeypatch.setattr(wk, "COMPILED_MODES", ("2s", "3a"))
    V2, W2 = wall.self_propulsion(pos, modes)
    assert _rel(V2, Vr) < TOL and _rel(W2, Wr) < TOL
    monkeypatch.setattr(wk, "COMPILED_MODES", ())
    V3, W3 = wall.self_propulsion(pos, modes)
    assert _rel(V3, Vr) < TOL and _rel(W3, Wr) < TOL


def test_self_only_is_diagonal_of_image_motion():
    """For one sphere the self-only kernel is the full kernel; with absent modes it returns zeros."""
    pos, modes = _lone(8, 13)
    for k in range(3):
        sub = particles.SlipModes(n=1, **{"V" + m: modes.full(m)[k:k + 1] for m in wk.COMPILED_MODES})
        V, W = wk.self_image_motion(pos[k:k + 1], sub, B, ETA)
        Vr, Wr = wk.image_motion(pos[k:k + 1], None, None, sub, B, ETA)
        assert _rel(V, Vr) < TOL and _rel(W, Wr) < TOL
    V, W = wk.self_image_motion(pos, None, B, ETA)
    assert not V.any() and not W.any()


def test_self_only_parallel_matches_one_thread():
    import numba

    pos, modes = _lone(200, 14)
    V, W = wk.self_image_motion(pos, modes, B, ETA)
    old = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        V1, W1 = wk.self_image_motion(pos, modes, B, ETA)
    finally:
        numba.set_num_threads(old)
    assert np.array_equal(V1, V) and np.array_equal(W1, W)


@pytest.mark.slow
def test_generated_self_block_up_to_date():
    from pathlib import Path

    text = Path(wk.__file__).read_text()
    a, b = wk._block(text, self_only=True)
    assert text[a:b].lstrip().startswith(wk._BEGIN_SELF) and text[a:b] == wk._generate(self_only=True)


# ---------------------------------------------------------------------------- pair kernel layout
def test_mode_arrays_full_storage():
    """The rows the zero traces fix (zz; xzz, yzz, zzz) are stored after the independent ones."""
    _, _, _, modes = _config(7, 15)
    arrays, flags = wk.mode_arrays(modes)
    assert flags.all()
    for mode, arr in zip(wk.KERNEL_MODES, arrays):
        full = modes.full(mode)
        assert arr.shape == (wk._NFULL[mode], 7)
        if mode in ("2s", "3a"):
            assert np.array_equal(arr[5], full[:, 2, 2]) and np.allclose(arr[5], -(arr[0] + arr[3]), atol=1e-15)
        if mode in ("3s", "4a"):
            assert np.array_equal(arr[7:], np.stack([full[:, 0, 2, 2], full[:, 1, 2, 2], full[:, 2, 2, 2]]))


def test_rigid_body_motion_all_terms_odd_size():
    """Forces, torques and every mode at once, N = 37 (vectorised loop bodies and their remainders), against the
    dense mobility and propulsion matrices plus the active velocities."""
    wall = Wall(B, ETA)
    pos, F, T, modes = _config(37, 16)
    n = len(pos)
    V, W = wall.rigid_body_motion(pos, forces=F, torques=T, modes=modes)
    out = wall.mobility_matrix(pos) @ np.concatenate([F.ravel(), T.ravel()])
    Vr, Wr = out[:3 * n].reshape(n, 3), out[3 * n:].reshape(n, 3)
    Vr, Wr = Vr + modes.active_velocity(), Wr + modes.active_angular_velocity(B)
    for mode in wk.COMPILED_MODES:
        out = wall.propulsion_matrix(pos, mode) @ modes.compact(mode).ravel()
        Vr, Wr = Vr + out[:3 * n].reshape(n, 3), Wr + out[3 * n:].reshape(n, 3)
    assert _rel(V, Vr) < TOL and _rel(W, Wr) < TOL
