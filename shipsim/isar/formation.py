"""ISAR image formation from range-compressed, motion-compensated echoes of one window.

* :func:`range_doppler_image`: the range-Doppler image, a tapered FFT over slow time of every range bin; it
  assumes the effective rotation is steady over the window (each scatterer a tone).
* :func:`range_instantaneous_doppler`: range-instantaneous-Doppler (RID) frames, a short-time Fourier transform
  per range bin (Chen 1998): a sequence of images for windows where Omega_eff changes.
* :func:`spwvd_image`: the RID image at chosen instants by the smoothed pseudo Wigner-Ville distribution per range
  bin (lag window h, time smoothing g): sharper than the STFT for a chirping scatterer (its instantaneous
  frequency is exact for a linear chirp).

Data are [N, Nb] (slow time first, docs/conventions.md); Doppler axes [Hz] ascending from -PRF/2, positive =
closing. Images are complex [F, Nb] (Doppler first), scaled so that a unit-amplitude tone gives a peak of 1.
"""

from __future__ import annotations

import math

import numpy as np

#: slow-time tapers of the image formation (shipsim.radar.dsp.get_window names; symmetric)
IMAGE_WINDOWS = ("rect", "hann", "hamming", "blackman", "blackmanharris", "taylor")


def taper(name, n):
    """Symmetric slow-time taper ``name`` of :data:`IMAGE_WINDOWS`, length ``n`` [n]."""
    from ..radar.dsp import get_window

    if name not in IMAGE_WINDOWS:
        raise ValueError(f"window: unknown window {name!r}, expected one of {list(IMAGE_WINDOWS)}")
    return get_window(name, int(n), sym=True)


def doppler_axis(nfft, prf):
    """Doppler axis [Hz] [nfft] ascending (fftshifted) of an ``nfft``-point slow-time FFT at ``prf`` [Hz]."""
    return np.fft.fftshift(np.fft.fftfreq(int(nfft), 1.0 / prf))


def _check(data):
    a = np.asarray(data)
    if a.ndim != 2 or a.shape[0] < 2:
        raise ValueError(f"data: must be [pulses >= 2, range bins], got shape {a.shape}")
    return a


def range_doppler_image(data, prf, window="hann", nfft=None):
    """Range-Doppler image of one window: (doppler [Hz] [F], image complex [F, Nb]).

    ``data`` [N, Nb] compressed, compensated echoes; ``prf`` [Hz]; ``window`` slow-time taper
    (:data:`IMAGE_WINDOWS`); ``nfft`` FFT length >= N (zero padding; default N). A tone exp(j 2 pi f0 m / PRF) in
    a bin peaks at doppler f0 with amplitude 1 (the FFT is divided by the taper's sum)."""
    a = _check(data)
    n = a.shape[0]
    nfft = n if nfft is None else int(nfft)
    if nfft < n:
        raise ValueError(f"nfft: must be >= the window's {n} pulses, got {nfft}")
    w = taper(window, n)
    spec = np.fft.fft(a * (w / w.sum())[:, None], nfft, axis=0)
    return doppler_axis(nfft, prf), np.fft.fftshift(spec, axes=0)


def range_instantaneous_doppler(data, prf, length, hop, window="hann", nfft=None):
    """Range-instantaneous-Doppler frames by an STFT per range bin: (doppler [Hz] [F], centres [pulses] [T],
    frames complex [T, F, Nb]). ``length`` and ``hop`` [pulses]; each frame is :func:`range_doppler_image` of
    ``data[s:s + length]``, its centre pulse s + length // 2."""
    a = _check(data)
    length, hop = int(length), int(hop)
    if not (2 <= length <= a.shape[0]):
        raise ValueError(f"length: must be in [2, {a.shape[0]}] pulses, got {length}")
    if hop < 1:
        raise ValueError(f"hop: must be >= 1 pulse, got {hop}")
    starts = np.arange(0, a.shape[0] - length + 1, hop)
    frames = []
    f = None
    for s in starts:
        f, img = range_doppler_image(a[s:s + length], prf, window, nfft)
        frames.append(img)
    return f, starts + length // 2, np.stack(frames)


