"""Active dipoles with a fixed orientation in a spherical confinement (section `sec:Active-pressure`).

Spheres (radius b) with their orientation held at ``p`` (bottom-heavy limit, ``T0 -> inf``), speed ``v0``
along p, uniaxial slip modes (``V^(2s) = V2s Y^(2)(p)``, ``V^(4a) = V4a Y^(3)(p)``, ...), confined by
:class:`particles.fields.SphericalConfinement` and optionally weighted (``-w z_hat``). The
number density ``rho(R)`` (mass N, the number of particles) obeys

.. math::
    \\partial_t \\rho = -\\nabla \\cdot [(v_0 p + \\mu_T F + U[\\rho]) \\rho - D_T \\nabla \\rho],

    U = [g\\,\\mu^{TT}] * (F\\rho - k_BT\\nabla\\rho) - k_BT\\,\\mu_T [1 - g] * \\nabla\\rho
        + \\textstyle\\sum_{l\\sigma} [g\\,\\pi^{(T, l\\sigma)}\\cdot V^{(l\\sigma)}(p)] * \\rho,

the pair velocity of a product closure (:class:`closures.pair.FixedOrientationPair`,
docs/conventions.md section 9). Signs (checked against :meth:`particles.Unbounded.flow` in the tests):
``V2s > 0`` is extensile (a pusher: flow out along p, in at the equator), ``V2s < 0`` contractile (a puller).

The fluid pressure of the density (eq. `fuid-pressure-irred` summed over the particles),

.. math::
    p(r) = \\int [P^{(1)}(r - R')\\cdot F(R') + \\Lambda^{(2s)}(r - R') : V^{(2s)}
           + \\Lambda^{(3s)}(r - R') \\,\\vdots\\, V^{(3s)}]\\, \\rho(R')\\, dR',

``P^(1).F = F.x/(4 pi |x|^3)``, ``Lambda^(2s):V = 5 eta b^2 x.V.x/|x|^5``,
``Lambda^(3s) : V = (35/24) eta b^3 V:xxx/|x|^7`` (``x = r - R'``), is evaluated by direct quadrature over the
cells, excluding ``|x| < b`` (a fluid point cannot lie inside a sphere): :meth:`ConfinedDipoles3D.pressure`,
and on the confining sphere as a function of the polar angle: :meth:`ConfinedDipoles3D.sphere_pressure`.

Discretisation: conservative finite volumes (:func:`smolu.numerics.fv.flux_matrix`) on a closed (x, y, z) box; the
one-body face velocities are exact at the faces, the pair velocity (cell centres, FFT convolution) is averaged
to the faces. Steady state: Anderson-accelerated fixed point preconditioned by the one-body operator (sparse LU
factorised once), or Picard with a full solve per iteration (as :meth:`smolu.ABP2D.steady_state`; it converges
slowly or not at all for |V2s| ~ 1, where Anderson takes 10-45 iterations).

Limits: on |r| = R of the smooth confinement (inside the density layer) the active 2s pressure nearly cancels (a
uniform half-space of dipoles gives zero) and is not grid-converged; on an enclosing sphere it is (and follows the
paper). The paper's diverging potential closes cells with U > ``block_energy`` kT; next to that staircase the
discrete passive state is not Boltzmann (a few % inside R, not falling with h: it would need exponentially
fitted, Scharfetter-Gummel fluxes).
"""

from __future__ import annotations

import numpy as np
import pde
import scipy.sparse as sp
from numba import prange

from particles._jit import jit
from particles.fields import SphericalConfinement
from particles.modes import SlipModes

from ..numerics import solvers
from ..numerics.fv import flux_matrix
from .abp2d import _to_faces
from .base import Model

__all__ = ["ConfinedDipoles3D", "make_confinement_grid"]


def make_confinement_grid(half_width: float, n: int) -> pde.CartesianGrid:
    """Closed cubic grid ``[-L, L]^3`` with ``n`` cells per axis (odd n puts a cell centre at the origin); a
    shorthand of :meth:`ConfinedDipoles3D.make_grid`."""
    if not (np.isfinite(half_width) and half_width > 0):
        raise ValueError(f"half_width must be a positive length, got {half_width!r}")
    if int(n) < 4:
        raise ValueError(f"n must be >= 4 cells per axis, got {n!r}")
    return ConfinedDipoles3D.make_grid([(-float(half_width), float(half_width))] * 3, [int(n)] * 3)


