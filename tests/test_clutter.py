"""Sea clutter (issue 13): sigma0 models against published values, cell geometry, compound-K statistics, the
clutter Doppler spectrum and correlation times against the model, the radar equation, determinism, clutter off
bit-identical, and the rough-sea coherent reflection factor."""

import dataclasses
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

from shipsim import config, scenario
from shipsim.clutter import geometry as geo
from shipsim.clutter import reflectivity as refl
from shipsim.clutter import roughness as rough
from shipsim.clutter import texture as tex
from shipsim.errors import ConfigError
from shipsim.pipeline import build

ROOT = Path(__file__).resolve().parents[1]


# -- sigma0 -------------------------------------------------------------------------------------------------------
def test_nrl_against_the_matlab_documentation():
    """MATLAB Radar Toolbox ``seareflectivity`` (NRL model of Gregers-Hansen & Mital 2012, its default), example
    "Calculate the NRCS of a sea clutter patch": sea state 2, grazing 10 deg, 30 GHz (H) -> nrcs = 2.1555e-04
    (https://www.mathworks.com/help/radar/ref/seareflectivity.html)."""
    s = refl.sigma0("nrl", math.radians(10), 30e9, "H", 2, 0.3)
    assert float(s) == pytest.approx(2.1555e-4, rel=2e-4)


def test_nrl_formula_terms():
    """Gregers-Hansen & Mital (2012) eq. 7 with their Appendix B coefficients, evaluated term by term (VV,
    1 deg, 3 GHz, sea state 4)."""
    a, f, ss = 1.0, 3.0, 4
    c1, c2, c3, c4, c5 = -50.796, 25.93, 0.7093, 21.588, 0.00211
    want = (c1 + c2 * math.log10(math.sin(math.radians(a))) + (27.5 + c3 * a) * math.log10(f) / (1 + 0.95 * a)
            + c4 * (1 + ss) ** (1 / (2 + 0.085 * a + 0.033 * ss)) + c5 * a * a)
    assert float(refl.nrl_sigma0_db(math.radians(a), f * 1e9, "V", ss)) == pytest.approx(want, abs=1e-12)


def test_hybrid_reference_value():
    """Reilly & Dockery (1990): the Hybrid model's reference reflectivity is sigma_ref = 24.4 log10(f_GHz) - 65.2
    dB at its reference conditions (VV, upwind, sea state 5, grazing 0.1 deg), every adjustment zero there;
    above 12.5 GHz 3.25 log10 f - 42.0."""
    for f in (1.0, 3.0, 10.0):
        got = refl.hybrid_sigma0_db(math.radians(0.1), f * 1e9, "V", 5)
        assert float(got) == pytest.approx(24.4 * math.log10(f) - 65.2, abs=1e-9)
    assert float(refl.hybrid_sigma0_db(math.radians(0.1), 16e9, "V", 5)) == pytest.approx(
        3.25 * math.log10(16) - 42.0, abs=1e-9)


def test_hybrid_wind_direction_average_at_s_band():
    """The Hybrid wind-direction term K_d = (2 + 1.7 ln(0.1 / lambda)) (cos phi - 1) averages to -2 dB over
    the wind direction at lambda = 0.1 m (Reilly & Dockery 1990; 'at S-band the average is 2 dB lower', NRL's
    model comparison, Gregers-Hansen & Mital 2012)."""
    f = 2.99792458e9
    up = refl.hybrid_sigma0_db(math.radians(1), f, "V", 4, phi=0.0)
    avg = np.mean([refl.hybrid_sigma0_db(math.radians(1), f, "V", 4, phi=p)
                   for p in np.linspace(0, 2 * math.pi, 721)[:-1]])
    assert avg - up == pytest.approx(-2.0, abs=1e-6)
    # the transition from 20 log10 to 10 log10 in grazing angle at psi_t = asin(0.0632 lambda / sigma_h)
    sh = 0.031 * 16
    pt = math.asin(0.0632 * (2.99792458e8 / f) / sh)
    d1 = refl.hybrid_sigma0_db(pt / 2, f, "V", 4) - refl.hybrid_sigma0_db(pt / 4, f, "V", 4)
    d2 = refl.hybrid_sigma0_db(pt * 4, f, "V", 4) - refl.hybrid_sigma0_db(pt * 2, f, "V", 4)
    assert d1 == pytest.approx(20 * math.log10(2), abs=1e-9)
    assert d2 == pytest.approx(10 * math.log10(2), abs=1e-9)


