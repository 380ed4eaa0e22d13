"""Particle configurations in the formats of the ecosystem: GSD (HOOMD-blue's format, the ``gsd`` package; OVITO,
VMD and HOOMD read it) and extended XYZ (ASE, OVITO).

A configuration is ``positions`` (F, N, 3) and ``orientations`` (F, N, 3) (unit vectors p) over F frames: the
frames of a trajectory, or the realizations of an ensemble (each realization one frame). In GSD the orientation
is stored both as HOOMD's quaternion (scalar first) that rotates the body axis e_x onto p, and, exactly, as the
per-particle log quantity ``particles/orientation_vector``; GSD stores positions in float32 (HOOMD's precision).
"""

from __future__ import annotations

import pathlib

import numpy as np

__all__ = ["write_gsd", "write_xyz", "read_xyz", "quaternion_from_vector", "vector_from_quaternion"]


def _frames(positions, orientations):
    pos = np.asarray(positions, float)
    if pos.ndim == 2:
        pos = pos[None]
    if pos.ndim != 3 or pos.shape[-1] != 3:
        raise ValueError(f"positions must have shape (frames, N, 3) or (N, 3), got {np.shape(positions)}")
    ori = None
    if orientations is not None:
        ori = np.asarray(orientations, float).reshape(pos.shape) if np.size(orientations) == pos.size else None
        if ori is None:
            raise ValueError(f"orientations must have the shape of positions {pos.shape}, got {np.shape(orientations)}")
    if not np.all(np.isfinite(pos)):
        raise ValueError("positions must be finite")
    return pos, ori


def _box(pos, box):
    """``[Lx, Ly, Lz]``: the given box, or the smallest origin-centred box that holds every frame (with 1 % margin)."""
    if box is not None:
        box = np.asarray(box, float).reshape(-1)
        if box.shape != (3,) or np.any(box < 0) or not np.all(np.isfinite(box)):
            raise ValueError(f"box must be 3 non-negative lengths (Lx, Ly, Lz; Lz = 0 for 2D), got {box}")
        return box
    span = 2.02 * np.abs(pos).max(axis=(0, 1))
    return np.where(span > 0, span, 1.0)


def quaternion_from_vector(p) -> np.ndarray:
    """Unit quaternions (..., 4), scalar first, rotating e_x onto the unit vectors ``p`` (..., 3) (the half-way
    rotation about e_x x p; a rotation by pi about z for p = -e_x)."""
    p = np.asarray(p, float)
    q = np.stack([1.0 + p[..., 0], np.zeros(p.shape[:-1]), -p[..., 2], p[..., 1]], -1)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    anti = norm[..., 0] < 1e-12
    q[anti] = [0.0, 0.0, 0.0, 1.0]
    norm[anti] = 1.0
    return q / norm


def vector_from_quaternion(q) -> np.ndarray:
    """The image of e_x under the rotations ``q`` (..., 4), scalar first."""
    q = np.asarray(q, float)
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([1 - 2 * (y * y + z * z), 2 * (x * y + w * z), 2 * (x * z - w * y)], -1)


def write_gsd(path, positions, orientations=None, *, box=None, times=None, steps=None,
              dimensions: int = 3) -> pathlib.Path:
    """Write F frames of N particles to a GSD file (``gsd.hoomd``), one frame per entry of the first axis.

    Args:
        box: (Lx, Ly, Lz) of a periodic box centred at the origin (HOOMD's convention); default a box holding
            every position (unbounded fluid). ``dimensions=2`` for a monolayer (Lz = 0 is written).
        times: physical time of each frame, stored as the log quantity ``time``; ``steps`` the step numbers.
    """
    import gsd.hoomd

    if dimensions not in (2, 3):
        raise ValueError(f"dimensions must be 2 or 3, got {dimensions}")
    pos, ori = _frames(positions, orientations)
    lx, ly, lz = _box(pos, box)
    if dimensions == 2:
        lz = 0.0
    path = pathlib.Path(path)
    with gsd.hoomd.open(name=str(path), mode="w") as f:
        for i in range(pos.shape[0]):
            frame = gsd.hoomd.Frame()
            frame.configuration.step = int(steps[i]) if steps is not None else i
            frame.configuration.box = [lx, ly, lz, 0.0, 0.0, 0.0]
            frame.configuration.dimensions = dimensions
            frame.particles.N = pos.shape[1]
            frame.particles.types = ["A"]
            frame.particles.typeid = np.zeros(pos.shape[1], np.uint32)
            frame.particles.position = pos[i].astype(np.float32)
            if ori is not None:
                frame.particles.orientation = quaternion_from_vector(ori[i]).astype(np.float32)
                frame.log["particles/orientation_vector"] = ori[i]
            if times is not None:
                frame.log["time"] = np.array([float(times[i])])
            f.append(frame)
    return path


def write_xyz(path, positions, orientations=None, *, box=None, times=None) -> pathlib.Path:
    """Write F frames of N particles as extended XYZ (species ``A``, ``pos``, and ``orientation`` p where given;
    the ``Lattice`` is ``box`` (default: a box holding every position), ``pbc`` true only for a given box)."""
    pos, ori = _frames(positions, orientations)
    lx, ly, lz = _box(pos, box)
    pbc = "T T T" if box is not None else "F F F"
    props = "species:S:1:pos:R:3" + (":orientation:R:3" if ori is not None else "")
    path = pathlib.Path(path)
    with open(path, "w") as f:
        for i in range(pos.shape[0]):
            t = f" Time={float(times[i])!r}" if times is not None else ""
            f.write(f"{pos.shape[1]}\nLattice=\"{lx!r} 0 0 0 {ly!r} 0 0 0 {lz!r}\" Properties={props}{t} "
                    f"pbc=\"{pbc}\"\n")
            cols = pos[i] if ori is None else np.hstack([pos[i], ori[i]])
            for row in cols:
                f.write("A " + " ".join(repr(float(v)) for v in row) + "\n")
    return path


def read_xyz(path):
    """``(positions (F, N, 3), orientations (F, N, 3) or None, times (F,) or None)`` of a file of
    :func:`write_xyz` (every frame with the same N and properties)."""
    lines = pathlib.Path(path).read_text().splitlines()
    pos, ori, times, i = [], [], [], 0
    while i < len(lines) and lines[i].strip():
        n = int(lines[i])
        header = lines[i + 1]
        t = [float(tok.split("=", 1)[1]) for tok in header.split() if tok.startswith("Time=")]
        times.append(t[0] if t else None)
        rows = np.array([[float(v) for v in ln.split()[1:]] for ln in lines[i + 2:i + 2 + n]])
        pos.append(rows[:, :3])
        if rows.shape[1] >= 6:
            ori.append(rows[:, 3:6])
        i += 2 + n
    return (np.array(pos), np.array(ori) if ori else None,
            np.array(times) if times and all(t is not None for t in times) else None)
