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
        out = np.empty(x.shape)
        amp = np.abs(self.c)
        keep = amp > 0
        from ._elevation import elevation_kernel

        elevation_kernel(t, x - self.p0[0], y - self.p0[1], self.omega[keep], (self.k * self.kx)[keep],
                         (self.k * self.ky)[keep], amp[keep], np.angle(self.c[keep]), out)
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