def test_git_against_its_published_equations():
    """GIT model (Horst, Dyer & Tuley 1978, as given in Ward, Tough & Watts 2006 ch. 8): HH at 10 GHz, grazing 1
    deg, average wave height 1 m, upwind, evaluated from the published equations, and its interference region:
    below the critical angle sigma0 falls as psi^4.4 (A_i ~ sigma_phi^4 times psi^0.4), 44 dB per decade."""
    lam = 0.0299792458
    psi = math.radians(1.0)
    h = 1.0
    u = 8.67 * h**0.4
    sphi = (14.4 * lam + 5.5) * psi * h / lam
    ai = sphi**4 / (1 + sphi**4)
    au = math.exp(0.2 * (1 - 2.8 * psi) * (lam + 0.015) ** -0.4)
    aw = (1.94 * u / (1 + u / 15.4)) ** (1.1 * (lam + 0.015) ** -0.4)
    want = 10 * math.log10(3.9e-6 * lam * psi**0.4 * ai * au * aw)
    assert float(refl.git_sigma0_db(psi, 10e9, "H", h)) == pytest.approx(want, abs=1e-9)
    lo = refl.git_sigma0_db(np.radians([0.001, 0.01]), 10e9, "H", 0.2)
    assert lo[1] - lo[0] == pytest.approx(44.0, abs=0.1)
    # VV above HH at low grazing (the GIT polarisation term, 3-12 GHz branch)
    assert float(refl.git_sigma0_db(psi, 10e9, "V", h)) > want


@pytest.mark.parametrize("model,kw,frag", [
    ("nrl", dict(psi=math.radians(70), f=3e9, ss=4), "grazing angles 0.1-60 deg"),
    ("git", dict(psi=math.radians(1), f=0.5e9, ss=4), "1-100 GHz"),
    ("hybrid", dict(psi=math.radians(1), f=3e9, ss=7), "sea states 1-6"),
])
def test_validity_warnings(model, kw, frag):
    with pytest.warns(refl.ClutterValidityWarning, match=frag):
        refl.sigma0(model, kw["psi"], kw["f"], "V", kw["ss"], 1.88)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        refl.sigma0(model, math.radians(1), 3e9, "V", 4, 1.88)


def test_error_messages_of_the_physics_functions():
    with pytest.raises(ValueError, match=r"model: must be one of \['nrl', 'git', 'hybrid'\], got 'tsc'"):
        refl.sigma0("tsc", 0.01, 3e9, "V", 4, 1.88)
    with pytest.raises(ValueError, match="polarization: must be 'V' or 'H', got 'X'"):
        refl.nrl_sigma0_db(0.01, 3e9, "X", 4)
    with pytest.raises(ValueError, match="earth: must be 'flat' or '4/3', got 'round'"):
        geo.grazing_angle(20, 5000, "round")
    with pytest.raises(ValueError, match=r"model: must be one of \['none', 'ament', 'miller_brown'\], got 'x'"):
        rough.roughness_factor("x", 0.5, 0.01, 0.1)


def test_sea_state_of_a_height():
    assert refl.sea_state_of(1.88) == pytest.approx(4.0)
    assert refl.sea_state_of(0.88) == pytest.approx(3.0)
    assert 3 < refl.sea_state_of(1.5) < 4


# -- geometry -----------------------------------------------------------------------------------------------------
def test_grazing_angle_against_matlab_grazingang():
    """MATLAB ``grazingang(300, 1.0e3)`` (curved 4/3 earth) = 17.4544 deg; flat earth asin(h / R)."""
    assert math.degrees(float(geo.grazing_angle(300, 1e3, "4/3"))) == pytest.approx(17.4544, abs=1e-4)
    assert float(geo.grazing_angle(300, 1e3, "flat")) == pytest.approx(math.asin(0.3), abs=1e-15)


def test_gaussian_beam_effective_width():
    th = math.radians(2.0)
    x = np.linspace(-5 * th, 5 * th, 200001)
    assert np.trapezoid(geo.two_way_pattern(x, th), x) == pytest.approx(geo.GAUSS_EFFECTIVE_WIDTH * th, rel=1e-9)
    assert float(geo.two_way_pattern(th / 2, th)) == pytest.approx(0.25, rel=1e-12)  # -3 dB each way


def _plan(**over):
    cfg = config.load(ROOT / "configs" / "paper_sea_state_4_clutter.yaml")
    base = {"cases": [{"name": "all"}], "outputs": {"figures": False, "range_doppler": False}}
    base.update(over)
    return build.plan(cfg.override(base))


