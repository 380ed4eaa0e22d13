"""Pair closures ``c2(1, 2) = c1(1) c1(2) g(1, 2)`` of the BBGKY hierarchy, registered by name.

=================  ===========================================================================
name               closure
=================  ===========================================================================
ideal              no two-body term (the one-body equation alone)
mean_field         ``g = 1`` (slip kernels, which have no overlap form, are cut at ``r < 2b``)
excluded_volume    ``g = Theta(r - 2b)``: hard spheres at low density
tabulated          ``g(r)`` from a table (file or ensemble estimate), 1 beyond its last point
wca                ``g = exp(-U_WCA(r)/kT)``: soft (WCA) spheres at low density
effective_speed    no pair flows; the local speed ``v(rho) = v0 (1 - rho/rho*)`` (Bialke, Loewen,
                   Speck, EPL 101, 20002 (2013)) for motility-induced phase separation
=================  ===========================================================================

``mean_field``, ``excluded_volume`` and ``tabulated`` take ``n_particles=N`` for a closed system of N
particles: ``c2`` then integrates to ``(N - 1) c1`` and the pair term carries ``(N - 1)/N``.
The steric part follows from ``g`` by the Boltzmann identity ``F_12 g = kT grad_1 g`` (exact when
``g = exp(-U/kT)``, i.e. at low density; :mod:`closures.pair`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["Closure", "get", "names", "register", "Ideal", "MeanField", "ExcludedVolume", "Tabulated",
           "EffectiveSpeed", "WCA"]

_REGISTRY: dict[str, type] = {}


def register(cls):
    """Class decorator: make a closure available to :func:`get` under ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


def names() -> list[str]:
    """Registered closure names."""
    return sorted(_REGISTRY)


def get(name: str, **params) -> "Closure":
    """The closure called ``name`` with its parameters (e.g. ``get("tabulated", r=..., g=...)``)."""
    if isinstance(name, Closure):
        return name
    if name not in _REGISTRY:
        raise ValueError(f"unknown closure {name!r}; valid: {names()}")
    return _REGISTRY[name](**params)


@dataclasses.dataclass(frozen=True)
class Closure:
    """Base: ``g(r, b)`` of the pair density; ``hydrodynamic`` says whether the neighbours' flows act."""

    name = "closure"
    hydrodynamic = True
    #: whether g = 1 inside the overlap r < 2b (then the regularised overlap forms are used there)
    overlaps = False

    def g(self, r, b):
        raise NotImplementedError

    @property
    def pair_factor(self) -> float:
        """``(N - 1)/N`` for a closed system of ``n_particles`` (``Int c2 d2 = (N - 1) c1``), 1 when unset."""
        n = getattr(self, "n_particles", None)
        return 1.0 if n is None else 1.0 - 1.0 / n

    def _check_n(self):
        n = getattr(self, "n_particles", None)
        if n is not None and not (isinstance(n, (int, np.integer)) and n >= 2):
            raise ValueError(f"n_particles must be an int >= 2 (or None for an open system), got {n!r}")

    def speed_factor(self, rho):
        """Factor multiplying the self-propulsion speed (1 unless a local closure says otherwise)."""
        return np.ones_like(np.asarray(rho, float))


@register
@dataclasses.dataclass(frozen=True)
class Ideal(Closure):
    name = "ideal"
    hydrodynamic = False

    def g(self, r, b):
        return np.zeros_like(np.asarray(r, float))


@register
@dataclasses.dataclass(frozen=True)
class MeanField(Closure):
    n_particles: int | None = None
    name = "mean_field"
    overlaps = True

    def __post_init__(self):
        self._check_n()

    def g(self, r, b):
        return np.ones_like(np.asarray(r, float))


@register
@dataclasses.dataclass(frozen=True)
class ExcludedVolume(Closure):
    n_particles: int | None = None
    name = "excluded_volume"

    def __post_init__(self):
        self._check_n()

    def g(self, r, b):
        return (np.asarray(r, float) >= 2 * b).astype(float)


