"""Benchmark: the two-body (closure) term per right-hand side against the FFTs it needs.

* 3D, fixed orientation (closures.pair.FixedOrientationPair, mean field, 2s slip): 64^3 cells;
* monolayer (closures.pair.MonolayerPair, mean field, 2s + 3t slip, torque): 128 x 128 x 64 (x, y, theta);
* the same with an orientation-resolved g(r, cos) (angular_order 3: 7 channels, 21 inverse FFTs, pair fields
  on (x, y, theta));
* the monolayer at height h = 2b above a no-slip wall (``Wall(...).monolayer(2.0)``, mean field, no slip), beside
  the unbounded monolayer in the same run without slip (the issue's target: the wall term within 2x of its floor).

The floor is the cost of the same number of forward and inverse real FFTs on the same padded grid
(closures.convolution.fft_floor), measured in the same run with 1 and with 2 scipy workers (the code's own count,
``conv.workers``, is printed; the targets of issue 17 are against the 2-worker floor: within 2x for the mean-field
monolayer and the 3D term, 3x for g(r, cos)); the ratio is what the moments, the kernel contraction and the face
averaging add. Term and floors are timed alternately (``_record.interleaved``): min and median.
In free space the convolution does less than the floor's transforms: they
are pruned (the rows of zero padding and those the crop drops are skipped), and sources whose kernel columns are
multiples of another's (the mean field's Brownian columns: -kT times the mobility's) are summed before one forward
transform (``Convolution.n_fwd``, printed where it is below n_in), so a ratio below 1 is possible.

Run: python bench/bench_closure.py
"""

from __future__ import annotations

import time

import numpy as np

import _record
import pde

import particles
import particles.fields as F
from closures.convolution import fft_floor
from closures.pair import FixedOrientationPair
from smolu.models.abp2d import ABP2D, make_grid


def fwd(conv) -> str:
    """`` (n_fwd done)`` where the convolution merges sources (module docstring)."""
    return f" ({conv.n_fwd} fwd done)" if conv.n_fwd < conv.n_in else ""


REPEATS = 7


def floors(shape, conv):
    """Callables of the FFT floor of ``conv`` on ``shape`` with 1 and 2 workers (one repeat each)."""
    return {f"floor_{w}w": (lambda w=w: fft_floor(shape, conv.n_in, conv.n_out, repeat=1, workers=w)) for w in (1, 2)}


def with_workers(term, conv, w):
    """``term`` run with ``conv.workers = w`` (restored after): the same bits (pocketfft splits whole lines)."""
    def go():
        old, conv.workers = conv.workers, w
        try:
            return term()
        finally:
            conv.workers = old
    return go


def timed(term, shape, conv):
    """Interleaved timings of the term (as the code runs it, ``conv.workers``), the term with the other worker
    count, and both floors: ``{name: summary}``."""
    other = 2 if conv.workers == 1 else 1
    ts = _record.interleaved({"term": term, f"term_{other}w": with_workers(term, conv, other), **floors(shape, conv)},
                             repeats=REPEATS, warmup=1)
    return {k: _record.summary(v) for k, v in ts.items()}


def ratios(s) -> dict:
    return {f"over_{w}w_{q}": s["term"][q] / s[f"floor_{w}w"][q] for w in (1, 2) for q in ("min", "median")}


def line(s) -> str:
    r = ratios(s)
    other = next(k for k in s if k.startswith("term_"))
    return (f"term {s['term']['min'] * 1e3:7.1f} ms (median {s['term']['median'] * 1e3:.1f}; with {other[5:-1]} FFT "
            f"workers {s[other]['min'] * 1e3:.1f}, median {s[other]['median'] * 1e3:.1f}); FFT floor 1 worker "
            f"{s['floor_1w']['min'] * 1e3:.1f} ms, 2 workers {s['floor_2w']['min'] * 1e3:.1f} ms; term/floor "
            f"{r['over_1w_min']:.2f}x (1 w), {r['over_2w_min']:.2f}x (2 w; medians {r['over_1w_median']:.2f}x, "
            f"{r['over_2w_median']:.2f}x)")


