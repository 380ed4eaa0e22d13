"""The adapter protocol: everything model-specific of the application layer, one adapter per continuum model.

The command line (:mod:`smolu.app.cli`), the study schema (:mod:`smolu.app.study`), the runs
(:mod:`smolu.app.results`) and the figures (:mod:`smolu.app.plots`) are generic: they look the adapter of a
study up by its model name (:func:`get`) and ask it. An adapter subclasses :class:`Adapter` with
``model="<name>"`` (the name under which the continuum model is registered in :mod:`smolu.models`); it
declares its part of the study schema as data (:attr:`Adapter.tables`, :attr:`Adapter.keys`, ...) and
implements the hooks below. A hook that a model does not support raises
:class:`~smolu.app.schema.NotAvailableError` (exit code 2 of the CLI) with a sentence naming the model.

Schema data of an adapter (read once, when :mod:`smolu.app.study` builds :data:`~smolu.app.study.SCHEMA`):

``doc``                 what the model is, e.g. ``"(x, y, theta)"`` (the ``study.model`` help)
``tables``              the optional ``[physics.*]`` tables the model understands (``trap``, ``gravity``, ...)
``required_tables``     ``{table: what it must hold}`` of the tables the model needs
``grid_keys``           the ``[numerics.grid]`` keys it needs (``x``, ``r_max``, ...)
``shape_doc``, ``shape_length``  the cells per axis of ``numerics.grid.shape``
``keys``                ``{dotted key: {"length": .., "default": .., "doc": ..}}``: the model-specific keys of the
                        common schema this model uses (a key listed by no adapter is refused)
``new_keys``            ``{dotted key: Key}`` keys that only this model has (e.g. ``numerics.L``)
``new_tables``          dotted names of optional tables among ``new_keys``
``solvers``             the ``numerics.solver`` values it supports (``steady`` for every model)
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from ..schema import NotAvailableError

__all__ = ["Adapter", "get", "names", "adapters", "for_study", "tail_fit", "field_sum", "exact_moments_line"]

_REGISTRY: dict[str, "Adapter"] = {}


class Adapter:
    """Base class of the per-model adapters (module docstring); one instance per model, registered by name."""

    name: ClassVar[str] = ""
    doc: ClassVar[str] = ""
    tables: ClassVar[frozenset] = frozenset()
    required_tables: ClassVar[dict] = {}
    grid_keys: ClassVar[tuple] = ()
    shape_doc: ClassVar[str] = ""
    shape_length: ClassVar[int] = 0
    keys: ClassVar[dict] = {}
    new_keys: ClassVar[dict] = {}
    new_tables: ClassVar[tuple] = ()
    solvers: ClassVar[tuple] = ("steady",)
    #: axis names of the particle density binned on the continuum's cells (estimators.density), None: none
    density_names: ClassVar[tuple | None] = None
    #: (series key, label) of the two ensemble moments plotted against time (and checked for relaxation,
    #: :func:`smolu.trust.relaxed`)
    series_keys: ClassVar[tuple] = (("r2", "<r^2>"), ("r_dot_p", "<r.p>"))
    #: (summary key, label) of the moments compared between continuum and particles
    compare_moments: ClassVar[tuple] = (("r2", "r^2"), ("r_dot_p", "r.p"))
    #: draw the ensemble's marginal density on a log scale (sedimentation)
    log_density: ClassVar[bool] = False

    def __init_subclass__(cls, model: str | None = None, **kw):
        super().__init_subclass__(**kw)
        if model is None:
            return
        if model in _REGISTRY:
            raise ValueError(f"an adapter for model {model!r} is registered already")
        cls.name = model
        _REGISTRY[model] = cls()

    def __repr__(self) -> str:
        return f"<adapter of model {self.name!r}>"

    # ------------------------------------------------------------------ the model
    @property
    def model_class(self):
        """The continuum model class, from the model registry (:func:`smolu.models.get`)."""
        from smolu import models

        return models.get(self.name)

    def fields(self, study):
        """The external fields of the continuum model (:mod:`particles.fields`, a sum, or None)."""
        return None

    def model_kwargs(self, study) -> dict:
        """Model-specific keyword arguments of the constructor (beyond the common vocabulary)."""
        return {}

    def build_model(self, study):
        """The continuum model of the study: ``Model(geometry, *, kT, v0, fields, scheme, **model_kwargs)`` (its
        ValueErrors are re-raised with the study keys by the caller)."""
        ph = study["physics"]
        return self.model_class(study.geometry, kT=ph["kT"], v0=ph["v0"], fields=self.fields(study),
                                scheme=study["numerics"]["scheme"], **self.model_kwargs(study))

    def bounds(self, study) -> list:
        """The spatial ``(low, high)`` pairs of the grid (the ``grid_keys`` ranges)."""
        g = study["numerics"]["grid"]
        return [tuple(g[k]) for k in self.grid_keys]

    def grid(self, study):
        """The py-pde grid of the study's ``[numerics.grid]``: ``Model.make_grid(bounds, shape, periodic)``."""
        g = study["numerics"]["grid"]
        return self.model_class.make_grid(self.bounds(study), g["shape"], periodic=g.get("periodic"))

    def initial_state(self, study, grid):
        """Initial state (unit mass) of a time evolution (``[numerics.initial]``)."""
        raise NotAvailableError(f"time evolution of model {self.name!r} is not available")

    def solve_steady(self, study, model, grid):
        """The stationary state (``numerics.solver = "steady"``)."""
        return model.steady_state(grid)

    def rules(self, data: dict, errors: list) -> None:
        """Cross-key rules of the model beyond the schema data (append messages naming the keys to ``errors``)."""
        ph = data["physics"]
        slip = ph.get("slip")
        ens = data.get("ensemble")
        if slip is not None and any(slip.values()) and not (ens is not None and ens.get("hydrodynamics")):
            errors.append("[physics.slip] modes act only through hydrodynamic interactions: set "
                          "ensemble.hydrodynamics = true or remove them")

    # ------------------------------------------------------------------ continuum results
    def summary(self, study, model, field, vals: dict, lines: list) -> None:
        """Add the model's numbers (against exact references where they exist) to ``vals`` and ``lines``."""

    def exact_trap_moments(self, study) -> dict | None:
        """Exact stationary moments of independent ABPs in the study's harmonic trap
        (:func:`particles.exact.trap_moments`), or None where they do not apply."""
        return None

    def plot_continuum(self, study, times, fields, when: str) -> list:
        """``[(file name, Figure)]`` of the last frame (and of the evolution, if more than one frame)."""
        return []

    def movie_map(self, field) -> np.ndarray:
        """The 2D map drawn per frame of a movie."""
        return field.data if field.data.ndim == 2 else field.data.sum(axis=2)

    # ------------------------------------------------------------------ trust (smolu.trust)
    #: summary keys of the continuum whose discretisation error a solve on a grid coarser by 2 estimates
    #: (:func:`smolu.trust.richardson`; the keys present in the summary are used)
    accuracy_keys: ClassVar[tuple] = ("r2", "mean_y", "mean_height", "decay_length", "pressure_y_low")

    def wall_edges(self, study) -> set:
        """``{(axis, "low" | "high")}``: the edges of the density grid (``order_fields()["density"]``) that are
        physical walls, where mass may sit; every other non-periodic edge is an artificial box edge."""
        return set()

    def edge_keys(self, study) -> list:
        """The study key that sets the range of each axis of the density grid (named in the advice)."""
        return [f"numerics.grid.{k}" for k in self.grid_keys]

    def trust_lengths(self, study) -> dict:
        """``{name: length}``: the physical lengths the grid must resolve (:func:`smolu.trust.resolution`): the
        persistence length ``max(v0/D_R, sqrt(D_T/D_R))`` of an active particle, the width ``sqrt(kT/k)`` of a trap
        (the radial width of the active ring too), the sedimentation length ``kT/w``, the soft-wall layer
        ``sqrt(kT/k_w)`` and, at a physical wall, the accumulation layer ``D_T/v0``."""
        ph = study["physics"]
        d_t, d_r, _ = self.diffusivities(study)
        kT, v0 = ph["kT"], ph["v0"]
        out = {}
        if v0 > 0:
            out["persistence_length"] = max(v0 / d_r, np.sqrt(d_t / d_r))
        if ph.get("trap"):
            out["trap_width"] = np.sqrt(kT / ph["trap"]["stiffness"])
        if ph.get("gravity"):
            out["sedimentation_length"] = kT / ph["gravity"]["weight"]
        if ph.get("walls"):
            out["soft_wall_layer"] = np.sqrt(kT / ph["walls"]["stiffness"])
        if v0 > 0 and self.wall_edges(study):
            out["wall_layer"] = d_t / v0
        return out

    def exact_moment_series(self, study, times, initial: dict) -> dict | None:
        """``{key: array over times}``: the exact time-dependent moments of the study from the ``initial`` moments
        (e.g. :func:`particles.exact.trap_moments_time`), or None where there are none."""
        return None

    def exact_checks(self, vals: dict) -> list:
        """``[(name, relative error, what)]`` of the continuum summary ``vals`` against exact results that hold for
        the study (:func:`smolu.trust.exact`): every ``rel_error_<k>`` and the pressure sum rule."""
        out = [(k[len("rel_error_"):], v, f"<{k[len('rel_error_'):]}>") for k, v in vals.items()
               if k.startswith("rel_error_") and np.isscalar(v)]
        if "pressure_ratio" in vals:
            out.append(("pressure_sum_rule", vals["pressure_ratio"] - 1.0, "the wall pressure"))
        if vals.get("pressure_force_balance"):
            ratio = (vals["pressure_y_low"] - vals["pressure_y_high"]) / vals["pressure_force_balance"]
            out.append(("pressure_force_balance", ratio - 1.0, "the walls' pressure difference (force balance)"))
        return out

    # ------------------------------------------------------------------ particles
    def particle_fields(self, study):
        """``(fields, plane)``: the body forces of the particle ensemble (:mod:`particles.fields`, None for none)
        and the plane normal of a monolayer (None in 3D)."""
        raise NotAvailableError(f"particle ensembles of model {self.name!r} are not available")

    def ensemble_start(self, study, rng, m: int, n: int):
        """``(start (3,), heights (m, n) or None)``: the initial position of every particle when
        ``ensemble.start`` is not given, and heights drawn from ``rng`` (the draws come before the orientations)."""
        return [0.0, 0.0, 0.0], None

    def ensemble_centre(self, study) -> list:
        """Centre (3,) about which the ensemble's moments are taken."""
        return [0.0, 0.0, 0.0]

    def ensemble_lines(self, kind: str, state, mo: dict, vals: dict) -> list:
        """The first summary line of an ensemble."""
        return [f"{kind} ensemble at t = {state.time:g}: <r^2> = {mo['r2'][0]:.5g} +- {mo['r2'][1]:.2g}, "
                f"<x^4> = {mo['x4'][0][0]:.5g} +- {mo['x4'][1][0]:.2g}, <r.p> = {mo['r_dot_p'][0]:.5g} +- "
                f"{mo['r_dot_p'][1]:.2g}"]

    # ------------------------------------------------------------------ comparisons
    def check_compare(self, study) -> None:
        """Raise NotAvailableError if particles and continuum of this study cannot be compared per cell."""
        raise NotAvailableError(f"particle-vs-continuum comparison of model {study.model!r} is not available")

    def compare(self, study, field, state, min_counts: float, error=None):
        """``(groups, lines, vals)``: compare.h5 groups ``{name: (arrays, params)}``, summary lines and values;
        ``error``: the continuum's Richardson error per cell (:func:`smolu.app.trust.error_field`, or None), combined
        with the particles' standard errors (:func:`smolu.compare.density.compare_density`)."""
        raise NotAvailableError(f"particle-vs-continuum comparison of model {study.model!r} is not available")

    def plot_compare(self, study, folder, grid) -> list:
        """``[(file name, Figure)]`` of compare.h5."""
        return []

    def hydro_compare_kwargs(self, study) -> dict:
        """Keyword arguments (kT, v0, trap_stiffness) of :func:`smolu.compare.hydro.compare_trap_hydrodynamics`
        for the study, or NotAvailableError."""
        which = " or ".join(a.name for a in _REGISTRY.values()
                            if type(a).hydro_compare_kwargs is not Adapter.hydro_compare_kwargs)
        raise NotAvailableError(f"closure 'mean_field' in compare needs model {which or 'none'} with a trap and no "
                                "other forces, torques or walls")

    # ------------------------------------------------------------------ helpers for subclasses
    @staticmethod
    def trap(study):
        """``(stiffness, centre)`` of ``[physics.trap]`` (``(0.0, None)`` without a trap)."""
        t = study["physics"]["trap"]
        if t is None:
            return 0.0, None
        return t["stiffness"], t["centre"]

    @staticmethod
    def weight(study) -> float:
        g = study["physics"]["gravity"]
        return g["weight"] if g else 0.0

    @staticmethod
    def diffusivities(study):
        """``(D_T, D_R, mu_T)`` from the study's geometry: ``D = kT mu``."""
        geo = study.geometry
        kT = study["physics"]["kT"]
        d_t, d_r = kT * geo.mu_t, kT * geo.mu_r
        return d_t, d_r, d_t / kT


