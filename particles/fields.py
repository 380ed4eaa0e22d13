"""Body forces and torques on colloids, as composable objects.

Every field maps ``(positions, orientations)`` of shape (..., N, 3) (a leading ensemble axis is
allowed) to ``(forces, torques)`` of the same shape and has ``energy`` for Boltzmann checks; fields
add with ``+``. ``stiffness`` is the largest curvature of the potential [force/length] (used to refuse
unstable explicit time steps). One-body fields (traps, walls, gravity, constant force/torque, bottom
heaviness) are also understood by the compiled ideal-particle path.
"""

from __future__ import annotations

import numpy as np

from . import _validate as _v

__all__ = [
    "Field",
    "FieldSum",
    "HarmonicTraps",
    "ConstantForce",
    "Gravity",
    "ConstantTorque",
    "BottomHeavy",
    "HarmonicWall",
    "SphericalConfinement",
    "WCA",
]


class Field:
    """Base class: ``forces_torques(pos, ori) -> (F, T)``, ``energy(pos, ori) -> (...,)``."""

    #: largest curvature of the potential [force/length] (0: no restoring force)
    stiffness: float = 0.0
    #: largest torque curvature [force length / rad]
    angular_stiffness: float = 0.0

    def forces_torques(self, positions, orientations):
        raise NotImplementedError

    def energy(self, positions, orientations):
        raise NotImplementedError

    def __add__(self, other: "Field") -> "FieldSum":
        if not isinstance(other, Field):
            return NotImplemented
        return FieldSum([*_parts(self), *_parts(other)])


def _parts(f: Field) -> list[Field]:
    return list(f.parts) if isinstance(f, FieldSum) else [f]


class FieldSum(Field):
    """Sum of fields."""

    def __init__(self, parts):
        self.parts = tuple(parts)
        self.stiffness = sum(p.stiffness for p in self.parts)
        self.angular_stiffness = sum(p.angular_stiffness for p in self.parts)

    def forces_torques(self, positions, orientations):
        F = np.zeros(np.shape(positions))
        T = np.zeros(np.shape(positions))
        for p in self.parts:
            f, t = p.forces_torques(positions, orientations)
            F += f
            T += t
        return F, T

    def energy(self, positions, orientations):
        return sum(p.energy(positions, orientations) for p in self.parts)

    def __repr__(self) -> str:
        return " + ".join(map(repr, self.parts))


class HarmonicTraps(Field):
    """One harmonic trap per particle: ``F_i = -k (R_i - R_i^0)``, ``T_i = 0`` (section `sec:Dynamics-optical`).

    Args:
        stiffness: trap stiffness k > 0 [force/length].
        centres ((N, 3) ndarray): trap centres R^0 [length]; a single centre (3,) is shared by all.
    """

    def __init__(self, stiffness: float, centres=(0.0, 0.0, 0.0)):
        self.k = _v.positive_scalar(stiffness, "stiffness")
        c = np.asarray(centres, dtype=float)
        self.centres = _v.array(c, "centres", (3,)) if c.ndim == 1 else _v.array(c, "centres", (None, 3))
        self.stiffness = self.k

    @classmethod
    def line(cls, stiffness, n: int, spacing: float, axis=(1.0, 0.0, 0.0), origin=(0.0, 0.0, 0.0)):
        """``n`` traps on a line along ``axis``, centred on ``origin``."""
        a = np.asarray(axis, float) / np.linalg.norm(axis)
        s = _v.positive_scalar(spacing, "spacing")
        offs = (np.arange(n) - (n - 1) / 2) * s
        return cls(stiffness, np.asarray(origin, float) + offs[:, None] * a)

    @classmethod
    def square(cls, stiffness, nx: int, ny: int, spacing: float, origin=(0.0, 0.0, 0.0)):
        """``nx x ny`` square lattice in the xy-plane, centred on ``origin``."""
        s = _v.positive_scalar(spacing, "spacing")
        x, y = np.meshgrid((np.arange(nx) - (nx - 1) / 2) * s, (np.arange(ny) - (ny - 1) / 2) * s, indexing="ij")
        c = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1)
        return cls(stiffness, c + np.asarray(origin, float))

    @classmethod
    def triangular(cls, stiffness, nx: int, ny: int, spacing: float, origin=(0.0, 0.0, 0.0)):
        """Triangular lattice (rows offset by spacing/2, row distance spacing sqrt(3)/2) in the xy-plane."""
        s = _v.positive_scalar(spacing, "spacing")
        pts = [((i + 0.5 * (j % 2)) * s, j * s * np.sqrt(3) / 2, 0.0) for j in range(ny) for i in range(nx)]
        c = np.array(pts)
        c -= c.mean(axis=0)
        return cls(stiffness, c + np.asarray(origin, float))

    def forces_torques(self, positions, orientations):
        pos = np.asarray(positions, float)
        return -self.k * (pos - self.centres), np.zeros_like(pos)

    def energy(self, positions, orientations):
        d = np.asarray(positions, float) - self.centres
        return 0.5 * self.k * np.einsum("...a,...a->...", d, d).sum(axis=-1)

    def __repr__(self) -> str:
        return f"HarmonicTraps(k={self.k}, n={len(np.atleast_2d(self.centres))})"


