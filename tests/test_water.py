"""Sea-water permittivity (ITU-R P.527-6) and flat-interface Fresnel reflection against analytic identities and
independent values."""

import math

import numpy as np
import pytest

from shipsim.errors import ConfigError
from shipsim.sea.water import (EPS0, WATER_MODELS, debye_parameters, effective_conductivity, fresnel_reflection,
                               seawater_conductivity, seawater_permittivity)

PSI = np.linspace(0.0, np.pi / 2, 2001)
LOSSLESS = [1.5, 2.25, 9.0, 81.0]


def klein_swift(f, t, s):
    """Klein & Swift (1977) single-Debye sea water, an independent model (eps, sigma). Coefficients as in WRF's
    epsalt.inc (https://www2.mmm.ucar.edu/wrf/users/wrfda/code_viewer/raw_code/html_code/ssmi/epsalt.inc.html)
    and, identically, in a petrophysics implementation of the paper's eqs 5 and 13-18 (eps_w_klsw)."""
    es = (87.134 - 1.949e-1 * t - 1.276e-2 * t**2 + 2.491e-4 * t**3) * (
        1 + 1.613e-5 * s * t - 3.656e-3 * s + 3.21e-5 * s**2 - 4.232e-7 * s**3)
    tau = (1.768e-11 - 6.086e-13 * t + 1.104e-14 * t**2 - 8.111e-17 * t**3) * (
        1 + 2.282e-5 * s * t - 7.638e-4 * s - 7.760e-6 * s**2 + 1.105e-8 * s**3)
    d = 25.0 - t
    beta = 2.033e-2 + 1.266e-4 * d + 2.464e-6 * d**2 - s * (1.849e-5 - 2.551e-7 * d + 2.551e-8 * d**2)
    sig = s * (0.182521 - 1.46192e-3 * s + 2.09324e-5 * s**2 - 1.28205e-7 * s**3) * np.exp(-d * beta)
    return 4.9 + (es - 4.9) / (1 + 2j * np.pi * f * tau) - 1j * sig / (2 * np.pi * f * EPS0), sig


# ---------------------------------------------------------------- Fresnel reflection

@pytest.mark.parametrize("eps", LOSSLESS + [complex(seawater_permittivity(3e9)), 5 - 2j])
def test_normal_incidence(eps):
    # psi = pi/2: Gamma_H = (1 - sqrt(eps)) / (1 + sqrt(eps)) (E-field ratio), Gamma_V = -Gamma_H
    n = np.sqrt(complex(eps))
    gh = fresnel_reflection(eps, np.pi / 2, "H")
    gv = fresnel_reflection(eps, np.pi / 2, "V")
    assert gh == pytest.approx((1 - n) / (1 + n), rel=1e-12, abs=1e-14)
    assert gv == pytest.approx(-gh, rel=1e-12, abs=1e-14)


SEA_3GHZ = complex(seawater_permittivity(3e9))


@pytest.mark.parametrize("pol", ["V", "H"])
@pytest.mark.parametrize("eps", LOSSLESS + [SEA_3GHZ, complex(seawater_permittivity(1e10, 0, 0))])
def test_grazing_limit_is_minus_one(eps, pol):
    assert fresnel_reflection(eps, 0.0, pol) == -1
    # first order: Gamma = -1 + 2 a psi / q0 with a = eps (V) or 1 (H), q0 = sqrt(eps - 1)
    psi = 1e-7
    a = eps if pol == "V" else 1.0
    assert fresnel_reflection(eps, psi, pol) == pytest.approx(-1 + 2 * a * psi / np.sqrt(complex(eps) - 1), abs=1e-11)


@pytest.mark.parametrize("f", [1e8, 1e9, 3e9, 1e10, 9.4e10])
@pytest.mark.parametrize("t", [-2.0, 15.0, 30.0])
def test_lossy_bounded_and_v_below_h(f, t):
    eps = seawater_permittivity(f, t, 35.0)
    gv, gh = fresnel_reflection(eps, PSI[1:], "V"), fresnel_reflection(eps, PSI[1:], "H")  # -1 at psi = 0
    assert np.all(np.abs(gv) < 1) and np.all(np.abs(gh) < 1)
    assert np.all(np.abs(gv) <= np.abs(gh) + 1e-15)


