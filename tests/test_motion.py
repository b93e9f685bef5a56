"""RAOs and motion synthesis against analytic limits and independent integrals."""

import concurrent.futures
import copy
import dataclasses
import math

import numpy as np
import pytest

from shipsim.errors import ConfigError
from shipsim.motion import ClosedFormRAO, load_rao_table, synthesize_motion, response_variance
from shipsim.motion.rao import LCU_1610, DOFS
from shipsim.sea import encounter_frequency, make_spectrum

RAO = ClosedFormRAO(LCU_1610)
SS4 = make_spectrum("ittc", 1.88)
BAND = SS4.frequency_range(1e-5)


def test_rao_static_limits():
    w = np.array([1e-4])
    for chi in (0.0, 0.7, math.pi / 2, 2.5, math.pi):
        h = RAO(w, chi, 3.0)
        assert abs(h["heave"][0] - 1) < 1e-3  # the ship follows long waves
        k = w[0] ** 2 / 9.80665
        # pitch follows the wave slope along the ship: |pitch| -> k |cos chi|
        assert abs(h["pitch"][0]) == pytest.approx(k * abs(math.cos(chi)), rel=1e-3, abs=1e-15)
        assert abs(h["roll"][0]) == pytest.approx(k * abs(math.sin(chi)), rel=1e-3, abs=1e-15)
        # and their phases (docs/conventions.md): pitch > 0 bow down follows -slope_x = +j k cos(mu);
        # roll > 0 port up follows slope_y = -j k sin(mu); mu = pi - chi is the wave's direction of travel
        mu = math.pi - chi
        if abs(math.cos(mu)) > 1e-6:
            assert h["pitch"][0] / (1j * k * math.cos(mu)) == pytest.approx(1.0, rel=1e-3)
        if abs(math.sin(mu)) > 1e-6:
            assert h["roll"][0] / (-1j * k * math.sin(mu)) == pytest.approx(1.0, rel=1e-3)


@pytest.mark.parametrize("speed", [0.0, 3.0])
def test_rao_long_wave_phase_limit(speed):
    """In long waves a floating body follows the surface in phase: heave with the elevation, pitch with the slope
    along the ship. Keeping the damping phase of the dynamic factor but only the modulus of the excitation made
    heave lag by about kB (8 deg at 0.52 rad/s for the LCU, 25 deg at the sea-state-4 peak); the excitation's own
    damping phase cancels it. The lag must vanish as omega -> 0 and stay small while the wave is long against
    the ship (lambda > 4 L)."""
    w = np.array([0.05, 0.1, 0.2, 0.35, 0.52])
    assert 2 * math.pi * 9.80665 / w[-1] ** 2 > 4 * LCU_1610.length
    for chi in (0.0, math.pi):
        h = RAO(w, chi, speed)
        k = w**2 / 9.80665
        lag_heave = np.abs(np.degrees(np.angle(h["heave"])))
        lag_pitch = np.abs(np.degrees(np.angle(h["pitch"] / (1j * k * math.cos(math.pi - chi)))))
        for lag in (lag_heave, lag_pitch):
            assert np.all(np.diff(lag) >= 0)  # grows from zero with frequency
            assert lag[0] < 0.01 and lag[-1] < 3.5, (chi, lag)


def test_rao_head_and_beam_seas():
    w = np.linspace(0.2, 3.0, 300)
    head = RAO(w, 0.0, 3.0)
    assert np.max(np.abs(head["roll"])) < 1e-15 and np.max(np.abs(head["yaw"])) < 1e-15
    beam = RAO(w, math.pi / 2, 0.0)
    assert np.max(np.abs(beam["pitch"])) < 1e-12
    # roll peaks at the roll natural frequency (zero speed: omega_e = omega)
    wn = 2 * math.pi / LCU_1610.roll_natural_period
    wf = np.linspace(0.2, 3.0, 30001)
    peak = wf[np.argmax(np.abs(RAO(wf, math.pi / 2, 0.0)["roll"]))]
    assert peak == pytest.approx(wn, rel=0.05)


