"""LFM pulse, matched filter and the tabulated compressed-pulse response.

Baseband LFM pulse of width T_p and bandwidth B, centred on its own time origin:
p(t) = rect(t / T_p) exp(+j pi K t^2), K = B / T_p. A point echo with delay tau is a exp(-j 2 pi f_c tau) p(t - tau)
(docs/conventions.md). The matched filter is the time-reversed conjugate of the pulse times an amplitude taper
w(t) (range-sidelobe window), normalised to unit energy so that white noise keeps its power through it.

The compressed response of one echo is tabulated from the *sampled* system itself (raw samples of the continuous
pulse, discrete matched filter) on a grid of fractional delays, so the direct compressed synthesis reproduces
raw-IQ synthesis plus matched filtering to interpolation accuracy (< -60 dB).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import check_positive, short_repr
from .dsp import get_window

WINDOWS = ("rect", "hann", "hamming", "blackman", "taylor", "blackmanharris")


def taper(name, n):
    """Range-sidelobe window of length n (symmetric). 'rect' is no taper; 'taylor' is nbar=5, -40 dB."""
    if name == "rect":
        return np.ones(n)
    if name not in WINDOWS:
        raise ValueError(f"name: unknown window {short_repr(name)}, expected one of {list(WINDOWS)}")
    return get_window(name, n, sym=True)  # taylor: nbar 5, 40 dB, not normalised


def window_broadening(name, n=4096, pad=64):
    """-3 dB width of a window's spectrum in units of 1/n (rect: 0.886). For a large time-bandwidth LFM the
    compressed pulse's -3 dB width is this factor times c/(2B) (tests/test_radar.py checks it)."""
    w = taper(name, n)
    spec = np.abs(np.fft.fft(w, n * pad)) ** 2
    spec /= spec[0]
    k = int(np.argmax(spec < 0.5))
    # linear interpolation of the half-power crossing
    x = (k - 1) + (spec[k - 1] - 0.5) / (spec[k - 1] - spec[k])
    return 2 * x / pad


