"""Sea spectra, sea-state table, spreading and encounter transform against analytic identities."""

import math
import warnings

import numpy as np
import pytest

from shipsim.constants import G
from shipsim.errors import ConfigError
from shipsim.sea.spectra import WaveSpectrum
from shipsim.sea import (encounter_frequency, encounter_spectrum, make_spectrum, sea_state, spreading_function,
                         ittc_spectrum, jonswap_spectrum, bretschneider_spectrum, wrap_angle)
from shipsim.sea.encounter import encounter_spectrum_pointwise, singular_frequency
from shipsim.sea.spreading import direction_bins

W = np.linspace(0.0, 30.0, 600001)


def m0(s):
    return np.trapezoid(s, W)


@pytest.mark.parametrize("hs", [0.5, 0.88, 1.88, 5.0, 14.0])
def test_ittc_hs_from_m0(hs):
    # eq. 1 constants are rounded: 4 sqrt(A/(4B)) = 4 sqrt(0.7790/12.44) Hs = 1.0009 Hs -> within 0.2 %
    assert abs(4 * math.sqrt(m0(ittc_spectrum(W, hs))) / hs - 1) < 2e-3
    # closed form m0 = A / (4 B)
    # closed form m0 = A / (4 B), less the tail A / (4 w^4) beyond the grid
    assert m0(ittc_spectrum(W, hs)) == pytest.approx(8.1e-3 * G**2 / 4 * (hs**2 / 3.11 - 1 / W[-1] ** 4), rel=1e-6)


def test_ittc_peak_frequency():
    hs = 1.88
    s = ittc_spectrum(W, hs)
    wp = (0.8 * 3.11 / hs**2) ** 0.25
    assert W[np.argmax(s)] == pytest.approx(wp, abs=1e-4)
    assert make_spectrum("ittc", hs).peak_frequency == pytest.approx(wp, rel=1e-12)


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 7.0])
def test_jonswap_hs_exact(gamma):
    hs, tp = 3.0, 7.5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        s = jonswap_spectrum(W, hs, tp, gamma)
    assert abs(4 * math.sqrt(m0(s)) / hs - 1) < 1e-4
    assert W[np.argmax(s)] == pytest.approx(2 * math.pi / tp, abs=2e-3)


def test_jonswap_gamma1_is_bretschneider():
    np.testing.assert_allclose(jonswap_spectrum(W, 2.0, 7.0, 1.0), bretschneider_spectrum(W, 2.0, tp=7.0),
                               rtol=1e-8, atol=1e-14)


def test_bretschneider_periods():
    hs, tp = 2.5, 9.0
    from scipy.integrate import quad
    s = bretschneider_spectrum(W, hs, tp=tp)
    mm0, mm1 = (quad(lambda w: w**n * bretschneider_spectrum(np.array([w]), hs, tp=tp)[0], 0, np.inf,
                     limit=400, epsrel=1e-11)[0] for n in (0, 1))
    assert 4 * math.sqrt(mm0) == pytest.approx(hs, rel=1e-8)
    t1 = 2 * math.pi * mm0 / mm1
    # the same spectrum through T1 and through Tz
    np.testing.assert_allclose(bretschneider_spectrum(W, hs, t1=t1), s, rtol=1e-5, atol=1e-12)
    # Tz from the independently integrated m2 (its tail ~ w^-3 converges)
    mm2 = quad(lambda w: w**2 * bretschneider_spectrum(np.array([w]), hs, tp=tp)[0], 0, np.inf, limit=400,
               epsrel=1e-11)[0]
    tz = 2 * math.pi * math.sqrt(mm0 / mm2)
    np.testing.assert_allclose(bretschneider_spectrum(W, hs, tz=tz), s, rtol=1e-6, atol=1e-14)
    assert t1 / tp == pytest.approx(0.772, abs=1e-3)
    assert tz / tp == pytest.approx(0.710, abs=1e-3)


