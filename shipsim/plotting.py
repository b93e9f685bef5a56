"""Figures (matplotlib, Agg backend), drawn from a result Dataset (:func:`shipsim.io.to_dataset`), so that
``shipsim plot results/x.nc`` redraws them from a saved file.

* :func:`spectrogram_figure` -- the paper's Figures 5/6 layout: pitch and roll series, then one micro-Doppler
  spectrogram per case (every case), the analytic micro-Doppler of the three scatterers of largest spread overlaid;
* :func:`radar_figure` -- range-time intensity and range-Doppler map of the first case;
* :func:`sea_figure` -- wave and encounter spectra; RAO amplitude and phase.
"""

from __future__ import annotations

import math

import numpy as np

from .choices import DOFS
from .io import atomic_write, check_writable


def pyplot():
    """matplotlib.pyplot on the Agg backend (imported when first needed; the figures of a run do not use it)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


#: resolution of the saved figures [dots per inch]
DPI = 110
#: PNG encoder options (PIL): zlib level 1 encodes the three figures of a run in about 0.09 s against 0.15 s at the
#: default level 6, for files about 1.1x larger
PNG_OPTIONS = {"compress_level": 1}
#: most major ticks per axis (fewer tick objects and labels to build, measure and draw; each costs ~1-2 ms)
MAX_TICKS = 5


def new_figure(figsize):
    """A matplotlib Figure on its own Agg canvas, without pyplot (no figure manager, nothing to close)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path, overwrite=False):
    """Save ``fig`` as PNG atomically (never over an existing file unless ``overwrite``); a pyplot figure is
    closed."""
    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=DPI, format="png", pil_kwargs=PNG_OPTIONS),
                            overwrite)
    finally:
        if getattr(fig.canvas, "manager", None) is not None:
            pyplot().close(fig)


def _light(ax, x=True, y=True):
    """At most :data:`MAX_TICKS` + 1 major ticks on the axes' x and/or y axis (round steps)."""
    from matplotlib.ticker import MaxNLocator

    for on, axis in ((x, ax.xaxis), (y, ax.yaxis)):
        if on:
            axis.set_major_locator(MaxNLocator(MAX_TICKS, steps=[1, 2, 2.5, 5, 10]))


def _title(ax, text):
    """The axes title (9 pt), placed at y = 1.0 explicitly: where matplotlib's automatic placement puts it when
    nothing is above the axes, without its measuring every y tick label of the axes on each draw."""
    ax.set_title(text, fontsize=9, y=1.0)


def _colorbar(fig, im, axes, label, vmin):
    """One colorbar for the image ``im`` and every axes in ``axes`` (a list: images on the same dB scale), in a
    slot cut from the right of each (the layout is fixed: no gridspec re-layout): right of the last axes, as tall
    as all of them together; ticks every 10 or 20 dB from ``vmin`` [dB] to 0."""
    boxes = [a.get_position() for a in axes]
    for a, box in zip(axes, boxes):
        a.set_position([box.x0, box.y0, box.width * 0.86, box.height])
    last = boxes[-1]
    y0, y1 = min(b.y0 for b in boxes), max(b.y1 for b in boxes)
    cax = fig.add_axes([last.x0 + last.width * 0.885, y0, last.width * 0.03, y1 - y0])
    step = 10.0 if vmin >= -40 else 20.0
    return fig.colorbar(im, cax=cax, label=label, ticks=np.arange(vmin, 0.0 + step / 2, step))


def _image(ax, x, y, c, vmin, cmap=None):
    """A regular-grid image c [len(y), len(x)] in dB on axes x, y (cell centres), 0 dB at the top of the scale."""
    dx = (x[-1] - x[0]) / max(len(x) - 1, 1) if len(x) > 1 else 1.0
    dy = (y[-1] - y[0]) / max(len(y) - 1, 1) if len(y) > 1 else 1.0
    ext = (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2)
    return ax.imshow(c, origin="lower", aspect="auto", extent=ext, vmin=vmin, vmax=0.0, cmap=cmap,
                     interpolation="nearest")


#: most pulses drawn per figure row (a long record is decimated in slow time for its figures)
MAX_ROWS = 4000


