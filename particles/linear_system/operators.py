"""The single-layer operator of Stokes flow between tensorial-harmonic densities on spheres (unbounded fluid).

A force density on the fluid over sphere j (radius b, centre R_j),
``sigma(y) = b^-2 sum_{beta, k} c_{beta k} Y_k(yhat) e_beta`` (``y = R_j + b yhat``; :mod:`.solid`), drives

    u(x) = Int G(x - y) . sigma(y) dS_y,      G(r) = (I/r + r r/r^3)/(8 pi eta).

With ``r r/r^3 = I/r - grad grad r`` this is Papkovich-Neuber's form ``u = 2 Phi - grad(x.Phi - chi)``,
``u_a = Phi_a - x_g d_a Phi_g + d_a chi``, ``p = -2 eta div Phi`` (x from R_j), with the harmonic potentials

    Phi(x) = (1/8 pi eta) Int sigma(y)/|x - y| dS_y,      chi(x) = (1/8 pi eta) Int b yhat.sigma(y)/|x - y| dS_y,

whose multipole (outside the sphere) and Taylor (inside) expansions are finite and exact (:mod:`.solid`): the flow
and pressure of every density are known in closed form everywhere, the surface included (the single-layer velocity
is continuous across it). The Galerkin matrix element between sphere i's test function ``e_a Y_k`` and sphere j's
density is ``A_{(ak),(bk')} = b^2 Int Y_k(rhat) u_a^{(bk')}(R_i + b rhat) dOmega``: exact by quadrature for the self
block (a polynomial on the sphere), spectrally convergent (as ``(b/|R_i - R_j|)^n``) for a pair.
"""

from __future__ import annotations

import numpy as np

from . import solid

__all__ = ["Density", "potential_coefficients", "field", "self_block", "pair_block"]


class Density:
    """Index bookkeeping of a density of degree <= deg: ``c`` (3, (deg+1)^2), flattened ``3 k + beta``."""

    def __init__(self, deg: int):
        self.deg = int(deg)
        self.k = solid.n_harmonics(self.deg)
        self.size = 3 * self.k
        self.n = solid.degrees(self.deg)
        # M[beta, k, k''] = Int yhat_beta Y_k Y_k'' dOmega (degree k'' <= deg + 1), exact
        nodes, w = solid.surface_rule(2 * self.deg + 2)
        y = solid.regular(nodes, self.deg + 1)
        self.yhat_moment = np.einsum("qb,qk,ql,q->bkl", nodes, y[:, :self.k], y, w)


def potential_coefficients(dens: Density, b: float, eta: float, interior: bool):
    """Matrices mapping flattened density coefficients to the solid-harmonic coefficients of the potentials.

    Returns ``(phi, chi)``: ``phi`` (K, S) with ``Phi_g = sum_k H_k (phi @ c_g)``; ``chi`` (K+, S) with
    ``chi = sum_k H_k (chi @ c_flat)``; H = b^n I_k outside (``interior=False``) or R_k/b^(n+1) inside.
    """
    n1 = solid.degrees(dens.deg + 1)
    scale1 = 1.0 / (2 * eta * (2 * n1 + 1)) * (b ** n1 if not interior else b ** (-n1 - 1.0))
    phi = np.diag(scale1[:dens.k])                              # acts on c_g (K,)
    # chi density b yhat . sigma = (1/b) sum_beta yhat_beta sum_k c_{beta k} Y_k: coefficients on Y_k''
    chi = np.einsum("bkl->lkb", dens.yhat_moment).reshape(len(n1), dens.size) * b   # flattened index 3k + beta
    chi = scale1[:, None] * chi
    return phi, chi