@pytest.mark.parametrize("eps", LOSSLESS)
def test_brewster_angle(eps):
    psi_b = math.atan(1 / math.sqrt(eps))  # tan psi_B = 1/sqrt(eps) in grazing terms
    assert abs(fresnel_reflection(eps, psi_b, "V")) < 1e-14
    gv = fresnel_reflection(eps, PSI, "V")
    assert np.all(gv.real[PSI < psi_b - 1e-9] < 0) and np.all(gv.real[PSI > psi_b + 1e-9] > 0)
    assert np.allclose(gv.imag, 0.0, atol=1e-15)
    assert np.all(np.abs(fresnel_reflection(eps, PSI[1:], "H")) > 0.0)  # no Brewster angle in H


@pytest.mark.parametrize("eps", LOSSLESS + [SEA_3GHZ, complex(seawater_permittivity(1e10, 5, 30))])
def test_energy_conservation(eps):
    # power flux through the interface: |Gamma|^2 + T = 1 with q = sqrt(eps - cos^2 psi),
    # T_H = Re(q) / sin(psi) |1 + Gamma_H|^2 (E continuous),
    # T_V = Re(q / eps) / sin(psi) |1 + Gamma_V|^2 (H continuous);
    # exact for lossy media too, the flux being taken at the interface
    psi = PSI[1:]
    q = np.sqrt(eps - np.cos(psi) ** 2)
    gh, gv = fresnel_reflection(eps, psi, "H"), fresnel_reflection(eps, psi, "V")
    assert np.allclose(np.abs(gh) ** 2 + q.real / np.sin(psi) * np.abs(1 + gh) ** 2, 1.0, rtol=0, atol=1e-12)
    assert np.allclose(np.abs(gv) ** 2 + (q / eps).real / np.sin(psi) * np.abs(1 + gv) ** 2, 1.0, rtol=0, atol=1e-12)


def test_total_reflection_below_unity_eps():
    # eps < cos^2 psi (the branch cut): evanescent transmitted wave, |Gamma| = 1, the same on both sides of the cut
    for eps in (0.5 + 0j, complex(0.5, -0.0)):
        g = fresnel_reflection(eps, 0.2, "H")
        assert abs(g) == pytest.approx(1.0, abs=1e-14)
        assert g == pytest.approx((math.sin(0.2) + 1j * math.sqrt(math.cos(0.2) ** 2 - 0.5))
                                  / (math.sin(0.2) - 1j * math.sqrt(math.cos(0.2) ** 2 - 0.5)), abs=1e-14)


def test_vacuum_reflects_nothing():
    assert np.all(fresnel_reflection(1.0, PSI, "V") == 0) and np.all(fresnel_reflection(1.0, PSI, "H") == 0)


def test_fresnel_broadcasts():
    eps = seawater_permittivity(np.array([1e9, 3e9, 1e10]))[:, None]
    g = fresnel_reflection(eps, PSI[None, :5], "v")
    assert g.shape == (3, 5) and g.dtype == complex
    assert g[1, 3] == fresnel_reflection(eps[1, 0], PSI[3], "V")
    assert np.isscalar(fresnel_reflection(81.0, 0.3, "H"))


# ---------------------------------------------------------------- permittivity and conductivity

def test_reference_point_3ghz():
    # 3 GHz, 20 degC, 35 psu: eps' about 70, effective conductivity 6-7 S/m; exp(+j omega t): Im(eps) < 0
    eps = seawater_permittivity(3e9, 20.0, 35.0)
    assert eps.real == pytest.approx(69.753, abs=1e-3)
    assert -eps.imag == pytest.approx(39.869, abs=1e-3)
    s = effective_conductivity(3e9, 20.0, 35.0)
    assert 6.0 < s < 7.0 and s == pytest.approx(6.654, abs=1e-3)
    assert s == pytest.approx(-eps.imag * 2 * np.pi * 3e9 * EPS0, rel=1e-15)
    # Sionna RT's material model eps' - j sigma / (eps0 omega) rebuilds eps exactly
    assert eps.real - 1j * s / (EPS0 * 2 * np.pi * 3e9) == pytest.approx(eps, rel=1e-14)


