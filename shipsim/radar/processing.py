"""Slow-time processing: motion compensation, range-time intensity, range-Doppler map, micro-Doppler spectrogram.

Axes (docs/conventions.md): data [num_pulses, num_range_bins]; spectrograms [num_doppler_bins, num_frames] with the
Doppler axis ascending from -PRF/2, positive = closing; times of frames at their window centres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .dsp import get_window, stft, stft_frames


def to_db(p, floor=1e-30):
    """10 log10(max(p, floor)) of a power."""
    return 10.0 * np.log10(np.maximum(p, floor))


def motion_compensate(data, ref_length, wavelength):
    """Remove the bulk phase history: data * exp(+j 2 pi L_ref / lambda), L_ref [m] two-way length of the mean-track
    reference point per pulse, shape [P]. ``data`` [P, ...]."""
    cyc = np.asarray(ref_length, dtype=float) / wavelength
    cyc = cyc - np.floor(cyc)
    ph = np.exp(2j * math.pi * cyc)
    return data * ph.reshape((-1,) + (1,) * (np.ndim(data) - 1))


def slow_time_signal(data, range_bins="sum"):
    """Slow-time signal [P] from compressed data [P, Nb]: coherent sum over bins ('sum') or one bin (int)."""
    if isinstance(range_bins, str):
        return data.sum(axis=1)
    return data[:, int(range_bins)]


@dataclass
class Spectrogram:
    """Micro-Doppler spectrogram. ``doppler`` [Hz] shape [F] ascending; ``t`` [s] shape [T] (frame centres);
    ``power`` shape [F, T] (linear, |STFT|^2); ``resolution`` Doppler bin width [Hz]; ``window`` the taper of
    each frame [-] shape [L] (None if unknown), needed by :func:`spectrogram_spread`."""

    doppler: np.ndarray
    t: np.ndarray
    power: np.ndarray
    resolution: float
    window: np.ndarray | None = None

    def ridge(self):
        """Doppler of the strongest bin per frame [Hz] shape [T]."""
        return self.doppler[np.argmax(self.power, axis=0)]

    def extent(self, below_peak_db=20.0):
        """Per frame, the Doppler span [Hz] of bins within ``below_peak_db`` of that frame's peak, shape [T]
        ((hi - lo + 1) bins). It includes the window's own main lobe, so it cannot go below the main-lobe width
        and, for a frame dominated by one strong line, measures little else; for the micro-Doppler spread of the
        record use :func:`spectrogram_spread`."""
        thr = self.power.max(axis=0) * 10 ** (-below_peak_db / 10)
        on = self.power >= thr[None, :]
        lo = np.argmax(on, axis=0)
        hi = on.shape[0] - 1 - np.argmax(on[::-1], axis=0)
        return (hi - lo + 1) * self.resolution


def spectrogram_axes(n_rec, prf, window="hann", length=128, hop=8, nfft=256, t0=0.0):
    """The axes :func:`spectrogram` gives a record of ``n_rec`` pulses at ``prf`` [Hz], without computing it:
    (doppler [Hz] [F] ascending, frame-centre times [s] [T]). Frames lie fully inside the record; a record too
    short for one full window gives one frame, the zero-padded spectrum of the whole record."""
    nfft = nfft or length
    win, k0, k1 = _frame_span(n_rec, window, length, hop)
    if win is None:
        nf = max(nfft, n_rec)
        return np.fft.fftshift(np.fft.fftfreq(nf, 1.0 / prf)), np.array([t0 + 0.5 * (n_rec - 1) / prf])
    return np.fft.fftshift(np.fft.fftfreq(nfft, 1.0 / prf)), np.arange(k0, k1) * ((1.0 / prf) * hop) + t0


def _frame_span(n_rec, window, length, hop):
    """(window taper [length], first frame, end frame) of a record, or (None, None, None) when no full window
    fits."""
    if n_rec >= 4 and length <= n_rec:
        win = get_window(window, length, std=length / 6 if window == "gaussian" else None)
        k0, k1 = stft_frames(win, hop, n_rec)
        if k1 > k0:
            return win, k0, k1
    return None, None, None


def spectrogram(x, prf, window="hann", length=128, hop=8, nfft=256, t0=0.0, incoherent=None):
    """STFT micro-Doppler spectrogram of the slow-time signal ``x`` [P] (centred FFT, magnitude scaling: :func:`shipsim.radar.dsp.stft`).

    ``incoherent``: optional data [P, Nb]; the spectrogram is then the sum of the per-bin spectrograms.
    Frames are kept only where the window lies fully inside the record. Returns :class:`Spectrogram`.
    """
    nfft = nfft or length
    n_rec = len(x) if incoherent is None else incoherent.shape[0]
    win, k0, k1 = _frame_span(n_rec, window, length, hop)
    if win is None:
        # too short for a full window to slide: one frame, the (zero-padded) spectrum of the whole record
        data = np.asarray(x)[:, None] if incoherent is None else np.asarray(incoherent)
        spec = np.fft.fftshift(np.fft.fft(data, max(nfft, n_rec), axis=0), axes=0)
        p = np.sum(np.abs(spec) ** 2, axis=1)[:, None]
        nf = spec.shape[0]
        f = np.fft.fftshift(np.fft.fftfreq(nf, 1.0 / prf))
        return Spectrogram(f, np.array([t0 + 0.5 * (n_rec - 1) / prf]), p, prf / nf, np.ones(n_rec))
    if incoherent is None:
        s = stft(np.asarray(x), win, hop, nfft, k0, k1)
        p = np.abs(s) ** 2
    else:
        s = stft(np.asarray(incoherent).T, win, hop, nfft, k0, k1)
        p = np.sum(np.abs(s) ** 2, axis=0)
    f = np.fft.fftshift(np.fft.fftfreq(nfft, 1.0 / prf))
    t = np.arange(k0, k1) * ((1.0 / prf) * hop) + t0
    return Spectrogram(f, t, p, prf / nfft, win)


def range_doppler(data, prf, window="hann"):
    """Range-Doppler map of a coherent interval: FFT over slow time of ``data`` [P, Nb] with a taper.
    Returns (doppler [Hz] shape [P] ascending, power [P, Nb])."""
    n = data.shape[0]
    w = get_window(window, n)[:, None]
    spec = np.fft.fftshift(np.fft.fft(data * w, axis=0), axes=0)
    f = np.fft.fftshift(np.fft.fftfreq(n, 1.0 / prf))
    return f, np.abs(spec) ** 2


def doppler_metrics(f_analytic, weights=None):
    """Micro-Doppler measures of analytic per-scatterer Doppler ``f_analytic`` [Hz] shape [P, N].

    Returns dict: ``extent_hz`` (max - min over scatterers and time), ``rms_hz`` (RCS-weighted standard deviation
    about the mean over scatterers and time), ``max_abs_hz``."""
    f = np.asarray(f_analytic)
    w = np.ones(f.shape[1]) if weights is None else np.asarray(weights, dtype=float)
    ww = np.broadcast_to(w[None, :], f.shape)
    finite = np.isfinite(f) & (ww > 0)
    if not finite.any():
        return {"extent_hz": 0.0, "rms_hz": 0.0, "max_abs_hz": 0.0}
    fv, wv = f[finite], ww[finite]
    mean = np.sum(fv * wv) / np.sum(wv)
    return {"extent_hz": float(fv.max() - fv.min()),
            "rms_hz": float(math.sqrt(np.sum(wv * (fv - mean) ** 2) / np.sum(wv))),
            "max_abs_hz": float(np.abs(fv).max())}


class DopplerStats:
    """:func:`doppler_metrics` accumulated block by block (a long record need not be held): ``update(f, weights)``
    with ``f`` [b, N] [Hz] (NaN where not visible), then ``result()``. The weighted mean and spread combine blocks by
    Chan's pairwise update, so the result equals the one-pass value to rounding."""

    def __init__(self):
        self.w = self.mean = self.m2 = 0.0
        self.lo, self.hi, self.amax = math.inf, -math.inf, 0.0

    def update(self, f_analytic, weights=None):
        f = np.asarray(f_analytic)
        w = np.ones(f.shape[1]) if weights is None else np.asarray(weights, dtype=float)
        ww = np.broadcast_to(w[None, :], f.shape)
        finite = np.isfinite(f) & (ww > 0)
        if not finite.any():
            return self
        fv, wv = f[finite], ww[finite]
        wb = float(np.sum(wv))
        mb = float(np.sum(fv * wv) / wb)
        m2b = float(np.sum(wv * (fv - mb) ** 2))
        tot = self.w + wb
        d = mb - self.mean
        self.m2 += m2b + d * d * self.w * wb / tot
        self.mean += d * wb / tot
        self.w = tot
        self.lo, self.hi = min(self.lo, float(fv.min())), max(self.hi, float(fv.max()))
        self.amax = max(self.amax, float(np.abs(fv).max()))
        return self

    def result(self):
        """The dict of :func:`doppler_metrics`."""
        if self.w == 0:
            return {"extent_hz": 0.0, "rms_hz": 0.0, "max_abs_hz": 0.0}
        return {"extent_hz": self.hi - self.lo, "rms_hz": math.sqrt(max(self.m2, 0.0) / self.w),
                "max_abs_hz": self.amax}


