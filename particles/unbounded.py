"""Active spheres in an unbounded fluid: the generalized Stokes laws at the superposition level.

``Unbounded(radius=b, viscosity=eta)`` fixes the geometry; every method takes the configuration.
Pair terms are the first Jacobi iteration of the paper's linear system: the exact flow of each
isolated sphere (body force, body torque, slip modes) seen by every other sphere through the Faxen
laws ``V = (1 + b^2 lap/6) u``, ``Omega = curl(u)/2`` (appendix `iterative-sol`; coefficients as
derived in ``docs/conventions.md``, which lists where the printed appendix differs).

Each term exists three ways: the numpy pair kernels of :mod:`particles.greens.unbounded`, the dense
operators :meth:`Unbounded.mobility_matrix` / :meth:`Unbounded.propulsion_matrix`, and the compiled
matrix-free actions used by :meth:`Unbounded.rigid_body_motion`, :meth:`Unbounded.flow`,
:meth:`Unbounded.pressure`.

:class:`Unbounded` is the geometry ``"unbounded"`` of :mod:`particles.geometry`: besides the operators above it
gives the one-body :meth:`~Unbounded.self_mobility`, the (zero) :meth:`~Unbounded.mobility_divergence`, the
monolayer restriction ``inplane(normal)`` with its in-plane Ito drift, the numpy pair kernels ``greens`` (for the
closures) and the compiled ``kernels`` that the compiled integrators, closure testing and continuum pressure call
(:mod:`particles._unbounded_kernels`). No other module writes these formulas (``tests/test_layout.py``).

Beyond the first reflection: ``order=L`` on :meth:`~Unbounded.rigid_body_motion`, :meth:`~Unbounded.mobility_matrix`,
:meth:`~Unbounded.friction_matrix`, :meth:`~Unbounded.flow` and :meth:`~Unbounded.pressure` solves the paper's linear
system truncated at l_max = L (:mod:`particles.linear_system`, :meth:`~Unbounded.traction_system`).
"""

from __future__ import annotations

import numpy as np

from . import _validate as _v
from .geometry import Geometry
from .greens import unbounded as _g
from .harmonics import compact_basis
from .modes import ACTIVE_MODES, MODE_RANK, SlipModes

__all__ = ["Unbounded", "DISSIPATION_COEFFICIENT", "precompile"]

#: one-body dissipation of a free sphere, ``E_dot = pi eta b k |V^(l sigma)|^2`` (Frobenius norm of the
#: full tensor); derivations in docs/conventions.md section 5, all checked by volume quadrature of 2 eta e:e
DISSIPATION_COEFFICIENT = {"2s": 4.0, "3t": 16.0 / 675.0, "3a": 16.0 / 405.0, "3s": 19.0 / 270.0, "4a": 2.0 / 4725.0}

_SYM2 = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))
_SYM3 = ((0, 0, 0), (0, 0, 1), (0, 0, 2), (0, 1, 1), (0, 1, 2), (0, 2, 2), (1, 1, 1), (1, 1, 2), (1, 2, 2), (2, 2, 2))


def _soa_sym(full: np.ndarray, rank: int) -> np.ndarray:
    idx = _SYM2 if rank == 2 else _SYM3
    return np.ascontiguousarray(np.stack([full[(slice(None),) + k] for k in idx]))


