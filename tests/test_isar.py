"""ISAR (shipsim.isar) against the truth and against identities.

The echoes here are made independently of shipsim.isar: scatterers turned by scipy's Rotation about a known
rotation vector, their exact two-way lengths put through the compressed-echo synthesis of shipsim.radar.echo.
"""

import math

import numpy as np
import pytest
from scipy.signal import resample
from scipy.spatial.transform import Rotation

from shipsim.constants import C0
from shipsim.isar import compensation as comp
from shipsim.isar import formation, metrics, scaling, selection, truth
from shipsim.radar.echo import synthesize_compressed
from shipsim.radar.waveform import LFMPulse, window_broadening

PRF = 500.0
CARRIER = 9.4e9
LAM = C0 / CARRIER
B = 300e6
FS = 360e6
SPACING = C0 / (2 * FS)
RADAR = np.array([0.0, 0.0, 20.0])
#: scatterers each alone in its range bin at broadside-to-x (one per bin: what PGA and DSA assume)
LADDER = np.array([[x, 4.0 * (-1) ** i, 1.0 + (i % 3)] for i, x in enumerate(np.arange(-18, 19, 3.0))])
#: a ship-like set: two per range bin and a mast top
GRID = np.array([[x, y, z] for x in (-18, -9, 0, 9, 18) for y, z in ((-4, 1), (4, 3))] + [[0, 0, 8.0]])