def test_rao_conjugate_symmetry_negative_encounter():
    # a following sea fast enough for omega_e < 0: H is finite, continuous across omega_e = 0, and the dynamic
    # factors obey H(-omega_e) = conj H(omega_e) (a real system)
    from shipsim.motion.rao import _dyn
    from shipsim.sea import encounter_frequency

    U, chi = 6.0, math.radians(150)
    w = np.linspace(0.5, 3.0, 20001)
    h = RAO(w, chi, U)
    for d in DOFS:
        assert np.all(np.isfinite(h[d]))
    we = encounter_frequency(w, U, chi)
    i0 = int(np.argmin(np.abs(we)))
    assert abs(we[i0]) < 1e-3
    for d in ("heave", "roll", "pitch", "yaw"):
        jump = np.abs(np.diff(h[d][i0 - 3:i0 + 4]))
        assert jump.max() < 20 * np.median(np.abs(np.diff(h[d]))) + 1e-12, d
    r = np.linspace(-3, 3, 61)
    np.testing.assert_allclose(_dyn(-r, 0.1), np.conj(_dyn(r, 0.1)), rtol=1e-14)


def test_zero_speed_encounter_equals_wave():
    m = synthesize_motion(SS4, RAO, 0.0, 0.6, seed=3, num_frequencies=50)
    np.testing.assert_array_equal(m.omega_e, m.omega)


def test_variance_equals_integral_any_grid():
    chi = math.pi / 2 - 0.3
    ref = {d: response_variance(SS4, RAO, 2.0, chi, d, BAND) for d in ("heave", "roll", "pitch", "yaw")}
    for n in (30, 100, 400):
        m = synthesize_motion(SS4, RAO, 2.0, chi, seed=1, num_frequencies=n)
        for d, v in ref.items():
            assert m.variance[DOFS.index(d)] == pytest.approx(v, rel=1e-4), (n, d)


def test_roll_variance_grid_refinement_and_record():
    """The roll resonance is resolved: the synthesised record's roll variance does not move when refined."""
    chi = math.radians(60)
    got = []
    for n in (60, 240):
        vs = []
        for seed in range(4):
            m = synthesize_motion(SS4, RAO, 2.0, chi, seed=seed, num_frequencies=n, dofs=("roll",))
            t = np.arange(0, 4000.0, 0.25)
            vs.append(np.var(m.synthesize(t)["roll"]))
        got.append(np.mean(vs))
    ref = response_variance(SS4, RAO, 2.0, chi, "roll", BAND)
    assert got[0] == pytest.approx(ref, rel=0.05)
    assert got[1] == pytest.approx(ref, rel=0.05)


def test_rates_are_derivatives():
    m = synthesize_motion(SS4, RAO, 3.0, 0.8, seed=2, num_frequencies=80)
    t = np.linspace(0, 60, 600001)
    s = m.synthesize(t)
    dt = t[1] - t[0]
    for i in range(2, 6):
        fd = np.gradient(s.displacement[i], dt)
        np.testing.assert_allclose(s.velocity[i][10:-10], fd[10:-10], atol=1e-6 * np.abs(s.velocity[i]).max() + 1e-15)
        fd2 = np.gradient(s.velocity[i], dt)
        np.testing.assert_allclose(s.acceleration[i][10:-10], fd2[10:-10],
                                   atol=1e-5 * np.abs(s.acceleration[i]).max() + 1e-15)


def _spectral_moments(spectrum, speed, chi, dof, n=200001):
    """Independent reference: int w_e^(2p) |H|^2 S dw for p = 0, 1, 2 (displacement, rate, acceleration) on a
    uniform grid over the spectrum's band, long-crested."""
    w = np.linspace(*spectrum.frequency_range(1e-5), n)
    we2 = encounter_frequency(w, speed, chi) ** 2
    base = np.abs(RAO(w, chi, speed)[dof]) ** 2 * spectrum(w)
    return [float(np.trapezoid(base * we2**p, w)) for p in range(3)]


def _model_moments(m, dof):
    c = np.abs(m.coef[DOFS.index(dof)]) ** 2 / 2
    return [float(np.sum(c * m.omega_e ** (2 * p))) for p in range(3)]


@pytest.mark.parametrize("heading_deg", [0, 30, 90, 135, 180])
@pytest.mark.parametrize("speed", [0.0, 2.0, 4.1, 6.0])
def test_rate_variance_equals_spectral_integral(heading_deg, speed):
    """Micro-Doppler is the rate of the motion: the model's displacement, rate and acceleration variances equal
    int w_e^(2p) |H|^2 S dw in head, bow, beam, quartering and following seas, for any seed and when the number of
    components is doubled. (Before the bins resolved the rate spectra, quartering seas at 8 kn gave 2.6x to 43x
    the yaw rate variance, the jittered tail component landing at w_e ~ -38 rad/s.)"""
    chi = math.radians(heading_deg)
    dofs = ("heave", "pitch") if heading_deg in (0, 180) else ("heave", "roll", "pitch", "yaw")
    ref = {d: _spectral_moments(SS4, speed, chi, d) for d in dofs}
    for n in (200, 400):
        for seed in (0, 1):
            m = synthesize_motion(SS4, RAO, speed, chi, seed=seed, num_frequencies=n)
            for d in dofs:
                got = _model_moments(m, d)
                assert got[0] == pytest.approx(ref[d][0], rel=1e-6), (n, seed, d)
                assert got[1] == pytest.approx(ref[d][1], rel=1e-3), (n, seed, d, "rate")
                assert got[2] == pytest.approx(ref[d][2], rel=2e-3), (n, seed, d, "acceleration")