def test_cell_area_against_its_formula():
    """A = R theta_eff dR / cos(psi) x elevation weight per bin; the ship's compressed cell multiplies by the
    noise-equivalent length sum |T(q)|^2 / |T(0)|^2; clutter RCS and SCR follow."""
    p = _plan()
    c = p.clutter
    k = c.options["k_ship"]
    r, psi = c.ranges[k], c.psi[k]
    assert psi == pytest.approx(math.asin(20 / r), rel=1e-12)
    th = math.radians(2.0)
    want = r * math.sqrt(math.pi / (8 * math.log(2))) * th * p.radar.bin_spacing / math.cos(psi)
    assert c.area[k] == pytest.approx(want, rel=2e-3)  # elevation weight ~ 1 at the boresight
    m = (c.response.size - 1) // 2
    eq = np.sum(np.abs(c.response) ** 2) / np.abs(c.response[m]) ** 2
    assert c.summary["cell_area_m2"] == pytest.approx(c.area[k] * eq, rel=1e-12)
    assert c.summary["clutter_rcs_m2"] == pytest.approx(c.sigma0[k] * c.area[k] * eq, rel=1e-12)
    assert c.summary["scr_reference_db"] == pytest.approx(
        10 * math.log10(p.scatterers.rcs.max() / c.summary["clutter_rcs_m2"]), abs=1e-9)
    # the compressed cell is about the nominal resolution c / 2B times the Hann broadening (~1.6)
    assert 1.0 < eq * p.radar.bin_spacing / p.radar.range_resolution < 2.2


# -- generated clutter --------------------------------------------------------------------------------------------
def _source(seconds=4.0, raw=False, **sea):
    from shipsim.clutter.source import ClutterSource

    p = _plan(duration_s=seconds, sea=sea)
    model = build.build_motion(p)
    src = ClutterSource(p.clutter, model, build.streams(p.seed)["clutter"], p.radar, raw_iq=raw)
    return p, src


def _components(p, src, nblocks=None):
    t = p.t
    out = []
    for s in range(0, t.size, build.BLOCK_PULSES):
        sl = slice(s, min(t.size, s + build.BLOCK_PULSES))
        out.append(src.components(t[sl], 0, p.window.num_bins))
    return [np.concatenate([o[i] for o in out]) for i in range(3)]


def test_compound_k_moments_and_amplitude_distribution():
    """<I^2> / <I>^2 = 2 (1 + 1/nu) for I = |sqrt(tau) s|^2, and a Kolmogorov-Smirnov test of the amplitude
    against the K distribution P(|z| <= r) = 1 - 2 (sqrt(nu) r)^nu K_nu(2 sqrt(nu) r) / Gamma(nu)."""
    from scipy import special, stats

    for nu in (0.5, 2.0):
        p, src = _source(seconds=20.0, clutter_shape=nu, clutter_texture_time_s=0.004,
                         clutter_texture_length_m=0.5)
        tau, spk, _ = _components(p, src)
        z = np.sqrt(tau) * spk
        inten = np.abs(z) ** 2
        ratio = np.mean(inten**2) / np.mean(inten) ** 2
        assert ratio == pytest.approx(2 * (1 + 1 / nu), rel=0.06), nu
        amp = np.abs(z[::40, ::9]).ravel()  # decimated: nearly independent samples
        amp = amp / math.sqrt(np.mean(inten))

        def cdf(r):
            x = 2 * math.sqrt(nu) * np.maximum(r, 1e-300)
            return 1 - 2 * (x / 2) ** nu * special.kv(nu, x) / special.gamma(nu)

        res = stats.kstest(amp, cdf)
        assert res.pvalue > 1e-3, (nu, res)
        # and it is not Rayleigh (nu finite)
        assert stats.kstest(amp, lambda r: 1 - np.exp(-r * r)).pvalue < 1e-6


def _mean_power_error_db(p, src, nb):
    c = p.clutter
    pw = 0.0
    for s in range(0, p.t.size, build.BLOCK_PULSES):
        y, raw = src.block(p.t[s:s + build.BLOCK_PULSES], 0, nb)
        if raw is not None:
            assert raw.shape == (y.shape[0], nb + p.radar.pulse.num_samples - 1)
        pw = pw + np.sum(np.abs(y) ** 2, axis=0)
    pw /= p.t.size
    sl = c.span(0, nb, 0)
    m = (c.response.size - 1) // 2
    eq = np.sum(np.abs(c.response) ** 2) / np.abs(c.response[m]) ** 2
    want = p.radar.received_power(c.sigma0[sl] * c.area[sl] * eq, c.ranges[sl]) * np.abs(c.response[m]) ** 2
    return 10 * math.log10(np.sum(pw) / np.sum(want))