@pytest.mark.parametrize("f", [1e9, 3e9, 1e10])
def test_against_klein_swift(f):
    # Independent single-Debye model (Klein & Swift 1977) at 20 degC, 35 psu: 72.25 - j89.92 (1 GHz),
    # 70.55 - j39.94 (3 GHz), 55.85 - j37.71 (10 GHz); P.527-6 is within 1.3 % of it in eps' and 0.8 % in eps''
    ks, _ = klein_swift(f, 20.0, 35.0)
    eps = seawater_permittivity(f, 20.0, 35.0)
    assert eps.real == pytest.approx(ks.real, rel=0.015)
    assert eps.imag == pytest.approx(ks.imag, rel=0.01)


def test_models_agree():
    # ITU-R P.527-6 (Liebe 1991 pure water) and Meissner & Wentz (2004): independent pure-water fits
    f = np.geomspace(1e9, 1e10, 51)[:, None, None]
    t = np.array([0.0, 10.0, 20.0, 30.0])[None, :, None]
    s = np.array([0.0, 20.0, 35.0, 40.0])[None, None, :]
    a = seawater_permittivity(f, t, s)
    b = seawater_permittivity(f, t, s, model="meissner-wentz-2004")
    assert np.max(np.abs(a.real / b.real - 1)) < 0.02
    assert np.max(np.abs(a.imag / b.imag - 1)) < 0.02


def test_f1_salinity_coefficient_sign():
    # P.527-6 eq. 18 prints +3.5594e-7 T^3 (from Meissner & Wentz 2012 Table VII); the authors' RSS code and RTTOV
    # use -3.5594e-7, and RSS continues the polynomial above 30 degC with 1 + S (9.1873715e-4 + 1.5012396e-4 (T-30)):
    # with the corrected sign the two meet at 30 degC
    for t in (30.0, 20.0):
        r = debye_parameters(t, 35.0).f1_hz / debye_parameters(t, 0.0).f1_hz
        poly = (r - 1) / 35.0
        if t == 30.0:
            assert poly == pytest.approx(9.1873715e-4, rel=1e-5)  # 9.187350e-4
        else:
            assert poly == pytest.approx(2.3232e-3 - 7.9208e-5 * t + 3.6764e-6 * t**2 - 3.5594e-7 * t**3
                                         + 8.9795e-9 * t**4, rel=1e-12)


@pytest.mark.parametrize("model", WATER_MODELS)
@pytest.mark.parametrize("t,s", [(0.0, 0.0), (20.0, 0.0), (20.0, 35.0), (-2.0, 40.0), (35.0, 10.0)])
def test_static_and_optical_limits(model, t, s):
    p = debye_parameters(t, s, model)
    eps = seawater_permittivity(1e3, t, s, model)  # f -> 0: eps' -> eps_s, eps'' -> sigma / (omega eps0)
    assert eps.real == pytest.approx(p.eps_s, rel=1e-9)
    assert effective_conductivity(1e3, t, s, model) == pytest.approx(float(p.sigma_s_m), rel=1e-5, abs=1e-12)
    assert p.eps_s > p.eps_1 > p.eps_inf > 1 and p.f2_hz > p.f1_hz > 0
    # high frequencies: eps' falls monotonically towards eps_inf
    f = np.geomspace(1e8, 1e12, 400)
    e = seawater_permittivity(f, t, s, model)
    assert np.all(np.diff(e.real) < 0) and e.real[-1] > p.eps_inf and np.all(e.imag < 0)