class Unbounded(Geometry, name="unbounded"):
    """Spheres of radius ``b`` in an unbounded fluid of viscosity ``eta``.

    Args:
        radius: sphere radius b > 0 [length].
        viscosity: fluid viscosity eta > 0 [force time / length^2].
    """

    greens = _g

    # --------------------------------------------------------------------------- one body
    def self_mobility(self, positions) -> np.ndarray:
        """One-body mobility (N, 6, 6): ``diag(mu_T I, mu_R I)`` at every position (no boundary)."""
        pos = _v.positions(positions)
        out = np.zeros((pos.shape[0], 6, 6))
        out[:, :3, :3] = self.mu_t * np.eye(3)
        out[:, 3:, 3:] = self.mu_r * np.eye(3)
        return out

    def mobility_divergence(self, positions) -> np.ndarray:
        """``div mu`` (6N,): zero, RPY with its overlap form is divergence-free in 3D (Donev & Vanden-Eijnden 2014)."""
        pos = _v.positions(positions)
        return np.zeros(6 * pos.shape[0])

    def inplane_divergence(self, positions, normal) -> np.ndarray:
        """In-plane Ito drift per unit kT (6N,) of spheres in the plane with unit normal ``normal``.

        The in-plane block ``mu_ab = a(r) delta_ab + c(r) n_a n_b`` of RPY is compressible in 2D:
        ``sum_j d_{R_j,b} mu_{ia,jb} = sum_{j != i} m(r_ij) n_ij,a`` with ``m = (1/r^2 - 2 b^2/r^4)/(8 pi eta)``
        for r >= 2b and ``1/(64 pi eta b^2)`` inside (:func:`particles.greens.unbounded.inplane_drift`), ``r, n``
        the in-plane separation and its direction; rotational rows zero (``div_2D mu^RT = 0``).
        """
        b, eta = self.radius, self.viscosity
        normal = np.asarray(normal, float)
        pos = np.asarray(positions, float)
        d = pos[:, None, :] - pos[None, :, :]
        d = d - np.einsum("ija,a->ij", d, normal)[..., None] * normal
        r = np.linalg.norm(d, axis=-1)
        np.fill_diagonal(r, np.inf)
        with np.errstate(divide="ignore", invalid="ignore"):
            mag = _g.inplane_drift(r, b, eta)
            n = np.where(r[..., None] > 0, d / r[..., None], 0.0)
        mag[~np.isfinite(r)] = 0.0
        out = np.zeros(6 * len(pos))
        out[: 3 * len(pos)] = (mag[..., None] * n).sum(axis=1).ravel()
        return out

    def inplane_pair_divergence(self, offsets, normal) -> np.ndarray:
        """``m(r) n`` (..., 2) at in-plane offsets (..., 2) in tangent coordinates, 0 at r = 0
        (:meth:`inplane_divergence`, :func:`particles.greens.unbounded.inplane_drift`; isotropic in the plane)."""
        x = offsets
        rr = np.sqrt((x**2).sum(-1))
        safe = np.where(rr > 0, rr, 1.0)
        mag = _g.inplane_drift(safe, self.radius, self.viscosity)
        return np.where((rr > 0)[..., None], (mag / safe)[..., None] * x, 0.0)

    @property
    def kernels(self):
        """Compiled kernels (:class:`particles._unbounded_kernels.UnboundedKernels`, ``params = [b, eta]``): the
        in-plane mobility and drift, the monolayer two-body velocity, the 3D translational RPY mobility, the 2s/4a
        slip pair velocity and the pressure pair function."""
        from ._unbounded_kernels import unbounded_kernels

        return unbounded_kernels(self.radius, self.viscosity)  # built on access: the geometry stays plain to pickle

    def stresslet(self, modes: SlipModes, kind: str = "particle") -> np.ndarray:
        """One-body stresslet (N, 3, 3) of free spheres, exact (only the 2s mode contributes).

        ``kind="particle"``: Landau-Batchelor particle stress ``Int[f rho - eta(u n + n u)] dS =
        -(20/3) pi eta b^2 V^(2s)`` (sets the far field); ``kind="traction"``: first traction moment
        ``b F^(2s) = Int f rho dS = -4 pi eta b^2 V^(2s)``.
        """
        coef = {"particle": -20.0 / 3.0, "traction": -4.0}
        if kind not in coef:
            raise ValueError(f"kind must be one of {sorted(coef)}, got {kind!r}")
        return coef[kind] * np.pi * self.viscosity * self.radius**2 * modes.full("2s")

    # --------------------------------------------------------------------------- validation
    def _kernel_args(self, f, t, modes):
        z3 = np.zeros((3, 1))
        flags = np.zeros(7, dtype=np.int64)
        args = [z3, z3, np.zeros((6, 1)), z3, np.zeros((6, 1)), np.zeros((10, 1)), np.zeros((10, 1))]
        if f is not None and np.any(f):
            args[0], flags[0] = np.ascontiguousarray(f.T), 1
        if t is not None and np.any(t):
            args[1], flags[1] = np.ascontiguousarray(t.T), 1
        if modes is not None:
            for k, mode in enumerate(ACTIVE_MODES):
                c = modes.compact(mode)
                if not np.any(c):
                    continue
                flags[2 + k] = 1
                r = MODE_RANK[mode]
                args[2 + k] = np.ascontiguousarray(c.T) if r == 1 else _soa_sym(modes.full(mode), r)
        return args, flags

    # --------------------------------------------------------------------------- many body
    def rigid_body_motion(self, positions, forces=None, torques=None, modes=None, order=None, solver="auto",
                          tol=1e-12, lubrication=False) -> tuple[np.ndarray, np.ndarray]:
        """Velocities and angular velocities (eq. `RBM-velocity` without noise).

        ``V_i = mu^TT_ij F_j + mu^TR_ij T_j + sum_{l sigma >= 2s} pi^(T, l sigma)_ij V_j^(l sigma) + V_i^A``,
        ``Omega_i = mu^RT_ij F_j + mu^RR_ij T_j + sum pi^(R, l sigma)_ij V_j^(l sigma) + Omega_i^A``.

        Args:
            positions ((N, 3) ndarray): sphere centres [length], no two coincident.
            forces ((N, 3) ndarray, optional): body forces F^P [force].
            torques ((N, 3) ndarray, optional): body torques T^P [force length].
            modes (SlipModes, optional): slip of the N spheres.
            order (int, optional): solve the paper's linear system with the traction expansion truncated at
                l_max = ``order`` (:meth:`traction_system`); None (default): the superposition above, bitwise as
                before. ``order=1`` is the same first reflection through the linear system.
            solver, tol: with ``order``: 'auto', 'direct', 'jacobi' or 'krylov' and the relative residual of the
                iterative solves (:meth:`particles.linear_system.TractionSystem.solve`).
            lubrication: with ``order``, forces and torques only: ``(V, Omega)`` from the lubrication-corrected
                mobility (:meth:`friction_matrix`; dense).

        Returns:
            V ((N, 3) ndarray) [length/time], Omega ((N, 3) ndarray) [1/time].
        """
        from ._unbounded_kernels import rigid_body_kernel

        pos, f, t, modes = self._config(positions, forces, torques, modes)
        if lubrication:
            return self._lubricated_motion(pos, f, t, modes, order)
        if order is not None:
            system = self.traction_system(pos, order)
            V, W, _ = system.solve(f, t, None if modes is None else modes.slip, solver=solver, tol=tol)
            return V, W
        n = pos.shape[0]
        b, eta = self.radius, self.viscosity
        vel = np.zeros((3, n))
        omg = np.zeros((3, n))
        args, flags = self._kernel_args(f, t, modes)
        close = False
        if n > 1 and np.any(flags):
            close = rigid_body_kernel(np.ascontiguousarray(pos.T), *args, flags, b, eta, vel, omg)
        V, W = vel.T.copy(), omg.T.copy()
        self._add_one_body(pos, f, t, modes, V, W, close=close)
        return V, W

    def _add_one_body(self, pos, f, t, modes, V, W, close=None) -> None:
        """Add in place the one-body terms ``mu_T F``, ``mu_R T``, ``V^A``, ``Omega^A`` and the overlap form of
        pairs closer than 2b to pair sums ``V``, ``W`` (N, 3) (also used by :class:`particles.Wall`). ``close``:
        False when the pair kernel found no pair closer than 2b (then no neighbour search), None: unknown."""
        if f is not None:
            V += self.mu_t * f
        if t is not None:
            W += self.mu_r * t
        if modes is not None:
            V += modes.active_velocity()
            W += modes.active_angular_velocity(self.radius)
        if (f is not None or t is not None) and pos.shape[0] > 1 and close is not False:
            self._overlap_correction(pos, f, t, V, W)

    def apply_mobility(self, positions, forces=None, torques=None) -> tuple[np.ndarray, np.ndarray]:
        """``(V, Omega) = mu . (F, T)`` (matrix-free grand mobility, RPY with overlap form)."""
        return self.rigid_body_motion(positions, forces=forces, torques=torques)

    def apply_propulsion(self, positions, modes: SlipModes) -> tuple[np.ndarray, np.ndarray]:
        """Active velocities: ``V^A_i + pi^(T) . V^(l sigma)`` and ``Omega^A_i + pi^(R) . V^(l sigma)``."""
        return self.rigid_body_motion(positions, modes=modes)

    def _overlap_correction(self, pos, f, t, V, W):
        """Replace the far RPY form by the overlap form for pairs closer than 2b."""
        from scipy.spatial import cKDTree

        b, eta = self.radius, self.viscosity
        pairs = cKDTree(pos).query_pairs(2 * b, output_type="ndarray")
        if len(pairs) == 0:
            return
        i = np.concatenate([pairs[:, 0], pairs[:, 1]])
        j = np.concatenate([pairs[:, 1], pairs[:, 0]])
        x = pos[i] - pos[j]
        near = np.linalg.norm(x, axis=1) < 2 * b
        i, j, x = i[near], j[near], x[near]
        if f is not None:
            dtt = _g.mu_tt(x, b, eta) - _g.mu_tt(x, b, eta, regularize=False)
            drt = _g.mu_rt(x, b, eta) - _g.mu_rt(x, b, eta, regularize=False)
            np.add.at(V, i, np.einsum("pab,pb->pa", dtt, f[j]))
            np.add.at(W, i, np.einsum("pab,pb->pa", drt, f[j]))
        if t is not None:
            dtr = _g.mu_tr(x, b, eta) - _g.mu_tr(x, b, eta, regularize=False)
            drr = _g.mu_rr(x, b, eta) - _g.mu_rr(x, b, eta, regularize=False)
            np.add.at(V, i, np.einsum("pab,pb->pa", dtr, t[j]))
            np.add.at(W, i, np.einsum("pab,pb->pa", drr, t[j]))

    def mobility_matrix(self, positions, order=None, lubrication=False) -> np.ndarray:
        """Grand mobility (6N, 6N) ``[[mu^TT, mu^TR], [mu^RT, mu^RR]]``; row ``3 i + alpha`` in a block.

        Rotne-Prager-Yamakawa with the overlap form for r < 2b: symmetric positive definite for
        every configuration without coincident centres. With ``order`` (int): from the linear system truncated at
        l_max = order (:meth:`traction_system`; spheres must not touch), symmetric to rounding and converging to the
        exact many-sphere mobility as the order grows (``order=1`` equals the RPY matrix). ``lubrication=True``
        (with ``order``): the inverse of :meth:`friction_matrix` with the near-contact correction.
        """
        pos, *_ = self._config(positions)
        if lubrication:
            return np.linalg.inv(self.friction_matrix(pos, order=order, lubrication=True))
        if order is not None:
            from .linear_system import mobility_from_system

            return mobility_from_system(self.traction_system(pos, order))
        n = pos.shape[0]
        b, eta = self.radius, self.viscosity
        x = pos[:, None, :] - pos[None, :, :]
        off = ~np.eye(n, dtype=bool)
        blocks = {}
        for name, fn, self_val in (("tt", _g.mu_tt, self.mu_t), ("tr", _g.mu_tr, 0.0), ("rt", _g.mu_rt, 0.0),
                                   ("rr", _g.mu_rr, self.mu_r)):
            blk = np.zeros((n, n, 3, 3))
            blk[off] = fn(x[off], b, eta)
            blk[np.arange(n), np.arange(n)] = self_val * np.eye(3)
            blocks[name] = blk.transpose(0, 2, 1, 3).reshape(3 * n, 3 * n)
        return np.block([[blocks["tt"], blocks["tr"]], [blocks["rt"], blocks["rr"]]])

    def friction_matrix(self, positions, order=None, lubrication=False) -> np.ndarray:
        """Grand friction (6N, 6N) (:meth:`Geometry.friction_matrix`). ``lubrication=True`` (needs ``order``) adds to
        every pair closer than ``LUBRICATION_CUTOFF`` = 3 radii the exact two-sphere friction (Jeffrey & Onishi's
        functions, :mod:`particles.linear_system.two_sphere`) minus that pair's friction at the same order
        (:mod:`particles.linear_system.lubrication`): exact for two spheres at any gap, pairwise-additive near field
        for more; forces and torques only."""
        m = self.mobility_matrix(positions, order=order)
        gamma = np.linalg.inv(m)
        if not lubrication:
            return gamma
        if order is None:
            raise ValueError("lubrication=True needs an order (the truncation the correction completes), got "
                             "order=None")
        from .linear_system.lubrication import corrected_friction

        return corrected_friction(_v.positions(positions), gamma, order, self.radius, self.viscosity)

    def particle_stresslets(self, positions, forces=None, torques=None, modes=None, order: int = 1) -> np.ndarray:
        """Particle (Landau-Batchelor) stresslets (N, 3, 3) of every sphere from the linear system to ``order``:
        the one-body :meth:`stresslet` at order 1, plus the stresslets the spheres induce in one another above
        (``(20/3) pi eta b^3 (1 + b^2 lap/10) e`` of the others' strain far apart)."""
        from .linear_system.system import stresslets

        pos, f, t, modes = self._config(positions, forces, torques, modes)
        system = self.traction_system(pos, order)
        _, _, coef = system.solve(f, t, None if modes is None else modes.slip)
        return stresslets(system, coef)

    def traction_system(self, positions, order: int):
        """The paper's linear system for the traction coefficients of the spheres at ``positions``, truncated at
        l_max = ``order`` (a :class:`particles.linear_system.TractionSystem`; keep it to reuse its pair blocks).

        Raises:
            ValueError: order not an integer in 1..30.
            OverlapError: two spheres touch or overlap (distance <= 2b): the expansion needs separated spheres.
        """
        from .linear_system import make_system

        return make_system(_v.positions(positions), self.radius, self.viscosity, order)

    def propulsion_matrix(self, positions, mode: str) -> np.ndarray:
        """Dense propulsion operator (6N, N k) of one mode (k = 2r+1 compact components).

        Column ``j k + c`` is the response ``(V, Omega)`` (rows ``3 i + alpha`` and ``3N + 3 i + alpha``)
        to compact component c of ``V_j^(l sigma)``; includes ``V^A``/``Omega^A`` for 1s and 2a.
        """
        if mode not in ("1s", "2a") + ACTIVE_MODES:
            raise ValueError(f"unknown slip mode {mode!r}; valid: {['1s', '2a', *ACTIVE_MODES]}")
        pos, *_ = self._config(positions)
        n = pos.shape[0]
        r = MODE_RANK[mode]
        k = 2 * r + 1
        out = np.zeros((6 * n, n * k))
        if mode in ("1s", "2a"):
            eye = np.eye(3)
            for i in range(n):
                if mode == "1s":
                    out[3 * i:3 * i + 3, 3 * i:3 * i + 3] = -eye
                else:
                    out[3 * n + 3 * i:3 * n + 3 * i + 3, 3 * i:3 * i + 3] = -eye / self.radius
            return out
        basis = np.eye(3) if r == 1 else compact_basis(r)
        x = pos[:, None, :] - pos[None, :, :]
        off = ~np.eye(n, dtype=bool)
        for c in range(k):
            vt = np.zeros((n, n, 3))
            vr = np.zeros((n, n, 3))
            vt[off] = _g.propulsion_t(mode, x[off], basis[c], self.radius)
            vr[off] = _g.propulsion_r(mode, x[off], basis[c], self.radius)
            # rows (i, alpha), columns (j, c)
            out[:3 * n, c::k] = vt.transpose(0, 2, 1).reshape(3 * n, n)
            out[3 * n:, c::k] = vr.transpose(0, 2, 1).reshape(3 * n, n)
        return out

    # --------------------------------------------------------------------------- fields
    def _fields(self, points, positions, forces, torques, modes):
        from ._unbounded_kernels import flow_kernel

        pts = _v.array(points, "points", (None, 3))
        pos, f, t, modes = self._config(positions, forces, torques, modes)
        vel = np.zeros((3, pts.shape[0]))
        prs = np.zeros(pts.shape[0])
        args, flags = self._kernel_args(f, t, modes)
        flow_kernel(np.ascontiguousarray(pts.T), np.ascontiguousarray(pos.T), *args, flags, self.radius,
                    self.viscosity, vel, prs)
        return vel.T.copy(), prs

    def flow(self, points, positions, forces=None, torques=None, modes=None, order=None) -> np.ndarray:
        """Fluid velocity (P, 3) at ``points`` (eq. `fluid-flow-irred`), superposition of exact one-sphere flows.

        ``u(r) = G^(1s)_j . F_j + G^(2a)_j . T_j + sum_{l sigma} Pi_j^(l sigma) . V_j^(l sigma)``; exact for one
        sphere. Points inside a sphere are NaN. With ``order`` (int): the flow of the traction solution truncated at
        l_max = order (:meth:`traction_system`), the single layers of all spheres in closed form.
        """
        if order is not None:
            return self._system_fields(points, positions, forces, torques, modes, order)[0]
        return self._fields(points, positions, forces, torques, modes)[0]

    def pressure(self, points, positions, forces=None, modes=None, torques=None, order=None) -> np.ndarray:
        """Fluid pressure (P,) at ``points`` (eq. `fuid-pressure-irred`): ``P_j . F_j + Lambda^(2s)_j . V^(2s)_j +
        Lambda^(3s)_j . V^(3s)_j`` (only body forces and symmetric modes make pressure); NaN inside spheres. With
        ``order`` (int): the pressure of the traction solution to that order (torques then matter through the
        induced stresslets)."""
        if order is not None:
            return self._system_fields(points, positions, forces, torques, modes, order)[1]
        return self._fields(points, positions, forces, None, modes)[1]

    def _system_fields(self, points, positions, forces, torques, modes, order):
        pts = _v.array(points, "points", (None, 3))
        pos, f, t, modes = self._config(positions, forces, torques, modes)
        system = self.traction_system(pos, order)
        n = pos.shape[0]
        f = np.zeros((n, 3)) if f is None else f
        t = np.zeros((n, 3)) if t is None else t
        _, _, coef = system.solve(f, t, None if modes is None else modes.slip)
        return system.fields(pts, coef)

    # --------------------------------------------------------------------------- dissipation
    def dissipation(self, positions, forces=None, torques=None, modes=None, order=None) -> float:
        """Power dissipated in the fluid [force velocity].

        ``E_dot = (F, T) . mu . (F, T) + sum_i sum_{l sigma} pi eta b k_(l sigma) |V_i^(l sigma)|^2
        - (20/3) pi eta b^2 sum_{i != j} V_i^(2s) : (1 + b^2 lap/10) e_j(R_i)``,
        i.e. the exact form ``F mu F + s K s`` (``K`` the Schur complement of the grand resistance in
        the slip coordinates) with RPY mobilities, the exact one-body K and the leading (r^-3) pair
        term of K, from the 2s modes (e_j the strain rate of sphere j's 2s flow). Exact for one sphere.
        Overlapping pairs (r < 2b), where superposition has no meaning, enter with their pair term
        evaluated at contact (r = 2b, same direction).
        
        With ``order`` (int): from the full solution of the linear system to that order (every slip mode and pair
        term, :func:`particles.linear_system.system.dissipation`).
        """
        if order is not None:
            from .linear_system.system import dissipation

            pos, f, t, modes = self._config(positions, forces, torques, modes)
            return dissipation(self.traction_system(pos, order), f, t, modes)
        pos, f, t, modes = self._config(positions, forces, torques, modes)
        n = pos.shape[0]
        b, eta = self.radius, self.viscosity
        total = 0.0
        if f is not None or t is not None:
            V, W = self.rigid_body_motion(pos, forces=f, torques=t)
            if f is not None:
                total += float(np.sum(f * V))
            if t is not None:
                total += float(np.sum(t * W))
        if modes is None:
            return total
        for mode, k in DISSIPATION_COEFFICIENT.items():
            full = modes.full(mode)
            total += np.pi * eta * b * k * float(np.sum(full * full))
        e2 = modes.full("2s")
        if n > 1 and np.any(e2):
            total += self._pair_dissipation_2s(pos, e2)
        return total

    def volume_dissipation(self, positions, forces=None, torques=None, modes=None, order=None, *, n_radial: int = 40,
                           n_theta: int = 32, sharpness: float = 12.0, step: float = 1e-4) -> float:
        """The viscous dissipation ``Int 2 eta e:e dV`` over the fluid by quadrature [force velocity]: an independent
        check of :meth:`dissipation` (equal for an exact Stokes flow; with ``order`` the flow of the linear system's
        solution, :meth:`flow`).

        The fluid is split among the spheres by the partition of unity ``w_i = d_i^-q / sum_j d_j^-q`` (d_j the
        distance to centre j, q = ``sharpness``); sphere i's share is integrated in spherical coordinates about
        R_i, ``r = b/t`` with ``n_radial`` Gauss-Legendre nodes in t in (0, 1) (the r^-4 tail of a Stokeslet's
        e:e becomes a polynomial in t) times :func:`particles.quadrature.sphere_quadrature` (``n_theta``,
        ``2 n_theta``); points inside another sphere carry no fluid. The strain rate is the central difference of
        the flow with ``step`` [length] (error ~ step^2).
        """
        from .quadrature import sphere_quadrature

        pos, f, t, modes = self._config(positions, forces, torques, modes)
        b, eta, n = self.radius, self.viscosity, pos.shape[0]
        for name, val, low in (("n_radial", n_radial, 2), ("n_theta", n_theta, 2)):
            if int(val) != val or val < low:
                raise ValueError(f"{name} must be an integer >= {low}, got {val!r}")
        q = _v.positive_scalar(sharpness, "sharpness")
        h = _v.positive_scalar(step, "step")
        if h >= 0.1 * b:
            raise ValueError(f"step must be < 0.1 b = {0.1 * b:g} (central differences of the flow), got {step!r}")
        if order is None:
            def flow(x):
                return self._fields(x, pos, f, t, modes)[0]
        else:
            system = self.traction_system(pos, order)
            _, _, coef = system.solve(np.zeros((n, 3)) if f is None else f, np.zeros((n, 3)) if t is None else t,
                                      None if modes is None else modes.slip)

            def flow(x):
                return system.fields(x, coef)[0]
        tn, tw = np.polynomial.legendre.leggauss(int(n_radial))
        tn, tw = 0.5 * (tn + 1), 0.5 * tw
        dirs, dw = sphere_quadrature(int(n_theta))
        r = b / tn
        total = 0.0
        for i in range(n):
            x = (pos[i] + r[:, None, None] * dirs[None]).reshape(-1, 3)
            wq = (tw * b**3 / tn**4)[:, None] * dw[None]                       # r^2 dr dOmega = b^3/t^4 dt dOmega
            d = np.linalg.norm(x[:, None, :] - pos[None], axis=2)                # (P, N)
            fluid = np.all(d >= b * (1 - 1e-12), axis=1)
            with np.errstate(over="ignore"):
                inv = (b / np.maximum(d, b)) ** q
            share = inv[:, i] / inv.sum(axis=1)
            xs = x[fluid]
            grad = np.empty((len(xs), 3, 3))
            for a in range(3):
                dx = np.zeros(3)
                dx[a] = h
                grad[:, :, a] = (flow(xs + dx) - flow(xs - dx)) / (2 * h)
            e = 0.5 * (grad + grad.transpose(0, 2, 1))
            total += float(np.sum(wq.ravel()[fluid] * share[fluid] * 2 * eta * np.einsum("pab,pab->p", e, e)))
        return total

    def _pair_dissipation_2s(self, pos, e2) -> float:
        b, eta = self.radius, self.viscosity
        total = 0.0
        n = pos.shape[0]
        for i in range(n):  # O(N^2) memory-light loop over receivers
            x = pos[i] - np.delete(pos, i, axis=0)
            r = np.linalg.norm(x, axis=1, keepdims=True)
            x = np.where(r < 2 * b, x * (2 * b / r), x)  # overlapping pairs: evaluated at contact
            ej = np.delete(e2, i, axis=0)
            total += -(20.0 / 3.0) * np.pi * eta * b**2 * float(np.sum(_faxen_strain_2s(x, ej, e2[i], b)))
        return total


