"""Clutter physics against independent references (issue 21, section 6): every cell's own Bragg pair
+-sqrt(g cos psi / (pi lambda)); the validity notice over the cells the run uses; the compressed range cell's
intensity K-distributed with the configured shape at the default texture length (Kolmogorov-Smirnov against the
K distribution, <I^2>/<I>^2 = 2 (1 + 1/nu)); the NRL model cited as its source writes it."""

import math
import re
from pathlib import Path

import numpy as np
import pytest

from shipsim import config
from shipsim.clutter.source import ClutterSource
from shipsim.pipeline import build

ROOT = Path(__file__).resolve().parents[1]
G = 9.80665


def _plan(**over):
    cfg = config.load(ROOT / "configs" / "paper_sea_state_4_clutter.yaml")
    base = {"cases": [{"name": "all"}], "outputs": {"figures": False, "range_doppler": False}}
    base.update(over)
    return build.plan(cfg.override(base))


def _source(p, raw=False):
    return ClutterSource(p.clutter, build.build_motion(p), build.streams(p.seed)["clutter"], p.radar, raw_iq=raw)


def _blocks(p, src, what="block"):
    out = []
    for s in range(0, p.t.size, build.BLOCK_PULSES):
        t = p.t[s:s + build.BLOCK_PULSES]
        out.append(src.block(t, 0, p.window.num_bins)[0] if what == "block"
                   else src.components(t, 0, p.window.num_bins)[1])
    return np.concatenate(out)


