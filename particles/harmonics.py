"""Tensorial spherical harmonics, symmetric-traceless tensors and irreducible decompositions.

Conventions (``docs/conventions.md``):

* ``Y^(l)(n) = Delta^(l) . n^{(x) l}`` -- the symmetric-traceless (STF) part of the l-fold
  outer product of the unit vector ``n``: ``Y^(0)=1, Y^(1)=n, Y^(2)=nn - I/3,
  Y^(3)=nnn - (n I + ...)/5`` as listed in the paper's appendix. The paper's definition
  ``(-1)^l r^(l+1) grad^(l) r^-1`` equals ``(2l-1)!! Y^(l)`` (tested).
* Orthogonality on the unit sphere (this normalisation):
  ``(1/4pi) Int Y^(l) Y^(l') dOmega = delta_ll' l!/(2l+1)!! Delta^(l)``.
* ``Delta^(l)`` is the orthogonal projector (Frobenius inner product) onto STF rank-l tensors.
* Compact storage of an STF rank-l tensor: its 2l+1 components whose index multiset contains
  at most one ``z``, ordered lexicographically (``x < y < z``). Rank 2: ``xx, xy, xz, yy, yz``;
  rank 3: ``xxx, xxy, xxz, xyy, xyz, yyy, yyz``; rank 4: 9 components. All other components
  follow from symmetry and tracelessness.

Full tensors are numpy arrays whose last ``l`` axes have length 3.
"""

from __future__ import annotations

import itertools
from functools import lru_cache
from math import factorial

import numpy as np

__all__ = [
    "LMAX",
    "double_factorial",
    "stf_projector",
    "stf",
    "harmonic",
    "compact_labels",
    "compact_basis",
    "to_compact",
    "from_compact",
    "levi_civita",
    "compose_reducible",
    "decompose_reducible",
    "antisymmetric_weight",
    "expansion_norm",
    "trace_weight",
]

#: highest rank supported by the compact storage and the projectors
LMAX = 5

_EPS = np.zeros((3, 3, 3))
for _a, _b, _c in itertools.permutations(range(3)):
    _EPS[_a, _b, _c] = np.linalg.det(np.eye(3)[[_a, _b, _c]])
_EPS.setflags(write=False)


def levi_civita() -> np.ndarray:
    """The Levi-Civita tensor ``eps_abc`` as a read-only (3, 3, 3) array."""
    return _EPS


def double_factorial(n: int) -> int:
    """``n!!`` with the convention ``(-1)!! = 0!! = 1``."""
    if n < -1:
        raise ValueError(f"double factorial defined for n >= -1, got n={n}")
    out = 1
    while n > 1:
        out *= n
        n -= 2
    return out


def _check_rank(l: int) -> None:
    if not (0 <= int(l) <= LMAX) or int(l) != l:
        raise ValueError(f"rank l must be an integer in [0, {LMAX}], got {l!r}")


@lru_cache(maxsize=None)
def _stf_basis(l: int) -> np.ndarray:
    """Orthonormal basis (3**l, 2l+1) of the STF rank-l subspace (Frobenius product)."""
    if l == 0:
        return np.ones((1, 1))
    n = 3**l
    # symmetriser as a matrix
    sym = np.zeros((n, n))
    for idx in itertools.product(range(3), repeat=l):
        row = np.ravel_multi_index(idx, (3,) * l)
        perms = set(itertools.permutations(idx))
        for p in perms:
            sym[row, np.ravel_multi_index(p, (3,) * l)] += 1.0 / len(perms)
    u, s, _ = np.linalg.svd(sym)
    sym_basis = u[:, s > 0.5]  # eigenvalues of a projector are 0 or 1
    if l == 1:
        return sym_basis
    # trace over the first two indices
    tr = np.zeros((3 ** (l - 2), n))
    for idx in itertools.product(range(3), repeat=l - 2):
        row = np.ravel_multi_index(idx, (3,) * (l - 2)) if l > 2 else 0
        for a in range(3):
            tr[row, np.ravel_multi_index((a, a) + idx, (3,) * l)] = 1.0
    _, s2, vt = np.linalg.svd(tr @ sym_basis)
    rank = int(np.sum(s2 > 1e-10))
    null = vt[rank:].T
    basis = sym_basis @ null
    assert basis.shape[1] == 2 * l + 1
    return basis


@lru_cache(maxsize=None)
def _projector(l: int) -> np.ndarray:
    q = _stf_basis(l)
    p = q @ q.T
    p.setflags(write=False)
    return p


def stf_projector(l: int) -> np.ndarray:
    """``Delta^(l)`` as a read-only (3**l, 3**l) matrix acting on flattened rank-l tensors."""
    _check_rank(l)
    return _projector(l)


def stf(t: np.ndarray, l: int) -> np.ndarray:
    """Symmetric-traceless part ``Delta^(l) . t`` of the rank-l tensor(s) in the last l axes."""
    _check_rank(l)
    t = np.asarray(t, dtype=float)
    if l == 0:
        return t.copy()
    lead = t.shape[: t.ndim - l]
    flat = t.reshape(lead + (3**l,))
    return (flat @ _projector(l)).reshape(t.shape)