@jit(parallel=True)
def _pressure_kernel(points, centres, weights, forces, E, S, offsets, b, params, pair, out_force, out_slip):
    """Direct quadrature of the pressure at ``points`` (P, 3) of cells (M, 3) with particle numbers ``weights``
    (M,) and body forces ``forces`` (M, 3); each cell is averaged over the sub-point ``offsets`` (K, 3);
    ``|x| < b`` is excluded. ``pair(w, x0, x1, x2, r2, F, E, S, params)`` is the geometry's pressure kernel
    (``fluid.kernels.pressure_pair``: force part and 2s/3s slip part)."""
    npts, ncell, nsub = points.shape[0], centres.shape[0], offsets.shape[0]
    b2 = b * b
    for i in prange(npts):
        pf = 0.0
        ps = 0.0
        for j in range(ncell):
            w = weights[j] / nsub
            for k in range(nsub):
                x0 = points[i, 0] - centres[j, 0] - offsets[k, 0]
                x1 = points[i, 1] - centres[j, 1] - offsets[k, 1]
                x2 = points[i, 2] - centres[j, 2] - offsets[k, 2]
                r2 = x0 * x0 + x1 * x1 + x2 * x2
                if r2 < b2:
                    continue
                df, ds = pair(w, x0, x1, x2, r2, forces[j, 0], forces[j, 1], forces[j, 2], E, S, params)
                pf += df
                ps += ds
        out_force[i] = pf
        out_slip[i] = ps


