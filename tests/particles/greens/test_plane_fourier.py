"""In-plane Fourier forms of the image kernels of a monolayer above a plane boundary
(:mod:`particles.greens.plane_fourier`) against the real-space image blocks and image propulsion, by numerical
inverse transforms (the transforms decay as e^{-2 h q}: a polar Gauss-Legendre x trapezoid rule converges to
round-off)."""

import numpy as np
import pytest

import particles
from particles.greens import plane_fourier as pf
from particles.greens import plane_images as pi
from particles.greens import unbounded as gu
from particles.greens.reflection import _stf2, _stf3

B, ETA, H = 1.0, 0.7, 1.6
OFFSETS = [np.array([0.0, 0.0, 0.0]), np.array([2.3, 0.4, 0.0]), np.array([1.5, -3.1, 0.0]),
           np.array([6.0, 4.0, 0.0])]
RANK = {"2s": 2, "3t": 1, "3a": 2, "3s": 3, "4a": 3}


def _polar(h, nq=300, nphi=256):
    t, wt = np.polynomial.legendre.leggauss(nq)
    qmax = 70 / (2 * h)
    qs, wq = (t + 1) / 2 * qmax, wt * qmax / 2
    phi = 2 * np.pi * np.arange(nphi) / nphi
    q = np.stack([qs[:, None] * np.cos(phi), qs[:, None] * np.sin(phi), np.zeros((nq, nphi))], -1)
    w = (wq * qs)[:, None] * (2 * np.pi / nphi) / (4 * np.pi**2)
    return q, w


def _inverse(q, w, values, x):
    """``(1/4 pi^2) Int d^2q K^(q) e^{i q.x}`` for values (nq, nphi, ...)."""
    ph = w * np.exp(1j * (q[..., 0] * x[0] + q[..., 1] * x[1]))
    return np.einsum("qp,qp...->...", ph, values)


BOUNDARIES = [("wall", particles.Wall(B, ETA)), ("free surface", particles.FreeSurface(B, ETA)),
              ("interface lam = 0.3", particles.FluidInterface(B, ETA, 0.3))]


@pytest.mark.parametrize("name,boundary", BOUNDARIES, ids=[n for n, _ in BOUNDARIES])
def test_image_mobility_transform_inverts_to_the_real_space_blocks(name, boundary):
    mono = boundary.monolayer(H)
    w_fs, w_wall = mono.weights
    q, w = _polar(H)
    tt, rt = pf.image_fourier_monolayer(q, H, B, ETA, w_fs, w_wall)
    for x in OFFSETS:
        ri, rj = x + np.array([0, 0, H]), np.array([0, 0, H])
        ref_tt = pi.image_block("tt", ri, rj, B, ETA, w_fs, w_wall)[:2, :2]
        ref_rt = pi.image_block("rt", ri, rj, B, ETA, w_fs, w_wall)[2, :2]
        got_tt, got_rt = _inverse(q, w, tt, x), _inverse(q, w, rt, x)
        assert np.abs(got_tt - ref_tt).max() < 1e-11 * np.abs(ref_tt).max()
        assert np.abs(got_rt - ref_rt).max() < 1e-14 + 1e-11 * np.abs(ref_rt).max()


