"""Imaging-time selection: which window of a record to image.

* :func:`select_max_contrast`: the window (start and length) of highest image contrast (Martorella and Berizzi,
  "Time windowing for highly focused ISAR image reconstruction", IEEE Trans. AES 41(3), 2005): a coarse search over
  positions and lengths, then a local refinement around the best, on compensated data. Contrast alone rewards a
  window where the rotation stalls (every scatterer in a few Doppler cells: sharp, but nothing resolved in
  cross-range), so only windows whose Doppler spread (:func:`doppler_spread`, from the data: it grows with
  |Omega_eff| times the ship's cross-range extent) is at least ``min_spread`` times the median over the record's
  windows of the same length compete;
* :func:`contrast_scan`: the contrast (and Doppler spread) of every window of a grid (the brute force, and the
  window-selection plot);
* :func:`select_by_motion`: a rule from the motion: among windows of the given length where the effective rotation
  is steady (its projection on the window's image normal varies by at most ``max_variation`` of its mean), the
  one where it is largest;
* :func:`fixed_window`: a user's window in seconds, checked against the record.

Windows are (start, length) in pulses.
"""

from __future__ import annotations

import math

import numpy as np

from .formation import range_doppler_image
from .metrics import contrast


def doppler_spread(power, doppler):
    """Doppler spread [Hz] of an image: the rms width about its centroid of the Doppler profile (``power`` [F, Nb]
    summed over range, less its median, the noise floor, and only in the cells 6 robust standard deviations above
    it) on the ``doppler`` axis [Hz] [F]. By Parseval the second
    moment of a window's spectrum is the (taper-weighted) time average of the squared instantaneous Doppler, so a
    scatterer at cross-range x adds (2 |Omega_eff(t)| x / lambda)^2 averaged over the window: the spread follows the
    rotation rate across the window, and a rotation that stalls (Omega_eff passing through 0, where the chirps are
    steepest) has a small one, unlike a width read off a threshold, which the chirps widen."""
    p = np.asarray(power, float).sum(axis=1)
    floor = float(np.median(p))
    sigma = 1.4826 * float(np.median(np.abs(p - floor)))
    q = np.where(p > floor + 6 * sigma, p - floor, 0.0)  # the noise's cells out: their f^2 would outweigh the ship
    f = np.asarray(doppler, float)
    s = float(np.sum(q))
    if s <= 0:
        return 0.0
    fc = float(np.sum(q * f)) / s
    return math.sqrt(max(float(np.sum(q * (f - fc) ** 2)) / s, 0.0))


def _measure(data, prf, start, length, window, focus):
    """(contrast, Doppler spread [Hz]) of the window's range-Doppler image."""
    x = data[start:start + length]
    if focus is not None:
        x = focus(x)
    f, img = range_doppler_image(x, prf, window)
    power = np.abs(img) ** 2
    return contrast(power), doppler_spread(power, f)


def _contrast_of(data, prf, start, length, window, focus):
    return _measure(data, prf, start, length, window, focus)[0]


def contrast_scan(data, prf, lengths, hop, window="hann", focus=None, spread=False):
    """Image contrast of every window: (starts [pulses] [S], contrast [len(lengths), S], NaN where a window does
    not fit), and with ``spread`` also the Doppler spread [Hz] [len(lengths), S] (:func:`doppler_spread`).
    ``data`` [P, Nb] compensated echoes; ``lengths`` [pulses]; ``hop`` [pulses] between starts; ``focus``: optional
    callable data -> data applied to each window (e.g. an autofocus)."""
    a = np.asarray(data)
    lengths = [int(n) for n in lengths]
    if not lengths or min(lengths) < 2 or max(lengths) > a.shape[0]:
        raise ValueError(f"lengths: must be in [2, {a.shape[0]}] pulses, got {lengths}")
    if int(hop) < 1:
        raise ValueError(f"hop: must be >= 1 pulse, got {hop!r}")
    starts = np.arange(0, a.shape[0] - min(lengths) + 1, int(hop))
    out = np.full((len(lengths), starts.size), np.nan)
    spr = np.full((len(lengths), starts.size), np.nan)
    for i, n in enumerate(lengths):
        for j, s in enumerate(starts):
            if s + n <= a.shape[0]:
                out[i, j], spr[i, j] = _measure(a, prf, int(s), n, window, focus)
    return (starts, out, spr) if spread else (starts, out)