def main():
    load_before = _record.load_average()
    figures = {}
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    rng = np.random.default_rng(0)

    grid = pde.CartesianGrid([(-16, 16)] * 3, [64] * 3)
    t0 = time.perf_counter()
    pair = FixedOrientationPair(fluid, kT=1.0, grid=grid, closure="mean_field", slip={"V2s": 1.0}, supersample=1)
    setup = time.perf_counter() - t0
    rho = rng.random(grid.shape)
    force = np.zeros((3,) + grid.shape)
    force[2] = -1.0
    s = timed(lambda: pair.velocity(rho, force), grid.shape, pair.conv)
    figures["3d_64"] = {**s, **ratios(s), "workers": pair.conv.workers, "n_in": pair.conv.n_in,
                        "n_fwd": pair.conv.n_fwd, "n_out": pair.conv.n_out, "setup_s": setup}
    print(f"load {_record.load_average()}", flush=True)
    print(f"3D fixed orientation 64^3 ({pair.conv.n_in} fwd + {pair.conv.n_out} inv on 128^3{fwd(pair.conv)}, code "
          f"workers {pair.conv.workers}): {line(s)}; kernel setup {setup:.1f} s", flush=True)

    grid = make_grid((-32, 32), (-32, 32), (128, 128, 64))
    state = pde.ScalarField(grid, rng.random(grid.shape))
    fields = F.HarmonicTraps(0.05) + F.ConstantTorque((0.0, 0.0, 0.1))
    lin = ABP2D(fluid, kT=1.0, v0=2.0, fields=fields).make_evolution_rate(state, None)
    t_lin = min(_record.timings(lambda: lin(state.data), repeats=3))

    def monolayer(key, label, closure, geometry=fluid, slip=(("V2s", 1.0), ("V3t", 0.5)), **kw):
        eq = ABP2D(geometry, kT=1.0, v0=2.0, fields=fields, closure=closure, slip=dict(slip) or None,
                   supersample=1, **kw)
        t0 = time.perf_counter()
        eq.pair_fields(state.data, grid)
        setup = time.perf_counter() - t0
        conv = eq._pair.conv
        s = timed(lambda: eq.pair_fields(state.data, grid), grid.shape[:2], conv)
        rhs = eq.make_evolution_rate(state, None)
        t_rhs = min(_record.timings(lambda: rhs(state.data), repeats=3))
        figures[key] = {**s, **ratios(s), "workers": conv.workers, "n_in": conv.n_in, "n_fwd": conv.n_fwd,
                        "n_out": conv.n_out, "setup_s": setup, "rhs_s": t_rhs, "one_body_rhs_s": t_lin}
        print(f"monolayer 128x128x64{label} ({conv.n_in} fwd + {conv.n_out} inv on 256^2{fwd(conv)}, code workers "
              f"{conv.workers}): pair fields {line(s)}; whole RHS {t_rhs * 1e3:.1f} ms vs one-body RHS "
              f"{t_lin * 1e3:.1f} ms; setup {setup:.1f} s", flush=True)

    monolayer("monolayer_mean_field", "", "mean_field")
    from closures.registry import Tabulated

    r = np.linspace(0, 8, 33)
    cos = np.linspace(-1, 1, 9)
    monolayer("monolayer_g_r_cos", ", g(r, cos)", Tabulated(r, 1 + 0.5 * np.exp(-r[:, None] / 2) * cos[None, :], cos=cos),
              angular_order=3)
    monolayer("monolayer_no_slip", ", no slip", "mean_field", slip=())
    monolayer("monolayer_wall", " above a wall (h = 2b), no slip", "mean_field",
              geometry=particles.Wall(1.0, 1 / (8 * np.pi)).monolayer(2.0), slip=())
    _record.record(__file__, figures, load_before)


if __name__ == "__main__":
    main()
