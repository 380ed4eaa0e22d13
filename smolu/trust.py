"""Trust checks: the numbers that say whether a result can be believed, recorded beside the result.

A result of smolu (a continuum solution, a particle ensemble, their comparison) comes with a
:class:`TrustReport`: a list of :class:`Check` (name, measured value, limit, pass/fail, and the advice that
names what to change). The checks are plain functions of arrays, so a script can run them on its own
results; :mod:`smolu.app.results` runs them on every study and writes them into ``summary.json``
(``"trust": {"ok", "checks": [{"name", "value", "limit", "ok", "advice"}]}``); the command line exits with
status 3 when one fails (``--accept-untrusted`` keeps the exit status 0 and the flag in the summary).

Every check passes when ``value <= limit`` (a NaN value fails: a quantity that could not be measured is not
trusted). What each one measures:

=======================  ==========================================================================================
``negative_density``     ``-min(rho) / max(rho)``: undershoots beyond round-off (central scheme, coarse grid)
``edge_mass_<edge>``     fraction of the mass in the outermost cell layer at an edge of the grid that is not a
                         physical wall (a box that clips the density)
``resolution_<length>``  ``h / L``: the largest cell size across the physical length ``L`` (persistence length,
                         trap width, sedimentation length, wall layer ``D_T / v0``, ...); at least 2 cells per length
``exact_<quantity>``     ``|relative error|`` against an exact result that holds for the model (closed moment
                         hierarchy, sedimentation tail, pressure sum rule)
``discretisation_<q>``   Richardson estimate ``|q_h - q_2h| / ((2^p - 1) |q_h|)`` of the relative discretisation error
                         of ``q`` (p = 2 central, 1 upwind) from the same solve on a grid coarser by 2
``relaxed_<moment>``     drift of the particles' sampled moment over the second half of the run, in standard errors
``initial_<moment>``     particles vs continuum at t = 0, in standard errors (both sides must start alike)
``cells_<comparison>``   cells that enter a per-cell comparison (at least 1)
``chi2_<comparison>``    ``(chi2/dof - 1) / sqrt(2/dof)``: the excess of the per-cell chi^2 in its own standard deviations
``moment_<moment>``      continuum vs particles, in standard errors (the ensemble's and the continuum's estimate)
=======================  ==========================================================================================
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

__all__ = ["Check", "TrustReport", "check", "negative_density", "edge_mass", "resolution", "exact",
           "richardson", "relaxed", "agreement", "cells", "chi2_excess", "LIMITS"]

#: default limits (a study's ``[trust]`` table overrides them)
LIMITS = {"accuracy": 0.01, "edge_mass": 1e-3, "cells_per_length": 2.0, "negative_density": 1e-6,
          "standard_errors": 5.0, "relaxation": 3.0}


@dataclasses.dataclass(frozen=True)
class Check:
    """One trust check: ``ok`` is ``value <= limit`` (False for a NaN value); ``advice`` names what to change."""

    name: str
    value: float
    limit: float
    ok: bool
    advice: str

    def as_dict(self) -> dict:
        return {"name": self.name, "value": _finite_or_none(self.value), "limit": self.limit, "ok": self.ok,
                "advice": self.advice}

    def line(self) -> str:
        value = "nan" if not math.isfinite(self.value) else f"{self.value:.3g}"
        return f"{'ok  ' if self.ok else 'FAIL'} {self.name} = {value} (limit {self.limit:.3g})" + (
            "" if self.ok else f": {self.advice}")


def _finite_or_none(v):
    v = float(v)
    return v if math.isfinite(v) else None


def check(name: str, value, limit: float, advice: str) -> Check:
    """A :class:`Check` that passes when ``value <= limit``."""
    value = float(value)
    return Check(name, value, float(limit), bool(value <= limit), advice)


class TrustReport:
    """An ordered list of :class:`Check`; ``ok`` when every check passes (an empty report is ok)."""

    def __init__(self, checks=()):
        self.checks: list[Check] = list(checks)

    def add(self, *checks: Check) -> "TrustReport":
        self.checks.extend(checks)
        return self

    def extend(self, checks) -> "TrustReport":
        self.checks.extend(checks)
        return self

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.checks)

    @property
    def failed(self) -> list[Check]:
        return [c for c in self.checks if not c.ok]

    def as_dict(self) -> dict:
        return {"ok": self.ok, "checks": [c.as_dict() for c in self.checks]}

    @classmethod
    def from_dict(cls, d: dict) -> "TrustReport":
        return cls(Check(c["name"], math.nan if c["value"] is None else c["value"], c["limit"], c["ok"], c["advice"])
                   for c in d.get("checks", []))

    def lines(self) -> list[str]:
        return [c.line() for c in self.checks]

    def __repr__(self) -> str:
        return f"TrustReport(ok={self.ok}, {len(self.checks)} checks, {len(self.failed)} failed)"


# ---------------------------------------------------------------------------------------------- continuum
def negative_density(rho, *, limit: float = LIMITS["negative_density"]) -> Check:
    """``-min(rho)/max(rho)`` (0 for a non-negative density): dispersive undershoots beyond round-off."""
    rho = np.asarray(rho, float)
    top = float(np.max(np.abs(rho))) if rho.size else 0.0
    value = max(0.0, -float(rho.min()) / top) if top > 0 else 0.0
    return check("negative_density", value, limit, "the density has negative cells (the central scheme undershoots "
                 "where a cell is too coarse): refine numerics.grid.shape, or use numerics.scheme = \"upwind\" "
                 "(first order: check its discretisation error)")


def edge_mass(rho, edges, *, limit: float = LIMITS["edge_mass"]) -> list[Check]:
    """Fraction of the mass of the spatial density ``rho`` (array over the spatial axes, uniform cells) in the
    outermost cell layer of each edge in ``edges``: ``[(axis, "low" | "high", key)]`` with ``key`` the study key
    that sets that range (named in the advice)."""
    rho = np.abs(np.asarray(rho, float))
    total = float(rho.sum())
    out = []
    for axis, side, key in edges:
        layer = np.take(rho, 0 if side == "low" else -1, axis=axis)
        value = float(layer.sum()) / total if total > 0 else math.nan
        out.append(check(f"edge_mass_{key.rsplit('.', 1)[-1]}_{side}", value, limit,
                         f"a fraction {value:.3g} of the mass sits in the last cells at the {side} edge of {key}, which "
                         f"is not a physical wall: the box clips the density; widen {key}"))
    return out


def resolution(h: float, lengths: dict, *, cells_per_length: float = LIMITS["cells_per_length"],
               key: str = "numerics.grid.shape") -> list[Check]:
    """``h / L`` for every physical length ``L`` of ``lengths`` ({name: L}); passes with at least
    ``cells_per_length`` cells per length."""
    limit = 1.0 / cells_per_length
    return [check(f"resolution_{name}", h / L, limit,
                  f"cells of size h = {h:.3g} do not resolve the {name.replace('_', ' ')} {L:.3g} (need h <= "
                  f"{L * limit:.3g}): refine {key}") for name, L in lengths.items() if L > 0 and math.isfinite(L)]


def exact(name: str, rel_error: float, *, limit: float = LIMITS["accuracy"], what: str = "") -> Check:
    """``|rel_error|`` of a result against an exact value that holds for the model."""
    return check(f"exact_{name}", abs(rel_error), limit,
                 f"{what or name} is {rel_error:+.2%} off the exact value: refine numerics.grid.shape (or use the "
                 "central scheme), widen the box, or run the evolution longer")


def richardson(name: str, fine: float, coarse: float, order: int, *, limit: float = LIMITS["accuracy"]) -> Check:
    """Richardson estimate of the relative discretisation error of ``fine`` (cell size h) from ``coarse`` (2h)
    for a scheme of ``order``: ``|fine - coarse| / ((2^order - 1) |fine|)``."""
    est = abs(fine - coarse) / ((2.0 ** order - 1.0) * abs(fine)) if fine != 0 else abs(fine - coarse)
    return check(f"discretisation_{name}", est, limit,
                 f"{name} = {fine:.5g} on this grid and {coarse:.5g} on one coarser by 2: estimated discretisation "
                 f"error {est:.2%} (order {order}); refine numerics.grid.shape"
                 + (" or use numerics.scheme = \"central\" (order 2)" if order == 1 else ""))


# ---------------------------------------------------------------------------------------------- particles
def relaxed(name: str, times, means, errors, *, limit: float = LIMITS["relaxation"],
            key: str = "ensemble.steps") -> Check:
    """Drift of a sampled ensemble mean over the second half of the run, in standard errors of its last value.

    The least-squares slope of ``means`` over the samples with ``t >= t_last / 2`` (at least 3) times the length of
    that window, divided by the last standard error; a stationary ensemble drifts by less than a few standard
    errors (its samples share the realizations, so they are positively correlated)."""
    t, m, se = (np.asarray(a, float) for a in (times, means, errors))
    sel = t >= 0.5 * t[-1]
    if sel.sum() < 3 or not se[-1] > 0:
        return check(f"relaxed_{name}", math.nan, limit,
                     f"fewer than 3 samples of <{name}> in the second half of the run: lower ensemble.sample_every")
    slope = np.polyfit(t[sel], m[sel], 1)[0]
    drift = slope * (t[sel][-1] - t[sel][0])
    value = abs(drift) / se[-1]
    return check(f"relaxed_{name}", value, limit,
                 f"the particles' <{name}> still drifts by {drift:+.3g} ({value:.1f} standard errors) over the second "
                 f"half of the run: the ensemble has not relaxed; increase {key}")


def agreement(name: str, a: float, b: float, se: float, *, limit: float = LIMITS["standard_errors"],
              advice: str = "") -> Check:
    """``|a - b| / se``: two estimates of one quantity in standard errors."""
    value = abs(a - b) / se if se > 0 else (0.0 if a == b else math.inf)
    return check(name, value, limit, advice or f"{a:.5g} vs {b:.5g} differ by {value:.1f} standard errors")


def cells(name: str, n: int, *, key: str = "compare.min_counts") -> Check:
    """The number of cells of a per-cell comparison; fails below 1 (nothing was compared)."""
    return Check(f"cells_{name}", float(n), 1.0, bool(n >= 1),
                 f"no cell of {name} holds enough particles for a comparison: raise ensemble.realizations or "
                 f"lower {key}")


def chi2_excess(name: str, chi2_per_dof: float, dof: int, *, limit: float = LIMITS["standard_errors"]) -> Check:
    """``(chi2/dof - 1) / sqrt(2/dof)``: how many of its own standard deviations the per-cell chi^2 lies above 1."""
    value = (chi2_per_dof - 1.0) / math.sqrt(2.0 / dof) if dof >= 1 else math.nan
    return check(f"chi2_{name}", value, limit,
                 f"particles and continuum disagree on {name} (chi2/dof = {chi2_per_dof:.3g} over {dof} cells): check "
                 "the continuum's discretisation error and the ensemble's relaxation and time step")