def field(dens: Density, b: float, eta: float, x: np.ndarray, interior: bool = False):
    """Velocity (M, 3, S) and pressure (M, S) at points x (M, 3) (from the sphere's centre) per unit coefficient.

    Column ``3 k + beta`` is the field of the density ``b^-2 Y_k e_beta``. Points must lie outside the sphere
    (``interior=False``) or inside or on it (``interior=True``).
    """
    phi, chi = potential_coefficients(dens, b, eta, interior)
    fn = solid.regular if interior else solid.irregular
    h, dh = solid.gradient(fn, x, dens.deg + 1)
    m = x.shape[0]
    hp = h[:, :dens.k] @ phi                                    # (M, K): Phi_g per unit c_{g k}
    dhp = np.einsum("mak,kl->mal", dh[:, :, :dens.k], phi)       # (M, 3, K): d_a Phi_g per unit c_{g k}
    dchi = np.einsum("mak,ks->mas", dh, chi)                     # (M, 3, S)
    u = np.zeros((m, 3, dens.k, 3))
    for g in range(3):
        u[:, g, :, g] += hp
        u[:, :, :, g] -= x[:, g, None, None] * dhp
    u = u.reshape(m, 3, dens.size) + dchi
    p = np.zeros((m, dens.k, 3))
    for g in range(3):
        p[:, :, g] = -2 * eta * dhp[:, g, :]
    return u, p.reshape(m, dens.size)


def field_values(dens: Density, b: float, eta: float, x: np.ndarray, coef: np.ndarray, interior: bool = False,
                 chunk: int = 16384):
    """Velocity (M, 3) and pressure (M,) at points x (M, 3) of one density with coefficients ``coef`` (S,) (column
    layout of :func:`field`): the same numbers as ``field(...) @ coef``, contracted before the points so that the
    cost is O(M K) instead of O(M K S) (in chunks of ``chunk`` points)."""
    phi, chi = potential_coefficients(dens, b, eta, interior)
    fn = solid.regular if interior else solid.irregular
    c3 = np.asarray(coef, dtype=float).reshape(dens.k, 3)
    pc = phi @ c3                                               # (K, 3): Phi_g's coefficients
    xc = chi @ np.asarray(coef, dtype=float)                    # (K_full,): chi's coefficients
    m = x.shape[0]
    u = np.empty((m, 3))
    p = np.empty(m)
    for lo in range(0, m, int(chunk)):
        xs = x[lo:lo + int(chunk)]
        h, dh = solid.gradient(fn, xs, dens.deg + 1)
        d = dh[:, :, :dens.k] @ pc                              # (M, 3, 3): d_a Phi_g
        u[lo:lo + len(xs)] = h[:, :dens.k] @ pc - np.einsum("mag,mg->ma", d, xs) + dh @ xc
        p[lo:lo + len(xs)] = -2 * eta * np.einsum("mgg->m", d)
    return u, p


def _test_projection(target_deg: int, b: float, nodes, weights, u):
    """``b^2 Int Y_k u_a dOmega`` (3 K_t, S) of surface velocities u (Q, 3, S), row ``3 k + a``."""
    a = solid.project(u, nodes, weights, target_deg)           # (K_t, 3, S)
    return b * b * a.reshape(-1, u.shape[2])


def self_block(target_deg: int, dens: Density, b: float, eta: float) -> np.ndarray:
    """Self Galerkin block (3 K_t, S): sphere's own density tested on its own surface (exact)."""
    nodes, w = solid.surface_rule(target_deg + dens.deg + 2)
    u, _ = field(dens, b, eta, b * nodes, interior=True)
    return _test_projection(target_deg, b, nodes, w, u)


def pair_quadrature_degree(target_deg: int, source_deg: int, distance: float, b: float,
                           eps: float = 1e-16) -> int:
    """Exactness degree of the target rule for a pair at centre distance ``distance``: the field's Taylor
    coefficients about the target centre fall as ``(b/distance)^n`` (with the source degree's binomial growth)."""
    ratio = b / distance
    n_tail = int(np.ceil(np.log(eps) / np.log(ratio)))
    return target_deg + max(n_tail + source_deg, 2 * target_deg + 2)


def pair_block(target_deg: int, dens: Density, b: float, eta: float, offset: np.ndarray,
               exact_degree: int | None = None) -> np.ndarray:
    """Pair Galerkin block (3 K_t, S): the density of the sphere at ``-offset`` from the target centre
    (``offset = R_i - R_j``) tested on the target sphere."""
    d = float(np.linalg.norm(offset))
    if exact_degree is None:
        exact_degree = pair_quadrature_degree(target_deg, dens.deg, d, b)
    nodes, w = solid.surface_rule(exact_degree)
    x = np.asarray(offset, dtype=float)[None, :] + b * nodes
    u, _ = field(dens, b, eta, x, interior=False)
    return _test_projection(target_deg, b, nodes, w, u)