def test_quartering_yaw_rate_of_long_records():
    """1 h records of yaw in quartering seas (sea state 4, 8 kn): the rms yaw rate is the spectral value within a
    few % for every seed (the sample variance of a 1 h record scatters by about 2 %)."""
    U, chi = 8 * 1852 / 3600, math.radians(135)
    ref = math.sqrt(_spectral_moments(SS4, U, chi, "yaw")[1])
    t = np.arange(0, 3600.0, 0.1)
    for seed in range(3):
        m = synthesize_motion(SS4, RAO, U, chi, seed=seed, dofs=("yaw",))
        rms = float(np.sqrt(np.mean(m.synthesize(t).rate("yaw") ** 2)))
        assert rms == pytest.approx(ref, rel=0.06), seed


def test_frequencies_sit_inside_narrow_encounter_bins():
    """No component may carry a wide band of encounter frequencies: in the quartering case that used to put the
    whole tail [2.96, 17.2] rad/s into one bin, neighbouring components now differ by a small fraction of w_e."""
    U, chi = 8 * 1852 / 3600, math.radians(135)
    m = synthesize_motion(SS4, RAO, U, chi, seed=0)
    om = np.sort(m.omega)
    we = np.abs(encounter_frequency(om, U, chi))
    gap = np.abs(np.diff(encounter_frequency(om, U, chi)))
    assert np.max(np.diff(om)) < 1.0
    # relative w_e step between neighbours, away from w_e = 0 (floored at 0.05 rad/s)
    assert np.max(gap / np.maximum(np.maximum(we[1:], we[:-1]), 0.05)) < 0.5


def _short_crested_reference(spectrum, speed, chi0, kind, s, dofs, nth=720, nw=4001):
    """Independent double integral int int w_e^(2p) |H(w, th)|^2 S(w) D(th) dth dw (midpoint rule in direction,
    trapezoid in frequency), {dof: [p = 0, 1, 2]}."""
    from shipsim.sea.spreading import spreading_function
    w = np.linspace(*spectrum.frequency_range(1e-5), nw)
    th = chi0 - math.pi + (np.arange(nth) + 0.5) * 2 * math.pi / nth
    dens = spreading_function(th, chi0, kind, s) * 2 * math.pi / nth
    out = {d: np.zeros(3) for d in dofs}
    sw = spectrum(w)
    for t_, d_ in zip(th, dens):
        if d_ > 0:
            h = RAO(w, t_, speed)
            we2 = encounter_frequency(w, speed, t_) ** 2
            for d in dofs:
                base = np.abs(h[d]) ** 2 * sw * d_
                out[d] += [np.trapezoid(base * we2**p, w) for p in range(3)]
    return out


def test_short_crested_bins_integrate_h_over_directions():
    """Each direction bin integrates |H|^2 S D with H varying across the bin (5 nodes per bin): the displacement
    variances are exact (with H at the bin centre, 15 bins gave roll 2 % low and yaw 1.6 % high); at zero speed the
    rates are too. At speed, one component per (frequency, direction bin) carries one w_e for DOFs whose weight
    moves differently across the bin (roll ~ sin^2, pitch ~ cos^2): the rate error that remains is the size
    documented in docs/models.md, below 2.5 % with 15 directions and halved or better with 31."""
    ss5 = make_spectrum("ittc", 3.25)
    ref = _short_crested_reference(ss5, 0.0, math.pi / 2, "cos2s", 10, ("roll", "yaw"))
    m = synthesize_motion(ss5, RAO, 0.0, math.pi / 2, spreading="cos2s", spreading_s=10, num_directions=15, seed=1)
    for d in ref:
        got = _model_moments(m, d)
        assert got[0] == pytest.approx(ref[d][0], rel=1e-4), d
        assert got[1] == pytest.approx(ref[d][1], rel=1e-3), d
    # H at the bin centre (one node) misses the displacement by about 2 %: the test can tell the two apart
    m1 = synthesize_motion(ss5, RAO, 0.0, math.pi / 2, spreading="cos2s", spreading_s=10, num_directions=15,
                           seed=1, direction_nodes=1)
    assert abs(_model_moments(m1, "roll")[0] / ref["roll"][0] - 1) > 0.01
    U, chi0 = 4.1, math.radians(135)
    ref = _short_crested_reference(ss5, U, chi0, "cos2s", 4, ("roll", "yaw"))
    errs = []
    for nd in (15, 31):
        m = synthesize_motion(ss5, RAO, U, chi0, spreading="cos2s", spreading_s=4, num_directions=nd, seed=1)
        e = []
        for d in ref:
            got = _model_moments(m, d)
            assert got[0] == pytest.approx(ref[d][0], rel=1e-4), (nd, d)
            e.append(abs(got[1] / ref[d][1] - 1))
        errs.append(max(e))
    assert errs[0] < 0.025 and errs[1] < 0.6 * errs[0]