def point_ship(angle=None, omega=(0, 0, 0.03), n=256, body=GRID, vref=(0, 0, 0), walk=None, phase_err=None,
               amp=None, window="hann", prf=PRF, ref0=(5000.0, 0, 0), nb=192):
    """Echoes of body points turned about a fixed axis: angle(t) [rad] (default omega t, steady), axis omega/|omega|."""
    t = np.arange(n) / prf
    axis = np.asarray(omega, float) / np.linalg.norm(omega)
    ang = (np.linalg.norm(omega) * (t - t[n // 2])) if angle is None else angle(t)
    rot = Rotation.from_rotvec(np.outer(ang, axis)).as_matrix()
    rate = np.gradient(ang, t) if angle is not None else np.full(n, np.linalg.norm(omega))
    ref = np.asarray(ref0)[None] + np.outer(t, vref)
    pos = ref[:, None, :] + np.einsum("pij,nj->pni", rot, body)
    L = 2 * np.linalg.norm(pos - RADAR, axis=2)
    if walk is not None:
        L = L + 2 * walk[:, None]
    lo = np.linalg.norm(np.asarray(ref0) - RADAR) - 40
    a = np.ones(L.shape, complex) if amp is None else np.broadcast_to(np.asarray(amp, complex), L.shape).copy()
    if phase_err is not None:
        a = a * np.exp(1j * phase_err)[:, None]
    echo = synthesize_compressed(L, a, LAM, FS, 2 * lo / C0, LFMPulse(B, 1e-6, FS, window), nb)
    return dict(t=t, echo=echo, ranges=lo + np.arange(nb) * SPACING, Lref=2 * np.linalg.norm(ref - RADAR, axis=1),
                pos=pos, ref=ref, rot=rot, omega=rate[:, None] * axis[None, :])


def ideal(d):
    return comp.ideal_compensation(d["echo"], d["Lref"], LAM, SPACING)[0]


def wrapped_residual_rms(est, err):
    """rms [rad] of est - err modulo 2 pi, after removing the best constant and linear phase (they only move the
    image)."""
    c = np.exp(1j * (np.asarray(est) - np.asarray(err)))
    n = c.size
    f = np.fft.fft(c, 64 * n)
    a = 2 * math.pi * int(np.argmax(np.abs(f))) / (64 * n)
    z = c * np.exp(-1j * a * np.arange(n))
    z *= np.exp(-1j * np.angle(z.sum()))
    return float(np.sqrt(np.mean(np.angle(z) ** 2)))


# -- the truth ------------------------------------------------------------------------------------------------
def test_every_peak_within_one_resolution_cell_of_its_prediction():
    d = point_ship(omega=(0, 0, 0.05), vref=(3.0, 1.0, 0.0))
    tr = truth.window_truth(d["t"], d["omega"], d["ref"], d["rot"], d["pos"], RADAR, LAM)
    assert tr.view == "top"
    f, img = formation.range_doppler_image(ideal(d), PRF, "hann", 4 * 256)
    power = np.abs(img) ** 2
    x_axis = formation.cross_range_axis(f, tr.omega_eff_magnitude, LAM)
    range_cell = window_broadening("hann") * C0 / (2 * B)
    cross_cell = window_broadening("hann") * tr.cross_range_resolution
    assert tr.cross_range_resolution == pytest.approx(LAM / (2 * 0.05 * 256 / PRF), rel=1e-3)
    for r_i, x_i in zip(tr.range, tr.cross_range):
        kr = int(np.argmin(abs(d["ranges"] - r_i)))
        kf = int(np.argmin(abs(x_axis - x_i)))
        span_f = int(2 * cross_cell / (x_axis[1] - x_axis[0]))
        box = power[kf - span_f:kf + span_f + 1, kr - 4:kr + 5]
        a, b = np.unravel_index(int(np.argmax(box)), box.shape)
        assert abs(d["ranges"][kr - 4 + b] - r_i) < range_cell
        assert abs(x_axis[kf - span_f + a] - x_i) < cross_cell
        # and it is a real peak: 10 dB above the image's median level
        assert box[a, b] > 10 * np.median(power)


def test_resolutions_are_c_over_2b_and_lambda_over_2_dtheta():
    body = np.array([[0.0, 0.0, 3.0]])
    d = point_ship(omega=(0, 0, 0.04), body=body)
    tr = truth.window_truth(d["t"], d["omega"], d["ref"], d["rot"], d["pos"], RADAR, LAM)
    n = 256
    f, img = formation.range_doppler_image(ideal(d), PRF, "rect", 64 * n)
    k = np.unravel_index(int(np.argmax(np.abs(img))), img.shape)

    def width(cut, step):
        p = np.abs(cut) ** 2
        p = p / p.max()
        above = np.flatnonzero(p >= 0.5)
        return (above.max() - above.min()) * step

    w_cross = width(img[:, k[1]], (f[1] - f[0]) * LAM / (2 * tr.omega_eff_magnitude))
    assert w_cross == pytest.approx(window_broadening("rect") * tr.cross_range_resolution, rel=0.03)
    up = 32
    cut = resample(img[k[0]], img.shape[1] * up)
    w_range = width(cut, SPACING / up)
    assert w_range == pytest.approx(window_broadening("hann") * C0 / (2 * B), rel=0.03)


def _series(dof, amplitude, period, n, prf, course):
    """A MotionSeries of one angular DOF, sinusoidal; the window at its fastest (zero crossing of the angle)."""
    from shipsim.choices import DOFS
    from shipsim.motion.synthesis import MotionSeries

    t = np.arange(n) / prf
    w = 2 * math.pi / period
    disp, vel, acc = np.zeros((6, n)), np.zeros((6, n)), np.zeros((6, n))
    j = DOFS.index(dof)
    ph = w * (t - t[n // 2])
    disp[j], vel[j], acc[j] = amplitude * np.sin(ph), amplitude * w * np.cos(ph), -amplitude * w * w * np.sin(ph)
    return MotionSeries(t, disp, vel, acc, (dof,))


@pytest.mark.parametrize("dof,aspect,view,axis", [
    ("yaw", "broadside", "top", 2), ("yaw", "bow", "top", 2),
    ("roll", "broadside", "side", 0), ("roll", "bow", "none", None),
    ("pitch", "broadside", "none", None), ("pitch", "bow", "side", 1)])
def test_view_type_and_image_normal_for_one_rotation(dof, aspect, view, axis):
    from shipsim.ship.kinematics import ShipTrack

    course = math.pi / 2 if aspect == "broadside" else math.pi  # course 90: broadside; 180: bow-on
    track = ShipTrack((5000.0, 0.0, 0.0), course, 0.0)
    series = _series(dof, math.radians(3.0), 8.0, 512, PRF, course)
    tr = truth.truth_from_motion(track, series, GRID, RADAR, LAM, 0, 512)
    assert tr.view == view
    if axis is None:  # the rotation is (nearly) along the line of sight: pitch broadside, roll bow-on
        assert tr.omega_eff_magnitude < 0.05 * np.linalg.norm(tr.omega)
        return
    body_axis = np.eye(3)[axis]
    R = np.array([[math.cos(course), -math.sin(course), 0], [math.sin(course), math.cos(course), 0], [0, 0, 1]])
    assert abs(tr.normal @ (R @ body_axis)) > 0.99
    w, half = 2 * math.pi / 8.0, 0.5 * 512 / PRF  # the mean rate over the window: amplitude w sinc(w T / 2)
    assert tr.omega_eff_magnitude == pytest.approx(math.radians(3.0) * w * math.sin(w * half) / (w * half), rel=0.01)
    # the predicted Doppler, scaled from the window's mean rate to the centre's (A w), is the exact Doppler at the
    # centre: -(2/lambda) dR/dt of each scatterer relative to the reference point, from its own velocity
    at_centre = tr.doppler * (math.radians(3.0) * w / tr.omega_eff_magnitude)
    np.testing.assert_allclose(at_centre, tr.doppler_exact, rtol=5e-3, atol=1e-3 * np.abs(tr.doppler_exact).max())


def test_omega_eff_recovered_from_the_chirp_rates():
    for w in (0.04, 0.06):
        d = point_ship(omega=(0, 0, w), n=512)
        est, det = scaling.omega_from_chirp_rates(ideal(d), PRF, d["ranges"], LAM)
        assert est == pytest.approx(w, rel=0.01), det["reason"]
        assert det["used"].sum() == len(GRID)  # every point once (two per range cell, 20 Hz apart), none rejected
        assert det["omega_sigma"] < 0.01 * w
    # noise alone: no scatterers, NaN with the reason
    rng = np.random.default_rng(1)
    est, det = scaling.omega_from_chirp_rates(rng.normal(size=(512, 64)) + 1j * rng.normal(size=(512, 64)), PRF,
                                              np.arange(64) * SPACING, LAM)
    assert math.isnan(est) and det["reason"].startswith("fewer than 5")


def seaway_ship(n, prf, body, yaw0, amps_deg, periods, phases=(0.3, 1.1, 2.0)):
    """Echoes of body points on a ship rolling, pitching and yawing sinusoidally (amplitudes [deg], periods [s],
    phases [rad], in that order) about a heading ``yaw0`` [rad]: a 3-D rotation whose axis and rate change, the
    earth-frame angular velocity by central differences of scipy's rotations."""
    t = np.arange(n) / prf

    def rot(tt):
        a = [math.radians(A) * np.sin(2 * math.pi * tt / T + ph) for A, T, ph in zip(amps_deg, periods, phases)]
        return Rotation.from_euler("ZYX", np.stack([yaw0 + a[2], a[1], a[0]], axis=1))

    R, h = rot(t), 1e-4
    omega = (rot(t + h) * rot(t - h).inv()).as_rotvec() / (2 * h)
    ref = np.array([5000.0, 0.0, 0.0])[None] + np.zeros((n, 3))
    pos = ref[:, None, :] + np.einsum("pij,nj->pni", R.as_matrix(), body)
    L = 2 * np.linalg.norm(pos - RADAR, axis=2)
    lo, nb = 5000.0 - 40, 192
    echo = synthesize_compressed(L, np.ones(L.shape, complex), LAM, FS, 2 * lo / C0, LFMPulse(B, 1e-6, FS, "hann"), nb)
    return dict(t=t, echo=echo, ranges=lo + np.arange(nb) * SPACING, Lref=2 * np.linalg.norm(ref - RADAR, axis=1),
                pos=pos, ref=ref, rot=R.as_matrix(), omega=omega)


def test_omega_eff_from_the_data_in_a_seaway_is_right_or_nan_with_a_reason():
    """A yawing, rolling, pitching ship (top view): where the truth's rotation is steady over the window (std / mean
    of Omega . n below 0.05) the data's |Omega_eff| is within 6 % of the truth's; where it is not (the image plane
    tilts: the chirp rates' out-of-plane term), the estimate is within 6 % too or NaN with a reason: never biased."""
    n, hop = 512, 125
    d = seaway_ship(int(7.5 * PRF), PRF, LADDER, math.radians(30.0), (1.0, 0.5, 4.0), (7.0, 5.0, 9.0))
    x = ideal(d)
    steady_ok = answered = 0
    for s in range(0, x.shape[0] - n + 1, hop):
        tr = truth.window_truth(d["t"], d["omega"], d["ref"], d["rot"], d["pos"], RADAR, LAM, s, n)
        est, det = scaling.omega_from_chirp_rates(x[s:s + n], PRF, d["ranges"], LAM)
        if math.isnan(est):
            assert det["reason"], s
            assert tr.steadiness >= 0.05, (s, tr.steadiness, det["reason"])
            continue
        answered += 1
        assert est == pytest.approx(tr.omega_eff_magnitude, rel=0.06), (s, tr.steadiness)
        steady_ok += tr.steadiness < 0.05
    assert steady_ok >= 3 and answered < 13  # it answers in the steady windows and refuses in some others


# -- autofocus and range alignment --------------------------------------------------------------------------------
def _smooth_error(n, scale=1.0):
    u = np.linspace(-1, 1, n)
    return scale * (4 * u ** 2 + 2 * u ** 3 + 1.0 * np.sin(2 * math.pi * 1.3 * u))


@pytest.mark.parametrize("method", ["dominant", "pga", "min_entropy"])
def test_autofocus_removes_an_injected_smooth_phase_error(method):
    n = 256
    err = _smooth_error(n)
    amp = np.ones(len(LADDER))
    amp[len(LADDER) // 2] = 3.0  # a dominant scatterer, as the ramp of a landing craft
    d = point_ship(omega=(0, 0, 0.03), body=LADDER, phase_err=err, amp=amp)
    x = ideal(d)
    est = {"dominant": lambda: comp.dominant_scatterer(x)[0], "pga": lambda: comp.phase_gradient_autofocus(x)[0],
           "min_entropy": lambda: comp.min_entropy_autofocus(x, "free", maxiter=100)}[method]()
    before = wrapped_residual_rms(np.zeros(n), err)
    after = wrapped_residual_rms(est, err)
    assert after < 0.25 * before, (before, after)
    ic_err = metrics.contrast(formation.range_doppler_image(x, PRF)[1])
    ic_foc = metrics.contrast(formation.range_doppler_image(comp.apply_phase(x, est), PRF)[1])
    clean = point_ship(omega=(0, 0, 0.03), body=LADDER, amp=amp)
    ic_ideal = metrics.contrast(formation.range_doppler_image(ideal(clean), PRF)[1])
    assert ic_foc > 1.5 * ic_err
    assert ic_foc > 0.9 * ic_ideal


def test_polynomial_min_entropy_recovers_a_polynomial_error():
    n = 256
    u = np.linspace(-1, 1, n)
    err = 5 * u ** 2 - 2 * u ** 3 + 1.5 * u ** 4
    d = point_ship(omega=(0, 0, 0.03), body=LADDER, phase_err=err)
    est = comp.min_entropy_autofocus(ideal(d), "polynomial", order=4)
    assert wrapped_residual_rms(est, err) < 0.1 * wrapped_residual_rms(np.zeros(n), err)


def test_entropy_gradient_is_the_derivative():
    rng = np.random.default_rng(3)
    y = rng.standard_normal((64, 5)) + 1j * rng.standard_normal((64, 5))
    phi = rng.uniform(-1, 1, 64)
    h, g = comp._image_entropy_and_gradient(y, phi, 128)
    eps = 1e-6
    for k in (0, 17, 63):
        e = np.zeros(64)
        e[k] = eps
        hp = comp._image_entropy_and_gradient(y, phi + e, 128)[0]
        hm = comp._image_entropy_and_gradient(y, phi - e, 128)[0]
        assert g[k] == pytest.approx((hp - hm) / (2 * eps), rel=1e-5, abs=1e-9)
    # and it is the entropy of the image
    img = np.fft.fft(y * np.exp(1j * phi)[:, None], 128, axis=0)
    assert h == pytest.approx(metrics.shannon_entropy(img), rel=1e-12)


@pytest.mark.parametrize("method", ["correlation", "entropy"])
@pytest.mark.parametrize("body", ["ladder", "grid"])
def test_range_alignment_recovers_an_injected_range_walk(method, body):
    n = 256
    u = np.linspace(-1, 1, n)
    walk_bins = 4 * u ** 2 + 3 * u + 0.7 * np.sin(2 * math.pi * 1.5 * u)
    d = point_ship(omega=(0, 0, 0.03), body=LADDER if body == "ladder" else GRID, walk=walk_bins * SPACING)
    est = comp.align_correlation(d["echo"]) if method == "correlation" else comp.align_entropy(d["echo"])
    r = (est - est.mean()) - (walk_bins - walk_bins.mean())
    assert math.sqrt(np.mean(r ** 2)) < 0.4, method
    # removing it puts every scatterer back in one bin: the mean profile sharpens
    before = comp.profile_entropy(np.abs(d["echo"]).mean(axis=0))
    after = comp.profile_entropy(np.abs(comp.shift_range(d["echo"], est)).mean(axis=0))
    assert after < before - 0.3


def test_shift_range_moves_a_profile_by_a_fractional_bin():
    d = point_ship(omega=(0, 0, 1e-6), body=np.array([[0.0, 0.0, 0.0]]), n=2)
    e = d["echo"][:1]
    moved = comp.shift_range(np.vstack([e, e]), np.array([0.0, -2.5]))  # out[k] = in[k - 2.5]: 2.5 bins further
    up = 64
    k0 = np.argmax(np.abs(resample(moved[0], moved.shape[1] * up)))
    k1 = np.argmax(np.abs(resample(moved[1], moved.shape[1] * up)))
    assert (k1 - k0) / up == pytest.approx(2.5, abs=0.05)


# -- metrics ------------------------------------------------------------------------------------------------------
def test_contrast_and_renyi2_identity():
    rng = np.random.default_rng(0)
    for shape in ((64, 32), (200, 7)):
        img = rng.standard_normal(shape) + 1j * rng.standard_normal(shape)
        img[3, 3] = 30.0
        n = img.size
        ic, h2 = metrics.contrast(img), metrics.renyi_entropy(img, 2)
        assert ic ** 2 == pytest.approx(n * math.exp(-h2) - 1, rel=1e-12)
    flat = np.ones((16, 16))
    assert metrics.shannon_entropy(flat) == pytest.approx(math.log(256), rel=1e-12)
    assert metrics.renyi_entropy(flat, 3.0) == pytest.approx(math.log(256), rel=1e-12)
    assert metrics.contrast(flat) == 0.0
    assert metrics.renyi_entropy(img, 1.0) == metrics.shannon_entropy(img)


@pytest.mark.parametrize("window", sorted(metrics.WINDOW_PSLR_DB))
def test_point_spread_sidelobes_of_each_window(window):
    n = 256
    m = np.arange(n)
    x = np.exp(2j * math.pi * 37.3 * m / n)[:, None] * np.ones((1, 3))
    f, img = formation.range_doppler_image(x, PRF, window, 32 * n)
    pslr, islr = metrics.sidelobe_ratios(img[:, 1])
    tol = {"taylor": 0.6, "blackmanharris": 1.0}.get(window, 0.1)
    assert pslr == pytest.approx(metrics.WINDOW_PSLR_DB[window], abs=tol)
    assert f[int(np.argmax(np.abs(img[:, 1])))] == pytest.approx(37.3 * PRF / n, abs=PRF / (32 * n))
    assert np.abs(img[:, 1]).max() == pytest.approx(1.0, rel=1e-3)  # a unit tone gives a unit peak
    if window == "rect":
        assert islr == pytest.approx(-9.68, abs=0.15)


# -- formation ----------------------------------------------------------------------------------------------------
def test_rid_follows_a_chirping_scatterer():
    n, prf = 512, PRF
    t = np.arange(n) / prf
    f0, mu = -40.0, 150.0  # [Hz], [Hz/s]: 77 Hz over the window
    x = np.exp(2j * math.pi * (f0 * t + 0.5 * mu * t ** 2))[:, None] * np.ones((1, 2))
    f, centres, frames = formation.range_instantaneous_doppler(x, prf, 64, 32, "hann", 256)
    peak = f[np.argmax(np.abs(frames[:, :, 0]), axis=1)]
    np.testing.assert_allclose(peak, f0 + mu * centres / prf, atol=prf / 64)
    cs = np.array([100, 256, 400])
    fw, pw = formation.spwvd_image(x, prf, cs, lag_length=63, smooth_length=5, nfft=1024)
    peak_w = fw[np.argmax(pw[:, :, 0], axis=1)]
    np.testing.assert_allclose(peak_w, f0 + mu * cs / prf, atol=prf / 1024 * 2)


# -- window selection -----------------------------------------------------------------------------------------------
def test_max_contrast_window_is_where_the_rotation_is_large_and_steady():
    prf, n = 250.0, 2500  # 10 s
    period, amp = 8.0, math.radians(4.0)
    angle = lambda t: amp * np.sin(2 * math.pi * (t - 1.0) / period)  # fastest at t = 1 s and 5 s, stalls at 3, 7, 9
    d = point_ship(angle=angle, omega=(0, 0, 1), n=n, prf=prf, body=LADDER)
    x = ideal(d)
    s, L, c = selection.select_max_contrast(x, prf, 96, 512, hop=32)
    starts, ic = selection.contrast_scan(x, prf, [96, 128, 192, 256, 384, 512], 8)
    assert c >= 0.97 * np.nanmax(ic)
    rate = np.abs(d["omega"][:, 2])
    seg = rate[s:s + L]
    assert seg.mean() > 0.75 * rate.max()  # large ...
    assert seg.std() / seg.mean() < 0.2  # ... and steady
    # the rule from the motion picks a window about a rate maximum too
    s2, score = selection.select_by_motion(d["omega"], 256, hop=8, max_variation=0.1)
    tc = (s2 + 128) / prf
    assert min(abs(tc - 1.0), abs(tc - 5.0), abs(tc - 9.0)) < 0.5
    assert selection.fixed_window(2.0, 1.0, prf, n) == (500, 250)
    with pytest.raises(ValueError, match="start_s"):
        selection.fixed_window(9.5, 1.0, prf, n)


def test_max_contrast_with_an_unreachable_min_spread_warns_and_chooses_among_all():
    """A min_spread above every window's spread (the median's 1000 times) leaves no candidate: a warning names
    isar.min_spread, and the window is the one the rule would choose with min_spread 0 (not the grid's first)."""
    prf, n = 250.0, 2500
    angle = lambda t: math.radians(4.0) * np.sin(2 * math.pi * (t - 1.0) / 8.0)
    x = ideal(point_ship(angle=angle, omega=(0, 0, 1), n=n, prf=prf, body=LADDER))
    free = selection.select_max_contrast(x, prf, 96, 512, hop=32, min_spread=0.0)
    with pytest.warns(UserWarning, match=r"^isar.min_spread 1000: no window"):
        got = selection.select_max_contrast(x, prf, 96, 512, hop=32, min_spread=1000.0)
    assert got == free and got[0] != 0


def test_max_contrast_in_a_seaway_chooses_a_window_where_the_ship_turns_fast():
    """A ship rolling 4 deg (pitching, yawing less) seen bow-on: the plain maximum contrast (the brute force's best)
    is a window where the rotation stalls; with the Doppler-spread rule the chosen window's true |Omega_eff| is in
    the upper quarter of the record's windows of that length, and its score is the brute force's best."""
    prf = 250.0
    d = seaway_ship(int(20 * prf), prf, GRID, 0.0, (4.0, 1.0, 1.5), (7.0, 5.0, 9.0))
    x = ideal(d)

    def om(s, n):
        return truth.window_truth(d["t"], d["omega"], d["ref"], d["rot"], d["pos"], RADAR, LAM, s, n)

    def percentile(s, n):
        ref = [om(q, n).omega_eff_magnitude for q in range(0, x.shape[0] - n + 1, 25)]
        return float(np.mean(np.array(ref) < om(s, n).omega_eff_magnitude))

    lengths = [96, 160, 256, 384]
    starts, ic, spr = selection.contrast_scan(x, prf, lengths, 32, spread=True)
    s0, n0, c0 = selection.select_max_contrast(x, prf, 96, 384, hop=32, num_lengths=4, min_spread=0.0,
                                               weight_spread=False)
    assert c0 >= 0.97 * np.nanmax(ic)
    assert percentile(s0, n0) < 0.25  # the stall: contrast alone is fooled
    s, n, c = selection.select_max_contrast(x, prf, 96, 384, hop=32, num_lengths=4)
    assert percentile(s, n) >= 0.75
    assert om(s, n).steadiness < 0.2
    med = np.nanmedian(spr, axis=1)
    brute = np.nanmax(np.where(spr >= med[:, None], ic * spr / med[:, None], -np.inf))
    f, img = formation.range_doppler_image(x[s:s + n], prf, "hann")
    p = np.abs(img) ** 2
    nearest = int(np.argmin(np.abs(np.log(np.array(lengths) / n))))
    mine = metrics.contrast(p) * selection.doppler_spread(p, f) / med[nearest]
    assert metrics.contrast(p) == pytest.approx(c)
    assert mine >= 0.97 * brute


_THREADS_SCRIPT = """
import hashlib, math, sys
import numpy as np
from shipsim.isar import compensation as comp, scaling, selection

def make(n, nb, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 500.0
    x = np.zeros((n, nb), complex)
    for k in range(nb):
        for f, mu in zip(rng.uniform(-60, 60, 2), rng.uniform(-5, 5, 2)):
            x[:, k] += np.exp(2j * math.pi * (f * t + 0.5 * mu * (t - t.mean()) ** 2))
    u = np.linspace(-1, 1, n)
    x *= np.exp(1j * (3 * u ** 2 + np.sin(2 * math.pi * 1.3 * u)))[:, None]
    return x + 0.05 * (rng.normal(size=x.shape) + 1j * rng.normal(size=x.shape))

h = hashlib.sha256()
big = make(16384, 4, 1)  # L-BFGS with 16384 variables: OpenBLAS threads its level-1 calls above 10000
h.update(comp.min_entropy_autofocus(big, "free", maxiter=15).tobytes())
x = make(512, 48, 2)
h.update(comp.min_entropy_autofocus(x, "free", maxiter=50, initial=comp.phase_gradient_autofocus(x)[0]).tobytes())
h.update(comp.min_entropy_autofocus(x, "polynomial", order=6).tobytes())
om, det = scaling.omega_from_chirp_rates(x, 500.0, np.arange(48) * 0.4, 0.0319)
h.update(np.array([om, det["slope"], det["residual_rms"]]).tobytes())
h.update(np.array(selection.select_max_contrast(make(1500, 24, 3), 500.0, 128, 512, hop=64, num_lengths=3),
                  float).tobytes())
print(h.hexdigest())
"""


def test_data_driven_isar_steps_are_bit_identical_for_one_and_two_threads(tmp_path):
    """min_entropy autofocus (L-BFGS, which calls BLAS: at 16384 variables OpenBLAS threads it), the chirp-rate
    scaling and the window selection, run in subprocesses with 1 and 2 BLAS / OpenMP / numba threads: the same
    bits (a SHA-256 of every output)."""
    import os
    import subprocess
    import sys

    script = tmp_path / "threads.py"
    script.write_text(_THREADS_SCRIPT)
    digests = []
    for n in ("1", "2"):
        env = {**os.environ, "OMP_NUM_THREADS": n, "OPENBLAS_NUM_THREADS": n, "MKL_NUM_THREADS": n,
               "NUMBA_NUM_THREADS": n}
        out = subprocess.run([sys.executable, str(script)], env=env, capture_output=True, text=True, check=True)
        digests.append(out.stdout.split()[-1])
    assert digests[0] == digests[1]


# -- wideband -------------------------------------------------------------------------------------------------------
def test_wideband_response_table_is_computed_in_groups_without_changing_it():
    p = LFMPulse(300e6, 4e-6, 360e6, "hann")  # 1441 samples: FFTs of 8192, grouped 128 fractional delays at a time
    table, m, os_ = p._compute_response_table()
    n, k0 = p.num_samples, p.num_samples + 2
    length = 2 * k0 + 1
    fr = np.arange(os_) / os_
    y = p.compress(p.evaluate((np.arange(length)[None, :] - k0 - fr[:, None]) / p.fs), axis=-1)  # all at once
    xs = (np.arange(length)[:, None] - k0 - fr[::-1][None, :]).ravel()
    ys = y[::-1].T.ravel()
    np.testing.assert_array_equal(table, ys[(xs >= -m - 1e-9) & (xs <= m + 1e-9)])


def test_one_gigahertz_compressed_pulse_resolves_fifteen_centimetres():
    p = LFMPulse(1e9, 10e-6, 1.2e9, "hann")
    table, m, os_ = p.response_table
    x = np.arange(table.size) / os_ - m  # [samples]
    mag = np.abs(table) ** 2 / np.max(np.abs(table) ** 2)
    above = x[mag >= 0.5]
    width_m = (above.max() - above.min()) * C0 / (2 * p.fs)
    assert width_m == pytest.approx(window_broadening("hann") * C0 / (2 * 1e9), rel=0.02)


# -- the product, the result file and the command line ---------------------------------------------------------------
SCENARIO = {"name": "isar_small", "seed": 3, "duration_s": 4.0, "backend": "free_space",
            "sea": {"sea_state": 4, "spectrum": "ittc", "heading_deg": 45}, "ship": {"speed_kn": 5,
                                                                                   "scatterers": "lcu1610"},
            "geometry": {"range_m": 5000, "course_deg": 60},
            "radar": {"bandwidth_hz": 3.0e8, "sampling_rate_hz": 3.6e8, "carrier_hz": 9.4e9, "noise": False,
                      "prf_hz": 250.0},
            "motion": {"num_frequencies": 60}, "outputs": {"figures": False},
            "cases": [{"name": "all", "dofs": ["surge", "sway", "heave", "roll", "pitch", "yaw"]}]}


def _cfg(**isar):
    from shipsim import config

    d = dict(SCENARIO)
    d["isar"] = {"enabled": True, **isar}
    return config.validate(d)


def test_a_run_that_does_not_ask_for_isar_does_no_isar_work(monkeypatch):
    from shipsim import config
    from shipsim.isar import product
    from shipsim.pipeline import build
    from shipsim.pipeline.run import run

    def boom(*a, **k):
        raise AssertionError("ISAR work in a run without isar")

    monkeypatch.setattr(product, "isar_case", boom)
    cfg = config.validate({**SCENARIO, "duration_s": 0.5})
    p = build.plan(cfg)
    assert p.isar is None
    res = run(cfg, plan=p)
    assert res.cases[0].isar is None
    assert not [k for k in res.to_dataset().variables if k.startswith("isar")]


def test_ideal_isar_of_a_run_puts_the_scatterers_where_the_truth_says(tmp_path):
    """End to end (motion, free-space paths, compressed echoes, the track gate): with the truth's compensation
    the brightest scatterers of every window of a sequence lie within a resolution cell of a predicted one."""
    from shipsim.io import write_result, read_result
    from shipsim.pipeline.run import run

    res = run(_cfg(selection="sequence", window_s=1.0, range_alignment="ideal", autofocus="ideal"))
    o = res.cases[0].isar
    assert o["image"].shape[0] == 4
    # the plan's image axes (what a sweep's store is laid out by) are the images' own, bit for bit
    assert np.array_equal(res.plan.isar.range_axis, o["range"]) and np.array_equal(res.plan.isar.doppler_axis,
                                                                                    o["doppler"])
    assert o["image"].shape[1:] == (res.plan.isar.doppler_axis.size, res.plan.isar.range_axis.size)
    rng, dop = o["range"], o["doppler"]
    checked = 0
    for w in range(4):
        if o["view"][w] == truth.VIEW_TYPES.index("none"):
            continue
        img = o["image"][w]
        scale = LAM_RUN / (2 * o["omega_eff_truth"][w])
        cell_x = window_broadening("hann") * o["cross_range_resolution"][w] + 2 * (dop[1] - dop[0]) * scale
        cell_r = window_broadening("hann") * C0 / (2 * 3.0e8) + (rng[1] - rng[0])
        for k in np.argsort(img.ravel())[::-1][:3]:
            f, r = np.unravel_index(k, img.shape)
            d = np.hypot((o["scatterer_range"][w] - rng[r]) / cell_r,
                         (o["scatterer_cross_range"][w] - dop[f] * scale) / cell_x)
            assert np.nanmin(d) < 1.0, (w, np.nanmin(d))
            checked += 1
    assert checked >= 6
    path = write_result(res, tmp_path / "r.nc")
    ds = read_result(path)
    assert ds["isar_image"].dims == ("case", "isar_window", "isar_doppler", "isar_range")
    assert ds["isar_range"].attrs["units"] == "m" and ds["isar_doppler"].attrs["units"] == "Hz"
    np.testing.assert_allclose(ds["isar_cross_range_scale"].values[0], LAM_RUN / (2 * o["omega_eff_truth"]))
    np.testing.assert_allclose(ds["isar_image"].values[0], o["image"], rtol=1e-6)


LAM_RUN = C0 / 9.4e9


def test_data_driven_compensation_focuses_like_the_ideal():
    from shipsim.pipeline.run import run

    kw = dict(selection="fixed", window_s=1.0, start_s=1.5)
    ideal_c = run(_cfg(range_alignment="ideal", autofocus="ideal", **kw)).cases[0].isar["contrast"][0]
    for al, af in (("correlation", "pga"), ("correlation", "dominant"), ("entropy", "min_entropy")):
        o = run(_cfg(range_alignment=al, autofocus=af, **kw)).cases[0].isar
        assert o["contrast"][0] > 0.6 * ideal_c, (al, af, o["contrast"][0], ideal_c)
        assert o["contrast"][0] >= o["contrast_unfocused"][0] * 0.999  # autofocus never defocuses here


def test_isar_config_errors_name_the_key():
    from shipsim.errors import ConfigError
    from shipsim.pipeline import build

    with pytest.raises(ConfigError, match=r"^isar.max_window_s: 9 s is 2250 pulses"):
        build.plan(_cfg(max_window_s=9.0))
    with pytest.raises(ConfigError, match=r"^isar: start_s"):
        build.plan(_cfg(selection="fixed", start_s=3.5, window_s=1.0))
    with pytest.raises(ConfigError, match=r"^isar.min_window_s: must be <= isar.max_window_s"):
        build.plan(_cfg(min_window_s=1.5, max_window_s=1.0))
    from shipsim import config

    with pytest.raises(ConfigError, match=r"isar.autofocus: must be one of"):
        config.validate({**SCENARIO, "isar": {"autofocus": "magic"}})


def test_spread_rule_of_max_contrast_is_set_from_the_scenario(monkeypatch):
    """isar.min_spread and isar.weight_spread reach the max-contrast search (plain maximum contrast with 0 and
    false), and a negative min_spread is refused naming the key."""
    from shipsim import config
    from shipsim.errors import ConfigError
    from shipsim.isar import selection
    from shipsim.pipeline import build
    from shipsim.pipeline.run import run

    seen = []
    real = selection.select_max_contrast

    def spy(*a, **k):
        seen.append((k["min_spread"], k["weight_spread"]))
        return real(*a, **k)

    monkeypatch.setattr(selection, "select_max_contrast", spy)
    for extra, want in (({}, (1.0, True)), ({"min_spread": 0.0, "weight_spread": False}, (0.0, False))):
        cfg = _cfg(selection="max_contrast", **extra)
        p = build.plan(cfg)
        assert (p.isar.min_spread, p.isar.weight_spread) == want
        seen.clear()
        run(cfg, plan=p)
        assert seen and set(seen) == {want}
    with pytest.raises(ConfigError, match=r"^isar.min_spread: .*-0.5"):
        config.validate({**SCENARIO, "isar": {"enabled": True, "min_spread": -0.5}})


def test_shipsim_isar_from_a_scenario_and_from_its_result_file(tmp_path, capsys):
    import yaml

    from shipsim import cli

    sc = tmp_path / "s.yaml"
    sc.write_text(yaml.safe_dump({**SCENARIO, "duration_s": 3.0}))
    out = tmp_path / "out"
    assert cli.main(["isar", str(sc), "--out", str(out), "--selection", "motion", "--window-s", "1.0"]) == 0
    assert (out / "isar_small.nc").is_file()
    assert (out / "isar_small_isar_all.png").is_file() and (out / "isar_small_isar_selection_all.png").is_file()
    out2 = tmp_path / "out2"
    assert cli.main(["isar", str(out / "isar_small.nc"), "--out", str(out2), "--selection", "sequence",
                     "--autofocus", "ideal", "--range-alignment", "ideal"]) == 0
    from shipsim.io import read_result

    ds = read_result(out2 / "isar_small_isar.nc")
    assert ds.sizes["isar_window"] == 3
    assert (out2 / "isar_small_isar_sequence_all.png").is_file()
    # the same images as a run with the same isar section
    from shipsim.pipeline.run import run

    d = {**SCENARIO, "duration_s": 3.0}
    from shipsim import config

    res = run(config.validate({**d, "isar": {"enabled": True, "selection": "sequence", "autofocus": "ideal",
                                             "range_alignment": "ideal"}}))
    # the file's echoes are float32: the images agree to float32 rounding of the echoes
    np.testing.assert_allclose(ds["isar_image"].values[0], res.cases[0].isar["image"], rtol=1e-3,
                               atol=1e-4 * float(res.cases[0].isar["image"].max()))
    # why the data give no |Omega_eff|: in the isar file, where it is NaN (and only there)
    reason = ds["isar_omega_eff_data_reason"].values[0]
    assert [bool(r) for r in reason] == list(np.isnan(ds["isar_omega_eff_data"].values[0]))
    assert list(reason) == [str(r) for r in res.cases[0].isar["omega_eff_data_reason"]]
    # errors: one line, exit 2
    capsys.readouterr()
    assert cli.main(["isar", str(tmp_path / "missing.nc"), "--out", str(out2)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "result file not found" in err
    assert cli.main(["isar", str(out2 / "isar_small_isar.nc"), "--out", str(tmp_path / "o3")]) == 2
    assert "no compressed echoes" in capsys.readouterr().err


def test_bench_isar_times_every_stage():
    from shipsim.studies.bench import bench_isar

    rows = bench_isar(quick=True)
    assert len(rows) == 12 and all(r[2] > 0 and math.isfinite(r[2]) for r in rows)
    assert rows[-1][0].startswith("isar image")


def test_po_runs_at_300_mhz():
    """The PO backend at 300 MHz (facets subdivided to c / (4 B) = 0.25 m): a few pulses run, with the ship's echo
    where the track puts it (its speed is the PO performance issue's)."""
    from shipsim import config
    from shipsim.pipeline.run import run

    cfg = config.validate({**SCENARIO, "backend": "po", "duration_s": 0.012, "radar": {
        **SCENARIO["radar"], "prf_hz": 500.0}})
    res = run(cfg)
    e = res.cases[0].echo
    assert e.shape[0] == 6 and np.all(np.isfinite(e))
    prof = np.abs(e).sum(axis=0)
    k = int(np.argmax(prof))
    mean_range = np.linalg.norm(res.plan.track.mean_position(res.t[:1])[0] - np.asarray(res.radar.position))
    assert abs(res.ranges[k] - mean_range) < 25.0  # within the ship's half length of its reference point


def test_a_sweep_keeps_one_isar_image_per_case_with_its_labels(tmp_path):
    pytest.importorskip("zarr")
    import yaml

    from shipsim.sweep import engine, spec, store

    base = {k: v for k, v in SCENARIO.items() if k != "name"}
    base.update(duration_s=2.0, isar={"enabled": True, "selection": "fixed", "window_s": 1.0,
                                      "range_alignment": "ideal", "autofocus": "ideal"})
    sweep = {"name": "isar_sweep", "base": base, "grid": {"geometry.course_deg": [60, 135]}, "seeds": 1,
             "products": ["metrics", "isar"], "executor": "serial"}
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(sweep))
    path = tmp_path / "s.zarr"
    summ = engine.run_sweep(spec.load(f), path, log=lambda s: None)
    assert summ["done"] == 2 and not summ["failed"]
    ds = store.open_dataset(path)
    assert ds["isar_image"].dims[-3:] == ("case", "isar_doppler", "isar_range")
    assert ds["isar_range"].attrs["units"] == "m" and ds["isar_doppler"].attrs["units"] == "Hz"
    lab = list(ds["isar_label"].values)
    truth_ = ds["isar_truth"].values.reshape(2, -1, len(lab))
    assert np.all(np.isfinite(ds["isar_image"].values))
    assert np.all(truth_[:, 0, lab.index("length_s")] == 1.0)
    # each member's image is the one its own scenario (as stored, with its member seed) gives
    import json

    from shipsim import config
    from shipsim.pipeline.run import run

    member = json.loads(str(np.asarray(ds["config_json"].values).reshape(2)[1]))
    assert member["geometry"]["course_deg"] == 135
    one = run(config.validate(member))
    np.testing.assert_allclose(ds["isar_image"].values.reshape(2, -1, *ds["isar_image"].shape[-2:])[1, 0],
                               one.cases[0].isar["image"][0], rtol=1e-5)
    # a sequence (several images per member) is refused before any member runs
    sweep["base"]["isar"]["selection"] = "sequence"
    f.write_text(yaml.safe_dump(sweep))
    with pytest.raises(Exception, match="products: 'isar' keeps one ISAR image per case"):
        spec.load(f)


@pytest.mark.parametrize("formation_", ["stft", "spwvd"])
def test_rid_formations_in_the_product(formation_):
    """The range-instantaneous-Doppler images of the product: the ideal-compensated image of the window centre,
    its brightest pixel within a cell of a predicted scatterer (the cells of the shorter time-frequency window)."""
    from shipsim.pipeline.run import run

    res = run(_cfg(selection="fixed", window_s=1.0, start_s=1.5, formation=formation_, rid_window_s=0.5,
                   range_alignment="ideal", autofocus="ideal"))
    o = res.cases[0].isar
    img = o["image"][0]
    assert img.shape == (o["doppler"].size, o["range"].size) and np.all(np.isfinite(img)) and img.max() > 0
    f, r = np.unravel_index(int(np.argmax(img)), img.shape)
    scale = LAM_RUN / (2 * o["omega_eff_truth"][0])
    cell_x = 2 * window_broadening("hann") * o["cross_range_resolution"][0] + 2 * (o["doppler"][1] - o["doppler"][0]) * scale
    cell_r = window_broadening("hann") * C0 / (2 * 3.0e8) + (o["range"][1] - o["range"][0])
    d = np.hypot((o["scatterer_range"][0] - o["range"][r]) / cell_r,
                 (o["scatterer_cross_range"][0] - o["doppler"][f] * scale) / cell_x)
    assert np.nanmin(d) < 1.0


def test_shipsim_run_with_isar_draws_the_isar_figures(tmp_path):
    import yaml

    from shipsim import cli

    d = {**SCENARIO, "duration_s": 2.0, "outputs": {"figures": True},
         "isar": {"enabled": True, "selection": "sequence", "window_s": 1.0}}
    sc = tmp_path / "s.yaml"
    sc.write_text(yaml.safe_dump(d))
    out = tmp_path / "out"
    assert cli.main(["run", str(sc), "--out", str(out)]) == 0
    for f in ("isar_small_isar_all.png", "isar_small_isar_selection_all.png", "isar_small_isar_sequence_all.png"):
        assert (out / f).is_file(), f
    assert cli.main(["run", str(sc), "--out", str(out)]) == 2  # every file refused before any pulse


def _window_spectrum_width(window, level_db, n=4096, pad=64):
    """Full width of a window's power spectrum at ``level_db`` under its peak, in units of 1 / n: the compressed
    pulse of a large time-bandwidth LFM is the window's transform, this times c / (2 B) [m] (numpy only)."""
    w = np.hanning(n) if window == "hann" else np.hamming(n)
    spec = np.abs(np.fft.fft(w, n * pad)) ** 2
    spec /= spec[0]
    thr = 10 ** (-level_db / 10)
    k = int(np.argmax(spec < thr))
    return 2 * ((k - 1) + (spec[k - 1] - thr) / (spec[k - 1] - spec[k])) / pad


@pytest.mark.parametrize("window", ["hann", "hamming"])
def test_point_response_width_is_the_windows_own(window):
    """The point response's widths at -3 and -20 dB (shipsim.isar.extent, from the tabulated compressed pulse)
    are the window's spectrum widths times c / (2 B): 0.72 m and 1.65 m for hann at 300 MHz."""
    from shipsim.isar import extent

    resp = extent.response_power(LFMPulse(B, 1e-6, FS, window))
    for level in (3.0, 20.0):
        want = _window_spectrum_width(window, level) * C0 / (2 * B)
        assert 2 * extent.half_width(resp, level) == pytest.approx(want, rel=0.02), (level, want)


@pytest.mark.parametrize("window", ["hann", "hamming"])
@pytest.mark.parametrize("weaker_db", [0.0, 10.0])
def test_range_extent_corrected_for_the_response_is_the_true_separation(window, weaker_db):
    """Two point echoes a known range apart (raw LFM samples through the real matched filter and window, at random
    sub-cell positions): the profile crosses -20 dB the response's half-widths at 20 dB and (20 - e) dB (e the
    weaker point's level) outside the points, so the centres of the outermost cells above -20 dB, the uncorrected
    extent, lie within a cell inside the separation plus those widths; the corrected extent is the separation to a
    few hundredths of a cell."""
    from shipsim.isar import extent

    pulse = LFMPulse(B, 1e-6, FS, window)
    resp = extent.response_power(pulse)
    widths = extent.half_width(resp, 20.0) + extent.half_width(resp, 20.0 - weaker_db)
    gen = np.random.default_rng(7)
    n = 1200
    r = np.arange(n) * SPACING
    for _ in range(12):
        d0, sep = 200 + gen.uniform(0, 1), gen.uniform(8.0, 14.0)
        amps = (1.0, 10 ** (-weaker_db / 20)) if gen.uniform() < 0.5 else (10 ** (-weaker_db / 20), 1.0)
        raw = amps[0] * pulse.raw_echo(n, d0) + amps[1] * pulse.raw_echo(n, d0 + sep / SPACING)
        prof = np.abs(pulse.compress(raw)) ** 2
        corrected, det = extent.range_extent(prof, r, 20.0, resp)
        uncorrected, _ = extent.range_extent(prof, r, 20.0)
        crossed = sep + widths  # where the profile crosses -20 dB: the cells' centres lie within a cell inside
        assert crossed - 2 * SPACING - 0.02 <= uncorrected <= crossed + 0.02, (uncorrected - sep, widths)
        assert uncorrected - sep > 0.6  # [m] the uncorrected extent is off by about the response's width
        assert abs(corrected - sep) < 0.05 * SPACING, (corrected - sep)
        np.testing.assert_allclose(det["ends"], [d0 * SPACING, d0 * SPACING + sep], atol=0.05 * SPACING)


def test_length_from_extent_of_a_box_is_its_length():
    """A box's range extent at aspect a (its corners projected on the line of sight) gives back its length; NaN
    where the length lies across the line of sight."""
    from shipsim.isar import extent

    length, beam = 41.1, 8.8
    corners = np.array([[sx * length / 2, sy * beam / 2] for sx in (-1, 1) for sy in (-1, 1)])
    for deg in (5.0, 25.0, 45.0, 65.0, 85.0, 120.0):
        a = math.radians(deg)
        ext = float(np.ptp(corners @ np.array([math.cos(a), math.sin(a)])))
        assert extent.length_from_extent(ext, a, beam) == pytest.approx(length, rel=1e-12)
    assert math.isnan(extent.length_from_extent(10.0, math.radians(89.0), beam))


def test_ship_length_from_its_image_at_85_degrees_aspect():
    """The LCU 1610 in sea state 4 seen 85 deg off the bow (docs/results_isar.md): the corrected range extent is
    the scatterers' own extent to half a range cell (the uncorrected one is over a cell long), and the length from
    it within 10 %, where 1 / |cos a| = 11.5 multiplies every error of the extent."""
    from shipsim.isar import extent
    from shipsim.pipeline import build
    from shipsim.pipeline.run import run as run_plan
    from studies import isar as study

    aspect = math.radians(85.0)
    plan = build.plan(study.scenario(4, 95.0, 20.0))
    o = study._isar(plan, run_plan(None, plan=plan), plan.isar)  # ideal compensation, the motion rule's window
    prof = extent.range_profile(o["image"][0])
    truth_ext = float(np.ptp(o["scatterer_range"][0]))
    cell = float(o["range"][1] - o["range"][0])
    corrected, _ = extent.range_extent(prof, o["range"], 20.0, extent.response_power(plan.radar.pulse))
    uncorrected, _ = extent.range_extent(prof, o["range"], 20.0)
    assert abs(corrected - truth_ext) < 0.5 * cell, (corrected, truth_ext)
    assert uncorrected - truth_ext > cell, (uncorrected, truth_ext)
    assert abs(extent.length_from_extent(corrected, aspect, study.BEAM) / study.LENGTH - 1) < 0.10


def test_the_reason_for_no_data_scale_is_stored_beside_it(tmp_path, monkeypatch, capsys):
    """Each window's reason that |Omega_eff| from the data is NaN (shipsim.isar.scaling.omega_from_chirp_rates'
    details) goes into the result (isar_omega_eff_data_reason, empty where the data give a value), the result file
    and the isar file keep it, and ``shipsim isar`` prints it. The scale is faked on alternate windows so both
    branches are seen (the LCU in this seaway gives none: docs/isar.md)."""
    from shipsim import cli
    from shipsim.io import read_result, write_result
    from shipsim.isar import product
    from shipsim.pipeline.run import run

    real = scaling.omega_from_chirp_rates
    calls = []

    def alternate(*a, **k):
        om, det = real(*a, **k)
        calls.append(det["reason"])
        if len(calls) % 2:  # odd calls: a fake value, no reason
            return 0.05, {**det, "reason": None}
        return math.nan, {**det, "reason": det["reason"] or f"fake reason {len(calls)}"}

    monkeypatch.setattr(product.scaling, "omega_from_chirp_rates", alternate)
    res = run(_cfg(selection="sequence", window_s=1.0, range_alignment="ideal", autofocus="ideal"))
    o = res.cases[0].isar
    assert o["omega_eff_data"][0] == 0.05 and o["omega_eff_data_reason"][0] == ""
    assert math.isnan(o["omega_eff_data"][1]) and o["omega_eff_data_reason"][1]
    ds = read_result(write_result(res, tmp_path / "r.nc"))
    reason = ds["isar_omega_eff_data_reason"].values[0]
    assert ds["isar_omega_eff_data_reason"].dims == ("case", "isar_window")
    assert [bool(r) for r in reason] == list(np.isnan(ds["isar_omega_eff_data"].values[0])) == [False, True] * 2
    assert list(reason) == [str(r) for r in o["omega_eff_data_reason"]]
    capsys.readouterr()
    calls.clear()
    assert cli.main(["isar", str(tmp_path / "r.nc"), "--out", str(tmp_path / "o"), "--selection", "sequence",
                     "--autofocus", "ideal", "--range-alignment", "ideal"]) == 0
    printed = capsys.readouterr().out
    assert printed.count("no |Omega_eff| from the data: ") == 2
    isar = read_result(tmp_path / "o" / "isar_small_isar.nc")["isar_omega_eff_data_reason"].values[0]
    assert [bool(r) for r in isar] == [False, True] * 2 and all(r in printed for r in isar if r)


def test_extent_functions_name_their_bad_parameter():
    from shipsim.isar import extent

    resp = extent.response_power(LFMPulse(B, 1e-6, FS, "hann"))
    r = np.arange(8.0)
    for call, name in ((lambda: extent.range_extent(np.ones(8), r[:7]), "profile"),
                       (lambda: extent.range_extent(np.zeros(8), r), "profile"),
                       (lambda: extent.range_extent(-np.ones(8), r), "profile"),
                       (lambda: extent.range_extent(np.ones(8), r, below_db=0.0), "below_db"),
                       (lambda: extent.half_width(resp, -3.0), "level_db"),
                       (lambda: extent.half_width(resp, 500.0), "level_db"),
                       (lambda: extent.range_profile(np.ones(5)), "image")):
        with pytest.raises(ValueError, match=f"^{name}: "):
            call()
