"""3D active Brownian particles that depend on the height z and on ``u = cos theta = p . z_hat`` only
(axisymmetric about the vertical): sedimentation above a wall, with gravity and bottom heaviness.

.. math::
    \\partial_t c = -\\partial_z [(v_0 u + \\mu_T F_z) c - D_T \\partial_z c]
                    - \\partial_u [\\mu_R T_0 (1 - u^2) c - D_R (1 - u^2) \\partial_u c],

with ``c(z, u)`` the density per unit height and unit u (the axisymmetric Laplace-Beltrami operator is
``d_u (1 - u^2) d_u``; the bottom-heavy torque ``T0 p x z_hat`` turns p at ``du/dt = mu_R T0 (1 - u^2)``),
``F_z = -w`` (buoyant weight). The symmetry allows the fields :class:`particles.fields.Gravity` along -z (or a
:class:`~particles.fields.ConstantForce` along z), :class:`~particles.fields.BottomHeavy`, and soft steric walls
along z (:class:`~particles.fields.HarmonicWall`, :class:`~particles.fields.SoftWalls` with ``axis=2``, its
aligning torque included); others are refused.
z is closed by no-flux walls at the grid ends; the faces ``u = +-1`` carry no flux because ``1 - u^2 = 0``.
Finite volumes (:mod:`smolu.numerics.fv`), compiled sparse product, direct sparse steady state.

**Plane boundaries** (a geometry with ``uniform = False``: :class:`particles.FreeSurface`, ``Wall``,
``FluidInterface``; the boundary is z = 0, the fluid z > 0). The grid must lie in ``z >= b`` (sphere centres
above the boundary) and every coefficient becomes the one-body one of a lone sphere at height z,
from the geometry (:meth:`~particles.geometry.Geometry.self_mobility`, ``self_propulsion``):

.. math::
    \\partial_t c = -\\partial_z [(\\mu_\\perp(z) F_z + V_z(z, u)) c - k_BT \\mu_\\perp(z) \\partial_z c]
        - \\partial_u [(\\mu^R_\\parallel(z) ((T \\times p) \\cdot \\hat z) + \\dot u^A(z, u)) c
                        - k_BT \\mu^R_\\parallel(z) (1 - u^2) \\partial_u c],

``mu_perp = mu^TT_zz``, ``mu^R_par = mu^RR_xx = mu^RR_yy`` (rotations about z leave u unchanged, so
``mu^RR_zz`` drops out; for an in-plane torque such as the bottom-heavy one ``(T x p) . z_hat = T0 (1 - u^2)``),
``(V, Omega)`` the rigid-body motion of a lone swimmer of orientation ``p`` at height z from its slip (``v0`` and
the ``slip`` amplitudes, :meth:`particles.SlipModes.uniaxial`), ``u_dot^A = (Omega x p) . z_hat``: the image of
its own flow makes pushers, pullers and source dipoles turn and drift near the boundary. The force-rotation
couplings of the plane (``mu^RT``, ``mu^TR``) map z-forces to no rotation and in-plane torques to in-plane
velocities, which the axisymmetric density does not see (x, y are integrated out).

Why the flux is ``J = v c - D(z) dc/dz`` (divergence form, D inside the first derivative only): the particles
obey the Ito SDE ``dz = [mu_perp F_z + V_z + kT d mu_perp/dz] dt + sqrt(2 kT mu_perp) dW``, whose spurious
drift ``kT div(mu)`` (:meth:`~particles.geometry.Geometry.self_mobility_divergence`) is required for detailed
balance. Its Fokker-Planck equation ``dc/dt = -d_z[(mu_perp F_z + V_z + kT mu_perp') c] + d_z^2 (kT mu_perp c)``
has ``d_z(D c) = D' c + D c'`` with ``D' = kT mu_perp'``: the drift cancels and ``J = (mu_perp F_z + V_z) c -
D c'``. So a passive sphere relaxes at a rate set by mu_perp(z) but its steady state is the Boltzmann law
``exp(-U/kT)``, independent of mu(z); on the grid the central face balance ``c_{i+1}/c_i = (1 + h F/(2kT))/(1 -
h F/(2kT))`` does not contain mu either. The rotational mobility depends on z only, so the orientation diffusion
adds no drift in z (the divergence runs over translational columns, and the RT columns have none for a plane).
The coefficients are evaluated at the faces: ``mu_perp, F_z, V_z`` at the z faces ``(z_f, u_c)``, ``mu^R_par,
T, Omega`` at the u faces ``(z_c, u_f)``.
"""

