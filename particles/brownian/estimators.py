"""Estimators that turn an ensemble (M realizations of N particles) into what the continuum solver
produces: one-body densities ``c1`` on grids with standard errors, moments, mean-square displacement,
pair correlation, and HDF5 storage with parameters.

Standard errors are over realizations (independent by construction): for a quantity ``q_m`` of
realization m, ``SE = std(q_m)/sqrt(M)``.
"""

from __future__ import annotations

import json

import numpy as np

__all__ = ["coordinates", "density", "edges_from_grid", "moments", "mean_square_displacement", "pair_correlation", "save", "load"]


def _plane_basis(normal):
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    a = np.array([1.0, 0, 0]) if abs(n[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = a - (a @ n) * n
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(n, e1)


def coordinates(positions, orientations, names, plane=(0.0, 0.0, 1.0)):
    """Stack named coordinates (..., N, k): ``x, y, z, r`` (|R|), ``theta`` (angle of p in the plane with
    normal ``plane``, measured from its first in-plane axis: x for the xy-plane, z for the xz-plane as used
    for vertical 2D sedimentation), ``cos`` (p_z)."""
    pos = np.asarray(positions, float)
    ori = np.asarray(orientations, float)
    n = np.asarray(plane, float) / np.linalg.norm(plane)
    if np.allclose(n, [0, 0, 1]):
        e1, e2 = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    elif np.allclose(np.abs(n), [0, 1, 0]):
        e1, e2 = np.array([0, 0, 1.0]), np.array([1.0, 0, 0])
    else:
        e1, e2 = _plane_basis(n)
    out = []
    for name in names:
        if name in ("x", "y", "z"):
            out.append(pos[..., "xyz".index(name)])
        elif name == "r":
            out.append(np.linalg.norm(pos, axis=-1))
        elif name == "theta":
            out.append(np.mod(np.arctan2(ori @ e2, ori @ e1), 2 * np.pi))
        elif name == "cos":
            out.append(ori[..., 2])
        else:
            raise ValueError(f"unknown coordinate {name!r}; valid: ['x', 'y', 'z', 'r', 'theta', 'cos']")
    return np.stack(out, axis=-1)


def edges_from_grid(grid) -> list[np.ndarray]:
    """Bin edges of the cells of a py-pde Cartesian grid (one array per axis), so that particle
    densities land on exactly the cells of a continuum solution."""
    bounds = getattr(grid, "axes_bounds", None)
    if bounds is None:
        raise ValueError(f"grid must be a py-pde grid with axes_bounds, got {type(grid).__name__}")
    return [np.linspace(lo, hi, n + 1) for (lo, hi), n in zip(bounds, grid.shape)]


def density(positions, orientations, edges, names=("x", "y", "theta"), plane=(0.0, 0.0, 1.0)):
    """One-body density ``c1`` on a grid of bins, with standard errors over realizations.

    ``c1`` is the number of particles per bin volume (in the named coordinates) averaged over
    realizations, i.e. ``c1 = N f`` with f the one-particle distribution.

    Args:
        positions, orientations ((M, N, 3) ndarray): the ensemble.
        edges: list of bin-edge arrays, one per coordinate in ``names``.
    Returns:
        (c1, se): arrays of shape ``(len(e) - 1 for e in edges)``.
    """
    pos = np.asarray(positions, float)
    if pos.ndim == 2:
        pos = pos[None]
        orientations = np.asarray(orientations, float)[None]
    m = pos.shape[0]
    coords = coordinates(pos, orientations, names, plane).reshape(-1, len(names))
    edges = [np.asarray(e, float) for e in edges]
    if len(edges) != len(names):
        raise ValueError(f"edges must give one array per coordinate {list(names)}, got {len(edges)}")
    shape = tuple(len(e) - 1 for e in edges)
    idx = []
    inside = np.ones(len(coords), bool)
    for k, e in enumerate(edges):
        i = np.searchsorted(e, coords[:, k], side="right") - 1
        inside &= (i >= 0) & (i < len(e) - 1)
        idx.append(i)
    flat = np.ravel_multi_index([i[inside] for i in idx], shape)
    real = np.repeat(np.arange(m), pos.shape[1])[inside]
    total = np.bincount(flat, minlength=int(np.prod(shape))).astype(float)
    key, cnt = np.unique(real.astype(np.int64) * int(np.prod(shape)) + flat, return_counts=True)
    sq = np.bincount(key % int(np.prod(shape)), weights=cnt.astype(float) ** 2, minlength=int(np.prod(shape)))
    mean = total / m
    var = np.maximum(sq / m - mean**2, 0.0) * m / max(m - 1, 1)
    vol = np.ones(shape)
    for k, e in enumerate(edges):
        s = [1] * len(shape)
        s[k] = -1
        vol = vol * np.diff(e).reshape(s)
    return (mean.reshape(shape) / vol, np.sqrt(var / m).reshape(shape) / vol)


MOMENTS = ("x2", "x4", "r2", "r4", "r_dot_p", "polar", "nematic")


def moments(positions, orientations, centres=None, keys=MOMENTS):
    """Per-component and radial moments with standard errors over realizations.

    Returns a dict ``name -> (mean, se)`` for ``x2`` (3,), ``x4`` (3,), ``r2``, ``r4``, ``r_dot_p``,
    ``polar`` (<p>, (3,)), ``nematic`` (<p p - I/3>, (3, 3): the orientation tensor of the O(phi) active stress,
    :func:`particles.stress.dilute_stress`), averaged over the particles of each realization first; only those
    named in ``keys`` (a subset of :data:`MOMENTS`) are computed.
    """
    unknown = set(keys) - set(MOMENTS)
    if unknown:
        raise ValueError(f"keys must be names from {MOMENTS}, got {sorted(unknown)}")
    pos = np.asarray(positions, float)
    ori = np.asarray(orientations, float)
    if centres is not None:
        pos = pos - np.asarray(centres, float)
    r2 = np.einsum("mna,mna->mn", pos, pos) if {"r2", "r4"} & set(keys) else None
    terms = {
        "x2": lambda: (pos**2).mean(axis=1), "x4": lambda: (pos**4).mean(axis=1), "r2": lambda: r2.mean(axis=1),
        "r4": lambda: (r2**2).mean(axis=1), "r_dot_p": lambda: np.einsum("mna,mna->mn", pos, ori).mean(axis=1),
        "polar": lambda: ori.mean(axis=1),
        "nematic": lambda: np.einsum("mna,mnb->mab", ori, ori) / ori.shape[1] - np.eye(3) / 3,
    }
    per = {k: terms[k]() for k in MOMENTS if k in keys}
    m = pos.shape[0]
    return {k: (v.mean(axis=0), v.std(axis=0, ddof=1) / np.sqrt(m) if m > 1 else np.full_like(v.mean(0), np.nan))
            for k, v in per.items()}


def mean_square_displacement(trajectory, origin_index: int = 0):
    """MSD(t) (T,) and its standard error from positions (T, M, N, 3) relative to frame ``origin_index``."""
    tr = np.asarray(trajectory, float)
    d = tr - tr[origin_index]
    per = np.einsum("tmna,tmna->tmn", d, d).mean(axis=2)
    m = tr.shape[1]
    return per.mean(axis=1), per.std(axis=1, ddof=1) / np.sqrt(m) if m > 1 else np.zeros(len(tr))


def pair_correlation(positions, r_edges, box: float | None = None, orientations=None, cos_edges=None, dim: int = 3):
    """Radial pair correlation g(r) (and orientation-resolved g(r, cos), cos = p_i . (R_j - R_i)/r the angle
    between a particle's orientation and the direction to its neighbour) of an
    ensemble in a periodic cube of side ``box`` (minimum image; ideal gas gives g = 1) or, for
    ``box=None``, normalised by the pair counts of the same ensemble with particles shuffled between
    realizations (any confinement; ideal gas gives g = 1 too). ``dim = 2`` for monolayers (area shells).
    """
    pos = np.asarray(positions, float)
    m, n = pos.shape[:2]
    r_edges = np.asarray(r_edges, float)

    ori_all = None if orientations is None or cos_edges is None else np.asarray(orientations, float)

    def counts(p, ori):
        d = p[:, :, None, :] - p[:, None, :, :]
        if box is not None:
            d -= box * np.round(d / box)
        r = np.linalg.norm(d, axis=-1)
        iu = ~np.eye(n, dtype=bool)
        rr = r[:, iu]
        if ori is None:
            return np.histogram(rr, r_edges)[0].astype(float)
        with np.errstate(invalid="ignore", divide="ignore"):
            c = np.einsum("mia,mija->mij", ori, -d) / r
        return np.histogram2d(rr.ravel(), c[:, iu].ravel(), [r_edges, cos_edges])[0]

    h = counts(pos, ori_all)
    if box is not None:
        shell = (4 / 3 * np.pi if dim == 3 else np.pi) * np.diff(r_edges ** dim)
        ideal = m * n * (n - 1) / box**dim * shell
        if h.ndim == 2:  # the fraction of uniform directions with cos in each bin
            ce = np.clip(np.asarray(cos_edges, float), -1.0, 1.0)
            frac = np.diff(ce) / 2.0 if dim == 3 else -np.diff(np.arccos(ce)) / np.pi
            ideal = ideal[:, None] * frac[None, :]
        return h / ideal
    rng = np.random.default_rng(0)
    perm = rng.permutation(m * n)  # each particle keeps its orientation: the reference is c1(R1, p1) c1(R2)
    shuffled = pos.reshape(m * n, 3)[perm].reshape(m, n, 3)
    ori_sh = None if ori_all is None else ori_all.reshape(m * n, 3)[perm].reshape(m, n, 3)
    ref = counts(shuffled, ori_sh)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(ref > 0, h / ref, np.nan)


def save(path, group: str, params: dict | None = None, **arrays) -> None:
    """Write arrays and a JSON copy of ``params`` into HDF5 ``group`` of ``path`` (replaced if present)."""
    import h5py

    with h5py.File(path, "a") as f:
        if group in f:
            del f[group]
        g = f.create_group(group)
        for k, v in arrays.items():
            g.create_dataset(k, data=np.asarray(v))
        g.attrs["params"] = json.dumps(params or {}, default=float)


def load(path, group: str):
    """``(arrays, params)`` written by :func:`save`."""
    import h5py

    with h5py.File(path, "r") as f:
        g = f[group]
        return {k: g[k][()] for k in g}, json.loads(g.attrs["params"])
