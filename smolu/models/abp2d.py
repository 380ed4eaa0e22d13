"""One-body Smoluchowski equation of 2D active Brownian particles on a py-pde grid (x, y, theta).

The L11 part of eq. `one-particle-density` for spheres moving in a plane with orientation
``p = (cos theta, sin theta)``:

.. math::
    \\partial_t c = -\\nabla \\cdot [(v_0 p + \\mu_T F) c - D_T \\nabla c]
                    - \\partial_\\theta [(\\omega + \\mu_R T) c - D_R \\partial_\\theta c],

``D_T = kT mu_T``, ``D_R = kT mu_R`` with the one-body mobilities of the geometry (``particles``),
``F(x, y, t)`` and ``T(x, y, theta, t)`` (about z) the forces and torques of the external ``fields``
(:mod:`particles.fields`: traps, constant forces, soft walls, user potentials, time protocols; the force must
not depend on the orientation), ``omega`` the self-rotation rate. theta is periodic; x and y are periodic or
closed by no-flux walls.

Discretisation: conservative finite volumes on the cells of the grid. Face fluxes
``Phi = u c_face - D (c_R - c_L)/h`` with the face velocity evaluated exactly at the face (the fields at the
positions of the x faces (nx+1, ny), y faces (nx, ny+1) and at the theta faces (nx, ny, nt+1), so
non-separable potentials work), ``c_face`` by
first-order upwinding (``scheme="upwind"``, positivity-preserving, order 1) or the face average
(``scheme="central"``, order 2, for cell Peclet numbers |u| h/(2D) < 1); no-flux walls have zero
face flux. The total mass changes only by round-off. The operator is linear: it is assembled once as a
sparse matrix (the numpy reference and the direct steady-state solver) and evaluated by a fused numba
kernel (the compiled right-hand side used by py-pde's solvers).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pde
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from ..numerics import solvers
from ..numerics._abp2d_kernel import (check_state, face_average, kernel_args, planes_for, rate, rate_kernel,
                                      resolved_pair_faces)
from ..numerics.fv import flux_matrix
from .base import Model

__all__ = ["ABP2D", "make_grid"]


def make_grid(x_bounds, y_bounds, shape, periodic=(False, False)) -> pde.CartesianGrid:
    """Grid over (x, y, theta in [0, 2 pi)); ``shape = (nx, ny, ntheta)``; theta is always periodic
    (alias of :meth:`ABP2D.make_grid`)."""
    if len(shape) != 3 or min(shape) < 3:
        raise ValueError(f"shape must be (nx, ny, ntheta) with every entry >= 3, got {shape}")
    return ABP2D.make_grid((x_bounds, y_bounds), shape, periodic)


def _to_faces(field, axis, periodic):
    """Cell field (nx, ny) -> face values along ``axis`` (n+1 faces): neighbour averages; boundary faces
    average across the wrap (periodic) or copy the edge cell (walls: their flux is zero anyway)."""
    f = np.moveaxis(np.asarray(field, float), axis, 0)
    out = np.empty((f.shape[0] + 1,) + f.shape[1:])
    out[1:-1] = 0.5 * (f[1:] + f[:-1])
    edge = 0.5 * (f[0] + f[-1]) if periodic else None
    out[0] = edge if periodic else f[0]
    out[-1] = edge if periodic else f[-1]
    return np.ascontiguousarray(np.moveaxis(out, 0, axis))


def _in_plane_nematic(pxx: float, pxy: float) -> np.ndarray:
    """``<p p> - I/3`` (3, 3) of in-plane orientations from ``<p_x^2>`` and ``<p_x p_y>`` (``<p_y^2> = 1 - <p_x^2>``)."""
    return np.array([[pxx, pxy, 0.0], [pxy, 1.0 - pxx, 0.0], [0.0, 0.0, 0.0]]) - np.eye(3) / 3

class ABP2D(Model, name="abp2d"):
    """2D active Brownian particles, ``c(x, y, theta, t)`` (module docstring for the equation).

    Above a plane boundary, give the monolayer geometry ``Wall(b, eta).monolayer(h)``
    (:class:`particles.plane_monolayer.PlaneMonolayer`): its one-body mobilities at height h and its pair kernels
    (closures) with the boundary's images.

    Args:
        geometry: the fluid (``mu_t``, ``mu_r``; e.g. :class:`particles.Unbounded`).
        kT: thermal energy > 0. v0: self-propulsion speed. omega: self-rotation rate.
        fields: external field (:mod:`particles.fields`), evaluated at the cell faces in the plane z = 0
            (in-plane force components, torque about z); the force must not depend on the orientation.
        scheme: ``"upwind"`` (default) or ``"central"`` (see module docstring).
        closure: the two-body term (:mod:`closures.registry` name or instance; None = one-body equation);
        slip: the slip amplitudes (:data:`closures.pair.SLIP_KEYS`) of every particle: they act on the neighbours
            (the pair term) and, above a boundary (a monolayer geometry), on the swimmer itself through its image
            (:attr:`self_image`: speed, drift across p and turning rate); supersample: sub-points per
        axis of the cell-averaged kernels; angular_order: harmonics of an orientation-resolved g kept
        (:class:`closures.pair.MonolayerPair`).
    """

    n_spatial = 2
    inplane_geometry = True
    orientation_axes = (((0.0, 2 * math.pi), True),)
    min_cells = 3
    closures_allowed = True
    evolve_methods = ("euler", "imex")

    def __init__(self, geometry, *, kT: float, v0: float = 0.0, omega: float = 0.0, fields=None, closure=None,
                 scheme: str | None = None, slip=None, supersample: int = 2, angular_order: int = 3):
        super().__init__(geometry, kT=kT, v0=v0, omega=omega, fields=fields, scheme=scheme)
        from closures import registry

        # the two-body term (closures): None / "ideal" = one-body equation only (linear)
        self.closure = None if closure is None else registry.get(closure)
        if self.closure is not None and self.closure.name == "ideal":
            self.closure = None
        if slip and (self.closure is None or not self.closure.hydrodynamic) and not getattr(geometry, "inplane_only",
                                                                                             False):
            raise ValueError("slip amplitudes act on the neighbours only in unbounded fluid: they need a hydrodynamic closure "
                             "(closure='mean_field', 'excluded_volume' or 'tabulated')")
        self.slip = dict(slip or {})
        # the lone swimmer's own image next to a boundary (a monolayer geometry): (V_par, V_perp, Omega_z)
        self.self_image = self._self_image(geometry) if self.slip else (0.0, 0.0, 0.0)
        self.supersample = int(supersample)
        self.angular_order = angular_order
        self._cache: dict = {}

    def _self_image(self, geometry):
        """``(V_par, V_perp, Omega_z)`` of a lone swimmer with the slip amplitudes ``slip`` and p = x_hat in the
        plane (:meth:`~particles.geometry.Geometry.self_propulsion`; zero in unbounded fluid): the image of its own
        slip flow adds ``V_par p + V_perp (z x p)`` to its velocity and ``Omega_z`` to its turning rate, the same
        for every theta (rotation invariance about the normal)."""
        from particles.modes import SlipModes

        if not getattr(geometry, "inplane_only", False):
            return 0.0, 0.0, 0.0
        p = np.array([[1.0, 0.0, 0.0]])
        v, w = geometry.self_propulsion(np.zeros((1, 3)), SlipModes.uniaxial(p, **self.slip))
        return float(v[0, 0]), float(v[0, 1]), float(w[0, 2])

    # ------------------------------------------------------------------ fields at the faces
    def _orientations(self, theta) -> np.ndarray:
        """``p = (cos theta, sin theta, 0)`` (..., 3)."""
        theta = np.asarray(theta, float)
        return np.stack([np.cos(theta), np.sin(theta), np.zeros_like(theta)], axis=-1)

    def _points(self, x, y) -> np.ndarray:
        """Positions (len(x), len(y), 1, 3) in the plane z = 0 (broadcast against orientations (nt, 3))."""
        X, Y = np.meshgrid(x, y, indexing="ij")
        return np.stack([X, Y, np.zeros_like(X)], axis=-1)[:, :, None, :]

    def _planar_force(self, x, y, theta, t, axis):
        """Force component ``axis`` (len(x), len(y)) at the points; ValueError if it depends on the orientation."""
        f = self.forces_torques(self._points(x, y), self._orientations(theta), t)[0][..., axis]
        if np.any(f != f[..., :1]):
            raise ValueError(f"ABP2D needs forces independent of the orientation; {self.fields!r} is not")
        return f[..., 0]

    def _face_velocities(self, grid, t):
        """Face-normal velocities along x (nx+1, ny, nt), y (nx, ny+1, nt), theta (nx, ny, nt+1), and the parts
        ``(ax (nx+1, ny), ay (nx, ny+1), ex (nt,), ey (nt,), ut (nx, ny, nt+1))`` of the compiled kernel."""
        (x0, _), (y0, _), _ = grid.axes_bounds
        nx, ny, nt = grid.shape
        hx, hy, ht = grid.discretization
        xc, yc, tc = grid.axes_coords
        xf = x0 + hx * np.arange(nx + 1)
        yf = y0 + hy * np.arange(ny + 1)
        ax = self.mu_t * self._planar_force(xf, yc, tc, t, 0)
        ay = self.mu_t * self._planar_force(xc, yf, tc, t, 1)
        # on a periodic axis face n is face 0: one velocity through it (a force that is not periodic, e.g. a
        # potential that is not, would otherwise make the two ends disagree and create or destroy mass there)
        if grid.periodic[0]:
            ax[-1] = ax[0]
        if grid.periodic[1]:
            ay[:, -1] = ay[:, 0]
        v_par, v_perp, w_z = self.self_image
        a = self.v0 + v_par  # along p; v_perp along z x p (the lone swimmer's image, zero in bulk)
        ex, ey = a * np.cos(tc) - v_perp * np.sin(tc), a * np.sin(tc) + v_perp * np.cos(tc)
        ux = np.ascontiguousarray(ex[None, None, :] + ax[:, :, None])
        uy = np.ascontiguousarray(ey[None, None, :] + ay[:, :, None])
        tf = ht * np.arange(nt + 1)
        torque = self.forces_torques(self._points(xc, yc), self._orientations(tf), t)[1][..., 2]
        ut = np.ascontiguousarray(self.omega + w_z + self.mu_r * torque)  # (nx, ny, nt + 1)
        return (ux, uy, ut), (np.ascontiguousarray(ax), np.ascontiguousarray(ay), ex, ey, ut)

    def _faces(self, grid, t=None):
        """Face data at time t (cached for time-independent fields)."""
        if not self.time_dependent:
            return self._data(grid)[0], self._data(grid)[3]
        return self._face_velocities(grid, 0.0 if t is None else t)

    # ------------------------------------------------------------------ operator data
    def _data(self, grid):
        key = (id(grid), grid.shape, tuple(map(tuple, grid.axes_bounds)), tuple(grid.periodic))
        if key not in self._cache:
            self._cache.clear()
            self._check_grid(grid)
            self._check_resolution(grid)
            from particles.fields import HarmonicTraps

            if any(isinstance(f, HarmonicTraps) for f in self.field_parts()) and any(grid.periodic[:2]):
                raise ValueError("a harmonic trap needs no-flux walls in x and y (periodic=(False, False))")
            u, parts = self._face_velocities(grid, 0.0)
            self._cache[key] = (u, grid.discretization, tuple(grid.periodic[:2]), parts)
            self._pair = None
            if self.closure is not None and self.closure.hydrodynamic:
                from closures.pair import MonolayerPair

                self._pair = MonolayerPair(self.fluid, kT=self.kT, grid=grid, closure=self.closure, slip=self.slip,
                                           supersample=self.supersample, angular_order=self.angular_order)
        return self._cache[key]

    @property
    def nonlinear(self) -> bool:
        """True when a closure adds a two-body term (the operator then depends on c)."""
        return self.closure is not None

    def external_force(self, grid, t: float = 0.0) -> np.ndarray:
        """External in-plane force (2, nx, ny) at the cell centres."""
        xc, yc, tc = grid.axes_coords
        return np.stack([self._planar_force(xc, yc, tc, t, 0), self._planar_force(xc, yc, tc, t, 1)])

    def external_torque(self, grid, t: float = 0.0) -> np.ndarray:
        """External torque about z (nx, ny, ntheta) at the cell centres."""
        xc, yc, tc = grid.axes_coords
        return np.ascontiguousarray(self.forces_torques(self._points(xc, yc), self._orientations(tc), t)[1][..., 2])

    def pair_fields(self, c, grid, t=None):
        """Face fields of the two-body term for the density ``c`` (nx, ny, nt) (external fields at time ``t``): speed factors ``sx`` (nx+1, ny),
        ``sy`` (nx, ny+1), pair velocities ``bx`` (nx+1, ny), ``by`` (nx, ny+1) and angular velocity ``bw``
        (nx, ny); for an orientation-resolved closure ``bx`` (nx+1, ny, nt), ``by`` (nx, ny+1, nt) and ``bw``
        (nx, ny, nt) at the low theta faces."""
        nx, ny, nt = grid.shape
        (px, py) = grid.periodic[:2]
        if self.closure is None:
            return (np.ones((nx + 1, ny)), np.ones((nx, ny + 1)), np.zeros((nx + 1, ny)), np.zeros((nx, ny + 1)),
                    np.zeros((nx, ny)))
        self._data(grid)
        ht = grid.discretization[2]
        harm = self._pair.moments(c) if self._pair is not None else None  # one compiled pass: rho and harmonics
        rho = harm[0] if harm is not None else np.sum(c, axis=2) * ht
        if self._pair is None:  # a local closure: the speed factor alone
            factor = self.closure.speed_factor(rho)
            return (face_average(factor, 0, px), face_average(factor, 1, py), np.zeros((nx + 1, ny)),
                    np.zeros((nx, ny + 1)), np.zeros((nx, ny)))
        key = ("pair", id(grid))
        if key not in self._cache or self.time_dependent:
            tt = 0.0 if t is None else t
            self._cache[key] = (np.ones((nx + 1, ny)), np.ones((nx, ny + 1)), self.external_force(grid, tt),
                                self.external_torque(grid, tt))
        sx, sy, force, torque = self._cache[key]
        if np.all(torque == torque.flat[0]):  # a uniform torque: T rho
            tau = torque.flat[0] * rho
        else:
            tau = (c * torque).sum(axis=2) * ht
        if self._pair.orientational:  # face averages straight from the angular channels (and theta faces)
            ch = self._pair.channel_velocities(c, force, tau, rho=rho, harmonics=harm)
            return (sx, sy, *resolved_pair_faces(ch.reshape((self._pair.n_channels, 3) + ch.shape[1:]),
                                                 self._pair.channel_basis, (px, py)))
        u, w = self._pair.velocities(c, force, tau, rho=rho, harmonics=harm)
        return sx, sy, face_average(u[0], 0, px), face_average(u[1], 1, py), w

    def _check_resolution(self, grid):
        """Warn when the grid cannot resolve the smallest length of the density, the larger of the
        persistence length ``v0/D_R`` and the rotational diffusion length ``sqrt(D_T/D_R)``, or when the
        central scheme's cell Peclet number exceeds 1 (it may oscillate)."""
        if self.v0 == 0:
            return
        length = max(self.v0 / self.D_r, np.sqrt(self.D_t / self.D_r))
        h = max(grid.discretization[:2])
        if h > length:
            warnings.warn(f"grid spacing h = {h:.3g} does not resolve the persistence length: max(v0/D_R, "
                          f"sqrt(D_T/D_R)) = {length:.3g}; use h < {length:.3g}", stacklevel=3)
        if self.scheme == "central" and self.v0 * h / (2 * self.D_t) > 1:
            warnings.warn(f"cell Peclet number v0 h/(2 D_T) = {self.v0 * h / (2 * self.D_t):.3g} > 1: the central "
                          "scheme may oscillate; refine the grid or use scheme='upwind'", stacklevel=3)
        if grid.shape[2] < 8:
            warnings.warn(f"ntheta = {grid.shape[2]} cannot resolve self-propulsion (use >= 8; the angular Laplacian "
                          f"lowers D_R by h_theta^2/12 = {grid.discretization[2] ** 2 / 12:.2%})", stacklevel=3)

    @staticmethod
    def _check_grid(grid):
        if not isinstance(grid, pde.CartesianGrid) or grid.num_axes != 3:
            raise ValueError("grid must be a 3-axis pde.CartesianGrid over (x, y, theta); use smolu.models.abp2d.make_grid")
        (t0, t1) = grid.axes_bounds[2]
        if not (grid.periodic[2] and abs(t0) < 1e-12 and abs(t1 - 2 * np.pi) < 1e-12):
            raise ValueError("the third axis must be theta in [0, 2 pi) and periodic")

    def _velocities(self, grid, c=None, t=None):
        """Face velocities (ux, uy, ut) at time ``t`` including the two-body fields of the density ``c`` (if
        nonlinear)."""
        self._data(grid)
        (ux, uy, ut), (ax, ay, ex, ey, _) = self._faces(grid, t)
        if self.closure is None:
            return ux, uy, ut
        if c is None:
            raise ValueError("this equation has a two-body term (closure): pass the density c")
        sx, sy, bx, by, bw = self.pair_fields(np.asarray(c, float), grid, t)
        if bw.ndim == 2:  # independent of theta
            bx, by, bw = bx[:, :, None], by[:, :, None], bw[:, :, None]
        else:  # theta faces 0..nt (the last is face 0)
            bw = np.concatenate([bw, bw[:, :, :1]], axis=2)
        ux = sx[:, :, None] * ex[None, None, :] + ax[:, :, None] + bx
        uy = sy[:, :, None] * ey[None, None, :] + ay[:, :, None] + by
        return ux, uy, ut + bw

    def stable_dt(self, grid, state=None, t: float | None = None) -> float:
        """Largest explicit-Euler step that keeps the upwind scheme positive: ``dt sum_a (|u_a|/h_a + 2 D_a/h_a^2) <= 1``
        (with a closure: at the pair velocities of the density ``state``, a field or its data; time-dependent
        fields at ``t``)."""
        c = None if state is None else np.asarray(getattr(state, "data", state), float)
        (ux, uy, ut), (hx, hy, ht) = self._velocities(grid, c, t), grid.discretization
        rate = (np.abs(ux).max() / hx + np.abs(uy).max() / hy + np.abs(ut).max() / ht
                + 2 * self.D_t / hx**2 + 2 * self.D_t / hy**2 + 2 * self.D_r / ht**2)
        return 1.0 / rate

    def _recheck_bound(self, grid):
        if self.closure is None and not self.time_dependent:
            return None
        return lambda c, t: self.stable_dt(grid, c, t)

    def matrix(self, grid, c=None, t: float | None = None) -> sp.csr_matrix:
        """The operator as a sparse matrix on the flattened cell values (C order), :func:`smolu.numerics.fv.flux_matrix`
        (cached per grid); with a closure, the operator linearised at the density ``c`` (pair fields frozen);
        time-dependent fields at ``t``."""
        _, (hx, hy, ht), (px, py), _ = self._data(grid)
        key = ("matrix", id(grid), grid.shape)
        if self.closure is not None or self.time_dependent or key not in self._cache:
            m = flux_matrix(grid.shape, (hx, hy, ht), (px, py, True), self._velocities(grid, c, t),
                            (self.D_t, self.D_t, self.D_r), self.scheme)
            if self.closure is not None or self.time_dependent:
                return m
            self._cache[key] = m
        return self._cache[key]

    def evolution_rate(self, state, t: float = 0.0):
        """numpy reference: the sparse operator at ``t`` (linearised at the state when there is a closure) times
        the state."""
        out = state.copy()
        c = state.data if self.closure is not None else None
        out.data = (self.matrix(state.grid, c, t) @ state.data.ravel()).reshape(state.data.shape)
        return out

    def steady_state(self, grid, mass: float = 1.0, *, tol: float = 1e-10, max_iter: int = 200, mixing: float = None,
                     method: str = "anderson", history: int = 6):
        """The stationary density of total ``mass``: a direct sparse solve
        (:func:`smolu.numerics.solvers.direct_steady_state`). With a closure, from the one-body solution ``c0``
        (:func:`smolu.numerics.solvers.fixed_point`):

        * ``method="anderson"`` (default): the fixed point ``c <- c - L0^+ L(c) c`` (``L0`` the one-body operator,
          sparse LU factorised once with one pinned cell, ``L0^+`` keeping the mass) with Anderson mixing over
          ``history`` iterates and step ``mixing`` (default 1);
        * ``method="picard"``: ``c <- (1 - mixing) c + mixing S[L(c)]``, one sparse LU per iteration (default 0.5).

        Iterates until the relative change (max norm) is below ``tol``; :attr:`solver_info` holds the method, the
        iteration count and the last relative change (``residual``) (the field also carries
        ``picard_iterations``); RuntimeError if not converged in ``max_iter``."""
        self._check_stationary()
        if not (math.isfinite(mass) and mass > 0):
            raise ValueError(f"mass must be positive and finite, got {mass!r}")
        vol = float(np.prod(grid.discretization))
        if self.closure is None:
            m = self.matrix(grid)
            c = solvers.direct_steady_state(m, grid.shape, vol, mass)
            self.solver_info = {"method": "direct", "iterations": 1, "residual": solvers.relative_residual(m, c)}
            return pde.ScalarField(grid, c)
        if method not in ("anderson", "picard"):
            raise ValueError(f"method must be 'anderson' or 'picard', got {method!r}")
        mixing = solvers.fixed_point_mixing(method, mixing)
        (ux, uy, ut), _, (px, py), _ = self._data(grid)
        l0 = flux_matrix(grid.shape, grid.discretization, (px, py, True), (ux, uy, ut),
                         (self.D_t, self.D_t, self.D_r), self.scheme)
        c0 = solvers.direct_steady_state(l0, grid.shape, vol, mass).ravel()
        if method == "anderson":
            j = int(np.argmax(c0))
            lu = solvers.pinned_lu(l0, j)
            rhs = self._rate(grid, None)

            def direction(c):
                res = rhs(c.reshape(grid.shape)).ravel()
                res[j] = 0.0
                y = lu.solve(res)
                y -= c0 * (y.sum() / c0.sum())
                return -y
        else:
            def direction(c):
                new = solvers.direct_steady_state(self.matrix(grid, c.reshape(grid.shape)), grid.shape, vol,
                                                  mass).ravel()
                return mixing * (new - c)

        c, it, change = solvers.fixed_point(direction, c0, method=method, mixing=mixing, history=history, tol=tol,
                                            max_iter=max_iter)
        self.solver_info = {"method": method, "iterations": it, "residual": change}
        field = pde.ScalarField(grid, c.reshape(grid.shape))
        field.picard_iterations = it
        return field

    # ------------------------------------------------------------------ py-pde interface
    def _kernel_rhs(self, grid, faces, compiled: bool):
        """``rhs(data, t)`` of the fused kernel (:mod:`smolu.numerics._abp2d_kernel`) with the face data ``faces``:
        ``compiled`` for py-pde's numba backend (it compiles the closure; numba's threads), else a Python function
        (the planes shared by threads; the parallel wrapper is then never compiled)."""
        _, h, periodic, _ = self._data(grid)
        args = kernel_args(grid.shape, *faces, *self.pair_fields(None, grid), self.D_t, self.D_r, h, periodic,
                           self.scheme == "central")
        shape = tuple(grid.shape)
        if not compiled:
            def rhs_threads(data, t=0.0):
                data = check_state(data, shape)
                return rate(data, args, np.empty(data.shape))

            return rhs_threads
        planes = planes_for(args)
        (ax, ay, ex, ey, ut, sx, sy, bx, by, bw, dt_, dr_, hx, hy, ht, px, py, _) = args

        def rhs(data, t=0.0):  # compiled into py-pde's steppers
            if data.shape != shape:  # the kernel does not check its indices
                raise ValueError("data must have the shape of the grid")
            out = np.empty_like(data)
            rate_kernel(planes, data, ax, ay, ex, ey, ut, sx, sy, bx, by, bw, dt_, dr_, hx, hy, ht, px, py, out)
            return out

        return rhs

    def _compiled_rate(self, grid):
        if getattr(grid, "_mesh", None) is not None:
            raise RuntimeError("ABP2D does not support py-pde's MPI decomposition: its fused kernel needs the whole "
                               "grid (the fluxes between subgrids would be lost); see docs/scaling.md")
        if self.closure is not None:
            raise ValueError("ABP2D with a closure has no compiled rate (its pair fields come from FFT "
                             "convolutions): use evolve()")
        return self._kernel_rhs(grid, self._data(grid)[3], compiled=True)

    def _rate(self, grid, t):
        """``rhs(data, t)``: the fused kernel with the face data (at t for time-dependent fields) and, with a
        closure, the pair fields of the data."""
        if getattr(grid, "_mesh", None) is not None:
            raise RuntimeError("ABP2D does not support py-pde's MPI decomposition: its fused kernel needs the whole "
                               "grid (the fluxes between subgrids would be lost); see docs/scaling.md")
        _, (hx, hy, ht), (px, py), parts = self._data(grid)
        if self.closure is None and not self.time_dependent:
            return self._kernel_rhs(grid, parts, compiled=False)
        central = self.scheme == "central"
        pair_fields, faces = self.pair_fields, self._faces

        def rhs_python(data, t=0.0):  # Python: the pair fields come from FFT convolutions, fields from t
            data = check_state(data, grid.shape)
            out = np.empty(data.shape)
            args = kernel_args(grid.shape, *faces(grid, t)[1],
                               *pair_fields(data if self.closure is not None else None, grid, t), self.D_t, self.D_r,
                               (hx, hy, ht), (px, py), central)
            return rate(data, args, out)

        return rhs_python

    # ------------------------------------------------------------------ solvers
    def evolve_adaptive(self, state, t_range: float, tolerance: float = 1e-4, tracker=None):
        """Adaptive explicit Euler (py-pde's error-controlled stepping) on the sparse operator (numpy backend:
        py-pde's compiled adaptive stepper recompiles on every call, ~15 s)."""
        self.validate_initial(state)
        return self.solve(state, t_range=t_range, dt=0.5 * self.stable_dt(state.grid), solver="euler",
                          backend="numpy", adaptive=True, tolerance=tolerance, tracker=tracker)

    def advection_dt(self, grid, state=None, t: float | None = None) -> float:
        """Explicit bound of the advective part alone, ``dt sum_a |u_a|/h_a <= 1`` (IMEX step limit; with a
        closure at the pair velocities of the density ``state``, a field or its data; time-dependent fields at
        ``t``)."""
        c = None if state is None else np.asarray(getattr(state, "data", state), float)
        (ux, uy, ut), (hx, hy, ht) = self._velocities(grid, c, t), grid.discretization
        return 1.0 / (np.abs(ux).max() / hx + np.abs(uy).max() / hy + np.abs(ut).max() / ht + 1e-300)

    def evolve_imex(self, state, t_range: float, dt: float, *, t_start: float = 0.0):
        """IMEX Euler for stiff diffusion: ``(I - dt L_D) c^(n+1) = c^n + dt L_A(c^n) c^n`` with the diffusive part
        implicit (sparse LU, factorised once) and the upwinded advective part explicit (with a closure or
        time-dependent fields, rebuilt every step); both parts conserve mass exactly, so does the step. Refuses
        ``dt`` above :meth:`advection_dt` (and stops with ValueError if the pair velocities grow past it)."""
        self.validate_initial(state)
        grid = state.grid
        bound = self.advection_dt(grid, state.data if self.closure is not None else None)
        if dt > bound:
            raise ValueError(f"dt = {dt:g} exceeds the advective stability bound {bound:.4g} of the IMEX step")
        (ux, uy, ut), h, (px, py), _ = self._data(grid)
        per = (px, py, True)
        zeros = (0.0, 0.0, 0.0)
        l_adv = flux_matrix(grid.shape, h, per, (ux, uy, ut), zeros, "upwind")
        l_dif = flux_matrix(grid.shape, h, per, (np.zeros_like(ux), np.zeros_like(uy), np.zeros_like(ut)),
                            (self.D_t, self.D_t, self.D_r), "central")
        varying = self.closure is not None or self.time_dependent

        def explicit(c, t):
            if not varying:
                return l_adv @ c
            vel = self._velocities(grid, c.reshape(grid.shape) if self.closure is not None else None, t)
            rate = sum(np.abs(v).max() / hh for v, hh in zip(vel, h))
            if h_step[0] * rate > 1:
                what = "pair velocities" if self.closure is not None else "velocities of the time-dependent fields"
                raise ValueError(f"the {what} grew past the IMEX bound at t = {t:g}: dt = {h_step[0]:g} > "
                                 f"{1 / rate:.4g}")
            return flux_matrix(grid.shape, h, per, vel, zeros, "upwind") @ c

        h_step = [dt]

        def make_solve(hh):
            h_step[0] = hh
            lu = spla.splu((sp.identity(l_dif.shape[0], format="csc") - hh * l_dif).tocsc(),
                           permc_spec="MMD_AT_PLUS_A")
            return lu.solve

        c = solvers.imex_euler(explicit, make_solve, state.data.ravel(), t_start, t_range, dt)
        out = state.copy()
        out.data = c.reshape(grid.shape)
        return out

    # ------------------------------------------------------------------ linear stability
    def linear_growth_rates(self, k, rho0: float, harmonics: int = 32) -> np.ndarray:
        """Growth rates of density waves about the homogeneous isotropic state ``c0 = rho0/(2 pi)`` (no fields, a
        local closure such as ``effective_speed``): the eigenvalues of the exact hierarchy of angular harmonics
        truncated at ``|n| <= harmonics``, for ``c = c0 + eps e^{i k x} sum_n a_n e^{i n theta}``,

        ``da_n/dt = -(i k/2) [v (a_{n-1} + a_{n+1}) + rho0 v' a_0 (delta_{n,1} + delta_{n,-1})]
        - (D_T k^2 + D_R n^2 + i n omega) a_n``,

        ``v = v0 f(rho0)``, ``v' = v0 f'(rho0)`` (f the closure's ``speed_factor``, f' its ``speed_factor_derivative``
        or central differences; f = 1 without a closure). The
        truncation at ``harmonics = 1`` is the (rho, m) model: ``sigma^2 + (D_R + 2 D_T k^2) sigma + D_T k^2 (D_R +
        D_T k^2) + (k^2/2) v (v + rho0 v') = 0``. Returns (len(k), 2 harmonics + 1) complex, each row sorted by
        decreasing real part, a conjugate pair's Im > 0 first (the first column is the fastest mode) [1/time]."""
        if self.fields is not None:
            raise ValueError("linear_growth_rates is the stability of the homogeneous state: fields must be None, "
                             f"got {self.fields!r}")
        if self.closure is not None and not hasattr(self.closure, "speed_factor"):
            raise ValueError(f"linear_growth_rates needs a local closure (a speed factor f(rho), e.g. "
                             f"'effective_speed'), got {self.closure.name!r}")
        rho0 = float(rho0)
        if not (math.isfinite(rho0) and rho0 > 0):
            raise ValueError(f"rho0 must be a positive finite density, got {rho0!r}")
        harmonics = int(harmonics)
        if harmonics < 1:
            raise ValueError(f"harmonics must be an integer >= 1, got {harmonics!r}")
        if self.closure is None:
            f, df = 1.0, 0.0
        else:
            f = float(self.closure.speed_factor(rho0))
            if hasattr(self.closure, "speed_factor_derivative"):
                df = float(self.closure.speed_factor_derivative(rho0))
            else:  # a user's local closure: central differences (relative error ~1e-10)
                h = 1e-6 * rho0
                df = float(self.closure.speed_factor(rho0 + h) - self.closure.speed_factor(rho0 - h)) / (2 * h)
        v, dv = self.v0 * f, self.v0 * df
        n = np.arange(-harmonics, harmonics + 1)
        zero = harmonics  # index of n = 0
        out = []
        for kk in np.atleast_1d(np.asarray(k, float)):
            a = np.diag(-(self.D_t * kk**2 + self.D_r * n**2 + 1j * n * self.omega)).astype(complex)
            off = -0.5j * kk * v
            a += np.diag(np.full(2 * harmonics, off), 1) + np.diag(np.full(2 * harmonics, off), -1)
            a[zero + 1, zero] += -0.5j * kk * rho0 * dv
            a[zero - 1, zero] += -0.5j * kk * rho0 * dv
            ev = np.linalg.eigvals(a)
            scale = np.abs(ev).max() or 1.0  # conjugate pairs (omega = 0): the one with Im > 0 first
            out.append(ev[np.lexsort((-ev.imag, -np.round(ev.real / scale, 10)))])
        return np.array(out)

    # ------------------------------------------------------------------ observables
    def _particle_coords(self, positions, orientations):
        theta = np.mod(np.arctan2(orientations[:, 1], orientations[:, 0]), 2 * np.pi)
        return np.stack([positions[:, 0], positions[:, 1], theta], axis=1)

    def moments(self, state, centre=None) -> dict:
        """Mass and moments of a density field about ``centre`` (x, y) (default the origin): ``mass``, ``x2``, ``y2``,
        ``r2``, ``x4``, ``r_dot_p``, ``polar`` (a pair) and the orientation tensor ``nematic`` ``<p p - I/3>`` (3, 3)
        of the in-plane ``p = (cos theta, sin theta, 0)`` (its zz entry is -1/3)."""
        grid = state.grid
        centre = (0.0, 0.0) if centre is None else centre
        x, y, th = np.meshgrid(*grid.axes_coords, indexing="ij")
        x = x - centre[0]
        y = y - centre[1]
        w = state.data * np.prod(grid.discretization)
        mass = w.sum()
        px, py = np.cos(th), np.sin(th)
        avg = lambda q: float((w * q).sum() / mass)  # noqa: E731
        return {"mass": float(mass), "x2": avg(x**2), "y2": avg(y**2), "r2": avg(x**2 + y**2), "x4": avg(x**4),
                "r_dot_p": avg(x * px + y * py), "polar": (avg(px), avg(py)),
                "nematic": _in_plane_nematic(avg(px * px), avg(px * py))}

    @staticmethod
    def spatial_grid(grid) -> pde.CartesianGrid:
        """The (x, y) grid of a (x, y, theta) grid."""
        return pde.CartesianGrid(list(grid.axes_bounds[:2]), list(grid.shape[:2]), periodic=list(grid.periodic[:2]))

    def order_fields(self, state) -> dict:
        """Orientational moments as py-pde fields on (x, y) (:meth:`spatial_grid`): ``density`` ``rho = Int c dtheta``
        (ScalarField), ``polarisation`` ``P = Int p c dtheta`` (VectorField, (2, nx, ny)) and ``nematic``
        ``Q = Int (p p - I/2) c dtheta`` (Tensor2Field, (2, 2, nx, ny))."""
        th = state.grid.axes_coords[2]
        ht = state.grid.discretization[2]
        c = state.data
        px, py = np.cos(th), np.sin(th)
        rho = c.sum(axis=2) * ht
        pol = np.stack([c @ px, c @ py]) * ht
        qxx = c @ (px * px - 0.5) * ht
        qxy = c @ (px * py) * ht
        g = self.spatial_grid(state.grid)
        return {"density": pde.ScalarField(g, rho), "polarisation": pde.VectorField(g, pol),
                "nematic": pde.Tensor2Field(g, np.array([[qxx, qxy], [qxy, -qxx]]))}

    def flux_field(self, field) -> np.ndarray:
        """Spatial probability current integrated over theta, ``J(x, y) = Int [(v0 p + mu_T F) c - D_T grad c] dtheta``
        (2, nx, ny), from the face fluxes of the discretisation averaged to cell centres (zero at walls)."""
        grid = field.grid
        (ux, uy, _), (hx, hy, ht), (px, py), _ = self._data(grid)
        c = field.data
        central = self.scheme == "central"

        def faces(u, axis, h, periodic):
            cl = np.roll(c, 1, axis=axis)  # value of the cell on the low side of face f (cell f-1)
            n = c.shape[axis]
            u_f = np.take(u, np.arange(n), axis=axis)
            if central:
                adv = 0.5 * u_f * (cl + c)
            else:
                adv = np.maximum(u_f, 0) * cl + np.minimum(u_f, 0) * c
            flux = adv - self.D_t * (c - cl) / h  # faces 0..n-1; face 0 wraps
            if not periodic:
                np.moveaxis(flux, axis, 0)[0] = 0.0
            high = np.roll(flux, -1, axis=axis)  # face f+1
            if not periodic:
                np.moveaxis(high, axis, 0)[-1] = 0.0
            return 0.5 * (flux + high)

        jx = faces(ux, 0, hx, px).sum(axis=2) * ht
        jy = faces(uy, 1, hy, py).sum(axis=2) * ht
        return np.stack([jx, jy])

    def wall_pressure(self, field, side: str = "y_low") -> float:
        """Mechanical pressure on a hard (no-flux) wall, ``P = kT rho(wall)`` [force/length]: the density at
        contact, integrated over theta and averaged along the wall, extrapolated from the first two cells
        (second order). ``side`` in ``x_low, x_high, y_low, y_high``."""
        axes = {"x_low": (0, 0), "x_high": (0, -1), "y_low": (1, 0), "y_high": (1, -1)}
        if side not in axes:
            raise ValueError(f"side must be one of {sorted(axes)}, got {side!r}")
        axis, end = axes[side]
        if field.grid.periodic[axis]:
            raise ValueError(f"the {side[0]} axis is periodic: there is no wall")
        c = np.moveaxis(field.data, axis, 0)
        c0, c1 = (c[0], c[1]) if end == 0 else (c[-1], c[-2])
        contact = 1.5 * c0 - 0.5 * c1  # (..., theta)
        ht = field.grid.discretization[2]
        return float(self.kT * contact.sum(axis=-1).mean() * ht)

    def soft_wall_pressure(self, field, side: str = "y_low") -> float:
        """Mechanical pressure on a soft wall (:class:`particles.fields.SoftWalls` along y): the force per unit
        length the particles exert on it, ``P = (1/L_x) Int c(x, y, theta) |F_wall(y)| dx dy dtheta`` over the
        wall's side."""
        from particles.fields import SoftWalls

        walls = [f for f in self.field_parts() if isinstance(f, SoftWalls) and f.axis == 1]
        if not walls:
            raise ValueError("no soft walls: construct with fields=particles.fields.SoftWalls(k, low, high, axis=1)")
        if side not in ("y_low", "y_high"):
            raise ValueError(f"side must be 'y_low' or 'y_high', got {side!r}")
        y = field.grid.axes_coords[1]
        f = sum(w.wall_force(y) for w in walls)
        f = np.clip(f, 0.0, None) if side == "y_low" else np.clip(-f, 0.0, None)
        (x0, x1), _, _ = field.grid.axes_bounds
        vol = float(np.prod(field.grid.discretization))
        return float((field.data * f[None, :, None]).sum() * vol / (x1 - x0))

    @property
    def expressions(self):
        return {"c": "Smoluchowski equation of 2D active Brownian particles (see smolu.models.abp2d)"}