def spwvd_image(data, prf, centres, lag_length=None, smooth_length=None, window="hann", nfft=None):
    """Range-instantaneous-Doppler images by the smoothed pseudo Wigner-Ville distribution per range bin:
    (doppler [Hz] [F], power [T, F, Nb] real).

    SPWVD(n, f) = sum_m h(m) sum_k g(k) x2(n + k + m) conj(x2(n + k - m)) exp(-j 4 pi f m / PRF2) on the slow-time
    signal upsampled 2x (x2 at PRF2 = 2 PRF, polyphase FIR) so Doppler up to +-PRF/2 does not alias. ``centres``
    pulses [T] at which to form the images; ``lag_length`` odd lag-window length [pulses] (default N // 4 | 1),
    ``smooth_length`` odd time-smoothing length [pulses] (default N // 16 | 1); ``window`` their taper; ``nfft``
    Doppler bins (default 4 ``lag_length``). The power of a linear chirp peaks on its instantaneous frequency."""
    from scipy.signal import resample_poly

    a = _check(data)
    n = a.shape[0]
    lag = int(lag_length if lag_length is not None else (n // 4) | 1)
    sm = int(smooth_length if smooth_length is not None else (n // 16) | 1)
    if lag < 3 or lag % 2 == 0 or lag > n:
        raise ValueError(f"lag_length: must be odd, >= 3 and <= {n} pulses, got {lag}")
    if sm < 1 or sm % 2 == 0 or sm > n:
        raise ValueError(f"smooth_length: must be odd, >= 1 and <= {n} pulses, got {sm}")
    nf = int(nfft if nfft is not None else 4 * lag)
    x2 = resample_poly(a, 2, 1, axis=0)  # [2N, Nb] at 2 PRF
    n2 = x2.shape[0]
    hl = lag  # lags -hl..hl in samples of x2 (the lag window spans lag pulses of the record)
    gl = sm
    h = taper(window, 2 * hl + 1)
    g = taper(window, 2 * gl + 1) if gl > 0 else np.ones(1)
    g = g / g.sum()
    m = np.arange(-hl, hl + 1)
    k = np.arange(-gl, gl + 1)
    out = np.empty((len(centres), nf, a.shape[1]))
    for i, c in enumerate(centres):
        c2 = 2 * int(c)
        kern = np.zeros((nf, a.shape[1]), complex)
        for kk, gk in zip(k, g):
            i1, i2 = c2 + kk + m, c2 + kk - m
            ok = (i1 >= 0) & (i1 < n2) & (i2 >= 0) & (i2 < n2)
            prod = np.zeros((m.size, a.shape[1]), complex)
            prod[ok] = x2[i1[ok]] * np.conj(x2[i2[ok]])
            kern_m = gk * h[:, None] * prod  # lags -hl..hl
            # place lag m at FFT index m mod nf (x2 at 2 PRF: exp(-j 4 pi f m / (2 PRF)) = exp(-j 2 pi f m / PRF))
            np.add.at(kern, m % nf, kern_m)
        out[i] = np.real(np.fft.fftshift(np.fft.fft(kern, axis=0), axes=0))
    return doppler_axis(nf, prf), out


def cross_range_axis(doppler, omega_eff, wavelength):
    """Cross-range [m] of Doppler frequencies ``doppler`` [Hz]: x = f lambda / (2 |Omega_eff|), ``omega_eff``
    [rad/s] > 0, ``wavelength`` [m]."""
    if not omega_eff > 0:
        raise ValueError(f"omega_eff: must be > 0 rad/s to scale cross-range, got {omega_eff!r}")
    return np.asarray(doppler, float) * wavelength / (2 * omega_eff)