def _crossings(p, thr_db, step):
    """Outermost crossings of ``thr_db`` [dB] by the power ``p`` [dB] shape [F] sampled every ``step``, as
    (left, right) in units of ``step`` from sample 0; interpolated linearly in dB between neighbouring samples
    (the end samples when the power is above the threshold up to the edge)."""
    on = np.nonzero(p >= thr_db)[0]
    lo, hi = int(on[0]), int(on[-1])
    left = float(lo)
    if lo > 0:
        left -= (p[lo] - thr_db) / (p[lo] - p[lo - 1])
    right = float(hi)
    if hi < p.size - 1:
        right += (p[hi] - thr_db) / (p[hi] - p[hi + 1])
    return left * step, right * step


def _window_db(window, fs, pad=64):
    """Normalised power spectrum of ``window`` [dB] (peak 0), fftshifted, and its frequency step [Hz]."""
    w = np.asarray(window, dtype=float)
    n = max(pad * w.size, 4096)
    spec = np.fft.fftshift(np.abs(np.fft.fft(w, n)) ** 2)
    return to_db(spec / spec.max()), fs / n


def window_span(window, below_peak_db, fs, pad=64):
    """Doppler span [Hz] that a pure tone occupies through ``window`` [-] shape [L] at ``below_peak_db`` [dB]
    below its peak, for slow-time sampling rate ``fs`` [Hz]: the distance between the outermost frequencies where
    |W(f)|^2 >= max |W|^2 10^(-below_peak_db / 10) (the main lobe's width at that level, plus any sidelobes that
    rise above it), from a ``pad`` times zero-padded FFT with interpolated crossings."""
    d = float(below_peak_db)
    if not (math.isfinite(d) and d > 0):
        raise ValueError(f"below_peak_db: must be a finite number > 0 [dB], got {below_peak_db!r}")
    if not (math.isfinite(float(fs)) and fs > 0):
        raise ValueError(f"fs: must be a finite number > 0 [Hz], got {fs!r}")
    if np.ndim(window) != 1 or np.size(window) < 1 or not np.all(np.isfinite(window)) or not np.any(window):
        raise ValueError("window: must be a non-zero, finite 1-D array of taper values")
    db, step = _window_db(window, fs, pad)
    left, right = _crossings(db, -float(below_peak_db), step)
    return right - left