from __future__ import annotations

import numpy as np
import pde

from ..numerics.fv import flux_matrix
from .base import SparseModel

__all__ = ["ABPHeight3D", "make_height_grid"]

_ACCEPTS = ("static Gravity along -z (or ConstantForce along z), BottomHeavy, HarmonicWall and SoftWalls(axis=2) "
            "fields")


def make_height_grid(z_bounds, shape) -> pde.CartesianGrid:
    """Grid over (z, u in [-1, 1]); ``shape = (nz, nu)``; both axes closed (alias of :meth:`ABPHeight3D.make_grid`)."""
    if len(shape) != 2 or min(shape) < 3:
        raise ValueError(f"shape must be (nz, nu) with every entry >= 3, got {shape}")
    return ABPHeight3D.make_grid((z_bounds,), shape)


def _orientations(u) -> np.ndarray:
    """Unit vectors ``p = (sqrt(1 - u^2), 0, u)`` (..., 3) of the polar cosines u (the azimuth drops out)."""
    u = np.asarray(u, float)
    return np.stack([np.sqrt(np.clip(1 - u**2, 0.0, None)), np.zeros_like(u), u], axis=-1)


def _turn(w, p) -> np.ndarray:
    """``du/dt = ((w x p) . z_hat)`` of an angular velocity w: the rate of change of u = p_z."""
    return w[..., 0] * p[..., 1] - w[..., 1] * p[..., 0]



def _axial_nematic(u2: float) -> np.ndarray:
    """``<p p> - I/3`` (3, 3) of orientations distributed symmetrically about z, from ``<u^2> = <p_z^2>``."""
    q = u2 - 1.0 / 3.0
    return np.diag([-q / 2, -q / 2, q])

