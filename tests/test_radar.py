"""Radar chain against analytic results: 2R/c, c/2B, 2v/lambda, radar equation, raw vs compressed, ridge."""

import math

import numpy as np
import pytest

from helpers import sinusoidal_motion, still_motion, small_radar
from shipsim.backends.free_space import far_field_range, free_space_paths
from shipsim.constants import C0
from shipsim.radar.echo import compressed_noise, raw_then_compress, synthesize_compressed
from shipsim.radar.processing import spectrogram
from shipsim.radar.waveform import LFMPulse, window_broadening
from shipsim.ship.kinematics import ShipTrack, rotation_matrices, scatterer_states


def _one_point(radar, R, npulses=1, nb=200, offset_bins=100.0):
    """Compressed echo of a 1 m^2 point at one-way range R; the window starts offset_bins before it."""
    tau0 = 2 * R / C0 - offset_bins / radar.fs
    L = np.full((npulses, 1), 2 * R)
    amp = np.full((npulses, 1), 1.0 + 0j)
    return synthesize_compressed(L, amp, radar.wavelength, radar.fs, tau0, radar.pulse, nb), tau0


@pytest.mark.parametrize("window", ["rect", "hann", "taylor"])
def test_compressed_peak_at_2R_over_c_and_width(window):
    radar = small_radar(window=window, edge_fraction=0.0, fs=400e6)
    R = 5000.0 + 0.37  # off-grid
    y, tau0 = _one_point(radar, R, nb=400, offset_bins=200.3)
    p = np.abs(y[0]) ** 2
    k = int(np.argmax(p))
    # parabolic peak interpolation in dB
    a, b, c = 10 * np.log10(p[k - 1:k + 2])
    frac = 0.5 * (a - c) / (a - 2 * b + c)
    r_peak = (tau0 + (k + frac) / radar.fs) * C0 / 2
    assert r_peak == pytest.approx(R, abs=0.02 * radar.bin_spacing)
    # -3 dB width: c / 2B times the window's broadening
    half = p >= p.max() / 2
    idx = np.nonzero(half)[0]
    lo, hi = idx[0], idx[-1]
    left = (lo - 1) + (p.max() / 2 - p[lo - 1]) / (p[lo] - p[lo - 1])
    right = hi + (p[hi] - p.max() / 2) / (p[hi] - p[hi + 1])
    width_m = (right - left) * radar.bin_spacing
    expect = C0 / (2 * radar.bandwidth) * window_broadening(window)
    assert width_m == pytest.approx(expect, rel=0.03)


def test_raw_iq_and_direct_compressed_agree_below_minus_60_db():
    radar = small_radar()
    rng = np.random.default_rng(0)
    P, N = 20, 30
    L = 2 * (5000 + rng.uniform(-20, 20, (P, N)))
    amp = rng.uniform(0.5, 2, (P, N)) * np.exp(1j * rng.uniform(0, 6.3, (P, N)))
    tau0 = 2 * 4970 / C0
    nb = int(60 * 2 / C0 * radar.fs)
    direct = synthesize_compressed(L, amp, radar.wavelength, radar.fs, tau0, radar.pulse, nb)
    raw, _ = raw_then_compress(L, amp, radar.wavelength, radar.fs, tau0, radar.pulse, nb)
    err_peak = np.abs(raw - direct).max() / np.abs(raw).max()
    assert 20 * np.log10(err_peak) < -60
    err_energy = np.sum(np.abs(raw - direct) ** 2) / np.sum(np.abs(raw) ** 2)
    assert 10 * np.log10(err_energy) < -55


def test_doppler_line_at_2v_over_lambda():
    radar = small_radar()
    v = 4.0  # closing speed [m/s]
    t = np.arange(2000) / radar.prf
    track = ShipTrack((5000.0, 0.0, 0.0), math.pi, v)  # sailing straight at the radar
    ms = still_motion(t)
    pos, vel, *_ = scatterer_states(track, ms, np.array([[0.0, 0.0, 5.0]]))
    paths = free_space_paths(t, pos, vel, np.array([1.0]), radar.position, radar.wavelength)
    nb = 80
    y = synthesize_compressed(paths.length, paths.gain, radar.wavelength, radar.fs, 2 * 4975 / C0, radar.pulse, nb)
    sg = spectrogram(y.sum(1), radar.prf, length=256, hop=32, nfft=1024)
    # LOS is nearly horizontal: radial speed = v cos(elevation)
    vr = -np.mean(np.einsum("pni,pni->pn", vel, (pos - np.array(radar.position)) /
                            np.linalg.norm(pos - np.array(radar.position), axis=2, keepdims=True)))
    f_expect = 2 * vr / radar.wavelength
    assert f_expect > 0  # closing -> positive Doppler (docs/conventions.md)
    assert np.all(np.abs(sg.ridge() - f_expect) <= sg.resolution)
    np.testing.assert_allclose(paths.doppler, f_expect, rtol=1e-6)
    assert f_expect == pytest.approx(2 * v / radar.wavelength, rel=1e-4)


