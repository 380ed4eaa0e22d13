"""Pair closures ``c2(1, 2) = c1(1) c1(2) g(1, 2)`` of the BBGKY hierarchy, registered by name.

=================  ===========================================================================
name               closure
=================  ===========================================================================
ideal              no two-body term (the one-body equation alone)
mean_field         ``g = 1`` (slip kernels, which have no overlap form, are cut at ``r < 2b``)
excluded_volume    ``g = Theta(r - 2b)``: hard spheres at low density
tabulated          ``g(r)`` or orientation-resolved ``g(r, cos)`` from a table (file or ensemble
                   estimate), 1 beyond its last point
wca                ``g = exp(-U_WCA(r)/kT)``: soft (WCA) spheres at low density
effective_speed    no pair flows; the local speed ``v(rho) = v0 (1 - rho/rho*)`` (Bialke, Loewen,
                   Speck, EPL 101, 20002 (2013)) for motility-induced phase separation
=================  ===========================================================================

A closure of your own is a frozen dataclass subclass of :class:`Closure` with a ``name`` and ``g(r, b)``,
registered with :func:`register`; a study file loads it with ``closure.plugin = "my_closures.py:Soft"`` and uses it
with ``closure.name = "soft"`` (models whose continuum has a pair term)::

    import dataclasses
    import numpy as np
    from closures import registry

    @registry.register
    @dataclasses.dataclass(frozen=True)
    class Soft(registry.Closure):
        name = "soft"
        hydrodynamic = True
        width: float = 0.5
        n_particles: int | None = None

        def g(self, r, b):  # a smoothed excluded volume
            return 0.5 * (1 + np.tanh((np.asarray(r) - 2 * b) / (self.width * b)))

``mean_field``, ``excluded_volume`` and ``tabulated`` take ``n_particles=N`` for a closed system of N
particles: ``c2`` then integrates to ``(N - 1) c1`` and the pair term carries ``(N - 1)/N``.
``steric`` says what the pair forces are (:mod:`closures.pair`):

* ``"boltzmann"`` (default of excluded_volume, wca, tabulated): pair forces whose Boltzmann factor is g,
  ``F_12 g = kT grad_1 g`` (exact when ``g = exp(-U/kT)``, i.e. at low density); the steric and Brownian
  parts then combine into ``- kT mu_T [1 - g] * grad rho``;
* ``"none"`` (tabulated, excluded_volume): no pair forces, g only weights where the neighbours are -- the
  particles of :mod:`particles.brownian.monolayer` and :mod:`particles.brownian.dipoles`, which overlap
  freely with the RPY overlap forms. The Brownian part is then exactly ``kT [g div_2 mu] * rho`` (zero in
  bulk 3D, where RPY is divergence-free), with no steric term.
"""

from __future__ import annotations

import dataclasses

import numpy as np

__all__ = ["Closure", "get", "names", "register", "closure_class", "Ideal", "MeanField", "ExcludedVolume", "Tabulated",
           "EffectiveSpeed", "WCA"]

_REGISTRY: dict[str, type] = {}


def register(cls):
    """Class decorator: make a closure available to :func:`get` under ``cls.name``."""
    _REGISTRY[cls.name] = cls
    return cls


def names() -> list[str]:
    """Registered closure names."""
    return sorted(_REGISTRY)


def closure_class(name: str) -> type:
    """The class registered as ``name`` (ValueError listing the valid names)."""
    if name not in _REGISTRY:
        raise ValueError(f"unknown closure {name!r}; valid: {names()}")
    return _REGISTRY[name]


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
    #: pair forces: "boltzmann" (their Boltzmann factor is g) or "none" (module docstring)
    steric = "boltzmann"
    #: whether g depends on cos = p_1 . (R_2 - R_1)/r as well (then :meth:`g_oriented`)
    orientational = False

    def g(self, r, b):
        raise NotImplementedError

    def g_oriented(self, r, cos, b):
        """``g(r, cos)``, ``cos = p_1 . (R_2 - R_1)/r`` the direction to the neighbour seen from particle 1's
        orientation (broadcast); ``g(r)`` for an isotropic closure."""
        return self.g(r, b) * np.ones(np.broadcast_shapes(np.shape(r), np.shape(cos)))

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
    steric: str = "boltzmann"
    name = "excluded_volume"

    def __post_init__(self):
        self._check_n()
        _check_steric(self.steric)

    def g(self, r, b):
        return (np.asarray(r, float) >= 2 * b).astype(float)


def _check_steric(steric):
    if steric not in ("boltzmann", "none"):
        raise ValueError(f"steric must be 'boltzmann' or 'none', got {steric!r}")