def test_pure_water_static_permittivity():
    # eps_s of pure water against the CRC handbook fit (Weast 1986, as quoted in
    # https://rdrr.io/github/TillF/FDR2soilmoisture/man/eps_water.html): 80.36 at 20 degC. Liebe et al. (P.527-6)
    # give 80.07, Meissner & Wentz 80.22, Klein & Swift 80.09: all within 0.5 % from 0 to 40 degC
    for t in (0.0, 10.0, 20.0, 30.0, 40.0):
        crc = 78.54 * (1 - 4.5791e-3 * (t - 25) + 1.19e-5 * (t - 25) ** 2 - 2.8e-8 * (t - 25) ** 3)
        for model in WATER_MODELS:
            assert float(debye_parameters(t, 0.0, model).eps_s) == pytest.approx(crc, rel=5e-3)
    assert float(debye_parameters(20.0, 0.0).eps_s) == pytest.approx(77.66 + 103.3 * (300 / 293.15 - 1), rel=1e-15)


def test_conductivity_reference_values():
    # PSS-78 / TEOS-10 reference: C(35 psu, 15 degC, 0 dbar) = 42.9140 mS/cm (Culkin & Smith 1980, UNESCO 1983;
    # gsw_C3515 of the GSW toolbox, http://www.TEOS-10.org)
    assert seawater_conductivity(15.0, 35.0) == pytest.approx(4.29140, rel=2e-5)
    # GSW (Rust crate gsw 0.0.6, c_from_sp docs): C(34.86, 10 degC, 100 dbar) = 37.99819884763376 mS/cm; the
    # pressure of 100 dbar raises C by 0.12 % (PSS-78), so the surface value is 37.953
    assert seawater_conductivity(10.0, 34.86) == pytest.approx(3.7998199 / 1.00119, rel=5e-4)
    # Klein & Swift's independent conductivity fit, 0-30 degC, 20-40 psu: within 0.3 %
    for t in (0.0, 10.0, 20.0, 30.0):
        for s in (20.0, 35.0, 40.0):
            assert seawater_conductivity(t, s) == pytest.approx(klein_swift(1e9, t, s)[1], rel=3e-3)


def test_pure_water_has_no_ionic_conductivity():
    assert seawater_conductivity(20.0, 0.0) == 0.0
    assert np.all(seawater_conductivity(np.linspace(-2, 40, 9), 0.0) == 0.0)
    p = debye_parameters(20.0, 0.0)
    f = 3e9
    dip = (p.eps_s - p.eps_1) / (1 + 1j * f / p.f1_hz) + (p.eps_1 - p.eps_inf) / (1 + 1j * f / p.f2_hz) + p.eps_inf
    assert seawater_permittivity(f, 20.0, 0.0) == pytest.approx(complex(dip), rel=1e-14)


def test_temperature_table_3ghz():
    # the docs table (docs/models.md): 3 GHz, 35 psu
    want = {10.0: (71.657, 37.770, 6.304), 20.0: (69.753, 39.869, 6.654), 30.0: (67.430, 43.354, 7.236)}
    for t, (re, im, sig) in want.items():
        eps = seawater_permittivity(3e9, t, 35.0)
        assert (eps.real, -eps.imag, effective_conductivity(3e9, t, 35.0)) == pytest.approx((re, im, sig), abs=1e-3)


def test_permittivity_broadcasts():
    e = seawater_permittivity(np.array([1e9, 3e9])[:, None], np.array([5.0, 15.0, 25.0]), 35.0)
    assert e.shape == (2, 3) and e.dtype == complex
    assert e[1, 2] == seawater_permittivity(3e9, 25.0, 35.0)
    assert np.isscalar(seawater_permittivity(3e9)) and np.isscalar(effective_conductivity(3e9))


# ---------------------------------------------------------------- errors

