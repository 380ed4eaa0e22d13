"""The two-body term of eq. `one-particle-density` under a product closure, as convolutions.

Derivation (docs/conventions.md, section 9). Integrating the N-particle Smoluchowski equation over
particles 3..N, the probability current of particle 1 gains the pair velocity

.. math::
    U(R_1) = \\int dR_2\\, dp_2\\, \\Big[\\mu^{TT}_{12}\\cdot(F_2 - k_BT\\nabla_2) + \\mu^{TR}_{12}\\cdot T_2
             + \\textstyle\\sum_{l\\sigma} \\pi^{(T,l\\sigma)}_{12}\\cdot V^{(l\\sigma)}(p_2)\\Big] c_2
             + \\mu_T \\int dR_2\\, dp_2\\, (F_{12} - \\mu^{TT}_{12}\\mu_T^{-1}\\cdot F_{12}) c_2,

(``F_12`` the steric force on 1 from 2; the ``- kT p_2 x grad_p2`` coupling integrates to zero over p_2,
and the printed ``+ V_i^A`` of the pair velocity belongs to the self term only), and the angular velocity
``W(R_1)`` with ``mu^RT, mu^RR, pi^(R)``. With ``c2 = c1(1) c1(2) g(r)`` and the Boltzmann identity
``F_12 g = kT grad_1 g`` the steric and Brownian parts combine into

.. math::
    U = [g\\,\\mu^{TT}] * (f - k_BT\\nabla\\rho) - k_BT\\,\\mu_T [1 - g] * \\nabla\\rho
        + [g\\,\\mu^{TR}] * \\tau + \\textstyle\\sum_h [g\\,a^T_h] * c_h,

with ``rho = Int c1 dp``, force density ``f = Int F c1 dp``, torque density ``tau``, and the orientational
harmonics ``c_h = Int phi_h(p) c1 dp`` that the slip of the neighbours couples to (``a_h`` the kernels'
harmonic coefficients in p_2). The flux of particle 1 is ``U(R_1) c1(R_1, p_1)``. For ``g = 1`` in bulk
3D, ``div mu^TT = div mu^RT = 0`` (RPY, overlap form included) makes the Brownian part vanish identically
(Donev & Vanden-Eijnden 2014); in a monolayer the in-plane block of the 3D tensor is compressible and it
does not.

Regularisation: mobilities use the overlap (r < 2b) forms of Wajnryb et al. (2013) where ``g > 0`` there
(mean field); slip kernels have no overlap form and are cut at ``r < 2b`` in every closure.
"""

from __future__ import annotations

import numba
import numpy as np

from numba import prange

from particles._jit import jit
from particles.modes import MODE_RANK, SlipModes

from .convolution import _PARALLEL_WORK, Convolution, min_image_transform
from .periodic_slip import (_MODE, SLIP_KEYS, _check_slip, image_slip_harmonics_fourier, monolayer_slip_harmonics_fourier,
                            slip_fourier_3d)
from .registry import get

__all__ = ["MonolayerPair", "FixedOrientationPair", "SLIP_KEYS", "slip_fourier"]


def _slip_velocity(r, p, slip, b, greens):
    """Translational and angular velocity (..., 3) of a sphere at offset ``r`` from a neighbour with
    orientation ``p`` (3,) and uniaxial slip amplitudes ``slip``; zero for ``r < 2b``."""
    u = np.zeros(r.shape)
    w = np.zeros(r.shape)
    if not slip:
        return u, w
    modes = SlipModes.uniaxial(np.asarray(p, float)[None, :], **slip)
    rr = np.linalg.norm(r, axis=-1)
    outside = rr >= 2 * b
    safe = np.where(outside[..., None], r, 2 * b * np.array([1.0, 0, 0]))
    for key in slip:
        mode = _MODE[key]
        t = modes.full(mode)[0]
        u += greens.propulsion_t(mode, safe, t, b)
        w += greens.propulsion_r(mode, safe, t, b)
    u[~outside] = 0.0
    w[~outside] = 0.0
    return u, w


def _supersampled(fn, r, spacing, sub: int):
    """Cell average of ``fn`` over the cell centred at every offset (``sub`` points per axis)."""
    if sub <= 1:
        return fn(r)
    d = len(spacing)
    grid = (np.arange(sub) + 0.5) / sub - 0.5
    acc = None
    for idx in np.ndindex(*(sub,) * d):
        shift = np.zeros(3)
        shift[:d] = [grid[i] * h for i, h in zip(idx, spacing)]
        val = fn(r + shift)
        acc = val if acc is None else acc + val
    return acc / sub**d


