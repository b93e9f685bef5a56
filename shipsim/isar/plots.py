"""ISAR figures: each image with its scatterers' predicted positions overlaid, the window-selection plot (contrast
against time, with the truth's |Omega_eff|), and the image sequence of a record. matplotlib is imported inside the
functions (through :mod:`shipsim.plotting`'s canvas helpers); files are written atomically, never over an existing
one without ``overwrite``.

The figures read the result-file arrays (:func:`shipsim.isar.product.result_arrays`, or the same names read from a
result file): range [m] from the mean-track reference point, cross-range [m] = Doppler x the truth's
lambda / (2 |Omega_eff|).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .truth import VIEW_TYPES


def figure_names(name, out, case_names, num_windows, fmt="png"):
    """The ISAR figure files of a result ``name`` in folder ``out``, format ``fmt`` (png, pdf, svg): dict key ->
    Path."""
    out = Path(out)
    files = {}
    for c in case_names:
        files[f"image_{c}"] = out / f"{name}_isar_{c}.{fmt}"
        files[f"selection_{c}"] = out / f"{name}_isar_selection_{c}.{fmt}"
        if num_windows > 1:
            files[f"sequence_{c}"] = out / f"{name}_isar_sequence_{c}.{fmt}"
    return files


def _db(power, dynamic_db):
    p = np.asarray(power, float)
    top = np.nanmax(p)
    return 10 * np.log10(np.maximum(p, top * 10 ** (-dynamic_db / 10)) / top) if top > 0 else np.zeros_like(p)


def draw_image(ax, data, coords, c, w, dynamic_db=40.0, overlay=True, labels=True):
    """Draw the ISAR image of window ``w`` of case index ``c`` on the matplotlib axes ``ax``; returns the
    ``pcolormesh`` (for a colorbar).

    ``data`` and ``coords``: the result-file arrays (:func:`shipsim.isar.product.result_arrays`, or the same names
    read from a result file): ``data["isar_image"]`` power [W] [case, window, doppler D, range R],
    ``data["isar_cross_range_scale"]`` [m/Hz] [case, window] (NaN: no rotation across the line of sight),
    ``data["isar_scatterer_range"]`` and ``data["isar_scatterer_cross_range"]`` [m] [case, window, scatterer];
    ``coords["isar_range"]`` [m] [R] (from the mean-track reference point) and ``coords["isar_doppler"]`` [Hz] [D].
    Shown in dB re the image's peak, clipped ``dynamic_db`` [dB] below it; range across, cross-range [m] = Doppler
    x the truth's scale up (Doppler [Hz] where the scale is NaN), the cross-range axis limited to +-1.3 x the
    scatterers' predicted extent (at least +-5 m, within the image). ``overlay``: the scatterers' predicted
    (range, cross-range) as red circles. ``labels``: the axis labels."""
    img = data["isar_image"][c, w]
    scale = data["isar_cross_range_scale"][c, w]
    rng = coords["isar_range"]
    dop = coords["isar_doppler"]
    if not np.isfinite(scale):  # no rotation across the line of sight: Doppler [Hz]
        y, ylab = dop, "Doppler [Hz]"
    else:
        y, ylab = dop * scale, "cross-range [m] (truth scale)"
    from ..plotting import CMAP

    mesh = ax.pcolormesh(rng, y, _db(img, dynamic_db), shading="auto", cmap=CMAP, vmin=-dynamic_db, vmax=0,
                         rasterized=True)
    if overlay and np.isfinite(scale):
        ax.plot(data["isar_scatterer_range"][c, w], data["isar_scatterer_cross_range"][c, w], "o", mfc="none",
                mec="r", ms=4, mew=0.7, label="predicted (truth)")
    ext = np.abs(data["isar_scatterer_cross_range"][c, w])
    if np.isfinite(scale) and np.isfinite(ext).any():
        lim = max(5.0, 1.3 * float(np.nanmax(ext)))
        ax.set_ylim(max(-lim, y.min()), min(lim, y.max()))
    if labels:
        ax.set_xlabel("range from the mean track [m]")
        ax.set_ylabel(ylab)
    return mesh


def image_figure(data, coords, c, w, case_name, path, overwrite=False, dynamic_db=40.0):
    """The image of window ``w`` of case index ``c`` (dB, ``dynamic_db`` shown) with the scatterers' predicted
    (range, cross-range) overlaid; title: window, view type, |Omega_eff| truth and from the data, contrast before
    and after autofocus."""
    from ..plotting import new_figure, save_figure

    fig = new_figure((6.4, 5.0))
    ax = fig.add_subplot(1, 1, 1)
    mesh = draw_image(ax, data, coords, c, w, dynamic_db)
    fig.colorbar(mesh, ax=ax, label="dB re the image's peak")
    view = VIEW_TYPES[int(data["isar_view"][c, w])]
    om, od = data["isar_omega_eff_truth"][c, w], data["isar_omega_eff_data"][c, w]
    ax.set_title(f"{case_name}: {data['isar_start'][c, w]:.2f} s + {data['isar_length'][c, w]:.2f} s, {view} view\n"
                 f"|Omega_eff| {om:.4f} rad/s (data {od:.4f}); contrast {data['isar_contrast_unfocused'][c, w]:.1f}"
                 f" -> {data['isar_contrast'][c, w]:.1f} by autofocus", fontsize=9)
    ax.legend(loc="upper right", fontsize=8)
    return save_figure(fig, path, overwrite)


def selection_figure(data, c, case_name, path, overwrite=False, omega_t=None):
    """Window selection: contrast of the window of the chosen length against its centre time, the chosen window
    shaded, and (``omega_t`` = (t [s], |Omega_eff(t)| [rad/s]), optional) the truth's effective rotation rate."""
    from ..plotting import new_figure, save_figure

    fig = new_figure((7.0, 3.6))
    ax = fig.add_subplot(1, 1, 1)
    if "isar_scan_time" in data:
        ok = np.isfinite(data["isar_scan_time"][c])
        ax.plot(data["isar_scan_time"][c][ok], data["isar_scan_contrast"][c][ok], "-", color="C0", lw=1.2,
                label="contrast")
    for w in range(data["isar_start"].shape[1]):
        s, n = data["isar_start"][c, w], data["isar_length"][c, w]
        if np.isfinite(s):
            ax.axvspan(s, s + n, color="C1", alpha=0.25, lw=0, label="chosen window" if w == 0 else None)
    ax.set_xlabel("window centre time [s]")
    ax.set_ylabel("image contrast [-]")
    if omega_t is not None:
        ax2 = ax.twinx()
        ax2.plot(omega_t[0], omega_t[1], color="C2", lw=0.8, label="|Omega_eff| (truth)")
        ax2.set_ylabel("|Omega_eff| [rad/s]")
        ax2.legend(loc="upper right", fontsize=8)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"{case_name}: imaging-time selection", fontsize=9)
    return save_figure(fig, path, overwrite)