def test_jonswap_guards():
    with pytest.raises(ValueError, match=r"^gamma: JONSWAP peak enhancement must be in \[1, 10\], got 12$"):
        jonswap_spectrum(W, 2.0, 8.0, 12)
    with pytest.warns(UserWarning, match="Tp/sqrt"):
        jonswap_spectrum(W, 2.0, 12.0, 3.3)


def test_spectra_limits_finite():
    w = np.array([0.0, 1e-12, 1e-3, 0.05, 50.0, 1e3, 1e8])
    for s in (ittc_spectrum(w, 14.0), jonswap_spectrum(w, 14.0, 17.0), bretschneider_spectrum(w, 0.0, tp=5),
              ittc_spectrum(w, 0.0)):
        assert np.all(np.isfinite(s)) and np.all(s >= 0)
    assert ittc_spectrum(np.array([1e-3]), 14.0)[0] == 0.0


# Physics functions name their own parameter (never a config key) and raise a plain ValueError, one line.
@pytest.mark.parametrize("call,msg", [
    (lambda: make_spectrum("ittc", -1), "hs: must be >= 0, got -1"),
    (lambda: make_spectrum("pm2", 1.0),
     "kind: unknown spectrum kind 'pm2', expected one of ['ittc', 'bretschneider', 'jonswap']"),
    (lambda: make_spectrum("bretschneider", 1.0),
     "tp, t1, tz: give exactly one period for a two-parameter spectrum, got none"),
    (lambda: make_spectrum("bretschneider", 1.0, tp=8.0, tz=6.0),
     "tp, t1, tz: give exactly one period for a two-parameter spectrum, got tp=8.0, tz=6.0"),
    (lambda: make_spectrum("ittc", 1.0, tp=8.0),
     "tp: 'ittc' is the one-parameter spectrum of hs only (use 'bretschneider' to give a period), got tp=8.0"),
    (lambda: make_spectrum("jonswap", 1.0, tp=8.0, gamma="big"), "gamma: must be a number, got 'big'"),
    (lambda: make_spectrum("jonswap", 1.0, t1=-2.0), "t1: must be > 0, got -2.0"),
    (lambda: make_spectrum("x" * 200, 1.0),
     f"kind: unknown spectrum kind '{'x' * 76}..., expected one of ['ittc', 'bretschneider', 'jonswap']"),
    (lambda: ittc_spectrum(W, float("nan")), "hs: must be >= 0, got nan"),
    (lambda: bretschneider_spectrum(W, 1.0, tz=0.0), "tz: must be > 0, got 0.0"),
    (lambda: jonswap_spectrum(W, 1.0, None), "tp: must be a number, got None"),
    (lambda: jonswap_spectrum(W, 1.0, 4.0, 3.3, sigma_b=0.0), "sigma_b: must be > 0, got 0.0"),
    (lambda: WaveSpectrum("pm", 1.0)(W), "kind: unknown spectrum kind 'pm', expected one of "
     "['ittc', 'bretschneider', 'jonswap']"),
    (lambda: sea_state(11), "code: must be an integer 0-9, got 11"),
    (lambda: sea_state(2.5), "code: must be an integer 0-9, got 2.5"),
    (lambda: sea_state("4"), "code: must be an integer 0-9, got '4'"),
    (lambda: spreading_function(0.1, 0.0, "cos2s", -1.0), "s: must be > 0, got -1.0"),
    (lambda: spreading_function(0.1, 0.0, "cos4", 2.0),
     "kind: unknown spreading kind 'cos4', expected one of ['none', 'cos2s', 'cos2']"),
    (lambda: direction_bins(0.0, "cos2", 2.0, 0), "n: must be an integer >= 1, got 0"),
    (lambda: direction_bins(0.0, "cos2s", 2.0, "many"), "n: must be an integer >= 1, got 'many'"),
])
def test_bad_inputs_messages(call, msg):
    with pytest.raises(ValueError) as e:
        call()
    assert type(e.value) is ValueError and not isinstance(e.value, ConfigError)
    assert str(e.value) == msg and "\n" not in msg