def _mobility_blocks(r, b, eta, gval, mu_t, mu_r, greens):
    """``(g mu^TT, -kT-free Brownian kernel g mu^TT + mu_T (1 - g) I, g mu^RT, g mu^TR, g mu^RR)`` at r, with
    ``gval`` the pair correlation at the offsets (...), ``greens`` the geometry's pair kernels (``fluid.greens``)
    and ``mu_t``, ``mu_r`` its one-body mobilities (the r -> 0 limits of the overlap forms)."""
    rr = np.linalg.norm(r, axis=-1)
    g = np.asarray(gval, float)[..., None, None]
    rsafe = np.where(rr[..., None] > 0, r, np.array([1e-9 * b, 0, 0]))
    tt = greens.mu_tt(rsafe, b, eta)
    rt = greens.mu_rt(rsafe, b, eta)
    # mu^TR_ij(x) = (mu^RT_ji(-x))^T: = mu^RT(x) in an unbounded fluid (odd in x, antisymmetric), not next to a
    # boundary (the image flips the sign of some components), so the geometry's own mu_tr
    tr = greens.mu_tr(rsafe, b, eta)
    rr_ = greens.mu_rr(rsafe, b, eta)
    at0 = (rr == 0)[..., None, None]
    # the r -> 0 limits of the overlap forms: mu_tt -> mu_T I, mu_rt -> 0, mu_rr -> mu_R I (the in-plane
    # components the monolayer uses; a plane boundary's one-body RT block only couples F_x,y to Omega_x,y)
    tt = np.where(at0, mu_t * np.eye(3), tt)
    rt = np.where(at0, 0.0, rt)
    tr = np.where(at0, 0.0, tr)
    rr_ = np.where(at0, mu_r * np.eye(3), rr_)
    brown = g * tt + mu_t * (1.0 - g) * np.eye(3)
    return g * tt, brown, g * rt, g * tr, g * rr_


def _angular_coefficients(closure, rr, b, order: int, quad: int = 256):
    """Fourier coefficients ``a_m(r)``, m = 0..order (order + 1, ...) of ``G(r, alpha) = g(r, cos = -cos alpha)``,
    ``alpha`` the angle from p_1 to ``x = R_1 - R_2`` in the plane: ``G = sum_m a_m(r) cos(m alpha)``. Exact
    between the table's r nodes (G is linear in r there), trapezoid rule in alpha on ``quad`` points."""
    rt = np.asarray(closure.r)
    al = 2 * np.pi * np.arange(quad) / quad
    G = closure.g_oriented(rt[:, None], -np.cos(al)[None, :], b)  # (n_r, quad)
    out = []
    for m in range(order + 1):
        am = (1.0 if m == 0 else 2.0) * (G * np.cos(m * al)).mean(axis=1)
        out.append(np.interp(rr, rt, am, right=1.0 if m == 0 else 0.0))
    return np.array(out)


def _periodic_correction(pair, sub: int, n_f: int):
    """Fourier layout (..., 3, n_f + 1) of ``(g - 1) K`` for a periodic box: the closure's kernel minus the
    mean-field one (``pair._kernel_g(r, g)``), short-ranged because g = 1 beyond its table, sampled at the
    minimum-image offsets (:func:`closures.convolution.min_image_transform`), gradient columns folded into the
    rho column by the spectral gradient ``i k``; 0 for the mean field."""
    cl, b = pair.closure, pair.b
    if isinstance(cl, type(get("mean_field"))) or not cl.hydrodynamic:
        return 0.0
    reach = {"excluded_volume": 2 * b, "wca": 2 ** (1 / 6) * getattr(cl, "sigma", 0.0) * b,
             "tabulated": max(cl.r) if cl.name == "tabulated" else 0.0}.get(cl.name, np.inf)
    half = 0.5 * min(n * h for n, h in zip(pair.shape, pair.spacing))
    if not reach < half:
        raise ValueError(f"the closure's g differs from 1 out to r = {reach:g}, beyond half the periodic box "
                         f"({half:g}): use a larger box")

    def delta(r):
        rr = np.linalg.norm(r, axis=-1)
        return pair._kernel_g(r, cl.g(rr, b)) - pair._kernel_g(r, np.ones(rr.shape))

    kh = min_image_transform(lambda r: _supersampled(delta, r, pair.spacing, sub), pair.shape, pair.spacing)
    from .convolution import _wavevectors

    k = _wavevectors(pair.shape, pair.spacing)[..., :len(pair.shape)]
    out = np.zeros(kh.shape[:-1] + (n_f + 1,), complex)
    out[..., :n_f] = kh[..., :n_f]
    if pair.divergence_form:  # kT [(g - 1) div mu] acts on rho (no such column in 3D: div mu = 0)
        if kh.shape[-1] > n_f:
            out[..., n_f] = kh[..., n_f]
    else:  # the Brownian columns act on grad rho: i k rho^
        out[..., n_f] = np.einsum("...oa,...a->...o", kh[..., n_f:n_f + len(pair.shape)], 1j * k)
    return out


