import numpy as np
import pytest

from particles import configurations


@pytest.mark.parametrize("make", [configurations.random_sequential, configurations.jittered_lattice])
def test_non_overlapping_at_the_requested_volume_fraction(make):
    pos = make(300, 0.1, radius=1.5, rng=3)
    assert pos.shape == (300, 3)
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2) + np.eye(300) * 1e9
    assert d.min() > 2 * 1.5
    side = (300 * 4 / 3 * np.pi * 1.5**3 / 0.1) ** (1 / 3)
    assert pos.min() >= 0 and pos.max() <= side
    with pytest.raises(ValueError, match="phi must be < 0.38"):
        make(10, 0.5)
