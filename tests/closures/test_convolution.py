"""FFT convolutions against direct sums and exact periodic results."""

import numpy as np
import pytest

from closures.convolution import Convolution, direct_sum, fft_floor, offsets
from particles.greens.unbounded import rpy_fourier
from particles.greens import unbounded as gu

B, ETA = 1.0, 1 / (6 * np.pi)


def _mu(r):
    rr = np.linalg.norm(r, axis=-1)[..., None]
    return gu.mu_tt(np.where(rr > 0, r, [1e-9, 0, 0]), B, ETA)


@pytest.mark.parametrize("shape, h", [((7, 6), (0.7, 0.9)), ((5, 4, 6), (0.8, 0.6, 0.7))])
def test_fft_equals_direct_sum(shape, h):
    s = np.random.default_rng(1).normal(size=(3,) + shape)
    conv = Convolution(_mu, shape, h)
    u, ref = conv(s), direct_sum(_mu, s, h)
    assert u.shape == (3,) + shape
    assert np.abs(u - ref).max() < 1e-12 * np.abs(ref).max()


def test_fft_equals_direct_sum_rectangular_kernel():
    """n_out != n_in, a kernel that is not symmetric in r (odd part: the rotlet-like mu^RT)."""
    def k(r):
        rr = np.linalg.norm(r, axis=-1)[..., None]
        return gu.mu_rt(np.where(rr > 0, r, [1e-9, 0, 0]), B, ETA)[..., :2, :]
    s = np.random.default_rng(2).normal(size=(3, 6, 5, 4))
    conv = Convolution(k, (6, 5, 4), (0.5, 0.7, 0.9))
    ref = direct_sum(k, s, (0.5, 0.7, 0.9))
    assert conv.n_out == 2 and np.abs(conv(s) - ref).max() < 1e-12 * np.abs(ref).max()


def test_offsets_cover_every_pair_once():
    r = offsets((4, 3), (1.0, 2.0))
    assert r.shape == (8, 6, 3)
    assert sorted(set(r[:, 0, 0])) == [-3.0, -2.0, -1.0, 0.0, 1.0, 2.0, 3.0, 4.0]
    assert np.all(r[..., 2] == 0)


def test_periodic_single_fourier_mode():
    """A force density F cos(k.x) gives u = M^(k) F cos(k.x) exactly (one mode of the box)."""
    n, L = 16, 12.0
    h = L / n
    x = (np.arange(n) + 0.5) * h
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    k = 2 * np.pi / L * np.array([2.0, 1.0, 0.0])
    f = np.array([0.3, -1.0, 0.5])
    wave = np.cos(k[0] * X + k[1] * Y + k[2] * Z)
    s = f[:, None, None, None] * wave
    conv = Convolution(lambda q: rpy_fourier(q, B, ETA), (n, n, n), (h, h, h), periodic=True)
    want = (rpy_fourier(k, B, ETA) @ f)[:, None, None, None] * wave
    assert np.abs(conv(s) - want).max() < 1e-13 * np.abs(want).max()


def test_rpy_fourier_transverse_and_oseen_limit():
    k = np.random.default_rng(3).normal(size=(50, 3))
    m = rpy_fourier(k, B, ETA)
    assert np.abs(np.einsum("na,nab->nb", k, m)).max() < 1e-14 * np.abs(m).max()
    small = 1e-4 * k
    oseen = (np.eye(3) - np.einsum("na,nb->nab", small, small) / (small**2).sum(-1)[:, None, None]) / (
        ETA * (small**2).sum(-1)[:, None, None])
    assert np.allclose(rpy_fourier(small, B, ETA), oseen, rtol=1e-7)


