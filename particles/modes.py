"""Slip modes of active spheres (eqs. `boundaryFields-Yl`, `uniaxial-parametrization`, `slip-truncation`).

The slip on the surface of sphere i, with ``n`` the outward unit normal, is the sum of the modes

=====  ======================================  ====================================
mode   irreducible tensor (rank)               slip field ``v^A(n)``
=====  ======================================  ====================================
1s     ``V^(1s)`` vector                        ``V^(1s)``  (``V^A = -V^(1s)``)
2a     ``V^(2a)`` pseudovector                  ``V^(2a) x n``  (``Omega^A = -V^(2a)/b``)
2s     ``V^(2s)`` STF rank 2                    ``V^(2s) . n``
3t     ``V^(3t)`` vector                        ``(1/15) Y^(2)(n) . V^(3t)``
3a     ``V^(3a)`` STF rank 2                    ``-(1/9) eps . V^(3a) . Y^(2)(n) = -(1/9) n x (V^(3a) . n)``
3s     ``V^(3s)`` STF rank 3                    ``(1/6) V^(3s) : Y^(2)(n)``
4a     ``V^(4a)`` STF rank 3                    ``-(1/60) n x (V^(4a) : n n)``
=====  ======================================  ====================================

These are the fields of the paper's eq. `slip-truncation` (with its appendix ``Y^(l)``); they equal the
general expansion ``sum_l V^(l) . Y^(l-1)/((l-1)!(2l-3)!!)`` with the decomposition of
:func:`particles.harmonics.compose_reducible`. Uniaxial parametrisation:
``V^(ls) = V0 Y^(l)(p)``, ``V^(la) = V0 Y^(l-1)(p)``, ``V^(lt) = V0 Y^(l-2)(p)``.
All mode amplitudes have units of velocity.
"""

from __future__ import annotations

import numpy as np

from . import _validate as _v
from .harmonics import (
    compose_reducible,
    decompose_reducible,
    double_factorial,
    from_compact,
    harmonic,
    to_compact,
)

__all__ = ["MODES", "ACTIVE_MODES", "MODE_RANK", "MODE_DEGREE", "SlipModes", "project_surface_field"]

#: all supported modes, in storage order
MODES = ("1s", "2a", "2s", "3t", "3a", "3s", "4a")
#: modes that drive flow (the rigid-body modes 1s and 2a produce none for a free sphere)
ACTIVE_MODES = ("2s", "3t", "3a", "3s", "4a")
#: rank of the irreducible tensor of each mode
MODE_RANK = {"1s": 1, "2a": 1, "2s": 2, "3t": 1, "3a": 2, "3s": 3, "4a": 3}
#: the degree l of the expansion coefficient V^(l) a mode belongs to
MODE_DEGREE = {"1s": 1, "2a": 2, "2s": 2, "3t": 3, "3a": 3, "3s": 3, "4a": 4}


def _ncomp(mode: str) -> int:
    return 2 * MODE_RANK[mode] + 1