@register
@dataclasses.dataclass(frozen=True)
class Tabulated(Closure):
    """``g(r)`` linearly interpolated in a table ``(r, g)`` (increasing r >= 0, g >= 0), 1 beyond the
    last point; ``Tabulated.from_file(path)`` reads two columns (text) or datasets ``r``, ``g`` (HDF5)."""

    r: tuple = ()
    g_values: tuple = ()
    n_particles: int | None = None
    name = "tabulated"

    def __init__(self, r=None, g=None, n_particles=None):
        object.__setattr__(self, "n_particles", n_particles)
        self._check_n()
        r = np.asarray(r if r is not None else [], float)
        g = np.asarray(g if g is not None else [], float)
        if r.ndim != 1 or r.shape != g.shape or r.size < 2:
            raise ValueError(f"tabulated g needs 1D arrays r and g of equal length >= 2, got {r.shape}, {g.shape}")
        if np.any(np.diff(r) <= 0) or r[0] < 0 or not np.all(np.isfinite(g)) or np.any(g < 0):
            raise ValueError("tabulated g needs increasing r >= 0 and finite g >= 0")
        object.__setattr__(self, "r", tuple(r))
        object.__setattr__(self, "g_values", tuple(g))

    @classmethod
    def from_file(cls, path):
        path = str(path)
        if path.endswith((".h5", ".hdf5")):
            import h5py

            with h5py.File(path, "r") as f:
                return cls(f["r"][()], f["g"][()])
        data = np.loadtxt(path)
        return cls(data[:, 0], data[:, 1])

    def g(self, r, b):
        return np.interp(np.asarray(r, float), self.r, self.g_values, right=1.0)


@register
@dataclasses.dataclass(frozen=True)
class WCA(Closure):
    """Weeks-Chandler-Andersen spheres at low density: ``g = exp(-U/kT)``,
    ``U = 4 eps [(sigma/r)^12 - (sigma/r)^6] + eps`` for ``r < 2^(1/6) sigma`` (0 beyond); ``epsilon_kT = eps/kT``,
    ``sigma`` in units of the radius b (default 2/2^(1/6): the repulsion ends at contact, r = 2b). With this g the
    Boltzmann identity ``F_12 g = kT grad_1 g`` is exact, so the steric term is the WCA force itself."""

    epsilon_kT: float = 1.0
    sigma: float = 2.0 / 2 ** (1 / 6)
    n_particles: int | None = None
    name = "wca"

    def __post_init__(self):
        if not (np.isfinite(self.epsilon_kT) and self.epsilon_kT >= 0):
            raise ValueError(f"epsilon_kT must be a finite number >= 0, got {self.epsilon_kT!r}")
        if not (np.isfinite(self.sigma) and self.sigma > 0):
            raise ValueError(f"sigma must be a positive length (in units of b), got {self.sigma!r}")
        self._check_n()

    def g(self, r, b):
        r = np.asarray(r, float)
        s = self.sigma * b
        with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
            x = (s / np.where(r > 0, r, 1.0)) ** 6
            u = np.where(r < 2 ** (1 / 6) * s, 4 * self.epsilon_kT * (x * x - x) + self.epsilon_kT, 0.0)
            g = np.exp(-u)
        return np.where(r > 0, g, 0.0 if self.epsilon_kT > 0 else 1.0)


@register
@dataclasses.dataclass(frozen=True)
class EffectiveSpeed(Closure):
    """``v(rho) = v0 (1 - rho/rho_star)``, clipped at 0 (``rho`` the number density of the geometry)."""

    rho_star: float = 1.0
    name = "effective_speed"
    hydrodynamic = False

    def __post_init__(self):
        if not (np.isfinite(self.rho_star) and self.rho_star > 0):
            raise ValueError(f"rho_star must be a positive finite density, got {self.rho_star!r}")

    def g(self, r, b):
        return np.zeros_like(np.asarray(r, float))

    def speed_factor(self, rho):
        return np.clip(1.0 - np.asarray(rho, float) / self.rho_star, 0.0, None)