class ConstantForce(Field):
    """The same force on every particle [force], e.g. buoyancy-corrected weight."""

    def __init__(self, force):
        self.force = _v.array(force, "force", (3,))

    def forces_torques(self, positions, orientations):
        pos = np.asarray(positions, float)
        return np.broadcast_to(self.force, pos.shape).copy(), np.zeros_like(pos)

    def energy(self, positions, orientations):
        return -np.einsum("...a,a->...", np.asarray(positions, float), self.force).sum(axis=-1)

    def __repr__(self) -> str:
        return f"ConstantForce({self.force.tolist()})"


class Gravity(ConstantForce):
    """Weight ``-w z_hat`` (w = buoyant weight [force]); sedimentation velocity ``v_s = mu_T w``."""

    def __init__(self, weight: float):
        self.weight = _v.positive_scalar(weight, "weight")
        super().__init__((0.0, 0.0, -self.weight))

    def __repr__(self) -> str:
        return f"Gravity(weight={self.weight})"


class ConstantTorque(Field):
    """The same torque on every particle [force length]."""

    def __init__(self, torque):
        self.torque = _v.array(torque, "torque", (3,))

    def forces_torques(self, positions, orientations):
        pos = np.asarray(positions, float)
        return np.zeros_like(pos), np.broadcast_to(self.torque, pos.shape).copy()

    def energy(self, positions, orientations):
        return np.zeros(np.shape(positions)[:-2])

    def __repr__(self) -> str:
        return f"ConstantTorque({self.torque.tolist()})"


class BottomHeavy(Field):
    """Gravitational torque ``T = T0 p x z_hat`` aligning p with +z (section `sec:Active-pressure`);
    potential ``U = -T0 p.z_hat`` [force length]."""

    def __init__(self, T0: float):
        self.T0 = _v.positive_scalar(T0, "T0")
        self.angular_stiffness = self.T0

    def forces_torques(self, positions, orientations):
        p = np.asarray(orientations, float)
        z = np.array([0.0, 0.0, 1.0])
        return np.zeros_like(p), self.T0 * np.cross(p, z)

    def energy(self, positions, orientations):
        return -self.T0 * np.asarray(orientations, float)[..., 2].sum(axis=-1)

    def __repr__(self) -> str:
        return f"BottomHeavy(T0={self.T0})"


class HarmonicWall(Field):
    """Soft planar wall: ``U = (k/2)(h - z)^2`` for ``z < h``, zero above (a smooth no-flux wall for
    sedimentation and pressure measurements)."""

    def __init__(self, stiffness: float, height: float = 0.0):
        self.k = _v.positive_scalar(stiffness, "stiffness")
        self.height = float(height)
        self.stiffness = self.k

    def forces_torques(self, positions, orientations):
        pos = np.asarray(positions, float)
        F = np.zeros_like(pos)
        F[..., 2] = self.k * np.clip(self.height - pos[..., 2], 0.0, None)
        return F, np.zeros_like(pos)

    def energy(self, positions, orientations):
        d = np.clip(self.height - np.asarray(positions, float)[..., 2], 0.0, None)
        return 0.5 * self.k * (d**2).sum(axis=-1)

    def __repr__(self) -> str:
        return f"HarmonicWall(k={self.k}, height={self.height})"


