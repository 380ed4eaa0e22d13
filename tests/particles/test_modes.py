import numpy as np
import pytest

from particles import SlipModes
from particles.harmonics import harmonic
from particles.harmonics import expansion_norm
from particles.modes import project_surface_field
from particles.quadrature import sphere_quadrature, surface_average

Z = np.array([[0.0, 0.0, 1.0]])


def _spherical(nodes):
    c = nodes[:, 2]
    s = np.sqrt(1 - c**2)
    phi = np.arctan2(nodes[:, 1], nodes[:, 0])
    e_r = nodes
    e_t = np.stack([c * np.cos(phi), c * np.sin(phi), -s], axis=1)
    e_p = np.stack([-np.sin(phi), np.cos(phi), np.zeros_like(phi)], axis=1)
    return c, s, e_r, e_t, e_p


def _components(v, nodes):
    _, _, e_r, e_t, e_p = _spherical(nodes)
    return (np.einsum("qa,qa->q", v, e_r), np.einsum("qa,qa->q", v, e_t), np.einsum("qa,qa->q", v, e_p))


NODES, W = sphere_quadrature(12)


def test_table_slip_velocity_rows_2s_3a_4a():
    """Appendix table `tab:Slip-velocity-on` with p = z: rows 2s, 3a, 4a hold exactly as printed."""
    c, s, *_ = _spherical(NODES)
    v0 = 1.7
    cases = {
        "2s": (v0 * (2 / 3 - s**2), -0.5 * v0 * np.sin(2 * np.arccos(c)), 0 * c),
        "3a": (0 * c, 0 * c, v0 / 18 * 2 * s * c),
        "4a": (0 * c, 0 * c, v0 / 60 * s * (c**2 - 1 / 5)),
    }
    for mode, want in cases.items():
        m = SlipModes.uniaxial(Z, **{"V" + mode: v0})
        got = _components(m.slip(NODES)[0], NODES)
        for g, w_ in zip(got, want):
            np.testing.assert_allclose(g, w_, atol=1e-13)


def test_table_rows_3t_and_3s_as_corrected():
    """The printed 3t row (v_rho = v_theta = V0 cos/sin /45) is not of the form c Y2(n).p of eq.
    `slip-truncation` (which forces v_rho = 2 v_theta-amplitude); v_theta = V0 sin/45 holds and v_rho is
    2 V0 cos/45. The printed 3s row is not of the form V^(3s):Y2/6 either; the expansion gives
    v_rho = V0 cos(cos^2 - 3/5)/6, v_theta = -V0 sin(cos^2 - 1/5)/6."""
    c, s, *_ = _spherical(NODES)
    v0 = 0.9
    vr, vt, vp = _components(SlipModes.uniaxial(Z, V3t=v0).slip(NODES)[0], NODES)
    np.testing.assert_allclose(vt, v0 * s / 45, atol=1e-13)
    np.testing.assert_allclose(vr, 2 * v0 * c / 45, atol=1e-13)
    np.testing.assert_allclose(vp, 0, atol=1e-13)
    assert not np.allclose(vr, v0 * c / 45)  # the printed v_rho
    vr, vt, vp = _components(SlipModes.uniaxial(Z, V3s=v0).slip(NODES)[0], NODES)
    np.testing.assert_allclose(vr, v0 * c * (c**2 - 3 / 5) / 6, atol=1e-13)
    np.testing.assert_allclose(vt, -v0 * s * (c**2 - 1 / 5) / 6, atol=1e-13)
    np.testing.assert_allclose(vp, 0, atol=1e-13)


def test_explicit_fields_equal_general_expansion(rng):
    """Eq. `slip-truncation` fields = sum_l V^(l).Y^(l-1)/((l-1)!(2l-3)!!) with our decomposition."""
    p = rng.normal(size=(3, 3))
    m = SlipModes.uniaxial(p, vs=0.3, ws=1.1, V2s=-2, V3t=0.5, V3a=1.2, V3s=0.7, V4a=-0.4, radius=1.5)
    total = 0.0
    for l in range(1, 5):
        v = m.reducible(l)
        idx = "bcd"[: l - 1]
        total = total + np.einsum(f"ia{idx},q{idx}->iqa", v, harmonic(NODES, l - 1)) / expansion_norm(l)
    np.testing.assert_allclose(m.slip(NODES), total, atol=1e-13)


