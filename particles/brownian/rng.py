"""Per-realization random streams for compiled ensembles.

Each realization ``m`` owns a xoshiro256** generator whose state is derived from one
:class:`numpy.random.SeedSequence` (the root) and the realization index by splitmix64, so a
realization's noise depends only on ``(seed, m)``: results do not depend on how many threads or
workers ran the ensemble, and a subset of realizations can be rerun alone. Normal variates by the
Marsaglia polar method. References: Blackman & Vigna, ACM TOMS 47 (2021) (xoshiro256**, splitmix64).
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit

__all__ = ["stream_states", "root_state", "next_uint64", "uniform", "normal", "normal_pair"]

_MASK = np.uint64(0xFFFFFFFFFFFFFFFF)


def root_state(seed) -> np.ndarray:
    """Two 64-bit words from ``SeedSequence(seed)`` (seed: int, SeedSequence or None)."""
    ss = seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)
    return ss.generate_state(2, dtype=np.uint64)


@jit
def _splitmix64(x):
    x = x + np.uint64(0x9E3779B97F4A7C15)
    z = x
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x, z ^ (z >> np.uint64(31))


@jit
def _seed_streams(root, first, count, out):
    for m in range(count):
        x = root[0] ^ (np.uint64(first + m) * np.uint64(0xD1342543DE82EF95)) ^ root[1]
        for k in range(4):
            x, z = _splitmix64(x)
            out[m, k] = z


def stream_states(seed, count: int, first: int = 0) -> np.ndarray:
    """xoshiro256** states (count, 4) uint64 of realizations ``first .. first+count-1``."""
    out = np.empty((int(count), 4), dtype=np.uint64)
    _seed_streams(root_state(seed), int(first), int(count), out)
    return out


@jit(inline="always")
def _rotl(x, k):
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@jit(inline="always")
def next_uint64(s):
    """Advance the state row ``s`` (4,) uint64 in place; return the next 64-bit output."""
    result = _rotl(s[1] * np.uint64(5), 7) * np.uint64(9)
    t = s[1] << np.uint64(17)
    s[2] ^= s[0]
    s[3] ^= s[1]
    s[1] ^= s[2]
    s[0] ^= s[3]
    s[2] ^= t
    s[3] = _rotl(s[3], 45)
    return result


@jit(inline="always")
def uniform(s):
    """Uniform double in [0, 1) from the top 53 bits."""
    return (next_uint64(s) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@jit(inline="always")
def normal_pair(s):
    """Two independent standard normal variates (Marsaglia polar method)."""
    while True:
        u = 2.0 * uniform(s) - 1.0
        v = 2.0 * uniform(s) - 1.0
        q = u * u + v * v
        if 0.0 < q < 1.0:
            f = np.sqrt(-2.0 * np.log(q) / q)
            return u * f, v * f


def _ziggurat_tables(c: int = 128, r: float = 3.442619855899, v: float = 9.91256303526217e-3):
    """Layer tables of Doornik's ZIGNOR (2005): x (c+1,), ratio x[i+1]/x[i] (c,)."""
    x = np.zeros(c + 1)
    f = np.exp(-0.5 * r * r)
    x[0] = v / f
    x[1] = r
    for i in range(2, c):
        x[i] = np.sqrt(-2.0 * np.log(v / x[i - 1] + f))
        f = np.exp(-0.5 * x[i] * x[i])
    return x, x[1:] / x[:-1]


_ZX, _ZR = _ziggurat_tables()
_ZIG_R = 3.442619855899


@jit
def _normal_slow(s, u, i):
    """The rare branches of the ziggurat (about 1.2 % of draws): tail, wedges, and redraws."""
    zx, zr = _ZX, _ZR
    while True:
        if abs(u) < zr[i]:
            return u * zx[i]
        if i == 0:  # the tail beyond R
            while True:
                x = math.log(uniform(s) + 1e-300) / _ZIG_R
                y = math.log(uniform(s) + 1e-300)
                if -2.0 * y >= x * x:
                    return x - _ZIG_R if u < 0 else _ZIG_R - x
        x = u * zx[i]
        f0 = math.exp(-0.5 * (zx[i] * zx[i] - x * x))
        f1 = math.exp(-0.5 * (zx[i + 1] * zx[i + 1] - x * x))
        if f1 + uniform(s) * (f0 - f1) < 1.0:
            return x
        bits = next_uint64(s)
        u = 2.0 * ((bits >> np.uint64(11)) * (1.0 / 9007199254740992.0)) - 1.0
        i = int(bits & np.uint64(127))


@jit(inline="always")
def normal(s):
    """One standard normal variate: ziggurat method (Marsaglia & Tsang 2000, Doornik's ZIGNOR variant,
    128 layers; value and layer from independent bits of one 64-bit output). The common rectangle
    branch is inlined; the rest is a call (keeps compile time small)."""
    bits = next_uint64(s)
    u = 2.0 * ((bits >> np.uint64(11)) * (1.0 / 9007199254740992.0)) - 1.0
    i = int(bits & np.uint64(127))
    if abs(u) < _ZR[i]:
        return u * _ZX[i]
    return _normal_slow(s, u, i)