class SphericalConfinement(Field):
    """Confinement to a sphere of radius R about the origin (section `sec:Active-pressure`).

    ``form="paper"``: exactly as printed, ``U = k_c exp(1/(R - r))/(R_max - r)`` for ``R < r < R_max``
    (lengths in the caller's units, so ``1/(R - r)`` is taken as a number), infinite beyond R_max.
    ``form="smooth"``: ``U = (k_c/2)(r - R)^2`` for ``r > R`` (k_c then a stiffness [force/length]).
    """

    def __init__(self, radius: float, strength: float, r_max: float | None = None, form: str = "smooth"):
        self.R = _v.positive_scalar(radius, "radius")
        self.kc = _v.positive_scalar(strength, "strength")
        if form not in ("paper", "smooth"):
            raise ValueError(f"form must be 'paper' or 'smooth', got {form!r}")
        self.form = form
        if form == "paper":
            if r_max is None or not (r_max > self.R):
                raise ValueError(f"the paper's form needs r_max > radius = {self.R}, got r_max={r_max!r}")
            self.r_max = float(r_max)
            self.stiffness = np.inf  # diverges at r_max: the integrator checks displacements instead
        else:
            self.r_max = np.inf
            self.stiffness = self.kc

    def _radial(self, r):
        """(U(r), -dU/dr)."""
        u = np.zeros_like(r)
        f = np.zeros_like(r)
        out = r > self.R
        if self.form == "smooth":
            u[out] = 0.5 * self.kc * (r[out] - self.R) ** 2
            f[out] = -self.kc * (r[out] - self.R)
            return u, f
        ro = r[out]
        if np.any(ro >= self.r_max):
            raise ValueError(f"a particle is at r >= r_max = {self.r_max} of the paper's spherical confinement")
        e = np.exp(1.0 / (self.R - ro))
        uo = self.kc * e / (self.r_max - ro)
        u[out] = uo
        # dU/dr = kc e [1/(R-r)^2 /(rmax - r) + 1/(rmax - r)^2]
        f[out] = -self.kc * e * (1.0 / ((self.R - ro) ** 2 * (self.r_max - ro)) + 1.0 / (self.r_max - ro) ** 2)
        return u, f

    def forces_torques(self, positions, orientations):
        pos = np.asarray(positions, float)
        r = np.linalg.norm(pos, axis=-1)
        _, fr = self._radial(r)
        with np.errstate(invalid="ignore", divide="ignore"):
            F = np.where(r[..., None] > 0, fr[..., None] * pos / r[..., None], 0.0)
        return F, np.zeros_like(pos)

    def energy(self, positions, orientations):
        r = np.linalg.norm(np.asarray(positions, float), axis=-1)
        return self._radial(r)[0].sum(axis=-1)

    def __repr__(self) -> str:
        return f"SphericalConfinement(R={self.R}, strength={self.kc}, form={self.form!r})"


class WCA(Field):
    """Weeks-Chandler-Andersen repulsion (section `sec:Active-pressure`):
    ``U = eps[(r_min/r)^12 - 2 (r_min/r)^6 + 1]`` for ``r < r_min`` (default ``r_min = 2b``), zero beyond.

    Pairs are found with a k-d tree (O(N log N)); ``r`` below ``0.8 r_min`` is treated as an overlap the
    integrator refuses (the force there exceeds any sensible step).
    """

    def __init__(self, epsilon: float, r_min: float):
        self.eps = _v.positive_scalar(epsilon, "epsilon")
        self.r_min = _v.positive_scalar(r_min, "r_min")
        # curvature at r = 0.9 r_min: scale for the explicit step bound
        x = 1 / 0.9
        self.stiffness = self.eps * (156 * x**14 - 84 * x**8) / self.r_min**2

    def _pairs(self, pos):
        from scipy.spatial import cKDTree

        return cKDTree(pos).query_pairs(self.r_min, output_type="ndarray")

    def forces_torques(self, positions, orientations):
        pos = np.asarray(positions, float)
        if pos.ndim == 3:
            out = [self.forces_torques(p, None) for p in pos]
            return np.stack([o[0] for o in out]), np.zeros_like(pos)
        F = np.zeros_like(pos)
        pairs = self._pairs(pos)
        if len(pairs):
            i, j = pairs[:, 0], pairs[:, 1]
            d = pos[i] - pos[j]
            r = np.linalg.norm(d, axis=1)
            s6 = (self.r_min / r) ** 6
            mag = 12 * self.eps * (s6 * s6 - s6) / r  # -dU/dr
            f = (mag / r)[:, None] * d
            np.add.at(F, i, f)
            np.add.at(F, j, -f)
        return F, np.zeros_like(pos)

    def energy(self, positions, orientations):
        pos = np.asarray(positions, float)
        if pos.ndim == 3:
            return np.array([self.energy(p, None) for p in pos])
        pairs = self._pairs(pos)
        if not len(pairs):
            return 0.0
        r = np.linalg.norm(pos[pairs[:, 0]] - pos[pairs[:, 1]], axis=1)
        s6 = (self.r_min / r) ** 6
        return float(np.sum(self.eps * (s6 * s6 - 2 * s6 + 1)))

    def min_distance(self, positions):
        """Closest pair distance (inf for fewer than two particles)."""
        from scipy.spatial import cKDTree

        pos = np.asarray(positions, float)
        if len(pos) < 2:
            return np.inf
        d, _ = cKDTree(pos).query(pos, k=2)
        return float(d[:, 1].min())

    def __repr__(self) -> str:
        return f"WCA(epsilon={self.eps}, r_min={self.r_min})"