# -- one Bragg pair per cell ---------------------------------------------------------------------------------------
def test_every_cell_has_its_own_bragg_frequency():
    """A radar 1000 m up looking over 1.2-2.4 km (grazing 25-56 deg): the speckle of each cell has its Doppler
    centroid at f_B(psi) (w+ - w-), f_B = sqrt(g cos psi / (pi lambda)) of the cell's own grazing angle
    psi = asin(h / R) (flat earth), computed here. At 47 deg f_B = 4.61 Hz (the ship's cell, 34 deg, has 5.08 Hz;
    the old code put every cell's pair there)."""
    h = 1000.0
    p = _plan(duration_s=8.0, radar={"height_m": h, "pulse_width_s": 1e-6, "range_window_m": 1200.0},
              geometry={"range_m": 1500.0}, sea={"clutter_shape": 50.0})
    src = _source(p)
    spk = _blocks(p, src, "speckle")  # [pulses, window bins + 2 pad]
    c = p.clutter
    sl = c.span(0, p.window.num_bins, src.pad)
    r = c.ranges[sl]
    lam = p.radar.wavelength
    d = src.w_plus - src.w_minus
    nseg = 512
    segs = spk[: (spk.shape[0] // nseg) * nseg].reshape(-1, nseg, spk.shape[1])
    psd = np.mean(np.abs(np.fft.fft(segs * np.hanning(nseg)[None, :, None], axis=1)) ** 2, axis=0)  # [f, n]
    f = np.fft.fftfreq(nseg, 1 / p.radar.prf)
    cen = np.sum(f[:, None] * psd, axis=0) / np.sum(psd, axis=0) / d  # each cell's line frequency [Hz]
    psi = np.degrees(np.arcsin(h / r))
    want = np.sqrt(G * np.cos(np.radians(psi)) / (math.pi * lam))
    # each cell's estimate has ~10 % noise (8 s of a ~5 Hz wide spectrum): bands of ~100-300 cells, and the slope
    # of the estimates against the cells' own f_B (1; 0 when every cell has the ship's line)
    for lo, hi in ((22, 30), (30, 38), (38, 50), (50, 70)):
        band = (psi >= lo) & (psi < hi)
        assert band.sum() > 80
        assert float(np.mean(cen[band])) == pytest.approx(float(np.mean(want[band])), rel=0.03), (lo, hi)
    slope = np.polyfit(want, cen, 1)[0]
    assert slope == pytest.approx(1.0, abs=0.15)
    j47 = int(np.argmin(np.abs(r - h / math.sin(math.radians(47.0)))))
    assert math.sqrt(G * math.cos(math.radians(47.0)) / (math.pi * lam)) == pytest.approx(4.616, abs=0.001)
    assert src.f_bragg_cells[sl][j47] == pytest.approx(
        math.sqrt(G * math.cos(math.asin(h / r[j47])) / (math.pi * lam)), rel=1e-12)


# -- the validity notice -------------------------------------------------------------------------------------------
def _span_of(notices):
    for n in notices:
        m = re.search(r"cells span ([0-9.e+-]+)-([0-9.e+-]+) deg", n)
        if m:
            return float(m.group(1)), float(m.group(2))
    raise AssertionError(notices)


@pytest.mark.parametrize("raw", [False, True])
def test_validity_notice_spans_the_cells_in_use(raw):
    """GIT (fitted to 0.1-10 deg) from 1000 m up at a ship 1.5 km away: the notice reports the grazing angles
    asin(h / R) of the window's bins and the pad the route uses (the compressed response's half length; a pulse
    length each side with raw IQ), computed here; never the raw pad when raw IQ is off, never a range below the
    radar height clamped to 89.9 deg."""
    h = 1000.0
    p = _plan(duration_s=1.0, radar={"height_m": h, "pulse_width_s": 1e-6}, geometry={"range_m": 1500.0},
              sea={"clutter": "git"}, outputs={"figures": False, "range_doppler": False, "raw_iq": raw})
    w = p.window
    sp = p.radar.bin_spacing
    m = (p.clutter.response.size - 1) // 2
    n_pulse = 2 * ((p.radar.pulse.num_samples - 1) // 2) + 1  # the sampled pulse, centred
    pad = max(m, n_pulse) if raw else m
    r_lo = w.tau0 * 2.99792458e8 / 2 + (int(w.shift.min()) - pad) * sp
    r_hi = w.tau0 * 2.99792458e8 / 2 + (int(w.shift.max()) + w.num_bins - 1 + pad) * sp
    assert r_lo > h  # a 1 us pulse: every cell in use is sea
    lo, hi = _span_of(p.notices)
    assert lo == float(f"{math.degrees(math.asin(h / r_hi)):.3g}")  # the notice's 3 significant digits
    assert hi == float(f"{math.degrees(math.asin(h / r_lo)):.3g}")


def test_cells_below_the_radar_height_hold_no_sea():
    """A raw-IQ pad of a 10 us pulse (1.5 km) from 1000 m up reaches below the radar height: those bins have no
    sea surface at their range, so no power, and they are not in the notice's span (its top stays below the
    grazing angle of the nearest sea range, not 89.9 deg)."""
    h = 1000.0
    p = _plan(duration_s=1.0, radar={"height_m": h}, geometry={"range_m": 1800.0}, sea={"clutter": "git"},
              outputs={"figures": False, "range_doppler": False, "raw_iq": True})
    w = p.window
    sp = p.radar.bin_spacing
    pad = max((p.clutter.response.size - 1) // 2, 2 * ((p.radar.pulse.num_samples - 1) // 2) + 1)
    r = w.tau0 * 2.99792458e8 / 2 + (int(w.shift.min()) - pad + np.arange(w.num_bins + 2 * pad)) * sp
    assert r.min() < h - 100  # the pad reaches well below the radar height
    lo, hi = _span_of(p.notices)
    assert hi == float(f"{math.degrees(math.asin(h / r[r > h].min())):.3g}") < 89.9
    c = p.clutter
    inside = c.ranges <= h
    assert np.array_equal(inside, r <= h)
    assert np.all(c.power[inside] == 0) and np.all(c.power[~inside] > 0)


# -- the compressed cell is K(nu) ----------------------------------------------------------------------------------
def _k_cdf(amp, nu):
    """P(|z| <= a) of the unit-power K distribution: 1 - 2 (sqrt(nu) a)^nu K_nu(2 sqrt(nu) a) / Gamma(nu)."""
    from scipy import special

    x = 2 * np.sqrt(nu) * np.maximum(amp, 1e-300)
    return 1 - 2 * (x / 2) ** nu * special.kv(nu, x) / special.gamma(nu)


def _compressed_intensity(p, raw=False):
    """Compressed clutter intensity over the mean power of its bin, sum_j P_j |T(k - j)|^2 [pulses, bins]."""
    src = _source(p, raw)
    y = np.concatenate([src.block(p.t[s:s + build.BLOCK_PULSES], 0, p.window.num_bins)[0]
                        for s in range(0, p.t.size, build.BLOCK_PULSES)])
    c = p.clutter
    sl = c.span(0, p.window.num_bins, (c.response.size - 1) // 2)
    mean = np.convolve(c.power[sl], np.abs(c.response) ** 2, mode="valid")  # [bins]
    return np.abs(y) ** 2 / mean[None, :], src


@pytest.mark.parametrize("nu", [0.5, None])
def test_compressed_range_cell_is_k_distributed_at_the_default_texture_length(nu):
    """At the default 10 m texture length (the range correlation over ~8 bins of 1.25 m) the compressed range
    cell's amplitude is K(nu) with nu = sea.clutter_shape (0.5) or the empirical shape of each cell (Ward et al.,
    nu ~ 0.25 here), tested by Kolmogorov-Smirnov on the probability transform through each cell's K CDF (21 000
    samples decimated to near independence), and <I^2>/<I>^2 = 2 (1 + 1/nu) within 4 % over 6.4 M samples
    (~300 000 independent: the estimator's rms error ~1.5 % for nu = 0.5). The old code averaged correlated
    patch textures in the compressed cell: KS p ~ 1e-10, the ratio 5.7 % low."""
    from scipy import stats

    sea = {"clutter_texture_time_s": 0.0005}  # independent pulses; the texture length stays at its default
    if nu is not None:
        sea["clutter_shape"] = nu
    p = _plan(duration_s=8.0, seed=3, radar={"range_window_m": 2000.0}, sea=sea)
    assert p.window.num_bins > 1500
    inten, src = _compressed_intensity(p)
    c = p.clutter
    nus = c.nu[c.span(0, p.window.num_bins, 0)]  # each bin's configured shape
    if nu is not None:
        assert np.all(nus == nu)
    want = float(np.mean(2 * (1 + 1 / nus)))
    ratio = float(np.mean(inten**2) / np.mean(inten) ** 2)
    assert ratio == pytest.approx(want, rel=0.04), (ratio, want)
    assert float(np.mean(inten)) == pytest.approx(1.0, rel=0.03)
    u = _k_cdf(np.sqrt(inten), nus[None, :])[::10, ::30].ravel()
    assert u.size > 20000
    res = stats.kstest(u, "uniform")
    assert res.pvalue > 0.01, res


def test_raw_route_corrects_for_the_matched_filter_average():
    """The raw route textures the sea patches (a pulse spans many of them) and the matched filter averages them;
    its patch shape nu_patch is solved so the compressed cell's texture variance is 1 / nu: checked here by the
    variance of the |T|^2-weighted mean of correlated gamma patches computed by direct sampling (independent of
    the source's Hermite series), and by the run's <I^2>/<I>^2 = 2 (1 + 1/nu) within 5 %."""
    from scipy.signal import lfilter
    from scipy.special import gammaincinv, ndtr

    nu = 0.5
    p = _plan(duration_s=3.0, seed=4, radar={"range_window_m": 1500.0, "pulse_width_s": 1e-6},
              sea={"clutter_shape": nu, "clutter_texture_time_s": 0.0005})
    inten, src = _compressed_intensity(p, raw=True)
    ratio = float(np.mean(inten**2) / np.mean(inten) ** 2)
    assert ratio == pytest.approx(2 * (1 + 1 / nu), rel=0.05), ratio
    nup, b = src.nu_patch, src.b_range
    assert 0.8 * nu < nup < nu
    # direct sampling: Gaussian AR(1) b^|d| in range, gamma(nup) through the copula, weighted by |T|^2
    w = np.abs(p.clutter.response) ** 2
    rng = np.random.default_rng(0)
    n, L = 40000, w.size + 40
    s = math.sqrt(1 - b * b)
    x = rng.standard_normal((n, L))
    x[:, 0] /= s
    g = lfilter([s], [1.0, -b], x, axis=1)[:, 40:]
    tau = gammaincinv(nup, np.clip(ndtr(g), 1e-15, 1 - 1e-15)) / nup
    tc = tau @ (w / w.sum())
    # and the patch texture's own correlation falls to 1/e at the texture length (10 m)
    lag = 10.0 / p.radar.bin_spacing
    rho = [np.corrcoef(tau[:, 0], tau[:, k])[0, 1] for k in (int(lag), int(lag) + 1)]
    assert np.interp(math.exp(-1), rho[::-1], [int(lag) + 1, int(lag)]) == pytest.approx(lag, rel=0.05)
    assert float(np.var(tc) / np.mean(tc) ** 2) == pytest.approx(1 / nu, rel=0.03)


def test_clutter_is_bit_reproducible_for_a_seed():
    p = _plan(duration_s=2.0, sea={"clutter_texture_time_s": 0.01})
    for raw in (False, True):
        a = np.concatenate([_source(p, raw).block(p.t[:500], 0, p.window.num_bins)[0]])
        b = np.concatenate([_source(p, raw).block(p.t[:500], 0, p.window.num_bins)[0]])
        assert np.array_equal(a, b)


# -- the NRL citation ----------------------------------------------------------------------------------------------
def test_nrl_is_eq_7_with_the_appendix_b_coefficients():
    """Gregers-Hansen & Mital (2012), eq. 7: sigma0 = c1 + c2 log10 sin(psi) + (27.5 + c3 psi_d) log10 f /
    (1 + 0.95 psi_d) + c4 (1 + SS)^(1 / (2 + 0.085 psi_d + 0.033 SS)) + c5 psi_d^2, with the coefficients of
    their Appendix B (the authors' NRL_SigmaSea listing): HH -73.0, 20.781, 7.351, 25.65, 0.0054; VV -50.796,
    25.93, 0.7093, 21.588, 0.00211. The code's values over both polarisations, 0.1-60 deg, 0.5-35 GHz, SS 0-6,
    and the docs cite that equation and appendix."""
    from shipsim.clutter import reflectivity as refl

    coef = {"H": (-73.0, 20.781, 7.351, 25.65, 0.0054), "V": (-50.796, 25.93, 0.7093, 21.588, 0.00211)}
    psi_d = np.array([0.1, 0.5, 1.0, 3.0, 10.0, 30.0, 60.0])
    for pol, (c1, c2, c3, c4, c5) in coef.items():
        for fg in (0.5, 3.0, 10.0, 35.0):
            for ss in (0, 2, 4, 6):
                want = (c1 + c2 * np.log10(np.sin(np.radians(psi_d))) + (27.5 + c3 * psi_d) * math.log10(fg)
                        / (1 + 0.95 * psi_d) + c4 * (1 + ss) ** (1 / (2 + 0.085 * psi_d + 0.033 * ss))
                        + c5 * psi_d**2)
                got = refl.nrl_sigma0_db(np.radians(psi_d), fg * 1e9, pol, ss)
                assert np.allclose(got, want, rtol=0, atol=1e-12)
    models = (ROOT / "docs" / "models.md").read_text()
    row = [ln for ln in models.splitlines() if ln.startswith("| `nrl`")]
    nrl_doc = refl.__doc__[refl.__doc__.index("**NRL**"):refl.__doc__.index("**GIT**")]
    for text in (nrl_doc, refl.nrl_sigma0_db.__doc__, *row):
        assert "eq. 7" in text and "Appendix B" in text, text
        assert "Table 2" not in text and "eq. 1," not in text, text
    assert len(row) == 1