def test_seeded_bit_identical_and_dof_switch():
    a = synthesize_motion(SS4, RAO, 3.0, 0.8, seed=7).synthesize(np.arange(0, 10, 0.002))
    b = synthesize_motion(SS4, RAO, 3.0, 0.8, seed=7).synthesize(np.arange(0, 10, 0.002))
    assert np.array_equal(a.displacement, b.displacement) and np.array_equal(a.velocity, b.velocity)
    c = synthesize_motion(SS4, RAO, 3.0, 0.8, seed=8).synthesize(np.arange(0, 10, 0.002))
    assert not np.array_equal(a.displacement, c.displacement)
    p = synthesize_motion(SS4, RAO, 3.0, 0.8, seed=7, dofs=("pitch",)).synthesize(np.arange(0, 10, 0.002))
    assert np.all(p["roll"] == 0) and np.all(p["heave"] == 0)
    np.testing.assert_allclose(p["pitch"], a["pitch"], atol=1e-12)


def test_with_dofs_selects_and_validates():
    m = synthesize_motion(SS4, RAO, 3.0, 0.8, seed=7, dofs=("heave", "roll", "pitch"), num_frequencies=40)
    t = np.arange(0, 10, 0.01)
    full = m.synthesize(t)
    r = m.with_dofs(["pitch", "roll"])
    assert r.enabled == ("roll", "pitch") and r.available == ("heave", "roll", "pitch")
    assert m.enabled == ("heave", "roll", "pitch")  # the original is untouched
    assert r.coef is m.coef and r.omega_e is m.omega_e  # same sea: shares the components, copies nothing
    s = r.synthesize(t)
    assert np.all(s["heave"] == 0) and s.rows_synthesized == 6 and full.rows_synthesized == 9
    np.testing.assert_allclose(s["roll"], full["roll"], atol=1e-12)
    assert r.with_dofs(["heave"]).synthesize(t, with_elevation=True).rows_synthesized == 4
    assert m.with_dofs([]).synthesize(t).rows_synthesized == 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.enabled = ("roll",)
    for bad, msg in [
        (("yaw",), "dofs: ['yaw'] not built into this model (it has coefficients for ['heave', 'roll', 'pitch']); "
                   "pass them to synthesize_motion(dofs=...)"),
        (("roll", "bounce"),
         "dofs: unknown DOF 'bounce', expected a subset of ['surge', 'sway', 'heave', 'roll', 'pitch', 'yaw']"),
        ("roll", "dofs: must be a sequence of DOF names (a subset of ['surge', 'sway', 'heave', 'roll', 'pitch', "
                 "'yaw']), got 'roll'"),
    ]:
        with pytest.raises(ValueError) as e:
            m.with_dofs(bad)
        assert type(e.value) is ValueError and str(e.value) == msg


def test_one_model_shared_by_threads_matches_serial():
    # synthesize writes nothing to the model: two threads (one model, different DOF sets) give the serial series
    m = synthesize_motion(SS4, RAO, 3.0, 0.8, seed=11, num_frequencies=120)
    info = copy.deepcopy(m.info)
    t = np.arange(0, 30, 0.002)
    sets = [("roll",), ("heave", "pitch"), DOFS, ("yaw", "sway"), ()]
    jobs = [(d, e) for d in sets for e in (False, True)] * 2

    def run(job):
        d, elev = job
        return m.with_dofs(d).synthesize(t, with_elevation=elev)

    serial = [run(j) for j in jobs]
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as ex:
        threaded = list(ex.map(run, jobs))
    # the model itself, shared by two threads
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as ex:
        both = list(ex.map(lambda e: m.synthesize(t, with_elevation=e), (False, True, False, True)))
    for (d, elev), a, b in zip(jobs, serial, threaded):
        assert a.enabled == b.enabled == tuple(x for x in DOFS if x in d)
        assert a.rows_synthesized == b.rows_synthesized == (3 * len(d) + elev if d else 0)
        for k in ("displacement", "velocity", "acceleration"):
            assert np.array_equal(getattr(a, k), getattr(b, k)), (d, elev, k)
        assert (a.elevation is None) == (not elev) and (not elev or np.array_equal(a.elevation, b.elevation))
    ref = m.synthesize(t, with_elevation=True)
    for s in both:
        assert np.array_equal(s.displacement, ref.displacement) and s.rows_synthesized in (18, 19)
    assert m.info == info and m.enabled == DOFS


