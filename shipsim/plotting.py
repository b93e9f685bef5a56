"""Figures (matplotlib, Agg backend), drawn from a result Dataset (:func:`shipsim.io.to_dataset`), so that
``shipsim plot results/x.nc`` redraws them from a saved file.

* :func:`spectrogram_figure` -- the paper's Figures 5/6 layout: pitch and roll series, then one micro-Doppler
  spectrogram per case (every case), the analytic micro-Doppler of the three scatterers of largest spread overlaid;
* :func:`radar_figure` -- range-time intensity and range-Doppler map of the first case;
* :func:`sea_figure` -- wave and encounter spectra; RAO amplitude and phase.
"""

from __future__ import annotations

import contextvars
import math
from contextlib import contextmanager

import numpy as np

from .choices import DOFS, FIGURE_FORMATS
from .io import atomic_write, check_writable


def pyplot():
    """matplotlib.pyplot on the Agg backend (imported when first needed; the figures of a run do not use it)."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


#: default resolution of the saved raster figures [dots per inch] (``outputs.figure_dpi``, ``shipsim plot --dpi``)
DPI = 150
#: figure file formats: PNG (raster, at the dpi), PDF and SVG (vector; their images embedded at the dpi)
FORMATS = FIGURE_FORMATS
#: the colour map of every image (perceptually uniform; docs/results.md)
CMAP = "viridis"
#: PNG encoder options (PIL): zlib level 1 encodes the three figures of a run in about 0.09 s against 0.15 s at the
#: default level 6, for files about 1.1x larger
PNG_OPTIONS = {"compress_level": 1}
#: most major ticks per axis (fewer tick objects and labels to build, measure and draw; each costs ~1-2 ms)
MAX_TICKS = 5

#: the dpi of the figures being drawn (a context variable: thread-safe)
_DPI = contextvars.ContextVar("shipsim_figure_dpi", default=None)


@contextmanager
def figure_options(dpi=None):
    """Draw the figures inside the ``with`` at ``dpi`` [dots per inch] (None: :data:`DPI`); the format follows
    each file's suffix (:data:`FORMATS`)."""
    tok = _DPI.set(None if dpi is None else int(dpi))
    try:
        yield
    finally:
        _DPI.reset(tok)


def figure_dpi():
    """The dpi of the figures being drawn [dots per inch]."""
    v = _DPI.get()
    return DPI if v is None else v


def check_format(fmt, where="--format"):
    """``fmt`` if it is one of :data:`FORMATS`, else a one-line :class:`shipsim.errors.ShipsimError`."""
    from .errors import ShipsimError

    if fmt not in FORMATS:
        raise ShipsimError(f"{where}: must be one of {list(FORMATS)}, got {fmt!r}")
    return fmt


def new_figure(figsize, layout="constrained"):
    """A matplotlib Figure on its own Agg canvas, without pyplot (no figure manager, nothing to close), laid out
    by matplotlib's constrained layout (titles, labels and colour bars are never cut or overlapped)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=figsize, dpi=figure_dpi(), layout=layout)
    FigureCanvasAgg(fig)
    return fig


def margins(fig, left, right, bottom, top, hspace=0.0, wspace=0.0, rows=1, cols=1):
    """Grid parameters (``left``, ``right``, ``bottom``, ``top`` as fractions of the figure, ``hspace``,
    ``wspace`` as fractions of the mean axes height and width) for fixed margins and gaps given in inches: the
    run's own figures are laid out so (their text is known; matplotlib's constrained layout measures every
    label on every draw, about a third of a figure's time), and tests/test_figures.py checks that no text of
    theirs leaves the figure or runs into another axes."""
    w, h = fig.get_size_inches()
    aw = (w - left - right - wspace * (cols - 1)) / cols  # axes width [in]
    ah = (h - bottom - top - hspace * (rows - 1)) / rows
    return {"left": left / w, "right": 1 - right / w, "bottom": bottom / h, "top": 1 - top / h,
            "hspace": hspace / ah, "wspace": wspace / aw}


def fit_left(fig, axes, least_in):
    """Widen the left margin of the grid of ``axes`` (one gridspec) to hold their y tick labels and y labels,
    at least ``least_in`` [in]: the y axes' text is measured once on the figure's renderer (a few ms, no draw),
    so a sea state whose angles print as "-0.0002" gets the room it needs."""
    r = fig.canvas.get_renderer()
    need = max(ax.bbox.x0 - ax.yaxis.get_tightbbox(r).x0 for ax in axes) / fig.dpi + 0.1  # [in]
    if need > least_in:
        gs = axes[0].get_gridspec()
        gs.update(left=need / fig.get_size_inches()[0])
        for ax in fig.axes:  # GridSpec.update moves only pyplot's figures' axes
            spec = ax.get_subplotspec() if hasattr(ax, "get_subplotspec") else None
            if spec is not None and spec.get_gridspec() is gs:
                ax.set_position(spec.get_position(fig))


def fit_titles(fig, least_pt=6.0):
    """Fit every axes title of ``fig`` into its axes' width (a user's long case name in it): a title wider than
    its axes is set smaller, down to ``least_pt`` [pt], and, still too wide, cut with an ellipsis (so it never
    leaves the figure or runs into a colour bar). Titles that fit are not touched; each is measured once on the
    figure's renderer (no draw)."""
    r = fig.canvas.get_renderer()
    for ax in fig.axes:
        t = ax.title
        text = t.get_text()
        if not text or not ax.get_visible():
            continue
        avail = ax.bbox.width
        width = t.get_window_extent(r).width
        if width <= avail:
            continue
        t.set_fontsize(max(least_pt, t.get_fontsize() * avail / width * 0.98))
        for _ in range(8):  # each cut keeps the share of the text that fits: two or three are enough
            width = t.get_window_extent(r).width
            if width <= avail or len(text) <= 4:
                break
            text = text[:max(3, int(len(text) * avail / width) - 2)].rstrip()
            t.set_text(text + "\u2026")