def test_wall_mean_mobility_is_the_plane_integral_of_the_whole_kernel():
    """Next to a wall the in-plane mobility (direct RPY with its overlap form + image) decays as r^-3: its plane
    integral converges and equals the q = 0 value (h - b/3)/eta, also the small-q limit of the transforms."""
    mono = particles.Wall(B, ETA).monolayer(H)
    x, wx = np.polynomial.legendre.leggauss(120)
    edges = np.concatenate([[0.0, 2 * B], np.geomspace(2 * B, 4000.0, 50)[1:]])
    phi = 2 * np.pi * (np.arange(16) + 0.5) / 16
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        rho, wr = (x + 1) / 2 * (hi - lo) + lo, wx * (hi - lo) / 2
        pts = np.stack([rho[:, None] * np.cos(phi), rho[:, None] * np.sin(phi), 0 * rho[:, None] * phi], -1)
        k = mono.greens.mu_tt(pts, B, ETA)
        total += np.sum(wr * 2 * np.pi * rho * (k[..., 0, 0] + k[..., 1, 1]).mean(-1) / 2)
    far = np.stack([4000.0 * np.cos(phi), 4000.0 * np.sin(phi), 0 * phi], -1)
    tail = 2 * np.pi * (mono.greens.mu_tt(far, B, ETA)[:, 0, 0] + mono.greens.mu_tt(far, B, ETA)[:, 1, 1]).mean() / 2 \
        * 4000.0**2  # avg ~ A/rho^3: Int_R^inf 2 pi rho A/rho^3 = 2 pi A/R
    expected = (H - B / 3) / ETA
    assert abs(total + tail - expected) < 1e-7 * expected
    assert np.allclose(pf.mean_mobility(H, B, ETA, 0.0, 1.0), expected * np.eye(2))
    assert pf.mean_mobility(H, B, ETA, 1.0, 0.0) is None
    for qq in (1e-3, 1e-4):  # the 1/q parts cancel; the rest -> the mean as O(q)
        for ang in (0.0, 0.9):
            qv = qq * np.array([np.cos(ang), np.sin(ang), 0.0])
            tt, _ = mono.greens.rpy_fourier_monolayer(qv, B, ETA, nodes=2000)
            assert np.abs(tt - expected * np.eye(2)).max() < 30 * qq * expected
    tt0, rt0 = mono.greens.rpy_fourier_monolayer(np.zeros(3), B, ETA)
    assert np.allclose(tt0, expected * np.eye(2)) and np.all(rt0 == 0)


@pytest.mark.parametrize("mode", sorted(RANK))
@pytest.mark.parametrize("name,boundary", BOUNDARIES, ids=[n for n, _ in BOUNDARIES])
def test_image_slip_transform_inverts_to_the_real_space_image_propulsion(mode, name, boundary):
    mono = boundary.monolayer(H)
    rng = np.random.default_rng(RANK[mode] + len(name))
    t = rng.normal(size=(3,) * RANK[mode])
    t = {1: lambda a: a, 2: _stf2, 3: _stf3}[RANK[mode]](t)
    q, w = _polar(H)
    V, W = pf.image_slip_fourier_monolayer(mode, q, t, H, B, *mono.weights)
    for x in OFFSETS:
        ref_v, ref_w = mono.greens._mode_image(mode, x, t, B)
        ref = np.array([ref_v[0], ref_v[1], ref_w[2]])
        got = np.array([*_inverse(q, w, V, x), _inverse(q, w, W, x)])
        assert np.abs(got - ref).max() < 1e-11 * np.abs(ref).max(), (mode, name, x)


def test_slip_transform_refuses_bad_input():
    with pytest.raises(ValueError, match="mode must be one of"):
        pf.image_slip_fourier_monolayer("2t", np.zeros((1, 3)), np.zeros(3), H, B, 0.0, 1.0)
    with pytest.raises(ValueError, match=r"tensor of mode 2s must have shape \(3, 3\)"):
        pf.image_slip_fourier_monolayer("2s", np.zeros((1, 3)), np.zeros(3), H, B, 0.0, 1.0)
    with pytest.raises(ValueError, match="last axis of length 2 or 3"):
        pf.image_fourier_monolayer(np.zeros((4, 4)), H, B, ETA, 0.0, 1.0)


def test_direct_quasi2d_mobility_has_the_constant_minus_b_over_3_eta():
    """The unbounded kernel's regular part at q -> 0, which fixes the wall's mean (h - b/3)/eta."""
    qv = np.array([1e-4, 0.0, 0.0])
    tt, _ = gu.rpy_fourier_monolayer(qv, B, ETA, nodes=2000)
    point = (2 * np.eye(2) - np.diag([1.0, 0.0])) / (4 * ETA * 1e-4)
    assert np.abs((tt - point) * ETA / B + np.eye(2) / 3).max() < 1e-3


@pytest.mark.slow
def test_generated_slip_module_is_up_to_date(tmp_path):
    path = tmp_path / "gen.py"
    pf._regenerate(path)
    current = pf.__file__.replace("plane_fourier.py", "_plane_fourier_slip.py")
    assert path.read_text() == open(current).read(), "run python -m particles.greens.plane_fourier"