def test_uniform_fast_path_matches_direct():
    m = synthesize_motion(SS4, RAO, 3.0, 2.4, seed=2)
    t = np.arange(0, 100, 0.002)
    s = m.synthesize(t)
    idx = np.array([0, 1234, 49999])
    np.testing.assert_allclose(s.displacement[:, idx], m.evaluate_direct(t[idx]), atol=1e-12)
    # a non-uniform grid takes the direct path and agrees
    s2 = m.synthesize(t[idx])
    np.testing.assert_allclose(s2.displacement, s.displacement[:, idx], atol=1e-12)


def test_hs_zero_and_no_nans():
    z = make_spectrum("ittc", 0.0)
    m = synthesize_motion(z, RAO, 0.0, 0.0, seed=1)
    s = m.synthesize(np.arange(0, 5, 0.01))
    assert np.all(s.displacement == 0) and np.all(np.isfinite(s.velocity))


def test_short_crested_variance_and_beam_roll():
    m = synthesize_motion(SS4, RAO, 0.0, 0.0, spreading="cos2s", spreading_s=4, num_directions=19, seed=1,
                          num_frequencies=60)
    # head seas on average, but spread waves give some roll (long-crested head seas give none)
    assert m.variance[DOFS.index("roll")] > 1e-6
    assert np.sum(np.abs(m.wave_coef) ** 2) / 2 == pytest.approx(np.trapezoid(SS4(np.linspace(*BAND, 200001)),
                                                                             np.linspace(*BAND, 200001)), rel=1e-4)


def _write(tmp_path, text):
    p = tmp_path / "rao.csv"
    p.write_text(text)
    return p


def test_table_rao_roundtrip(tmp_path):
    w = np.linspace(0.2, 2.5, 24)
    heads = np.arange(0, 360, 30)
    lines = ["omega_rad_s,heading_deg,dof,amplitude_si,phase_deg"]
    for dof in ("heave", "roll", "pitch"):
        for hd in heads:
            h = RAO(w, math.radians(hd), 0.0)[dof]
            for wi, hi in zip(w, h):
                lines.append(f"{float(wi)!r},{hd},{dof},{float(abs(hi))!r},{float(math.degrees(np.angle(hi)))!r}")
    tab = load_rao_table(_write(tmp_path, "\n".join(lines) + "\n"))
    # at table nodes: exact
    h = tab(w, math.radians(60), 0.0)
    np.testing.assert_allclose(h["roll"], RAO(w, math.radians(60), 0.0)["roll"], rtol=1e-9, atol=1e-15)
    # across the 360 wrap: heading 345 interpolates between 330 and 0
    h345 = tab(w, math.radians(345), 0.0)["heave"]
    mid = 0.5 * (RAO(w, math.radians(330), 0.0)["heave"] + RAO(w, 0.0, 0.0)["heave"])
    np.testing.assert_allclose(h345, mid, rtol=1e-9)
    # outside: heave -> 1 at omega -> 0, everything -> 0 at high omega
    assert abs(tab(np.array([1e-6]), 0.3)["heave"][0] - 1) < 1e-4
    assert abs(tab(np.array([40.0]), 0.3)["heave"][0]) < 1e-4
    assert np.all(tab(w, 0.3)["yaw"] == 0)