class SlipModes:
    """Irreducible slip tensors of N spheres, stored compactly (``(N, 2r+1)`` per mode of rank r).

    Build from full tensors with ``SlipModes(V2s=..., V3t=...)`` (validated symmetric and traceless),
    from compact components with :meth:`from_compact`, uniaxially from orientations with
    :meth:`uniaxial`, or from a sampled surface field with :meth:`from_surface_field`.

    Args:
        V1s ((N, 3)), V2a ((N, 3)), V2s ((N, 3, 3)), V3t ((N, 3)), V3a ((N, 3, 3)),
        V3s ((N, 3, 3, 3)), V4a ((N, 3, 3, 3)): full tensors [velocity]; omitted modes are zero.
        n: number of particles (needed only when no mode is given).
    """

    __slots__ = ("_c", "n")

    def __init__(self, *, n: int | None = None, V1s=None, V2a=None, V2s=None, V3t=None, V3a=None, V3s=None, V4a=None):
        given = dict(V1s=V1s, V2a=V2a, V2s=V2s, V3t=V3t, V3a=V3a, V3s=V3s, V4a=V4a)
        sizes = {np.shape(v)[0] for v in given.values() if v is not None and np.ndim(v) > 0}
        if n is None:
            if not sizes:
                raise ValueError("SlipModes needs at least one mode or the number of particles n")
            if len(sizes) > 1:
                raise ValueError(f"all modes must describe the same number of particles, got {sorted(sizes)}")
            n = sizes.pop()
        n = int(n)
        if n < 1:
            raise ValueError(f"n must be >= 1, got {n}")
        compact = {}
        for mode in MODES:
            name = "V" + mode
            val = given[name]
            r = MODE_RANK[mode]
            if val is None:
                continue
            arr = _v.array(val, name, (n,) + (3,) * r)
            if r >= 2:
                _check_stf(arr, r, name)
            compact[mode] = to_compact(arr, r) if r >= 2 else arr.copy()
        self.n = n
        self._c = {m: compact.get(m, np.zeros((n, _ncomp(m)))) for m in MODES}

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_compact(cls, n: int | None = None, **compact) -> "SlipModes":
        """From compact components: keywords ``V2s=(N, 5)``, ``V3s=(N, 7)``, ... (see harmonics)."""
        unknown = set(compact) - {"V" + m for m in MODES}
        if unknown:
            raise ValueError(f"unknown modes {sorted(unknown)}; valid: {['V' + m for m in MODES]}")
        sizes = {np.shape(v)[0] for v in compact.values() if v is not None}
        if n is None:
            if len(sizes) != 1:
                raise ValueError("give n or modes of one common length")
            n = sizes.pop()
        obj = cls(n=n)
        for key, val in compact.items():
            if val is None:
                continue
            mode = key[1:]
            obj._c[mode] = _v.array(val, key, (n, _ncomp(mode)))
        return obj

    @classmethod
    def uniaxial(cls, orientations, *, vs=0.0, ws=0.0, V2s=0.0, V3t=0.0, V3a=0.0, V3s=0.0, V4a=0.0,
                 radius: float | None = None) -> "SlipModes":
        """Uniaxial modes (eq. `uniaxial-parametrization`) about unit orientations ``p``.

        ``V^A = vs p`` (so ``V^(1s) = -vs p``), ``Omega^A = ws p`` (``V^(2a) = -b ws p``, needs
        ``radius``), ``V^(2s) = V2s Y^(2)(p)``, ``V^(3t) = V3t p``, ``V^(3a) = V3a Y^(2)(p)``,
        ``V^(3s) = V3s Y^(3)(p)``, ``V^(4a) = V4a Y^(3)(p)``.

        Args:
            orientations ((N, 3) ndarray): orientations (normalised here; must be non-zero).
            vs, V2s, V3t, V3a, V3s, V4a: amplitudes [velocity], scalars or (N,) arrays.
            ws: self-rotation rate [1/time], scalar or (N,).
            radius: sphere radius b, required when ``ws`` is non-zero.
        """
        p = _v.array(orientations, "orientations", (None, 3))
        n = p.shape[0]
        norm = np.linalg.norm(p, axis=1)
        if np.any(norm == 0):
            raise ValueError(f"orientations must be non-zero; row {int(np.argmin(norm))} is zero")
        p = p / norm[:, None]
        amp = {}
        for key, val in dict(vs=vs, ws=ws, V2s=V2s, V3t=V3t, V3a=V3a, V3s=V3s, V4a=V4a).items():
            a = np.asarray(val, dtype=float)
            if a.ndim == 0:
                a = np.full(n, float(a))
            amp[key] = _v.array(a, key, (n,))
        if np.any(amp["ws"] != 0):
            if radius is None:
                raise ValueError("ws (self-rotation rate) needs radius=b to form V^(2a) = -b ws p")
            b = _v.positive_scalar(radius, "radius")
        else:
            b = 1.0 if radius is None else _v.positive_scalar(radius, "radius")
        y2, y3 = harmonic(p, 2), harmonic(p, 3)
        obj = cls(n=n)
        obj._c["1s"] = -amp["vs"][:, None] * p
        obj._c["2a"] = -b * amp["ws"][:, None] * p
        obj._c["2s"] = to_compact(amp["V2s"][:, None, None] * y2, 2)
        obj._c["3t"] = amp["V3t"][:, None] * p
        obj._c["3a"] = to_compact(amp["V3a"][:, None, None] * y2, 2)
        obj._c["3s"] = to_compact(amp["V3s"][:, None, None, None] * y3, 3)
        obj._c["4a"] = to_compact(amp["V4a"][:, None, None, None] * y3, 3)
        return obj

    @classmethod
    def from_surface_field(cls, values, nodes, weights) -> "SlipModes":
        """Modes of a surface field sampled at quadrature nodes (the inverse of :meth:`slip`).

        ``V^(l) = (2l-1)!! (2l-3)!! <v Y^(l-1)>`` (surface average), then decomposed; components in
        modes outside :data:`MODES` (2t, 4s, 4t and l >= 5) are discarded; use
        :func:`project_surface_field` to see them.

        Args:
            values ((N, Q, 3) or (Q, 3) ndarray): slip at the nodes [velocity].
            nodes ((Q, 3)), weights ((Q,)): e.g. from :func:`particles.quadrature.sphere_quadrature`.
        """
        parts = project_surface_field(values, nodes, weights)
        return cls.from_compact(**{"V" + m: (to_compact(parts[m], MODE_RANK[m]) if MODE_RANK[m] > 1 else parts[m])
                                   for m in MODES})

    # ------------------------------------------------------------------ access
    def compact(self, mode: str) -> np.ndarray:
        """Compact components (N, 2r+1) of one mode (a view; do not modify)."""
        _check_mode(mode)
        return self._c[mode]

    def full(self, mode: str) -> np.ndarray:
        """Full tensor (N, 3, ..., 3) of one mode."""
        _check_mode(mode)
        r = MODE_RANK[mode]
        return self._c[mode].copy() if r == 1 else from_compact(self._c[mode], r)

    def active(self) -> list[str]:
        """Modes with a non-zero amplitude on some particle."""
        return [m for m in MODES if np.any(self._c[m] != 0)]

    def __getitem__(self, index) -> "SlipModes":
        idx = np.atleast_1d(np.arange(self.n)[index])
        out = SlipModes(n=len(idx))
        out._c = {m: self._c[m][idx].copy() for m in MODES}
        return out

    def __add__(self, other: "SlipModes") -> "SlipModes":
        if not isinstance(other, SlipModes) or other.n != self.n:
            return NotImplemented
        out = SlipModes(n=self.n)
        out._c = {m: self._c[m] + other._c[m] for m in MODES}
        return out

    def __repr__(self) -> str:
        return f"SlipModes(n={self.n}, active={self.active()})"

    # ------------------------------------------------------------------ physics
    def active_velocity(self) -> np.ndarray:
        """``V^A = -V^(1s)`` (N, 3): velocity of a free sphere in unbounded fluid (eq. `one-body`)."""
        return -self._c["1s"].copy()

    def active_angular_velocity(self, radius: float) -> np.ndarray:
        """``Omega^A = -V^(2a)/b`` (N, 3) (eq. `one-body`)."""
        return -self._c["2a"] / _v.positive_scalar(radius, "radius")

    def slip(self, normals) -> np.ndarray:
        """Slip velocity ``v^A`` (N, Q, 3) at unit normals ``normals`` (Q, 3) (eq. `slip-truncation`)."""
        n = _v.array(normals, "normals", (None, 3))
        n = n / np.linalg.norm(n, axis=1, keepdims=True)
        y2 = harmonic(n, 2)
        out = np.broadcast_to(self._c["1s"][:, None, :], (self.n, n.shape[0], 3)).copy()
        out += np.cross(self._c["2a"][:, None, :], n[None, :, :])
        out += np.einsum("iab,qb->iqa", self.full("2s"), n)
        out += np.einsum("qab,ib->iqa", y2, self._c["3t"]) / 15.0
        out -= np.cross(n[None, :, :], np.einsum("iab,qb->iqa", self.full("3a"), n)) / 9.0
        out += np.einsum("iabc,qb,qc->iqa", self.full("3s"), n, n) / 6.0
        out -= np.cross(n[None, :, :], np.einsum("iabc,qb,qc->iqa", self.full("4a"), n, n)) / 60.0
        return out

    def reducible(self, l: int) -> np.ndarray:
        """Reducible coefficient ``V^(l)`` (N, 3^l) assembled from the stored modes (l = 1..4)."""
        if l == 1:
            return self.full("1s")
        if l == 2:
            return compose_reducible(2, s=self.full("2s"), a=self.full("2a"), t=np.zeros(self.n))
        if l == 3:
            return compose_reducible(3, s=self.full("3s"), a=self.full("3a"), t=self.full("3t"))
        if l == 4:
            return compose_reducible(4, s=np.zeros((self.n,) + (3,) * 4), a=self.full("4a"),
                                     t=np.zeros((self.n, 3, 3)))
        raise ValueError(f"l must be in 1..4, got {l}")


