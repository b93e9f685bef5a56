"""Numerical stress tests: every case ends in a finite, documented result or a clear error/warning."""

import math
import tracemalloc
import warnings
from decimal import Decimal

import numpy as np
import pytest

from helpers import quick_config
from shipsim import config, scenario
from shipsim.constants import C0, G, KNOT
from shipsim.errors import ConfigError
from shipsim.motion import ClosedFormRAO, synthesize_motion
from shipsim.motion.rao import LCU_1610
from shipsim.sea import encounter_spectrum, make_spectrum
from shipsim.sea.encounter import singular_frequency

RAO = ClosedFormRAO(LCU_1610)
QUICK = {"duration_s": 0.5, "motion": {"num_frequencies": 40}, "outputs": {"figures": False, "range_doppler": False},
         "processing": {"spectrogram_length": 32, "spectrogram_hop": 8, "spectrogram_nfft": 64}}


def cfg(**over):
    return quick_config(QUICK, **over)


def finite_run(c):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", scenario.AliasWarning)
        r = scenario.run(c)
    for case in r.cases:
        assert np.all(np.isfinite(case.echo)) and np.all(np.isfinite(case.spectrogram.power))
        assert np.all(np.isfinite(case.motion)) and np.all(np.isfinite(case.motion_rate))
    return r


@pytest.mark.parametrize("chi_deg", [180.0, 135.0, 225.0])
def test_component_exactly_at_singular_encounter_frequency(chi_deg):
    spec = make_spectrum("ittc", 1.88)
    U = 5.0
    chi = math.radians(chi_deg)
    ws = singular_frequency(U, chi)
    # a band whose bin edge and a jittered component can land exactly on omega*
    m = synthesize_motion(spec, RAO, U, chi, seed=1, num_frequencies=64, band=(ws - 0.5, ws + 0.5))
    m.omega[10] = ws  # force a component exactly at the fold
    m.omega_e[10] = ws + ws**2 * U * math.cos(chi) / G
    s = m.synthesize(np.arange(0, 60, 0.01))
    assert np.all(np.isfinite(s.displacement)) and np.all(np.isfinite(s.velocity))
    es = encounter_spectrum(spec, U, chi, edges=np.linspace(0, 2 * ws, 2001))
    assert np.all(np.isfinite(es.density))
    # the integrable singularity: the largest bin is the one holding the fold value omega_e* = omega*/2
    k = int(np.argmax(es.density))
    assert es.edges[k] - 1e-9 <= ws / 2 <= es.edges[k + 1] + 1e-9