def test_ridge_follows_sinusoidal_roll():
    radar = small_radar()
    t = np.arange(5000) / radar.prf
    amp, om = math.radians(6.0), 2 * math.pi / 4.0
    ms = sinusoidal_motion(t, 3, amp, om)
    # radar looks along earth +x; course 90 deg so the ship's beam faces the radar: roll moves the point in range
    track = ShipTrack((3000.0, 0.0, 0.0), math.pi / 2, 0.0)
    body = np.array([[0.0, 0.0, 8.0]])  # mast top above the roll axis
    pos, vel, *_ = scatterer_states(track, ms, body)
    paths = free_space_paths(t, pos, vel, np.array([1.0]), radar.position, radar.wavelength)
    y = synthesize_compressed(paths.length, paths.gain, radar.wavelength, radar.fs, 2 * 2980 / C0, radar.pulse, 60)
    sg = spectrogram(y.sum(1), radar.prf, length=64, hop=16, nfft=512)
    f_at = np.interp(sg.t, t, paths.doppler[:, 0])
    # analytic: v_range ~ -z roll_rate cos(roll) (port up moves the mast top towards -y ... along LOS)
    assert np.max(np.abs(paths.doppler)) == pytest.approx(2 * 8.0 * amp * om / radar.wavelength, rel=0.02)
    assert np.max(np.abs(sg.ridge() - f_at)) <= sg.resolution


def test_radar_equation_snr():
    radar = small_radar(peak_power=10.0, gain=100.0, losses=1.5, noise_figure=2.0)
    R = 4000.0
    # put the point exactly on a range bin (no straddle loss)
    rng_gen = np.random.default_rng(1)
    npul, nb = 400, 120
    tau0 = 2 * R / C0 - 60 / radar.fs
    t = np.zeros(npul)
    pos = np.tile(np.array([[[R, 0.0, 20.0]]]), (npul, 1, 1))
    paths = free_space_paths(t, pos, np.zeros_like(pos), np.array([2.0]), radar.position, radar.wavelength)
    # independent check of the path gain: |g|^2 P_t G^2 / L is the radar equation's received power
    assert abs(paths.gain[0, 0]) ** 2 * radar.amplitude_factor**2 == pytest.approx(radar.received_power(2.0, R),
                                                                                     rel=1e-12)
    sig = synthesize_compressed(paths.length, paths.gain * radar.amplitude_factor, radar.wavelength, radar.fs,
                                tau0, radar.pulse, nb)
    noise, _ = compressed_noise(rng_gen, npul, nb, radar.pulse, radar.noise_power)
    # noise keeps its variance through the unit-energy matched filter
    assert np.var(noise) == pytest.approx(radar.noise_power, rel=0.03)
    snr_meas = np.abs(sig[0, 60]) ** 2 / np.var(noise[:, :30])
    assert 10 * np.log10(snr_meas) == pytest.approx(10 * np.log10(radar.compressed_snr(2.0, R)), abs=0.2)
    # and the processing gain is the time-bandwidth-like product (N_p for an untapered pulse)
    rect = LFMPulse(100e6, 10e-6, 120e6, "rect", 0.0)
    assert rect.processing_gain == pytest.approx(rect.num_samples, rel=1e-9)


def test_exact_vs_far_field_range_second_order():
    rng = np.random.default_rng(2)
    body = rng.uniform(-20, 20, (50, 3))
    t = np.arange(10) * 0.1
    ms = sinusoidal_motion(t, 3, 0.1, 1.0)
    errs = []
    for R in (2000.0, 8000.0):
        track = ShipTrack((R, 0.0, 0.0), 0.7, 3.0)
        pos, vel, ref, vref, Rm = scatterer_states(track, ms, body)
        exact = np.linalg.norm(pos - np.array([0, 0, 20.0]), axis=2)
        ff = far_field_range(pos, ref, np.array([0, 0, 20.0]))
        rel = np.linalg.norm(pos - ref[:, None, :], axis=2)
        bound = rel**2 / (2 * np.linalg.norm(ref - np.array([0, 0, 20.0]), axis=1))[:, None]
        assert np.all(np.abs(exact - ff) <= bound * 1.001 + 1e-9)
        errs.append(np.abs(exact - ff).max())
    assert errs[0] / errs[1] == pytest.approx(4.0, rel=0.1)  # second order: error ~ size^2 / R


def test_rotation_matrix_convention():
    # roll > 0 lowers starboard (port up); pitch > 0 lowers the bow; yaw > 0 turns the bow to port
    R = rotation_matrices(np.array([0.1]), np.array([0.0]), np.array([0.0]))[0]
    assert (R @ [0, 1, 0])[2] > 0
    R = rotation_matrices(np.array([0.0]), np.array([0.1]), np.array([0.0]))[0]
    assert (R @ [1, 0, 0])[2] < 0
    R = rotation_matrices(np.array([0.0]), np.array([0.0]), np.array([0.1]))[0]
    assert (R @ [1, 0, 0])[1] > 0
    R = rotation_matrices(np.array([0.3]), np.array([-0.2]), np.array([1.1]))[0]
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)


def test_velocity_matches_finite_difference_of_positions():
    t = np.linspace(0, 2, 20001)
    from shipsim.motion.synthesis import MotionSeries
    d = np.zeros((6, t.size)); v = np.zeros_like(d)
    for i, (a, w) in enumerate([(0.1, 1.0), (0.2, 0.7), (0.5, 1.3), (0.1, 1.1), (0.07, 0.9), (0.05, 0.5)]):
        d[i] = a * np.sin(w * t)
        v[i] = a * w * np.cos(w * t)
    ms = MotionSeries(t, d, v, np.zeros_like(d), tuple())
    pos, vel, *_ = scatterer_states(ShipTrack((100.0, 5.0, 0.0), 0.4, 2.0), ms, np.array([[10.0, -3.0, 6.0]]))
    fd = np.gradient(pos[:, 0, :], t, axis=0)
    np.testing.assert_allclose(vel[5:-5, 0, :], fd[5:-5], atol=1e-6)


