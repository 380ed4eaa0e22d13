"""Image parts of the pair kernels at any two heights (particles.greens.plane_images) against the geometries'
two-sphere motion, and the degree-2 dependence on the source height that closures.images relies on."""

import numpy as np
import pytest

import particles
from particles.greens import unbounded as gu
from particles.greens.plane_images import boundary_parts, image_block, image_propulsion
from particles.modes import MODE_RANK

B, ETA = 1.0, 1 / (6 * np.pi)
GEOMETRIES = {"wall": particles.Wall(B, ETA), "free_surface": particles.FreeSurface(B, ETA),
              "interface": particles.FluidInterface(B, ETA, 0.7)}
RI, RJ = np.array([0.7, -0.4, 1.3]), np.array([-1.9, 1.2, 3.1])  # 3.6 b apart, different heights


@pytest.mark.parametrize("name", GEOMETRIES)
def test_image_blocks_are_the_two_sphere_motion_minus_the_bulk(name):
    geo = GEOMETRIES[name]
    w_fs, w_wall, spec = boundary_parts(geo)
    pos = np.stack([RI, RJ])
    rng = np.random.default_rng(0)
    F, T = rng.normal(size=3), rng.normal(size=3)
    v, om = geo.rigid_body_motion(pos, forces=np.stack([np.zeros(3), F]), torques=np.stack([np.zeros(3), T]))
    d = RI - RJ
    want_v = v[0] - gu.mu_tt(d, B, ETA) @ F - gu.mu_tr(d, B, ETA) @ T
    want_w = om[0] - gu.mu_rt(d, B, ETA) @ F - gu.mu_rr(d, B, ETA) @ T
    got_v = image_block("tt", RI, RJ, B, ETA, w_fs, w_wall) @ F + image_block("tr", RI, RJ, B, ETA, w_fs, w_wall) @ T
    got_w = image_block("rt", RI, RJ, B, ETA, w_fs, w_wall) @ F + image_block("rr", RI, RJ, B, ETA, w_fs, w_wall) @ T
    assert np.allclose(got_v, want_v, rtol=1e-12, atol=1e-15)
    assert np.allclose(got_w, want_w, rtol=1e-12, atol=1e-15)
    for mode in ("2s", "3t", "3a", "3s", "4a"):
        p = np.array([[0.3, 0.5, -0.8]]) / np.linalg.norm([0.3, 0.5, -0.8])
        one = particles.SlipModes.uniaxial(np.stack([p[0], p[0]]), **{"V" + mode: np.array([0.0, 1.0])})
        v, om = geo.rigid_body_motion(pos, modes=one)
        t = one.full(mode)[1]
        gv, gw = image_propulsion(mode, RI, RJ, t, B, ETA, spec, MODE_RANK[mode])
        assert np.allclose(gv + gu.propulsion_t(mode, d, t, B), v[0], rtol=1e-10, atol=1e-14), mode
        assert np.allclose(gw + gu.propulsion_r(mode, d, t, B), om[0], rtol=1e-10, atol=1e-14), mode


@pytest.mark.parametrize("name", GEOMETRIES)
def test_at_fixed_image_offset_the_kernels_are_quadratic_in_the_source_height(name):
    """R = ri - M rj fixed, h = rj_z varied: the third differences in h vanish (degree <= 2), the second do not."""
    w_fs, w_wall, spec = boundary_parts(GEOMETRIES[name])
    R = np.array([1.1, -0.6, 5.0])
    hs = np.array([1.0, 1.5, 2.0, 2.5])
    rj = np.stack([np.zeros(4), np.zeros(4), hs], -1)
    ri = R + rj * np.array([1.0, 1.0, -1.0])  # R = ri - M rj
    tt = image_block("tt", ri, rj, B, ETA, w_fs, w_wall)
    p = np.array([0.3, 0.5, -0.8]) / np.linalg.norm([0.3, 0.5, -0.8])
    t = particles.SlipModes.uniaxial(p[None], V3s=1.0).full("3s")[0]
    v3s = image_propulsion("3s", ri, rj, t, B, ETA, spec, 3)[0]
    for k in (tt, v3s):
        third = k[3] - 3 * k[2] + 3 * k[1] - k[0]
        second = k[2] - 2 * k[1] + k[0]
        assert np.abs(third).max() < 1e-12 * np.abs(k).max()
        if name != "free_surface":  # the mirror image does not depend on h at fixed R at all
            assert np.abs(second).max() > 1e-4 * np.abs(k).max()
