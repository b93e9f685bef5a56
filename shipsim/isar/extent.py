"""The ship's extent along the line of sight from an ISAR image's range profile, and its length from the extent.

The range profile of an image [F, K] is its power summed over Doppler. A point scatterer's profile is the compressed
pulse's power response |h(r - r0)|^2 (Parseval over the slow-time FFT), and for scatterers in different Doppler
cells the powers add. The span between the profile's first and last range above a threshold T dB under its peak is
therefore the scatterers' span *plus* the response's half-width at each end: at an end whose outermost scatterer is
e dB under the profile's peak (0 <= e <= T), the profile falls to the threshold the response's half-width at (T - e)
dB beyond it. For two scatterers at the peak's level that is the response's full width at T: 1.65 m at -20 dB for
the hann-weighted 300 MHz pulse sampled at 360 MHz (0.72 m is its -3 dB width).

:func:`range_extent` takes that width out with the processing's own point response (:func:`response_power`: the
tabulated compressed pulse of :class:`shipsim.radar.waveform.LFMPulse`, its window, bandwidth and sampling): each
end is the scatterer whose response R (in dB) passes through the outermost cell above T and its inward neighbour,
the root r0 of R(r_j - r0) - R(r_k - r0) = p_j - p_k (p the cells' levels), which needs neither the scatterer's
level nor the threshold crossing (the response falls about 20 dB a cell there, so a crossing interpolated between
cells is coarse). This places an isolated edge scatterer exactly whatever its strength, including one in the
shoulder of a stronger neighbour (no local maximum of its own) as long as it dominates those two cells; where the
outermost scatterer is weaker than a neighbour within a cell or two, the two cells hold both and the edge found lies
between them. Without a response it gives the old, uncorrected estimate: the centres of the first and last cells
above T.

The length of a box of length L and beam B seen at aspect a (the angle between the bow and the line of sight) from
its range extent R = L |cos a| + B |sin a|: L = (R - B |sin a|) / |cos a| (:func:`length_from_extent`), which
multiplies every error of R by 1 / |cos a| (11.5 at 85 deg).
"""

from __future__ import annotations

import math

import numpy as np

from ..constants import C0


def response_power(pulse):
    """(offset [m] [M], power [-] [M]) of a point's compressed range response, normalised to 1 at its peak, on the
    fine grid of :attr:`shipsim.radar.waveform.LFMPulse.response_table` (``pulse``'s window, bandwidth and sampling
    rate; one-way range, a sample being c / (2 f_s))."""
    table, m, os_ = pulse.response_table
    p = np.abs(table) ** 2
    x = (np.arange(table.size) / os_ - m) * C0 / (2 * pulse.fs)
    return x, p / p.max()


def half_width(response, level_db):
    """Half-width [m] of a response's main lobe at ``level_db`` [dB] >= 0 under its peak: the mean of the two sides'
    distances from the peak to where the power first falls to that level (linear interpolation on the response's
    grid). ``response``: (offset [m] [M], power [-] [M]) as :func:`response_power` gives."""
    x, p = (np.asarray(a, float) for a in response)
    if not (np.isfinite(level_db) and level_db >= 0):
        raise ValueError(f"level_db: must be finite and >= 0, got {level_db!r}")
    thr = float(p.max()) * 10 ** (-level_db / 10)
    c = int(np.argmax(p))
    sides = []
    for step in (1, -1):
        k = c
        while 0 <= k + step < p.size and p[k + step] >= thr:
            k += step
        if not 0 <= k + step < p.size:
            raise ValueError(f"level_db: the response stays above -{level_db:g} dB over its whole table")
        frac = (p[k] - thr) / (p[k] - p[k + step]) if p[k] > p[k + step] else 0.0
        sides.append(abs(x[k] + frac * (x[k + step] - x[k]) - x[c]))
    return 0.5 * (sides[0] + sides[1])


def range_profile(image, noise_factor=10.0):
    """Range profile [K] of an ISAR power image [F, K] (Doppler first): the pixels above ``noise_factor`` x the
    image's median, less that median, summed over Doppler (summed over its many Doppler cells the noise otherwise
    lifts a profile's far cells above -20 dB)."""
    img = np.asarray(image, float)
    if img.ndim != 2 or img.size == 0 or not np.all(np.isfinite(img)):
        raise ValueError(f"image: must be a finite 2-D power image [F, K], got shape {img.shape}")
    med = float(np.median(img))
    return np.where(img > noise_factor * med, img - med, 0.0).sum(axis=0)


def _peak_db(db, k):
    """(level [dB], offset [cells] in [-0.5, 0.5]) of the parabola through cells k-1, k, k+1 of ``db``."""
    if 0 < k < db.size - 1 and np.all(np.isfinite(db[k - 1:k + 2])):
        y0, y1, y2 = db[k - 1:k + 2]
        den = y0 - 2 * y1 + y2
        if den < 0:
            d = float(np.clip(0.5 * (y0 - y2) / den, -0.5, 0.5))
            return float(y1 - 0.25 * (y0 - y2) * d), d
    return float(db[k]), 0.0