class ConfinedDipoles3D(Model, name="dipoles3d"):
    """Fixed-orientation active dipoles in a spherical confinement with a pair closure (module docstring).

    Args:
        geometry: the fluid with ``radius``, ``viscosity``, ``mu_t`` (:class:`particles.Unbounded`).
        kT: thermal energy > 0.
        v0: self-propulsion speed along ``orientation`` [velocity] (any sign).
        fields: one :class:`particles.fields.SphericalConfinement` (``form="smooth"`` or ``"paper"``), plus any
            static forces of the position (e.g. :class:`~particles.fields.Gravity`, buoyant weight w).
        closure: pair closure name (:func:`closures.registry.names`; default ``"mean_field"``) or None /
            ``"ideal"`` (one-body equation).
        scheme: ``"central"`` (default, order 2) or ``"upwind"`` (order 1, positivity preserving).
        orientation: the fixed unit vector p (3,) (normalised here); default z_hat.
        slip: uniaxial slip amplitudes of the particles, keys of :data:`closures.pair.SLIP_KEYS`
            (``V2s``, ``V4a``, ...) [velocity]; they need a hydrodynamic closure.
        supersample: sub-points per axis of the cell-averaged pair kernels.
        block_energy: paper's form only: cells where ``U >= block_energy kT`` are closed (zero density, no flux),
            since the printed potential diverges at r_max.
        two_body: optional :class:`particles.linear_system.two_body.TwoBodyTensors`: the pair kernels from the
            converged two-sphere tensors instead of the superposition (RPY + Faxen propulsion), with the
            neighbours' change of each sphere's own mobility and propulsion (:class:`closures.pair.FixedOrientationPair`;
            unbounded fluid, Boltzmann steric closures).

    Above a plane boundary z = 0 (``geometry`` a :class:`particles.Wall`, :class:`particles.FreeSurface` or
    :class:`particles.FluidInterface`; the confinement centred above it, the grid's lower edge at z >= b) the
    one-body flux is ``J = [v0 p + V^img(z) + mu(z) . F] rho - kT mu(z) . grad rho`` with the one-body mobility
    ``mu(z) = diag(mu_par, mu_par, mu_perp)`` of the geometry at the faces and ``V^img`` the lone swimmer's
    image-induced velocity (:meth:`~particles.geometry.Geometry.self_propulsion` of its slip modes); the
    pair velocity adds the image kernels (:class:`closures.pair.FixedOrientationPair`, mean field only). The
    fluid pressure (:meth:`pressure`) is not available there (no image pressure kernels).
    """

    default_scheme = "central"
    n_spatial = 3
    min_cells = 4
    closures_allowed = True
    rotates = False
    #: above a plane boundary (particles.Wall, FreeSurface, FluidInterface): mu(z) at the faces, the lone
    #: swimmer's image propulsion and the image pair kernels (class docstring)
    nonuniform_geometry = True

    def __init__(self, geometry, *, kT: float, v0: float = 0.0, omega: float = 0.0, fields=None,
                 closure="mean_field", scheme: str | None = None, orientation=(0.0, 0.0, 1.0), slip=None,
                 supersample: int = 2, block_energy: float = 40.0, two_body=None):
        super().__init__(geometry, kT=kT, v0=v0, omega=omega, fields=fields, closure=closure, scheme=scheme)
        self.two_body = two_body
        from closures import registry
        from closures.pair import _check_slip

        confs = [f for f in self.field_parts() if isinstance(f, SphericalConfinement)]
        if len(confs) != 1 or self.time_dependent or any(getattr(f, "angular_stiffness", 0.0) for f in
                                                         self.field_parts()):
            self._refuse_fields("static fields with exactly one particles.fields.SphericalConfinement (plus forces "
                                "of the position, e.g. Gravity)")
        if int(supersample) < 1:
            raise ValueError(f"supersample must be >= 1, got {supersample!r}")
        if not (np.isfinite(block_energy) and block_energy > 0):
            raise ValueError(f"block_energy must be a positive number of kT, got {block_energy!r}")
        p = np.asarray(orientation, float)
        if p.shape != (3,) or not np.all(np.isfinite(p)) or not np.linalg.norm(p) > 0:
            raise ValueError(f"orientation must be a finite non-zero 3-vector, got {orientation!r}")
        self.p = p / np.linalg.norm(p)
        self.closure = None if closure is None else registry.get(closure)
        if self.closure is not None and self.closure.name == "ideal":
            self.closure = None
        self.slip = _check_slip(slip)
        if self.slip and (self.closure is None or not self.closure.hydrodynamic):
            raise ValueError("slip amplitudes need a hydrodynamic closure (closure='mean_field', "
                             "'excluded_volume' or 'tabulated')")
        self.confinement = confs[0]
        self.b, self.eta = float(geometry.radius), float(geometry.viscosity)
        self.supersample, self.block_energy = int(supersample), float(block_energy)
        modes = SlipModes.uniaxial(self.p[None, :], **self.slip)
        self._E = np.ascontiguousarray(modes.full("2s")[0])
        self._S = np.ascontiguousarray(modes.full("3s")[0])
        self._cache: dict = {}

    # ------------------------------------------------------------------ one-body data
    @property
    def nonlinear(self) -> bool:
        """True when a hydrodynamic closure adds a pair velocity (the operator then depends on rho)."""
        return self.closure is not None and self.closure.hydrodynamic

    def _blocked(self, pos):
        """Points (..., 3) closed off by the paper's diverging potential (all False for the smooth form)."""
        r = np.linalg.norm(pos - self.confinement.centre, axis=-1)
        if self.confinement.form != "paper":
            return np.zeros(r.shape, bool)
        inside = r < self.confinement.r_max
        u = np.full(r.shape, np.inf)
        u[inside] = self.confinement.energy(pos[inside][:, None, :], None)
        return ~(u < self.block_energy * self.kT)

    def external_force(self, points) -> np.ndarray:
        """External force (..., 3) at ``points`` (..., 3) of the fields (0 at closed points)."""
        pos = np.asarray(points, float)
        blocked = self._blocked(pos)
        safe = np.where(blocked[..., None], 0.0, pos)
        f = self.forces_torques(safe, self.p)[0]
        return np.where(blocked[..., None], 0.0, f)

    def _check_grid(self, grid):
        if not isinstance(grid, pde.CartesianGrid) or grid.num_axes != 3:
            raise ValueError("grid must be a 3-axis pde.CartesianGrid over (x, y, z) (make_confinement_grid)")
        if any(grid.periodic):
            raise ValueError("the confined system needs a closed grid (periodic=False on every axis)")

    def _data(self, grid):
        """Per-grid cache: one-body face velocities and diffusivities, cell forces, open mask, pair operator."""
        key = (id(grid), grid.shape, tuple(map(tuple, grid.axes_bounds)))
        if self._cache.get("key") == key:
            return self._cache
        self._check_grid(grid)
        self._cache = {"key": key}
        coords = grid.axes_coords
        centres = np.stack(np.meshgrid(*coords, indexing="ij"), axis=-1)
        open_ = ~self._blocked(centres)
        nonuniform = not getattr(self.fluid, "uniform", True)
        if nonuniform and not grid.axes_bounds[2][0] >= self.b * (1 - 1e-12):
            raise ValueError(f"above a plane boundary the grid's lower edge z = {grid.axes_bounds[2][0]:g} must be >= "
                             f"b = {self.b:g} (sphere centres above the boundary z = 0)")
        u0, dif = [], []
        for a, ((lo, _), n, h) in enumerate(zip(grid.axes_bounds, grid.shape, grid.discretization)):
            ax = list(coords)
            ax[a] = lo + h * np.arange(n + 1)
            faces = np.stack(np.meshgrid(*ax, indexing="ij"), axis=-1)
            # a face is open when both its cells are open (boundary faces are walls anyway)
            o = np.moveaxis(open_, a, 0)
            fo = np.zeros((n + 1,) + o.shape[1:], bool)
            fo[1:-1] = o[1:] & o[:-1]
            fo = np.moveaxis(fo, 0, a)
            mob = self.mu_t  # D_T = kT mu_T in bulk
            if nonuniform:  # mu(z) and the image self-propulsion at the faces (class docstring)
                pts = faces.reshape(-1, 3)
                mob = self.fluid.self_mobility(pts)[:, a, a].reshape(faces.shape[:-1])
            u = self.v0 * self.p[a] + mob * self.external_force(faces)[..., a]
            if nonuniform and self.slip:
                modes = SlipModes.uniaxial(np.broadcast_to(self.p, pts.shape), **self.slip)
                u = u + self.fluid.self_propulsion(pts, modes)[0][:, a].reshape(faces.shape[:-1])
            u0.append(np.where(fo, u, 0.0))
            dif.append(np.where(fo, self.kT * mob, 0.0))
        self._cache.update(u0=u0, dif=dif, open=open_, face_open=[d > 0 for d in dif],
                           force=np.moveaxis(self.external_force(centres), -1, 0), centres=centres)
        self._cache["pair"] = None  # built on first use (_pair): the one-body operator does not need it
        return self._cache

    def _pair(self, grid):
        """The pair operator (:class:`closures.pair.FixedOrientationPair`) of the grid, built once; None without
        a hydrodynamic closure."""
        d = self._data(grid)
        if d["pair"] is None and self.nonlinear:
            from closures.pair import FixedOrientationPair

            d["pair"] = FixedOrientationPair(self.fluid, kT=self.kT, grid=grid, orientation=self.p,
                                             closure=self.closure, slip=self.slip, supersample=self.supersample,
                                             two_body=self.two_body)
        return d["pair"]

    # ------------------------------------------------------------------ operator
    def pair_velocity(self, rho, grid) -> np.ndarray:
        """Pair velocity ``U`` (3, nx, ny, nz) at the cell centres for the number density ``rho`` (nx, ny, nz)."""
        d = self._data(grid)
        rho = np.asarray(rho, float)
        if rho.shape != tuple(grid.shape):
            raise ValueError(f"rho must have the grid shape {tuple(grid.shape)}, got {rho.shape}")
        pair = self._pair(grid)
        if pair is None:
            return np.zeros((3,) + rho.shape)
        return pair.velocity(rho, d["force"])

    def face_velocities(self, grid, rho=None) -> list:
        """Face-normal velocities per axis (n_a + 1 faces along axis a): one-body (exact at the faces) plus the
        pair velocity of ``rho`` averaged to the faces (needed when :attr:`nonlinear`); 0 on closed faces."""
        d = self._data(grid)
        if not self.nonlinear:
            return d["u0"]
        if rho is None:
            raise ValueError("this equation has a pair velocity (closure): pass the density rho")
        U = self.pair_velocity(rho, grid)
        return [u + np.where(fo, _to_faces(U[a], a, False), 0.0) for a, (u, fo) in
                enumerate(zip(d["u0"], d["face_open"]))]

    def matrix(self, grid, rho=None) -> sp.csr_matrix:
        """Sparse finite-volume operator (C-ordered cells); with a closure, linearised at ``rho`` (pair velocity
        frozen)."""
        d = self._data(grid)
        return flux_matrix(grid.shape, grid.discretization, (False,) * 3, self.face_velocities(grid, rho), d["dif"],
                           self.scheme)

    def rhs(self, rho, grid) -> np.ndarray:
        """numpy right-hand side ``-div J`` (nx, ny, nz) from the face fluxes, equal to ``matrix(grid, rho) @ rho``."""
        rho = np.asarray(rho, float)
        d = self._data(grid)
        vel = self.face_velocities(grid, rho)
        out = np.zeros_like(rho)
        for a, h in enumerate(grid.discretization):
            c = np.moveaxis(rho, a, 0)
            u = np.moveaxis(vel[a], a, 0)[1:-1]
            df = np.moveaxis(d["dif"][a], a, 0)[1:-1]
            cl, cr = c[:-1], c[1:]
            if self.scheme == "central":
                adv = 0.5 * u * (cl + cr)
            else:
                adv = np.maximum(u, 0.0) * cl + np.minimum(u, 0.0) * cr
            flux = (adv - df * (cr - cl) / h) / h
            o = np.moveaxis(out, a, 0)
            o[:-1] -= flux
            o[1:] += flux
        return out

    def evolution_rate(self, state, t: float = 0.0):
        """numpy reference: :meth:`rhs` of the state (the fields are static)."""
        out = state.copy()
        out.data = self.rhs(state.data, state.grid)
        return out

    def _rate(self, grid, t):
        if not self.nonlinear:
            return self._compiled_rate(grid)
        rhs = self.rhs
        return lambda data, t=0.0: rhs(data, grid)

    def _compiled_rate(self, grid):
        if self.nonlinear:
            raise ValueError("ConfinedDipoles3D with a hydrodynamic closure has no compiled rate (its pair velocity "
                             "comes from FFT convolutions): use evolve()")
        return solvers.csr_rate(self.matrix(grid))

    def stable_dt(self, grid, state=None) -> float:
        """Largest explicit-Euler step of the positivity bound ``dt sum_a (max|u_a|/h_a + 2 D_T/h_a^2) <= 1``
        (with a closure at the pair velocity of the density ``state``, a field or its data)."""
        rho = None if state is None else np.asarray(getattr(state, "data", state), float)
        vel = self.face_velocities(grid, rho)
        dif = self._data(grid)["dif"]
        rate = sum(np.abs(u).max() / h + 2 * d.max() / h**2 for u, d, h in zip(vel, dif, grid.discretization))
        return 1.0 / rate

    def advection_dt(self, grid, state=None) -> float:
        """Explicit bound of the advective part alone, ``dt sum_a max|u_a|/h_a <= 1``."""
        rho = None if state is None else np.asarray(getattr(state, "data", state), float)
        vel = self.face_velocities(grid, rho)
        return 1.0 / (sum(np.abs(u).max() / h for u, h in zip(vel, grid.discretization)) + 1e-300)

    def _recheck_bound(self, grid):
        return (lambda rho, t: self.stable_dt(grid, rho)) if self.nonlinear else None  # its fields are static

    def validate_initial(self, state) -> None:
        self._check_grid(state.grid)
        super().validate_initial(state)

    # ------------------------------------------------------------------ steady state
    def _pinned_lu(self, grid, m):
        """LU of ``m`` with one open cell's row replaced by the identity (and closed cells pinned to 0)."""
        d = self._data(grid)
        open_ = d["open"].ravel()
        centre = tuple(n // 2 for n in grid.shape)
        j = int(np.ravel_multi_index(centre, grid.shape)) if d["open"][centre] else int(np.argmax(open_))
        return solvers.pinned_lu(m, j, closed=~open_), j

    def one_body_steady_state(self, grid, mass: float = 1.0) -> np.ndarray:
        """Stationary density (nx, ny, nz) of the one-body operator (pair velocity off), total ``mass``."""
        d = self._data(grid)
        if "lu0" not in d:
            m0 = flux_matrix(grid.shape, grid.discretization, (False,) * 3, d["u0"], d["dif"], self.scheme)
            lu, j = self._pinned_lu(grid, m0)
            b = np.zeros(m0.shape[0])
            b[j] = 1.0
            c0 = lu.solve(b).reshape(grid.shape)
            d.update(lu0=lu, pin0=j, c0=c0 / (c0.sum() * np.prod(grid.discretization)))
        return d["c0"] * mass

    def steady_state(self, grid, mass: float = 1.0, *, method: str = "anderson", tol: float = 1e-8,
                     max_iter: int = 300, mixing: float = 1.0, history: int = 6):
        """Stationary density of total ``mass`` (the number of particles) as a ScalarField; :attr:`solver_info`
        holds the method, the iterations and the last relative max-norm update (``residual``).

        ``method="anderson"``: fixed point ``rho <- rho - L0^+ L(rho) rho`` (``L0`` the one-body operator, factorised
        once; ``L0^+`` keeps the mass) with Anderson mixing over ``history`` iterates; ``method="picard"``:
        ``rho <- (1 - mixing) rho + mixing S[L(rho)]`` with a sparse LU of the linearised operator per iteration
        (:func:`smolu.numerics.solvers.fixed_point`). Without a closure both reduce to one direct solve. Raises
        RuntimeError if the relative update has not fallen below ``tol`` within ``max_iter`` iterations.
        """
        if method not in ("anderson", "picard"):
            raise ValueError(f"method must be 'anderson' or 'picard', got {method!r}")
        if not (np.isfinite(mass) and mass > 0):
            raise ValueError(f"mass must be a positive number of particles, got {mass!r}")
        if not 0 < mixing <= 1:
            raise ValueError(f"mixing must be in (0, 1], got {mixing!r}")
        if int(history) < 0:
            raise ValueError(f"history must be >= 0, got {history!r}")
        self._check_stationary()
        vol = float(np.prod(grid.discretization))
        c = self.one_body_steady_state(grid, mass).ravel()
        d = self._cache
        change, it = 0.0, 0
        if self.nonlinear:
            c0 = d["c0"].ravel()
            lu, j = d["lu0"], d["pin0"]
            if method == "picard":
                def direction(c):
                    lu_k, jk = self._pinned_lu(grid, self.matrix(grid, c.reshape(grid.shape)))
                    b = np.zeros(c.size)
                    b[jk] = 1.0
                    new = lu_k.solve(b)
                    new *= mass / (new.sum() * vol)
                    return mixing * (new - c)
            else:
                def direction(c):
                    res = self.rhs(c.reshape(grid.shape), grid).ravel()
                    res[j] = 0.0  # rows sum to zero: the pinned row follows from the others
                    y = lu.solve(res)
                    y -= c0 * (y.sum() * vol) / (c0.sum() * vol)  # L0^+ r with zero mass
                    return -y

            c, it, change = solvers.fixed_point(direction, c, method=method, mixing=mixing, history=history, tol=tol,
                                                max_iter=max_iter)
        self.solver_info = {"method": method if self.nonlinear else "direct", "iterations": max(it, 1),
                            "residual": change if self.nonlinear else
                            solvers.relative_residual(self.matrix(grid), c)}
        return pde.ScalarField(grid, c.reshape(grid.shape))

    # ------------------------------------------------------------------ observables
    def _particle_coords(self, positions, orientations):
        return positions

    def moments(self, state) -> dict:
        """``mass``, mean position ``mean_x, mean_y, mean_z``, second moments about the confinement centre
        ``x2, y2, z2``, the anisotropy ``z2/x2`` (< 1 oblate, > 1 prolate for p = z_hat) and the orientation tensor
        ``nematic`` ``p p - I/3`` (3, 3; the orientation is fixed)."""
        grid = state.grid
        X = np.meshgrid(*grid.axes_coords, indexing="ij")
        c = self.confinement.centre
        X2 = [x - ci for x, ci in zip(X, c)]
        w = state.data * np.prod(grid.discretization)
        mass = float(w.sum())
        avg = lambda q: float((w * q).sum() / mass)  # noqa: E731
        x2, y2, z2 = (avg(x**2) for x in X2)
        out = {"mass": mass}
        out.update({f"mean_{q}": avg(x) for q, x in zip("xyz", X)})
        out.update({"x2": x2, "y2": y2, "z2": z2, "anisotropy": z2 / x2, "nematic": np.outer(self.p, self.p) - np.eye(3) / 3})
        return out

    def order_fields(self, state) -> dict:
        """``density`` (ScalarField) and ``polarisation`` ``p rho`` (VectorField) on the (x, y, z) grid."""
        rho = state.data
        return {"density": pde.ScalarField(state.grid, rho),
                "polarisation": pde.VectorField(state.grid, self.p[:, None, None, None] * rho[None])}

    def pressure(self, field, points, *, part: str = "total", supersample: int = 1) -> np.ndarray:
        """Fluid pressure (P,) at ``points`` (P, 3) of the density ``field`` (module docstring) [force/area]:
        ``part`` = ``"force"`` (the body-force term ``P^(1).F``), ``"active"`` (the slip terms ``Lambda^(ls)``) or
        ``"total"``. Midpoint rule over the cells, each cell split into ``supersample^3`` sub-points (the density
        piecewise constant), sub-points closer than b to a field point left out."""
        if part not in ("total", "force", "active"):
            raise ValueError(f"part must be 'total', 'force' or 'active', got {part!r}")
        if int(supersample) < 1:
            raise ValueError(f"supersample must be >= 1, got {supersample!r}")
        if getattr(self.fluid, "kernels", None) is None or self.fluid.kernels.pressure_pair is None:
            raise NotImplementedError(f"the fluid pressure of {type(self.fluid).__name__} needs its pressure kernels "
                                      "(the image pressure next to a plane boundary is not available)")
        pts = np.asarray(points, float)
        if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)):
            raise ValueError(f"points must be a finite (P, 3) array, got shape {pts.shape}")
        grid = field.grid
        d = self._data(grid)
        rho = field.data.ravel()
        sel = rho != 0
        weights = np.ascontiguousarray(rho[sel] * np.prod(grid.discretization))
        centres = np.ascontiguousarray(d["centres"].reshape(-1, 3)[sel])
        forces = np.ascontiguousarray(np.moveaxis(d["force"], 0, -1).reshape(-1, 3)[sel])
        s = int(supersample)
        g = (np.arange(s) + 0.5) / s - 0.5
        offs = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3) * np.asarray(grid.discretization)
        pf, ps = np.empty(len(pts)), np.empty(len(pts))
        _pressure_kernel(np.ascontiguousarray(pts), centres, weights, forces, self._E, self._S,
                         np.ascontiguousarray(offs), self.b, self.fluid.kernels.params,
                         self.fluid.kernels.pressure_pair, pf, ps)
        return {"force": pf, "active": ps, "total": pf + ps}[part]

    def sphere_pressure(self, field, theta, *, radius: float | None = None, n_phi: int = 32, part: str = "total",
                        supersample: int = 2) -> np.ndarray:
        """Pressure on the sphere ``|r - centre| = radius`` (default: the confinement radius R) at polar angles ``theta``
        (measured from p) (n,), averaged over ``n_phi`` azimuths [force/area] (:meth:`pressure`)."""
        th = np.atleast_1d(np.asarray(theta, float))
        if th.ndim != 1 or not np.all((th >= 0) & (th <= np.pi)):
            raise ValueError("theta must be a 1D array of polar angles in [0, pi]")
        if int(n_phi) < 1:
            raise ValueError(f"n_phi must be >= 1, got {n_phi!r}")
        R = self.confinement.R if radius is None else float(radius)
        if not (np.isfinite(R) and R > 0):
            raise ValueError(f"radius must be a positive length, got {radius!r}")
        # orthonormal frame (e1, e2, p)
        e1 = np.cross(self.p, [1.0, 0, 0] if abs(self.p[0]) < 0.9 else [0, 1.0, 0])
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(self.p, e1)
        ph = 2 * np.pi * (np.arange(int(n_phi)) + 0.5) / int(n_phi)
        T, P = np.meshgrid(th, ph, indexing="ij")
        pts = self.confinement.centre + R * (np.sin(T)[..., None] * (np.cos(P)[..., None] * e1 + np.sin(P)[..., None] * e2)
                                             + np.cos(T)[..., None] * self.p)
        vals = self.pressure(field, pts.reshape(-1, 3), part=part, supersample=supersample)
        return vals.reshape(T.shape).mean(axis=1)

    @property
    def expressions(self):
        return {"rho": "fixed-orientation active dipoles in a spherical confinement (see smolu.models.dipoles3d)"}
