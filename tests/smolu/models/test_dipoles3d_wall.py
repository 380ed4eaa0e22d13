"""Fixed-orientation dipoles in a spherical confinement above a plane boundary (issue 12: the 3D half-space model
with the image kernels). One-body: with p = z_hat the zero-flux state is exact,

    rho ~ exp(-U/kT + Int^z [v0 + V^img_z(z')] / (kT mu_perp(z')) dz'),

(the drift v0 p + V^img(z) is along z and depends on z only, mu(z) = diag(mu_par, mu_par, mu_perp)), so the
model's mu(z) at the faces, its flux form and the lone swimmer's image propulsion are checked against it at two
resolutions (second order). The pair term with images is checked exactly in tests/closures/test_images.py."""

import numpy as np
import pytest

import particles
import particles.fields as F
from closures import registry
from smolu.models.dipoles3d import ConfinedDipoles3D

B, ETA, KT = 1.0, 1 / (6 * np.pi), 1.0
CONF = F.SphericalConfinement(2.0, 2.0, centre=(0.0, 0.0, 4.5))  # z in about [1.9, 7.1]


def _grid(n):
    return ConfinedDipoles3D.make_grid([(-3.5, 3.5), (-3.5, 3.5), (1.0, 8.0)], [n, n, n])


def _exact(geo, grid, v0, slip=None):
    """The zero-flux density at the cell centres (module docstring), unit mass."""
    p = np.array([0.0, 0.0, 1.0])

    zc = grid.axes_coords[2]
    # Gauss-Legendre (8 nodes) on each interval between cell centres: one vectorised call of the geometry
    x, w = np.polynomial.legendre.leggauss(8)
    a, b = zc[:-1, None], zc[1:, None]
    z = 0.5 * (b - a) * x + 0.5 * (a + b)
    pos = np.zeros((z.size, 3))
    pos[:, 2] = z.ravel()
    v = np.full(z.size, v0)
    if slip:
        v = v + geo.self_propulsion(pos, particles.SlipModes.uniaxial(np.broadcast_to(p, pos.shape), **slip))[0][:, 2]
    f = (v / (KT * geo.self_mobility(pos)[:, 2, 2])).reshape(z.shape)
    phi = np.concatenate([[0.0], np.cumsum((0.5 * (b - a) * f * w).sum(axis=1))])
    X = np.stack(np.meshgrid(*grid.axes_coords, indexing="ij"), -1)
    u = CONF.energy(X.reshape(-1, 1, 3), None).reshape(grid.shape)
    rho = np.exp(-u / KT + phi[None, None, :])
    return rho / (rho.sum() * np.prod(grid.discretization))


CASES = {"passive": (0.0, None), "active": (0.6, None), "pusher": (0.6, {"V2s": 2.0}), "puller": (0.6, {"V2s": -2.0})}


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("name", ["wall", "free_surface"])
def test_one_body_steady_state_is_the_exact_zero_flux_state(name, case):
    geo = {"wall": particles.Wall(B, ETA), "free_surface": particles.FreeSurface(B, ETA)}[name]
    v0, slip = CASES[case]
    closure = registry.get("mean_field", n_particles=20) if slip else None
    errs, ctrl = [], []
    for n in (14, 21):
        grid = _grid(n)
        eq = ConfinedDipoles3D(geo, kT=KT, v0=v0, fields=CONF, closure=closure, slip=slip)
        rho = eq.one_body_steady_state(grid, 1.0)
        want = _exact(geo, grid, v0, slip)
        errs.append(np.abs(rho - want).max() / want.max())
        # control: the bulk one-body mobility and no image propulsion (what a bulk model would give)
        bulk = _exact(particles.Unbounded(B, ETA), grid, v0)
        ctrl.append(np.abs(rho - bulk).max() / want.max())
    assert errs[1] < 0.02, errs
    assert errs[0] / errs[1] > 1.8, errs  # second order: (21/14)^2 = 2.25
    if case != "passive":  # the equilibrium does not depend on the mobility
        assert ctrl[1] > 5 * errs[1], (ctrl, errs)


def test_pushers_normal_to_a_wall_are_pushed_off_it_pullers_drawn_in():
    """Berke et al. (2008): a force dipole normal to the wall moves along the normal, away from it for a pusher
    (V2s > 0) and towards it for a puller (u_z ~ 1/h^2, twice the parallel dipole's attraction, measured
    h^2 u_z -> 0.624 and -0.312 at h = 30 b for V2s = 1); the cloud's mean height follows (measured on 14^3:
    <z> = 5.934 pushers, 5.858 without slip, 5.769 pullers)."""
    import pde

    geo = particles.Wall(B, ETA)
    grid = _grid(14)
    mean_z = {}
    for case in ("active", "pusher", "puller"):
        v0, slip = CASES[case]
        closure = registry.get("mean_field", n_particles=20) if slip else None
        eq = ConfinedDipoles3D(geo, kT=KT, v0=v0, fields=CONF, closure=closure, slip=slip)
        mean_z[case] = eq.moments(pde.ScalarField(grid, eq.one_body_steady_state(grid, 1.0)))["mean_z"]
    assert mean_z["pusher"] > mean_z["active"] + 0.05 > mean_z["puller"] + 0.1, mean_z