def test_fast_compressed_noise_has_matched_filter_statistics():
    from shipsim.radar.echo import compressed_noise_fast

    radar = small_radar()
    rng = np.random.default_rng(5)
    a, _ = compressed_noise(rng, 3000, 60, radar.pulse, 3.0)
    b = compressed_noise_fast(rng, 3000, 60, radar.pulse, 3.0)
    for k in (0, 1, 2, 4):
        ca = np.mean(a[:, 5:50] * np.conj(a[:, 5 + k:50 + k]))
        cb = np.mean(b[:, 5:50] * np.conj(b[:, 5 + k:50 + k]))
        assert abs(ca - cb) < 0.03 * 3.0, k
    assert np.var(b) == pytest.approx(3.0, rel=0.03)


def test_parallel_synthesis_is_bit_identical_to_serial():
    import numba

    radar = small_radar()
    rng = np.random.default_rng(9)
    L = 2 * (5000 + rng.uniform(-20, 20, (64, 40)))
    amp = rng.standard_normal((64, 40)) + 1j * rng.standard_normal((64, 40))
    tau0 = 2 * 4970 / C0
    n0 = numba.get_num_threads()
    nmax = numba.config.NUMBA_NUM_THREADS
    if nmax < 2:
        pytest.skip("one CPU thread only: nothing to compare")
    try:
        numba.set_num_threads(1)
        a = synthesize_compressed(L, amp, radar.wavelength, radar.fs, tau0, radar.pulse, 70)
        ra, _ = raw_then_compress(L, amp, radar.wavelength, radar.fs, tau0, radar.pulse, 70)
        numba.set_num_threads(nmax)
        b = synthesize_compressed(L, amp, radar.wavelength, radar.fs, tau0, radar.pulse, 70)
        rb, _ = raw_then_compress(L, amp, radar.wavelength, radar.fs, tau0, radar.pulse, 70)
    finally:
        numba.set_num_threads(n0)
    assert np.array_equal(a, b) and np.array_equal(ra, rb)


# Physics code names its own parameter (never a config key such as radar.pulse_width_s) in a plain ValueError.
@pytest.mark.parametrize("call,msg", [
    (lambda: LFMPulse(100e6, 10e-6, 50e6),
     "fs: must be >= the LFM bandwidth 1e+08 Hz (complex sampling), got 5e+07"),
    (lambda: LFMPulse(1e6, 1e-9, 2e6),
     "width: pulse has 1 samples at fs = 2e+06 Hz, need >= 2; give a longer pulse or a higher sampling rate, "
     "got 1e-09 s"),
    (lambda: LFMPulse(100e6, 1e-2, 120e6),
     "width: 1200001 samples per pulse exceeds the limit 200000 (width * fs), got 0.01 s at fs = 1.2e+08 Hz"),
    (lambda: LFMPulse(100e6, 10e-6, 120e6, edge_fraction=0.6), "edge_fraction: must be in [0, 0.5], got 0.6"),
    (lambda: LFMPulse(100e6, float("nan"), 120e6), "width: must be > 0, got nan"),
    (lambda: LFMPulse(-1.0, 10e-6, 120e6), "bandwidth: must be > 0, got -1.0"),
    (lambda: LFMPulse(100e6, 10e-6, 120e6, window="kaiser"),
     "window: unknown window 'kaiser', expected one of ['rect', 'hann', 'hamming', 'blackman', 'taylor', "
     "'blackmanharris']"),
    (lambda: window_broadening("kaiser"),
     "name: unknown window 'kaiser', expected one of ['rect', 'hann', 'hamming', 'blackman', 'taylor', "
     "'blackmanharris']"),
])
def test_bad_inputs_messages(call, msg):
    from shipsim.errors import ConfigError
    with pytest.raises(ValueError) as e:
        call()
    assert type(e.value) is ValueError and not isinstance(e.value, ConfigError)
    assert str(e.value) == msg and "\n" not in msg


_SYNTH_TWICE = """
import json, sys
import numpy as np
from shipsim.radar.echo import _kernels, raw_then_compress, synthesize_compressed
from shipsim.radar.waveform import LFMPulse
pulse = LFMPulse(20e6, 2e-6, 24e6, "hann")
L = 2 * (5000 + np.linspace(-5, 5, 12).reshape(4, 3))
amp = np.ones((4, 3), complex)
synthesize_compressed(L, amp, 0.1, 24e6, 2 * 4990 / 3e8, pulse, 40)
raw_then_compress(L, amp, 0.1, 24e6, 2 * 4990 / 3e8, pulse, 40)
print(json.dumps({k.py_func.__name__: [len(k.stats.cache_hits), len(k.stats.cache_misses)] for k in _kernels()}))
"""


def test_numba_kernels_load_from_the_disk_cache_in_a_second_process(tmp_path):
    """A second process must load both echo kernels from numba's on-disk cache (no recompilation, no new file).
    Regression: kernels defined as closures were keyed on their closure cells, which held a dispatcher whose
    pickle carries a per-process UUID, so every process missed the cache and wrote one more .nbc file."""
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["NUMBA_CACHE_DIR"] = str(tmp_path / "numba")
    env["PYTHONPATH"] = str(root)

    def run():
        r = subprocess.run([sys.executable, "-c", _SYNTH_TWICE], capture_output=True, text=True, env=env, cwd=root)
        assert r.returncode == 0, r.stderr
        files = sorted(p.name for p in (tmp_path / "numba").rglob("*") if p.suffix in (".nbi", ".nbc"))
        return json.loads(r.stdout.strip().splitlines()[-1]), files

    first, files1 = run()
    assert first == {"compressed": [0, 1], "raw": [0, 1]}  # fresh cache: each compiled once
    assert sum(f.endswith(".nbc") for f in files1) == 2
    second, files2 = run()
    assert second == {"compressed": [1, 0], "raw": [1, 0]}
    assert files2 == files1


