"""Imaging-time selection: which window of a record to image.

* :func:`select_max_contrast`: the window (start and length) of highest image contrast (Martorella and Berizzi,
  "Time windowing for highly focused ISAR image reconstruction", IEEE Trans. AES 41(3), 2005): a coarse search over
  positions and lengths, then a local refinement around the best, on compensated data;
* :func:`contrast_scan`: the contrast of every window of a grid (the brute force, and the window-selection plot);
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


def _contrast_of(data, prf, start, length, window, focus):
    x = data[start:start + length]
    if focus is not None:
        x = focus(x)
    return contrast(range_doppler_image(x, prf, window)[1])


def contrast_scan(data, prf, lengths, hop, window="hann", focus=None):
    """Image contrast of every window: (starts [pulses] [S], contrast [len(lengths), S], NaN where a window does
    not fit). ``data`` [P, Nb] compensated echoes; ``lengths`` [pulses]; ``hop`` [pulses] between starts;
    ``focus``: optional callable data -> data applied to each window (e.g. an autofocus)."""
    a = np.asarray(data)
    lengths = [int(n) for n in lengths]
    if not lengths or min(lengths) < 2 or max(lengths) > a.shape[0]:
        raise ValueError(f"lengths: must be in [2, {a.shape[0]}] pulses, got {lengths}")
    if int(hop) < 1:
        raise ValueError(f"hop: must be >= 1 pulse, got {hop!r}")
    starts = np.arange(0, a.shape[0] - min(lengths) + 1, int(hop))
    out = np.full((len(lengths), starts.size), np.nan)
    for i, n in enumerate(lengths):
        for j, s in enumerate(starts):
            if s + n <= a.shape[0]:
                out[i, j] = _contrast_of(a, prf, int(s), n, window, focus)
    return starts, out


def select_max_contrast(data, prf, min_length, max_length, hop=None, num_lengths=6, window="hann", focus=None):
    """The window of maximum contrast (Martorella and Berizzi 2005): (start, length, contrast). A coarse grid of
    ``num_lengths`` lengths from ``min_length`` to ``max_length`` [pulses] (geometric) and starts every ``hop``
    [pulses] (default min_length // 4), then the best refined by halving the steps of start and length about it
    until they are one pulse."""
    a = np.asarray(data)
    P = a.shape[0]
    min_length, max_length = int(min_length), int(min(max_length, P))
    if not (2 <= min_length <= max_length):
        raise ValueError(f"min_length: must be in [2, max_length = {max_length}] pulses, got {min_length}")
    hop = max(1, min_length // 4) if hop is None else int(hop)
    lengths = np.unique(np.round(np.geomspace(min_length, max_length, int(num_lengths))).astype(int))
    starts, ic = contrast_scan(a, prf, lengths, hop, window, focus)
    i, j = np.unravel_index(int(np.nanargmax(ic)), ic.shape)
    best = (int(starts[j]), int(lengths[i]))
    best_c = float(ic[i, j])
    ds = hop
    dl = max(1, int(lengths[min(i + 1, lengths.size - 1)] - lengths[max(i - 1, 0)]) // 2)
    seen = {best: best_c}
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
                    seen[(s, n)] = _contrast_of(a, prf, s, n, window, focus)
                if seen[(s, n)] > best_c:
                    best, best_c, improved = (s, n), seen[(s, n)], True
        if ds == 1 and dl == 1:
            break
        ds, dl = ds // 2, dl // 2
    return best[0], best[1], best_c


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