@pytest.mark.parametrize("text,match", [
    ("omega_rad_s,heading_deg,dof,phase_deg\n0.5,0,heave,0\n", r"rao.csv: header must have exactly one an amplitude"),
    ("omega_rad_s,dof,amplitude_si,phase_deg\n0.5,heave,1,0\n", r"rao.csv: missing column 'heading_deg'"),
    ("omega_rad_s,heading_deg,dof,amplitude_si,phase_deg\n0.5,0,heave,1,0\n0.4,0,heave,1,0\n",
     r"rao.csv:3: frequencies of dof heave, heading 0 deg are not strictly increasing \(0.5 then 0.4"),
    ("omega_rad_s,heading_deg,dof,amplitude_si,phase_deg\n0.5,0,heave,nan,0\n", r"rao.csv:2: column amplitude_si is not finite"),
    ("omega_rad_s,heading_deg,dof,amplitude_si,phase_deg\n0.5,0,bounce,1,0\n", r"rao.csv:2: dof must be one of"),
    ("omega_rad_s,heading_deg,dof,amplitude_si,phase_deg\n0.5,0,heave,x,0\n", r"rao.csv:2: column amplitude_si is not a number: 'x'"),
])
def test_table_errors(tmp_path, text, match):
    with pytest.raises(ConfigError, match=match):
        load_rao_table(_write(tmp_path, text))


def test_table_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="RAO table not found"):
        load_rao_table(tmp_path / "nope.csv")


# Physics code names its own parameter (never a config key such as ship.roll_period_s) in a plain ValueError.
@pytest.mark.parametrize("call,msg", [
    (lambda: synthesize_motion(SS4, RAO, 0.0, 0.0, dofs=("bounce",)),
     "dofs: unknown DOF 'bounce', expected a subset of ['surge', 'sway', 'heave', 'roll', 'pitch', 'yaw']"),
    (lambda: synthesize_motion(SS4, RAO, 0.0, 0.0, dofs="roll"),
     "dofs: must be a sequence of DOF names (a subset of ['surge', 'sway', 'heave', 'roll', 'pitch', 'yaw']), "
     "got 'roll'"),
    (lambda: synthesize_motion(SS4, RAO, 0.0, 0.0, num_frequencies=0),
     "num_frequencies: must be an integer >= 1, got 0"),
    (lambda: synthesize_motion(SS4, RAO, -1.0, 0.0), "speed: must be >= 0, got -1.0"),
    (lambda: synthesize_motion(SS4, RAO, float("nan"), 0.0), "speed: must be >= 0, got nan"),
    (lambda: synthesize_motion(SS4, RAO, 0.0, 0.0, spreading="cos3"),
     "spreading: unknown spreading kind 'cos3', expected one of ['none', 'cos2s', 'cos2']"),
    (lambda: synthesize_motion(SS4, RAO, 0.0, 0.0, spreading="cos2s", spreading_s=0.0),
     "spreading_s: must be > 0, got 0.0"),
    (lambda: synthesize_motion(SS4, RAO, 0.0, 0.0, spreading="cos2", num_directions=0),
     "num_directions: must be an integer >= 1, got 0"),
    (lambda: synthesize_motion(SS4, RAO, 0.0, 0.0, jitter=1.5), "jitter: must be in [0, 1], got 1.5"),
    (lambda: synthesize_motion(SS4, RAO, 0.0, 0.0, jitter="x"), "jitter: must be in [0, 1], got 'x'"),
    (lambda: synthesize_motion(SS4, RAO, 0.0, 0.0, direction_nodes=0),
     "direction_nodes: must be an integer >= 1, got 0"),
    (lambda: synthesize_motion(SS4, RAO, 0.0, 0.0, num_frequencies=5).synthesize(np.zeros((2, 3))),
     "t: must be 1-D, got shape (2, 3)"),
    (lambda: dataclasses.replace(LCU_1610, length=-1.0), "length: must be > 0, got -1.0"),
    (lambda: dataclasses.replace(LCU_1610, gm=0), "gm: must be > 0, got 0"),
    (lambda: dataclasses.replace(LCU_1610, yaw_period="long"), "yaw_period: must be a number, got 'long'"),
    (lambda: dataclasses.replace(LCU_1610, roll_period=-4.1), "roll_period: must be > 0, got -4.1"),
    (lambda: dataclasses.replace(LCU_1610, block_coefficient=0.1), "block_coefficient: must be in [0.2, 1], got 0.1"),
    (lambda: dataclasses.replace(LCU_1610, block_coefficient=None),
     "block_coefficient: must be a number, got None"),
    (lambda: dataclasses.replace(LCU_1610, roll_damping=2.0), "roll_damping: damping ratio must be in (0, 2), got 2.0"),
    (lambda: dataclasses.replace(LCU_1610, yaw_damping=float("nan")),
     "yaw_damping: damping ratio must be in (0, 2), got nan"),
])
def test_bad_inputs_messages(call, msg):
    with pytest.raises(ValueError) as e:
        call()
    assert type(e.value) is ValueError and not isinstance(e.value, ConfigError)
    assert str(e.value) == msg and "\n" not in msg