def select_max_contrast(data, prf, min_length, max_length, hop=None, num_lengths=6, window="hann", focus=None,
                        min_spread=1.0, weight_spread=True):
    """The window of maximum contrast (Martorella and Berizzi 2005) where the ship turns: (start, length, contrast).

    A coarse grid of ``num_lengths`` lengths from ``min_length`` to ``max_length`` [pulses] (geometric) and starts
    every ``hop`` [pulses] (default min_length // 4), then the best refined by halving the steps of start and
    length about it until they are one pulse. With D a window's Doppler spread (:func:`doppler_spread`) and D_med
    the median over the grid's windows of its length (the nearest grid length for the refinement's), a window
    competes only if D >= ``min_spread`` D_med (1: the half of the record where the data show the most rotation),
    and its score is the contrast IC times D / D_med (``weight_spread``; else IC): a sharp image that also spans
    many Doppler cells. ``min_spread`` 0 and ``weight_spread`` False is the plain maximum contrast, which prefers
    windows where the rotation stalls (docs/isar.md). When no window reaches ``min_spread`` D_med (a value above
    1 can ask for more than any window has), a warning says so and the window is chosen among all."""
    a = np.asarray(data)
    P = a.shape[0]
    min_length, max_length = int(min_length), int(min(max_length, P))
    if not (2 <= min_length <= max_length):
        raise ValueError(f"min_length: must be in [2, max_length = {max_length}] pulses, got {min_length}")
    if not min_spread >= 0:
        raise ValueError(f"min_spread: must be >= 0 (a fraction of the median Doppler spread), got {min_spread!r}")
    hop = max(1, min_length // 4) if hop is None else int(hop)
    lengths = np.unique(np.round(np.geomspace(min_length, max_length, int(num_lengths))).astype(int))
    starts, ic, spr = contrast_scan(a, prf, lengths, hop, window, focus, spread=True)
    med = np.nanmedian(spr, axis=1)  # [len(lengths)] the record's median spread at each length [Hz]

    def score(c, sp, n):
        m = float(med[int(np.argmin(np.abs(np.log(lengths / n))))])
        if not m > 0:
            return c
        if sp < min_spread * m:
            return -math.inf
        return c * sp / m if weight_spread else c

    sc = np.array([[score(ic[a, b], spr[a, b], lengths[a]) if np.isfinite(ic[a, b]) else -math.inf
                    for b in range(starts.size)] for a in range(lengths.size)])
    if min_spread > 0 and np.isfinite(ic).any() and not np.isfinite(sc).any():
        import warnings

        warnings.warn(f"isar.min_spread {min_spread:g}: no window's Doppler spread reaches {min_spread:g} x the "
                      "record's median; the window is chosen among all (min_spread 0)", UserWarning, stacklevel=2)
        return select_max_contrast(a, prf, min_length, max_length, hop, num_lengths, window, focus, min_spread=0.0,
                                   weight_spread=weight_spread)
    i, j = np.unravel_index(int(np.argmax(sc)), sc.shape)
    best = (int(starts[j]), int(lengths[i]))
    best_c, best_ic = float(sc[i, j]), float(ic[i, j])
    ds = hop
    dl = max(1, int(lengths[min(i + 1, lengths.size - 1)] - lengths[max(i - 1, 0)]) // 2)
    seen = {best: (best_c, best_ic)}
    while ds >= 1 or dl >= 1:
        ds, dl = max(ds, 1), max(dl, 1)
        improved = True
        while improved:
            improved = False
            s0, n0 = best
            for s, n in ((s0 + ds, n0), (s0 - ds, n0), (s0, n0 + dl), (s0, n0 - dl), (s0 - ds, n0 + 2 * ds),
                         (s0 + ds, n0 - 2 * ds)):
                if s < 0 or n < min_length or n > max_length or s + n > P:
                    continue
                if (s, n) not in seen:
                    c, sp = _measure(a, prf, s, n, window, focus)
                    seen[(s, n)] = (score(c, sp, n), c)
                if seen[(s, n)][0] > best_c:
                    best, (best_c, best_ic), improved = (s, n), seen[(s, n)], True
        if ds == 1 and dl == 1:
            break
        ds, dl = ds // 2, dl // 2
    return best[0], best[1], best_ic


def select_by_motion(omega_eff, length, hop=1, max_variation=0.25):
    """The window of ``length`` [pulses] where the effective rotation is largest and steady: (start, score
    [rad/s]). ``omega_eff`` Omega_eff(t) [rad/s] [P, 3] (:func:`shipsim.isar.truth.omega_eff_series`); for each
    window the image normal n is its mean's direction, the rotation rate w(t) = Omega_eff(t) . n, the score is
    mean(w) and the variation std(w) / mean(w); the best score among windows with variation <= ``max_variation``
    [-], else the window of least variation. ``hop`` [pulses] between candidate starts."""
    w = np.asarray(omega_eff, float)
    P = w.shape[0]
    length = int(length)
    if not (2 <= length <= P):
        raise ValueError(f"length: must be in [2, {P}] pulses, got {length}")
    best, best_score, least, least_var = None, -math.inf, 0, math.inf
    for s in range(0, P - length + 1, max(1, int(hop))):
        seg = w[s:s + length]
        m = seg.mean(axis=0)
        mag = float(np.linalg.norm(m))
        if mag == 0:
            continue
        n = m / mag
        rate = seg[:, 0] * n[0] + seg[:, 1] * n[1] + seg[:, 2] * n[2]  # written out: no BLAS thread split
        var = float(np.std(rate) / np.mean(rate))
        if var < least_var:
            least, least_var = s, var
        if var <= max_variation and mag > best_score:
            best, best_score = s, mag
    if best is None:
        seg = w[least:least + length]
        return least, float(np.linalg.norm(seg.mean(axis=0)))
    return best, best_score


def fixed_window(start_s, length_s, prf, num_pulses):
    """A user's window: (start, length) [pulses] from ``start_s`` and ``length_s`` [s] at ``prf`` [Hz], refused
    when it leaves the record of ``num_pulses``."""
    s = int(round(start_s * prf))
    n = int(round(length_s * prf))
    if s < 0 or n < 2 or s + n > num_pulses:
        raise ValueError(f"start_s: the window {start_s:g} s + {length_s:g} s ({s} + {n} pulses) must lie inside "
                         f"the record of {num_pulses} pulses ({num_pulses / prf:g} s) and hold >= 2 pulses")
    return s, n