def spectrogram_spread(sg, below_peak_db=20.0, window=None):
    """Micro-Doppler spread of the whole record [Hz]: the Doppler span of the content within ``below_peak_db``
    of the strongest line, less the spectral width that the frame window itself adds.

    Definition. Take the max-hold profile over frames, S(f) = max_t P(f, t) of the spectrogram's power [F, T],
    in dB relative to its global peak. Let f_lo and f_hi [Hz] be the outermost frequencies where S is within
    d = ``below_peak_db`` of the peak (crossings of -d dB, interpolated linearly in dB between bins). Each edge
    lies on the skirt of a window lobe; the centre of that lobe is half the lobe's width *at the edge's depth*
    inside it. The lobe's level S_peak [dB] is that of the first local maximum of S met walking inward from the
    outermost bin above the threshold, at most W_d / 2 + one bin away (W_d: the window's span at -d dB,
    :func:`window_span`), so its headroom above the threshold is h = d + S_peak (h = d for the strongest line).
    The spread is

        max(0, (f_hi - W_h_hi / 2) - (f_lo + W_h_lo / 2)),

    W_h = :func:`window_span` of the frame window at h dB. A pure tone gives ~0; two lines give their
    separation; a return whose Doppler sweeps over [f_1, f_2] gives f_2 - f_1 whatever its level relative to the
    peak, as long as it comes within d of it (a point rotating on a radius r at rate Omega, f(t) =
    A sin(Omega t) with A = 2 r Omega / lambda, gives 2A). Accuracy is about one Doppler bin (``sg.resolution``);
    a few bins where the Doppler changes much within one frame or lines lie within a main lobe of each other.

    Content more than d below the peak is not counted; noise or clutter whose max-hold comes within d of the
    peak widens the spread (up to the whole band). Keep d below the window's sidelobe suppression (hann 31 dB,
    hamming 43 dB): with a rect window (13 dB) the sidelobes of a strong line count as content for d > 13 dB.

    ``sg``: :class:`Spectrogram`; ``window`` [-] shape [L]: the frame taper, default ``sg.window``.
    """
    d = float(below_peak_db)
    if not (math.isfinite(d) and d > 0):
        raise ValueError(f"below_peak_db: must be a finite number > 0 [dB], got {below_peak_db!r}")
    window = sg.window if window is None else window
    if window is None:
        raise ValueError("window: the spectrogram has no window recorded; give the frame taper")
    s = np.max(np.asarray(sg.power, dtype=float), axis=1)
    if not np.any(s > 0):
        return 0.0
    df = sg.resolution
    s_db = to_db(s / s.max())
    left, right = _crossings(s_db, -d, df)  # [Hz] from the first bin
    wdb, wstep = _window_db(window, df * s.size)  # the STFT's sampling rate: nfft bins of prf / nfft
    reach = int(math.floor((np.diff(_crossings(wdb, -d, wstep))[0] / 2 + df) / df))  # [bins]
    on = np.nonzero(s_db >= -d)[0]

    def half_width(k, step):
        """Half the window's span at the headroom of the first local maximum met walking inward from bin k."""
        k0 = k
        while 0 <= k + step < s.size and abs(k + step - k0) <= reach and s_db[k + step] >= s_db[k]:
            k += step
        h = min(d, d + float(s_db[k]))
        return 0.5 * np.diff(_crossings(wdb, -h, wstep))[0]

    lo_edge = left + half_width(int(on[0]), +1)
    hi_edge = right - half_width(int(on[-1]), -1)
    return max(0.0, float(hi_edge - lo_edge))
