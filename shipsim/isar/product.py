"""The ISAR product of one case: windows selected, compensated, imaged and checked against the truth.

:func:`isar_case` takes plain arrays and physics objects (no plan, no scenario), so the pipeline's product
(``shipsim.pipeline.process``) and ``shipsim isar`` on a saved result file run the same code. Steps, per case:

1. the mean track, which a tracking radar's range gate follows, is removed: its phase (unless the run's bulk
   motion compensation did it) and its range walk (FFT interpolation), and the record cropped to the ship's range
   cells plus a margin;
2. range alignment of the residual walk (surge, sway, heave) over the record: from the data (envelope
   correlation or minimum entropy) or the truth (``ideal``);
3. windows: maximum contrast, the motion rule, a fixed window or a sequence (:mod:`shipsim.isar.selection`);
4. per window: the walk re-centred on its centre pulse, the phase autofocus (from the data, or the true residual
   phase with ``ideal``), the image (range-Doppler, or STFT / SPWVD at the centre), contrast and entropy before
   and after autofocus, |Omega_eff| from the data (chirp rates; where NaN, the reason) and the window's truth
   (:func:`shipsim.isar.truth.truth_from_motion`).

Image range cells are one-way range relative to the mean-track reference point at the window centre [m]; the
Doppler axis is [Hz]; the cross-range of Doppler f is f lambda / (2 |Omega_eff|) [m] (the truth's, or the data's).
"""

from __future__ import annotations

import math
import time

import numpy as np

from . import compensation as comp
from . import formation, metrics, scaling, selection, truth

#: view type codes stored in result files
VIEW_CODES = {v: i for i, v in enumerate(truth.VIEW_TYPES)}