def test_noise_autocorrelation_truncates_at_the_given_floor_and_caches_on_values():
    from shipsim.radar.echo import noise_autocorrelation

    pulse = LFMPulse(20e6, 2e-6, 24e6, "hann")
    ref = pulse.reference
    # independent: r[k] = sum_j ref[j + k] conj(ref[j]) by direct correlation, all lags
    full = np.array([np.sum(ref[k:] * np.conj(ref[:ref.size - k])) for k in range(ref.size)])
    assert full[0] == pytest.approx(1.0, abs=1e-12)
    lengths = {}
    for floor in (1e-1, 1e-3, 1e-6, 1e-1):  # the repeat must not return the 1e-6 entry
        r = noise_autocorrelation(pulse, floor)
        last = np.nonzero(np.abs(full) >= floor)[0].max()
        assert r.size == last + 1, floor
        np.testing.assert_allclose(r, full[: r.size], atol=1e-12)
        lengths[floor] = r.size
    assert lengths[1e-1] < lengths[1e-3] < lengths[1e-6]
    # default floor is the pulse's synthesis floor
    assert noise_autocorrelation(pulse).size == np.nonzero(np.abs(full) >= 10 ** (pulse.floor_db / 20))[0].max() + 1
    # key on values: an equal pulse shares the entry, a different pulse does not
    assert noise_autocorrelation(LFMPulse(20e6, 2e-6, 24e6, "hann"), 1e-3) is noise_autocorrelation(pulse, 1e-3)
    other = LFMPulse(20e6, 2e-6, 24e6, "rect")
    assert not np.array_equal(noise_autocorrelation(other, 1e-3), noise_autocorrelation(pulse, 1e-3))
    for bad in (0.0, 1.0, -1e-3, float("nan")):
        with pytest.raises(ValueError, match="floor"):
            noise_autocorrelation(pulse, bad)