def project_surface_field(values, nodes, weights, lmax: int = 4) -> dict[str, np.ndarray]:
    """All irreducible parts ``{'1s', '2s', '2a', '2t', '3s', ...}`` (full tensors) of a surface field.

    ``V^(l) = (2l-1)!! (2l-3)!! (1/4pi) Int v Y^(l-1) dOmega`` for l = 1..lmax (lmax <= 4), then
    :func:`particles.harmonics.decompose_reducible`. Exact when the quadrature integrates
    ``v Y^(l-1)`` exactly (polynomial fields).
    """
    vals = np.asarray(values, dtype=float)
    squeeze = vals.ndim == 2
    if squeeze:
        vals = vals[None]
    nodes = _v.array(nodes, "nodes", (None, 3))
    weights = _v.array(weights, "weights", (nodes.shape[0],))
    if vals.shape[1:] != (nodes.shape[0], 3):
        raise ValueError(f"values must have shape (N, Q, 3) with Q={nodes.shape[0]}, got {np.shape(values)}")
    if not (1 <= lmax <= 4):
        raise ValueError(f"lmax must be in 1..4, got {lmax}")
    out = {}
    for l in range(1, lmax + 1):
        y = harmonic(nodes, l - 1)
        norm = double_factorial(2 * l - 1) * double_factorial(2 * l - 3) / (4 * np.pi)
        if l == 1:
            vl = norm * np.einsum("q,iqa->ia", weights, vals)
        else:
            vl = norm * np.tensordot(vals * weights[None, :, None], y, axes=([1], [0]))
        parts = decompose_reducible(vl, l)
        for sigma, t in parts.items():
            out[f"{l}{sigma}"] = t
    if squeeze:
        out = {k: v[0] for k, v in out.items()}
    return out


def _check_mode(mode: str) -> None:
    if mode not in MODES:
        raise ValueError(f"unknown slip mode {mode!r}; valid modes: {list(MODES)}")


def _check_stf(arr: np.ndarray, r: int, name: str) -> None:
    scale = max(float(np.max(np.abs(arr))), 1e-300)
    for perm in ((1, 0, 2), (0, 2, 1)) if r == 3 else ((1, 0),):
        axes = (0,) + tuple(p + 1 for p in perm)
        asym = np.max(np.abs(arr - np.transpose(arr, axes)))
        if asym > 1e-10 * scale:
            raise ValueError(f"{name} must be symmetric; max |T - T^T| = {asym:.3g}")
    tr = np.einsum("iaa...->i...", arr)
    if np.max(np.abs(tr)) > 1e-10 * scale:
        raise ValueError(f"{name} must be traceless; max |trace| = {np.max(np.abs(tr)):.3g}")