def save_figure(fig, path, overwrite=False):
    """Save ``fig`` atomically (never over an existing file unless ``overwrite``) in the format of the file's
    suffix (:data:`FORMATS`; PNG otherwise) at :func:`figure_dpi`; a pyplot figure is closed."""
    from pathlib import Path

    fmt = Path(path).suffix.lstrip(".").lower()
    fmt = fmt if fmt in FORMATS else "png"
    kw = {"pil_kwargs": PNG_OPTIONS} if fmt == "png" else {"metadata": {"Creator": "shipsim"}}
    try:
        return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=figure_dpi(), format=fmt, **kw), overwrite)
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
    """The axes title (9 pt)."""
    ax.set_title(text, fontsize=9)


def _colorbar(fig, im, axes, label, vmin, cax=None):
    """One colour bar for the image ``im`` and every axes in ``axes`` (a list: images on the same dB scale, one
    reference), or in ``cax``; ticks every 10 or 20 dB from ``vmin`` [dB] to 0."""
    step = 10.0 if vmin >= -40 else 20.0
    ticks = np.arange(vmin, 0.0 + step / 2, step)
    if cax is not None:
        return fig.colorbar(im, cax=cax, label=label, ticks=ticks)
    return fig.colorbar(im, ax=axes, label=label, ticks=ticks, fraction=0.05, pad=0.02)


def _image(ax, x, y, c, vmin, cmap=CMAP):
    """A regular-grid image c [len(y), len(x)] in dB on axes x, y (cell centres), 0 dB at the top of the scale."""
    dx = (x[-1] - x[0]) / max(len(x) - 1, 1) if len(x) > 1 else 1.0
    dy = (y[-1] - y[0]) / max(len(y) - 1, 1) if len(y) > 1 else 1.0
    ext = (x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2)
    return ax.imshow(c, origin="lower", aspect="auto", extent=ext, vmin=vmin, vmax=0.0, cmap=cmap,
                     interpolation="nearest")


def signal_extent(f, p_db, analytic=None, floor_db=-30.0, margin=0.25, least=5.0):
    """Half-width [Hz] of a Doppler axis zoomed to the signal: the largest |f| [Hz] of the rows of ``p_db`` (dB
    re its peak, [len(f), ...]) above ``floor_db`` and of the finite ``analytic`` micro-Doppler [Hz], plus
    ``margin`` of it and two bins, at least ``least`` [Hz] and at most the axis (|f| <= PRF/2)."""
    f = np.asarray(f, float)
    top = float(np.max(np.abs(f))) if f.size else least
    rows = np.asarray(p_db).reshape(f.size, -1).max(axis=1) > floor_db if f.size else np.zeros(0, bool)
    lim = float(np.max(np.abs(f[rows]))) if rows.any() else 0.0
    if analytic is not None:
        a = np.asarray(analytic, float)
        if np.isfinite(a).any():
            lim = max(lim, float(np.nanmax(np.abs(a))))
    df = float(f[1] - f[0]) if f.size > 1 else 0.0
    return float(min(top, max(least, lim * (1 + margin) + 2 * df)))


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