def test_table2_relayout_and_value_keyed_cache():
    from shipsim.radar.echo import _table2

    pulse = LFMPulse(20e6, 2e-6, 24e6, "hann", oversample=16)
    t2, m, os_ = _table2(pulse)
    table, m0, os0 = pulse.response_table
    assert (m, os_) == (m0, os0) and t2.shape == (os_ + 1, 2 * m + 1)
    # row r, column q is the table at x = r / os - M + q, i.e. table index r + q os (0 past the end)
    for r in (0, 1, os_ // 2, os_):
        for q in (0, 1, m, 2 * m):
            j = r + q * os_
            assert t2[r, q] == (table[j] if j < table.size else 0.0)
    assert _table2(LFMPulse(20e6, 2e-6, 24e6, "hann", oversample=16))[0] is t2  # equal pulse: cached entry
    t2b = _table2(LFMPulse(20e6, 2e-6, 24e6, "taylor", oversample=16))[0]
    assert t2b is not t2 and not np.array_equal(t2b, t2)


def _cmul(ar, ai, br, bi):
    """(ar + j ai)(br + j bi) as real and imaginary parts, in the order numba's complex product computes them
    (numpy's own complex multiply may fuse them with FMA and round differently)."""
    return ar * br - ai * bi, ar * bi + ai * br


def compressed_twin(length, amp, inv_lambda, fs_over_c, d0, table2, m_half, os_, nbins, out):
    """numpy twin of :func:`shipsim.radar._kernels.compressed` (same arguments, units and shapes): the same
    arithmetic, one operation at a time and each output bin summed over paths in path order, so that its echoes
    are bit-identical to the kernel's. Slow (a Python loop over pulses and paths): a reference, not a path of
    the run (vectorised over pulses it took 0.15 s per 1000-pulse block of 100 paths, against 0.02 s for the
    kernel and 0.45 s for numba's import and kernel load)."""
    nq = table2.shape[1]
    tr, ti = table2.real, table2.imag
    outr, outi = out.real.copy(), out.imag.copy()
    for i in range(length.shape[1]):
        L = length[:, i]
        cyc = L * inv_lambda
        ph = -2.0 * math.pi * (cyc - np.floor(cyc))  # the phase modulo one wavelength [rad]
        ar, ai = _cmul(amp[:, i].real, amp[:, i].imag, np.cos(ph), np.sin(ph))
        d = L * fs_over_c - d0
        mlo = np.ceil(d - m_half)
        s = (mlo - d + m_half) * os_
        r = np.minimum(np.floor(s), os_ - 1)
        f = s - r
        r, mlo = r.astype(np.int64), mlo.astype(np.int64)
        a0r, a0i = _cmul(ar, ai, 1.0 - f, 0.0 * f)  # a complex times a real, as numba computes it
        a1r, a1i = _cmul(ar, ai, f, 0.0 * f)
        for p in np.nonzero(amp[:, i] != 0)[0]:
            q0, q1 = max(0, -mlo[p]), min(nq, nbins - mlo[p])
            if q1 <= q0:
                continue
            q = slice(q0, q1)
            xr, xi = _cmul(a0r[p], a0i[p], tr[r[p], q], ti[r[p], q])
            yr, yi = _cmul(a1r[p], a1i[p], tr[r[p] + 1, q], ti[r[p] + 1, q])
            o = slice(mlo[p] + q0, mlo[p] + q1)
            outr[p, o] += xr + yr
            outi[p, o] += xi + yi
    out[...] = outr + 1j * outi
    return out


def test_compressed_kernel_equals_its_numpy_twin_bit_for_bit():
    """The compiled compressed-echo kernel against a numpy twin written from its docstring: every path (some
    starting before bin 0, some ending past the last bin, some wholly outside, a zero amplitude), added to a
    non-zero ``out``; bit-identical."""
    from shipsim.radar import _kernels
    from shipsim.radar.echo import _table2

    pulse = LFMPulse(100e6, 1e-5, 120e6)  # the paper's pulse
    t2, m, os_ = _table2(pulse)
    rng = np.random.default_rng(7)
    P, N, nb, d0, lam = 120, 30, 60, 250.0, 0.1
    length = (d0 + rng.uniform(-2 * m - 5, nb + 2 * m + 5, (P, N))) * C0 / pulse.fs
    amp = (rng.standard_normal((P, N)) + 1j * rng.standard_normal((P, N))) * 1e-6
    amp[3, 5] = amp[:, 7] = 0
    out0 = (rng.standard_normal((P, nb)) + 1j * rng.standard_normal((P, nb))) * 1e-7
    args = (length, amp, 1 / lam, pulse.fs / C0, d0, t2, float(m), int(os_), nb)
    got = _kernels.compressed(*args, out0.copy())
    want = compressed_twin(*args, out0.copy())
    assert np.any(got != out0)
    assert got.tobytes() == want.tobytes()


def test_response_table_disk_cache_is_keyed_verified_and_optional(tmp_path, monkeypatch):
    """The response table is cached on disk like numba's kernels: a second pulse of equal parameters reads the
    file (bit-identical table, nothing computed); every field is in the key; a damaged, truncated or foreign file
    is ignored, recomputed and replaced; an unwritable cache folder does not fail."""
    import dataclasses

    from shipsim.radar import _table_cache

    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path / "cache"))
    computed = []
    real = LFMPulse._compute_response_table
    monkeypatch.setattr(LFMPulse, "_compute_response_table", lambda self: computed.append(1) or real(self))
    base = LFMPulse(20e6, 2e-6, 24e6, "hann", oversample=16)
    want = real(base)
    table, m, os_ = base.response_table
    assert computed == [1] and table.tobytes() == want[0].tobytes() and (m, os_) == want[1:]
    path = _table_cache.cache_dir() / f"{_table_cache.key(base)}.bin"
    assert path.is_file() and not list(path.parent.glob("*.tmp"))
    hit = LFMPulse(20e6, 2e-6, 24e6, "hann", oversample=16).response_table
    assert computed == [1] and hit[0].tobytes() == want[0].tobytes() and hit[1:] == want[1:]
    # every field is part of the key
    changes = {"bandwidth": 21e6, "width": 2.1e-6, "fs": 25e6, "window": "hamming", "edge_fraction": 0.1,
               "floor_db": -60.0, "oversample": 32}
    assert set(changes) == {f.name for f in dataclasses.fields(LFMPulse)}
    keys = {_table_cache.key(dataclasses.replace(base, **{k: v})) for k, v in changes.items()}
    assert len(keys) == len(changes) and _table_cache.key(base) not in keys
    # damaged files are never trusted
    good = path.read_bytes()
    other = LFMPulse(20e6, 2e-6, 24e6, "taylor", oversample=16)
    flipped = bytearray(good)
    flipped[-5] ^= 1
    for bad in (bytes(flipped), good[:-16], good[:40], b"", b"junk" + good[4:]):
        path.write_bytes(bad)
        n = len(computed)
        got = LFMPulse(20e6, 2e-6, 24e6, "hann", oversample=16).response_table
        assert len(computed) == n + 1 and got[0].tobytes() == want[0].tobytes()
        assert path.read_bytes() == good  # replaced by a good file
    foreign = _table_cache.cache_dir() / f"{_table_cache.key(other)}.bin"
    foreign.write_bytes(good)  # a valid file under another pulse's name
    n = len(computed)
    assert not np.array_equal(other.response_table[0][: want[0].size], want[0]) and len(computed) == n + 1
    # an unwritable cache folder (its parent is a file): computed, not cached, no error
    (tmp_path / "file").write_text("x")
    monkeypatch.setenv("SHIPSIM_CACHE_DIR", str(tmp_path / "file" / "cache"))
    n = len(computed)
    assert LFMPulse(20e6, 2e-6, 24e6, "hann", oversample=16).response_table[0].tobytes() == want[0].tobytes()
    assert len(computed) == n + 1 and _table_cache.store(base, want) is None


def _rotating_point(prf, n, amp_hz, omega, f0=0.0):
    """Slow-time signal [n] of a point whose Doppler is f0 + amp_hz sin(omega t) [Hz]: exp(j 2 pi int f dt)."""
    t = np.arange(n) / prf
    return np.exp(2j * math.pi * (f0 * t - amp_hz / omega * np.cos(omega * t)))