def test_sea_state_table():
    assert sea_state(3).hs == 0.88 and sea_state(4).hs == 1.88
    for c in range(10):
        st = sea_state(c)
        assert st.hs_min <= st.hs <= st.hs_max


@pytest.mark.parametrize("theta0", [0.0, math.radians(10), math.radians(350), math.pi, -math.pi + 1e-9])
@pytest.mark.parametrize("kind,s", [("cos2s", 1.0), ("cos2s", 15.0), ("cos2s", 80.0), ("cos2", 0)])
def test_spreading_normalised_across_wrap(theta0, kind, s):
    th = np.linspace(-math.pi, math.pi, 200001)
    d = spreading_function(th, theta0, kind, s)
    assert np.trapezoid(d, th) == pytest.approx(1.0, abs=2e-4)
    # symmetric about theta0 through the wrap
    np.testing.assert_allclose(spreading_function(theta0 + 0.3, theta0, kind, s),
                               spreading_function(theta0 - 0.3, theta0, kind, s), rtol=1e-12)
    ang, wts = direction_bins(theta0, kind, s, 21)
    assert wts.sum() == pytest.approx(1.0, abs=1e-14)
    assert np.all(np.abs(ang) <= math.pi)


def test_wrap_angle():
    np.testing.assert_allclose(wrap_angle([3 * math.pi, -math.pi, 2 * math.pi + 0.1]), [math.pi, math.pi, 0.1])


def test_encounter_frequency_zero_speed_and_head():
    w = np.linspace(0.1, 3, 50)
    np.testing.assert_array_equal(encounter_frequency(w, 0.0, 0.3), w)
    np.testing.assert_allclose(encounter_frequency(w, 5.0, 0.0), w + w**2 * 5 / G)
    np.testing.assert_allclose(encounter_frequency(w, 5.0, math.pi / 2), w, atol=1e-12)
    assert singular_frequency(5.0, math.pi) == pytest.approx(G / 10)


@pytest.mark.parametrize("chi_deg", [0, 45, 90, 135, 180])
@pytest.mark.parametrize("speed", [0.0, 5.0, 10.0])
def test_encounter_spectrum_preserves_variance(chi_deg, speed):
    spec = make_spectrum("ittc", 1.88)
    ref = np.trapezoid(spec(W), W)
    for fold in (True, False):
        es = encounter_spectrum(spec, speed, math.radians(chi_deg), fold=fold)
        assert np.all(np.isfinite(es.density)) and np.all(es.density >= 0)
        assert es.variance == pytest.approx(ref, rel=2e-4)


def test_encounter_spectrum_through_singular_frequency():
    # following seas, 5 m/s: omega* = g/10 = 0.98 rad/s sits at the sea-state-4 peak (0.916 rad/s)
    spec = make_spectrum("ittc", 1.88)
    ws = singular_frequency(5.0, math.pi)
    edges = np.linspace(0, 80, 40001)
    es = encounter_spectrum(spec, 5.0, math.pi, edges=edges)
    assert np.all(np.isfinite(es.density))
    assert es.variance == pytest.approx(np.trapezoid(spec(W), W), rel=1e-3)
    # the density peaks at the fold omega_e* = omega*/2 (integrable singularity)
    assert es.centers[np.argmax(es.density)] == pytest.approx(ws / 2, abs=2 * (edges[1] - edges[0]))


def test_pointwise_eq3_matches_binned_head_seas():
    spec = make_spectrum("ittc", 1.88)
    w = np.linspace(0.2, 4, 4001)
    we, se = encounter_spectrum_pointwise(w, spec(w), 4.0, 0.0)
    # eq. 3 pointwise integrates to the same variance in head seas (monotonic map)
    assert np.trapezoid(se, we) == pytest.approx(np.trapezoid(spec(w), w), rel=1e-6)
    es = encounter_spectrum(spec, 4.0, 0.0, edges=np.linspace(0.3, 3, 271))
    np.testing.assert_allclose(es.density, np.interp(es.centers, we, se), rtol=2e-2, atol=1e-4)