@pytest.mark.parametrize("omega,mu_deg", [(0.9, 130.0), (0.5, 30.0), (1.4, 75.0), (0.05, 45.0)])
def test_box_yaw_moment_against_surface_quadrature(omega, mu_deg):
    """Closed-form Froude-Krylov yaw moment vs a brute-force integral of pressure moments over the box faces."""
    from shipsim.constants import G as g, RHO_SEAWATER as rho
    from shipsim.motion.rao import box_yaw_moment

    L, B, T = 39.0, 5.0, 1.9
    k = omega**2 / g
    c, s = math.cos(math.radians(mu_deg)), math.sin(math.radians(mu_deg))
    n = 1200
    x = (np.arange(n) + 0.5) / n * L - L / 2
    y = (np.arange(n) + 0.5) / n * B - B / 2
    z = -(np.arange(400) + 0.5) / 400 * T
    ez = np.exp(k * z).sum() * T / 400

    def p(xx, yy):
        return rho * g * ez * np.exp(-1j * k * (xx * c + yy * s))
    # side walls: force on hull +y at y=-B/2 (p), -y at y=+B/2; moment x F_y
    n_sides = np.sum(x * (p(x, -B / 2) - p(x, B / 2))) * L / n
    # bow (x=+L/2, F_x = -p) and stern (x=-L/2, F_x = +p); moment -y F_x
    n_ends = np.sum(y * (p(L / 2, y) - p(-L / 2, y))) * B / n
    ref = n_sides + n_ends
    got = box_yaw_moment(np.array([k]), c, s, L, B, T)[0]
    assert abs(got - ref) < 2e-4 * abs(ref) + 1e-9


def test_roll_natural_period_imo_estimate():
    """Default roll period: IMO 2008 IS Code (MSC.267(85)) A 2.3.4, T = 2 C B / sqrt(GM), worked by hand for the
    LCU 1610 (B 8.8 m, T 1.9 m, L 39 m, GM 3.0 m): C = 0.373 + 0.023 * 4.6316 - 0.043 * 0.39 = 0.46275,
    T = 2 * 0.46275 * 8.8 / 1.7321 = 4.702 s. A given period wins."""
    assert LCU_1610.roll_natural_period == pytest.approx(4.702, abs=2e-3)
    assert dataclasses.replace(LCU_1610, roll_period=5.5).roll_natural_period == 5.5


@pytest.mark.parametrize("freq,amp,phase,speed", [
    ("omega_rad_s", "amplitude_si", "phase_deg", False),
    ("period_s", "amplitude_deg_per_m", "phase_rad", False),
    ("frequency_hz", "amplitude_si", "phase_deg", True),
])
def test_table_fast_reader_equals_row_reader(tmp_path, freq, amp, phase, speed):
    """The vectorised CSV reader gives exactly the row-by-row reader's table (and the packaged BEM table too)."""
    from shipsim.motion import bem

    rng = np.random.default_rng(5)
    ws = [0.3, 0.7, 1.1, 1.6]
    lines = [",".join(["dof", "heading_deg", freq, amp, phase] + (["speed_m_s"] if speed else []))]
    for u in ([0.0, 3.0] if speed else [0.0]):
        for d in ("roll", "heave", "pitch"):
            for h in (0, 90, 180, 270):
                for w in (ws[::-1] if freq == "period_s" else ws):
                    f = {"omega_rad_s": w, "period_s": 2 * math.pi / w, "frequency_hz": w / (2 * math.pi)}[freq]
                    row = [d, f"{h}", f"{f:.9g}", f"{rng.random():.6f}", f"{rng.uniform(-3, 3):.6f}"]
                    lines.append(",".join(row + ([f"{u:g}"] if speed else [])))
    p = tmp_path / "t.csv"
    p.write_text("\n".join(lines) + "\n")
    q = tmp_path / "quoted.csv"  # quoted fields and blank padding: the row reader's CSV rules, the same table
    q.write_text("\n".join([lines[0]] + [f'"{r.split(",", 1)[0]}" ,' + r.split(",", 1)[1] for r in lines[1:]]) + "\n")
    for path in (p, q, bem.DEFAULT_TABLE):
        a, b = load_rao_table(path), load_rao_table(path, _fast=False)
        assert np.array_equal(a.omega, b.omega) and np.array_equal(a.heading, b.heading)
        assert (a.speed is None) == (b.speed is None) and (a.speed is None or np.array_equal(a.speed, b.speed))
        assert sorted(a.values) == sorted(b.values)
        for d in a.values:
            assert np.array_equal(a.values[d], b.values[d]), d
    a, b = load_rao_table(p), load_rao_table(q)
    assert all(np.array_equal(a.values[d], b.values[d]) for d in a.values) and sorted(a.values) == sorted(b.values)


