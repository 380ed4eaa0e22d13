"""Benchmark: the two-body (closure) term per right-hand side against the FFTs it needs.

* 3D, fixed orientation (closures.pair.FixedOrientationPair, mean field, 2s slip): 64^3 cells;
* monolayer (closures.pair.MonolayerPair, mean field, 2s + 3t slip, torque): 128 x 128 x 64 (x, y, theta);
* the same with an orientation-resolved g(r, cos) (angular_order 3: 7 channels, 21 inverse FFTs, pair fields
  on (x, y, theta));
* the monolayer at height h = 2b above a no-slip wall (``Wall(...).monolayer(2.0)``, mean field, no slip), beside
  the unbounded monolayer in the same run without slip (the issue's target: the wall term within 2x of its floor).

The floor is the cost of the same number of forward and inverse real FFTs on the same padded grid
(closures.convolution.fft_floor), measured in the same run; the ratio is what the moments, the kernel
contraction and the face averaging add. In free space the convolution does less than the floor's transforms: they
are pruned (the rows of zero padding and those the crop drops are skipped), and sources whose kernel columns are
multiples of another's (the mean field's Brownian columns: -kT times the mobility's) are summed before one forward
transform (``Convolution.n_fwd``, printed where it is below n_in), so a ratio below 1 is possible.

Run: python bench/bench_closure.py
"""

from __future__ import annotations

import time

import numpy as np
import pde

import particles
import particles.fields as F
from closures.convolution import fft_floor
from closures.pair import FixedOrientationPair
from smolu.models.abp2d import ABP2D, make_grid


def fwd(conv) -> str:
    """`` (n_fwd done)`` where the convolution merges sources (module docstring)."""
    return f" ({conv.n_fwd} fwd done)" if conv.n_fwd < conv.n_in else ""


def best(fn, reps=5):
    fn()
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main():
    fluid = particles.Unbounded(radius=1.0, viscosity=1 / (8 * np.pi))
    rng = np.random.default_rng(0)

    grid = pde.CartesianGrid([(-16, 16)] * 3, [64] * 3)
    t0 = time.perf_counter()
    pair = FixedOrientationPair(fluid, kT=1.0, grid=grid, closure="mean_field", slip={"V2s": 1.0}, supersample=1)
    setup = time.perf_counter() - t0
    rho = rng.random(grid.shape)
    force = np.zeros((3,) + grid.shape)
    force[2] = -1.0
    t = best(lambda: pair.velocity(rho, force))
    floor = fft_floor(grid.shape, pair.conv.n_in, pair.conv.n_out, workers=pair.conv.workers)
    print(f"3D fixed orientation 64^3: pair term {t * 1e3:7.1f} ms, FFT floor ({pair.conv.n_in} fwd + "
          f"{pair.conv.n_out} inv on 128^3) {floor * 1e3:7.1f} ms: {t / floor:.2f}x floor; kernel setup {setup:.1f} s"
          f"{fwd(pair.conv)}", flush=True)

    grid = make_grid((-32, 32), (-32, 32), (128, 128, 64))
    state = pde.ScalarField(grid, rng.random(grid.shape))
    fields = F.HarmonicTraps(0.05) + F.ConstantTorque((0.0, 0.0, 0.1))
    lin = ABP2D(fluid, kT=1.0, v0=2.0, fields=fields).make_evolution_rate(state, None)
    t_lin = best(lambda: lin(state.data))

    def monolayer(label, closure, geometry=fluid, slip=(("V2s", 1.0), ("V3t", 0.5)), **kw):
        eq = ABP2D(geometry, kT=1.0, v0=2.0, fields=fields, closure=closure, slip=dict(slip) or None,
                   supersample=1, **kw)
        t0 = time.perf_counter()
        eq.pair_fields(state.data, grid)
        setup = time.perf_counter() - t0
        t_pair = best(lambda: eq.pair_fields(state.data, grid))
        conv = eq._pair.conv
        floor = fft_floor(grid.shape[:2], conv.n_in, conv.n_out, workers=conv.workers)
        rhs = eq.make_evolution_rate(state, None)
        t_rhs = best(lambda: rhs(state.data))
        print(f"monolayer 128x128x64{label}: pair fields {t_pair * 1e3:7.1f} ms, FFT floor ({conv.n_in} fwd + "
              f"{conv.n_out} inv on 256^2) {floor * 1e3:6.2f} ms: {t_pair / floor:.2f}x floor; whole RHS "
              f"{t_rhs * 1e3:.1f} ms vs one-body RHS {t_lin * 1e3:.1f} ms; setup {setup:.1f} s{fwd(conv)}", flush=True)

    monolayer("", "mean_field")
    from closures.registry import Tabulated

    r = np.linspace(0, 8, 33)
    cos = np.linspace(-1, 1, 9)
    monolayer(", g(r, cos)", Tabulated(r, 1 + 0.5 * np.exp(-r[:, None] / 2) * cos[None, :], cos=cos), angular_order=3)
    monolayer(", no slip", "mean_field", slip=())
    monolayer(" above a wall (h = 2b), no slip", "mean_field",
              geometry=particles.Wall(1.0, 1 / (8 * np.pi)).monolayer(2.0), slip=())


if __name__ == "__main__":
    main()
