"""ISAR image quality: contrast, Shannon and Renyi entropy, peak and integrated sidelobe ratios.

For an image of N pixels with intensity I = |image|^2 and normalised intensity p = I / sum(I):

* contrast IC = std(I) / mean(I) (Martorella and Berizzi 2005; higher is sharper);
* Shannon entropy H = -sum p ln p [nats] (lower is sharper; ln N for a flat image, 0 for a single pixel);
* Renyi entropy of order alpha H_alpha = ln(sum p^alpha) / (1 - alpha) (H_1 = H);
* so IC^2 = N sum p^2 - 1 = N exp(-H_2) - 1 exactly.

PSLR and ISLR of a 1-D cut through a point response: the main lobe spans from the peak to the first local minimum
on each side (the first nulls); PSLR = highest sidelobe / peak, ISLR = sidelobe energy / main-lobe energy [dB].
Unweighted (rect) the first sidelobe of a sinc is -13.26 dB; :data:`WINDOW_PSLR_DB` lists each taper's level
(Harris 1978). Sample the cut finely (zero-padded FFT, ``nfft`` >= 8 N) to read these levels.
"""

from __future__ import annotations

import math

import numpy as np

#: highest sidelobe [dB] of each slow-time taper (Harris, Proc. IEEE 66, 1978, table 1; taylor: its design level)
WINDOW_PSLR_DB = {"rect": -13.26, "hann": -31.47, "hamming": -42.68, "blackman": -58.11, "blackmanharris": -92.0,
                  "taylor": -40.0}


def _intensity(image):
    a = np.asarray(image)
    i = np.abs(a) ** 2 if np.iscomplexobj(a) else np.asarray(a, float)
    if i.size == 0 or not np.all(np.isfinite(i)) or np.any(i < 0):
        raise ValueError("image: must be a non-empty finite array (complex amplitudes or intensities >= 0)")
    s = float(i.sum())
    if s <= 0:
        raise ValueError("image: is all zero")
    return i, s


def contrast(image):
    """Image contrast IC = std(I) / mean(I) [-] of a complex image (I = |.|^2) or of intensities (real >= 0)."""
    i, _ = _intensity(image)
    return float(np.std(i) / np.mean(i))


def shannon_entropy(image):
    """Shannon entropy -sum p ln p [nats] of the normalised intensity p (module docstring)."""
    i, s = _intensity(image)
    p = i[i > 0] / s
    return float(-np.sum(p * np.log(p)))


def renyi_entropy(image, alpha=2.0):
    """Renyi entropy ln(sum p^alpha) / (1 - alpha) [nats] of order ``alpha`` > 0 (alpha = 1: Shannon)."""
    if not alpha > 0:
        raise ValueError(f"alpha: must be > 0, got {alpha!r}")
    if alpha == 1:
        return shannon_entropy(image)
    i, s = _intensity(image)
    p = i[i > 0] / s
    return float(np.log(np.sum(p ** alpha)) / (1 - alpha))


def sidelobe_ratios(cut):
    """(PSLR, ISLR) [dB] of a 1-D cut [M] of amplitudes (complex or real) through a point response. The main lobe runs from the peak to
    the first local minimum each side; a cut with no sidelobe on either side raises ``ValueError``."""
    p = np.abs(np.asarray(cut)) ** 2
    if p.ndim != 1 or p.size < 5:
        raise ValueError("cut: must be a 1-D array of >= 5 samples")
    k = int(np.argmax(p))
    lo = k
    while lo > 0 and p[lo - 1] <= p[lo]:
        lo -= 1
    hi = k
    while hi < p.size - 1 and p[hi + 1] <= p[hi]:
        hi += 1
    side = np.concatenate([p[:lo], p[hi + 1:]])
    if side.size == 0:
        raise ValueError("cut: the main lobe fills it (no sidelobe to measure)")
    main = p[lo:hi + 1]
    return float(10 * math.log10(side.max() / p[k])), float(10 * math.log10(side.sum() / main.sum()))


def point_quality(image, peak=None):
    """PSLR and ISLR [dB] of the point response at ``peak`` (index pair (doppler, range); default the brightest
    pixel) of an image [F, Nb], along Doppler and along range: dict ``pslr_doppler_db``, ``islr_doppler_db``,
    ``pslr_range_db``, ``islr_range_db``."""
    a = np.asarray(image)
    if a.ndim != 2:
        raise ValueError(f"image: must be 2-D [doppler, range], got shape {a.shape}")
    if peak is None:
        peak = np.unravel_index(int(np.argmax(np.abs(a))), a.shape)
    f, r = int(peak[0]), int(peak[1])
    pd, idd = sidelobe_ratios(a[:, r])
    pr, ir = sidelobe_ratios(a[f, :])
    return {"pslr_doppler_db": pd, "islr_doppler_db": idd, "pslr_range_db": pr, "islr_range_db": ir}


def all_metrics(image):
    """Contrast, Shannon and Renyi-2 entropy of an image: dict ``contrast``, ``entropy``, ``renyi2``."""
    return {"contrast": contrast(image), "entropy": shannon_entropy(image), "renyi2": renyi_entropy(image, 2.0)}