@pytest.mark.parametrize("window", ["hann", "hamming", "blackman", "gaussian"])
def test_spectrogram_spread_of_a_pure_tone_is_zero_and_of_two_tones_their_separation(window):
    from shipsim.radar.processing import spectrogram_spread

    prf, n = 200.0, 1600
    t = np.arange(n) / prf
    for f0 in (0.0, 13.3, -41.17, 0.39):
        sg = spectrogram(np.exp(2j * math.pi * f0 * t), prf, window, 64, 4, 256)
        for db in (20.0, 30.0):
            assert 0.0 <= spectrogram_spread(sg, db) <= sg.resolution, (f0, db)
        # two equal lines: the spread is their separation (not clipped, so a bias either way would show)
        for df in (12.0, 37.5):
            sg2 = spectrogram(np.exp(2j * math.pi * f0 * t) + np.exp(2j * math.pi * (f0 + df) * t), prf, window,
                              64, 4, 256)
            assert spectrogram_spread(sg2) == pytest.approx(df, abs=sg2.resolution), (f0, df)


def test_spectrogram_spread_of_a_rotating_point_is_twice_the_doppler_amplitude():
    from shipsim.radar.processing import spectrogram_spread

    prf, n = 200.0, 1600
    omega = 2 * math.pi * 0.25  # [rad/s]: two turns in the 8 s record
    lam, radius = 0.1, 0.3  # [m]; radial speed r omega sin(omega t): f = (2 / lambda) r omega sin, A = 9.42 Hz
    spreads = {}
    for a_hz in (2 * radius * omega / lam, 15.0, 30.0):
        sg = spectrogram(_rotating_point(prf, n, a_hz, omega, f0=3.0), prf, "hann", 64, 4, 256)
        spreads[a_hz] = spectrogram_spread(sg)
        assert spreads[a_hz] == pytest.approx(2 * a_hz, abs=2 * sg.resolution), a_hz
        # the per-frame extent is the main lobe's width whatever A is: it cannot tell these cases apart
        assert np.median(sg.extent()) < 2 * 11.0
    assert spreads[30.0] - spreads[15.0] == pytest.approx(30.0, abs=2 * sg.resolution)


def test_spectrogram_spread_sees_weak_micro_doppler_beside_a_strong_static_line():
    """The motion-compensated case: a strong static return and a weaker moving point. The spread is 2 A whatever
    the moving point's level within below_peak_db of the peak (its lobe is narrower at its own headroom than the
    static line's at 20 dB; subtracting the full -20 dB width would read up to W_20 low)."""
    from shipsim.radar.processing import spectrogram_spread, window_span

    prf, n, omega = 200.0, 1600, 2 * math.pi * 0.25
    for level_db in (-5.0, -10.0, -15.0):
        for a_hz in (8.0, 20.0):
            x = 1.0 + 10 ** (level_db / 20) * _rotating_point(prf, n, a_hz, omega)
            sg = spectrogram(x, prf, "hann", 64, 4, 256)
            assert spectrogram_spread(sg) == pytest.approx(2 * a_hz, abs=2 * sg.resolution), (level_db, a_hz)
    # the correction matters here: the naive rule (outer span minus the -20 dB window span) is off by more
    w20, w5 = window_span(sg.window, 20.0, prf), window_span(sg.window, 5.0, prf)
    assert (w20 - w5) / 2 > 2 * sg.resolution
    # above the moving point's level only the static line counts: the spread is ~0 (not 2 A = 40 Hz), within the
    # few bins by which the moving point broadens the static line's max-hold where it sweeps through 0 Hz
    assert spectrogram_spread(sg, below_peak_db=12.0) <= 3 * sg.resolution


def test_spectrogram_spread_short_record_and_errors():
    from shipsim.radar.processing import Spectrogram, spectrogram_spread

    prf = 500.0
    t = np.arange(40) / prf
    sg = spectrogram(np.exp(2j * math.pi * 60.0 * t), prf, "hann", 128, 8, 256)  # one frame: unwindowed record
    assert sg.t.size == 1 and np.array_equal(sg.window, np.ones(40))
    assert 0.0 <= spectrogram_spread(sg, 10.0) <= sg.resolution
    sg2 = spectrogram(np.exp(2j * math.pi * 60.0 * t) + np.exp(-2j * math.pi * 100.0 * t), prf, "hann", 128, 8, 256)
    assert spectrogram_spread(sg2, 10.0) == pytest.approx(160.0, abs=sg2.resolution)
    for bad in (0.0, -3.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="below_peak_db"):
            spectrogram_spread(sg, bad)
    bare = Spectrogram(sg.doppler, sg.t, sg.power, sg.resolution)
    with pytest.raises(ValueError, match="window"):
        spectrogram_spread(bare)
    assert spectrogram_spread(bare, 10.0, window=np.ones(40)) == spectrogram_spread(sg, 10.0)
    assert spectrogram_spread(Spectrogram(sg.doppler, sg.t, 0 * sg.power, sg.resolution, sg.window)) == 0.0