class MonolayerPair:
    """Two-body velocity ``U`` (in plane) and angular velocity ``W_z`` of spheres in the plane z = 0 with
    orientations ``p = (cos theta, sin theta, 0)``, from c1 on an (x, y, theta) grid: fields of (x, y), or of
    (x, y, theta) for an orientation-resolved closure.

    Args:
        fluid: geometry with ``radius``, ``viscosity``, ``mu_t``, ``mu_r`` (:class:`particles.Unbounded`).
        kT: thermal energy. grid: the (x, y, theta) CartesianGrid of the density (x, y both free or both periodic).
        closure: name or :class:`closures.registry.Closure`.
        slip: uniaxial slip amplitudes of the neighbours, keys of :data:`SLIP_KEYS`.
        supersample: sub-points per axis for cell-averaged kernels (resolves the cut at r = 2b).
        greens: module of pair kernels ``mu_tt, mu_rt, mu_rr, propulsion_t, propulsion_r`` of the in-plane offset
            (default: the geometry's own, ``fluid.greens``, :mod:`particles.greens.unbounded` for
            :class:`particles.Unbounded`): the hook for a monolayer at fixed height above a wall, whose kernels
            depend on the in-plane offset only, so that the FFT route still applies. The divergence form
            (``steric="none"``) takes ``fluid.inplane().pair_divergence`` and needs the geometry's own kernels.
        angular_order: for an orientation-resolved g(r, cos): the harmonics ``cos(m (phi - theta_1))``,
            m <= angular_order, of g kept (each adds two sets of three inverse FFTs).

    Sources per call: ``f`` (2), ``grad rho`` (2; Boltzmann steric) or ``rho`` (1; no pair forces, the
    divergence form ``kT [g div_2 mu] * rho``), ``tau_z`` (1) and the theta harmonics of c1 up to order 3 that
    the slip couples to; one forward FFT per source and three inverse FFTs per angular channel.
    """

    def __init__(self, fluid, *, kT: float, grid, closure="mean_field", slip=None, supersample: int = 2,
                 greens=None, angular_order: int = 3):
        if type(greens).__name__ == "TwoBodyTensors":
            raise ValueError("the converged two-body tensors (TwoBodyTensors) change each sphere's own mobility and "
                             "propulsion as well (self terms that depend on theta_1 and on the rotational Brownian "
                             "term), which the monolayer closure does not carry: as pair kernels alone they would "
                             "silently drop the leading correction (dmu_11 ~ r^-4). Use FixedOrientationPair("
                             "two_body=...) or the superposition kernels")
        self.greens = fluid.greens if greens is None else greens
        self.closure = get(closure)
        if not (np.isfinite(kT) and kT > 0):
            raise ValueError(f"kT must be a positive finite number, got {kT!r}")
        self.periodic = bool(grid.periodic[0] and grid.periodic[1])
        if any(grid.periodic[:2]) and not self.periodic:
            raise ValueError("mixed periodic and free x, y axes are not supported: both periodic or neither")
        mean_field = isinstance(self.closure, type(get("mean_field")))
        if self.periodic and (self.closure.orientational or (slip and not mean_field)):
            raise ValueError("periodic monolayers support the mean field (mobility, Brownian and slip terms: "
                             "quasi-2D Fourier kernels) and, without slip, any isotropic g (plus (g - 1) K)")
        if self.periodic and getattr(self.greens, "rpy_fourier_monolayer", None) is None:
            raise ValueError(f"periodic monolayers need the quasi-2D Fourier form of the pair kernels "
                             f"(greens.rpy_fourier_monolayer), which {type(fluid).__name__} does not have: use free "
                             "(non-periodic) x, y axes")
        # the divergence form of the Brownian term when there are no pair forces (registry docstring)
        self.divergence_form = self.closure.steric == "none"
        self.orientational = bool(self.closure.orientational)
        if self.divergence_form and self.greens is not getattr(fluid, "greens", None):
            raise ValueError("steric='none' uses the geometry's in-plane divergence (fluid.inplane()); with other "
                             "kernels (greens=...) use steric='boltzmann'")
        self._inplane = fluid.inplane()
        if not (isinstance(angular_order, (int, np.integer)) and 0 <= angular_order <= 16):
            raise ValueError(f"angular_order must be an int in [0, 16], got {angular_order!r}")
        self.angular_order = int(angular_order) if self.orientational else 0
        self.n_channels = 2 * self.angular_order + 1
        self.kT = float(kT)
        self.b, self.eta = float(fluid.radius), float(fluid.viscosity)
        self.mu_t, self.mu_r = float(fluid.mu_t), float(fluid.mu_r)
        self.slip = _check_slip(slip)
        nx, ny, nt = grid.shape
        hx, hy, ht = grid.discretization
        self.shape, self.spacing, self.ht = (nx, ny), (hx, hy), ht
        th = grid.axes_coords[2]
        self._phi_theta = th
        self.order = max([{"V2s": 2, "V3t": 1, "V3a": 2, "V3s": 3, "V4a": 3}[k] for k in self.slip] + [0])
        # theta harmonics phi_h: 1, cos t, sin t, cos 2t, ... (only those the slip couples to)
        self._phi = [np.ones_like(th)]
        for m in range(1, self.order + 1):
            self._phi += [np.cos(m * th), np.sin(m * th)]
        self._moment_rows = np.array(self._phi)  # rho and the harmonics the slip couples to
        self._phi = np.array(self._phi) if self.slip else np.zeros((0, nt))
        # the angular channels of an orientation-resolved closure at theta_1: 1, cos t, sin t, ...
        basis = [np.ones_like(th)]
        for m in range(1, self.angular_order + 1):
            basis += [np.cos(m * th), np.sin(m * th)]
        self._channel_basis = np.array(basis)
        n_brown = 1 if self.divergence_form else 2
        self._i_tau = 2 + n_brown
        self._i_h = self._i_tau + 1
        self.n_sources = self._i_h + len(self._phi)
        self._build(int(supersample))

    def _unit_kernel(self, r, gval):
        """(..., 3 outputs [Ux, Uy, Wz], sources) at offsets r (..., 3) for pair correlation values gval (...)."""
        b = self.b
        tt, brown, rt, tr, rr_ = _mobility_blocks(r, b, self.eta, gval, self.mu_t, self.mu_r, self.greens)
        n_h = len(self._phi)
        k = np.zeros(r.shape[:-1] + (3, self.n_sources))
        k[..., 0:2, 0:2] = tt[..., :2, :2]
        k[..., 2, 0:2] = rt[..., 2, :2]
        if self.divergence_form:  # kT [g div_2 mu^TT] * rho; div_2 mu^RT = 0
            k[..., 0:2, 2] = self.kT * gval[..., None] * self._inplane.pair_divergence(r)
        else:
            k[..., 0:2, 2:4] = -self.kT * brown[..., :2, :2]
            k[..., 2, 2:4] = -self.kT * rt[..., 2, :2]
        i = self._i_tau
        k[..., 0:2, i] = tr[..., :2, 2]
        k[..., 2, i] = rr_[..., 2, 2]
        if n_h:
            # harmonic coefficients a_h(r) = (1/N_h) Int dtheta_2 pi(r; p(theta_2)) phi_h(theta_2), exact by the
            # trapezoid rule on 16 points (the integrand is a trigonometric polynomial of degree <= 6)
            q = 16
            tq = 2 * np.pi * np.arange(q) / q
            phis = [np.ones(q)] + sum(([np.cos(m * tq), np.sin(m * tq)] for m in range(1, self.order + 1)), [])
            gslip = np.ones(r.shape[:-1]) if self.closure.overlaps else gval
            w_t = 2 * np.pi / q
            for it, t in enumerate(tq):
                u, w = _slip_velocity(r, np.array([np.cos(t), np.sin(t), 0.0]), self.slip, b, self.greens)
                for h, ph in enumerate(phis):
                    norm = 2 * np.pi if h == 0 else np.pi
                    k[..., 0:2, self._i_h + h] += w_t * ph[it] / norm * gslip[..., None] * u[..., :2]
                    k[..., 2, self._i_h + h] += w_t * ph[it] / norm * gslip * w[..., 2]
        return k

    def _kernel_g(self, r, gval):
        """The kernel (..., 3, sources) for the pair correlation values ``gval`` (...) at the offsets r (isotropic)."""
        return self._unit_kernel(r, gval)

    def _kernel(self, r):
        """(..., 3 n_channels, sources): channel c = (m, cos | sin) carries ``a_m(r) cos(m phi)`` or
        ``a_m(r) sin(m phi)`` (phi the angle of r) times the unit kernel; one channel ``g(r)`` if isotropic."""
        rr = np.linalg.norm(r, axis=-1)
        if not self.orientational:
            return self._unit_kernel(r, self.closure.g(rr, self.b))
        k1 = self._unit_kernel(r, np.ones(r.shape[:-1]))
        const = 0.0
        if not self.divergence_form:
            # Brownian part -kT [g mu + mu_T (1 - g) I] = -kT mu_T I + g (-kT (mu - mu_T I)): linear in g plus a
            # constant that belongs to the isotropic channel only
            const = np.zeros_like(k1)
            const[..., 0:2, 2:4] = -self.kT * self.mu_t * np.eye(2)
            k1[..., 0:2, 2:4] += self.kT * self.mu_t * np.eye(2)
        a = _angular_coefficients(self.closure, rr, self.b, self.angular_order)
        phi = np.arctan2(r[..., 1], r[..., 0])
        parts = [a[0][..., None, None] * k1 + const]
        a[1:, rr == 0] = 0.0  # no direction at r = 0: the orientational average a_0 alone
        for m in range(1, self.angular_order + 1):
            parts += [(a[m] * np.cos(m * phi))[..., None, None] * k1, (a[m] * np.sin(m * phi))[..., None, None] * k1]
        return np.concatenate(parts, axis=-2)

    def _build(self, sub):
        if not self.closure.hydrodynamic:
            self.conv = None
            return
        if self.periodic:
            def fourier(q):
                tt, rt = self.greens.rpy_fourier_monolayer(q, self.b, self.eta)
                n_h = len(self._phi)
                k = np.zeros(q.shape[:-1] + (3, 3 + n_h), complex)
                k[..., 0:2, 0:2] = tt
                k[..., 2, 0:2] = rt
                iq = 1j * q[..., :2]  # spectral gradient: the Brownian term acts on rho
                k[..., 0:2, 2] = -self.kT * np.einsum("...ab,...b->...a", tt, iq)
                k[..., 2, 2] = -self.kT * np.einsum("...b,...b->...", rt, iq)
                if n_h:  # the neighbours' slip, on the theta harmonics of c1 (closures.periodic_slip)
                    ut, wz = monolayer_slip_harmonics_fourier(q, self.slip, self.b, self.order)
                    image = getattr(self.greens, "image_slip_fourier_monolayer", None)
                    if image is not None:  # a monolayer above a plane boundary: plus the images
                        ui, wi = image_slip_harmonics_fourier(q, self.slip, self.b, self.order, image)
                        ut, wz = ut + ui, wz + wi
                    # both are 0 at q = 0: the slip columns keep zero mean flow, also next to a wall
                    k[..., 0:2, 3:] = ut
                    k[..., 2, 3:] = wz
                return k

            correction = _periodic_correction(self, sub, n_f=2)
            # a wall takes up the net force: the mean mobility (h - b/3)/eta at q = 0 (particles.greens.plane_fourier)
            mean = bool(getattr(self.greens, "mean_flow", False))
            self.conv = Convolution(lambda q: fourier(q) + correction, self.shape, self.spacing, periodic=True,
                                    mean=mean)
            return
        kern = lambda r: _supersampled(self._kernel, r, self.spacing, sub)  # noqa: E731
        self.conv = Convolution(kern, self.shape, self.spacing, periodic=False)

    def moments(self, c) -> np.ndarray:
        """``[rho, Int cos(theta) c dtheta, Int sin(theta) c dtheta, ...]`` (1 + 2 order, nx, ny) in one compiled
        pass over c1 (nx, ny, nt); row 0 is the number density rho."""
        c = np.asarray(c, float)
        if c.shape != self.shape + (len(self._phi_theta),):
            raise ValueError(f"c must have the grid shape {self.shape + (len(self._phi_theta),)}, got {c.shape}")
        out = np.empty((len(self._moment_rows),) + self.shape)
        w = self._moment_rows * self.ht
        # strided views (py-pde data) read in place; serial below _PARALLEL_WORK (a parallel region can wait a
        # scheduler slice on a busy machine)
        if c.size * len(w) >= _PARALLEL_WORK:
            _theta_moments_4_parallel(c, w, out)
        else:
            _theta_moments_4(c, w, out, 0, c.shape[0])
        return out

    def sources(self, c, force=None, torque_density=None, rho=None, harmonics=None):
        """Source fields (n_in, nx, ny) from c1 (nx, ny, nt), the external force at the cell centres (2, nx, ny)
        (independent of theta: ``f = F rho``) and the torque density ``tau_z = Int T_z c1 dtheta`` (nx, ny)."""
        ht = self.ht
        c = self._checked(c)
        if self.periodic:
            if torque_density is not None and np.any(torque_density):
                raise ValueError("torques are not supported in periodic monolayers")
            harm = harmonics if harmonics is not None else (self.moments(c) if len(self._phi) else None)
            if rho is None:
                rho = harm[0] if harm is not None else c.sum(axis=2) * ht
            f = np.zeros((2,) + rho.shape) if force is None else np.asarray(force, float) * rho
            return np.concatenate([f, rho[None]] + ([harm] if len(self._phi) else []))
        out = np.empty((self.conv.n_in,) + self.shape)
        self._fill_sources(out, c, force, torque_density, rho, harmonics)
        return out

    def _checked(self, c) -> np.ndarray:
        c = np.asarray(c, float)
        if c.shape != self.shape + (len(self._phi_theta),):
            raise ValueError(f"c must have the grid shape {self.shape + (len(self._phi_theta),)}, got {c.shape}")
        return c

    def _fill_sources(self, out, c, force, torque_density, rho, harmonics):
        """Write the free-space :meth:`sources` into ``out`` (n_in, nx, ny) (any strides: the convolution's buffer)."""
        harm = harmonics if harmonics is not None else (self.moments(c) if len(self._phi) else None)
        if rho is None:
            rho = harm[0] if harm is not None else c.sum(axis=2) * self.ht
        rho = np.asarray(rho, float)
        if rho.shape != self.shape:
            raise ValueError(f"rho must have the grid shape {self.shape}, got {rho.shape}")
        if force is None:
            out[0:2] = 0.0
        else:
            np.multiply(force, rho, out=out[0:2])
        if self.divergence_form:
            out[2] = rho
        else:
            _gradient(rho, self.spacing, out=out[2:4])
        out[self._i_tau] = 0.0 if torque_density is None else torque_density
        if len(self._phi):
            out[self._i_h:] = harm

    def channel_velocities(self, c, force=None, torque_density=None, rho=None, harmonics=None):
        """The convolutions behind :meth:`velocities`: (3 n_channels, nx, ny), row ``3 c + a`` the channel c of
        component a of (U_x, U_y, W_z) (n_channels = 1 without orientation resolution); ``U(R, theta_1) =
        sum_c basis_c(theta_1) U_c(R)`` with the basis :attr:`channel_basis` (n_channels, nt). A new array."""
        if self.conv is None:
            return np.zeros((3 * self.n_channels,) + self.shape)
        if self.periodic:
            out = self.conv(self.sources(c, force, torque_density, rho, harmonics))
        else:  # the sources written straight into the convolution's zero-padded buffer
            c = self._checked(c)
            out = self.conv.convolve_into(lambda s: self._fill_sources(s, c, force, torque_density, rho, harmonics))
        if self.closure.pair_factor != 1.0:
            out *= self.closure.pair_factor
        return out

    @property
    def channel_basis(self) -> np.ndarray:
        """(n_channels, nt): 1, cos theta, sin theta, cos 2 theta, ... at the theta cells."""
        return self._channel_basis

    def velocities(self, c, force=None, torque_density=None, rho=None, harmonics=None):
        """``(U, W_z)`` at cell centres for c1 (nx, ny, nt) [velocity, 1/time]: U (2, nx, ny) and W_z (nx, ny),
        or (2, nx, ny, nt) and (nx, ny, nt) for an orientation-resolved closure (``rho`` or the :meth:`moments`
        may be passed if already computed); new arrays on every call."""
        if self.conv is None:
            return np.zeros((2,) + self.shape), np.zeros(self.shape)
        out = self.channel_velocities(c, force, torque_density, rho, harmonics)
        if self.orientational:  # U(R, theta_1) = sum_c basis_c(theta_1) U_c(R)
            out = (out.reshape(self.n_channels, -1).T @ self._channel_basis).reshape((3,) + self.shape + (-1,))
        return out[:2], out[2]