@pytest.mark.parametrize("kind,kw", [("ittc", {}), ("bretschneider", {"tp": 9.0}), ("jonswap", {"tp": 15.0})])
@pytest.mark.parametrize("hs", [0.0, 1e-6, 14.0])
def test_spectra_extreme_frequencies_and_heights(kind, kw, hs):
    w = np.concatenate([[0.0, 1e-300, 1e-12, 1e-3], np.geomspace(0.01, 1e4, 200), [1e10, np.inf]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # JONSWAP steepness band (documented warning)
        spec = make_spectrum(kind, hs, **kw)
        s = spec(w)
    assert np.all(np.isfinite(s)) and np.all(s >= 0)
    if hs == 0:
        assert np.all(s == 0)


def test_sea_state_9_run_finite_with_submerged_points():
    r = finite_run(cfg(sea={"sea_state": 9, "heading_deg": 90.0}, duration_s=12.0))
    # sea state 9 in beam seas: heave and roll dip the low hull points below the sea: they return nothing
    assert np.any(np.isnan(r.cases[0].doppler))
    assert np.any(np.isfinite(r.cases[0].doppler))


def test_hs_zero_run():
    r = finite_run(cfg(sea={"hs_m": 0.0}))
    assert np.all(r.cases[0].motion == 0)
    # no waves: only the geometric spread of the bulk Doppler over the ship's angular extent remains
    # (v (L / R) 2 / lambda ~ 2.6 m/s * 40 m / 5 km * 20 /m ~ 0.4 Hz)
    assert r.cases[0].metrics["extent_hz"] < 0.5


def test_one_hour_record_memory_bounded_and_phase_accurate():
    spec = make_spectrum("ittc", 1.88)
    m = synthesize_motion(spec, RAO, 2.5, math.radians(45), seed=4, num_frequencies=200,
                          dofs=("roll", "pitch"))
    t = np.arange(3600 * 500) / 500.0
    tracemalloc.start()
    s = m.synthesize(t)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    out_bytes = 3 * s.displacement.nbytes
    assert peak < out_bytes + 96 * 2**20  # outputs plus bounded chunk work space
    # phase still right at the end: direct float64 evaluation at the last samples
    ref = m.evaluate_direct(t[-3:])
    np.testing.assert_allclose(s.displacement[:, -3:], ref, atol=1e-11)


@pytest.mark.parametrize("range_m", [50e3, 200e3])
def test_long_range_float64_lengths(range_m):
    from decimal import localcontext

    from helpers import sinusoidal_motion
    from shipsim.backends.free_space import free_space_paths
    from shipsim.radar._kernels import propagated
    from shipsim.ship.kinematics import ShipTrack, scatterer_states
    from shipsim.ship.scatterers import landing_craft_scatterers

    r = finite_run(cfg(geometry={"range_m": range_m}, radar={"noise": False}, duration_s=0.2))
    # the echo peaks where the exact range says
    c = r.cases[0]
    k = np.unravel_index(np.argmax(np.abs(c.echo)), c.echo.shape)
    assert abs(r.ranges[k[1]] - range_m) < 30.0
    # the backend's two-way lengths of a rolling, moving ship against a 50-digit decimal computation from the
    # same float64 positions: float64 to a few ulp, so the carrier phase is right to << 1 mrad at this range
    t = np.arange(4) * 0.37
    body = landing_craft_scatterers().positions
    pos, vel, *_ = scatterer_states(ShipTrack((range_m, 1234.5, 0.0), 0.7, 5.0),
                                    sinusoidal_motion(t, 3, 0.1, 1.3), body)
    radar = np.array([0.0, 0.0, 20.0])
    lam = C0 / 3e9
    paths = free_space_paths(t, pos, vel, np.ones(len(body)), radar, lam)
    assert paths.length.dtype == np.float64
    with localcontext() as ctx:
        ctx.prec = 50
        rad = [Decimal(float(x)) for x in radar]
        exact_d = [[2 * sum((Decimal(float(a)) - b) ** 2 for a, b in zip(p, rad)).sqrt() for p in row] for row in pos]
        exact = np.array([[float(x) for x in row] for row in exact_d])
        cyc = [x / (Decimal(C0) / Decimal(3e9)) for x in exact_d[0]]  # L / lambda [cycles] of the first pulse
        ph_exact = np.array([float(-2 * Decimal(math.pi) * (cy - int(cy))) for cy in cyc])
    err = np.abs(paths.length - exact)
    assert np.all(err <= 4 * np.spacing(exact)), err.max()
    # the synthesis kernel's carrier phase exp(-j 2 pi L / lambda) from the float64 length, against the decimal
    # phase of the exact length: the float64 product L / lambda keeps ~1e-9 cycle at 4e6 cycles
    ph = np.array([np.angle(propagated(1.0 + 0j, L, 1.0 / lam)) for L in paths.length[0]])
    dph = np.angle(np.exp(1j * (ph - ph_exact)))
    assert np.max(np.abs(dph)) < 1e-6


def test_micro_doppler_beyond_prf_warns():
    c = cfg(sea={"sea_state": 7}, radar={"prf_hz": 50.0}, processing={"motion_compensation": False,
            "spectrogram_length": 16, "spectrogram_hop": 4, "spectrogram_nfft": 32}, duration_s=2.0)
    with pytest.warns(scenario.AliasWarning, match="aliases"):
        scenario.run(c)


@pytest.mark.parametrize("sea,speed_kn", [({"heading_deg": 0.0}, 0.0), ({"heading_deg": 90.0}, 5.0),
                                          ({"heading_deg": 0.0}, 11.0), ({"heading_deg": 180.0}, 0.0)])
def test_speeds_and_headings(sea, speed_kn):
    r = finite_run(cfg(sea=sea, ship={"speed_kn": speed_kn}))
    if sea["heading_deg"] in (0.0, 180.0):
        assert r.cases[0].metrics["std_roll"] < 1e-12  # head / following long-crested seas: no roll


def test_encounter_frequency_near_zero_for_dominant_waves():
    # following seas at U = g / omega_p: the dominant waves are met at omega_e ~ 0
    spec = make_spectrum("ittc", 1.88)
    U = G / spec.peak_frequency
    r = finite_run(cfg(sea={"heading_deg": 180.0}, ship={"speed_kn": U / KNOT}, duration_s=1.0))
    assert np.all(np.isfinite(r.model.coef))
    assert np.min(np.abs(r.model.omega_e)) < 0.05


def test_one_scatterer_and_one_pulse(tmp_path):
    csv = tmp_path / "one.csv"
    csv.write_text("x_m,y_m,z_m,rcs_m2\n0,0,5,1\n")
    finite_run(cfg(ship={"scatterers": str(csv)}))
    r = finite_run(cfg(duration_s=0.002))  # one pulse
    assert r.info["num_pulses"] == 1


def test_ten_thousand_scatterers(tmp_path):
    rng = np.random.default_rng(0)
    pts = rng.uniform([-19, -4.4, 0.5], [19, 4.4, 12], (10000, 3))
    csv = tmp_path / "many.csv"
    csv.write_text("x_m,y_m,z_m,rcs_m2\n" + "\n".join(f"{x},{y},{z},0.01" for x, y, z in pts) + "\n")
    r = finite_run(cfg(ship={"scatterers": str(csv)}, duration_s=0.2))
    assert r.info["num_scatterers"] == 10000


def test_high_prf():
    r = finite_run(cfg(radar={"prf_hz": 10000.0}, duration_s=0.3))
    assert r.info["num_pulses"] == 3000


def test_refuses_what_exceeds_limits():
    with pytest.raises(ConfigError, match=r"duration_s: gives 36000000 pulses, above the limit 5000000"):
        config.resolve({"duration_s": 3600, "radar": {"prf_hz": 10000}})
    with pytest.raises(ConfigError, match=r"duration_s: the run needs about .* GiB .* above the limit"):
        scenario.run(config.resolve({"duration_s": 3600.0, "radar": {"prf_hz": 1000.0}}))
    with pytest.raises(ConfigError, match=r"geometry.range_m: the ship .* comes within the radar's blind range 1499 m"):
        scenario.run(cfg(geometry={"range_m": 500.0}))


@pytest.mark.parametrize("npulses", [2, 3, 4, 5, 9, 17, 25, 64, 127, 128, 129, 135, 139])
def test_short_records_give_a_spectrogram(npulses):
    from shipsim.radar.processing import spectrogram

    x = np.exp(2j * np.pi * 20.0 * np.arange(npulses) / 500.0)
    sg = spectrogram(x, 500.0, "hann", min(128, npulses), 8, 256)
    assert sg.power.shape[1] >= 1 and np.all(np.isfinite(sg.power))
    assert sg.doppler.size == sg.power.shape[0]
    # the tone is where it should be (within a bin, or the resolution of so short a record)
    assert abs(sg.ridge()[0] - 20.0) <= max(sg.resolution, 500.0 / npulses)


def test_short_run_end_to_end():
    r = finite_run(cfg(duration_s=0.05, processing={"spectrogram_length": 128, "spectrogram_hop": 8,
                                                   "spectrogram_nfft": 256}))
    assert r.info["num_pulses"] == 25