def _outer_power(n: np.ndarray, l: int) -> np.ndarray:
    out = np.ones(n.shape[:-1])
    for _ in range(l):
        out = np.einsum("...i,...j->...ij", out.reshape(out.shape[:n.ndim - 1] + (-1,)), n).reshape(
            n.shape[:-1] + (3,) * (out.ndim - n.ndim + 2)
        )
    return out


def harmonic(n: np.ndarray, l: int) -> np.ndarray:
    """Tensorial spherical harmonic ``Y^(l)(n)``, shape ``n.shape[:-1] + (3,)*l``.

    ``n`` need not be normalised: it is normalised here (``Y^(l)`` depends on direction only).
    """
    _check_rank(l)
    n = np.asarray(n, dtype=float)
    if n.shape[-1:] != (3,):
        raise ValueError(f"n must have a last axis of length 3, got shape {n.shape}")
    nrm = np.linalg.norm(n, axis=-1, keepdims=True)
    if np.any(nrm == 0):
        raise ValueError("n must be non-zero to define a direction")
    n = n / nrm
    if l == 0:
        return np.ones(n.shape[:-1])
    return stf(_outer_power(n, l), l)


# ----------------------------------------------------------------------------- compact storage
@lru_cache(maxsize=None)
def _compact_index(l: int) -> tuple[tuple[int, ...], ...]:
    """Index tuples of the stored components: sorted multisets with at most one z (=2)."""
    out = []
    for idx in itertools.combinations_with_replacement(range(3), l):
        if idx.count(2) <= 1:
            out.append(idx)
    return tuple(out)


def compact_labels(l: int) -> list[str]:
    """Names of the stored components, e.g. ``['xx', 'xy', 'xz', 'yy', 'yz']`` for l = 2."""
    _check_rank(l)
    return ["".join("xyz"[i] for i in idx) for idx in _compact_index(l)]


@lru_cache(maxsize=None)
def _compact_maps(l: int) -> tuple[np.ndarray, np.ndarray]:
    """(C, S): full = C @ compact (3**l, 2l+1); compact = S @ full (2l+1, 3**l)."""
    q = _stf_basis(l)
    sel = np.zeros((2 * l + 1, 3**l))
    for k, idx in enumerate(_compact_index(l)):
        sel[k, np.ravel_multi_index(idx, (3,) * l) if l else 0] = 1.0
    c = q @ np.linalg.inv(sel @ q)
    c[np.abs(c) < 1e-14] = 0.0
    c = np.round(c * 1e12) / 1e12  # entries are integers; remove SVD round-off
    c.setflags(write=False)
    sel.setflags(write=False)
    return c, sel


def compact_basis(l: int) -> np.ndarray:
    """Full STF tensors of the compact basis, shape ``(2l+1,) + (3,)*l``."""
    _check_rank(l)
    c, _ = _compact_maps(l)
    return c.T.reshape((2 * l + 1,) + (3,) * l)


def to_compact(t: np.ndarray, l: int) -> np.ndarray:
    """Compact components (..., 2l+1) of STF rank-l tensors (..., 3, ..., 3)."""
    _check_rank(l)
    t = np.asarray(t, dtype=float)
    lead = t.shape[: t.ndim - l]
    _, sel = _compact_maps(l)
    return t.reshape(lead + (3**l,)) @ sel.T


def from_compact(c: np.ndarray, l: int) -> np.ndarray:
    """Full STF rank-l tensors (..., 3, ..., 3) from compact components (..., 2l+1)."""
    _check_rank(l)
    c = np.asarray(c, dtype=float)
    if c.shape[-1:] != (2 * l + 1,):
        raise ValueError(f"compact rank-{l} tensor needs a last axis of length {2 * l + 1}, got {c.shape}")
    cmat, _ = _compact_maps(l)
    return (c @ cmat.T).reshape(c.shape[:-1] + (3,) * l)


# ------------------------------------------------------------- irreducible decomposition
# Reducible coefficient V^(l): rank l, STF in its last l-1 indices (3(2l-1) numbers):
#   V^(l) = V^(ls) - alpha_l Delta_{l-1}(eps . V^(la)) + beta_l Delta_{l-1}(delta V^(lt)),
# (eps . a)_{a b c..} = eps_{a b m} a_{m c..}, (delta t)_{a b c..} = delta_{ab} t_{c..},
# Delta_{l-1} acting on the last l-1 indices. The weights are fixed by the slip normalisation
# of eq. `slip-truncation` (see modes.py and docs/conventions.md):
#   alpha_l = c_la (l-1)!(2l-3)!!,  beta_l = c_lt (l-1)!(2l-3)!!.
_SLIP_A = {2: 1.0, 3: 1.0 / 9.0, 4: 1.0 / 60.0}  # eq. slip-truncation (2a, 3a, 4a)
_SLIP_T = {2: 1.0 / 3.0, 3: 1.0 / 15.0, 4: 1.0 / 126.0}  # 3t: eq. slip-truncation; 2t, 4t: V^(lt) = trace


