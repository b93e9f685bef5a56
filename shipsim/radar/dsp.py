"""Windows and the short-time Fourier transform in plain numpy.

They reproduce the scipy.signal functions the processing used before (``get_window``, ``windows.taylor`` and
``ShortTimeFFT`` with ``fft_mode='centered'``, ``scale_to='magnitude'``, ``phase_shift=0``) to rounding
(tests/test_radar.py compares them with scipy.signal), without importing scipy.signal: that import alone took
about 0.8 s of a 4 s paper run, mostly for scipy.stats, which the run never uses (docs/benchmarks.md).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import short_repr

#: generalised cosine windows: w[k] = sum_j a_j cos(j x_k), x_k = linspace(-pi, pi, M) (scipy.signal.windows)
_COSINE = {"hann": (0.5, 0.5), "hamming": (0.54, 0.46), "blackman": (0.42, 0.50, 0.08),
           "blackmanharris": (0.35875, 0.48829, 0.14128, 0.01168)}
#: the names :func:`get_window` knows
WINDOW_NAMES = tuple(_COSINE) + ("boxcar", "rect", "gaussian", "taylor", "kaiser")


def _general_cosine(m, a):
    fac = np.linspace(-np.pi, np.pi, m)
    w = np.zeros(m)
    for k, ak in enumerate(a):
        w += ak * np.cos(k * fac)
    return w


def taylor(n, nbar=4, sll=30, norm=True, sym=True):
    """Taylor window of length ``n`` (Carrara, Goodman and Majewski, *Spotlight Synthetic Aperture Radar*, 1995,
    eq. 2.36, as scipy.signal.windows.taylor computes it): ``nbar`` nearly constant-level sidelobes next to the
    main lobe at ``sll`` [dB] below it; ``norm`` scales the centre to 1; ``sym`` False gives the periodic window."""
    if int(n) != n or n < 0:
        raise ValueError(f"n: window length must be a non-negative integer, got {short_repr(n)}")
    if n <= 1:
        return np.ones(int(n))
    m = int(n) + (0 if sym else 1)
    b = 10 ** (sll / 20)
    a = math.acosh(b) / math.pi
    s2 = nbar**2 / (a**2 + (nbar - 0.5) ** 2)
    ma = np.arange(1, nbar, dtype=float)
    fm = np.empty(nbar - 1)
    m2 = ma * ma
    for mi in range(nbar - 1):
        sign = 1.0 if mi % 2 == 0 else -1.0
        numer = sign * np.prod(1 - m2[mi] / s2 / (a**2 + (ma - 0.5) ** 2))
        denom = 2 * np.prod(1 - m2[mi] / m2[:mi]) * np.prod(1 - m2[mi] / m2[mi + 1:])
        fm[mi] = numer / denom

    def w_of(k):
        # sum over the nbar - 1 terms in a fixed order (not np.matmul: a BLAS gemv may split by thread count)
        acc = 0.0
        for mi in range(nbar - 1):
            acc = acc + fm[mi] * np.cos(2 * np.pi * ma[mi] * (k - m / 2.0 + 0.5) / m)
        return 1 + 2 * acc

    w = w_of(np.arange(m, dtype=float))
    if norm:
        w *= 1.0 / w_of((m - 1) / 2)
    return w if sym else w[:-1]


def get_window(name, n, sym=False, std=None, beta=None):
    """Window ``name`` of length ``n``: periodic (``sym`` False, for spectral analysis, scipy's ``fftbins=True``)
    or symmetric. Names: hann, hamming, blackman, blackmanharris (generalised cosine), boxcar / rect, gaussian
    (standard deviation ``std`` [samples]), taylor (nbar 5, 40 dB, not normalised: the range taper), kaiser
    (``beta``, :func:`numpy.kaiser`)."""
    if int(n) != n or n < 0:
        raise ValueError(f"n: window length must be a non-negative integer, got {short_repr(n)}")
    n = int(n)
    if name not in WINDOW_NAMES:
        raise ValueError(f"name: unknown window {short_repr(name)}, expected one of {list(WINDOW_NAMES)}")
    if name == "taylor":
        return taylor(n, nbar=5, sll=40, norm=False, sym=sym)
    if n <= 1:
        return np.ones(n)
    m = n if sym else n + 1
    if name in _COSINE:
        w = _general_cosine(m, _COSINE[name])
    elif name in ("boxcar", "rect"):
        w = np.ones(m)
    elif name == "gaussian":
        if std is None:
            raise ValueError("std: the gaussian window needs its standard deviation [samples]")
        k = np.arange(0, m, dtype=float) - (m - 1.0) / 2.0
        w = np.exp(-k**2 / (2 * std * std))
    else:  # kaiser
        if beta is None:
            raise ValueError("beta: the kaiser window needs its shape parameter")
        w = np.kaiser(m, beta)
    return w if sym else w[:-1]


def stft_frames(win, hop, n):
    """Slice indices [p0, p1) of the frames of an STFT with window ``win`` [L] and ``hop`` over ``n`` samples whose
    non-zero window samples all lie inside the record (frame p covers samples p hop - L//2 .. p hop - L//2 + L - 1),
    as scipy's ``ShortTimeFFT.lower_border_end[1]`` and ``upper_border_begin(n)[1]``."""
    win = np.asarray(win)
    m = win.size
    mid = m // 2
    if not n >= m - mid:
        raise ValueError(f"n: the record must have at least ceil(L / 2) = {m - mid} samples, got {n}")
    w2 = win.real**2 + win.imag**2
    # the same walks as scipy's: move the window right until it no longer sticks out to the left ...
    p0 = 0
    for q, k in enumerate(range(np.flatnonzero(w2)[0] - mid, hop + 1, hop)):
        if k + hop >= 0:
            p0 = q + 1
            break
    # ... and left from the end until it no longer sticks out to the right
    p1 = None
    for q in range(n // hop + 1, max((n - m) // hop - 1, -1), -1):
        k = q * hop + (m - mid)
        if k <= n or not np.any(w2[n - k:]):
            p1 = q + 1
            break
    return int(p0), int(p1)


def stft(x, win, hop, nfft, p0, p1, block=4096):
    """Centred, magnitude-scaled STFT of ``x`` [..., n] over its last axis for frames p0 <= p < p1 (see
    :func:`stft_frames`), shape [..., nfft, p1 - p0] (complex), Doppler ascending from -fs/2 (fftshifted); frame p
    is the FFT of x[p hop - L//2 + k] win[k] / sum(win), k = 0 .. L - 1 (zeros outside the record), zero-padded to
    ``nfft`` and rotated so that the frame's time p hop is sample 0 (no phase shift on the frame centre):
    scipy's ``ShortTimeFFT(win, hop, fs, fft_mode='centered', mfft=nfft, scale_to='magnitude').stft(x, p0, p1)``.
    Frames are transformed ``block`` at a time, so the working memory beyond the result stays bounded."""
    x = np.asarray(x)
    win = np.asarray(win, dtype=float)
    m = win.size
    mid = m // 2
    n = x.shape[-1]
    if nfft < m:
        raise ValueError(f"nfft: must be >= the window length {m}, got {nfft}")
    w = win * (1 / abs(sum(win.tolist())))
    nframes = p1 - p0
    out = np.empty(x.shape[:-1] + (nfft, nframes), dtype=complex)
    shift = mid % m
    for a in range(0, nframes, block):
        b = min(a + block, nframes)
        k0 = (p0 + a) * hop - mid
        k1 = (p0 + b - 1) * hop - mid + m
        i0, i1 = max(k0, 0), min(k1, n)
        xs = x[..., i0:i1]
        if k0 < 0 or k1 > n:
            xs = np.pad(xs, [(0, 0)] * (x.ndim - 1) + [(i0 - k0, k1 - i1)])
        seg = np.lib.stride_tricks.sliding_window_view(xs, m, axis=-1)[..., ::hop, :] * w  # [..., frames, L]
        if m < nfft:
            seg = np.concatenate([seg, np.zeros(seg.shape[:-1] + (nfft - m,), dtype=seg.dtype)], axis=-1)
        if shift:
            seg = np.roll(seg, -shift, axis=-1)
        spec = np.fft.fftshift(np.fft.fft(seg, axis=-1), axes=-1)
        out[..., a:b] = np.swapaxes(spec, -1, -2)
    return out