@pytest.mark.parametrize("speed", [False, True])
def test_rao_table_cache_gives_the_parsed_table_and_follows_the_file(tmp_path, monkeypatch, speed):
    """A table read a second time comes from the verified array cache and equals the parsed one (the row reader's
    table, an independent parse), DOF order included; a damaged entry is a miss and is rebuilt; a changed file is
    a new entry, never the old table."""
    from shipsim import cache

    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path / "cache"))
    lines = ["dof,heading_deg,omega_rad_s,amplitude_si,phase_rad" + (",speed_m_s" if speed else "")]
    for u in ([0.0, 2.5] if speed else [0.0]):
        for d in ("pitch", "heave"):
            for h in (0, 120, 240):
                lines += [f"{d},{h},{w},{0.1 * w + h / 1000:.6f},{w - 1:.6f}" + (f",{u}" if speed else "")
                          for w in (0.4, 0.9, 1.5)]
    p = tmp_path / "t.csv"
    p.write_text("\n".join(lines) + "\n")
    ref = load_rao_table(p, _fast=False)
    first = load_rao_table(p)  # parsed, then stored
    (entry,) = (tmp_path / "cache" / "rao_tables").iterdir()
    calls = []
    monkeypatch.setattr("shipsim.motion.rao._read_rao_table", lambda *a: calls.append(a) or ref)
    second = load_rao_table(p)  # from the cache: no parse
    assert calls == []
    for t in (first, second):
        assert list(t.values) == list(ref.values) and np.array_equal(t.omega, ref.omega)
        assert np.array_equal(t.heading, ref.heading)
        assert all(np.array_equal(t.values[d], ref.values[d]) for d in ref.values)
        assert (t.speed is None) == (not speed) and (t.speed is None or np.array_equal(t.speed, ref.speed))
        assert t.source == str(p)
    np.testing.assert_array_equal(second(np.array([0.9]), np.array([0.0]), 2.5)["heave"],
                                  ref(np.array([0.9]), np.array([0.0]), 2.5)["heave"])
    blob = bytearray(entry.read_bytes())
    blob[-3] ^= 0xFF  # damaged: a miss, parsed again
    entry.write_bytes(bytes(blob))
    load_rao_table(p)
    assert len(calls) == 1
    p.write_text(p.read_text().replace("0.4,0.040", "0.4,0.041"))  # the file changed: a new key
    monkeypatch.undo()
    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path / "cache"))
    changed = load_rao_table(p)
    assert not np.array_equal(changed.values["pitch"], ref.values["pitch"])
    assert cache.load("rao_tables", "0" * 64) is None
    # the file is read once (its key and its parse see the same bytes): the parse never opens it again
    p.write_text(p.read_text().replace("0.4,0.041", "0.4,0.042"))
    opened, real_open = [], type(p).open
    monkeypatch.setattr(type(p), "open", lambda self, *a, **k: opened.append(self) or real_open(self, *a, **k))
    assert np.abs(load_rao_table(p).values["pitch"]).max() > 0
    assert opened.count(p) == 1


def test_rao_table_without_a_cache_is_parsed_but_a_wrapped_ctrl_c_stops(tmp_path, monkeypatch):
    """No home folder for the cache (Path.home() raises RuntimeError): the table is parsed and nothing stored. A
    Ctrl-C that Python delivered wrapped in a RuntimeError (inside a class body being built) is not taken for
    that: it stops the read."""
    from shipsim import cache

    p = tmp_path / "t.csv"
    p.write_text("dof,heading_deg,omega_rad_s,amplitude_si,phase_rad\n"
                 + "".join(f"heave,0,{w},1.0,0.0\n" for w in (0.4, 0.9, 1.5)))

    def no_home(*a):
        raise RuntimeError("Could not determine home directory.")

    monkeypatch.setattr(cache, "load", no_home)
    assert np.array_equal(load_rao_table(p).values["heave"].real.ravel(), np.ones(3))

    def wrapped_ctrl_c(*a):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as e:
            raise RuntimeError("__init_subclass__ of X failed") from e

    monkeypatch.setattr(cache, "load", wrapped_ctrl_c)
    with pytest.raises(RuntimeError) as e:
        load_rao_table(p)
    assert isinstance(e.value.__cause__, KeyboardInterrupt)