@register
@dataclasses.dataclass(frozen=True)
class Tabulated(Closure):
    """``g(r)`` linearly interpolated in a table ``(r, g)`` (increasing r >= 0, g >= 0), 1 beyond the
    last point; or, with ``cos`` (increasing, in [-1, 1]) and g of shape (n_r, n_cos), the
    orientation-resolved ``g(r, cos)``, ``cos = p_1 . (R_2 - R_1)/r``, bilinear in (r, cos) and constant
    beyond the first and last cos (with ``steric="boltzmann"`` the term ``kT mu_T grad g`` is then the potential
    of mean force of an orientation-dependent g: a closure model, not a central pair force). ``Tabulated.from_file(path)`` reads two columns
    (text) or datasets ``r``, ``g`` and optionally ``cos`` (HDF5)."""

    r: tuple = ()
    g_values: tuple = ()
    n_particles: int | None = None
    steric: str = "boltzmann"
    cos: tuple | None = None
    name = "tabulated"

    def __init__(self, r=None, g=None, n_particles=None, *, steric="boltzmann", cos=None):
        object.__setattr__(self, "n_particles", n_particles)
        self._check_n()
        _check_steric(steric)
        object.__setattr__(self, "steric", steric)
        r = np.asarray(r if r is not None else [], float)
        g = np.asarray(g if g is not None else [], float)
        if cos is None:
            if r.ndim != 1 or r.shape != g.shape or r.size < 2:
                raise ValueError(f"tabulated g needs 1D arrays r and g of equal length >= 2, got {r.shape}, {g.shape}")
        else:
            cos = np.asarray(cos, float)
            if cos.ndim != 1 or cos.size < 2 or np.any(np.diff(cos) <= 0) or cos[0] < -1 or cos[-1] > 1:
                raise ValueError("cos must be increasing values in [-1, 1], at least two")
            if r.ndim != 1 or r.size < 2 or g.shape != (r.size, cos.size):
                raise ValueError(f"orientation-resolved g needs shape (len(r), len(cos)) = {(r.size, cos.size)}, "
                                 f"got {g.shape}")
            object.__setattr__(self, "cos", tuple(cos))
        if np.any(np.diff(r) <= 0) or r[0] < 0 or not np.all(np.isfinite(g)) or np.any(g < 0):
            raise ValueError("tabulated g needs increasing r >= 0 and finite g >= 0")
        object.__setattr__(self, "r", tuple(r))
        object.__setattr__(self, "g_values", tuple(map(tuple, g)) if g.ndim == 2 else tuple(g))

    @property
    def orientational(self) -> bool:
        return self.cos is not None

    @classmethod
    def from_file(cls, path, **params):
        path = str(path)
        if path.endswith((".h5", ".hdf5")):
            import h5py

            with h5py.File(path, "r") as f:
                cos = f["cos"][()] if "cos" in f else None
                return cls(f["r"][()], f["g"][()], cos=cos, **params)
        data = np.loadtxt(path)
        return cls(data[:, 0], data[:, 1], **params)

    def g(self, r, b):
        if self.cos is not None:
            raise ValueError("this g is orientation-resolved: use g_oriented(r, cos, b)")
        return np.interp(np.asarray(r, float), self.r, self.g_values, right=1.0)

    def cos_average(self, r, b):
        """``(1/2) Int_{-1}^{1} g(r, cos) dcos`` (exact for the table: piecewise linear in cos, constant beyond
        its first and last cos); ``g(r)`` for an isotropic table."""
        if self.cos is None:
            return self.g(r, b)
        ct = np.asarray(self.cos)
        rows = self.g_oriented(np.asarray(r, float)[..., None], ct, b)  # (..., n_cos)
        inner = (0.5 * (rows[..., 1:] + rows[..., :-1]) * np.diff(ct)).sum(-1)
        return 0.5 * (inner + rows[..., 0] * (ct[0] + 1) + rows[..., -1] * (1 - ct[-1]))

    def g_oriented(self, r, cos, b):
        if self.cos is None:
            return super().g_oriented(r, cos, b)
        r, cos = np.broadcast_arrays(np.asarray(r, float), np.asarray(cos, float))
        table = np.asarray(self.g_values)  # (n_r, n_cos)
        rt, ct = np.asarray(self.r), np.asarray(self.cos)
        # bilinear: interpolate every cos column in r (1 beyond the last r), then in cos
        ic = np.clip(np.searchsorted(ct, cos) - 1, 0, len(ct) - 2)
        w = np.clip((cos - ct[ic]) / (ct[ic + 1] - ct[ic]), 0.0, 1.0)
        lo = np.empty(r.shape)
        hi = np.empty(r.shape)
        for j in range(len(ct) - 1):
            sel = ic == j
            if sel.any():
                lo[sel] = np.interp(r[sel], rt, table[:, j], right=1.0)
                hi[sel] = np.interp(r[sel], rt, table[:, j + 1], right=1.0)
        return (1 - w) * lo + w * hi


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

    def speed_factor_derivative(self, rho):
        """``d f/d rho``: ``-1/rho*`` below rho*, 0 above (where the speed is clipped at 0)."""
        return np.where(np.asarray(rho, float) < self.rho_star, -1.0 / self.rho_star, 0.0)