@pytest.mark.parametrize("kw,msg", [
    (dict(temperature_c=-2.5), "temperature_c: must be in [-2, 40] degC, got -2.5"),
    (dict(temperature_c=41), "temperature_c: must be in [-2, 40] degC, got 41.0"),
    (dict(temperature_c=[10, float("nan")]), "temperature_c: must be in [-2, 40] degC, got nan"),
    (dict(temperature_c="warm"), "temperature_c: must be a number, got 'warm'"),
    (dict(salinity_psu=-1), "salinity_psu: must be in [0, 40] psu, got -1.0"),
    (dict(salinity_psu=45), "salinity_psu: must be in [0, 40] psu, got 45.0"),
    (dict(frequency_hz=0.0), "frequency_hz: must be in (0, 1e+12] Hz, got 0.0"),
    (dict(frequency_hz=-3e9), "frequency_hz: must be in (0, 1e+12] Hz, got -3000000000.0"),
    (dict(frequency_hz=2e12), "frequency_hz: must be in (0, 1e+12] Hz, got 2000000000000.0"),
    (dict(model="debye"), "model: must be one of ['itu-r-p527-6', 'meissner-wentz-2004'], got 'debye'"),
])
def test_permittivity_errors(kw, msg):
    args = dict(frequency_hz=3e9, temperature_c=20.0, salinity_psu=35.0) | kw
    for fn in (seawater_permittivity, effective_conductivity):
        with pytest.raises(ValueError) as e:
            fn(**args)
        assert type(e.value) is ValueError and not isinstance(e.value, ConfigError)
        assert str(e.value) == msg and "\n" not in msg


def test_conductivity_errors():
    with pytest.raises(ValueError, match=r"^temperature_c: must be in \[-2, 40\] degC, got 50\.0$") as e:
        seawater_conductivity(50.0, 35.0)
    assert type(e.value) is ValueError
    with pytest.raises(ValueError, match=r"^salinity_psu: must be in \[0, 40\] psu, got 40\.5$") as e:
        seawater_conductivity(20.0, [35.0, 40.5])
    assert type(e.value) is ValueError


@pytest.mark.parametrize("args,msg", [
    ((81.0, 0.1, "X"), "polarization: must be 'V' or 'H', got 'X'"),
    ((81.0, 0.1, None), "polarization: must be 'V' or 'H', got None"),
    ((70 + 38j, 0.1, "V"), "eps: must have Im(eps) <= 0 (passive medium, exp(+j omega t)), got (70+38j)"),
    ((complex("nan"), 0.1, "V"), "eps: must be finite, got (nan+0j)"),
    ((81.0, -0.1, "H"), "grazing_rad: must be in [0, 1.5708], got -0.1"),
    ((81.0, [0.1, 2.0], "H"), "grazing_rad: must be in [0, 1.5708], got 2.0"),
    (("sea", 0.1, "V"), "eps: must be a complex number, got 'sea'"),
    ((81.0, 0.1, "V" * 100), f"polarization: must be 'V' or 'H', got '{'V' * 76}..."),
])
def test_fresnel_errors(args, msg):
    with pytest.raises(ValueError) as e:
        fresnel_reflection(*args)
    assert type(e.value) is ValueError and not isinstance(e.value, ConfigError)
    assert str(e.value) == msg


@pytest.mark.parametrize("sea", [{"temperature_c": 8.0, "salinity_psu": 31.0},
                                 {"permittivity": 72.0, "conductivity_s_m": 4.5}])
def test_a_sea_surface_s_permittivity_at_another_carrier_follows_the_one_rule(sea):
    """SeaSurface.permittivity_at (the Sionna backend's frequency change) gives, at the run's carrier, what the
    build stage put in the surface, and at another carrier the independent formula: Debye-ITU sea water
    (seawater_permittivity) or eps' - j sigma / (omega eps0) for explicit values."""
    from shipsim import config
    from shipsim.pipeline.build import build_sea_surface
    from shipsim.sea.water import seawater_permittivity

    s = build_sea_surface(config.validate({"sea": {"reflect": True, **sea}}).sea, 3.0e9)
    assert s.permittivity_at(3.0e9) == s.permittivity
    f = 9.4e9
    if "permittivity" in sea:
        want = complex(72.0, -4.5 / (2 * math.pi * f * EPS0))
    else:
        want = complex(seawater_permittivity(f, 8.0, 31.0))
    assert s.permittivity_at(f) == pytest.approx(want, rel=1e-12)
    assert abs(s.permittivity_at(f) - s.permittivity) > 1.0  # the carrier matters