def expansion_norm(l: int) -> float:
    """``(l-1)! (2l-3)!!``: the slip expansion is ``sum_l V^(l) . Y^(l-1) / ((l-1)!(2l-3)!!)``."""
    return float(factorial(l - 1) * double_factorial(2 * l - 3))


def antisymmetric_weight(l: int) -> float:
    """``alpha_l`` of the decomposition (2a: 1, 3a: 2/3, 4a: 3/2; the printed appendix has (l-1)/l)."""
    return _SLIP_A[l] * expansion_norm(l)


def trace_weight(l: int) -> float:
    """``beta_l`` of the decomposition (2t: 1/3, 3t: 2/5, 4t: 5/7).

    The printed appendix has ``l(l-1)/(2(2l-1))`` (1/3, 3/5, 6/7), which at l = 4 is not
    consistent with its own trace projection; see docs/conventions.md.
    """
    return _SLIP_T[l] * expansion_norm(l)


def _stf_last(t: np.ndarray, l: int) -> np.ndarray:
    """Apply Delta^(l-1) to the last l-1 of the last l axes."""
    return stf(t, l - 1) if l - 1 > 0 else t


def _eps_part(a: np.ndarray, l: int) -> np.ndarray:
    # explicit einsum per rank keeps the index bookkeeping readable
    if l == 2:
        return np.einsum("abm,...m->...ab", _EPS, a)
    if l == 3:
        return np.einsum("abm,...mc->...abc", _EPS, a)
    if l == 4:
        return np.einsum("abm,...mcd->...abcd", _EPS, a)
    raise ValueError(f"antisymmetric part defined for l in 2..4, got {l}")


def _delta_part(t: np.ndarray, l: int) -> np.ndarray:
    d = np.eye(3)
    if l == 2:
        return d * np.asarray(t)[..., None, None]
    if l == 3:
        return np.einsum("ab,...c->...abc", d, t)
    if l == 4:
        return np.einsum("ab,...cd->...abcd", d, t)
    raise ValueError(f"trace part defined for l in 2..4, got {l}")


def compose_reducible(l: int, s=None, a=None, t=None) -> np.ndarray:
    """Reducible coefficient ``V^(l)`` from its irreducible parts (full tensors).

    Args:
        l: rank, 1..4.
        s ((..., 3^l)): STF rank-l part ``V^(ls)``.
        a ((..., 3^(l-1))): STF rank-(l-1) part ``V^(la)`` (l >= 2).
        t ((..., 3^(l-2))): STF rank-(l-2) part ``V^(lt)`` (l >= 2; a scalar array for l = 2).
    """
    if l == 1:
        return np.asarray(s, dtype=float).copy()
    parts = []
    if s is not None:
        parts.append(np.asarray(s, dtype=float))
    if a is not None:
        parts.append(-antisymmetric_weight(l) * _stf_last(_eps_part(np.asarray(a, float), l), l))
    if t is not None:
        parts.append(trace_weight(l) * _stf_last(_delta_part(np.asarray(t, float), l), l))
    if not parts:
        raise ValueError("at least one of s, a, t must be given")
    out = parts[0]
    for p in parts[1:]:
        out = out + p
    return out


def decompose_reducible(v: np.ndarray, l: int) -> dict[str, np.ndarray]:
    """Irreducible parts ``{'s', 'a', 't'}`` of a reducible coefficient ``V^(l)``.

    ``V^(ls) = Delta^(l) V``; ``V^(la) = -Delta^(l-1)(eps_{m a b} V_{a b ..}) / (alpha_l kappa_l)``
    with ``kappa_l = l/(l-1)``; ``V^(lt) = V_{a a ..} / (beta_l tau_l)`` with
    ``tau_l = (2l-1)/(2l-3)``. Inverse of :func:`compose_reducible`.
    """
    v = np.asarray(v, dtype=float)
    if l == 1:
        return {"s": v.copy()}
    out = {"s": stf(v, l)}
    kappa = l / (l - 1)
    tau = (2 * l - 1) / (2 * l - 3)
    if l == 2:
        ea = np.einsum("mab,...ab->...m", _EPS, v)
        tr = np.einsum("...aa->...", v)
    elif l == 3:
        ea = np.einsum("mab,...abc->...mc", _EPS, v)
        tr = np.einsum("...aac->...c", v)
    elif l == 4:
        ea = np.einsum("mab,...abcd->...mcd", _EPS, v)
        tr = np.einsum("...aacd->...cd", v)
    else:
        raise ValueError(f"decomposition defined for l in 1..4, got {l}")
    out["a"] = -stf(ea, l - 1) / (antisymmetric_weight(l) * kappa)
    out["t"] = (stf(tr, l - 2) if l > 2 else tr) / (trace_weight(l) * tau)
    return out