def sequence_figure(data, coords, c, case_name, path, overwrite=False, max_panels=12, dynamic_db=35.0):
    """The image sequence of a record (up to ``max_panels`` windows, evenly chosen), each with its predictions."""
    from ..plotting import new_figure, save_figure

    ws = [w for w in range(data["isar_start"].shape[1]) if np.isfinite(data["isar_start"][c, w])]
    if len(ws) > max_panels:
        ws = [ws[int(round(i))] for i in np.linspace(0, len(ws) - 1, max_panels)]
    cols = min(4, len(ws))
    rows = int(math.ceil(len(ws) / cols))
    fig = new_figure((3.0 * cols + 0.6, 2.6 * rows))
    axs = []
    for i, w in enumerate(ws):
        ax = fig.add_subplot(rows, cols, i + 1)
        axs.append(ax)
        mesh = draw_image(ax, data, coords, c, w, dynamic_db, labels=False)
        ax.set_title(f"t = {data['isar_centre_time'][c, w]:.1f} s, {VIEW_TYPES[int(data['isar_view'][c, w])]}",
                     fontsize=8)
        ax.tick_params(labelsize=7)
    if axs:
        fig.colorbar(mesh, ax=axs, label="dB re each image's peak", fraction=0.03)
    fig.suptitle(f"{case_name}: ISAR sequence (range [m] across, cross-range [m] up)", fontsize=9)
    return save_figure(fig, path, overwrite)


def run_figures(result, out, overwrite=False):
    """The ISAR figures of an in-memory run (:class:`shipsim.pipeline.run.RunResult` whose cases carry their ISAR
    products), with the truth's |Omega_eff(t)| in the selection plot (``shipsim run`` with ``isar.enabled``)."""
    from .truth import omega_eff_samples
    from .product import result_arrays

    from ..plotting import figure_options

    coords, data = result_arrays([c.isar for c in result.cases], result.radar.wavelength)
    omega_t = [omega_eff_samples(result.plan, c.motion, c.motion_rate) for c in result.cases]
    pr = result.plan.products
    with figure_options(pr.figure_dpi):
        return isar_figures(data, coords, result.plan.case_names, result.plan.name, out, overwrite, omega_t,
                            fmt=pr.figure_format)


def isar_figures(data, coords, case_names, name, out, overwrite=False, omega_t=None, fmt="png"):
    """Every ISAR figure of a result: the first window's image per case, the selection plot, and the sequence
    when there are several windows, in format ``fmt``. ``omega_t``: optional per-case list of (t,
    |Omega_eff(t)|). Returns the files written (:func:`figure_names`)."""
    nw = data["isar_start"].shape[1]
    files = figure_names(name, out, case_names, nw, fmt)
    for c, cname in enumerate(case_names):
        image_figure(data, coords, c, 0, cname, files[f"image_{cname}"], overwrite)
        selection_figure(data, c, cname, files[f"selection_{cname}"], overwrite,
                         None if omega_t is None else omega_t[c])
        if nw > 1:
            sequence_figure(data, coords, c, cname, files[f"sequence_{cname}"], overwrite)
    return files