class ABPHeight3D(SparseModel, name="height3d"):
    """Axisymmetric 3D ABPs ``c(z, u)`` (module docstring).

    Args:
        geometry: the fluid: a bulk one (``uniform``: ``mu_t``, ``mu_r``) or a plane boundary at z = 0
            (``uniform = False``: the one-body mobilities and the lone-swimmer propulsion at each height; the grid
            must lie in ``z >= b``). kT > 0. v0: self-propulsion speed. fields: Gravity along -z (buoyant weight
            w, sedimentation speed ``v_s = mu_T w``), BottomHeavy (T0), soft steric walls along z (HarmonicWall,
            SoftWalls with ``axis=2``). scheme: ``"central"`` (default) or ``"upwind"``.
        slip: the higher uniaxial slip amplitudes ``{"V2s", "V3t", "V3a", "V3s", "V4a"}`` [velocity] (as the
            integrators' ``slip=``, :meth:`particles.SlipModes.uniaxial`). A lone sphere moves and turns by them
            only through its image next to a boundary; in a bulk fluid they do not move it (no effect).
    """

    default_scheme = "central"
    n_spatial = 1
    orientation_axes = (((-1.0, 1.0), False),)
    min_cells = 3
    rotates = False
    #: the model takes position-dependent (plane-boundary) geometries (``geometry.uniform = False``)
    nonuniform_geometry = True

    def __init__(self, geometry, *, kT: float, v0: float = 0.0, omega: float = 0.0, fields=None, closure=None,
                 scheme: str | None = None, slip=None):
        super().__init__(geometry, kT=kT, v0=v0, omega=omega, fields=fields, closure=closure, scheme=scheme)
        from particles.fields import BottomHeavy, ConstantForce, HarmonicWall, SoftWalls

        self.weight, self.T0 = 0.0, 0.0
        self.walls = []
        for f in self.field_parts():
            if f.time_dependent:
                self._refuse_fields(_ACCEPTS)
            if isinstance(f, ConstantForce) and f.force[0] == 0 and f.force[1] == 0:
                self.weight += -f.force[2]
            elif isinstance(f, BottomHeavy):
                self.T0 += f.T0
            elif isinstance(f, HarmonicWall) or (isinstance(f, SoftWalls) and f.axis == 2):
                self.walls.append(f)
            else:
                self._refuse_fields(_ACCEPTS)
        self.slip = self._check_slip(slip)
        self.uniform = bool(getattr(geometry, "uniform", True))
        # the bulk fluid without walls keeps its closed-form coefficients (constant mobilities)
        self._bulk = self.uniform and not self.walls

    @staticmethod
    def _check_slip(slip) -> dict:
        from particles.brownian.integrators import SLIP_MODES

        if slip is None:
            return {}
        if not isinstance(slip, dict):
            raise ValueError(f"slip must be a dict of uniaxial mode amplitudes {list(SLIP_MODES)}, got {slip!r}")
        out = {}
        for k, v in slip.items():
            if k not in SLIP_MODES:
                raise ValueError(f"slip: unknown mode {k!r}; the modes are {list(SLIP_MODES)} (self-propulsion is v0)")
            try:
                x = float(v)
            except (TypeError, ValueError):
                x = float("nan")
            if not np.isfinite(x):
                raise ValueError(f"slip[{k!r}] must be a finite number, got {v!r}")
            if x:
                out[k] = x
        return out

    # ------------------------------------------------------------------ grid checks
    def check_grid(self, grid) -> None:
        """ValueError unless the z grid lies where the geometry admits sphere centres (``z >= b`` above a plane
        boundary); nothing to check in a bulk fluid."""
        z0 = float(grid.axes_bounds[0][0])
        gap = float(self.geometry.clearance(np.array([[0.0, 0.0, z0]]))[0])
        if not gap >= 0:
            b = z0 - gap
            raise ValueError(f"the z grid must lie in z >= b = {b:g} for {type(self.geometry).__name__} (the "
                             f"boundary is z = 0 and sphere centres need height h >= b); the grid starts at z = {z0:g}")

    def initial_state(self, grid, kind: str = "uniform", **kw):
        if not self._bulk:
            self.check_grid(grid)
        return super().initial_state(grid, kind, **kw)

    # ------------------------------------------------------------------ coefficients
    def _coefficients(self, grid):
        """``(vz, vu, dz, du)`` at the faces from the geometry's one-body motion (module docstring), cached per
        grid."""
        key = (id(grid), tuple(grid.shape), tuple(map(tuple, grid.axes_bounds)))
        cache = self.__dict__.setdefault("_coefficient_cache", {})
        if key in cache:
            return cache[key]
        self.check_grid(grid)
        (z0, _), (u0, _) = grid.axes_bounds
        nz, nu = grid.shape
        hz, hu = grid.discretization
        zc, uc = grid.axes_coords
        zf, uf = z0 + hz * np.arange(nz + 1), u0 + hu * np.arange(nu + 1)
        uf[-1] = min(uf[-1], 1.0)
        pc, pf = _orientations(uc), _orientations(uf)

        def points(z):
            out = np.zeros((len(z), 3))
            out[:, 2] = z
            return out

        geo = self.geometry
        mu_perp = geo.self_mobility(points(zf))[:, 2, 2]  # mu^TT_zz at the z faces
        mu_rot = geo.self_mobility(points(zc))[:, 3, 3]  # mu^RR_xx at the z cells (the u faces)
        force, _ = self.forces_torques(points(zf)[:, None, :], pc[None, :, :])  # (nz + 1, nu, 3)
        _, torque = self.forces_torques(points(zc)[:, None, :], pf[None, :, :])  # (nz, nu + 1, 3)
        vz = mu_perp[:, None] * force[..., 2]
        vu = mu_rot[:, None] * _turn(torque, pf[None])
        if self.v0 or self.slip:
            V, _ = self.lone_swimmer(zf, pc)
            _, W = self.lone_swimmer(zc, pf)
            vz = vz + V[..., 2]
            vu = vu + _turn(W, pf[None])
        vu[:, [0, -1]] = 0.0  # p = +-z_hat: no turning, and 1 - u^2 = 0 closes the faces
        dz = np.broadcast_to(self.kT * mu_perp[:, None], (nz + 1, nu))
        du = self.kT * mu_rot[:, None] * (1 - uf**2)[None, :]
        cache.clear()
        cache[key] = (vz, vu, dz, du)
        return cache[key]

    def lone_swimmer(self, z, u_or_p):
        """``(V, Omega)`` (len(z), n_p, 3) each: the rigid-body motion of a lone swimmer at every height ``z``
        (n_z,) with every orientation (``p`` (n_p, 3), or polar cosines u (n_p,)), from its slip (``v0`` and
        :attr:`slip`) through :meth:`~particles.geometry.Geometry.self_propulsion` of the geometry."""
        from particles import SlipModes

        z = np.asarray(z, float)
        p = np.asarray(u_or_p, float)
        p = _orientations(p) if p.ndim == 1 else p
        nz, n_p = len(z), len(p)
        pos = np.zeros((nz * n_p, 3))
        pos[:, 0] = np.arange(nz * n_p)  # distinct centres: every sphere is alone, its x, y do not matter
        pos[:, 2] = np.repeat(z, n_p)
        modes = SlipModes.uniaxial(np.tile(p, (nz, 1)), vs=self.v0, radius=self.geometry.radius, **self.slip)
        V, W = self.geometry.self_propulsion(pos, modes)
        return np.asarray(V).reshape(nz, n_p, 3), np.asarray(W).reshape(nz, n_p, 3)

    def face_velocities(self, grid, t: float = 0.0):
        if not self._bulk:
            vz, vu, _, _ = self._coefficients(grid)
            return vz, vu
        _, (u0, _) = grid.axes_bounds
        nz, nu = grid.shape
        hu = grid.discretization[1]
        uc = grid.axes_coords[1]
        uf = u0 + hu * np.arange(nu + 1)
        vz = np.broadcast_to(self.v0 * uc[None, :] - self.mu_t * self.weight, (nz + 1, nu))
        vu = np.broadcast_to(self.mu_r * self.T0 * (1 - uf**2), (nz, nu + 1))
        return vz, vu

    def diffusivities(self, grid):
        if not self._bulk:
            _, _, dz, du = self._coefficients(grid)
            return dz, du
        nz, nu = grid.shape
        uf = grid.axes_bounds[1][0] + grid.discretization[1] * np.arange(nu + 1)
        return self.D_t, np.broadcast_to(self.D_r * (1 - uf**2), (nz, nu + 1))

    def matrix(self, grid, t: float = 0.0):
        return flux_matrix(grid.shape, grid.discretization, (False, False), self.face_velocities(grid),
                           self.diffusivities(grid), self.scheme)

    def _particle_coords(self, positions, orientations):
        return np.stack([positions[:, 2], orientations[:, 2]], axis=1)

    @staticmethod
    def profiles(field):
        """Height density ``rho(z) = Int c du`` and polar order ``<u>(z)``."""
        hu = field.grid.discretization[1]
        u = field.grid.axes_coords[1]
        rho = field.data.sum(axis=1) * hu
        return rho, (field.data @ u) * hu / rho

    def moments(self, state) -> dict:
        """``mass``, mean height ``z``, ``z2`` = <z^2>, mean polar order ``polar_z`` = <u>, and the orientation
        tensor ``nematic`` ``<p p - I/3>`` (3, 3) of the axisymmetric density: ``Q_zz = <u^2> - 1/3``,
        ``Q_xx = Q_yy = -Q_zz/2``."""
        z, u = np.meshgrid(*state.grid.axes_coords, indexing="ij")
        w = state.data * float(np.prod(state.grid.discretization))
        m = float(w.sum())
        return {"mass": m, "z": float((w * z).sum() / m), "z2": float((w * z**2).sum() / m),
                "polar_z": float((w * u).sum() / m), "nematic": _axial_nematic(float((w * u * u).sum() / m))}

    def order_fields(self, state) -> dict:
        """On the z grid: ``density`` ``rho(z) = Int c du`` and ``polarisation`` ``P_z = Int u c du`` (1 component)."""
        g = pde.CartesianGrid([state.grid.axes_bounds[0]], [state.grid.shape[0]])
        hu = state.grid.discretization[1]
        u = state.grid.axes_coords[1]
        return {"density": pde.ScalarField(g, state.data.sum(axis=1) * hu),
                "polarisation": pde.VectorField(g, ((state.data @ u) * hu)[None])}

    @property
    def expressions(self):
        return {"c": "axisymmetric 3D ABPs in (z, cos theta) (see smolu.models.height3d)"}
