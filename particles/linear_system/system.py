"""The paper's linear system for the traction coefficients (sec. `Boundary-integral-solution`), solved to any order.

Unknowns: on each sphere i the force density on the fluid ``sigma_i = b^-2 sum c_{i,beta k} Y_k e_beta`` whose
single layer is the flow (induced-force form of the direct boundary integral: the slip's double layer outside a
sphere is the single layer of a density with no force and no torque, so ``Int sigma_i = F_i``,
``Int rho x sigma_i = T_i``). Galerkin's method with the test functions ``e_a Y_k`` of degree ``<= order - 1``
(the paper's traction coefficients ``F^(l)``, ``l <= order``, with their s, a, t parts) gives, on every sphere,

    sum_j A_ij c_j = b^2 Int Y_k (V_i + Omega_i x rho + v_i^A)_a dOmega,

A symmetric positive semi-definite (null vector: the normal density ``n``, the 2t mode, dropped). The degree-1
block is turned into its antisymmetric (torque, 2a), symmetric traceless (2s) and trace (2t) parts.

``c_i = c_i^one + dc_i``: the one-body solution ``c^one`` (exact for each sphere alone: its force, torque and
slip, degree <= 5 for the modes up to 4a) plus the interaction-induced part ``dc`` of degree ``<= order - 1``
solved from the rows of the same degrees. ``order = 1`` (no induced part) is the first reflection: each sphere's
velocity is the Faxen average of the other spheres' exact one-body flows, i.e. today's superposition
(``Unbounded.rigid_body_motion``); ``order -> inf`` converges to the exact many-sphere solution.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.sparse.linalg import LinearOperator, cg

from . import operators as op
from . import solid

__all__ = ["TractionSystem", "ConvergenceError", "SOLVERS", "make_system", "mobility_from_system", "stresslets",
           "dissipation"]

#: solvers of the induced part: dense LU, Jacobi (the paper's iteration, block diagonal), conjugate gradients
SOLVERS = ("auto", "direct", "jacobi", "krylov")
#: 'auto' assembles and factorises the dense induced part up to this many spheres (unbounded fluid): the assembly
#: is one Python-level closed-form block per pair, the Krylov action is compiled. Measured (order 6, residual
#: 1e-12, load ~1): N = 4: direct 0.05 s, krylov 0.13 s; N = 10: 4.9 s vs 0.19 s; N = 20: 24 s vs 0.59 s.
DIRECT_MAX_SPHERES = 4
#: degree of the one-body slip densities (modes up to 4a have irreps J <= 4, components up to degree J + 1)
ONE_BODY_DEG = 5


class ConvergenceError(RuntimeError):
    """An iterative solve did not reach its tolerance within its iteration budget."""


def _degree1_rotation() -> np.ndarray:
    """Orthogonal (9, 9): columns = the degree-1 raw coefficients (3 m + beta, m = 0, 1, 2 for Y_1,-1 Y_1,0 Y_1,1)
    of the Frobenius-orthonormal matrices C (sigma_beta ~ C_{beta gamma} yhat_gamma): 3 antisymmetric
    ``eps_{alpha..}/sqrt2``, 5 symmetric traceless, 1 trace ``I/sqrt3``."""
    gamma_of_m = (1, 2, 0)           # Y_1,-1 ~ y, Y_1,0 ~ z, Y_1,1 ~ x
    eps = np.zeros((3, 3, 3))
    for a, b_, c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        eps[a, b_, c], eps[a, c, b_] = 1.0, -1.0
    mats = [eps[a] / np.sqrt(2) for a in range(3)]
    sym = []
    for a, b_ in ((0, 1), (0, 2), (1, 2)):
        e = np.zeros((3, 3))
        e[a, b_] = e[b_, a] = 1 / np.sqrt(2)
        sym.append(e)
    sym.append(np.diag([1.0, -1.0, 0.0]) / np.sqrt(2))
    sym.append(np.diag([1.0, 1.0, -2.0]) / np.sqrt(6))
    mats += sym + [np.eye(3) / np.sqrt(3)]
    q = np.zeros((9, 9))
    for col, mat in enumerate(mats):
        for m in range(3):
            for beta in range(3):
                q[3 * m + beta, col] = mat[beta, gamma_of_m[m]]
    return q


class _Layout:
    """Rotated coefficient layout of one sphere up to degree deg: [F (3), T (3), S (5), N (1), degree >= 2]."""

    def __init__(self, deg: int):
        self.dens = op.Density(deg)
        s = self.dens.size
        self.rot = np.eye(s)
        if deg >= 1:
            self.rot[3:12, 3:12] = _degree1_rotation()
        self.F = np.arange(0, 3)
        self.T = np.arange(3, 6) if deg >= 1 else np.arange(0)
        self.N = np.arange(11, 12) if deg >= 1 else np.arange(0)
        # induced unknowns: S and degree >= 2
        self.U = np.concatenate([np.arange(6, 11), np.arange(12, s)]) if deg >= 1 else np.arange(0)


class TractionSystem:
    """The Galerkin system of N spheres in an unbounded fluid, truncated at ``order`` (l_max >= 1).

    Args:
        positions ((N, 3) ndarray): centres [length], pairwise distances > 2b (no overlap).
        radius, viscosity: b [length], eta [viscosity].
        order: truncation l_max of the traction expansion (test and induced degrees <= order - 1).
        image: optional image kernel ``(x (P, 1, 3), y (1, Q, 3)) -> (P, Q, 3, 3)`` of a plane boundary (the Green's
            function minus Oseen's); its Galerkin blocks (:mod:`.images`, every ordered pair, self included) are
            added to every pair term.
        image_pressure: optional ``(x (P, 3), y (Q, 3), f (Q, 3)) -> (P,)``, the image pressure of point forces
            (for :meth:`fields`; NaN pressures without it).

    Pair terms are the closed-form multipole-to-local translations of :mod:`.translation` (compiled, matrix free,
    O(N^2) per action); the quadrature blocks of :func:`.operators.pair_block` are their independent reference.
    """

    def __init__(self, positions, radius: float, viscosity: float, order: int, image=None, image_pressure=None):
        self.image = image
        self.image_pressure = image_pressure
        self._image_blocks = {}
        self.pos = np.ascontiguousarray(positions, dtype=float)
        self.b, self.eta = float(radius), float(viscosity)
        self.order = int(order)
        self.n = self.pos.shape[0]
        self.tgt = _Layout(max(self.order - 1, 1))              # test rows: F, T and the induced unknowns U
        self.big = _Layout(max(ONE_BODY_DEG, self.order - 1))   # source layout (one-body + induced)
        self.U = self.tgt.U if self.order > 1 else np.arange(0)
        self._translators = {}
        self._self_uu = None
        self._self_full = None
        self._self_big_chol = None
        self._chol = None
        self.iterations = 0

    # ------------------------------------------------------------------ blocks
    def _translator(self, src_deg: int):
        from .translation import Translator

        if src_deg not in self._translators:
            self._translators[src_deg] = Translator(src_deg, self.tgt.dens.deg, self.b, self.eta)
        return self._translators[src_deg]

    def _rows(self):
        """Target row indices of F, T and U (U empty at order 1) in the rotated test layout."""
        return self.tgt.F, self.tgt.T, self.U

    def _self_big(self) -> np.ndarray:
        if self._self_full is None:
            raw = op.self_block(self.big.dens.deg, self.big.dens, self.b, self.eta)
            self._self_full = self.big.rot.T @ raw @ self.big.rot
        return self._self_full

    def _self_u(self) -> np.ndarray:
        if self._self_uu is None:
            raw = op.self_block(self.tgt.dens.deg, self.tgt.dens, self.b, self.eta)
            a = self.tgt.rot.T @ raw @ self.tgt.rot
            self._self_uu = a[np.ix_(self.U, self.U)]
        return self._self_uu

    def _pair_rows(self, coef_rot: np.ndarray, layout: _Layout) -> np.ndarray:
        """Rotated test rows (N, 3 K_t) of ``sum_{j != i} A_ij c_j`` for rotated coefficients (N, layout size)."""
        raw = coef_rot @ layout.rot.T
        n3 = np.abs(raw).reshape(self.n, -1, 3).max(axis=(0, 2))
        nz = np.nonzero(n3 > 0)[0]
        deg = int(solid.degrees(layout.dens.deg)[nz[-1]]) if len(nz) else 0
        k = solid.n_harmonics(deg)
        if self.n > 1:
            rows = self._translator(deg).apply(self.pos, np.ascontiguousarray(raw[:, :3 * k])) @ self.tgt.rot
        else:
            rows = np.zeros((self.n, self.tgt.dens.size))
        if self.image is not None:
            size = coef_rot.shape[1]
            for i in range(self.n):
                for j in range(self.n):
                    rows[i] += self._image_block(i, j)[:, :size] @ coef_rot[j]
        return rows

    def _image_block(self, i: int, j: int) -> np.ndarray:
        """Rotated image block (3 K_t, S_big): sphere j's density through the boundary, tested on sphere i."""
        from .images import image_block

        if (i, j) not in self._image_blocks:
            raw = image_block(self.image, self.tgt.dens.deg, self.big.dens.deg, self.b, self.pos[i], self.pos[j])
            self._image_blocks[(i, j)] = self.tgt.rot.T @ raw @ self.big.rot
        return self._image_blocks[(i, j)]

    def pair_block(self, i: int, j: int) -> np.ndarray:
        """Rotated induced pair block A_ij[U, U] (closed form)."""
        a = np.zeros((len(self.U), len(self.U)))
        if i != j:
            raw = self._translator(self.tgt.dens.deg).block(self.pos[i] - self.pos[j])
            a += (self.tgt.rot.T @ raw @ self.tgt.rot)[np.ix_(self.U, self.U)]
        if self.image is not None:
            a += self._image_block(i, j)[np.ix_(self.U, self.U)]
        return a

    # ------------------------------------------------------------------ one body
    def one_body(self, forces, torques, slip_fields=None):
        """Rotated one-body coefficients (N, S_big), ``V^one``, ``Omega^one`` (N, 3).

        ``slip_fields``: callable ``normals (Q, 3) -> (N, Q, 3)`` slip velocities, or None.
        """
        b, n = self.b, self.n
        lay = self.big
        c = np.zeros((n, lay.dens.size))
        c[:, lay.F] = forces / np.sqrt(4 * np.pi)
        c[:, lay.T] = -torques / (b * np.sqrt(8 * np.pi / 3))
        V = forces / (6 * np.pi * self.eta * b)
        W = torques / (8 * np.pi * self.eta * b**3)
        if slip_fields is not None:
            s = self.slip_projections(slip_fields)
            u = lay.U
            if self._self_big_chol is None:  # the same self block for every sphere and every right-hand side
                self._self_big_chol = sla.cho_factor(self._self_big()[np.ix_(u, u)])
            cu = sla.cho_solve(self._self_big_chol, s[:, u].T).T
            cu[np.abs(cu) < 1e-15 * max(np.abs(cu).max(), 1e-300)] = 0.0        # exact zeros of absent irreps
            c[:, u] += cu
            V = V - s[:, lay.F] / (np.sqrt(4 * np.pi) * b * b)
            W = W + s[:, lay.T] / (b**3 * np.sqrt(8 * np.pi / 3))
        return c, V, W

    def slip_projections(self, slip_fields) -> np.ndarray:
        """Rotated Galerkin projections (N, S_big) ``b^2 Int Y_k v^A_a dOmega`` of the slip velocities."""
        lay = self.big
        nodes, w = solid.surface_rule(2 * lay.dens.deg + 2)
        v = slip_fields(nodes)                                                  # (N, Q, 3)
        s = self.b**2 * np.einsum("qk,q,iqa->ika", solid.regular(nodes, lay.dens.deg), w, v).reshape(self.n, -1)
        return s @ lay.rot

    # ------------------------------------------------------------------ induced part
    def _assemble(self):
        """Dense induced-part matrix over all spheres (rows and columns U of every sphere)."""
        m = len(self.U)
        A = np.zeros((self.n * m, self.n * m))
        diag = self._self_u()
        for i in range(self.n):
            for j in range(self.n):
                if j != i or self.image is not None:
                    A[i * m:(i + 1) * m, j * m:(j + 1) * m] = self.pair_block(i, j)
            A[i * m:(i + 1) * m, i * m:(i + 1) * m] += diag
        return A

    def _induced_rows(self, dc: np.ndarray) -> np.ndarray:
        full = np.zeros((self.n, self.tgt.dens.size))
        full[:, self.U] = dc
        return self._pair_rows(full, self.tgt)

    def _matvec(self, x):
        m = len(self.U)
        x = x.reshape(self.n, m)
        return (x @ self._self_u().T + self._induced_rows(x)[:, self.U]).ravel()

    def solve(self, forces=None, torques=None, slip_fields=None, solver: str = "auto", tol: float = 1e-12,
              maxiter: int = 500):
        """Rigid-body motion (N, 3), (N, 3) and the rotated coefficients (N, S_big) of the mobility problem.

        ``solver``: 'direct' (Cholesky of the dense induced part), 'jacobi' (the paper's block iteration), 'krylov'
        (conjugate gradients preconditioned by the self blocks, matrix free) or 'auto' (direct up to
        :data:`DIRECT_MAX_SPHERES` spheres, or with images, and up to 3000 unknowns; else krylov); iterative solves stop at relative residual ``tol`` and raise :class:`ConvergenceError` beyond
        ``maxiter`` iterations with the residual reached. ``self.iterations`` holds the count.
        """
        if solver not in SOLVERS:
            raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
        n, b = self.n, self.b
        f = np.zeros((n, 3)) if forces is None else np.asarray(forces, dtype=float)
        t = np.zeros((n, 3)) if torques is None else np.asarray(torques, dtype=float)
        c1, V, W = self.one_body(f, t, slip_fields)
        Fr, Tr, u = self._rows()
        self.iterations = 0
        if n == 1 and self.image is None:
            return V, W, c1
        g = self._pair_rows(c1, self.big)                   # first reflection on every test row
        dV, dW = g[:, Fr], g[:, Tr]
        coef = c1.copy()
        if len(u):
            dc = self._solve_induced(-g[:, u], solver, tol, maxiter)
            if np.any(dc):
                g2 = self._induced_rows(dc)
                dV, dW = dV + g2[:, Fr], dW + g2[:, Tr]
            coef[:, u] += dc
        V = V + dV / (np.sqrt(4 * np.pi) * b * b)
        W = W - dW / (b**3 * np.sqrt(8 * np.pi / 3))
        return V, W, coef

    def _solve_induced(self, rhs, solver, tol, maxiter):
        n, m = rhs.shape
        bnorm = np.linalg.norm(rhs)
        if bnorm == 0.0:
            return np.zeros_like(rhs)
        if solver == "auto":  # dense assembly costs a Python-level block per pair: only for a few spheres
            solver = "direct" if (n <= DIRECT_MAX_SPHERES or self.image is not None) and n * m <= 3000 else "krylov"
        if solver == "direct":
            if self._chol is None:
                self._chol = sla.cho_factor(self._assemble())
            return sla.cho_solve(self._chol, rhs.ravel()).reshape(n, m)
        dinv = sla.cho_factor(self._self_u())

        def precondition(r):
            return sla.cho_solve(dinv, r.reshape(n, m).T).T.ravel()

        if solver == "jacobi":
            x = np.zeros(n * m)
            res = 1.0
            for it in range(maxiter + 1):
                r = rhs.ravel() - self._matvec(x)
                res = np.linalg.norm(r) / bnorm
                if res <= tol:
                    self.iterations = it
                    return x.reshape(n, m)
                if it < maxiter:
                    x = x + precondition(r)
            raise ConvergenceError(f"Jacobi iteration did not reach tol={tol:g} in maxiter={maxiter} "
                                   f"iterations (relative residual {res:.3g})")
        count = [0]

        def cb(_):
            count[0] += 1

        A = LinearOperator((n * m, n * m), matvec=self._matvec)
        M = LinearOperator((n * m, n * m), matvec=precondition)
        x, info = cg(A, rhs.ravel(), rtol=tol, atol=0.0, maxiter=maxiter, M=M, callback=cb)
        self.iterations = count[0]
        if info != 0:
            res = np.linalg.norm(rhs.ravel() - self._matvec(x)) / bnorm
            raise ConvergenceError(f"conjugate gradients did not reach tol={tol:g} in maxiter={maxiter} "
                                   f"iterations (relative residual {res:.3g})")
        return x.reshape(n, m)

    # ------------------------------------------------------------------ fields
    def fields(self, points, coef) -> tuple[np.ndarray, np.ndarray]:
        """Flow (P, 3) and pressure (P,) at points (P, 3) of the solution ``coef`` (N, S_big) of :meth:`solve`:
        the exact single layers of all densities (NaN inside a sphere)."""
        pts = np.asarray(points, dtype=float)
        u = np.zeros((pts.shape[0], 3))
        p = np.zeros(pts.shape[0])
        inside = np.zeros(pts.shape[0], dtype=bool)
        for j in range(self.n):
            x = pts - self.pos[j]
            inside |= np.einsum("pa,pa->p", x, x) < self.b**2
        ok = ~inside
        for j in range(self.n):
            raw = self.big.rot @ coef[j]
            uu, pp = op.field_values(self.big.dens, self.b, self.eta, pts[ok] - self.pos[j], raw)
            u[ok] += uu
            p[ok] += pp
            if self.image is not None:
                from .images import image_field, image_pressure

                u[ok] += image_field(self.image, pts[ok], self.pos[j], raw, self.big.dens.deg, self.b)
                if self.image_pressure is not None:
                    p[ok] += image_pressure(self.image_pressure, pts[ok], self.pos[j], raw, self.big.dens.deg,
                                            self.b)
        if self.image is not None and self.image_pressure is None:
            p[:] = np.nan
        u[inside] = np.nan
        p[inside] = np.nan
        return u, p


MAX_ORDER = 30


def check_order(order) -> int:
    """``order`` as an int, or ValueError unless it is an integer in 1..MAX_ORDER."""
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or not 1 <= order <= MAX_ORDER:
        raise ValueError(f"order must be an integer in 1..{MAX_ORDER} (the truncation l_max of the traction "
                         f"expansion), got {order!r}")
    return int(order)


def make_system(positions, radius: float, viscosity: float, order, image=None, image_pressure=None) -> TractionSystem:
    """A validated :class:`TractionSystem`: ``order`` an integer in 1..30, no two spheres touching (distance > 2b).

    Raises:
        ValueError: a bad order. particles.OverlapError: touching or overlapping spheres, naming the pair.
    """
    from scipy.spatial import cKDTree

    from ..errors import OverlapError

    order = check_order(order)
    pos = np.asarray(positions, dtype=float)
    if pos.shape[0] > 1:
        pairs = cKDTree(pos).query_pairs(2 * radius, output_type="ndarray")
        if len(pairs):
            i, j = sorted(pairs[0])
            d = np.linalg.norm(pos[i] - pos[j])
            raise OverlapError(f"positions: spheres {i} and {j} touch or overlap (distance {d:.6g} <= 2b = "
                               f"{2 * radius:.6g}); the linear system of order={order} needs separated spheres")
    return TractionSystem(pos, radius, viscosity, order, image=image, image_pressure=image_pressure)


def mobility_from_system(system: TractionSystem) -> np.ndarray:
    """Grand mobility (6N, 6N) ``[[mu^TT, mu^TR], [mu^RT, mu^RR]]`` of a system: one solve per unit force/torque."""
    n = system.n
    out = np.zeros((6 * n, 6 * n))
    for c in range(6 * n):
        ft = np.zeros(6 * n)
        ft[c] = 1.0
        V, W, _ = system.solve(ft[:3 * n].reshape(n, 3), ft[3 * n:].reshape(n, 3), solver="direct")
        out[:3 * n, c] = V.ravel()
        out[3 * n:, c] = W.ravel()
    return out


def _degree1_raw(coef_rot: np.ndarray, layout: _Layout) -> np.ndarray:
    """Raw degree-1 coefficient matrices C (N, 3, 3), ``sigma_beta ~ C_{beta gamma} yhat_gamma``."""
    raw = coef_rot @ layout.rot.T
    gamma_of_m = (1, 2, 0)
    out = np.zeros((coef_rot.shape[0], 3, 3))
    for m in range(3):
        for beta in range(3):
            out[:, beta, gamma_of_m[m]] = raw[:, 3 + 3 * m + beta]
    return out


def stresslets(system: TractionSystem, coef: np.ndarray) -> np.ndarray:
    """Particle stresslets (N, 3, 3) of a solution (Landau-Batchelor: ``Int [rho f - eta (u n + n u)] dS``, STF;
    sets the far field and the suspension stress): minus the symmetric traceless first moment of the induced force
    density on the fluid, ``S = -b sqrt(4 pi/3) STF(C)`` (the slip's double layer is inside sigma)."""
    c = _degree1_raw(coef, system.big)
    sym = 0.5 * (c + c.transpose(0, 2, 1))
    sym -= np.trace(sym, axis1=1, axis2=2)[:, None, None] * np.eye(3) / 3
    return -system.b * np.sqrt(4 * np.pi / 3) * sym


def dissipation(system: TractionSystem, forces, torques, modes) -> float:
    """Power dissipated in the fluid [force velocity] from the full solution:

        E = sum_i [Int sigma_i . v_i dS + C_i],   C_i = E^one_i - Int sigma^one_i . v^one_i dS,

    sigma the induced force density on the fluid, v the surface velocity (rigid motion plus slip). The physical
    traction is ``-f = sigma - d``, d the density whose single layer is the slip's double layer (no force, no torque,
    fixed by the slip alone), so ``Int d . v = Int d . v^A`` is a one-body constant, read from a free sphere's exact
    dissipation ``E^one = pi eta b sum k |V^(l sigma)|^2`` (:data:`particles.unbounded.DISSIPATION_COEFFICIENT`)."""
    from ..unbounded import DISSIPATION_COEFFICIENT

    n, b = system.n, system.b
    f = np.zeros((n, 3)) if forces is None else np.asarray(forces, dtype=float)
    t = np.zeros((n, 3)) if torques is None else np.asarray(torques, dtype=float)
    slip = None if modes is None else modes.slip
    V, W, coef = system.solve(f, t, slip)
    lay = system.big
    proj = np.zeros((n, lay.dens.size))
    proj[:, lay.F] = np.sqrt(4 * np.pi) * b * b * V
    proj[:, lay.T] = -b**3 * np.sqrt(8 * np.pi / 3) * W
    total = float(np.sum(coef * proj)) / b**2
    if modes is not None:
        s = system.slip_projections(slip)
        total += float(np.sum(coef * s)) / b**2
        c1, v1, w1 = system.one_body(np.zeros((n, 3)), np.zeros((n, 3)), slip)
        p1 = np.zeros_like(proj)
        p1[:, lay.F] = np.sqrt(4 * np.pi) * b * b * v1
        p1[:, lay.T] = -b**3 * np.sqrt(8 * np.pi / 3) * w1
        e_one = sum(np.pi * system.eta * b * k * float(np.sum(modes.full(m) ** 2))
                    for m, k in DISSIPATION_COEFFICIENT.items())
        total += e_one - float(np.sum(c1 * (p1 + s))) / b**2
    return total