def test_periodic_self_mobility_is_hasimoto():
    """A point force in a periodic box moves with mu_T (1 - 2.837297 b/L + 4 pi b^3/(3 L^3)) (Hasimoto 1959):
    the box integral of the periodic RPY kernel at r = 0. The k sum is truncated at the grid's Nyquist cube,
    an error ~ 1/(k_max b) ~ h: it halves with h, and the Richardson extrapolation hits the exact value."""
    L = 10.0
    mu_t = 1 / (6 * np.pi * ETA * B)
    want = mu_t * (1 - 2.837297 * B / L + 4 * np.pi * B**3 / (3 * L**3))
    err = []
    for n in (32, 64):
        h = L / n
        s = np.zeros((3, n, n, n))
        s[0, 0, 0, 0] = 1.0 / h**3  # unit force in one cell
        conv = Convolution(lambda q: rpy_fourier(q, B, ETA), (n, n, n), (h, h, h), periodic=True)
        err.append(conv(s)[0, 0, 0, 0] / want - 1)
    assert 1.9 < err[0] / err[1] < 2.1
    assert abs(2 * err[1] - err[0]) < 1e-3
    assert abs(want / mu_t - 1) > 0.2  # the finite-size correction (28 %) is resolved


def test_bad_input():
    with pytest.raises(ValueError, match="shape"):
        Convolution(_mu, (4,), (1.0,))
    with pytest.raises(ValueError, match="spacings"):
        Convolution(_mu, (4, 4), (1.0, -1.0))
    with pytest.raises(ValueError, match="not finite"):
        Convolution(lambda r: gu.mu_tt(r, B, ETA, regularize=False), (4, 4), (1.0, 1.0))
    conv = Convolution(_mu, (4, 4), (1.0, 1.0))
    with pytest.raises(ValueError, match="sources must have shape"):
        conv(np.zeros((2, 4, 4)))


def test_fft_floor_is_positive():
    assert 0 < fft_floor((16, 16), 2, 3, repeat=2) < 1.0


def test_monolayer_fourier_kernel_point_limit():
    """b -> 0: the k_z integrals have closed forms (2 I - qq/q^2)/(4 eta q) and (i/2)(q x .)_z/(2 eta q)."""
    from particles.greens.unbounded import rpy_fourier_monolayer

    q = np.random.default_rng(5).normal(size=(40, 3))
    tt, rt = rpy_fourier_monolayer(q, 1e-12, ETA)
    qq = np.linalg.norm(q[:, :2], axis=1)
    want_tt = (2 * np.eye(2) - np.einsum("na,nb->nab", q[:, :2], q[:, :2]) / qq[:, None, None] ** 2) / (
        4 * ETA * qq[:, None, None])
    want_rt = 0.5j * np.stack([-q[:, 1], q[:, 0]], -1) / (2 * ETA * qq[:, None])
    assert np.allclose(tt, want_tt, rtol=1e-9)
    assert np.allclose(rt, want_rt, rtol=1e-9)
    # finite b: the sphere averages damp large q (sinc^2 < 1); at small q the correction is O(q b) (a 2D
    # transform of the O(b^2/r^3) near field), so it falls tenfold from q = 0.01 to 0.001
    qs = np.array([[0.001, 0, 0], [0.01, 0, 0], [3.0, 0, 0]])
    ratio = rpy_fourier_monolayer(qs, B, ETA)[0][:, 1, 1] / rpy_fourier_monolayer(qs, 1e-12, ETA)[0][:, 1, 1]
    assert 1 - ratio[0] < 1e-3 and abs((1 - ratio[1]) / (1 - ratio[0]) - 10) < 1.0 and ratio[2] < 0.5