def _faxen_strain_2s(x, ej, ei, b):
    """``E_i : (1 + b^2 lap/10) e_j`` at displacement x = R_i - R_j of the 2s flow of sphere j (vector over j).

    With ``u = (b^4/2) grad(phi) + (5/2) b^2 x phi``: ``(1 + b^2 lap/10) e = b^4 grad grad phi +
    (5/2) b^2 [phi I + sym(x grad(phi))]``; the trace term drops against the traceless E_i.
    """
    r2 = np.einsum("pa,pa->p", x, x)
    ex = np.einsum("pab,pb->pa", ej, x)  # E_j x
    phi = np.einsum("pa,pa->p", x, ex) / r2**2.5
    grad = 2 * ex / r2[:, None] ** 2.5 - 5 * phi[:, None] * x / r2[:, None]
    eix = np.einsum("ab,pb->pa", ei, x)  # E_i x
    xeix = np.einsum("pa,pa->p", x, eix)
    # E_i : grad grad phi
    hess = (2 * np.einsum("ab,pab->p", ei, ej) / r2**2.5 - 10 * np.einsum("pa,pa->p", eix, ex) / r2**3.5
            - 5 * np.einsum("pa,pa->p", eix, grad) / r2 + 10 * phi * xeix / r2**2)
    return b**4 * hess + 2.5 * b**2 * np.einsum("pa,pa->p", eix, grad)