def range_axis(range_cells, spacing):
    """Range axis [m] [K] of an image of ``range_cells`` K cells of ``spacing`` [m] about the mean track (cell
    K // 2 at 0)."""
    K = int(range_cells)
    return (np.arange(K) - K // 2) * float(spacing)


def doppler_bins(spec):
    """Doppler bins of every image of a spec: ``doppler_bins``, else twice the longest window (at most 4096, at
    least the window)."""
    longest = spec.max_pulses if spec.selection == "max_contrast" else spec.window_pulses
    if spec.formation != "range_doppler":
        longest = spec.rid_pulses
    if spec.doppler_bins is not None:
        return max(int(spec.doppler_bins), longest)
    return max(longest, min(4096, 2 * longest))


def num_windows(spec, num_pulses):
    """Images per case of a spec over a record of ``num_pulses``: a sequence's windows (at most ``max_windows``),
    else 1."""
    if spec.selection != "sequence":
        return 1
    return min(spec.max_windows, len(range(0, num_pulses - spec.window_pulses + 1, spec.hop_pulses)))


def _autofocus(x, kind, search=False):
    """Phase error [rad] of window data ``x`` by the data-driven ``kind`` (zeros for 'none' and 'ideal', whose
    phase is applied beforehand); ``search``: within the window search, min_entropy is replaced by PGA."""
    if kind == "dominant":
        return comp.dominant_scatterer(x)[0]
    if kind == "pga" or (kind == "min_entropy" and search):
        return comp.phase_gradient_autofocus(x)[0]
    if kind == "min_entropy":
        return comp.min_entropy_autofocus(x, "free", maxiter=100, initial=comp.phase_gradient_autofocus(x)[0])
    return np.zeros(x.shape[0])


def _image(x, prf, spec, nfft):
    n = x.shape[0]
    if spec.formation == "range_doppler":
        return np.abs(formation.range_doppler_image(x, prf, spec.window, nfft)[1]) ** 2
    mid = n // 2
    if spec.formation == "stft":
        s = max(0, min(n - spec.rid_pulses, mid - spec.rid_pulses // 2))
        return np.abs(formation.range_doppler_image(x[s:s + spec.rid_pulses], prf, spec.window, nfft)[1]) ** 2
    lag = spec.rid_pulses // 2 | 1
    img = formation.spwvd_image(x, prf, [mid], lag_length=min(lag, n - (1 - n % 2)), window=spec.window,
                                nfft=nfft)[1][0]
    return np.maximum(img, 0.0)


def isar_case(spec, echo, t, prf, wavelength, spacing, range0, gate_offset, mean_two_way, phase_removed, track,
              series, body_points, radar_position):
    """The ISAR product of one case (module docstring): a dict of arrays (see :data:`OUTPUTS`).

    ``spec``: :class:`shipsim.pipeline.plan.IsarSpec` (or any object with its attributes); ``echo`` [P, Nb]
    complex compressed echoes; ``t`` [s] [P]; ``prf`` [Hz]; ``wavelength`` [m]; ``spacing`` bin spacing [m];
    ``range0`` one-way range of bin 0 [m]; ``gate_offset`` [m] [P]; ``mean_two_way`` two-way length of the
    mean-track reference point [m] [P]; ``phase_removed``: the echoes had its phase removed; ``track``
    (:class:`shipsim.ship.kinematics.ShipTrack`), ``series`` (the case's motion), ``body_points`` [N, 3] [m],
    ``radar_position`` [3] [m]: the truth."""
    from ..radar.processing import motion_compensate
    from ..ship.kinematics import scatterer_states

    timing = {}
    c0 = time.perf_counter()
    x = np.asarray(echo)
    P = x.shape[0]
    if not phase_removed:
        x = motion_compensate(x, mean_two_way, wavelength)
    K = int(spec.range_cells)
    ranges = range_axis(K, spacing)  # [m] [K], the image's cells about the mean track
    margin = int(math.ceil(5.0 / spacing)) + 4
    mean_one = np.asarray(mean_two_way, float) / 2
    cpos = (mean_one - np.asarray(gate_offset, float) - range0) / spacing  # bin of the mean-track point per pulse
    c_crop = K // 2 + margin
    if x.shape[1] < K + 2 * margin:  # a gate narrower than the image: zeros beyond it
        x = np.concatenate([x, np.zeros((P, K + 2 * margin - x.shape[1]), complex)], axis=1)
    x = comp.shift_range(x, cpos - c_crop)[:, :K + 2 * margin]  # the mean-track point at bin c_crop throughout
    true_ref = scatterer_states(track, series, np.zeros((1, 3)))[2]
    true_two_way = 2 * np.linalg.norm(true_ref - np.asarray(radar_position, float)[None, :], axis=1)
    timing["track"] = time.perf_counter() - c0
    c0 = time.perf_counter()
    if spec.range_alignment == "ideal":
        walk = (true_two_way / 2 - mean_one) / spacing
    elif spec.range_alignment == "correlation":
        walk = comp.align_correlation(x, max_walk=2.0)
    elif spec.range_alignment == "entropy":
        walk = comp.align_entropy(x)
    else:
        walk = np.zeros(P)
    timing["range_alignment"] = time.perf_counter() - c0
    ideal_phase = None
    if spec.autofocus == "ideal":  # the true residual phase of the reference point, after the mean track's
        ideal_phase = -2 * math.pi * (true_two_way - 2 * mean_one) / wavelength

    def window_data(s, n):
        """Window [s, s + n) aligned on its centre pulse, cropped to K cells, the ideal phase applied."""
        w = walk[s:s + n] - walk[s + n // 2]
        y = comp.shift_range(x[s:s + n], w)[:, margin:margin + K]
        if ideal_phase is not None:
            y = comp.apply_phase(y, ideal_phase[s:s + n] - ideal_phase[s + n // 2])
        return y

    c0 = time.perf_counter()
    nfft = doppler_bins(spec)
    scan_len = None
    if spec.selection == "max_contrast":
        aligned = np.concatenate([window_data(0, P)], axis=0)
        focus = (lambda y: comp.apply_phase(y, _autofocus(y, spec.autofocus, search=True)))
        s, n, _ = selection.select_max_contrast(aligned, prf, spec.min_pulses, spec.max_pulses,
                                                hop=max(1, spec.min_pulses // 2), num_lengths=4, window=spec.window,
                                                focus=focus, min_spread=spec.min_spread,
                                                weight_spread=spec.weight_spread)
        windows = [(s, n)]
        scan_len = n
    elif spec.selection == "motion":
        w_eff = truth.omega_eff_series(track, series, radar_position)
        s, _ = selection.select_by_motion(w_eff, spec.window_pulses, hop=max(1, spec.window_pulses // 16),
                                          max_variation=spec.max_variation)
        windows = [(s, spec.window_pulses)]
        scan_len = spec.window_pulses
    elif spec.selection == "fixed":
        windows = [(spec.start_pulse, spec.window_pulses)]
    else:
        windows = [(s, spec.window_pulses) for s in range(0, P - spec.window_pulses + 1, spec.hop_pulses)]
        windows = windows[:spec.max_windows]
    timing["selection"] = time.perf_counter() - c0
    nw, N = len(windows), len(body_points)
    out = {k: np.full(shape, np.nan) for k, shape in {
        "start_s": (nw,), "length_s": (nw,), "centre_s": (nw,), "omega_eff": (nw, 3), "normal": (nw, 3),
        "cross_axis": (nw, 3), "omega_eff_truth": (nw,), "omega_eff_data": (nw,), "doppler_scale": (nw,),
        "cross_range_resolution": (nw,), "steadiness": (nw,), "contrast": (nw,), "contrast_unfocused": (nw,),
        "entropy": (nw,), "entropy_unfocused": (nw,), "scatterer_range": (nw, N),
        "scatterer_cross_range": (nw, N), "scatterer_doppler": (nw, N), "mean_track_range": (nw,)}.items()}
    out["view"] = np.zeros(nw, np.int8)
    out["omega_eff_data_reason"] = np.full(nw, "", dtype=object)
    out["image"] = np.zeros((nw, nfft, K), np.float32)
    times = {"autofocus": 0.0, "formation": 0.0, "truth": 0.0, "scaling": 0.0}
    for i, (s, n) in enumerate(windows):
        y = window_data(s, n)
        c0 = time.perf_counter()
        yf = comp.apply_phase(y, _autofocus(y, spec.autofocus))
        c1 = time.perf_counter()
        img0, img = _image(y, prf, spec, nfft), _image(yf, prf, spec, nfft)
        c2 = time.perf_counter()
        tr = truth.truth_from_motion(track, series, body_points, radar_position, wavelength, s, n)
        c3 = time.perf_counter()
        om, om_det = scaling.omega_from_chirp_rates(yf, prf, ranges, wavelength)
        times["autofocus"] += c1 - c0
        times["formation"] += c2 - c1
        times["truth"] += c3 - c2
        times["scaling"] += time.perf_counter() - c3
        mid = s + n // 2
        out["image"][i] = img
        vals = {"start_s": s / prf, "length_s": n / prf, "centre_s": float(t[mid]), "omega_eff": tr.omega_eff,
                "normal": tr.normal, "cross_axis": tr.cross_axis, "omega_eff_truth": tr.omega_eff_magnitude,
                "omega_eff_data": om, "doppler_scale": tr.doppler_scale,
                "cross_range_resolution": tr.cross_range_resolution, "steadiness": tr.steadiness,
                "contrast": metrics.contrast(img), "contrast_unfocused": metrics.contrast(img0),
                "entropy": metrics.shannon_entropy(img), "entropy_unfocused": metrics.shannon_entropy(img0),
                "scatterer_range": tr.range - mean_one[mid], "scatterer_cross_range": tr.cross_range,
                "scatterer_doppler": tr.doppler, "mean_track_range": mean_one[mid]}
        for k, v in vals.items():
            out[k][i] = v
        out["view"][i] = VIEW_CODES[tr.view]
        out["omega_eff_data_reason"][i] = om_det["reason"] or ""
    timing.update(times)
    out["doppler"] = formation.doppler_axis(nfft, prf)
    out["range"] = ranges
    # the window-selection plot: contrast against the window centre at the chosen length
    if scan_len is not None:
        c0 = time.perf_counter()
        hop = max(1, scan_len // 8)
        centres = np.arange(scan_len // 2, P - (scan_len - scan_len // 2) + 1, hop)
        aligned = window_data(0, P) if spec.selection != "max_contrast" else aligned
        scan = np.array([metrics.contrast(_image(comp.apply_phase(w, _autofocus(w, spec.autofocus, True)), prf,
                                                 spec, nfft))
                         for w in (aligned[c - scan_len // 2:c - scan_len // 2 + scan_len] for c in centres)])
        out["scan_time_s"], out["scan_contrast"] = centres / prf, scan
        timing["scan"] = time.perf_counter() - c0
    out["timing_s"] = timing
    return out


#: result-file variables of the ISAR product: name -> (dims, units, long name) (merged into shipsim.io.VARIABLES)
VARIABLES = {
    "isar_image": (("case", "isar_window", "isar_doppler", "isar_range"), "W",
                   "ISAR image |.|^2 after range alignment and autofocus (isar.range_alignment, isar.autofocus)"),
    "isar_doppler": (("isar_doppler",), "Hz", "Doppler of the ISAR image (positive = closing); cross-range = "
                                              "isar_doppler * isar_cross_range_scale"),
    "isar_range": (("isar_range",), "m", "ISAR image range: one-way range from the mean-track reference point at "
                                         "the window centre (isar_mean_track_range)"),
    "isar_window": (("isar_window",), "1", "ISAR window index"),
    "isar_scan": (("isar_scan",), "1", "index of the window-selection scan"),
    "isar_start": (("case", "isar_window"), "s", "start of the imaging window"),
    "isar_length": (("case", "isar_window"), "s", "length of the imaging window"),
    "isar_centre_time": (("case", "isar_window"), "s", "time of the window's centre pulse (the truth's instant)"),
    "isar_mean_track_range": (("case", "isar_window"), "m", "one-way range of the mean-track reference point at "
                                                            "the window centre"),
    "isar_omega_eff": (("case", "isar_window", "xyz"), "rad/s", "truth: effective rotation vector (earth frame), "
                                                                "the window's mean rotation less its part along "
                                                                "the line of sight"),
    "isar_normal": (("case", "isar_window", "xyz"), "1", "truth: image-plane normal Omega_eff / |Omega_eff|"),
    "isar_cross_axis": (("case", "isar_window", "xyz"), "1", "truth: cross-range axis Omega_eff x u / |Omega_eff|"),
    "isar_omega_eff_truth": (("case", "isar_window"), "rad/s", "truth: |Omega_eff|"),
    "isar_omega_eff_data": (("case", "isar_window"), "rad/s", "|Omega_eff| from the data (chirp rates against "
                                                              "range; NaN when it cannot be measured)"),
    "isar_omega_eff_data_reason": (("case", "isar_window"), "1", "why isar_omega_eff_data is NaN (empty where it "
                                                                 "has a value; shipsim.isar.scaling."
                                                                 "omega_from_chirp_rates)"),
    "isar_cross_range_scale": (("case", "isar_window"), "m/Hz", "truth: cross-range per Doppler lambda / (2 "
                                                                "|Omega_eff|)"),
    "isar_cross_range_scale_data": (("case", "isar_window"), "m/Hz", "cross-range per Doppler from the data's "
                                                                     "|Omega_eff|"),
    "isar_cross_range_resolution": (("case", "isar_window"), "m", "truth: lambda / (2 |Omega_eff| T)"),
    "isar_view": (("case", "isar_window"), "1", "truth: view type 0 top, 1 side, 2 oblique, 3 none (rotation "
                                                "along the line of sight)"),
    "isar_steadiness": (("case", "isar_window"), "1", "truth: std / mean of the rotation rate about the image "
                                                      "normal over the window"),
    "isar_contrast": (("case", "isar_window"), "1", "image contrast std(I) / mean(I) after autofocus"),
    "isar_contrast_unfocused": (("case", "isar_window"), "1", "image contrast before autofocus"),
    "isar_entropy": (("case", "isar_window"), "1", "image Shannon entropy [nats] after autofocus"),
    "isar_entropy_unfocused": (("case", "isar_window"), "1", "image Shannon entropy [nats] before autofocus"),
    "isar_scatterer_range": (("case", "isar_window", "scatterer"), "m", "truth: scatterer range relative to "
                                                                        "isar_mean_track_range at the centre"),
    "isar_scatterer_cross_range": (("case", "isar_window", "scatterer"), "m", "truth: scatterer cross-range "
                                                                              "(p - ref) . c"),
    "isar_scatterer_doppler": (("case", "isar_window", "scatterer"), "Hz", "truth: predicted Doppler 2 "
                                                                           "|Omega_eff| x / lambda"),
    "isar_scan_time": (("case", "isar_scan"), "s", "window-selection scan: window centre"),
    "isar_scan_contrast": (("case", "isar_scan"), "1", "window-selection scan: contrast of the window of the "
                                                       "chosen length centred there"),
}

#: stored as float32
FLOAT32 = ("isar_image",)


def result_arrays(products, wavelength):
    """The result-file arrays of the cases' ISAR products (a list of :func:`isar_case` dicts, one per case):
    (coordinates name -> values, data name -> array), windows and scans padded with NaN to the longest case."""
    nw = max(p["image"].shape[0] for p in products)
    ns = max(p.get("scan_time_s", np.zeros(0)).size for p in products)

    def pad(a, n, axis=0):
        a = np.asarray(a, float)
        extra = n - a.shape[axis]
        if extra <= 0:
            return a
        shape = list(a.shape)
        shape[axis] = extra
        return np.concatenate([a, np.full(shape, np.nan)], axis=axis)

    coords = {"isar_doppler": products[0]["doppler"], "isar_range": products[0]["range"],
              "isar_window": np.arange(nw)}
    if ns:
        coords["isar_scan"] = np.arange(ns)
    names = {"isar_start": "start_s", "isar_length": "length_s", "isar_centre_time": "centre_s",
             "isar_mean_track_range": "mean_track_range", "isar_omega_eff": "omega_eff", "isar_normal": "normal",
             "isar_cross_axis": "cross_axis", "isar_omega_eff_truth": "omega_eff_truth",
             "isar_omega_eff_data": "omega_eff_data", "isar_cross_range_resolution": "cross_range_resolution",
             "isar_steadiness": "steadiness", "isar_contrast": "contrast", "isar_contrast_unfocused":
             "contrast_unfocused", "isar_entropy": "entropy", "isar_entropy_unfocused": "entropy_unfocused",
             "isar_scatterer_range": "scatterer_range", "isar_scatterer_cross_range": "scatterer_cross_range",
             "isar_scatterer_doppler": "scatterer_doppler"}
    data = {k: np.stack([pad(p[v], nw) for p in products]) for k, v in names.items()}
    data["isar_image"] = np.stack([pad(p["image"], nw) for p in products]).astype(np.float32)
    data["isar_view"] = np.stack([pad(p["view"], nw) for p in products])
    data["isar_view"] = np.where(np.isnan(data["isar_view"]), VIEW_CODES["none"], data["isar_view"]).astype(np.int8)
    reason = np.full((len(products), nw), "no such window (a shorter case)", dtype=object)
    for c, p in enumerate(products):
        r = p.get("omega_eff_data_reason", np.full(p["image"].shape[0], "", dtype=object))
        reason[c, :len(r)] = [str(x) for x in r]
    data["isar_omega_eff_data_reason"] = reason
    with np.errstate(divide="ignore", invalid="ignore"):
        data["isar_cross_range_scale"] = wavelength / (2 * data["isar_omega_eff_truth"])
        data["isar_cross_range_scale_data"] = wavelength / (2 * data["isar_omega_eff_data"])
    if ns:
        data["isar_scan_time"] = np.stack([pad(p.get("scan_time_s", []), ns) for p in products])
        data["isar_scan_contrast"] = np.stack([pad(p.get("scan_contrast", []), ns) for p in products])
    return coords, data