def test_periodic_monolayer_single_mode():
    """MonolayerPair on a periodic grid: a force density F rho0 cos(q.x) gives U = Re(M_TT(q)) F rho0 cos(q.x)
    (M_TT real), and W_z = -Im(M_RT(q) . F) rho0 sin(q.x), exactly."""
    import particles
    from closures.pair import MonolayerPair
    from particles.greens.unbounded import rpy_fourier_monolayer
    from smolu.models.abp2d import make_grid

    fluid = particles.Unbounded(radius=B, viscosity=ETA)
    n, L = 16, 20.0
    grid = make_grid((0, L), (0, L), (n, n, 4), periodic=(True, True))
    x, y = np.meshgrid(*grid.axes_coords[:2], indexing="ij")
    q = 2 * np.pi / L * np.array([1.0, 2.0, 0.0])
    phase = q[0] * x + q[1] * y
    rho = 2.0 + 0 * x  # uniform density: the Brownian term vanishes; force density F rho cos(q.x)
    F = np.array([0.7, -0.4])
    force = F[:, None, None] * np.cos(phase)
    c = np.repeat(rho[:, :, None], 4, axis=2) / (2 * np.pi)
    pair = MonolayerPair(fluid, kT=1.0, grid=grid, closure="mean_field")
    u, w = pair.velocities(c, force)
    tt, rt = rpy_fourier_monolayer(q[None], B, ETA)
    want_u = (tt[0] @ F)[:, None, None] * 2.0 * np.cos(phase)
    want_w = -(rt[0] @ F).imag * 2.0 * np.sin(phase)
    assert np.allclose(u, want_u, atol=1e-12 * np.abs(want_u).max())
    assert np.allclose(w, want_w, atol=1e-12 * np.abs(want_w).max())
    assert np.abs(want_w).max() > 1e-3
    with pytest.raises(ValueError, match="without slip"):  # slip with g != 1: the regularised interior is unknown
        MonolayerPair(fluid, kT=1.0, grid=grid, closure="excluded_volume", slip={"V2s": 1.0})


def _mixed(r):
    """(4, 3) kernel of even (mu^TT), odd (mu^RT) and neither (a shifted Gaussian) blocks: real, imaginary and
    complex transforms."""
    rr = np.linalg.norm(r, axis=-1)[..., None]
    safe = np.where(rr > 0, r, [1e-9, 0, 0])
    k = np.zeros(r.shape[:-1] + (4, 3))
    k[..., :3, :] = gu.mu_tt(safe, B, ETA)
    k[..., 3, :] = gu.mu_rt(safe, B, ETA)[..., 2, :]
    k[..., 0, 2] += np.exp(-((r - [0.6, -0.3, 0.2]) ** 2).sum(-1))
    return k


@pytest.mark.parametrize("shape, h", [((7, 6), (0.7, 0.9)), ((6, 5, 4), (0.8, 0.6, 0.7))])
def test_buffered_fill_equals_call_and_direct_sum(shape, h):
    """convolve_into (2D: the sources written into the zero-padded buffer, transforms into owned buffers) gives
    conv(s) and the direct sum; a second call with other sources neither reuses stale sources nor changes the first
    result (a new array each call); a call made while the buffer is in use (here: from inside fill) takes a private
    array and gives the same numbers."""
    rng = np.random.default_rng(4)
    s1, s2 = rng.normal(size=(2, 3) + shape)
    conv = Convolution(_mixed, shape, h)
    assert conv.n_rows < 2 * conv.n_out * conv.n_in  # real/imaginary parts and equal blocks stored once
    ref1, ref2 = direct_sum(_mixed, s1, h), direct_sum(_mixed, s2, h)
    tol = 1e-12 * np.abs(ref1).max()
    u1 = conv.convolve_into(lambda buf: np.copyto(buf, s1))
    keep = u1.copy()
    assert np.abs(u1 - ref1).max() < tol and np.abs(conv(s1) - ref1).max() < tol
    nested = []

    def fill(buf):
        nested.append(conv.convolve_into(lambda b: np.copyto(b, s1)))
        np.copyto(buf, s2)

    u2 = conv.convolve_into(fill)
    assert np.abs(u2 - ref2).max() < tol and np.abs(nested[0] - ref1).max() < tol
    assert np.array_equal(u1, keep) and u1 is not u2
    assert np.abs(conv(s2) - u2).max() <= 1e-14 * np.abs(ref2).max()


def test_convolution_pickles():
    import pickle

    s = np.random.default_rng(5).normal(size=(3, 5, 4))
    conv = Convolution(_mixed, (5, 4), (0.5, 0.6))
    u = conv(s)
    back = pickle.loads(pickle.dumps(conv))
    assert np.array_equal(back(s), u)


