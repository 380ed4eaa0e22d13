"""The 3D pair term in the half space above a plane boundary (issue 12): the image part as one polynomial-in-height
FFT convolution (closures.images) inside closures.pair.FixedOrientationPair.

The reference is independent of the convolution: the geometry's own many-sphere motion
(``Wall.rigid_body_motion``: Swan & Brady blocks, the compiled image kernel of every slip mode; ``FreeSurface``:
the mirror system; ``FluidInterface``: their weighted sum) for spheres placed at the cell centres, carrying the
cell's sources (force ``(F rho - kT grad rho) dV``, slip amplitudes ``rho dV``). The midpoint rule of the pair
integral is exactly that sum (the own cell enters with the one-body mobility, = bulk + self image).
"""

import numpy as np
import pde
import pytest

import particles
from closures.images import ImageConvolution
from closures.pair import FixedOrientationPair, _gradient

B, ETA, KT = 1.0, 1 / (6 * np.pi), 0.8
BOUNDARIES = {"wall": particles.Wall(B, ETA), "free_surface": particles.FreeSurface(B, ETA),
              "interface": particles.FluidInterface(B, ETA, 0.7)}
SLIP = {"V2s": 1.0, "V3t": 0.7, "V3a": 0.4, "V3s": -0.5, "V4a": 0.3}


def _reference(geo, grid, rho, force, slip=None, p=None):
    """U (3, nx, ny, nz) from ``geo.rigid_body_motion`` of one sphere per cell centre."""
    c = np.stack(np.meshgrid(*grid.axes_coords, indexing="ij"), -1).reshape(-1, 3)
    dv = float(np.prod(grid.discretization))
    grad = np.stack(_gradient(rho, grid.discretization))
    f = (force * rho - KT * grad).reshape(3, -1).T * dv
    modes = None
    if slip:
        w = rho.ravel() * dv
        modes = particles.SlipModes.uniaxial(np.broadcast_to(p, c.shape), **{k: v * w for k, v in slip.items()})
    v, _ = geo.rigid_body_motion(c, forces=f, modes=modes)
    return v.T.reshape((3,) + grid.shape)


@pytest.mark.parametrize("name", BOUNDARIES)
def test_mobility_part_equals_the_geometry_many_body_sum(name):
    """Forces and the Brownian term on overlapping cells (spacing 1.2 b, 1 b): the direct part's overlap forms and
    the images at every pair of heights, against rigid_body_motion to 1e-12."""
    geo = BOUNDARIES[name]
    grid = pde.CartesianGrid([(-3.6, 3.6), (-3.0, 3.0), (1.0, 6.0)], [6, 6, 5])
    rng = np.random.default_rng(3)
    rho = rng.random(grid.shape)
    force = np.zeros((3,) + grid.shape)
    force[0], force[2] = 0.3, -1.0
    pair = FixedOrientationPair(geo, kT=KT, grid=grid, closure="mean_field", supersample=1)
    u = pair.velocity(rho, force) / pair.closure.pair_factor
    ref = _reference(geo, grid, rho, force)
    assert np.abs(u - ref).max() < 1e-12 * np.abs(ref).max()
    # the images matter: without them (the unbounded pair term on the same grid) the result is far off
    bulk = FixedOrientationPair(particles.Unbounded(B, ETA), kT=KT, grid=grid, closure="mean_field", supersample=1)
    assert np.abs(bulk.velocity(rho, force) / pair.closure.pair_factor - ref).max() > 0.05 * np.abs(ref).max()


@pytest.mark.parametrize("name", BOUNDARIES)
def test_every_slip_mode_equals_the_geometry_many_body_sum(name):
    """All five slip modes of a tilted fixed orientation, cells 2.1 b apart (no direct pair is cut at r < 2b), the
    own cell's image included (a lone swimmer's self-propulsion by its image): to 1e-12."""
    geo = BOUNDARIES[name]
    grid = pde.CartesianGrid([(-6.3, 6.3), (-4.2, 4.2), (1.0, 9.4)], [6, 4, 4])
    rho = np.random.default_rng(4).random(grid.shape)
    p = np.array([0.3, -0.2, 0.9])
    p /= np.linalg.norm(p)
    pair = FixedOrientationPair(geo, kT=KT, grid=grid, closure="mean_field", supersample=1, slip=SLIP, orientation=p)
    zero = np.zeros((3,) + grid.shape)
    u = pair.velocity(rho, zero) / pair.closure.pair_factor
    ref = _reference(geo, grid, rho, zero, SLIP, p)
    assert np.abs(u - ref).max() < 1e-12 * np.abs(ref).max()


def test_the_quadratic_in_height_is_checked():
    """A kernel that is cubic in the source height cannot be split into three convolutions: refused."""
    def cubic(ri, rj):
        return (rj[..., 2] ** 3)[..., None, None] * np.ones(ri.shape[:-1] + (1, 1))

    def quadratic(ri, rj):
        return (1 + rj[..., 2] ** 2 + ri[..., 0] ** 2)[..., None, None] * np.ones(ri.shape[:-1] + (1, 1))

    with pytest.raises(ValueError, match="not quadratic in the source height"):
        ImageConvolution(cubic, (3, 3, 3), (1.0, 1.0, 1.0), 1.0)
    conv = ImageConvolution(quadratic, (3, 2, 4), (1.0, 0.5, 0.7), 1.3)
    s = np.random.default_rng(0).random((1, 3, 2, 4))
    x, y, z = np.meshgrid((np.arange(3) + 0.5), (np.arange(2) + 0.5) * 0.5, 1.3 + (np.arange(4) + 0.5) * 0.7,
                          indexing="ij")
    want = np.zeros((3, 2, 4))
    for idx in np.ndindex(3, 2, 4):
        want[idx] = ((1 + z**2 + (x[idx] - x) ** 2) * s[0]).sum() * 0.35
    assert np.allclose(conv(s)[0], want, rtol=1e-12)


def test_half_space_refusals():
    wall = BOUNDARIES["wall"]
    grid = pde.CartesianGrid([(-3, 3), (-3, 3), (1.0, 5.0)], [4, 4, 4])
    with pytest.raises(ValueError, match=r"closure 'excluded_volume' next to a plane boundary: .* only "
                                         r"closure='mean_field'"):
        FixedOrientationPair(wall, kT=1.0, grid=grid, closure="excluded_volume")
    low = pde.CartesianGrid([(-3, 3), (-3, 3), (0.5, 5.0)], [4, 4, 4])
    with pytest.raises(ValueError, match=r"lower edge z = 0.5 must be >= b = 1"):
        FixedOrientationPair(wall, kT=1.0, grid=low)
    per = pde.CartesianGrid([(-3, 3), (-3, 3), (1.0, 5.0)], [4, 4, 4], periodic=True)
    with pytest.raises(ValueError, match="free-space grid"):
        FixedOrientationPair(wall, kT=1.0, grid=per)
