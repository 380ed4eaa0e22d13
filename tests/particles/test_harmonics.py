import itertools
from math import factorial

import numpy as np
import pytest
import sympy as sp

from particles import harmonics as h
from particles.quadrature import sphere_quadrature

I3 = np.eye(3)


def _unit(rng, n=5):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_explicit_harmonics_of_the_appendix(rng):
    """Y^(0..3) as printed in the appendix, and Y^(4) written out by hand."""
    for n in _unit(rng):
        nn = np.outer(n, n)
        assert h.harmonic(n, 0) == pytest.approx(1.0)
        np.testing.assert_allclose(h.harmonic(n, 1), n, atol=1e-15)
        np.testing.assert_allclose(h.harmonic(n, 2), nn - I3 / 3, atol=1e-15)
        y3 = np.einsum("a,b,c->abc", n, n, n) - (
            np.einsum("a,bc->abc", n, I3) + np.einsum("b,ac->abc", n, I3) + np.einsum("c,ab->abc", n, I3)) / 5
        np.testing.assert_allclose(h.harmonic(n, 3), y3, atol=1e-15)
        d_nn = sum(np.einsum(s, I3, nn) for s in
                   ("ab,cd->abcd", "ac,bd->abcd", "ad,bc->abcd", "bc,ad->abcd", "bd,ac->abcd", "cd,ab->abcd"))
        dd = np.einsum("ab,cd->abcd", I3, I3) + np.einsum("ac,bd->abcd", I3, I3) + np.einsum("ad,bc->abcd", I3, I3)
        y4 = np.einsum("a,b,c,d->abcd", n, n, n, n) - d_nn / 7 + dd / 35
        np.testing.assert_allclose(h.harmonic(n, 4), y4, atol=1e-15)


@pytest.mark.parametrize("l", range(5))
def test_paper_definition_is_double_factorial_times_ours(l):
    """(-1)^l r^(l+1) grad^(l) r^-1 = (2l-1)!! Y^(l) (symbolic derivative, evaluated at a point)."""
    xs = sp.symbols("x y z")
    r = sp.sqrt(sum(s**2 for s in xs))
    point = {xs[0]: 0.3, xs[1]: -0.5, xs[2]: 0.7}
    rv = float(r.subs(point))
    n = np.array([float(point[s]) for s in xs]) / rv
    want = h.double_factorial(2 * l - 1) * h.harmonic(n, l)
    for idx in itertools.product(range(3), repeat=l):
        expr = 1 / r
        for i in idx:
            expr = sp.diff(expr, xs[i])
        val = (-1) ** l * rv ** (l + 1) * float(expr.subs(point))
        assert val == pytest.approx(want[idx] if l else want, abs=1e-12)


@pytest.mark.parametrize("l", range(1, 6))
def test_projector_is_orthogonal_projection_onto_stf(l, rng):
    p = h.stf_projector(l)
    np.testing.assert_allclose(p @ p, p, atol=1e-13)
    np.testing.assert_allclose(p, p.T, atol=1e-13)
    assert round(np.trace(p)) == 2 * l + 1
    t = h.stf(rng.normal(size=(3,) * l), l)
    for perm in itertools.permutations(range(l)):
        np.testing.assert_allclose(np.transpose(t, perm), t, atol=1e-13)
    if l >= 2:
        np.testing.assert_allclose(np.einsum("aa...->...", t), 0, atol=1e-13)


@pytest.mark.parametrize("l", range(5))
@pytest.mark.parametrize("lp", range(5))
def test_orthogonality_by_quadrature(l, lp):
    """(1/4pi) Int Y^(l) Y^(l') = delta_ll' l!/(2l+1)!! Delta^(l); the paper's eq. `orthogonality`
    constant l!(2l-1)!!/(2l+1) holds for its (2l-1)!! normalisation."""
    nodes, w = sphere_quadrature(8)  # exact for degree <= 15 >= l + l'
    ya, yb = h.harmonic(nodes, l), h.harmonic(nodes, lp)
    m = np.einsum("q,qi,qj->ij", w, ya.reshape(len(w), -1), yb.reshape(len(w), -1)) / (4 * np.pi)
    if l != lp:
        np.testing.assert_allclose(m, 0, atol=1e-13)
        return
    ours = factorial(l) / h.double_factorial(2 * l + 1)
    want = h.stf_projector(l) if l else np.ones((1, 1))
    np.testing.assert_allclose(m, ours * want, atol=1e-13)
    paper = factorial(l) * h.double_factorial(2 * l - 1) / (2 * l + 1)
    np.testing.assert_allclose(m * h.double_factorial(2 * l - 1) ** 2, paper * want, atol=1e-12)


@pytest.mark.parametrize("l", range(1, 6))
def test_compact_storage_round_trip(l, rng):
    assert len(h.compact_labels(l)) == 2 * l + 1
    c = rng.normal(size=(4, 2 * l + 1))
    t = h.from_compact(c, l)
    np.testing.assert_allclose(h.stf(t, l), t, atol=1e-12)  # it is STF
    np.testing.assert_allclose(h.to_compact(t, l), c, atol=1e-12)
    s = h.stf(rng.normal(size=(3,) + (3,) * l), l)
    np.testing.assert_allclose(h.from_compact(h.to_compact(s, l), l), s, atol=1e-12)
    # the stored entries are the labelled components
    for k, lab in enumerate(h.compact_labels(l)):
        idx = tuple("xyz".index(ch) for ch in lab)
        np.testing.assert_allclose(t[(slice(None),) + idx], c[:, k], atol=1e-12)


def test_compact_rank2_reconstructs_zz():
    t = h.from_compact([1.0, 2.0, 3.0, 4.0, 5.0], 2)
    np.testing.assert_array_equal(t, [[1, 2, 3], [2, 4, 5], [3, 5, -5]])


@pytest.mark.parametrize("l", range(2, 5))
def test_irreducible_decomposition_round_trips(l, rng):
    v = np.stack([h.stf(rng.normal(size=(3,) * (l - 1)), l - 1) if l > 2 else rng.normal(size=3) for _ in range(3)])
    parts = h.decompose_reducible(v, l)
    np.testing.assert_allclose(h.compose_reducible(l, **parts), v, atol=1e-13)
    s = h.stf(rng.normal(size=(3,) * l), l)
    a = h.stf(rng.normal(size=(3,) * (l - 1)), l - 1)
    t = h.stf(rng.normal(size=(3,) * (l - 2)), l - 2) if l > 2 else np.array(rng.normal())
    back = h.decompose_reducible(h.compose_reducible(l, s=s, a=a, t=t), l)
    for got, want in zip((back["s"], back["a"], back["t"]), (s, a, t)):
        np.testing.assert_allclose(got, want, atol=1e-13)


def test_trace_part_is_plain_trace_for_unlisted_modes(rng):
    """2t and 4t are normalised so that V^(lt) is the plain trace V_aa.. (the printed appendix weight
    6/7 at l = 4 is inconsistent with that; ours is 5/7)."""
    t = h.stf(rng.normal(size=(3, 3)), 2)
    v = h.compose_reducible(4, t=t)
    np.testing.assert_allclose(np.einsum("aacd->cd", v), t, atol=1e-13)
    assert h.trace_weight(4) == pytest.approx(5 / 7)
    assert h.trace_weight(2) == pytest.approx(1 / 3)


def test_bad_rank():
    with pytest.raises(ValueError, match="rank l"):
        h.harmonic([0, 0, 1], 7)
    with pytest.raises(ValueError, match="last axis"):
        h.from_compact(np.zeros(4), 2)