def test_surface_field_round_trip(rng):
    modes = SlipModes(
        V1s=rng.normal(size=(2, 3)), V2a=rng.normal(size=(2, 3)), V3t=rng.normal(size=(2, 3)),
        V2s=SlipModes.uniaxial(rng.normal(size=(2, 3)), V2s=1.0).full("2s"),
        V3s=SlipModes.uniaxial(rng.normal(size=(2, 3)), V3s=2.0).full("3s"),
    )
    back = SlipModes.from_surface_field(modes.slip(NODES), NODES, W)
    for mode in ("1s", "2a", "2s", "3t", "3a", "3s", "4a"):
        np.testing.assert_allclose(back.compact(mode), modes.compact(mode), atol=1e-12)
    parts = project_surface_field(modes.slip(NODES), NODES, W)
    for extra in ("2t", "4s", "4t"):
        np.testing.assert_allclose(parts[extra], 0, atol=1e-12)


def test_one_body_laws_by_quadrature(rng):
    """eq. `one-body`: 4 pi b^2 V^A = -Int v dS, 4 pi b^2 Omega^A = -(3/2b^2) Int rho x v dS."""
    b = 2.5
    m = SlipModes.uniaxial(rng.normal(size=(4, 3)), vs=1.3, ws=-0.8, V2s=1, V3t=2, V3a=3, V3s=4, V4a=5, radius=b)
    v = m.slip(NODES)
    va = -surface_average(v, W, axis=1)
    wa = -1.5 / b**2 * surface_average(np.cross(b * NODES[None], v), W, axis=1)
    np.testing.assert_allclose(va, m.active_velocity(), atol=1e-12)
    np.testing.assert_allclose(wa, m.active_angular_velocity(b), atol=1e-12)
    p = m.compact("1s") / -1.3
    np.testing.assert_allclose(m.active_angular_velocity(b), -0.8 * p, atol=1e-12)


def test_squirmer_B1_and_B2():
    """Tangential squirmer u_theta = B1 sin + B2 sin cos: V = 2 B1/3, V^(2s) = -(3/5) B2 Y2(p)
    (so its stresslet -(20/3) pi eta b^2 V^(2s) = 4 pi eta b^2 B2 Y2(p), Ishikawa et al. 2006),
    V^(3t) = 15 B1 p."""
    b1, b2 = 0.8, -1.9
    c, s, _, e_t, _ = _spherical(NODES)
    v = (b1 * s + b2 * s * c)[:, None] * e_t
    m = SlipModes.from_surface_field(v[None], NODES, W)
    np.testing.assert_allclose(m.active_velocity()[0], [0, 0, 2 * b1 / 3], atol=1e-13)
    np.testing.assert_allclose(m.full("2s")[0], -0.6 * b2 * harmonic(Z[0], 2), atol=1e-13)
    np.testing.assert_allclose(m.full("3t")[0], [0, 0, 15 * b1], atol=1e-12)


def test_bad_input():
    with pytest.raises(ValueError, match="V2s must be symmetric"):
        SlipModes(V2s=np.array([[[0, 1, 0], [0, 0, 0], [0, 0, 0]]], float))
    with pytest.raises(ValueError, match="V2s must be traceless"):
        SlipModes(V2s=np.eye(3)[None])
    with pytest.raises(ValueError, match="V3s must be traceless"):
        t = np.zeros((1, 3, 3, 3))
        for i in range(3):
            t[0, 0, i, i] = t[0, i, 0, i] = t[0, i, i, 0] = 1.0
        SlipModes(V3s=t)
    with pytest.raises(ValueError, match=r"V3t must have shape \(2, 3\)"):
        SlipModes(V3t=np.zeros((2, 2)))
    with pytest.raises(ValueError, match="V1s must be finite"):
        SlipModes(V1s=[[0, np.nan, 0]])
    with pytest.raises(ValueError, match="needs radius"):
        SlipModes.uniaxial(Z, ws=1.0)
    with pytest.raises(ValueError, match="orientations must be non-zero"):
        SlipModes.uniaxial([[0, 0, 0]], vs=1.0)
    with pytest.raises(ValueError, match="unknown slip mode"):
        SlipModes(n=1).full("5s")
    with pytest.raises(ValueError, match=r"vs must have shape \(2,\)"):
        SlipModes.uniaxial(np.ones((2, 3)), vs=[1, 2, 3])