def precompile(walls: bool = True) -> float:
    """Compile (or load from numba's cache) the unbounded-fluid kernels and, with ``walls``, the no-slip wall's
    image kernel (:mod:`particles._wall_kernels`); returns the seconds it took.

    The first call of :meth:`Unbounded.rigid_body_motion`, :meth:`Unbounded.flow` or
    :meth:`particles.Wall.rigid_body_motion` in a process pays this cost otherwise (on an empty cache a few
    seconds for the unbounded kernels and about 15 s for the wall's; well under one second with a warm cache).
    The pair sums of :meth:`Unbounded.rigid_body_motion` compile once per combination of terms a call has
    (:func:`particles._unbounded_kernels._pair_rows`): this compiles the one with every term and the one with
    forces and torques (:meth:`Unbounded.apply_mobility`, the Brownian noise); others compile when first used.
    """
    import time

    t0 = time.perf_counter()
    fluid = Unbounded(radius=1.0, viscosity=1.0)
    pos = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 0.0]])
    modes = SlipModes.uniaxial(np.array([[0, 0, 1.0], [0, 1.0, 0]]), V2s=1.0, V3t=1.0, V3a=1.0, V3s=1.0, V4a=1.0)
    fluid.rigid_body_motion(pos, forces=np.ones((2, 3)), torques=np.ones((2, 3)), modes=modes)
    fluid.apply_mobility(pos, forces=np.ones((2, 3)), torques=np.ones((2, 3)))
    fluid.flow(np.array([[0.0, 0.0, 5.0]]), pos, forces=np.ones((2, 3)), modes=modes)
    if walls:
        from .plane import Wall

        Wall(radius=1.0, viscosity=1.0).rigid_body_motion(pos + [0.0, 0.0, 2.0], forces=np.ones((2, 3)),
                                                          torques=np.ones((2, 3)), modes=modes)
    return time.perf_counter() - t0
