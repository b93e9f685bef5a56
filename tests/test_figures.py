"""Report-ready figures (issue 23): the requested format and dpi, a colour bar on every image, one dB reference and
one Doppler axis across the case panels, the range-Doppler map zoomed to the signal, no jet anywhere."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from shipsim import io, plotting
from shipsim.cli import main

from helpers import run_yaml

ROOT = Path(__file__).resolve().parents[1]
TINY = """name: tiny
duration_s: 1.2
motion: {num_frequencies: 30}
radar: {noise: false}
outputs: {figures: false}
cases:
  - {name: all}
  - {name: pitch, dofs: [pitch]}
  - {name: roll, dofs: [roll]}
"""


@pytest.fixture(scope="module")
def result(tmp_path_factory):
    return run_yaml(tmp_path_factory.mktemp("figs"), TINY, "tiny")


def _images(fig):
    """The data images of a figure (not the colour bars' own)."""
    return [im for ax in fig.axes if not hasattr(ax, "_colorbar") for im in ax.get_images()]


def _has_colorbar(fig, im):
    """A colour bar of the figure shows ``im``'s scale: its mappable is ``im`` or has the same colour map and
    limits (one bar for panels on one scale)."""
    bars = [ax._colorbar for ax in fig.axes if hasattr(ax, "_colorbar")]
    return any(b.mappable is im or (b.mappable.get_cmap().name == im.get_cmap().name
                                    and b.mappable.get_clim() == im.get_clim()) for b in bars)


@pytest.mark.filterwarnings("ignore:Degrees of freedom")
@pytest.mark.parametrize("fmt,magic", [("pdf", b"%PDF"), ("svg", b"<?xml")])
def test_plot_writes_the_requested_vector_format(result, tmp_path, capsys, fmt, magic):
    assert main(["plot", str(result), "--out", str(tmp_path), "--format", fmt, "--dpi", "200"]) == 0
    files = sorted(tmp_path.iterdir())
    assert [f.suffix for f in files] == [f".{fmt}"] * 3
    for f in files:
        assert f.read_bytes()[:5].startswith(magic)


@pytest.mark.filterwarnings("ignore:Degrees of freedom")
def test_dpi_sets_the_png_size(result, tmp_path):
    from PIL import Image

    with io.open_result(result) as ds:
        a = plotting.all_figures(ds, tmp_path / "a", dpi=100)["radar"]
        b = plotting.all_figures(ds, tmp_path / "b", dpi=200)["radar"]
    wa, wb = Image.open(a).size[0], Image.open(b).size[0]
    assert wb == pytest.approx(2 * wa, rel=0.02)


def test_bad_format_or_dpi_is_one_line(result, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["plot", str(result), "--out", str(tmp_path), "--dpi", "5"])
    assert e.value.code == 2 and "--dpi: must be an integer in [50, 1200], got '5'" in capsys.readouterr().err
    with io.open_result(result) as ds, pytest.raises(Exception, match=r"--format: must be one of \['png', 'pdf', "
                                                                        r"'svg'\], got 'jpg'"):
        plotting.all_figures(ds, tmp_path, fmt="jpg")


def test_case_panels_share_one_reference_and_one_axis(result):
    """Every image has a colour bar; the three case panels have the same colour limits, the same Doppler limits,
    and one dB reference: the strongest cell of all the cases is 0 dB, so exactly one panel reaches 0 and the
    others lie below by their true power difference."""
    with io.open_result(result) as ds:
        fig = plotting._spectrogram_figure(ds)
        pw = [10 * np.log10(np.max(ds["spectrogram"][k].values.astype(float))) for k in range(3)]
    ims = _images(fig)
    assert len(ims) == 3 and all(_has_colorbar(fig, im) for im in ims)
    assert {im.get_clim() for im in ims} == {(-40.0, 0.0)}
    assert len({im.axes.get_ylim() for im in ims}) == 1
    tops = [float(np.max(im.get_array())) for im in ims]
    assert max(tops) == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(tops, np.array(pw) - max(pw), atol=1e-6)
    assert "dB re max of all cases" in ims[-1].colorbar.ax.get_ylabel()
    assert ims[0].get_cmap().name == "viridis"


def test_range_doppler_is_zoomed_to_the_signal(result):
    """The range-Doppler panel spans the signal's Doppler with a margin, not +-PRF/2: it holds the analytic
    micro-Doppler of the coherent interval and is far narrower than the axis."""
    with io.open_result(result) as ds:
        fig = plotting._radar_figure(ds)
        fd = ds["rd_doppler"].values
        dop = ds["doppler_analytic"][0, :fd.size].values
    ims = _images(fig)
    assert len(ims) == 2 and all(_has_colorbar(fig, im) for im in ims)
    lo, hi = ims[1].axes.get_ylim()
    peak = float(np.nanmax(np.abs(dop)))
    assert -lo == hi and peak < hi < 0.5 * fd.max()


def test_signal_extent_by_hand():
    f = np.arange(-250.0, 250.0, 2.0)
    p = np.full(f.size, -80.0)
    p[(f >= -10) & (f <= 20)] = 0.0  # signal from -10 to +20 Hz
    assert plotting.signal_extent(f, p, floor_db=-30.0) == pytest.approx(20 * 1.25 + 4.0)
    assert plotting.signal_extent(f, p, analytic=[[np.nan, -40.0]], floor_db=-30.0) == pytest.approx(40 * 1.25 + 4)
    assert plotting.signal_extent(f, np.full(f.size, -80.0)) == 5.0  # nothing: the least half-width


def test_clutter_figure_rows_share_a_reference(result):
    with io.open_result(result) as ds:
        d = ds.load() if hasattr(ds, "load") else ds
        fig = plotting._clutter_figure([("tiny", d, d)])
    ims = _images(fig)
    assert len(ims) == 2 and all(_has_colorbar(fig, im) for im in ims)
    assert ims[0].get_clim() == ims[1].get_clim() and ims[0].axes.get_ylim() == ims[1].axes.get_ylim()


def test_no_jet_colour_map_anywhere():
    """jet is not perceptually uniform (false edges, unreadable in grey): no figure of the project uses it."""
    pat = re.compile(r"""["'](jet|nipy_spectral|hsv|rainbow|gist_rainbow)["']""")
    hits = [f"{p.relative_to(ROOT)}:{i}" for base in ("shipsim", "studies") for p in (ROOT / base).rglob("*.py")
            for i, line in enumerate(p.read_text().splitlines(), 1) if pat.search(line)]
    assert not hits


@pytest.mark.filterwarnings("ignore:Degrees of freedom")
def test_run_writes_the_configured_format(tmp_path):
    """outputs.figure_format: svg makes shipsim run write (and refuse up front) SVG figures."""
    y = tmp_path / "v.yaml"
    y.write_text(TINY.replace("duration_s: 1.2", "duration_s: 0.5").replace(
        "outputs: {figures: false}", "outputs: {figure_format: svg, figure_dpi: 80}"))
    assert main(["run", str(y), "--out", str(tmp_path / "o"), "--quiet"]) == 0
    assert sorted(p.suffix for p in (tmp_path / "o").iterdir()) == [".nc", ".svg", ".svg", ".svg"]
    assert main(["run", str(y), "--out", str(tmp_path / "o"), "--quiet"]) == 2  # exists: refused, not overwritten


def _overlap_px(a, b):
    """Overlap [px] of two display boxes in x and in y (negative: apart)."""
    return min(a.x1, b.x1) - max(a.x0, b.x0), min(a.y1, b.y1) - max(a.y0, b.y0)


CALM = """name: calm_six_cases
duration_s: 1.2
sea: {sea_state: 1}
motion: {num_frequencies: 30}
radar: {noise: false}
outputs: {figures: false}
cases:
  - {name: heave_only, dofs: [heave]}
  - {name: roll_only, dofs: [roll]}
  - {name: pitch_only, dofs: [pitch]}
  - {name: yaw_only, dofs: [yaw]}
  - {name: surge_only, dofs: [surge]}
  - {name: sway_only, dofs: [sway]}
"""


@pytest.fixture(scope="module")
def calm_result(tmp_path_factory):
    """Sea state 1 (angles of about 1e-4 deg: wide tick labels) and six single-DOF cases."""
    return run_yaml(tmp_path_factory.mktemp("calm"), CALM, "calm_six_cases")


LONG = """name: long_case_names
duration_s: 1.2
motion: {num_frequencies: 30}
radar: {noise: false}
outputs: {figures: false}
cases:
  - {name: all_degrees_of_freedom_in_the_full_sea_state_four_seaway_case_a, dofs: [heave, roll, pitch, yaw]}
  - {name: roll_only_with_a_name_that_a_user_might_well_write_out_in_full, dofs: [roll]}
"""


@pytest.fixture(scope="module")
def long_result(tmp_path_factory):
    """Two cases whose names are longer than a panel is wide."""
    return run_yaml(tmp_path_factory.mktemp("long"), LONG, "long_case_names")


def test_long_case_names_are_fitted_not_dropped(long_result):
    """A title too wide for its panel is set smaller and, still too wide, cut with an ellipsis; a title that fits
    keeps its 9 pt and its text."""
    with io.ResultView(long_result) as ds:
        fig = plotting._spectrogram_figure(ds)
    titles = [ax.title for ax in fig.axes if ax.title.get_text()]
    cut = [t for t in titles if t.get_text().endswith("\u2026")]
    assert cut and all(t.get_fontsize() >= 6.0 for t in titles)
    assert all(t.get_text()[:10] in ("(b) micro-", "(c) micro-") for t in cut)
    fig = plotting.new_figure((6, 3), layout=None)
    ax = fig.add_subplot(1, 1, 1)
    ax.set_title("short", fontsize=9)
    plotting.fit_titles(fig)
    assert ax.title.get_text() == "short" and ax.title.get_fontsize() == 9


@pytest.mark.filterwarnings("ignore:Degrees of freedom")
@pytest.mark.parametrize("which", ["result", "calm_result", "long_result"])
def test_run_figures_fixed_layout_keeps_every_text_inside_and_apart(which, request):
    result = request.getfixturevalue(which)
    """The run's three figures are laid out with fixed margins (no constrained layout: plotting.margins), so
    this checks what the layout engine would have ensured: every drawn text (titles, labels, tick labels, colour
    bar labels, legends) lies inside the figure, and no two axes' boxes with their text overlap."""
    with io.ResultView(result) as ds:
        spectrum, rao, speed, chi = plotting._sea_inputs(plotting._config(ds), ds.attrs)
        figs = {"spectrograms": plotting._spectrogram_figure(ds), "radar": plotting._radar_figure(ds),
                "sea": plotting._sea_figure(spectrum, speed, chi, rao)}
    for name, fig in figs.items():
        assert fig.get_layout_engine() is None, name
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        page = fig.bbox
        boxes = [(ax, ax.get_tightbbox(r)) for ax in fig.axes if ax.get_visible() and ax.axison]
        assert len(boxes) >= 3, name
        for ax, bb in boxes:  # an axes' box holds its drawn ticks' labels, axis labels, title and legend
            assert bb.x0 >= page.x0 - 1 and bb.x1 <= page.x1 + 1 and bb.y0 >= page.y0 - 1 and bb.y1 <= page.y1 + 1, \
                f"{name}: the text of axes {ax.get_title() or ax.get_ylabel()!r} leaves the figure ({bb} in {page})"
        parts = [(ax, _parts(ax, r)) for ax, _ in boxes]
        for i, (a, pa) in enumerate(parts):
            for b, pb in parts[i + 1:]:
                for (wa, ba), (wb, bb) in ((x, y) for x in pa for y in pb):
                    ox, oy = _overlap_px(ba, bb)
                    assert ox <= 1 or oy <= 1, f"{name}: the {wa} of axes {a.get_title() or a.get_ylabel()!r} " \
                        f"and the {wb} of {b.get_title() or b.get_ylabel()!r} overlap by {ox:.0f} x {oy:.0f} px"


def _parts(ax, r):
    """(what, display box) of an axes' drawn pieces: its frame, title, x and y axis (drawn tick labels and axis
    label) and legend."""
    out = [("frame", ax.bbox)]
    if ax.title.get_text():
        out.append(("title", ax.title.get_window_extent(r)))
    for what, axis in (("x axis", ax.xaxis), ("y axis", ax.yaxis)):
        bb = axis.get_tightbbox(r)
        if bb is not None and bb.width > 0 and bb.height > 0:
            out.append((what, bb))
    if ax.get_legend() is not None:
        out.append(("legend", ax.get_legend().get_window_extent(r)))
    return out


def test_the_layout_check_sees_an_overlap():
    """The check above fails on a figure whose margins are too small (so it can fail)."""
    fig = plotting.new_figure((4, 3), layout=None)
    axes = fig.subplots(1, 2, gridspec_kw=plotting.margins(fig, 0.05, 0.05, 0.05, 0.05, wspace=0.02, cols=2))
    for ax in axes:
        ax.set_ylabel("a long label [unit]")
        ax.set_title("a title")
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    ox, oy = _overlap_px(dict(_parts(axes[1], r))["y axis"], dict(_parts(axes[0], r))["frame"])
    assert ox > 1 and oy > 1
    assert axes[0].get_tightbbox(r).x0 < fig.bbox.x0 - 1
