"""smolu.trust: each check passes on a good input and fails on the bad one it is for, with the number it measured."""

import math

import numpy as np
import pytest

from smolu import trust as T


def test_check_passes_at_the_limit_and_fails_on_nan():
    assert T.check("a", 1.0, 1.0, "").ok
    assert not T.check("a", 1.0 + 1e-12, 1.0, "").ok
    c = T.check("a", math.nan, 1.0, "cannot measure")
    assert not c.ok and c.as_dict()["value"] is None
    r = T.TrustReport([T.check("a", 0.5, 1.0, ""), c])
    assert not r.ok and r.failed == [c]
    back = T.TrustReport.from_dict(r.as_dict())
    assert [x.name for x in back.checks] == ["a", "a"] and not back.ok and math.isnan(back.checks[1].value)
    assert T.TrustReport().ok  # nothing checked: nothing failed


def test_negative_density():
    rho = np.ones((4, 4))
    assert T.negative_density(rho).value == 0.0
    rho[0, 0] = -1e-3
    c = T.negative_density(rho)
    assert c.value == pytest.approx(1e-3) and not c.ok and "upwind" in c.advice


def test_edge_mass_measures_the_outer_layer():
    rho = np.zeros((10, 10))
    rho[4:6, 4:6] = 1.0
    assert all(c.ok and c.value == 0 for c in T.edge_mass(rho, [(0, "low", "numerics.grid.x")]))
    rho[-1, :] = 0.1  # 1 of total 4 + 1
    (c,) = T.edge_mass(rho, [(0, "high", "numerics.grid.x")])
    assert c.name == "edge_mass_x_high" and c.value == pytest.approx(1.0 / 5.0) and not c.ok
    assert "widen numerics.grid.x" in c.advice


def test_resolution():
    ok, bad = T.resolution(0.5, {"trap_width": 1.0, "persistence_length": 0.9})
    assert ok.ok and ok.value == 0.5 and not bad.ok and "refine numerics.grid.shape" in bad.advice
    assert T.resolution(0.5, {"x": 0.0}) == []  # a length that does not exist is not checked


@pytest.mark.parametrize("order", [1, 2])
def test_richardson_recovers_the_error_of_a_power_law(order):
    """q_h = q + c h^p: the estimate from (h, 2h) is the exact error of q_h."""
    q, c, h = 3.0, 0.7, 0.1
    fine, coarse = q + c * h**order, q + c * (2 * h) ** order
    r = T.richardson("q", fine, coarse, order, limit=1.0)
    assert r.value == pytest.approx(abs(fine - q) / fine, rel=1e-12)


def test_relaxed_flags_a_drift_not_noise():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 10, 11)
    se = np.full(11, 0.01)
    flat = 1.0 + 0.01 * rng.normal(size=11)
    assert T.relaxed("z", t, flat, se).ok
    rising = 1.0 - 0.5 * np.exp(-t / 20)  # still relaxing: drifts by ~0.05 = 5 SE over t in [5, 10]
    c = T.relaxed("z", t, rising, se)
    assert not c.ok and c.value > 3 and "ensemble.steps" in c.advice
    assert not T.relaxed("z", t[:2], flat[:2], se[:2]).ok  # too few samples to judge


def test_agreement_cells_and_chi2():
    assert T.agreement("m", 1.0, 1.04, 0.01).value == pytest.approx(4.0)
    assert not T.agreement("m", 1.0, 1.06, 0.01).ok
    assert not T.cells("xy", 0).ok and T.cells("xy", 3).ok
    assert T.chi2_excess("xy", 1.0, 100).value == 0.0
    c = T.chi2_excess("xy", 2.0, 200)
    assert c.value == pytest.approx(10.0) and not c.ok
