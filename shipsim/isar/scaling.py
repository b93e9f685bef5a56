"""Cross-range scaling from the data: |Omega_eff| from the scatterers' chirp rates (Martorella 2008).

A scatterer at range offset y and cross-range x from the rotation centre, turning at Omega_eff (steady over the
window), has Doppler f_D = 2 Omega x / lambda and chirp rate df_D/dt = 2 Omega^2 y / lambda (docs of
:mod:`shipsim.isar.truth`); an angular acceleration adds 2 dOmega/dt x / lambda = (dOmega/dt / Omega) f_D. So the
chirp rates of the bright scatterers, fitted as mu = a + b y + c f_D (a: a residual quadratic phase common to all
after autofocus), give Omega = sqrt(lambda b / 2) and the cross-range axis x = f lambda / (2 Omega), without the
truth. Each chirp rate is measured on the scatterer's own slow-time signal: its Doppler cell band-passed out of
its range bin, then a weighted quadratic fit of the unwrapped phase.
"""

from __future__ import annotations

import math

import numpy as np

from .formation import range_doppler_image


def _weighted_lsq(A, b, w):
    """Coefficients [M] minimising sum w (A c - b)^2 for A [K, M], b [K], w [K] >= 0: the M x M normal equations
    summed out elementwise (the same operations whatever the BLAS threads), solved by numpy.linalg.solve."""
    m = A.shape[1]
    g = np.empty((m, m))
    r = np.empty(m)
    for i in range(m):
        r[i] = np.sum(w * A[:, i] * b)
        for j in range(m):
            g[i, j] = np.sum(w * A[:, i] * A[:, j])
    return np.linalg.solve(g, r)


def _peaks(power, num, guard):
    """Indices (doppler, range) of the ``num`` brightest local maxima of ``power`` [F, Nb], ``guard`` cells apart."""
    p = power.copy()
    out = []
    floor = p.max() * 1e-4
    for _ in range(num):
        k = int(np.argmax(p))
        f, r = np.unravel_index(k, p.shape)
        if p[f, r] <= floor:
            break
        out.append((int(f), int(r)))
        p[max(0, f - guard):f + guard + 1, max(0, r - 1):r + 2] = 0.0
    return out


def chirp_rates(data, prf, num_scatterers=20, band_bins=6, guard=4):
    """Chirp rates of the bright scatterers of one window: list of (doppler_bin_hz [Hz], range_bin index, chirp
    rate [Hz/s], weight). ``data`` [N, Nb] compensated echoes; ``prf`` [Hz]; the ``num_scatterers`` brightest
    peaks of the (rect, 4x zero-padded) image, each band-passed over +-``band_bins`` Doppler bins of the unpadded
    FFT about its peak."""
    a = np.asarray(data)
    n = a.shape[0]
    f_ax, img = range_doppler_image(a, prf, "hann", 4 * n)
    power = np.abs(img) ** 2
    t = (np.arange(n) - (n - 1) / 2) / prf
    out = []
    for fi, r in _peaks(power, int(num_scatterers), 4 * guard):
        f0 = f_ax[fi]
        s = a[:, r] * np.exp(-2j * math.pi * f0 * t)  # the scatterer at zero Doppler
        spec = np.fft.fft(s)
        q = np.fft.fftfreq(n, 1.0 / n)
        spec[np.abs(q) > band_bins] = 0.0
        g = np.fft.ifft(spec)
        w = np.abs(g) ** 2
        if w.sum() <= 0:
            continue
        ph = np.unwrap(np.angle(g))
        c2 = _weighted_lsq(np.stack([np.ones_like(t), t, t * t], axis=1), ph, w)[2]
        out.append((float(f0), int(r), float(c2 / math.pi), float(power[fi, r])))
    return out


def omega_from_chirp_rates(data, prf, ranges, wavelength, num_scatterers=20, band_bins=6):
    """|Omega_eff| [rad/s] from the data (module docstring): the weighted least-squares fit mu = a + b y + c f_D
    over the bright scatterers of ``data`` [N, Nb] (``ranges`` [m] [Nb] the bins' ranges, ``wavelength`` [m]).
    Returns (omega, details dict: slope b [Hz/s/m], the scatterers' (doppler, range, mu, weight)); omega is NaN
    when fewer than 4 scatterers are found or the slope is not positive."""
    rates = chirp_rates(data, prf, num_scatterers, band_bins)
    rng = np.asarray(ranges, float)
    if len(rates) < 4:
        return math.nan, {"slope": math.nan, "scatterers": rates}
    f = np.array([x[0] for x in rates])
    y = rng[[x[1] for x in rates]]
    mu = np.array([x[2] for x in rates])
    w = np.sqrt(np.array([x[3] for x in rates]))
    A = np.stack([np.ones_like(f), y - y.mean(), f], axis=1)
    coef = _weighted_lsq(A, mu, w * w)
    b = float(coef[1])
    return (math.sqrt(wavelength * b / 2) if b > 0 else math.nan), {"slope": b, "scatterers": rates}