def field_sum(parts):
    """The sum of the fields ``parts`` in their order (None for none, the field itself for one)."""
    parts = [p for p in parts if p is not None]
    if not parts:
        return None
    out = parts[0]
    for p in parts[1:]:
        out = out + p
    return out


_MOMENT_LABELS = {"r2": "<r^2>", "x4": "<x^4>", "r4": "<r^4>", "r_dot_p": "<r.p>"}


def exact_moments_line(vals: dict, mo: dict, want: dict, keys) -> str:
    """Record ``exact_<k>`` and ``rel_error_<k>`` of the moments ``keys`` in ``vals`` and return the summary line
    comparing the continuum moments ``mo`` with the exact ones ``want`` (:func:`particles.exact.trap_moments`)."""
    parts = []
    for n, k in enumerate(keys):
        vals[f"exact_{k}"] = want[k]
        vals[f"rel_error_{k}"] = mo[k] / want[k] - 1 if want[k] else mo[k]
        parts.append(f"{_MOMENT_LABELS[k]} = {want[k]:.5g} ({'rel. error ' if n == 0 else ''}"
                     f"{vals[f'rel_error_{k}']:+.2e})")
    return "exact (closed moment hierarchy): " + ", ".join(parts)


def tail_fit(z, rho, z0, lam, window=(3.0, 7.0)):
    """Decay length of ``rho`` from a log-linear fit between ``z0 + window[0] lam`` and ``z0 + window[1] lam``
    (default 3-7 decay lengths, where the ABP tail is exponential), or None if fewer than 4 cells lie there."""
    sel = (z > z0 + window[0] * lam) & (z < z0 + window[1] * lam) & (rho > 0)
    if sel.sum() < 4:
        return None, sel
    return float(-1 / np.polyfit(z[sel], np.log(rho[sel]), 1)[0]), sel


def get(name: str) -> Adapter:
    """The adapter of model ``name``; an unknown name raises ValueError listing the valid ones."""
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ValueError(f"no adapter for model {name!r}; valid models: {', '.join(_REGISTRY)}") from None


def names() -> tuple:
    """Model names with an adapter, in registration order."""
    return tuple(_REGISTRY)


def adapters() -> tuple:
    """Every adapter, in registration order."""
    return tuple(_REGISTRY.values())


def for_study(study) -> Adapter:
    """The adapter of ``study.model``."""
    return get(study.model)

