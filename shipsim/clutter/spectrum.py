"""Clutter Doppler spectrum tied to the run's own wave field.

Each clutter cell's return is two Bragg lines at +-f_B, f_B = sqrt(g cos(psi) / (pi lambda)) (first-order
Bragg scattering from gravity waves of length lambda / (2 cos psi); Wright 1968, Valenzuela 1978), carried by
the long waves of the run's sea (:class:`shipsim.motion.synthesis.MotionModel`, the same components that move the
ship):

* the cell's return is phase-modulated by the radial displacement of the sea surface averaged over the cell's
  footprint (linear deep-water particle motion, Gaussian beam weighting: each component damped by
  exp(-(k_x s_x)^2 / 2 - (k_y s_y)^2 / 2)), so its Doppler follows the orbital velocity of the local waves;
* a mean drift from the Stokes drift of the same waves, u_s = sum_n a_n^2 omega_n k_n (deep water, surface);
* each line has a Gaussian width from the short, unresolved waves, sigma_v (config), and from the orbital
  velocity of the resolved waves that varies inside the footprint (its variance minus the footprint-averaged).

The approaching (+) and receding (-) line powers follow the short waves' direction about the mean wave direction
(wind sea): w_+ = cos^2(d / 2), w_- = sin^2(d / 2), d the angle between the waves' travel and the direction
towards the radar, clipped to [0.05, 0.95]. The long-term spectrum of a cell then has the centroid
f_s + f_B (w_+ - w_-) and the variance sigma_line^2 + f_B^2 (1 - (w_+ - w_-)^2) + (2 / lambda)^2 var(u_r), u_r the
radial orbital velocity of the resolved waves (exact spectral moments of a phase-modulated Gaussian process).
Doppler is positive for a closing surface (docs/conventions.md).
"""

from __future__ import annotations

import math

import numpy as np

from ..constants import G


def bragg_frequency(wavelength, psi):
    """Bragg Doppler f_B = sqrt(g cos(psi) / (pi lambda)) [Hz]."""
    return np.sqrt(G * np.cos(psi) / (math.pi * wavelength))


def bragg_weights(delta):
    """(w_+, w_-) of the approaching and receding Bragg lines; ``delta`` [rad] the angle between the mean wave
    travel direction and the direction from the cell towards the radar."""
    wp = float(np.clip(math.cos(delta / 2) ** 2, 0.05, 0.95))
    return wp, 1.0 - wp


#: most pulses between the exact evaluations of the wave elevation at the points near the water line (a local
#: interpolant in time between them: :meth:`WaveField.elevation_near`), and its error bound as a fraction of the
#: water line's spread sigma_w (1e-3: the waterline factor Phi(h / sigma_w) is then within 4e-4 of its exact value,
#: -68 dB)
INTERP_MAX = 32
INTERP_TOL = 1.0e-3
#: the interpolant: the Lagrange polynomial through 6 consecutive knots around each interval (centred where the
#: block allows: nodes -2..3 about the interval [0, 1) of uniform knots, whose error is at most LAGRANGE_C h^6
#: max|f^(6)|, LAGRANGE_C = max_{s in [0, 1]} |prod_i (s - i)| / 6! at s = 1/2: (5/2 3/2 1/2)^2 / 720; one-sided at
#: the block's ends, where the bound is checked on the node polynomial itself: :func:`knot_stencils`)
LAGRANGE_C = (2.5 * 1.5 * 0.5) ** 2 / 720.0
#: the tolerance splits tried between the slow and the fast components (:func:`component_groups`)
GROUP_SPLITS = (0.1, 0.2, 0.3, 0.5, 0.7, 0.9)