@dataclass(frozen=True)
class LFMPulse:
    """LFM pulse. ``bandwidth`` B [Hz], ``width`` T_p [s], ``fs`` complex sampling rate [Hz], ``window`` name."""

    bandwidth: float
    width: float
    fs: float
    window: str = "hann"
    edge_fraction: float = 0.05
    floor_db: float = -70.0
    oversample: int = 256

    def __post_init__(self):
        """Validate the pulse: ``ValueError`` naming the field (never a config key)."""
        for k in ("bandwidth", "width", "fs"):
            check_positive(k, getattr(self, k))
        if self.fs < self.bandwidth:
            raise ValueError(f"fs: must be >= the LFM bandwidth {self.bandwidth:g} Hz (complex sampling), "
                             f"got {self.fs:g}")
        if self.num_samples < 2:
            raise ValueError(f"width: pulse has {self.num_samples} samples at fs = {self.fs:g} Hz, need >= 2; "
                             f"give a longer pulse or a higher sampling rate, got {self.width:g} s")
        if not (0.0 <= self.edge_fraction <= 0.5):
            raise ValueError(f"edge_fraction: must be in [0, 0.5], got {short_repr(self.edge_fraction)}")
        if self.num_samples > 200_000:
            raise ValueError(f"width: {self.num_samples} samples per pulse exceeds the limit 200000 (width * fs), "
                             f"got {self.width:g} s at fs = {self.fs:g} Hz")
        if not isinstance(self.window, str) or self.window not in WINDOWS:
            raise ValueError(f"window: unknown window {short_repr(self.window)}, expected one of {list(WINDOWS)}")

    @property
    def chirp_rate(self):
        """K = B / T_p [Hz/s]."""
        return self.bandwidth / self.width

    @property
    def num_samples(self):
        """Samples in the pulse, N_p = round(T_p fs) made odd (the pulse centre falls on a sample)."""
        n = int(round(self.width * self.fs))
        return n if n % 2 == 1 else n + 1

    def pulse_times(self):
        """Sample times of the pulse relative to its centre [s] shape [N_p] (symmetric about 0)."""
        n = self.num_samples
        return (np.arange(n) - (n - 1) / 2) / self.fs

    def envelope(self, t):
        """Transmit envelope: 1 inside the pulse, raised-cosine rise and fall over ``edge_fraction`` of the half
        width at each end (a finite transmitter rise time), 0 outside. ``t`` [s] from the pulse centre."""
        half = self.num_samples / (2 * self.fs)
        x = np.abs(np.asarray(t, dtype=float)) / half
        e = (x < 1.0).astype(float)
        a = self.edge_fraction
        if a > 0:
            edge = (x > 1.0 - a) & (x < 1.0)
            e = np.where(edge, 0.5 * (1.0 + np.cos(np.pi * (x - (1.0 - a)) / a)), e)
        return e

    def evaluate(self, t):
        """Continuous pulse p(t) = envelope(t) exp(+j pi K t^2), centred, at times ``t`` [s]."""
        t = np.asarray(t, dtype=float)
        return self.envelope(t) * np.exp(1j * math.pi * self.chirp_rate * t * t)

    @cached_property
    def reference(self):
        """Matched-filter reference: conj(p(t_k)) w_k / sqrt(sum |p w|^2), shape [N_p] (to be correlated)."""
        p = self.evaluate(self.pulse_times()) * taper(self.window, self.num_samples)
        return p / math.sqrt(np.sum(np.abs(p) ** 2))

    @property
    def processing_gain(self):
        """Peak power of a unit echo after the matched filter over its per-sample power [-]:
        (sum e^2 w)^2 / sum e^2 w^2 with e the envelope and w the taper (= N_p for a rect pulse and no taper).
        The compressed SNR is the per-sample SNR times this gain."""
        e = self.envelope(self.pulse_times())
        w = taper(self.window, self.num_samples)
        return float(np.sum(e * e * w) ** 2 / np.sum(e * e * w * w))

    def compress(self, raw, axis=-1):
        """Matched filtering by FFT (correlation with :attr:`reference`), output sample m aligned with input
        sample m (a pulse centred on sample m peaks at m). ``raw`` [..., N]; returns same shape."""
        raw = np.moveaxis(np.asarray(raw), axis, -1)
        n = raw.shape[-1]
        ref = self.reference
        npad = 1 << int(math.ceil(math.log2(n + ref.size)))
        spec = np.fft.fft(raw, npad) * np.conj(np.fft.fft(ref, npad))
        out = np.fft.ifft(spec)
        # correlation lag l: out[l] = sum_k raw[k + l] conj(ref[k]); centre of ref is at k = (N_p-1)/2
        shift = (ref.size - 1) // 2
        res = np.concatenate([out[..., npad - shift:], out[..., : n - shift]], axis=-1) if shift else out[..., :n]
        return np.moveaxis(res, -1, axis)

    def raw_echo(self, n_out, delay_samples, amplitude=1.0):
        """Raw baseband samples [n_out] of one echo whose pulse centre is ``delay_samples`` after sample 0."""
        k = np.arange(n_out)
        return amplitude * self.evaluate((k - delay_samples) / self.fs)

    @cached_property
    def response_table(self):
        """Compressed response of a unit echo, tabulated: (table, half span M [samples], oversample).

        ``table[j]`` is the matched-filter output at x = j / oversample - M samples from the echo's delay,
        computed from the sampled pulse by the same :meth:`compress` as raw-IQ processing, for every fractional
        delay j / oversample. M is the smallest half span beyond which the response stays below ``floor_db``
        relative to its peak, so the direct synthesis skips only sidelobes below that floor.

        Cached on disk (:mod:`shipsim.radar._table_cache`: keyed by every field and this code, verified on
        read), so a later process reads it instead of computing it (about 0.06 s for the paper's pulse).
        """
        from . import _table_cache

        hit = _table_cache.load(self)
        if hit is not None:
            return hit
        value = self._compute_response_table()
        _table_cache.store(self, value)
        return value

    def _compute_response_table(self):
        """The table of :attr:`response_table`, computed (no cache)."""
        n = self.num_samples
        os_ = self.oversample
        k0 = n + 2
        length = 2 * k0 + 1
        fr = np.arange(os_) / os_
        # y[j, m] = T(m - k0 - fr[j]); a wideband pulse (1 GHz over 10 us: 12001 samples, FFTs of 65536) is
        # compressed in groups of fractional delays so the table's working memory stays near 64 MiB (each row is
        # its own FFT, so the grouping does not change the values)
        npad = 1 << int(math.ceil(math.log2(length + n)))
        rows = max(1, min(os_, (64 << 20) // (npad * 16 * 4)))
        y = np.empty((os_, length), complex)
        for j in range(0, os_, rows):
            raw = self.evaluate((np.arange(length)[None, :] - k0 - fr[j:j + rows, None]) / self.fs)
            y[j:j + rows] = self.compress(raw, axis=-1)
        # ascending x = m - k0 - j / os: m ascending, j descending within each m (a regular grid, no sort needed)
        xs = (np.arange(length)[:, None] - k0 - fr[::-1][None, :]).ravel()
        ys = y[::-1].T.ravel()
        mag = np.abs(ys) / np.abs(ys).max()
        above = np.abs(xs[mag > 10 ** (self.floor_db / 20)])
        m = int(math.ceil(above.max())) + 1
        sel = (xs >= -m - 1e-9) & (xs <= m + 1e-9)
        table = ys[sel]
        if table.size != 2 * m * os_ + 1:
            raise RuntimeError("response table grid is not regular")
        return table, m, os_