@jit
def _theta_moments_4(c, w, out, i0, i1):
    """``out[h, i, j] = sum_k w[h, k] c[i, j, k]`` for the rows i0 <= i < i1 (serial), summed in k order (the bits
    of a plain loop), four cells j at a time: four independent chains hide the add latency (1.5-2x faster than one
    cell at a time at 128 x 128 x 64)."""
    ny, nt = c.shape[1:]
    nh = w.shape[0]
    ny4 = ny - ny % 4
    for i in range(i0, i1):
        for j in range(0, ny4, 4):
            for h in range(nh):
                a0 = 0.0
                a1 = 0.0
                a2 = 0.0
                a3 = 0.0
                for k in range(nt):
                    wk = w[h, k]
                    a0 += wk * c[i, j, k]
                    a1 += wk * c[i, j + 1, k]
                    a2 += wk * c[i, j + 2, k]
                    a3 += wk * c[i, j + 3, k]
                out[h, i, j] = a0
                out[h, i, j + 1] = a1
                out[h, i, j + 2] = a2
                out[h, i, j + 3] = a3
        for j in range(ny4, ny):
            for h in range(nh):
                acc = 0.0
                for k in range(nt):
                    acc += w[h, k] * c[i, j, k]
                out[h, i, j] = acc


@jit(parallel=True)
def _theta_moments_4_parallel(c, w, out):
    """:func:`_theta_moments_4` on every row, parallel over rows."""
    for i in prange(c.shape[0]):
        _theta_moments_4(c, w, out, i, i + 1)