def _spec_db(ds, k):
    """(power [dB] [F, T'], frame times [s] [T']) of case ``k``'s spectrogram, frames pooled to at most
    :data:`MAX_ROWS` image columns (max over each group: ridges stay visible)."""
    pw = ds["spectrogram"][k].values
    tf = ds["frame"].values
    g = -(-tf.size // MAX_ROWS)
    if g > 1:
        n = tf.size // g * g
        pw = pw[:, :n].reshape(pw.shape[0], -1, g).max(axis=2)
        tf = tf[:n].reshape(-1, g).mean(axis=1)
    return 10 * np.log10(np.maximum(pw.astype(float), 1e-300)), tf


def _analytic(ds, k):
    """(slow time [s], analytic micro-Doppler [Hz] [P', N]) of case ``k``, decimated to :data:`MAX_ROWS`."""
    step = _every(ds)
    # the case's whole [P, N] read, then decimated: a strided read of the file is about twice as slow
    return ds["slow_time"].values[::step], ds["doppler_analytic"][k].values[::step].astype(float)


def _case_arrays(ds, ks):
    """{k: (:func:`_spec_db`, :func:`_analytic`)} of cases ``ks``: each read from the file once per figure."""
    return {k: (_spec_db(ds, k), _analytic(ds, k)) for k in ks}


def _spec_panel(ax, ds, k, arrays, title, dyn_db=40.0, legend=True, xlabel=True, ref_db=None, lim=None):
    """Spectrogram of case ``k`` in dB relative to ``ref_db`` (default: its own peak), the analytic micro-Doppler
    of the three scatterers of largest spread overlaid (white; named in a legend when ``legend``); the Doppler
    axis +-``lim`` [Hz] (default: zoomed to this case's signal, :func:`signal_extent`); the time axis labelled
    when ``xlabel``; ``arrays``: the case's :func:`_case_arrays` entry. Returns the image."""
    (p, tf), (t, dop) = arrays
    ref = float(p.max()) if ref_db is None else float(ref_db)
    f = ds["doppler"].values
    im = _image(ax, tf, f, p - ref, -dyn_db)
    if dop.size and np.isfinite(dop).any():
        seen = np.isfinite(dop).any(axis=0)  # a point never visible has no spread (0), and no nanstd warning
        spread = np.zeros(dop.shape[1])
        spread[seen] = np.nanstd(dop[:, seen], axis=0)
        for n, j in enumerate(np.argsort(spread)[-3:]):
            ax.plot(t, dop[:, j], "w-", lw=0.5, alpha=0.8,
                    label="analytic micro-Doppler, 3 points of largest spread" if n == 0 else None)
        if legend:
            ax.legend(loc="upper right", fontsize=7, framealpha=0.4)
    if lim is None:
        lim = signal_extent(f, p - p.max(), dop, floor_db=-dyn_db / 2)
    ax.set_ylim(-lim, lim)
    if xlabel:
        ax.set_xlabel("time [s]")
    ax.set_ylabel("Doppler [Hz]")
    _title(ax, title)
    _light(ax)
    return im


def _common_scale(ds, ks, dyn_db, arrays):
    """(reference [dB], Doppler half-width [Hz]) shared by the panels of cases ``ks``: the largest spectrogram
    cell of them all, and the widest of their signal extents (:func:`signal_extent`); ``arrays``: their
    :func:`_case_arrays`."""
    f = ds["doppler"].values
    ref, lim = -np.inf, 0.0
    for k in ks:
        (p, _), (_, dop) = arrays[k]
        ref = max(ref, float(p.max()))
        lim = max(lim, signal_extent(f, p - p.max(), dop, floor_db=-dyn_db / 2))
    return ref, lim


def spectrogram_figure(ds, path, overwrite=False):
    """(a) pitch and roll of the first case that has them, then one spectrogram panel per case, on one Doppler
    axis and one dB reference (the largest cell of all the cases, said in the colour bar)."""
    return save_figure(_spectrogram_figure(ds), path, overwrite)


def _spectrogram_figure(ds, dyn_db=40.0):
    """The Figure of :func:`spectrogram_figure`."""
    cfg = _config(ds)
    names = [str(c) for c in ds["case"].values]
    dofs = [str(d) for d in ds["case_dofs"].values] if "case_dofs" in ds.coords else [""] * len(names)
    n = len(names)
    fig = new_figure((7.5, 2.3 * (1 + n) + 0.4), layout=None)
    gs = fig.add_gridspec(1 + n, 2, width_ratios=[1, 0.025],
                          **margins(fig, 0.75, 0.7, 0.5, 0.3, hspace=0.38, wspace=0.12, rows=1 + n, cols=2))
    axes = [fig.add_subplot(gs[0, 0])]
    axes += [fig.add_subplot(gs[i, 0], sharex=axes[0]) for i in range(1, 1 + n)]
    for a in axes[:-1]:
        a.tick_params(labelbottom=False)
    step = _every(ds)
    t = ds["slow_time"].values[::step]
    main = names.index("all") if "all" in names else next(
        (k for k, d in enumerate(dofs) if "pitch" in d or "roll" in d), 0)  # the first case that has them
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
    arrays = _case_arrays(ds, range(n))
    ref, lim = _common_scale(ds, range(n), dyn_db, arrays)
    win = ds.attrs.get("spectrogram_window_pulses")
    prf = ds.attrs.get("prf_hz")
    wtxt = f", window {int(win)} pulses ({int(win) / float(prf):.3g} s)" if win is not None and prf else ""
    for k, a in enumerate(axes[1:]):
        lab = chr(ord("b") + k)
        # the white lines are named once, in the first spectrogram's legend
        title = (f"({lab}) micro-Doppler, case '{names[k]}' (DOFs {dofs[k].replace(',', ', ')}); analytic extent "
                 f"{ext[k]:.1f} Hz{wtxt if k == 0 else ''}")
        im = _spec_panel(a, ds, k, arrays[k], title, dyn_db=dyn_db, legend=k == 0, xlabel=k == n - 1, ref_db=ref,
                         lim=lim)
    _colorbar(fig, im, None, "dB re max of all cases", -dyn_db, cax=fig.add_subplot(gs[1:, 1]))
    fit_left(fig, axes, 0.75)
    fit_titles(fig)
    return fig


def radar_figure(ds, path, overwrite=False):
    """Range-time intensity and range-Doppler map of the first case."""
    return save_figure(_radar_figure(ds), path, overwrite)


def _radar_figure(ds):
    """The Figure of :func:`radar_figure`: each map on its own colour bar (dB re its own peak); the range-Doppler
    map zoomed to the signal's Doppler extent (cells within 40 dB of the peak and the analytic micro-Doppler of
    the coherent interval) with a margin."""
    name = str(ds["case"].values[0])
    fig = new_figure((11, 3.8), layout=None)
    # fixed boxes [in]: map, its colour bar, a gap for that bar's labels and the next map's, map, colour bar
    left, bottom, height, width, bar, gap, space = 0.75, 0.55, 2.9, 3.78, 0.15, 0.12, 1.35
    w_in, h_in = fig.get_size_inches()
    x_map = (left, left + width + gap + bar + space)
    axes = [fig.add_axes((x / w_in, bottom / h_in, width / w_in, height / h_in)) for x in x_map]
    caxes = [fig.add_axes(((x + width + gap) / w_in, bottom / h_in, bar / w_in, height / h_in)) for x in x_map]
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
    _colorbar(fig, im, None, "dB re its peak", -60.0, cax=caxes[0])
    if "range_doppler" in ds:
        pw = ds["range_doppler"].values[0].astype(float)
        q = 10 * np.log10(pw + 1e-300)
        fd = ds["rd_doppler"].values
        im = _image(axes[1], r, fd, q - q.max(), -60.0)
        dop = ds["doppler_analytic"][0, :fd.size].values.astype(float)  # the coherent interval's pulses
        lim = signal_extent(fd, q - q.max(), dop, floor_db=-40.0)  # q [rd_doppler, range]
        axes[1].set_ylim(-lim, lim)
        axes[1].set_xlabel("range [m]")
        axes[1].set_ylabel("Doppler [Hz]")
        _title(axes[1], f"range-Doppler, first {pw.shape[0]} pulses (zoomed: +-{lim:.0f} of +-{fd.max():.0f} Hz)")
        _light(axes[1])
        _colorbar(fig, im, None, "dB re its peak", -60.0, cax=caxes[1])
    else:
        axes[1].set_axis_off()
        caxes[1].set_axis_off()
    fit_titles(fig)
    return fig


def sea_figure(spectrum, speed, chi, rao, path, overwrite=False):
    """Wave spectrum and encounter spectrum; RAO amplitude and phase of heave, roll, pitch, yaw. ``speed`` [m/s],
    ``chi`` encounter angle [rad]."""
    return save_figure(_sea_figure(spectrum, speed, chi, rao), path, overwrite)


def _sea_figure(spectrum, speed, chi, rao):
    """The Figure of :func:`sea_figure`."""
    from .sea.encounter import encounter_spectrum

    lo, hi = spectrum.frequency_range(2e-3)
    hi = 1.1 * hi  # the sea's band: beyond it the RAOs meet no waves
    w = np.linspace(0.01, hi, 2000)
    fig = new_figure((12, 3.6), layout=None)
    axes = fig.subplots(1, 3, gridspec_kw=margins(fig, 0.8, 0.2, 0.55, 0.35, wspace=0.85, cols=3))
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
        a.set_xlim(0.0, hi)
    fit_left(fig, axes[:1], 0.8)
    return fig


def figure_files(name, out, fmt="png"):
    """The figure files of a run named ``name`` in folder ``out`` in format ``fmt`` (:data:`FORMATS`): dict kind
    -> path."""
    return {"spectrograms": out / f"{name}_spectrograms.{fmt}", "radar": out / f"{name}_radar.{fmt}",
            "sea": out / f"{name}_sea.{fmt}"}


def stored_options(cfg):
    """(format, dpi) of a stored resolved scenario's ``outputs`` (``figure_format``, ``figure_dpi``; PNG at
    :data:`DPI` for a result written before they existed)."""
    out = cfg.get("outputs") if isinstance(cfg.get("outputs"), dict) else {}
    fmt = out.get("figure_format", "png")
    dpi = out.get("figure_dpi", DPI)
    return (fmt if fmt in FORMATS else "png"), (int(dpi) if isinstance(dpi, int) and dpi > 0 else DPI)


def all_figures(ds, out, overwrite=False, spectrum=None, rao=None, fmt=None, dpi=None):
    """Draw every figure of a result Dataset into ``out``, in format ``fmt`` at ``dpi`` (default: the stored
    scenario's ``outputs.figure_format`` and ``outputs.figure_dpi``); the sea figure rebuilds the spectrum and
    RAOs from the stored config when not given. Returns the paths (every file is refused up front when it exists
    and ``overwrite`` is False, before any is drawn)."""
    from pathlib import Path

    cfg = _config(ds)
    sfmt, sdpi = stored_options(cfg)
    fmt = check_format(fmt) if fmt is not None else sfmt
    dpi = dpi if dpi is not None else sdpi
    files = figure_files(cfg["name"], Path(out), fmt)
    spec_s, rao_s, speed, chi = _sea_inputs(cfg, ds.attrs, need=spectrum is None or rao is None)
    spectrum = spectrum if spectrum is not None else spec_s
    rao = rao if rao is not None else rao_s

    def sea():
        sea_figure(spectrum, speed, chi, rao, files["sea"], overwrite)

    with figure_options(dpi):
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


def clutter_figure(rows, path, overwrite=False, dyn_db=40.0):
    """Spectrograms with sea clutter off and on side by side: ``rows`` a list of (label, Dataset off, Dataset on)
    (case 0 of each is drawn). Each row's two panels share one Doppler axis and one dB reference (the larger
    peak of the two, said in the row's colour bar)."""
    return save_figure(_clutter_figure(rows, dyn_db), path, overwrite)


def _clutter_figure(rows, dyn_db=40.0):
    """The Figure of :func:`clutter_figure`."""
    n = len(rows)
    fig = new_figure((11.0, 2.9 * n + 0.3))
    gs = fig.add_gridspec(n, 3, width_ratios=[1, 1, 0.03])
    for i, (label, off, on) in enumerate(rows):
        panels = [(ds, what, _case_arrays(ds, [0])) for ds, what in ((off, "clutter off"), (on, "clutter on"))]
        scales = [_common_scale(ds, [0], dyn_db, arr) for ds, _, arr in panels]
        ref, lim = max(s[0] for s in scales), max(s[1] for s in scales)
        for j, (ds, what, arr) in enumerate(panels):
            ax = fig.add_subplot(gs[i, j])
            # two-line titles: a row's label is long, and the two columns' titles must not run into each other
            im = _spec_panel(ax, ds, 0, arr[0], f"({chr(ord('a') + 2 * i + j)}) {what}\n{label}", dyn_db=dyn_db,
                             ref_db=ref, lim=lim, legend=i == 0 and j == 0)
        _colorbar(fig, im, None, "dB re max of the row", -dyn_db, cax=fig.add_subplot(gs[i, 2]))
    return fig