def knot_spacing(bound6, tol, dt, hmax=INTERP_MAX):
    """The largest knot spacing [pulses], 1 to ``hmax``, whose interior error bound LAGRANGE_C (h dt)^6 ``bound6``
    is within ``tol``; ``bound6`` [m/s^6] bounds |d^6 zeta / dt^6|, ``dt`` [s] the pulse spacing. Broadcasts."""
    b = np.asarray(bound6, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        h = np.floor((tol / (LAGRANGE_C * b)) ** (1 / 6) / dt)
    return np.where(b > 0, np.clip(np.nan_to_num(h, nan=1.0, posinf=hmax), 1, hmax), hmax).astype(int)


def component_groups(bound6, tol, dt, hmax=INTERP_MAX):
    """The components split for interpolation: a list of (indices [K] ascending, knot spacing [pulses], tolerance
    [m]) whose tolerances sum to ``tol``. ``bound6`` [N] [m/s^6]: each component's bound of its sixth time
    derivative (|c_n| :func:`sixth_derivative_bound`). One group, or the slow components (smallest bounds) on
    widely spaced knots and the fast ones on close knots, whichever evaluates fewest cosines (knots x
    components; the split and the share of ``tol`` searched over :data:`GROUP_SPLITS`). In a seaway the short
    waves, a small part of the elevation, set the spacing for all: apart, the long waves need about 5x fewer
    knots."""
    b = np.asarray(bound6, float)
    n = b.size
    total = float(np.sum(b))
    h1 = int(knot_spacing(total, tol, dt, hmax))
    best = (n / h1, [(np.arange(n), h1, tol)])
    if n < 2:
        return best[1]
    order = np.argsort(b, kind="stable")
    cum = np.cumsum(b[order])[:-1]  # the slow group's sum for cuts 1 .. n - 1
    cut = np.arange(1, n)
    for f in GROUP_SPLITS:
        hs = knot_spacing(cum, f * tol, dt, hmax)
        hf = knot_spacing(np.maximum(total - cum, 0.0), (1 - f) * tol, dt, hmax)
        cost = cut / hs + (n - cut) / hf
        i = int(np.argmin(cost))
        if cost[i] < best[0]:
            c = int(cut[i])
            best = (float(cost[i]), [(np.sort(order[:c]), int(hs[i]), f * tol), (np.sort(order[c:]), int(hf[i]),
                                                                                  (1 - f) * tol)])
    return best[1]


def knot_stencils(npul, h, scale, tol):
    """The interpolant over pulses 0 .. ``npul`` - 1: (knots [K] pulse indices, start [P] the first of each pulse's
    6 knots, weights [P, 6]), or None when it would not remove work (fewer than 6 knots, or a knot at every
    pulse). Knots every ``h`` pulses and at the last pulse; each pulse's 6 consecutive knots centred on its
    interval, one-sided near the ends; the Lagrange weights of the actual nodes. The error at pulse p is at most
    ``scale`` |prod_i (p - x_i)| (``scale`` = max|f^(6)| dt^6 / 6! [m per pulse^6]); wherever that exceeds
    ``tol`` [m] (the one-sided ends, a short last interval) a knot is added mid-interval and the stencils
    rebuilt, so the bound holds at every pulse. A knot keeps its group's exact value (weight 1 on itself, 0
    elsewhere); the groups' sums added, the elevation there is the exact one to rounding."""
    knots = np.arange(0, npul, max(1, int(h)))
    if knots[-1] != npul - 1:
        knots = np.append(knots, npul - 1)
    p = np.arange(npul, dtype=float)
    while True:
        nk = knots.size
        if nk < 6 or nk >= npul:
            return None
        j = np.clip(np.searchsorted(knots, p, side="right") - 1, 0, nk - 2)  # each pulse's interval
        start = np.clip(j - 2, 0, nk - 6)
        nodes = knots[start[:, None] + np.arange(6)].astype(float)  # [P, 6]
        d = p[:, None] - nodes
        bad = np.abs(np.prod(d, axis=1)) * scale > tol
        if not bad.any():
            break
        iv = np.unique(j[bad])
        mid = (knots[iv] + knots[iv + 1]) // 2
        knots = np.union1d(knots, mid[mid > knots[iv]])  # an interval of one pulse has no error: never bad
    w = np.ones((npul, 6))
    for i in range(6):
        for k in range(6):
            if k != i:
                w[:, i] *= d[:, k] / (nodes[:, i] - nodes[:, k])
    return knots, start, w


def sixth_derivative_bound(rate, curvature, motion_frequency=0.0):
    """Bound [1/s^6] of |d^6/dt^6 cos(theta(t))| when |theta'| <= ``rate`` [rad/s] and |theta^(m)| <= ``curvature``
    w^(m-2) for m = 2..6, w = ``motion_frequency`` [rad/s] (Faa di Bruno: the complete Bell polynomial
    B_6(x_1, ..., x_6) of those bounds). For a component of the sea at a point of the ship, theta' = omega -
    k . v and theta^(m) = -k . r^(m): ``curvature`` is k |a| and w bounds how fast the point's acceleration turns
    (|jerk| / |a|, the ship's motion frequencies)."""
    x1 = np.asarray(rate, float)
    q = np.asarray(curvature, float)
    w = float(motion_frequency)
    x2, x3, x4, x5, x6 = q, q * w, q * w**2, q * w**3, q * w**4
    return (x1**6 + 15 * x1**4 * x2 + 20 * x1**3 * x3 + 45 * x1**2 * x2**2 + 15 * x1**2 * x4 + 60 * x1 * x2 * x3
            + 15 * x2**3 + 6 * x1 * x5 + 15 * x2 * x4 + 10 * x3**2 + x6)


def velocity_spread_numpy(vel):
    """(numpy twin of :func:`shipsim.clutter._elevation.velocity_spread`, which tests it) (vbx, vby, dv [M],
    vz [M]) [m/s] of velocities ``vel`` [P, M, 3] [m/s]."""
    vel = np.asarray(vel, float)
    vbar = vel[..., :2].reshape(-1, 2).mean(axis=0)
    dv = np.max(np.hypot(vel[..., 0] - vbar[0], vel[..., 1] - vbar[1]), axis=0)
    return float(vbar[0]), float(vbar[1]), dv, np.max(np.abs(vel[..., 2]), axis=0)


def acceleration_bounds_numpy(vel, sel, dt):
    """(numpy twin of :func:`shipsim.clutter._elevation.acceleration_bounds`, which tests it) (acc [m/s^2],
    jerk [m/s^3])."""
    vel = np.asarray(vel, float)
    a_h = (vel[1:, sel, :2] - vel[:-1, sel, :2]) / dt
    acc = float(np.max(np.hypot(a_h[..., 0], a_h[..., 1]))) if a_h.size else 0.0
    j_h = (a_h[1:] - a_h[:-1]) / dt
    jerk = float(np.max(np.hypot(j_h[..., 0], j_h[..., 1]))) if j_h.size else 0.0
    return acc, jerk


class WaveField:
    """The run's long waves at earth points: components of a MotionModel (``omega`` [rad/s], ``chi`` [rad],
    ``wave_coef`` complex amplitudes [m] with their phase at the ship's reference point ``p0`` [m] at t = 0),
    travelling towards beta_w = course + pi - chi (docs/conventions.md)."""

    def __init__(self, omega, chi, wave_coef, course, p0):
        self.omega = np.asarray(omega, float)
        self.k = self.omega**2 / G
        beta = course + math.pi - np.asarray(chi, float)
        self.kx, self.ky = np.cos(beta), np.sin(beta)  # unit wave vectors
        self.c = np.asarray(wave_coef, complex)
        self.p0 = np.asarray(p0, float)
        a2 = np.abs(self.c) ** 2
        self.mean_direction = float(np.angle(np.sum(a2 * np.exp(1j * beta)))) if a2.sum() > 0 else 0.0
        self.stokes = np.array([np.sum(a2 * self.omega * self.k * self.kx), np.sum(a2 * self.omega * self.k * self.ky)])

    @property
    def rms_elevation(self):
        """Standard deviation of the elevation [m]: sqrt(sum |c_n|^2 / 2) (0 for a still sea)."""
        return float(np.sqrt(np.sum(np.abs(self.c) ** 2) / 2))

    def elevation(self, t, x, y):
        """Wave elevation [m] [P, M] at earth points (``x``, ``y``) [m] [P, M] at times ``t`` [s] [P]:
        zeta = Re sum_n c_n exp(j (omega_n t - k_n . (r - p0))) (docs/conventions.md), one point per (pulse, point),
        each a sum over the components in their order (the same bits whatever the thread count)."""
        t = np.ascontiguousarray(t, float)
        x = np.ascontiguousarray(x, float)
        y = np.ascontiguousarray(y, float)
        if x.shape != y.shape or x.ndim != 2 or x.shape[0] != t.size:
            raise ValueError(f"elevation: x and y must be [P, M] with P = len(t); got {x.shape}, {y.shape}, {t.shape}")
        return self._sum(t, x, y, None)

    def _sum(self, t, x, y, comps):
        """:meth:`elevation` over the components ``comps`` (indices ascending; None: all) only."""
        t = np.ascontiguousarray(t, float)
        x = np.ascontiguousarray(x, float)
        y = np.ascontiguousarray(y, float)
        out = np.empty(x.shape)
        amp = np.abs(self.c)
        keep = amp > 0
        if comps is not None:
            sub = np.zeros(amp.size, bool)
            sub[comps] = True
            keep &= sub
        from .. import _trig

        xr, yr = x - self.p0[0], y - self.p0[1]
        omega, kx, ky = self.omega[keep], (self.k * self.kx)[keep], (self.k * self.ky)[keep]
        phase = np.angle(self.c[keep])
        kernel = _trig.elevation_kernel  # its vectorized cosine holds to |phase| <= PHASE_MAX
        if x.size and omega.size:
            reach = (np.max(np.abs(omega)) * np.max(np.abs(t)) + np.max(np.abs(kx)) * np.max(np.abs(xr))
                     + np.max(np.abs(ky)) * np.max(np.abs(yr)) + math.pi)
            if not reach <= _trig.PHASE_MAX:  # NaN too
                kernel = _trig.elevation_kernel_libm
        kernel(t, xr, yr, omega, kx, ky, amp[keep], phase, out)
        return out

    def elevation_near(self, t, positions, velocities, sigma, margin=9.0, stride=32, interp=None):
        """:meth:`elevation` at the points that can come near the water line, ``-inf`` at those that cannot: [m]
        [P, M] for earth ``positions`` [m] and ``velocities`` [m/s] [P, M, 3] at times ``t`` [s] [P]. A column
        is either all ``-inf`` or all finite.

        **Rates.** At a point moving at v, component n's phase changes at omega_n - k_n (e_n . v) (e_n its unit
        travel direction): with v = v_bar + dv (v_bar the block's mean horizontal velocity, the ship's way), at
        most Omega_n = |omega_n - k_n (e_n . v_bar)| + k_n |dv| (the encounter frequency of the component, plus
        the point's own motion); its higher derivatives are -k_n (e_n . r^(m)), bounded by k_n |a| w^(m-2) (a the
        points' largest horizontal acceleration, w = |jerk| / |a| how fast it turns: both from the velocities'
        differences between pulses).

        **Screen.** The elevation is first evaluated every ``stride`` pulses (and at the last). Between two of
        those samples a point's height above the surface, h = z - zeta, changes at most at the rate |v_z| +
        sum_n |c_n| Omega_n (the point's largest |v_z| and |dv| of the block), so a point whose sampled h less
        that change exceeds ``margin`` ``sigma`` on every sample stays that far above the water on every pulse:
        its :func:`shipsim.backends.base.waterline_factor` is exactly 1 (Phi(9) rounds to 1 in float64), and its
        elevation is not computed (``-inf``, whose factor is the same exact 1).

        **The others** are evaluated exactly at knots and interpolated between by the Lagrange polynomial through
        6 consecutive knots around each pulse (:func:`knot_stencils`: centred in the block, one-sided near its
        ends; every knot is one of the block's pulses, on the points' real paths). Each component's sixth time
        derivative is bounded by |c_n| :func:`sixth_derivative_bound` (Omega_n, k_n |a|, w); the components are
        split (:func:`component_groups`) into slow ones on widely spaced knots and fast ones (the short waves, a
        small part of the elevation) on close knots, each group with its share of the error budget
        :data:`INTERP_TOL` ``sigma``, and each group's bound is checked on its stencils' node polynomial at every
        pulse (knots added where it would not hold), so the interpolated elevation is within that budget of the
        exact sum (tested against it, an accelerating point included). ``interp`` = 1 or unevenly spaced times:
        every pulse exactly; another ``interp``: one group on knots every ``interp`` pulses (refined where the
        bound needs). In a seaway most of a ship stands metres above the water and the surface varies slowly at
        the ship: this removes most of the work (one cosine per point, pulse and component)."""
        t = np.ascontiguousarray(t, float)
        pos = np.asarray(positions, float)
        vel = np.asarray(velocities, float)
        npul, m = pos.shape[:2]
        out = np.full((npul, m), -np.inf)
        if npul == 0 or m == 0:
            return out
        from . import _elevation

        vel = np.ascontiguousarray(vel)
        amp = np.abs(self.c)
        # the block's mean horizontal velocity (the ship's way), each point's largest horizontal speed about it
        # and its largest |v_z| [m/s]
        vbx, vby, dv, vz = _elevation.velocity_spread(vel)
        enc = np.abs(self.omega - (self.k * self.kx * vbx + self.k * self.ky * vby))  # [N] |encounter freq.| [rad/s]
        idx = np.unique(np.concatenate([np.arange(0, npul, stride), [npul - 1]]))
        coarse = self.elevation(t[idx], pos[idx, :, 0], pos[idx, :, 1])
        gap = float(np.max(np.diff(t[idx]))) / 2 if idx.size > 1 else 0.0  # farthest pulse from a sample [s]
        rate = vz + float(np.sum(amp * enc)) + float(np.sum(amp * self.k)) * dv
        near = np.min(pos[idx, :, 2] - coarse, axis=0) - rate * gap <= margin * sigma
        if not near.any():
            return out
        sel = np.flatnonzero(near)
        dt = float(t[1] - t[0]) if npul > 1 else 1.0
        # evenly spaced (to rounding of the times themselves: they may be large)
        even = npul > 1 and dt > 0 and bool(np.all(np.abs(np.diff(t) - dt) <= 1e-6 * dt))
        if not even or interp == 1:
            out[:, sel] = self.elevation(t, pos[:, sel, 0], pos[:, sel, 1])
            return out
        # the points' largest horizontal acceleration [m/s^2] and jerk [m/s^3], from the velocities' differences
        acc, jerk = _elevation.acceleration_bounds(vel, sel, dt)
        w_m = jerk / acc if acc > 0 else 0.0  # how fast the acceleration turns [rad/s]
        b6 = amp * sixth_derivative_bound(enc + self.k * float(np.max(dv[sel])), self.k * acc, w_m)  # [N]
        tol = INTERP_TOL * sigma
        groups = component_groups(b6, tol, dt) if interp is None else [(np.arange(amp.size), int(interp), tol)]
        xs, ys = pos[:, sel, 0], pos[:, sel, 1]
        val = np.zeros((npul, sel.size))
        for comps, h, tol_g in groups:  # slow then fast: a fixed order
            st = knot_stencils(npul, h, float(np.sum(b6[comps])) * dt**6 / 720.0, tol_g)
            if st is None:  # as many knots as pulses: exact
                val += self._sum(t, xs, ys, comps)
                continue
            knots, start, w = st
            exact = self._sum(t[knots], xs[knots], ys[knots], comps)  # [K, S]
            part = w[:, 0, None] * exact[start]
            for i in range(1, 6):  # a fixed order of the six terms
                part = part + w[:, i, None] * exact[start + i]
            val += part
        out[:, sel] = val
        return out

    def radial_weights(self, psi):
        """Radial velocity amplitude factor per component for a look along +x at grazing ``psi``: [N]."""
        return np.sqrt((math.cos(psi) * self.kx) ** 2 + math.sin(psi) ** 2)

    def velocity_variance(self, psi, sx=0.0, sy=0.0):
        """(total, footprint-averaged) variance of the radial orbital velocity [m^2/s^2] for a look along +x at
        grazing ``psi``; ``sx``, ``sy`` the footprint standard deviations [m] in range and cross-range."""
        v = np.abs(self.c) ** 2 * self.omega**2 * self.radial_weights(psi) ** 2 / 2
        d2 = np.exp(-(self.k * self.kx * sx) ** 2 - (self.k * self.ky * sy) ** 2)
        return float(np.sum(v)), float(np.sum(v * d2))

    def radial_displacement(self, t, x, psi, sx, sy):
        """Footprint-averaged radial displacement [m] [len(t), len(x)] of the sea surface at earth points
        (x, 0, 0) [m] seen from a radar on the x axis at grazing angles ``psi`` [rad] [len(x)]; ``sx`` [m],
        ``sy`` [m] [len(x)] footprint standard deviations (range, cross-range)."""
        t = np.asarray(t, float)
        x = np.asarray(x, float)
        kx, ky = self.k * self.kx, self.k * self.ky  # [N]
        damp = np.exp(-0.5 * (kx[:, None] * np.asarray(sx)[None, :]) ** 2
                      - 0.5 * (ky[:, None] * np.asarray(sy)[None, :]) ** 2)  # [N, X]
        ph = np.exp(-1j * (kx[:, None] * (x[None, :] - self.p0[0]) - ky[:, None] * self.p0[1]))
        base = self.c[:, None] * damp * ph  # [N, X]
        e = np.exp(1j * np.outer(t, self.omega))  # [T, N]
        from ..motion._kernels import real_matmul  # Re(e @ .) in a fixed order: no BLAS, thread-count independent

        hor = real_matmul(e, base * (-1j * self.kx)[:, None])
        ver = real_matmul(e, base)
        return np.cos(psi)[None, :] * hor - np.sin(psi)[None, :] * ver