def test_window_span_against_closed_forms():
    from scipy.optimize import brentq

    from scipy.signal import get_window

    from shipsim.radar.processing import window_span

    n, fs = 256, 1000.0
    # -3 dB: the window's half-power width (waveform.window_broadening, an independent computation)
    for name in ("rect", "hann", "hamming"):
        w = np.ones(n) if name == "rect" else get_window(name, n, fftbins=False)
        assert window_span(w, 10 * math.log10(2), fs) == pytest.approx(window_broadening(name, n) * fs / n,
                                                                         rel=2e-3)
    # rect main lobe: |sin(pi nu) / (n sin(pi nu / n))|^2 with nu = f n / fs; -10 dB is below no sidelobe (-13.3)
    d = lambda nu: 20 * math.log10(abs(math.sin(math.pi * nu) / (n * math.sin(math.pi * nu / n)))) + 10.0
    nu10 = brentq(d, 0.1, 0.99)
    assert window_span(np.ones(n), 10.0, fs) == pytest.approx(2 * nu10 * fs / n, rel=1e-3)
    # at -20 dB the rect span reaches out to the outer edge of the second sidelobe (-17.8 dB; the third is -20.8)
    d20 = lambda nu: 20 * math.log10(abs(math.sin(math.pi * nu) / (n * math.sin(math.pi * nu / n)))) + 20.0
    nu20 = brentq(d20, 2.5, 2.99)
    assert window_span(np.ones(n), 20.0, fs) == pytest.approx(2 * nu20 * fs / n, rel=1e-3)
    for kw, name in (({"below_peak_db": 0.0}, "below_peak_db"), ({"fs": -1.0}, "fs"),
                     ({"window": np.zeros(8)}, "window"), ({"window": np.ones((2, 8))}, "window")):
        args = dict(window=np.ones(8), below_peak_db=20.0, fs=fs) | kw
        with pytest.raises(ValueError, match=name):
            window_span(**args)


@pytest.mark.parametrize("sym", [True, False])
def test_numpy_windows_equal_scipy_signal(sym):
    """shipsim.radar.dsp replaces scipy.signal on the run path (its import took 0.8 s); the windows are the same."""
    from scipy.signal import get_window as sp_window
    from scipy.signal.windows import taylor as sp_taylor

    from shipsim.radar.dsp import get_window, taylor

    for n in (1, 2, 3, 4, 7, 64, 127, 128, 1001):
        for name in ("hann", "hamming", "blackman", "blackmanharris", "boxcar"):
            np.testing.assert_allclose(get_window(name, n, sym=sym), sp_window(name, n, fftbins=not sym),
                                       rtol=0, atol=1e-12, err_msg=f"{name} {n}")
        np.testing.assert_allclose(get_window("gaussian", n, sym=sym, std=n / 6 + 0.1),
                                   sp_window(("gaussian", n / 6 + 0.1), n, fftbins=not sym), rtol=0, atol=1e-12)
        np.testing.assert_allclose(get_window("kaiser", n, sym=sym, beta=8.6),
                                   sp_window(("kaiser", 8.6), n, fftbins=not sym), rtol=0, atol=1e-12)
        np.testing.assert_allclose(get_window("taylor", n, sym=sym), sp_taylor(n, 5, 40, norm=False, sym=sym),
                                   rtol=0, atol=1e-12)
        for nbar, sll, norm in ((4, 30, True), (5, 40, False), (8, 60, True), (2, 20, False)):
            np.testing.assert_allclose(taylor(n, nbar, sll, norm, sym), sp_taylor(n, nbar, sll, norm, sym),
                                       rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="name"):
        get_window("nope", 8)