def _every(ds):
    """Slow-time step so a figure reads at most :data:`MAX_ROWS` pulses of a (lazily opened) result."""
    return max(1, -(-ds.sizes["slow_time"] // MAX_ROWS))


def _config(ds):
    import json

    return json.loads(ds.attrs["resolved_config_json"])


#: what the figures read from a result file: its variables, and the keys of its resolved scenario
FIGURE_VARIABLES = ("case", "slow_time", "range", "doppler", "frame", "motion", "spectrogram", "doppler_analytic",
                    "micro_doppler_extent", "echo_re", "echo_im")
FIGURE_CONFIG_KEYS = ("name", "seed", "sea.sea_state", "sea.heading_deg", "ship.speed_kn")


def check_result(ds, path):
    """Refuse a file the figures cannot draw, in one line naming ``path`` and what is missing or wrong (a NetCDF
    file of another program, a result with a variable removed, a damaged resolved-scenario attribute), before
    anything is drawn; returns the resolved scenario (dict). ``ds``: a Dataset or :class:`shipsim.io.ResultView`.
    Raises :class:`shipsim.errors.ShipsimError`."""
    import json

    from .errors import ShipsimError

    raw = ds.attrs.get("resolved_config_json")
    if raw is None:
        raise ShipsimError(f"{path}: not a shipsim result file (no resolved_config_json attribute)")
    try:
        cfg = json.loads(raw.decode() if isinstance(raw, bytes) else str(raw))
    except (ValueError, UnicodeDecodeError):
        raise ShipsimError(f"{path}: its resolved_config_json attribute is not JSON (a damaged or foreign "
                           "file)") from None
    if not isinstance(cfg, dict):
        raise ShipsimError(f"{path}: its resolved_config_json attribute is not a mapping (a damaged or foreign file)")
    for key in FIGURE_CONFIG_KEYS:
        node = cfg
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                raise ShipsimError(f"{path}: its resolved scenario (resolved_config_json) has no {key}: not a "
                                   "complete shipsim result")
            node = node[part]
    missing = [v for v in FIGURE_VARIABLES if v not in ds]
    if missing:
        raise ShipsimError(f"{path}: no {', '.join(missing)} variable{'s' if len(missing) > 1 else ''}: not a "
                           "complete shipsim result (the figures draw them)")
    return cfg


def _spec_panel(ax, ds, k, title, dyn_db=40.0, legend=True, xlabel=True):
    """Spectrogram of case ``k`` in dB relative to its own peak, the analytic micro-Doppler of the three
    scatterers of largest spread overlaid (white; named in a legend when ``legend``); the time axis labelled when
    ``xlabel``."""
    pw = ds["spectrogram"][k].values
    tf = ds["frame"].values
    g = -(-tf.size // MAX_ROWS)  # frames pooled per image column (max over the group: ridges stay visible)
    if g > 1:
        n = tf.size // g * g
        pw = pw[:, :n].reshape(pw.shape[0], -1, g).max(axis=2)
        tf = tf[:n].reshape(-1, g).mean(axis=1)
    p = 10 * np.log10(np.maximum(pw.astype(float), 1e-300))
    vmax = p.max()
    f = ds["doppler"].values
    im = _image(ax, tf, f, p - vmax, -dyn_db, "viridis")
    step = _every(ds)
    dop = ds["doppler_analytic"][k, ::step].values.astype(float)
    t = ds["slow_time"].values[::step]
    if dop.size and np.isfinite(dop).any():
        seen = np.isfinite(dop).any(axis=0)  # a point never visible has no spread (0), and no nanstd warning
        spread = np.zeros(dop.shape[1])
        spread[seen] = np.nanstd(dop[:, seen], axis=0)
        for n, j in enumerate(np.argsort(spread)[-3:]):
            ax.plot(t, dop[:, j], "w-", lw=0.5, alpha=0.8,
                    label="analytic micro-Doppler, 3 points of largest spread" if n == 0 else None)
        if legend:
            ax.legend(loc="upper right", fontsize=7, framealpha=0.4)
        lim = float(np.nanmax(np.abs(dop)))
    else:
        lim = float(f[-1])
    lim = min(float(f[-1]), max(2.0 * lim, 10.0))
    ax.set_ylim(-lim, lim)
    if xlabel:
        ax.set_xlabel("time [s]")
    ax.set_ylabel("Doppler [Hz]")
    _title(ax, title)
    _light(ax)
    return im


def spectrogram_figure(ds, path, overwrite=False):
    """(a) pitch and roll of the first case that has them, then one spectrogram panel per case."""
    cfg = _config(ds)
    names = [str(c) for c in ds["case"].values]
    dofs = [str(d) for d in ds["case_dofs"].values] if "case_dofs" in ds.coords else [""] * len(names)
    n = len(names)
    # a fixed layout: the layout engines cost more than the drawing itself (docs/benchmarks.md)
    # one time axis for every panel, its tick labels and label under the last panel only
    fig = new_figure((7.5, 2.6 * (1 + n)))
    axes = fig.subplots(1 + n, 1, squeeze=False, sharex=True)
    fig.subplots_adjust(left=0.1, right=0.97, bottom=0.45 / (1 + n), top=1 - 0.25 / (1 + n), hspace=0.42)
    axes = axes[:, 0]
    for a in axes[:-1]:
        a.tick_params(labelbottom=False)
    step = _every(ds)
    t = ds["slow_time"].values[::step]
    main = names.index("all") if "all" in names else 0
    mot = ds["motion"][main, :, ::step].values
    ax = axes[0]
    for d in ("pitch", "roll"):
        ax.plot(t, np.degrees(mot[DOFS.index(d)]), label=d)
    ax.set_xlim(float(t[0]), float(t[-1]))
    ax.set_ylabel("angle [deg]")
    _light(ax)
    ax.legend(loc="upper right", fontsize=8)
    sea = cfg["sea"]
    ss = f"sea state {sea['sea_state']}" if sea.get("hs_m") is None else f"Hs {sea['hs_m']} m"
    _title(ax, f"(a) pitch and roll (case '{names[main]}'), {ss}, heading {sea['heading_deg']:g} deg, "
                 f"seed {cfg['seed']}")
    ext = ds["micro_doppler_extent"].values
    for k, a in enumerate(axes[1:]):
        lab = chr(ord("b") + k)
        # the white lines are named once, in the first spectrogram's legend
        im = _spec_panel(a, ds, k, f"({lab}) micro-Doppler, case '{names[k]}' (DOFs {dofs[k].replace(',', ', ')});"
                                   f" analytic extent {ext[k]:.1f} Hz", legend=k == 0, xlabel=k == n - 1)
    _colorbar(fig, im, list(axes[1:]), "dB re. each case's peak", -40.0)  # one scale for every case
    box = axes[1].get_position()
    axes[0].set_position([box.x0, axes[0].get_position().y0, box.width, axes[0].get_position().height])
    return save_figure(fig, path, overwrite)


def radar_figure(ds, path, overwrite=False):
    """Range-time intensity and range-Doppler map of the first case."""
    name = str(ds["case"].values[0])
    fig = new_figure((10, 3.6))
    axes = fig.subplots(1, 2)
    fig.subplots_adjust(left=0.07, right=0.975, bottom=0.15, top=0.9, wspace=0.22)
    step = _every(ds)
    e = ds["echo_re"][0, ::step].values.astype(float) ** 2 + ds["echo_im"][0, ::step].values.astype(float) ** 2
    p = 10 * np.log10(e + 1e-300)
    r = ds["range"].values
    im = _image(axes[0], r, ds["slow_time"].values[::step], p - p.max(), -60.0)
    moving = "range_gate_offset" in ds and float(np.max(np.abs(ds["range_gate_offset"].values))) > 0
    axes[0].set_xlabel("range in the gate that follows the ship [m] (at t = 0)" if moving else "range [m]")
    axes[0].set_ylabel("time [s]")
    _title(axes[0], f"range-time intensity, case '{name}'")
    _light(axes[0])
    if "range_doppler" in ds:
        pw = ds["range_doppler"].values[0].astype(float)
        q = 10 * np.log10(pw + 1e-300)
        im = _image(axes[1], r, ds["rd_doppler"].values, q - q.max(), -60.0)
        axes[1].set_xlabel("range [m]")
        axes[1].set_ylabel("Doppler [Hz]")
        _title(axes[1], f"range-Doppler, first {pw.shape[0]} pulses")
        _light(axes[1])
        _colorbar(fig, im, list(axes), "dB re. each map's peak", -60.0)  # one scale for both maps
    else:
        axes[1].set_axis_off()
        _colorbar(fig, im, [axes[0]], "dB re. peak", -60.0)
    return save_figure(fig, path, overwrite)


def sea_figure(spectrum, speed, chi, rao, path, overwrite=False):
    """Wave spectrum and encounter spectrum; RAO amplitude and phase of heave, roll, pitch, yaw. ``speed`` [m/s],
    ``chi`` encounter angle [rad]."""
    return save_figure(_sea_figure(spectrum, speed, chi, rao), path, overwrite)


def _sea_figure(spectrum, speed, chi, rao):
    """The Figure of :func:`sea_figure`."""
    from .sea.encounter import encounter_spectrum

    lo, hi = spectrum.frequency_range(2e-3)
    hi = 1.5 * hi
    w = np.linspace(0.01, hi, 2000)
    fig = new_figure((12, 3.4))
    axes = fig.subplots(1, 3)
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.15, top=0.9, wspace=0.28)
    axes[0].plot(w, spectrum(w), label="S(omega)")
    es = encounter_spectrum(spectrum, speed, chi, edges=np.linspace(0, max(hi, 0.1), 400))
    axes[0].step(es.centers, es.density, where="mid", label="S(omega_e) (binned, folded)")
    axes[0].set_xlabel("frequency [rad/s]")
    axes[0].set_ylabel("S [m^2 s/rad]")
    axes[0].legend(fontsize=8)
    _title(axes[0], f"{spectrum.kind} Hs={spectrum.hs:g} m, U={speed:.2f} m/s, chi={math.degrees(chi):g} deg")
    h = rao(w, chi, speed)
    for d in ("heave", "roll", "pitch", "yaw"):
        scale = 1.0 if d == "heave" else 180 / math.pi
        axes[1].plot(w, np.abs(h[d]) * scale, label=f"{d} [{'m/m' if d == 'heave' else 'deg/m'}]")
        axes[2].plot(w, np.degrees(np.angle(h[d])), label=d)
    axes[1].set_xlabel("wave frequency [rad/s]")
    axes[1].set_ylabel("|RAO|")
    axes[1].legend(fontsize=8)
    _title(axes[1], "RAO amplitude")
    axes[2].set_xlabel("wave frequency [rad/s]")
    axes[2].set_ylabel("phase [deg]")
    _title(axes[2], "RAO phase (to the crest at the reference point)")
    for a in axes:
        _light(a)
    return fig


def figure_files(name, out):
    """The figure files of a run named ``name`` in folder ``out``: dict kind -> path."""
    return {"spectrograms": out / f"{name}_spectrograms.png", "radar": out / f"{name}_radar.png",
            "sea": out / f"{name}_sea.png"}


def all_figures(ds, out, overwrite=False, spectrum=None, rao=None):
    """Draw every figure of a result Dataset into ``out``; the sea figure rebuilds the spectrum and RAOs from the
    stored config when not given. Returns the paths (every file is refused up front when it exists and
    ``overwrite`` is False, before any is drawn)."""
    from pathlib import Path

    cfg = _config(ds)
    files = figure_files(cfg["name"], Path(out))
    spec_s, rao_s, speed, chi = _sea_inputs(cfg, ds.attrs, need=spectrum is None or rao is None)
    spectrum = spectrum if spectrum is not None else spec_s
    rao = rao if rao is not None else rao_s

    def sea():
        sea_figure(spectrum, speed, chi, rao, files["sea"], overwrite)

    return _draw(ds, files, overwrite, sea)


def _sea_inputs(cfg, attrs, need=True):
    """(spectrum, RAOs, ship speed [m/s], encounter angle [rad]) of a result: the speed and angle from the file's
    SI attributes (``ship_speed_m_s``, ``encounter_angle_rad``), the spectrum and RAOs rebuilt from its stored
    resolved config when ``need`` (:func:`shipsim.pipeline.build.sea_inputs`; else None)."""
    if need or "ship_speed_m_s" not in attrs or "encounter_angle_rad" not in attrs:
        from .pipeline.build import sea_inputs

        spectrum, rao, speed, chi = sea_inputs(cfg)
        return (spectrum, rao, speed, chi) if need else (None, None, speed, chi)
    return None, None, float(attrs["ship_speed_m_s"]), float(attrs["encounter_angle_rad"])


def _draw(ds, files, overwrite, sea):
    """The three figures, one after the other (each existing file refused before any is drawn)."""
    for p in files.values():
        check_writable(p, overwrite)
    spectrogram_figure(ds, files["spectrograms"], overwrite)
    radar_figure(ds, files["radar"], overwrite)
    sea()
    return files


def clutter_figure(rows, path, overwrite=False):
    """Spectrograms with sea clutter off and on side by side: ``rows`` a list of (label, Dataset off, Dataset on)
    (case 0 of each is drawn)."""
    n = len(rows)
    fig = new_figure((11.0, 2.6 * n))
    axes = fig.subplots(n, 2, squeeze=False)
    fig.subplots_adjust(left=0.07, right=0.97, bottom=0.35 / n, top=1 - 0.3 / n, hspace=0.6, wspace=0.25)
    for i, (label, off, on) in enumerate(rows):
        for j, (ds, what) in enumerate(((off, "clutter off"), (on, "clutter on"))):
            im = _spec_panel(axes[i, j], ds, 0, f"({chr(ord('a') + 2 * i + j)}) {label}, {what}")
            _colorbar(fig, im, [axes[i, j]], "dB re. peak", -40.0)
    return save_figure(fig, path, overwrite)
