"""GSD and extended XYZ written by smolu read back with the format's own reader (gsd.hoomd) equal to the input."""

import gsd.hoomd
import numpy as np
import pytest

from particles.brownian import export as X


def _config(frames=3, n=5, seed=0):
    rng = np.random.default_rng(seed)
    pos = rng.normal(size=(frames, n, 3)) * 4
    ori = rng.normal(size=(frames, n, 3))
    return pos, ori / np.linalg.norm(ori, axis=-1, keepdims=True)


def test_quaternions_rotate_the_body_axis_onto_p():
    _, ori = _config()
    q = X.quaternion_from_vector(ori)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-14)
    np.testing.assert_allclose(X.vector_from_quaternion(q), ori, atol=1e-13)
    for p in ([-1.0, 0, 0], [1.0, 0, 0], [0, 0, 1.0]):
        np.testing.assert_allclose(X.vector_from_quaternion(X.quaternion_from_vector(p)), p, atol=1e-14)


def test_gsd_reads_back_with_gsd_hoomd(tmp_path):
    pos, ori = _config()
    X.write_gsd(tmp_path / "a.gsd", pos, ori, box=[20.0, 20.0, 20.0], times=[0.0, 0.5, 1.0], steps=[0, 50, 100])
    with gsd.hoomd.open(str(tmp_path / "a.gsd"), mode="r") as f:
        assert len(f) == 3
        for i, frame in enumerate(f):
            assert frame.particles.N == 5 and frame.configuration.step == 50 * i
            np.testing.assert_array_equal(frame.particles.position, pos[i].astype(np.float32))
            np.testing.assert_allclose(X.vector_from_quaternion(frame.particles.orientation), ori[i], atol=1e-6)
            np.testing.assert_array_equal(frame.log["particles/orientation_vector"], ori[i])
            assert frame.log["time"][0] == 0.5 * i
            np.testing.assert_array_equal(frame.configuration.box[:3], [20.0, 20.0, 20.0])


def test_gsd_default_box_holds_the_particles_and_2d(tmp_path):
    pos, ori = _config(frames=1)
    pos[..., 2] = 0
    X.write_gsd(tmp_path / "b.gsd", pos, ori, dimensions=2)
    with gsd.hoomd.open(str(tmp_path / "b.gsd"), mode="r") as f:
        frame = f[0]
        assert frame.configuration.dimensions == 2 and frame.configuration.box[2] == 0
        assert np.all(np.abs(frame.particles.position[:, :2]) < np.asarray(frame.configuration.box[:2]) / 2)


def test_xyz_round_trip(tmp_path):
    pos, ori = _config()
    X.write_xyz(tmp_path / "a.xyz", pos, ori, times=[0.0, 0.5, 1.0])
    p, o, t = X.read_xyz(tmp_path / "a.xyz")
    np.testing.assert_array_equal(p, pos)
    np.testing.assert_array_equal(o, ori)
    np.testing.assert_array_equal(t, [0.0, 0.5, 1.0])
    header = (tmp_path / "a.xyz").read_text().splitlines()[1]
    assert "Properties=species:S:1:pos:R:3:orientation:R:3" in header and 'pbc="F F F"' in header


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="positions must have shape"):
        X.write_xyz("x.xyz", np.zeros((3, 2)).reshape(3, 2, 1))
    with pytest.raises(ValueError, match="orientations must have the shape"):
        X.write_gsd("x.gsd", np.zeros((1, 2, 3)), np.zeros((1, 3, 3)))
    with pytest.raises(ValueError, match="box must be"):
        X.write_gsd("x.gsd", np.zeros((1, 2, 3)), box=[1.0, -1.0, 1.0])