def test_mean_clutter_power_through_the_radar_equation():
    """Mean compressed clutter power per bin = P_r(sigma0 x A_cell, R) |T(0)|^2 (radar equation with the
    noise-equivalent cell A_cell) within 0.2 dB over the window's cells and 5000 pulses; the raw-IQ route (the
    clutter's pulses compressed by the matched filter) agrees."""
    kw = dict(clutter_shape=50.0, clutter_texture_time_s=0.01, clutter_texture_length_m=0.5)
    p, src = _source(seconds=10.0, **kw)
    err = _mean_power_error_db(p, src, p.window.num_bins)
    assert abs(err) < 0.2, err
    p2, src2 = _source(seconds=4.0, raw=True, **kw)
    err_raw = _mean_power_error_db(p2, src2, p2.window.num_bins)
    assert abs(err_raw) < 0.25, err_raw


def test_doppler_centroid_and_width_against_the_model():
    """Long-term clutter spectrum (no motion compensation): centroid f_s + f_B (w+ - w-) and rms width
    sqrt(sigma_line^2 + f_B^2 (1 - (w+ - w-)^2) + (2 / lambda)^2 var(u_r)) (shipsim.clutter.spectrum); the Bragg
    frequency sqrt(g cos(psi) / (pi lambda)) is 5.59 Hz at 3 GHz."""
    p, src = _source(seconds=60.0, clutter_shape=50.0)
    assert src.f_bragg == pytest.approx(math.sqrt(9.80665 * math.cos(p.clutter.psi[p.clutter.options["k_ship"]])
                                                  / (math.pi * p.radar.wavelength)), rel=1e-12)
    assert 5.55 < src.f_bragg < 5.62
    tau, spk, phase = _components(p, src)
    x = spk * np.exp(1j * phase)
    nseg = 1024
    segs = x[: (x.shape[0] // nseg) * nseg].reshape(-1, nseg, x.shape[1])
    w = np.hanning(nseg)[None, :, None]
    psd = np.mean(np.abs(np.fft.fft(segs * w, axis=1)) ** 2, axis=(0, 2))
    f = np.fft.fftfreq(nseg, 1 / p.radar.prf)
    cen = np.sum(f * psd) / np.sum(psd)
    wid = math.sqrt(np.sum((f - cen) ** 2 * psd) / np.sum(psd))
    c0, w0 = src.model_moments()
    assert src.w_plus > 0.9  # the paper's waves travel towards the radar: the approaching line dominates
    assert cen == pytest.approx(c0, abs=0.05 * w0)
    assert wid == pytest.approx(w0, rel=0.06)


def test_correlation_times_against_the_stated_ones():
    """Texture: its correlation coefficient falls to 1/e at sea.clutter_texture_time_s and, in range, at
    sea.clutter_texture_length_m; speckle: its autocorrelation is the Fourier transform of the Bragg pair of
    Gaussian lines, |w+ e^{j 2 pi f_B dt} + w- e^{-j 2 pi f_B dt}| exp(-(2 pi sigma_f dt)^2 / 2)."""
    T, Lr = 0.1, 5.0
    p, src = _source(seconds=40.0, clutter_texture_time_s=T, clutter_texture_length_m=Lr, clutter_shape=1.0)
    tau, spk, _ = _components(p, src)
    d = tau - tau.mean()
    var = np.mean(d * d)
    lags = np.arange(0, 200)
    acf = np.array([np.mean(d[: d.shape[0] - k] * d[k:]) for k in lags]) / var
    t_e = np.interp(-math.exp(-1), -acf, lags) / p.radar.prf  # first crossing of 1/e (acf decreasing)
    assert t_e == pytest.approx(T, rel=0.12)
    sp = p.radar.bin_spacing
    rl = np.arange(0, 20)
    acr = np.array([np.mean(d[:, : d.shape[1] - k] * d[:, k:]) for k in rl]) / var
    assert np.interp(-math.exp(-1), -acr, rl) * sp == pytest.approx(Lr, rel=0.12)
    # speckle
    s = spk
    p0 = np.mean(np.abs(s) ** 2)
    for k in (2, 5, 10, 20):
        got = abs(np.mean(s[k:] * np.conj(s[:-k]))) / p0
        dt = k / p.radar.prf
        want = abs(src.w_plus * np.exp(2j * math.pi * src.f_bragg * dt)
                   + src.w_minus * np.exp(-2j * math.pi * src.f_bragg * dt)) \
            * math.exp(-((2 * math.pi * src.sigma_f * dt) ** 2) / 2)
        assert got == pytest.approx(want, abs=0.03), k


# -- runs ---------------------------------------------------------------------------------------------------------
def _run(**over):
    cfg = config.load(ROOT / "configs" / "paper_sea_state_4_clutter.yaml")
    base = {"duration_s": 1.0, "cases": [{"name": "all"}, {"name": "pitch", "dofs": ["pitch"]}],
            "outputs": {"figures": False, "range_doppler": False}}
    base.update(over)
    return scenario.run(cfg.override(base))


def test_determinism_by_seed_and_one_sea_for_every_case():
    a = _run(radar={"noise": False})
    b = _run(radar={"noise": False})
    c = _run(radar={"noise": False}, seed=2)
    assert np.array_equal(a.cases[0].echo, b.cases[0].echo)
    assert not np.allclose(a.cases[0].echo, c.cases[0].echo)
    # one sea: the clutter (echo with clutter minus echo without, noise off) is the same in every case
    off = _run(radar={"noise": False}, sea={"clutter": "off"})
    d0 = a.cases[0].echo - off.cases[0].echo
    d1 = a.cases[1].echo - off.cases[1].echo
    assert np.allclose(d0, d1, rtol=0, atol=1e-12 * np.abs(d0).max())
    assert np.abs(d0).max() > 0
    met = a.cases[0].metrics
    for k in ("snr_reference_db", "scr_reference_db", "scr_ship_db", "cnr_db"):
        assert math.isfinite(met[k])
    assert a.info["clutter"]["clutter_model"] == "nrl"


def test_clutter_off_is_bit_identical_and_free():
    """sea.clutter: off (the default) builds and draws nothing: the echoes equal a run without the key, and the
    streams of today (motion, noise, mesh) keep their values with the clutter stream appended."""
    cfg = config.load(ROOT / "configs" / "paper_sea_state_4.yaml").override(
        {"duration_s": 0.5, "cases": [{"name": "all"}], "outputs": {"figures": False, "range_doppler": False}})
    a = scenario.run(cfg)
    b = scenario.run(cfg.override({"sea.clutter": "off", "sea.roughness": "none"}))
    assert np.array_equal(a.cases[0].echo, b.cases[0].echo)
    assert "clutter" not in a.info and "clutter" not in a.info["timing_s"]
    assert build.plan(cfg).clutter is None
    ss = np.random.SeedSequence(7).spawn(3)
    old = [np.random.Generator(np.random.PCG64(s)).standard_normal(4) for s in ss]
    new = build.streams(7)
    for name, o in zip(("motion", "noise", "mesh"), old):
        assert np.array_equal(new[name].standard_normal(4), o)
    assert config.validate({"sea": {"clutter": False}}).sea.clutter == "off"  # YAML 1.1 reads `off` as false


def test_config_errors():
    for bad, msg in [({"sea": {"clutter": "tsc"}}, "sea.clutter: must be one of ['off', 'nrl', 'git', 'hybrid'], got 'tsc'"),
                     ({"sea": {"clutter_shape": 0}}, "sea.clutter_shape: must be > 0, got 0"),
                     ({"sea": {"roughness": "rough"}}, "sea.roughness: must be one of ['none', 'ament', 'miller_brown'], got 'rough'"),
                     ({"sea": {"clutter_texture_time_s": -1}}, "sea.clutter_texture_time_s: must be > 0, got -1"),
                     ({"sea": {"clutter_texture_length_m": 0}}, "sea.clutter_texture_length_m: must be > 0, got 0"),
                     ({"sea": {"clutter_velocity_spread_m_s": -0.1}}, "sea.clutter_velocity_spread_m_s: must be >= 0, got -0.1"),
                     ({"radar": {"azimuth_beamwidth_deg": 0}}, "radar.azimuth_beamwidth_deg: must be > 0, got 0"),
                     ({"radar": {"elevation_beamwidth_deg": 200}}, "radar.elevation_beamwidth_deg: must be <= 180, got 200"),
                     ({"radar": {"polarization": "C"}}, "radar.polarization: must be one of ['V', 'H'], got 'C'"),
                     ({"geometry": {"earth": "round"}}, "geometry.earth: must be one of ['flat', '4/3'], got 'round'")]:
        with pytest.raises(ConfigError) as e:
            config.validate(bad)
        assert str(e.value) == msg


def test_validity_warning_becomes_a_notice():
    p = _plan(sea={"clutter": "git"}, radar={"height_m": 2000.0})  # grazing ~ 22 deg: beyond GIT's 10 deg
    assert any("git model is fitted to grazing angles" in n for n in p.notices)


def test_configs_folders_agree():
    a = ROOT / "configs" / "paper_sea_state_4_clutter.yaml"
    assert a.read_bytes() == (ROOT / "shipsim" / "data" / "configs" / a.name).read_bytes()


# -- rough-sea multipath ------------------------------------------------------------------------------------------
def test_roughness_formulas():
    from scipy.special import i0

    sh, lam = 0.47, 0.1
    psi = np.radians([0.1, 0.3, 1.0, 3.0])
    g = (4 * math.pi * sh * np.sin(psi) / lam) ** 2
    assert np.allclose(rough.roughness_factor("ament", sh, psi, lam), np.exp(-g / 2), rtol=1e-14)
    assert np.allclose(rough.roughness_factor("miller_brown", sh, psi, lam), np.exp(-g / 2) * i0(g / 2),
                       rtol=1e-12)
    mb = rough.roughness_factor("miller_brown", sh, psi, lam)
    am = rough.roughness_factor("ament", sh, psi, lam)
    assert np.all(mb >= am) and np.all(mb <= 1)
    assert np.all(rough.roughness_factor("ament", 0.0, psi, lam) == 1)


@pytest.mark.parametrize("model", ["ament", "miller_brown"])
def test_rough_sea_multipath_in_the_image_method(model):
    """The image-method sea paths are scaled by rho(psi) per bounce (point-sea and sea-point once, sea-point-sea
    twice, each at the mirrored ray's grazing angle), and with Hs = 0 the run equals the flat sea bit for bit."""
    from shipsim.backends.base import PoseBlock, apply_rules
    from shipsim.backends.image_method import ImageMethodBackend
    from shipsim.ship.scatterers import ScattererSet

    over = {"backend": "image_method", "duration_s": 0.2, "cases": [{"name": "all"}],
            "outputs": {"figures": False, "range_doppler": False}}
    cfg = config.load(ROOT / "configs" / "paper_sea_state_4.yaml").override(over)
    flat = build.plan(cfg.override({"sea.reflect": True}))
    rgh = build.plan(cfg.override({"sea.reflect": True, "sea.roughness": model}))
    assert rgh.sea.sigma_h == pytest.approx(1.88 / 4)
    pos = np.array([[[5000.0, 3.0, 6.0], [5010.0, -2.0, 2.0]]])
    two = ScattererSet(pos[0] - np.array([5000.0, 0, 0]), np.array([1.0, 2.0]), ["a", "b"])
    blk = PoseBlock(np.zeros(1), pos, np.zeros_like(pos), np.array([[5000.0, 0, 0]]), np.zeros((1, 3)),
                    np.eye(3)[None])
    ca = dataclasses.replace(flat.backend.context, scatterers=two)
    cb = dataclasses.replace(rgh.backend.context, scatterers=two)
    pa = apply_rules(ImageMethodBackend(ca).paths(blk), blk, two, flat.radar.position, flat.sea)
    pb = apply_rules(ImageMethodBackend(cb).paths(blk), blk, two, rgh.radar.position, rgh.sea)
    h = flat.radar.position[2]
    for j in range(2):
        d2 = np.linalg.norm(pos[0, j] - np.array([0, 0, -h]))
        rho = float(rough.roughness_factor(model, 1.88 / 4, math.asin((pos[0, j, 2] + h) / d2),
                                           flat.radar.wavelength))
        for kind, powr in ((0, 0), (1, 1), (2, 1), (3, 2)):
            col = kind * 2 + j
            assert pb.gain[0, col] == pytest.approx(pa.gain[0, col] * rho**powr, rel=1e-12)
    calm = cfg.override({"sea.reflect": True, "sea.sea_state": 0})
    a = scenario.run(calm)
    b = scenario.run(calm.override({"sea.roughness": model}))
    assert np.array_equal(a.cases[0].echo, b.cases[0].echo)