def test_numpy_stft_equals_scipy_short_time_fft():
    """dsp.stft and dsp.stft_frames give what ShortTimeFFT(centred, magnitude scaling) gave, frames and values."""
    from scipy.signal import ShortTimeFFT

    from shipsim.radar.dsp import get_window, stft, stft_frames
    from shipsim.radar.processing import spectrogram

    rng = np.random.default_rng(5)
    prf = 500.0
    for name, length, hop, nfft, n in (("hann", 128, 8, 256, 1000), ("hamming", 64, 16, 64, 333),
                                       ("blackman", 33, 5, 128, 200), ("boxcar", 16, 4, 32, 16),
                                       ("gaussian", 40, 3, 50, 97), ("hann", 64, 1, 64, 64),
                                       ("hann", 100, 7, 100, 150), ("hann", 101, 7, 128, 150)):
        win = get_window(name, length, std=length / 6 if name == "gaussian" else None)
        sft = ShortTimeFFT(win, hop=hop, fs=prf, fft_mode="centered", mfft=nfft, scale_to="magnitude")
        k0, k1 = sft.lower_border_end[1], sft.upper_border_begin(n)[1]
        assert stft_frames(win, hop, n) == (k0, k1), (name, length, hop, n)
        if k1 <= k0:
            continue
        x = rng.standard_normal(n) + 1j * rng.standard_normal(n)
        ref = sft.stft(x, p0=k0, p1=k1)
        np.testing.assert_allclose(stft(x, win, hop, nfft, k0, k1), ref, rtol=0, atol=1e-10 * np.abs(ref).max())
        np.testing.assert_allclose(stft(x, win, hop, nfft, k0, k1, block=3), ref, rtol=0,
                                   atol=1e-10 * np.abs(ref).max())
        # frames that stick out of the record are zero-padded, as scipy's are
        lo, hi = sft.p_min, sft.p_max(n)
        np.testing.assert_allclose(stft(x, win, hop, nfft, lo, hi), sft.stft(x, p0=lo, p1=hi), rtol=0,
                                   atol=1e-10 * np.abs(ref).max())
        xx = rng.standard_normal((n, 3)) + 1j * rng.standard_normal((n, 3))
        ref2 = sft.stft(xx.T, p0=k0, p1=k1, axis=-1)
        np.testing.assert_allclose(stft(xx.T, win, hop, nfft, k0, k1), ref2, rtol=0,
                                   atol=1e-10 * np.abs(ref2).max())
        sg = spectrogram(x, prf, name, length, hop, nfft, t0=0.25)
        np.testing.assert_allclose(sg.power, np.abs(ref) ** 2, rtol=0, atol=1e-10 * np.abs(ref).max() ** 2)
        np.testing.assert_allclose(sg.doppler, sft.f, rtol=0, atol=1e-10)
        np.testing.assert_allclose(sg.t, sft.t(n, p0=k0, p1=k1) + 0.25, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(sg.window, win)
        sgi = spectrogram(None, prf, name, length, hop, nfft, incoherent=xx)
        np.testing.assert_allclose(sgi.power, np.sum(np.abs(ref2) ** 2, axis=0), rtol=0,
                                   atol=1e-10 * np.abs(ref2).max() ** 2)
    with pytest.raises(ValueError, match="nfft"):
        stft(np.ones(64), np.ones(32), 4, 16, 4, 8)


def test_next_fast_len_equals_scipy():
    from scipy.fft import next_fast_len

    from shipsim.radar.echo import _next_fast_len

    assert all(_next_fast_len(n) == next_fast_len(n) for n in range(1, 3000))


_ECHO_HASH = """
import hashlib, warnings
import numpy as np
warnings.simplefilter("ignore")
from shipsim import config, resources, scenario
from shipsim.radar.echo import _kernels
cfg = config.load(resources.scenario_path("paper_sea_state_4")).override({"duration_s": 1.0})
r = scenario.run(cfg)
k = _kernels()[0]
print(hashlib.sha256(b"".join(c.echo.tobytes() for c in r.cases)).hexdigest(), len(k.stats.cache_hits))
"""


def test_a_fresh_kernel_compile_and_the_cached_kernel_give_the_same_echoes(tmp_path):
    """The first run after an install (numba compiles the echo kernel) and a later run (numba loads it from its
    disk cache) give bit-identical echoes. Regression: with fastmath the two differed in the last bits."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba"))
    out = []
    for _ in range(2):
        r = subprocess.run([sys.executable, "-c", _ECHO_HASH], capture_output=True, text=True, env=env, timeout=600)
        assert r.returncode == 0, r.stderr
        out.append(r.stdout.split())
    assert out[0][1] == "0" and out[1][1] != "0", out  # compiled, then loaded from the cache
    assert out[0][0] == out[1][0]



def test_no_kernel_is_compiled_with_fastmath():
    """fastmath made a fresh numba compile and its cached copy differ in the last bits (the echo kernel, then the
    wave-elevation kernel): no kernel of shipsim may use it."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "shipsim"
    bad = [str(p) for p in root.rglob("*.py") if re.search(r"fastmath\s*=\s*(True|\{)", p.read_text())]
    assert not bad, bad


def test_free_space_paths_kernel_against_its_numpy_twin():
    """The direct paths' compiled pass against its numpy twin (einsum): lengths and gains within 1e-15, Doppler
    within 1e-12 Hz (a dot product whose terms of about 60 Hz cancel), on points at a few km, moving in all three
    axes; zero RCS gives zero gain; the exact range and radial speed of one hand-placed point (3-4-12: R = 13 m)."""
    from shipsim.backends.free_space import free_space_paths_numpy

    r = np.random.default_rng(4)
    pos = np.array([4000.0, 300.0, 5.0]) + r.normal(size=(257, 33, 3)) * [20.0, 20.0, 2.0]
    vel = r.normal(size=(257, 33, 3)) * [3.0, 3.0, 0.5]
    rcs = np.abs(r.normal(size=33)) * 10
    rcs[3] = 0.0
    t = np.arange(257) * 2e-3
    a = free_space_paths(t, pos, vel, rcs, (0.0, 0.0, 6.29), 0.1)
    b = free_space_paths_numpy(t, pos, vel, rcs, (0.0, 0.0, 6.29), 0.1)
    for name in ("length", "gain"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-15, atol=0)
    np.testing.assert_allclose(a.doppler, b.doppler, rtol=0, atol=1e-12)
    assert a.gain.dtype == complex and np.all(a.gain[:, 3] == 0) and np.all(a.gain.imag == 0)
    one = free_space_paths(t[:1], np.array([[[3.0, 4.0, 12.0]]]), np.array([[[0.0, 0.0, -1.3]]]), np.array([1.0]),
                           (0.0, 0.0, 0.0), 0.1)
    assert one.length[0, 0] == 26.0 and one.doppler[0, 0] == pytest.approx(-2 * (-1.3 * 12 / 13) / 0.1, rel=1e-15)
    assert one.gain[0, 0] == pytest.approx(0.1 / ((4 * math.pi) ** 1.5 * 169.0), rel=1e-15)


def test_free_space_paths_shapes_are_checked_before_the_kernel():
    """The compiled pass reads one RCS per point and one velocity per position: a single RCS is broadcast over the
    points (as the numpy twin does), and mismatched shapes are refused by name instead of read out of bounds."""
    from shipsim.backends.free_space import free_space_paths_numpy

    pos = np.array([[[100.0, 0.0, 0.0], [0.0, 200.0, 0.0], [0.0, 0.0, 300.0]]])
    vel = np.ones_like(pos)
    a = free_space_paths(np.zeros(1), pos, vel, np.ones(1) * 2.0, [0.0, 0.0, 0.0], 0.1)
    b = free_space_paths_numpy(np.zeros(1), pos, vel, np.ones(1) * 2.0, [0.0, 0.0, 0.0], 0.1)
    np.testing.assert_allclose(a.gain, b.gain, rtol=1e-15)
    with pytest.raises(ValueError, match="positions and velocities"):
        free_space_paths(np.zeros(1), pos, vel[:, :2], np.ones(3), [0.0, 0.0, 0.0], 0.1)
    with pytest.raises(ValueError):
        free_space_paths(np.zeros(1), pos, vel, np.ones(2), [0.0, 0.0, 0.0], 0.1)