def _gradient(rho, spacing, out=None):
    """Second-order gradient (len(spacing), *rho.shape) of a cell field that vanishes outside the grid (free
    space): central differences with zero ghost cells; a list of arrays, or written into ``out``."""
    rho = np.asarray(rho, float)
    grads = [np.empty_like(rho) for _ in spacing] if out is None else out
    for a, h in enumerate(spacing):
        r, g = np.moveaxis(rho, a, 0), np.moveaxis(grads[a], a, 0)
        two_h = 2 * h
        if r.shape[0] == 1:
            g[...] = 0.0
            continue
        np.subtract(r[2:], r[:-2], out=g[1:-1])
        g[1:-1] /= two_h
        np.divide(r[1], two_h, out=g[0])
        np.divide(r[-2], -two_h, out=g[-1])
    return grads


class FixedOrientationPair:
    """Two-body velocity ``U(x, y, z)`` (3, ...) of spheres with one fixed orientation ``p`` (bottom-heavy
    limit) on a 3D (x, y, z) grid, free space or a periodic box (mobility only, Fourier RPY), or the half
    space above a plane boundary (:class:`particles.FreeSurface`, :class:`particles.Wall`,
    :class:`particles.FluidInterface`: free-space grid with its lower edge at z >= b).

    Sources: ``f`` (3), ``grad rho`` (3; Boltzmann steric only: without pair forces the Brownian term
    ``kT [g div mu] * rho`` vanishes, RPY being divergence-free in 3D) and rho (slip of the neighbours,
    ``pi^(T)(r) . V(p)``). An orientation-resolved g is evaluated at ``cos = p . (R_2 - R_1)/r``.

    Above a plane boundary the kernel is the unbounded one plus the image part
    (:mod:`particles.greens.plane_images`: mobility and every slip mode), the latter as the polynomial-in-height
    convolution of :mod:`closures.images` (sampled at the cell centres, whatever ``supersample``); the images
    enter with g = 1, so only the mean field is accepted there
    (``g(|R_1 - R_2|) K_im`` is not a convolution). The image part has no overlap singularity
    (``|R_1 - M R_2| >= 2b``) and is not cut; its Brownian part is ``-kT K_im^TT . grad rho`` (the pair
    divergence of the image mobility vanishes, docs/conventions.md section 11).
    """

    def __init__(self, fluid, *, kT: float, grid, orientation=(0.0, 0.0, 1.0), closure="mean_field", slip=None,
                 supersample: int = 2, greens=None, two_body=None):
        if getattr(fluid, "inplane_only", False):
            raise ValueError(f"{type(fluid).__name__} is a monolayer geometry (pair kernels of in-plane offsets only): "
                             "FixedOrientationPair needs a 3D geometry (use MonolayerPair)")
        self.two_body, self.self_conv = two_body, None
        if two_body is not None:
            greens = self._check_two_body(fluid, grid, greens, two_body, slip)
        self.boundary = fluid if hasattr(fluid, "monolayer") else None  # a plane boundary: images
        if self.boundary is not None:
            from particles.greens import unbounded as _unbounded

            if greens is not None:
                raise ValueError("greens= cannot be combined with a plane boundary (its kernels are the unbounded "
                                 "ones plus the images)")
            greens = _unbounded
        self.greens = fluid.greens if greens is None else greens
        self.closure = get(closure)
        if not (np.isfinite(kT) and kT > 0):
            raise ValueError(f"kT must be a positive finite number, got {kT!r}")
        if two_body is not None and self.closure.hydrodynamic and self.closure.steric != "boltzmann":
            raise ValueError("two_body= needs the Boltzmann steric form (its self term M.(F c - kT grad c) relies on "
                             "F_12 g = kT grad_1 g): closure steric must be 'boltzmann'")
        p = np.asarray(orientation, float)
        if p.shape != (3,) or not np.linalg.norm(p) > 0:
            raise ValueError(f"orientation must be a non-zero 3-vector, got {orientation!r}")
        self.p = p / np.linalg.norm(p)
        self.kT = float(kT)
        self.b, self.eta, self.mu_t = float(fluid.radius), float(fluid.viscosity), float(fluid.mu_t)
        self.mu_r = float(fluid.mu_r)
        self.slip = _check_slip(slip)
        self.shape, self.spacing = tuple(grid.shape), tuple(grid.discretization)
        self.periodic = all(grid.periodic)
        self.divergence_form = self.closure.steric == "none"
        if self.divergence_form and self.greens is not getattr(fluid, "greens", None):
            raise ValueError("steric='none' relies on div mu = 0 of the geometry's own kernels; with other kernels "
                             "(greens=...) use steric='boltzmann'")
        if any(grid.periodic) and not self.periodic:
            raise ValueError("mixed periodic and free axes are not supported: all periodic or none")
        mean_field = isinstance(self.closure, type(get("mean_field")))
        if self.periodic and ((self.slip and not mean_field) or self.closure.orientational):
            raise ValueError("periodic boxes support the mean field (mobility, Brownian and slip terms: Fourier "
                             "kernels) and, without slip, any isotropic g (plus (g - 1) K)")
        self.images = None
        if self.boundary is not None:
            self._check_half_space(grid, mean_field)
        if not self.closure.hydrodynamic:
            self.conv = None
            return
        if self.boundary is not None:
            from .images import ImageConvolution

            from particles.greens.plane_images import boundary_parts

            self._weights = boundary_parts(self.boundary)
            # sampled at the cell centres: the images are smooth on the cell scale (|R_1 - M R_2| >= 2b), and
            # their evaluation (numpy reflection of every slip mode) dominates the setup
            self.images = ImageConvolution(self._image_kernel, self.shape, self.spacing, grid.axes_bounds[2][0])
        # 3D transforms are long enough for threaded FFTs to pay (issue 17, quiet 2-core machine: 90-124 ms against
        # 119-148 ms per term at 64^3); the same bits with any worker count (pocketfft splits whole lines)
        workers = numba.get_num_threads()
        if self.periodic:
            correction = _periodic_correction(self, int(supersample), n_f=3)
            self.conv = Convolution(lambda k: self._fourier(k) + correction, self.shape, self.spacing, periodic=True,
                                    workers=workers)
        else:
            self.conv = Convolution(lambda r: _supersampled(self._kernel, r, self.spacing, int(supersample)),
                                    self.shape, self.spacing, workers=workers)
        if two_body is not None:  # the neighbours' change of each sphere's own mobility: M = [g dmu^TT_11] * rho
            self.self_conv = Convolution(lambda r: _supersampled(self._self_kernel, r, self.spacing,
                                                                 int(supersample)), self.shape, self.spacing)

    @staticmethod
    def _check_two_body(fluid, grid, greens, two_body, slip):
        """The converged two-body tensors (:class:`particles.linear_system.two_body.TwoBodyTensors`): unbounded
        fluid, free-space grid, the same sphere, every slip mode tabulated; returns them as the pair kernels."""
        from particles.linear_system.two_body import TwoBodyTensors

        if not isinstance(two_body, TwoBodyTensors):
            raise ValueError(f"two_body must be a particles.linear_system.two_body.TwoBodyTensors, got "
                             f"{type(two_body).__name__}")
        if greens is not None:
            raise ValueError("two_body= replaces the pair kernels: do not pass greens= as well")
        if type(fluid).__name__ != "Unbounded":
            raise ValueError(f"two_body= holds the tensors of two spheres in an unbounded fluid; got "
                             f"{type(fluid).__name__}")
        if any(grid.periodic):
            raise ValueError("two_body= needs a free-space grid (periodic=False on every axis): the self-mobility "
                             "kernel falls as r^-4, too slowly for the minimum-image sum of a periodic box")
        if not (np.isclose(two_body.b, fluid.radius) and np.isclose(two_body.eta, fluid.viscosity)):
            raise ValueError(f"two_body tables are for radius {two_body.b:g}, viscosity {two_body.eta:g}; the fluid "
                             f"has {fluid.radius:g}, {fluid.viscosity:g}")
        missing = [k for k in (slip or {}) if _MODE[k] not in two_body.modes]
        if missing:
            raise ValueError(f"slip modes {missing} are not tabulated in two_body (modes {two_body.modes})")
        return two_body

    def _gval(self, r):
        rr = np.linalg.norm(r, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos = np.where(rr > 0, -(r @ self.p) / np.where(rr > 0, rr, 1.0), 0.0)
        gval = self.closure.g_oriented(rr, cos, self.b)
        if self.closure.orientational and np.any(rr == 0):  # no direction at r = 0: the average over cos
            gval = np.where(rr == 0, self.closure.cos_average(0.0, self.b), gval)
        return gval

    def _self_kernel(self, r):
        """(..., 9, 1): ``g dmu^TT_11(r)`` flattened, r = R_1 - R_2 (0 for r < 2b: no overlap form)."""
        rr = np.linalg.norm(r, axis=-1)
        rs = np.where(rr[..., None] > 0, r, np.array([1e-9 * self.b, 0, 0]))
        g = self._gval(r)[..., None, None] if self.closure.hydrodynamic else np.zeros(rr.shape + (1, 1))
        return (g * self.two_body.self_mobility(rs)[0]).reshape(rr.shape + (9, 1))

    def _check_half_space(self, grid, mean_field: bool):
        """A plane boundary needs a free-space grid above z = b and the mean field (class docstring)."""
        if any(grid.periodic):
            raise ValueError(f"{type(self.boundary).__name__}: the half space above a plane boundary needs a "
                             "free-space grid (periodic=False on every axis)")
        z0 = float(grid.axes_bounds[2][0])
        if not z0 >= self.b * (1 - 1e-12):
            raise ValueError(f"{type(self.boundary).__name__}: the grid's lower edge z = {z0:g} must be >= b = "
                             f"{self.b:g} (sphere centres above the boundary z = 0)")
        if self.closure.hydrodynamic and not mean_field:
            raise ValueError(f"closure {self.closure.name!r} next to a plane boundary: the image kernels enter with "
                             "g = 1 (g(|R_1 - R_2|) times the image is not a convolution); only closure='mean_field' "
                             "is available in the half space")

    def _image_kernel(self, ri, rj):
        """Image part (..., 3, sources) from sources at ``rj`` to receivers at ``ri`` (class docstring)."""
        from particles.greens.plane_images import image_block, image_propulsion

        w_fs, w_wall, spec = self._weights
        tt = image_block("tt", ri, rj, self.b, self.eta, w_fs, w_wall)
        u = None
        if self.slip:
            modes = SlipModes.uniaxial(self.p[None, :], **self.slip)
            u = sum(image_propulsion(_MODE[key], ri, rj, modes.full(_MODE[key])[0], self.b, self.eta, spec,
                                     MODE_RANK[_MODE[key]])[0] for key in self.slip)
        return self._columns(tt, tt, u)  # g = 1: the Brownian kernel is the mobility itself

    def _columns(self, tt, brown, slip_u):
        """The kernel (..., 3, sources) in the layout of :meth:`sources`: ``[tt (3), -kT brown (3; Boltzmann
        steric only), slip velocity (1; with slip)]``."""
        n_b = 0 if self.divergence_form else 3
        k = np.zeros(tt.shape[:-2] + (3, 3 + n_b + (1 if self.slip else 0)))
        k[..., :, 0:3] = tt
        if n_b:
            k[..., :, 3:6] = -self.kT * brown
        if self.slip:
            k[..., :, -1] = slip_u
        return k

    def _kernel(self, r):
        return self._kernel_g(r, self._gval(r))

    def _kernel_g(self, r, gval):
        """The kernel (..., 3, sources) for the pair correlation values ``gval`` (...) at the offsets r."""
        tt, brown, _, _, _ = _mobility_blocks(r, self.b, self.eta, gval, self.mu_t, self.mu_r, self.greens)
        u = None
        if self.slip:
            u, _ = _slip_velocity(r, self.p, self.slip, self.b, self.greens)
            if self.two_body is not None:  # plus the change of each sphere's own propulsion by its neighbour
                rs = np.where((np.linalg.norm(r, axis=-1) >= 2 * self.b)[..., None], r,
                              2 * self.b * np.array([1.0, 0, 0]))
                modes = SlipModes.uniaxial(self.p[None, :], **self.slip)
                du = sum(self.two_body.self_propulsion(_MODE[k], rs, modes.full(_MODE[k])[0])[0] for k in self.slip)
                u = u + np.where((np.linalg.norm(r, axis=-1) >= 2 * self.b)[..., None], du, 0.0)
            gslip = np.ones(r.shape[:-1]) if self.closure.overlaps else gval
            u = gslip[..., None] * u
        return self._columns(tt, brown, u)

    def _fourier(self, k):
        m = self.greens.rpy_fourier(k, self.b, self.eta)
        out = np.zeros(k.shape[:-1] + (3, 4), complex)
        out[..., :, 0:3] = m
        # Brownian part in Fourier: -kT M^(k) . (i k rho^), the gradient spectral
        out[..., :, 3] = -self.kT * np.einsum("...ab,...b->...a", m, 1j * k)
        if self.slip:  # the neighbours' slip acts on rho too
            out[..., :, 3] += slip_fourier(k, self.p, self.slip, self.b)
        return out

    def sources(self, rho, force=None):
        """Source fields: ``[f (3), grad rho (3), rho]`` (free space; grad rho only with Boltzmann steric, rho
        only with slip) or ``[f (3), rho]`` (periodic, spectral gradient)."""
        rho = np.asarray(rho, float)
        if rho.shape != self.shape:
            raise ValueError(f"rho must have the grid shape {self.shape}, got {rho.shape}")
        f = np.zeros((3,) + rho.shape) if force is None else np.asarray(force, float) * rho
        if self.periodic:
            return np.concatenate([f, rho[None]])
        parts = [f]
        if not self.divergence_form:
            parts.append(np.stack(_gradient(rho, self.spacing)))
        if self.slip:
            parts.append(rho[None])
        return np.concatenate(parts)

    def velocity(self, rho, force=None):
        """``U`` (3, nx, ny, nz) at cell centres for the number density rho (nx, ny, nz)."""
        if self.conv is None:
            return np.zeros((3,) + self.shape)
        src = self.sources(rho, force)
        u = self.conv(src)
        if self.images is not None:
            u = u + self.images(src)
        if self.self_conv is not None:  # M . (F - kT grad ln rho), M = [g dmu^TT_11] * rho (class docstring)
            m = self.self_conv(np.asarray(rho, float)[None]).reshape((3, 3) + self.shape)
            drive = np.zeros((3,) + self.shape) if force is None else np.array(np.broadcast_to(force, (3,) + self.shape))
            grad = np.stack(_gradient(np.asarray(rho, float), self.spacing))
            with np.errstate(divide="ignore", invalid="ignore"):
                drive -= self.kT * np.where(rho > 0, grad / np.where(rho > 0, rho, 1.0), 0.0)
            u = u + np.einsum("ab...,b...->a...", m, drive)
        return self.closure.pair_factor * u


def slip_fourier(k, p, slip, b):
    """Fourier transforms (..., 3) of the translational propulsion kernels of a neighbour with fixed orientation p
    (all modes), exact for r > 2b and regular inside: :func:`closures.periodic_slip.slip_fourier_3d`."""
    return slip_fourier_3d(k, p, slip, b)[0]