@pytest.mark.parametrize("shape, h", [((7, 6), (0.7, 0.9)), ((5, 4, 3), (0.8, 0.6, 0.7))])
def test_proportional_and_zero_columns_are_merged(shape, h):
    """A kernel column that is a multiple of another (-1.7 times, as the mean field's Brownian columns are -kT times
    the mobility's) is summed into that one's source before one forward transform, a zero column skipped: n_fwd
    = 3 of 5 sources, the same numbers as the direct sum."""
    def k(r):
        m = _mixed(r)
        return np.concatenate([m, -1.7 * m[..., :, :1], np.zeros(m.shape[:-1] + (1,))], axis=-1)
    s = np.random.default_rng(6).normal(size=(5,) + shape)
    conv = Convolution(k, shape, h)
    ref = direct_sum(k, s, h)
    assert conv.n_in == 5 and conv.n_fwd == 3
    for u in (conv(s), conv.convolve_into(lambda buf: np.copyto(buf, s))):
        assert np.abs(u - ref).max() < 1e-12 * np.abs(ref).max()


def test_allocating_fallback_equals_the_buffered_path(monkeypatch):
    """Without scipy's private pocketfft (another scipy: the self-check at import fails) the allocating path gives
    the same numbers."""
    import closures.convolution as cv

    s = np.random.default_rng(8).normal(size=(3, 7, 6))
    fast = Convolution(_mixed, (7, 6), (0.7, 0.9))
    assert fast._buffered
    want = fast(s)
    monkeypatch.setattr(cv, "_pocketfft", None)
    slow = Convolution(_mixed, (7, 6), (0.7, 0.9))
    assert not slow._buffered
    assert np.abs(slow(s) - want).max() < 1e-13 * np.abs(want).max()


@pytest.mark.parametrize("shape, h", [((40, 36), (0.7, 0.9)), ((12, 10, 8), (0.8, 0.6, 0.7))])
def test_fft_workers_give_the_same_bits(shape, h):
    """The FFT worker count (``conv.workers``; pocketfft hands whole lines to its threads) does not change a bit of
    the result, in the buffered 2D path, the allocating path and the periodic one: the benchmark's term with the
    other worker count computes the same numbers."""
    s = np.random.default_rng(9).normal(size=(3,) + shape)
    for periodic in (False, True):
        kern = (lambda k: rpy_fourier(_as3k(k), B, ETA)) if periodic else _mixed
        one = Convolution(kern, shape, h, periodic=periodic, workers=1)
        two = Convolution(kern, shape, h, periodic=periodic, workers=2)
        assert np.array_equal(one(s), two(s))
        fill = lambda b: np.copyto(b, s)  # noqa: E731
        assert np.array_equal(one.convolve_into(fill), two.convolve_into(fill))
        one.workers = 2  # switched on a built convolution (the benchmark's comparison)
        assert np.array_equal(one(s), two(s))


def _as3k(k):
    return k if k.shape[-1] == 3 else np.concatenate([k, np.zeros(k.shape[:-1] + (1,))], -1)


def _thread_cpu_ticks() -> dict:
    """CPU clock ticks (user + system) of each thread of this process (Linux /proc)."""
    import pathlib

    out = {}
    for task in pathlib.Path("/proc/self/task").iterdir():
        try:
            fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        out[task.name] = int(fields[11]) + int(fields[12])
    return out


def test_fft_floor_uses_its_workers():
    """fft_floor(workers=2) runs scipy's transforms on 2 threads: a thread other than the caller's spends CPU time in
    it, and none does with workers=1 (per-thread CPU time: independent of how busy the machine is)."""
    import os
    import pathlib
    import threading

    if (os.cpu_count() or 1) < 2 or not pathlib.Path("/proc/self/task").is_dir():
        pytest.skip("needs 2 cores and Linux /proc")
    me = str(threading.get_native_id())

    def others(workers):
        before = _thread_cpu_ticks()
        fft_floor((512, 512), 8, 8, repeat=3, workers=workers)
        after = _thread_cpu_ticks()
        return sum(after[t] - before.get(t, 0) for t in after if t != me), after[me] - before[me]

    fft_floor((512, 512), 8, 8, repeat=1, workers=2)  # the thread pool exists before the counts
    helpers_1, main_1 = others(1)
    helpers_2, main_2 = others(2)
    assert helpers_1 <= 0.05 * main_1 + 1
    assert helpers_2 > 0.3 * main_2