def _edge(db, rng, k, inward, response):
    """Range [m] of the scatterer whose response passes through the levels of cell k and its inward neighbour
    (``inward`` +1 at the low end, -1 at the high end): the root in s (the scatterer s [m] inward of cell k, from
    half a cell outward to the response's first null) of R(|r_j - r0|) - R(|r_k - r0|) = db[j] - db[k], R the
    response in dB. R is log-concave over its main lobe, so the left side grows with s and the root is unique."""
    from scipy.optimize import brentq

    x, p = (np.asarray(a, float) for a in response)
    c = int(np.argmax(p))
    right = p[c:]
    null = int(np.argmax(np.diff(right) >= 0)) if np.any(np.diff(right) >= 0) else right.size - 1
    reach = 0.999 * float(x[c + null] - x[c])  # the first null [m]
    with np.errstate(divide="ignore"):
        rdb = 10 * np.log10(np.maximum(p / p.max(), 1e-300))

    def r_db(d):
        return float(np.interp(abs(d), x[c:] - x[c], rdb[c:]))

    j = k + inward
    dr = abs(float(rng[1] - rng[0]))
    delta = float(db[j] - db[k])

    def g(s):
        r0 = rng[k] + inward * s
        return r_db(rng[j] - r0) - r_db(rng[k] - r0) - delta

    lo_s, hi_s = -0.5 * dr, reach
    if g(lo_s) >= 0:  # cell k stands out of its neighbour more than a scatterer between them allows
        return float(rng[k] - inward * 0.5 * dr)
    if g(hi_s) <= 0:
        return float(rng[k] + inward * hi_s)
    return float(rng[k] + inward * brentq(g, lo_s, hi_s, xtol=1e-6))


def range_extent(profile, ranges, below_db=20.0, response=None):
    """(extent [m], details) of a range profile [K] (power, >= 0) on range cells ``ranges`` [m] [K] (uniform,
    ascending): the span of the scatterers above ``below_db`` [dB] under the profile's peak (module docstring).

    ``response``: (offset [m], power [-]) of the processing's point response (:func:`response_power`): each end is
    the scatterer whose response passes through the outermost cell above the threshold and its inward neighbour;
    None: the uncorrected extent between the centres of the first and last cells above the threshold.
    ``details``: 'ends' (low, high) [m] the extent's ends; 'cells' (low, high) the outermost cells above the
    threshold; 'uncorrected' [m] the extent between their centres; 'crossings' (low, high) [m] where the profile
    crosses the threshold (linear in dB between cells; the response falls about 20 dB a cell there, so this is
    coarse)."""
    prof = np.asarray(profile, float)
    rng = np.asarray(ranges, float)
    if prof.ndim != 1 or prof.size < 2 or prof.shape != rng.shape:
        raise ValueError(f"profile: must be 1-D with at least 2 cells, shaped like ranges {rng.shape}, got "
                         f"{prof.shape}")
    if not np.all(np.isfinite(prof)) or np.any(prof < 0) or not prof.max() > 0:
        raise ValueError("profile: must be finite, >= 0 and not all zero")
    if not (np.isfinite(below_db) and below_db > 0):
        raise ValueError(f"below_db: must be finite and > 0, got {below_db!r}")
    dr = float(rng[1] - rng[0])
    with np.errstate(divide="ignore"):
        db = 10 * np.log10(prof / prof.max())
    thr = -float(below_db)
    above = np.flatnonzero(db >= thr)
    lo, hi = int(above.min()), int(above.max())

    def crossing(k, step):  # the threshold crossing between cell k (above) and k + step (below), linear in dB
        j = k + step
        if not 0 <= j < db.size:
            return float(rng[k])
        if not np.isfinite(db[j]):
            return float(rng[k] + step * dr / 2)
        return float(rng[k] + step * dr * (db[k] - thr) / (db[k] - db[j]))

    det = {"cells": (lo, hi), "uncorrected": float(rng[hi] - rng[lo]),
           "crossings": (crossing(lo, -1), crossing(hi, 1))}
    if response is None:
        det["ends"] = (float(rng[lo]), float(rng[hi]))
        return det["uncorrected"], det
    if lo == hi:  # one cell above the threshold: one scatterer, its peak by the parabola
        pos = float(rng[lo] + _peak_db(db, lo)[1] * dr)
        det["ends"] = (pos, pos)
        return 0.0, det
    det["ends"] = (_edge(db, rng, lo, 1, response), _edge(db, rng, hi, -1, response))
    return det["ends"][1] - det["ends"][0], det


def length_from_extent(extent, aspect, beam, min_cos=0.05):
    """Length L = (R - B |sin a|) / |cos a| [m] of a box of beam ``beam`` B [m] whose range extent is ``extent``
    R [m] at ``aspect`` a [rad] (the angle between its bow and the line of sight; module docstring); NaN where
    |cos a| < ``min_cos`` (the length lies across the line of sight)."""
    ca, sa = abs(math.cos(aspect)), abs(math.sin(aspect))
    return (extent - beam * sa) / ca if ca >= min_cos else math.nan
